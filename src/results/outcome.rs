//! The one outcome of a results file, from the results alone.
//!
//! [`Outcome::of`] lists every failure a results file holds — a case that broke a gate or
//! errored, a Monte Carlo family whose crash-rate bound broke `max_crash_rate_upper`, a search
//! that found no threshold, cases that were planned but are in no result — and decides the
//! exit code from them. `run`, `merge`, `gate` and `report` take their exit code from it, and
//! every reporter (terminal summary, JUnit, HTML, certification report) lists the same
//! failures, so no report can pass what another fails. It lives with the results (not with
//! the gate registry, [`crate::gate`]) so that reporters depend on `results` alone.
//!
//! A shard (`--shard K/N`) holds only some seeds of a family: its family gates are recorded as
//! *deferred* (see `montecarlo::defer_gates`), not decided, and `merge` decides them over every
//! seed.

use super::montecarlo::FamilyResult;
use super::stream::ResultsStream;
use super::{CampaignMeta, CaseResult, Results, Verdict};
use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_INFRA, EXIT_OK};
use serde::Serialize;
use std::borrow::Borrow;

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
        Self::of_cases(&results.campaign, results.cases.iter())
    }

    /// The counts of a pass over the cases of results run for `meta`.
    pub fn of_cases<C: Borrow<CaseResult>>(
        meta: &CampaignMeta,
        cases: impl Iterator<Item = C>,
    ) -> VerdictCounts {
        let mut c = VerdictCounts::default();
        for r in cases {
            c.total += 1;
            match r.borrow().verdict {
                Verdict::Pass => c.pass += 1,
                Verdict::Fail => c.fail += 1,
                Verdict::Error => c.error += 1,
                Verdict::RigError => c.rig_error += 1,
            }
        }
        c.not_run = meta.cases_selected.saturating_sub(c.total);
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
pub fn crash_rate_text(f: &FamilyResult) -> String {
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

/// The results but their cases.
struct Parts<'a> {
    campaign: &'a CampaignMeta,
    searches: &'a [super::search::SearchResult],
    monte_carlo: &'a [FamilyResult],
    twin: Option<&'a super::twin::TwinSummary>,
}

impl Outcome {
    /// The outcome of `results`, from the results alone.
    pub fn of(results: &Results) -> Outcome {
        Self::of_parts(
            Parts {
                campaign: &results.campaign,
                searches: &results.searches,
                monte_carlo: &results.monte_carlo,
                twin: results.twin.as_ref(),
            },
            results.cases.iter(),
        )
    }

    /// [`Outcome::of`] results whose cases are read a pass at a time.
    pub fn of_stream(results: &ResultsStream) -> Outcome {
        Self::of_parts(
            Parts {
                campaign: &results.campaign,
                searches: &results.searches,
                monte_carlo: &results.monte_carlo,
                twin: results.twin.as_ref(),
            },
            results.cases(),
        )
    }

    /// The outcome of one pass over the cases and the rest of the results.
    fn of_parts<C: Borrow<CaseResult>>(
        results: Parts<'_>,
        cases: impl Iterator<Item = C>,
    ) -> Outcome {
        let meta = results.campaign;
        let mut counts = VerdictCounts::default();
        let mut rig_error = false;
        let mut failures = Vec::new();
        for c in cases {
            let c = c.borrow();
            counts.total += 1;
            match c.verdict {
                Verdict::Pass => counts.pass += 1,
                Verdict::Fail => counts.fail += 1,
                Verdict::Error => counts.error += 1,
                Verdict::RigError => counts.rig_error += 1,
            }
            rig_error |= c.verdict == Verdict::RigError;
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

        counts.not_run = meta.cases_selected.saturating_sub(counts.total);
        counts.filtered_out = meta.cases_in_campaign.saturating_sub(meta.cases_selected);
        let shard = meta.shard.as_deref().and_then(shards);
        let is_single_shard = shard.as_ref().is_some_and(|(_, _, merged)| !merged);
        let mut deferred = Vec::new();
        let mut families_gated = 0;
        let mut families_failed = 0;
        for f in results.monte_carlo {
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
        for s in results.searches {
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
        let missing = meta.cases_in_campaign.saturating_sub(counts.total);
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

        // The twin comparison is evidence, not a gate; but a twin flight that gave no evidence
        // is reported, never dropped from the agreement silently.
        let mut twin_rig_error = false;
        if let Some(t) = results.twin {
            for r in &t.cases {
                for (who, key, side) in
                    [("built-in", "builtin", &r.builtin), ("PX4", "px4", &r.px4)]
                {
                    // The gating side is a case result already (its failure is the case's).
                    if side.assessed() || r.gates == key {
                        continue;
                    }
                    let gate = if side.verdict == Verdict::RigError {
                        twin_rig_error = true;
                        "twin_rig_error"
                    } else {
                        "twin_error"
                    };
                    failures.push(run(
                        gate,
                        format!(
                            "twin: the {who} flight of case {} gave no evidence ({}): {}",
                            r.id,
                            side.verdict.as_str(),
                            side.error.as_deref().unwrap_or("(no message)")
                        ),
                    ));
                }
            }
        }

        let code = if twin_rig_error || rig_error {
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
            "{} case{} ({} pass, {} fail, {} error, {} rig error{})",
            c.total,
            if c.total == 1 { "" } else { "s" },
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
