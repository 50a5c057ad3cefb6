//! `rflysat run CAMPAIGN --twin`: every selected case flown twice, by the built-in autopilot
//! (SIL) and by PX4 SITL (HIL, started by rflysat), on the same vehicle model, faults and
//! seed; the pairs become the `twin` object of results.json ([`crate::results::twin`]).
//!
//! What gates: each case's result in `cases` is the flight the campaign asks for (its mode:
//! the built-in autopilot for a SIL case, PX4 for a HIL case); the other flight is evidence.
//! In twin mode the campaign's rigs are replaced by `--jobs` PX4 SITL instances rflysat starts
//! itself ([`TwinInstances`]), so a campaign needs no rig written in it.

use super::Failure;
use crate::campaign::{Autopilot, Campaign, Rig, Transport};
use crate::case::{Case, Condition, Mode, Step, Trigger};
use crate::hil::px4::{PX4_ENV, Px4Tree};
use crate::hil::px4_instances::{self, Px4Instance};
use crate::results::CaseResult;
use crate::results::twin::{TwinRow, TwinSummary};
use std::path::{Path, PathBuf};

/// Simulated time PX4 SITL needs after its start before it accepts an arm (its estimator must
/// have converged). The shipped PX4 campaigns wait this long before their first command
/// (`campaigns/paper-rt-px4.yaml`); PX4 refuses earlier arms ("Preflight Fail").
pub const PX4_ARM_LEAD_S: f64 = 8.0;

/// Where the twin's flights of the other autopilot journal (`OUT/twin/`), apart from the
/// case results' journal.
pub const TWIN_DIR: &str = "twin";

/// The PX4 SITL instances a twin run holds, claimed from the one allocator of PX4 instances
/// ([`crate::hil::px4_instances`]: a lock file per instance, free ones taken from the highest
/// number down), so two rflysat processes (or a run and the PX4 tests) never start PX4 as the
/// same instance. The run's rig pool takes them over ([`TwinInstances::into_claims`]).
pub struct TwinInstances {
    claims: Vec<Px4Instance>,
}

impl TwinInstances {
    /// Claim `n` free instances.
    pub fn claim(n: usize) -> Result<TwinInstances, String> {
        let claims = px4_instances::claim_free(n).map_err(|e| format!("--twin: {e}"))?;
        Ok(TwinInstances { claims })
    }

    pub fn numbers(&self) -> Vec<u16> {
        self.claims.iter().map(Px4Instance::number).collect()
    }

    /// The claims, for the rig pool to hold for the run.
    pub fn into_claims(self) -> Vec<Px4Instance> {
        self.claims
    }

    /// One PX4 SITL rig per instance (tcp, 127.0.0.1:4560 + i, PX4 started by rflysat).
    pub fn rigs(&self) -> Vec<Rig> {
        self.numbers()
            .iter()
            .map(|i| Rig {
                name: format!("twin-px4-{i}"),
                transport: Transport::Tcp,
                address: Some(format!("127.0.0.1:{}", 4560 + u32::from(*i))),
                path: None,
                baud: 921_600,
                autopilot: Autopilot::Px4,
                supports: vec![],
                connect_timeout_s: 60.0,
                case_timeout_s: None,
                sensor_rate_hz: None,
                command_address: None,
                px4_dir: None,
                external: false,
                params: Default::default(),
            })
            .collect()
    }
}

/// The PX4 tree for `--twin`: `--px4`, else `$RFLYSAT_PX4`; none is invalid input (exit 2).
pub fn find_px4(cli: Option<&Path>) -> Result<Px4Tree, Failure> {
    match Px4Tree::lookup(cli, None, Path::new(".")) {
        Ok(Some(t)) => Ok(t),
        Ok(None) => Err(Failure::invalid(format!(
            "--twin flies every case on PX4 SITL too, and no PX4 SITL tree was given: pass \
             `--px4 DIR` (a directory with bin/px4 and etc/, e.g. PX4-Autopilot/build/px4_sitl_default \
             or ../shared/px4-sitl) or set the environment variable {PX4_ENV}=DIR"
        ))),
        Err(e) => Err(Failure::invalid(format!("--twin: {e}"))),
    }
}

/// The campaign as the twin flies it: its rigs replaced by the twin's PX4 instances, and
/// rig pins dropped (the campaign's rig names no longer exist).
pub fn twin_campaign(campaign: &Campaign, rigs: Vec<Rig>) -> Campaign {
    let mut c = campaign.clone();
    c.rigs = rigs;
    for case in &mut c.cases {
        if case.rig.take().is_some() {
            case.hash = crate::campaign::case_hash(case);
        }
    }
    c
}

/// Seconds of `Wait` before the first command step (none: the sequence never commands).
fn lead_before_first_command(seq: &[Step]) -> Option<f64> {
    let mut t = 0.0;
    for s in seq {
        match s {
            Step::Wait { s } => t += s,
            Step::Arm
            | Step::Disarm
            | Step::Takeoff { .. }
            | Step::Goto { .. }
            | Step::Velocity { .. }
            | Step::Land => return Some(t),
            Step::WaitUntil { .. } | Step::Inject { .. } | Step::Clear { .. } => {}
        }
    }
    None
}

fn shift_trigger(t: &mut Trigger, by_s: f64) {
    if let Trigger::AtTime { t_s } = t {
        *t_s += by_s;
    }
}

/// The case's flight by the other autopilot, and the wait added before its first command:
/// a SIL case becomes a HIL case on the twin's PX4 rigs, with a wait prepended when its first
/// command comes before [`PX4_ARM_LEAD_S`] (every absolute time — fault onsets and clears
/// `at_time`, `time_at_least` conditions, `max_time_s` — shifted by it); a HIL case becomes a
/// SIL case as written.
pub fn other_flight(case: &Case) -> (Case, f64) {
    let mut c = case.clone();
    let mut lead = 0.0;
    match case.mode {
        Mode::Hil => c.mode = Mode::Sil,
        Mode::Sil => {
            c.mode = Mode::Hil;
            c.rig = None;
            if let Some(t) = lead_before_first_command(&c.sequence)
                && t < PX4_ARM_LEAD_S
            {
                lead = PX4_ARM_LEAD_S - t;
                c.sequence.insert(0, Step::Wait { s: lead });
                for s in &mut c.sequence {
                    if let Step::WaitUntil {
                        condition: Condition::TimeAtLeast { t_s },
                        ..
                    } = s
                    {
                        *t_s += lead;
                    }
                }
                for f in &mut c.faults {
                    shift_trigger(&mut f.onset, lead);
                    shift_trigger(&mut f.clear, lead);
                }
                c.max_time_s += lead;
            }
        }
    }
    c.hash = crate::campaign::case_hash(&c);
    (c, lead)
}

/// The twin object from the case results and the other flights, paired by position.
pub fn summary(
    selected: &[Case],
    primary: &[Option<&CaseResult>],
    other: &[Option<&CaseResult>],
    leads: &[f64],
) -> TwinSummary {
    let mut rows = Vec::new();
    for (i, case) in selected.iter().enumerate() {
        let (Some(p), Some(o)) = (primary[i], other[i]) else {
            continue;
        };
        let (builtin, px4, gates) = match case.mode {
            Mode::Sil => (p, o, "builtin"),
            Mode::Hil => (o, p, "px4"),
        };
        rows.push(TwinRow::of(builtin, px4, leads[i], gates));
    }
    let px4_version = selected
        .iter()
        .enumerate()
        .filter_map(|(i, c)| match c.mode {
            Mode::Sil => other[i],
            Mode::Hil => primary[i],
        })
        .find_map(|r| r.rig_run.as_ref()?.firmware_version.clone());
    TwinSummary::of(
        rows,
        "each case's result in `cases` is the flight its campaign mode asks for (SIL: the \
         built-in autopilot, HIL: PX4 SITL on the twin's instances) and gates as in a normal \
         run; the other autopilot's flight is evidence: it gates nothing, but a flight of it \
         that gave no evidence is a run failure"
            .to_string(),
        px4_version,
    )
}

/// The directory the other flights journal into.
pub fn twin_dir(out: &Path) -> PathBuf {
    out.join(TWIN_DIR)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sil_case_arming_at_once_gets_px4s_lead_and_every_absolute_time_shifts() {
        let frame = crate::frame::builtin_frame("rflysim-quadx-default").unwrap();
        let mut c = Case::builder("A", frame).build();
        c.sequence = vec![
            Step::Wait { s: 1.0 },
            Step::Arm,
            Step::WaitUntil {
                condition: Condition::TimeAtLeast { t_s: 5.0 },
                timeout_s: 10.0,
            },
        ]
        .into();
        let (p, lead) = other_flight(&c);
        assert_eq!(lead, 7.0);
        assert_eq!(p.mode, Mode::Hil);
        assert_eq!(p.sequence[0], Step::Wait { s: 7.0 });
        assert_eq!(p.max_time_s, c.max_time_s + 7.0);
        assert!(matches!(
            p.sequence[3],
            Step::WaitUntil {
                condition: Condition::TimeAtLeast { t_s: 12.0 },
                ..
            }
        ));
        assert_ne!(p.hash, c.hash);
        // Long enough already: no lead.
        c.sequence[0] = Step::Wait { s: 9.0 };
        assert_eq!(other_flight(&c).1, 0.0);
        // A HIL case's other flight is SIL, as written.
        c.mode = Mode::Hil;
        let (s, lead) = other_flight(&c);
        assert_eq!((s.mode, lead), (Mode::Sil, 0.0));
        assert_eq!(s.sequence, c.sequence);
    }

    #[test]
    fn two_claims_never_share_an_instance() {
        let a = TwinInstances::claim(2).unwrap();
        let b = TwinInstances::claim(2).unwrap();
        for i in &a.numbers() {
            assert!(
                !b.numbers().contains(i),
                "{:?} {:?}",
                a.numbers(),
                b.numbers()
            );
        }
    }
}
