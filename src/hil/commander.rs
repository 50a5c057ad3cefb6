//! The upper controller over MAVLink: what a ground station or companion computer does to fly
//! a PX4 test — heartbeat, arm/disarm, mode changes, offboard setpoints, take-off/land, and
//! PX4's failure injection. Every command waits for its COMMAND_ACK, with retries and a
//! time-out, and reports a typed outcome.

use super::connection::{CommandPort, LinkSender, PeerStatus};
use super::link::LinkError;
use mavlink::dialects::common::{
    COMMAND_LONG_DATA, HEARTBEAT_DATA, MavAutopilot, MavCmd, MavFrame, MavMessage, MavModeFlag,
    MavResult, MavState, MavType, PositionTargetTypemask, SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Magic param2 of MAV_CMD_COMPONENT_ARM_DISARM that forces arming/disarming.
pub const FORCE_ARM_MAGIC: f32 = 21196.0;
/// MAV_MODE_FLAG_CUSTOM_MODE_ENABLED: param1 of MAV_CMD_DO_SET_MODE for PX4 modes.
const CUSTOM_MODE_ENABLED: f32 = 1.0;

/// How the autopilot answered a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum CommandOutcome {
    Accepted,
    /// Answered with this MAV_RESULT (1 temporarily rejected, 2 denied, 3 unsupported, 4 failed…).
    Rejected(u8),
    /// No final COMMAND_ACK within the attempts allowed.
    TimedOut,
}

/// What happened to one command.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CommandReport {
    /// MAV_CMD number.
    pub command: u16,
    pub outcome: CommandOutcome,
    /// Transmissions (1 = answered at the first try).
    pub attempts: u8,
    /// From the first transmission to the final ACK (or giving up), s.
    pub latency_s: f64,
}

impl CommandReport {
    pub fn accepted(&self) -> bool {
        self.outcome == CommandOutcome::Accepted
    }
}

/// PX4 main modes and AUTO sub modes (`px4_custom_mode.h`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Px4Mode {
    Manual,
    Altitude,
    Position,
    Acro,
    Stabilized,
    Offboard,
    Auto(AutoMode),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoMode {
    Ready,
    Takeoff,
    Loiter,
    Mission,
    Rtl,
    Land,
}

impl Px4Mode {
    /// (main mode, sub mode) as sent in MAV_CMD_DO_SET_MODE param2/param3.
    pub fn main_sub(self) -> (u8, u8) {
        match self {
            Px4Mode::Manual => (1, 0),
            Px4Mode::Altitude => (2, 0),
            Px4Mode::Position => (3, 0),
            Px4Mode::Acro => (5, 0),
            Px4Mode::Offboard => (6, 0),
            Px4Mode::Stabilized => (7, 0),
            Px4Mode::Auto(sub) => (
                4,
                match sub {
                    AutoMode::Ready => 1,
                    AutoMode::Takeoff => 2,
                    AutoMode::Loiter => 3,
                    AutoMode::Mission => 4,
                    AutoMode::Rtl => 5,
                    AutoMode::Land => 6,
                },
            ),
        }
    }

    /// PX4's HEARTBEAT custom_mode for this mode (main mode in byte 2, sub mode in byte 3).
    pub fn custom_mode(self) -> u32 {
        let (main, sub) = self.main_sub();
        (u32::from(main) << 16) | (u32::from(sub) << 24)
    }
}

/// PX4 FAILURE_UNIT (param1 of MAV_CMD_INJECT_FAILURE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum FailureUnit {
    Gyro = 0,
    Accel = 1,
    Mag = 2,
    Baro = 3,
    Gps = 4,
    OpticalFlow = 5,
    Vio = 6,
    DistanceSensor = 7,
    Airspeed = 8,
    Battery = 100,
    Motor = 101,
    Servo = 102,
    Avoidance = 103,
    RcSignal = 104,
    MavlinkSignal = 105,
}

/// PX4 FAILURE_TYPE (param2 of MAV_CMD_INJECT_FAILURE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FailureType {
    Ok = 0,
    Off = 1,
    Stuck = 2,
    Garbage = 3,
    Wrong = 4,
    Slow = 5,
    Delayed = 6,
    Intermittent = 7,
}

/// An offboard setpoint in the local NED frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setpoint {
    /// Hold a position (m, NED from the EKF origin) and yaw (rad).
    Position {
        pos_ned_m: Vector3<f64>,
        yaw_rad: f64,
    },
    /// Fly a velocity (m/s, NED) and yaw (rad).
    Velocity {
        vel_ned_mps: Vector3<f64>,
        yaw_rad: f64,
    },
}

impl Setpoint {
    /// SET_POSITION_TARGET_LOCAL_NED carrying this setpoint.
    pub fn to_message(&self, time_boot_ms: u32, target: (u8, u8)) -> MavMessage {
        use PositionTargetTypemask as T;
        let ignore_acc = T::POSITION_TARGET_TYPEMASK_AX_IGNORE
            | T::POSITION_TARGET_TYPEMASK_AY_IGNORE
            | T::POSITION_TARGET_TYPEMASK_AZ_IGNORE
            | T::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
        let ignore_pos = T::POSITION_TARGET_TYPEMASK_X_IGNORE
            | T::POSITION_TARGET_TYPEMASK_Y_IGNORE
            | T::POSITION_TARGET_TYPEMASK_Z_IGNORE;
        let ignore_vel = T::POSITION_TARGET_TYPEMASK_VX_IGNORE
            | T::POSITION_TARGET_TYPEMASK_VY_IGNORE
            | T::POSITION_TARGET_TYPEMASK_VZ_IGNORE;
        let mut m = SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms,
            target_system: target.0,
            target_component: target.1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..SET_POSITION_TARGET_LOCAL_NED_DATA::default()
        };
        match *self {
            Setpoint::Position { pos_ned_m, yaw_rad } => {
                m.x = pos_ned_m.x as f32;
                m.y = pos_ned_m.y as f32;
                m.z = pos_ned_m.z as f32;
                m.yaw = yaw_rad as f32;
                m.type_mask = ignore_acc | ignore_vel;
            }
            Setpoint::Velocity {
                vel_ned_mps,
                yaw_rad,
            } => {
                m.vx = vel_ned_mps.x as f32;
                m.vy = vel_ned_mps.y as f32;
                m.vz = vel_ned_mps.z as f32;
                m.yaw = yaw_rad as f32;
                m.type_mask = ignore_acc | ignore_pos;
            }
        }
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(m)
    }
}

/// Settings of the commander.
#[derive(Debug, Clone, Copy)]
pub struct CommanderConfig {
    /// Wait for a COMMAND_ACK per transmission.
    pub ack_timeout: Duration,
    /// Transmissions per command before giving up (MAVLink command protocol retries).
    pub attempts: u8,
    /// GCS HEARTBEAT period (1 Hz).
    pub heartbeat_period: Duration,
    /// Offboard setpoint period (PX4 needs > 2 Hz; 10 Hz here).
    pub setpoint_period: Duration,
    /// Setpoints must have streamed this long before OFFBOARD is requested.
    pub offboard_warmup: Duration,
    /// Longest wait for the autopilot's HEARTBEAT (which names its system id).
    pub heartbeat_timeout: Duration,
    /// After an IN_PROGRESS answer: no more retransmissions, wait this long for the result.
    pub in_progress_timeout: Duration,
}

impl Default for CommanderConfig {
    fn default() -> Self {
        CommanderConfig {
            ack_timeout: Duration::from_millis(1000),
            attempts: 3,
            heartbeat_period: Duration::from_secs(1),
            setpoint_period: Duration::from_millis(100),
            offboard_warmup: Duration::from_millis(1000),
            heartbeat_timeout: Duration::from_secs(30),
            in_progress_timeout: Duration::from_secs(5),
        }
    }
}

#[derive(Default)]
struct StreamState {
    setpoint: Option<Setpoint>,
    started: Option<Instant>,
    sent: u64,
    heartbeats_sent: u64,
    target: (u8, u8),
}

/// Commands one autopilot over a [`CommandPort`]; streams heartbeats and setpoints from a
/// background thread that stops when the commander is dropped.
pub struct Commander {
    port: CommandPort,
    cfg: CommanderConfig,
    stream: Arc<Mutex<StreamState>>,
    stop: Arc<AtomicBool>,
    ticker: Option<JoinHandle<()>>,
    history: Vec<CommandReport>,
}

impl Drop for Commander {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A COMMAND_LONG to `target` (system, component); `confirmation` counts retransmissions.
pub(crate) fn command_long_data(
    command: MavCmd,
    params: [f32; 7],
    target: (u8, u8),
    confirmation: u8,
) -> COMMAND_LONG_DATA {
    let [param1, param2, param3, param4, param5, param6, param7] = params;
    COMMAND_LONG_DATA {
        param1,
        param2,
        param3,
        param4,
        param5,
        param6,
        param7,
        command,
        target_system: target.0,
        target_component: target.1,
        confirmation,
    }
}

/// The 1 Hz HEARTBEAT a ground station (rflysat's upper controller) sends.
pub(crate) fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn ticker_loop(
    sender: LinkSender,
    cfg: CommanderConfig,
    stream: Arc<Mutex<StreamState>>,
    stop: Arc<AtomicBool>,
) {
    let t0 = Instant::now();
    let mut next_hb = t0;
    let mut next_sp = t0;
    while !stop.load(Ordering::SeqCst) {
        let now = Instant::now();
        if now >= next_hb {
            if sender.send(&gcs_heartbeat()).is_err() {
                return;
            }
            lock(&stream).heartbeats_sent += 1;
            next_hb += cfg.heartbeat_period;
        }
        if now >= next_sp {
            let mut st = lock(&stream);
            if let Some(sp) = st.setpoint {
                let ms = now.duration_since(t0).as_millis() as u32;
                if sender.send(&sp.to_message(ms, st.target)).is_err() {
                    return;
                }
                st.sent += 1;
            }
            next_sp += cfg.setpoint_period;
        }
        let wake = next_hb.min(next_sp);
        let nap = wake
            .saturating_duration_since(Instant::now())
            .min(Duration::from_millis(20));
        std::thread::sleep(nap);
    }
}

impl Commander {
    /// Start commanding: begins the 1 Hz GCS HEARTBEAT at once.
    pub fn new(port: CommandPort, cfg: CommanderConfig) -> Result<Self, LinkError> {
        let stream = Arc::new(Mutex::new(StreamState::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let ticker = {
            let (sender, stream, stop) = (port.sender(), Arc::clone(&stream), Arc::clone(&stop));
            std::thread::Builder::new()
                .name("hil-commander-ticker".into())
                .spawn(move || ticker_loop(sender, cfg, stream, stop))
                .map_err(|e| LinkError::Io {
                    context: "spawn the commander's heartbeat thread".into(),
                    source: e,
                })?
        };
        Ok(Commander {
            port,
            cfg,
            stream,
            stop,
            ticker: Some(ticker),
            history: Vec::new(),
        })
    }

    /// Every command sent so far with its outcome.
    pub fn history(&self) -> &[CommandReport] {
        &self.history
    }

    pub fn peer(&self) -> PeerStatus {
        self.port.status()
    }

    /// Setpoints streamed so far.
    pub fn setpoints_sent(&self) -> u64 {
        lock(&self.stream).sent
    }

    /// GCS heartbeats sent so far (one at start, then one per `heartbeat_period`).
    pub fn heartbeats_sent(&self) -> u64 {
        lock(&self.stream).heartbeats_sent
    }

    fn target(&self) -> Result<(u8, u8), LinkError> {
        let st = self.port.wait_for_autopilot(self.cfg.heartbeat_timeout)?;
        Ok((st.system_id, st.component_id))
    }

    /// Send a COMMAND_LONG and wait for its final COMMAND_ACK (IN_PROGRESS extends the wait).
    pub fn command_long(
        &mut self,
        command: MavCmd,
        params: [f32; 7],
    ) -> Result<CommandReport, LinkError> {
        let (target_system, target_component) = self.target()?;
        let started = Instant::now();
        let mut outcome = CommandOutcome::TimedOut;
        let mut attempts = 0u8;
        self.port.drain_acks();
        'attempts: while attempts < self.cfg.attempts.max(1) {
            let msg = MavMessage::COMMAND_LONG(command_long_data(
                command,
                params,
                (target_system, target_component),
                attempts,
            ));
            self.port.send(&msg)?;
            attempts += 1;
            let mut deadline = Instant::now() + self.cfg.ack_timeout;
            let mut in_progress = false;
            loop {
                let left = deadline.saturating_duration_since(Instant::now());
                let ack = if left.is_zero() {
                    None
                } else {
                    self.port.recv_ack(left)?
                };
                let Some(ack) = ack else {
                    if in_progress {
                        break 'attempts; // the autopilot is working on it: do not resend
                    }
                    continue 'attempts;
                };
                if ack.msg.command != command {
                    continue; // an answer to something else
                }
                match ack.msg.result {
                    MavResult::MAV_RESULT_ACCEPTED => outcome = CommandOutcome::Accepted,
                    MavResult::MAV_RESULT_IN_PROGRESS => {
                        in_progress = true;
                        deadline = Instant::now() + self.cfg.in_progress_timeout;
                        continue;
                    }
                    other => outcome = CommandOutcome::Rejected(other as u8),
                }
                break 'attempts;
            }
        }
        let report = CommandReport {
            command: command as u16,
            outcome,
            attempts,
            latency_s: started.elapsed().as_secs_f64(),
        };
        self.history.push(report);
        Ok(report)
    }

    fn nan_params(first: &[f32]) -> [f32; 7] {
        let mut p = [f32::NAN; 7];
        p[..first.len()].copy_from_slice(first);
        p
    }

    /// MAV_CMD_COMPONENT_ARM_DISARM (400); `force` adds PX4's 21196 to skip checks.
    pub fn arm(&mut self, arm: bool, force: bool) -> Result<CommandReport, LinkError> {
        let p2 = if force { FORCE_ARM_MAGIC } else { 0.0 };
        self.command_long(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [f32::from(u8::from(arm)), p2, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    /// MAV_CMD_DO_SET_MODE (176) with PX4 main/sub mode.
    pub fn set_mode(&mut self, mode: Px4Mode) -> Result<CommandReport, LinkError> {
        let (main, sub) = mode.main_sub();
        self.command_long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [
                CUSTOM_MODE_ENABLED,
                f32::from(main),
                f32::from(sub),
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        )
    }

    /// MAV_CMD_NAV_TAKEOFF (22) to `alt_amsl_m` (PX4 reads param7 as AMSL; `None` uses
    /// the autopilot's default take-off height).
    pub fn takeoff(&mut self, alt_amsl_m: Option<f64>) -> Result<CommandReport, LinkError> {
        let mut p = Self::nan_params(&[0.0, 0.0, 0.0]);
        p[6] = alt_amsl_m.map_or(f32::NAN, |a| a as f32);
        self.command_long(MavCmd::MAV_CMD_NAV_TAKEOFF, p)
    }

    /// MAV_CMD_NAV_LAND (21) where the vehicle is.
    pub fn land(&mut self) -> Result<CommandReport, LinkError> {
        self.command_long(MavCmd::MAV_CMD_NAV_LAND, Self::nan_params(&[0.0, 0.0, 0.0]))
    }

    /// MAV_CMD_NAV_RETURN_TO_LAUNCH (20).
    pub fn return_to_launch(&mut self) -> Result<CommandReport, LinkError> {
        self.command_long(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7])
    }

    /// PX4's MAV_CMD_INJECT_FAILURE (420): `instance` 0 = all instances. An ACK is no proof
    /// the fault took effect (PX4 acknowledges what the simulator may not implement).
    pub fn inject_failure(
        &mut self,
        unit: FailureUnit,
        kind: FailureType,
        instance: u8,
    ) -> Result<CommandReport, LinkError> {
        self.command_long(
            MavCmd::MAV_CMD_INJECT_FAILURE,
            [
                f32::from(unit as u16),
                f32::from(kind as u8),
                f32::from(instance),
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        )
    }

    /// Start (or retarget) the offboard setpoint stream.
    pub fn stream_setpoint(&mut self, sp: Setpoint) -> Result<(), LinkError> {
        let target = self.target()?;
        let mut st = lock(&self.stream);
        if st.setpoint.is_none() {
            st.started = Some(Instant::now());
        }
        st.setpoint = Some(sp);
        st.target = target;
        Ok(())
    }

    /// Stop streaming setpoints (PX4 leaves OFFBOARD for its failsafe).
    pub fn stop_setpoints(&mut self) {
        let mut st = lock(&self.stream);
        st.setpoint = None;
        st.started = None;
    }

    /// Stream `sp`, wait until it has streamed for the warm-up time, then request OFFBOARD.
    pub fn enter_offboard(&mut self, sp: Setpoint) -> Result<CommandReport, LinkError> {
        self.stream_setpoint(sp)?;
        let started = lock(&self.stream).started.unwrap_or_else(Instant::now);
        let ready = started + self.cfg.offboard_warmup;
        let wait = ready.saturating_duration_since(Instant::now());
        std::thread::sleep(wait);
        self.set_mode(Px4Mode::Offboard)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_custom_mode_puts_main_mode_in_byte_two_and_sub_mode_in_byte_three() {
        assert_eq!(Px4Mode::Offboard.custom_mode(), 6 << 16);
        assert_eq!(
            Px4Mode::Auto(AutoMode::Land).custom_mode(),
            (4 << 16) | (6 << 24)
        );
        assert_eq!(Px4Mode::Stabilized.main_sub(), (7, 0));
    }

    #[test]
    fn position_setpoint_ignores_velocity_acceleration_and_yaw_rate() {
        let sp = Setpoint::Position {
            pos_ned_m: Vector3::new(1.0, 2.0, -3.0),
            yaw_rad: 0.5,
        };
        let MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) = sp.to_message(10, (1, 1)) else {
            panic!("wrong message")
        };
        assert_eq!((m.x, m.y, m.z, m.yaw), (1.0, 2.0, -3.0, 0.5));
        assert_eq!(m.type_mask.bits(), 0b1001_1111_1000);
        assert_eq!(m.coordinate_frame, MavFrame::MAV_FRAME_LOCAL_NED);
    }

    #[test]
    fn failure_enums_match_px4_numbers() {
        assert_eq!(FailureUnit::Motor as u16, 101);
        assert_eq!(FailureUnit::MavlinkSignal as u16, 105);
        assert_eq!(FailureType::Intermittent as u8, 7);
    }
}
