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
use crate::results::CaseResult;
use crate::runner::Verdict;
use serde::{Deserialize, Serialize};

/// A parsed parameter path: `field` or `field[i]`.
fn parse_path(path: &str) -> Result<(&str, Option<usize>), String> {
    let bad =
        || format!("parameter `{path}`: expected a field name like `gain` or `efficiency[0]`");
    match path.split_once('[') {
        None if !path.is_empty() => Ok((path, None)),
        None => Err(bad()),
        Some((field, rest)) => {
            let idx = rest.strip_suffix(']').ok_or_else(bad)?;
            let i: usize = idx.trim().parse().map_err(|_| bad())?;
            if field.is_empty() {
                Err(bad())
            } else {
                Ok((field, Some(i)))
            }
        }
    }
}

/// Index of the first effect of the case's first fault that has the parameter as a number.
pub fn effect_with(case: &Case, path: &str) -> Result<usize, String> {
    let (field, idx) = parse_path(path)?;
    let fault = case.faults.first().ok_or("the search case has no fault")?;
    for (j, e) in fault.effects.iter().enumerate() {
        let v = serde_json::to_value(e).map_err(|e| e.to_string())?;
        let slot = v.get(field).and_then(|x| match idx {
            None => Some(x),
            Some(i) => x.get(i),
        });
        if slot.is_some_and(serde_json::Value::is_number) {
            return Ok(j);
        }
    }
    let kinds: Vec<&str> = fault.effects.iter().map(|e| e.name()).collect();
    Err(format!(
        "parameter `{path}`: fault `{}` ({}) has no numeric parameter by that name{}",
        fault.name,
        kinds.join(", "),
        if idx.is_none() {
            " (a list needs an index, e.g. `efficiency[0]` for motor 1)"
        } else {
            ""
        }
    ))
}

/// The case with the parameter set to `value`: a new id suffix, the raw ID floats dropped (they
/// no longer describe the effect) and the content hash recomputed.
pub fn with_parameter(case: &Case, path: &str, value: f64) -> Result<Case, String> {
    let (field, idx) = parse_path(path)?;
    let j = effect_with(case, path)?;
    let mut c = case.clone();
    let fault = &mut c.faults[0];
    let mut v = serde_json::to_value(&fault.effects[j]).map_err(|e| e.to_string())?;
    let num = serde_json::Number::from_f64(value)
        .ok_or_else(|| format!("parameter value {value} is not finite"))?;
    let slot = v.get_mut(field).and_then(|x| match idx {
        None => Some(x),
        Some(i) => x.get_mut(i),
    });
    match slot {
        Some(s) => *s = serde_json::Value::Number(num),
        None => return Err(format!("parameter `{path}` not found")),
    }
    fault.effects[j] =
        serde_json::from_value(v).map_err(|e| format!("parameter `{path}` = {value}: {e}"))?;
    fault.raw_params.clear();
    c.id = format!("{}@{value}", case.id);
    c.hash = case_hash(&c);
    Ok(c)
}

/// One flight of a search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchFlight {
    pub value: f64,
    /// Did the criterion hold? `None` when the flight errored.
    pub holds: Option<bool>,
    pub is_fall: Option<bool>,
    pub safety_score: Option<f64>,
    pub verdict: Verdict,
    pub case_hash: String,
    /// What the `hover` criterion measured after settling (only for that criterion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hover: Option<HoverCheck>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The largest errors a flight showed after the settling time, against the `hover` limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoverCheck {
    pub max_hold_error_m: f64,
    pub max_yaw_rate_radps: f64,
    pub max_heading_error_deg: f64,
}

impl HoverCheck {
    /// Whether every measured error is within its limit.
    pub fn within(&self, l: &HoverLimits) -> bool {
        self.max_hold_error_m <= l.max_hold_error_m
            && self.max_yaw_rate_radps <= l.max_yaw_rate_radps
            && self.max_heading_error_deg <= l.max_heading_error_deg
    }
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

/// Result of one search on one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchResult {
    pub name: String,
    pub frame: String,
    pub fault: String,
    pub fault_kind: String,
    pub parameter: String,
    pub criterion: String,
    pub range: [f64; 2],
    pub tolerance: f64,
    /// `found`, `not_bracketed`, `max_flights` (bracket still wider than the tolerance) or `error`.
    pub status: String,
    /// Last value at which the criterion held (safe side of the final bracket).
    pub threshold: Option<f64>,
    /// The value at which it broke, nearest the threshold.
    pub threshold_breaks: Option<f64>,
    /// Final bracket [lo, hi].
    pub bracket: [f64; 2],
    /// Which end of the range is safe (`lo` or `hi`), once bracketed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safe_end: Option<String>,
    pub flights: u32,
    /// Every flight in the order flown.
    pub log: Vec<SearchFlight>,
    pub message: String,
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
                "not bracketed: the criterion {} at both ends of [{lo}, {hi}]; widen the range",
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
