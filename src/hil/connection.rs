//! One MAVLink connection shared by the simulator side and the commander, as on a HITL USB
//! link that carries both the HIL traffic and the ground-station traffic.
//!
//! A reader thread owns the receiving half and routes what arrives into typed channels:
//! HIL_ACTUATOR_CONTROLS to the simulator side, COMMAND_ACK to the commander; HEARTBEATs and
//! the autopilot's HIL_STATE_QUATERNION request update a shared [`PeerStatus`]. Both sides
//! write through one mutex-guarded sending half, so frames never interleave.

use super::codec::{DecodeStats, Frame};
use super::link::{self, LinkCloser, LinkError, LinkOptions, LinkReader, LinkSpec, LinkWriter};
use mavlink::dialects::common::{
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, HIL_ACTUATOR_CONTROLS_DATA, MavAutopilot, MavCmd,
    MavMessage, MavResult, MavType,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Message id of HIL_STATE_QUATERNION, as PX4 names it in its interval request.
pub const HIL_STATE_QUATERNION_ID: f32 = 115.0;
/// Interval PX4 asks for when its request says "default rate" (0): 200 Hz.
pub const DEFAULT_HIL_STATE_INTERVAL_US: u64 = 5000;

/// What is known about the autopilot on the other end.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PeerStatus {
    /// HEARTBEATs received from an autopilot (not from ground stations).
    pub heartbeats: u64,
    pub system_id: u8,
    pub component_id: u8,
    /// MAV_AUTOPILOT of the last heartbeat (12 = PX4).
    pub autopilot: u8,
    /// Base mode and PX4 custom mode of the last heartbeat.
    pub base_mode: u8,
    pub custom_mode: u32,
    /// Interval the autopilot asked HIL_STATE_QUATERNION at, µs (`None`: not requested / off).
    pub hil_state_interval_us: Option<u64>,
    /// All messages received, and the decoder's counters.
    pub messages: u64,
    pub decode: DecodeStats,
    /// What the autopilot last reported about its own state (its estimate, not truth).
    pub telemetry: Telemetry,
}

/// The autopilot's own view of the flight, from its telemetry stream (LOCAL_POSITION_NED,
/// ATTITUDE, EXTENDED_SYS_STATE): what a ground station evaluates mission conditions on.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Telemetry {
    /// Estimated position (m) and velocity (m/s), local NED, with the autopilot's boot time (ms).
    pub local_position: Option<LocalPosition>,
    /// Estimated roll, pitch, yaw (rad).
    pub euler_rad: Option<[f32; 3]>,
    /// MAV_LANDED_STATE (1 on ground, 2 in air, 3 taking off, 4 landing).
    pub landed_state: Option<u8>,
    /// Home in the autopilot's local NED frame, m (HOME_POSITION x, y, z): PX4's local
    /// origin is not the ground, so heights are taken relative to it.
    pub home_ned_m: Option<[f32; 3]>,
    /// Telemetry messages received.
    pub updates: u64,
}

/// One LOCAL_POSITION_NED.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct LocalPosition {
    pub time_boot_ms: u32,
    pub pos_ned_m: [f32; 3],
    pub vel_ned_mps: [f32; 3],
}

impl PeerStatus {
    /// The autopilot reports MAV_MODE_FLAG_SAFETY_ARMED.
    pub fn armed(&self) -> bool {
        self.base_mode & 128 != 0
    }
}

/// How the connection ended, as seen by the reader thread.
#[derive(Debug, Clone)]
enum End {
    Closed,
    Io(String),
    Stopped,
}

struct Shared {
    status: Mutex<PeerStatus>,
    heartbeat: Condvar,
    end: Mutex<Option<End>>,
    stop: AtomicBool,
    /// Set with `stop` on a graceful close: read (and drop) what the peer still sends until
    /// it hangs up or this moment passes.
    drain_until: Mutex<Option<Instant>>,
}

/// Longest a closing link waits for the peer to hang up after our end of stream.
const CLOSE_LINGER: Duration = Duration::from_secs(2);

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic while holding the lock leaves plain data behind; keep using it.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// An actuator message with its arrival time.
#[derive(Debug, Clone, Copy)]
pub struct Received<T> {
    pub msg: T,
    pub at: Instant,
}

struct Hub {
    shared: Arc<Shared>,
    writer: Arc<Mutex<LinkWriter>>,
    closer: LinkCloser,
    reader: Mutex<Option<JoinHandle<()>>>,
}

impl Drop for Hub {
    fn drop(&mut self) {
        // Graceful: end of stream first, then the reader drains until the peer hangs up
        // (bounded), and only then the connection is shut.
        if self.closer.finish_sending() {
            *lock(&self.shared.drain_until) = Some(Instant::now() + CLOSE_LINGER);
        } else {
            self.closer.close();
        }
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(h) = lock(&self.reader).take() {
            let _ = h.join();
        }
        self.closer.close();
    }
}

impl Hub {
    fn send(&self, msg: &MavMessage) -> Result<(), LinkError> {
        if let Some(end) = lock(&self.shared.end).clone() {
            return Err(end_error(end));
        }
        lock(&self.writer).send(msg)
    }

    fn send_raw(&self, bytes: &[u8]) -> Result<(), LinkError> {
        lock(&self.writer).send_raw(bytes)
    }

    fn status(&self) -> PeerStatus {
        *lock(&self.shared.status)
    }

    fn end_error(&self) -> LinkError {
        end_error(lock(&self.shared.end).clone().unwrap_or(End::Closed))
    }

    fn wait_heartbeat(&self, timeout: Duration) -> Result<PeerStatus, LinkError> {
        let deadline = Instant::now() + timeout;
        let mut st = lock(&self.shared.status);
        loop {
            if st.heartbeats > 0 {
                return Ok(*st);
            }
            if lock(&self.shared.end).is_some() {
                return Err(self.end_error());
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(LinkError::Timeout {
                    waiting_for: "the autopilot's first HEARTBEAT",
                    after: timeout,
                });
            }
            // Bounded waits so an end of link is noticed even without a notification.
            let wait = (deadline - now).min(Duration::from_millis(50));
            st = self
                .shared
                .heartbeat
                .wait_timeout(st, wait)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}

fn end_error(end: End) -> LinkError {
    match end {
        End::Closed | End::Stopped => LinkError::Closed,
        End::Io(context) => LinkError::Io {
            context,
            source: std::io::Error::other("link failed"),
        },
    }
}

/// Open `spec` and start the reader thread; returns the two halves of the connection.
pub fn open(spec: &LinkSpec, opts: &LinkOptions) -> Result<(SimPort, CommandPort), LinkError> {
    let (reader, writer, closer) = link::open(spec, opts)?;
    Ok(start(reader, writer, closer))
}

/// Start the reader thread over an already opened link.
pub fn start(reader: LinkReader, writer: LinkWriter, closer: LinkCloser) -> (SimPort, CommandPort) {
    let shared = Arc::new(Shared {
        status: Mutex::new(PeerStatus::default()),
        heartbeat: Condvar::new(),
        end: Mutex::new(None),
        stop: AtomicBool::new(false),
        drain_until: Mutex::new(None),
    });
    let writer = Arc::new(Mutex::new(writer));
    let (act_tx, act_rx) = mpsc::channel();
    let (ack_tx, ack_rx) = mpsc::channel();
    let (other_tx, other_rx) = mpsc::channel();
    let thread = {
        let shared = Arc::clone(&shared);
        let writer = Arc::clone(&writer);
        std::thread::Builder::new()
            .name("hil-link-reader".into())
            .spawn(move || reader_loop(reader, &shared, &writer, act_tx, ack_tx, other_tx))
    };
    let hub = Arc::new(Hub {
        shared,
        writer,
        closer,
        reader: Mutex::new(None),
    });
    match thread {
        Ok(h) => *lock(&hub.reader) = Some(h),
        Err(e) => {
            *lock(&hub.shared.end) = Some(End::Io(format!("spawn the link reader thread: {e}")));
        }
    }
    (
        SimPort {
            hub: Arc::clone(&hub),
            actuators: act_rx,
        },
        CommandPort {
            hub,
            acks: ack_rx,
            other: other_rx,
        },
    )
}

fn reader_loop(
    mut reader: LinkReader,
    shared: &Shared,
    writer: &Mutex<LinkWriter>,
    act_tx: Sender<Received<HIL_ACTUATOR_CONTROLS_DATA>>,
    ack_tx: Sender<Received<COMMAND_ACK_DATA>>,
    other_tx: Sender<Received<MavMessage>>,
) {
    let end = loop {
        if shared.stop.load(Ordering::SeqCst) {
            if let Some(until) = *lock(&shared.drain_until) {
                while Instant::now() < until && reader.poll().is_ok() {}
            }
            break End::Stopped;
        }
        let frame = match reader.poll() {
            Ok(Some(f)) => f,
            Ok(None) => {
                lock(&shared.status).decode = reader.stats();
                continue;
            }
            Err(LinkError::Closed) => break End::Closed,
            Err(e) if shared.stop.load(Ordering::SeqCst) => {
                let _ = e;
                break End::Stopped;
            }
            Err(e) => break End::Io(e.to_string()),
        };
        let at = Instant::now();
        {
            let mut st = lock(&shared.status);
            st.messages += 1;
            st.decode = reader.stats();
        }
        dispatch(frame, at, shared, writer, &act_tx, &ack_tx, &other_tx);
    };
    lock(&shared.status).decode = reader.stats();
    *lock(&shared.end) = Some(end);
    shared.heartbeat.notify_all();
}

fn dispatch(
    frame: Frame,
    at: Instant,
    shared: &Shared,
    writer: &Mutex<LinkWriter>,
    act_tx: &Sender<Received<HIL_ACTUATOR_CONTROLS_DATA>>,
    ack_tx: &Sender<Received<COMMAND_ACK_DATA>>,
    other_tx: &Sender<Received<MavMessage>>,
) {
    match frame.msg {
        MavMessage::HIL_ACTUATOR_CONTROLS(msg) => {
            let _ = act_tx.send(Received { msg, at });
        }
        MavMessage::COMMAND_ACK(msg) => {
            let _ = ack_tx.send(Received { msg, at });
        }
        MavMessage::HEARTBEAT(hb) => {
            if hb.mavtype == MavType::MAV_TYPE_GCS
                || hb.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID
            {
                return;
            }
            let mut st = lock(&shared.status);
            st.heartbeats += 1;
            st.system_id = frame.header.system_id as u8;
            st.component_id = frame.header.component_id;
            st.autopilot = hb.autopilot as u8;
            st.base_mode = hb.base_mode.bits();
            st.custom_mode = hb.custom_mode;
            drop(st);
            shared.heartbeat.notify_all();
        }
        MavMessage::LOCAL_POSITION_NED(p) => {
            let mut st = lock(&shared.status);
            st.telemetry.local_position = Some(LocalPosition {
                time_boot_ms: p.time_boot_ms,
                pos_ned_m: [p.x, p.y, p.z],
                vel_ned_mps: [p.vx, p.vy, p.vz],
            });
            st.telemetry.updates += 1;
        }
        MavMessage::ATTITUDE(a) => {
            let mut st = lock(&shared.status);
            st.telemetry.euler_rad = Some([a.roll, a.pitch, a.yaw]);
            st.telemetry.updates += 1;
        }
        MavMessage::EXTENDED_SYS_STATE(x) => {
            let mut st = lock(&shared.status);
            st.telemetry.landed_state = Some(x.landed_state as u8);
            st.telemetry.updates += 1;
        }
        MavMessage::HOME_POSITION(h) => {
            let mut st = lock(&shared.status);
            st.telemetry.home_ned_m = Some([h.x, h.y, h.z]);
            st.telemetry.updates += 1;
        }
        msg @ (MavMessage::STATUSTEXT(_)
        | MavMessage::PARAM_VALUE(_)
        | MavMessage::AUTOPILOT_VERSION(_)) => {
            let _ = other_tx.send(Received { msg, at });
        }
        MavMessage::COMMAND_LONG(cmd)
            if cmd.command == MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL
                && cmd.param1 == HIL_STATE_QUATERNION_ID =>
        {
            lock(&shared.status).hil_state_interval_us = interval_from_request(&cmd);
            let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                command: cmd.command,
                result: MavResult::MAV_RESULT_ACCEPTED,
                progress: 0,
                result_param2: 0,
                target_system: frame.header.system_id as u8,
                target_component: frame.header.component_id,
            });
            let _ = lock(writer).send(&ack);
        }
        _ => {}
    }
}

/// SET_MESSAGE_INTERVAL semantics: param2 µs; 0 = default rate; −1 (any negative) = off.
fn interval_from_request(cmd: &COMMAND_LONG_DATA) -> Option<u64> {
    let p = cmd.param2;
    if !p.is_finite() || p < 0.0 {
        None
    } else if p == 0.0 {
        Some(DEFAULT_HIL_STATE_INTERVAL_US)
    } else {
        Some(p as u64)
    }
}

/// The simulator side's handle: sends HIL messages, receives actuator controls.
pub struct SimPort {
    hub: Arc<Hub>,
    actuators: Receiver<Received<HIL_ACTUATOR_CONTROLS_DATA>>,
}

impl SimPort {
    pub fn send(&self, msg: &MavMessage) -> Result<(), LinkError> {
        self.hub.send(msg)
    }

    /// Write raw bytes onto the link (noise injection in tests).
    pub fn send_raw(&self, bytes: &[u8]) -> Result<(), LinkError> {
        self.hub.send_raw(bytes)
    }

    pub fn status(&self) -> PeerStatus {
        self.hub.status()
    }

    /// Block until the autopilot's first HEARTBEAT (data sent earlier on a serial link is lost).
    pub fn wait_for_autopilot(&self, timeout: Duration) -> Result<PeerStatus, LinkError> {
        self.hub.wait_heartbeat(timeout)
    }

    /// Next HIL_ACTUATOR_CONTROLS, waiting at most `timeout`.
    pub fn recv_actuators(
        &self,
        timeout: Duration,
    ) -> Result<Received<HIL_ACTUATOR_CONTROLS_DATA>, LinkError> {
        match self.actuators.recv_timeout(timeout) {
            Ok(m) => Ok(m),
            Err(RecvTimeoutError::Timeout) => Err(LinkError::Timeout {
                waiting_for: "HIL_ACTUATOR_CONTROLS",
                after: timeout,
            }),
            Err(RecvTimeoutError::Disconnected) => Err(self.hub.end_error()),
        }
    }

    /// An HIL_ACTUATOR_CONTROLS that has already arrived, if any.
    pub fn try_recv_actuators(
        &self,
    ) -> Result<Option<Received<HIL_ACTUATOR_CONTROLS_DATA>>, LinkError> {
        match self.actuators.try_recv() {
            Ok(m) => Ok(Some(m)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(self.hub.end_error()),
        }
    }
}

/// The commander's handle: sends commands and ground-station traffic, receives COMMAND_ACKs.
pub struct CommandPort {
    hub: Arc<Hub>,
    acks: Receiver<Received<COMMAND_ACK_DATA>>,
    /// STATUSTEXT, PARAM_VALUE and AUTOPILOT_VERSION, in arrival order.
    other: Receiver<Received<MavMessage>>,
}

impl CommandPort {
    pub fn send(&self, msg: &MavMessage) -> Result<(), LinkError> {
        self.hub.send(msg)
    }

    pub fn status(&self) -> PeerStatus {
        self.hub.status()
    }

    pub fn wait_for_autopilot(&self, timeout: Duration) -> Result<PeerStatus, LinkError> {
        self.hub.wait_heartbeat(timeout)
    }

    /// Next COMMAND_ACK, waiting at most `timeout`; `Ok(None)` on time-out.
    pub fn recv_ack(
        &self,
        timeout: Duration,
    ) -> Result<Option<Received<COMMAND_ACK_DATA>>, LinkError> {
        match self.acks.recv_timeout(timeout) {
            Ok(a) => Ok(Some(a)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(self.hub.end_error()),
        }
    }

    /// The next STATUSTEXT, PARAM_VALUE or AUTOPILOT_VERSION that has already arrived.
    pub fn try_recv_other(&self) -> Result<Option<Received<MavMessage>>, LinkError> {
        match self.other.try_recv() {
            Ok(m) => Ok(Some(m)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(self.hub.end_error()),
        }
    }

    /// Discard acknowledgements that arrived before a new command was sent.
    pub fn drain_acks(&self) {
        while self.acks.try_recv().is_ok() {}
    }

    /// A sender usable from another thread (heartbeats, setpoint streaming).
    pub fn sender(&self) -> LinkSender {
        LinkSender {
            hub: Arc::clone(&self.hub),
        }
    }
}

/// A cloneable sending handle on the shared connection.
#[derive(Clone)]
pub struct LinkSender {
    hub: Arc<Hub>,
}

impl LinkSender {
    pub fn send(&self, msg: &MavMessage) -> Result<(), LinkError> {
        self.hub.send(msg)
    }
}
