//! Open-loop replays of RflySim's own model (shared/data/reference-trajectories): same initial
//! state, same motor commands u from the CSV, 1 ms steps; the trajectory must match within the
//! tolerances stated per scenario and quantity.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rflysat::case::{Rates, Site};
use rflysat::signals::{ActuatorCommand, MAX_MOTORS};
use rflysat::sim::reference_frames::rflysim_quadx;
use rflysat::sim::{InitialState, Simulator};
use std::path::Path;

const DIR: &str = "../shared/data/reference-trajectories";

/// One CSV row.
struct Row {
    t: f64,
    pos: Vector3<f64>,
    vel: Vector3<f64>,
    att: UnitQuaternion<f64>,
    rates: Vector3<f64>,
    rotor_radps: [f64; 4],
    u: [f64; 4],
    acc_b: Vector3<f64>,
}

fn load(name: &str) -> Option<Vec<Row>> {
    let path = Path::new(DIR).join(name);
    if !Path::new(DIR).exists() {
        println!("skipping: {DIR} not found");
        return None;
    }
    let text = std::fs::read_to_string(&path).expect("reference CSV readable");
    let mut rows = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse().expect("number"))
            .collect();
        assert_eq!(v.len(), 28, "28 columns in {name}");
        let rpm = |i: usize| v[i] * std::f64::consts::TAU / 60.0;
        rows.push(Row {
            t: v[0],
            pos: Vector3::new(v[1], v[2], v[3]),
            vel: Vector3::new(v[4], v[5], v[6]),
            att: UnitQuaternion::new_normalize(Quaternion::new(v[7], v[8], v[9], v[10])),
            rates: Vector3::new(v[14], v[15], v[16]),
            rotor_radps: [rpm(17), rpm(18), rpm(19), rpm(20)],
            u: [v[21], v[22], v[23], v[24]],
            acc_b: Vector3::new(v[25], v[26], v[27]),
        });
    }
    Some(rows)
}

/// Largest errors over a replay.
#[derive(Debug, Default)]
struct Errors {
    pos_m: f64,
    vel_mps: f64,
    att_rad: f64,
    rates_radps: f64,
    rotor_rel: f64,
    acc_mps2: f64,
}

/// Replays `rows` up to `t_end_s` and returns the largest errors.
fn replay(rows: &[Row], t_end_s: f64) -> Errors {
    let first = &rows[0];
    let z0 = first.pos.z.round();
    let mut w0 = [0.0; MAX_MOTORS];
    w0[..4].copy_from_slice(&first.rotor_radps);
    let init = InitialState {
        pos_ned_m: Vector3::new(0.0, 0.0, z0),
        rotor_speed_radps: Some(w0),
        ..InitialState::default()
    };
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        0,
        init,
    )
    .expect("reference frame is valid");
    let mut e = Errors::default();
    for row in rows.iter().take_while(|r| r.t <= t_end_s + 1e-9) {
        // The CSV row k holds the rotor speed and body acceleration used during step k (the
        // state before it) and the kinematic state after it.
        let before = sim.truth();
        let mut cmd = ActuatorCommand::disarmed(4);
        cmd.armed = true;
        cmd.motors[..4].copy_from_slice(&row.u);
        sim.step(&cmd);
        let after = sim.truth();
        for i in 0..4 {
            let ref_w = row.rotor_radps[i];
            let rel = (before.rotor_speed_radps[i] - ref_w).abs() / ref_w.max(100.0);
            e.rotor_rel = e.rotor_rel.max(rel);
        }
        // Body kinematic acceleration = specific force + gravity in body axes.
        // RflySim's AccB: the body-axes derivative of the body velocity, a_b − ω × v_b, at the
        // state after the step under that step's rotor forces.
        let g = sim.env().gravity_mps2(after.alt_m());
        let g_b = after
            .att
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, g));
        let v_b = after.att.inverse_transform_vector(&after.vel_ned_mps);
        let acc_b = after.specific_force_mps2 + g_b - after.rates_radps.cross(&v_b);
        let d = (acc_b - row.acc_b).norm();
        e.acc_mps2 = e.acc_mps2.max(d);
        e.pos_m = e.pos_m.max((after.pos_ned_m - row.pos).norm());
        e.vel_mps = e.vel_mps.max((after.vel_ned_mps - row.vel).norm());
        e.att_rad = e.att_rad.max(after.att.angle_to(&row.att));
        e.rates_radps = e.rates_radps.max((after.rates_radps - row.rates).norm());
    }
    e
}

/// Tolerances of one replay, per quantity (all far above the CSV's 6–9 printed digits and
/// far below anything a controller or an assessment could notice).
struct Tol {
    pos_m: f64,
    vel_mps: f64,
    att_rad: f64,
    rates_radps: f64,
    /// Rotor speed relative to max(ω, 100 rad/s); the CSV prints rpm with 6 digits.
    rotor_rel: f64,
    acc_mps2: f64,
}

const TIGHT: Tol = Tol {
    pos_m: 1e-3,
    vel_mps: 1e-3,
    att_rad: 1e-4,
    rates_radps: 1e-3,
    rotor_rel: 1e-5,
    acc_mps2: 1e-3,
};

fn check(name: &str, t_end_s: Option<f64>, tol: &Tol) {
    let Some(rows) = load(name) else { return };
    let t_end = t_end_s.unwrap_or_else(|| rows.last().map(|r| r.t).unwrap_or(0.0));
    let e = replay(&rows, t_end);
    println!("{name} to {t_end} s: {e:?}");
    assert!(e.pos_m < tol.pos_m, "{name}: position error {} m", e.pos_m);
    assert!(
        e.vel_mps < tol.vel_mps,
        "{name}: velocity error {} m/s",
        e.vel_mps
    );
    assert!(
        e.att_rad < tol.att_rad,
        "{name}: attitude error {} rad",
        e.att_rad
    );
    assert!(
        e.rates_radps < tol.rates_radps,
        "{name}: rate error {} rad/s",
        e.rates_radps
    );
    assert!(
        e.rotor_rel < tol.rotor_rel,
        "{name}: rotor speed error {}",
        e.rotor_rel
    );
    assert!(
        e.acc_mps2 < tol.acc_mps2,
        "{name}: acceleration error {} m/s²",
        e.acc_mps2
    );
}

#[test]
fn open_loop_hover_for_5_s_matches_rflysim() {
    check("rfly_hover_openloop.csv", None, &TIGHT);
}

#[test]
fn full_throttle_climb_matches_rflysim() {
    check("rfly_full_throttle.csv", None, &TIGHT);
}

#[test]
fn motor_1_stop_tumble_matches_rflysim() {
    check("rfly_motor1_stop.csv", None, &TIGHT);
}

#[test]
fn yaw_imbalance_matches_rflysim() {
    check("rfly_yaw_imbalance.csv", None, &TIGHT);
}

#[test]
fn drop_from_15_m_matches_rflysim_until_touchdown() {
    // Until the last step above the ground. After touchdown (1.912 s) the ground models differ on purpose: RflySim's damper lets the
    // vehicle sink 0.47 m; ours stops it within centimetres (tests/sim_analytic.rs).
    check("rfly_drop15.csv", Some(1.911), &TIGHT);
}

#[test]
fn drop_from_15_m_comes_to_rest_on_the_ground_without_bouncing() {
    let Some(rows) = load("rfly_drop15.csv") else {
        return;
    };
    let mut w0 = [0.0; MAX_MOTORS];
    w0[..4].copy_from_slice(&rows[0].rotor_radps);
    let init = InitialState {
        pos_ned_m: Vector3::new(0.0, 0.0, -15.0),
        rotor_speed_radps: Some(w0),
        ..InitialState::default()
    };
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        0,
        init,
    )
    .unwrap();
    let mut highest_after_contact = f64::MAX;
    let mut touched = false;
    for row in &rows {
        let mut cmd = ActuatorCommand::disarmed(4);
        cmd.motors[..4].copy_from_slice(&row.u);
        sim.step(&cmd);
        let z = sim.truth().pos_ned_m.z;
        touched |= z >= 0.0;
        if touched {
            highest_after_contact = highest_after_contact.min(z);
        }
    }
    let t = sim.truth();
    let last = rows.last().unwrap();
    assert!(touched && t.on_ground);
    assert!(
        highest_after_contact > -0.005,
        "bounced {} m up",
        -highest_after_contact
    );
    assert!(
        t.vel_ned_mps.norm() < 0.05,
        "still moving at {}",
        t.vel_ned_mps.norm()
    );
    // RflySim rests deeper in its softer ground; both are at rest, within half a metre.
    assert!((t.pos_ned_m.z - last.pos.z).abs() < 0.5);
}
