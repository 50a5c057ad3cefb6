//! Benchmarks of our side of the HIL link against the in-process [`EchoPeer`] over loopback
//! TCP: lockstep steps per second, and the wall-clock jitter of real-time pacing.

use super::connection;
use super::echo_peer::{EchoConfig, EchoPeer};
use super::link::{self, LinkError, LinkOptions, LinkSpec};
use super::messages::RigKind;
use super::plant::PointMass;
use super::sim_side::{DriverConfig, DriverStats, HilDriver, Pacing};
use std::time::Duration;

/// Result of a lockstep benchmark.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct LockstepFigures {
    pub steps: u64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    pub driver: DriverStats,
}

/// Result of a real-time pacing benchmark.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct RealTimeFigures {
    pub rate_hz: f64,
    pub driver: DriverStats,
}

/// Connect a driver to a fresh echo peer over loopback TCP.
fn rig(pacing: Pacing, kind: RigKind) -> Result<(HilDriver, EchoPeer), LinkError> {
    let (listener, addr) = link::bind_loopback()?;
    let peer = EchoPeer::spawn(
        LinkSpec::TcpConnect { addr },
        EchoConfig {
            kind,
            ..EchoConfig::default()
        },
    );
    let opts = LinkOptions::default();
    let stream = link::accept_within(&listener, Duration::from_secs(5))?;
    let (r, w, c) = link::from_tcp(stream, &opts)?;
    let (sim, _cmd) = connection::start(r, w, c);
    let cfg = DriverConfig {
        pacing,
        heartbeat_timeout: Duration::from_secs(5),
        ..DriverConfig::default()
    };
    let driver = HilDriver::new(sim, cfg);
    driver.wait_for_autopilot()?;
    Ok((driver, peer))
}

/// `steps` lockstep periods (4 ms of simulated time each, 1 ms physics steps).
pub fn lockstep(steps: u64) -> Result<LockstepFigures, LinkError> {
    let (mut driver, peer) = rig(Pacing::Lockstep, RigKind::Sitl)?;
    let mut plant = PointMass::new(0.001);
    for _ in 0..steps {
        driver.step(&mut plant)?;
    }
    let s = driver.stats();
    drop(driver);
    peer.finish()?;
    Ok(LockstepFigures {
        steps: s.steps,
        wall_s: s.wall_s,
        steps_per_s: s.steps as f64 / s.wall_s.max(1e-9),
        real_time_factor: s.sim_time_us as f64 * 1e-6 / s.wall_s.max(1e-9),
        driver: s,
    })
}

/// Real-time pacing at 250 Hz for `seconds` of wall-clock time.
pub fn real_time(seconds: f64) -> Result<RealTimeFigures, LinkError> {
    let (mut driver, peer) = rig(Pacing::RealTime, RigKind::Hitl)?;
    let mut plant = PointMass::new(0.001);
    let period_us = driver.config().sensor_period_us;
    let steps = (seconds * 1e6 / period_us as f64).ceil() as u64;
    for _ in 0..steps {
        driver.step(&mut plant)?;
    }
    let s = driver.stats();
    drop(driver);
    peer.finish()?;
    Ok(RealTimeFigures {
        rate_hz: 1e6 / period_us as f64,
        driver: s,
    })
}
