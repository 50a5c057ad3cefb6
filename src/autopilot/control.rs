//! The cascade: position P → velocity PID → acceleration → attitude + thrust → attitude P
//! (quaternion error) → body-rate PID → torque. Gains are in physical units (1/s, 1/s², …)
//! and multiplied by the frame's mass and inertia, so one tuning serves every frame.

use super::filters::FirstOrder;
use super::mixer::Saturation;
use crate::basics::math;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Gains and limits of the cascade.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlParams {
    /// Position P (1/s): horizontal, vertical.
    pub pos_p_xy: f64,
    pub pos_p_z: f64,
    /// Velocity PID (acceleration per velocity error): P (1/s), I (1/s²), D (–; acceleration
    /// per unit of the velocity estimate's low-passed derivative, PX4's `MPC_XY_VEL_D_ACC`).
    pub vel_p_xy: f64,
    pub vel_i_xy: f64,
    pub vel_d_xy: f64,
    pub vel_p_z: f64,
    pub vel_i_z: f64,
    /// Low-pass cutoff of the velocity derivative the D term uses (Hz; PX4's `MPC_VELD_LP`,
    /// first order, its coefficient from each step's dt as PX4's `BlockDerivative`).
    pub vel_deriv_cutoff_hz: f64,
    /// Velocity limits (m/s).
    pub vel_max_xy_mps: f64,
    pub vel_max_up_mps: f64,
    pub vel_max_down_mps: f64,
    /// Velocity-setpoint slew limits (m/s²).
    pub acc_max_xy_mps2: f64,
    pub acc_max_z_mps2: f64,
    /// Landing descent speed (m/s).
    pub land_speed_mps: f64,
    /// Greatest tilt (rad).
    pub tilt_max_rad: f64,
    /// Attitude P (1/s): roll, pitch, yaw.
    pub att_p: [f64; 3],
    /// Body-rate limits (rad/s): roll/pitch, yaw.
    pub rate_max_rp_radps: f64,
    pub rate_max_yaw_radps: f64,
    /// Body-rate PID (angular acceleration per rate error): P (1/s), I (1/s²), D (–).
    pub rate_p: [f64; 3],
    pub rate_i: [f64; 3],
    pub rate_d: [f64; 3],
    /// Rate integrator limit (rad/s²).
    pub rate_i_max_radps2: f64,
    /// Low-pass cutoff of the D term's derivative (Hz; PX4's `IMU_DGYRO_CUTOFF`, first
    /// order; 0 or ≥ half the IMU rate: none).
    pub dgyro_cutoff_hz: f64,
}

impl ControlParams {
    /// Gains for a rotor whose thrust follows its command with time constant `motor_tau_s`:
    /// the rate loop's bandwidth stays well inside the motor's.
    pub fn for_motor_lag(motor_tau_s: f64) -> ControlParams {
        let bw = (0.45 / motor_tau_s.max(1e-3)).clamp(8.0, 22.0);
        ControlParams {
            pos_p_xy: 0.95,
            pos_p_z: 1.0,
            vel_p_xy: 2.5,
            vel_i_xy: 0.3,
            vel_d_xy: 0.0,
            vel_p_z: 4.0,
            vel_i_z: 2.0,
            vel_deriv_cutoff_hz: 5.0,
            vel_max_xy_mps: 5.0,
            vel_max_up_mps: 3.0,
            vel_max_down_mps: 1.5,
            acc_max_xy_mps2: 3.0,
            acc_max_z_mps2: 4.0,
            land_speed_mps: 0.7,
            tilt_max_rad: 35f64.to_radians(),
            att_p: [6.5, 6.5, 2.8],
            rate_max_rp_radps: 220f64.to_radians(),
            rate_max_yaw_radps: 200f64.to_radians(),
            rate_p: [bw, bw, 0.6 * bw],
            rate_i: [0.8 * bw, 0.8 * bw, 0.3 * bw],
            rate_d: [0.012 * bw, 0.012 * bw, 0.0],
            rate_i_max_radps2: 40.0,
            dgyro_cutoff_hz: 30.0,
        }
    }
}

/// Position + velocity loop state.
#[derive(Debug, Clone, Default)]
pub struct PosVelCtl {
    vel_int: Vector3<f64>,
    prev_vel: Option<Vector3<f64>>,
    v_sp_prev: Option<Vector3<f64>>,
    /// The velocity estimate's derivative after the `vel_deriv_cutoff_hz` low-pass (m/s²).
    vel_dot: Vector3<f64>,
}

/// What the outer loop asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OuterSetpoint {
    /// Hold this NED position (m).
    Position(Vector3<f64>),
    /// Fly this NED velocity (m/s).
    Velocity(Vector3<f64>),
    /// Level attitude, vertical velocity from `z_m` (altitude hold, no horizontal aiding).
    Altitude(f64),
    /// Level attitude, descend at this rate (no horizontal aiding).
    DescendLevel(f64),
}

impl PosVelCtl {
    pub fn reset(&mut self) {
        self.vel_int = Vector3::zeros();
        self.prev_vel = None;
        self.v_sp_prev = None;
        self.vel_dot = Vector3::zeros();
    }

    /// Desired NED acceleration (m/s², gravity not included) from the setpoint and the
    /// estimate. `horizontal` = whether the horizontal axes are controlled.
    pub fn update(
        &mut self,
        p: &ControlParams,
        sp: OuterSetpoint,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        dt: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (v_sp, horizontal) = match sp {
            OuterSetpoint::Position(target) => {
                let e = target - pos;
                let mut v = Vector3::new(e.x * p.pos_p_xy, e.y * p.pos_p_xy, e.z * p.pos_p_z);
                limit_xy(&mut v, p.vel_max_xy_mps);
                (v, true)
            }
            OuterSetpoint::Velocity(v) => {
                let mut v = v;
                limit_xy(&mut v, p.vel_max_xy_mps);
                (v, true)
            }
            OuterSetpoint::Altitude(z) => (Vector3::new(0.0, 0.0, (z - pos.z) * p.pos_p_z), false),
            OuterSetpoint::DescendLevel(vz) => (Vector3::new(0.0, 0.0, vz), false),
        };
        let mut v_sp = v_sp;
        v_sp.z = v_sp.z.clamp(-p.vel_max_up_mps, p.vel_max_down_mps);
        // Slew the velocity setpoint (PX4's acceleration limit): setpoint jumps become
        // smooth accelerations instead of tilt-limit transients.
        let prev = self.v_sp_prev.unwrap_or(*vel);
        let dh = Vector3::new(v_sp.x - prev.x, v_sp.y - prev.y, 0.0);
        let max_dh = p.acc_max_xy_mps2 * dt;
        let dh = if dh.norm() > max_dh {
            dh * (max_dh / dh.norm())
        } else {
            dh
        };
        let dz = (v_sp.z - prev.z).clamp(-p.acc_max_z_mps2 * dt, p.acc_max_z_mps2 * dt);
        if horizontal {
            v_sp.x = prev.x + dh.x;
            v_sp.y = prev.y + dh.y;
        }
        v_sp.z = prev.z + dz;
        self.v_sp_prev = Some(v_sp);
        let e = v_sp - vel;
        // The D term's derivative: the velocity estimate differenced and low-passed, as
        // PX4's position controller takes it (a noisy accelerometer reaches the tilt
        // setpoint through here as well as through the velocity error). The first step has
        // no derivative.
        let dv = match self.prev_vel {
            Some(pv) if dt > 0.0 => {
                let raw = (vel - pv) / dt;
                self.vel_dot +=
                    (raw - self.vel_dot) * lowpass_coefficient(dt, p.vel_deriv_cutoff_hz);
                self.vel_dot
            }
            _ => Vector3::zeros(),
        };
        self.prev_vel = Some(*vel);
        let mut a = Vector3::zeros();
        if horizontal {
            for k in 0..2 {
                a[k] = p.vel_p_xy * e[k] + self.vel_int[k] - p.vel_d_xy * dv[k];
                self.vel_int[k] = (self.vel_int[k] + p.vel_i_xy * e[k] * dt).clamp(-3.0, 3.0);
            }
        } else {
            self.vel_int.x = 0.0;
            self.vel_int.y = 0.0;
        }
        a.z = p.vel_p_z * e.z + self.vel_int.z;
        // Wide enough to absorb a mass anywhere from near zero to about twice nominal.
        self.vel_int.z = (self.vel_int.z + p.vel_i_z * e.z * dt).clamp(-9.5, 9.5);
        (a, v_sp)
    }
}

/// The coefficient of a first-order low-pass at `cutoff_hz` for a step of `dt` s (1: the
/// input passes unchanged when the cutoff is not positive).
fn lowpass_coefficient(dt: f64, cutoff_hz: f64) -> f64 {
    if cutoff_hz > 0.0 {
        dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz))
    } else {
        1.0
    }
}

fn limit_xy(v: &mut Vector3<f64>, max: f64) {
    let h = math::hypot(v.x, v.y);
    if h > max {
        v.x *= max / h;
        v.y *= max / h;
    }
}

/// Attitude and collective thrust (N) for a desired acceleration, within the tilt limit.
pub fn thrust_and_attitude(
    p: &ControlParams,
    acc_sp: &Vector3<f64>,
    yaw_rad: f64,
    mass_kg: f64,
    g: f64,
    max_thrust_n: f64,
) -> (UnitQuaternion<f64>, f64) {
    // Force the rotors must produce, NED: m·(a − g).
    let mut f = (acc_sp - Vector3::new(0.0, 0.0, g)) * mass_kg;
    // Keep a little upward thrust (the attitude needs a thrust direction), and the tilt
    // within its limit.
    f.z = f.z.min(-0.03 * mass_kg * g);
    let h = math::hypot(f.x, f.y);
    let h_max = -f.z * math::tan(p.tilt_max_rad);
    if h > h_max {
        f.x *= h_max / h;
        f.y *= h_max / h;
    }
    let thrust = f.norm().min(max_thrust_n);
    let z_b = -f / f.norm();
    let y_c = Vector3::new(-math::sin(yaw_rad), math::cos(yaw_rad), 0.0);
    let mut x_b = y_c.cross(&z_b);
    if x_b.norm() < 1e-6 {
        x_b = Vector3::new(1.0, 0.0, 0.0);
    }
    let x_b = x_b.normalize();
    let y_b = z_b.cross(&x_b);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x_b, y_b, z_b]));
    (UnitQuaternion::from_rotation_matrix(&r), thrust)
}

/// Attitude P on the quaternion error: body-rate setpoint (rad/s).
pub fn attitude_rates(
    p: &ControlParams,
    att: &UnitQuaternion<f64>,
    att_sp: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let mut qe = att.inverse() * att_sp;
    if qe.w < 0.0 {
        qe = UnitQuaternion::new_unchecked(-qe.into_inner());
    }
    let v = qe.imag() * 2.0;
    let mut r = Vector3::new(v.x * p.att_p[0], v.y * p.att_p[1], v.z * p.att_p[2]);
    let rp = math::hypot(r.x, r.y);
    if rp > p.rate_max_rp_radps {
        r.x *= p.rate_max_rp_radps / rp;
        r.y *= p.rate_max_rp_radps / rp;
    }
    r.z = r.z.clamp(-p.rate_max_yaw_radps, p.rate_max_yaw_radps);
    r
}

/// Body-rate PID state, with PX4's semantics (`RateControl`): the D term acts on the
/// low-passed derivative of the measured rates (not of the error), and the integrator
/// stops growing towards an axis the allocation reported saturated, with its gain reduced
/// for large errors.
#[derive(Debug, Clone)]
pub struct RateCtl {
    int: Vector3<f64>,
    prev: Option<Vector3<f64>>,
    d_lpf: FirstOrder,
}

/// Rate error (rad/s) at which the integrator's gain falls to zero: PX4 scales it by
/// 1 − (e / 400°/s)², so that a large setpoint step does not wind it up.
const I_FACTOR_RATE_RADPS: f64 = 400.0 * std::f64::consts::PI / 180.0;

impl RateCtl {
    /// A rate controller for rates sampled at `imu_rate_hz`.
    pub fn new(p: &ControlParams, imu_rate_hz: f64) -> RateCtl {
        RateCtl {
            int: Vector3::zeros(),
            prev: None,
            d_lpf: FirstOrder::new(imu_rate_hz, p.dgyro_cutoff_hz),
        }
    }

    pub fn reset(&mut self) {
        self.int = Vector3::zeros();
        self.prev = None;
        self.d_lpf.reset(&Vector3::zeros());
    }

    /// Torque (N·m) for a rate setpoint, given the measured (filtered) rates.
    /// `integrate` = false freezes the integrator (on the ground); `sat` is the allocation's
    /// latest report of axes it could not serve in full.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        p: &ControlParams,
        inertia: &Vector3<f64>,
        sp: &Vector3<f64>,
        rates: &Vector3<f64>,
        dt: f64,
        integrate: bool,
        sat: &Saturation,
    ) -> Vector3<f64> {
        let e = sp - rates;
        let d = match self.prev {
            Some(pr) if dt > 0.0 => (rates - pr) / dt,
            _ => Vector3::zeros(),
        };
        self.prev = Some(*rates);
        let d_f = self.d_lpf.apply(&d);
        let mut alpha = Vector3::zeros();
        for k in 0..3 {
            alpha[k] = p.rate_p[k] * e[k] + self.int[k] - p.rate_d[k] * d_f[k];
            if integrate {
                let mut ek = e[k];
                if sat.positive[k] {
                    ek = ek.min(0.0);
                }
                if sat.negative[k] {
                    ek = ek.max(0.0);
                }
                let r = ek / I_FACTOR_RATE_RADPS;
                let i_factor = (1.0 - r * r).max(0.0);
                self.int[k] = (self.int[k] + i_factor * p.rate_i[k] * ek * dt)
                    .clamp(-p.rate_i_max_radps2, p.rate_i_max_radps2);
            }
        }
        let mut tau = alpha.component_mul(inertia);
        // Gyroscopic coupling ω × Jω.
        tau += rates.cross(&rates.component_mul(inertia));
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_acceleration_gives_level_attitude_and_weight_thrust() {
        let p = ControlParams::for_motor_lag(0.02);
        let (q, t) = thrust_and_attitude(&p, &Vector3::zeros(), 0.3, 1.5, 9.8, 100.0);
        let (r, pi, y) = math::euler_angles(&q);
        assert!(r.abs() < 1e-9 && pi.abs() < 1e-9 && (y - 0.3).abs() < 1e-9);
        assert!((t - 1.5 * 9.8).abs() < 1e-9);
    }

    #[test]
    fn forward_acceleration_pitches_nose_down_within_the_tilt_limit() {
        let p = ControlParams::for_motor_lag(0.02);
        let (q, _) = thrust_and_attitude(&p, &Vector3::new(30.0, 0.0, 0.0), 0.0, 1.0, 9.8, 100.0);
        let (_, pitch, _) = math::euler_angles(&q);
        assert!(
            pitch < 0.0 && pitch >= -p.tilt_max_rad - 1e-9,
            "pitch {pitch}"
        );
    }

    #[test]
    fn attitude_error_about_x_commands_a_roll_rate() {
        let p = ControlParams::for_motor_lag(0.02);
        let sp = math::quat_from_euler(0.1, 0.0, 0.0);
        let r = attitude_rates(&p, &UnitQuaternion::identity(), &sp);
        assert!(r.x > 0.5 && r.y.abs() < 1e-9 && r.z.abs() < 1e-9);
    }
}
