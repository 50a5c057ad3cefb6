//! Gates: the campaign's pass criteria. [`REGISTRY`] is the one list of them: each gate's
//! name, what holding it means, the evidence it reads (what it traces to), when it cannot fail
//! on a campaign (`validate` refuses it then), and its check of an assessed case. `validate`,
//! `run`, `merge`, `gate` and the reports' pass criteria all read this table.

use crate::campaign::{Campaign, Gates};
use crate::results::{CaseAssessment, GateFailure};

/// What a gate is checked over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Every assessed case; a case that breaks it fails.
    Case,
    /// Every Monte Carlo family (cases differing only in their seed), see
    /// [`crate::montecarlo`]; decided over all of a family's seeds.
    Family,
}

/// One gate.
pub struct GateDef {
    /// The key under `gates:`.
    pub name: &'static str,
    /// What holding it means, in words.
    pub meaning: &'static str,
    /// The evidence in the results it reads (what a pass or fail of it traces to).
    pub traces_to: &'static str,
    pub scope: Scope,
    /// The pass criterion with the campaign's value, `None` when the gate is off.
    pub criterion: fn(&Gates) -> Option<String>,
    /// Why the (switched-on) gate cannot fail on this campaign, if it cannot.
    pub cannot_fail: fn(&Gates, &Campaign) -> Option<String>,
    /// The case check: what broke, with the numbers (`None`: it holds, or a family gate).
    pub check: fn(&Gates, &CaseAssessment) -> Option<String>,
}

fn never(_: &Gates, _: &Campaign) -> Option<String> {
    None
}

/// No case injects a fault whose effect the flight checks (none at all, or only link losses,
/// which have no effect check): `require_fault_effective` has nothing it could find ineffective.
fn no_checked_fault(c: &Campaign) -> bool {
    !c.cases.iter().any(|k| {
        k.faults
            .iter()
            .any(|f| f.effects.iter().any(|e| e.effect_checked()))
    })
}

/// Every gate rflysat knows, in the order reports list them.
pub const REGISTRY: &[GateDef] = &[
    GateDef {
        name: "min_safety_score",
        meaning: "every case's profust safety score is at least the bound",
        traces_to: "safety_score",
        scope: Scope::Case,
        criterion: |g| {
            g.min_safety_score
                .map(|v| format!("min_safety_score: safety score ≥ {v}"))
        },
        cannot_fail: |g, _| {
            (g.min_safety_score == Some(0.0))
                .then(|| "min_safety_score 0 cannot fail: a safety score is never below 0".into())
        },
        check: |g, a| {
            let min = g.min_safety_score?;
            (a.safety_score < min).then(|| format!("safety score {:.3} < {min}", a.safety_score))
        },
    },
    GateDef {
        name: "max_p_crash",
        meaning: "every case's crash probability (Eq. 5) is at most the bound",
        traces_to: "p_crash",
        scope: Scope::Case,
        criterion: |g| g.max_p_crash.map(|v| format!("max_p_crash: P_crash ≤ {v}")),
        cannot_fail: |g, _| {
            (g.max_p_crash == Some(1.0))
                .then(|| "max_p_crash 1 cannot fail: a probability is never above 1".into())
        },
        check: |g, a| {
            let max = g.max_p_crash?;
            (a.p_crash > max).then(|| format!("P_crash {:.4} > {max}", a.p_crash))
        },
    },
    GateDef {
        name: "forbidden_levels",
        meaning: "no case ends in one of the listed failure-safety levels",
        traces_to: "safety_level",
        scope: Scope::Case,
        criterion: |g| {
            (!g.forbidden_levels.is_empty()).then(|| {
                let l: Vec<&str> = g.forbidden_levels.iter().map(|l| l.as_str()).collect();
                format!("forbidden_levels: level not in {}", l.join(", "))
            })
        },
        cannot_fail: never,
        check: |g, a| {
            g.forbidden_levels
                .contains(&a.safety_level)
                .then(|| format!("safety level {} is forbidden", a.safety_level))
        },
    },
    GateDef {
        name: "no_fall",
        meaning: "no case falls (the campaign's fall rule)",
        traces_to: "is_fall",
        scope: Scope::Case,
        criterion: |g| {
            g.no_fall
                .then(|| "no_fall: the vehicle must not fall".into())
        },
        cannot_fail: never,
        check: |g, a| {
            (g.no_fall && a.is_fall).then(|| {
                let when = a
                    .fall_time_since_injection_s
                    .map(|t| format!(" {t:.2} s after injection"))
                    .unwrap_or_default();
                format!(
                    "the vehicle fell{when} (fall vel {:.2} m/s)",
                    a.fall_vel_mps
                )
            })
        },
    },
    GateDef {
        name: "mtbf_required_le_claimed",
        meaning: "the MTBF Eq. 6 requires in every district × mitigation is at most the claimed MTBF of the failed component",
        traces_to: "mtbf_required_h, claimed_mtbf_h",
        scope: Scope::Case,
        criterion: |g| {
            g.mtbf_required_le_claimed
                .then(|| "mtbf_required_le_claimed: required MTBF (Eq. 6) ≤ claimed MTBF".into())
        },
        cannot_fail: |_, c| {
            if c.densities.is_empty() || c.mitigations.is_empty() {
                Some(
                    "mtbf_required_le_claimed cannot fail: the campaign has no `population`, \
                     so no required MTBF (Eq. 6) is computed"
                        .into(),
                )
            } else if !c
                .cases
                .iter()
                .any(|k| k.faults.iter().any(|f| f.fmea.mtbf_h.is_some()))
            {
                Some(
                    "mtbf_required_le_claimed cannot fail: no fault claims an MTBF \
                     (`fmea: {mtbf_h: HOURS}`), so there is nothing to compare with"
                        .into(),
                )
            } else {
                None
            }
        },
        check: |g, a| {
            if !g.mtbf_required_le_claimed {
                return None;
            }
            let claimed = a.claimed_mtbf_h?;
            let worst = a
                .mtbf_required_h
                .iter()
                .max_by(|x, y| x.hours.total_cmp(&y.hours))?;
            (worst.hours > claimed).then(|| {
                format!(
                    "required MTBF {} h ({}, P_mit {}) > claimed {claimed} h",
                    crate::basics::num::hours_text(worst.hours),
                    worst.district,
                    worst.mitigation
                )
            })
        },
    },
    GateDef {
        name: "no_action_priority_h",
        meaning: "no case's FMEA row has action priority H",
        traces_to: "fmea.action_priority",
        scope: Scope::Case,
        criterion: |g| {
            g.no_action_priority_h
                .then(|| "no_action_priority_h: no FMEA action priority H".into())
        },
        cannot_fail: never,
        check: |g, a| {
            (g.no_action_priority_h && a.fmea.action_priority == "H").then(|| {
                format!(
                    "FMEA action priority H (O {} S {} D {}, RPN {})",
                    a.fmea.o, a.fmea.s, a.fmea.d, a.fmea.rpn
                )
            })
        },
    },
    GateDef {
        name: "require_fault_effective",
        meaning: "every injected fault visibly acted in flight",
        traces_to: "fault_effective, effect_checks",
        scope: Scope::Case,
        criterion: |g| {
            g.require_fault_effective
                .then(|| "require_fault_effective: every fault visibly acted".into())
        },
        cannot_fail: |_, c| {
            no_checked_fault(c).then(|| {
                if c.cases.iter().all(|k| k.faults.is_empty()) {
                    "require_fault_effective cannot fail: no case injects a fault".to_string()
                } else {
                    "require_fault_effective cannot fail: the only faults injected are link \
                     losses, which have no effect check (gate their effect with \
                     `mission_completed`)"
                        .to_string()
                }
            })
        },
        check: |g, a| {
            (g.require_fault_effective && a.fault_effective == Some(false)).then(|| {
                let which: Vec<String> = a
                    .effect_checks
                    .iter()
                    .filter(|e| !e.effective)
                    .map(|e| format!("{} ({})", e.kind, e.evidence))
                    .collect();
                format!("the fault had no visible effect: {}", which.join("; "))
            })
        },
    },
    GateDef {
        name: "mission_completed",
        meaning: "every case's steps completed as written (no wait_until time-out, no land left uncompleted, no end by max_time_s or a fall before the sequence's end, no link lost for good without a failsafe)",
        traces_to: "mission.problems",
        scope: Scope::Case,
        criterion: |g| {
            g.mission_completed.then(|| {
                "mission_completed: every step of the sequence completed as written".into()
            })
        },
        cannot_fail: never,
        check: |g, a| {
            let m = a.mission.as_ref().filter(|_| g.mission_completed)?;
            (!m.completed()).then(|| {
                let p: Vec<&str> = m.problems.iter().map(|p| p.detail.as_str()).collect();
                format!(
                    "{} of {} steps completed as written: {}",
                    m.steps_completed,
                    m.steps,
                    p.join("; ")
                )
            })
        },
    },
    GateDef {
        name: "max_crash_rate_upper",
        meaning: "every Monte Carlo family's crash-rate Wilson 95 % upper bound is at most the bound",
        traces_to: "monte_carlo[].crash_rate_interval",
        scope: Scope::Family,
        criterion: |g| {
            g.max_crash_rate_upper.map(|v| {
                format!(
                    "max_crash_rate_upper: every Monte Carlo family's crash-rate Wilson 95 % upper bound ≤ {v}"
                )
            })
        },
        cannot_fail: |g, c| {
            if g.max_crash_rate_upper == Some(1.0) {
                return Some(
                    "max_crash_rate_upper 1 cannot fail: a crash rate's upper bound is never above 1"
                        .into(),
                );
            }
            let min_seeds = c.monte_carlo.clone().unwrap_or_default().min_seeds.max(1);
            let mut sizes: std::collections::HashMap<String, usize> = Default::default();
            for k in &c.cases {
                *sizes
                    .entry(crate::campaign::hash::family_hash(k))
                    .or_default() += 1;
            }
            (!sizes.values().any(|n| *n >= min_seeds)).then(|| {
                format!(
                    "max_crash_rate_upper cannot fail: no case has {min_seeds} or more seeds, so \
                     there is no Monte Carlo family to gate (give a case `seeds: {{count: N}}`)"
                )
            })
        },
        check: |_, _| None,
    },
];

/// The gates the campaign switches on.
pub fn enabled(g: &Gates) -> impl Iterator<Item = &'static GateDef> + '_ {
    REGISTRY.iter().filter(|d| (d.criterion)(g).is_some())
}

/// The pass criteria, one line per switched-on gate, in registry order.
pub fn criteria(g: &Gates) -> Vec<String> {
    REGISTRY.iter().filter_map(|d| (d.criterion)(g)).collect()
}

/// Every case gate the assessed case breaks, with the numbers.
pub fn check(g: &Gates, a: &CaseAssessment) -> Vec<GateFailure> {
    REGISTRY
        .iter()
        .filter(|d| d.scope == Scope::Case)
        .filter_map(|d| {
            (d.check)(g, a).map(|message| GateFailure {
                gate: d.name.to_string(),
                message,
            })
        })
        .collect()
}

/// Each switched-on gate that cannot fail on `campaign`: (gate name, why).
pub fn cannot_fail(campaign: &Campaign) -> Vec<(&'static str, String)> {
    enabled(&campaign.gates)
        .filter_map(|d| (d.cannot_fail)(&campaign.gates, campaign).map(|m| (d.name, m)))
        .collect()
}
