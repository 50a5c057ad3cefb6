//! `rflysat credibility`: credibility of a simulation metric against real flight (Eq. 7).

use crate::assess::credibility::{self, DEFAULT_MAPPING_COEFFICIENT, PASS_THRESHOLD};
use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::logs::credibility::{CompareOptions, DEFAULT_THRESHOLD_PERCENT, Metric, compare_tracks};
use crate::logs::track::read_track;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Credibility η = K_e·ε / sqrt(K_e²·ε² + e²) of a simulation-vs-real error e.
///
/// Two forms. With --error: give the error threshold ε directly (--threshold) or as K_p·|p|
/// from the real system's value (--real-value P --kp K). With --sim A --real B: compare the
/// trajectory-tracking errors of two flights (each a PX4 ULog, a TrueData or case folder, or a
/// trace CSV from `rflysat fly --trace`), aligned at the arm (plus --offset) on a common grid,
/// per axis N, E, D and overall. Passes at η ≥ 0.60; the exit status is 1 when it fails.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct CredibilityArgs {
    /// Error e_p between simulation and real flight for the metric.
    #[arg(long, required_unless_present = "sim", conflicts_with_all = ["sim", "real"])]
    pub error: Option<f64>,
    /// Error threshold ε_p.
    #[arg(
        long,
        value_name = "EPS",
        conflicts_with_all = ["real_value", "kp"]
    )]
    pub threshold: Option<f64>,
    /// Real system's value p of the metric (ε_p = K_p·|p|).
    #[arg(long, value_name = "P", requires = "kp")]
    pub real_value: Option<f64>,
    /// Threshold factor K_p (with --real-value).
    #[arg(long, value_name = "K", requires = "real_value")]
    pub kp: Option<f64>,
    /// Mapping coefficient K_e.
    #[arg(long, default_value_t = DEFAULT_MAPPING_COEFFICIENT, value_name = "K_E")]
    pub mapping_coefficient: f64,
    /// Simulated flight (ULog, TrueData/case folder, or trace CSV).
    #[arg(long, value_name = "A", requires = "real")]
    pub sim: Option<PathBuf>,
    /// Real flight (ULog, TrueData/case folder, or trace CSV).
    #[arg(long, value_name = "B", requires = "sim")]
    pub real: Option<PathBuf>,
    /// Metric compared with --sim/--real.
    #[arg(long, value_enum, default_value_t = Metric::Mean)]
    pub metric: Metric,
    /// K_p in percent with --sim/--real (ε_p = K_p/100 · |p_real|).
    #[arg(long, value_name = "KP", default_value_t = DEFAULT_THRESHOLD_PERCENT)]
    pub threshold_percent: f64,
    /// Seconds added to the simulated flight's time since its arm.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub offset: f64,
    /// Align the two flights at their fault injections (ULog marker, data-set schedule)
    /// instead of their arms.
    #[arg(long)]
    pub align_fault: bool,
    /// Compare from this many seconds after the arm.
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// Compare up to this many seconds after the arm.
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `rflysat credibility`.
pub fn run(args: CredibilityArgs) -> ExitCode {
    if let (Some(sim), Some(real)) = (&args.sim, &args.real) {
        return run_tracks(&args, sim, real);
    }
    let Some(error) = args.error else {
        eprintln!(
            "error: give --error (with --threshold or --real-value/--kp) or --sim and --real"
        );
        return ExitCode::from(EXIT_INVALID_INPUT);
    };
    if args.threshold.is_none() && args.real_value.is_none() {
        eprintln!("error: --error needs --threshold EPS or --real-value P --kp K");
        return ExitCode::from(EXIT_INVALID_INPUT);
    }
    let threshold = match (args.threshold, args.real_value, args.kp) {
        (Some(t), _, _) => Ok(t),
        (None, Some(p), Some(k)) => credibility::error_threshold(p, k),
        // clap enforces one of the two forms.
        _ => Ok(f64::NAN),
    };
    let result = threshold.and_then(|t| credibility::assess(error, t, args.mapping_coefficient));
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if args.json {
        match serde_json::to_string(&result) {
            Ok(s) => println!("{s}"),
            Err(e) => {
                eprintln!("error: cannot serialise the result: {e}");
                return ExitCode::from(EXIT_INFRA);
            }
        }
    } else {
        println!(
            "credibility = {:.1} % (error {}, threshold {}, K_e {}): {}",
            100.0 * result.credibility,
            result.error,
            result.threshold,
            result.mapping_coefficient,
            if result.passed {
                format!("passed (>= {:.0} %)", 100.0 * PASS_THRESHOLD)
            } else {
                format!("FAILED (< {:.0} %)", 100.0 * PASS_THRESHOLD)
            }
        );
    }
    if result.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_GATE_FAILED)
    }
}

fn run_tracks(args: &CredibilityArgs, sim: &Path, real: &Path) -> ExitCode {
    let tracks = read_track(sim).and_then(|s| Ok((s, read_track(real)?)));
    let (s, r) = match tracks {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let opt = CompareOptions {
        metric: args.metric,
        threshold_percent: args.threshold_percent,
        mapping_coefficient: args.mapping_coefficient,
        offset_s: args.offset,
        align_fault: args.align_fault,
        from_s: args.from,
        to_s: args.to,
        ..CompareOptions::default()
    };
    let c = match compare_tracks(&s, &r, &opt) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {}", e.message);
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if args.json {
        match serde_json::to_string(&c) {
            Ok(j) => println!("{j}"),
            Err(_) => return ExitCode::from(EXIT_INFRA),
        }
    } else {
        println!(
            "{} grid points, {:.2}…{:.2} s after the arm; metric {:?} of the tracking error, K_p {} %, K_e {}",
            c.samples,
            c.window_s.0,
            c.window_s.1,
            opt.metric,
            opt.threshold_percent,
            opt.mapping_coefficient
        );
        for a in &c.axes {
            let (ps, pr) = match opt.metric {
                Metric::Mean => (a.sim.mean, a.real.mean),
                Metric::Std => (a.sim.std_dev, a.real.std_dev),
            };
            match &a.result {
                Some(res) => println!(
                    "{:<8} sim {:.4} m, real {:.4} m: credibility {:.1} % {}",
                    a.axis,
                    ps,
                    pr,
                    100.0 * res.credibility,
                    if res.passed { "passed" } else { "FAILED" }
                ),
                None => println!(
                    "{:<8} sim {:.4} m, real {:.4} m: undefined ({})",
                    a.axis,
                    ps,
                    pr,
                    a.note.as_deref().unwrap_or("")
                ),
            }
        }
        println!(
            "overall: {}",
            if c.passed {
                format!("passed (>= {:.0} %)", 100.0 * PASS_THRESHOLD)
            } else {
                format!("FAILED (< {:.0} %)", 100.0 * PASS_THRESHOLD)
            }
        );
    }
    if c.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_GATE_FAILED)
    }
}
