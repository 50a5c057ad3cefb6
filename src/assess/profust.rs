//! Profust failure-safety assessment of one flight (paper Section III-B, Eqs. 2–4).
//!
//! This is the reference computation of RflySim's `MavProfustSafty.py`, reproduced **bit for
//! bit**: every operation is evaluated in the reference's order with the reference's rounding
//! (`shared/spec/profust.md` is the contract; section numbers below point into it). The
//! reference's quirks are kept on purpose (unnormalised weights, the crash-score fallback for
//! large errors without a crash, the one-step lag of the state transfer, sub-sampling...), so
//! that scores can be put beside RflySim's published ones. Inputs on which the reference raises
//! or never returns give a [`ProfustError`] instead.
//!
//! Bit-exactness depends on three C-library functions: `pow` (never replaced by `x*x` or
//! `sqrt`, see [`c_pow`]), `exp` and `log`, as provided by glibc ≥ 2.28 on x86-64.

pub use crate::basics::num::round_np;
pub use crate::campaign::SafetyLevel;
use serde::{Deserialize, Serialize};
use std::hint::black_box;
use std::ops::Range;

/// The kind of a profust indicator; it selects the error definition and the error standard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// Angular rate (rad/s): the error is the absolute first difference of pair means.
    Ang,
    /// Velocity (m/s): the error is the squared deviation from the commanded value, (m/s)².
    Vel,
    /// Position (m): the error is the squared deviation from the commanded value, m².
    Pos,
}

impl Quantity {
    /// The reference's spelling in `EvalName`.
    pub fn as_str(self) -> &'static str {
        match self {
            Quantity::Ang => "ang",
            Quantity::Vel => "vel",
            Quantity::Pos => "pos",
        }
    }

    /// Error intervals `[e_lo, e_hi)` of the states Normal, Slight, Serious, Hazard (§2.2).
    fn error_standard(self) -> [[f64; 2]; 4] {
        match self {
            Quantity::Ang => [
                [0.0, 0.0175],
                [0.0175, 0.035],
                [0.035, 0.0525],
                [0.0525, 0.07],
            ],
            Quantity::Vel => [[0.0, 0.015], [0.015, 0.04], [0.04, 0.16], [0.16, 0.5]],
            Quantity::Pos => [[0.0, 0.0009], [0.0009, 0.09], [0.09, 0.36], [0.36, 1.0]],
        }
    }
}

/// One evaluated signal: a column of a sample array compared against its standard.
#[derive(Debug, Clone, PartialEq)]
pub struct Indicator {
    pub quantity: Quantity,
    /// Column of `samples` evaluated (0, 1 or 2; the platform uses 1, East).
    pub axis: usize,
    /// Weight of this indicator in the final score and level (not normalised).
    pub weight: f64,
    /// Commanded value for `Vel`/`Pos` (m/s or m); ignored for `Ang`.
    pub target: f64,
    /// Samples, one row per recorded step (row 0 is the platform's artificial zero row).
    pub samples: Vec<[f64; 3]>,
}

/// Everything the reference's `SaftyAssessment` receives, in typed form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "wire::Input", into = "wire::Input")]
pub struct ProfustInput {
    /// Samples per second (`DataFreq`); the sampling step is round_half_even(rate_hz / 10).
    pub rate_hz: f64,
    /// First sample of the evaluated slice (Python slice semantics, may be negative).
    pub start: i64,
    /// End of the evaluated slice, exclusive (Python slice semantics).
    pub end: i64,
    /// Index of the fall; > 0 means the flight ended in a crash.
    pub fall_index: i64,
    /// Kinetic energy at impact (J), 0 without a fall.
    pub fall_energy_j: f64,
    pub indicators: Vec<Indicator>,
}

/// The reference's outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfustOutput {
    /// Final failure-safety score, rounded to 3 decimals numpy-style (`ProfustSaftyScoreUAV`).
    pub score: f64,
    /// Final level (`ProfustSaftyLevelUAV`).
    pub level: SafetyLevel,
    /// Per-indicator weighted score S_i, unrounded (`ProfustSaftyScoreGroup`).
    pub indicator_scores: Vec<f64>,
    /// Energy-based crash score C (the minimum over indicators, which are all equal).
    pub crash_score: f64,
    /// Per-indicator level distribution, each row normalised to sum 1 (`EvalMatrix`).
    pub level_distribution: Vec<[f64; 5]>,
    /// Per-indicator transferred health series h (`RealTimeProfustSaftyScore`).
    pub realtime: Vec<Vec<f64>>,
}

/// Inputs on which the reference raises an exception or never returns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfustError {
    #[error(
        "no indicators: at least one indicator is needed (the reference fails on an empty list)"
    )]
    NoIndicators,
    #[error(
        "rate_hz = {rate_hz}: the sampling step round(rate_hz / 10) must be a finite integer ≥ 1, \
         i.e. rate_hz must be above 5 Hz (the reference never terminates at step 0 and fails for negative or infinite rates)"
    )]
    RateTooLow { rate_hz: f64 },
    #[error(
        "fall energy_j = {energy_j}: expected a non-negative number of joules (the reference fails on negative energies)"
    )]
    InvalidEnergy { energy_j: f64 },
    #[error("indicators[{indicator}]: axis {axis} is out of range: expected 0, 1 or 2")]
    AxisOutOfRange { indicator: usize, axis: usize },
    #[error(
        "indicators[{indicator}]: the slice [{start}:{end}] of {samples} samples holds {len}; \
         at least 3 are needed (the reference raises IndexError on an empty error series)"
    )]
    ShortSlice {
        indicator: usize,
        start: i64,
        end: i64,
        samples: usize,
        len: usize,
    },
}

// ---------------------------------------------------------------------------------------------
// Numeric primitives with the reference's exact semantics.

/// C library `pow(x, y)`. The exponent goes through `black_box` so the compiler cannot rewrite
/// `pow(x, 2.0)` as `x*x` or `pow(x, 0.5)` as `sqrt(x)`: glibc's `pow` differs from both by one
/// ulp on about 0.08 % of inputs, and the reference uses `pow`.
///
/// Deliberately the C library (not `basics::math`): the public golden cases were computed with
/// glibc's `pow`, `exp` and `log` and are matched bit for bit; the pure-Rust libm differs from
/// them on 21 of the 35 cases (S69's score 0.703 for 0.702). The one CPU-dependent path left
/// (docs/performance.md, "Portable results").
#[allow(clippy::disallowed_methods)]
pub fn c_pow(x: f64, y: f64) -> f64 {
    x.powf(black_box(y))
}

/// Python's `round(x, 3)` for a float: the double nearest to the exact decimal value of `x`
/// rounded to 3 places, ties to even. Rust's `{:.3}` formats the exact binary value with
/// correct half-to-even rounding, so formatting and parsing back is exact.
pub fn round_py3(x: f64) -> f64 {
    // Formatting any f64 (including NaN and ±inf) yields text that `parse` accepts.
    format!("{x:.3}").parse().unwrap_or(f64::NAN)
}

/// The sampling step `Num = round_half_even(rate_hz / 10)`, which must be ≥ 1.
pub fn sampling_step(rate_hz: f64) -> Result<u64, ProfustError> {
    let step = (rate_hz / 10.0).round_ties_even();
    if step.is_finite() && step >= 1.0 {
        // `as` saturates; a step beyond u64 visits only the last point either way.
        Ok(step as u64)
    } else {
        Err(ProfustError::RateTooLow { rate_hz })
    }
}

/// Checks a fall energy: non-negative and not NaN (+inf is accepted and gives C = 0).
pub fn check_fall_energy(energy_j: f64) -> Result<(), ProfustError> {
    if energy_j >= 0.0 {
        Ok(())
    } else {
        Err(ProfustError::InvalidEnergy { energy_j })
    }
}

/// Checks an indicator column index against the 3 columns of a sample row.
pub fn check_axis(indicator: usize, axis: usize) -> Result<(), ProfustError> {
    if axis < 3 {
        Ok(())
    } else {
        Err(ProfustError::AxisOutOfRange { indicator, axis })
    }
}

// ---------------------------------------------------------------------------------------------
// Crash score (§3.5).

const ALPHA_OVER_BETA: f64 = 1e6 / 100.0;
const BETA: f64 = 100.0;
/// 1 / (4 P_s) with P_s = 0.1, exactly 2.5.
const ENERGY_EXPONENT: f64 = 2.5;
const R1: f64 = 1e-8;
/// The reference's constant-folded `5 * 1e-6`, which is 4.9999999999999996e-06, not `5e-6`.
pub const CRASH_K: f64 = 5.0 * 1e-6;

/// Crash score C of an impact with kinetic energy `energy_j` (J): 0.1 for no energy, falling to
/// 0 above ≈116.65 J, rounded Python-style to 3 decimals.
///
/// A positive energy so small that (β/E)^2.5 overflows gives 0.1 (numpy float semantics, as in
/// the platform, where the energy is a numpy float64).
#[allow(clippy::disallowed_methods)] // the reference's C library `exp`: see `c_pow`
pub fn crash_score(energy_j: f64) -> Result<f64, ProfustError> {
    check_fall_energy(energy_j)?;
    if energy_j == 0.0 {
        return Ok(0.1);
    }
    let y = ALPHA_OVER_BETA * c_pow(BETA / energy_j, ENERGY_EXPONENT);
    let p = 1.0 / (1.0 + c_pow(y, 0.5));
    let x = (p / R1) * CRASH_K;
    let r = (x.exp() - 1.0) / (x.exp() + 1.0);
    Ok(round_py3(0.1 - r / 10.0))
}

/// Fall energy as the platform computes it from the largest recorded velocity component
/// (`AutoMavCtrl`, §6): FallVel = round_np(max, 2), E = round_np(0.5·1.515·FallVel², 2) (J).
pub fn platform_fall_energy_j(max_velocity_component_mps: f64) -> f64 {
    let fall_vel = round_np(max_velocity_component_mps, 2);
    round_np((0.5 * 1.515) * c_pow(fall_vel, 2.0), 2)
}

// ---------------------------------------------------------------------------------------------
// Decay model (§2.5, §3.6).

/// Score intervals `[s_lo, s_hi]` of the states Normal, Slight, Serious, Hazard (§2.1).
const SCORE_RANK: [[f64; 2]; 4] = [[0.9, 0.999], [0.7, 0.9], [0.4, 0.7], [0.1, 0.4]];

/// Parameters of the exponential decay s(e) = exp(−A (e + K)) of one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecayModel {
    /// Lower error bound (inclusive).
    pub e_lo: f64,
    /// Upper error bound (exclusive).
    pub e_hi: f64,
    pub k: f64,
    pub a: f64,
}

/// The four decay models (Normal, Slight, Serious, Hazard) of a quantity, derived in the
/// reference's evaluation order with the C library `log`.
#[allow(clippy::disallowed_methods)] // the reference's C library `log`: see `c_pow`
pub fn decay_models(quantity: Quantity) -> [DecayModel; 4] {
    let standard = quantity.error_standard();
    std::array::from_fn(|b| {
        let [e_lo, e_hi] = standard[b];
        let [s_lo, s_hi] = SCORE_RANK[b];
        // black_box: evaluate with the run-time C library, never a compile-time fold.
        let (ln_lo, ln_hi) = (black_box(s_lo).ln(), black_box(s_hi).ln());
        let k = (e_lo * ln_lo - e_hi * ln_hi) / (ln_hi - ln_lo);
        let a = -ln_hi / (e_lo + k);
        DecayModel { e_lo, e_hi, k, a }
    })
}

/// Decay score of one error value: the first state whose `[e_lo, e_hi)` holds `e`, else the
/// crash score (also for NaN, and even without a crash: the reference's fallback).
#[allow(clippy::disallowed_methods)] // the reference's C library `exp`: see `c_pow`
fn decay_score(models: &[DecayModel; 4], e: f64, crash: f64) -> f64 {
    models
        .iter()
        .find(|m| m.e_lo <= e && e < m.e_hi)
        .map_or(crash, |m| ((-m.a) * (e + m.k)).exp())
}

// ---------------------------------------------------------------------------------------------
// Per-indicator processing (§3).

/// Python's `seq[start:stop]` bounds for a sequence of `len` elements.
pub fn python_slice(len: usize, start: i64, stop: i64) -> Range<usize> {
    let n = len as i128;
    let bound = |i: i64| {
        let i = i128::from(i);
        let i = if i < 0 { (i + n).max(0) } else { i.min(n) };
        // 0 ≤ i ≤ len, so it fits.
        i as usize
    };
    let (a, b) = (bound(start), bound(stop));
    a..b.max(a)
}

/// Means of consecutive sample pairs; a trailing single sample is its own mean (§3.3).
fn pair_means(x: &[f64]) -> Vec<f64> {
    x.chunks(2)
        .map(|g| match g {
            [a, b] => (a + b) / 2.0,
            [a] => *a,
            _ => f64::NAN,
        })
        .collect()
}

/// Error series of an indicator (§3.4): group 0 only enters Ang's first difference.
fn error_series(quantity: Quantity, means: &[f64], target: f64) -> Vec<f64> {
    match quantity {
        Quantity::Ang => means.windows(2).map(|w| (w[1] - w[0]).abs()).collect(),
        Quantity::Vel | Quantity::Pos => {
            means[1..].iter().map(|m| c_pow(m - target, 2.0)).collect()
        }
    }
}

/// Indices of the error series that are scored: 0, step, 2·step, … while another full step
/// fits, then the last one (§3.6). `m ≥ 1`.
fn visited(m: usize, step: u64) -> impl Iterator<Item = usize> {
    let step = usize::try_from(step).unwrap_or(usize::MAX);
    let regular = std::iter::successors(Some(0usize), move |k| k.checked_add(step))
        .take_while(move |k| k.checked_add(step).is_some_and(|next| next < m));
    regular.chain(std::iter::once(m - 1))
}

/// State transfer of memberships into health values (§3.6): not cumulative, and an
/// improvement shows the previous membership.
fn transfer(memberships: &[f64]) -> Vec<f64> {
    let mut h = Vec::with_capacity(memberships.len());
    if let Some(&first) = memberships.first() {
        h.push(first);
    }
    for w in memberships.windows(2) {
        let (prev, cur) = (w[0], w[1]);
        h.push(if cur <= prev {
            prev * (1.0 - (prev - cur))
        } else {
            prev
        });
    }
    h
}

/// Result of one indicator.
struct IndicatorResult {
    score: f64,
    distribution: [f64; 5],
    health: Vec<f64>,
}

fn assess_indicator(
    index: usize,
    ind: &Indicator,
    input: &ProfustInput,
    step: u64,
    crash: f64,
) -> Result<IndicatorResult, ProfustError> {
    check_axis(index, ind.axis)?;
    let range = python_slice(ind.samples.len(), input.start, input.end);
    let x: Vec<f64> = ind.samples[range.clone()]
        .iter()
        .map(|row| row[ind.axis])
        .collect();
    if x.len() < 3 {
        return Err(ProfustError::ShortSlice {
            indicator: index,
            start: input.start,
            end: input.end,
            samples: ind.samples.len(),
            len: x.len(),
        });
    }
    let errors = error_series(ind.quantity, &pair_means(&x), ind.target);
    let models = decay_models(ind.quantity);
    let memberships: Vec<f64> = visited(errors.len(), step)
        .map(|k| {
            let s = decay_score(&models, errors[k], crash);
            if s > 0.9 { 1.0 } else { s }
        })
        .collect();
    let health = transfer(&memberships);

    let weights: Vec<u32> = health
        .iter()
        .map(|&h| SafetyLevel::of_health(h).weight())
        .collect();
    let total: u64 = weights.iter().map(|&w| u64::from(w)).sum();
    let total = total as f64;
    let mut score = 0.0;
    for (&w, &h) in weights.iter().zip(&health) {
        score += (f64::from(w) / total) * h;
    }
    let mut weighted_counts = [0u64; 5];
    for &h in &health {
        let level = SafetyLevel::of_health(h);
        weighted_counts[level.index()] += u64::from(level.weight());
    }
    let distribution = weighted_counts.map(|c| c as f64 / total);
    Ok(IndicatorResult {
        score,
        distribution,
        health,
    })
}

/// First maximum in severity order; a NaN in position 0 wins, a later NaN never does (§4.5).
fn first_max_level(v: &[f64; 5]) -> SafetyLevel {
    let mut best = 0;
    for j in 1..5 {
        if v[j] > v[best] {
            best = j;
        }
    }
    SafetyLevel::ALL[best]
}

/// Runs the reference assessment.
pub fn assess(input: &ProfustInput) -> Result<ProfustOutput, ProfustError> {
    if input.indicators.is_empty() {
        return Err(ProfustError::NoIndicators);
    }
    let step = sampling_step(input.rate_hz)?;
    let crash_score = crash_score(input.fall_energy_j)?;

    let results = input
        .indicators
        .iter()
        .enumerate()
        .map(|(i, ind)| assess_indicator(i, ind, input, step, crash_score))
        .collect::<Result<Vec<_>, _>>()?;

    let crashed = input.fall_index > 0;
    let mut no_crash_part = 0.0;
    for (ind, r) in input.indicators.iter().zip(&results) {
        no_crash_part += ind.weight * r.score;
    }
    let mut weighted_levels = [0.0; 5];
    for (j, v) in weighted_levels.iter_mut().enumerate() {
        for (ind, r) in input.indicators.iter().zip(&results) {
            *v += ind.weight * r.distribution[j];
        }
    }
    let level = if crashed {
        SafetyLevel::Disaster
    } else {
        first_max_level(&weighted_levels)
    };
    let (x_no_crash, x_crash) = if crashed { (0.0, 1.0) } else { (1.0, 0.0) };
    let score = round_np(x_no_crash * no_crash_part + x_crash * crash_score, 3);

    let mut indicator_scores = Vec::with_capacity(results.len());
    let mut level_distribution = Vec::with_capacity(results.len());
    let mut realtime = Vec::with_capacity(results.len());
    for r in results {
        indicator_scores.push(r.score);
        level_distribution.push(r.distribution);
        realtime.push(r.health);
    }
    Ok(ProfustOutput {
        score,
        level,
        indicator_scores,
        crash_score,
        level_distribution,
        realtime,
    })
}

// ---------------------------------------------------------------------------------------------
// JSON form (`rflysat assess profust`), validated while parsing so errors carry a column.

mod wire {
    use super::{Indicator, ProfustInput, Quantity};
    use serde::{Deserialize, Deserializer, Serialize, de::Error as _};

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Input {
        #[serde(deserialize_with = "rate")]
        rate_hz: f64,
        start: i64,
        end: i64,
        fall: Fall,
        #[serde(deserialize_with = "indicators")]
        indicators: Vec<WireIndicator>,
    }

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Fall {
        index: i64,
        #[serde(deserialize_with = "energy")]
        energy_j: f64,
    }

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct WireIndicator {
        quantity: Quantity,
        #[serde(deserialize_with = "axis")]
        axis: usize,
        weight: f64,
        #[serde(default)]
        target: f64,
        samples: Vec<[f64; 3]>,
    }

    fn rate<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        let rate = f64::deserialize(d)?;
        super::sampling_step(rate).map_err(D::Error::custom)?;
        Ok(rate)
    }

    fn energy<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        let e = f64::deserialize(d)?;
        super::check_fall_energy(e).map_err(D::Error::custom)?;
        Ok(e)
    }

    fn axis<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
        let axis = usize::deserialize(d)?;
        if axis < 3 {
            Ok(axis)
        } else {
            Err(D::Error::custom(format!(
                "axis {axis} is out of range: expected 0, 1 or 2"
            )))
        }
    }

    fn indicators<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<WireIndicator>, D::Error> {
        let v = Vec::<WireIndicator>::deserialize(d)?;
        if v.is_empty() {
            Err(D::Error::custom(super::ProfustError::NoIndicators))
        } else {
            Ok(v)
        }
    }

    impl From<Input> for ProfustInput {
        fn from(w: Input) -> Self {
            ProfustInput {
                rate_hz: w.rate_hz,
                start: w.start,
                end: w.end,
                fall_index: w.fall.index,
                fall_energy_j: w.fall.energy_j,
                indicators: w
                    .indicators
                    .into_iter()
                    .map(|i| Indicator {
                        quantity: i.quantity,
                        axis: i.axis,
                        weight: i.weight,
                        target: i.target,
                        samples: i.samples,
                    })
                    .collect(),
            }
        }
    }

    impl From<ProfustInput> for Input {
        fn from(p: ProfustInput) -> Self {
            Input {
                rate_hz: p.rate_hz,
                start: p.start,
                end: p.end,
                fall: Fall {
                    index: p.fall_index,
                    energy_j: p.fall_energy_j,
                },
                indicators: p
                    .indicators
                    .into_iter()
                    .map(|i| WireIndicator {
                        quantity: i.quantity,
                        axis: i.axis,
                        weight: i.weight,
                        target: i.target,
                        samples: i.samples,
                    })
                    .collect(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_slices_clamp_and_count_from_the_end() {
        assert_eq!(python_slice(10, 2, 5), 2..5);
        assert_eq!(python_slice(10, -3, 99), 7..10);
        assert_eq!(python_slice(10, 5, 2), 5..5);
        assert_eq!(python_slice(10, -99, -8), 0..2);
        assert_eq!(python_slice(10, i64::MIN, i64::MAX), 0..10);
        assert_eq!(python_slice(0, 0, 5), 0..0);
    }

    #[test]
    fn visiting_steps_by_num_then_takes_the_last() {
        let v = |m, s| visited(m, s).collect::<Vec<_>>();
        assert_eq!(v(10, 3), vec![0, 3, 6, 9]);
        assert_eq!(v(10, 4), vec![0, 4, 9]);
        assert_eq!(v(4, 1), vec![0, 1, 2, 3]);
        assert_eq!(v(3, 13), vec![2]);
        assert_eq!(v(13, 13), vec![12]);
        assert_eq!(v(14, 13), vec![0, 13]);
        assert_eq!(v(5, u64::MAX), vec![4]);
    }

    #[test]
    fn pair_means_keep_a_trailing_single_sample() {
        assert_eq!(pair_means(&[1.0, 3.0, 5.0]), vec![2.0, 5.0]);
        assert_eq!(pair_means(&[1.0, 3.0, 5.0, 9.0]), vec![2.0, 7.0]);
    }

    #[test]
    fn transfer_uses_the_previous_membership_not_the_previous_health() {
        let h = transfer(&[1.0, 0.8, 0.8, 0.5, 1.0]);
        assert_eq!(h[0], 1.0);
        assert_eq!(h[1], 1.0 * (1.0 - (1.0 - 0.8)));
        assert_eq!(h[2], 0.8);
        assert_eq!(h[3], 0.8 * (1.0 - (0.8 - 0.5)));
        assert_eq!(h[4], 0.5, "an improvement shows the previous membership");
    }
}
