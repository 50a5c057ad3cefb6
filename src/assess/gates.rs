//! Gates: the campaign's pass criteria, checked per case. A case passes when no gate breaks.

use crate::campaign::Gates;
use crate::results::{CaseAssessment, GateFailure};

/// Every gate the assessed case breaks, with the numbers.
pub fn check(g: &Gates, a: &CaseAssessment) -> Vec<GateFailure> {
    let mut out = Vec::new();
    let mut fail = |gate: &str, message: String| {
        out.push(GateFailure {
            gate: gate.to_string(),
            message,
        })
    };
    if let Some(min) = g.min_safety_score
        && a.safety_score < min
    {
        fail(
            "min_safety_score",
            format!("safety score {:.3} < {min}", a.safety_score),
        );
    }
    if let Some(max) = g.max_p_crash
        && a.p_crash > max
    {
        fail("max_p_crash", format!("P_crash {:.4} > {max}", a.p_crash));
    }
    if g.forbidden_levels.contains(&a.safety_level) {
        fail(
            "forbidden_levels",
            format!("safety level {} is forbidden", a.safety_level),
        );
    }
    if g.no_fall && a.is_fall {
        let when = a
            .fall_time_since_injection_s
            .map(|t| format!(" {t:.2} s after injection"))
            .unwrap_or_default();
        fail(
            "no_fall",
            format!(
                "the vehicle fell{when} (fall vel {:.2} m/s)",
                a.fall_vel_mps
            ),
        );
    }
    if g.mtbf_required_le_claimed
        && let Some(claimed) = a.claimed_mtbf_h
        && let Some(worst) = a
            .mtbf_required_h
            .iter()
            .max_by(|x, y| x.hours.total_cmp(&y.hours))
        && worst.hours > claimed
    {
        fail(
            "mtbf_required_le_claimed",
            format!(
                "required MTBF {:.0} h ({}, P_mit {}) > claimed {claimed} h",
                worst.hours, worst.district, worst.mitigation
            ),
        );
    }
    if g.no_action_priority_h && a.fmea.action_priority == "H" {
        fail(
            "no_action_priority_h",
            format!(
                "FMEA action priority H (O {} S {} D {}, RPN {})",
                a.fmea.o, a.fmea.s, a.fmea.d, a.fmea.rpn
            ),
        );
    }
    if g.require_fault_effective && a.fault_effective == Some(false) {
        let which: Vec<String> = a
            .effect_checks
            .iter()
            .filter(|e| !e.effective)
            .map(|e| format!("{} ({})", e.kind, e.evidence))
            .collect();
        fail(
            "require_fault_effective",
            format!("the fault had no visible effect: {}", which.join("; ")),
        );
    }
    out
}
