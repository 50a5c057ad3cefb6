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
