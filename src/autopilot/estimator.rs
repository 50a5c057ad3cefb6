//! State estimation from sensor samples only (never ground truth).
//!
//! * Attitude: a Mahony complementary filter. The gyroscope is integrated; the accelerometer
//!   direction corrects tilt and the magnetometer's horizontal direction corrects yaw. The
//!   accelerometer correction is gated on the specific-force norm (|‖a‖ − g| small: the
//!   vehicle is not accelerating hard). A gyro-only attitude drifts without bound, so after
//!   `gyro_only_max_s` of continuous rejection the accelerometer is trusted again (as an EKF
//!   keeps fusing it) and flagged as suspect.
//! * Position/velocity: one two-state Kalman filter per NED axis, driven by the rotated,
//!   gravity-compensated accelerometer, corrected by GPS position/velocity and (down axis)
//!   barometric height. Every measurement passes an innovation check (normalised innovation
//!   squared ≤ gate²); a sensor whose samples keep failing it, stop arriving, freeze, or
//!   grow noisy is flagged as faulty with the time of detection.

use super::filters::Butterworth2;
use crate::basics::math;
use crate::fault::Sensor;
use crate::signals::{BaroSample, GpsSample, ImuSample, MagSample};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Tuning of the estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorParams {
    pub gravity_mps2: f64,
    /// Magnetic declination at the site (rad, east positive).
    pub mag_declination_rad: f64,
    /// Mahony proportional gains (rad/s per unit error) for accelerometer and magnetometer.
    pub kp_acc: f64,
    pub kp_mag: f64,
    /// Mahony integral gain (gyro bias), and its limit (rad/s).
    pub ki_bias: f64,
    pub gyro_bias_max_radps: f64,
    /// Accelerometer correction gate on |‖a‖ − g| (m/s²).
    pub acc_gate_mps2: f64,
    /// Longest gyro-only stretch before the accelerometer is trusted again (s).
    pub gyro_only_max_s: f64,
    /// Nominal accelerometer noise for the position filters (m/s², 1σ).
    pub accel_sigma_mps2: f64,
    /// Whether the position filters' accelerometer noise rises with the measured variance
    /// (the built-in's own behaviour: a noisy accelerometer is weighted down). Off, the
    /// accelerometer keeps the weight `accel_sigma_mps2` gives it, as PX4's EKF2 keeps
    /// `EKF2_ACC_NOISE`.
    pub accel_sigma_adaptive: bool,
    /// Innovation gate in standard deviations.
    pub innovation_gate_sigma: f64,
    /// Consecutive rejected samples after which a sensor is flagged.
    pub reject_count_gps: u32,
    pub reject_count_baro: u32,
    /// Noise-variance thresholds for flagging: accelerometer (m/s²)², gyroscope (rad/s)².
    pub accel_noise_var_limit: f64,
    pub gyro_noise_var_limit: f64,
    /// Least usable GPS: fix type and satellites.
    pub gps_min_fix: u8,
    pub gps_min_sats: u8,
    /// The IMU's sample rate (Hz): the rate filter is designed for it.
    pub imu_rate_hz: f64,
    /// Low-pass cutoff of the body rates given to the controllers (Hz; PX4's
    /// `IMU_GYRO_CUTOFF`, second-order Butterworth; 0 or ≥ half the IMU rate: none).
    pub gyro_cutoff_hz: f64,
}

impl Default for EstimatorParams {
    fn default() -> Self {
        EstimatorParams {
            gravity_mps2: 9.80665,
            mag_declination_rad: 0.0,
            kp_acc: 0.2,
            kp_mag: 0.4,
            ki_bias: 0.02,
            gyro_bias_max_radps: 0.05,
            acc_gate_mps2: 2.5,
            gyro_only_max_s: 2.0,
            accel_sigma_mps2: 0.35,
            accel_sigma_adaptive: true,
            innovation_gate_sigma: 5.0,
            reject_count_gps: 5,
            reject_count_baro: 50,
            accel_noise_var_limit: 0.5,
            gyro_noise_var_limit: 0.02,
            gps_min_fix: 3,
            gps_min_sats: 6,
            imu_rate_hz: 500.0,
            gyro_cutoff_hz: 40.0,
        }
    }
}

/// Why a sensor was flagged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagReason {
    /// Samples stopped arriving.
    Dropout,
    /// Identical samples for too long.
    Frozen,
    /// Noise well above nominal.
    Noisy,
    /// Measurements keep failing the innovation check (or the accelerometer norm check).
    Inconsistent,
    /// GPS fix type or satellite count below the usable minimum.
    NoFix,
}

/// Per-sensor fault flags with the time each was first raised.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFlags {
    /// When each sensor (index = position in [`Sensor::ALL`]) was first flagged (µs).
    pub first_flag_us: [Option<u64>; 5],
    pub reason: [Option<FlagReason>; 5],
    /// Currently flagged.
    pub active: [bool; 5],
}

impl SensorFlags {
    fn idx(s: Sensor) -> usize {
        match s {
            Sensor::Accel => 0,
            Sensor::Gyro => 1,
            Sensor::Mag => 2,
            Sensor::Baro => 3,
            Sensor::Gps => 4,
        }
    }
    pub fn is_flagged(&self, s: Sensor) -> bool {
        self.active[Self::idx(s)]
    }
    pub fn first_flag_us(&self, s: Sensor) -> Option<u64> {
        self.first_flag_us[Self::idx(s)]
    }
    pub fn reason(&self, s: Sensor) -> Option<FlagReason> {
        self.reason[Self::idx(s)]
    }
    fn raise(&mut self, s: Sensor, t_us: u64, why: FlagReason) {
        let i = Self::idx(s);
        if !self.active[i] {
            self.active[i] = true;
            self.reason[i] = Some(why);
        }
        if self.first_flag_us[i].is_none() {
            self.first_flag_us[i] = Some(t_us);
        }
    }
    /// Bit i set = sensor `Sensor::ALL[i]` flagged.
    pub fn mask(&self) -> u8 {
        self.active
            .iter()
            .enumerate()
            .fold(0, |m, (i, &a)| if a { m | (1 << i) } else { m })
    }
}

/// Exponentially weighted mean/variance (cheap noise monitor).
#[derive(Debug, Clone, Copy, Default)]
struct Ewv {
    mean: f64,
    var: f64,
    init: bool,
}

impl Ewv {
    fn push(&mut self, x: f64, alpha: f64) {
        if !self.init {
            self.mean = x;
            self.var = 0.0;
            self.init = true;
            return;
        }
        let d = x - self.mean;
        self.mean += alpha * d;
        self.var = (1.0 - alpha) * (self.var + alpha * d * d);
    }
}

/// One axis of the position filter: state (position, velocity, accelerometer bias along
/// the axis). The bias state absorbs small tilt and accelerometer offsets (bounded by
/// `BIAS_MAX_MPS2`, so a gross accelerometer fault cannot be explained away).
#[derive(Debug, Clone, Copy)]
struct AxisKf {
    x: Vector3<f64>,
    p: Matrix3<f64>,
}

const BIAS_MAX_MPS2: f64 = 1.0;
const BIAS_WALK: f64 = 0.02;

impl AxisKf {
    fn new(p_var: f64, v_var: f64) -> AxisKf {
        AxisKf {
            x: Vector3::zeros(),
            p: Matrix3::new(p_var, 0.0, 0.0, 0.0, v_var, 0.0, 0.0, 0.0, 0.04),
        }
    }

    fn predict(&mut self, a: f64, dt: f64, sigma_a: f64) {
        let f = Matrix3::new(1.0, dt, -0.5 * dt * dt, 0.0, 1.0, -dt, 0.0, 0.0, 1.0);
        let acc = a - self.x[2];
        self.x = Vector3::new(
            self.x[0] + self.x[1] * dt + 0.5 * acc * dt * dt,
            self.x[1] + acc * dt,
            self.x[2],
        );
        let g = Vector3::new(0.5 * dt * dt, dt, 0.0);
        self.p = f * self.p * f.transpose() + g * g.transpose() * (sigma_a * sigma_a);
        self.p[(2, 2)] += BIAS_WALK * BIAS_WALK * dt;
    }

    /// Fuses a measurement of state `k` (0 = position, 1 = velocity) with variance `r`.
    /// Returns false (and changes nothing) if the innovation fails the gate.
    fn update(&mut self, k: usize, z: f64, r: f64, gate: f64) -> bool {
        let y = z - self.x[k];
        let s = self.p[(k, k)] + r;
        if y * y > gate * gate * s {
            return false;
        }
        let kg = Vector3::new(self.p[(0, k)] / s, self.p[(1, k)] / s, self.p[(2, k)] / s);
        self.x += kg * y;
        self.x[2] = self.x[2].clamp(-BIAS_MAX_MPS2, BIAS_MAX_MPS2);
        let row = Vector3::new(self.p[(k, 0)], self.p[(k, 1)], self.p[(k, 2)]);
        self.p -= kg * row.transpose();
        true
    }

    fn reset(&mut self, k: usize, z: f64, var: f64) {
        self.x[k] = z;
        for j in 0..3 {
            self.p[(k, j)] = 0.0;
            self.p[(j, k)] = 0.0;
        }
        self.p[(k, k)] = var;
    }
}

/// The estimator's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub att: UnitQuaternion<f64>,
    /// Bias-corrected body rates through the `gyro_cutoff_hz` low-pass (rad/s).
    pub rates_radps: Vector3<f64>,
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_mps: Vector3<f64>,
    /// Horizontal position/velocity usable (GPS fused and healthy).
    pub horizontal_valid: bool,
    /// Attitude initialised.
    pub valid: bool,
}

/// Attitude + position estimator.
#[derive(Debug, Clone)]
pub struct Estimator {
    prm: EstimatorParams,
    att: UnitQuaternion<f64>,
    gyro_bias: Vector3<f64>,
    rates_f: Vector3<f64>,
    rate_lpf: Butterworth2,
    att_init: bool,
    last_imu_us: Option<u64>,
    last_accel: Vector3<f64>,
    last_accel_prev: Vector3<f64>,
    acc_reject_since_us: Option<u64>,
    mag_pending: Option<Vector3<f64>>,
    mag_ref_norm: f64,
    kf: [AxisKf; 3],
    home: Option<(f64, f64, f64)>,
    baro_ref_m: Option<f64>,
    baro_ref_n: u32,
    home_n: u32,
    on_ground: bool,
    gps_rejects: u32,
    baro_rejects: u32,
    acc_axis: [Ewv; 3],
    gyro_diff: [Ewv; 3],
    last_gyro: Vector3<f64>,
    accel_var_est: f64,
    last_sample_us: [u64; 5],
    same_count: [u32; 5],
    last_baro_m: f64,
    last_mag: Vector3<f64>,
    last_gps: (f64, f64),
    flags: SensorFlags,
    gps_fused_us: Option<u64>,
    gps_vel_prev: Option<(u64, Vector3<f64>)>,
    gps_acc_ned: Vector3<f64>,
    gps_acc_us: Option<u64>,
    now_us: u64,
}

impl Estimator {
    pub fn new(prm: EstimatorParams) -> Estimator {
        Estimator {
            rate_lpf: Butterworth2::new(prm.imu_rate_hz, prm.gyro_cutoff_hz),
            prm,
            att: UnitQuaternion::identity(),
            gyro_bias: Vector3::zeros(),
            rates_f: Vector3::zeros(),
            att_init: false,
            last_imu_us: None,
            last_accel: Vector3::zeros(),
            last_accel_prev: Vector3::zeros(),
            acc_reject_since_us: None,
            mag_pending: None,
            mag_ref_norm: 0.0,
            kf: [
                AxisKf::new(1.0, 0.25),
                AxisKf::new(1.0, 0.25),
                AxisKf::new(1.0, 0.25),
            ],
            home: None,
            baro_ref_m: None,
            baro_ref_n: 0,
            home_n: 0,
            on_ground: true,
            gps_rejects: 0,
            baro_rejects: 0,
            acc_axis: [Ewv::default(); 3],
            gyro_diff: [Ewv::default(); 3],
            last_gyro: Vector3::zeros(),
            accel_var_est: 0.0,
            last_sample_us: [0; 5],
            same_count: [0; 5],
            last_baro_m: f64::NAN,
            last_mag: Vector3::zeros(),
            last_gps: (f64::NAN, f64::NAN),
            flags: SensorFlags::default(),
            gps_fused_us: None,
            gps_vel_prev: None,
            gps_acc_ned: Vector3::zeros(),
            gps_acc_us: None,
            now_us: 0,
        }
    }

    pub fn params(&self) -> &EstimatorParams {
        &self.prm
    }

    pub fn flags(&self) -> &SensorFlags {
        &self.flags
    }

    pub fn estimate(&self) -> Estimate {
        let gps_ok = !self.flags.is_flagged(Sensor::Gps)
            && self
                .gps_fused_us
                .is_some_and(|t| self.now_us.saturating_sub(t) < 1_000_000);
        Estimate {
            att: self.att,
            rates_radps: self.rates_f,
            pos_ned_m: Vector3::new(self.kf[0].x[0], self.kf[1].x[0], self.kf[2].x[0]),
            vel_ned_mps: Vector3::new(self.kf[0].x[1], self.kf[1].x[1], self.kf[2].x[1]),
            horizontal_valid: gps_ok,
            valid: self.att_init,
        }
    }

    /// Tells the estimator whether the vehicle sits on the ground (from the autopilot's
    /// land detector): there the barometer reference is learnt.
    pub fn set_on_ground(&mut self, on_ground: bool) {
        self.on_ground = on_ground;
    }

    /// Latest raw accelerometer sample (body FRD, m/s²).
    pub fn last_accel(&self) -> Vector3<f64> {
        self.last_accel
    }

    /// Checks sensor time-outs at `t_us` (call once per update).
    pub fn check_timeouts(&mut self, t_us: u64) {
        self.now_us = t_us;
        // IMU 50 ms, mag 0.5 s, baro 0.5 s, GPS 1 s.
        let limits = [50_000u64, 50_000, 500_000, 500_000, 1_000_000];
        for (i, s) in Sensor::ALL.iter().enumerate() {
            let last = self.last_sample_us[i];
            if t_us > 1_000_000 && t_us.saturating_sub(last) > limits[i] {
                self.flags.raise(*s, t_us, FlagReason::Dropout);
            }
        }
    }

    fn note_sample(&mut self, s: Sensor, t_us: u64, same: bool, limit: u32) {
        let i = SensorFlags::idx(s);
        self.last_sample_us[i] = t_us;
        if same {
            self.same_count[i] += 1;
            if self.same_count[i] >= limit {
                self.flags.raise(s, t_us, FlagReason::Frozen);
            }
        } else {
            self.same_count[i] = 0;
        }
    }

    /// Magnetometer sample: kept and fused with the next IMU step.
    pub fn on_mag(&mut self, t_us: u64, m: &MagSample) {
        let same = m.field_gauss == self.last_mag;
        self.last_mag = m.field_gauss;
        self.note_sample(Sensor::Mag, t_us, same, 50);
        self.mag_pending = Some(m.field_gauss);
    }

    /// IMU sample: attitude propagation and correction, then the position prediction.
    pub fn on_imu(&mut self, t_us: u64, imu: &ImuSample) {
        let same_a = imu.accel_mps2 == self.last_accel;
        let same_g = imu.gyro_radps == self.last_gyro;
        self.note_sample(Sensor::Accel, t_us, same_a, 100);
        self.note_sample(Sensor::Gyro, t_us, same_g, 100);
        let a = imu.accel_mps2;
        let w = imu.gyro_radps;
        let g = self.prm.gravity_mps2;
        let dt = match self.last_imu_us {
            Some(t0) if t_us > t0 => ((t_us - t0) as f64 * 1e-6).min(0.05),
            _ => 0.0,
        };
        self.last_imu_us = Some(t_us);
        let gyro_prev = self.last_gyro;
        self.last_accel_prev = self.last_accel;
        self.last_accel = a;
        self.last_gyro = w;

        if !self.att_init {
            if a.norm() > 0.5 * g {
                self.init_attitude(&a);
                self.rates_f = w;
                self.rate_lpf.reset(&w);
            }
            return;
        }
        if dt <= 0.0 {
            return;
        }

        // Noise monitors: variance of the sample-to-sample difference of each axis
        // (manoeuvres are smooth at the IMU rate, noise is not).
        let an = a.norm();
        let mut avar: f64 = 0.0;
        let mut gvar: f64 = 0.0;
        for k in 0..3 {
            self.acc_axis[k].push(a[k] - self.last_accel_prev[k], 0.01);
            avar = avar.max(self.acc_axis[k].var);
            self.gyro_diff[k].push(w[k] - gyro_prev[k], 0.01);
            gvar = gvar.max(self.gyro_diff[k].var);
        }
        self.accel_var_est = avar;
        if avar > self.prm.accel_noise_var_limit {
            self.flags.raise(Sensor::Accel, t_us, FlagReason::Noisy);
        }
        if gvar > self.prm.gyro_noise_var_limit {
            self.flags.raise(Sensor::Gyro, t_us, FlagReason::Noisy);
        }

        // Mahony correction terms in the body frame.
        let mut corr = Vector3::zeros();
        // Expected specific force (NED): the GPS-derived acceleration minus gravity, so that
        // sustained manoeuvres do not pull the tilt estimate (PX4's acceleration compensation).
        let gps_acc = match self.gps_acc_us {
            Some(ta)
                if t_us.saturating_sub(ta) < 500_000 && !self.flags.is_flagged(Sensor::Gps) =>
            {
                self.gps_acc_ned
            }
            _ => Vector3::zeros(),
        };
        let f_ref = gps_acc - Vector3::new(0.0, 0.0, g);
        let f_ref_n = f_ref.norm();
        let acc_ok = (an - f_ref_n).abs() < self.prm.acc_gate_mps2 && an > 1e-6;
        let acc_use = if acc_ok {
            self.acc_reject_since_us = None;
            true
        } else {
            let since = *self.acc_reject_since_us.get_or_insert(t_us);
            let long = (t_us - since) as f64 * 1e-6 > self.prm.gyro_only_max_s;
            if long {
                self.flags
                    .raise(Sensor::Accel, t_us, FlagReason::Inconsistent);
            }
            long && an > 1e-6
        };
        if acc_use {
            let up_est = self.att.inverse_transform_vector(&(f_ref / f_ref_n));
            corr += (a / an).cross(&up_est) * self.prm.kp_acc;
        }
        if let Some(m) = self.mag_pending.take() {
            let mn = m.norm();
            if self.mag_ref_norm <= 0.0 {
                self.mag_ref_norm = mn;
            }
            if mn > 0.7 * self.mag_ref_norm && mn < 1.3 * self.mag_ref_norm {
                let m_ned = self.att.transform_vector(&m);
                if math::hypot(m_ned.x, m_ned.y) > 1e-6 {
                    let err = wrap_pi(math::atan2(m_ned.y, m_ned.x) - self.prm.mag_declination_rad);
                    let w_ned = Vector3::new(0.0, 0.0, -err * self.prm.kp_mag);
                    corr += self.att.inverse_transform_vector(&w_ned);
                }
            }
        }
        self.gyro_bias -= corr * (self.prm.ki_bias * dt);
        let bmax = self.prm.gyro_bias_max_radps;
        self.gyro_bias = self.gyro_bias.map(|b| b.clamp(-bmax, bmax));
        let w_c = w - self.gyro_bias;
        let omega = w_c + corr;
        self.att *= math::quat_from_scaled_axis(omega * dt);
        self.att.renormalize_fast();
        // The controllers' rates: PX4's IMU_GYRO_CUTOFF low-pass on the corrected gyro (the
        // attitude above integrates it unfiltered, as PX4's estimator does).
        self.rates_f = self.rate_lpf.apply(&w_c);

        // Position prediction.
        let acc_ned = self.att.transform_vector(&a) + Vector3::new(0.0, 0.0, g);
        // Difference variance = 2σ² for white noise.
        let sigma = if self.prm.accel_sigma_adaptive {
            self.prm
                .accel_sigma_mps2
                .max((0.5 * self.accel_var_est).sqrt())
        } else {
            self.prm.accel_sigma_mps2
        };
        for k in 0..3 {
            self.kf[k].predict(acc_ned[k], dt, sigma);
        }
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
        self.att = math::quat_from_euler(roll, pitch, yaw);
        self.att_init = true;
    }

    /// Barometer sample: height (down axis) correction with an innovation check.
    pub fn on_baro(&mut self, t_us: u64, b: &BaroSample) {
        let same = b.pressure_alt_m == self.last_baro_m;
        self.last_baro_m = b.pressure_alt_m;
        self.note_sample(Sensor::Baro, t_us, same, 100);
        if self.on_ground {
            // On the ground the reference is the running mean of the samples (one noisy
            // sample would offset every height), and the height is zero.
            self.baro_ref_n += 1;
            let n = self.baro_ref_n as f64;
            let r = self.baro_ref_m.get_or_insert(b.pressure_alt_m);
            *r += (b.pressure_alt_m - *r) / n;
            if self.att_init {
                self.kf[2].update(0, 0.0, 0.05 * 0.05, f64::INFINITY);
            }
            return;
        }
        let r0 = *self.baro_ref_m.get_or_insert(b.pressure_alt_m);
        if !self.att_init || self.flags.is_flagged(Sensor::Baro) {
            return;
        }
        let z = -(b.pressure_alt_m - r0);
        let ok = self.kf[2].update(0, z, 0.1 * 0.1, self.prm.innovation_gate_sigma);
        if ok {
            self.baro_rejects = 0;
        } else {
            self.baro_rejects += 1;
            if self.baro_rejects >= self.prm.reject_count_baro {
                self.flags
                    .raise(Sensor::Baro, t_us, FlagReason::Inconsistent);
            }
        }
    }

    /// GPS sample: position/velocity corrections with innovation checks.
    pub fn on_gps(&mut self, t_us: u64, s: &GpsSample) {
        let same = (s.lat_deg, s.lon_deg) == self.last_gps;
        self.last_gps = (s.lat_deg, s.lon_deg);
        self.note_sample(Sensor::Gps, t_us, same, 25);
        if s.fix_type < self.prm.gps_min_fix || s.satellites < self.prm.gps_min_sats {
            self.flags.raise(Sensor::Gps, t_us, FlagReason::NoFix);
            return;
        }
        if !self.att_init {
            return;
        }
        let home = self.home.get_or_insert((s.lat_deg, s.lon_deg, s.alt_msl_m));
        if self.on_ground {
            // Home = running mean of the fixes while on the ground.
            self.home_n += 1;
            let k = 1.0 / self.home_n as f64;
            home.0 += (s.lat_deg - home.0) * k;
            home.1 += (s.lon_deg - home.1) * k;
            home.2 += (s.alt_msl_m - home.2) * k;
        }
        let (lat0, lon0, alt0) = *home;
        const R_EARTH_M: f64 = 6_378_137.0;
        let n = (s.lat_deg - lat0).to_radians() * R_EARTH_M;
        let e = (s.lon_deg - lon0).to_radians() * R_EARTH_M * math::cos(lat0.to_radians());
        let d = -(s.alt_msl_m - alt0);
        if self.flags.is_flagged(Sensor::Gps) {
            return;
        }
        let gate = self.prm.innovation_gate_sigma;
        // The receiver's eph is a conservative (≈2σ) figure.
        let rp = s.eph_m.max(0.1).powi(2);
        let rv = 0.15f64.powi(2);
        let mut ok = true;
        ok &= self.kf[0].update(0, n, rp, gate);
        ok &= self.kf[1].update(0, e, rp, gate);
        for k in 0..3 {
            ok &= self.kf[k].update(1, s.vel_ned_mps[k], rv, gate);
        }
        // GPS height: weak, it only bounds baro drift.
        self.kf[2].update(0, d, (3.0 * s.epv_m.max(0.4)).powi(2), gate);
        if ok {
            self.gps_rejects = 0;
            if let Some((tv, v0)) = self.gps_vel_prev {
                let dt = (t_us.saturating_sub(tv)) as f64 * 1e-6;
                if dt > 0.0 && dt <= 0.5 {
                    let a_raw = (s.vel_ned_mps - v0) / dt;
                    self.gps_acc_ned += (a_raw - self.gps_acc_ned) * 0.5;
                    self.gps_acc_us = Some(t_us);
                }
            }
            self.gps_vel_prev = Some((t_us, s.vel_ned_mps));
            self.gps_fused_us = Some(t_us);
        } else {
            self.gps_rejects += 1;
            if self.gps_rejects >= self.prm.reject_count_gps {
                self.flags
                    .raise(Sensor::Gps, t_us, FlagReason::Inconsistent);
            }
        }
        if self.gps_fused_us.is_none() {
            // First fix: start the horizontal filter at the fix.
            self.kf[0].reset(0, n, rp);
            self.kf[1].reset(0, e, rp);
            self.gps_fused_us = Some(t_us);
        }
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let mut x = a % std::f64::consts::TAU;
    if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    } else if x <= -std::f64::consts::PI {
        x += std::f64::consts::TAU;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu(a: [f64; 3], w: [f64; 3]) -> ImuSample {
        ImuSample {
            accel_mps2: Vector3::from(a),
            gyro_radps: Vector3::from(w),
        }
    }

    #[test]
    fn attitude_initialises_from_a_tilted_accelerometer() {
        let mut e = Estimator::new(EstimatorParams::default());
        let th: f64 = 0.2;
        let g = 9.80665;
        e.on_imu(
            0,
            &imu([g * math::sin(th), 0.0, -g * math::cos(th)], [0.0; 3]),
        );
        let (r, p, _) = math::euler_angles(&e.estimate().att);
        assert!(r.abs() < 1e-9 && (p - th).abs() < 1e-9, "{r} {p}");
    }

    #[test]
    fn a_gyro_rate_integrates_into_attitude() {
        let mut e = Estimator::new(EstimatorParams {
            kp_acc: 0.0,
            ..Default::default()
        });
        let g = 9.80665;
        for i in 0..=500u64 {
            e.on_imu(i * 2000, &imu([0.0, 0.0, -g], [0.0, 0.0, 0.5]));
        }
        let (_, _, y) = math::euler_angles(&e.estimate().att);
        assert!((y - 0.5).abs() < 0.01, "yaw {y}");
    }

    #[test]
    fn a_noisy_accelerometer_is_flagged() {
        let mut e = Estimator::new(EstimatorParams::default());
        let g = 9.80665;
        let mut x: u64 = 1;
        for i in 0..2000u64 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let n = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 20.0;
            e.on_imu(i * 2000, &imu([n, 0.0, -g + n * 0.5], [0.0; 3]));
        }
        assert!(e.flags().is_flagged(Sensor::Accel));
        assert_eq!(e.flags().reason(Sensor::Accel), Some(FlagReason::Noisy));
    }

    #[test]
    fn wrap_pi_maps_into_the_half_open_interval() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-12);
    }
}
