//! The comparison of two results files as data ([`crate::compare`] computes it): what the
//! regression section of report.html renders.

use super::{SafetyLevel, Verdict};
use serde::Serialize;

/// How one case changed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseChange {
    pub id: String,
    /// `regression`, `improvement`, `changed` (neither better nor worse), `added`, `removed`.
    pub change: &'static str,
    pub baseline_verdict: Option<Verdict>,
    pub new_verdict: Option<Verdict>,
    pub baseline_level: Option<SafetyLevel>,
    pub new_level: Option<SafetyLevel>,
    pub baseline_score: Option<f64>,
    pub new_score: Option<f64>,
    pub baseline_fall: Option<bool>,
    pub new_fall: Option<bool>,
    /// Whether the case's content hash differs (the case definition changed).
    pub case_changed: bool,
    /// What changed, in words.
    pub reasons: Vec<String>,
}

/// The comparison of two results files.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub baseline: String,
    pub new: String,
    pub score_tolerance: f64,
    pub unchanged: usize,
    pub regressions: usize,
    pub improvements: usize,
    pub changes: Vec<CaseChange>,
}
