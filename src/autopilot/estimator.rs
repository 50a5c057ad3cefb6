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
//!   squared ≤ gate²). A barometer whose samples keep failing it, and any sensor whose samples
//!   stop arriving, freeze, or grow noisy, is flagged as faulty with the time of detection.
//! * GPS innovations as PX4's EKF2 treats them (docs/twin.md, "GPS innovation failure"): a fix
//!   whose horizontal position (both axes together) or velocity (all three axes together)
//!   fails its gate (`EKF2_GPS_P_GATE`, `EKF2_GPS_V_GATE`) is not fused, and GPS is never
//!   flagged for it. When neither has been fused for `gps_reset_timeout_s` (EKF2's
//!   `reset_timeout_max`, 7 s), or the position for twice that, the horizontal position and
//!   the velocity are reset to the fix. The horizontal estimate is valid while position or
//!   velocity was fused within `noaid_timeout_s` (`EKF2_NOAID_TOUT`); its accuracy `eph_m` is
//!   √(σ²_N + σ²_E) of the filters.
//! * GPS receiver checks as EKF2's (docs/twin.md, "GPS receiver checks and the position-loss
//!   failsafe"): a fix below 3D, or — as `EKF2_GPS_CHECK` selects them — with fewer satellites
//!   than `EKF2_REQ_NSATS`, an eph above `EKF2_REQ_EPH` or an epv above `EKF2_REQ_EPV`, is
//!   not used at all (no position, velocity or height fusion); nor is a passing fix until the
//!   last failing one is `EKF2_REQ_GPS_H` / 2 old. GPS is not flagged for it (the detection is
//!   recorded): the estimate dead-reckons and goes invalid after `EKF2_NOAID_TOUT`. After
//!   `gps_reset_timeout_s` without a passing fix GPS fusion stops; the next usable fix starts
//!   it again with the position and velocity reset to the fix.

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
    /// Innovation gate of the barometer and the GPS height, in standard deviations.
    pub innovation_gate_sigma: f64,
    /// GPS horizontal position innovation gate (standard deviations; PX4's
    /// `EKF2_GPS_P_GATE`, used as at least 1).
    pub gps_pos_gate_sigma: f64,
    /// GPS velocity innovation gate (standard deviations; PX4's `EKF2_GPS_V_GATE`, at least 1).
    pub gps_vel_gate_sigma: f64,
    /// Time without horizontal position and velocity fusion after which both are reset to
    /// the GPS fix (s; EKF2's `reset_timeout_max`, a constant 7 s in PX4, no parameter).
    pub gps_reset_timeout_s: f64,
    /// Time without horizontal position or velocity fusion after which the horizontal
    /// estimate is no longer valid (s; PX4's `EKF2_NOAID_TOUT`, given there in µs).
    pub noaid_timeout_s: f64,
    /// Consecutive rejected barometer samples after which the barometer is flagged.
    pub reject_count_baro: u32,
    /// Noise-variance thresholds for flagging: accelerometer (m/s²)², gyroscope (rad/s)².
    pub accel_noise_var_limit: f64,
    pub gyro_noise_var_limit: f64,
    /// Which GPS receiver checks apply (PX4's `EKF2_GPS_CHECK` bitmask, [`GPS_CHECK_NSATS`],
    /// [`GPS_CHECK_EPH`], [`GPS_CHECK_EPV`]; the fix type, 3D or better, is always checked).
    pub gps_check_mask: u32,
    /// Least satellites of a usable fix (PX4's `EKF2_REQ_NSATS`).
    pub gps_req_nsats: u8,
    /// Largest reported horizontal / vertical accuracy of a usable fix (m; PX4's
    /// `EKF2_REQ_EPH`, `EKF2_REQ_EPV`).
    pub gps_req_eph_m: f64,
    pub gps_req_epv_m: f64,
    /// GPS health time (s; PX4's `EKF2_REQ_GPS_H`): a passing fix is used only once the
    /// last failing fix is half of it old.
    pub gps_health_time_s: f64,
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
            gps_pos_gate_sigma: 5.0,
            gps_vel_gate_sigma: 5.0,
            gps_reset_timeout_s: 7.0,
            noaid_timeout_s: 5.0,
            reject_count_baro: 50,
            accel_noise_var_limit: 0.5,
            gyro_noise_var_limit: 0.02,
            gps_check_mask: 245,
            gps_req_nsats: 6,
            gps_req_eph_m: 3.0,
            gps_req_epv_m: 5.0,
            gps_health_time_s: 10.0,
            imu_rate_hz: 500.0,
            gyro_cutoff_hz: 40.0,
        }
    }
}

/// `EKF2_GPS_CHECK` bits the built-in honours (PX4's bit positions): satellites, eph, epv.
/// PX4's PDOP (bit 1) and speed-accuracy (bit 4) checks have no input here (the simulated
/// receiver reports neither, and PX4 SITL's HIL_GPS bridge gives PX4 a PDOP of 0 and a fixed
/// speed accuracy of 0.25 m/s, so they never fail there either); the drift checks (bits
/// 5–8) are PX4's pre-flight checks on the ground at rest, or off by default (bit 8).
pub const GPS_CHECK_NSATS: u32 = 1 << 0;
pub const GPS_CHECK_EPH: u32 = 1 << 2;
pub const GPS_CHECK_EPV: u32 = 1 << 3;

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
    /// GPS fixes failing the receiver checks (fix type, satellites, reported accuracy): a
    /// detection only, the GPS is not flagged for it.
    ReceiverChecks,
}

/// Per-sensor fault flags with the time each was first raised.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFlags {
    /// When each sensor (index = position in [`Sensor::ALL`]) was first flagged or first
    /// found failing its checks (µs): its detection.
    pub first_flag_us: [Option<u64>; 5],
    pub reason: [Option<FlagReason>; 5],
    /// Currently flagged.
    pub active: [bool; 5],
}

impl SensorFlags {
    pub(super) fn idx(s: Sensor) -> usize {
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
    pub(super) fn raise(&mut self, s: Sensor, t_us: u64, why: FlagReason) {
        let i = Self::idx(s);
        if !self.active[i] {
            self.active[i] = true;
            self.reason[i] = Some(why);
        }
        if self.first_flag_us[i].is_none() {
            self.first_flag_us[i] = Some(t_us);
        }
    }
    /// Records a detection (first time, reason) without flagging: the sensor stays in use.
    fn note(&mut self, s: Sensor, t_us: u64, why: FlagReason) {
        let i = Self::idx(s);
        if self.first_flag_us[i].is_none() {
            self.first_flag_us[i] = Some(t_us);
        }
        if self.reason[i].is_none() {
            self.reason[i] = Some(why);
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
pub(super) struct Ewv {
    mean: f64,
    pub(super) var: f64,
    init: bool,
}

impl Ewv {
    pub(super) fn push(&mut self, x: f64, alpha: f64) {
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
        if !self.passes(k, z, r, gate) {
            return false;
        }
        self.fuse(k, z, r);
        true
    }

    /// Whether a measurement of state `k` with variance `r` passes the innovation gate
    /// (normalised innovation squared ≤ gate²).
    fn passes(&self, k: usize, z: f64, r: f64, gate: f64) -> bool {
        let y = z - self.x[k];
        let s = self.p[(k, k)] + r;
        y * y <= gate * gate * s
    }

    /// Fuses a measurement of state `k` with variance `r` (no gate).
    fn fuse(&mut self, k: usize, z: f64, r: f64) {
        let y = z - self.x[k];
        let s = self.p[(k, k)] + r;
        let kg = Vector3::new(self.p[(0, k)] / s, self.p[(1, k)] / s, self.p[(2, k)] / s);
        self.x += kg * y;
        self.x[2] = self.x[2].clamp(-BIAS_MAX_MPS2, BIAS_MAX_MPS2);
        let row = Vector3::new(self.p[(k, 0)], self.p[(k, 1)], self.p[(k, 2)]);
        self.p -= kg * row.transpose();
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
    /// Horizontal position/velocity usable: GPS not flagged, and its position or velocity
    /// fused within `noaid_timeout_s` (PX4's `xy_valid`).
    pub horizontal_valid: bool,
    /// Horizontal position accuracy (m, 1σ): √(σ²_N + σ²_E) of the position filters (PX4's
    /// `eph`).
    pub eph_m: f64,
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
    baro_rejects: u32,
    noise: NoiseWatch,
    last_gyro: Vector3<f64>,
    accel_var_est: f64,
    watch: SampleWatch,
    last_baro_m: f64,
    last_mag: Vector3<f64>,
    last_gps: (f64, f64),
    flags: SensorFlags,
    /// First usable fix processed in the air or on the ground (µs): the horizontal filters
    /// have been started at a fix.
    gps_started_us: Option<u64>,
    /// Last fusion (or reset) of the GPS horizontal position and of the GPS velocity (µs).
    hpos_fused_us: u64,
    hvel_fused_us: u64,
    /// Resets of the horizontal position and velocity to the fix after the time-out.
    gps_resets: u32,
    /// Which fixes the receiver checks let through, and whether GPS fusion is on.
    gnss: GnssGate,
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
            baro_rejects: 0,
            noise: NoiseWatch::default(),
            last_gyro: Vector3::zeros(),
            accel_var_est: 0.0,
            watch: SampleWatch::default(),
            last_baro_m: f64::NAN,
            last_mag: Vector3::zeros(),
            last_gps: (f64::NAN, f64::NAN),
            flags: SensorFlags::default(),
            gps_started_us: None,
            hpos_fused_us: 0,
            hvel_fused_us: 0,
            gps_resets: 0,
            gnss: GnssGate::default(),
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

    /// How many times the horizontal position and velocity were reset to the GPS fix after
    /// the fusion time-out (`gps_reset_timeout_s`).
    pub fn gps_resets(&self) -> u32 {
        self.gps_resets
    }

    /// Whether GPS fusion is on: it stops after `gps_reset_timeout_s` without a fix passing
    /// the receiver checks and starts again at the next usable fix.
    pub fn gps_fusing(&self) -> bool {
        self.gnss.fusing
    }

    /// Whether a fix passes the receiver checks EKF2 runs on each fix (`runGnssChecks`): at
    /// least a 3D fix, and the satellites, eph and epv checks `gps_check_mask` selects.
    pub fn gps_checks_pass(&self, s: &GpsSample) -> bool {
        gps_receiver_checks_pass(&self.prm, s)
    }

    pub fn estimate(&self) -> Estimate {
        let noaid_us = (self.prm.noaid_timeout_s.max(0.0) * 1e6) as u64;
        let last_aid_us = self.hpos_fused_us.max(self.hvel_fused_us);
        let gps_ok = !self.flags.is_flagged(Sensor::Gps)
            && self.gps_started_us.is_some()
            && self.now_us.saturating_sub(last_aid_us) <= noaid_us;
        Estimate {
            att: self.att,
            rates_radps: self.rates_f,
            pos_ned_m: Vector3::new(self.kf[0].x[0], self.kf[1].x[0], self.kf[2].x[0]),
            vel_ned_mps: Vector3::new(self.kf[0].x[1], self.kf[1].x[1], self.kf[2].x[1]),
            horizontal_valid: gps_ok,
            eph_m: (self.kf[0].p[(0, 0)] + self.kf[1].p[(0, 0)])
                .max(0.0)
                .sqrt(),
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
        self.watch.check_timeouts(&mut self.flags, t_us);
    }

    fn note_sample(&mut self, s: Sensor, t_us: u64, same: bool, limit: u32) {
        self.watch.note(&mut self.flags, s, t_us, same, limit);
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

        let an = a.norm();
        self.accel_var_est = self.noise.note(
            &mut self.flags,
            &self.prm,
            t_us,
            &(a - self.last_accel_prev),
            &(w - gyro_prev),
        );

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
        if !self.gnss.admit(&self.prm, &mut self.flags, t_us, s) {
            return;
        }
        let reset_us = (self.prm.gps_reset_timeout_s.max(0.0) * 1e6) as u64;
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
        if self.gps_started_us.is_some() && !self.gnss.fusing {
            // GPS fusion starts again (EKF2's starting conditions): position and velocity
            // reset to the fix.
            self.kf[0].reset(0, n, rp);
            self.kf[1].reset(0, e, rp);
            for k in 0..3 {
                self.kf[k].reset(1, s.vel_ned_mps[k], rv);
            }
            self.hpos_fused_us = t_us;
            self.hvel_fused_us = t_us;
            self.gps_vel_prev = None;
            self.gnss.fusing = true;
            self.gps_started_us = Some(t_us);
            return;
        }
        // As EKF2: the horizontal position is tested as one (both axes pass or neither is
        // fused), so is the velocity (all three axes); a rejected fix is skipped, no more.
        let pg = self.prm.gps_pos_gate_sigma.max(1.0);
        let vg = self.prm.gps_vel_gate_sigma.max(1.0);
        let pos_pass = self.kf[0].passes(0, n, rp, pg) && self.kf[1].passes(0, e, rp, pg);
        let vel_pass = (0..3).all(|k| self.kf[k].passes(1, s.vel_ned_mps[k], rv, vg));
        if pos_pass {
            self.kf[0].fuse(0, n, rp);
            self.kf[1].fuse(0, e, rp);
            self.hpos_fused_us = t_us;
        }
        if vel_pass {
            for k in 0..3 {
                self.kf[k].fuse(1, s.vel_ned_mps[k], rv);
            }
            self.hvel_fused_us = t_us;
        }
        // GPS height: weak, it only bounds baro drift.
        self.kf[2].update(0, d, (3.0 * s.epv_m.max(0.4)).powi(2), gate);
        if pos_pass && vel_pass {
            if let Some((tv, v0)) = self.gps_vel_prev {
                let dt = (t_us.saturating_sub(tv)) as f64 * 1e-6;
                if dt > 0.0 && dt <= 0.5 {
                    let a_raw = (s.vel_ned_mps - v0) / dt;
                    self.gps_acc_ned += (a_raw - self.gps_acc_ned) * 0.5;
                    self.gps_acc_us = Some(t_us);
                }
            }
            self.gps_vel_prev = Some((t_us, s.vel_ned_mps));
        }
        if self.gps_started_us.is_none() {
            // First fix: start the horizontal filter at the fix.
            self.kf[0].reset(0, n, rp);
            self.kf[1].reset(0, e, rp);
            self.hpos_fused_us = t_us;
            self.hvel_fused_us = t_us;
            self.gnss.fusing = true;
        } else {
            // EKF2's reset after the fusion time-out: neither position nor velocity fused
            // for the time-out, or the position for twice it.
            let pos_out = t_us.saturating_sub(self.hpos_fused_us);
            let vel_out = t_us.saturating_sub(self.hvel_fused_us);
            if (pos_out > reset_us && vel_out > reset_us) || pos_out > 2 * reset_us {
                self.kf[0].reset(0, n, rp);
                self.kf[1].reset(0, e, rp);
                for k in 0..3 {
                    self.kf[k].reset(1, s.vel_ned_mps[k], rv);
                }
                self.hpos_fused_us = t_us;
                self.hvel_fused_us = t_us;
                self.gps_resets += 1;
            }
        }
        self.gps_started_us = Some(t_us);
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

/// When each sensor last sent a sample and how many in a row repeated the previous one: the
/// dropout and frozen-sensor checks, shared by both estimators.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SampleWatch {
    last_sample_us: [u64; 5],
    same_count: [u32; 5],
}

impl SampleWatch {
    /// Records a sample of `s` at `t_us`; `limit` samples in a row equal to the previous one
    /// flag it frozen.
    pub(super) fn note(
        &mut self,
        flags: &mut SensorFlags,
        s: Sensor,
        t_us: u64,
        same: bool,
        limit: u32,
    ) {
        let i = SensorFlags::idx(s);
        self.last_sample_us[i] = t_us;
        if same {
            self.same_count[i] += 1;
            if self.same_count[i] >= limit {
                flags.raise(s, t_us, FlagReason::Frozen);
            }
        } else {
            self.same_count[i] = 0;
        }
    }

    /// Flags each sensor silent past its limit at `t_us` (after the first second): IMU 50 ms,
    /// mag 0.5 s, baro 0.5 s, GPS 1 s.
    pub(super) fn check_timeouts(&self, flags: &mut SensorFlags, t_us: u64) {
        let limits = [50_000u64, 50_000, 500_000, 500_000, 1_000_000];
        for (i, s) in Sensor::ALL.iter().enumerate() {
            if t_us > 1_000_000 && t_us.saturating_sub(self.last_sample_us[i]) > limits[i] {
                flags.raise(*s, t_us, FlagReason::Dropout);
            }
        }
    }
}

/// The accelerometer and gyro noise monitors, shared by both estimators: the variance of each
/// axis's sample-to-sample difference (manoeuvres are smooth at the IMU rate, noise is not).
/// Past `accel_noise_var_limit` / `gyro_noise_var_limit` the sensor is flagged noisy.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct NoiseWatch {
    accel: [Ewv; 3],
    gyro: [Ewv; 3],
}

impl NoiseWatch {
    /// Takes one IMU sample's change from the previous sample (accelerometer m/s², gyro rad/s)
    /// and returns the largest accelerometer axis variance, (m/s²)².
    pub(super) fn note(
        &mut self,
        flags: &mut SensorFlags,
        prm: &EstimatorParams,
        t_us: u64,
        d_accel: &Vector3<f64>,
        d_gyro: &Vector3<f64>,
    ) -> f64 {
        let mut avar: f64 = 0.0;
        let mut gvar: f64 = 0.0;
        for k in 0..3 {
            self.accel[k].push(d_accel[k], 0.01);
            avar = avar.max(self.accel[k].var);
            self.gyro[k].push(d_gyro[k], 0.01);
            gvar = gvar.max(self.gyro[k].var);
        }
        if avar > prm.accel_noise_var_limit {
            flags.raise(Sensor::Accel, t_us, FlagReason::Noisy);
        }
        if gvar > prm.gyro_noise_var_limit {
            flags.raise(Sensor::Gyro, t_us, FlagReason::Noisy);
        }
        avar
    }
}

/// EKF2's use of its receiver checks, shared by both estimators: a fix failing them is skipped
/// whole (noted, GPS not flagged); passing fixes are used again once the last failure is half
/// of `gps_health_time_s` old; after `gps_reset_timeout_s` without a passing fix GPS fusion
/// stops (EKF2's "GPS quality poor - stopping use"), to start again, reset to the fix, at the
/// next usable one (the estimator does the reset).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct GnssGate {
    /// GPS fusion on (EKF2's `control_status.flags.gps`).
    pub(super) fusing: bool,
    /// The last fix failing / passing the receiver checks (µs).
    last_fail_us: Option<u64>,
    last_pass_us: u64,
}

impl GnssGate {
    /// The receiver checks on the fix `s` at `t_us`: whether it may be used.
    pub(super) fn admit(
        &mut self,
        prm: &EstimatorParams,
        flags: &mut SensorFlags,
        t_us: u64,
        s: &GpsSample,
    ) -> bool {
        if gps_receiver_checks_pass(prm, s) {
            self.last_pass_us = t_us;
        } else {
            flags.note(Sensor::Gps, t_us, FlagReason::ReceiverChecks);
            self.last_fail_us = Some(t_us);
        }
        let half_health_us = (prm.gps_health_time_s.max(0.0) * 0.5e6) as u64;
        let healthy = self
            .last_fail_us
            .is_none_or(|tf| t_us.saturating_sub(tf) > half_health_us);
        if !healthy {
            let reset_us = (prm.gps_reset_timeout_s.max(0.0) * 1e6) as u64;
            if self.fusing && t_us.saturating_sub(self.last_pass_us) > reset_us {
                self.fusing = false;
            }
        }
        healthy
    }
}

/// Whether a fix passes the receiver checks EKF2 runs on each fix (`runGnssChecks`): at least
/// a 3D fix, and the satellites, eph and epv checks `gps_check_mask` selects. Shared by both
/// estimators.
pub(super) fn gps_receiver_checks_pass(prm: &EstimatorParams, s: &GpsSample) -> bool {
    let m = prm.gps_check_mask;
    let fails = |bit: u32, failed: bool| m & bit != 0 && failed;
    // NaN accuracies fail (a comparison with NaN is false).
    let eph_ok = s.eph_m <= prm.gps_req_eph_m;
    let epv_ok = s.epv_m <= prm.gps_req_epv_m;
    !(s.fix_type < 3
        || fails(GPS_CHECK_NSATS, s.satellites < prm.gps_req_nsats)
        || fails(GPS_CHECK_EPH, !eph_ok)
        || fails(GPS_CHECK_EPV, !epv_ok))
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

    /// A vehicle at rest, 2 s on the ground then in the air: IMU at 500 Hz, GPS at 10 Hz from
    /// `fix(t_s)` (north offset of the fix, m; north velocity of the fix, m/s).
    /// Returns the estimator after `end_s` and, for every GPS sample in the air, (t_s,
    /// horizontal_valid, north position estimate, GPS flagged).
    fn hover_with_gps(
        prm: EstimatorParams,
        end_s: f64,
        fix: impl Fn(f64) -> (f64, f64),
    ) -> (Estimator, Vec<(f64, bool, f64, bool)>) {
        hover_with_receiver(prm, end_s, fix, |_| GOOD)
    }

    /// What the receiver reports: fix type, satellites, eph (m), epv (m).
    type Report = (u8, u8, f64, f64);
    const GOOD: Report = (3, 10, 0.5, 0.8);

    /// [`hover_with_gps`] with the receiver's report at each fix from `report(t_s)`.
    fn hover_with_receiver(
        prm: EstimatorParams,
        end_s: f64,
        fix: impl Fn(f64) -> (f64, f64),
        report: impl Fn(f64) -> Report,
    ) -> (Estimator, Vec<(f64, bool, f64, bool)>) {
        let g = prm.gravity_mps2;
        let mut e = Estimator::new(prm);
        let mut seen = vec![];
        let n = (end_s * 500.0) as u64;
        for i in 0..=n {
            let t_us = i * 2000;
            let t_s = t_us as f64 * 1e-6;
            e.set_on_ground(t_s < 2.0);
            if i % 50 == 0 {
                // A centimetre of receiver jitter, so that the fixes are not frozen.
                let (dn_m, vn_mps) = fix(t_s);
                let dn_m = dn_m + 0.01 * ((i / 50) % 3) as f64;
                let (fix_type, satellites, eph_m, epv_m) = report(t_s);
                e.on_gps(
                    t_us,
                    &GpsSample {
                        lat_deg: 30.0 + (dn_m / 6_378_137.0).to_degrees(),
                        lon_deg: 114.0,
                        alt_msl_m: 50.0,
                        vel_ned_mps: Vector3::new(vn_mps, 0.0, 0.0),
                        fix_type,
                        satellites,
                        eph_m,
                        epv_m,
                    },
                );
                if t_s >= 2.0 {
                    let est = e.estimate();
                    seen.push((
                        t_s,
                        est.horizontal_valid,
                        est.pos_ned_m.x,
                        e.flags().is_flagged(Sensor::Gps),
                    ));
                }
            }
            e.on_imu(t_us, &imu([0.0, 0.0, -g], [0.0; 3]));
            e.check_timeouts(t_us);
        }
        (e, seen)
    }

    /// The fix jumps 50 m north at 5 s (position and velocity innovations fail: the fix
    /// moves at 2 m/s from then on).
    fn jump_at_5_s(t_s: f64) -> (f64, f64) {
        if t_s < 5.0 {
            (0.0, 0.0)
        } else {
            (50.0 + 2.0 * (t_s - 5.0), 2.0)
        }
    }

    #[test]
    fn fixes_failing_the_gate_are_not_fused_and_gps_stays_usable_until_the_time_out() {
        // As PX4's EKF2: a rejected fix is skipped; GPS is never flagged for it; the estimate
        // stays valid for EKF2_NOAID_TOUT (5 s) after the last fusion.
        let (e, seen) = hover_with_gps(EstimatorParams::default(), 11.5, jump_at_5_s);
        for &(t, valid, pn, flagged) in &seen {
            assert!(!flagged, "GPS flagged at {t} s");
            if (5.0..11.9).contains(&t) {
                assert!(
                    pn.abs() < 1.0,
                    "{t} s: north {pn} m: a rejected fix was fused"
                );
            }
            if t < 4.95 + 5.0 {
                assert!(valid, "{t} s: invalid before the time-out");
            }
            if t > 4.95 + 5.0 + 0.01 {
                assert!(!valid, "{t} s: still valid past EKF2_NOAID_TOUT");
            }
        }
        assert_eq!(e.gps_resets(), 0, "no reset before 7 s without fusion");
    }

    #[test]
    fn past_the_time_out_position_and_velocity_are_reset_to_the_fix() {
        // Last fusion at 4.9 s; 7 s later (EKF2's reset_timeout_max) the filters are reset to
        // the fix, the estimate is valid again and fuses the fixes that follow.
        let (e, seen) = hover_with_gps(EstimatorParams::default(), 14.0, jump_at_5_s);
        assert_eq!(e.gps_resets(), 1);
        let after: Vec<_> = seen.iter().filter(|s| s.0 > 4.9 + 7.0 + 0.01).collect();
        assert!(!after.is_empty());
        for &&(t, valid, pn, flagged) in &after {
            let fix = jump_at_5_s(t).0;
            assert!(valid && !flagged, "{t} s");
            assert!((pn - fix).abs() < 1.0, "{t} s: north {pn} m, fix {fix} m");
        }
        // Before the reset, the estimate had stayed where the fusion left it.
        let before = seen.iter().rev().find(|s| s.0 < 4.9 + 7.0).unwrap();
        assert!(before.2.abs() < 1.0, "{before:?}");
        let est = e.estimate();
        assert!((est.vel_ned_mps.x - 2.0).abs() < 0.1, "{}", est.vel_ned_mps);
    }

    #[test]
    fn the_gps_gates_and_the_no_aid_time_out_are_parameters() {
        // EKF2_GPS_P_GATE / EKF2_GPS_V_GATE wide enough: the jump is fused at once.
        let wide = EstimatorParams {
            gps_pos_gate_sigma: 1000.0,
            gps_vel_gate_sigma: 1000.0,
            ..Default::default()
        };
        let (_, seen) = hover_with_gps(wide, 6.0, jump_at_5_s);
        let last = seen.last().unwrap();
        assert!(last.2 > 10.0, "{last:?}");
        // Only the velocity gate wide: the velocity is fused, so the horizontal estimate stays
        // valid past EKF2_NOAID_TOUT and the position is reset after twice the reset time-out.
        let vel_only = EstimatorParams {
            gps_vel_gate_sigma: 1000.0,
            ..Default::default()
        };
        let (e, seen) = hover_with_gps(vel_only, 19.5, jump_at_5_s);
        assert!(seen.iter().all(|s| s.1), "valid while the velocity fuses");
        assert_eq!(e.gps_resets(), 1);
        let at = |t0: f64| seen.iter().find(|s| s.0 >= t0).unwrap().2;
        assert!(
            at(18.0) < jump_at_5_s(18.0).0 - 20.0,
            "reset early: {}",
            at(18.0)
        );
        assert!((at(19.0) - jump_at_5_s(19.0).0).abs() < 1.0, "{}", at(19.0));
        // EKF2_NOAID_TOUT 2 s: invalid 2 s after the last fusion instead of 5 s.
        let short = EstimatorParams {
            noaid_timeout_s: 2.0,
            ..Default::default()
        };
        let (_, seen) = hover_with_gps(short, 8.0, jump_at_5_s);
        for &(t, valid, _, _) in &seen {
            assert_eq!(valid, t < 6.95, "{t} s");
        }
    }

    fn fix_report(fix_type: u8, satellites: u8, eph_m: f64, epv_m: f64) -> GpsSample {
        GpsSample {
            lat_deg: 30.0,
            lon_deg: 114.0,
            alt_msl_m: 50.0,
            vel_ned_mps: Vector3::zeros(),
            fix_type,
            satellites,
            eph_m,
            epv_m,
        }
    }

    #[test]
    fn a_fix_passes_the_receiver_checks_as_ekf2_gps_check_selects_them() {
        let px4 = Estimator::new(EstimatorParams::default());
        assert!(px4.gps_checks_pass(&fix_report(3, 10, 0.3, 0.4)));
        // The fix type is always checked: 3D or better.
        assert!(!px4.gps_checks_pass(&fix_report(2, 10, 0.3, 0.4)));
        assert!(!px4.gps_checks_pass(&fix_report(0, 10, 0.3, 0.4)));
        // PX4's defaults: EKF2_REQ_NSATS 6, EKF2_REQ_EPH 3 m (bits 0 and 2 of 245).
        assert!(!px4.gps_checks_pass(&fix_report(3, 5, 0.3, 0.4)));
        assert!(px4.gps_checks_pass(&fix_report(3, 6, 3.0, 0.4)));
        assert!(!px4.gps_checks_pass(&fix_report(3, 10, 3.01, 0.4)));
        assert!(!px4.gps_checks_pass(&fix_report(3, 10, f64::NAN, 0.4)));
        // EKF2_REQ_EPV (5 m) only with bit 3, which PX4's default 245 leaves off.
        assert!(px4.gps_checks_pass(&fix_report(3, 10, 0.3, 19.0)));
        let epv = Estimator::new(EstimatorParams {
            gps_check_mask: 245 | GPS_CHECK_EPV,
            ..Default::default()
        });
        assert!(!epv.gps_checks_pass(&fix_report(3, 10, 0.3, 5.01)));
        assert!(epv.gps_checks_pass(&fix_report(3, 10, 0.3, 5.0)));
        // No check bit: the fix type alone.
        let none = Estimator::new(EstimatorParams {
            gps_check_mask: 0,
            ..Default::default()
        });
        assert!(none.gps_checks_pass(&fix_report(3, 0, 99.99, 99.99)));
        assert!(!none.gps_checks_pass(&fix_report(2, 10, 0.3, 0.4)));
        // The limits are parameters.
        let loose = Estimator::new(EstimatorParams {
            gps_req_nsats: 4,
            gps_req_eph_m: 20.0,
            ..Default::default()
        });
        assert!(loose.gps_checks_pass(&fix_report(3, 4, 14.3, 0.4)));
        assert!(!loose.gps_checks_pass(&fix_report(3, 3, 14.3, 0.4)));
    }

    /// The fix moves 0.5 m north at 5 s (inside the innovation gates).
    fn half_metre_at_5_s(t_s: f64) -> (f64, f64) {
        (if t_s < 5.0 { 0.0 } else { 0.5 }, 0.0)
    }

    #[test]
    fn fixes_failing_the_receiver_checks_are_not_fused_and_the_estimate_goes_invalid_after_the_no_aid_time_out()
     {
        // From 5 s the receiver reports eph 14.3 m (the simulated receiver under GPS noise
        // gain 20): over EKF2_REQ_EPH, so nothing of those fixes is fused. GPS is not
        // flagged, the detection is recorded, the estimate is valid until EKF2_NOAID_TOUT
        // after the last fusion (4.9 s) and GPS fusion stops 7 s after the last passing fix.
        let bad_from_5 = |t: f64| if t < 5.0 { GOOD } else { (3, 10, 14.3, 19.0) };
        let (e, seen) = hover_with_receiver(
            EstimatorParams::default(),
            12.5,
            half_metre_at_5_s,
            bad_from_5,
        );
        for &(t, valid, pn, flagged) in &seen {
            assert!(!flagged, "GPS flagged at {t} s");
            if t >= 5.0 {
                assert!(
                    pn.abs() < 0.1,
                    "{t} s: north {pn} m: a failing fix was fused"
                );
            }
            assert_eq!(valid, t < 4.95 + 5.0, "{t} s");
        }
        assert_eq!(
            e.flags().reason(Sensor::Gps),
            Some(FlagReason::ReceiverChecks)
        );
        let detected = e.flags().first_flag_us(Sensor::Gps).unwrap();
        assert_eq!(detected, 5_000_000);
        assert!(
            !e.gps_fusing(),
            "fusion stopped after 7 s without a passing fix"
        );
        // The same fixes with the eph check off (EKF2_GPS_CHECK 0) or a looser
        // EKF2_REQ_EPH are fused: the estimate stays valid and GPS fusion on.
        for prm in [
            EstimatorParams {
                gps_check_mask: 0,
                ..Default::default()
            },
            EstimatorParams {
                gps_req_eph_m: 20.0,
                ..Default::default()
            },
        ] {
            let (e, seen) = hover_with_receiver(prm, 12.5, half_metre_at_5_s, bad_from_5);
            assert!(seen.iter().all(|s| s.1), "valid while fusing");
            assert!(e.gps_fusing());
        }
    }

    #[test]
    fn a_passing_fix_is_used_again_once_the_last_failure_is_half_the_health_time_old() {
        // The receiver fails its checks from 5 s to 8 s (last failing fix 7.9 s). With PX4's
        // EKF2_REQ_GPS_H of 10 s the fixes are used again after 12.9 s: the estimate is
        // invalid from 9.9 s (EKF2_NOAID_TOUT after 4.9 s) until the first fix used (13 s),
        // which passes its gates (the estimate's variance grew while dead-reckoning) and
        // pulls it to the fix. With 2 s, fixes are used again after 8.9 s: valid throughout.
        let bad_5_to_8 = |t: f64| {
            if (5.0..8.0).contains(&t) {
                (2, 5, 14.3, 19.0)
            } else {
                GOOD
            }
        };
        let (e, seen) = hover_with_receiver(
            EstimatorParams::default(),
            14.0,
            half_metre_at_5_s,
            bad_5_to_8,
        );
        for &(t, valid, pn, _) in &seen {
            let used_again = t > 7.95 + 5.0;
            assert_eq!(valid, t < 4.95 + 5.0 || used_again, "{t} s");
            if t >= 5.0 && !used_again {
                assert!(pn.abs() < 0.1, "{t} s: north {pn} m");
            }
            if used_again {
                assert!(pn > 0.2, "{t} s: north {pn} m, pulled to the fix");
            }
        }
        let last = seen.last().unwrap();
        assert!(
            (last.2 - 0.5).abs() < 0.05,
            "at the fix by the end: {last:?}"
        );
        assert_eq!(e.gps_resets(), 0);
        assert!(
            e.gps_fusing(),
            "checks passed in between: fusion never stopped"
        );
        let short = EstimatorParams {
            gps_health_time_s: 2.0,
            ..Default::default()
        };
        let (e, seen) = hover_with_receiver(short, 14.0, half_metre_at_5_s, bad_5_to_8);
        assert!(seen.iter().all(|s| s.1), "valid throughout");
        assert_eq!(e.gps_resets(), 0);
        let at_9 = seen.iter().find(|s| s.0 > 9.5).unwrap();
        assert!(at_9.2 > 0.2, "fused again after 8.9 s: {at_9:?}");
    }

    #[test]
    fn gps_fusion_stopped_by_failing_checks_starts_again_at_the_fix() {
        // The receiver fails from 5 s to 13 s while the vehicle is carried 30 m north: GPS
        // fusion stops at 11.9 s (7 s after the last passing fix), the fixes are usable again
        // after 17.9 s, and the first one starts fusion with position and velocity at the
        // fix (a start, not a time-out reset).
        let moved = |t: f64| (if t < 5.0 { 0.0 } else { 30.0 }, 0.0);
        let bad_5_to_13 = |t: f64| {
            if (5.0..13.0).contains(&t) {
                (0, 0, 99.99, 99.99)
            } else {
                GOOD
            }
        };
        let (e, seen) = hover_with_receiver(EstimatorParams::default(), 19.0, moved, bad_5_to_13);
        for &(t, valid, pn, flagged) in &seen {
            assert!(!flagged, "{t} s");
            let used_again = t > 12.95 + 5.0;
            assert_eq!(valid, t < 4.95 + 5.0 || used_again, "{t} s");
            if used_again {
                assert!((pn - 30.0).abs() < 0.05, "{t} s: north {pn} m");
            } else {
                assert!(pn.abs() < 0.1, "{t} s: north {pn} m");
            }
        }
        assert!(e.gps_fusing());
        assert_eq!(e.gps_resets(), 0);
    }

    #[test]
    fn wrap_pi_maps_into_the_half_open_interval() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-12);
    }
}
