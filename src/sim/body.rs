//! Rigid-body 6-DOF dynamics: state, forces and moments, RK4.
//!
//! Position and velocity NED (m, m/s), attitude as the quaternion body FRD → NED, body rates
//! FRD. Rotor forces are held over a step ([`StepInputs`]); drag, gyroscopic moment and ground
//! contact are re-evaluated at every RK4 stage.

use crate::basics::math;
use crate::frame::DragModel;
use crate::signals::MAX_MOTORS;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// The integrated state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_mps: Vector3<f64>,
    /// Body → NED (kept unit by normalising after each step).
    pub att: Quaternion<f64>,
    pub rates_radps: Vector3<f64>,
}

impl BodyState {
    fn add_scaled(&self, d: &BodyState, h: f64) -> BodyState {
        BodyState {
            pos_ned_m: self.pos_ned_m + d.pos_ned_m * h,
            vel_ned_mps: self.vel_ned_mps + d.vel_ned_mps * h,
            att: self.att + d.att * h,
            rates_radps: self.rates_radps + d.rates_radps * h,
        }
    }

    /// Attitude as a unit quaternion.
    pub fn unit_att(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(self.att)
    }
}

/// Mass properties (change with load faults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    pub mass_kg: f64,
    pub inertia: Matrix3<f64>,
    pub inertia_inv: Matrix3<f64>,
    /// Centre of mass relative to the geometric centre (rotor plane origin), body FRD, m.
    pub cg_body_m: Vector3<f64>,
}

impl MassProps {
    /// Mass properties with the centre of mass at the geometric centre and a diagonal
    /// inertia (the frame's principal moments, kg·m²).
    pub fn principal(mass_kg: f64, inertia_kg_m2: [f64; 3]) -> MassProps {
        MassProps {
            mass_kg,
            inertia: Matrix3::from_diagonal(&Vector3::from(inertia_kg_m2)),
            inertia_inv: Matrix3::from_diagonal(&Vector3::from(inertia_kg_m2.map(|j| 1.0 / j))),
            cg_body_m: Vector3::zeros(),
        }
    }
}

/// Aerodynamic and ground constants of the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroParams {
    pub drag_model: DragModel,
    pub cd: Vector3<f64>,
    pub rot_model: DragModel,
    pub ccm: Vector3<f64>,
    /// Aerodynamic centre below the geometric centre, m (+z FRD).
    pub aero_center_m: f64,
}

/// Everything held constant over one physics step.
#[derive(Debug, Clone, Copy)]
pub struct StepInputs {
    /// Total rotor force, body FRD, N (thrust along −z plus vibration).
    pub rotor_force_b: Vector3<f64>,
    /// Total rotor moment about the geometric centre (thrust arms, drag torques, vibration).
    pub rotor_moment_b: Vector3<f64>,
    /// Σ dirᵢ·Jm·ωᵢ: rotor angular momentum about body z, kg·m²/s.
    pub rotor_momentum_z: f64,
    pub wind_ned_mps: Vector3<f64>,
    /// Multiplier on the air-relative velocity (airspeed-noise fault), 1 nominal.
    pub airspeed_factor: f64,
    pub gravity_mps2: f64,
}

/// Forces evaluated at one state (for the derivative and for the truth outputs).
#[derive(Debug, Clone, Copy)]
pub struct Loads {
    /// Specific force, body FRD (non-gravitational force / mass), m/s².
    pub specific_force_b: Vector3<f64>,
    pub accel_ned: Vector3<f64>,
    pub ang_accel_b: Vector3<f64>,
}

/// Ground contact: a strongly over-damped spring–damper on the penetration (damping
/// 2·m·`GROUND_DAMP_PER_S`, stiffness m·`GROUND_STIFF_RAD_S`², damping ratio 2) that only
/// pushes. Over-damped, the penetration returns to zero without crossing it and the normal
/// force stays positive on the way out: nothing bounces. A 13 m/s impact sinks ~0.15 m, a
/// 1 m/s landing ~1 cm. Horizontal viscous friction and a levelling moment (RflySim's
/// −(20·tilt + 5·ω)·m·g·0.0333) act while it pushes.
const GROUND_DAMP_PER_S: f64 = 40.0;
const GROUND_STIFF_RAD_S: f64 = 20.0;
const GROUND_FRICTION_PER_S: f64 = 20.0;

fn drag(model: DragModel, c: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    match model {
        DragModel::Linear => -c.component_mul(v),
        DragModel::Quadratic => -c.component_mul(&v.component_mul(&v.abs())),
    }
}

/// The forces at one state, and what the moments need from them.
struct Forces {
    r: nalgebra::Rotation3<f64>,
    /// Total body force (rotors, drag, ground), body FRD, N.
    force_b: Vector3<f64>,
    f_drag_b: Vector3<f64>,
    ground_n: f64,
    /// The ground's levelling moment, `Some` only while the ground pushes.
    ground_moment_b: Option<Vector3<f64>>,
}

/// Forces at state `x` (no moments): shared by [`loads`] and [`specific_force`], so the truth
/// output computes exactly the same specific force without the moment and inertia terms.
#[inline(always)]
fn forces(x: &BodyState, inp: &StepInputs, mp: &MassProps, aero: &AeroParams) -> Forces {
    let q = UnitQuaternion::new_unchecked(x.att);
    let r = q.to_rotation_matrix();
    let w = x.rates_radps;
    let m = mp.mass_kg;

    // Body drag on the air-relative velocity, at the aerodynamic centre.
    let v_air_b =
        r.inverse_transform_vector(&(x.vel_ned_mps - inp.wind_ned_mps)) * inp.airspeed_factor;
    let f_drag_b = drag(aero.drag_model, &aero.cd, &v_air_b);
    let mut force_b = inp.rotor_force_b + f_drag_b;

    // Ground contact at z ≥ 0 (NED; the ground is the take-off plane).
    let g = inp.gravity_mps2;
    let mut ground_n = 0.0;
    let mut ground_moment_b = None;
    let pen = x.pos_ned_m.z;
    if pen >= 0.0 {
        let other_z = m * g + (r * force_b).z;
        let k = m * GROUND_STIFF_RAD_S * GROUND_STIFF_RAD_S;
        let c = 2.0 * m * GROUND_DAMP_PER_S;
        ground_n = (other_z + k * pen + c * x.vel_ned_mps.z).max(0.0);
        if ground_n > 0.0 {
            let friction = Vector3::new(
                -GROUND_FRICTION_PER_S * m * x.vel_ned_mps.x,
                -GROUND_FRICTION_PER_S * m * x.vel_ned_mps.y,
                -ground_n,
            );
            force_b += r.inverse_transform_vector(&friction);
            let down_b = r.inverse_transform_vector(&Vector3::z());
            let roll = math::atan2(down_b.y, down_b.z);
            let pitch = math::asin((-down_b.x).clamp(-1.0, 1.0));
            let scale = m * g * 0.0333;
            ground_moment_b = Some(
                Vector3::new(
                    -20.0 * roll - 5.0 * w.x,
                    -20.0 * pitch - 5.0 * w.y,
                    -5.0 * w.z,
                ) * scale,
            );
        }
    }
    Forces {
        r,
        force_b,
        f_drag_b,
        ground_n,
        ground_moment_b,
    }
}

/// Specific force (body FRD, m/s²) and ground normal force (N) at state `x`: the parts of
/// [`loads`] the truth output needs, bit-identical to them.
pub fn specific_force(
    x: &BodyState,
    inp: &StepInputs,
    mp: &MassProps,
    aero: &AeroParams,
) -> (Vector3<f64>, f64) {
    let f = forces(x, inp, mp, aero);
    (f.force_b / mp.mass_kg, f.ground_n)
}

/// Forces, moments and accelerations at state `x`. Inlined into each RK4 stage: the call
/// and the returned struct cost more than a tenth of the evaluation.
#[inline(always)]
pub fn loads(x: &BodyState, inp: &StepInputs, mp: &MassProps, aero: &AeroParams) -> Loads {
    let Forces {
        r,
        force_b,
        f_drag_b,
        ground_moment_b,
        ..
    } = forces(x, inp, mp, aero);
    let w = x.rates_radps;
    let m = mp.mass_kg;
    let g = inp.gravity_mps2;
    // RflySim's drag moment [F_y·D, −F_x·D, 0] (QuadModelv), D = aero_center_below_cg_m.
    let d = aero.aero_center_m;
    let mut moment_b = inp.rotor_moment_b
        + Vector3::new(f_drag_b.y * d, -f_drag_b.x * d, 0.0)
        + drag(aero.rot_model, &aero.ccm, &w);
    // Gyroscopic moment of the rotors (RflySim's sign convention: [q·h, −p·h, 0]).
    let h = inp.rotor_momentum_z;
    moment_b += Vector3::new(w.y * h, -w.x * h, 0.0);
    // Ground levelling moment while the ground pushes.
    if let Some(gm) = ground_moment_b {
        moment_b += gm;
    }
    // Moments of the body forces about the centre of mass when it is off the geometric centre
    // (load shift): the forces act at the geometric centre.
    moment_b += (-mp.cg_body_m).cross(&force_b);

    let accel_ned = r * force_b / m + Vector3::new(0.0, 0.0, g);
    let ang_accel_b = mp.inertia_inv * (moment_b - w.cross(&(mp.inertia * w)));
    Loads {
        specific_force_b: force_b / m,
        accel_ned,
        ang_accel_b,
    }
}

fn derivative(x: &BodyState, inp: &StepInputs, mp: &MassProps, aero: &AeroParams) -> BodyState {
    derivative_from(x, &loads(x, inp, mp, aero))
}

fn derivative_from(x: &BodyState, l: &Loads) -> BodyState {
    let w = x.rates_radps;
    let qdot = x.att * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
    BodyState {
        pos_ned_m: x.vel_ned_mps,
        vel_ned_mps: l.accel_ned,
        att: qdot,
        rates_radps: l.ang_accel_b,
    }
}

/// One classical RK4 step of `dt_s`; the attitude is renormalised afterwards. Also returns
/// the loads at the start of the step (the first stage), for the IMU filters.
pub fn rk4(
    x: &BodyState,
    inp: &StepInputs,
    mp: &MassProps,
    aero: &AeroParams,
    dt_s: f64,
) -> (BodyState, Loads) {
    let l1 = loads(x, inp, mp, aero);
    let k1 = derivative_from(x, &l1);
    let k2 = derivative(&x.add_scaled(&k1, 0.5 * dt_s), inp, mp, aero);
    let k3 = derivative(&x.add_scaled(&k2, 0.5 * dt_s), inp, mp, aero);
    let k4 = derivative(&x.add_scaled(&k3, dt_s), inp, mp, aero);
    let mut out = *x;
    let h6 = dt_s / 6.0;
    out.pos_ned_m += (k1.pos_ned_m + (k2.pos_ned_m + k3.pos_ned_m) * 2.0 + k4.pos_ned_m) * h6;
    out.vel_ned_mps +=
        (k1.vel_ned_mps + (k2.vel_ned_mps + k3.vel_ned_mps) * 2.0 + k4.vel_ned_mps) * h6;
    out.att += (k1.att + (k2.att + k3.att) * 2.0 + k4.att) * h6;
    out.rates_radps +=
        (k1.rates_radps + (k2.rates_radps + k3.rates_radps) * 2.0 + k4.rates_radps) * h6;
    let n = out.att.norm();
    if n > 0.0 {
        out.att /= n;
    }
    (out, l1)
}

/// Rotor force and moment about the geometric centre from per-rotor thrusts, yaw torques and
/// in-plane vibration forces.
pub fn rotor_wrench(
    count: usize,
    hub_m: &[Vector3<f64>; MAX_MOTORS],
    thrust_n: &[f64; MAX_MOTORS],
    yaw_nm: &[f64; MAX_MOTORS],
    vib_b: &[Vector3<f64>; MAX_MOTORS],
) -> (Vector3<f64>, Vector3<f64>) {
    let mut f = Vector3::zeros();
    let mut m = Vector3::zeros();
    for i in 0..count {
        let fi = Vector3::new(vib_b[i].x, vib_b[i].y, -thrust_n[i]);
        f += fi;
        m += hub_m[i].cross(&fi);
        m.z += yaw_nm[i];
    }
    (f, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> BodyState {
        BodyState {
            pos_ned_m: Vector3::new(1.0, -2.0, -3.0),
            vel_ned_mps: Vector3::new(0.7, -1.3, 0.4),
            att: *math::quat_from_euler(0.2, -0.1, 1.1).quaternion(),
            rates_radps: Vector3::new(0.3, -0.5, 0.9),
        }
    }

    fn inputs() -> StepInputs {
        StepInputs {
            rotor_force_b: Vector3::new(0.01, -0.02, -14.0),
            rotor_moment_b: Vector3::new(0.05, -0.03, 0.01),
            rotor_momentum_z: 0.002,
            wind_ned_mps: Vector3::new(1.0, 0.5, 0.0),
            airspeed_factor: 1.0,
            gravity_mps2: 9.8,
        }
    }

    fn aero() -> AeroParams {
        AeroParams {
            drag_model: DragModel::Quadratic,
            cd: Vector3::new(0.05, 0.05, 0.1),
            rot_model: DragModel::Linear,
            ccm: Vector3::new(0.01, 0.01, 0.02),
            aero_center_m: 0.05,
        }
    }

    #[test]
    fn specific_force_is_that_of_loads() {
        let mp = MassProps::principal(1.5, [0.021, 0.022, 0.037]);
        for z in [-3.0, 0.01] {
            let mut x = state();
            x.pos_ned_m.z = z;
            let l = loads(&x, &inputs(), &mp, &aero());
            let (f, n) = specific_force(&x, &inputs(), &mp, &aero());
            assert_eq!(f.map(f64::to_bits), l.specific_force_b.map(f64::to_bits));
            assert_eq!(
                n > 0.0,
                z > 0.0,
                "ground force only on the ground (z = {z})"
            );
        }
    }
}
