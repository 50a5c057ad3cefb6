//! The rate loop's low-pass filters, with PX4's semantics (facts from PX4's sensors module,
//! `VehicleAngularVelocity`, and its parameters `IMU_GYRO_CUTOFF` / `IMU_DGYRO_CUTOFF`):
//!
//! * the body rates the controllers use are the bias-corrected gyroscope through a
//!   second-order Butterworth low-pass at `IMU_GYRO_CUTOFF` (40 Hz by default); the attitude
//!   estimator integrates the unfiltered gyroscope;
//! * the D term differentiates those filtered rates, sample to sample, and low-passes the
//!   derivative with a first-order filter at `IMU_DGYRO_CUTOFF` (30 Hz);
//! * both filters are designed for the gyroscope's sample rate, and a filter whose cutoff is
//!   not below half that rate (or is 0) passes its input unchanged.
//!
//! The coefficients are fixed by (sample rate, cutoff): the output depends only on the
//! samples, never on jitter of their time stamps.

use crate::basics::math;
use nalgebra::Vector3;

/// Whether a low-pass at `cutoff_hz` can run at `sample_hz` (cutoff positive, below Nyquist).
pub fn lowpass_usable(sample_hz: f64, cutoff_hz: f64) -> bool {
    sample_hz.is_finite()
        && cutoff_hz.is_finite()
        && sample_hz > 0.0
        && cutoff_hz > 0.0
        && cutoff_hz < 0.5 * sample_hz
}

/// Second-order Butterworth low-pass (bilinear transform with pre-warping), per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    /// `None` = pass-through.
    coef: Option<[f64; 5]>,
    w1: Vector3<f64>,
    w2: Vector3<f64>,
}

impl Butterworth2 {
    /// A filter at `cutoff_hz` for samples at `sample_hz`; pass-through if unusable there.
    pub fn new(sample_hz: f64, cutoff_hz: f64) -> Butterworth2 {
        let coef = lowpass_usable(sample_hz, cutoff_hz).then(|| {
            let k = math::tan(std::f64::consts::PI * cutoff_hz / sample_hz);
            let q = std::f64::consts::SQRT_2;
            let c = 1.0 + q * k + k * k;
            let b0 = k * k / c;
            [
                b0,
                2.0 * b0,
                b0,
                2.0 * (k * k - 1.0) / c,
                (1.0 - q * k + k * k) / c,
            ]
        });
        Butterworth2 {
            coef,
            w1: Vector3::zeros(),
            w2: Vector3::zeros(),
        }
    }

    /// Sets the filter's state as if `x` had been its input for ever (output = `x`).
    pub fn reset(&mut self, x: &Vector3<f64>) {
        if let Some([_, _, _, a1, a2]) = self.coef {
            // Steady state of the direct form II: w = x / (1 + a1 + a2) (the DC gain
            // (b0 + b1 + b2) / (1 + a1 + a2) is 1).
            let w = x / (1.0 + a1 + a2);
            self.w1 = w;
            self.w2 = w;
        }
    }

    /// Filters one sample.
    pub fn apply(&mut self, x: &Vector3<f64>) -> Vector3<f64> {
        match self.coef {
            None => *x,
            Some([b0, b1, b2, a1, a2]) => {
                let w0 = x - self.w1 * a1 - self.w2 * a2;
                let y = w0 * b0 + self.w1 * b1 + self.w2 * b2;
                self.w2 = self.w1;
                self.w1 = w0;
                y
            }
        }
    }
}

/// First-order low-pass with a fixed gain (PX4's `AlphaFilter`), per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrder {
    alpha: f64,
    y: Vector3<f64>,
}

impl FirstOrder {
    /// A filter at `cutoff_hz` for samples at `sample_hz`; pass-through (gain 1) if unusable.
    pub fn new(sample_hz: f64, cutoff_hz: f64) -> FirstOrder {
        let alpha = if lowpass_usable(sample_hz, cutoff_hz) {
            let dt = 1.0 / sample_hz;
            dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz))
        } else {
            1.0
        };
        FirstOrder {
            alpha,
            y: Vector3::zeros(),
        }
    }

    pub fn reset(&mut self, x: &Vector3<f64>) {
        self.y = *x;
    }

    pub fn apply(&mut self, x: &Vector3<f64>) -> Vector3<f64> {
        self.y += (x - self.y) * self.alpha;
        self.y
    }

    /// The latest output.
    pub fn value(&self) -> Vector3<f64> {
        self.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Amplitude gain of a filter on a sine at `f_hz` (steady state, sampled at `fs`).
    fn gain(mut apply: impl FnMut(f64) -> f64, fs: f64, f_hz: f64) -> f64 {
        let n = (fs * 4.0) as usize;
        let mut peak: f64 = 0.0;
        for i in 0..n {
            let y = apply(math::sin(std::f64::consts::TAU * f_hz * i as f64 / fs));
            if i > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn the_butterworth_is_3_db_down_at_its_cutoff_and_passes_dc() {
        let mut f = Butterworth2::new(1000.0, 40.0);
        let g = gain(|x| f.apply(&Vector3::new(x, 0.0, 0.0)).x, 1000.0, 40.0);
        assert!(
            (g - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01,
            "gain {g}"
        );
        let mut f = Butterworth2::new(1000.0, 40.0);
        f.reset(&Vector3::new(2.0, -1.0, 0.5));
        let y = f.apply(&Vector3::new(2.0, -1.0, 0.5));
        assert!((y - Vector3::new(2.0, -1.0, 0.5)).norm() < 1e-12, "{y}");
        // Second order: −40 dB/decade well above the cutoff.
        let mut f = Butterworth2::new(1000.0, 40.0);
        let g = gain(|x| f.apply(&Vector3::new(x, 0.0, 0.0)).x, 1000.0, 400.0);
        assert!(g < 0.02, "gain at 10x cutoff {g}");
    }

    #[test]
    fn a_cutoff_at_or_above_nyquist_passes_the_samples_unchanged() {
        // 40 Hz at 65.7 Hz sampling (Nyquist 32.85 Hz): PX4 disables the filter.
        let mut f = Butterworth2::new(65.7, 40.0);
        let x = Vector3::new(0.3, -0.7, 1.1);
        assert_eq!(f.apply(&x), x);
        let mut d = FirstOrder::new(65.7, 40.0);
        assert_eq!(d.apply(&x), x);
        // 30 Hz is below 32.85 Hz: filtered.
        let mut d = FirstOrder::new(65.7, 30.0);
        assert!(d.apply(&x).norm() < x.norm());
        assert!(!lowpass_usable(500.0, 0.0));
    }
}
