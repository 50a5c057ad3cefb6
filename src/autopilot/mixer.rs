//! Control allocation: collective thrust and body torques → per-rotor thrust → motor commands.
//!
//! The allocation works in thrust space (newtons) with the pseudo-inverse of the frame's
//! effectiveness matrix, then inverts the frame's motor law to get normalised commands.
//! Saturation is resolved as PX4's control allocator does with air mode off
//! (`ControlAllocationSequentialDesaturation`, `MC_AIRMODE` 0): collective lowered first,
//! then roll, then pitch reduced; yaw last, with 15 % headroom bought by lowering the
//! collective (see [`Mixer`]).

use crate::basics::math;
use crate::frame::{Frame, MotorModel, Spin};
use crate::signals::MAX_MOTORS;
use nalgebra::{DMatrix, Vector3};

/// The frame's static motor law, inverted: thrust of one rotor (N) ↔ normalised command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThrustLaw {
    /// T = ct·(cr·u + wb)², zero below `u_min`.
    Quadratic {
        ct: f64,
        cr: f64,
        wb: f64,
        u_min: f64,
        u_max: f64,
    },
    /// T = at·u + bt, zero below `u_min`.
    Linear {
        at: f64,
        bt: f64,
        u_min: f64,
        u_max: f64,
    },
}

impl ThrustLaw {
    /// The law of a frame, and the yaw torque per newton of thrust (m).
    pub fn of(frame: &Frame) -> (ThrustLaw, f64) {
        match &frame.motor {
            MotorModel::AffineSpeedFirstOrder {
                cr_rad_s,
                wb_rad_s,
                min_throttle,
                max_throttle,
                ..
            } => {
                let (ct, cm) = frame
                    .propeller
                    .as_ref()
                    .map(|p| (p.ct_n_per_rad2_s2, p.cm_nm_per_rad2_s2))
                    .unwrap_or((1e-5, 1.6e-7));
                (
                    ThrustLaw::Quadratic {
                        ct,
                        cr: *cr_rad_s,
                        wb: *wb_rad_s,
                        u_min: *min_throttle,
                        u_max: *max_throttle,
                    },
                    cm / ct,
                )
            }
            MotorModel::StaticLinearThrust {
                a_t_n,
                b_t_n,
                a_m_nm,
                min_throttle,
                max_throttle,
                ..
            } => (
                ThrustLaw::Linear {
                    at: *a_t_n,
                    bt: *b_t_n,
                    u_min: *min_throttle,
                    u_max: *max_throttle,
                },
                (a_m_nm / a_t_n).abs(),
            ),
        }
    }

    /// Thrust (N) of one rotor at command `u`.
    pub fn thrust_n(&self, u: f64) -> f64 {
        match *self {
            ThrustLaw::Quadratic {
                ct,
                cr,
                wb,
                u_min,
                u_max,
            } => {
                if u < u_min {
                    0.0
                } else {
                    let w = (cr * u.min(u_max) + wb).max(0.0);
                    ct * w * w
                }
            }
            ThrustLaw::Linear {
                at,
                bt,
                u_min,
                u_max,
            } => {
                if u < u_min {
                    0.0
                } else {
                    (at * u.min(u_max) + bt).max(0.0)
                }
            }
        }
    }

    /// The command (in [u_min, u_max]) that gives thrust `t_n`.
    pub fn command_for(&self, t_n: f64) -> f64 {
        let (u, lo, hi) = match *self {
            ThrustLaw::Quadratic {
                ct,
                cr,
                wb,
                u_min,
                u_max,
            } => ((((t_n.max(0.0)) / ct).sqrt() - wb) / cr, u_min, u_max),
            ThrustLaw::Linear {
                at,
                bt,
                u_min,
                u_max,
            } => ((t_n - bt) / at, u_min, u_max),
        };
        u.clamp(lo, hi)
    }

    /// Thrust slope (N per unit command) of one rotor at command `u` (0 outside the
    /// command range).
    pub fn slope_n(&self, u: f64) -> f64 {
        match *self {
            ThrustLaw::Quadratic {
                ct,
                cr,
                wb,
                u_min,
                u_max,
            } => {
                if u < u_min || u > u_max {
                    0.0
                } else {
                    2.0 * ct * (cr * u + wb).max(0.0) * cr
                }
            }
            ThrustLaw::Linear {
                at, u_min, u_max, ..
            } => {
                if u < u_min || u > u_max {
                    0.0
                } else {
                    at
                }
            }
        }
    }

    /// Idle (armed, least) command.
    pub fn u_min(&self) -> f64 {
        match *self {
            ThrustLaw::Quadratic { u_min, .. } | ThrustLaw::Linear { u_min, .. } => u_min,
        }
    }

    /// Greatest command the motor accepts.
    pub fn u_max(&self) -> f64 {
        match *self {
            ThrustLaw::Quadratic { u_max, .. } | ThrustLaw::Linear { u_max, .. } => u_max,
        }
    }
}

/// Per axis (roll, pitch, yaw): the allocation could not give all of the torque asked for,
/// in the positive / negative direction (PX4's `control_allocator_status` unallocated
/// torque, which its rate controller reads to stop integrating into the saturation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Saturation {
    pub positive: [bool; 3],
    pub negative: [bool; 3],
}

/// Allocation from (collective thrust, body torque) to motor commands.
///
/// PX4's sequential desaturation with air mode off (`MC_AIRMODE` 0, its default), worked in
/// each rotor's thrust range normalised to 0…1: roll, pitch and collective are mixed; the
/// collective is lowered (never raised) until no rotor exceeds its maximum; then roll, then
/// pitch, are reduced as far as needed to unsaturate; yaw is added last, reduced until every
/// rotor fits within its range widened by 15 % at the top, and the collective is lowered
/// once more to bring the rotors back under their maximum. So when a rotor saturates, yaw
/// keeps its authority at the cost of collective thrust, as in PX4.
#[derive(Debug, Clone)]
pub struct Mixer {
    n: usize,
    /// Pseudo-inverse rows: per rotor, thrust per (collective N, τx, τy, τz N·m).
    pinv: [[f64; 4]; MAX_MOTORS],
    /// Desaturation directions (collective, roll, pitch, yaw): the pseudo-inverse columns in
    /// normalised thrust, scaled as PX4 scales its mix matrix (collective by its mean
    /// magnitude, roll and pitch by one common √2·RMS, yaw by its largest entry).
    desat: [[f64; MAX_MOTORS]; 4],
    /// Per rotor: body torque (N·m) per newton of its thrust (its effectiveness column).
    effect: [Vector3<f64>; MAX_MOTORS],
    law: ThrustLaw,
    t_min_n: f64,
    t_max_n: f64,
}

/// Yaw may push a rotor this share of its range above its maximum before the collective is
/// lowered to make room (PX4's "some yaw response at maximum thrust").
const YAW_HEADROOM: f64 = 0.15;
/// Rotors whose share of a desaturation direction is below this are not used to compute its
/// gain (as PX4, to avoid huge gains from weakly effective rotors).
const DESAT_MIN_EFFECT: f64 = 0.2;

impl Mixer {
    /// Builds the allocation of `frame` (rotor geometry, spin directions, motor law).
    pub fn new(frame: &Frame) -> Mixer {
        let rotors = frame.rotor_list();
        let n = rotors.len().min(MAX_MOTORS);
        let (law, k_yaw_m) = ThrustLaw::of(frame);
        let mut b = DMatrix::<f64>::zeros(4, n.max(1));
        let mut effect = [Vector3::zeros(); MAX_MOTORS];
        for (i, r) in rotors.iter().take(n).enumerate() {
            let arm = r.arm_m.unwrap_or(frame.arm_length_m);
            let a = r.angle_deg.to_radians();
            let (x, y) = (arm * math::cos(a), arm * math::sin(a));
            // Thrust along −z_body at (x, y, 0): torque r × F = (−y·T, x·T, 0).
            b[(0, i)] = 1.0;
            b[(1, i)] = -y;
            b[(2, i)] = x;
            // A CCW rotor (seen from above) pushes the body clockwise: +z FRD.
            b[(3, i)] = match r.spin {
                Spin::Ccw => k_yaw_m,
                Spin::Cw => -k_yaw_m,
            };
            effect[i] = Vector3::new(b[(1, i)], b[(2, i)], b[(3, i)]);
        }
        let mut pinv = [[0.0; 4]; MAX_MOTORS];
        if let Ok(p) = b.clone().pseudo_inverse(1e-12) {
            for (i, row) in pinv.iter_mut().enumerate().take(n) {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = p[(i, j)];
                }
            }
        }
        let t_min_n = law.thrust_n(law.u_min());
        let t_max_n = law.thrust_n(law.u_max());
        Mixer {
            n,
            desat: desaturation_directions(&pinv, n),
            effect,
            pinv,
            law,
            t_min_n,
            t_max_n,
        }
    }

    pub fn motor_count(&self) -> usize {
        self.n
    }

    pub fn law(&self) -> &ThrustLaw {
        &self.law
    }

    /// Body torque (N·m) per unit of PX4's normalised torque command on each axis (roll,
    /// pitch, yaw), with every motor at command `u`. PX4's mix matrix is the desaturation
    /// directions (a quad X: ±0.707 per rotor for roll and pitch, ±1 for yaw; measured in the
    /// data set's HITL ULog ST024, `actuator_outputs` against `actuator_controls_0`) and its
    /// entries are added to the motor commands; each changes its rotor's thrust by the motor
    /// law's slope at `u`.
    pub fn torque_per_unit_command(&self, u: f64) -> Vector3<f64> {
        let slope = self.law.slope_n(u);
        let mut t = Vector3::zeros();
        for axis in 0..3 {
            for i in 0..self.n {
                t[axis] += self.effect[i][axis] * self.desat[axis + 1][i] * slope;
            }
        }
        t
    }

    /// PX4's mix matrix entries of rotor `i` (collective, roll, pitch, yaw).
    pub fn mix_entries(&self, i: usize) -> [f64; 4] {
        [
            self.desat[0][i],
            self.desat[1][i],
            self.desat[2][i],
            self.desat[3][i],
        ]
    }

    /// Greatest total thrust (N) with every motor at its maximum.
    pub fn max_total_thrust_n(&self) -> f64 {
        self.t_max_n * self.n as f64
    }

    /// Motor commands for a collective thrust (N) and body torque (N·m), desaturated as
    /// PX4 does with air mode off (see [`Mixer`]). Writes `n` commands into `out` and returns
    /// the axes whose torque could not be given in full.
    pub fn mix(
        &self,
        thrust_n: f64,
        torque_nm: &Vector3<f64>,
        out: &mut [f64; MAX_MOTORS],
    ) -> Saturation {
        let n = self.n;
        let range = self.t_max_n - self.t_min_n;
        if n == 0 || range <= 0.0 {
            out.fill(0.0);
            return Saturation::default();
        }
        // Normalised thrust of each rotor: 0 at idle, 1 at its maximum.
        let mut a = [0.0; MAX_MOTORS];
        let mut yaw = [0.0; MAX_MOTORS];
        for i in 0..n {
            let p = &self.pinv[i];
            a[i] =
                (p[0] * thrust_n + p[1] * torque_nm.x + p[2] * torque_nm.y - self.t_min_n) / range;
            yaw[i] = p[3] * torque_nm.z / range;
        }
        let [d_col, d_roll, d_pitch, d_yaw] = &self.desat;
        // Collective: only ever lowered.
        desaturate(&mut a[..n], &d_col[..n], 1.0, true);
        desaturate(&mut a[..n], &d_roll[..n], 1.0, false);
        desaturate(&mut a[..n], &d_pitch[..n], 1.0, false);
        for i in 0..n {
            a[i] += yaw[i];
        }
        desaturate(&mut a[..n], &d_yaw[..n], 1.0 + YAW_HEADROOM, false);
        desaturate(&mut a[..n], &d_col[..n], 1.0, true);
        // Torque the clipped rotors give, against the torque asked for.
        let mut given = Vector3::zeros();
        for i in 0..n {
            let t = self.t_min_n + a[i].clamp(0.0, 1.0) * range;
            out[i] = self.law.command_for(t);
            given += self.effect[i] * t;
        }
        for v in out.iter_mut().skip(n) {
            *v = 0.0;
        }
        let mut sat = Saturation::default();
        for k in 0..3 {
            // Relative tolerance: the pseudo-inverse round trip is exact to rounding.
            let tol = 1e-6 * (1.0 + torque_nm[k].abs());
            let unallocated = torque_nm[k] - given[k];
            sat.positive[k] = unallocated > tol;
            sat.negative[k] = unallocated < -tol;
        }
        sat
    }
}

/// Scaled desaturation directions (see [`Mixer::desat`]).
fn desaturation_directions(pinv: &[[f64; 4]; MAX_MOTORS], n: usize) -> [[f64; MAX_MOTORS]; 4] {
    let mut d = [[0.0; MAX_MOTORS]; 4];
    if n == 0 {
        return d;
    }
    let col = |j: usize| (0..n).map(move |i| pinv[i][j]);
    let nonzero = |j: usize| col(j).filter(|v| v.abs() > 1e-9).count();
    let rms_scale = |j: usize| {
        let k = nonzero(j);
        if k == 0 {
            0.0
        } else {
            (col(j).map(|v| v * v).sum::<f64>() / (k as f64 / 2.0)).sqrt()
        }
    };
    let s_col = {
        let k = nonzero(0);
        if k == 0 {
            0.0
        } else {
            col(0).map(f64::abs).sum::<f64>() / k as f64
        }
    };
    let s_rp = rms_scale(1).max(rms_scale(2));
    let s_yaw = col(3).fold(0.0, f64::max);
    for (j, s) in [(0, s_col), (1, s_rp), (2, s_rp), (3, s_yaw)] {
        if s > 0.0 {
            for i in 0..n {
                d[j][i] = pinv[i][j] / s;
            }
        }
    }
    d
}

/// The gain along `dir` that brings `a` back into [0, `max`] as far as one step can: the
/// sum of the most negative and the most positive gain any saturated rotor asks for
/// (rotors weakly on `dir` are left out).
fn desaturation_gain(a: &[f64], dir: &[f64], max: f64) -> f64 {
    let (mut k_lo, mut k_hi) = (0.0f64, 0.0f64);
    for (&ai, &di) in a.iter().zip(dir) {
        if di.abs() < DESAT_MIN_EFFECT {
            continue;
        }
        let k = if ai < 0.0 {
            -ai / di
        } else if ai > max {
            (max - ai) / di
        } else {
            continue;
        };
        k_lo = k_lo.min(k);
        k_hi = k_hi.max(k);
    }
    k_lo + k_hi
}

/// Moves `a` along `dir` to reduce its saturation: one full step, then half a step more
/// (PX4's two passes). `reduce_only`: never move along +`dir` (the collective is never
/// raised to lift a rotor off its minimum).
fn desaturate(a: &mut [f64], dir: &[f64], max: f64, reduce_only: bool) {
    let k = desaturation_gain(a, dir, max);
    if reduce_only && k > 0.0 {
        return;
    }
    for (ai, &di) in a.iter_mut().zip(dir) {
        *ai += k * di;
    }
    let k = 0.5 * desaturation_gain(a, dir, max);
    for (ai, &di) in a.iter_mut().zip(dir) {
        *ai += k * di;
    }
}

/// Frames built in code for unit tests.
#[cfg(test)]
pub(crate) mod test_frames {
    use crate::frame::*;

    /// The classic RflySim F450 at 1.515 kg (the data set's vehicle).
    pub(crate) fn f450() -> Frame {
        Frame {
            name: "test-f450".into(),
            description: None,
            layout: Layout::QuadX,
            mass_kg: 1.515,
            inertia_kg_m2: [0.0211, 0.0219, 0.0366],
            arm_length_m: 0.225,
            rotors: vec![],
            motor: MotorModel::AffineSpeedFirstOrder {
                cr_rad_s: 1148.0,
                wb_rad_s: -141.4,
                time_constant_s: 0.02,
                min_throttle: 0.05,
                max_throttle: 0.95,
                rotor_inertia_kg_m2: 1.287e-4,
                input_delay_s: 0.0,
            },
            propeller: Some(Propeller {
                ct_n_per_rad2_s2: 1.105e-5,
                cm_nm_per_rad2_s2: 1.779e-7,
            }),
            aero: Aero {
                body_drag: Drag {
                    model: DragModel::Quadratic,
                    cd: [0.055; 3],
                },
                aero_center_below_cg_m: 0.0,
                rotational_drag: RotationalDrag {
                    model: DragModel::Quadratic,
                    ccm: [0.0035, 0.0039, 0.0034],
                },
            },
            battery: None,
        }
    }

    /// The Feisi FS-X200 identified model (static linear thrust, linear drag).
    pub(crate) fn fs_x200() -> Frame {
        Frame {
            name: "test-fs-x200".into(),
            description: None,
            layout: Layout::QuadX,
            mass_kg: 1.0192,
            inertia_kg_m2: [0.004045449016934, 0.005687196910089, 0.006354207817261],
            arm_length_m: 0.1,
            rotors: vec![],
            motor: MotorModel::StaticLinearThrust {
                a_t_n: 4.0568,
                b_t_n: 1.3730,
                a_m_nm: 0.1094,
                b_m_nm: -0.0215,
                speed_poly_rad_s: None,
                min_throttle: 0.05,
                max_throttle: 1.0,
                time_constant_s: 0.0,
                rotor_inertia_kg_m2: 0.0,
            },
            propeller: None,
            aero: Aero {
                body_drag: Drag {
                    model: DragModel::Linear,
                    cd: [0.3684, 0.3274, 0.5],
                },
                aero_center_below_cg_m: 0.0,
                rotational_drag: RotationalDrag {
                    model: DragModel::Linear,
                    ccm: [0.0062, 0.0048, 0.0051],
                },
            },
            battery: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_frames::f450;
    use super::*;

    #[test]
    fn hover_thrust_maps_to_the_motor_law_hover_command() {
        let m = Mixer::new(&f450());
        let mut u = [0.0; MAX_MOTORS];
        m.mix(1.515 * 9.80162, &Vector3::zeros(), &mut u);
        for &ui in &u[..4] {
            assert!((ui - 0.628).abs() < 0.002, "u = {ui}");
        }
    }

    #[test]
    fn positive_roll_torque_speeds_up_the_left_rotors() {
        let m = Mixer::new(&f450());
        let mut u = [0.0; MAX_MOTORS];
        m.mix(14.0, &Vector3::new(0.2, 0.0, 0.0), &mut u);
        // Motors 2 (back-left) and 3 (front-left) are on −y.
        assert!(u[1] > u[0] && u[2] > u[3]);
    }

    #[test]
    fn saturation_keeps_roll_authority_and_drops_collective() {
        let m = Mixer::new(&f450());
        let mut u = [0.0; MAX_MOTORS];
        let tau = Vector3::new(0.5, 0.0, 0.0);
        m.mix(m.max_total_thrust_n(), &tau, &mut u);
        let t: Vec<f64> = u[..4].iter().map(|&x| m.law().thrust_n(x)).collect();
        let roll = -0.225 * math::sin(45f64.to_radians()) * (t[0] - t[1] - t[2] + t[3]);
        assert!((roll - 0.5).abs() < 1e-6, "roll torque {roll}");
    }

    /// Collective thrust (N) and body torque (N·m) the commands give.
    fn wrench(m: &Mixer, u: &[f64; MAX_MOTORS]) -> (f64, Vector3<f64>) {
        let mut t = 0.0;
        let mut tau = Vector3::zeros();
        for (i, &ui) in u.iter().enumerate().take(m.motor_count()) {
            let ti = m.law().thrust_n(ui);
            t += ti;
            tau += m.effect[i] * ti;
        }
        (t, tau)
    }

    #[test]
    fn yaw_at_full_thrust_is_bought_by_lowering_the_collective() {
        // PX4 with air mode off: yaw may push rotors 15 % of their range above the maximum,
        // then the collective is lowered until they fit; roll/pitch are untouched.
        let m = Mixer::new(&f450());
        let mut u = [0.0; MAX_MOTORS];
        let asked_t = 0.95 * m.max_total_thrust_n();
        let tau = Vector3::new(0.0, 0.0, 0.3);
        let sat = m.mix(asked_t, &tau, &mut u);
        let (t, given) = wrench(&m, &u);
        assert!(t < asked_t - 1.0, "collective {t} of {asked_t}");
        assert!(given.z > 0.05, "yaw torque {}", given.z);
        assert!(given.x.abs() < 1e-9 && given.y.abs() < 1e-9, "{given}");
        assert!(sat.positive[2] && !sat.negative[2], "{sat:?}");
        assert!(!sat.positive[0] && !sat.negative[0] && !sat.positive[1] && !sat.negative[1]);
    }

    #[test]
    fn the_collective_is_never_raised_to_lift_a_rotor_off_idle() {
        // A roll torque larger than the thrust can carry at low collective: the collective
        // stays; roll is reduced instead (and reported saturated).
        let m = Mixer::new(&f450());
        let mut u = [0.0; MAX_MOTORS];
        let asked_t = 4.0 * m.law().thrust_n(0.2);
        let sat = m.mix(asked_t, &Vector3::new(1.0, 0.0, 0.0), &mut u);
        let (t, given) = wrench(&m, &u);
        assert!(t <= asked_t + 1e-6, "collective {t} > {asked_t}");
        assert!(given.x > 0.0 && given.x < 1.0, "roll {}", given.x);
        assert!(sat.positive[0], "{sat:?}");
    }

    #[test]
    fn an_unsaturated_mix_gives_the_wrench_asked_for_and_reports_nothing() {
        let m = Mixer::new(&f450());
        let mut u = [0.0; MAX_MOTORS];
        let tau = Vector3::new(0.05, -0.04, 0.01);
        let sat = m.mix(15.0, &tau, &mut u);
        let (t, given) = wrench(&m, &u);
        assert!(
            (t - 15.0).abs() < 1e-6 && (given - tau).norm() < 1e-6,
            "{t} {given}"
        );
        assert_eq!(sat, Saturation::default());
    }
}
