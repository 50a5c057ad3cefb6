//! The simulator side against a pymavlink autopilot over TCP loopback: rates, units,
//! fields_updated, time monotonicity, lockstep, and link faults injected mid-run.

use crate::hil_common;

use hil_common::{Peer, f, python_peer_available, tcp_rig, u64s};
use rflysat::hil::link::LinkError;
use rflysat::hil::{DriverConfig, HilDriver, Pacing, PointMass};
use rflysat::sim::Plant;
use std::time::Duration;

fn driver(sim: rflysat::hil::SimPort, pacing: Pacing, reply_timeout_ms: u64) -> HilDriver {
    HilDriver::new(
        sim,
        DriverConfig {
            pacing,
            reply_timeout: Duration::from_millis(reply_timeout_ms),
            heartbeat_timeout: Duration::from_secs(10),
            ..DriverConfig::default()
        },
    )
}

/// A lockstep driver that waits for every reply ([`hil_common::patient_lockstep`]).
fn patient_driver(sim: rflysat::hil::SimPort) -> HilDriver {
    HilDriver::new(sim, hil_common::patient_lockstep())
}

fn finish(d: HilDriver, peer: Peer) -> serde_json::Value {
    drop(d); // closes the link: the peer sees end of stream and writes its report
    peer.finish()
}

#[test]
fn lockstep_sends_250_hz_sensors_and_10_hz_gps_in_px4_units() {
    if !python_peer_available("lockstep_sends_250_hz_sensors_and_10_hz_gps_in_px4_units") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--armed", "--throttle", "0.6"]);
    let mut d = patient_driver(sim);
    let hb = d.wait_for_autopilot().expect("heartbeat");
    assert_eq!(hb.autopilot, 12, "PX4 heartbeat");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 2_000_000).expect("2 s of lockstep");
    let last = d.last_command();
    let rep = finish(d, peer);

    // Lockstep: one reply per sensor message, every reply applied, nothing stale.
    assert_eq!(stats.steps, 500);
    assert_eq!(stats.replies, 500);
    assert_eq!(stats.physics_steps, 2000);
    assert_eq!((stats.stale_replies, stats.non_lockstep_replies), (0, 0));
    assert_eq!(rep["replies_sent"], 500);

    // HIL_SENSOR: every 4 ms of simulated time from 0, strictly increasing, all fields.
    let t = u64s(&rep["sensor_time_us"]);
    // PX4 starts its lockstep clock at the first nonzero sensor time: stamps are one period
    // ahead of the plant.
    assert_eq!(t, (1..=500).map(|k| k * 4000).collect::<Vec<_>>());
    let rate_hz = (t.len() - 1) as f64 / ((t[t.len() - 1] - t[0]) as f64 * 1e-6);
    assert!((rate_hz - 250.0).abs() < 1e-9, "{rate_hz}");
    assert!(u64s(&rep["sensor_fields"]).iter().all(|&x| x == 0x1BFF));
    assert!(u64s(&rep["sensor_ids"]).iter().all(|&x| x == 0));

    // Units at rest (t = 0): specific force −g, gauss, hPa, m, °C.
    let s0 = &rep["sensor_first"];
    assert!((f(s0, "zacc") + 9.80665).abs() < 1e-4);
    assert!((f(s0, "xmag") - 0.21).abs() < 1e-6 && (f(s0, "zmag") - 0.43).abs() < 1e-6);
    assert!(
        (f(s0, "abs_pressure") - 955.7).abs() < 1.0,
        "{}",
        f(s0, "abs_pressure")
    );
    assert!((f(s0, "pressure_alt") - 488.0).abs() < 1e-3);
    assert!((f(s0, "temperature") - (15.0 - 0.0065 * 488.0)).abs() < 1e-4);
    // Climbing at throttle 0.6 > hover 0.5: pressure altitude increased.
    assert!(f(&rep["sensor_last"], "pressure_alt") > 489.0);
    assert!(last.armed && (last.motors[0] - 0.6).abs() < 1e-6);
    assert!(plant.alt_m() > 1.0, "{}", plant.alt_m());

    // HIL_GPS at 10 Hz of simulated time, degE7 / mm / cm, course unknown at rest.
    let g = u64s(&rep["gps_time_us"]);
    assert_eq!(g, (0..20).map(|k| 4000 + k * 100_000).collect::<Vec<_>>());
    let g0 = &rep["gps_first"];
    assert_eq!(g0["lat"], 473_977_420);
    assert_eq!(g0["lon"], 85_455_940);
    assert_eq!(g0["alt"], 488_000);
    assert_eq!(
        (g0["eph"].clone(), g0["epv"].clone()),
        (50.into(), 80.into())
    );
    assert_eq!(g0["cog"], 65535);
    assert_eq!(
        (g0["fix_type"].clone(), g0["satellites_visible"].clone()),
        (3.into(), 12.into())
    );

    // HIL_STATE_QUATERNION was requested at 5000 µs: 200 Hz of simulated time (the request
    // arrives just after the heartbeat, so the first step or two may precede it).
    assert_eq!(rep["state_count"], stats.states_sent);
    assert!(
        (395..=400).contains(&stats.states_sent),
        "{}",
        stats.states_sent
    );
    assert_eq!(rep["state_first"]["attitude_quaternion"][0], 1.0);
}

#[test]
fn no_sensor_is_sent_before_the_autopilot_heartbeat() {
    if !python_peer_available("no_sensor_is_sent_before_the_autopilot_heartbeat") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--mode", "silent"]);
    let d = HilDriver::new(
        sim,
        DriverConfig {
            heartbeat_timeout: Duration::from_millis(300),
            ..DriverConfig::default()
        },
    );
    let e = d.wait_for_autopilot().unwrap_err();
    assert!(matches!(e, LinkError::Timeout { .. }), "{e}");
    let rep = finish(d, peer);
    assert_eq!(rep["sensor_time_us"].as_array().map(Vec::len), Some(0));
}

#[test]
fn a_stalled_autopilot_is_stepped_over_until_the_watchdog() {
    if !python_peer_available("a_stalled_autopilot_is_stepped_over_until_the_watchdog") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--mode", "stall", "--after", "30", "--idle-exit", "30"]);
    // Each of the 30 answered steps may take the Python peer up to 2 s on a loaded machine
    // (counted exactly below); after the stall each step waits 2 s, the watchdog is 6 s.
    let mut d = HilDriver::new(
        sim,
        DriverConfig {
            pacing: Pacing::Lockstep,
            reply_timeout: Duration::from_secs(6),
            step_timeout: Duration::from_secs(2),
            heartbeat_timeout: Duration::from_secs(10),
            ..DriverConfig::default()
        },
    );
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let e = d.run_for(&mut plant, 1_000_000).unwrap_err();
    assert!(
        matches!(
            e,
            LinkError::Timeout {
                waiting_for: "HIL_ACTUATOR_CONTROLS",
                ..
            }
        ),
        "{e}"
    );
    let stats = d.stats();
    // 30 answered steps, then each unanswered one waits `step_timeout` (2 s) and steps on
    // with the last outputs, until the autopilot has been silent past the 6 s watchdog. A reply
    // later than 2 s (a loaded machine) is stepped over too and counted stale when it arrives.
    assert_eq!(stats.replies + stats.stale_replies, 30, "{stats:?}");
    assert!(stats.missed_replies >= 1, "{stats:?}");
    // Every step is answered, stepped over, or a pre-roll step (the first reply later than the
    // 20 ms pre-roll wait); the last, failing wait is a missed reply without a step.
    assert_eq!(
        stats.steps,
        stats.replies + stats.missed_replies + stats.preroll_steps - 1,
        "{stats:?}"
    );
    assert_eq!(plant.time_us(), stats.steps * 4000);
    let rep = finish(d, peer);
    let t = u64s(&rep["sensor_time_us"]);
    assert_eq!(t.len() as u64, stats.steps + 1);
    assert_eq!(t.last(), Some(&((stats.steps + 1) * 4000)));
}

#[test]
fn garbage_bytes_and_undecodable_frames_are_skipped_and_counted() {
    if !python_peer_available("garbage_bytes_and_undecodable_frames_are_skipped_and_counted") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--mode", "garbage", "--after", "20", "--armed"]);
    let mut d = patient_driver(sim);
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let stats = d
        .run_for(&mut plant, 1_000_000)
        .expect("garbage does not stop the run");
    assert_eq!(stats.replies, 250);
    let decode = d.peer().decode;
    let rep = finish(d, peer);
    let junk = rep["garbage_bytes_sent"].as_u64().expect("count");
    assert!(junk > 200, "{junk}");
    assert_eq!(decode.bytes_skipped, junk);
    // The CRC-valid HEARTBEAT with MAV_TYPE 200 does not parse: skipped and counted.
    assert_eq!(decode.parse_errors, 1);
    assert!(decode.frames_ok >= 250);
}

#[test]
fn a_disconnect_mid_run_is_reported_as_closed() {
    if !python_peer_available("a_disconnect_mid_run_is_reported_as_closed") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--mode", "disconnect", "--after", "40"]);
    let mut d = patient_driver(sim);
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let e = d.run_for(&mut plant, 1_000_000).unwrap_err();
    assert!(matches!(e, LinkError::Closed), "{e}");
    assert_eq!(d.stats().steps, 40);
    let rep = finish(d, peer);
    assert_eq!(rep["end"], "disconnect");
}

#[test]
fn slow_replies_are_waited_for_without_advancing_time() {
    if !python_peer_available("slow_replies_are_waited_for_without_advancing_time") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--mode", "slow", "--after", "0", "--slow-ms", "10"]);
    let mut d = patient_driver(sim);
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 200_000).expect("slow but alive");
    assert_eq!(stats.steps, 50);
    assert_eq!(stats.replies, 50);
    // 50 replies, each at least 10 ms late: 0.2 s of simulated time took ≥ 0.5 s.
    assert!(stats.wall_s >= 0.5, "{}", stats.wall_s);
    finish(d, peer);
}

#[test]
fn hitl_real_time_pacing_reads_flags_as_a_motor_mask() {
    if !python_peer_available("hitl_real_time_pacing_reads_flags_as_a_motor_mask") {
        return;
    }
    let (sim, _, peer) = tcp_rig(&["--hitl", "--armed", "--throttle", "0.55"]);
    let mut d = driver(sim, Pacing::RealTime, 1000);
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 1_000_000).expect("1 s of real time");
    let last = d.last_command();
    let rep = finish(d, peer);
    assert_eq!(stats.steps, 250);
    // Real time: one simulated second took about one wall-clock second.
    assert!(stats.wall_s > 0.95, "{}", stats.wall_s);
    let j = stats.jitter.expect("jitter measured in real time");
    assert_eq!(j.samples, 250);
    assert!(j.p50_us <= j.p99_us && j.p99_us <= j.max_us);
    // flags = 0x0F is the motor mask (outputs 0–3), not "lockstep off".
    assert_eq!(stats.non_lockstep_replies, 0);
    assert!(last.armed);
    assert!(last.as_slice().iter().all(|&m| (m - 0.55).abs() < 1e-6));
    let t = u64s(&rep["sensor_time_us"]);
    assert_eq!(t.len(), 250);
    let gaps: Vec<(usize, u64, u64)> = t
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] != w[0] + 4000)
        .map(|(i, w)| (i, w[0], w[1]))
        .collect();
    assert!(gaps.is_empty(), "uneven sensor times: {gaps:?}");
}
