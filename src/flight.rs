//! The SIL flight loop: simulator, built-in autopilot and mission executor in lockstep.
//!
//! Each physics step: timed fault triggers fire, the mission executor ticks (commands go to
//! the autopilot, injections to the simulator), the autopilot turns the sensor samples due
//! now into motor commands, the simulator steps, and the outcome accumulator and the trace
//! sinks see the new truth. Everything is driven by the simulation clock and the case seed,
//! so the same case gives byte-identical traces.
//!
//! The flight ends when the sequence ends, at `max_time_s`, or once the vehicle has fallen
//! and come to rest (on the ground, speed < 0.1 m/s and rates < 0.2 rad/s for 0.5 s, or
//! 10 s after the fall at the latest).
//!
//! The loop is shared by every autopilot: a [`Pilot`] is either the built-in autopilot
//! in-process ([`BuiltinPilot`], SIL) or a remote autopilot behind a MAVLink HIL link
//! (`hil::remote::RemotePilot`, PX4 SITL/HITL or an emulated rig). The simulator, the mission
//! sequence, the simulator-side fault injection, the outcome accumulator and the trace are
//! the same code either way.

pub mod outcome;
#[cfg(test)]
mod testplant;

use crate::autopilot::{ApMode, ApStatus, Autopilot, AutopilotParams};
use crate::basics::math;
use crate::case::{Case, CaseFault, Trigger};
use crate::fault::EffectCheck;
use crate::fault::{FaultKind, Sensor};
use crate::flight::outcome::{
    FlightOutcome, MissionCompletion, MissionProblem, OutcomeAccumulator, OutcomeParams,
};
use crate::mission::{Actions, CommandTarget, MissionAction, MissionExecutor};
use crate::signals::{ActuatorCommand, MAX_MOTORS, TruthState};
use crate::sim::Plant;
use crate::trace::{EventKind, TraceEvent, TraceRow, TraceSink};
use nalgebra::Vector3;

/// Why a flight could not be flown.
#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    /// The case is not flyable as written (exit code 2).
    #[error("invalid case {case}: {message}")]
    InvalidCase { case: String, message: String },
    /// The simulator could not be built (exit code 3).
    #[error("simulator: {0}")]
    Sim(String),
    /// A trace sink failed (exit code 3).
    #[error("trace output: {0}")]
    Io(#[from] std::io::Error),
    /// The autopilot rig failed during the flight (link lost, stalled, no heartbeat,
    /// watchdog): the flight is no evidence about the vehicle (exit code 3).
    #[error("{message} (at t={t_s:.1} s)")]
    Rig { t_s: f64, message: String },
}

/// Something the autopilot side reports to the loop between steps.
#[derive(Debug, Clone, PartialEq)]
pub enum PilotNote {
    /// The autopilot refused (or did not carry out) a command after it had been sent.
    Rejected {
        command: &'static str,
        reason: String,
    },
    /// The autopilot refused an autopilot-internal injection of fault `slot`: inject it on
    /// the simulator side instead.
    InjectOnSimulator { slot: usize },
    /// Something the autopilot said or did in its own terms (STATUSTEXT, mode change,
    /// failsafe, failure detection): recorded as an event as is.
    Event(EventKind),
}

/// The autopilot side of a flight: who turns sensors into motor commands and carries out
/// the mission's commands. The flight loop is written once against this trait.
pub trait Pilot: CommandTarget {
    /// Simulated time one loop iteration advances, s, given the plant's physics step.
    fn period_s(&self, plant_dt_s: f64) -> f64;
    /// What the autopilot reports about itself (mission conditions are evaluated on it).
    fn status(&self) -> ApStatus;
    /// Before the mission ticks at `t_s`: take in what the autopilot sent since the last
    /// iteration (acknowledgements, telemetry) and report it in `notes`.
    /// An `Err` is a rig failure.
    fn poll(&mut self, t_s: f64, notes: &mut Vec<PilotNote>) -> Result<(), String>;
    /// The lower controller at the plant's present time: the motor command to apply next.
    /// `battery_due`: time to pass the battery reading to the autopilot.
    fn control<P: Plant>(&mut self, plant: &mut P, battery_due: bool) -> ActuatorCommand;
    /// Apply `cmd` and integrate one iteration of [`Pilot::period_s`].
    fn actuate<P: Plant>(&mut self, plant: &mut P, cmd: &ActuatorCommand) -> Result<(), String>;
    /// Offer fault `slot` to the autopilot for an autopilot-internal injection; `true` if
    /// the autopilot takes it (then the simulator does not inject it).
    fn inject_internal(&mut self, _slot: usize, _fault: &CaseFault) -> bool {
        false
    }
    /// End an autopilot-internal injection; `true` if `slot` was one.
    fn clear_internal(&mut self, _slot: usize) -> bool {
        false
    }
    /// Effect checks of autopilot-internal injections.
    fn internal_effects(&self) -> Vec<EffectCheck> {
        Vec::new()
    }
}

/// The built-in autopilot, in-process (SIL): one physics step per iteration.
pub struct BuiltinPilot {
    pub ap: Autopilot,
}

impl BuiltinPilot {
    /// The autopilot a SIL flight of `case` uses (gains for the frame, site gravity and
    /// magnetic declination).
    pub fn for_case(case: &Case) -> BuiltinPilot {
        let g = site_gravity(&case.site);
        let mut prm = AutopilotParams::for_frame(&case.frame, &case.rates, g);
        prm.estimator.mag_declination_rad = site_declination_rad(&case.site);
        prm.apply_px4_params(&case.frame, &case.params);
        BuiltinPilot {
            ap: Autopilot::new(&case.frame, prm),
        }
    }
}

impl CommandTarget for BuiltinPilot {
    fn send(&mut self, c: crate::autopilot::ApCommand) -> Result<(), crate::autopilot::ApReject> {
        self.ap.command(c)
    }
}

impl Pilot for BuiltinPilot {
    fn period_s(&self, plant_dt_s: f64) -> f64 {
        plant_dt_s
    }

    fn status(&self) -> ApStatus {
        self.ap.status()
    }

    fn poll(&mut self, _t_s: f64, _notes: &mut Vec<PilotNote>) -> Result<(), String> {
        Ok(())
    }

    fn control<P: Plant>(&mut self, plant: &mut P, battery_due: bool) -> ActuatorCommand {
        let sensors = plant.sensors();
        if battery_due {
            let tr = plant.truth();
            self.ap.battery(tr.battery_v, tr.battery_soc);
        }
        self.ap.update(&sensors)
    }

    fn actuate<P: Plant>(&mut self, plant: &mut P, cmd: &ActuatorCommand) -> Result<(), String> {
        plant.step(cmd);
        Ok(())
    }
}

impl FlightError {
    /// Process exit code for this error (see [`crate::basics::diag`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            FlightError::InvalidCase { .. } => crate::basics::diag::EXIT_INVALID_INPUT,
            _ => crate::basics::diag::EXIT_INFRA,
        }
    }
}

/// Options of a flight beyond the case itself.
#[derive(Debug, Clone, Default)]
pub struct FlightOptions {
    pub outcome: OutcomeParams,
}

impl FlightOptions {
    /// The options of the campaign's flights: its fall rule (`assessment.fall`) decides falls.
    pub fn for_campaign(campaign: &crate::campaign::Campaign) -> FlightOptions {
        FlightOptions {
            outcome: OutcomeParams::with_fall(&campaign.assessment.fall),
        }
    }
}

/// Gravity at the site: the override, else the normal gravity formula (GRS80 with the
/// free-air correction).
pub fn site_gravity(site: &crate::case::Site) -> f64 {
    if let Some(g) = site.gravity_mps2 {
        return g;
    }
    let phi = site.lat_deg.to_radians();
    let s2 = math::sin(phi).powi(2);
    let s22 = math::sin(2.0 * phi).powi(2);
    9.780327 * (1.0 + 0.0053024 * s2 - 0.0000058 * s22) - 3.086e-6 * site.alt_m
}

fn validate(case: &Case) -> Result<(), FlightError> {
    let bad = |m: String| FlightError::InvalidCase {
        case: case.id.clone(),
        message: m,
    };
    if case.frame.motor_count() == 0 || case.frame.motor_count() > MAX_MOTORS {
        return Err(bad(format!(
            "frame `{}` has {} motors, expected 1..={MAX_MOTORS}",
            case.frame.name,
            case.frame.motor_count()
        )));
    }
    if case.faults.len() > 32 {
        return Err(bad("more than 32 faults in one case".into()));
    }
    for (i, s) in case.sequence.iter().enumerate() {
        if let crate::case::Step::Inject { fault } | crate::case::Step::Clear { fault } = s
            && *fault >= case.faults.len()
        {
            return Err(bad(format!(
                "step {i} names fault {fault}, but the case has {} fault(s)",
                case.faults.len()
            )));
        }
    }
    if !(case.max_time_s > 0.0 && case.max_time_s.is_finite()) {
        return Err(bad(format!(
            "max_time_s must be a positive number, got {}",
            case.max_time_s
        )));
    }
    if case.mode == crate::case::Mode::Sil {
        crate::case::check_builtin_params(&case.params).map_err(bad)?;
    }
    let r = &case.rates;
    for (name, v) in [
        ("physics_hz", r.physics_hz),
        ("rate_loop_hz", r.rate_loop_hz),
        ("attitude_loop_hz", r.attitude_loop_hz),
        ("position_loop_hz", r.position_loop_hz),
        ("trace_hz", r.trace_hz),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(bad(format!("rates.{name} must be positive, got {v}")));
        }
    }
    Ok(())
}

/// Per fault slot: when it became active, whether it is active.
#[derive(Debug, Clone, Copy, Default)]
struct SlotState {
    active: bool,
    onset_t: Option<f64>,
    cleared: bool,
}

struct Loop<'a, P: Plant, A: Pilot> {
    case: &'a Case,
    plant: &'a mut P,
    pilot: &'a mut A,
    mission: MissionExecutor,
    acc: OutcomeAccumulator,
    sinks: &'a mut dyn TraceSink,
    slots: Vec<SlotState>,
    prev: Option<ApStatus>,
    t_s: f64,
}

impl<P: Plant, A: Pilot> Loop<'_, P, A> {
    fn emit(&mut self, kind: EventKind) {
        let ev = TraceEvent {
            t_s: self.t_s,
            kind,
        };
        self.acc.event(&ev);
        self.sinks.event(&ev);
    }

    fn inject(&mut self, slot: usize) {
        let Some(f) = self.case.faults.get(slot) else {
            return;
        };
        if !self.pilot.inject_internal(slot, f) {
            for k in &f.effects {
                self.plant.inject(slot, k);
            }
        }
        let st = &mut self.slots[slot];
        st.active = true;
        st.cleared = false;
        st.onset_t = Some(self.t_s);
        let kind = f.effects.first().map_or("none", |k| k.name());
        self.emit(EventKind::FaultInjected { slot, kind });
    }

    fn clear(&mut self, slot: usize) {
        if slot >= self.slots.len() || !self.slots[slot].active {
            return;
        }
        if !self.pilot.clear_internal(slot) {
            self.plant.clear(slot);
        }
        self.slots[slot].active = false;
        self.slots[slot].cleared = true;
        self.emit(EventKind::FaultCleared { slot });
    }

    /// Time triggers: onsets at a time, clears at a time or after a duration, and
    /// duration-limited dropouts / link losses.
    fn timed_faults(&mut self) {
        let t = self.t_s;
        for slot in 0..self.case.faults.len() {
            let f = &self.case.faults[slot];
            let st = self.slots[slot];
            if !st.active && st.onset_t.is_none() {
                if let Trigger::AtTime { t_s } = f.onset
                    && t + 1e-9 >= t_s
                {
                    self.inject(slot);
                }
                continue;
            }
            if !st.active {
                continue;
            }
            let onset = st.onset_t.unwrap_or(t);
            let mut due = match f.clear {
                Trigger::AtTime { t_s } => t + 1e-9 >= t_s,
                Trigger::AfterDuration { duration_s } => t - onset + 1e-9 >= duration_s,
                Trigger::AtStep | Trigger::Never => false,
            };
            if f.effects
                .iter()
                .filter_map(FaultKind::own_duration_s)
                .any(|d| t - onset + 1e-9 >= d)
            {
                due = true;
            }
            if due {
                self.clear(slot);
            }
        }
    }

    fn link_ok(&self) -> bool {
        !self.case.faults.iter().zip(&self.slots).any(|(f, s)| {
            s.active
                && f.effects
                    .iter()
                    .any(|k| matches!(k, FaultKind::LinkLoss { .. }))
        })
    }

    fn fault_mask(&self) -> u32 {
        self.slots
            .iter()
            .enumerate()
            .fold(0, |m, (i, s)| if s.active { m | (1 << i) } else { m })
    }

    /// Events from autopilot status changes.
    fn status_events(&mut self, st: &ApStatus) {
        let Some(prev) = self.prev else {
            self.prev = Some(*st);
            return;
        };
        if st.armed && !prev.armed {
            self.emit(EventKind::Armed);
        }
        if !st.armed && prev.armed {
            self.emit(EventKind::Disarmed);
        }
        if st.failsafe != prev.failsafe
            && let Some(f) = st.failsafe
        {
            self.emit(EventKind::Failsafe { kind: f.name() });
        }
        if prev.landed && !st.landed && st.armed {
            self.emit(EventKind::Takeoff);
        }
        if !prev.landed && st.landed {
            self.emit(EventKind::Landed);
        }
        // Flags rarely change: compare the whole set before looking at each sensor. A
        // detection is a sensor's first flag or first failed check (GPS receiver checks
        // record one without flagging).
        if st.sensors != prev.sensors {
            for s in Sensor::ALL {
                if st.sensors.first_flag_us(s).is_some() && prev.sensors.first_flag_us(s).is_none()
                {
                    let reason = match st.sensors.reason(s) {
                        Some(r) => flag_reason_name(r),
                        None => "unknown",
                    };
                    self.emit(EventKind::FaultDetected {
                        sensor: s.name(),
                        reason,
                    });
                }
            }
        }
        self.prev = Some(*st);
    }

    fn row(&mut self, tr: &TruthState, st: &ApStatus) {
        let (r, p, y) = math::euler_angles(&tr.att);
        let (er, ep, ey) = math::euler_angles(&st.estimate.att);
        let v3 = |v: &Vector3<f64>| [v.x, v.y, v.z];
        let sp = st.pos_sp_ned_m.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z]);
        let sv = self.plant.last_sensor_values();
        let row = TraceRow {
            t_s: tr.t_s,
            pos_ned_m: v3(&tr.pos_ned_m),
            vel_ned_mps: v3(&tr.vel_ned_mps),
            euler_rad: [r, p, y],
            rates_radps: v3(&tr.rates_radps),
            est_pos_ned_m: v3(&st.estimate.pos_ned_m),
            est_vel_ned_mps: v3(&st.estimate.vel_ned_mps),
            est_euler_rad: [er, ep, ey],
            sp_pos_ned_m: sp,
            motor_cmd: tr.motor_cmd,
            rotor_speed_radps: tr.rotor_speed_radps,
            motor_count: tr.motor_count,
            battery_v: tr.battery_v,
            battery_soc: tr.battery_soc,
            mass_kg: tr.mass_kg,
            on_ground: tr.on_ground,
            fault_mask: self.fault_mask(),
            mode: st.mode.code(),
            failsafe: st.failsafe.map_or(0, |f| f.code()),
            sensor_accel_mps2: sv.accel_mps2,
            sensor_gyro_radps: sv.gyro_radps,
            sensor_mag_gauss: sv.mag_gauss,
        };
        self.acc.row(&row);
        self.sinks.row(&row);
    }
}

fn flag_reason_name(r: crate::autopilot::estimator::FlagReason) -> &'static str {
    use crate::autopilot::estimator::FlagReason::*;
    match r {
        Dropout => "dropout",
        Frozen => "frozen",
        Noisy => "noisy",
        Inconsistent => "inconsistent",
        ReceiverChecks => "receiver_checks",
    }
}

/// Flies `case` in SIL on the product simulator with the built-in autopilot, streaming the
/// trace to `sinks`.
pub fn fly(case: &Case, sinks: &mut dyn TraceSink) -> Result<FlightOutcome, FlightError> {
    fly_with(case, &FlightOptions::default(), sinks)
}

/// [`fly`] with options.
pub fn fly_with(
    case: &Case,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
) -> Result<FlightOutcome, FlightError> {
    validate(case)?;
    let mut sim = crate::sim::Simulator::new(&case.frame, &case.site, &case.rates, case.seed)
        .map_err(|e| FlightError::InvalidCase {
            case: case.id.clone(),
            message: e.to_string(),
        })?;
    fly_on(case, &mut sim, opts, sinks)
}

/// Magnetic declination at the site (rad, east positive), from the geomagnetic model — what
/// an autopilot looks up from its GPS position.
pub fn site_declination_rad(site: &crate::case::Site) -> f64 {
    let m = crate::sim::geomagnetic_field_ned_gauss(site.lat_deg, site.lon_deg, site.alt_m);
    math::atan2(m.y, m.x)
}

/// Flies `case` on `plant` with the built-in autopilot, streaming the trace to `sinks`.
pub fn fly_on<P: Plant>(
    case: &Case,
    plant: &mut P,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
) -> Result<FlightOutcome, FlightError> {
    validate(case)?;
    let mut pilot = BuiltinPilot::for_case(case);
    fly_with_pilot(case, plant, &mut pilot, opts, sinks)
}

/// Flies `case` on `plant` with the autopilot `pilot` (built-in or remote), streaming the
/// trace to `sinks`.
pub fn fly_with_pilot<P: Plant, A: Pilot>(
    case: &Case,
    plant: &mut P,
    pilot: &mut A,
    opts: &FlightOptions,
    sinks: &mut dyn TraceSink,
) -> Result<FlightOutcome, FlightError> {
    validate(case)?;
    let faulted: Vec<&'static str> = case
        .faults
        .iter()
        .flat_map(|f| {
            f.effects
                .iter()
                .filter_map(|k| k.sensor().map(|s| s.name()))
        })
        .collect();
    let acc = OutcomeAccumulator::new(case.frame.mass_kg, opts.outcome.clone(), faulted);
    let dt = pilot.period_s(plant.dt_s());
    let trace_every = ((1.0 / case.rates.trace_hz) / dt).round().max(1.0) as u64;
    let battery_every = (0.1 / dt).round().max(1.0) as u64;
    let mut lp = Loop {
        case,
        plant,
        pilot,
        mission: MissionExecutor::new(case.sequence.to_vec()),
        acc,
        sinks,
        slots: vec![SlotState::default(); case.faults.len()],
        prev: None,
        t_s: 0.0,
    };
    let mut actions = Actions::default();
    let mut notes: Vec<PilotNote> = Vec::new();
    let mut step: u64 = 0;
    let mut rest_since: Option<f64> = None;
    // The step in progress when the fall was first seen (it and the later ones were not
    // flown as written).
    let mut fall_step: Option<usize> = None;
    let mut prev_ground = true;
    // The previous step's velocity: its norm is the impact speed (taken only at an impact).
    let mut prev_vel = Vector3::zeros();
    let mut airborne = false;
    let rig_error = |t_s: f64, message: String| FlightError::Rig { t_s, message };
    let mut timed_out: Vec<(usize, f64)> = Vec::new();
    let mut refused: Vec<(usize, f64, &'static str, String)> = Vec::new();
    let end_reason;
    loop {
        lp.t_s = lp.plant.time_us() as f64 * 1e-6;
        notes.clear();
        lp.pilot
            .poll(lp.t_s, &mut notes)
            .map_err(|m| rig_error(lp.t_s, m))?;
        for n in notes.drain(..) {
            match n {
                PilotNote::Rejected { command, reason } => {
                    lp.emit(EventKind::CommandRejected { command, reason })
                }
                PilotNote::Event(kind) => lp.emit(kind),
                PilotNote::InjectOnSimulator { slot } => {
                    if lp.slots.get(slot).is_some_and(|s| s.active) {
                        for k in &case.faults[slot].effects {
                            lp.plant.inject(slot, k);
                        }
                    }
                }
            }
        }
        lp.timed_faults();
        // Upper controller.
        let st = lp.pilot.status();
        actions.clear();
        let link = lp.link_ok();
        lp.mission
            .tick(lp.t_s, &st, link, &mut *lp.pilot, &mut actions);
        let mut seq_end = false;
        for a in actions.iter() {
            match a {
                MissionAction::Inject(s) => lp.inject(s),
                MissionAction::Clear(s) => lp.clear(s),
                MissionAction::StepStarted(i) => {
                    let name = crate::mission::step_name(&case.sequence[i]);
                    lp.emit(EventKind::StepStarted {
                        index: i,
                        step: name,
                    });
                }
                MissionAction::Rejected(c, e) => lp.emit(EventKind::CommandRejected {
                    command: c,
                    reason: e.to_string(),
                }),
                MissionAction::TimedOut(i) => timed_out.push((i, lp.t_s)),
                MissionAction::Refused(i, c, e) => refused.push((i, lp.t_s, c, e.to_string())),
                MissionAction::SequenceEnd => seq_end = true,
            }
        }
        // Lower controller.
        let cmd = lp
            .pilot
            .control(lp.plant, step.is_multiple_of(battery_every));
        let st = lp.pilot.status();
        lp.status_events(&st);
        if seq_end {
            lp.emit(EventKind::SequenceEnd);
            end_reason = "sequence_end";
            break;
        }
        lp.pilot
            .actuate(lp.plant, &cmd)
            .map_err(|m| rig_error(lp.t_s, m))?;
        step += 1;
        // The motion truth at every step; the whole truth only for a trace row.
        let tr = lp.plant.motion_truth();
        lp.t_s = tr.t_s;
        let landing = lp.mission.landing() || matches!(st.mode, ApMode::Land | ApMode::Descend);
        lp.acc.set_command(lp.mission.commanded());
        let fell = lp.acc.tick(&tr, lp.mission.position_setpoint(), landing);
        if let Some(row) = lp.acc.take_recorded_row() {
            lp.sinks.assessment_row(&row);
        }
        if let Some(rule) = fell {
            lp.emit(EventKind::FallDetected { rule });
        }
        if -tr.pos_ned_m.z > opts.outcome.airborne_alt_m {
            airborne = true;
        }
        if tr.on_ground && !prev_ground && airborne {
            lp.emit(EventKind::GroundImpact {
                speed_mps: prev_vel.norm(),
            });
        }
        prev_ground = tr.on_ground;
        prev_vel = tr.vel_ned_mps;
        if step.is_multiple_of(trace_every) {
            let full = lp.plant.truth();
            lp.row(&full, &st);
        }
        if let Some((_, tf)) = lp.acc.fall() {
            fall_step.get_or_insert(lp.mission.step_index());
            let still = tr.on_ground && tr.vel_ned_mps.norm() < 0.1 && tr.rates_radps.norm() < 0.2;
            if still {
                let since = *rest_since.get_or_insert(tr.t_s);
                if tr.t_s - since >= 0.5 {
                    end_reason = "at_rest_after_fall";
                    break;
                }
            } else {
                rest_since = None;
            }
            if tr.t_s - tf >= 10.0 {
                end_reason = "fall_timeout";
                break;
            }
        }
        if tr.t_s + 1e-9 >= case.max_time_s {
            end_reason = "max_time";
            break;
        }
    }
    lp.emit(EventKind::FlightEnd { reason: end_reason });
    lp.sinks.finish()?;
    let mut effects = lp.plant.effect_checks();
    effects.extend(lp.pilot.internal_effects());
    let end = lp.plant.truth();
    let airborne_at_end = (!end.on_ground && -end.pos_ned_m.z > opts.outcome.airborne_alt_m)
        .then_some(-end.pos_ned_m.z);
    // A link loss still active at the end was never cleared: lost for the rest of the flight.
    let link_lost_since = case
        .faults
        .iter()
        .zip(&lp.slots)
        .filter(|(f, s)| {
            s.active
                && f.effects
                    .iter()
                    .any(|k| matches!(k, FaultKind::LinkLoss { .. }))
        })
        .filter_map(|(_, s)| s.onset_t)
        .reduce(f64::min);
    let flown = MissionFlown {
        steps_completed: lp.mission.step_index(),
        done: lp.mission.is_done(),
        timed_out,
        refused,
        end_reason,
        end_t_s: end.t_s,
        max_time_s: case.max_time_s,
        airborne_at_end,
        link_lost_since,
        fall: lp.acc.fall().map(|(_, t)| (t, fall_step.unwrap_or(0))),
    };
    let mut outcome = lp.acc.finish(&case.id, case.seed, end_reason, effects);
    outcome.mission = Some(mission_completion(
        &case.sequence,
        &flown,
        &outcome.failsafes,
    ));
    Ok(outcome)
}

/// What the flight loop saw of the mission, for [`mission_completion`].
struct MissionFlown {
    steps_completed: usize,
    done: bool,
    /// (step index, time) of every `wait_until` that timed out.
    timed_out: Vec<(usize, f64)>,
    /// (step index, time, command, reason) of every step whose command the autopilot refused.
    refused: Vec<(usize, f64, &'static str, String)>,
    end_reason: &'static str,
    end_t_s: f64,
    max_time_s: f64,
    /// Altitude (m) when the flight ended airborne.
    airborne_at_end: Option<f64>,
    /// Onset (s) of a link loss that was still active when the flight ended.
    link_lost_since: Option<f64>,
    /// When the vehicle fell, if it did, and the step then in progress.
    fall: Option<(f64, usize)>,
}

/// How the flight fell short of its sequence: a `wait_until` that timed out, a `land` never
/// completed, a flight ended by `max_time_s` (airborne or not) or by a fall before the
/// sequence completed, a fall while the sequence still ran (its last steps then "completed"
/// on the ground), a link lost for good without the autopilot taking a failsafe.
fn mission_completion(
    steps: &[crate::case::Step],
    f: &MissionFlown,
    failsafes: &[(String, f64)],
) -> MissionCompletion {
    use crate::case::Step;
    let n = steps.len();
    let name = |i: usize| steps.get(i).map_or("end", crate::mission::step_name);
    let mut problems = Vec::new();
    for &(i, t) in &f.timed_out {
        if let Some(Step::WaitUntil {
            condition,
            timeout_s,
        }) = steps.get(i)
        {
            problems.push(MissionProblem {
                t_s: t,
                step: Some(i),
                kind: "wait_until_timeout".into(),
                detail: format!(
                    "step {} of {n} (wait_until {}) timed out after {timeout_s} s",
                    i + 1,
                    crate::mission::condition_text(condition)
                ),
            });
        }
    }
    for (i, t, command, reason) in &f.refused {
        problems.push(MissionProblem {
            t_s: *t,
            step: Some(*i),
            kind: "command_refused".into(),
            detail: format!(
                "step {} of {n} ({command}) was refused by the autopilot at {t:.2} s: {reason}",
                i + 1
            ),
        });
    }
    if !f.done {
        let i = f.steps_completed;
        let at = format!("step {} of {n} ({})", i + 1, name(i));
        let (kind, detail) = if f.end_reason != "max_time" {
            (
                "ended_by_fall",
                format!("the flight ended by a fall ({}) at {at}", f.end_reason),
            )
        } else if matches!(steps.get(i), Some(Step::Land)) {
            (
                "land_not_completed",
                match f.airborne_at_end {
                    Some(alt) => format!(
                        "{at} never completed: still airborne at {alt:.1} m when max_time_s {} s ended the flight",
                        f.max_time_s
                    ),
                    None => format!(
                        "{at} never completed: not landed and disarmed when max_time_s {} s ended the flight",
                        f.max_time_s
                    ),
                },
            )
        } else if let Some(alt) = f.airborne_at_end {
            (
                "max_time_airborne",
                format!(
                    "max_time_s {} s ended the flight while airborne at {alt:.1} m, at {at}",
                    f.max_time_s
                ),
            )
        } else {
            (
                "sequence_incomplete",
                format!(
                    "max_time_s {} s ended the flight on the ground at {at}",
                    f.max_time_s
                ),
            )
        };
        problems.push(MissionProblem {
            t_s: f.end_t_s,
            step: (i < n).then_some(i),
            kind: kind.into(),
            detail,
        });
    }
    // A fall that did not end the flight before the sequence did (the sequence's last wait
    // ran out on the ground, or max_time_s came first): the steps were not flown as written.
    if let Some((t, i)) = f.fall
        && (f.done || f.end_reason == "max_time")
    {
        problems.push(MissionProblem {
            t_s: t,
            step: (i < n).then_some(i),
            kind: "fell_during_sequence".into(),
            detail: format!(
                "the vehicle fell at {t:.2} s, at step {} of {n} ({}), before the sequence's end ({:.2} s): the rest of it was not flown as written",
                i + 1,
                name(i),
                f.end_t_s
            ),
        });
    }
    if let Some(t0) = f.link_lost_since
        && f.airborne_at_end.is_some()
        && !failsafes.iter().any(|(_, t)| *t >= t0)
    {
        problems.push(MissionProblem {
            t_s: t0,
            step: None,
            kind: "link_lost_no_failsafe".into(),
            detail: format!(
                "the link was lost at {t0:.2} s for the rest of the flight and the autopilot took no failsafe: still airborne at the end"
            ),
        });
    }
    problems.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    // A `wait_until` that timed out let the sequence move on, but it did not complete as
    // written: it does not count as completed.
    // Nor do the step in progress at a fall and the ones after it.
    let reached = f.steps_completed.min(n).min(f.fall.map_or(n, |(_, i)| i));
    // Nor a step whose command the autopilot refused.
    let mut short: Vec<usize> = f.timed_out.iter().map(|(i, _)| *i).collect();
    short.extend(f.refused.iter().map(|r| r.0));
    short.sort_unstable();
    short.dedup();
    let timed_out = short.iter().filter(|i| **i < reached).count();
    MissionCompletion {
        steps: n,
        steps_completed: reached - timed_out,
        problems,
    }
}

#[cfg(test)]
mod tests {
    use super::testplant::TestPlant;
    use super::*;
    use crate::autopilot::mixer::test_frames;
    use crate::case::{CaseFault, Step};
    use crate::fault::NoiseModel;
    use crate::trace::MemorySink;

    fn case(frame: crate::frame::Frame, seq: Vec<Step>, faults: Vec<CaseFault>, t: f64) -> Case {
        let mut b = Case::builder("T", frame)
            .sequence(seq)
            .seed(7)
            .max_time_s(t);
        for f in faults {
            b = b.fault(f);
        }
        b.build()
    }

    fn fault(kind: FaultKind) -> CaseFault {
        CaseFault::of_kind(kind)
    }

    fn paper(inject_s: f64, end_s: f64, k: FaultKind, frame: crate::frame::Frame) -> Case {
        case(
            frame,
            vec![
                Step::Arm,
                Step::Wait { s: 1.0 },
                Step::Takeoff { alt_m: 1.0 },
                Step::Wait { s: inject_s - 1.0 },
                Step::Inject { fault: 0 },
                Step::Wait {
                    s: end_s - inject_s,
                },
            ],
            vec![fault(k)],
            end_s + 1.0,
        )
    }

    fn fly_test(c: &Case, sink: &mut MemorySink) -> FlightOutcome {
        let mut p = TestPlant::new(&c.frame, c.seed);
        fly_on(c, &mut p, &FlightOptions::default(), sink).unwrap()
    }

    #[test]
    fn the_test_plant_hovers_at_two_metres() {
        let c = case(
            test_frames::f450(),
            vec![
                Step::Arm,
                Step::Wait { s: 1.0 },
                Step::Takeoff { alt_m: 2.0 },
                Step::Wait { s: 15.0 },
            ],
            vec![],
            30.0,
        );
        let mut sink = MemorySink::default();
        let o = fly_test(&c, &mut sink);
        assert!(!o.is_fall);
        let mut max_err: f64 = 0.0;
        for r in sink.rows.iter().filter(|r| r.t_s > 8.0) {
            let e = ((r.pos_ned_m[0]).powi(2)
                + r.pos_ned_m[1].powi(2)
                + (r.pos_ned_m[2] + 2.0).powi(2))
            .sqrt();
            max_err = max_err.max(e);
        }
        let mut ax = [0.0f64; 6];
        for r in sink.rows.iter().filter(|r| r.t_s > 8.0) {
            for k in 0..3 {
                ax[k] = ax[k].max((r.pos_ned_m[k] - [0.0, 0.0, -2.0][k]).abs());
                ax[k + 3] = ax[k + 3].max((r.pos_ned_m[k] - r.est_pos_ned_m[k]).abs());
            }
        }
        for r in sink.rows.iter().step_by(25) {
            eprintln!(
                "{:.2} pos {:.3?} est {:.3?} eul {:.3?}",
                r.t_s, r.pos_ned_m, r.est_pos_ned_m, r.euler_rad
            );
        }
        eprintln!(
            "hover max error {max_err:.3} m; axes/est {ax:.3?} events {:?}",
            sink.events
                .iter()
                .map(|e| (e.t_s, e.kind.detail()))
                .collect::<Vec<_>>()
        );
        assert!(max_err < 0.1, "max error {max_err}");
    }

    #[test]
    fn motor_two_at_80_percent_holds_and_at_40_falls_on_the_test_plant() {
        for (e, falls) in [(0.8, false), (0.4, true)] {
            let c = paper(
                8.0,
                20.0,
                FaultKind::MotorEfficiency {
                    efficiency: vec![1.0, e],
                },
                test_frames::f450(),
            );
            let mut sink = MemorySink::default();
            let o = fly_test(&c, &mut sink);
            assert_eq!(
                o.is_fall, falls,
                "efficiency {e}: {:?} {:?}",
                o.fall_rule, o.detections
            );
        }
    }

    #[test]
    fn rt001_accel_noise_does_not_fall_on_the_test_plant() {
        let c = paper(
            8.0,
            30.0,
            FaultKind::AccelNoise {
                noise: NoiseModel::Gaussian {
                    mean: [0.0; 3],
                    variance: [50.0, 0.0, 0.0],
                },
            },
            test_frames::fs_x200(),
        );
        let mut sink = MemorySink::default();
        let o = fly_test(&c, &mut sink);
        eprintln!(
            "rt001 {:?} {:?} {:?}",
            o.status_after_fault, o.post_fault, o.detections
        );
        assert!(!o.is_fall);
    }

    #[test]
    fn same_seed_gives_the_same_trace() {
        let c = paper(
            3.0,
            6.0,
            FaultKind::AccelBias {
                bias_mps2: [4.0, 0.0, 0.0],
            },
            test_frames::fs_x200(),
        );
        let mut a = MemorySink::default();
        let mut b = MemorySink::default();
        fly_test(&c, &mut a);
        fly_test(&c, &mut b);
        assert_eq!(a.rows.len(), b.rows.len());
        assert!(
            a.rows
                .iter()
                .zip(&b.rows)
                .all(|(x, y)| x.t_s.to_bits() == y.t_s.to_bits()
                    && x.pos_ned_m.map(f64::to_bits) == y.pos_ned_m.map(f64::to_bits))
        );
    }
}

#[cfg(test)]
mod campaign_on_test_plant {
    use super::testplant::TestPlant;
    use super::*;
    use crate::trace::NullSink;

    #[test]
    #[ignore = "exploration: prints outcomes of the shipped campaigns on the test plant"]
    fn print_campaign_outcomes() {
        for file in [
            "campaigns/paper-rt.yaml",
            "campaigns/rflysimsafe-dataset.yaml",
        ] {
            let c = crate::campaign::load(std::path::Path::new(file)).unwrap();
            for case in &c.cases {
                let mut p = TestPlant::new(&case.frame, case.seed);
                let o = fly_on(case, &mut p, &FlightOptions::default(), &mut NullSink).unwrap();
                eprintln!(
                    "{} fall={} rule={:?} t={:?} since={:?} vel={} status={:?} det={:?} fs={:?} post={:?}",
                    case.id,
                    o.is_fall,
                    o.fall_rule,
                    o.fall_time_s,
                    o.fall_time_since_injection_s,
                    o.fall_vel_mps,
                    o.status_after_fault,
                    o.detections
                        .iter()
                        .map(|d| (d.sensor.as_str(), d.reason.as_str(), d.t_s))
                        .collect::<Vec<_>>(),
                    o.failsafes,
                    o.post_fault
                );
            }
        }
    }
}
