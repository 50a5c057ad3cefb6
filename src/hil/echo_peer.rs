//! A minimal in-process "autopilot" that answers the HIL protocol: HEARTBEAT, an
//! HIL_STATE_QUATERNION request, one HIL_ACTUATOR_CONTROLS per HIL_SENSOR (time echoed),
//! and an ACCEPTED COMMAND_ACK per COMMAND_LONG. It measures our side of the link without
//! an external process (benchmarks, self-tests).

use super::codec::Frame;
use super::link::{self, LinkCloser, LinkError, LinkOptions, LinkReader, LinkSpec, LinkWriter};
use super::messages::{FLAG_LOCKSTEP, MODE_SAFETY_ARMED, RigKind};
use mavlink::dialects::common::{
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA,
    HilActuatorControlsFlags, MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavResult, MavState,
    MavType,
};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Longest wait for the other side to connect or accept.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(30);

/// Behaviour of the echo peer.
#[derive(Debug, Clone, Copy)]
pub struct EchoConfig {
    /// Motor command sent on every output while armed.
    pub throttle: f32,
    pub armed: bool,
    /// Sitl: `flags` = lockstep; Hitl: `flags` = motor mask of the first four outputs.
    pub kind: RigKind,
    /// Ask for HIL_STATE_QUATERNION at this interval, µs.
    pub state_interval_us: Option<f32>,
}

impl Default for EchoConfig {
    fn default() -> Self {
        EchoConfig {
            throttle: 0.5,
            armed: true,
            kind: RigKind::Sitl,
            state_interval_us: Some(5000.0),
        }
    }
}

/// What the peer saw, returned when it stops.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EchoReport {
    pub sensors: u64,
    pub gps: u64,
    pub states: u64,
    pub commands: u64,
    /// HIL_SENSOR times that did not increase.
    pub non_monotonic: u64,
}

/// A running echo peer thread.
pub struct EchoPeer {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<EchoReport, LinkError>>>,
}

impl EchoPeer {
    /// Connect to `spec` (e.g. our own TCP server) from a new thread and start answering.
    pub fn spawn(spec: LinkSpec, cfg: EchoConfig) -> Self {
        Self::start(cfg, move |opts| link::open(&spec, opts))
    }

    /// Listen on a loopback port chosen by the system, bound here before returning (so a
    /// client may connect at once), and answer the first connection; returns the address.
    pub fn listen_loopback(cfg: EchoConfig) -> Result<(Self, SocketAddr), LinkError> {
        let (listener, addr) = link::bind_loopback()?;
        let peer = Self::start(cfg, move |opts| {
            let stream = link::accept_within(&listener, opts.connect_timeout)?;
            link::from_tcp(stream, opts)
        });
        Ok((peer, addr))
    }

    fn start(
        cfg: EchoConfig,
        open: impl FnOnce(&LinkOptions) -> Result<(LinkReader, LinkWriter, LinkCloser), LinkError>
        + Send
        + 'static,
    ) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let s = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("hil-echo-peer".into())
            .spawn(move || {
                let opts = LinkOptions {
                    system_id: 1,
                    component_id: 1,
                    read_poll: Duration::from_millis(10),
                    // Generous: the other side may be a process still starting on a loaded machine.
                    connect_timeout: CONNECT_TIMEOUT,
                    ..LinkOptions::default()
                };
                let (r, w, _closer) = open(&opts)?;
                serve(r, w, cfg, &s)
            })
            .ok();
        EchoPeer { stop, thread }
    }

    /// Stop and collect the report (a link closed by us counts as a normal end).
    pub fn finish(mut self) -> Result<EchoReport, LinkError> {
        self.stop.store(true, Ordering::SeqCst);
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err(LinkError::Protocol("echo peer panicked".into()))),
            None => Err(LinkError::Protocol("echo peer thread did not start".into())),
        }
    }
}

impl Drop for EchoPeer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn heartbeat(armed: bool) -> MavMessage {
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: base,
        system_status: MavState::MAV_STATE_STANDBY,
        mavlink_version: 3,
    })
}

/// Answer the HIL protocol on an open link until `stop` is set or the link closes (the
/// normal end: the simulator side hangs up, possibly while a reply is being written).
pub fn serve(
    r: LinkReader,
    w: LinkWriter,
    cfg: EchoConfig,
    stop: &AtomicBool,
) -> Result<EchoReport, LinkError> {
    let mut rep = EchoReport::default();
    match answer(r, w, cfg, stop, &mut rep) {
        Ok(()) | Err(LinkError::Closed) => Ok(rep),
        Err(e) => Err(e),
    }
}

fn answer(
    mut r: LinkReader,
    mut w: LinkWriter,
    cfg: EchoConfig,
    stop: &AtomicBool,
    rep: &mut EchoReport,
) -> Result<(), LinkError> {
    w.send(&heartbeat(cfg.armed))?;
    if let Some(us) = cfg.state_interval_us {
        w.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            param1: 115.0,
            param2: us,
            ..COMMAND_LONG_DATA::default()
        }))?;
    }
    let mut next_hb = Instant::now() + Duration::from_secs(1);
    let mut last_t: Option<u64> = None;
    let flags = match cfg.kind {
        RigKind::Sitl => FLAG_LOCKSTEP,
        RigKind::Hitl => 0b1111,
    };
    let mode = if cfg.armed { MODE_SAFETY_ARMED } else { 0 };
    while !stop.load(Ordering::SeqCst) {
        if Instant::now() >= next_hb {
            w.send(&heartbeat(cfg.armed))?;
            next_hb += Duration::from_secs(1);
        }
        let Frame { header, msg } = match r.poll() {
            Ok(Some(f)) => f,
            Ok(None) => continue,
            Err(e) => return Err(e),
        };
        match msg {
            MavMessage::HIL_SENSOR(s) => {
                rep.sensors += 1;
                if last_t.is_some_and(|t| s.time_usec <= t) {
                    rep.non_monotonic += 1;
                }
                last_t = Some(s.time_usec);
                let mut controls = [0.0f32; 16];
                if cfg.armed {
                    controls[..4].fill(cfg.throttle);
                }
                w.send(&MavMessage::HIL_ACTUATOR_CONTROLS(
                    HIL_ACTUATOR_CONTROLS_DATA {
                        time_usec: s.time_usec,
                        flags: HilActuatorControlsFlags::from_bits_retain(flags),
                        controls,
                        mode: MavModeFlag::from_bits_retain(mode),
                    },
                ))?;
            }
            MavMessage::HIL_GPS(_) => rep.gps += 1,
            MavMessage::HIL_STATE_QUATERNION(_) => rep.states += 1,
            MavMessage::COMMAND_LONG(c) => {
                rep.commands += 1;
                w.send(&MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                    command: c.command,
                    result: MavResult::MAV_RESULT_ACCEPTED,
                    target_system: header.system_id as u8,
                    target_component: header.component_id,
                    ..COMMAND_ACK_DATA::default()
                }))?;
            }
            _ => {}
        }
    }
    Ok(())
}
