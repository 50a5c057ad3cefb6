//! An error-state Kalman filter (ESKF) of attitude, velocity, position and the gyroscope and
//! accelerometer biases: the built-in autopilot's estimator shaped like PX4's EKF2, selected by
//! `SYS_MC_EST_GROUP` = 2 (PX4: 1 = local position estimator with the Q attitude estimator,
//! 2 = EKF2). The complementary filter of [`super::estimator`] stays the default.
//!
//! Nominal state: attitude `q` (body FRD → NED), velocity and position (NED), gyroscope bias
//! `bg` and accelerometer bias `ba` (body). Error state (15): attitude error `δθ` as a rotation
//! vector in the body frame (true = `q ⊗ exp(δθ)`), `δv`, `δp`, `δbg`, `δba`.
//!
//! * **Prediction** at every IMU sample: the nominal state integrates the bias-corrected
//!   gyroscope and accelerometer; the covariance is propagated with the first-order transition
//!   of the error dynamics, `δθ̇ = −[ω]× δθ − δbg`, `δv̇ = −R [a]× δθ − R δba`, `δṗ = δv`, with
//!   the process noise of PX4's parameters `EKF2_GYR_NOISE`, `EKF2_ACC_NOISE` (per sample:
//!   (σ·dt)² on the angle and the velocity) and `EKF2_GYR_B_NOISE`, `EKF2_ACC_B_NOISE` (bias
//!   random walks, (σ·dt)² per sample). Nothing here watches the accelerometer's noise: a noisy
//!   sample moves the velocity at its nominal weight, and the term `−R [a]× δθ` correlates
//!   velocity and tilt, so every GPS velocity or position fusion that corrects the velocity
//!   moves the tilt with it — the path by which EKF2's attitude follows a noisy accelerometer
//!   (docs/sensor-faults.md, "The built-in autopilot's accelerometer path against PX4's").
//!   There is no gravity (accelerometer-direction) observation while GPS aids, as in EKF2.
//! * **Corrections**, each a sequence of scalar updates with the error injected into the
//!   nominal state at once: GPS horizontal position (variance max(eph, `EKF2_GPS_P_NOISE`)²)
//!   and 3-D velocity (`EKF2_GPS_V_NOISE`²) with the built-in's gates and semantics (both
//!   position axes pass `EKF2_GPS_P_GATE` or neither is fused; all three velocity axes pass
//!   `EKF2_GPS_V_GATE` or none; a rejected fix is skipped, GPS never flagged for it; reset to
//!   the fix after the same time-outs); barometric height (`EKF2_BARO_NOISE`, gate
//!   `EKF2_BARO_GATE`); magnetic heading (`EKF2_HEAD_NOISE`, gate `EKF2_HDG_GATE`); without GPS
//!   aiding, a fixed horizontal position observation (`EKF2_NOAID_NOISE`) keeps tilt and
//!   velocity bounded, as EKF2's fake-position fusion.
//! * Sensor health (dropout, frozen, noisy, barometer inconsistent, no fix) is flagged as the
//!   complementary estimator flags it, with the same limits, so the autopilot's failsafes read
//!   the same flags.
//!
//! Fixed-size matrices only: nothing is allocated per sample.

use super::estimator::{
    Estimate, Estimator, EstimatorParams, FlagReason, GnssGate, NoiseWatch, SampleWatch,
    SensorFlags, wrap_pi,
};
use super::filters::Butterworth2;
use crate::basics::math;
use crate::fault::Sensor;
use crate::signals::{BaroSample, GpsSample, ImuSample, MagSample};
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};

type Mat15 = SMatrix<f64, 15, 15>;
type Vec15 = SVector<f64, 15>;

const TH: usize = 0;
const VEL: usize = 3;
const POS: usize = 6;
const BG: usize = 9;
const BA: usize = 12;

/// The filter's noise parameters, by PX4's names, PX4's defaults (PX4's EKF2 module
/// parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct EskfParams {
    /// `EKF2_ACC_NOISE` (m/s²).
    pub acc_noise_mps2: f64,
    /// `EKF2_GYR_NOISE` (rad/s).
    pub gyr_noise_radps: f64,
    /// `EKF2_ACC_B_NOISE` (m/s³).
    pub acc_bias_noise_mps3: f64,
    /// `EKF2_GYR_B_NOISE` (rad/s²).
    pub gyr_bias_noise_radps2: f64,
    /// `EKF2_ABL_LIM` (m/s²): the accelerometer bias estimate's limit.
    pub acc_bias_lim_mps2: f64,
    /// `EKF2_GYR_B_LIM` (rad/s): the gyroscope bias estimate's limit.
    pub gyr_bias_lim_radps: f64,
    /// `EKF2_GPS_P_NOISE` (m): least GPS position noise.
    pub gps_pos_noise_m: f64,
    /// `EKF2_GPS_V_NOISE` (m/s): GPS velocity noise.
    pub gps_vel_noise_mps: f64,
    /// `EKF2_BARO_NOISE` (m) and `EKF2_BARO_GATE` (SD).
    pub baro_noise_m: f64,
    pub baro_gate_sd: f64,
    /// `EKF2_HEAD_NOISE` (rad) and `EKF2_HDG_GATE` (SD): magnetic heading fusion.
    pub head_noise_rad: f64,
    pub hdg_gate_sd: f64,
    /// `EKF2_NOAID_NOISE` (m): the horizontal position observation without GPS aiding.
    pub noaid_noise_m: f64,
    /// `EKF2_GRAV_NOISE`: the gravity observation's noise (on the unit specific-force
    /// direction, as PX4 uses it).
    pub grav_noise: f64,
    /// `EKF2_ABL_TAU` (s): the time constant of the accelerometer magnitude's decaying
    /// envelope, which decides whether the vehicle accelerates too much for the gravity
    /// observation.
    pub acc_mag_tau_s: f64,
}

impl Default for EskfParams {
    fn default() -> Self {
        EskfParams {
            acc_noise_mps2: 0.35,
            gyr_noise_radps: 0.015,
            acc_bias_noise_mps3: 0.003,
            gyr_bias_noise_radps2: 0.001,
            acc_bias_lim_mps2: 0.4,
            gyr_bias_lim_radps: 0.15,
            gps_pos_noise_m: 0.5,
            gps_vel_noise_mps: 0.3,
            baro_noise_m: 3.5,
            baro_gate_sd: 5.0,
            head_noise_rad: 0.3,
            hdg_gate_sd: 2.6,
            noaid_noise_m: 10.0,
            grav_noise: 1.0,
            acc_mag_tau_s: 0.5,
        }
    }
}

/// Interval of the horizontal position observation without GPS aiding (s).
const NOAID_FUSE_INTERVAL_S: f64 = 0.2;

/// The error-state Kalman filter.
#[derive(Debug, Clone)]
pub struct Eskf {
    prm: EstimatorParams,
    np: EskfParams,
    q: UnitQuaternion<f64>,
    vel: Vector3<f64>,
    pos: Vector3<f64>,
    bg: Vector3<f64>,
    ba: Vector3<f64>,
    p: Mat15,
    rates_f: Vector3<f64>,
    rate_lpf: Butterworth2,
    att_init: bool,
    last_imu_us: Option<u64>,
    last_accel: Vector3<f64>,
    last_accel_prev: Vector3<f64>,
    last_gyro: Vector3<f64>,
    mag_pending: Option<Vector3<f64>>,
    mag_ref_norm: f64,
    home: Option<(f64, f64, f64)>,
    home_n: u32,
    baro_ref_m: Option<f64>,
    baro_ref_n: u32,
    on_ground: bool,
    baro_rejects: u32,
    noise: NoiseWatch,
    watch: SampleWatch,
    last_baro_m: f64,
    last_mag: Vector3<f64>,
    last_gps: (f64, f64),
    flags: SensorFlags,
    gps_started_us: Option<u64>,
    /// Which fixes the receiver checks let through, and whether GPS fusion is on.
    gnss: GnssGate,
    hpos_fused_us: u64,
    hvel_fused_us: u64,
    gps_resets: u32,
    /// Held horizontal position and the last time it was fused, while GPS does not aid.
    noaid_hold: Option<(Vector2<f64>, u64)>,
    /// Decaying envelope of the accelerometer magnitude (m/s²).
    acc_mag_filt: f64,
    /// Gravity observations fused (for the tests and the documentation).
    gravity_fusions: u64,
    now_us: u64,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

fn unit(i: usize) -> Vec15 {
    let mut h = Vec15::zeros();
    h[i] = 1.0;
    h
}

impl Eskf {
    pub fn new(prm: EstimatorParams, np: EskfParams) -> Eskf {
        let mut p = Mat15::zeros();
        let diag = [(TH, 0.1f64), (VEL, 0.5), (POS, 1.0), (BG, 0.1), (BA, 0.2)];
        for (i0, s) in diag {
            for k in 0..3 {
                p[(i0 + k, i0 + k)] = s * s;
            }
        }
        Eskf {
            rate_lpf: Butterworth2::new(prm.imu_rate_hz, prm.gyro_cutoff_hz),
            prm,
            np,
            q: UnitQuaternion::identity(),
            vel: Vector3::zeros(),
            pos: Vector3::zeros(),
            bg: Vector3::zeros(),
            ba: Vector3::zeros(),
            p,
            rates_f: Vector3::zeros(),
            att_init: false,
            last_imu_us: None,
            last_accel: Vector3::zeros(),
            last_accel_prev: Vector3::zeros(),
            last_gyro: Vector3::zeros(),
            mag_pending: None,
            mag_ref_norm: 0.0,
            home: None,
            home_n: 0,
            baro_ref_m: None,
            baro_ref_n: 0,
            on_ground: true,
            baro_rejects: 0,
            noise: NoiseWatch::default(),
            watch: SampleWatch::default(),
            last_baro_m: f64::NAN,
            last_mag: Vector3::zeros(),
            last_gps: (f64::NAN, f64::NAN),
            flags: SensorFlags::default(),
            gps_started_us: None,
            gnss: GnssGate::default(),
            hpos_fused_us: 0,
            hvel_fused_us: 0,
            gps_resets: 0,
            noaid_hold: None,
            acc_mag_filt: 0.0,
            gravity_fusions: 0,
            now_us: 0,
        }
    }

    pub fn flags(&self) -> &SensorFlags {
        &self.flags
    }

    pub fn gps_resets(&self) -> u32 {
        self.gps_resets
    }

    /// How many gravity (accelerometer direction) observations were fused: only without GPS
    /// aiding.
    pub fn gravity_fusions(&self) -> u64 {
        self.gravity_fusions
    }

    /// The gyroscope and accelerometer bias estimates (body, rad/s and m/s²).
    pub fn biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.bg, self.ba)
    }

    /// The error covariance (15 × 15; attitude, velocity, position, gyro bias, accel bias).
    pub fn covariance(&self) -> &SMatrix<f64, 15, 15> {
        &self.p
    }

    fn aiding(&self) -> bool {
        let noaid_us = (self.prm.noaid_timeout_s.max(0.0) * 1e6) as u64;
        let last_aid_us = self.hpos_fused_us.max(self.hvel_fused_us);
        !self.flags.is_flagged(Sensor::Gps)
            && self.gps_started_us.is_some()
            && self.now_us.saturating_sub(last_aid_us) <= noaid_us
    }

    pub fn estimate(&self) -> Estimate {
        Estimate {
            att: self.q,
            rates_radps: self.rates_f,
            pos_ned_m: self.pos,
            vel_ned_mps: self.vel,
            horizontal_valid: self.aiding(),
            eph_m: (self.p[(POS, POS)] + self.p[(POS + 1, POS + 1)])
                .max(0.0)
                .sqrt(),
            valid: self.att_init,
        }
    }

    pub fn set_on_ground(&mut self, on_ground: bool) {
        self.on_ground = on_ground;
    }

    /// Checks sensor time-outs at `t_us` (the complementary estimator's limits).
    pub fn check_timeouts(&mut self, t_us: u64) {
        self.now_us = t_us;
        self.watch.check_timeouts(&mut self.flags, t_us);
    }

    fn note_sample(&mut self, s: Sensor, t_us: u64, same: bool, limit: u32) {
        self.watch.note(&mut self.flags, s, t_us, same, limit);
    }

    /// Innovation variance of the observation `h·δx` with noise variance `r`.
    fn innov_var(&self, h: &Vec15, r: f64) -> f64 {
        h.dot(&(self.p * h)) + r
    }

    /// Fuses the scalar observation `h·δx` with innovation `y` and noise variance `r`, and
    /// injects the error into the nominal state.
    fn fuse(&mut self, h: &Vec15, y: f64, r: f64) {
        let ph = self.p * h;
        let s = h.dot(&ph) + r;
        if !(s > 0.0 && s.is_finite() && y.is_finite()) {
            return;
        }
        let k = ph / s;
        self.p -= k * ph.transpose();
        self.p = (self.p + self.p.transpose()) * 0.5;
        for i in 0..15 {
            if self.p[(i, i)] < 1e-12 {
                self.p[(i, i)] = 1e-12;
            }
        }
        let dx = k * y;
        self.inject(&dx);
    }

    fn inject(&mut self, dx: &Vec15) {
        let dth = Vector3::new(dx[TH], dx[TH + 1], dx[TH + 2]);
        self.q *= math::quat_from_scaled_axis(dth);
        self.q.renormalize_fast();
        for k in 0..3 {
            self.vel[k] += dx[VEL + k];
            self.pos[k] += dx[POS + k];
            let gl = self.np.gyr_bias_lim_radps;
            let al = self.np.acc_bias_lim_mps2;
            self.bg[k] = (self.bg[k] + dx[BG + k]).clamp(-gl, gl);
            self.ba[k] = (self.ba[k] + dx[BA + k]).clamp(-al, al);
        }
    }

    /// Sets state `i` of the position or velocity to `value` with variance `var`, its
    /// correlations cleared.
    fn reset_state(&mut self, i: usize, value: f64, var: f64) {
        if (VEL..POS).contains(&i) {
            self.vel[i - VEL] = value;
        } else {
            self.pos[i - POS] = value;
        }
        for j in 0..15 {
            self.p[(i, j)] = 0.0;
            self.p[(j, i)] = 0.0;
        }
        self.p[(i, i)] = var;
    }

    pub fn on_mag(&mut self, t_us: u64, m: &MagSample) {
        let same = m.field_gauss == self.last_mag;
        self.last_mag = m.field_gauss;
        self.note_sample(Sensor::Mag, t_us, same, 50);
        self.mag_pending = Some(m.field_gauss);
    }

    fn init_attitude(&mut self, a: &Vector3<f64>) {
        let roll = math::atan2(-a.y, -a.z);
        let pitch = math::atan2(a.x, math::hypot(a.y, a.z));
        let q_rp = math::quat_from_euler(roll, pitch, 0.0);
        let yaw = match self.mag_pending {
            Some(m) => {
                let mh = q_rp.transform_vector(&m);
                self.prm.mag_declination_rad - math::atan2(mh.y, mh.x)
            }
            None => 0.0,
        };
        self.q = math::quat_from_euler(roll, pitch, yaw);
        self.att_init = true;
    }

    pub fn on_imu(&mut self, t_us: u64, imu: &ImuSample) {
        let same_a = imu.accel_mps2 == self.last_accel;
        let same_g = imu.gyro_radps == self.last_gyro;
        self.note_sample(Sensor::Accel, t_us, same_a, 100);
        self.note_sample(Sensor::Gyro, t_us, same_g, 100);
        let a_m = imu.accel_mps2;
        let w_m = imu.gyro_radps;
        let g = self.prm.gravity_mps2;
        let dt = match self.last_imu_us {
            Some(t0) if t_us > t0 => ((t_us - t0) as f64 * 1e-6).min(0.05),
            _ => 0.0,
        };
        self.last_imu_us = Some(t_us);
        let gyro_prev = self.last_gyro;
        self.last_accel_prev = self.last_accel;
        self.last_accel = a_m;
        self.last_gyro = w_m;
        if !self.att_init {
            if a_m.norm() > 0.5 * g {
                self.init_attitude(&a_m);
                self.rates_f = w_m;
                self.rate_lpf.reset(&w_m);
            }
            return;
        }
        if dt <= 0.0 {
            return;
        }
        // Noise monitors, as the complementary estimator's (flags only: the filter itself
        // keeps the accelerometer at its nominal noise).
        self.noise.note(
            &mut self.flags,
            &self.prm,
            t_us,
            &(a_m - self.last_accel_prev),
            &(w_m - gyro_prev),
        );

        // Nominal state.
        let w = w_m - self.bg;
        let a = a_m - self.ba;
        let r = *self.q.to_rotation_matrix().matrix();
        let acc_ned = r * a + Vector3::new(0.0, 0.0, g);
        self.pos += self.vel * dt + acc_ned * (0.5 * dt * dt);
        self.vel += acc_ned * dt;
        self.q *= math::quat_from_scaled_axis(w * dt);
        self.q.renormalize_fast();
        self.rates_f = self.rate_lpf.apply(&w);

        // Covariance: P ← F P Fᵀ + Q.
        let mut f = Mat15::identity();
        let i3 = Matrix3::identity();
        f.fixed_view_mut::<3, 3>(TH, TH)
            .copy_from(&(i3 - skew(&w) * dt));
        f.fixed_view_mut::<3, 3>(TH, BG).copy_from(&(-i3 * dt));
        f.fixed_view_mut::<3, 3>(VEL, TH)
            .copy_from(&(-r * skew(&a) * dt));
        f.fixed_view_mut::<3, 3>(VEL, BA).copy_from(&(-r * dt));
        f.fixed_view_mut::<3, 3>(POS, VEL).copy_from(&(i3 * dt));
        self.p = f * self.p * f.transpose();
        let qa = (self.np.gyr_noise_radps * dt).powi(2);
        let qv = (self.np.acc_noise_mps2 * dt).powi(2);
        let qbg = (self.np.gyr_bias_noise_radps2 * dt).powi(2);
        let qba = (self.np.acc_bias_noise_mps3 * dt).powi(2);
        for k in 0..3 {
            self.p[(TH + k, TH + k)] += qa;
            self.p[(VEL + k, VEL + k)] += qv;
            self.p[(BG + k, BG + k)] += qbg;
            self.p[(BA + k, BA + k)] += qba;
        }

        // Magnetic heading.
        if let Some(m) = self.mag_pending.take() {
            let mn = m.norm();
            if self.mag_ref_norm <= 0.0 {
                self.mag_ref_norm = mn;
            }
            let r = *self.q.to_rotation_matrix().matrix();
            let m_ned = r * m;
            if mn > 0.7 * self.mag_ref_norm
                && mn < 1.3 * self.mag_ref_norm
                && math::hypot(m_ned.x, m_ned.y) > 1e-6
            {
                // Estimated minus measured heading; the heading's error is the down
                // component of the attitude error rotated to NED.
                let e = wrap_pi(math::atan2(m_ned.y, m_ned.x) - self.prm.mag_declination_rad);
                let mut h = Vec15::zeros();
                for k in 0..3 {
                    h[TH + k] = r[(2, k)];
                }
                let rv = self.np.head_noise_rad.powi(2);
                let s = self.innov_var(&h, rv);
                if e * e <= self.np.hdg_gate_sd.powi(2) * s {
                    self.fuse(&h, -e, rv);
                }
            }
        }

        // The accelerometer magnitude's decaying envelope (peak hold, time constant
        // `acc_mag_tau_s`).
        let beta = 1.0 - (dt / self.np.acc_mag_tau_s.max(1e-3)).clamp(0.0, 1.0);
        self.acc_mag_filt = a_m.norm().max(beta * self.acc_mag_filt);

        // Without GPS aiding: hold the horizontal position (EKF2's fake position) and observe
        // the tilt from the accelerometer's direction while the vehicle does not accelerate
        // much (EKF2's gravity fusion). With GPS aiding neither.
        if self.aiding() {
            self.noaid_hold = None;
        } else {
            let acc_ok = self.acc_mag_filt > 0.9 * g && self.acc_mag_filt < 1.1 * g;
            if (acc_ok || self.on_ground) && a.norm() > 1e-6 {
                self.fuse_gravity(&(a / a.norm()));
            }
            let every_us = (NOAID_FUSE_INTERVAL_S * 1e6) as u64;
            let (hold, last) = *self
                .noaid_hold
                .get_or_insert((Vector2::new(self.pos.x, self.pos.y), t_us));
            if t_us.saturating_sub(last) >= every_us {
                // At rest on the ground EKF2 fuses it at 1 cm to level quickly.
                let sd = if self.on_ground {
                    0.01
                } else {
                    self.np.noaid_noise_m.max(1.0)
                };
                let rv = sd * sd;
                for k in 0..2 {
                    let y = hold[k] - self.pos[k];
                    self.fuse(&unit(POS + k), y, rv);
                }
                self.noaid_hold = Some((hold, t_us));
            }
        }
    }

    /// Fuses the measured specific-force direction `u_meas` (body, unit) against the
    /// predicted "up" direction in the body frame, axis by axis; each axis passes a gate of
    /// 0.25 of its innovation's standard deviation (EKF2's) or is skipped.
    fn fuse_gravity(&mut self, u_meas: &Vector3<f64>) {
        let rv = self.np.grav_noise.powi(2).max(1e-4);
        let mut fused = false;
        for k in 0..3 {
            // Predicted specific-force direction: −(down) in the body frame; with the true
            // attitude q ⊗ exp(δθ) it is u + [u]× δθ.
            let u = self
                .q
                .inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
            let row = skew(&u).row(k).transpose();
            let mut h = Vec15::zeros();
            for j in 0..3 {
                h[TH + j] = row[j];
            }
            let y = u_meas[k] - u[k];
            let s = self.innov_var(&h, rv);
            if y * y <= 0.25 * 0.25 * s {
                self.fuse(&h, y, rv);
                fused = true;
            }
        }
        if fused {
            self.gravity_fusions += 1;
        }
    }

    pub fn on_baro(&mut self, t_us: u64, b: &BaroSample) {
        let same = b.pressure_alt_m == self.last_baro_m;
        self.last_baro_m = b.pressure_alt_m;
        self.note_sample(Sensor::Baro, t_us, same, 100);
        let h = unit(POS + 2);
        if self.on_ground {
            // As the complementary estimator: the reference is the running mean on the
            // ground, and the height there is zero.
            self.baro_ref_n += 1;
            let n = self.baro_ref_n as f64;
            let r = self.baro_ref_m.get_or_insert(b.pressure_alt_m);
            *r += (b.pressure_alt_m - *r) / n;
            if self.att_init {
                let y = -self.pos.z;
                self.fuse(&h, y, 0.05 * 0.05);
            }
            return;
        }
        let r0 = *self.baro_ref_m.get_or_insert(b.pressure_alt_m);
        if !self.att_init || self.flags.is_flagged(Sensor::Baro) {
            return;
        }
        let z = -(b.pressure_alt_m - r0);
        let rv = self.np.baro_noise_m.powi(2);
        let y = z - self.pos.z;
        let s = self.innov_var(&h, rv);
        if y * y <= self.np.baro_gate_sd.powi(2) * s {
            self.fuse(&h, y, rv);
            self.baro_rejects = 0;
        } else {
            self.baro_rejects += 1;
            if self.baro_rejects >= self.prm.reject_count_baro {
                self.flags
                    .raise(Sensor::Baro, t_us, FlagReason::Inconsistent);
            }
        }
    }

    pub fn on_gps(&mut self, t_us: u64, s: &GpsSample) {
        let same = (s.lat_deg, s.lon_deg) == self.last_gps;
        self.last_gps = (s.lat_deg, s.lon_deg);
        self.note_sample(Sensor::Gps, t_us, same, 25);
        // EKF2's receiver checks, as the complementary estimator applies them: a failing fix
        // is skipped whole; a passing one is used once the last failure is half the health
        // time old; after the reset time-out without a passing fix GPS fusion stops, and it
        // starts again at the next usable fix with position and velocity reset to it.
        if !self.gnss.admit(&self.prm, &mut self.flags, t_us, s) {
            return;
        }
        if !self.att_init {
            return;
        }
        let home = self.home.get_or_insert((s.lat_deg, s.lon_deg, s.alt_msl_m));
        if self.on_ground {
            self.home_n += 1;
            let k = 1.0 / self.home_n as f64;
            home.0 += (s.lat_deg - home.0) * k;
            home.1 += (s.lon_deg - home.1) * k;
            home.2 += (s.alt_msl_m - home.2) * k;
        }
        let (lat0, lon0, _) = *home;
        const R_EARTH_M: f64 = 6_378_137.0;
        let n = (s.lat_deg - lat0).to_radians() * R_EARTH_M;
        let e = (s.lon_deg - lon0).to_radians() * R_EARTH_M * math::cos(lat0.to_radians());
        if self.flags.is_flagged(Sensor::Gps) {
            return;
        }
        let rp = s.eph_m.max(self.np.gps_pos_noise_m).powi(2);
        let rv = self.np.gps_vel_noise_mps.powi(2);
        if self.gps_started_us.is_none() {
            // First fix: start the horizontal position at it.
            self.reset_state(POS, n, rp);
            self.reset_state(POS + 1, e, rp);
            self.hpos_fused_us = t_us;
            self.hvel_fused_us = t_us;
            self.gps_started_us = Some(t_us);
            self.gnss.fusing = true;
            return;
        }
        if !self.gnss.fusing {
            // GPS fusion starts again: position and velocity reset to the fix.
            self.reset_state(POS, n, rp);
            self.reset_state(POS + 1, e, rp);
            for k in 0..3 {
                self.reset_state(VEL + k, s.vel_ned_mps[k], rv);
            }
            self.hpos_fused_us = t_us;
            self.hvel_fused_us = t_us;
            self.gps_started_us = Some(t_us);
            self.gnss.fusing = true;
            return;
        }
        let pg = self.prm.gps_pos_gate_sigma.max(1.0);
        let vg = self.prm.gps_vel_gate_sigma.max(1.0);
        let zp = [n, e];
        let pos_pass = (0..2).all(|k| {
            let y = zp[k] - self.pos[k];
            y * y <= pg * pg * self.innov_var(&unit(POS + k), rp)
        });
        let vel_pass = (0..3).all(|k| {
            let y = s.vel_ned_mps[k] - self.vel[k];
            y * y <= vg * vg * self.innov_var(&unit(VEL + k), rv)
        });
        if vel_pass {
            for k in 0..3 {
                let y = s.vel_ned_mps[k] - self.vel[k];
                self.fuse(&unit(VEL + k), y, rv);
            }
            self.hvel_fused_us = t_us;
        }
        if pos_pass {
            for (k, z) in zp.iter().enumerate() {
                let y = z - self.pos[k];
                self.fuse(&unit(POS + k), y, rp);
            }
            self.hpos_fused_us = t_us;
        }
        // The complementary estimator's time-outs: neither fused for the reset time-out, or
        // the position for twice it: position and velocity reset to the fix.
        let reset_us = (self.prm.gps_reset_timeout_s.max(0.0) * 1e6) as u64;
        let pos_out = t_us.saturating_sub(self.hpos_fused_us);
        let vel_out = t_us.saturating_sub(self.hvel_fused_us);
        if (pos_out > reset_us && vel_out > reset_us) || pos_out > 2 * reset_us {
            self.reset_state(POS, n, rp);
            self.reset_state(POS + 1, e, rp);
            for k in 0..3 {
                self.reset_state(VEL + k, s.vel_ned_mps[k], rv);
            }
            self.hpos_fused_us = t_us;
            self.hvel_fused_us = t_us;
            self.gps_resets += 1;
        }
        self.gps_started_us = Some(t_us);
    }
}

/// Which estimator the built-in autopilot flies with: PX4's `SYS_MC_EST_GROUP`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorGroup {
    /// The complementary attitude filter with per-axis position filters ([`Estimator`]):
    /// the default, and `SYS_MC_EST_GROUP` = 1 (PX4's Q attitude estimator with the local
    /// position estimator, the same family).
    #[default]
    Complementary,
    /// The error-state Kalman filter ([`Eskf`]): `SYS_MC_EST_GROUP` = 2 (PX4's EKF2).
    Eskf,
}

impl EstimatorGroup {
    /// The group of a `SYS_MC_EST_GROUP` value (1 or 2; `None` for any other).
    pub fn from_px4(v: f64) -> Option<EstimatorGroup> {
        if v == 1.0 {
            Some(EstimatorGroup::Complementary)
        } else if v == 2.0 {
            Some(EstimatorGroup::Eskf)
        } else {
            None
        }
    }
}

/// The selected estimator, behind the one interface the autopilot reads.
#[derive(Debug, Clone)]
pub enum Navigator {
    Complementary(Box<Estimator>),
    Eskf(Box<Eskf>),
}

macro_rules! each {
    ($s:expr, $e:ident => $body:expr) => {
        match $s {
            Navigator::Complementary($e) => $body,
            Navigator::Eskf($e) => $body,
        }
    };
}

impl Navigator {
    pub fn new(group: EstimatorGroup, prm: EstimatorParams, np: EskfParams) -> Navigator {
        match group {
            EstimatorGroup::Complementary => {
                Navigator::Complementary(Box::new(Estimator::new(prm)))
            }
            EstimatorGroup::Eskf => Navigator::Eskf(Box::new(Eskf::new(prm, np))),
        }
    }
    pub fn estimate(&self) -> Estimate {
        each!(self, e => e.estimate())
    }
    pub fn flags(&self) -> &SensorFlags {
        each!(self, e => e.flags())
    }
    pub fn gps_resets(&self) -> u32 {
        each!(self, e => e.gps_resets())
    }
    pub fn set_on_ground(&mut self, on_ground: bool) {
        each!(self, e => e.set_on_ground(on_ground))
    }
    pub fn check_timeouts(&mut self, t_us: u64) {
        each!(self, e => e.check_timeouts(t_us))
    }
    pub fn on_imu(&mut self, t_us: u64, s: &ImuSample) {
        each!(self, e => e.on_imu(t_us, s))
    }
    pub fn on_mag(&mut self, t_us: u64, s: &MagSample) {
        each!(self, e => e.on_mag(t_us, s))
    }
    pub fn on_baro(&mut self, t_us: u64, s: &BaroSample) {
        each!(self, e => e.on_baro(t_us, s))
    }
    pub fn on_gps(&mut self, t_us: u64, s: &GpsSample) {
        each!(self, e => e.on_gps(t_us, s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.80665;
    /// The magnetic field at the test site (NED, gauss): north and down components.
    const MAG_NED: [f64; 3] = [0.2, 0.0, 0.4];

    /// Deterministic normal samples (LCG + Box–Muller).
    struct Normal(u64);
    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn next(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * math::ln(u)).sqrt() * math::cos(std::f64::consts::TAU * v)
        }
    }

    /// What one still-hover run gives: the estimate at the end and, after `stats_from_s`, the
    /// standard deviation of the estimated roll and pitch (deg), the largest attitude error
    /// (deg), horizontal position error (m) and velocity error (m/s).
    struct Run {
        end: Estimate,
        tilt_std_deg: f64,
        att_err_max_deg: f64,
        pos_err_max_m: f64,
        vel_err_max_mps: f64,
        /// Per GPS sample in the air: (t_s, horizontal_valid, north estimate, GPS flagged).
        gps_seen: Vec<(f64, bool, f64, bool)>,
        /// Gravity observations fused from `stats_from_s` on (ESKF).
        gravity_fusions_in_stats: u64,
        filter: Navigator,
    }

    fn gravity_fusions(f: &Navigator) -> u64 {
        match f {
            Navigator::Eskf(e) => e.gravity_fusions(),
            Navigator::Complementary(_) => 0,
        }
    }

    struct Setup {
        group: EstimatorGroup,
        imu_hz: f64,
        end_s: f64,
        stats_from_s: f64,
        /// Accelerometer white noise (m/s², 1σ per sample, every axis) from `noise_from_s`.
        acc_noise_mps2: f64,
        noise_from_s: f64,
        gyro_bias_radps: [f64; 3],
        /// The fix's north offset (m) and north velocity (m/s) at a time.
        fix: fn(f64) -> (f64, f64),
        /// The receiver loses its fix from this time on (s) …
        fix_lost_from_s: f64,
        /// … and has it again from this time on (s).
        fix_back_from_s: f64,
        seed: u64,
    }

    impl Default for Setup {
        fn default() -> Self {
            Setup {
                group: EstimatorGroup::Eskf,
                imu_hz: 250.0,
                end_s: 40.0,
                stats_from_s: 20.0,
                acc_noise_mps2: 0.0,
                noise_from_s: 0.0,
                gyro_bias_radps: [0.0; 3],
                fix: |_| (0.0, 0.0),
                fix_lost_from_s: f64::INFINITY,
                fix_back_from_s: f64::INFINITY,
                seed: 1,
            }
        }
    }

    /// The vehicle at rest (level, heading north) 2 s on the ground then in the air; IMU at
    /// `imu_hz` with a little sensor noise (0.05 m/s², 0.003 rad/s), GPS at 10 Hz, barometer
    /// and magnetometer at 50 Hz.
    fn hover(s: &Setup) -> Run {
        let prm = EstimatorParams {
            imu_rate_hz: s.imu_hz,
            ..EstimatorParams::default()
        };
        let mut f = Navigator::new(s.group, prm, EskfParams::default());
        let mut rng = Normal(s.seed);
        let dt_us = (1e6 / s.imu_hz) as u64;
        let n = (s.end_s * 1e6) as u64 / dt_us;
        let (mut rs, mut rs2, mut ps, mut ps2, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut att_max, mut pos_max, mut vel_max): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let mut gps_seen = vec![];
        let mut grav0 = None;
        let (mut next_gps, mut next_50) = (0u64, 0u64);
        for i in 0..=n {
            let t_us = i * dt_us;
            let t_s = t_us as f64 * 1e-6;
            f.set_on_ground(t_s < 2.0);
            if t_us >= next_50 {
                next_50 += 20_000;
                f.on_mag(
                    t_us,
                    &MagSample {
                        field_gauss: Vector3::from(MAG_NED)
                            + Vector3::new(1e-3, 0.0, 0.0) * rng.next(),
                    },
                );
                f.on_baro(
                    t_us,
                    &BaroSample {
                        pressure_pa: 101_000.0,
                        pressure_alt_m: 50.0 + 0.05 * rng.next(),
                        temperature_c: 20.0,
                    },
                );
            }
            if t_us >= next_gps {
                next_gps += 100_000;
                let (dn_m, vn_mps) = (s.fix)(t_s);
                let dn_m = dn_m + 0.02 * rng.next();
                f.on_gps(
                    t_us,
                    &GpsSample {
                        lat_deg: 30.0 + (dn_m / 6_378_137.0).to_degrees(),
                        lon_deg: 114.0,
                        alt_msl_m: 50.0,
                        vel_ned_mps: Vector3::new(vn_mps + 0.02 * rng.next(), 0.0, 0.0),
                        fix_type: if t_s < s.fix_lost_from_s || t_s >= s.fix_back_from_s {
                            3
                        } else {
                            0
                        },
                        satellites: 10,
                        eph_m: 0.5,
                        epv_m: 0.8,
                    },
                );
                if t_s >= 2.0 {
                    let est = f.estimate();
                    gps_seen.push((
                        t_s,
                        est.horizontal_valid,
                        est.pos_ned_m.x,
                        f.flags().is_flagged(Sensor::Gps),
                    ));
                }
            }
            let an = if t_s >= s.noise_from_s {
                s.acc_noise_mps2
            } else {
                0.0
            };
            let acc = Vector3::new(0.0, 0.0, -G)
                + Vector3::new(rng.next(), rng.next(), rng.next())
                    * (0.05f64.powi(2) + an * an).sqrt();
            let gyro = Vector3::from(s.gyro_bias_radps)
                + Vector3::new(rng.next(), rng.next(), rng.next()) * 0.003;
            f.on_imu(
                t_us,
                &ImuSample {
                    accel_mps2: acc,
                    gyro_radps: gyro,
                },
            );
            f.check_timeouts(t_us);
            if t_s >= s.stats_from_s {
                grav0.get_or_insert(gravity_fusions(&f));
                let e = f.estimate();
                let (r, p, _) = math::euler_angles(&e.att);
                let (r, p) = (r.to_degrees(), p.to_degrees());
                rs += r;
                rs2 += r * r;
                ps += p;
                ps2 += p * p;
                m += 1.0;
                // The rotation angle of the estimate (truth: level, north).
                let q = e.att.quaternion();
                let angle = 2.0 * math::atan2(q.imag().norm(), q.w.abs());
                att_max = att_max.max(angle.to_degrees());
                pos_max = pos_max.max(math::hypot(e.pos_ned_m.x - (s.fix)(t_s).0, e.pos_ned_m.y));
                vel_max = vel_max.max(e.vel_ned_mps.norm());
            }
        }
        let var = |s: f64, s2: f64| (s2 / m - (s / m).powi(2)).max(0.0);
        Run {
            end: f.estimate(),
            tilt_std_deg: (0.5 * (var(rs, rs2) + var(ps, ps2))).sqrt(),
            att_err_max_deg: att_max,
            pos_err_max_m: pos_max,
            vel_err_max_mps: vel_max,
            gps_seen,
            gravity_fusions_in_stats: gravity_fusions(&f) - grav0.unwrap_or(0),
            filter: f,
        }
    }

    #[test]
    fn hover_with_clean_sensors_keeps_attitude_and_position_errors_small() {
        let r = hover(&Setup::default());
        eprintln!(
            "attitude error ≤ {:.3}°, position ≤ {:.3} m, velocity ≤ {:.3} m/s, tilt std {:.4}°",
            r.att_err_max_deg, r.pos_err_max_m, r.vel_err_max_mps, r.tilt_std_deg
        );
        assert!(r.end.valid && r.end.horizontal_valid);
        assert!(r.att_err_max_deg < 0.5, "{}", r.att_err_max_deg);
        assert!(r.pos_err_max_m < 0.5, "{}", r.pos_err_max_m);
        assert!(r.vel_err_max_mps < 0.2, "{}", r.vel_err_max_mps);
        assert!(r.end.eph_m > 0.0 && r.end.eph_m < 1.0, "{}", r.end.eph_m);
        assert_eq!(r.filter.flags().mask(), 0, "no sensor flagged");
    }

    #[test]
    fn gyroscope_biases_are_learnt_and_the_heading_holds() {
        let b = [0.01, -0.008, 0.012];
        let r = hover(&Setup {
            gyro_bias_radps: b,
            end_s: 90.0,
            stats_from_s: 60.0,
            ..Setup::default()
        });
        let Navigator::Eskf(f) = &r.filter else {
            panic!("ESKF selected")
        };
        let bg = f.biases().0;
        eprintln!(
            "gyro bias {bg:?} (true {b:?}), attitude error ≤ {:.3}°",
            r.att_err_max_deg
        );
        for k in 0..3 {
            assert!(
                (bg[k] - b[k]).abs() < 0.002,
                "axis {k}: {} vs {}",
                bg[k],
                b[k]
            );
        }
        assert!(r.att_err_max_deg < 1.0, "{}", r.att_err_max_deg);
    }

    #[test]
    fn accelerometer_noise_makes_the_tilt_estimate_jitter_while_gps_corrects() {
        // 3 m/s² per sample from 20 s (RflySim gain ≈ 13 on the data set's vehicle): each
        // noisy sample moves the velocity, GPS velocity fusion pulls it back and the tilt
        // with it through the velocity–tilt covariance. The complementary filter on the same
        // samples barely tilts (its accelerometer correction is direction-only and slow).
        let noisy = Setup {
            acc_noise_mps2: 3.0,
            noise_from_s: 20.0,
            end_s: 40.0,
            stats_from_s: 21.0,
            ..Setup::default()
        };
        let clean = hover(&Setup {
            stats_from_s: 21.0,
            ..Setup::default()
        });
        let eskf = hover(&noisy);
        let compl = hover(&Setup {
            group: EstimatorGroup::Complementary,
            ..noisy
        });
        eprintln!(
            "tilt std: ESKF clean {:.4}°, noisy {:.4}°; complementary noisy {:.4}°; ESKF noisy \
             position error ≤ {:.3} m, velocity ≤ {:.3} m/s",
            clean.tilt_std_deg,
            eskf.tilt_std_deg,
            compl.tilt_std_deg,
            eskf.pos_err_max_m,
            eskf.vel_err_max_mps
        );
        assert!(eskf.tilt_std_deg > 3.0 * clean.tilt_std_deg);
        assert!(eskf.tilt_std_deg > 0.1, "{}", eskf.tilt_std_deg);
        assert!(eskf.tilt_std_deg > compl.tilt_std_deg);
        assert!(eskf.pos_err_max_m < 3.0, "GPS bounds the position");
        assert!(eskf.att_err_max_deg < 5.0, "GPS bounds the tilt");
    }

    #[test]
    fn without_gps_the_accelerometer_direction_keeps_the_tilt() {
        // Gyro biases and the fix lost at 20 s: EKF2 fuses gravity only without horizontal
        // aiding. While GPS aids, none is fused; after the loss the tilt stays within a degree
        // for 40 s (a gyro bias of 0.01 rad/s unobserved would tilt it by 20° in that time).
        let b = [0.01, -0.008, 0.0];
        let aided = hover(&Setup {
            gyro_bias_radps: b,
            stats_from_s: 10.0,
            end_s: 20.0,
            ..Setup::default()
        });
        assert_eq!(
            aided.gravity_fusions_in_stats, 0,
            "no gravity fusion with GPS"
        );
        let lost = hover(&Setup {
            gyro_bias_radps: b,
            fix_lost_from_s: 20.0,
            stats_from_s: 21.0,
            end_s: 60.0,
            ..Setup::default()
        });
        eprintln!(
            "GPS lost: {} gravity fusions, attitude error ≤ {:.3}°, horizontal valid {}",
            lost.gravity_fusions_in_stats, lost.att_err_max_deg, lost.end.horizontal_valid
        );
        assert!(lost.gravity_fusions_in_stats > 1000);
        assert!(!lost.end.horizontal_valid);
        let (r, p, _) = math::euler_angles(&lost.end.att);
        assert!(
            r.abs().max(p.abs()).to_degrees() < 1.0,
            "tilt {r} {p} rad after 40 s without GPS"
        );
    }

    /// When the fix jumps (s): late enough for the gyroscope biases to be learnt (their
    /// initial uncertainty, 0.1 rad/s, would otherwise grow the velocity's variance within
    /// seconds of dead reckoning until a 4 m/s innovation passes).
    const JUMP_S: f64 = 20.0;

    /// The fix jumps 50 m north at `JUMP_S` and moves at 4 m/s from then on: both the position
    /// and the velocity innovations are far beyond 5 standard deviations (`EKF2_GPS_V_NOISE`
    /// 0.3 m/s alone makes 4 m/s 13 of them).
    fn jump(t_s: f64) -> (f64, f64) {
        if t_s < JUMP_S {
            (0.0, 0.0)
        } else {
            (50.0 + 4.0 * (t_s - JUMP_S), 4.0)
        }
    }

    #[test]
    fn a_gps_jump_fails_the_gates_is_not_fused_and_resets_after_the_time_out() {
        // Last fusion at JUMP_S − 0.1 s: invalid EKF2_NOAID_TOUT (5 s) later, reset to the fix
        // 7 s later (reset_timeout_max), then valid again at the fix.
        let last = JUMP_S - 0.1;
        let r = hover(&Setup {
            fix: jump,
            end_s: JUMP_S + 9.0,
            stats_from_s: JUMP_S + 9.0,
            ..Setup::default()
        });
        for &(t, valid, pn, flagged) in &r.gps_seen {
            assert!(!flagged, "GPS flagged at {t} s");
            if (JUMP_S..last + 6.95).contains(&t) {
                assert!(
                    pn.abs() < 1.0,
                    "{t} s: north {pn} m: a rejected fix was fused"
                );
            }
            if t < last + 4.95 {
                assert!(valid, "{t} s: invalid before EKF2_NOAID_TOUT");
            }
            if (last + 5.05..last + 6.95).contains(&t) {
                assert!(!valid, "{t} s: valid past EKF2_NOAID_TOUT");
            }
            if t > last + 7.15 {
                assert!(valid, "{t} s: not valid after the reset");
                assert!((pn - jump(t).0).abs() < 1.0, "{t} s: {pn} m");
            }
        }
        assert_eq!(r.filter.gps_resets(), 1);
    }

    #[test]
    fn both_estimators_skip_fixes_failing_the_receiver_checks_and_use_them_again_after_the_health_time()
     {
        // No 3D fix from 20 s to 30 s: the fixes are skipped (GPS noted, not flagged), the
        // position is invalid EKF2_NOAID_TOUT (5 s) after the last fused fix; passing fixes are
        // used again once the last failing one is half of EKF2_REQ_GPS_H (10 s) old, at 35 s,
        // with position and velocity reset to the fix.
        for group in [EstimatorGroup::Complementary, EstimatorGroup::Eskf] {
            let r = hover(&Setup {
                group,
                fix_lost_from_s: 20.0,
                fix_back_from_s: 30.0,
                end_s: 40.0,
                stats_from_s: 40.0,
                ..Setup::default()
            });
            for &(t, valid, _, flagged) in &r.gps_seen {
                assert!(!flagged, "{group:?}: GPS flagged at {t} s");
                if (3.0..24.85).contains(&t) {
                    assert!(
                        valid,
                        "{group:?}: invalid at {t} s, before the no-aid time-out"
                    );
                }
                if (25.05..34.85).contains(&t) {
                    assert!(
                        !valid,
                        "{group:?}: valid at {t} s, before the health time passed"
                    );
                }
                if t > 35.05 {
                    assert!(valid, "{group:?}: not valid again at {t} s");
                }
            }
            assert_eq!(
                r.filter.flags().first_flag_us(Sensor::Gps),
                Some(20_000_000),
                "{group:?}: the first failing fix is recorded"
            );
        }
    }

    #[test]
    fn the_same_samples_give_the_same_bits() {
        let s = Setup {
            acc_noise_mps2: 2.0,
            noise_from_s: 10.0,
            end_s: 20.0,
            stats_from_s: 10.0,
            ..Setup::default()
        };
        let (a, b) = (hover(&s), hover(&s));
        assert_eq!(a.end, b.end);
        assert_eq!(a.tilt_std_deg.to_bits(), b.tilt_std_deg.to_bits());
        let c = hover(&Setup { seed: 2, ..s });
        assert_ne!(a.end, c.end, "another noise draw gives another estimate");
    }

    #[test]
    fn sys_mc_est_group_maps_px4_values() {
        assert_eq!(
            EstimatorGroup::from_px4(1.0),
            Some(EstimatorGroup::Complementary)
        );
        assert_eq!(EstimatorGroup::from_px4(2.0), Some(EstimatorGroup::Eskf));
        assert_eq!(EstimatorGroup::from_px4(3.0), None);
        assert_eq!(EstimatorGroup::default(), EstimatorGroup::Complementary);
    }
}
