//! Rounding as the reference implementations round, so stored numbers match them bit for bit.

use crate::basics::math;

/// numpy's `round(x, decimals)` for a float64 scalar: scale, round half to even, unscale.
/// (Not decimal rounding: `round_np(0.0025, 3) == 0.002`.)
pub fn round_np(x: f64, decimals: u32) -> f64 {
    let scale = 10u64.pow(decimals) as f64;
    (x * scale).round_ties_even() / scale
}

/// Hours for a report: whole hours from 1000 h up, three significant digits below, and
/// scientific notation under 0.001 h — a small required MTBF is never printed as `0`.
pub fn hours_text(h: f64) -> String {
    if !h.is_finite() {
        return "–".into();
    }
    let a = h.abs();
    if a >= 1000.0 || a == 0.0 {
        format!("{h:.0}")
    } else if a >= 0.001 {
        let decimals = (2 - math::log10(a).floor() as i32).max(0) as usize;
        format!("{h:.decimals$}")
    } else {
        format!("{h:.2e}")
    }
}
