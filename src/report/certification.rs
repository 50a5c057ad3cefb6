//! The certification-style test report (`certification.md`, and a section of the HTML).
//!
//! Built from the results alone: identification, configuration under test, traceability
//! (requirement/hazard → case → fault → result), test matrix and excluded cases, pass
//! criteria, results, deviations, the FMEA worksheet, simulation-credibility evidence, open
//! items, a reproducibility bundle and a sign-off block. What the results do not carry is
//! said to be absent ("none recorded"), never filled in.
//!
//! The report id is the campaign id and the first 12 hex digits of the SHA-256 of the
//! results file's bytes, so it names exactly one set of results.

use super::fmea::FmeaTable;
use super::summary::{VerdictCounts, frames};
use super::text::{fixed, percent};
use crate::campaign::FallRuleKind;
use crate::case::Mode;
use crate::results::Verdict;
use crate::results::{CaseResult, Results};
use serde::Serialize;

/// SHA-256 of one artifact.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Digest {
    pub file: String,
    pub sha256: String,
    pub bytes: usize,
}

impl Digest {
    pub fn of(file: &str, bytes: &[u8]) -> Digest {
        Digest {
            file: file.to_string(),
            sha256: super::sha256_hex(bytes),
            bytes: bytes.len(),
        }
    }
}

/// One case reached from a requirement or hazard.
#[derive(Debug, Clone, Serialize)]
pub struct TraceLink {
    pub case: String,
    pub faults: String,
    pub verdict: String,
    pub outcome: String,
}

/// A requirement or hazard and the cases that test it.
#[derive(Debug, Clone, Serialize)]
pub struct TraceRow {
    pub kind: &'static str,
    pub id: String,
    pub text: String,
    pub links: Vec<TraceLink>,
}

/// One row of the test matrix.
#[derive(Debug, Clone, Serialize)]
pub struct MatrixRow {
    pub id: String,
    pub frame: String,
    pub mode: &'static str,
    pub faults: String,
    pub seed: u64,
    pub traces: String,
    pub verdict: String,
}

/// Cases of the campaign that produced no result, with the reason.
#[derive(Debug, Clone, Serialize)]
pub struct Excluded {
    pub count: usize,
    pub reason: String,
}

/// One row of the results table.
#[derive(Debug, Clone, Serialize)]
pub struct ResultRow {
    pub id: String,
    pub verdict: String,
    pub fall: String,
    pub score: String,
    pub level: String,
    pub p_crash: String,
    pub status: String,
    pub detail: String,
}

/// Something that did not go as planned.
#[derive(Debug, Clone, Serialize)]
pub struct Deviation {
    pub case: String,
    pub kind: &'static str,
    pub detail: String,
}

/// The whole report, ready for a template.
#[derive(Debug, Clone, Serialize)]
pub struct Certification {
    pub report_id: String,
    pub campaign_id: String,
    pub campaign_name: String,
    pub description: String,
    /// The date the results carry; `results.json` has none today, so this stays `None`.
    pub date: Option<String>,
    pub results_sha256: String,
    pub frames: Vec<String>,
    pub modes: Vec<&'static str>,
    pub autopilot: Vec<String>,
    pub simulator: String,
    pub catalog: String,
    pub rigs: Vec<String>,
    pub campaign_source: String,
    pub campaign_sha256: String,
    pub elos: Vec<String>,
    pub indicators: Vec<String>,
    pub traceability: Vec<TraceRow>,
    pub untraced_cases: Vec<String>,
    pub matrix: Vec<MatrixRow>,
    pub excluded: Vec<Excluded>,
    pub gates: Vec<String>,
    pub fall_rule: String,
    pub counts: VerdictCounts,
    pub results: Vec<ResultRow>,
    pub deviations: Vec<Deviation>,
    pub fmea_scale_note: String,
    pub fmea_table_md: String,
    pub fmea_unassessed: Vec<String>,
    pub credibility: Vec<String>,
    pub open_items: Vec<String>,
    pub reproduce: String,
    pub seeds: Vec<(String, u64)>,
    pub versions: Vec<String>,
    pub digests: Vec<Digest>,
    /// Overall conclusion in one sentence.
    pub conclusion: String,
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Sil => "sil",
        Mode::Hil => "hil",
    }
}

/// `name (hex)` of every fault, comma-separated; `none` without faults.
pub fn fault_list(c: &CaseResult) -> String {
    if c.faults.is_empty() {
        return "none".into();
    }
    c.faults
        .iter()
        .map(|f| match &f.hex {
            Some(h) => format!("{} ({h})", f.name),
            None => f.name.clone(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A short outcome: fall or not, score and level.
pub fn outcome_text(c: &CaseResult) -> String {
    match &c.assessment {
        Some(a) => format!(
            "{}, score {} {}",
            if a.is_fall { "fall" } else { "no fall" },
            fixed(a.safety_score, 3),
            a.safety_level
        ),
        None => "not assessed (no evidence)".into(),
    }
}

impl Certification {
    /// Assembles the report. `digests` are the other artifacts' digests (results first).
    pub fn build(
        results: &Results,
        results_json: &[u8],
        fmea: &FmeaTable,
        digests: Vec<Digest>,
    ) -> Certification {
        let meta = &results.campaign;
        let sha = super::sha256_hex(results_json);
        let counts = VerdictCounts::of(results);

        let mut modes = Vec::new();
        for c in &results.cases {
            let m = mode_name(c.mode);
            if !modes.contains(&m) {
                modes.push(m);
            }
        }
        let mut rigs: Vec<String> = Vec::new();
        for c in &results.cases {
            for r in c.rig.iter() {
                if !rigs.contains(r) {
                    rigs.push(r.clone());
                }
            }
        }
        let mut autopilot = Vec::new();
        if modes.contains(&"sil") {
            autopilot.push(format!(
                "SIL: rflysat built-in autopilot (estimator, cascade controller, mixer, failsafes), rflysat {}",
                meta.rflysat_version
            ));
        }
        if modes.contains(&"hil") {
            // The firmware each rig reported (AUTOPILOT_VERSION), as recorded per case.
            let mut seen: Vec<String> = Vec::new();
            for c in &results.cases {
                let (Some(rig), Some(run)) = (&c.rig, &c.rig_run) else {
                    continue;
                };
                let Some(v) = &run.firmware_version else {
                    continue;
                };
                let line = match &run.firmware_git_hash {
                    Some(h) => format!(
                        "HIL: firmware {v} (git {h}) on rig {rig}, as the autopilot reported it"
                    ),
                    None => format!("HIL: firmware {v} on rig {rig}, as the autopilot reported it"),
                };
                if !seen.contains(&line) {
                    seen.push(line);
                }
            }
            if seen.is_empty() {
                autopilot.push(
                    "HIL: the autopilot on the rig(s) below; firmware identity: none recorded in the results"
                        .to_string(),
                );
            }
            autopilot.extend(seen);
        }

        let traceability = trace_rows(results);
        let untraced_cases = results
            .cases
            .iter()
            .filter(|c| c.traces.is_empty())
            .map(|c| c.id.clone())
            .collect();

        let matrix = results
            .cases
            .iter()
            .map(|c| MatrixRow {
                id: c.id.clone(),
                frame: c.frame.clone(),
                mode: mode_name(c.mode),
                faults: fault_list(c),
                seed: c.seed,
                traces: c.traces.join(", "),
                verdict: c.verdict.as_str().to_string(),
            })
            .collect();

        let mut excluded = Vec::new();
        if counts.filtered_out > 0 {
            let mut why = Vec::new();
            if let Some(f) = &meta.filter {
                why.push(format!("not selected by --filter '{f}'"));
            }
            if let Some(s) = &meta.shard {
                why.push(format!("in another shard than --shard {s}"));
            }
            if why.is_empty() {
                why.push("not selected (no filter or shard recorded)".into());
            }
            excluded.push(Excluded {
                count: counts.filtered_out,
                reason: why.join("; "),
            });
        }
        if counts.not_run > 0 {
            excluded.push(Excluded {
                count: counts.not_run,
                reason: "selected but not run (the run stopped early, e.g. --fail-fast after a non-passing case); their ids are not in the results".into(),
            });
        }

        let g = &meta.gates;
        let mut gates = Vec::new();
        if let Some(v) = g.min_safety_score {
            gates.push(format!("min_safety_score: safety score ≥ {v}"));
        }
        if let Some(v) = g.max_p_crash {
            gates.push(format!("max_p_crash: P_crash ≤ {v}"));
        }
        if !g.forbidden_levels.is_empty() {
            let l: Vec<&str> = g.forbidden_levels.iter().map(|l| l.as_str()).collect();
            gates.push(format!("forbidden_levels: level not in {}", l.join(", ")));
        }
        if g.no_fall {
            gates.push("no_fall: the vehicle must not fall".into());
        }
        if g.mtbf_required_le_claimed {
            gates.push("mtbf_required_le_claimed: required MTBF (Eq. 6) ≤ claimed MTBF".into());
        }
        if g.no_action_priority_h {
            gates.push("no_action_priority_h: no FMEA action priority H".into());
        }
        if g.require_fault_effective {
            gates.push("require_fault_effective: every fault visibly acted".into());
        }
        let fr = &meta.assessment.fall;
        let fall_rule = format!(
            "A fall is the first sample below {} m above ground descending faster than {} m/s{}.",
            fr.max_alt_m,
            fr.min_descent_mps,
            match fr.rule {
                FallRuleKind::Strict => " (reference rule)",
                FallRuleKind::FallAtEnd =>
                    "; also when the flight ended by falling though no stored sample met that rule",
            }
        );

        let results_rows = results
            .cases
            .iter()
            .map(|c| {
                let (fall, score, level, p_crash, status) = match &c.assessment {
                    Some(a) => (
                        if a.is_fall {
                            match a.fall_time_since_injection_s {
                                Some(t) => format!("yes, +{} s", fixed(t, 2)),
                                None => "yes".into(),
                            }
                        } else {
                            "no".into()
                        },
                        fixed(a.safety_score, 3),
                        a.safety_level.to_string(),
                        percent(a.p_crash),
                        a.status_after_fault.clone().unwrap_or_else(|| "–".into()),
                    ),
                    None => ("–".into(), "–".into(), "–".into(), "–".into(), "–".into()),
                };
                let detail = match c.verdict {
                    Verdict::Pass => "all gates hold".to_string(),
                    Verdict::Fail => c
                        .gate_failures
                        .iter()
                        .map(|g| format!("{}: {}", g.gate, g.message))
                        .collect::<Vec<_>>()
                        .join("; "),
                    Verdict::Error | Verdict::RigError => {
                        c.error.clone().unwrap_or_else(|| "(no message)".into())
                    }
                };
                ResultRow {
                    id: c.id.clone(),
                    verdict: c.verdict.as_str().to_string(),
                    fall,
                    score,
                    level,
                    p_crash,
                    status,
                    detail,
                }
            })
            .collect();

        let deviations = deviations(results);
        let credibility = credibility(results);
        let open_items = open_items(results, fmea, &traceability);

        let seeds = results
            .cases
            .iter()
            .map(|c| (c.id.clone(), c.seed))
            .collect();
        let versions = vec![
            format!("rflysat {}", meta.rflysat_version),
            format!("results format {}", meta.results_format),
            format!("fault catalog {}", meta.catalog),
        ];
        let conclusion = if counts.total == 0 {
            "No case was run: no evidence.".to_string()
        } else if counts.pass == counts.total && counts.not_run == 0 {
            format!("All {} cases passed every gate.", counts.total)
        } else {
            format!(
                "Not passed: {} of {} cases passed; {} failed, {} errored, {} rig error(s), {} not run.",
                counts.pass,
                counts.total + counts.not_run,
                counts.fail,
                counts.error,
                counts.rig_error,
                counts.not_run
            )
        };

        Certification {
            report_id: format!("{}-{}", meta.id, &sha[..12]),
            campaign_id: meta.id.clone(),
            campaign_name: meta.name.clone(),
            description: meta.description.clone(),
            date: None,
            results_sha256: sha,
            frames: frames(results).into_iter().map(str::to_string).collect(),
            modes,
            autopilot,
            simulator: format!(
                "rflysat {} (built-in 6-DOF multicopter model)",
                meta.rflysat_version
            ),
            catalog: meta.catalog.clone(),
            rigs,
            campaign_source: meta.source.clone(),
            campaign_sha256: meta.source_sha256.clone(),
            elos: vec![
                format!("A_exp = {} m²", meta.elos.exposed_area_m2),
                format!("P_pen = {}", meta.elos.penetration),
                format!(
                    "P_clos = {:e} per flight hour",
                    meta.elos.target_fatality_rate_per_h
                ),
                format!("η = {}", meta.assessment.eta),
                format!(
                    "P_mit ∈ {{{}}}",
                    meta.mitigations
                        .iter()
                        .map(|m| m.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                format!(
                    "districts: {}",
                    meta.densities
                        .iter()
                        .map(|d| format!("{} ({} /m²)", d.name, d.people_per_m2))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ],
            indicators: meta
                .assessment
                .indicators
                .iter()
                .map(|i| {
                    format!(
                        "{:?} axis {} weight {} target {}",
                        i.quantity, i.axis, i.weight, i.target
                    )
                    .to_lowercase()
                })
                .collect(),
            traceability,
            untraced_cases,
            matrix,
            excluded,
            gates,
            fall_rule,
            counts,
            results: results_rows,
            deviations,
            fmea_scale_note: fmea.scale_note().to_string(),
            fmea_table_md: fmea.markdown_table(),
            fmea_unassessed: fmea.unassessed_cases.clone(),
            credibility,
            open_items,
            reproduce: meta.reproduce.clone(),
            seeds,
            versions,
            digests,
            conclusion,
        }
    }
}

fn trace_rows(results: &Results) -> Vec<TraceRow> {
    let meta = &results.campaign;
    let items = meta
        .requirements
        .iter()
        .map(|t| ("requirement", t))
        .chain(meta.hazards.iter().map(|t| ("hazard", t)));
    items
        .map(|(kind, t)| TraceRow {
            kind,
            id: t.id.clone(),
            text: t.text.clone(),
            links: results
                .cases
                .iter()
                .filter(|c| c.traces.iter().any(|x| x == &t.id))
                .map(|c| TraceLink {
                    case: c.id.clone(),
                    faults: fault_list(c),
                    verdict: c.verdict.as_str().to_string(),
                    outcome: outcome_text(c),
                })
                .collect(),
        })
        .collect()
}

fn deviations(results: &Results) -> Vec<Deviation> {
    let mut out = Vec::new();
    for c in &results.cases {
        for a in &c.attempts {
            out.push(Deviation {
                case: c.id.clone(),
                kind: "retry",
                detail: format!("earlier attempt: {a}"),
            });
        }
        match c.verdict {
            Verdict::RigError => out.push(Deviation {
                case: c.id.clone(),
                kind: "rig error",
                detail: c.error.clone().unwrap_or_default(),
            }),
            Verdict::Error => out.push(Deviation {
                case: c.id.clone(),
                kind: "error",
                detail: c.error.clone().unwrap_or_default(),
            }),
            _ => {}
        }
        if let Some(a) = &c.assessment
            && a.fault_effective == Some(false)
        {
            let which: Vec<String> = a
                .effect_checks
                .iter()
                .filter(|e| !e.effective)
                .map(|e| format!("{}: {}", e.kind, e.evidence))
                .collect();
            out.push(Deviation {
                case: c.id.clone(),
                kind: "ineffective fault",
                detail: which.join("; "),
            });
        }
    }
    out
}

fn credibility(results: &Results) -> Vec<String> {
    let mut out = vec![
        "HIL/real-flight credibility (paper Eq. 7): none recorded — results.json carries no simulation-versus-real metrics (see `rflysat credibility`).".to_string(),
    ];
    let injected: Vec<_> = results
        .cases
        .iter()
        .filter_map(|c| c.assessment.as_ref())
        .filter(|a| a.fault_effective.is_some())
        .collect();
    if injected.is_empty() {
        out.push("Fault effect checks: none recorded.".into());
    } else {
        let effective = injected
            .iter()
            .filter(|a| a.fault_effective == Some(true))
            .count();
        out.push(format!(
            "Fault effect checks: {effective} of {} injected cases show every fault visibly acting.",
            injected.len()
        ));
    }
    out
}

fn open_items(results: &Results, fmea: &FmeaTable, trace: &[TraceRow]) -> Vec<String> {
    let mut out = Vec::new();
    for c in &results.cases {
        match c.verdict {
            Verdict::Fail => {
                let g: Vec<&str> = c.gate_failures.iter().map(|g| g.gate.as_str()).collect();
                out.push(format!("{}: failed gate(s) {}", c.id, g.join(", ")));
            }
            Verdict::Error | Verdict::RigError => out.push(format!(
                "{}: {} — no evidence; rerun after fixing: {}",
                c.id,
                c.verdict.as_str(),
                c.error.as_deref().unwrap_or("(no message)")
            )),
            Verdict::Pass => {}
        }
    }
    for r in fmea.high_priority() {
        out.push(format!(
            "FMEA AP H: {} / {} (O {} S {} D {}, RPN {}) — action required",
            r.component, r.failure_mode, r.o, r.s, r.d, r.rpn
        ));
    }
    for t in trace.iter().filter(|t| t.links.is_empty()) {
        out.push(format!("{} {}: no case tests it", t.kind, t.id));
    }
    out
}

/// Renders `certification.md` from the embedded template.
pub fn render_markdown(cert: &Certification) -> Result<String, minijinja::Error> {
    super::templates::environment()?
        .get_template("certification.md")?
        .render(minijinja::context! { c => minijinja::Value::from(minijinja::value::Serde(cert)) })
}
