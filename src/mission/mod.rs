//! The mission executor (upper controller): runs a case's [`Step`] sequence against the
//! autopilot, the way RflySim's `AutoMavCtrl` loop runs a control sequence.
//!
//! Semantics (kept identical to the legacy RflySim commands so converted sequences run
//! unchanged):
//! * `Arm` completes when the autopilot accepts it (retried while the estimator is not
//!   ready, for at most 2 s); `Disarm`, `Takeoff`, `Goto`, `Velocity` complete in the tick
//!   they are sent (like every non-wait legacy command, whatever the acknowledgement;
//!   a refusal is reported as an event). `Goto` while disarmed arms first (legacy `2,3`).
//! * `Wait{s}` completes on the first tick at which `s` seconds have elapsed since it started.
//! * `WaitUntil` completes when its condition holds, or at its time-out.
//! * `Inject`/`Clear` hand the fault slot to the flight loop (the simulator acts on it).
//! * `Land` completes when the autopilot reports landed or disarmed.
//! * While a `link_loss` fault is active no command reaches the autopilot: command steps wait
//!   for the link; waits, injections and clears go on.
//!
//! Conditions are evaluated on what the autopilot reports (its estimate), as a ground
//! station would, never on ground truth.

pub mod reference;

use crate::autopilot::{ApCommand, ApReject, ApStatus};
use crate::case::{Condition, Step};
use nalgebra::Vector3;

/// The mission's command at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Commanded {
    /// Nothing commanded (before the first setpoint, after a disarm).
    #[default]
    Nothing,
    /// Go to and hold this NED position (m).
    Position(Vector3<f64>),
    /// Fly this NED velocity (m/s).
    Velocity(Vector3<f64>),
    /// Land where the vehicle is.
    Land,
}

/// What the executor asks the flight loop to do in a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MissionAction {
    /// Inject the case's fault `slot`.
    Inject(usize),
    /// Clear the case's fault `slot`.
    Clear(usize),
    /// A step started.
    StepStarted(usize),
    /// The autopilot refused a command.
    Rejected(&'static str, ApReject),
    /// A `WaitUntil` ran out of time.
    TimedOut(usize),
    /// The autopilot refused the command of step `.0` (arm after its retries, disarm,
    /// takeoff, goto, velocity): the sequence goes on, as RflySim's does, but the step did not
    /// complete as written.
    Refused(usize, &'static str, ApReject),
    /// The sequence is complete.
    SequenceEnd,
}

/// Anything that accepts autopilot commands (the built-in autopilot, or a HIL link).
pub trait CommandTarget {
    fn send(&mut self, c: ApCommand) -> Result<(), ApReject>;

    /// How long (simulated s) an `arm` step keeps asking an autopilot that is not ready yet
    /// before the refusal is recorded and the sequence goes on.
    fn arm_wait_s(&self) -> f64 {
        2.0
    }
}

impl CommandTarget for crate::autopilot::Autopilot {
    fn send(&mut self, c: ApCommand) -> Result<(), ApReject> {
        self.command(c)
    }
}

/// Short name of a step (for events).
pub fn step_name(s: &Step) -> &'static str {
    match s {
        Step::Arm => "arm",
        Step::Disarm => "disarm",
        Step::Takeoff { .. } => "takeoff",
        Step::Goto { .. } => "goto",
        Step::Velocity { .. } => "velocity",
        Step::Wait { .. } => "wait",
        Step::WaitUntil { .. } => "wait_until",
        Step::Inject { .. } => "inject",
        Step::Clear { .. } => "clear",
        Step::Land => "land",
    }
}

/// A condition in words, with its numbers (`altitude above 10 m`).
pub fn condition_text(c: &Condition) -> String {
    match c {
        Condition::AltitudeAbove { alt_m } => format!("altitude above {alt_m} m"),
        Condition::AltitudeBelow { alt_m } => format!("altitude below {alt_m} m"),
        Condition::AtSetpoint { tolerance_m } => format!("within {tolerance_m} m of the setpoint"),
        Condition::SpeedBelow { speed_mps } => format!("speed below {speed_mps} m/s"),
        Condition::Landed => "landed".into(),
        Condition::TimeAtLeast { t_s } => format!("time at least {t_s} s"),
    }
}

fn command_name(c: &ApCommand) -> &'static str {
    match c {
        ApCommand::Arm => "arm",
        ApCommand::Disarm { .. } => "disarm",
        ApCommand::Takeoff { .. } => "takeoff",
        ApCommand::Land => "land",
        ApCommand::Hold => "hold",
        ApCommand::SetpointPosition { .. } => "setpoint_position",
        ApCommand::SetpointVelocity { .. } => "setpoint_velocity",
    }
}

/// Runs one sequence.
#[derive(Debug, Clone)]
pub struct MissionExecutor {
    steps: Vec<Step>,
    idx: usize,
    started_t: Option<f64>,
    done: bool,
    commanded: Commanded,
    landing: bool,
}

/// Most actions one tick can produce (steps that complete at once chain within a tick).
pub const MAX_ACTIONS_PER_TICK: usize = 32;

/// Fixed-capacity action list (no heap per tick).
#[derive(Debug, Clone, Copy)]
pub struct Actions {
    buf: [Option<MissionAction>; MAX_ACTIONS_PER_TICK],
    len: usize,
}

impl Default for Actions {
    fn default() -> Self {
        Actions {
            buf: [None; MAX_ACTIONS_PER_TICK],
            len: 0,
        }
    }
}

impl Actions {
    fn push(&mut self, a: MissionAction) {
        if self.len < MAX_ACTIONS_PER_TICK {
            self.buf[self.len] = Some(a);
            self.len += 1;
        }
    }
    pub fn clear(&mut self) {
        self.len = 0;
    }
    pub fn iter(&self) -> impl Iterator<Item = MissionAction> + '_ {
        self.buf[..self.len].iter().flatten().copied()
    }
}

impl MissionExecutor {
    pub fn new(steps: Vec<Step>) -> MissionExecutor {
        MissionExecutor {
            steps,
            idx: 0,
            started_t: None,
            done: false,
            commanded: Commanded::Nothing,
            landing: false,
        }
    }

    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The mission's current position setpoint (NED, m), if it commands one.
    pub fn position_setpoint(&self) -> Option<Vector3<f64>> {
        match self.commanded {
            Commanded::Position(p) => Some(p),
            _ => None,
        }
    }

    /// What the mission commands now (the reference of the default profust indicators).
    pub fn commanded(&self) -> Commanded {
        self.commanded
    }

    /// A landing has been commanded.
    pub fn landing(&self) -> bool {
        self.landing
    }

    /// Index of the current step.
    pub fn step_index(&self) -> usize {
        self.idx
    }

    fn send(ap: &mut dyn CommandTarget, c: ApCommand, out: &mut Actions) -> Result<(), ApReject> {
        let r = ap.send(c);
        if let Err(e) = r {
            out.push(MissionAction::Rejected(command_name(&c), e));
        }
        r
    }

    /// Advances the sequence at time `t_s`. `link_ok` = false while a link-loss fault is
    /// active. Actions for the flight loop are appended to `out`.
    pub fn tick(
        &mut self,
        t_s: f64,
        st: &ApStatus,
        link_ok: bool,
        ap: &mut dyn CommandTarget,
        out: &mut Actions,
    ) {
        let mut budget = MAX_ACTIONS_PER_TICK / 2;
        while !self.done && budget > 0 {
            budget -= 1;
            let Some(step) = self.steps.get(self.idx).cloned() else {
                self.done = true;
                out.push(MissionAction::SequenceEnd);
                return;
            };
            let is_command = matches!(
                step,
                Step::Arm
                    | Step::Disarm
                    | Step::Takeoff { .. }
                    | Step::Goto { .. }
                    | Step::Velocity { .. }
                    | Step::Land
            );
            if is_command && !link_ok {
                return;
            }
            let first = self.started_t.is_none();
            let t0 = *self.started_t.get_or_insert(t_s);
            if first {
                out.push(MissionAction::StepStarted(self.idx));
            }
            let complete = match &step {
                Step::Arm => match ap.send(ApCommand::Arm) {
                    Ok(()) => true,
                    Err(e) => {
                        if t_s - t0 >= ap.arm_wait_s() {
                            out.push(MissionAction::Rejected("arm", e));
                            out.push(MissionAction::Refused(self.idx, "arm", e));
                            true
                        } else {
                            false
                        }
                    }
                },
                Step::Disarm => {
                    let r = Self::send(ap, ApCommand::Disarm { force: false }, out);
                    if let Err(e) = r {
                        // Still armed (e.g. in the air): the mission's command stays.
                        out.push(MissionAction::Refused(self.idx, "disarm", e));
                    } else {
                        self.commanded = Commanded::Nothing;
                    }
                    true
                }
                Step::Takeoff { alt_m } => {
                    match Self::send(ap, ApCommand::Takeoff { alt_m: *alt_m }, out) {
                        Ok(()) => {
                            let p = st.estimate.pos_ned_m;
                            self.commanded = Commanded::Position(Vector3::new(p.x, p.y, -alt_m));
                            self.landing = false;
                        }
                        Err(e) => out.push(MissionAction::Refused(self.idx, "takeoff", e)),
                    }
                    true
                }
                Step::Goto { ned_m } => {
                    if !st.armed {
                        let _ = Self::send(ap, ApCommand::Arm, out);
                    }
                    let c = ApCommand::SetpointPosition {
                        ned_m: *ned_m,
                        yaw_rad: f64::NAN,
                    };
                    if let Err(e) = Self::send(ap, c, out) {
                        out.push(MissionAction::Refused(self.idx, "goto", e));
                    }
                    self.commanded = Commanded::Position(Vector3::from(*ned_m));
                    self.landing = false;
                    true
                }
                Step::Velocity { ned_mps } => {
                    let c = ApCommand::SetpointVelocity { ned_mps: *ned_mps };
                    if let Err(e) = Self::send(ap, c, out) {
                        out.push(MissionAction::Refused(self.idx, "velocity", e));
                    }
                    self.commanded = Commanded::Velocity(Vector3::from(*ned_mps));
                    self.landing = false;
                    true
                }
                Step::Wait { s } => t_s - t0 >= *s - 1e-9,
                Step::WaitUntil {
                    condition,
                    timeout_s,
                } => {
                    if self.holds(condition, t_s, st) {
                        true
                    } else if t_s - t0 >= *timeout_s - 1e-9 {
                        out.push(MissionAction::TimedOut(self.idx));
                        true
                    } else {
                        false
                    }
                }
                Step::Inject { fault } => {
                    out.push(MissionAction::Inject(*fault));
                    true
                }
                Step::Clear { fault } => {
                    out.push(MissionAction::Clear(*fault));
                    true
                }
                Step::Land => {
                    if first {
                        let _ = Self::send(ap, ApCommand::Land, out);
                        self.commanded = Commanded::Land;
                        self.landing = true;
                    }
                    st.landed || !st.armed
                }
            };
            if !complete {
                return;
            }
            self.idx += 1;
            self.started_t = None;
        }
    }

    fn holds(&self, c: &Condition, t_s: f64, st: &ApStatus) -> bool {
        let e = &st.estimate;
        match c {
            Condition::AltitudeAbove { alt_m } => -e.pos_ned_m.z >= *alt_m,
            Condition::AltitudeBelow { alt_m } => -e.pos_ned_m.z <= *alt_m,
            Condition::AtSetpoint { tolerance_m } => self
                .position_setpoint()
                .is_some_and(|sp| (sp - e.pos_ned_m).norm() <= *tolerance_m),
            Condition::SpeedBelow { speed_mps } => e.vel_ned_mps.norm() < *speed_mps,
            Condition::Landed => st.landed || !st.armed,
            Condition::TimeAtLeast { t_s: t } => t_s >= *t - 1e-9,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::{ApMode, estimator::Estimate, estimator::SensorFlags};
    use nalgebra::UnitQuaternion;

    #[derive(Default)]
    struct Recorder {
        sent: Vec<ApCommand>,
        armed: bool,
    }

    impl CommandTarget for Recorder {
        fn send(&mut self, c: ApCommand) -> Result<(), ApReject> {
            self.sent.push(c);
            match c {
                ApCommand::Arm => self.armed = true,
                _ if !self.armed => return Err(ApReject::NotArmed),
                _ => {}
            }
            Ok(())
        }
    }

    fn status(armed: bool, alt: f64) -> ApStatus {
        ApStatus {
            armed,
            mode: ApMode::Idle,
            failsafe: None,
            landed: false,
            estimate: Estimate {
                att: UnitQuaternion::identity(),
                rates_radps: Vector3::zeros(),
                pos_ned_m: Vector3::new(0.0, 0.0, -alt),
                vel_ned_mps: Vector3::zeros(),
                horizontal_valid: true,
                eph_m: 0.5,
                valid: true,
            },
            sensors: SensorFlags::default(),
            pos_sp_ned_m: None,
            vel_sp_ned_mps: Vector3::zeros(),
        }
    }

    /// `2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,…;1,1,10`: arm, wait 5, goto, wait 15, inject,
    /// wait 10, end — the inject happens at 20 s and the sequence ends at 30 s.
    #[test]
    fn the_legacy_sequence_runs_with_its_timing() {
        let steps = vec![
            Step::Arm,
            Step::Wait { s: 5.0 },
            Step::Goto {
                ned_m: [0.0, 0.0, -15.0],
            },
            Step::Wait { s: 15.0 },
            Step::Inject { fault: 0 },
            Step::Wait { s: 10.0 },
        ];
        let mut ex = MissionExecutor::new(steps);
        let mut ap = Recorder::default();
        let mut inject_t = None;
        let mut end_t = None;
        let mut acts = Actions::default();
        for i in 0..40_000 {
            let t = i as f64 * 0.001;
            acts.clear();
            ex.tick(t, &status(ap.armed, 0.0), true, &mut ap, &mut acts);
            for a in acts.iter() {
                match a {
                    MissionAction::Inject(0) => inject_t = Some(t),
                    MissionAction::SequenceEnd => end_t = Some(t),
                    _ => {}
                }
            }
            if end_t.is_some() {
                break;
            }
        }
        assert!((inject_t.unwrap() - 20.0).abs() < 0.0015);
        assert!((end_t.unwrap() - 30.0).abs() < 0.0025);
        assert_eq!(ap.sent[0], ApCommand::Arm);
        assert!(
            matches!(ap.sent[1], ApCommand::SetpointPosition { ned_m, .. } if ned_m == [0.0, 0.0, -15.0])
        );
        assert_eq!(ex.position_setpoint(), Some(Vector3::new(0.0, 0.0, -15.0)));
    }

    #[test]
    fn commands_wait_for_the_link_but_waits_go_on() {
        let steps = vec![Step::Wait { s: 1.0 }, Step::Arm];
        let mut ex = MissionExecutor::new(steps);
        let mut ap = Recorder::default();
        let mut acts = Actions::default();
        for i in 0..3000 {
            let t = i as f64 * 0.001;
            ex.tick(t, &status(ap.armed, 0.0), t >= 2.0, &mut ap, &mut acts);
            if t < 2.0 {
                assert!(ap.sent.is_empty(), "sent at {t}");
            }
        }
        assert_eq!(ap.sent, vec![ApCommand::Arm]);
        assert!(ex.is_done());
    }

    /// An autopilot that is ready to arm only from `ready_t_s` on, and waits `wait_s` for it.
    struct SlowToArm {
        t_s: f64,
        ready_t_s: f64,
        wait_s: f64,
        armed: bool,
    }

    impl CommandTarget for SlowToArm {
        fn send(&mut self, c: ApCommand) -> Result<(), ApReject> {
            match c {
                ApCommand::Arm if self.t_s >= self.ready_t_s => self.armed = true,
                ApCommand::Arm => return Err(ApReject::NotReady),
                _ => {}
            }
            Ok(())
        }
        fn arm_wait_s(&self) -> f64 {
            self.wait_s
        }
    }

    /// Ticks `arm` then `wait 1` until done; `true` when the arm was refused and recorded.
    fn arm_refused(ready_t_s: f64, wait_s: f64) -> bool {
        let mut ex = MissionExecutor::new(vec![Step::Arm, Step::Wait { s: 1.0 }]);
        let mut ap = SlowToArm {
            t_s: 0.0,
            ready_t_s,
            wait_s,
            armed: false,
        };
        let mut acts = Actions::default();
        let mut refused = false;
        for i in 0..60_000 {
            ap.t_s = i as f64 * 0.001;
            acts.clear();
            ex.tick(ap.t_s, &status(ap.armed, 0.0), true, &mut ap, &mut acts);
            refused |= acts
                .iter()
                .any(|a| matches!(a, MissionAction::Rejected("arm", ApReject::NotReady)));
            if ex.is_done() {
                break;
            }
        }
        assert!(ex.is_done());
        refused
    }

    #[test]
    fn arm_waits_as_long_as_the_autopilot_asks_for_an_autopilot_not_yet_ready() {
        // The built-in autopilot's 2 s: ready at 5 s is too late, the refusal is recorded.
        assert!(arm_refused(5.0, 2.0));
        // A remote autopilot (PX4 starting on a loaded machine) is given longer.
        assert!(!arm_refused(5.0, 30.0));
        assert!(arm_refused(40.0, 30.0));
    }

    #[test]
    fn wait_until_times_out() {
        let steps = vec![Step::WaitUntil {
            condition: Condition::AltitudeAbove { alt_m: 10.0 },
            timeout_s: 0.5,
        }];
        let mut ex = MissionExecutor::new(steps);
        let mut ap = Recorder::default();
        let mut acts = Actions::default();
        let mut timed_out = false;
        for i in 0..1000 {
            acts.clear();
            ex.tick(
                i as f64 * 0.001,
                &status(false, 2.0),
                true,
                &mut ap,
                &mut acts,
            );
            timed_out |= acts.iter().any(|a| matches!(a, MissionAction::TimedOut(0)));
        }
        assert!(timed_out && ex.is_done());
    }
}
