//! Campaign summary: verdict counts, frames, and the cases ordered worst first.

use crate::results::Verdict;
use crate::results::{CaseResult, Results};
use std::cmp::Ordering;

pub use crate::results::outcome::VerdictCounts;

/// Rank of a verdict in the worst-first order: errors first (no evidence), then failures.
fn verdict_rank(v: Verdict) -> u8 {
    match v {
        Verdict::RigError | Verdict::Error => 0,
        Verdict::Fail => 1,
        Verdict::Pass => 2,
    }
}

/// Worst-first order: errors (campaign order), then failures by FMEA severity S (highest
/// first), then everything by lowest safety score. Ties keep campaign order.
pub fn worst_first(results: &Results) -> Vec<&CaseResult> {
    let mut cases: Vec<&CaseResult> = results.cases.iter().collect();
    cases.sort_by(|a, b| compare_worst(a, b));
    cases
}

fn compare_worst(a: &CaseResult, b: &CaseResult) -> Ordering {
    let rank = verdict_rank(a.verdict).cmp(&verdict_rank(b.verdict));
    if rank != Ordering::Equal || verdict_rank(a.verdict) == 0 {
        return rank;
    }
    let severity = |c: &CaseResult| c.assessment.as_ref().map_or(0, |x| x.fmea.s);
    let score = |c: &CaseResult| {
        c.assessment
            .as_ref()
            .map_or(f64::INFINITY, |x| x.safety_score)
    };
    let by_severity = if a.verdict == Verdict::Fail {
        severity(b).cmp(&severity(a))
    } else {
        Ordering::Equal
    };
    by_severity.then(score(a).total_cmp(&score(b)))
}

/// Frames in order of first appearance.
pub fn frames(results: &Results) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for c in &results.cases {
        if !out.contains(&c.frame.as_str()) {
            out.push(&c.frame);
        }
    }
    out
}
