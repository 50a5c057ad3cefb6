//! `rflysat compare BASELINE NEW`: regressions against a baseline's results. Exit 0, or 1 with
//! `--fail-on-regression` when a case regressed or the two results are of different campaigns
//! (a warning without it); 2 unreadable input; 3 the `--html` reports could not be written.

use crate::app::compare::CompareRequest;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Baseline results (results.json or its directory).
    pub baseline: PathBuf,
    /// New results.
    pub new: PathBuf,
    /// Score changes within ± this are ignored.
    #[arg(long, default_value_t = 0.05)]
    pub score_tolerance: f64,
    /// Exit 1 when any case regressed, or the results are of different campaigns (for CI gates).
    #[arg(long)]
    pub fail_on_regression: bool,
    /// Print the comparison as JSON.
    #[arg(long)]
    pub json: bool,
    /// Also write every report of the NEW results into this directory, report.html with a
    /// "Regression against baseline" section.
    #[arg(long, value_name = "DIR")]
    pub html: Option<PathBuf>,
}

/// Runs `rflysat compare`.
pub fn run(args: CompareArgs) -> ExitCode {
    let req = CompareRequest {
        baseline: args.baseline,
        new: args.new,
        score_tolerance: args.score_tolerance,
        fail_on_regression: args.fail_on_regression,
        json: args.json,
        html: args.html,
    };
    super::exit(crate::app::compare::compare_results(&req))
}
