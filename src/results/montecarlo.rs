//! The Monte Carlo record of one case family (`monte_carlo` in results.json).

use super::MtbfRow;
use serde::{Deserialize, Serialize};

/// A confidence interval for a proportion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

/// One histogram: `bins` equal-width bins over [lo, hi]; the last bin includes hi.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<u64>,
}

/// Summary of a sample: min / median / p95 / max / mean and a histogram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    pub n: usize,
    pub min: f64,
    /// Middle value (mean of the two middle values for an even count).
    pub median: f64,
    /// Nearest-rank 95th percentile: the ⌈0.95·n⌉-th smallest value.
    pub p95: f64,
    pub max: f64,
    pub mean: f64,
    pub histogram: Histogram,
}

/// `FAMILY-sSEED` for each seed of the family: the ids a `seeds:` family's members get.
pub fn seed_ids(f: &FamilyResult) -> Vec<String> {
    f.seeds
        .iter()
        .map(|s| format!("{}-s{s}", f.family))
        .collect()
}

/// The families as read from a results file, each with its members' ids: a `seeds:`
/// family's are left out of the file ([`seed_ids`] gives them back).
pub fn with_seed_ids(families: Vec<FamilyResult>) -> Vec<FamilyResult> {
    families
        .into_iter()
        .map(|mut f| {
            if f.case_ids.is_empty() {
                f.case_ids = seed_ids(&f);
            }
            f
        })
        .collect()
}

/// Monte Carlo aggregate of one case family.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FamilyResult {
    /// Family name: the first case's id without its `-s<seed>` suffix.
    pub family: String,
    /// Content hash of the family (the case hash with the seed set to 0).
    pub family_hash: String,
    pub frame: String,
    pub faults: Vec<String>,
    /// The members' case ids, in the order of `seeds`. results.json leaves them out when they
    /// are [`seed_ids`] (absent = those).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub case_ids: Vec<String>,
    pub seeds: Vec<u64>,
    /// Cases with an assessment (errored cases are counted in `errors`, not in the rate).
    pub flights: u64,
    pub errors: u64,
    pub crashes: u64,
    /// Measured crash rate crashes / flights.
    pub crash_rate: f64,
    pub confidence: f64,
    /// Wilson score interval of the crash rate at `confidence`.
    pub crash_rate_interval: Interval,
    pub safety_score: Option<Distribution>,
    /// FallVel (m/s) of the flights that fell.
    pub fall_vel_mps: Option<Distribution>,
    /// Penalty factor k of the failure mode (first fault's; 0 without fault).
    pub penalty_k: f64,
    /// P_crash as measured (= crash rate), its Wilson upper bound, and Eq. 5 at the mean score.
    pub p_crash_measured: f64,
    pub p_crash_measured_upper: f64,
    pub p_crash_eq5_mean_score: Option<f64>,
    /// Eq. 6 least MTBF per district × mitigation, from the measured rate, its upper bound and Eq. 5.
    pub mtbf_required_h_measured: Vec<MtbfRow>,
    pub mtbf_required_h_measured_upper: Vec<MtbfRow>,
    pub mtbf_required_h_eq5: Vec<MtbfRow>,
    /// The `max_crash_rate_upper` gate, if set: the bound and whether the interval's upper end met it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_crash_rate_upper: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gate_passed: Option<bool>,
    /// Set in a shard's results: the shard holds only some of the family's seeds, so the gate
    /// is recorded but not decided (`gate_passed` absent); `merge` decides it over every seed.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub gate_deferred: bool,
}
