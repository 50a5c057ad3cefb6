//! Campaign summary: verdict counts, frames, and the cases ordered worst first.

use crate::results::CaseResult;
use crate::results::Verdict;
use crate::results::stream::ResultsStream;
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

/// The `k` worst cases in worst-first order: errors (campaign order), then failures by FMEA
/// severity S (highest first), then everything by lowest safety score. Ties keep campaign
/// order. One pass, holding at most `k` cases (a heap of the `k` worst so far).
pub fn worst_first(results: &ResultsStream, k: usize) -> Vec<CaseResult> {
    let mut heap = std::collections::BinaryHeap::new();
    for (i, c) in results.cases().enumerate() {
        heap.push(Ranked(c, i));
        if heap.len() > k {
            heap.pop();
        }
    }
    heap.into_sorted_vec().into_iter().map(|r| r.0).collect()
}

/// A case and its position: ordered worst first, ties by position.
struct Ranked(CaseResult, usize);

impl Ord for Ranked {
    fn cmp(&self, other: &Ranked) -> Ordering {
        compare_worst(&self.0, &other.0).then(self.1.cmp(&other.1))
    }
}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Ranked) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Ranked {
    fn eq(&self, other: &Ranked) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Ranked {}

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
pub fn frames(results: &ResultsStream) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for c in results.cases() {
        if !out.contains(&c.frame) {
            out.push(c.frame);
        }
    }
    out
}
