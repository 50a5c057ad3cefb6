//! The HIL stack against the in-process Rust echo autopilot: runs everywhere (no Python),
//! over TCP and UDP loopback.

use crate::hil_common;
use rflysat::hil::connection;
use rflysat::hil::echo_peer::{EchoConfig, EchoPeer};
use rflysat::hil::link::{self, LinkOptions, LinkSpec};
use rflysat::hil::{Commander, CommanderConfig, DriverConfig, HilDriver, PointMass};
use std::net::{TcpListener, UdpSocket};
use std::time::Duration;

fn opts() -> LinkOptions {
    LinkOptions {
        read_poll: Duration::from_millis(10),
        connect_timeout: Duration::from_secs(10),
        ..LinkOptions::default()
    }
}

/// Every reply waited for: the tests count them exactly.
fn lockstep() -> DriverConfig {
    hil_common::patient_lockstep()
}

#[test]
fn lockstep_against_the_echo_peer_over_tcp_delivers_every_message_in_order() {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let peer = EchoPeer::spawn(LinkSpec::TcpConnect { addr }, EchoConfig::default());
    let stream = link::accept_within(&listener, Duration::from_secs(10)).expect("accept");
    let (r, w, c) = link::from_tcp(stream, &opts()).expect("link");
    let (sim, port) = connection::start(r, w, c);
    let mut cmd = Commander::new(
        port,
        CommanderConfig {
            ack_timeout: Duration::from_secs(5),
            ..CommanderConfig::default()
        },
    )
    .expect("commander");
    let mut d = HilDriver::new(sim, lockstep());
    d.wait_for_autopilot().expect("heartbeat");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 1_000_000).expect("1 s");
    assert!(cmd.arm(true, false).expect("link").accepted());
    drop((d, cmd));
    let rep = peer.finish().expect("peer report");
    assert_eq!((stats.steps, stats.replies), (250, 250));
    assert_eq!(rep.sensors, 250);
    assert_eq!(rep.gps, 10);
    assert_eq!(rep.non_monotonic, 0);
    assert_eq!(rep.commands, 1);
    assert_eq!(rep.states, stats.states_sent);
    // Throttle 0.5 is the point mass's hover: it leaves the ground barely if at all.
    assert!(plant.alt_m() < 0.01);
}

#[test]
fn lockstep_over_udp_replies_to_the_first_sender() {
    // Our side binds once and keeps the socket; the peer sends to it.
    let ours = UdpSocket::bind("127.0.0.1:0").expect("bind our port");
    let our_addr = ours.local_addr().expect("addr");
    let (r, w, c) = link::from_udp(ours, None, &opts()).expect("udp link");
    let (sim, _) = connection::start(r, w, c);
    let peer = EchoPeer::spawn(
        LinkSpec::Udp {
            bind: "127.0.0.1:0".parse().expect("addr"),
            peer: Some(our_addr),
        },
        EchoConfig::default(),
    );
    let mut d = HilDriver::new(sim, lockstep());
    d.wait_for_autopilot().expect("heartbeat over UDP");
    let mut plant = PointMass::new(0.001);
    let stats = d.run_for(&mut plant, 400_000).expect("0.4 s");
    assert_eq!(stats.replies, 100);
    drop(d);
    let rep = peer.finish().expect("peer report");
    assert_eq!(rep.sensors, 100);
}

#[test]
fn the_driver_integrates_one_sensor_period_of_physics_per_reply() {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let peer = EchoPeer::spawn(
        LinkSpec::TcpConnect { addr },
        EchoConfig {
            throttle: 0.7,
            ..EchoConfig::default()
        },
    );
    let stream = link::accept_within(&listener, Duration::from_secs(10)).expect("accept");
    let (r, w, c) = link::from_tcp(stream, &opts()).expect("link");
    let (sim, _) = connection::start(r, w, c);
    let mut d = HilDriver::new(sim, lockstep());
    d.wait_for_autopilot().expect("heartbeat");
    // 0.4 ms physics steps: ten per 4 ms sensor period.
    let mut plant = PointMass::new(0.0004);
    for _ in 0..25 {
        d.step(&mut plant).expect("step");
    }
    let s = d.stats();
    assert_eq!(s.physics_steps, 250);
    assert_eq!(s.sim_time_us, 100_000);
    drop(d);
    peer.finish().expect("peer report");
}
