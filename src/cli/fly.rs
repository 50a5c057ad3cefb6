//! `rflysat fly CAMPAIGN --case ID`: fly one case in SIL and print its outcome.

use crate::assess::outcome::FlightOutcome;
use crate::basics::diag::{EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::trace::{CsvSink, NullSink, TraceSink};
use clap::Args;
use serde::Serialize;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;

/// Fly one case of a campaign with the built-in autopilot and print its outcome.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// Campaign file.
    pub campaign: PathBuf,
    /// Case id (as listed by `rflysat cases`).
    #[arg(long)]
    pub case: String,
    /// Write the trace rows as CSV here (events go to the same name with `.events.csv`).
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Print JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// The profust series, summarised for printing.
#[derive(Serialize)]
struct SeriesSummary {
    rate_hz: f64,
    rows: usize,
    inject_index: usize,
    exit_index: usize,
    fall_index: usize,
    fall_energy_j: f64,
}

#[derive(Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    outcome: &'a FlightOutcome,
    profust: SeriesSummary,
}

/// Runs `rflysat fly`.
pub fn run(args: FlyArgs) -> ExitCode {
    let campaign = match crate::campaign::load(&args.campaign) {
        Ok(c) => c,
        Err(diags) => {
            for d in diags {
                eprintln!("{d}");
            }
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let Some(case) = campaign.cases.iter().find(|c| c.id == args.case) else {
        let ids: Vec<&str> = campaign.cases.iter().map(|c| c.id.as_str()).collect();
        eprintln!(
            "{}: no case `{}`; expected one of: {}",
            args.campaign.display(),
            args.case,
            ids.join(", ")
        );
        return ExitCode::from(EXIT_INVALID_INPUT);
    };
    let result = match &args.trace {
        Some(path) => {
            let open = |p: &PathBuf| File::create(p).map(BufWriter::new);
            let ev_path = path.with_extension("events.csv");
            let (rows, events) = match (open(path), open(&ev_path)) {
                (Ok(r), Ok(e)) => (r, e),
                (Err(e), _) | (_, Err(e)) => {
                    eprintln!("{}: cannot create: {e}", path.display());
                    return ExitCode::from(EXIT_INFRA);
                }
            };
            let mut sink =
                CsvSink::new(rows, case.frame.motor_count()).with_events(Box::new(events));
            crate::flight::fly(case, &mut sink as &mut dyn TraceSink)
        }
        None => crate::flight::fly(case, &mut NullSink),
    };
    let o = match result {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{}: case {}: {e}", args.campaign.display(), case.id);
            return ExitCode::from(e.exit_code());
        }
    };
    let s = &o.profust;
    let report = Report {
        outcome: &o,
        profust: SeriesSummary {
            rate_hz: s.rate_hz,
            rows: s.vel.len(),
            inject_index: s.inject_index,
            exit_index: s.exit_index,
            fall_index: s.fall_index,
            fall_energy_j: s.fall_energy_j,
        },
    };
    if args.json {
        match serde_json::to_string_pretty(&report) {
            Ok(j) => println!("{j}"),
            Err(e) => {
                eprintln!("cannot serialise the outcome: {e}");
                return ExitCode::from(EXIT_INFRA);
            }
        }
    } else {
        print_summary(&o);
    }
    ExitCode::SUCCESS
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("-".into(), |x| format!("{x:.3} {unit}"))
}

fn print_summary(o: &FlightOutcome) {
    println!(
        "case {} (seed {}), ended at {:.3} s: {}",
        o.case_id, o.seed, o.end_t_s, o.end_reason
    );
    println!("  injection        {}", opt(o.injection_t_s, "s"));
    println!(
        "  fall             {}{}",
        o.is_fall,
        o.fall_rule
            .as_ref()
            .map_or(String::new(), |r| format!(" ({r})"))
    );
    println!(
        "  fall time        {} (since injection {})",
        opt(o.fall_time_s, "s"),
        opt(o.fall_time_since_injection_s, "s")
    );
    println!(
        "  fall velocity    {:.2} m/s, fall energy {:.2} J",
        o.fall_vel_mps, o.fall_energy_j
    );
    println!(
        "  impact           {}, {}",
        opt(o.impact_speed_mps, "m/s"),
        opt(o.impact_energy_j, "J")
    );
    println!(
        "  after the fault  {}",
        o.status_after_fault
            .map_or("-".into(), |s| serde_json::to_string(&s)
                .unwrap_or_default())
    );
    println!(
        "  fault effective  {}",
        o.fault_effective.map_or("-".into(), |b| b.to_string())
    );
    println!(
        "  detected         {} at {}",
        o.detected,
        opt(o.detection_time_s, "s")
    );
}
