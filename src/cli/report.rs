//! `rflysat report RESULTS.json [--out DIR]`: regenerate every report (JUnit, FMEA, the
//! certification report, HTML) from a results file alone, and exit with the gate's code
//! (as `rflysat gate`): 0 passed, 1 failed, 3 rig errors remain; 1 also for a regression
//! with `--fail-on-regression`.

use crate::assess::fmea::Scale;
use crate::basics::diag::{Diagnostic, EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::cli::fmea::ScaleArg;
use crate::report::{self, ReportOptions};
use crate::results::Results;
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
    /// Exit 1 when a case regressed against --baseline (the reports are written first).
    #[arg(long)]
    pub fail_on_regression: bool,
}

/// Runs `rflysat report`.
pub fn run(args: ReportArgs) -> ExitCode {
    let bytes = match std::fs::read(&args.results) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{}: cannot read: {e}", args.results.display());
            return ExitCode::from(if e.kind() == std::io::ErrorKind::NotFound {
                EXIT_INVALID_INPUT
            } else {
                EXIT_INFRA
            });
        }
    };
    let results: Results = match serde_json::from_slice(&bytes) {
        Ok(r) => r,
        Err(e) => {
            let d = Diagnostic::new(
                &args.results,
                e.line(),
                e.column(),
                format!("expected a results file written by `rflysat run`: {e}"),
            );
            eprintln!("{d}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let out = args.out.clone().unwrap_or_else(|| {
        args.results
            .parent()
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("."))
    });
    // The run's date, binary and inputs are in the run.json next to the results, if any.
    let run_dir = args
        .results
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    let opts = ReportOptions {
        fmea_scale: Scale::from(args.fmea_scale),
        provenance: report::provenance::Provenance::from_dir(&run_dir),
    };
    if args.fail_on_regression && args.baseline.is_none() {
        eprintln!("--fail-on-regression needs --baseline");
        return ExitCode::from(EXIT_INVALID_INPUT);
    }
    if !(args.score_tolerance.is_finite() && args.score_tolerance >= 0.0) {
        eprintln!("--score-tolerance must be a finite number ≥ 0");
        return ExitCode::from(EXIT_INVALID_INPUT);
    }
    let comparison = match &args.baseline {
        None => None,
        Some(b) => match super::merge::read_results(b) {
            Ok(base) => Some(crate::compare::compare(
                &base,
                &results,
                crate::compare::CompareOptions {
                    score_tolerance: args.score_tolerance,
                },
            )),
            Err(e) => {
                eprintln!("--baseline {e}");
                return ExitCode::from(EXIT_INVALID_INPUT);
            }
        },
    };
    let label = args
        .baseline
        .as_ref()
        .map(|b| b.display().to_string())
        .unwrap_or_default();
    let baseline = comparison.as_ref().map(|c| report::html::Baseline {
        label: &label,
        comparison: c,
    });
    match report::write_all_compared(&results, &bytes, &out, &opts, baseline) {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            // The reports show the gate's outcome; so does the exit code (as `rflysat gate`).
            let mut code = super::gate::print_outcome(&results);
            if let Some(c) = &comparison {
                eprintln!(
                    "{} regressions, {} improvements against {label}",
                    c.regressions, c.improvements
                );
                if args.fail_on_regression
                    && c.regressions > 0
                    && code == crate::basics::diag::EXIT_OK
                {
                    code = crate::basics::diag::EXIT_GATE_FAILED;
                }
            }
            ExitCode::from(code)
        }
        Err(e) => {
            eprintln!("writing reports to {}: {e}", out.display());
            ExitCode::from(EXIT_INFRA)
        }
    }
}
