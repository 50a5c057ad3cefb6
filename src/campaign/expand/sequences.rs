//! Control sequences: step lists and legacy RflySim strings translated into steps, with
//! named injections left to be tied to the faults of each case.

use super::*;

pub(super) enum SeqStep {
    Plain(Step),
    InjectNamed(String, usize, usize),
    ClearNamed(String, usize, usize),
    InjectImplicit(usize),
    /// A bare `inject`: the case's own faults, at this line and column.
    InjectCase(usize, usize),
}

pub(super) struct SequenceTemplate {
    pub(super) steps: Vec<SeqStep>,
    pub(super) implicit: Vec<CaseFault>,
    /// Shared by every case flying this sequence.
    pub(super) legacy: Option<crate::case::Shared<String>>,
    pub(super) wait_s: f64,
}

pub(super) fn resolve_sequence(
    cx: &mut Ctx,
    def: &At<SequenceDef>,
    catalog: Option<&Catalog>,
) -> Option<SequenceTemplate> {
    let mut steps = Vec::new();
    let mut implicit = Vec::new();
    let mut wait_s = 0.0;
    let mut legacy_text = None;
    let start_errors = cx.errors.len();
    match &def.value {
        SequenceDef::Steps(list) => {
            if list.is_empty() {
                cx.err(def, "empty sequence: expected at least one step");
            }
            for s in list {
                let bad = |cx: &mut Ctx, m: String| cx.err(s, m);
                let finite3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
                let def = match &s.value {
                    StepItem::Step(d) => d,
                    StepItem::InjectCaseFaults => {
                        // A bare `inject` injects every fault of the case at once: a second
                        // one would inject them again.
                        if let Some((l, _)) = steps.iter().find_map(|x| match x {
                            SeqStep::InjectCase(l, c) => Some((*l, *c)),
                            _ => None,
                        }) {
                            cx.err(s, format!(
                                "a second bare `inject` (the first is on line {l}): a bare `inject` injects all of the case's own faults at once, so this one would inject them twice; to inject faults at different steps, name each (`- inject: {{fault: NAME}}`)"
                            ));
                        }
                        steps.push(SeqStep::InjectCase(s.line, s.col));
                        continue;
                    }
                };
                let step = match def {
                    StepDef::Arm => Step::Arm,
                    StepDef::Disarm => Step::Disarm,
                    StepDef::Land => Step::Land,
                    StepDef::Takeoff { alt_m } => {
                        if !(alt_m.is_finite() && *alt_m > 0.0) {
                            bad(
                                cx,
                                format!("takeoff alt_m {alt_m} must be a positive height in m"),
                            );
                        }
                        Step::Takeoff { alt_m: *alt_m }
                    }
                    StepDef::Goto { ned_m } => {
                        if !finite3(ned_m) {
                            bad(cx, "goto ned_m must be three finite numbers".into());
                        }
                        Step::Goto { ned_m: *ned_m }
                    }
                    StepDef::Velocity { ned_mps } => {
                        if !finite3(ned_mps) {
                            bad(cx, "velocity ned_mps must be three finite numbers".into());
                        }
                        Step::Velocity { ned_mps: *ned_mps }
                    }
                    StepDef::Wait { s: t } => {
                        if !(t.is_finite() && *t >= 0.0) {
                            bad(cx, format!("wait s {t} must be zero or positive seconds"));
                        }
                        wait_s += t;
                        Step::Wait { s: *t }
                    }
                    StepDef::WaitUntil {
                        condition,
                        timeout_s,
                    } => {
                        if !(timeout_s.is_finite() && *timeout_s > 0.0) {
                            bad(
                                cx,
                                format!(
                                    "wait_until timeout_s {timeout_s} must be positive seconds"
                                ),
                            );
                        }
                        Step::WaitUntil {
                            condition: condition.clone(),
                            timeout_s: *timeout_s,
                        }
                    }
                    StepDef::Inject { fault } => {
                        steps.push(SeqStep::InjectNamed(fault.clone(), s.line, s.col));
                        continue;
                    }
                    StepDef::Clear { fault } => {
                        steps.push(SeqStep::ClearNamed(fault.clone(), s.line, s.col));
                        continue;
                    }
                };
                steps.push(SeqStep::Plain(step));
            }
        }
        SequenceDef::Legacy(s) => {
            legacy_text = Some(s.clone());
            let quoted = def
                .source(cx.text)
                .is_some_and(|src| src.starts_with('"') || src.starts_with('\''));
            let col0 = def.col + usize::from(quoted);
            let place = |c: usize| (def.line, col0 + c - 1);
            match legacy::parse(s) {
                Err(e) => {
                    let (l, c) = place(e.col);
                    cx.err_at(l, c, format!("bad legacy sequence: {}", e.message));
                }
                Ok(cmds) => {
                    for cmd in cmds {
                        match cmd {
                            LegacyCmd::Wait(t) => {
                                wait_s += t;
                                steps.push(SeqStep::Plain(Step::Wait { s: t }));
                            }
                            LegacyCmd::Arm => steps.push(SeqStep::Plain(Step::Arm)),
                            LegacyCmd::Disarm => steps.push(SeqStep::Plain(Step::Disarm)),
                            LegacyCmd::Goto(p) => {
                                steps.push(SeqStep::Plain(Step::Goto { ned_m: p }))
                            }
                            LegacyCmd::Velocity(v) => {
                                steps.push(SeqStep::Plain(Step::Velocity { ned_mps: v }))
                            }
                            LegacyCmd::Land(p) => {
                                if let Some(p) = p {
                                    steps.push(SeqStep::Plain(Step::Goto { ned_m: p }));
                                }
                                steps.push(SeqStep::Plain(Step::Land));
                            }
                            LegacyCmd::Inject(list) => {
                                let Some(catalog) = catalog else { continue };
                                for (id, floats) in list {
                                    match catalog.decode(id, &floats) {
                                        Ok((effects, entry)) => {
                                            steps.push(SeqStep::InjectImplicit(implicit.len()));
                                            implicit.push(CaseFault {
                                                id: Some(id),
                                                name: entry.name.clone(),
                                                campaign_key: None,
                                                fmea: entry.fmea_for(&effects),
                                                effects,
                                                raw_params: floats,
                                                onset: Trigger::AtStep,
                                                clear: Trigger::Never,
                                                penalty_k: entry.penalty_k,
                                                px4_failure: entry.px4_failure,
                                            });
                                        }
                                        Err(m) => {
                                            let col = s
                                                .find(&id.0.to_string())
                                                .map(|b| s[..b].chars().count() + 1)
                                                .unwrap_or(1);
                                            let (l, c) = place(col);
                                            cx.err_at(l, c, format!("bad legacy sequence: {m}"));
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    (cx.errors.len() == start_errors).then_some(SequenceTemplate {
        steps,
        implicit,
        legacy: legacy_text.map(crate::case::Shared::new),
        wait_s,
    })
}
