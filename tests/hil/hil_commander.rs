//! The upper controller against a pymavlink autopilot: every command's COMMAND_ACK checked
//! and timed out, GCS heartbeat, offboard streaming, and sharing one link with the sim side.

use crate::hil_common;

use hil_common::{f, python_peer_available, tcp_rig};
use nalgebra::Vector3;
use rflysat::hil::commander::{FailureType, FailureUnit, Setpoint};
use rflysat::hil::{CommandOutcome, Commander, CommanderConfig, HilDriver, PointMass, Px4Mode};
use serde_json::Value;
use std::time::{Duration, Instant};

/// Generous ACK time-out (a loaded CI machine may be slow to answer).
fn patient() -> CommanderConfig {
    CommanderConfig {
        ack_timeout: Duration::from_secs(5),
        attempts: 3,
        heartbeat_timeout: Duration::from_secs(10),
        ..CommanderConfig::default()
    }
}

/// Short ACK time-out, for the tests about time-outs.
fn impatient(ms: u64) -> CommanderConfig {
    CommanderConfig {
        ack_timeout: Duration::from_millis(ms),
        ..patient()
    }
}

fn commands_of(rep: &Value, cmd: u64) -> Vec<Value> {
    rep["commands"]
        .as_array()
        .expect("commands")
        .iter()
        .filter(|c| c["command"] == cmd)
        .cloned()
        .collect()
}

#[test]
fn arm_mode_takeoff_land_and_failure_injection_are_acknowledged() {
    if !python_peer_available("arm_mode_takeoff_land_and_failure_injection_are_acknowledged") {
        return;
    }
    let (_, port, peer) = tcp_rig(&[]);
    let mut c = Commander::new(port, patient()).expect("commander");
    assert!(c.arm(true, false).expect("link").accepted());
    assert!(c.set_mode(Px4Mode::Position).expect("link").accepted());
    assert!(c.takeoff(Some(500.0)).expect("link").accepted());
    assert!(c.land().expect("link").accepted());
    let r = c
        .inject_failure(FailureUnit::Motor, FailureType::Off, 1)
        .expect("link");
    assert_eq!(r.outcome, CommandOutcome::Accepted);
    assert_eq!(r.attempts, 1);
    // A later heartbeat reports armed and the PX4 POSCTL custom mode (bounded wait).
    let deadline = Instant::now() + Duration::from_secs(20);
    let st = loop {
        let st = c.peer();
        if st.armed() && st.custom_mode == Px4Mode::Position.custom_mode() {
            break st;
        }
        assert!(
            Instant::now() < deadline,
            "no armed POSCTL heartbeat: {st:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(st.armed());
    assert_eq!(st.custom_mode, Px4Mode::Position.custom_mode());
    assert_eq!(c.history().len(), 5);
    // A second GCS heartbeat one period after the first (bounded wait, not a timing bet).
    let deadline = Instant::now() + Duration::from_secs(20);
    while c.heartbeats_sent() < 2 {
        assert!(Instant::now() < deadline, "no second GCS heartbeat");
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(c);
    let rep = peer.finish();

    let arm = &commands_of(&rep, 400)[0];
    assert_eq!(arm["params"][0], 1.0);
    assert_eq!(arm["params"][1], 0.0);
    assert_eq!(arm["target"], serde_json::json!([1, 1]));
    let mode = &commands_of(&rep, 176)[0];
    assert_eq!(mode["params"][0], 1.0); // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert_eq!(mode["params"][1], 3.0); // POSCTL
    let takeoff = &commands_of(&rep, 22)[0];
    assert_eq!(takeoff["params"][6], 500.0);
    let fail = &commands_of(&rep, 420)[0];
    assert_eq!(fail["params"][0], 101.0); // FAILURE_UNIT_SYSTEM_MOTOR
    assert_eq!(fail["params"][1], 1.0); // FAILURE_TYPE_OFF
    assert_eq!(fail["params"][2], 1.0); // instance
    // Both GCS heartbeats sent before the close arrived (the close drains), all MAV_TYPE_GCS.
    assert!(rep["gcs_heartbeats"].as_u64().unwrap_or(0) >= 2);
    assert!(
        rep["gcs_heartbeat_types"]
            .as_array()
            .expect("types")
            .iter()
            .all(|t| t == 6)
    );
}

#[test]
fn a_rejected_command_reports_its_mav_result() {
    if !python_peer_available("a_rejected_command_reports_its_mav_result") {
        return;
    }
    let (_, port, peer) = tcp_rig(&["--reject", "176:2"]);
    let mut c = Commander::new(port, patient()).expect("commander");
    let r = c.set_mode(Px4Mode::Offboard).expect("link");
    assert_eq!(r.outcome, CommandOutcome::Rejected(2)); // MAV_RESULT_DENIED
    assert_eq!(r.attempts, 1);
    drop(c);
    peer.finish();
}

#[test]
fn an_unanswered_command_times_out_after_its_retries() {
    if !python_peer_available("an_unanswered_command_times_out_after_its_retries") {
        return;
    }
    let (_, port, peer) = tcp_rig(&["--ignore", "21"]);
    let mut c = Commander::new(port, impatient(150)).expect("commander");
    let r = c.land().expect("link");
    assert_eq!(r.outcome, CommandOutcome::TimedOut);
    assert_eq!(r.attempts, 3);
    assert!(r.latency_s >= 0.45, "{}", r.latency_s);
    drop(c);
    let rep = peer.finish();
    let sent = commands_of(&rep, 21);
    let confirmations: Vec<_> = sent.iter().map(|c| c["confirmation"].clone()).collect();
    assert_eq!(confirmations, vec![0, 1, 2]);
}

#[test]
fn in_progress_extends_the_wait_for_the_final_ack() {
    if !python_peer_available("in_progress_extends_the_wait_for_the_final_ack") {
        return;
    }
    // The final ACK comes 4 s after IN_PROGRESS, well past the 1.5 s ACK time-out (which
    // leaves a loaded machine's Python peer time to send IN_PROGRESS before a resend).
    let (_, port, peer) = tcp_rig(&[
        "--in-progress",
        "22",
        "--in-progress-s",
        "4",
        "--idle-exit",
        "30",
    ]);
    let mut c = Commander::new(port, impatient(1500)).expect("commander");
    let r = c.takeoff(None).expect("link");
    assert_eq!(r.outcome, CommandOutcome::Accepted);
    assert_eq!(r.attempts, 1);
    assert!(r.latency_s >= 3.99, "{}", r.latency_s);
    drop(c);
    let rep = peer.finish();
    assert!(commands_of(&rep, 22)[0]["params"][6].is_null()); // NaN: default height
}

#[test]
fn offboard_setpoints_stream_before_and_during_offboard() {
    if !python_peer_available("offboard_setpoints_stream_before_and_during_offboard") {
        return;
    }
    let (_, port, peer) = tcp_rig(&[]);
    let cfg = CommanderConfig {
        setpoint_period: Duration::from_millis(50),
        offboard_warmup: Duration::from_millis(400),
        ..patient()
    };
    let mut c = Commander::new(port, cfg).expect("commander");
    let sp = Setpoint::Position {
        pos_ned_m: Vector3::new(0.0, 0.0, -5.0),
        yaw_rad: 0.0,
    };
    assert!(c.enter_offboard(sp).expect("link").accepted());
    // Let the stream run on in OFFBOARD for eight more setpoints (bounded wait).
    let (sent, deadline) = (c.setpoints_sent(), Instant::now() + Duration::from_secs(20));
    while c.setpoints_sent() < sent + 8 {
        assert!(Instant::now() < deadline, "the setpoint stream stopped");
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(c);
    let rep = peer.finish();
    let mode_at = f(&commands_of(&rep, 176)[0], "wall_s");
    let times: Vec<f64> = rep["setpoint_wall_s"]
        .as_array()
        .expect("times")
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let before = times.iter().filter(|&&t| t < mode_at).count();
    let after = times.iter().filter(|&&t| t > mode_at).count();
    assert!(before >= 6, "{before} setpoints before OFFBOARD");
    assert!(after >= 6, "{after} setpoints after OFFBOARD");
    // Never a gap near PX4's 0.5 s offboard-loss limit: well above 2 Hz throughout.
    assert!(times.windows(2).all(|w| w[1] - w[0] < 0.4));
    let first = &rep["setpoint_first"];
    assert_eq!(first["z"], -5.0);
    assert_eq!(first["coordinate_frame"], 1); // MAV_FRAME_LOCAL_NED
}

#[test]
fn sim_side_and_commander_share_one_link() {
    if !python_peer_available("sim_side_and_commander_share_one_link") {
        return;
    }
    // Starts disarmed: motors stay at zero until the commander arms it.
    let (sim, port, peer) = tcp_rig(&["--throttle", "0.6"]);
    let mut c = Commander::new(port, patient()).expect("commander");
    let flight = std::thread::spawn(move || {
        // Every reply waited for: they are counted exactly below.
        let mut d = HilDriver::new(sim, hil_common::patient_lockstep());
        d.wait_for_autopilot().expect("heartbeat");
        let mut plant = PointMass::new(0.001);
        // Fly disarmed until the commander's arm lands mid-flight (whenever the machine gets
        // to it), then 1000 steps armed; bounded by a wall-clock watchdog.
        let (mut armed_at_us, mut steps, mut armed_steps) = (None, 0u64, 0u64);
        let watchdog = Instant::now() + Duration::from_secs(60);
        while armed_steps < 1000 {
            assert!(Instant::now() < watchdog, "never armed in {steps} steps");
            let cmd = d.step(&mut plant).expect("lockstep step");
            steps += 1;
            if cmd.armed && armed_at_us.is_none() {
                armed_at_us = Some(d.stats().sim_time_us);
            }
            if armed_at_us.is_some() {
                armed_steps += 1;
            }
        }
        (armed_at_us, plant.alt_m(), d.stats(), steps)
    });
    let r = c.arm(true, true).expect("link");
    assert!(r.accepted());
    let (armed_at_us, alt_m, stats, steps) = flight.join().expect("flight thread");
    drop(c);
    let rep = peer.finish();
    assert!(armed_at_us.is_some_and(|t| t > 0), "{armed_at_us:?}");
    assert!(alt_m > 0.1, "climbed {alt_m} m after arming");
    assert_eq!(stats.replies, steps);
    assert_eq!(commands_of(&rep, 400)[0]["params"][1], 21196.0);
    assert_eq!(rep["replies_sent"], steps);
}
