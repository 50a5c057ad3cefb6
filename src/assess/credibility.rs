//! Credibility of a simulation against real flight (paper Eq. 7, Table V).
//!
//! For a performance metric p (the paper uses the mean and the standard deviation of the
//! trajectory-tracking error), the error between simulation and real flight is e_p and the
//! tolerated error is ε_p = K_p·|p_real|. The credibility
//!
//! ```text
//! η_p = K_e·ε_p / sqrt(K_e²·ε_p² + e_p²)  ∈ (0, 1]
//! ```
//!
//! is 1 for a perfect match and 1/√2 when the error equals K_e·ε_p; a metric passes at
//! η_p ≥ 60 %. The module is split so that a comparison of two logs only has to supply the
//! metric values: [`TrackingErrorStats`] summarises a tracking-error series and
//! [`compare_metric`] scores one metric of a simulated run against the real one.

use serde::Serialize;

/// The paper's pass mark: η_p ≥ 0.60.
pub const PASS_THRESHOLD: f64 = 0.60;
/// Mapping coefficient K_e (not printed in the paper; 0.74 reproduces Table V). Defined with the
/// campaign setting it defaults.
pub use crate::campaign::model::DEFAULT_MAPPING_COEFFICIENT;

/// An input outside the domain of Eq. 7.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value}: expected {expected}")]
pub struct CredibilityError {
    pub name: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

fn require(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<f64, CredibilityError> {
    if ok {
        Ok(value)
    } else {
        Err(CredibilityError {
            name,
            value,
            expected,
        })
    }
}

/// Error threshold ε_p = K_p·|p| from the real system's value p of the metric.
pub fn error_threshold(real_value: f64, kp: f64) -> Result<f64, CredibilityError> {
    require(
        "real value",
        real_value,
        real_value.is_finite(),
        "a finite number",
    )?;
    require("K_p", kp, kp.is_finite() && kp > 0.0, "a finite factor > 0")?;
    let eps = kp * real_value.abs();
    require(
        "error threshold K_p·|p|",
        eps,
        eps > 0.0,
        "> 0 (a real value of 0 leaves no tolerance)",
    )
}

/// Credibility η_p of an error `error` against the threshold `threshold` (Eq. 7). The sign
/// of the error does not matter.
pub fn credibility(
    error: f64,
    threshold: f64,
    mapping_coefficient: f64,
) -> Result<f64, CredibilityError> {
    require("error", error, error.is_finite(), "a finite number")?;
    require(
        "threshold",
        threshold,
        threshold.is_finite() && threshold > 0.0,
        "a finite threshold > 0",
    )?;
    let ke = mapping_coefficient;
    require(
        "mapping coefficient K_e",
        ke,
        ke.is_finite() && ke > 0.0,
        "a finite coefficient > 0",
    )?;
    let tolerated = ke * threshold;
    Ok(tolerated / (tolerated * tolerated + error * error).sqrt())
}

/// The credibility of one metric and its verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CredibilityResult {
    /// η_p in (0, 1].
    pub credibility: f64,
    /// η_p ≥ [`PASS_THRESHOLD`].
    pub passed: bool,
    /// e_p used.
    pub error: f64,
    /// ε_p used.
    pub threshold: f64,
    /// K_e used.
    pub mapping_coefficient: f64,
}

/// Scores an error against a threshold and applies the pass mark.
pub fn assess(
    error: f64,
    threshold: f64,
    mapping_coefficient: f64,
) -> Result<CredibilityResult, CredibilityError> {
    let eta = credibility(error, threshold, mapping_coefficient)?;
    Ok(CredibilityResult {
        credibility: eta,
        passed: eta >= PASS_THRESHOLD,
        error,
        threshold,
        mapping_coefficient,
    })
}

/// Scores a metric measured on a simulated run against the same metric of the real flight:
/// e_p = p_sim − p_real, ε_p = K_p·|p_real|.
pub fn compare_metric(
    sim_value: f64,
    real_value: f64,
    kp: f64,
    mapping_coefficient: f64,
) -> Result<CredibilityResult, CredibilityError> {
    require(
        "simulated value",
        sim_value,
        sim_value.is_finite(),
        "a finite number",
    )?;
    let threshold = error_threshold(real_value, kp)?;
    assess(sim_value - real_value, threshold, mapping_coefficient)
}

/// Mean and (population) standard deviation of a tracking-error series: the two metrics the
/// paper compares between simulation and real flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingErrorStats {
    pub mean: f64,
    pub std_dev: f64,
}

impl TrackingErrorStats {
    /// Statistics of `errors`; `None` for an empty series or one with a non-finite value.
    pub fn of(errors: &[f64]) -> Option<TrackingErrorStats> {
        if errors.is_empty() || errors.iter().any(|e| !e.is_finite()) {
            return None;
        }
        let n = errors.len() as f64;
        let mean = errors.iter().sum::<f64>() / n;
        let var = errors.iter().map(|e| (e - mean) * (e - mean)).sum::<f64>() / n;
        Some(TrackingErrorStats {
            mean,
            std_dev: var.sqrt(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perfect_match_is_fully_credible() {
        assert_eq!(credibility(0.0, 0.6, 0.74).unwrap(), 1.0);
    }

    #[test]
    fn an_error_equal_to_the_tolerance_gives_one_over_root_two() {
        let eta = credibility(0.74 * 0.6, 0.6, 0.74).unwrap();
        assert!((eta - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    }

    #[test]
    fn a_zero_real_value_leaves_no_tolerance_and_is_rejected() {
        assert!(error_threshold(0.0, 0.1).is_err());
        assert!(credibility(0.1, 0.0, 0.74).is_err());
    }

    #[test]
    fn tracking_error_stats_are_mean_and_population_deviation() {
        let s = TrackingErrorStats::of(&[1.0, 3.0]).unwrap();
        assert_eq!((s.mean, s.std_dev), (2.0, 1.0));
        assert!(TrackingErrorStats::of(&[]).is_none());
    }
}
