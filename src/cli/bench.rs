//! `rflysat bench`: closed-loop SIL speed (simulator + autopilot + mission + outcome), one
//! thread, median of repeated runs. Build with `--release` for meaningful figures.

use crate::case::{Case, CaseFault, Step};

use crate::basics::diag::EXIT_INFRA;
use crate::fault::FaultKind;
use crate::trace::NullSink;
use clap::Args;
use serde::Serialize;
use std::process::ExitCode;
use std::time::Instant;

/// Measure closed-loop speed on the standard 30 s hover and a 30 s motor-fault flight.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Runs per scenario (the median is printed).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Speed of one scenario.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BenchFigures {
    pub sim_s: f64,
    pub wall_s: f64,
    pub realtime_factor: f64,
    pub steps_per_s: f64,
}

#[derive(Serialize)]
struct Report {
    hover: BenchFigures,
    motor_fault: BenchFigures,
}

/// The standard bench cases: 30 s on the RflySim default quad, take-off to 5 m at 1 s; the
/// motor-fault flight also drops motor 2 to 80 % efficiency at 10 s (it keeps flying).
pub fn bench_case(motor_fault: bool) -> Option<Case> {
    let frame = crate::frame::builtin_frame("rflysim-quadx-default")?;
    let mut sequence = vec![
        Step::Arm,
        Step::Wait { s: 1.0 },
        Step::Takeoff { alt_m: 5.0 },
        Step::Wait { s: 9.0 },
    ];
    let mut faults = vec![];
    if motor_fault {
        sequence.push(Step::Inject { fault: 0 });
        faults.push(CaseFault {
            name: "motor 2 at 80 %".into(),
            ..CaseFault::of_kind(FaultKind::MotorEfficiency {
                efficiency: vec![1.0, 0.8, 1.0, 1.0],
            })
        });
    }
    sequence.push(Step::Wait { s: 20.0 });
    let id = if motor_fault {
        "bench-motor-fault"
    } else {
        "bench-hover"
    };
    let mut b = Case::builder(id, frame).sequence(sequence).max_time_s(30.0);
    for f in faults {
        b = b.fault(f);
    }
    Some(b.build())
}

/// Flies `case` `runs` times and returns the median figures.
pub fn measure(case: &Case, runs: usize) -> Result<BenchFigures, String> {
    let mut walls = Vec::with_capacity(runs.max(1));
    let mut sim_s = 0.0;
    for _ in 0..runs.max(1) {
        let t0 = Instant::now();
        let o = crate::flight::fly(case, &mut NullSink).map_err(|e| e.to_string())?;
        walls.push(t0.elapsed().as_secs_f64());
        sim_s = o.end_t_s;
    }
    walls.sort_by(f64::total_cmp);
    let wall_s = walls[walls.len() / 2];
    let steps = sim_s * case.rates.physics_hz;
    Ok(BenchFigures {
        sim_s,
        wall_s,
        realtime_factor: sim_s / wall_s,
        steps_per_s: steps / wall_s,
    })
}

/// Runs `rflysat bench`.
pub fn run(args: BenchArgs) -> ExitCode {
    let (Some(h), Some(m)) = (bench_case(false), bench_case(true)) else {
        eprintln!("the built-in frame rflysim-quadx-default is missing");
        return ExitCode::from(EXIT_INFRA);
    };
    let (hover, motor_fault) = match (measure(&h, args.runs), measure(&m, args.runs)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("bench flight failed: {e}");
            return ExitCode::from(EXIT_INFRA);
        }
    };
    let r = Report { hover, motor_fault };
    if args.json {
        say!("{}", serde_json::to_string(&r).unwrap_or_default());
    } else {
        for (name, f) in [("hover", r.hover), ("motor_fault", r.motor_fault)] {
            say!(
                "{name:<12} sim {:.1} s  wall {:.4} s  {:.0}x real time  {:.0} steps/s",
                f.sim_s,
                f.wall_s,
                f.realtime_factor,
                f.steps_per_s
            );
        }
        if cfg!(debug_assertions) {
            say!("(debug build: use --release for representative figures)");
        }
    }
    ExitCode::SUCCESS
}
