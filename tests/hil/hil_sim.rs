//! The full simulator flown through the HIL link (lockstep, in-process echo autopilot
//! holding the simulator's own hover command).

use crate::hil_common;

use rflysat::case::{Rates, Site};
use rflysat::hil::echo_peer::{EchoConfig, EchoPeer};
use rflysat::hil::link::LinkSpec;
use rflysat::sim::reference_frames::rflysim_quadx;
use rflysat::sim::{InitialState, Simulator};
use std::net::TcpListener;

#[test]
fn the_simulator_hovers_in_lockstep_through_the_hil_link() {
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        1,
        InitialState::hovering_at(20.0),
    )
    .expect("reference frame");
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let peer = EchoPeer::spawn(
        LinkSpec::TcpConnect { addr },
        EchoConfig {
            throttle: sim.hover_throttle() as f32,
            ..EchoConfig::default()
        },
    );
    let (mut d, _) = hil_common::accept_lockstep(&listener, &sim);
    let stats = d.run_for(&mut sim, 1_000_000).expect("1 s of lockstep");
    drop(d);
    let rep = peer.finish().expect("peer report");
    assert_eq!((stats.steps, rep.sensors), (250, 250));
    assert_eq!(rep.non_monotonic, 0);
    // 1 kHz physics: four steps per 4 ms sensor period.
    assert_eq!(stats.physics_steps, 1000);
    assert_eq!(sim.time_us(), 1_000_000);
    // The simulator's GPS runs at 5 Hz: HIL_GPS follows the samples (never above 10 Hz).
    assert_eq!(stats.gps_sent, rep.gps);
    assert!((4..=6).contains(&rep.gps), "{}", rep.gps);
    let truth = sim.truth();
    assert!((truth.alt_m() - 20.0).abs() < 1.0, "{}", truth.alt_m());
}
