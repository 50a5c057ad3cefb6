//! Rounding as the reference implementations round, so stored numbers match them bit for bit.

/// numpy's `round(x, decimals)` for a float64 scalar: scale, round half to even, unscale.
/// (Not decimal rounding: `round_np(0.0025, 3) == 0.002`.)
pub fn round_np(x: f64, decimals: u32) -> f64 {
    let scale = 10u64.pow(decimals) as f64;
    (x * scale).round_ties_even() / scale
}
