//! `rflysat rig` on the command line: exit codes and output.

use rflysat::hil::echo_peer::{EchoConfig, EchoPeer};
use std::process::Command;

fn rflysat() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rflysat"))
}

#[test]
fn probe_with_a_malformed_link_is_invalid_input() {
    let out = rflysat()
        .args(["rig", "probe", "--connect", "carrier-pigeon:7"])
        .output()
        .expect("run rflysat");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown scheme"), "{err}");
}

#[test]
fn probe_without_an_autopilot_is_an_infrastructure_error() {
    let out = rflysat()
        .args([
            "rig",
            "probe",
            "--connect",
            "tcp-listen:127.0.0.1:0",
            "--timeout-s",
            "0.2",
        ])
        .output()
        .expect("run rflysat");
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("timed out"), "{err}");
}

#[test]
fn probe_prints_the_autopilot_heartbeat_as_json() {
    // The echo autopilot listens on a port it has already bound (never picked and re-bound).
    let (peer, addr) = EchoPeer::listen_loopback(EchoConfig::default()).expect("echo peer");
    let out = rflysat()
        .args([
            "rig",
            "probe",
            "--connect",
            &format!("tcp:{addr}"),
            "--timeout-s",
            "60",
        ])
        .output()
        .expect("run rflysat");
    drop(peer);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["autopilot"], 12);
    assert_eq!(v["system_id"], 1);
    assert!(v["heartbeats"].as_u64().unwrap_or(0) >= 1);
}

#[test]
fn bench_prints_lockstep_and_real_time_figures() {
    let out = rflysat()
        .args([
            "rig",
            "bench",
            "--steps",
            "200",
            "--rt-seconds",
            "0.2",
            "--json",
        ])
        .output()
        .expect("run rflysat");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["lockstep"]["steps"], 200);
    assert!(v["lockstep"]["steps_per_s"].as_f64().unwrap_or(0.0) > 0.0);
    assert_eq!(v["real_time"]["driver"]["jitter"]["samples"], 50);
}
