//! Sensors with RflySim's nominal noise, rates and saturations (faults.md, "nominal sensor
//! noise"), and the sensor faults.
//!
//! Accelerometer and gyroscope see the truth through a second-order response
//! (ω_n = 190 rad/s, ζ = 0.707, exact zero-order-hold discretisation at the physics step),
//! then held uniform noise redrawn every 3 ms, bias, saturation. Magnetometer, barometer and
//! GPS draw fresh noise per sample. Everything is sampled at its own rate; `advance` (every
//! physics step) only runs the filters.

use super::env::{SiteEnv, isa, isa_pressure_altitude_m};
use super::rng::Rng;
use crate::basics::math;
use crate::fault::Sensor;
use crate::signals::{BaroSample, GpsSample, ImuSample, MagSample, SensorFrame};
use nalgebra::{Matrix2, UnitQuaternion, Vector2, Vector3};

/// Nominal uniform noise half-widths and timing (RflySim 2022 model code).
pub const ACCEL_NOISE_MPS2: [f64; 3] = [0.1, 0.1, 0.2];
pub const GYRO_NOISE_RADPS: f64 = 0.01;
pub const MAG_NOISE_GAUSS: f64 = 0.004;
pub const BARO_NOISE_M: f64 = 0.12;
pub const GPS_POS_NOISE_M: [f64; 3] = [0.06, 0.06, 0.12];
pub const GPS_VEL_NOISE_MPS: [f64; 3] = [0.1, 0.1, 0.2];
pub const ACCEL_SAT_MPS2: f64 = 160.0;
pub const GYRO_SAT_RADPS: f64 = 4.36;
const IMU_NOISE_PERIOD_US: u64 = 3000;
const GPS_VEL_NOISE_PERIOD_US: u64 = 10_000;
const IMU_OMEGA_N: f64 = 190.0;
const IMU_ZETA: f64 = 0.707;
/// GPS velocity filter 20/(s + 20), rad/s.
const GPS_VEL_BANDWIDTH: f64 = 20.0;
pub const GPS_EPH_M: f64 = 0.3;
pub const GPS_EPV_M: f64 = 0.4;
pub const GPS_FIX: u8 = 3;
pub const GPS_SATS: u8 = 10;

/// The RflySim gain law: noise amplitude × (base + (1 − base)·gain)/base.
pub fn gain_scale(base: f64, gain: f64) -> f64 {
    ((base + (1.0 - base) * gain) / base).max(0.0)
}

/// Sample rates of the sensors, Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorRates {
    pub imu_hz: f64,
    pub mag_hz: f64,
    pub baro_hz: f64,
    pub gps_hz: f64,
}

/// The sensor faults in force, aggregated over the active fault slots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFaults {
    pub accel_scale: f64,
    pub accel_gauss_mean: Vector3<f64>,
    pub accel_gauss_std: Vector3<f64>,
    pub accel_bias: Vector3<f64>,
    pub gyro_scale: f64,
    pub gyro_gauss_mean: Vector3<f64>,
    pub gyro_gauss_std: Vector3<f64>,
    pub gyro_bias: Vector3<f64>,
    pub mag_scale: f64,
    pub baro_amplitude_m: f64,
    pub baro_dyn_coeff: f64,
    pub gps_scale: f64,
    pub gps_report: Option<(u8, u8)>,
    pub dropout: [bool; 5],
}

impl Default for SensorFaults {
    fn default() -> Self {
        SensorFaults {
            accel_scale: 1.0,
            accel_gauss_mean: Vector3::zeros(),
            accel_gauss_std: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            gyro_scale: 1.0,
            gyro_gauss_mean: Vector3::zeros(),
            gyro_gauss_std: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
            mag_scale: 1.0,
            baro_amplitude_m: BARO_NOISE_M,
            baro_dyn_coeff: 0.0,
            gps_scale: 1.0,
            gps_report: None,
            dropout: [false; 5],
        }
    }
}

/// Index of a sensor in the per-sensor arrays.
pub fn sensor_index(s: Sensor) -> usize {
    match s {
        Sensor::Accel => 0,
        Sensor::Gyro => 1,
        Sensor::Mag => 2,
        Sensor::Baro => 3,
        Sensor::Gps => 4,
    }
}

/// What a sample deviated from the ideal sensor by (for the effect checks).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SampleErrors {
    pub accel: Option<Vector3<f64>>,
    pub gyro: Option<Vector3<f64>>,
    pub mag: Option<Vector3<f64>>,
    pub baro_alt_m: Option<f64>,
    pub gps_pos_m: Option<Vector3<f64>>,
    pub gps_report: Option<(u8, u8)>,
    /// A sample of this sensor was due but dropped.
    pub dropped: [bool; 5],
    /// A frozen (stuck) sample of this sensor was delivered.
    pub frozen: [bool; 5],
}

/// The truth a sample is taken from.
pub struct SampleInputs<'a> {
    pub att: &'a UnitQuaternion<f64>,
    pub pos_ned_m: &'a Vector3<f64>,
    pub airspeed_mps: f64,
    pub env: &'a SiteEnv,
}

/// A due-time schedule at a fixed rate on the microsecond clock.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    period_us: f64,
    /// Due time of the next sample, µs: round(k·period) for the next sample index k, kept
    /// as an integer so the per-step check is one comparison (no float rounding per step).
    next_us: u64,
}

impl Schedule {
    fn new(hz: f64) -> Schedule {
        Schedule {
            period_us: 1e6 / hz,
            next_us: 0,
        }
    }
    /// Whether a sample is due at `t_us`; consumes it.
    #[inline]
    fn due(&mut self, t_us: u64) -> bool {
        if t_us < self.next_us {
            return false;
        }
        let k = (t_us as f64 / self.period_us).floor() as u64 + 1;
        self.next_us = super::round_u64(k as f64 * self.period_us);
        true
    }
}

/// Second-order response of one three-axis signal.
#[derive(Debug, Clone, Copy)]
struct Response {
    y: Vector3<f64>,
    yd: Vector3<f64>,
}

/// The simulated sensor suite.
#[derive(Debug, Clone)]
pub struct Sensors {
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    gps_vel_alpha: f64,
    accel: Response,
    gyro: Response,
    gps_vel: Vector3<f64>,
    gps_vel_noise: Vector3<f64>,
    gps_vel_noise_next_us: u64,
    accel_noise: Vector3<f64>,
    gyro_noise: Vector3<f64>,
    imu_noise_next_us: u64,
    imu_sched: Schedule,
    mag_sched: Schedule,
    baro_sched: Schedule,
    gps_sched: Schedule,
    rng_imu: Rng,
    rng_mag: Rng,
    rng_baro: Rng,
    rng_gps: Rng,
    pub faults: SensorFaults,
    last_accel: Option<Vector3<f64>>,
    last_gyro: Option<Vector3<f64>>,
    last_mag: Option<MagSample>,
    last_baro: Option<BaroSample>,
    last_gps: Option<GpsSample>,
    /// Stuck sensors: `Some(None)` = stuck, value not captured yet.
    frozen_accel: Option<Option<Vector3<f64>>>,
    frozen_gyro: Option<Option<Vector3<f64>>>,
    frozen_mag: Option<Option<MagSample>>,
    frozen_baro: Option<Option<BaroSample>>,
    frozen_gps: Option<Option<GpsSample>>,
}

impl Sensors {
    /// Sensors at physics step `dt_s`, filters settled on the initial truth.
    pub fn new(
        rates: SensorRates,
        dt_s: f64,
        seed: u64,
        specific_force_b: Vector3<f64>,
        rates_b: Vector3<f64>,
        vel_ned: Vector3<f64>,
    ) -> Sensors {
        let w = IMU_OMEGA_N;
        let a = Matrix2::new(0.0, 1.0, -w * w, -2.0 * IMU_ZETA * w);
        let phi = math::exp_matrix2(a * dt_s);
        let b = Vector2::new(0.0, w * w);
        // Γ = A⁻¹(Φ − I)B; A is invertible (det = ω²).
        let gamma = a
            .try_inverse()
            .map(|ai| ai * (phi - Matrix2::identity()) * b)
            .unwrap_or_else(|| b * dt_s);
        Sensors {
            phi,
            gamma,
            gps_vel_alpha: 1.0 - math::exp(-GPS_VEL_BANDWIDTH * dt_s),
            accel: Response {
                y: specific_force_b,
                yd: Vector3::zeros(),
            },
            gyro: Response {
                y: rates_b,
                yd: Vector3::zeros(),
            },
            gps_vel: vel_ned,
            gps_vel_noise: Vector3::zeros(),
            gps_vel_noise_next_us: 0,
            accel_noise: Vector3::zeros(),
            gyro_noise: Vector3::zeros(),
            imu_noise_next_us: 0,
            imu_sched: Schedule::new(rates.imu_hz),
            mag_sched: Schedule::new(rates.mag_hz),
            baro_sched: Schedule::new(rates.baro_hz),
            gps_sched: Schedule::new(rates.gps_hz),
            rng_imu: Rng::new(seed, 1),
            rng_mag: Rng::new(seed, 2),
            rng_baro: Rng::new(seed, 3),
            rng_gps: Rng::new(seed, 4),
            faults: SensorFaults::default(),
            last_accel: None,
            last_gyro: None,
            last_mag: None,
            last_baro: None,
            last_gps: None,
            frozen_accel: None,
            frozen_gyro: None,
            frozen_mag: None,
            frozen_baro: None,
            frozen_gps: None,
        }
    }

    fn respond(&self, r: &mut Response, u: &Vector3<f64>) {
        for i in 0..3 {
            let y = self.phi[(0, 0)] * r.y[i] + self.phi[(0, 1)] * r.yd[i] + self.gamma[0] * u[i];
            let yd = self.phi[(1, 0)] * r.y[i] + self.phi[(1, 1)] * r.yd[i] + self.gamma[1] * u[i];
            r.y[i] = y;
            r.yd[i] = yd;
        }
    }

    /// Runs the filters over one physics step ending at `t_us`.
    pub fn advance(
        &mut self,
        t_us: u64,
        specific_force_b: &Vector3<f64>,
        rates_b: &Vector3<f64>,
        vel_ned: &Vector3<f64>,
    ) {
        let mut acc = self.accel;
        self.respond(&mut acc, specific_force_b);
        self.accel = acc;
        let mut gyr = self.gyro;
        self.respond(&mut gyr, rates_b);
        self.gyro = gyr;
        if t_us >= self.gps_vel_noise_next_us {
            self.gps_vel_noise_next_us = t_us + GPS_VEL_NOISE_PERIOD_US;
            for i in 0..3 {
                self.gps_vel_noise[i] = GPS_VEL_NOISE_MPS[i] * self.rng_gps.symmetric();
            }
        }
        self.gps_vel += (vel_ned + self.gps_vel_noise - self.gps_vel) * self.gps_vel_alpha;
    }

    /// The latest accelerometer, gyroscope and magnetometer samples (NaN before the first).
    pub fn last_values(&self) -> super::plant::SensorValues {
        let v = |x: Option<Vector3<f64>>| x.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z]);
        super::plant::SensorValues {
            accel_mps2: v(self.last_accel),
            gyro_radps: v(self.last_gyro),
            mag_gauss: v(self.last_mag.map(|m| m.field_gauss)),
        }
    }

    /// Freezes a sensor at its last output (or its next one, if it has not delivered yet).
    pub fn freeze(&mut self, s: Sensor) {
        match s {
            Sensor::Accel => self.frozen_accel = Some(self.last_accel),
            Sensor::Gyro => self.frozen_gyro = Some(self.last_gyro),
            Sensor::Mag => self.frozen_mag = Some(self.last_mag),
            Sensor::Baro => self.frozen_baro = Some(self.last_baro),
            Sensor::Gps => self.frozen_gps = Some(self.last_gps),
        }
    }

    pub fn unfreeze(&mut self, s: Sensor) {
        match s {
            Sensor::Accel => self.frozen_accel = None,
            Sensor::Gyro => self.frozen_gyro = None,
            Sensor::Mag => self.frozen_mag = None,
            Sensor::Baro => self.frozen_baro = None,
            Sensor::Gps => self.frozen_gps = None,
        }
    }

    /// Whether any sensor has a sample due at `t_us` (a cheap test so that the steps
    /// between samples skip building the sample inputs).
    #[inline]
    pub fn any_due(&self, t_us: u64) -> bool {
        let next = self
            .imu_sched
            .next_us
            .min(self.mag_sched.next_us)
            .min(self.baro_sched.next_us)
            .min(self.gps_sched.next_us);
        t_us >= next
    }

    /// The samples due at `t_us`, and their errors against the ideal sensor.
    pub fn sample(&mut self, t_us: u64, x: &SampleInputs<'_>) -> (SensorFrame, SampleErrors) {
        let mut frame = SensorFrame {
            time_us: t_us,
            ..SensorFrame::default()
        };
        let mut err = SampleErrors::default();
        let f = &self.faults;
        if self.imu_sched.due(t_us) {
            if t_us >= self.imu_noise_next_us {
                while self.imu_noise_next_us <= t_us {
                    self.imu_noise_next_us += IMU_NOISE_PERIOD_US;
                }
                for i in 0..3 {
                    self.accel_noise[i] = self.rng_imu.symmetric();
                }
                for i in 0..3 {
                    self.gyro_noise[i] = self.rng_imu.symmetric();
                }
            }
            let mut accel = self.accel.y;
            let mut gyro = self.gyro.y;
            for i in 0..3 {
                accel[i] += ACCEL_NOISE_MPS2[i] * f.accel_scale * self.accel_noise[i];
                gyro[i] += GYRO_NOISE_RADPS * f.gyro_scale * self.gyro_noise[i];
            }
            if f.accel_gauss_std != Vector3::zeros() || f.accel_gauss_mean != Vector3::zeros() {
                for i in 0..3 {
                    accel[i] +=
                        f.accel_gauss_mean[i] + f.accel_gauss_std[i] * self.rng_imu.gaussian();
                }
            }
            if f.gyro_gauss_std != Vector3::zeros() || f.gyro_gauss_mean != Vector3::zeros() {
                for i in 0..3 {
                    gyro[i] += f.gyro_gauss_mean[i] + f.gyro_gauss_std[i] * self.rng_imu.gaussian();
                }
            }
            accel = (accel + f.accel_bias).map(|a| a.clamp(-ACCEL_SAT_MPS2, ACCEL_SAT_MPS2));
            gyro = (gyro + f.gyro_bias).map(|g| g.clamp(-GYRO_SAT_RADPS, GYRO_SAT_RADPS));
            let accel = freeze_or_pass(&mut self.frozen_accel, accel, &mut err.frozen[0]);
            let gyro = freeze_or_pass(&mut self.frozen_gyro, gyro, &mut err.frozen[1]);
            self.last_accel = Some(accel);
            self.last_gyro = Some(gyro);
            let (drop_a, drop_g) = (f.dropout[0], f.dropout[1]);
            if drop_a || drop_g {
                // The IMU sample carries both: losing either loses the sample.
                err.dropped[0] = drop_a;
                err.dropped[1] = drop_g;
            } else {
                err.accel = Some(accel - self.accel.y);
                err.gyro = Some(gyro - self.gyro.y);
                frame.imu = Some(ImuSample {
                    accel_mps2: accel,
                    gyro_radps: gyro,
                });
            }
        }
        if self.mag_sched.due(t_us) {
            let ideal = x.att.inverse_transform_vector(&x.env.mag_ned_gauss);
            let amp = MAG_NOISE_GAUSS * f.mag_scale;
            let noise = Vector3::new(
                self.rng_mag.symmetric(),
                self.rng_mag.symmetric(),
                self.rng_mag.symmetric(),
            ) * amp;
            let s = MagSample {
                field_gauss: ideal + noise,
            };
            let s = freeze_or_pass(&mut self.frozen_mag, s, &mut err.frozen[2]);
            self.last_mag = Some(s);
            if f.dropout[2] {
                err.dropped[2] = true;
            } else {
                err.mag = Some(s.field_gauss - ideal);
                frame.mag = Some(s);
            }
        }
        if self.baro_sched.due(t_us) {
            let h_true = x.env.alt0_m - x.pos_ned_m.z;
            let atm = isa(h_true);
            let h_noisy = h_true + f.baro_amplitude_m * self.rng_baro.symmetric();
            let p = isa(h_noisy).pressure_pa
                + f.baro_dyn_coeff * 0.5 * atm.density_kgpm3 * x.airspeed_mps * x.airspeed_mps;
            let s = BaroSample {
                pressure_pa: p,
                pressure_alt_m: isa_pressure_altitude_m(p),
                temperature_c: atm.temperature_k - 273.15,
            };
            let s = freeze_or_pass(&mut self.frozen_baro, s, &mut err.frozen[3]);
            self.last_baro = Some(s);
            if f.dropout[3] {
                err.dropped[3] = true;
            } else {
                err.baro_alt_m = Some(s.pressure_alt_m - h_true);
                frame.baro = Some(s);
            }
        }
        if self.gps_sched.due(t_us) {
            let mut noise = Vector3::zeros();
            for i in 0..3 {
                noise[i] = GPS_POS_NOISE_M[i] * f.gps_scale * self.rng_gps.symmetric();
            }
            let (lat, lon, alt) = x.env.geodetic(&(x.pos_ned_m + noise));
            let (fix, sats) = f.gps_report.unwrap_or((GPS_FIX, GPS_SATS));
            // Accuracy grows with the noise gain and with fewer satellites; none without a fix.
            let geometry = f64::from(GPS_SATS) / f64::from(sats.max(1));
            let eph = if fix >= 2 {
                (GPS_EPH_M * f.gps_scale * geometry).min(99.99)
            } else {
                99.99
            };
            let epv = if fix >= 3 {
                (GPS_EPV_M * f.gps_scale * geometry).min(99.99)
            } else {
                99.99
            };
            let s = GpsSample {
                lat_deg: lat,
                lon_deg: lon,
                alt_msl_m: alt,
                vel_ned_mps: self.gps_vel,
                fix_type: fix,
                satellites: sats,
                eph_m: eph,
                epv_m: epv,
            };
            let s = freeze_or_pass(&mut self.frozen_gps, s, &mut err.frozen[4]);
            self.last_gps = Some(s);
            if f.dropout[4] {
                err.dropped[4] = true;
            } else {
                err.gps_pos_m = Some(noise);
                err.gps_report = Some((s.fix_type, s.satellites));
                frame.gps = Some(s);
            }
        }
        (frame, err)
    }
}

/// Passes `value` through, or the frozen value when the sensor is stuck (capturing it first
/// if needed); flags delivered frozen samples.
fn freeze_or_pass<T: Copy>(frozen: &mut Option<Option<T>>, value: T, flag: &mut bool) -> T {
    match frozen {
        None => value,
        Some(Some(v)) => {
            *flag = true;
            *v
        }
        Some(slot @ None) => {
            *slot = Some(value);
            *flag = true;
            value
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_law_matches_rflysim() {
        assert_eq!(gain_scale(0.2, 0.0), 1.0);
        assert!((gain_scale(0.2, 5.0) - 21.0).abs() < 1e-12);
        assert!((gain_scale(0.3, 20.0) - (0.3 + 0.7 * 20.0) / 0.3).abs() < 1e-12);
    }

    #[test]
    fn imu_response_has_unit_dc_gain_and_settles_in_tens_of_ms() {
        let rates = SensorRates {
            imu_hz: 1000.0,
            mag_hz: 100.0,
            baro_hz: 100.0,
            gps_hz: 5.0,
        };
        let z = Vector3::zeros();
        let mut s = Sensors::new(rates, 0.001, 1, z, z, z);
        let step = Vector3::new(1.0, -2.0, 3.0);
        let mut t = 0;
        for _ in 0..10 {
            t += 1000;
            s.advance(t, &step, &step, &z);
        }
        // After 10 ms (ω_n·t = 1.9) the response is past 60 % but not settled.
        assert!(s.accel.y.x > 0.6 && s.accel.y.x < 1.1, "{}", s.accel.y.x);
        for _ in 0..100 {
            t += 1000;
            s.advance(t, &step, &step, &z);
        }
        assert!((s.accel.y - step).norm() < 1e-6);
        assert!((s.gyro.y - step).norm() < 1e-6);
    }

    #[test]
    fn schedules_fire_at_their_rate() {
        let mut sch = Schedule::new(5.0);
        let fired = (0..=1_000_000u64)
            .step_by(1000)
            .filter(|&t| sch.due(t))
            .count();
        assert_eq!(fired, 6, "0, 0.2, 0.4, 0.6, 0.8 and 1.0 s");
    }
}
