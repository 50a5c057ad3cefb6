//! The record of a safety-margin search (`search:`): every flight and the threshold found.

use super::Verdict;
use crate::campaign::HoverLimits;
use serde::{Deserialize, Serialize};

/// One flight of a search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchFlight {
    pub value: f64,
    /// Did the criterion hold? `None` when the flight errored.
    pub holds: Option<bool>,
    pub is_fall: Option<bool>,
    pub safety_score: Option<f64>,
    pub verdict: Verdict,
    pub case_hash: String,
    /// What the `hover` criterion measured after settling (only for that criterion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hover: Option<HoverCheck>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The largest errors a flight showed after the settling time, against the `hover` limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoverCheck {
    pub max_hold_error_m: f64,
    pub max_yaw_rate_radps: f64,
    pub max_heading_error_deg: f64,
}

impl HoverCheck {
    /// Whether every measured error is within its limit.
    pub fn within(&self, l: &HoverLimits) -> bool {
        self.max_hold_error_m <= l.max_hold_error_m
            && self.max_yaw_rate_radps <= l.max_yaw_rate_radps
            && self.max_heading_error_deg <= l.max_heading_error_deg
    }
}

/// Result of one search on one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchResult {
    pub name: String,
    pub frame: String,
    pub fault: String,
    pub fault_kind: String,
    pub parameter: String,
    pub criterion: String,
    pub range: [f64; 2],
    pub tolerance: f64,
    /// `found`, `not_bracketed`, `max_flights` (bracket still wider than the tolerance) or `error`.
    pub status: String,
    /// Last value at which the criterion held (safe side of the final bracket).
    pub threshold: Option<f64>,
    /// The value at which it broke, nearest the threshold.
    pub threshold_breaks: Option<f64>,
    /// Final bracket [lo, hi].
    pub bracket: [f64; 2],
    /// Which end of the range is safe (`lo` or `hi`), once bracketed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safe_end: Option<String>,
    pub flights: u32,
    /// Every flight in the order flown.
    pub log: Vec<SearchFlight>,
    pub message: String,
}
