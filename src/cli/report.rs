//! `rflysat report RESULTS.json [--out DIR]`: regenerate every report (JUnit, FMEA, the
//! certification report, HTML) from a results file alone, and exit with the gate's code
//! (as `rflysat gate`): 0 passed, 1 failed, 2 unreadable results, 3 rig errors remain or the
//! reports could not be written; 1 also, with `--fail-on-regression`, for a regression or a
//! baseline of another campaign. The work is [`crate::app::report`].

use crate::app::report::ReportRequest;
use crate::cli::fmea::ScaleArg;
use crate::results::fmea::Scale;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The results file a run wrote (`results.json`).
    pub results: PathBuf,
    /// Output directory (default: the results file's directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// FMEA rating scale: the paper's 1–5, or AIAG-VDA 1–10 (ratings mapped by level meaning).
    #[arg(long, value_enum, default_value_t = ScaleArg::Paper)]
    pub fmea_scale: ScaleArg,
    /// Baseline results (results.json or its directory): report.html gets a "Regression
    /// against baseline" section.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Score changes within ± this are not changes (with --baseline).
    #[arg(long, default_value_t = 0.05)]
    pub score_tolerance: f64,
    /// Exit 1 when a case regressed against --baseline, or the baseline is of another campaign
    /// (the reports are written first).
    #[arg(long)]
    pub fail_on_regression: bool,
}

/// Runs `rflysat report`.
pub fn run(args: ReportArgs) -> ExitCode {
    let req = ReportRequest {
        results: args.results,
        out: args.out,
        fmea_scale: Scale::from(args.fmea_scale),
        baseline: args.baseline,
        score_tolerance: args.score_tolerance,
        fail_on_regression: args.fail_on_regression,
    };
    super::exit(crate::app::report::report(&req))
}
