//! An emulated autopilot rig: rflysat's built-in autopilot ([`crate::autopilot::Autopilot`])
//! behind the MAVLink HIL link, answering like PX4 does. HIL_SENSOR (+ HIL_GPS) in →
//! `Autopilot::update` → HIL_ACTUATOR_CONTROLS out (time echoed, lockstep flag); 1 Hz
//! HEARTBEAT (autopilot 12); COMMAND_LONG answered with COMMAND_ACK through
//! `Autopilot::command`; SET_POSITION_TARGET_LOCAL_NED followed in OFFBOARD; PX4's parameter
//! protocol on a small table of its own ([`PARAMS`]) and MAV_CMD_INJECT_FAILURE answered the
//! way PX4 answers it (DENIED while `SYS_FAILURE_EN` is 0; motor failures acted on). The whole HIL path can then be
//! exercised without PX4.
//!
//! Like PX4 SITL it ignores HIL_SENSOR stamped 0 (PX4's lockstep clock starts at the first
//! nonzero sensor time) and answers only from the [`PREROLL_STEPS`]-th stamped one on, so
//! the simulator side must pre-roll. Given a second (command) link, it behaves like PX4
//! SITL's ground-station port: commands, acknowledgements and telemetry go there, one
//! HEARTBEAT goes out on the simulator link and COMMAND_LONG arriving there is ignored.

use super::codec::Frame;
use super::link::{LinkError, LinkReader, LinkWriter};
use super::messages::{FIELDS_ACCEL, FIELDS_BARO, FIELDS_GYRO, FIELDS_MAG, FLAG_LOCKSTEP};
use crate::autopilot::{ApCommand, ApMode, ApReject, Autopilot, AutopilotParams};
use crate::basics::math;
use crate::case::{Case, Rates, Site};
use crate::signals::{BaroSample, GpsSample, ImuSample, MagSample, SensorFrame};
use mavlink::dialects::common::{
    ATTITUDE_DATA, COMMAND_ACK_DATA, COMMAND_LONG_DATA, EXTENDED_SYS_STATE_DATA, HEARTBEAT_DATA,
    HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA, HilActuatorControlsFlags,
    LOCAL_POSITION_NED_DATA, MavAutopilot, MavCmd, MavLandedState, MavMessage, MavModeFlag,
    MavParamType, MavResult, MavState, MavType, MavVtolState, PARAM_VALUE_DATA,
    PositionTargetTypemask, SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use nalgebra::Vector3;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

// The PX4 modes the emulator understands.
use super::messages::{
    PX4_MAIN_AUTO, PX4_MAIN_OFFBOARD, PX4_MAIN_POSCTL, PX4_SUB_LAND, PX4_SUB_LOITER, PX4_SUB_RTL,
    PX4_SUB_TAKEOFF,
};
/// HIL_SENSOR messages (stamped > 0) the emulator takes in before its first reply; PX4 SITL
/// was seen to answer from the 9th–14th.
pub const PREROLL_STEPS: u64 = 10;

/// MAVLink system id the emulator sends as and answers to (PX4 SITL instance 0's MAV_SYS_ID).
pub const SYSTEM_ID: u8 = 1;
/// MAVLink component id the emulator sends as and answers to (PX4's autopilot component).
pub const COMPONENT_ID: u8 = 1;

/// One parameter of the emulated autopilot: PX4's name, its MAVLink type (INT32 or REAL32,
/// as PX4 has it) and its default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamDef {
    pub name: &'static str,
    pub int: bool,
    pub default: f64,
    /// What it does in the emulator.
    pub effect: &'static str,
}

/// The emulator's parameters, in index order (PARAM_VALUE's `param_index`). Each one acts on
/// the emulator as PX4's parameter of that name acts on PX4; PX4's defaults.
pub const PARAMS: [ParamDef; 2] = [
    ParamDef {
        name: "SYS_FAILURE_EN",
        int: true,
        default: 0.0,
        effect: "1 enables MAV_CMD_INJECT_FAILURE handling; with 0 every injection is DENIED",
    },
    ParamDef {
        name: "MIS_TAKEOFF_ALT",
        int: false,
        default: 2.5,
        effect: "take-off height above home, m, when MAV_CMD_NAV_TAKEOFF gives no altitude (NaN) or AUTO.TAKEOFF is selected",
    },
];
const PARAM_SYS_FAILURE_EN: usize = 0;
const PARAM_MIS_TAKEOFF_ALT: usize = 1;

/// FAILURE_UNIT of a motor (MAV_CMD_INJECT_FAILURE param1): the only unit the emulator acts on.
const FAILURE_UNIT_MOTOR: u8 = 101;
/// FAILURE_TYPE "ok" (clears the failure) and "off".
const FAILURE_TYPE_OK: u8 = 0;
const FAILURE_TYPE_OFF: u8 = 1;
/// Motor instances PX4's failure injector addresses (1-based; 0 = all).
const MAX_MOTOR_INSTANCE: u8 = 8;

/// What the emulated autopilot needs to know about the vehicle and the site.
#[derive(Debug, Clone)]
pub struct EmulatorConfig {
    pub params: AutopilotParams,
    pub frame: crate::frame::Frame,
    /// Home altitude, m AMSL: MAV_CMD_NAV_TAKEOFF's param7 is AMSL.
    pub home_alt_msl_m: f64,
    /// A deliberate rig failure, to exercise the simulator side's rig-error handling.
    pub misbehave: Option<Misbehave>,
}

/// A rig failure the emulator can act out once simulated time reaches `at_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Misbehave {
    pub kind: MisbehaveKind,
    /// Simulated time (from HIL_SENSOR) at which the failure starts, s.
    pub at_s: f64,
}

/// How the emulated rig fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MisbehaveKind {
    /// Stop answering (no replies, no heartbeats) but keep the connection open.
    Stall,
    /// Close the connection.
    HangUp,
    /// Answer every HIL_SENSOR with random bytes instead of MAVLink, and stop heartbeats.
    Garbage,
    /// Keep answering, but wait this long before every reply (a peer too slow to keep up).
    Slow { delay_s: f64 },
}

impl std::str::FromStr for Misbehave {
    type Err = String;

    /// `KIND@T_S` with KIND one of `stall`, `hangup`, `garbage`, `slow:DELAY_S`, e.g. `stall@3`.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "misbehaviour `{s}`: expected KIND@T_S, KIND one of stall, hangup, garbage, slow:DELAY_S (e.g. stall@3, slow:0.05@1)"
            )
        };
        let (kind, at) = s.split_once('@').ok_or_else(bad)?;
        let at_s: f64 = at.trim().parse().map_err(|_| bad())?;
        if !(at_s.is_finite() && at_s >= 0.0) {
            return Err(bad());
        }
        let kind = match kind.trim() {
            "stall" => MisbehaveKind::Stall,
            "hangup" => MisbehaveKind::HangUp,
            "garbage" => MisbehaveKind::Garbage,
            k => {
                let d = k.strip_prefix("slow:").ok_or_else(bad)?;
                let delay_s: f64 = d.parse().map_err(|_| bad())?;
                if !(delay_s.is_finite() && delay_s > 0.0 && delay_s <= 10.0) {
                    return Err(bad());
                }
                MisbehaveKind::Slow { delay_s }
            }
        };
        Ok(Misbehave { kind, at_s })
    }
}

impl EmulatorConfig {
    /// The same autopilot configuration a SIL flight of `case` uses.
    pub fn for_case(case: &Case) -> EmulatorConfig {
        Self::for_vehicle(&case.frame, &case.site, &case.rates)
    }

    /// The autopilot configuration for `frame` flying at `site` with loop `rates`.
    pub fn for_vehicle(frame: &crate::frame::Frame, site: &Site, rates: &Rates) -> EmulatorConfig {
        let g = crate::flight::site_gravity(site);
        let mut params = AutopilotParams::for_frame(frame, rates, g);
        params.estimator.mag_declination_rad = crate::flight::site_declination_rad(site);
        EmulatorConfig {
            params,
            frame: frame.clone(),
            home_alt_msl_m: site.alt_m,
            misbehave: None,
        }
    }
}

/// What the emulator saw and did, returned when it stops.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct EmulatorReport {
    pub sensors: u64,
    pub gps: u64,
    pub commands: u64,
    pub commands_rejected: u64,
    pub setpoints: u64,
}

/// Serve the HIL protocol on an open link until `stop` is set or the peer hangs up (a normal
/// end); other link errors are returned.
pub fn serve(
    r: LinkReader,
    w: LinkWriter,
    cfg: &EmulatorConfig,
    stop: &AtomicBool,
) -> Result<EmulatorReport, LinkError> {
    serve_with_command_link(r, w, None, cfg, stop)
}

/// [`serve`] with commands, acknowledgements and telemetry on a separate `command` link
/// (PX4 SITL's ground-station UDP port), as PX4 SITL does.
pub fn serve_with_command_link(
    r: LinkReader,
    w: LinkWriter,
    command: Option<(LinkReader, LinkWriter)>,
    cfg: &EmulatorConfig,
    stop: &AtomicBool,
) -> Result<EmulatorReport, LinkError> {
    let done = Arc::new(AtomicBool::new(false));
    let mut reader_thread = None;
    let cmd = match command {
        None => None,
        Some((mut cr, cw)) => {
            let (tx, rx) = mpsc::channel();
            let done = Arc::clone(&done);
            reader_thread = Some(std::thread::spawn(move || {
                while !done.load(Ordering::SeqCst) {
                    match cr.poll() {
                        Ok(Some(f)) => {
                            if tx.send(f).is_err() {
                                break;
                            }
                        }
                        Ok(None) => {}
                        Err(_) => break,
                    }
                }
            }));
            Some(CommandLink { w: cw, rx })
        }
    };
    let mut em = Emulator {
        cmd,
        params: PARAMS.iter().map(|p| p.default).collect(),
        motors_off: 0,
        stamped_sensors: 0,
        next_cmd_heartbeat_us: 0,
        ap: Autopilot::new(&cfg.frame, cfg.params.clone()),
        home_alt_msl_m: cfg.home_alt_msl_m,
        gps: None,
        offboard: false,
        setpoint: None,
        rep: EmulatorReport::default(),
        misbehave: cfg.misbehave,
        next_telemetry_us: 0,
        reported: None,
        noise: 0x9E37_79B9_7F4A_7C15,
    };
    let result = em.run(r, w, stop);
    done.store(true, Ordering::SeqCst);
    if let Some(t) = reader_thread {
        let _ = t.join();
    }
    match result {
        Ok(()) | Err(LinkError::Closed) => Ok(em.rep),
        Err(e) => Err(e),
    }
}

/// The ground-station link of an emulator that has one: frames in through a reader thread
/// (so the lockstep loop never blocks on it), frames out directly.
struct CommandLink {
    w: LinkWriter,
    rx: Receiver<Frame>,
}

impl CommandLink {
    /// Send, ignoring a link with no peer yet (PX4 too talks only once a ground station
    /// has written to it).
    fn send(&mut self, msg: &MavMessage) -> Result<(), LinkError> {
        match self.w.send(msg) {
            Err(LinkError::Io { source, .. })
                if source.kind() == std::io::ErrorKind::NotConnected =>
            {
                Ok(())
            }
            Err(LinkError::Closed) => Ok(()),
            other => other,
        }
    }
}

struct Emulator {
    cmd: Option<CommandLink>,
    /// Current values of [`PARAMS`], same order.
    params: Vec<f64>,
    /// Motors stopped by an accepted MAV_CMD_INJECT_FAILURE (bit i = motor i + 1).
    motors_off: u16,
    /// HIL_SENSOR messages stamped > 0 received so far.
    stamped_sensors: u64,
    /// Simulated time of the next HEARTBEAT on the command link, µs.
    next_cmd_heartbeat_us: u64,
    ap: Autopilot,
    home_alt_msl_m: f64,
    /// HIL_GPS received since the last HIL_SENSOR (attached to the next sensor frame).
    gps: Option<GpsSample>,
    offboard: bool,
    setpoint: Option<ApCommand>,
    rep: EmulatorReport,
    misbehave: Option<Misbehave>,
    /// Simulated time of the next telemetry burst, µs (PX4 streams on its own clock, which
    /// in lockstep is the simulator's).
    next_telemetry_us: u64,
    /// (armed, custom mode) of the last HEARTBEAT sent: a change is reported at once.
    reported: Option<(bool, u32)>,
    /// State of the garbage generator (xorshift).
    noise: u64,
}

/// Telemetry period, µs of simulated time (50 Hz, like PX4's LOCAL_POSITION_NED on a
/// companion link).
const TELEMETRY_PERIOD_US: u64 = 20_000;

impl Emulator {
    fn heartbeat(&self) -> MavMessage {
        let st = self.ap.status();
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if st.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        let (main, sub) = match st.mode {
            ApMode::Takeoff => (PX4_MAIN_AUTO, PX4_SUB_TAKEOFF),
            // PX4 reports its Descend as auto-land.
            ApMode::Land | ApMode::Descend => (PX4_MAIN_AUTO, PX4_SUB_LAND),
            _ if self.offboard => (PX4_MAIN_OFFBOARD, 0),
            ApMode::Hold => (PX4_MAIN_AUTO, PX4_SUB_LOITER),
            _ => (PX4_MAIN_POSCTL, 0),
        };
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: (u32::from(main) << 16) | (u32::from(sub) << 24),
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: base,
            system_status: if st.armed {
                MavState::MAV_STATE_ACTIVE
            } else {
                MavState::MAV_STATE_STANDBY
            },
            mavlink_version: 3,
        })
    }

    fn run(
        &mut self,
        mut r: LinkReader,
        mut w: LinkWriter,
        stop: &AtomicBool,
    ) -> Result<(), LinkError> {
        w.send(&self.heartbeat())?;
        let mut next_hb = Instant::now() + Duration::from_secs(1);
        while !stop.load(Ordering::SeqCst) {
            // With a command link, PX4 sends its only simulator-link HEARTBEAT on connect.
            if self.cmd.is_none() && Instant::now() >= next_hb {
                w.send(&self.heartbeat())?;
                next_hb += Duration::from_secs(1);
            }
            let from_cmd: Vec<Frame> = match &self.cmd {
                Some(c) => c.rx.try_iter().collect(),
                None => Vec::new(),
            };
            for f in from_cmd {
                self.ground_station_message(f, &mut w)?;
            }
            let Some(frame) = r.poll()? else {
                continue;
            };
            match frame.msg {
                MavMessage::HIL_GPS(g) => {
                    self.rep.gps += 1;
                    self.gps = Some(gps_sample(&g));
                }
                MavMessage::HIL_SENSOR(s) => {
                    if let Some(m) = self.misbehave
                        && s.time_usec as f64 * 1e-6 + 1e-9 >= m.at_s
                    {
                        match m.kind {
                            MisbehaveKind::Stall => return Self::stall(&mut r, stop),
                            MisbehaveKind::HangUp => return Ok(()),
                            MisbehaveKind::Garbage => {
                                return self.babble(&mut r, &mut w, stop);
                            }
                            MisbehaveKind::Slow { delay_s } => {
                                std::thread::sleep(Duration::from_secs_f64(delay_s));
                            }
                        }
                    }
                    if s.time_usec == 0 {
                        continue; // PX4's lockstep clock does not start at 0
                    }
                    self.stamped_sensors += 1;
                    self.rep.sensors += 1;
                    let frame = sensor_frame(&s, self.gps.take());
                    let cmd = self.ap.update(&frame);
                    if self.stamped_sensors < PREROLL_STEPS {
                        continue; // still starting up: no outputs yet
                    }
                    self.telemetry(&mut w, s.time_usec)?;
                    let mut controls = [0.0f32; 16];
                    for (i, (c, m)) in controls.iter_mut().zip(cmd.as_slice()).enumerate() {
                        // A motor failed by injection outputs nothing, whatever the controller
                        // asks (as PX4's failure injector does to its motor outputs).
                        *c = if self.motors_off & (1 << i) != 0 {
                            0.0
                        } else {
                            *m as f32
                        };
                    }
                    let mode = if cmd.armed {
                        MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
                    } else {
                        MavModeFlag::empty()
                    };
                    w.send(&MavMessage::HIL_ACTUATOR_CONTROLS(
                        HIL_ACTUATOR_CONTROLS_DATA {
                            time_usec: s.time_usec,
                            flags: HilActuatorControlsFlags::from_bits_retain(FLAG_LOCKSTEP),
                            controls,
                            mode,
                        },
                    ))?;
                }
                // PX4 SITL handles no commands on its simulator link.
                MavMessage::COMMAND_LONG(_) if self.cmd.is_some() => {}
                _ => self.ground_station_message(frame, &mut w)?,
            }
        }
        Ok(())
    }

    /// A message from the ground station (on the command link if there is one, else on the
    /// shared link `w`): commands are answered with COMMAND_ACK, setpoints followed.
    fn ground_station_message(&mut self, f: Frame, w: &mut LinkWriter) -> Result<(), LinkError> {
        let Frame { header, msg } = f;
        match msg {
            MavMessage::COMMAND_LONG(c)
                if c.command == MavCmd::MAV_CMD_REQUEST_MESSAGE && c.param1 == 148.0 =>
            {
                // AUTOPILOT_VERSION: rflysat's own version, as an official release.
                self.rep.commands += 1;
                let version = autopilot_version();
                self.send_gcs(w, &version)?;
                let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                    command: c.command,
                    result: MavResult::MAV_RESULT_ACCEPTED,
                    target_system: header.system_id as u8,
                    target_component: header.component_id,
                    ..COMMAND_ACK_DATA::default()
                });
                self.send_gcs(w, &ack)
            }
            MavMessage::COMMAND_LONG(c) => {
                self.rep.commands += 1;
                let result = self.command(&c);
                if result != MavResult::MAV_RESULT_ACCEPTED {
                    self.rep.commands_rejected += 1;
                }
                let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                    command: c.command,
                    result,
                    target_system: header.system_id as u8,
                    target_component: header.component_id,
                    ..COMMAND_ACK_DATA::default()
                });
                self.send_gcs(w, &ack)
            }
            MavMessage::PARAM_REQUEST_READ(q) if addressed(q.target_system, q.target_component) => {
                let i = if q.param_index >= 0 {
                    usize::try_from(q.param_index).ok()
                } else {
                    param_index(&q.param_id[..])
                };
                // A name or index it does not have: PX4 says so on its console only.
                match i.filter(|&i| i < PARAMS.len()) {
                    Some(i) => {
                        let v = self.param_value(i);
                        self.send_gcs(w, &v)
                    }
                    None => Ok(()),
                }
            }
            MavMessage::PARAM_REQUEST_LIST(q) if addressed(q.target_system, q.target_component) => {
                for i in 0..PARAMS.len() {
                    let v = self.param_value(i);
                    self.send_gcs(w, &v)?;
                }
                Ok(())
            }
            MavMessage::PARAM_SET(p) if addressed(p.target_system, p.target_component) => {
                // Acted on only for a known name and the parameter's own type, as PX4 does
                // ("param types mismatch" otherwise, on its console only: nothing is sent).
                let Some(i) = param_index(&p.param_id[..]) else {
                    return Ok(());
                };
                let def = &PARAMS[i];
                if p.param_type != param_type(def) {
                    return Ok(());
                }
                let value = if def.int {
                    f64::from(p.param_value.to_bits() as i32)
                } else {
                    f64::from(p.param_value)
                };
                if !value.is_finite() {
                    return Ok(());
                }
                self.params[i] = value;
                let v = self.param_value(i);
                self.send_gcs(w, &v)
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(sp) => {
                self.rep.setpoints += 1;
                self.setpoint = setpoint_command(&sp);
                if self.offboard
                    && let Some(c) = self.setpoint
                {
                    // A refused setpoint (e.g. during a failsafe) is dropped, as PX4 does.
                    let _ = self.ap.command(c);
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Send ground-station traffic: on the command link if there is one, else on `w`.
    fn send_gcs(&mut self, w: &mut LinkWriter, msg: &MavMessage) -> Result<(), LinkError> {
        match &mut self.cmd {
            Some(c) => c.send(msg),
            None => w.send(msg),
        }
    }

    /// Telemetry due at `t_us` (estimate, attitude, landed state) and a HEARTBEAT when the
    /// armed state or mode changed since the last one.
    fn telemetry(&mut self, w: &mut LinkWriter, t_us: u64) -> Result<(), LinkError> {
        let hb = self.heartbeat();
        if let MavMessage::HEARTBEAT(h) = &hb {
            let now = (
                h.base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                h.custom_mode,
            );
            // On a command link, HEARTBEATs follow PX4's (simulated) clock at 1 Hz.
            let due = self.cmd.is_some() && t_us >= self.next_cmd_heartbeat_us;
            if self.reported != Some(now) || due {
                self.reported = Some(now);
                if due {
                    self.next_cmd_heartbeat_us = t_us + 1_000_000;
                }
                self.send_gcs(w, &hb)?;
            }
        }
        if t_us < self.next_telemetry_us {
            return Ok(());
        }
        self.next_telemetry_us = t_us + TELEMETRY_PERIOD_US;
        let st = self.ap.status();
        let ms = (t_us / 1000) as u32;
        let e = &st.estimate;
        self.send_gcs(
            w,
            &MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: ms,
                x: e.pos_ned_m.x as f32,
                y: e.pos_ned_m.y as f32,
                z: e.pos_ned_m.z as f32,
                vx: e.vel_ned_mps.x as f32,
                vy: e.vel_ned_mps.y as f32,
                vz: e.vel_ned_mps.z as f32,
            }),
        )?;
        let (roll, pitch, yaw) = math::euler_angles(&e.att);
        self.send_gcs(
            w,
            &MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: ms,
                roll: roll as f32,
                pitch: pitch as f32,
                yaw: yaw as f32,
                rollspeed: e.rates_radps.x as f32,
                pitchspeed: e.rates_radps.y as f32,
                yawspeed: e.rates_radps.z as f32,
            }),
        )?;
        let landed_state = match st.mode {
            _ if st.landed => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
            ApMode::Takeoff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
            ApMode::Land | ApMode::Descend => MavLandedState::MAV_LANDED_STATE_LANDING,
            _ => MavLandedState::MAV_LANDED_STATE_IN_AIR,
        };
        self.send_gcs(
            w,
            &MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
                vtol_state: MavVtolState::MAV_VTOL_STATE_MC,
                landed_state,
            }),
        )
    }

    /// Misbehaviour `stall`: read and drop everything, answer nothing, until told to stop
    /// or the other side hangs up.
    fn stall(r: &mut LinkReader, stop: &AtomicBool) -> Result<(), LinkError> {
        while !stop.load(Ordering::SeqCst) {
            r.poll()?;
        }
        Ok(())
    }

    /// Misbehaviour `garbage`: answer each frame received with bytes that are not MAVLink.
    fn babble(
        &mut self,
        r: &mut LinkReader,
        w: &mut LinkWriter,
        stop: &AtomicBool,
    ) -> Result<(), LinkError> {
        let mut buf = [0u8; 64];
        while !stop.load(Ordering::SeqCst) {
            if r.poll()?.is_none() {
                continue;
            }
            for b in buf.iter_mut() {
                // xorshift64; 0xFD/0xFE (MAVLink start bytes) are avoided so nothing decodes.
                self.noise ^= self.noise << 13;
                self.noise ^= self.noise >> 7;
                self.noise ^= self.noise << 17;
                let v = (self.noise >> 24) as u8;
                *b = if v >= 0xFD { v - 3 } else { v };
            }
            w.send_raw(&buf)?;
        }
        Ok(())
    }

    fn command(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        let outcome = match c.command {
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                if c.param1 >= 0.5 {
                    self.ap.command(ApCommand::Arm)
                } else {
                    self.offboard = false;
                    self.ap.command(ApCommand::Disarm {
                        force: (c.param2 - 21196.0).abs() < 0.5,
                    })
                }
            }
            MavCmd::MAV_CMD_NAV_TAKEOFF => {
                let alt_m = if c.param7.is_finite() {
                    f64::from(c.param7) - self.home_alt_msl_m
                } else {
                    self.params[PARAM_MIS_TAKEOFF_ALT]
                };
                self.offboard = false;
                self.ap.command(ApCommand::Takeoff { alt_m })
            }
            MavCmd::MAV_CMD_NAV_LAND | MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                self.offboard = false;
                self.ap.command(ApCommand::Land)
            }
            MavCmd::MAV_CMD_DO_SET_MODE => self.set_mode(c.param2 as u8, c.param3 as u8),
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => Ok(()),
            MavCmd::MAV_CMD_INJECT_FAILURE => return self.inject_failure(c),
            _ => return MavResult::MAV_RESULT_UNSUPPORTED,
        };
        match outcome {
            Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
            Err(ApReject::NotReady) => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
            Err(ApReject::InvalidParam) => MavResult::MAV_RESULT_DENIED,
            Err(_) => MavResult::MAV_RESULT_DENIED,
        }
    }

    /// MAV_CMD_INJECT_FAILURE (param1 unit, param2 type, param3 instance, 0 = all), answered
    /// as PX4 v1.15 answers it: DENIED while SYS_FAILURE_EN is 0 (PX4's MAVLink receiver);
    /// with it on, a motor "off" or "ok" (PX4's failure injector) is ACCEPTED and acted on,
    /// and everything the emulator does not implement is UNSUPPORTED (PX4's answer for a
    /// failure it does not implement). Units PX4 SITL implements elsewhere (GPS, battery, …)
    /// are among those the emulator refuses, so a rig that falls back to the simulator side
    /// on a refusal can be tested with it.
    fn inject_failure(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        if self.params[PARAM_SYS_FAILURE_EN] == 0.0 {
            return MavResult::MAV_RESULT_DENIED;
        }
        let whole = |x: f32| {
            (x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= 255.0).then_some(x as u8)
        };
        let (Some(unit), Some(kind), Some(instance)) =
            (whole(c.param1), whole(c.param2), whole(c.param3))
        else {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        };
        if unit != FAILURE_UNIT_MOTOR || instance > MAX_MOTOR_INSTANCE {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        }
        let mask: u16 = if instance == 0 {
            (1 << MAX_MOTOR_INSTANCE) - 1
        } else {
            1 << (instance - 1)
        };
        match kind {
            FAILURE_TYPE_OFF => self.motors_off |= mask,
            FAILURE_TYPE_OK => self.motors_off &= !mask,
            _ => return MavResult::MAV_RESULT_UNSUPPORTED,
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// PARAM_VALUE of parameter `i` (INT32 values bytewise in the float field, as PX4 sends).
    fn param_value(&self, i: usize) -> MavMessage {
        let def = &PARAMS[i];
        let v = self.params[i];
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: if def.int {
                f32::from_bits(v as i32 as u32)
            } else {
                v as f32
            },
            param_count: PARAMS.len() as u16,
            param_index: i as u16,
            param_id: def.name.into(),
            param_type: param_type(def),
        })
    }

    fn set_mode(&mut self, main: u8, sub: u8) -> Result<(), ApReject> {
        match (main, sub) {
            (PX4_MAIN_OFFBOARD, _) => {
                // PX4 refuses OFFBOARD unless setpoints are already streaming.
                let Some(sp) = self.setpoint else {
                    return Err(ApReject::InvalidParam);
                };
                self.ap.command(sp)?;
                self.offboard = true;
                Ok(())
            }
            (PX4_MAIN_POSCTL, _) | (PX4_MAIN_AUTO, PX4_SUB_LOITER) => {
                self.offboard = false;
                self.ap.command(ApCommand::Hold)
            }
            (PX4_MAIN_AUTO, PX4_SUB_TAKEOFF) => {
                self.offboard = false;
                self.ap.command(ApCommand::Takeoff {
                    alt_m: self.params[PARAM_MIS_TAKEOFF_ALT],
                })
            }
            (PX4_MAIN_AUTO, PX4_SUB_LAND | PX4_SUB_RTL) => {
                self.offboard = false;
                self.ap.command(ApCommand::Land)
            }
            _ => Err(ApReject::InvalidParam),
        }
    }
}

/// The emulator's AUTOPILOT_VERSION: rflysat's crate version, release type official.
fn autopilot_version() -> MavMessage {
    let mut parts = env!("CARGO_PKG_VERSION")
        .split(['.', '-'])
        .map(|p| p.parse::<u32>().unwrap_or(0));
    let (major, minor, patch) = (
        parts.next().unwrap_or(0),
        parts.next().unwrap_or(0),
        parts.next().unwrap_or(0),
    );
    MavMessage::AUTOPILOT_VERSION(mavlink::dialects::common::AUTOPILOT_VERSION_DATA {
        flight_sw_version: (major.min(255) << 24)
            | (minor.min(255) << 16)
            | (patch.min(255) << 8)
            | 0xFF,
        ..Default::default()
    })
}

/// Is a parameter message for the emulator? Its own system id, and its own component or all
/// components (0), as PX4's parameter manager checks.
fn addressed(system: u8, component: u8) -> bool {
    system == SYSTEM_ID && (component == COMPONENT_ID || component == 0)
}

/// The MAVLink type of a parameter (PX4 has only INT32 and REAL32 ones).
fn param_type(def: &ParamDef) -> MavParamType {
    if def.int {
        MavParamType::MAV_PARAM_TYPE_INT32
    } else {
        MavParamType::MAV_PARAM_TYPE_REAL32
    }
}

/// Index in [`PARAMS`] of the name in a PARAM_* `param_id`.
fn param_index(id: &[u8]) -> Option<usize> {
    let name = super::messages::char_text(id);
    PARAMS.iter().position(|p| p.name == name)
}

fn has(bits: u32, group: u32) -> bool {
    bits & group == group
}

/// HIL_SENSOR (+ the GPS sample received with it) as the autopilot's sensor frame.
pub fn sensor_frame(s: &HIL_SENSOR_DATA, gps: Option<GpsSample>) -> SensorFrame {
    let bits = s.fields_updated.bits();
    let v = |x: f32, y: f32, z: f32| Vector3::new(f64::from(x), f64::from(y), f64::from(z));
    SensorFrame {
        time_us: s.time_usec,
        imu: (has(bits, FIELDS_ACCEL) && has(bits, FIELDS_GYRO)).then(|| ImuSample {
            accel_mps2: v(s.xacc, s.yacc, s.zacc),
            gyro_radps: v(s.xgyro, s.ygyro, s.zgyro),
        }),
        mag: has(bits, FIELDS_MAG).then(|| MagSample {
            field_gauss: v(s.xmag, s.ymag, s.zmag),
        }),
        baro: has(bits, FIELDS_BARO).then(|| BaroSample {
            pressure_pa: f64::from(s.abs_pressure) * 100.0,
            pressure_alt_m: f64::from(s.pressure_alt),
            temperature_c: f64::from(s.temperature),
        }),
        gps,
        diff_pressure_pa: None,
    }
}

/// HIL_GPS in SI units.
pub fn gps_sample(g: &HIL_GPS_DATA) -> GpsSample {
    GpsSample {
        lat_deg: f64::from(g.lat) * 1e-7,
        lon_deg: f64::from(g.lon) * 1e-7,
        alt_msl_m: f64::from(g.alt) * 1e-3,
        vel_ned_mps: Vector3::new(f64::from(g.vn), f64::from(g.ve), f64::from(g.vd)) * 0.01,
        fix_type: g.fix_type,
        satellites: g.satellites_visible,
        eph_m: f64::from(g.eph) * 0.01,
        epv_m: f64::from(g.epv) * 0.01,
    }
}

/// The autopilot command a SET_POSITION_TARGET_LOCAL_NED asks for (position or velocity).
fn setpoint_command(sp: &SET_POSITION_TARGET_LOCAL_NED_DATA) -> Option<ApCommand> {
    use PositionTargetTypemask as T;
    let m = sp.type_mask;
    if !m.contains(T::POSITION_TARGET_TYPEMASK_X_IGNORE) {
        return Some(ApCommand::SetpointPosition {
            ned_m: [f64::from(sp.x), f64::from(sp.y), f64::from(sp.z)],
            yaw_rad: f64::from(sp.yaw),
        });
    }
    if !m.contains(T::POSITION_TARGET_TYPEMASK_VX_IGNORE) {
        return Some(ApCommand::SetpointVelocity {
            ned_mps: [f64::from(sp.vx), f64::from(sp.vy), f64::from(sp.vz)],
        });
    }
    None
}
