//! Named faults: an `id` decoded through the catalog or a `kind` built from its named
//! parameters, with penalty, FMEA overrides, onset/clear and traces checked.

use super::*;

/// A named fault, decoded but with onset/clear not yet tied to a sequence.
pub(super) struct FaultTemplate {
    pub(super) fault: CaseFault,
    pub(super) onset: Option<At<OnsetDef>>,
    pub(super) clear: Option<ClearDef>,
    pub(super) traces: Vec<String>,
    pub(super) line: usize,
    pub(super) col: usize,
}

pub(super) fn resolve_fault(
    cx: &mut Ctx,
    name: &str,
    def: &At<FaultDef>,
    catalog: Option<&Catalog>,
    trace_ids: &BTreeSet<String>,
) -> Option<FaultTemplate> {
    let f = &def.value;
    let base = match (&f.id, &f.kind) {
        (Some(_), Some(k)) => {
            cx.err(
                k,
                format!("fault `{name}`: give either `id` or `kind`, not both"),
            );
            return None;
        }
        (Some(idv), None) => {
            if f.with.is_some() {
                cx.err(def, format!("fault `{name}`: `with` goes with `kind`; an `id` fault takes `params` (floats)"));
                return None;
            }
            let id = match crate::fault::FaultId::from_yaml(idv, cx.text) {
                Ok(id) => id,
                Err(m) => {
                    cx.err(idv, m);
                    return None;
                }
            };
            let catalog = catalog?;
            match catalog.decode(id, &f.params) {
                Ok((effects, entry)) => {
                    let fmea = entry.fmea_for(&effects);
                    CaseFault {
                        id: Some(id),
                        name: entry.name.clone(),
                        campaign_key: None,
                        effects,
                        raw_params: f.params.clone(),
                        onset: Trigger::AtStep,
                        clear: Trigger::Never,
                        penalty_k: entry.penalty_k,
                        fmea,
                        px4_failure: entry.px4_failure,
                    }
                }
                Err(m) => {
                    let at_params = catalog.lookup(id).is_some();
                    if at_params {
                        cx.err(def, format!("fault `{name}`: {m}"));
                    } else {
                        cx.err(idv, format!("fault `{name}`: {m}"));
                    }
                    return None;
                }
            }
        }
        (None, Some(k)) => {
            if !f.params.is_empty() {
                cx.err(def, format!("fault `{name}`: `params` (floats) go with `id`; a `kind` fault takes named parameters under `with`"));
                return None;
            }
            CaseFault::of_kind(build_kind(cx, name, k, f.with.as_ref())?)
        }
        (None, None) => {
            cx.err(
                def,
                format!(
                    "fault `{name}`: expected `id` (a catalog fault ID) or `kind` (a fault kind)"
                ),
            );
            return None;
        }
    };
    let mut fault = base;
    fault.campaign_key = Some(name.to_string());
    if let Some(n) = &f.name {
        fault.name = n.clone();
    }
    if let Some(k) = &f.penalty_k {
        if k.value.is_finite() && (0.0..1.0).contains(&k.value) {
            fault.penalty_k = k.value;
        } else {
            cx.err(
                k,
                format!("penalty_k {} out of range: expected 0 <= k < 1", k.value),
            );
        }
    }
    if let Some(o) = &f.fmea {
        let v = &o.value;
        if let Some(c) = &v.component {
            fault.fmea.component = c.clone();
        }
        if let Some(m) = &v.failure_mode {
            fault.fmea.failure_mode = m.clone();
        }
        for (r, what) in [(v.occurrence, "occurrence"), (v.detection, "detection")] {
            if let Some(r) = r
                && !(1..=5).contains(&r)
            {
                cx.err(
                    o,
                    format!("fmea.{what} {r} out of range: expected a rating 1 to 5"),
                );
            }
        }
        if v.occurrence.is_some() {
            fault.fmea.occurrence = v.occurrence;
            fault.fmea.occurrence_from_campaign = true;
        }
        if v.detection.is_some() {
            fault.fmea.detection = v.detection;
            fault.fmea.detection_from_campaign = true;
        }
        if let Some(m) = v.mtbf_h {
            if m.is_finite() && m > 0.0 {
                fault.fmea.mtbf_h = Some(m);
            } else {
                cx.err(
                    o,
                    format!("fmea.mtbf_h {m} must be a positive number of hours"),
                );
            }
        }
    }
    let clear = match (&f.clear, &f.duration_s) {
        (Some(c), Some(d)) => {
            cx.err(
                d,
                format!("fault `{name}`: give `clear` or `duration_s`, not both"),
            );
            let _ = c;
            None
        }
        (Some(c), None) => {
            match c.value {
                ClearDef::AtS(t) | ClearDef::AfterS(t) if !(t.is_finite() && t >= 0.0) => {
                    cx.err(
                        c,
                        format!("fault `{name}`: clear time {t} must be zero or positive seconds"),
                    );
                }
                _ => {}
            }
            Some(c.value.clone())
        }
        (None, Some(d)) => {
            if !(d.value.is_finite() && d.value > 0.0) {
                cx.err(
                    d,
                    format!("fault `{name}`: duration_s {} must be positive", d.value),
                );
            }
            Some(ClearDef::AfterS(d.value))
        }
        (None, None) => None,
    };
    if let Some(o) = &f.onset
        && let OnsetDef::AtS(t) = o.value
        && !(t.is_finite() && t >= 0.0)
    {
        cx.err(
            o,
            format!("fault `{name}`: onset time {t} must be zero or positive seconds"),
        );
    }
    let mut traces = Vec::new();
    for t in &f.traces {
        if !trace_ids.contains(&t.value) {
            cx.err(
                t,
                format!(
                    "unknown requirement/hazard `{}`{}",
                    t.value,
                    suggest(&t.value, trace_ids.iter().map(String::as_str))
                ),
            );
        }
        traces.push(t.value.clone());
    }
    Some(FaultTemplate {
        fault,
        onset: f.onset.clone(),
        clear,
        traces,
        line: def.line,
        col: def.col,
    })
}

/// A kind with named parameters (`{kind: <name>, ...with}`), located for diagnostics.
pub(super) fn build_kind(
    cx: &mut Ctx,
    name: &str,
    k: &At<String>,
    with: Option<&At<serde_json::Value>>,
) -> Option<FaultKind> {
    let at_line = with.map(|w| (w.line, w.col)).unwrap_or((k.line, k.col));
    match FaultKind::from_named(&k.value, with.map(|w| &w.value)) {
        Ok(kind) => {
            let problems = kind.range_problems();
            for p in &problems {
                cx.err_at(
                    at_line.0,
                    at_line.1,
                    format!("fault `{name}` (kind `{}`): {p}", k.value),
                );
            }
            problems.is_empty().then_some(kind)
        }
        Err(KindError::UnknownKind { .. }) => {
            cx.err(
                k,
                format!(
                    "fault `{name}`: unknown fault kind `{}`{}",
                    k.value,
                    suggest(&k.value, KIND_NAMES.iter().copied())
                ),
            );
            None
        }
        Err(KindError::NotAMapping) => {
            if let Some(w) = with {
                cx.err(
                    w,
                    format!("fault `{name}`: `with` must be a mapping of the kind's parameters"),
                );
            }
            None
        }
        Err(KindError::UnknownParameter { name: g, hint }) => {
            // The closest name when one is close, else every name the kind takes (`faults
            // show ID` names an ID's floats, which are not always the kind's parameters).
            let hint = match hint {
                Some(c) => format!(" (did you mean `{c}`?)"),
                None => {
                    let names = crate::fault::params::parameter_names(&k.value);
                    if names.is_empty() {
                        ": the kind takes no parameters".to_string()
                    } else {
                        format!(": expected {}", names.join(", "))
                    }
                }
            };
            cx.err_at(
                at_line.0,
                at_line.1,
                format!(
                    "fault `{name}`: unknown parameter `{g}` for kind `{}`{hint}",
                    k.value
                ),
            );
            None
        }
        Err(KindError::Bad(e)) => {
            cx.err_at(
                at_line.0,
                at_line.1,
                format!("fault `{name}`: bad parameters for kind `{}`: {e}", k.value),
            );
            None
        }
    }
}
