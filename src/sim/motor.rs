//! Motors, ESCs and rotors: from the applied command to thrust, drag torque and speed.
//!
//! Both laws of [`MotorModel`] are implemented. The body sees the rotor state at the start of
//! each physics step, held over the step (RflySim's generated model behaves this way: its
//! specific force in a step is constant, see `tests/sim/sim_reference.rs`).

use crate::basics::math;
use crate::frame::{Frame, MotorModel, Spin};
use crate::signals::MAX_MOTORS;
use nalgebra::Vector3;

/// Longest command delay the delay line holds, in physics steps.
pub const MAX_DELAY_STEPS: usize = 32;

/// The motor law with its per-step constants.
#[derive(Debug, Clone)]
pub enum Law {
    /// ω_ss = Cr·u + ωb (u ≥ min), first-order lag, thrust Ct·ω², torque Cm·ω².
    Affine {
        cr: f64,
        wb: f64,
        /// 1 − exp(−dt/T): fraction of the gap to ω_ss closed in one step (1 when T = 0).
        alpha: f64,
        min_u: f64,
        max_u: f64,
        ct: f64,
        cm: f64,
        delay_steps: usize,
    },
    /// T = aT·u + bT, Q = aM·u + bM (u ≥ min), optional first-order lag on u.
    Static {
        a_t: f64,
        b_t: f64,
        a_m: f64,
        b_m: f64,
        poly: Option<[f64; 3]>,
        min_u: f64,
        max_u: f64,
        alpha: f64,
    },
}

/// Thrust/torque/speed of one rotor in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RotorOut {
    /// Thrust along −z body, N.
    pub thrust_n: f64,
    /// Drag-torque reaction on the body about +z body, N·m (sign from the spin).
    pub yaw_torque_nm: f64,
    /// Rotor speed, rad/s (0 when the static law has no speed polynomial).
    pub speed_radps: f64,
    /// Mechanical shaft power, W (for the battery).
    pub power_w: f64,
}

/// All motors of the vehicle.
#[derive(Debug, Clone)]
pub struct MotorBank {
    pub law: Law,
    pub count: usize,
    /// Rotor hub positions relative to the geometric centre, body FRD, m.
    pub hub_m: [Vector3<f64>; MAX_MOTORS],
    /// Spin about +z body: +1 CW seen from above, −1 CCW (RflySim's `dir` code).
    pub dir: [f64; MAX_MOTORS],
    /// Rotor inertia, kg·m² (gyroscopic moment).
    pub rotor_inertia: f64,
    /// Motor state: rotor speed (affine law) or lagged command (static law).
    state: [f64; MAX_MOTORS],
    /// Command delay line (affine law), ring buffer per motor.
    delay: [[f64; MAX_DELAY_STEPS]; MAX_MOTORS],
    delay_pos: usize,
    /// Rotor phase, rad (for blade-imbalance vibration).
    pub phase_rad: [f64; MAX_MOTORS],
}

/// Why a frame's motors cannot be simulated.
pub fn validate(frame: &Frame) -> Result<(), String> {
    let n = frame.motor_count();
    if n == 0 || n > MAX_MOTORS {
        return Err(format!(
            "frame `{}` has {n} rotors: expected 1 to {MAX_MOTORS} (a `custom` layout needs a `rotors` list)",
            frame.name
        ));
    }
    match &frame.motor {
        MotorModel::AffineSpeedFirstOrder {
            cr_rad_s,
            time_constant_s,
            min_throttle,
            max_throttle,
            input_delay_s,
            ..
        } => {
            if frame.propeller.is_none() {
                return Err(format!(
                    "frame `{}`: the affine_speed_first_order motor needs a `propeller` (ct, cm)",
                    frame.name
                ));
            }
            if cr_rad_s.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                || *time_constant_s < 0.0
                || *input_delay_s < 0.0
            {
                return Err(format!(
                    "frame `{}`: motor needs cr_rad_s > 0, time_constant_s ≥ 0, input_delay_s ≥ 0",
                    frame.name
                ));
            }
            if min_throttle >= max_throttle || min_throttle.is_nan() || max_throttle.is_nan() {
                return Err(format!(
                    "frame `{}`: motor min_throttle must be below max_throttle",
                    frame.name
                ));
            }
        }
        MotorModel::StaticLinearThrust {
            a_t_n,
            min_throttle,
            max_throttle,
            time_constant_s,
            ..
        } => {
            if a_t_n.is_nan()
                || *a_t_n <= 0.0
                || *time_constant_s < 0.0
                || min_throttle >= max_throttle
                || min_throttle.is_nan()
                || max_throttle.is_nan()
            {
                return Err(format!(
                    "frame `{}`: static_linear_thrust needs aT_n > 0, time_constant_s ≥ 0, min_throttle < max_throttle",
                    frame.name
                ));
            }
        }
    }
    Ok(())
}

fn lag_alpha(time_constant_s: f64, dt_s: f64) -> f64 {
    if time_constant_s > 0.0 {
        1.0 - math::exp(-dt_s / time_constant_s)
    } else {
        1.0
    }
}

impl MotorBank {
    /// The motors of a validated frame at physics step `dt_s`.
    pub fn new(frame: &Frame, dt_s: f64) -> Result<MotorBank, String> {
        validate(frame)?;
        let rotors = frame.rotor_list();
        let mut hub_m = [Vector3::zeros(); MAX_MOTORS];
        let mut dir = [0.0; MAX_MOTORS];
        for (i, r) in rotors.iter().enumerate() {
            let arm = r.arm_m.unwrap_or(frame.arm_length_m);
            let a = r.angle_deg.to_radians();
            hub_m[i] = Vector3::new(arm * math::cos(a), arm * math::sin(a), 0.0);
            dir[i] = match r.spin {
                Spin::Cw => 1.0,
                Spin::Ccw => -1.0,
            };
        }
        let (law, rotor_inertia) = match &frame.motor {
            MotorModel::AffineSpeedFirstOrder {
                cr_rad_s,
                wb_rad_s,
                time_constant_s,
                min_throttle,
                max_throttle,
                rotor_inertia_kg_m2,
                input_delay_s,
            } => {
                // validate() checked the propeller is present.
                let (ct, cm) = frame
                    .propeller
                    .as_ref()
                    .map(|p| (p.ct_n_per_rad2_s2, p.cm_nm_per_rad2_s2))
                    .unwrap_or((0.0, 0.0));
                let delay_steps = (input_delay_s / dt_s).round() as usize;
                if delay_steps >= MAX_DELAY_STEPS {
                    return Err(format!(
                        "frame `{}`: input_delay_s {input_delay_s} is {delay_steps} physics steps: at most {} supported",
                        frame.name,
                        MAX_DELAY_STEPS - 1
                    ));
                }
                (
                    Law::Affine {
                        cr: *cr_rad_s,
                        wb: *wb_rad_s,
                        alpha: lag_alpha(*time_constant_s, dt_s),
                        min_u: *min_throttle,
                        max_u: *max_throttle,
                        ct,
                        cm,
                        delay_steps,
                    },
                    *rotor_inertia_kg_m2,
                )
            }
            MotorModel::StaticLinearThrust {
                a_t_n,
                b_t_n,
                a_m_nm,
                b_m_nm,
                speed_poly_rad_s,
                min_throttle,
                max_throttle,
                time_constant_s,
                rotor_inertia_kg_m2,
            } => (
                Law::Static {
                    a_t: *a_t_n,
                    b_t: *b_t_n,
                    a_m: *a_m_nm,
                    b_m: *b_m_nm,
                    poly: *speed_poly_rad_s,
                    min_u: *min_throttle,
                    max_u: *max_throttle,
                    alpha: lag_alpha(*time_constant_s, dt_s),
                },
                *rotor_inertia_kg_m2,
            ),
        };
        Ok(MotorBank {
            law,
            count: rotors.len(),
            hub_m,
            dir,
            rotor_inertia,
            state: [0.0; MAX_MOTORS],
            delay: [[0.0; MAX_DELAY_STEPS]; MAX_MOTORS],
            delay_pos: 0,
            phase_rad: [0.0; MAX_MOTORS],
        })
    }

    /// Steady rotor state for a constant command `u` (speed for the affine law, the clamped
    /// command for the static law).
    #[inline]
    pub fn steady_state(&self, u: f64) -> f64 {
        match self.law {
            Law::Affine {
                cr,
                wb,
                min_u,
                max_u,
                ..
            } => {
                let u = u.clamp(0.0, max_u);
                if u >= min_u {
                    (cr * u + wb).max(0.0)
                } else {
                    0.0
                }
            }
            Law::Static { max_u, .. } => u.clamp(0.0, max_u),
        }
    }

    /// Thrust (N) of one rotor in the steady state of command `u`, without faults.
    pub fn steady_thrust_n(&self, u: f64) -> f64 {
        self.output_of(self.steady_state(u), 0, 1.0).thrust_n
    }

    /// Sets every rotor's state to the steady state of command `u`.
    pub fn set_steady(&mut self, u: f64) {
        let s = self.steady_state(u);
        for i in 0..self.count {
            self.state[i] = s;
        }
    }

    /// Sets rotor speeds directly (affine law; the static law takes the command whose speed
    /// polynomial is closest, or leaves the state for zero speeds).
    pub fn set_speeds(&mut self, speed_radps: &[f64; MAX_MOTORS]) {
        for i in 0..self.count {
            self.state[i] = match self.law {
                Law::Affine { .. } => speed_radps[i].max(0.0),
                Law::Static { .. } => self.command_for_speed(speed_radps[i]),
            };
        }
    }

    fn command_for_speed(&self, w: f64) -> f64 {
        if w <= 0.0 {
            return 0.0;
        }
        // Bisection on the (monotone in the flight range) static speed law.
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.output_of(mid, 0, 1.0).speed_radps < w {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Output of motor `i` for rotor state `s`, with speed factor `factor` (prop damage).
    #[inline]
    fn output_of(&self, s: f64, i: usize, factor: f64) -> RotorOut {
        match self.law {
            Law::Affine { ct, cm, .. } => {
                let w = s * factor;
                let q = cm * w * w;
                RotorOut {
                    thrust_n: ct * w * w,
                    yaw_torque_nm: -self.dir[i] * q,
                    speed_radps: w,
                    power_w: q * w,
                }
            }
            Law::Static {
                a_t,
                b_t,
                a_m,
                b_m,
                poly,
                min_u,
                ..
            } => {
                if s < min_u {
                    return RotorOut::default();
                }
                let f2 = factor * factor;
                let t = (a_t * s + b_t).max(0.0) * f2;
                let q = (a_m * s + b_m).max(0.0) * f2;
                let w = poly
                    .map(|[w1, w2, w3]| (w1 * s * s * s + w2 * s * s + w3 * s).max(0.0))
                    .unwrap_or(0.0)
                    * factor;
                RotorOut {
                    thrust_n: t,
                    yaw_torque_nm: -self.dir[i] * q,
                    speed_radps: w,
                    // Without a speed law, ideal momentum-theory power with figure of merit
                    // 0.6 on a rotor disc of 0.1 m² (only feeds the battery current).
                    power_w: if poly.is_some() {
                        q * w
                    } else {
                        math::powf(t, 1.5) / (2.0 * 1.225 * 0.1f64).sqrt() / 0.6
                    },
                }
            }
        }
    }

    /// The rotors' outputs for this step, from the current state (held over the step).
    /// `factor` scales each rotor's speed (prop damage). For the static law without lag the
    /// state is first brought to the command (`advance` is applied before output).
    #[inline]
    pub fn outputs(&self, factor: &[f64; MAX_MOTORS], out: &mut [RotorOut; MAX_MOTORS]) {
        for i in 0..self.count {
            out[i] = self.output_of(self.state[i], i, factor[i]);
        }
    }

    /// Rotor speeds only (rad/s, motor order; entries past `count` are left as they are):
    /// the `speed_radps` of [`Self::outputs`] without the thrust, torque and power terms
    /// (the truth output needs only these).
    #[inline]
    pub fn speeds(&self, factor: &[f64; MAX_MOTORS], out: &mut [f64; MAX_MOTORS]) {
        for i in 0..self.count {
            out[i] = match self.law {
                Law::Affine { .. } => self.state[i] * factor[i],
                Law::Static { poly, min_u, .. } => {
                    let s = self.state[i];
                    if s < min_u {
                        0.0
                    } else {
                        poly.map(|[w1, w2, w3]| (w1 * s * s * s + w2 * s * s + w3 * s).max(0.0))
                            .unwrap_or(0.0)
                            * factor[i]
                    }
                }
            };
        }
    }

    /// Whether the state must be advanced before the step's outputs (static law: the thrust
    /// responds to this step's command) or after (affine law: delayed first-order speed).
    #[inline]
    pub fn advance_first(&self) -> bool {
        matches!(self.law, Law::Static { .. })
    }

    /// Advances every motor by one physics step under the applied commands `u`.
    #[inline]
    pub fn advance(&mut self, u: &[f64; MAX_MOTORS], dt_s: f64) {
        match self.law {
            Law::Affine {
                alpha, delay_steps, ..
            } => {
                let pos = self.delay_pos;
                let read = (pos + MAX_DELAY_STEPS - delay_steps) % MAX_DELAY_STEPS;
                for i in 0..self.count {
                    self.delay[i][pos] = u[i];
                    let ud = self.delay[i][read];
                    let ss = self.steady_state(ud);
                    self.state[i] += alpha * (ss - self.state[i]);
                }
                self.delay_pos = (pos + 1) % MAX_DELAY_STEPS;
            }
            Law::Static {
                alpha,
                min_u,
                max_u,
                ..
            } => {
                for i in 0..self.count {
                    let target = u[i].clamp(0.0, max_u);
                    // Below the minimum the motor is off: no lag on stopping.
                    self.state[i] = if target < min_u {
                        target
                    } else {
                        self.state[i] + alpha * (target - self.state[i])
                    };
                }
            }
        }
        for i in 0..self.count {
            let w = self.state_speed(i);
            let mut p = self.phase_rad[i] + w * dt_s;
            if p >= std::f64::consts::TAU {
                // One turn per step at most below 6 kHz·rad; rem_euclid only beyond.
                p -= std::f64::consts::TAU;
                if p >= std::f64::consts::TAU {
                    p = p.rem_euclid(std::f64::consts::TAU);
                }
            }
            self.phase_rad[i] = p;
        }
    }

    fn state_speed(&self, i: usize) -> f64 {
        self.output_of(self.state[i], i, 1.0).speed_radps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::reference_frames::rflysim_quadx;

    #[test]
    fn speeds_are_the_speeds_of_outputs() {
        use crate::sim::reference_frames::{feisi_x200, feisi_x450};
        for frame in [rflysim_quadx(), feisi_x200(), feisi_x450()] {
            let mut m = MotorBank::new(&frame, 0.001).unwrap();
            for u in [0.0, 0.03, 0.3, 0.61, 0.95] {
                m.set_steady(u);
                let factor = [1.0, 0.8, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0];
                let mut out = [RotorOut::default(); MAX_MOTORS];
                m.outputs(&factor, &mut out);
                let mut w = [0.0; MAX_MOTORS];
                m.speeds(&factor, &mut w);
                for i in 0..MAX_MOTORS {
                    assert_eq!(
                        w[i].to_bits(),
                        out[i].speed_radps.to_bits(),
                        "{} u {u} motor {i}",
                        frame.name
                    );
                }
            }
        }
    }

    #[test]
    fn affine_law_is_zero_below_min_throttle_and_saturates() {
        let m = MotorBank::new(&rflysim_quadx(), 0.001).unwrap();
        assert_eq!(m.steady_state(0.049), 0.0);
        assert!((m.steady_state(0.05) - (842.1 * 0.05 + 22.83)).abs() < 1e-12);
        assert_eq!(m.steady_state(1.0), m.steady_state(0.95));
    }

    #[test]
    fn affine_command_is_delayed_one_step_then_lags() {
        let mut m = MotorBank::new(&rflysim_quadx(), 0.001).unwrap();
        let mut u = [0.0; MAX_MOTORS];
        u[..4].fill(0.5);
        let f = [1.0; MAX_MOTORS];
        let mut out = [RotorOut::default(); MAX_MOTORS];
        m.advance(&u, 0.001);
        m.outputs(&f, &mut out);
        assert_eq!(
            out[0].speed_radps, 0.0,
            "the first step still sees the old command"
        );
        m.advance(&u, 0.001);
        m.outputs(&f, &mut out);
        let ss = 842.1 * 0.5 + 22.83;
        let expect = ss * (1.0 - math::exp(-0.001f64 / 0.0214));
        assert!((out[0].speed_radps - expect).abs() < 1e-9);
    }

    #[test]
    fn spin_sign_gives_ccw_rotors_positive_yaw_torque() {
        let mut m = MotorBank::new(&rflysim_quadx(), 0.001).unwrap();
        m.set_steady(0.5);
        let mut out = [RotorOut::default(); MAX_MOTORS];
        m.outputs(&[1.0; MAX_MOTORS], &mut out);
        assert!(out[0].yaw_torque_nm > 0.0 && out[1].yaw_torque_nm > 0.0);
        assert!(out[2].yaw_torque_nm < 0.0 && out[3].yaw_torque_nm < 0.0);
        let net: f64 = out[..4].iter().map(|o| o.yaw_torque_nm).sum();
        assert!(net.abs() < 1e-12);
    }

    #[test]
    fn static_fit_is_gated_at_min_throttle() {
        let m = MotorBank::new(&crate::sim::reference_frames::feisi_x200(), 0.001).unwrap();
        assert_eq!(m.steady_thrust_n(0.0), 0.0);
        assert_eq!(m.steady_thrust_n(0.04), 0.0);
        assert!((m.steady_thrust_n(0.5) - (4.0568 * 0.5 + 1.3730)).abs() < 1e-12);
    }

    #[test]
    fn prop_damage_scales_speed_and_thrust_by_its_square() {
        let mut m = MotorBank::new(&rflysim_quadx(), 0.001).unwrap();
        m.set_steady(0.5);
        let mut f = [1.0; MAX_MOTORS];
        f[1] = 0.5;
        let mut out = [RotorOut::default(); MAX_MOTORS];
        m.outputs(&f, &mut out);
        assert!((out[1].speed_radps / out[0].speed_radps - 0.5).abs() < 1e-12);
        assert!((out[1].thrust_n / out[0].thrust_n - 0.25).abs() < 1e-12);
    }
}
