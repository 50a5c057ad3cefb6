//! Wind models: constant, 1−cos gusts, MIL-F-8785C Dryden turbulence (low altitude) and the
//! logarithmic shear profile. Each active wind fault owns one [`WindSource`] with its own
//! random stream; the wind at the vehicle is their sum (NED, velocity of the air).

use super::rng::Rng;
use crate::basics::math;
use nalgebra::Vector3;

const FT: f64 = 0.3048;
/// Surface roughness of MIL-F-8785C's shear profile for flight phase C (terminal flight
/// phases: take-off, approach, landing), 0.15 ft.
const SHEAR_Z0_M: f64 = 0.15 * FT;
/// Reference height of the shear and turbulence intensities (RflySim's "6 m", ~20 ft).
const REF_HEIGHT_M: f64 = 6.0;

/// Mean wind speed at height `h_m` of the logarithmic profile with `w_ref_mps` at 6 m.
pub fn log_profile_mps(w_ref_mps: f64, h_m: f64) -> f64 {
    if h_m <= SHEAR_Z0_M {
        return 0.0;
    }
    w_ref_mps * math::ln(h_m / SHEAR_Z0_M) / math::ln(REF_HEIGHT_M / SHEAR_Z0_M)
}

/// Dryden turbulence, MIL-F-8785C low-altitude form (h < 1000 ft):
/// σ_w = 0.1·W20, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4, L_w = h,
/// L_u = L_v = h/(0.177 + 0.000823 h)^1.2 (h in ft, clamped to 10–1000 ft).
/// u (north) is the first-order form, v (east) and w (down) the second-order
/// (1 + √3·τs)/(1 + τs)² form, τ = L/V. The airspeed V is floored at 1 m/s (Dryden is a
/// frozen-field model and undefined for a vehicle at rest in the air mass).
#[derive(Debug, Clone)]
pub struct Dryden {
    w20_mps: f64,
    u: f64,
    v1: f64,
    v2: f64,
    w1: f64,
    w2: f64,
}

impl Dryden {
    pub fn new(w20_mps: f64) -> Dryden {
        Dryden {
            w20_mps: w20_mps.abs(),
            u: 0.0,
            v1: 0.0,
            v2: 0.0,
            w1: 0.0,
            w2: 0.0,
        }
    }

    /// Intensities (σ_u, σ_w) and scales (L_u, L_w) in SI at height `h_m`.
    pub fn params(&self, h_m: f64) -> (f64, f64, f64, f64) {
        let h_ft = (h_m / FT).clamp(10.0, 1000.0);
        let k = 0.177 + 0.000823 * h_ft;
        let sigma_w = 0.1 * self.w20_mps;
        let sigma_u = sigma_w / math::powf(k, 0.4);
        let l_u = h_ft / math::powf(k, 1.2) * FT;
        let l_w = h_ft * FT;
        (sigma_u, sigma_w, l_u, l_w)
    }

    /// Advances by `dt_s` at height `h_m` and airspeed `v_mps`; returns the gust velocity NED.
    pub fn advance(&mut self, dt_s: f64, h_m: f64, v_mps: f64, rng: &mut Rng) -> Vector3<f64> {
        let (su, sw, lu, lw) = self.params(h_m);
        let v = v_mps.max(1.0);
        let au = math::exp(-dt_s * v / lu);
        let aw = math::exp(-dt_s * v / lw);
        self.u = au * self.u + su * (1.0 - au * au).sqrt() * rng.gaussian();
        // Second-order: x1 first-order with variance σ²/2, x2 follows x1, y = √3x1 + (1−√3)x2.
        let kv = su * (0.5 * (1.0 - au * au)).sqrt();
        self.v1 = au * self.v1 + kv * rng.gaussian();
        self.v2 = au * self.v2 + (1.0 - au) * self.v1;
        let kw = sw * (0.5 * (1.0 - aw * aw)).sqrt();
        self.w1 = aw * self.w1 + kw * rng.gaussian();
        self.w2 = aw * self.w2 + (1.0 - aw) * self.w1;
        let s3 = 3f64.sqrt();
        Vector3::new(
            self.u,
            s3 * self.v1 + (1.0 - s3) * self.v2,
            s3 * self.w1 + (1.0 - s3) * self.w2,
        )
    }
}

/// 1−cos gusts: one gust per `60/gusts_per_min` s on average, each of random duration
/// (30–70 % of that interval) and random horizontal direction, peaking at `peak_mps`; plus
/// light Dryden turbulence (W20 = 10 % of the peak).
#[derive(Debug, Clone)]
pub struct Gusts {
    peak_mps: f64,
    interval_s: f64,
    start_s: f64,
    dur_s: f64,
    dir: Vector3<f64>,
    next_s: f64,
    light: Dryden,
}

impl Gusts {
    pub fn new(peak_mps: f64, gusts_per_min: f64, now_s: f64, rng: &mut Rng) -> Gusts {
        let interval_s = 60.0 / gusts_per_min.clamp(0.1, 600.0);
        Gusts {
            peak_mps,
            interval_s,
            start_s: f64::NEG_INFINITY,
            dur_s: 0.0,
            dir: Vector3::zeros(),
            next_s: now_s + interval_s * rng.range(0.0, 0.2),
            light: Dryden::new(0.1 * peak_mps),
        }
    }

    pub fn advance(
        &mut self,
        now_s: f64,
        dt_s: f64,
        h_m: f64,
        v_mps: f64,
        rng: &mut Rng,
    ) -> Vector3<f64> {
        if now_s >= self.next_s {
            self.start_s = now_s;
            self.dur_s = self.interval_s * rng.range(0.3, 0.7);
            let psi = rng.range(0.0, std::f64::consts::TAU);
            self.dir = Vector3::new(math::cos(psi), math::sin(psi), 0.0);
            self.next_s = now_s + self.interval_s * rng.range(0.8, 1.2);
        }
        let tau = now_s - self.start_s;
        let gust = if tau >= 0.0 && tau <= self.dur_s {
            0.5 * self.peak_mps * (1.0 - math::cos(std::f64::consts::TAU * tau / self.dur_s))
        } else {
            0.0
        };
        self.dir * gust + self.light.advance(dt_s, h_m, v_mps, rng)
    }
}

/// One wind fault's contribution.
#[derive(Debug, Clone)]
pub enum WindSource {
    Constant(Vector3<f64>),
    Gust(Box<Gusts>),
    Turbulence(Box<Dryden>),
    /// Logarithmic shear: `w6` at 6 m towards the unit `dir`.
    Shear {
        w6_mps: f64,
        dir: Vector3<f64>,
    },
}

impl WindSource {
    /// The contribution at time `now_s`, height `h_m` above the take-off point, airspeed `v_mps`.
    pub fn advance(
        &mut self,
        now_s: f64,
        dt_s: f64,
        h_m: f64,
        v_mps: f64,
        rng: &mut Rng,
    ) -> Vector3<f64> {
        match self {
            WindSource::Constant(w) => *w,
            WindSource::Gust(g) => g.advance(now_s, dt_s, h_m, v_mps, rng),
            WindSource::Turbulence(d) => d.advance(dt_s, h_m, v_mps, rng),
            WindSource::Shear { w6_mps, dir } => *dir * log_profile_mps(*w6_mps, h_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_profile_gives_the_reference_speed_at_6_m_and_grows_with_height() {
        assert!((log_profile_mps(5.0, 6.0) - 5.0).abs() < 1e-12);
        assert!(log_profile_mps(5.0, 20.0) > 5.0);
        assert!(log_profile_mps(5.0, 1.0) < 5.0);
        assert_eq!(log_profile_mps(5.0, 0.0), 0.0);
    }

    #[test]
    fn dryden_low_altitude_parameters_follow_mil_f_8785c() {
        let d = Dryden::new(15.0 * FT / FT);
        // At 20 ft: σ_w = 1.5, σ_u = 1.5/(0.177+0.01646)^0.4, L_w = 20 ft.
        let (su, sw, lu, lw) = d.params(20.0 * FT);
        let k: f64 = 0.177 + 0.000823 * 20.0;
        assert!((sw - 1.5).abs() < 1e-12);
        assert!((su - 1.5 / math::powf(k, 0.4)).abs() < 1e-12);
        assert!((lw - 20.0 * FT).abs() < 1e-12);
        assert!((lu - 20.0 / math::powf(k, 1.2) * FT).abs() < 1e-9);
    }

    #[test]
    fn dryden_output_has_the_stated_intensity() {
        let mut d = Dryden::new(10.0);
        let mut rng = Rng::new(3, 0);
        let (su, sw, _, _) = d.params(30.0);
        let (mut s, mut n) = (Vector3::zeros(), 0.0);
        // Fast airspeed → short correlation time → a few hundred independent samples.
        for _ in 0..400_000 {
            let g = d.advance(0.01, 30.0, 100.0, &mut rng);
            s += g.component_mul(&g);
            n += 1.0;
        }
        let rms = (s / n).map(f64::sqrt);
        assert!((rms.x / su - 1.0).abs() < 0.15, "u {} vs {su}", rms.x);
        assert!((rms.y / su - 1.0).abs() < 0.15, "v {} vs {su}", rms.y);
        assert!((rms.z / sw - 1.0).abs() < 0.15, "w {} vs {sw}", rms.z);
    }

    #[test]
    fn gusts_reach_their_peak_and_repeat_for_a_seed() {
        let run = |seed| {
            let mut rng = Rng::new(seed, 9);
            let mut g = Gusts::new(15.0, 30.0, 0.0, &mut rng);
            let mut peak: f64 = 0.0;
            let mut trace = Vec::new();
            for k in 0..10_000 {
                let w = g.advance(k as f64 * 0.001, 0.001, 10.0, 0.0, &mut rng);
                peak = peak.max(w.xy().norm());
                trace.push(w.x);
            }
            (peak, trace)
        };
        let (peak, a) = run(1);
        assert!(peak > 13.0 && peak < 17.5, "peak {peak}");
        assert_eq!(a, run(1).1);
        assert_ne!(a, run(2).1);
    }
}
