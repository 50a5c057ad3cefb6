//! Crash probability (paper Eq. 5) and the equivalent level of safety (ELOS, Eq. 6, Table VI).
//!
//! A failure mode with profust score S and penalty factor k ends in a ground impact with
//! probability P_crash. An impact kills someone with probability A_exp·ρ·P_pen·(1 − P_mit), so a
//! component failing once per t_mtbf hours causes P_elos = P_crash·A_exp·ρ·P_pen·(1 − P_mit) /
//! t_mtbf fatalities per flight hour. The factor P_crash is not written in Eq. 6, but the paper's
//! Table VI is only reproduced with it (`shared/spec/safety-math.md` §2). Keeping P_elos at or
//! below the target P_clos requires t_mtbf ≥ P_crash·A_exp·ρ·P_pen·(1 − P_mit) / P_clos.

use crate::basics::math;
use crate::results::MtbfRow;
use serde::Serialize;

/// The paper's adjustment coefficient η (not printed in the paper; 5 reproduces its values).
pub const DEFAULT_ETA: f64 = 5.0;
/// Exposed area of the vehicle on impact A_exp (m²).
pub const DEFAULT_EXPOSED_AREA_M2: f64 = 0.64;
/// Probability that the impact penetrates shelter P_pen.
pub const DEFAULT_PENETRATION: f64 = 0.05;
/// Target level of safety P_clos (fatalities per flight hour).
pub const DEFAULT_TARGET_PER_H: f64 = 1e-7;
/// Population densities of the paper's Changsha districts (people/m²), Table VI rows.
pub const PAPER_DENSITIES_PER_M2: [f64; 5] = [2753e-6, 11299e-6, 15286e-6, 918e-6, 4385e-6];
/// Mitigation probabilities P_mit of Table VI columns.
pub const PAPER_MITIGATIONS: [f64; 3] = [0.8, 0.6, 0.4];

/// An input outside the domain of Eqs. 5–6.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value}: expected {expected}")]
pub struct ElosError {
    pub name: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ElosError> {
    if ok {
        Ok(())
    } else {
        Err(ElosError {
            name,
            value,
            expected,
        })
    }
}

/// P_crash = 1 / (1 + exp(−η·k) + 100·S^(2/(1−k))) (Eq. 5, with (1/S)^(2/(k−1)) rewritten as
/// S^(2/(1−k)) so that S = 0 gives its limit 1/(1 + exp(−η·k)) without dividing by zero).
pub fn crash_probability(safety_score: f64, penalty: f64, eta: f64) -> Result<f64, ElosError> {
    check(
        "safety score S",
        safety_score,
        (0.0..=1.0).contains(&safety_score),
        "a number in [0, 1]",
    )?;
    check(
        "penalty factor k",
        penalty,
        (0.0..1.0).contains(&penalty),
        "a number in [0, 1)",
    )?;
    check(
        "adjustment coefficient eta",
        eta,
        eta.is_finite() && eta >= 0.0,
        "a finite number ≥ 0",
    )?;
    let score_term = 100.0 * math::powf(safety_score, 2.0 / (1.0 - penalty));
    Ok(1.0 / (1.0 + math::exp(-eta * penalty) + score_term))
}

/// Ground-risk parameters of Eq. 6 other than the district (density) and mitigation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GroundRisk {
    /// Exposed area A_exp (m²).
    pub exposed_area_m2: f64,
    /// Penetration probability P_pen.
    pub penetration: f64,
    /// Target level of safety P_clos (fatalities per flight hour).
    pub target_per_h: f64,
}

impl Default for GroundRisk {
    fn default() -> Self {
        GroundRisk {
            exposed_area_m2: DEFAULT_EXPOSED_AREA_M2,
            penetration: DEFAULT_PENETRATION,
            target_per_h: DEFAULT_TARGET_PER_H,
        }
    }
}

impl GroundRisk {
    /// Checks every parameter's domain.
    pub fn validate(&self) -> Result<(), ElosError> {
        let a = self.exposed_area_m2;
        check(
            "exposed area",
            a,
            a.is_finite() && a > 0.0,
            "a finite area > 0 m²",
        )?;
        let p = self.penetration;
        check(
            "penetration probability",
            p,
            (0.0..=1.0).contains(&p),
            "a number in [0, 1]",
        )?;
        let t = self.target_per_h;
        check(
            "target level of safety",
            t,
            t.is_finite() && t > 0.0,
            "a finite rate > 0 per hour",
        )
    }

    /// Fatalities per failure: P_crash·A_exp·ρ·P_pen·(1 − P_mit).
    fn fatalities_per_failure(&self, p_crash: f64, density_per_m2: f64, mitigation: f64) -> f64 {
        p_crash * self.exposed_area_m2 * density_per_m2 * self.penetration * (1.0 - mitigation)
    }
}

fn check_district(density_per_m2: f64, mitigation: f64) -> Result<(), ElosError> {
    check(
        "population density",
        density_per_m2,
        density_per_m2.is_finite() && density_per_m2 > 0.0,
        "a finite density > 0 people/m²",
    )?;
    check(
        "mitigation probability",
        mitigation,
        (0.0..1.0).contains(&mitigation),
        "a number in [0, 1)",
    )
}

/// Least MTBF (hours) that keeps P_elos ≤ P_clos for one district and mitigation.
pub fn required_mtbf_h(
    p_crash: f64,
    density_per_m2: f64,
    mitigation: f64,
    risk: &GroundRisk,
) -> Result<f64, ElosError> {
    check_district(density_per_m2, mitigation)?;
    risk.validate()?;
    Ok(risk.fatalities_per_failure(p_crash, density_per_m2, mitigation) / risk.target_per_h)
}

/// Achieved P_elos (fatalities per flight hour) of a component with the given MTBF (hours).
pub fn elos_per_h(
    p_crash: f64,
    density_per_m2: f64,
    mitigation: f64,
    mtbf_h: f64,
    risk: &GroundRisk,
) -> Result<f64, ElosError> {
    check_district(density_per_m2, mitigation)?;
    risk.validate()?;
    check(
        "MTBF",
        mtbf_h,
        mtbf_h.is_finite() && mtbf_h > 0.0,
        "a finite number of hours > 0",
    )?;
    Ok(risk.fatalities_per_failure(p_crash, density_per_m2, mitigation) / mtbf_h)
}

/// One district × mitigation cell of the ELOS table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MtbfCell {
    /// Population density ρ (people/m²).
    pub density: f64,
    /// Mitigation probability P_mit.
    pub mitigation: f64,
    /// Required MTBF (hours).
    pub hours: f64,
    /// Achieved P_elos (per flight hour), when an MTBF was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_elos: Option<f64>,
    /// Whether P_elos ≤ P_clos, when an MTBF was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub passed: Option<bool>,
}

impl MtbfCell {
    /// The cell as a results row, named by its district.
    pub fn row(&self, district: &str) -> MtbfRow {
        MtbfRow {
            district: district.to_string(),
            density_per_m2: self.density,
            mitigation: self.mitigation,
            hours: self.hours,
            p_elos: self.p_elos,
            passed: self.passed,
        }
    }
}

/// The ELOS assessment of one failure mode over several districts and mitigations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElosReport {
    pub p_crash: f64,
    /// Cells in density-major order (all mitigations of the first density first).
    pub mtbf_required_h: Vec<MtbfCell>,
    /// The MTBF that was assessed (hours), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mtbf_h: Option<f64>,
    /// Whether every cell passed, when an MTBF was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub passed: Option<bool>,
}

/// Inputs of [`elos_report`].
#[derive(Debug, Clone, PartialEq)]
pub struct ElosQuery {
    pub safety_score: f64,
    pub penalty: f64,
    pub eta: f64,
    pub densities_per_m2: Vec<f64>,
    pub mitigations: Vec<f64>,
    pub risk: GroundRisk,
    pub mtbf_h: Option<f64>,
}

/// Required MTBF for every density × mitigation, and P_elos/pass-fail when an MTBF is known.
pub fn elos_report(q: &ElosQuery) -> Result<ElosReport, ElosError> {
    let p_crash = crash_probability(q.safety_score, q.penalty, q.eta)?;
    let mut cells = Vec::with_capacity(q.densities_per_m2.len() * q.mitigations.len());
    for &density in &q.densities_per_m2 {
        for &mitigation in &q.mitigations {
            let hours = required_mtbf_h(p_crash, density, mitigation, &q.risk)?;
            let p_elos = q
                .mtbf_h
                .map(|t| elos_per_h(p_crash, density, mitigation, t, &q.risk))
                .transpose()?;
            cells.push(MtbfCell {
                density,
                mitigation,
                hours,
                p_elos,
                passed: p_elos.map(|p| p <= q.risk.target_per_h),
            });
        }
    }
    let passed = q
        .mtbf_h
        .map(|_| cells.iter().all(|c| c.passed == Some(true)));
    Ok(ElosReport {
        p_crash,
        mtbf_required_h: cells,
        mtbf_h: q.mtbf_h,
        passed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_score_gives_the_limit_without_dividing_by_zero() {
        let p = crash_probability(0.0, 0.6, 5.0).unwrap();
        assert_eq!(p, 1.0 / (1.0 + math::exp(-3.0f64)));
    }

    #[test]
    fn a_perfect_score_still_leaves_a_small_crash_probability() {
        let p = crash_probability(1.0, 0.6, 5.0).unwrap();
        assert!(p > 0.0 && p < 0.01, "{p}");
    }

    #[test]
    fn out_of_domain_inputs_are_rejected() {
        assert!(crash_probability(1.5, 0.6, 5.0).is_err());
        assert!(crash_probability(0.5, 1.0, 5.0).is_err());
        assert!(crash_probability(f64::NAN, 0.6, 5.0).is_err());
        let risk = GroundRisk::default();
        assert!(required_mtbf_h(0.9, 0.0, 0.8, &risk).is_err());
        assert!(required_mtbf_h(0.9, 1e-3, 1.0, &risk).is_err());
        assert!(elos_per_h(0.9, 1e-3, 0.8, 0.0, &risk).is_err());
    }
}

pub use crate::basics::num::hours_text;

#[cfg(test)]
mod hours_text_tests {
    use super::hours_text;

    #[test]
    fn small_hours_keep_three_significant_digits_and_are_never_zero() {
        assert_eq!(hours_text(1_234_567.4), "1234567");
        assert_eq!(hours_text(1234.4), "1234");
        assert_eq!(hours_text(123.45), "123");
        assert_eq!(hours_text(12.345), "12.3");
        assert_eq!(hours_text(0.4567), "0.457");
        assert_eq!(hours_text(0.004567), "0.00457");
        assert_eq!(hours_text(0.0000456), "4.56e-5");
        assert_eq!(hours_text(0.0), "0");
    }
}
