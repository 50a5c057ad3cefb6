//! The gate: the one outcome of a results file.
//!
//! [`Outcome::of`] lists every failure a results file holds — a case that broke a gate or
//! errored, a Monte Carlo family whose crash-rate bound broke `max_crash_rate_upper`, a search
//! that found no threshold, cases that were planned but are in no result — and decides the
//! exit code from them. `run`, `merge`, `gate` and `report` take their exit code from it, and
//! every reporter (terminal summary, JUnit, HTML, certification report) lists the same
//! failures, so no report can pass what another fails.
//!
//! A shard (`--shard K/N`) holds only some seeds of a family: its family gates are recorded as
//! *deferred* (see [`crate::montecarlo::defer_gates`]), not decided, and `merge` decides them
//! over every seed.

use crate::basics::diag::{Diagnostic, EXIT_GATE_FAILED, EXIT_INFRA, EXIT_OK};
use crate::campaign::Campaign;
use crate::results::Results;
use crate::results::Verdict;
use serde::Serialize;

/// How many cases got each verdict, and how many were planned but not reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct VerdictCounts {
    pub total: usize,
    pub pass: usize,
    pub fail: usize,
    pub error: usize,
    pub rig_error: usize,
    /// Selected cases with no result (a `--fail-fast` stop or an interrupted run).
    pub not_run: usize,
    /// Cases of the campaign the filter or shard left out.
    pub filtered_out: usize,
}

impl VerdictCounts {
    pub fn of(results: &Results) -> VerdictCounts {
        let mut c = VerdictCounts {
            total: results.cases.len(),
            ..Default::default()
        };
        for r in &results.cases {
            match r.verdict {
                Verdict::Pass => c.pass += 1,
                Verdict::Fail => c.fail += 1,
                Verdict::Error => c.error += 1,
                Verdict::RigError => c.rig_error += 1,
            }
        }
        let meta = &results.campaign;
        c.not_run = meta.cases_selected.saturating_sub(results.cases.len());
        c.filtered_out = meta.cases_in_campaign.saturating_sub(meta.cases_selected);
        c
    }
}

/// What a failure is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Subject {
    /// One case (`id` = case id).
    Case,
    /// A Monte Carlo family (`id` = family name).
    MonteCarlo,
    /// A safety-margin search (`id` = `name [frame]`).
    Search,
    /// The run as a whole: cases or shards missing (`id` = campaign id).
    Run,
}

impl Subject {
    /// The word the terminal summary puts before the id.
    pub fn label(self) -> &'static str {
        match self {
            Subject::Case => "case",
            Subject::MonteCarlo => "monte carlo",
            Subject::Search => "search",
            Subject::Run => "run",
        }
    }
}

/// One thing that keeps the results from passing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    pub subject: Subject,
    pub id: String,
    /// The gate that broke (`no_fall`, `max_crash_rate_upper`, ...), or what went wrong
    /// instead (`error`, `rig-error`, `search`, `not_run`, `missing_shards`, `missing_cases`).
    pub gate: String,
    /// What broke it, with the numbers.
    pub message: String,
}

impl Failure {
    /// `FAIL case RT002: gate no_fall: the vehicle fell ...` — one line of the summary.
    pub fn line(&self) -> String {
        let word = match self.gate.as_str() {
            "error" => "ERROR",
            "rig-error" => "RIG-ERROR",
            _ => "FAIL",
        };
        match self.subject {
            Subject::Case if word != "FAIL" => format!("{word} {}: {}", self.id, self.message),
            Subject::Case => format!("FAIL {}: gate {}: {}", self.id, self.gate, self.message),
            Subject::Search => format!("FAIL search {}: {}", self.id, self.message),
            Subject::Run => format!("FAIL run: {}", self.message),
            Subject::MonteCarlo => format!(
                "FAIL monte carlo {}: gate {}: {}",
                self.id, self.gate, self.message
            ),
        }
    }
}

/// A family gate a shard recorded and left to `merge`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Deferred {
    pub family: String,
    pub gate: String,
    pub message: String,
}

/// The outcome of a results file: its failures, deferred family gates, counts and exit code.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub counts: VerdictCounts,
    /// Every failure, cases first (campaign order), then families, searches, the run.
    pub failures: Vec<Failure>,
    /// Family gates deferred to `merge` (only in a shard's results).
    pub deferred: Vec<Deferred>,
    /// Monte Carlo families and searches checked, and how many of each failed.
    pub families_gated: usize,
    pub families_failed: usize,
    pub searches: usize,
    pub searches_failed: usize,
    /// 3 if a rig failed (no verdict), else 1 if anything failed, else 0.
    pub code: u8,
}

/// `crash rate 3/20 = 0.1500, Wilson 95 % [0.0524, 0.3604]` for a family.
pub fn crash_rate_text(f: &crate::montecarlo::FamilyResult) -> String {
    format!(
        "crash rate {}/{} = {:.4}, Wilson {} % [{:.4}, {:.4}]",
        f.crashes,
        f.flights,
        f.crash_rate,
        (f.confidence * 100.0).round(),
        f.crash_rate_interval.lo,
        f.crash_rate_interval.hi
    )
}

/// Suffix `merge --allow-missing-shards` puts after the shards it holds (`1,3/3 merged`).
pub const PARTIAL_MERGE: &str = " merged";

/// The shard spelling of results: `Some((present, n, merged))` for a shard `K/N` or a partial
/// merge `1,3/3 merged`.
fn shards(spec: &str) -> Option<(Vec<u64>, u64, bool)> {
    let (spec, merged) = match spec.strip_suffix(PARTIAL_MERGE) {
        Some(s) => (s, true),
        None => (spec, false),
    };
    let (ks, n) = spec.split_once('/')?;
    let n: u64 = n.trim().parse().ok()?;
    let ks: Option<Vec<u64>> = ks.split(',').map(|k| k.trim().parse().ok()).collect();
    let ks = ks?;
    let merged = merged || ks.len() > 1;
    Some((ks, n, merged))
}

impl Outcome {
    /// The outcome of `results`, from the results alone.
    pub fn of(results: &Results) -> Outcome {
        let counts = VerdictCounts::of(results);
        let meta = &results.campaign;
        let mut failures = Vec::new();
        for c in &results.cases {
            match c.verdict {
                Verdict::Pass => {}
                Verdict::Fail => {
                    for g in &c.gate_failures {
                        failures.push(Failure {
                            subject: Subject::Case,
                            id: c.id.clone(),
                            gate: g.gate.clone(),
                            message: g.message.clone(),
                        });
                    }
                    if c.gate_failures.is_empty() {
                        failures.push(Failure {
                            subject: Subject::Case,
                            id: c.id.clone(),
                            gate: "fail".into(),
                            message: "verdict fail with no gate recorded".into(),
                        });
                    }
                }
                Verdict::Error | Verdict::RigError => failures.push(Failure {
                    subject: Subject::Case,
                    id: c.id.clone(),
                    gate: c.verdict.as_str().into(),
                    message: c.error.clone().unwrap_or_else(|| "(no message)".into()),
                }),
            }
        }

        let shard = meta.shard.as_deref().and_then(shards);
        let is_single_shard = shard.as_ref().is_some_and(|(_, _, merged)| !merged);
        let mut deferred = Vec::new();
        let mut families_gated = 0;
        let mut families_failed = 0;
        for f in &results.monte_carlo {
            let Some(bound) = f.max_crash_rate_upper else {
                continue;
            };
            if f.gate_deferred {
                let message = format!(
                    "deferred to merge: this shard flew {} of the family's seeds ({})",
                    f.flights,
                    crash_rate_text(f)
                );
                if is_single_shard {
                    deferred.push(Deferred {
                        family: f.family.clone(),
                        gate: "max_crash_rate_upper".into(),
                        message,
                    });
                } else {
                    families_gated += 1;
                    families_failed += 1;
                    failures.push(Failure {
                        subject: Subject::MonteCarlo,
                        id: f.family.clone(),
                        gate: "max_crash_rate_upper".into(),
                        message: format!("not decided: {message}"),
                    });
                }
                continue;
            }
            families_gated += 1;
            if f.gate_passed != Some(true) {
                families_failed += 1;
                let why = if f.flights == 0 {
                    format!("no flight assessed ({} errored)", f.errors)
                } else {
                    format!(
                        "{}: upper {:.4} > {bound}",
                        crash_rate_text(f),
                        f.crash_rate_interval.hi
                    )
                };
                failures.push(Failure {
                    subject: Subject::MonteCarlo,
                    id: f.family.clone(),
                    gate: "max_crash_rate_upper".into(),
                    message: why,
                });
            }
        }

        let mut searches_failed = 0;
        for s in &results.searches {
            if s.status != "found" {
                searches_failed += 1;
                failures.push(Failure {
                    subject: Subject::Search,
                    id: format!("{} [{}]", s.name, s.frame),
                    gate: "search".into(),
                    message: format!("{}: {}", s.status, s.message),
                });
            }
        }

        let run = |gate: &str, message: String| Failure {
            subject: Subject::Run,
            id: meta.id.clone(),
            gate: gate.into(),
            message,
        };
        if counts.not_run > 0 {
            failures.push(run(
                "not_run",
                format!(
                    "{} of the {} selected cases were not run (e.g. --fail-fast stopped the run)",
                    counts.not_run, meta.cases_selected
                ),
            ));
        }
        let missing = meta.cases_in_campaign.saturating_sub(results.cases.len());
        match &shard {
            Some((present, n, true)) => {
                let absent: Vec<String> = (1..=*n)
                    .filter(|k| !present.contains(k))
                    .map(|k| format!("{k}/{n}"))
                    .collect();
                failures.push(run(
                    "missing_shards",
                    format!(
                        "shard {} missing: {missing} of the campaign's {} cases were not run",
                        absent.join(", "),
                        meta.cases_in_campaign
                    ),
                ));
            }
            Some(_) => {}
            None if meta.filter.is_none() && missing > counts.not_run => failures.push(run(
                "missing_cases",
                format!(
                    "{} of the campaign's {} cases are in no result",
                    missing - counts.not_run,
                    meta.cases_in_campaign
                ),
            )),
            None => {}
        }

        let code = if results.cases.iter().any(|c| c.verdict == Verdict::RigError) {
            EXIT_INFRA
        } else if !failures.is_empty() {
            EXIT_GATE_FAILED
        } else {
            EXIT_OK
        };
        Outcome {
            counts,
            failures,
            deferred,
            families_gated,
            families_failed,
            searches: results.searches.len(),
            searches_failed,
            code,
        }
    }

    /// Did everything pass (exit 0)?
    pub fn passed(&self) -> bool {
        self.code == EXIT_OK
    }

    /// One sentence: the verdict and every count that went into it.
    pub fn headline(&self) -> String {
        let c = &self.counts;
        let verdict = match self.code {
            EXIT_OK => "gate passed",
            EXIT_INFRA => "gate incomplete (rig errors)",
            _ => "gate failed",
        };
        let mut parts = vec![format!(
            "{} cases ({} pass, {} fail, {} error, {} rig error{})",
            c.total,
            c.pass,
            c.fail,
            c.error,
            c.rig_error,
            if c.not_run > 0 {
                format!(", {} not run", c.not_run)
            } else {
                String::new()
            }
        )];
        if self.families_gated > 0 {
            parts.push(format!(
                "{} of {} Monte Carlo families failed max_crash_rate_upper",
                self.families_failed, self.families_gated
            ));
        }
        if !self.deferred.is_empty() {
            parts.push(format!(
                "{} Monte Carlo family gate(s) deferred to merge",
                self.deferred.len()
            ));
        }
        if self.searches > 0 {
            parts.push(format!(
                "{} of {} searches found no threshold",
                self.searches_failed, self.searches
            ));
        }
        let run: Vec<&str> = self
            .failures
            .iter()
            .filter(|f| f.subject == Subject::Run)
            .map(|f| f.message.as_str())
            .collect();
        if !run.is_empty() {
            parts.push(run.join("; "));
        }
        format!("{verdict}: {}", parts.join("; "))
    }

    /// The summary: a line per failure, a line per deferred gate, then the headline.
    pub fn lines(&self) -> Vec<String> {
        let mut out: Vec<String> = self.failures.iter().map(Failure::line).collect();
        for d in &self.deferred {
            out.push(format!(
                "DEFERRED monte carlo {}: gate {}: {}",
                d.family, d.gate, d.message
            ));
        }
        out.push(self.headline());
        out
    }
}

/// A campaign that passed [`check_campaign`], with its warnings.
pub struct Checked {
    pub campaign: Campaign,
    pub warnings: Vec<Diagnostic>,
}

/// Load a campaign for flying: [`crate::campaign::load`], then [`check_campaign`]. `Err`
/// holds every problem, located.
pub fn load_campaign(path: &std::path::Path) -> Result<Checked, Vec<Diagnostic>> {
    let text = crate::basics::yaml::read_text(path).map_err(|d| vec![d])?;
    let campaign = crate::campaign::parse_str(&text, path)?;
    let (errors, warnings) = check_campaign(&campaign, &text);
    if errors.is_empty() {
        Ok(Checked { campaign, warnings })
    } else {
        Err(errors)
    }
}

/// Evidence settings that cannot produce a verdict on this campaign: a switched-on gate that
/// cannot fail (see [`crate::assess::gates::GateDef::cannot_fail`]), ELOS parameters or a
/// claimed MTBF with no population to weigh them. Returns (errors, warnings); the one warning
/// is a campaign with no gate at all, whose every flown case passes. `text` is the campaign
/// file's text, to locate each problem at its key.
pub fn check_campaign(campaign: &Campaign, text: &str) -> (Vec<Diagnostic>, Vec<Diagnostic>) {
    let file = &campaign.source;
    let mut errors = Vec::new();
    for (gate, why) in crate::assess::gates::cannot_fail(campaign) {
        let (line, col) = locate(text, "gates", Some(gate));
        errors.push(Diagnostic::new(
            file,
            line,
            col,
            format!("gates.{gate}: {why}"),
        ));
    }
    if campaign.densities.is_empty() {
        if let Some((line, col)) = block(text, "elos") {
            errors.push(Diagnostic::new(
                file,
                line,
                col,
                "elos: no `population` to weigh it: the ELOS parameters change no result \
                 (add `population: [{name: DISTRICT, people_per_m2: RHO}]` and `mitigations`)",
            ));
        }
        if campaign
            .cases
            .iter()
            .any(|c| c.faults.iter().any(|f| f.fmea.mtbf_h.is_some()))
        {
            let (line, col) = key_anywhere(text, "mtbf_h").unwrap_or((1, 1));
            errors.push(Diagnostic::new(
                file,
                line,
                col,
                "fmea.mtbf_h: a claimed MTBF with no `population` gives no ELOS verdict \
                 (Eq. 6 needs the people per m² of a district)",
            ));
        }
    }
    // Requirement → gate and requirement → hazard links must name something real.
    for r in &campaign.requirements {
        let (line, col) = requirement_at(text, &r.id);
        for g in &r.gates {
            let known = crate::assess::gates::REGISTRY
                .iter()
                .any(|d| d.name == g.as_str());
            let on = crate::assess::gates::enabled(&campaign.gates).any(|d| d.name == g.as_str());
            if !on {
                let why = if known {
                    "which the campaign does not switch on under `gates:`".to_string()
                } else {
                    let names: Vec<&str> = crate::assess::gates::REGISTRY
                        .iter()
                        .map(|d| d.name)
                        .collect();
                    format!("which is no gate (gates: {})", names.join(", "))
                };
                errors.push(Diagnostic::new(
                    file,
                    line,
                    col,
                    format!("requirement {}: traces to gate `{g}`, {why}", r.id),
                ));
            }
        }
        for h in &r.hazards {
            if !campaign.hazards.iter().any(|x| &x.id == h) {
                let ids: Vec<&str> = campaign.hazards.iter().map(|x| x.id.as_str()).collect();
                errors.push(Diagnostic::new(
                    file,
                    line,
                    col,
                    format!(
                        "requirement {}: mitigates hazard `{h}`, which is not defined under `hazards:` ({})",
                        r.id,
                        if ids.is_empty() { "none defined".to_string() } else { ids.join(", ") }
                    ),
                ));
            }
        }
    }
    let mut warnings = Vec::new();
    if crate::assess::gates::enabled(&campaign.gates)
        .next()
        .is_none()
    {
        let (line, col) = block(text, "gates").unwrap_or((1, 1));
        warnings.push(Diagnostic::new(
            file,
            line,
            col,
            "warning: no gate configured: every flown case will pass (see `gates:` in campaigns/README.md)",
        ));
    }
    errors.sort_by_key(|e| (e.line, e.col));
    (errors, warnings)
}

/// Where the requirement `id` is defined: the first line with `id: ID` in the
/// `requirements:` block, else the block.
fn requirement_at(text: &str, id: &str) -> (usize, usize) {
    let Some((start, _)) = block(text, "requirements") else {
        return (1, 1);
    };
    text.lines()
        .enumerate()
        .skip(start - 1)
        .find_map(|(i, l)| {
            let at = key_in_line(l, "id")?;
            let rest = l[l.char_indices().nth(at - 1).map_or(0, |(b, _)| b) + 2..]
                .trim_start_matches([' ', ':'])
                .trim_start_matches(['"', '\''].as_slice());
            rest.starts_with(id).then_some((i + 1, at))
        })
        .unwrap_or((start, 1))
}

/// Line and column of the top-level key `name:` (column 1), if the text has it.
fn block(text: &str, name: &str) -> Option<(usize, usize)> {
    text.lines().enumerate().find_map(|(i, l)| {
        let rest = l.strip_prefix(name)?;
        rest.trim_start().starts_with(':').then_some((i + 1, 1))
    })
}

/// Line and column of `key:` inside the top-level block `name:` (block or flow style); the
/// block's own position when the key is not found there, (1, 1) without the block.
fn locate(text: &str, name: &str, key: Option<&str>) -> (usize, usize) {
    let Some((start, _)) = block(text, name) else {
        return (1, 1);
    };
    let Some(key) = key else {
        return (start, 1);
    };
    for (i, l) in text.lines().enumerate().skip(start - 1) {
        let top_level = i + 1 > start
            && l.chars()
                .next()
                .is_some_and(|c| !c.is_whitespace() && c != '#');
        if top_level {
            break;
        }
        if let Some(col) = key_in_line(l, key) {
            return (i + 1, col);
        }
    }
    (start, 1)
}

/// The first line anywhere with `key:`.
fn key_anywhere(text: &str, key: &str) -> Option<(usize, usize)> {
    text.lines()
        .enumerate()
        .find_map(|(i, l)| key_in_line(l, key).map(|c| (i + 1, c)))
}

/// 1-based column of `key` followed by `:` in a line, as a whole word.
fn key_in_line(line: &str, key: &str) -> Option<usize> {
    let word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut from = 0;
    while let Some(pos) = line[from..].find(key) {
        let at = from + pos;
        let before_ok = line[..at].chars().next_back().is_none_or(|c| !word(c));
        let after = &line[at + key.len()..];
        if before_ok && after.trim_start().starts_with(':') {
            return Some(line[..at].chars().count() + 1);
        }
        from = at + key.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::SafetyLevel;
    use crate::results::sample;

    fn results(verdicts: &[Verdict]) -> Results {
        let cases = verdicts
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let mut c = sample::case(
                    i,
                    &format!("C{i}"),
                    *v,
                    Some(sample::assessment(false, 0.9, SafetyLevel::Slight)),
                );
                if *v == Verdict::Fail {
                    c.gate_failures.push(crate::results::GateFailure {
                        gate: "no_fall".into(),
                        message: "the vehicle fell".into(),
                    });
                }
                if matches!(v, Verdict::Error | Verdict::RigError) {
                    c.error = Some("boom".into());
                    c.assessment = None;
                }
                c
            })
            .collect();
        Results {
            campaign: sample::meta("k", verdicts.len()),
            cases,
            searches: vec![],
            monte_carlo: vec![],
        }
    }

    #[test]
    fn every_case_passing_is_exit_0() {
        let o = Outcome::of(&results(&[Verdict::Pass, Verdict::Pass]));
        assert_eq!(o.code, EXIT_OK);
        assert!(o.failures.is_empty());
        assert!(o.headline().starts_with("gate passed: 2 cases (2 pass"));
    }

    #[test]
    fn a_failed_or_errored_case_is_exit_1_and_a_rig_error_exit_3() {
        let o = Outcome::of(&results(&[Verdict::Pass, Verdict::Fail, Verdict::Error]));
        assert_eq!(o.code, EXIT_GATE_FAILED);
        assert_eq!(
            o.lines()[..2],
            [
                "FAIL C1: gate no_fall: the vehicle fell".to_string(),
                "ERROR C2: boom".to_string()
            ]
        );
        let o = Outcome::of(&results(&[Verdict::Fail, Verdict::RigError]));
        assert_eq!(o.code, EXIT_INFRA);
    }

    #[test]
    fn cases_selected_but_not_run_fail_the_gate() {
        let mut r = results(&[Verdict::Pass]);
        r.campaign.cases_in_campaign = 3;
        r.campaign.cases_selected = 3;
        let o = Outcome::of(&r);
        assert_eq!(o.code, EXIT_GATE_FAILED);
        assert_eq!(o.failures[0].gate, "not_run");
        assert!(o.headline().contains("2 not run"), "{}", o.headline());
    }

    #[test]
    fn a_shard_leaves_the_other_shards_cases_out_but_a_partial_merge_fails() {
        let mut r = results(&[Verdict::Pass]);
        r.campaign.cases_in_campaign = 3;
        r.campaign.shard = Some("2/3".into());
        assert_eq!(Outcome::of(&r).code, EXIT_OK);
        r.campaign.shard = Some("1,3/3 merged".into());
        let o = Outcome::of(&r);
        assert_eq!(o.code, EXIT_GATE_FAILED);
        r.campaign.shard = Some("1/3 merged".into());
        let o = Outcome::of(&r);
        assert_eq!(o.code, EXIT_GATE_FAILED);
        assert_eq!(o.failures[0].gate, "missing_shards");
        assert!(
            o.failures[0]
                .message
                .starts_with("shard 2/3, 3/3 missing: 2 of"),
            "{}",
            o.failures[0].message
        );
    }
}
