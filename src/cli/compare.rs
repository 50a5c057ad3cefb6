//! `rflysat compare BASELINE NEW`: regressions against a baseline's results.

use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_INVALID_INPUT, EXIT_OK};
use crate::compare::{CompareOptions, compare};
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
    /// Exit 1 when any case regressed (for CI gates).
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

pub fn run(args: CompareArgs) -> ExitCode {
    if !(args.score_tolerance.is_finite() && args.score_tolerance >= 0.0) {
        eprintln!("--score-tolerance must be a finite number ≥ 0");
        return ExitCode::from(EXIT_INVALID_INPUT);
    }
    let read = |p: &PathBuf| super::merge::read_results(p);
    let (base, new) = match (read(&args.baseline), read(&args.new)) {
        (Ok(b), Ok(n)) => (b, n),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("{e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let c = compare(
        &base,
        &new,
        CompareOptions {
            score_tolerance: args.score_tolerance,
        },
    );
    if args.json {
        println!("{}", serde_json::to_string_pretty(&c).unwrap_or_default());
    } else {
        println!(
            "{} regressions, {} improvements, {} other changes, {} unchanged (score tolerance {})",
            c.regressions,
            c.improvements,
            c.changes.len() - c.regressions - c.improvements,
            c.unchanged,
            c.score_tolerance
        );
        for ch in &c.changes {
            let hash = if ch.case_changed {
                "  [case definition changed]"
            } else {
                ""
            };
            println!(
                "{:<12} {:<12} {}{hash}",
                ch.change.to_uppercase(),
                ch.id,
                ch.reasons.join(", ")
            );
        }
    }
    if let Some(dir) = &args.html {
        let label = args.baseline.display().to_string();
        let written = crate::report::results_bytes(&new).and_then(|bytes| {
            crate::report::write_all_compared(
                &new,
                &bytes,
                dir,
                &crate::report::ReportOptions::default(),
                Some(crate::report::html::Baseline {
                    label: &label,
                    comparison: &c,
                }),
            )
        });
        match written {
            Ok(_) => eprintln!("report: {}", dir.join(crate::report::HTML_FILE).display()),
            Err(e) => {
                eprintln!("writing reports to {}: {e}", dir.display());
                return ExitCode::from(crate::basics::diag::EXIT_INFRA);
            }
        }
    }
    if args.fail_on_regression && c.regressions > 0 {
        ExitCode::from(EXIT_GATE_FAILED)
    } else {
        ExitCode::from(EXIT_OK)
    }
}
