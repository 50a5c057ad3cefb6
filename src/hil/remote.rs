//! A remote autopilot behind a MAVLink HIL link as the flight loop's [`Pilot`]: PX4 SITL
//! (lockstep over TCP), PX4 HITL (real time over serial) or an emulated rig.
//!
//! Nothing here blocks the stepping thread for longer than one lockstep reply: in lockstep
//! PX4's clock only advances when the simulator steps, so a command that waited for its
//! COMMAND_ACK would wait forever. Commands are sent at once and their acknowledgements
//! collected at the start of later iterations. A transmission counts as unanswered only
//! once `ack_timeout` has passed on BOTH clocks: simulated time alone is compressed by a fast
//! lockstep, wall time alone is stretched by a loaded machine, and either way a late but real
//! ACK would turn into a rig error. While a command waits past its simulated budget but not
//! yet its wall budget, lockstep stepping is held to at most real time (each step waits up
//! to one sensor period for the ACK), so the autopilot's clock still runs (PX4 answers from
//! its lockstep-driven commander) without racing ahead. An unanswered transmission is
//! retransmitted; after `ack_attempts` of them the flight ends as a rig failure. Offboard setpoints and the GCS heartbeat are streamed on simulated time (the
//! autopilot's clock in lockstep).
//!
//! Mission conditions are evaluated on what the autopilot reports: armed state from
//! HIL_ACTUATOR_CONTROLS, mode from HEARTBEAT, estimate from LOCAL_POSITION_NED/ATTITUDE,
//! landed state from EXTENDED_SYS_STATE.

use super::commander::{FORCE_ARM_MAGIC, Setpoint};
use super::connection::{self, CommandPort, PeerStatus, SimPort};
use super::link::{LinkError, LinkOptions, LinkSpec};
use super::messages::GeoOrigin;
use super::params::{ParamFailure, ParamRecord, ParamSetter};
use super::sim_side::{DriverConfig, HilDriver, Pacing};
use crate::autopilot::estimator::{Estimate, SensorFlags};
use crate::autopilot::{ApCommand, ApMode, ApReject, ApStatus};
use crate::basics::math;
use crate::case::CaseFault;
use crate::fault::EffectCheck;
use crate::flight::{Pilot, PilotNote};
use crate::mission::CommandTarget;
use crate::signals::ActuatorCommand;
use crate::sim::Plant;
use mavlink::dialects::common::{COMMAND_LONG_DATA, MavCmd, MavMessage, MavResult};
use nalgebra::{UnitQuaternion, Vector3};
use std::time::{Duration, Instant};

use super::messages::{
    PX4_MAIN_AUTO, PX4_MAIN_OFFBOARD, PX4_MAIN_POSCTL, PX4_SUB_LAND, PX4_SUB_LOITER,
    PX4_SUB_TAKEOFF,
};
/// FAILURE_UNIT of a motor (MAV_CMD_INJECT_FAILURE param1).
const FAILURE_UNIT_MOTOR: u16 = 101;
/// FAILURE_UNIT of the GPS.
const FAILURE_UNIT_GPS: u16 = 4;
/// FAILURE_UNIT of the battery.
const FAILURE_UNIT_BATTERY: u16 = 100;
/// FAILURE_TYPE "off".
const FAILURE_TYPE_OFF: u16 = 1;

/// Does the catalog's PX4 failure mapping of `fault` say what the fault does? A GPS "off"
/// stands for a GPS with no usable fix (no satellites or fix type below 2D), never for GPS
/// noise or a weaker but usable fix (the catalog maps the RflySim GPS fault as a whole).
/// PX4's battery failure only makes PX4's own battery reading read empty (its simulated
/// battery), while the motors keep their power: a fault that acts on the battery's power
/// (RflySim's battery faults cut or weaken the motors' supply) goes to the simulator's battery
/// model instead, so on PX4 the vehicle loses power as in both real runs of the data set.
pub fn px4_failure_applies(fault: &CaseFault) -> bool {
    use crate::fault::FaultKind;
    match fault.px4_failure {
        None => false,
        Some([FAILURE_UNIT_BATTERY, _, _]) => !fault.effects.iter().any(|k| {
            matches!(
                k,
                FaultKind::BatteryPowerOff
                    | FaultKind::BatteryLowVoltage { .. }
                    | FaultKind::BatteryLowCapacity { .. }
                    | FaultKind::BatteryCustomHoverTime { .. }
            )
        }),
        Some([FAILURE_UNIT_GPS, FAILURE_TYPE_OFF, _]) => fault.effects.iter().any(|k| {
            matches!(k, FaultKind::GpsDegraded { fix_type, satellites } if *satellites == 0 || *fix_type < 2)
        }),
        Some(_) => true,
    }
}

/// Settings of a flight against a remote autopilot.
#[derive(Debug, Clone, Copy)]
pub struct RemoteConfig {
    /// Lockstep (SITL) or real time (HITL).
    pub pacing: Pacing,
    /// HIL_SENSOR period, µs (one loop iteration).
    pub sensor_period_us: u64,
    /// Lockstep: longest wait for one reply; real time: longest gap between replies.
    pub reply_timeout: Duration,
    /// Lockstep: longest wait for the reply to one HIL_SENSOR before the step is taken with
    /// the previous outputs (a missed reply).
    pub step_timeout: Duration,
    /// Wait for a COMMAND_ACK per transmission: unanswered once this has passed on both the
    /// wall clock and simulated time.
    pub ack_timeout: Duration,
    /// Transmissions per command before the rig counts as failed.
    pub ack_attempts: u8,
    /// Longest wait for the first HEARTBEAT, and longest gap between two mid-flight.
    pub heartbeat_timeout: Duration,
    /// Wall-clock watchdog: the flight fails as a rig error past this instant.
    pub deadline: Option<Instant>,
    /// Use the catalog's MAV_CMD_INJECT_FAILURE mapping for faults that have one (PX4 rigs).
    pub autopilot_failures: bool,
    /// Home altitude, m AMSL (MAV_CMD_NAV_TAKEOFF's param7 is AMSL).
    pub home_alt_msl_m: f64,
    /// Offboard setpoints stream this long (simulated s) before OFFBOARD is requested.
    pub offboard_warmup_s: f64,
    /// Offboard setpoint period, simulated s (PX4 needs > 2 Hz).
    pub setpoint_period_s: f64,
    pub motor_count: usize,
    /// The NED origin on the globe (HIL_STATE_QUATERNION).
    pub origin: GeoOrigin,
}

impl Default for RemoteConfig {
    fn default() -> Self {
        RemoteConfig {
            pacing: Pacing::Lockstep,
            sensor_period_us: 4000,
            reply_timeout: Duration::from_secs(2),
            step_timeout: DriverConfig::default().step_timeout,
            ack_timeout: Duration::from_secs(1),
            ack_attempts: 3,
            heartbeat_timeout: Duration::from_secs(5),
            deadline: None,
            autopilot_failures: false,
            home_alt_msl_m: 0.0,
            offboard_warmup_s: 0.5,
            setpoint_period_s: 0.05,
            motor_count: 4,
            origin: GeoOrigin::default(),
        }
    }
}

/// A command sent and not yet acknowledged.
#[derive(Debug, Clone)]
struct Pending {
    command: MavCmd,
    name: &'static str,
    msg: COMMAND_LONG_DATA,
    last_sent: Instant,
    /// Simulated time of the last transmission, s.
    last_sent_t_s: f64,
    attempts: u8,
    in_progress: bool,
    /// Fault slot of a MAV_CMD_INJECT_FAILURE.
    slot: Option<usize>,
    /// An arm (not a disarm) request.
    arm: bool,
}

impl Pending {
    /// This transmission's budget: `ack_timeout`, five times that once the autopilot said
    /// IN_PROGRESS.
    fn wait(&self, ack_timeout: Duration) -> Duration {
        if self.in_progress {
            ack_timeout * 5
        } else {
            ack_timeout
        }
    }

    /// Unanswered: the budget has passed on the wall clock AND on simulated time.
    fn overdue(&self, ack_timeout: Duration, now: Instant, t_s: f64) -> bool {
        let wait = self.wait(ack_timeout);
        now.duration_since(self.last_sent) > wait && t_s - self.last_sent_t_s > wait.as_secs_f64()
    }
}

/// An autopilot-internal injection (MAV_CMD_INJECT_FAILURE) and what telemetry showed.
#[derive(Debug, Clone)]
struct Internal {
    slot: usize,
    kind: &'static str,
    unit: u16,
    failure_type: u16,
    instance: u16,
    /// `Some(true)` acknowledged, `Some(false)` refused (injected on the simulator instead).
    accepted: Option<bool>,
    cleared: bool,
    /// Motor failures: lowest command of the failed motor while the others ran (> 0.2).
    min_motor_cmd: Option<f64>,
    /// Simulated time it was sent, s.
    sent_t_s: f64,
    /// PX4's first failsafe or failure report after accepting it: (simulated s, its words).
    reaction: Option<(f64, String)>,
}

impl Internal {
    fn what(&self) -> String {
        format!(
            "MAV_CMD_INJECT_FAILURE unit {} type {} instance {}",
            self.unit, self.failure_type, self.instance
        )
    }
}

/// The flight loop's view of a remote autopilot.
pub struct RemotePilot {
    driver: HilDriver,
    port: CommandPort,
    cfg: RemoteConfig,
    target: (u8, u8),
    t_s: f64,
    steps: u64,
    pending: Vec<Pending>,
    /// Outcome of the last arm request not yet handed to the mission: `Ok` or the MAV_RESULT.
    arm_result: Option<Result<(), u8>>,
    arm_pending: bool,
    /// No new arm request before this simulated time (20 ms, after 2 s [`ARM_RETRY_S`], after a
    /// refusal: the mission retries arming every tick, which would flood a real autopilot).
    arm_retry_s: f64,
    /// When the mission first asked to arm and the autopilot was not ready (cleared once it
    /// armed): the rig is given up on [`ARM_READY_WAIT_S`] later.
    arm_asked_s: Option<f64>,
    /// The autopilot's distinct arming refusals (STATUSTEXT), in order.
    refusals: Vec<String>,
    setpoint: Option<Setpoint>,
    setpoint_since_s: f64,
    next_setpoint_s: f64,
    offboard_requested: bool,
    next_gcs_heartbeat_s: f64,
    heartbeats_seen: u64,
    last_heartbeat_at: Instant,
    /// Simulated time of the last HEARTBEAT on the command link, s.
    last_heartbeat_t_s: f64,
    /// Commands go over a link of their own (PX4 SITL's ground-station UDP port).
    separate_command_link: bool,
    internal: Vec<Internal>,
    /// Commands acknowledged, refused, retransmitted (for the attempt record).
    pub counters: CommandCounters,
    /// What the autopilot said about itself: STATUSTEXT lines, modes, version, refusals.
    words: AutopilotWords,
    /// STATUSTEXT chunks of a line not yet whole.
    statustext: super::messages::StatusTextJoiner,
    /// Parameters to set before arming, and the first one that could not be set.
    params: ParamSetter,
    param_failure: Option<ParamFailure>,
}

/// The autopilot's own account of the flight, gathered from its messages.
#[derive(Debug, Clone, Default)]
pub struct AutopilotWords {
    /// STATUSTEXT lines: (simulated time s, severity, text).
    pub lines: Vec<(f64, &'static str, String)>,
    /// Firmware version and git hash from AUTOPILOT_VERSION.
    pub version: Option<(String, Option<String>)>,
    version_requested: bool,
    /// The latest reason the autopilot gave for refusing to arm (its words, else the
    /// MAV_RESULT), and whether it ever armed.
    pub arm_refusal: Option<String>,
    pub ever_armed: bool,
    last_mode: Option<u32>,
}

/// MAV_SEVERITY as a lower-case name.
fn severity_name(s: mavlink::dialects::common::MavSeverity) -> &'static str {
    use mavlink::dialects::common::MavSeverity::*;
    match s {
        MAV_SEVERITY_EMERGENCY => "emergency",
        MAV_SEVERITY_ALERT => "alert",
        MAV_SEVERITY_CRITICAL => "critical",
        MAV_SEVERITY_ERROR => "error",
        MAV_SEVERITY_WARNING => "warning",
        MAV_SEVERITY_NOTICE => "notice",
        MAV_SEVERITY_INFO => "info",
        MAV_SEVERITY_DEBUG => "debug",
    }
}

/// What a STATUSTEXT line says in rflysat's terms: a failsafe, a failure detection (and of
/// what), an arming refusal. Matched on PX4's wording ("Failsafe activated", "Preflight
/// Fail: …", "Arming denied: …", "… failure detected").
fn classify(text: &str) -> (bool, Option<&'static str>, bool) {
    let t = text.to_ascii_lowercase();
    let failsafe = t.contains("failsafe") && !t.contains("deactivated");
    let detection = (t.contains("failure") || t.contains("fail:")).then(|| {
        [
            ("gyro", "gyro"),
            ("accel", "accel"),
            ("mag", "mag"),
            ("compass", "mag"),
            ("baro", "baro"),
            ("gps", "gps"),
            ("motor", "motor"),
            ("esc", "motor"),
            ("battery", "battery"),
            ("attitude", "attitude"),
        ]
        .iter()
        .find(|(k, _)| t.contains(k))
        .map_or("autopilot", |(_, s)| *s)
    });
    let refusal = t.contains("arming denied") || t.contains("preflight fail");
    (failsafe, detection, refusal)
}

/// What happened to the commands of a flight.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CommandCounters {
    pub sent: u64,
    pub accepted: u64,
    pub refused: u64,
    pub retransmitted: u64,
}

use super::commander::{command_long_data, gcs_heartbeat};

fn link_lost(e: &LinkError) -> String {
    match e {
        LinkError::Timeout { .. } => format!("autopilot stalled: {e}"),
        LinkError::Closed => format!("link lost: {e}"),
        _ => format!("link failed: {e}"),
    }
}

fn result_name(r: MavResult) -> String {
    format!("{r:?}")
        .trim_start_matches("MAV_RESULT_")
        .to_ascii_lowercase()
}

impl RemotePilot {
    /// Open `spec` (for TCP: listen and wait for the autopilot to connect), then check the
    /// rig's health before the case: a HEARTBEAT arrives within `heartbeat_timeout` and
    /// the autopilot is disarmed. Sensor/actuator flow is checked by the first steps.
    ///
    /// `command_link`: where commands, acknowledgements, parameters and telemetry go when
    /// they do not share the simulator link — PX4 SITL handles only HIL messages on its
    /// simulator link and talks to ground stations over UDP (port 18570 + instance). Its
    /// first HEARTBEAT there is awaited during the flight (PX4's clock, and so its
    /// ground-station link, only runs while the simulator steps).
    pub fn connect(
        spec: &LinkSpec,
        command_link: Option<&LinkSpec>,
        link: &LinkOptions,
        cfg: RemoteConfig,
    ) -> Result<RemotePilot, String> {
        let (sim, shared_port) =
            connection::open(spec, link).map_err(|e| format!("connect {spec}: {e}"))?;
        Self::start(sim, shared_port, command_link, link, cfg)
    }

    /// Like [`RemotePilot::connect`] for a TCP rig whose `listener` is already bound (and
    /// stays bound between cases): accept the autopilot's connection within
    /// `link.connect_timeout`, then check the rig's health.
    pub fn accept_on(
        listener: &std::net::TcpListener,
        command_link: Option<&LinkSpec>,
        link: &LinkOptions,
        cfg: RemoteConfig,
    ) -> Result<RemotePilot, String> {
        let addr = listener
            .local_addr()
            .map(|a| a.to_string())
            .unwrap_or_else(|_| "?".into());
        let connected = super::link::accept_within(listener, link.connect_timeout)
            .and_then(|stream| super::link::from_tcp(stream, link))
            .map_err(|e| format!("connect tcp-listen:{addr}: {e}"))?;
        let (r, w, c) = connected;
        let (sim, port) = connection::start(r, w, c);
        Self::start(sim, port, command_link, link, cfg)
    }

    /// [`RemotePilot::connect`] over a simulator link already open (`sim`, `shared_port`).
    pub fn start(
        sim: SimPort,
        shared_port: CommandPort,
        command_link: Option<&LinkSpec>,
        link: &LinkOptions,
        cfg: RemoteConfig,
    ) -> Result<RemotePilot, String> {
        let port = match command_link {
            None => shared_port,
            Some(c) => {
                drop(shared_port);
                connection::open(c, link)
                    .map_err(|e| format!("open the command link {c}: {e}"))?
                    .1
            }
        };
        let driver = HilDriver::new(
            sim,
            DriverConfig {
                pacing: cfg.pacing,
                sensor_period_us: cfg.sensor_period_us,
                reply_timeout: cfg.reply_timeout,
                step_timeout: cfg.step_timeout,
                heartbeat_timeout: cfg.heartbeat_timeout,
                motor_count: cfg.motor_count,
                origin: cfg.origin,
                ..DriverConfig::default()
            },
        );
        let st = driver
            .wait_for_autopilot()
            .map_err(|e| format!("health check: no HEARTBEAT from the autopilot: {e}"))?;
        if st.armed() {
            return Err(
                "health check: the autopilot is armed before the case (left over from an earlier flight?)"
                    .into(),
            );
        }
        port.send(&gcs_heartbeat())
            .map_err(|e| format!("health check: {}", link_lost(&e)))?;
        Ok(RemotePilot {
            driver,
            port,
            cfg,
            target: (st.system_id, st.component_id),
            t_s: 0.0,
            steps: 0,
            pending: Vec::new(),
            arm_result: None,
            arm_pending: false,
            arm_retry_s: 0.0,
            arm_asked_s: None,
            refusals: Vec::new(),
            setpoint: None,
            setpoint_since_s: 0.0,
            next_setpoint_s: 0.0,
            offboard_requested: false,
            next_gcs_heartbeat_s: 1.0,
            heartbeats_seen: if command_link.is_some() {
                0
            } else {
                st.heartbeats
            },
            last_heartbeat_at: Instant::now(),
            last_heartbeat_t_s: 0.0,
            separate_command_link: command_link.is_some(),
            internal: Vec::new(),
            counters: CommandCounters::default(),
            words: AutopilotWords::default(),
            params: ParamSetter::default(),
            param_failure: None,
            statustext: Default::default(),
        })
    }

    /// Parameters to set (PARAM_SET, each confirmed by PARAM_VALUE) once the command link is
    /// up and before the first arm request goes out.
    pub fn set_params(&mut self, params: ParamSetter) {
        self.params = params;
    }

    /// The parameter that could not be set: the one the flight ended for, else, when the
    /// flight ran to its end (`finished`), the first one still unconfirmed. A flight cut
    /// short by a rig failure leaves the rest unjudged.
    pub fn param_failure(&self, finished: bool) -> Option<ParamFailure> {
        self.param_failure
            .clone()
            .or_else(|| finished.then(|| self.params.unfinished()).flatten())
    }

    /// Parameters the autopilot confirmed.
    pub fn params_confirmed(&self) -> &[ParamRecord] {
        self.params.confirmed()
    }

    /// The autopilot and the simulator link as last seen.
    pub fn peer(&self) -> PeerStatus {
        self.driver.peer()
    }

    /// The autopilot as seen on the command link (the simulator link when there is one).
    pub fn command_peer(&self) -> PeerStatus {
        self.port.status()
    }

    /// Whether the command link has heard from the autopilot (commands before that would
    /// go unanswered).
    fn command_link_up(&self) -> bool {
        !self.separate_command_link || self.port.status().heartbeats > 0
    }

    /// Lockstep/real-time counters of the HIL driver.
    pub fn driver_stats(&self) -> super::DriverStats {
        self.driver.stats()
    }

    fn send_link(&self, msg: &MavMessage) -> Result<(), ApReject> {
        // A failed send is noticed (and reported) by the next poll or step.
        self.port.send(msg).map_err(|_| ApReject::NotReady)
    }

    /// Send a COMMAND_LONG now and track its acknowledgement.
    fn command(
        &mut self,
        command: MavCmd,
        name: &'static str,
        params: [f32; 7],
        slot: Option<usize>,
    ) -> Result<(), ApReject> {
        let msg = command_long_data(command, params, self.target, 0);
        // A newer command of the same kind supersedes an unanswered one (ACKs name only the
        // command), except fault injections, which are kept apart by slot.
        if slot.is_none() {
            self.pending.retain(|p| p.command != command);
        }
        self.counters.sent += 1;
        let r = self.send_link(&MavMessage::COMMAND_LONG(msg.clone()));
        self.pending.push(Pending {
            command,
            name,
            msg,
            last_sent: Instant::now(),
            last_sent_t_s: self.t_s,
            attempts: 1,
            in_progress: false,
            slot,
            arm: command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM && params[0] >= 0.5,
        });
        r
    }

    fn set_mode(&mut self, name: &'static str, main: u8, sub: u8) -> Result<(), ApReject> {
        self.command(
            MavCmd::MAV_CMD_DO_SET_MODE,
            name,
            [1.0, f32::from(main), f32::from(sub), 0.0, 0.0, 0.0, 0.0],
            None,
        )
    }

    fn stop_setpoints(&mut self) {
        self.setpoint = None;
        self.offboard_requested = false;
    }

    fn stream(&mut self, sp: Setpoint) {
        if self.setpoint.is_none() {
            self.setpoint_since_s = self.t_s;
            self.next_setpoint_s = self.t_s;
        }
        self.setpoint = Some(sp);
    }

    fn handle_ack(
        &mut self,
        command: MavCmd,
        result: MavResult,
        notes: &mut Vec<PilotNote>,
    ) -> Result<(), String> {
        let Some(i) = self.pending.iter().position(|p| p.command == command) else {
            return Ok(()); // an answer to something not (or no longer) asked
        };
        if result == MavResult::MAV_RESULT_IN_PROGRESS {
            let p = &mut self.pending[i];
            p.in_progress = true;
            p.last_sent = Instant::now();
            p.last_sent_t_s = self.t_s;
            return Ok(());
        }
        let p = self.pending.remove(i);
        let accepted = result == MavResult::MAV_RESULT_ACCEPTED;
        if accepted {
            self.counters.accepted += 1;
        } else {
            self.counters.refused += 1;
        }
        if p.arm {
            self.arm_pending = false;
            self.arm_result = Some(if accepted { Ok(()) } else { Err(result as u8) });
            if !accepted && self.words.arm_refusal.is_none() {
                self.words.arm_refusal = Some(result_name(result));
            }
            // Arm refusals are retried and reported by the mission executor.
            return Ok(());
        }
        if let Some(slot) = p.slot {
            if let Some(x) = self
                .internal
                .iter_mut()
                .find(|x| x.slot == slot && !x.cleared)
            {
                x.accepted.get_or_insert(accepted);
            }
            notes.push(PilotNote::Event(
                crate::trace::EventKind::AutopilotInjection {
                    slot,
                    what: format!("command={}", p.name),
                    result: result_name(result),
                },
            ));
            if !accepted && p.msg.param2 != 0.0 {
                notes.push(PilotNote::Rejected {
                    command: p.name,
                    reason: format!(
                        "{}: injecting fault slot {slot} on the simulator side instead",
                        result_name(result)
                    ),
                });
                notes.push(PilotNote::InjectOnSimulator { slot });
            }
            return Ok(());
        }
        if !accepted {
            notes.push(PilotNote::Rejected {
                command: p.name,
                reason: result_name(result),
            });
        }
        Ok(())
    }

    /// Lockstep only: while a command has waited past its simulated budget but not yet its
    /// wall budget, wait up to one sensor period for acknowledgements before the next step,
    /// so stepping runs at most at real time until the wall budget has passed too.
    fn hold_for_late_acks(&mut self, t_s: f64, notes: &mut Vec<PilotNote>) -> Result<(), String> {
        if self.cfg.pacing != Pacing::Lockstep {
            return Ok(());
        }
        let now = Instant::now();
        let budget = self.cfg.ack_timeout;
        let Some(wall_left) = self
            .pending
            .iter()
            .filter(|p| t_s - p.last_sent_t_s > p.wait(budget).as_secs_f64())
            .map(|p| {
                p.wait(budget)
                    .saturating_sub(now.duration_since(p.last_sent))
            })
            .filter(|left| !left.is_zero())
            .min()
        else {
            return Ok(());
        };
        let period = Duration::from_micros(self.cfg.sensor_period_us.max(1));
        if let Some(a) = self
            .port
            .recv_ack(period.min(wall_left))
            .map_err(|e| link_lost(&e))?
        {
            self.handle_ack(a.msg.command, a.msg.result, notes)?;
            while let Some(a) = self
                .port
                .recv_ack(Duration::ZERO)
                .map_err(|e| link_lost(&e))?
            {
                self.handle_ack(a.msg.command, a.msg.result, notes)?;
            }
        }
        Ok(())
    }

    fn check_watchdog(&self) -> Result<(), String> {
        if let Some(d) = self.cfg.deadline
            && Instant::now() >= d
        {
            return Err("watchdog: the case ran past its wall-clock limit".into());
        }
        Ok(())
    }

    fn mode(&self, peer: &PeerStatus, armed: bool, landed: bool) -> ApMode {
        if !armed {
            return ApMode::Disarmed;
        }
        let main = ((peer.custom_mode >> 16) & 0xFF) as u8;
        let sub = ((peer.custom_mode >> 24) & 0xFF) as u8;
        match (main, sub) {
            (PX4_MAIN_AUTO, PX4_SUB_TAKEOFF) => ApMode::Takeoff,
            (PX4_MAIN_AUTO, PX4_SUB_LAND) => ApMode::Land,
            (PX4_MAIN_OFFBOARD, _) => match self.setpoint {
                Some(Setpoint::Velocity { .. }) => ApMode::Velocity,
                _ => ApMode::Position,
            },
            _ if landed => ApMode::Idle,
            (PX4_MAIN_AUTO, PX4_SUB_LOITER) => ApMode::Hold,
            (PX4_MAIN_POSCTL, _) => ApMode::Position,
            _ => ApMode::Hold,
        }
    }
}

/// How long (simulated s) a remote autopilot may stay not ready to arm before the flight
/// ends as a rig error (retried on a fresh instance). PX4 SITL is ready a few simulated
/// seconds after it starts, but on a loaded machine its start-up stretches into simulated
/// time (measured: its logger started at 6.9 s quiet, 11.3 s under a load of 8), so the
/// built-in autopilot's 2 s would fly the rest of the sequence unarmed.
pub const ARM_READY_WAIT_S: f64 = 30.0;

/// Simulated time between two arm requests once the first 2 s of refusals are over (in those
/// 2 s the mission retries every 20 ms, as with the built-in autopilot). PX4 answers every
/// request with its failing checks ("Preflight Fail: …", then "Arming denied: …") on its log
/// queue; retried every 20 ms for the whole 30 s wait, a loaded PX4 dropped the specific line
/// and kept only the generic one (px4_sitl's blocks-arming case, 2 runs in 4 under two busy
/// loops).
pub const ARM_RETRY_S: f64 = 1.0;

impl CommandTarget for RemotePilot {
    fn arm_wait_s(&self) -> f64 {
        ARM_READY_WAIT_S
    }

    /// Mission commands as MAVLink. Arm completes only on an ACCEPTED acknowledgement
    /// (until then: `NotReady`, so the mission retries as with the built-in autopilot);
    /// the other commands are sent at once and refusals arrive later as notes.
    fn send(&mut self, c: ApCommand) -> Result<(), ApReject> {
        match c {
            ApCommand::Arm => {
                self.arm_asked_s.get_or_insert(self.t_s);
                if let Some(r) = self.arm_result.take() {
                    return match r {
                        Ok(()) => {
                            self.arm_asked_s = None;
                            Ok(())
                        }
                        Err(code) => {
                            // Every tick for the built-in autopilot's 2 s (an autopilot
                            // that is ready soon arms as soon as in SIL), then spaced.
                            let asked_s = self.arm_asked_s.unwrap_or(self.t_s);
                            let gap_s = if self.t_s - asked_s < 2.0 {
                                0.02
                            } else {
                                ARM_RETRY_S
                            };
                            self.arm_retry_s = self.t_s + gap_s;
                            Err(
                                if code == MavResult::MAV_RESULT_TEMPORARILY_REJECTED as u8 {
                                    ApReject::NotReady
                                } else {
                                    ApReject::InvalidParam
                                },
                            )
                        }
                    };
                }
                if self.arm_pending
                    || self.t_s < self.arm_retry_s
                    || !self.command_link_up()
                    || !self.params.done()
                {
                    return Err(ApReject::NotReady);
                }
                self.arm_pending = true;
                self.command(
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    "arm",
                    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    None,
                )?;
                Err(ApReject::NotReady)
            }
            ApCommand::Disarm { force } => {
                self.stop_setpoints();
                let p2 = if force { FORCE_ARM_MAGIC } else { 0.0 };
                self.command(
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    "disarm",
                    [0.0, p2, 0.0, 0.0, 0.0, 0.0, 0.0],
                    None,
                )
            }
            ApCommand::Takeoff { alt_m } => {
                self.stop_setpoints();
                let mut p = [f32::NAN; 7];
                p[..3].fill(0.0);
                p[6] = (self.cfg.home_alt_msl_m + alt_m) as f32;
                self.command(MavCmd::MAV_CMD_NAV_TAKEOFF, "takeoff", p, None)
            }
            ApCommand::Land => {
                self.stop_setpoints();
                let mut p = [f32::NAN; 7];
                p[..3].fill(0.0);
                self.command(MavCmd::MAV_CMD_NAV_LAND, "land", p, None)
            }
            ApCommand::Hold => {
                self.stop_setpoints();
                self.set_mode("hold", PX4_MAIN_AUTO, PX4_SUB_LOITER)
            }
            ApCommand::SetpointPosition { ned_m, yaw_rad } => {
                self.stream(Setpoint::Position {
                    pos_ned_m: Vector3::from(ned_m),
                    yaw_rad,
                });
                Ok(())
            }
            ApCommand::SetpointVelocity { ned_mps } => {
                self.stream(Setpoint::Velocity {
                    vel_ned_mps: Vector3::from(ned_mps),
                    yaw_rad: f64::NAN,
                });
                Ok(())
            }
        }
    }
}

impl Pilot for RemotePilot {
    fn period_s(&self, _plant_dt_s: f64) -> f64 {
        self.cfg.sensor_period_us as f64 * 1e-6
    }

    fn status(&self) -> ApStatus {
        let peer = self.port.status();
        let tel = peer.telemetry;
        let armed = self.driver.last_command().armed;
        let landed = match tel.landed_state {
            Some(s) => s == 1,
            None => !armed,
        };
        let v = |a: [f32; 3]| Vector3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
        // Positions relative to home: PX4's local origin is not where the vehicle stands.
        let home = tel.home_ned_m.map_or(Vector3::zeros(), v);
        let (pos, vel) = tel
            .local_position
            .map_or((Vector3::zeros(), Vector3::zeros()), |p| {
                (v(p.pos_ned_m) - home, v(p.vel_ned_mps))
            });
        let att = tel.euler_rad.map_or(UnitQuaternion::identity(), |e| {
            math::quat_from_euler(f64::from(e[0]), f64::from(e[1]), f64::from(e[2]))
        });
        ApStatus {
            armed,
            mode: self.mode(&peer, armed, landed),
            failsafe: None,
            landed,
            estimate: Estimate {
                att,
                rates_radps: Vector3::zeros(),
                pos_ned_m: pos,
                vel_ned_mps: vel,
                horizontal_valid: tel.local_position.is_some(),
                // LOCAL_POSITION_NED carries no accuracy: not known here.
                eph_m: f64::NAN,
                valid: tel.euler_rad.is_some(),
            },
            sensors: SensorFlags::default(),
            pos_sp_ned_m: match self.setpoint {
                Some(Setpoint::Position { pos_ned_m, .. }) => Some(pos_ned_m),
                _ => None,
            },
            vel_sp_ned_mps: match self.setpoint {
                Some(Setpoint::Velocity { vel_ned_mps, .. }) => vel_ned_mps,
                _ => Vector3::zeros(),
            },
        }
    }

    fn poll(&mut self, t_s: f64, notes: &mut Vec<PilotNote>) -> Result<(), String> {
        self.t_s = t_s;
        self.check_watchdog()?;
        // Not ready to arm because the command link never came up: a rig error, retried.
        // A refusal the autopilot gave is the mission's to record (a case error with its
        // reason), unconfirmed parameters the parameter setter's (an unknown parameter is a
        // case error naming it), an unanswered arm command the acknowledgement watch's.
        if let Some(t0) = self.arm_asked_s
            && t_s - t0 >= ARM_READY_WAIT_S
            && !self.command_link_up()
        {
            return Err(format!(
                "the autopilot was not ready to arm {ARM_READY_WAIT_S} s (simulated) after the arm step: no command link"
            ));
        }
        let now = Instant::now();
        let peer = self.port.status();
        let silent = self.cfg.heartbeat_timeout.as_secs_f64();
        if peer.heartbeats != self.heartbeats_seen {
            self.heartbeats_seen = peer.heartbeats;
            self.last_heartbeat_at = now;
            self.last_heartbeat_t_s = t_s;
        } else if now.duration_since(self.last_heartbeat_at) > self.cfg.heartbeat_timeout
            && t_s - self.last_heartbeat_t_s > silent
        {
            // Silent on both clocks: in lockstep a slow machine stretches simulated time, and
            // a fast one compresses it.
            return Err(if self.heartbeats_seen == 0 {
                format!(
                    "no HEARTBEAT from the autopilot on the command link for {silent:.1} s (wall and simulated)"
                )
            } else {
                format!("no HEARTBEAT from the autopilot for {silent:.1} s (wall and simulated)")
            });
        }
        while let Some(a) = self
            .port
            .recv_ack(Duration::ZERO)
            .map_err(|e| link_lost(&e))?
        {
            self.handle_ack(a.msg.command, a.msg.result, notes)?;
        }
        self.take_words(t_s, notes).map_err(|e| link_lost(&e))?;
        if self.param_failure.is_none() && !self.params.done() && self.command_link_up() {
            match self.params.due(self.target, Instant::now(), t_s) {
                Ok(msgs) => {
                    for m in &msgs {
                        self.port.send(m).map_err(|e| link_lost(&e))?;
                    }
                }
                Err(f) => self.param_failure = Some(f),
            }
        }
        if let Some(f) = &self.param_failure {
            return Err(f.message.clone());
        }
        self.hold_for_late_acks(t_s, notes)?;
        let now = Instant::now();
        let mut resend = Vec::new();
        let mut unanswered: Vec<Pending> = Vec::new();
        for p in &mut self.pending {
            if !p.overdue(self.cfg.ack_timeout, now, t_s) {
                continue;
            }
            if p.slot.is_some() && p.attempts >= self.cfg.ack_attempts.max(1) {
                // PX4 acknowledges a failure injection only from the module that handles
                // it: no answer means nothing took it. Not a rig failure: the fault goes
                // to the simulator side instead.
                unanswered.push(p.clone());
                continue;
            }
            if p.in_progress || p.attempts >= self.cfg.ack_attempts.max(1) {
                return Err(format!(
                    "the autopilot did not acknowledge {} after {} transmission(s) ({:.1} s each, wall and simulated)",
                    p.name,
                    p.attempts,
                    self.cfg.ack_timeout.as_secs_f64()
                ));
            }
            p.msg.confirmation = p.attempts;
            p.attempts += 1;
            p.last_sent = now;
            p.last_sent_t_s = t_s;
            resend.push(MavMessage::COMMAND_LONG(p.msg.clone()));
        }
        for p in unanswered {
            self.pending
                .retain(|q| !(q.slot == p.slot && q.name == p.name));
            let Some(slot) = p.slot else { continue };
            notes.push(PilotNote::Event(
                crate::trace::EventKind::AutopilotInjection {
                    slot,
                    what: format!("command={}", p.name),
                    result: format!("no acknowledgement after {} transmission(s)", p.attempts),
                },
            ));
            if let Some(x) = self
                .internal
                .iter_mut()
                .find(|x| x.slot == slot && !x.cleared)
                && x.accepted.is_none()
            {
                x.accepted = Some(false);
                if p.msg.param2 != 0.0 {
                    notes.push(PilotNote::Rejected {
                        command: p.name,
                        reason: format!(
                            "no acknowledgement: injecting fault slot {slot} on the simulator side instead"
                        ),
                    });
                    notes.push(PilotNote::InjectOnSimulator { slot });
                }
            }
        }
        for m in &resend {
            self.counters.retransmitted += 1;
            self.port.send(m).map_err(|e| link_lost(&e))?;
        }
        if t_s + 1e-9 >= self.next_gcs_heartbeat_s {
            self.next_gcs_heartbeat_s += 1.0;
            self.port
                .send(&gcs_heartbeat())
                .map_err(|e| link_lost(&e))?;
        }
        if let Some(sp) = self.setpoint
            && t_s + 1e-9 >= self.next_setpoint_s
        {
            self.next_setpoint_s += self.cfg.setpoint_period_s;
            let ms = (t_s * 1000.0) as u32;
            self.port
                .send(&sp.to_message(ms, self.target))
                .map_err(|e| link_lost(&e))?;
            if !self.offboard_requested
                && t_s - self.setpoint_since_s + 1e-9 >= self.cfg.offboard_warmup_s
            {
                self.offboard_requested = true;
                let _ = self.set_mode("offboard", PX4_MAIN_OFFBOARD, 0);
            }
        }
        Ok(())
    }

    fn control<P: Plant>(&mut self, _plant: &mut P, _battery_due: bool) -> ActuatorCommand {
        // The autopilot's outputs arrive with the reply to the next HIL_SENSOR.
        self.driver.last_command()
    }

    fn actuate<P: Plant>(&mut self, plant: &mut P, _cmd: &ActuatorCommand) -> Result<(), String> {
        self.check_watchdog()?;
        let first = self.steps == 0;
        self.driver.step(plant).map_err(|e| {
            if first {
                format!(
                    "health check: no HIL_ACTUATOR_CONTROLS in reply to the first HIL_SENSOR: {}",
                    link_lost(&e)
                )
            } else {
                link_lost(&e)
            }
        })?;
        self.steps += 1;
        let cmd = self.driver.last_command();
        for x in &mut self.internal {
            if x.unit != FAILURE_UNIT_MOTOR || x.accepted != Some(true) || x.cleared || !cmd.armed {
                continue;
            }
            let n = cmd.count.min(cmd.motors.len());
            let failed: Vec<usize> = if x.instance == 0 {
                (0..n).collect()
            } else {
                vec![usize::from(x.instance - 1)]
            };
            let others: Vec<f64> = (0..n)
                .filter(|i| !failed.contains(i))
                .map(|i| cmd.motors[i])
                .collect();
            let others_run =
                others.is_empty() || others.iter().sum::<f64>() / others.len() as f64 > 0.2;
            if others_run
                && let Some(&f) = failed.first()
                && f < n
            {
                let v = cmd.motors[f];
                x.min_motor_cmd = Some(x.min_motor_cmd.map_or(v, |m: f64| m.min(v)));
            }
        }
        Ok(())
    }

    fn inject_internal(&mut self, slot: usize, fault: &CaseFault) -> bool {
        let Some([unit, failure_type, instance]) = fault.px4_failure else {
            return false;
        };
        if !self.cfg.autopilot_failures || !px4_failure_applies(fault) {
            return false;
        }
        self.internal.retain(|x| x.slot != slot);
        self.internal.push(Internal {
            slot,
            kind: fault.effects.first().map_or("none", |k| k.name()),
            unit,
            failure_type,
            instance,
            accepted: None,
            cleared: false,
            min_motor_cmd: None,
            sent_t_s: self.t_s,
            reaction: None,
        });
        let _ = self.command(
            MavCmd::MAV_CMD_INJECT_FAILURE,
            "inject_failure",
            [
                f32::from(unit),
                f32::from(failure_type),
                f32::from(instance),
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            Some(slot),
        );
        true
    }

    fn clear_internal(&mut self, slot: usize) -> bool {
        let Some(i) = self
            .internal
            .iter()
            .position(|x| x.slot == slot && !x.cleared)
        else {
            return false;
        };
        if self.internal[i].accepted == Some(false) {
            return false; // it was injected on the simulator side
        }
        self.internal[i].cleared = true;
        let (unit, instance) = (self.internal[i].unit, self.internal[i].instance);
        let _ = self.command(
            MavCmd::MAV_CMD_INJECT_FAILURE,
            "clear_failure",
            [
                f32::from(unit),
                0.0,
                f32::from(instance),
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            Some(slot),
        );
        true
    }

    fn internal_effects(&self) -> Vec<EffectCheck> {
        self.internal
            .iter()
            .filter(|x| x.accepted != Some(false))
            .map(|x| {
                let what = x.what();
                let (effective, metric, evidence) = match (x.accepted, x.unit, x.min_motor_cmd) {
                    (None, _, _) => (false, f64::NAN, format!("{what}: never acknowledged")),
                    (Some(_), FAILURE_UNIT_MOTOR, Some(m)) => (
                        m <= 0.05,
                        m,
                        format!(
                            "{what} acknowledged; lowest command of the failed motor while the others ran: {m:.3}"
                        ),
                    ),
                    (Some(_), FAILURE_UNIT_MOTOR, None) => (
                        false,
                        f64::NAN,
                        format!("{what} acknowledged; no armed actuator output seen after it"),
                    ),
                    (Some(_), _, _) => match &x.reaction {
                        Some((t, text)) => (
                            true,
                            t - x.sent_t_s,
                            format!(
                                "{what} acknowledged; PX4 reacted {:.2} s later: \"{text}\"",
                                t - x.sent_t_s
                            ),
                        ),
                        None => (
                            false,
                            f64::NAN,
                            format!(
                                "{what} acknowledged; PX4 reported no failsafe or failure after it (an ACK is no proof)"
                            ),
                        ),
                    },
                };
                EffectCheck {
                    slot: x.slot,
                    kind: x.kind.to_string(),
                    effective,
                    metric,
                    evidence,
                }
            })
            .collect()
    }
}

impl RemotePilot {
    /// What the autopilot said about itself during the flight.
    pub fn words(&self) -> &AutopilotWords {
        &self.words
    }

    /// The flight is over: a line still waiting for a chunk is whole as it stands (its event
    /// comes too late for the flight's log, its words still count).
    pub fn flush_words(&mut self) {
        if let Some(line) = self.statustext.take() {
            self.on_line(line, &mut Vec::new());
        }
    }

    /// One whole STATUSTEXT line: an event, and what it says about failsafes, failures and
    /// arming refusals.
    fn on_line(&mut self, line: super::messages::StatusLine, notes: &mut Vec<PilotNote>) {
        use crate::trace::EventKind;
        let (t_s, text) = (line.t_s, line.text);
        let severity = severity_name(line.severity);
        let (failsafe, detection, refusal) = classify(&text);
        notes.push(PilotNote::Event(EventKind::AutopilotMessage {
            severity,
            text: text.clone(),
        }));
        if failsafe {
            notes.push(PilotNote::Event(EventKind::AutopilotFailsafe {
                text: text.clone(),
            }));
        }
        if let Some(sensor) = detection {
            notes.push(PilotNote::Event(EventKind::AutopilotDetected {
                sensor,
                text: text.clone(),
            }));
        }
        // Every distinct reason the autopilot gave while the arm was retried: the first is
        // usually the specific one ("Preflight Fail: …"), later ones generic ("Arming denied:
        // Resolve system health failures first").
        if refusal && !self.words.ever_armed && !self.refusals.contains(&text) {
            self.refusals.push(text.clone());
            self.words.arm_refusal = Some(self.refusals.join("; "));
        }
        if failsafe || detection.is_some() {
            for x in &mut self.internal {
                if x.accepted == Some(true) && !x.cleared && x.reaction.is_none() {
                    x.reaction = Some((t_s, text.clone()));
                }
            }
        }
        self.words.lines.push((t_s, severity, text));
    }

    /// Read STATUSTEXT (chunks joined into lines), AUTOPILOT_VERSION and mode changes into
    /// [`AutopilotWords`] and events; ask once for AUTOPILOT_VERSION when the command link is up.
    fn take_words(&mut self, t_s: f64, notes: &mut Vec<PilotNote>) -> Result<(), LinkError> {
        use crate::trace::EventKind;
        while let Some(m) = self.port.try_recv_other()? {
            match m.msg {
                MavMessage::STATUSTEXT(st) => {
                    for line in self.statustext.push(&st, t_s) {
                        self.on_line(line, notes);
                    }
                }
                MavMessage::PARAM_VALUE(v) if self.param_failure.is_none() => {
                    match self.params.on_value(&v, self.target, Instant::now(), t_s) {
                        Ok(msgs) => {
                            for m in &msgs {
                                self.port.send(m)?;
                            }
                        }
                        Err(f) => self.param_failure = Some(f),
                    }
                }
                MavMessage::AUTOPILOT_VERSION(v) => {
                    self.words.version = Some((
                        super::messages::firmware_version_text(v.flight_sw_version),
                        super::messages::firmware_git_hash(&v.flight_custom_version),
                    ));
                }
                _ => {}
            }
        }
        if let Some(line) = self.statustext.stale(t_s) {
            self.on_line(line, notes);
        }
        let peer = self.port.status();
        if peer.heartbeats > 0 {
            // Address the autopilot as its command link names it (PX4's simulator link
            // speaks for another component).
            if self.separate_command_link {
                self.target = (peer.system_id, peer.component_id);
            }
            if self.words.last_mode != Some(peer.custom_mode) {
                if self.words.last_mode.is_some() || peer.custom_mode != 0 {
                    notes.push(PilotNote::Event(EventKind::ModeChanged {
                        mode: super::messages::px4_mode_name(peer.custom_mode),
                    }));
                }
                self.words.last_mode = Some(peer.custom_mode);
            }
            if !self.words.version_requested {
                self.words.version_requested = true;
                // MAV_CMD_REQUEST_MESSAGE AUTOPILOT_VERSION (148): answered by the message
                // itself; its acknowledgement is not waited for (old firmware ignores it).
                let msg = command_long_data(
                    MavCmd::MAV_CMD_REQUEST_MESSAGE,
                    [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    self.target,
                    0,
                );
                self.port.send(&MavMessage::COMMAND_LONG(msg))?;
            }
        }
        if self.driver.last_command().armed {
            self.words.ever_armed = true;
        }
        Ok(())
    }

    /// Raw time of the driver's last step, µs (for tests and diagnostics).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    #[doc(hidden)]
    pub fn target(&self) -> (u8, u8) {
        self.target
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::FaultKind;

    fn mapped(kind: FaultKind, px4: [u16; 3]) -> CaseFault {
        CaseFault {
            px4_failure: Some(px4),
            ..CaseFault::of_kind(kind)
        }
    }

    #[test]
    fn battery_faults_act_on_the_simulated_battery_not_on_px4s_reading() {
        // PX4's battery "off" only fakes an empty reading; the motors would keep their power.
        let off = [FAILURE_UNIT_BATTERY, FAILURE_TYPE_OFF, 0];
        for k in [
            FaultKind::BatteryPowerOff,
            FaultKind::BatteryLowVoltage { ratio: 0.5 },
            FaultKind::BatteryLowCapacity { ratio: 0.5 },
            FaultKind::BatteryCustomHoverTime { minutes: 3.0 },
        ] {
            assert!(!px4_failure_applies(&mapped(k.clone(), off)), "{k:?}");
        }
        // Mappings that do say what the fault does still go to PX4.
        let motor = mapped(
            FaultKind::MotorEfficiency {
                efficiency: vec![0.0, 1.0, 1.0, 1.0],
            },
            [FAILURE_UNIT_MOTOR, FAILURE_TYPE_OFF, 1],
        );
        assert!(px4_failure_applies(&motor));
        let no_fix = mapped(
            FaultKind::GpsDegraded {
                fix_type: 0,
                satellites: 0,
            },
            [FAILURE_UNIT_GPS, FAILURE_TYPE_OFF, 0],
        );
        assert!(px4_failure_applies(&no_fix));
        assert!(!px4_failure_applies(&CaseFault::of_kind(
            FaultKind::BatteryPowerOff
        )));
    }
}
