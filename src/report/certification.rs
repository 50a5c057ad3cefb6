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
use super::summary::VerdictCounts;
use super::text::{fixed, percent};
use crate::results::CaseResult;
use crate::results::Verdict;
use crate::results::stream::ResultsStream;
use crate::results::{FallRuleKind, Mode};
use minijinja::Value;
use minijinja::value::{Enumerator, Object, ObjectRepr};
use serde::Serialize;
use std::sync::Arc;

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
    /// The penalty k P_crash used.
    pub k: String,
    pub status: String,
    pub detail: String,
}

/// One Monte Carlo family: its crash rate with the Wilson interval, and its gate.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyRow {
    pub family: String,
    pub frame: String,
    pub faults: String,
    pub flights: u64,
    pub errors: u64,
    pub crashes: u64,
    pub crash_rate: String,
    /// `[lo, hi]` at `confidence`.
    pub interval: String,
    pub confidence: String,
    /// `max_crash_rate_upper` bound, `–` when not gated.
    pub bound: String,
    /// `pass`, `fail`, `deferred to merge`, `not gated`.
    pub gate: String,
}

/// One safety-margin search.
#[derive(Debug, Clone, Serialize)]
pub struct SearchRow {
    pub name: String,
    pub frame: String,
    pub parameter: String,
    pub criterion: String,
    pub status: String,
    pub threshold: String,
    pub message: String,
}

/// A requirement, the hazards it mitigates, the gates that show it and its verdict.
#[derive(Debug, Clone, Serialize)]
pub struct RequirementRow {
    pub id: String,
    pub text: String,
    /// `HAZ-1 (text)` of each hazard it mitigates.
    pub hazards: Vec<String>,
    /// The gates it traces to (`every gate` when it names none).
    pub gates: String,
    pub cases: usize,
    /// `holds`, `fails`, `no evidence`, `not tested`.
    pub verdict: String,
    pub why: String,
}

/// The required-MTBF table (Eq. 6) by fault: one row per fault (family of cases with the same
/// faults), showing its worst case, rows worst first; one column per district × P_mit.
#[derive(Debug, Clone, Serialize)]
pub struct MtbfTable {
    /// Column headers `district ρ / P_mit m`.
    pub columns: Vec<String>,
    pub rows: Vec<MtbfTableRow>,
}

#[derive(Debug, Clone, Serialize)]
pub struct MtbfTableRow {
    pub faults: String,
    /// The case with the highest required MTBF, and how many cases the row stands for.
    pub worst_case: String,
    pub cases: usize,
    pub p_crash: String,
    pub k: String,
    pub claimed: String,
    /// Hours per column (`–` when missing), and `pass`/`fail`/`` against a claimed MTBF.
    pub hours: Vec<String>,
    pub classes: Vec<&'static str>,
}

/// Something that did not go as planned.
#[derive(Debug, Clone, Serialize)]
pub struct Deviation {
    pub case: String,
    pub kind: &'static str,
    pub detail: String,
}

/// The autopilot's own records of one case (PX4's console and ULogs), relative to the
/// report's folder.
#[derive(Debug, Clone, Serialize)]
pub struct AutopilotFiles {
    pub case: String,
    pub files: Vec<String>,
}

/// The whole report, ready for a template.
#[derive(Debug, Clone, Serialize)]
pub struct Certification {
    pub report_id: String,
    pub campaign_id: String,
    pub campaign_name: String,
    pub description: String,
    /// When the run ran (UTC, from run.json: results.json carries no wall clock).
    pub date: Option<String>,
    /// Which rflysat flew it: version, commit and binary SHA-256 (from run.json).
    pub rflysat: Vec<String>,
    /// Digests of the inputs the run read (campaign, catalog, frames), from run.json.
    pub inputs: Vec<super::provenance::InputDigest>,
    /// Requirement-level verdicts (requirement → gates → cases).
    pub requirements: Vec<RequirementRow>,
    /// The Eq. 6 MTBF table, one row per fault (family), worst first.
    pub mtbf: Option<MtbfTable>,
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
    /// The per-case lists (untraced cases, matrix, results, seeds) are not serialised with
    /// the report, nor held: templates read them row by row, each made from a pass over the
    /// cases ([`PerCase`], [`Certification::template_value`]).
    #[serde(skip)]
    pub untraced_cases: PerCase<String>,
    #[serde(skip)]
    pub matrix: PerCase<MatrixRow>,
    pub excluded: Vec<Excluded>,
    pub gates: Vec<String>,
    pub fall_rule: String,
    /// What score, level and P_crash measure (indicators, weights, η, k).
    pub measured: String,
    pub counts: VerdictCounts,
    #[serde(skip)]
    pub results: PerCase<ResultRow>,
    /// Cases whose rig kept the autopilot's own records (PX4 SITL rigs rflysat started).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub autopilot_files: Vec<AutopilotFiles>,
    pub families: Vec<FamilyRow>,
    pub searches: Vec<SearchRow>,
    /// Did the gate pass ([`crate::results::outcome::Outcome`])? And every failure, one line each.
    pub passed: bool,
    pub failures: Vec<String>,
    /// Family gates a shard deferred to the merge.
    pub deferred: Vec<String>,
    pub deviations: Vec<Deviation>,
    pub fmea_scale_note: String,
    pub fmea_table_md: String,
    pub fmea_unassessed: Vec<String>,
    pub credibility: Vec<String>,
    pub open_items: Vec<String>,
    pub reproduce: String,
    #[serde(skip)]
    pub seeds: PerCase<(String, u64)>,
    pub versions: Vec<String>,
    pub digests: Vec<Digest>,
    /// Overall conclusion in one sentence.
    pub conclusion: String,
}

/// The results table's row of a case.
pub fn result_row(c: &CaseResult) -> ResultRow {
    let (fall, score, level, p_crash, k, status) = match &c.assessment {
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
            a.penalty_k.to_string(),
            a.status_after_fault.clone().unwrap_or_else(|| "–".into()),
        ),
        None => (
            "–".into(),
            "–".into(),
            "–".into(),
            "–".into(),
            "–".into(),
            "–".into(),
        ),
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
        k,
        status,
        detail,
    }
}

/// The test matrix's row of a case.
pub fn matrix_row(c: &CaseResult) -> MatrixRow {
    MatrixRow {
        id: c.id.clone(),
        frame: c.frame.clone(),
        mode: mode_name(c.mode),
        faults: fault_list(c),
        seed: c.seed,
        traces: c.traces.join(", "),
        verdict: c.verdict.as_str().to_string(),
    }
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Sil => "sil",
        Mode::Hil => "hil",
    }
}

/// Every fault as the campaign named it, then what it is: `motor2_weak (motor_efficiency)`,
/// `noise (Accelerometer noise, 1E298)`, or `Accelerometer noise (1E298)` for a fault with no
/// campaign name; comma-separated; `none` without faults.
pub fn fault_list(c: &CaseResult) -> String {
    if c.faults.is_empty() {
        return "none".into();
    }
    c.faults
        .iter()
        .map(|f| {
            let key = f.key.as_deref().filter(|k| *k != f.name);
            match (key, &f.hex) {
                (Some(k), Some(h)) => format!("{k} ({}, {h})", f.name),
                (Some(k), None) => format!("{k} ({})", f.name),
                (None, Some(h)) => format!("{} ({h})", f.name),
                (None, None) => f.name.clone(),
            }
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

/// The firmware line of a HIL case whose rig reported its firmware (AUTOPILOT_VERSION).
fn firmware_line(c: &CaseResult) -> Option<String> {
    let (Some(rig), Some(run)) = (&c.rig, &c.rig_run) else {
        return None;
    };
    let v = run.firmware_version.as_ref()?;
    Some(match &run.firmware_git_hash {
        Some(h) => {
            format!("HIL: firmware {v} (git {h}) on rig {rig}, as the autopilot reported it")
        }
        None => format!("HIL: firmware {v} on rig {rig}, as the autopilot reported it"),
    })
}

impl Certification {
    /// Assembles the report. `results_sha256` is the hex SHA-256 of the results file's bytes
    /// (the report id); `digests` are the artifacts' digests (results first).
    pub fn build(
        results: &Arc<ResultsStream>,
        results_sha256: &str,
        fmea: &FmeaTable,
        digests: Vec<Digest>,
        provenance: &super::provenance::Provenance,
    ) -> Certification {
        let meta = &results.campaign;
        let sha = results_sha256.to_string();
        let outcome = crate::results::outcome::Outcome::of_stream(results);
        let counts = outcome.counts;

        // One pass for every tally of the cases this report keeps (modes, rigs, frames, the
        // firmware of HIL rigs, the autopilot's files, deviations, effect checks, the cases'
        // open items, each family's first case, the MTBF table's worst case per mode).
        let mut modes = Vec::new();
        let mut rigs: Vec<String> = Vec::new();
        let mut frames: Vec<String> = Vec::new();
        let mut untraced = 0;
        let mut firmware: Vec<String> = Vec::new();
        let mut autopilot_files = Vec::new();
        let mut deviations = Vec::new();
        let mut effects = EffectChecks::default();
        let mut case_items = Vec::new();
        let mut firsts = FamilyFirsts::of(results);
        let mut mtbf = MtbfGroups::default();
        for c in results.cases() {
            let m = mode_name(c.mode);
            if !modes.contains(&m) {
                modes.push(m);
            }
            for r in c.rig.iter() {
                if !rigs.contains(r) {
                    rigs.push(r.clone());
                }
            }
            if !frames.contains(&c.frame) {
                frames.push(c.frame.clone());
            }
            untraced += usize::from(c.traces.is_empty());
            if let Some(line) = firmware_line(&c)
                && !firmware.contains(&line)
            {
                firmware.push(line);
            }
            if let Some(run) = &c.rig_run
                && !run.artifacts.is_empty()
            {
                autopilot_files.push(AutopilotFiles {
                    case: c.id.clone(),
                    files: run.artifacts.clone(),
                });
            }
            case_deviations(&c, &mut deviations);
            effects.add(&c);
            if let Some(item) = case_open_item(&c) {
                case_items.push(item);
            }
            firsts.add(&c);
            mtbf.add(c);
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
            let seen = firmware;
            if seen.is_empty() {
                autopilot.push(
                    "HIL: the autopilot on the rig(s) below; firmware identity: none recorded in the results"
                        .to_string(),
                );
            }
            autopilot.extend(seen);
        }

        let traceability = trace_rows(results);
        let untraced_cases = PerCase::new(results, untraced, |c| {
            c.traces.is_empty().then(|| c.id.clone())
        });
        let matrix = PerCase::new(results, results.len(), |c| Some(matrix_row(c)));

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

        let gates = crate::results::gates::criteria(&meta.gates);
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

        let results_rows = PerCase::new(results, results.len(), |c| Some(result_row(c)));

        let families = family_rows(results, &firsts);
        let searches = search_rows(results);
        let credibility = credibility(&effects);
        let open_items = open_items(case_items, &outcome, fmea, &traceability);

        let seeds = PerCase::new(results, results.len(), |c| Some((c.id.clone(), c.seed)));
        let versions = vec![
            format!("rflysat {}", meta.rflysat_version),
            format!("results format {}", meta.results_format),
            format!("fault catalog {}", meta.catalog),
        ];
        let none = || "none recorded (no run.json next to the results)".to_string();
        let date = match (&provenance.started_utc, &provenance.finished_utc) {
            (Some(a), Some(b)) => Some(format!("{a} to {b} (run.json)")),
            (Some(a), None) => Some(format!("{a} (run.json)")),
            _ => None,
        };
        let rflysat = vec![
            format!(
                "version {}",
                provenance
                    .rflysat_version
                    .clone()
                    .unwrap_or_else(|| meta.rflysat_version.clone())
            ),
            format!(
                "commit {}",
                provenance.rflysat_commit.clone().unwrap_or_else(none)
            ),
            format!(
                "binary SHA-256 {}",
                provenance.binary_sha256.clone().unwrap_or_else(none)
            ),
        ];
        let requirements = requirement_rows(results, &outcome);
        let mtbf = mtbf.table(results);
        let conclusion = conclusion(&outcome, results);
        let failures = outcome.failures.iter().map(|f| f.line()).collect();
        let deferred = outcome
            .deferred
            .iter()
            .map(|d| format!("{}: {} {}", d.family, d.gate, d.message))
            .collect();

        Certification {
            report_id: format!("{}-{}", meta.id, &sha[..12]),
            campaign_id: meta.id.clone(),
            campaign_name: meta.name.clone(),
            description: meta.description.clone(),
            date,
            rflysat,
            inputs: provenance.inputs.clone(),
            requirements,
            mtbf,
            results_sha256: sha,
            frames,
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
                    let against = i.against_text();
                    format!(
                        "{} axis {} weight {} {against}",
                        format!("{:?}", i.quantity).to_lowercase(),
                        i.axis,
                        i.weight
                    )
                })
                .collect(),
            traceability,
            untraced_cases,
            matrix,
            excluded,
            gates,
            fall_rule,
            measured: meta.assessment.measured_text(),
            counts,
            results: results_rows,
            autopilot_files,
            families,
            searches,
            passed: outcome.passed(),
            failures,
            deferred,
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

/// Requirement-level verdicts: a requirement holds when every case tracing to it was flown
/// and none broke a gate the requirement traces to (its `gates`, or every gate when it names
/// none), and no Monte Carlo family of its cases broke `max_crash_rate_upper` when that gate
/// is one of them.
fn requirement_rows(
    results: &ResultsStream,
    outcome: &crate::results::outcome::Outcome,
) -> Vec<RequirementRow> {
    use crate::results::outcome::Subject;
    let meta = &results.campaign;
    meta.requirements
        .iter()
        .map(|r| {
            let applies = |gate: &str| r.gates.is_empty() || r.gates.iter().any(|g| g == gate);
            // The ids of the cases tracing to it (bounded by the traced cases).
            let mut cases: std::collections::HashSet<String> = std::collections::HashSet::new();
            let mut broke = Vec::new();
            let mut no_evidence = Vec::new();
            for c in results
                .cases()
                .filter(|c| c.traces.iter().any(|t| t == &r.id))
            {
                cases.insert(c.id.clone());
                match c.verdict {
                    Verdict::Error | Verdict::RigError => no_evidence.push(c.id.clone()),
                    _ => {
                        for g in c.gate_failures.iter().filter(|g| applies(&g.gate)) {
                            broke.push(format!("{} broke {}", c.id, g.gate));
                        }
                    }
                }
            }
            for f in outcome
                .failures
                .iter()
                .filter(|f| f.subject == Subject::MonteCarlo && applies(&f.gate))
            {
                let family = results.monte_carlo.iter().find(|m| m.family == f.id);
                if family.is_some_and(|m| m.case_ids.iter().any(|id| cases.contains(id))) {
                    broke.push(format!("family {} broke {}", f.id, f.gate));
                }
            }
            let (verdict, why) = if cases.is_empty() {
                ("not tested", "no case traces to it".to_string())
            } else if !broke.is_empty() {
                ("fails", broke.join("; "))
            } else if !no_evidence.is_empty() {
                (
                    "no evidence",
                    format!("errored, no verdict: {}", no_evidence.join(", ")),
                )
            } else {
                (
                    "holds",
                    format!("{} case(s), none broke a gate it traces to", cases.len()),
                )
            };
            RequirementRow {
                id: r.id.clone(),
                text: r.text.clone(),
                hazards: r
                    .hazards
                    .iter()
                    .map(|h| match meta.hazards.iter().find(|x| &x.id == h) {
                        Some(x) => format!("{h} ({})", x.text),
                        None => h.clone(),
                    })
                    .collect(),
                gates: if r.gates.is_empty() {
                    "every gate".into()
                } else {
                    r.gates.join(", ")
                },
                cases: cases.len(),
                verdict: verdict.into(),
                why,
            }
        })
        .collect()
}

/// The worst required MTBF of a case (any column).
fn mtbf_worst(c: &CaseResult) -> f64 {
    c.assessment.as_ref().map_or(f64::NEG_INFINITY, |a| {
        a.mtbf_required_h
            .iter()
            .map(|r| r.hours)
            .fold(f64::NEG_INFINITY, f64::max)
    })
}

/// A failure mode is the faults with their effects (two faults of one kind with other
/// parameters are two rows); the label adds the effects only where names alone are ambiguous.
fn failure_mode(c: &CaseResult) -> String {
    let e: Vec<_> = c
        .faults
        .iter()
        .map(|f| (&f.key, &f.name, &f.effects))
        .collect();
    serde_json::to_string(&e).unwrap_or_default()
}

/// Per failure mode: its label, its first case's effects, how many cases, and its worst
/// case (the last of equal ones, as `max_by` picks).
struct MtbfGroup {
    mode: String,
    label: String,
    effects: String,
    cases: usize,
    worst: CaseResult,
}

/// The MTBF table's failure modes, gathered a case at a time (one worst case per mode).
#[derive(Default)]
struct MtbfGroups {
    groups: Vec<MtbfGroup>,
}

impl MtbfGroups {
    /// Counts a case with a required MTBF in its failure mode; keeps it if it is the worst.
    fn add(&mut self, c: CaseResult) {
        if c.assessment
            .as_ref()
            .is_none_or(|a| a.mtbf_required_h.is_empty())
        {
            return;
        }
        let m = failure_mode(&c);
        match self.groups.iter_mut().find(|g| g.mode == m) {
            Some(g) => {
                g.cases += 1;
                if mtbf_worst(&c).total_cmp(&mtbf_worst(&g.worst)) != std::cmp::Ordering::Less {
                    g.worst = c;
                }
            }
            None => self.groups.push(MtbfGroup {
                mode: m,
                label: fault_list(&c),
                effects: c
                    .faults
                    .iter()
                    .flat_map(|f| &f.effects)
                    .map(|k| serde_json::to_string(k).unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join(", "),
                cases: 1,
                worst: c,
            }),
        }
    }

    /// The Eq. 6 table by fault: cases with the same faults are one row, shown by their
    /// worst case (the highest required MTBF in any column); rows worst first, so the table
    /// stays one line per failure mode however many cases (seeds, frames) the campaign flies.
    fn table(self, results: &ResultsStream) -> Option<MtbfTable> {
        use crate::basics::num::hours_text;
        let meta = &results.campaign;
        if meta.densities.is_empty() || meta.mitigations.is_empty() {
            return None;
        }
        let mut columns = Vec::new();
        let mut keys = Vec::new();
        for d in &meta.densities {
            for m in &meta.mitigations {
                columns.push(format!("{} ({} /m²), P_mit {m}", d.name, d.people_per_m2));
                keys.push((d.name.as_str(), *m));
            }
        }
        let groups = self.groups;
        let labels: Vec<String> = groups
            .iter()
            .map(|g| {
                let ambiguous = groups.iter().filter(|x| x.label == g.label).count() > 1;
                if ambiguous {
                    format!("{} {}", g.label, g.effects)
                } else {
                    g.label.clone()
                }
            })
            .collect();
        if groups.is_empty() {
            return None;
        }
        let mut rows: Vec<(f64, MtbfTableRow)> = groups
            .into_iter()
            .zip(labels)
            .filter_map(|(g, faults)| {
                let cases = g.cases;
                let w = &g.worst;
                let a = w.assessment.as_ref()?;
                let mut hours = Vec::new();
                let mut classes = Vec::new();
                for (d, m) in &keys {
                    match a
                        .mtbf_required_h
                        .iter()
                        .find(|r| r.district == *d && r.mitigation == *m)
                    {
                        Some(r) => {
                            hours.push(hours_text(r.hours));
                            classes.push(match r.passed {
                                Some(true) => "pass",
                                Some(false) => "fail",
                                None => "",
                            });
                        }
                        None => {
                            hours.push("–".into());
                            classes.push("");
                        }
                    }
                }
                Some((
                    mtbf_worst(w),
                    MtbfTableRow {
                        faults,
                        worst_case: w.id.clone(),
                        cases,
                        p_crash: percent(a.p_crash),
                        k: a.penalty_k.to_string(),
                        claimed: a.claimed_mtbf_h.map_or_else(|| "–".into(), hours_text),
                        hours,
                        classes,
                    },
                ))
            })
            .collect();
        rows.sort_by(|a, b| b.0.total_cmp(&a.0));
        Some(MtbfTable {
            columns,
            rows: rows.into_iter().map(|(_, r)| r).collect(),
        })
    }
}

/// The overall conclusion, from the gate's outcome: what passed, and everything that did not.
fn conclusion(outcome: &crate::results::outcome::Outcome, results: &ResultsStream) -> String {
    let c = &outcome.counts;
    if c.total == 0 && results.monte_carlo.is_empty() && results.searches.is_empty() {
        return "No case was run: no evidence.".to_string();
    }
    if outcome.passed() {
        let mut s = format!("All {} cases passed every gate", c.total);
        if outcome.families_gated > 0 {
            s.push_str(&format!(
                "; all {} Monte Carlo families kept the crash-rate bound",
                outcome.families_gated
            ));
        }
        if outcome.searches > 0 {
            s.push_str(&format!(
                "; all {} searches found a threshold",
                outcome.searches
            ));
        }
        if !outcome.deferred.is_empty() {
            s.push_str(&format!(
                "; {} Monte Carlo family gate(s) deferred to the merge of the shards (not decided here)",
                outcome.deferred.len()
            ));
        }
        return s + ".";
    }
    let mut parts = vec![format!(
        "{} of {} cases passed; {} failed, {} errored, {} rig error(s), {} not run",
        c.pass,
        c.total + c.not_run,
        c.fail,
        c.error,
        c.rig_error,
        c.not_run
    )];
    if outcome.families_failed > 0 {
        parts.push(format!(
            "{} of {} Monte Carlo families broke max_crash_rate_upper",
            outcome.families_failed, outcome.families_gated
        ));
    }
    if outcome.searches_failed > 0 {
        parts.push(format!(
            "{} of {} searches found no threshold",
            outcome.searches_failed, outcome.searches
        ));
    }
    // Cases not run are counted above; missing shards or cases are said as they are.
    for f in outcome
        .failures
        .iter()
        .filter(|f| f.subject == crate::results::outcome::Subject::Run && f.gate != "not_run")
    {
        parts.push(f.message.clone());
    }
    format!("Not passed: {}.", parts.join("; "))
}

/// The fault list of each Monte Carlo family's first case, filled case by case.
struct FamilyFirsts<'a> {
    firsts: std::collections::HashMap<&'a str, Option<String>>,
}

impl<'a> FamilyFirsts<'a> {
    fn of(results: &'a ResultsStream) -> FamilyFirsts<'a> {
        FamilyFirsts {
            firsts: results
                .monte_carlo
                .iter()
                .filter_map(|f| Some((f.case_ids.first()?.as_str(), None)))
                .collect(),
        }
    }

    fn add(&mut self, c: &CaseResult) {
        if let Some(slot) = self.firsts.get_mut(c.id.as_str())
            && slot.is_none()
        {
            *slot = Some(fault_list(c));
        }
    }
}

fn family_rows(results: &ResultsStream, firsts: &FamilyFirsts) -> Vec<FamilyRow> {
    let firsts = &firsts.firsts;
    results
        .monte_carlo
        .iter()
        .map(|f| FamilyRow {
            family: f.family.clone(),
            frame: f.frame.clone(),
            // As every other table names faults (campaign key, then what it is), from the
            // family's first case; its own list of names if that case is not in the results.
            faults: match f
                .case_ids
                .first()
                .and_then(|id| firsts.get(id.as_str()).cloned().flatten())
            {
                Some(faults) => faults,
                None if f.faults.is_empty() => "none".into(),
                None => f.faults.join(", "),
            },
            flights: f.flights,
            errors: f.errors,
            crashes: f.crashes,
            crash_rate: fixed(f.crash_rate, 4),
            interval: format!(
                "[{}, {}]",
                fixed(f.crash_rate_interval.lo, 4),
                fixed(f.crash_rate_interval.hi, 4)
            ),
            confidence: format!("{} %", (f.confidence * 100.0).round()),
            bound: f
                .max_crash_rate_upper
                .map_or_else(|| "–".into(), |b| b.to_string()),
            gate: match (f.max_crash_rate_upper, f.gate_deferred, f.gate_passed) {
                (None, _, _) => "not gated",
                (Some(_), true, _) => "deferred to merge",
                (Some(_), false, Some(true)) => "pass",
                (Some(_), false, _) => "fail",
            }
            .into(),
        })
        .collect()
}

fn search_rows(results: &ResultsStream) -> Vec<SearchRow> {
    results
        .searches
        .iter()
        .map(|s| SearchRow {
            name: s.name.clone(),
            frame: s.frame.clone(),
            parameter: format!("{} of {}", s.parameter, s.fault),
            criterion: s.criterion.clone(),
            status: s.status.clone(),
            threshold: s.threshold.map_or_else(|| "–".into(), |t| t.to_string()),
            message: s.message.clone(),
        })
        .collect()
}

fn trace_rows(results: &ResultsStream) -> Vec<TraceRow> {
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
            // A hazard is tested by the cases tracing to it and by those tracing to a
            // requirement that mitigates it (`hazards:` of the requirement).
            links: results
                .cases()
                .filter(|c| {
                    c.traces.iter().any(|x| {
                        x == &t.id
                            || (kind == "hazard"
                                && meta
                                    .requirements
                                    .iter()
                                    .any(|r| &r.id == x && r.hazards.contains(&t.id)))
                    })
                })
                .map(|c| TraceLink {
                    case: c.id.clone(),
                    faults: fault_list(&c),
                    verdict: c.verdict.as_str().to_string(),
                    outcome: outcome_text(&c),
                })
                .collect(),
        })
        .collect()
}

/// A case's deviations (retries, errors, ineffective faults), appended to `out`.
fn case_deviations(c: &CaseResult, out: &mut Vec<Deviation>) {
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

/// How many cases had their faults' effects checked, and in how many every fault acted.
#[derive(Default)]
struct EffectChecks {
    injected: usize,
    effective: usize,
}

impl EffectChecks {
    fn add(&mut self, c: &CaseResult) {
        if let Some(e) = c.assessment.as_ref().and_then(|a| a.fault_effective) {
            self.injected += 1;
            self.effective += usize::from(e);
        }
    }
}

fn credibility(checks: &EffectChecks) -> Vec<String> {
    let mut out = vec![
        "HIL/real-flight credibility (paper Eq. 7): none recorded — results.json carries no simulation-versus-real metrics (see `rflysat credibility`).".to_string(),
    ];
    let (injected, effective) = (checks.injected, checks.effective);
    if injected == 0 {
        out.push("Fault effect checks: none recorded.".into());
    } else {
        out.push(format!(
            "Fault effect checks: {effective} of {injected} injected cases show every fault visibly acting.",
        ));
    }
    out
}

/// A case's open item: a failed gate, or an error that left no evidence.
fn case_open_item(c: &CaseResult) -> Option<String> {
    match c.verdict {
        Verdict::Fail => {
            let g: Vec<&str> = c.gate_failures.iter().map(|g| g.gate.as_str()).collect();
            Some(format!("{}: failed gate(s) {}", c.id, g.join(", ")))
        }
        Verdict::Error | Verdict::RigError => Some(format!(
            "{}: {} — no evidence; rerun after fixing: {}",
            c.id,
            c.verdict.as_str(),
            c.error.as_deref().unwrap_or("(no message)")
        )),
        Verdict::Pass => None,
    }
}

/// The open items: the cases' own (`case_items`, in campaign order), then the rest.
fn open_items(
    case_items: Vec<String>,
    outcome: &crate::results::outcome::Outcome,
    fmea: &FmeaTable,
    trace: &[TraceRow],
) -> Vec<String> {
    let mut out = case_items;
    for f in outcome
        .failures
        .iter()
        .filter(|f| f.subject != crate::results::outcome::Subject::Case)
    {
        out.push(f.line().trim_start_matches("FAIL ").to_string());
    }
    for d in &outcome.deferred {
        out.push(format!(
            "monte carlo {}: gate {} deferred to the merge of the shards — decide it there",
            d.family, d.gate
        ));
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
        .render(minijinja::context! { c => cert.template_value() })
}

impl Certification {
    /// The report as the templates see it: every field, the per-case lists served a row at
    /// a time (each row made a template value when the template reaches it, then dropped);
    /// a template value of the whole report held a copy of every row (~1.2 KB a case).
    pub fn template_value(&self) -> Value {
        Value::from_object(TemplateView {
            rest: Value::from(minijinja::value::Serde(self)),
            untraced_cases: self.untraced_cases.clone(),
            matrix: self.matrix.clone(),
            results: self.results.clone(),
            seeds: self.seeds.clone(),
        })
    }
}

/// [`Certification::template_value`]: the report's other fields as one template value, its
/// per-case lists served from passes over the cases.
#[derive(Debug)]
struct TemplateView {
    rest: Value,
    untraced_cases: PerCase<String>,
    matrix: PerCase<MatrixRow>,
    results: PerCase<ResultRow>,
    seeds: PerCase<(String, u64)>,
}

impl Object for TemplateView {
    fn get_value(self: &Arc<Self>, key: &Value) -> Option<Value> {
        Some(match key.as_str()? {
            "untraced_cases" => self.untraced_cases.value(),
            "matrix" => self.matrix.value(),
            "results" => self.results.value(),
            "seeds" => self.seeds.value(),
            k => return self.rest.get_attr(k).ok().filter(|v| !v.is_undefined()),
        })
    }
}

/// A per-case list of the report: the row `row` makes of each case it keeps, made from a
/// pass over the cases when it is read, so the list is never held whole.
pub struct PerCase<T> {
    cases: Arc<ResultsStream>,
    row: fn(&CaseResult) -> Option<T>,
    len: usize,
}

impl<T> Clone for PerCase<T> {
    fn clone(&self) -> Self {
        PerCase {
            cases: self.cases.clone(),
            row: self.row,
            len: self.len,
        }
    }
}

impl<T> std::fmt::Debug for PerCase<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PerCase({} rows)", self.len)
    }
}

impl<T> PerCase<T> {
    /// The list of the `len` rows `row` makes of `cases`.
    fn new(cases: &Arc<ResultsStream>, len: usize, row: fn(&CaseResult) -> Option<T>) -> Self {
        PerCase {
            cases: cases.clone(),
            row,
            len,
        }
    }

    /// Rows in the list.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// A pass over the rows.
    pub fn iter(&self) -> impl Iterator<Item = T> + '_ {
        let row = self.row;
        self.cases.cases().filter_map(move |c| row(&c))
    }
}

impl<T: Serialize + Send + Sync + 'static> PerCase<T> {
    /// The list as a template value: a sequence of known length whose rows become template
    /// values one at a time, from a pass over the cases each time a template walks it.
    fn value(&self) -> Value {
        Value::from_object(self.clone())
    }
}

impl<T: Serialize + Send + Sync + 'static> Object for PerCase<T> {
    fn repr(self: &Arc<Self>) -> ObjectRepr {
        ObjectRepr::Iterable
    }
    fn enumerate(self: &Arc<Self>) -> Enumerator {
        let row = self.row;
        let rows = self
            .cases
            .cases_owned()
            .filter_map(move |c| row(&c))
            .map(|r| Value::from(minijinja::value::Serde(r)));
        Enumerator::Iter(Box::new(Counted {
            rows,
            left: self.len,
        }))
    }
    fn enumerator_len(self: &Arc<Self>) -> Option<usize> {
        Some(self.len)
    }
}

/// An iterator that knows how many items are left (what templates read as its length).
struct Counted<I> {
    rows: I,
    left: usize,
}

impl<I: Iterator> Iterator for Counted<I> {
    type Item = I::Item;
    fn next(&mut self) -> Option<I::Item> {
        let r = self.rows.next()?;
        self.left = self.left.saturating_sub(1);
        Some(r)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.left, Some(self.left))
    }
}

/// [`render_markdown`] written straight to `w` as it is rendered (no copy of the report in
/// memory).
pub fn write_markdown(
    cert: &Certification,
    w: &mut dyn std::io::Write,
) -> Result<(), minijinja::Error> {
    super::templates::environment()?
        .get_template("certification.md")?
        .render_captured_to(minijinja::context! { c => cert.template_value() }, w)
        .map(|_| ())
}
