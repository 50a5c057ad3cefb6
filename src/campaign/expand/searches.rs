//! Safety-margin searches (`search:`): one spec per search × frame, its parameter checked
//! against the fault's kind.

use super::*;

/// Resolve the `search` blocks: one [`SearchSpec`] per search × frame, each with a template
/// case that carries only the searched fault; the parameter must be settable at both ends.
pub(super) fn resolve_searches(
    cx: &mut Ctx,
    sh: &Shared,
    defs: &[At<crate::campaign::file::SearchDef>],
    mode: Mode,
    seed: u64,
    max_time_s: f64,
) -> Vec<SearchSpec> {
    let mut out = Vec::new();
    let mut names = BTreeSet::new();
    for d in defs {
        let v = &d.value;
        if !names.insert(v.name.value.clone()) {
            cx.err(
                &v.name,
                format!("search `{}` is defined twice", v.name.value),
            );
        }
        if v.name.value.trim().is_empty() {
            cx.err(&v.name, "search name must not be empty");
        }
        let [lo, hi] = v.range.value;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            cx.err(
                &v.range,
                format!("search range [{lo}, {hi}]: expected finite [lo, hi] with lo < hi"),
            );
        }
        let tol = v.tolerance.value;
        if !(tol.is_finite() && tol > 0.0) {
            cx.err(
                &v.tolerance,
                format!("search tolerance {tol}: expected a positive number"),
            );
        }
        if let Criterion::ScoreGe(x) = v.criterion.value
            && !(x.is_finite() && (0.0..=1.0).contains(&x))
        {
            cx.err(
                &v.criterion,
                format!("criterion score_ge {x} out of range: expected 0 to 1"),
            );
        }
        let hover = v
            .hover
            .as_ref()
            .map_or_else(HoverLimits::default, |h| h.value);
        if let Some(h) = &v.hover {
            if v.criterion.value != Criterion::Hover {
                cx.err(h, "`hover` limits are only read by `criterion: hover`");
            }
            let l = h.value;
            for (name, x) in [
                ("settle_s", l.settle_s),
                ("max_hold_error_m", l.max_hold_error_m),
                ("max_yaw_rate_radps", l.max_yaw_rate_radps),
                ("max_heading_error_deg", l.max_heading_error_deg),
            ] {
                if !(x.is_finite() && x >= 0.0) {
                    cx.err(h, format!("hover {name} {x}: expected a finite number ≥ 0"));
                }
            }
        }
        let max_flights = v.max_flights.as_ref().map_or(64, |m| m.value);
        if let Some(m) = &v.max_flights
            && m.value < 3
        {
            cx.err(
                m,
                "search max_flights must be at least 3 (both ends and one bisection)",
            );
        }
        let max_time_s = match &v.max_time_s {
            Some(t) => positive(cx, t, "max_time_s"),
            None => max_time_s,
        };
        let frames: Vec<&At<String>> = v.frame.iter().chain(v.frames.iter()).collect();
        if frames.is_empty() {
            cx.err(d, "search needs a `frame` (or a `frames` list)");
        }
        for fr in frames {
            let id = format!("search-{}-{}", sanitize(&v.name.value), sanitize(&fr.value));
            let Some(case) = build_case(
                cx,
                sh,
                CaseSpec {
                    id,
                    frame: fr,
                    faults: vec![&v.fault],
                    sequence: &v.sequence,
                    seed: v.seed.unwrap_or(seed),
                    mode,
                    max_time_s,
                    rig: None,
                    traces: vec![],
                    params: None,
                },
            ) else {
                continue;
            };
            let Some(fault) = case.faults.first() else {
                cx.err(&v.parameter, "the search case has no fault");
                continue;
            };
            let effect = match params::effect_with(&fault.effects, &fault.name, &v.parameter.value)
            {
                Ok(j) => &fault.effects[j],
                Err(m) => {
                    cx.err(&v.parameter, m);
                    continue;
                }
            };
            let kind = effect.name().to_string();
            for x in [lo, hi] {
                if let Err(m) = params::with_parameter(effect, &v.parameter.value, x) {
                    cx.err(&v.range, m);
                }
            }
            out.push(SearchSpec {
                name: v.name.value.clone(),
                frame: fr.value.clone(),
                fault: v.fault.value.clone(),
                fault_kind: kind,
                parameter: v.parameter.value.clone(),
                range: [lo, hi],
                criterion: v.criterion.value.clone(),
                hover,
                tolerance: tol,
                max_flights,
                case,
            });
        }
    }
    out
}
