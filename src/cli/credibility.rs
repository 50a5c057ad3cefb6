//! `rflysat credibility`: credibility of a simulation metric against real flight (Eq. 7).

use crate::app::credibility::CredibilityRequest;
use crate::assess::credibility::DEFAULT_MAPPING_COEFFICIENT;
use crate::logs::credibility::{CompareOptions, DEFAULT_THRESHOLD_PERCENT, Metric};
use clap::Args;
use std::path::PathBuf;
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
    let req = match (args.sim, args.real, args.error) {
        (Some(sim), Some(real), _) => CredibilityRequest::Tracks {
            sim,
            real,
            options: CompareOptions {
                metric: args.metric,
                threshold_percent: args.threshold_percent,
                mapping_coefficient: args.mapping_coefficient,
                offset_s: args.offset,
                align_fault: args.align_fault,
                from_s: args.from,
                to_s: args.to,
                ..CompareOptions::default()
            },
        },
        (_, _, Some(error)) => CredibilityRequest::Error {
            error,
            threshold: args.threshold,
            real_value: args.real_value,
            kp: args.kp,
            mapping_coefficient: args.mapping_coefficient,
        },
        _ => {
            return super::exit(Err(crate::app::Failure::invalid(
                "error: give --error (with --threshold or --real-value/--kp) or --sim and --real",
            )));
        }
    };
    super::exit(crate::app::credibility::credibility(&req, args.json))
}
