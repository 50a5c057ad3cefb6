//! `rflysat report`: every report regenerated from a results file alone, optionally with a
//! regression section against a baseline; the exit code is the gate's (as `rflysat gate`).

use super::{Failure, note, outln, read_results};
use crate::basics::diag::{Diagnostic, EXIT_GATE_FAILED, EXIT_OK};
use crate::report::{self, ReportOptions};
use crate::results::fmea::Scale;
use crate::results::stream::{OpenError, ResultsStream};
use std::path::PathBuf;

/// What to report.
#[derive(Debug, Clone)]
pub struct ReportRequest {
    /// The results file a run wrote.
    pub results: PathBuf,
    /// Output directory (None: the results file's directory).
    pub out: Option<PathBuf>,
    pub fmea_scale: Scale,
    /// Baseline results for a regression section.
    pub baseline: Option<PathBuf>,
    pub score_tolerance: f64,
    /// A regression against the baseline fails (exit 1) a results file that passed.
    pub fail_on_regression: bool,
}

/// Write every report and return the exit code: the gate's (0 passed, 1 failed, 3 rig errors
/// remain), or 1 when the gate passed but a case regressed and `fail_on_regression` is set.
/// An unreadable file is invalid input (2), as in `rflysat gate`.
pub fn report(req: &ReportRequest) -> Result<u8, Failure> {
    let cannot_read = |e: std::io::Error| {
        Failure::invalid(format!("{}: cannot read: {e}", req.results.display()))
    };
    // The cases stay in the file: each reporter reads them a pass at a time. The reports
    // cite the file's digest, hashed as the file is read for its check (never held whole).
    let (results, digest) = ResultsStream::open_digested(&req.results)
        .map(|(r, d)| (std::sync::Arc::new(r), d))
        .map_err(|e| match e {
            OpenError::Io(e) => cannot_read(e),
            OpenError::Invalid(e) => Failure::invalid(
                Diagnostic::new(
                    &req.results,
                    e.line(),
                    e.column(),
                    format!("expected a results file written by `rflysat run`: {e}"),
                )
                .to_string(),
            ),
        })?;
    let digest = report::certification::Digest {
        file: report::RESULTS_FILE.to_string(),
        sha256: digest.sha256,
        bytes: digest.bytes,
    };
    let here = || {
        req.results
            .parent()
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("."))
    };
    let out = req.out.clone().unwrap_or_else(here);
    // The run's date, binary and inputs are in the run.json next to the results, if any.
    let opts = ReportOptions {
        fmea_scale: req.fmea_scale,
        provenance: report::provenance::Provenance::from_dir(&here()),
        // The per-case event logs and plots (`flights/CASE.json`) beside the results.
        flights_dir: ReportOptions::flights_of(&here()),
    };
    if req.fail_on_regression && req.baseline.is_none() {
        return Err(Failure::invalid("--fail-on-regression needs --baseline"));
    }
    if !(req.score_tolerance.is_finite() && req.score_tolerance >= 0.0) {
        return Err(Failure::invalid(
            "--score-tolerance must be a finite number ≥ 0",
        ));
    }
    let comparison = match &req.baseline {
        None => None,
        Some(b) => {
            let base = read_results(b).map_err(|e| Failure::invalid(format!("--baseline {e}")))?;
            // The comparison pairs every case of both files: it reads the new one whole.
            let new = read_results(&req.results).map_err(Failure::invalid)?;
            Some(crate::compare::compare(
                &base,
                &new,
                crate::compare::CompareOptions {
                    score_tolerance: req.score_tolerance,
                },
            ))
        }
    };
    let label = req
        .baseline
        .as_ref()
        .map(|b| b.display().to_string())
        .unwrap_or_default();
    let baseline = comparison.as_ref().map(|c| report::html::Baseline {
        label: &label,
        comparison: c,
    });
    let paths = report::write_all_compared_digested(&results, digest, &out, &opts, baseline)
        .map_err(|e| Failure::infra(format!("writing reports to {}: {e}", out.display())))?;
    for p in paths {
        outln(&p.display().to_string())?;
    }
    // The reports show the gate's outcome; so does the exit code (as `rflysat gate`).
    let mut code = super::print_outcome_of_stream(&results).code;
    if let Some(c) = &comparison {
        note(&format!(
            "{} regressions, {} improvements against {label}",
            c.regressions, c.improvements
        ));
        if let Some(w) = super::compare::different_campaigns(c) {
            note(&w);
        }
        let regressed = c.regressions > 0 || c.baseline != c.new;
        if req.fail_on_regression && regressed && code == EXIT_OK {
            code = EXIT_GATE_FAILED;
        }
    }
    Ok(code)
}
