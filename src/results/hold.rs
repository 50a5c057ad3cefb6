//! How well the vehicle held station after an injection, bin by bin (`hold` of a case).

use crate::basics::num::round_np;
use serde::{Deserialize, Serialize};

/// Width of a [`HoldProfile`] bin, s.
pub const HOLD_BIN_S: f64 = 1.0;

/// How well the vehicle held station and heading after the injection, per [`HOLD_BIN_S`] bin
/// (bin k covers k·bin_s ≤ t − t_injection < (k+1)·bin_s), up to the fall or the end of the
/// flight. Values are rounded to 4 decimals (results.json stays compact and diffable).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct HoldProfile {
    pub bin_s: f64,
    /// Largest distance (m) from the hold point in each bin.
    pub hold_error_m: Vec<f64>,
    /// Largest |body z rate| (rad/s) in each bin.
    pub yaw_rate_radps: Vec<f64>,
    /// Largest |heading − heading at injection| (deg, wrapped to ±180) in each bin.
    pub heading_error_deg: Vec<f64>,
}

impl HoldProfile {
    /// Post-injection time covered, s.
    pub fn span_s(&self) -> f64 {
        self.bin_s * self.hold_error_m.len() as f64
    }

    /// Largest values (hold error m, yaw rate rad/s, heading error deg) over the bins that
    /// start at or after `from_s` past the injection; `None` if no bin does.
    pub fn max_from(&self, from_s: f64) -> Option<(f64, f64, f64)> {
        let k0 = if self.bin_s > 0.0 {
            (from_s.max(0.0) / self.bin_s - 1e-9).ceil() as usize
        } else {
            0
        };
        if k0 >= self.hold_error_m.len() {
            return None;
        }
        let m = |v: &[f64]| v.iter().skip(k0).copied().fold(0.0f64, f64::max);
        Some((
            m(&self.hold_error_m),
            m(&self.yaw_rate_radps),
            m(&self.heading_error_deg),
        ))
    }

    pub(crate) fn push_max(&mut self, k: usize, hold_m: f64, yaw_radps: f64, heading_deg: f64) {
        while self.hold_error_m.len() <= k {
            self.hold_error_m.push(0.0);
            self.yaw_rate_radps.push(0.0);
            self.heading_error_deg.push(0.0);
        }
        self.hold_error_m[k] = self.hold_error_m[k].max(hold_m);
        self.yaw_rate_radps[k] = self.yaw_rate_radps[k].max(yaw_radps);
        self.heading_error_deg[k] = self.heading_error_deg[k].max(heading_deg);
    }

    pub(crate) fn rounded(mut self) -> Self {
        for v in [
            &mut self.hold_error_m,
            &mut self.yaw_rate_radps,
            &mut self.heading_error_deg,
        ] {
            for x in v.iter_mut() {
                *x = round_np(*x, 4);
            }
        }
        self
    }
}
