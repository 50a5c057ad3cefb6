//! The emulated rig (`rflysat rig emulate`): rflysat's built-in autopilot behind the HIL link
//! flies the full simulator in lockstep, commanded over the same link like PX4.

use crate::hil_common;

use rflysat::case::{Rates, Site};
use rflysat::hil::emulator::EmulatorConfig;
use rflysat::hil::{CommandOutcome, Commander, CommanderConfig};
use rflysat::sim::Simulator;
use rflysat::sim::reference_frames::rflysim_quadx;
use std::net::TcpListener;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[test]
fn the_emulated_autopilot_arms_takes_off_and_hovers_through_the_link() {
    let frame = rflysim_quadx();
    let site = Site::default();
    let rates = Rates::default();
    let mut sim = Simulator::new(&frame, &site, &rates, 3).expect("reference frame");
    let cfg = EmulatorConfig::for_vehicle(&frame, &site, &rates);
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let peer = hil_common::Emulator::spawn(addr, cfg, Duration::from_secs(10));
    let (mut d, cmd) = hil_common::accept_lockstep(&listener, &sim);
    let commanded = Arc::new(AtomicBool::new(false));
    let commander = {
        let commanded = Arc::clone(&commanded);
        std::thread::spawn(move || {
            let mut c = Commander::new(cmd, CommanderConfig::default()).expect("commander");
            let t0 = Instant::now();
            // The estimator needs a few seconds of sensors before it allows arming.
            let armed = loop {
                let rep = c.arm(true, false).expect("arm");
                if rep.outcome == CommandOutcome::Accepted || t0.elapsed() > Duration::from_secs(20)
                {
                    break rep.outcome;
                }
                std::thread::sleep(Duration::from_millis(20));
            };
            let takeoff = c.takeoff(Some(site.alt_m + 2.0)).expect("takeoff").outcome;
            commanded.store(true, Ordering::SeqCst);
            (armed, takeoff)
        })
    };
    let wall0 = Instant::now();
    let mut commanded_at_us = None;
    loop {
        d.step(&mut sim).expect("lockstep step");
        if commanded.load(Ordering::SeqCst) && commanded_at_us.is_none() {
            commanded_at_us = Some(sim.time_us());
        }
        if commanded_at_us.is_some_and(|t| sim.time_us() > t + 10_000_000) {
            break;
        }
        assert!(wall0.elapsed() < Duration::from_secs(60), "no hang");
    }
    let (armed, takeoff) = commander.join().expect("commander thread");
    let alt_m = sim.truth().alt_m();
    drop(d);
    let rep = peer.finish().expect("emulator report");
    eprintln!("emulator {rep:?}; altitude after take-off {alt_m:.3} m");
    assert_eq!(armed, CommandOutcome::Accepted);
    assert_eq!(takeoff, CommandOutcome::Accepted);
    assert!(rep.sensors > 0 && rep.commands >= 2);
    assert!((alt_m - 2.0).abs() < 0.3, "altitude {alt_m}");
}

/// `rflysat rig emulate` questioned by a pymavlink ground station (tests/peers/param_client.py,
/// an independent MAVLink implementation): PX4's parameter protocol on the emulator's table,
/// and failure-injection answers that follow SYS_FAILURE_EN.
#[test]
fn the_emulated_autopilot_answers_parameters_and_injections_as_px4_does() {
    let test = "the_emulated_autopilot_answers_parameters_and_injections_as_px4_does";
    if !hil_common::python_peer_available(test) {
        return;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/param_client.py");
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(["--rflysat", env!("CARGO_BIN_EXE_rflysat")])
        .output()
        .expect("run the pymavlink client");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).expect("client report");
    eprintln!("{r}");
    // PX4 SITL instance 0's ids.
    assert_eq!(r["heartbeat"]["system"], 1, "{r}");
    assert_eq!(r["heartbeat"]["component"], 1, "{r}");
    let int32 = 6; // MAV_PARAM_TYPE_INT32
    let real32 = 9; // MAV_PARAM_TYPE_REAL32
    // The list: every parameter of the table once, in index order, with its own type.
    let list = r["list"].as_array().expect("list");
    let table = rflysat::hil::emulator::PARAMS;
    assert_eq!(list.len(), table.len(), "{r}");
    for (i, (got, def)) in list.iter().zip(table.iter()).enumerate() {
        assert_eq!(got["id"], def.name, "{r}");
        assert_eq!(got["index"], i, "{r}");
        assert_eq!(got["count"], table.len(), "{r}");
        assert_eq!(got["type"], if def.int { int32 } else { real32 }, "{r}");
        assert_eq!(got["value"].as_f64(), Some(def.default), "{r}");
    }
    assert_eq!(r["read"]["id"], "SYS_FAILURE_EN", "{r}");
    assert_eq!(r["read"]["value"], 0, "{r}");
    // A REAL32 set of an INT32 parameter is dropped unanswered: the next answer is the read's.
    assert_eq!(r["mismatch"]["value"], 0, "{r}");
    // Another system's request and an unknown name get no answer: the next is index 1's.
    assert_eq!(r["wrong_id"]["id"], table[1].name, "{r}");
    assert_eq!(r["wrong_id"]["index"], 1, "{r}");
    // A set with the parameter's own type is answered with the new value.
    assert_eq!(r["set"]["id"], "SYS_FAILURE_EN", "{r}");
    assert_eq!(r["set"]["value"], 1, "{r}");
    assert_eq!(r["set"]["type"], int32, "{r}");
    // Enabled: a motor failure is accepted (and cleared), a GPS failure is not implemented.
    let accepted = 0; // MAV_RESULT_ACCEPTED
    let denied = 2; // MAV_RESULT_DENIED
    let unsupported = 3; // MAV_RESULT_UNSUPPORTED
    assert_eq!(r["inject"]["motor_off"], accepted, "{r}");
    assert_eq!(r["inject"]["gps_off"], unsupported, "{r}");
    assert_eq!(r["inject"]["motor_ok"], accepted, "{r}");
    // Disabled again: denied, as PX4's MAVLink receiver does with SYS_FAILURE_EN = 0.
    assert_eq!(r["set0"]["value"], 0, "{r}");
    assert_eq!(r["inject_disabled"], denied, "{r}");
    assert_eq!(r["emulator_exit"], 0, "{r}");
}
