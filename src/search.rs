//! Safety-margin search: bisect one fault parameter (a motor's efficiency, a noise gain) to the
//! value where a criterion (no fall, a least score, the gates) stops holding.
//!
//! Both ends of the range are flown first; the criterion must hold at exactly one of them
//! (otherwise the search reports `not_bracketed` and stops). Then the midpoint of the current
//! bracket replaces the end with the same outcome until the bracket is no wider than the
//! tolerance. `threshold` is the last value at which the criterion held (the safe side of the
//! bracket). Every flight is a real case flown by the caller's flyer (the SIL executor).
//!
//! # `no_fall` and `hover` differ, and both are findings
//!
//! On a quad X a weak motor is first a **yaw** problem. Roll and pitch balance force the two
//! diagonal pairs to equal thrust (T1 = T2, T3 = T4); the rotors' reaction torque is κ·T
//! (κ = Cm/Ct), so yaw balance adds T1 + T2 = T3 + T4: all four rotors must carry a quarter
//! of the weight. The motor fault scales the command (u_applied = e·u), so the weak motor
//! hovers only if e·u_max ≥ u_hover, i.e. e ≥ u_hover / u_max. For the RflySim default quad
//! (m 1.515 kg, g 9.80162, Ct 1.681e-5, ω = 842.1·u + 22.83, u_max 0.95) u_hover = 0.5309
//! and the limit is 0.559 — the "least motor efficiency that still hovers" of the vehicle
//! model spec. Below it the vehicle can still *avoid a fall*: giving up yaw, the healthy
//! diagonal pair carries the rest of the weight and the vehicle spins at the rate where
//! rotational drag c·r² balances κ·(W − 4·T1). So `no_fall` finds a lower threshold (the
//! closed loop survives spinning down to about 0.44 over 30 s after the injection on this
//! frame; 0.43 over 12 s, as some spinning vehicles fall later), `hover` (no fall, station
//! and heading held after settling, see [`HoverLimits`]) finds the torque-balance limit. The
//! first is a real survival margin (a spinning vehicle can still land), the second the
//! margin for continuing the mission.
//!
//! [`HoverLimits`]: crate::campaign::HoverLimits

use crate::campaign::{Criterion, HoverLimits, SearchSpec, hash::case_hash};
use crate::case::Case;
use crate::fault::params;
use crate::results::CaseResult;
use crate::results::Verdict;
pub use crate::results::search::{HoverCheck, SearchFlight, SearchResult};

/// Index of the first effect of the case's first fault that has the parameter as a number.
pub fn effect_with(case: &Case, path: &str) -> Result<usize, String> {
    let fault = case.faults.first().ok_or("the search case has no fault")?;
    params::effect_with(&fault.effects, &fault.name, path)
}

/// The case with the parameter set to `value`: a new id suffix, the raw ID floats dropped (they
/// no longer describe the effect) and the content hash recomputed.
pub fn with_parameter(case: &Case, path: &str, value: f64) -> Result<Case, String> {
    let j = effect_with(case, path)?;
    let mut c = case.clone();
    let fault = &mut c.faults[0];
    fault.effects[j] = params::with_parameter(&fault.effects[j], path, value)?;
    fault.raw_params.clear();
    c.id = format!("{}@{value}", case.id);
    c.hash = case_hash(&c);
    Ok(c)
}

/// The `hover` measurements of a flown case: `Err` when the case has no hold profile (no
/// injection) or ends before the settling time is over without having fallen.
pub fn hover_check(l: &HoverLimits, r: &CaseResult) -> Result<Option<HoverCheck>, String> {
    let Some(a) = r.assessment.as_ref() else {
        return Ok(None);
    };
    let Some(h) = a.hold.as_ref() else {
        return Err("criterion hover: the flight has no injection to hold against".into());
    };
    match h.max_from(l.settle_s) {
        Some((hold, yaw, heading)) => Ok(Some(HoverCheck {
            max_hold_error_m: hold,
            max_yaw_rate_radps: yaw,
            max_heading_error_deg: heading,
        })),
        // A fall within the settling time: no hover, nothing measured after it.
        None if a.is_fall => Ok(None),
        None => Err(format!(
            "criterion hover: the flight ends {:.1} s after the injection, before settle_s {} s; lengthen the sequence",
            h.span_s(),
            l.settle_s
        )),
    }
}

/// Does the criterion hold for a flown case? `None` if the case produced no assessment or
/// the `hover` criterion cannot be evaluated on it (see [`hover_check`]).
pub fn holds(criterion: &Criterion, limits: &HoverLimits, r: &CaseResult) -> Option<bool> {
    let a = r.assessment.as_ref()?;
    Some(match criterion {
        Criterion::NoFall => !a.is_fall,
        Criterion::ScoreGe(x) => a.safety_score >= *x,
        Criterion::VerdictPass => r.verdict == Verdict::Pass,
        Criterion::Hover => {
            let check = hover_check(limits, r).ok()?;
            !a.is_fall && check.is_some_and(|c| c.within(limits))
        }
    })
}

fn flight(
    spec: &SearchSpec,
    value: f64,
    fly: &(dyn Fn(&Case) -> CaseResult + Sync),
) -> SearchFlight {
    let case = match with_parameter(&spec.case, &spec.parameter, value) {
        Ok(c) => c,
        Err(e) => {
            return SearchFlight {
                value,
                holds: None,
                is_fall: None,
                safety_score: None,
                verdict: Verdict::Error,
                case_hash: String::new(),
                hover: None,
                error: Some(e),
            };
        }
    };
    let r = fly(&case);
    let (hover, hover_err) = if spec.criterion == Criterion::Hover {
        match hover_check(&spec.hover, &r) {
            Ok(c) => (c, None),
            Err(e) => (None, Some(e)),
        }
    } else {
        (None, None)
    };
    SearchFlight {
        value,
        holds: holds(&spec.criterion, &spec.hover, &r),
        is_fall: r.assessment.as_ref().map(|a| a.is_fall),
        safety_score: r.assessment.as_ref().map(|a| a.safety_score),
        verdict: r.verdict,
        case_hash: case.hash,
        hover,
        error: r.error.or(hover_err),
    }
}

/// Run one search. `fly` turns a case into a result (the SIL executor in `rflysat run`). The two
/// ends are flown in parallel; the bisection is sequential. Deterministic for a deterministic
/// flyer.
pub fn run(spec: &SearchSpec, fly: &(dyn Fn(&Case) -> CaseResult + Sync)) -> SearchResult {
    let [lo, hi] = spec.range;
    let (f_lo, f_hi) = rayon::join(|| flight(spec, lo, fly), || flight(spec, hi, fly));
    let mut res = SearchResult {
        name: spec.name.clone(),
        frame: spec.frame.clone(),
        fault: spec.fault.clone(),
        fault_kind: spec.fault_kind.clone(),
        parameter: spec.parameter.clone(),
        criterion: spec.criterion.to_string(),
        range: spec.range,
        tolerance: spec.tolerance,
        status: String::new(),
        threshold: None,
        threshold_breaks: None,
        bracket: spec.range,
        safe_end: None,
        flights: 2,
        log: vec![],
        message: String::new(),
    };
    let (h_lo, h_hi) = (f_lo.holds, f_hi.holds);
    res.log = vec![f_lo, f_hi];
    let (mut good, mut bad) = match (h_lo, h_hi) {
        (Some(true), Some(false)) => (lo, hi),
        (Some(false), Some(true)) => (hi, lo),
        (Some(a), Some(_)) => {
            res.status = "not_bracketed".into();
            res.message = format!(
                "the criterion {} at both ends of [{lo}, {hi}]; widen the range",
                if a { "holds" } else { "breaks" }
            );
            return res;
        }
        _ => {
            res.status = "error".into();
            let e = res
                .log
                .iter()
                .find_map(|f| f.error.clone())
                .unwrap_or_default();
            res.message = format!("a bracket flight produced no assessment: {e}");
            return res;
        }
    };
    res.safe_end = Some(if good == lo { "lo" } else { "hi" }.into());
    while (good - bad).abs() > spec.tolerance {
        if res.flights >= spec.max_flights {
            res.status = "max_flights".into();
            break;
        }
        let mid = 0.5 * (good + bad);
        let f = flight(spec, mid, fly);
        res.flights += 1;
        let h = f.holds;
        res.log.push(f);
        match h {
            Some(true) => good = mid,
            Some(false) => bad = mid,
            None => {
                res.status = "error".into();
                break;
            }
        }
    }
    if res.status.is_empty() {
        res.status = "found".into();
    }
    res.threshold = Some(good);
    res.threshold_breaks = Some(bad);
    res.bracket = [good.min(bad), good.max(bad)];
    res.message = format!(
        "{} holds at {} = {good}, breaks at {bad} ({} flights)",
        res.criterion, spec.parameter, res.flights
    );
    res
}
