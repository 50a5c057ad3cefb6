//! `rflysat compare`: regressions of new results against a baseline's.

use super::{Failure, note, outln, read_results};
use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_OK};
use crate::compare::{CompareOptions, Comparison, compare};
use std::path::PathBuf;

/// What to compare.
#[derive(Debug, Clone)]
pub struct CompareRequest {
    pub baseline: PathBuf,
    pub new: PathBuf,
    pub score_tolerance: f64,
    /// Exit 1 on a regression, or when the two results are of different campaigns.
    pub fail_on_regression: bool,
    pub json: bool,
    /// Write every report of the new results here, report.html with a regression section.
    pub html: Option<PathBuf>,
}

/// The warning for a comparison of two different campaigns (their ids differ): case ids then
/// name different cases, so "unchanged" and "regression" mean little.
pub fn different_campaigns(c: &Comparison) -> Option<String> {
    (c.baseline != c.new).then(|| {
        format!(
            "warning: the baseline is campaign `{}`, the new results are campaign `{}`: \
             cases of the same id are not the same cases",
            c.baseline, c.new
        )
    })
}

/// Compare and print; the exit code is 0, or 1 with `fail_on_regression` when a case
/// regressed or the campaigns differ. Unreadable input is 2, as in `rflysat gate`.
pub fn compare_results(req: &CompareRequest) -> Result<u8, Failure> {
    if !(req.score_tolerance.is_finite() && req.score_tolerance >= 0.0) {
        return Err(Failure::invalid(
            "--score-tolerance must be a finite number ≥ 0",
        ));
    }
    let base = read_results(&req.baseline).map_err(Failure::invalid)?;
    let new = read_results(&req.new).map_err(Failure::invalid)?;
    let c = compare(
        &base,
        &new,
        CompareOptions {
            score_tolerance: req.score_tolerance,
        },
    );
    let mismatch = different_campaigns(&c);
    if let Some(w) = &mismatch {
        note(w);
    }
    if req.json {
        outln(&serde_json::to_string_pretty(&c).unwrap_or_default())?;
    } else {
        let mut text = format!(
            "{} regressions, {} improvements, {} other changes, {} unchanged (score tolerance {})\n",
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
            text.push_str(&format!(
                "{:<12} {:<12} {}{hash}\n",
                ch.change.to_uppercase(),
                ch.id,
                ch.reasons.join(", ")
            ));
        }
        super::out(&text)?;
    }
    if let Some(dir) = &req.html {
        let label = req.baseline.display().to_string();
        crate::report::results_bytes(&new)
            .and_then(|bytes| {
                crate::report::write_all_compared(
                    &new,
                    &bytes,
                    dir,
                    &crate::report::ReportOptions {
                        flights_dir: req
                            .new
                            .parent()
                            .and_then(crate::report::ReportOptions::flights_of),
                        ..crate::report::ReportOptions::default()
                    },
                    Some(crate::report::html::Baseline {
                        label: &label,
                        comparison: &c,
                    }),
                )
            })
            .map_err(|e| Failure::infra(format!("writing reports to {}: {e}", dir.display())))?;
        note(&format!(
            "report: {}",
            dir.join(crate::report::HTML_FILE).display()
        ));
    }
    if req.fail_on_regression && (c.regressions > 0 || mismatch.is_some()) {
        if mismatch.is_some() {
            note("FAIL: --fail-on-regression: the results are of different campaigns");
        }
        Ok(EXIT_GATE_FAILED)
    } else {
        Ok(EXIT_OK)
    }
}
