//! The simulator side over a serial link, played by a pseudo-terminal pair: opened by a path
//! containing ':' (built as a serial config, not a URL), and through `TTYPort::pair()` with a
//! pyserial peer.

use crate::hil_common;

use hil_common::{Peer, python_peer_available, test_options, u64s};
use rflysat::hil::connection;
use rflysat::hil::link::{self, LinkError, LinkSpec};
use rflysat::hil::{DriverConfig, HilDriver, PointMass};
use serialport::SerialPort;
use std::path::Path;
use std::time::{Duration, Instant};

/// Every reply waited for: the tests count them exactly.
fn lockstep_config() -> DriverConfig {
    hil_common::patient_lockstep()
}

/// Start a peer that creates a pty and links its slave at `dir/tty:hil0`; wait for the link.
fn pty_peer(extra: &[&str]) -> (Peer, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("tty:hil0").to_string_lossy().into_owned();
    let mut args = vec!["--pty-link", path.as_str()];
    args.extend_from_slice(extra);
    let peer = Peer::spawn(&args);
    let deadline = Instant::now() + Duration::from_secs(10);
    while !Path::new(&path).exists() {
        assert!(Instant::now() < deadline, "peer did not create {path}");
        std::thread::sleep(Duration::from_millis(20));
    }
    (peer, path, dir)
}

#[test]
fn lockstep_over_a_serial_path_that_contains_a_colon() {
    if !python_peer_available("lockstep_over_a_serial_path_that_contains_a_colon") {
        return;
    }
    let (peer, path, _dir) = pty_peer(&["--armed"]);
    let spec: LinkSpec = format!("serial:{path}").parse().expect("spec");
    assert_eq!(
        spec,
        LinkSpec::Serial {
            path: path.clone(),
            baud: 921_600
        }
    );
    let (sim, _) = connection::open(&spec, &test_options()).expect("open the pty");
    let mut d = HilDriver::new(sim, lockstep_config());
    d.wait_for_autopilot().expect("heartbeat over the pty");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 1_000_000).expect("1 s of lockstep");
    assert_eq!(stats.replies, 250);
    drop(d);
    let rep = peer.finish();
    let t = u64s(&rep["sensor_time_us"]);
    // Stamped one period ahead of the plant: PX4's lockstep clock starts at a nonzero time.
    assert_eq!(t, (1..=250).map(|k| k * 4000).collect::<Vec<_>>());
    assert_eq!(rep["gps_time_us"].as_array().map(Vec::len), Some(10));
    assert_eq!(rep["bad_frames_received"], 0);
}

#[test]
fn a_pyserial_peer_on_a_ttyport_pair() {
    if !python_peer_available("a_pyserial_peer_on_a_ttyport_pair") {
        return;
    }
    let (master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let slave_path = slave.name().expect("slave has a path");
    let peer = Peer::spawn(&["--serial", &slave_path, "--armed"]);
    let (r, w, c) = link::from_serial_port(master, &test_options()).expect("wrap the master");
    let (sim, _) = connection::start(r, w, c);
    let mut d = HilDriver::new(sim, lockstep_config());
    d.wait_for_autopilot().expect("heartbeat over the pty");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 500_000).expect("0.5 s of lockstep");
    assert_eq!(stats.replies, 125);
    assert_eq!(d.peer().decode.bytes_skipped, 0);
    drop(d);
    let rep = peer.finish();
    assert_eq!(rep["sensor_time_us"].as_array().map(Vec::len), Some(125));
    drop(slave);
}

#[test]
fn a_pty_hang_up_mid_run_is_reported_as_closed() {
    if !python_peer_available("a_pty_hang_up_mid_run_is_reported_as_closed") {
        return;
    }
    let (peer, path, _dir) = pty_peer(&["--mode", "disconnect", "--after", "25"]);
    let (sim, _) = connection::open(&LinkSpec::serial(path), &test_options()).expect("open");
    let mut d = HilDriver::new(sim, lockstep_config());
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let e = d.run_for(&mut plant, 1_000_000).unwrap_err();
    assert!(matches!(e, LinkError::Closed), "{e}");
    assert_eq!(d.stats().steps, 25);
    drop(d);
    assert_eq!(peer.finish()["end"], "disconnect");
}
