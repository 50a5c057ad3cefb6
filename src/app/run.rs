//! `rflysat run`: plan (load, check, filter, shard, rigs), fly in parallel through the journal,
//! aggregate Monte Carlo families, run the searches, write results.json, run.json and every
//! report, and return the gate's outcome.

use super::{Failure, note};
use crate::assess::plots::PlotPolicy;
use crate::campaign::Campaign;
use crate::case::{Case, Mode};
use crate::gate::Outcome;
use crate::hil::rig::unsupported_kind;
use crate::report::provenance::InputDigest;
use crate::results::{CampaignMeta, CaseResult, RESULTS_FORMAT};
use crate::runner::hil::{CampaignExecutor, HilExecutor};
use crate::runner::progress::Progress;
use crate::runner::sil::SilExecutor;
use crate::runner::{self, Filter, RunOptions, Shard};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// What to run and how.
#[derive(Debug, Clone)]
pub struct RunRequest {
    pub campaign: PathBuf,
    /// Output directory (None: `reports/<campaign id>`).
    pub out: Option<PathBuf>,
    /// Parallel jobs (None: all cores, or one per rig for a HIL-only selection).
    pub jobs: Option<usize>,
    pub filter: Option<String>,
    /// `K/N`.
    pub shard: Option<String>,
    pub resume: bool,
    pub fail_fast: bool,
    pub plots: PlotsChoice,
    /// Quiet: no progress, no list of written files; only warnings, errors, and the
    /// failures and deferred gates when there are any.
    pub quiet: bool,
    /// PX4 SITL tree for PX4 SITL rigs.
    pub px4: Option<PathBuf>,
    /// Write no per-case ULog (`OUT/flights/CASE.ulg`).
    pub no_ulog: bool,
    /// Twin comparison: fly every selected case with the built-in autopilot and with PX4
    /// SITL ([`super::twin`]).
    pub twin: bool,
}

/// Which cases keep their plot series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotsChoice {
    /// Every case ([`PlotPolicy::auto`]); the series go to `OUT/flights/CASE.json`.
    Auto,
    All,
    None,
}

/// Longest a run waits for another process to free a PX4 SITL instance its rigs need.
const PX4_INSTANCE_WAIT: std::time::Duration = std::time::Duration::from_secs(600);

fn sha256_file(path: &Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    Ok(hex(&Sha256::digest(&bytes)))
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Campaign metadata for results.json.
pub fn campaign_meta(
    c: &Campaign,
    source: &Path,
    selected: usize,
    filter: Option<&str>,
    shard: Option<&str>,
) -> CampaignMeta {
    let mut reproduce = format!("rflysat run {}", source.display());
    if let Some(f) = filter {
        reproduce.push_str(&format!(" --filter '{f}'"));
    }
    if let Some(s) = shard {
        reproduce.push_str(&format!(" --shard {s}"));
    }
    CampaignMeta {
        results_format: RESULTS_FORMAT,
        id: c.id.clone(),
        name: c.name.clone(),
        description: c.description.clone(),
        source: source.display().to_string(),
        source_sha256: sha256_file(source).unwrap_or_default(),
        rflysat_version: env!("CARGO_PKG_VERSION").to_string(),
        catalog: c.catalog.clone(),
        requirements: c.requirements.clone(),
        hazards: c.hazards.clone(),
        densities: c.densities.clone(),
        mitigations: c.mitigations.clone(),
        elos: c.elos.clone(),
        assessment: c.assessment.clone(),
        gates: c.gates.clone(),
        filter: filter.map(str::to_string),
        shard: shard.map(str::to_string),
        cases_in_campaign: c.cases.len(),
        cases_selected: selected,
        reproduce,
    }
}

/// Run a campaign: everything `rflysat run` does, up to the gate's outcome (its exit code is
/// `outcome.code`).
pub fn run(req: &RunRequest) -> Result<Outcome, Failure> {
    let started = std::time::SystemTime::now();
    let checked =
        crate::gate::load_campaign(&req.campaign).map_err(|d| Failure::diagnostics(&d))?;
    for w in &checked.warnings {
        note(&w.to_string());
    }
    let mut campaign = checked.campaign;
    if req.twin {
        // Before anything flies: --twin without a PX4 build is invalid input.
        super::twin::find_px4(req.px4.as_deref())?;
    }
    let filter = match &req.filter {
        Some(f) => Filter::parse(f).map_err(|e| Failure::invalid(e.to_string()))?,
        None => Filter::All,
    };
    let shard = req
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(Failure::invalid)?;
    // The positions of the selected cases: the cases themselves are copied only for a
    // filtered or sharded run (below), never for the usual run of every case.
    let select = |c: &Campaign| -> Vec<usize> {
        c.cases
            .iter()
            .enumerate()
            .filter(|(_, c)| filter.matches(c) && shard.is_none_or(|s| s.contains(c)))
            .map(|(i, _)| i)
            .collect()
    };
    let mut selected = select(&campaign);
    let picked = |c: &Campaign, at: &[usize]| -> Vec<Case> {
        at.iter().filter_map(|&i| c.cases.get(i)).cloned().collect()
    };
    fn of<'a>(c: &'a Campaign, at: &[usize]) -> Vec<&'a Case> {
        at.iter().filter_map(|&i| c.cases.get(i)).collect()
    }
    if selected.is_empty() && shard.is_none() && campaign.searches.is_empty() {
        return Err(Failure::invalid(format!(
            "{}: the filter selects none of the campaign's {} cases",
            req.campaign.display(),
            campaign.cases.len()
        )));
    }
    if !req.twin {
        check_rigs(&campaign, &of(&campaign, &selected))
            .map_err(|m| Failure::invalid(format!("{}: {m}", req.campaign.display())))?;
    }
    let hil_only = !req.twin
        && !selected.is_empty()
        && of(&campaign, &selected).iter().all(|c| c.mode == Mode::Hil);
    let jobs = req.jobs.unwrap_or_else(|| {
        if hil_only {
            // Each rig flies one case at a time: more workers would only wait.
            campaign.rigs.len().max(1)
        } else {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        }
    });
    if jobs == 0 {
        return Err(Failure::invalid("--jobs must be at least 1"));
    }
    // --twin: the campaign's rigs give way to `jobs` PX4 SITL instances of the twin's own.
    let twin_instances = if req.twin {
        let inst = super::twin::TwinInstances::claim(jobs).map_err(Failure::infra)?;
        campaign = super::twin::twin_campaign(&campaign, inst.rigs());
        selected = select(&campaign);
        check_rigs(&campaign, &of(&campaign, &selected))
            .map_err(|m| Failure::invalid(format!("{}: {m}", req.campaign.display())))?;
        Some(inst)
    } else {
        None
    };
    let campaign = campaign;
    // Every case selected (no filter, no shard: the usual run): fly the campaign's own list
    // rather than a copy of it (a copied case shares its frame, faults and steps but holds
    // its own id, hash, rates and site: ~0.3 KB each).
    let selected: std::borrow::Cow<'_, [Case]> = if selected.len() == campaign.cases.len() {
        drop(selected);
        std::borrow::Cow::Borrowed(&campaign.cases)
    } else {
        std::borrow::Cow::Owned(picked(&campaign, &selected))
    };
    let out = req
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&campaign.id));
    std::fs::create_dir_all(&out)
        .map_err(|e| Failure::infra(format!("creating {}: {e}", out.display())))?;

    let plots = match req.plots {
        PlotsChoice::Auto => PlotPolicy::auto(selected.len()),
        PlotsChoice::All => PlotPolicy::All,
        PlotsChoice::None => PlotPolicy::None,
    };
    let mut exec = CampaignExecutor {
        sil: SilExecutor::new(&campaign, selected.len()),
        hil: HilExecutor::new(&campaign, selected.len()),
    };
    exec.sil.plots = plots;
    exec.hil.plots = plots;
    exec.hil.out_dir = Some(out.clone());
    // Event logs and plots go to the per-case files, not results.json (results format 3).
    exec.sil.details_dir = Some(out.join(crate::results::detail::FLIGHTS_DIR));
    exec.hil.details_dir = Some(out.join(crate::results::detail::FLIGHTS_DIR));
    if !req.no_ulog {
        exec.sil.flights_dir = Some(out.join(crate::results::detail::FLIGHTS_DIR));
        exec.hil.flights_dir = Some(out.join(crate::results::detail::FLIGHTS_DIR));
    }
    if req.twin || selected.iter().any(|c| c.mode == Mode::Hil) {
        exec.hil
            .find_px4(req.px4.as_deref())
            .map_err(|m| Failure::invalid(format!("{}: {m}", req.campaign.display())))?;
        let held = twin_instances
            .map(super::twin::TwinInstances::into_claims)
            .unwrap_or_default();
        let quiet = req.quiet;
        exec.hil
            .hold_px4_instances(held, PX4_INSTANCE_WAIT, &mut |m| {
                if !quiet {
                    note(m);
                }
            })
            .map_err(|m| Failure::infra(format!("{}: {m}", req.campaign.display())))?;
    }
    let mut progress = Progress::new(req.quiet);
    let opts = RunOptions {
        jobs,
        resume: req.resume,
        fail_fast: req.fail_fast,
    };
    let journal_key = format!(
        "{}@{}",
        campaign.id,
        sha256_file(&req.campaign).unwrap_or_default()
    );
    if req.resume && !req.quiet {
        for line in resume_plan(&out, &journal_key, &selected) {
            note(&line);
        }
    }
    interrupt::on_sigint(&resume_command(req, &out));
    let mut meta = campaign_meta(
        &campaign,
        &req.campaign,
        selected.len(),
        req.filter.as_deref(),
        req.shard.as_deref(),
    );
    if req.twin {
        meta.reproduce.push_str(" --twin");
    }
    // results.json is written as the cases are flown: each record's line goes to the file as
    // the runner hands it on (plan order), and all that is kept of it is what the rest of the
    // file needs: its Monte Carlo sample (a few bytes). `--twin` pairs every record with its
    // other flight, so it keeps them (a twin run flies PX4: tens of cases, not thousands).
    let mut samples: Vec<crate::montecarlo::Sample> = vec![None; selected.len()];
    // The high-water mark of the loading, expansion and planning (run.json), before the
    // flying adds its own.
    let loaded_rss_mb = peak_rss_mb();
    let mut kept: Vec<CaseResult> = Vec::new();
    let mut output = None;
    let mut failed: Option<Failure> = None;
    let results_path = out.join(crate::report::RESULTS_FILE);
    let written = crate::results::write_results_file(&results_path, |w| {
        let mut file = crate::results::ResultsWriter::begin(w, &meta)?;
        let mut write_error: Option<std::io::Error> = None;
        let flown = runner::run_each(
            &journal_key,
            &selected,
            &out,
            &opts,
            &exec,
            &mut progress,
            &mut |i, r| {
                let Some(r) = r else { return };
                samples[i] = Some(crate::montecarlo::Assessed::of(&r));
                if write_error.is_none()
                    && let Err(e) = file.case(&r)
                {
                    write_error = Some(e);
                }
                if req.twin {
                    kept.push(r);
                }
            },
        );
        let flown = match flown {
            Ok(f) => f,
            Err(e) => {
                failed = Some(Failure::infra(format!("run: {e}")));
                return Err(std::io::Error::other("the run failed"));
            }
        };
        if let Some(e) = write_error {
            return Err(e);
        }
        let rest = (|| -> Result<_, Failure> {
            let twin = if req.twin {
                // Each planned case's record, if it has one.
                let records: Vec<Option<&CaseResult>> = {
                    let mut next = kept.iter();
                    samples
                        .iter()
                        .map(|s| s.and_then(|_| next.next()))
                        .collect()
                };
                Some(fly_twin(
                    &journal_key,
                    &selected,
                    &records,
                    &out,
                    &opts,
                    &mut exec,
                    req.quiet,
                )?)
            } else {
                None
            };
            let pairs: Vec<(&Case, crate::montecarlo::Sample)> =
                selected.iter().zip(samples.iter().copied()).collect();
            let monte_carlo = if shard.is_some() {
                // A shard holds only some seeds of a family (maybe fewer than `min_seeds`):
                // it records every family of the whole selection it flew seeds of, and the
                // merge decides the family gates.
                let all: Vec<Case> = campaign
                    .cases
                    .iter()
                    .filter(|c| filter.matches(c))
                    .cloned()
                    .collect();
                crate::montecarlo::aggregate_shard_samples(&campaign, &pairs, &all)
            } else {
                crate::montecarlo::aggregate_samples(&campaign, &pairs)
            };
            // Searches run once: in an unsharded run, or in shard 1.
            let searches = if shard.is_none_or(|s| s.k == 1) {
                run_searches(&campaign, &exec.sil, jobs, req.quiet)?
            } else {
                vec![]
            };
            Ok((twin, monte_carlo, searches))
        })();
        let (twin, monte_carlo, searches) = match rest {
            Ok(r) => r,
            Err(f) => {
                failed = Some(f);
                return Err(std::io::Error::other("the run failed"));
            }
        };
        output = Some(flown);
        file.finish(&searches, &monte_carlo, twin.as_ref())
    });
    if let Some(f) = failed {
        return Err(f);
    }
    let results_digest =
        written.map_err(|e| Failure::infra(format!("writing {}: {e}", results_path.display())))?;
    let output = output.ok_or_else(|| Failure::infra("run: nothing was flown"))?;
    drop(kept);
    drop(samples);
    write_run_json(
        &out,
        &req.campaign,
        &campaign,
        started,
        jobs,
        &selected,
        &output.wall,
        &output.reused,
        output.total_wall,
        loaded_rss_mb,
    )
    .map_err(|e| Failure::infra(format!("writing run.json: {e}")))?;
    // The flying is over: the expanded cases (~0.3 KB each, their shared parts once) and the
    // executors go before the reports are rendered, so their memory serves the reporters.
    drop(output);
    drop(exec);
    drop(selected);
    drop(campaign);
    // The reporters read the results back from the file just written, a pass at a time
    // over its cases (none is held for the reports).
    let results = crate::results::stream::ResultsStream::open(&results_path)
        .map(std::sync::Arc::new)
        .map_err(|e| Failure::infra(format!("reading back {}: {e}", results_path.display())))?;

    let paths = crate::report::write_all_digested(&results, &results_digest, &out)
        .map_err(|e| Failure::infra(format!("writing reports to {}: {e}", out.display())))?;
    if req.quiet {
        // Quiet: only what needs attention — the failures and deferred gates, with the headline.
        let outcome = Outcome::of_stream(&results);
        if !outcome.failures.is_empty() || !outcome.deferred.is_empty() {
            for line in outcome.lines() {
                note(&line);
            }
        }
        return Ok(outcome);
    }
    let names: Vec<String> = paths
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    note(&format!("reports: {}", names.join(", ")));
    if let Some(c) = crate::logs::compare::CredibilitySummary::of(results.cases()) {
        note(&c.line());
    }
    if let Some(t) = &results.twin {
        for line in t.lines() {
            note(&line);
        }
    }
    note(&format!("results: {}", out.join("results.json").display()));
    let outcome = super::print_outcome_of_stream(&results);
    results
        .check()
        .map_err(|e| Failure::infra(format!("reading back {}: {e}", results_path.display())))?;
    Ok(outcome)
}

/// `--twin`: fly each case that has a result again with the other autopilot
/// ([`super::twin::other_flight`]), journalled in `OUT/twin/` (so `--resume` reuses them too),
/// and pair the flights into the twin object.
fn fly_twin(
    journal_key: &str,
    selected: &[Case],
    primary: &[Option<&CaseResult>],
    out: &Path,
    opts: &RunOptions,
    exec: &mut CampaignExecutor<'_>,
    quiet: bool,
) -> Result<crate::results::twin::TwinSummary, Failure> {
    let (others, leads): (Vec<Case>, Vec<f64>) = selected
        .iter()
        .zip(primary)
        .filter(|(_, r)| r.is_some())
        .map(|(c, _)| super::twin::other_flight(c))
        .unzip();
    let dir = super::twin::twin_dir(out);
    std::fs::create_dir_all(&dir)
        .map_err(|e| Failure::infra(format!("creating {}: {e}", dir.display())))?;
    if !quiet {
        let px4 = others.iter().filter(|c| c.mode == Mode::Hil).count();
        note(&format!(
            "twin: flying {} case(s) again: {px4} on PX4 SITL ({}), {} with the built-in autopilot",
            others.len(),
            exec.hil
                .pool()
                .rigs()
                .iter()
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            others.len() - px4
        ));
    }
    let mut progress = Progress::new(quiet);
    let key = format!("{journal_key}#twin");
    let opts = RunOptions {
        fail_fast: false,
        ..opts.clone()
    };
    // The other flights' ULogs go to OUT/twin/flights/, beside the case results' ones.
    let flights = (exec.sil.flights_dir.take(), exec.hil.flights_dir.take());
    if flights.0.is_some() || flights.1.is_some() {
        exec.sil.flights_dir = Some(dir.join("flights"));
        exec.hil.flights_dir = Some(dir.join("flights"));
    }
    let flown = runner::run(&key, &others, &dir, &opts, &*exec, &mut progress);
    (exec.sil.flights_dir, exec.hil.flights_dir) = flights;
    let flown = flown.map_err(|e| Failure::infra(format!("twin run: {e}")))?;
    // Back to plan positions: cases without a primary result have no twin flight.
    let mut other: Vec<Option<&CaseResult>> = vec![None; selected.len()];
    let mut lead = vec![0.0; selected.len()];
    let mut k = 0;
    for (i, r) in primary.iter().enumerate() {
        if r.is_some() {
            other[i] = flown.records[k].as_ref();
            lead[i] = leads[k];
            k += 1;
        }
    }
    Ok(super::twin::summary(selected, primary, &other, &lead))
}

/// The command that resumes this run (what the SIGINT message prints).
fn resume_command(req: &RunRequest, out: &Path) -> String {
    let mut c = format!(
        "rflysat run {} --out {} --resume",
        req.campaign.display(),
        out.display()
    );
    if let Some(f) = &req.filter {
        c.push_str(&format!(" --filter '{f}'"));
    }
    if let Some(s) = &req.shard {
        c.push_str(&format!(" --shard {s}"));
    }
    if req.twin {
        c.push_str(" --twin");
    }
    c
}

/// What `--resume` will re-fly and why, as lines for standard error: nothing to resume from,
/// a journal of another campaign or of an edited campaign file (every case is flown again:
/// gates and assessment settings shape every verdict), or the cases the journal lacks, whose
/// definition changed, or whose rig failed.
fn resume_plan(out: &Path, journal_key: &str, selected: &[Case]) -> Vec<String> {
    let path = out.join(runner::journal::JOURNAL_FILE);
    let header = std::fs::read_to_string(&path).ok().and_then(|t| {
        let first = t.lines().next()?.to_string();
        let v: serde_json::Value = serde_json::from_str(&first).ok()?;
        v.get("campaign")?.as_str().map(str::to_string)
    });
    let Some(written_for) = header else {
        return vec![format!(
            "resume: no journal in {}: all {} cases are flown",
            out.display(),
            selected.len()
        )];
    };
    if written_for != journal_key {
        let (old_id, old_sha) = written_for.split_once('@').unwrap_or((&written_for, ""));
        let (id, sha) = journal_key.split_once('@').unwrap_or((journal_key, ""));
        let why = if old_id != id {
            format!("it was written for campaign `{old_id}`, this is `{id}`")
        } else {
            format!(
                "the campaign file changed since (sha256 {} then, {} now)",
                &old_sha[..old_sha.len().min(12)],
                &sha[..sha.len().min(12)]
            )
        };
        return vec![format!(
            "resume: the journal in {} cannot be reused: {why}; all {} cases are flown again",
            out.display(),
            selected.len()
        )];
    }
    let Ok(Some(rec)) = runner::journal::read::<CaseResult>(out, journal_key) else {
        return vec![];
    };
    let ids: std::collections::HashMap<&str, &str> = rec
        .entries
        .keys()
        .map(|(id, hash)| (id.as_str(), hash.as_str()))
        .collect();
    let mut again = Vec::new();
    for c in selected {
        let why = match rec.entries.get(&(c.id.clone(), c.hash.clone())) {
            Some(r) if r.verdict == crate::results::Verdict::RigError => "its rig failed",
            Some(_) => continue,
            None if ids.contains_key(c.id.as_str()) => "its definition changed",
            None => "not in the journal (not finished before the stop)",
        };
        again.push(format!("{} ({why})", c.id));
    }
    let reused = selected.len() - again.len();
    let mut lines = vec![format!(
        "resume: {reused} of {} cases reused from {}, {} flown again{}",
        selected.len(),
        path.display(),
        again.len(),
        if again.is_empty() { "" } else { ":" }
    )];
    const SHOWN: usize = 20;
    lines.extend(again.iter().take(SHOWN).map(|a| format!("  {a}")));
    if again.len() > SHOWN {
        lines.push(format!("  … and {} more", again.len() - SHOWN));
    }
    lines
}

/// Plan-time checks of HIL cases against the rigs (exit 2 before anything flies): a pinned
/// rig must exist and support the case's fault kinds; an unpinned case needs at least one
/// rig that supports them (an empty `supports` list means every simulator-side kind).
fn check_rigs(campaign: &Campaign, selected: &[&Case]) -> Result<(), String> {
    let names = || {
        let n: Vec<&str> = campaign.rigs.iter().map(|r| r.name.as_str()).collect();
        if n.is_empty() {
            "none defined".to_string()
        } else {
            n.join(", ")
        }
    };
    for c in selected.iter().filter(|c| c.mode == Mode::Hil) {
        if let Some(pin) = &c.rig {
            let Some(rig) = campaign.rigs.iter().find(|r| &r.name == pin) else {
                return Err(format!(
                    "case {} is pinned to rig `{pin}`, which does not exist (rigs: {})",
                    c.id,
                    names()
                ));
            };
            if let Some(k) = unsupported_kind(rig, c) {
                return Err(format!(
                    "case {}: rig `{}` does not support fault kind `{k}` (it supports: {})",
                    c.id,
                    rig.name,
                    rig.supports.join(", ")
                ));
            }
        } else if campaign.rigs.is_empty() {
            return Err(format!(
                "case {} runs in mode hil but no rig is defined",
                c.id
            ));
        } else if let Some(k) = campaign
            .rigs
            .iter()
            .map(|r| unsupported_kind(r, c))
            .collect::<Option<Vec<&str>>>()
            .and_then(|ks| ks.first().copied())
        {
            let each: Vec<String> = campaign
                .rigs
                .iter()
                .map(|r| format!("{} supports {}", r.name, r.supports.join(", ")))
                .collect();
            return Err(format!(
                "case {}: no rig supports fault kind `{k}` ({})",
                c.id,
                each.join("; ")
            ));
        }
    }
    Ok(())
}

/// Fly every search of the campaign on `jobs` threads, in campaign order.
fn run_searches(
    campaign: &Campaign,
    exec: &SilExecutor<'_>,
    jobs: usize,
    quiet: bool,
) -> Result<Vec<crate::search::SearchResult>, Failure> {
    use crate::runner::CaseExecutor;
    use rayon::prelude::*;
    if campaign.searches.is_empty() {
        return Ok(vec![]);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Failure::infra(format!("search thread pool: {e}")))?;
    let fly = |c: &Case| exec.execute(c);
    let results: Vec<crate::search::SearchResult> = pool.install(|| {
        campaign
            .searches
            .par_iter()
            .map(|s| crate::search::run(s, &fly))
            .collect()
    });
    if !quiet {
        for r in &results {
            note(&format!(
                "search {} [{}]: {}: {}",
                r.name, r.frame, r.status, r.message
            ));
        }
    }
    Ok(results)
}

/// `run.json`: what results.json leaves out because it is no property of the results — wall
/// times, the run's date, the binary and the input files' digests (the certification report's
/// provenance, see [`crate::report::provenance`]).
#[allow(clippy::too_many_arguments)]
fn write_run_json(
    dir: &Path,
    campaign: &Path,
    loaded: &Campaign,
    started: std::time::SystemTime,
    jobs: usize,
    cases: &[Case],
    wall: &[Option<std::time::Duration>],
    reused: &[bool],
    total: std::time::Duration,
    loaded_rss_mb: Option<f64>,
) -> std::io::Result<()> {
    use crate::report::provenance;
    let file = RunFile {
        argv: std::env::args().collect(),
        binary_sha256: provenance::binary_sha256(),
        campaign: campaign.display().to_string(),
        cases: PerCase {
            cases,
            wall,
            reused,
        },
        finished_utc: provenance::utc_iso(std::time::SystemTime::now()),
        inputs: input_digests(loaded, campaign),
        jobs,
        peak_rss_loaded_mb: loaded_rss_mb,
        peak_rss_mb: peak_rss_mb(),
        rflysat_commit: provenance::COMMIT,
        rflysat_version: env!("CARGO_PKG_VERSION"),
        started_utc: provenance::utc_iso(started),
        total_wall_s: total.as_secs_f64(),
    };
    crate::basics::fs::write_atomic_with(&dir.join("run.json"), |w| {
        use std::io::Write;
        serde_json::to_writer_pretty(&mut *w, &file).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })
}

/// run.json's fields (alphabetical, as the file has always had them), serialised straight
/// to the file: at 100,000 cases a JSON value per case cost tens of MB.
#[derive(serde::Serialize)]
struct RunFile<'a> {
    argv: Vec<String>,
    binary_sha256: Option<String>,
    campaign: String,
    cases: PerCase<'a>,
    finished_utc: String,
    inputs: Vec<InputDigest>,
    jobs: usize,
    /// Peak resident memory (MB) once the campaign was loaded, expanded and planned, before
    /// the first case flew; `peak_rss_mb` is the peak when run.json is written (the flying
    /// and results.json included, the reports not).
    peak_rss_loaded_mb: Option<f64>,
    peak_rss_mb: Option<f64>,
    rflysat_commit: &'static str,
    rflysat_version: &'static str,
    started_utc: String,
    total_wall_s: f64,
}

/// run.json's `cases`: each case's id, wall time (s; null when not flown in this run) and
/// whether it came from the journal.
struct PerCase<'a> {
    cases: &'a [Case],
    wall: &'a [Option<std::time::Duration>],
    reused: &'a [bool],
}

impl serde::Serialize for PerCase<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        #[derive(serde::Serialize)]
        struct One<'a> {
            id: &'a str,
            reused: bool,
            wall_s: Option<f64>,
        }
        let mut seq = s.serialize_seq(Some(self.cases.len()))?;
        for ((c, w), r) in self.cases.iter().zip(self.wall).zip(self.reused) {
            seq.serialize_element(&One {
                id: &c.id,
                reused: *r,
                wall_s: w.map(|d| d.as_secs_f64()),
            })?;
        }
        seq.end()
    }
}

/// One input file's digest for run.json.
fn digest(role: &str, file: String, bytes: &[u8]) -> InputDigest {
    InputDigest {
        role: role.into(),
        file,
        sha256: crate::report::sha256_hex(bytes),
        bytes: bytes.len(),
    }
}

/// The digests of every file the campaign was built from: the campaign file, its fault
/// catalog (built-in or a file) and each frame its cases fly (a frame file or the built-in copy).
fn input_digests(campaign: &Campaign, source: &Path) -> Vec<InputDigest> {
    let mut out = Vec::new();
    if let Ok(b) = std::fs::read(source) {
        out.push(digest("campaign", source.display().to_string(), &b));
    }
    let dir = source.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(text) = crate::fault::Catalog::builtin_text(&campaign.catalog) {
        out.push(digest(
            "catalog",
            format!("<builtin>/fault-catalog/{}.yaml", campaign.catalog),
            text.as_bytes(),
        ));
    } else {
        let p = Path::new(&campaign.catalog);
        let candidates = [dir.map(|d| d.join(p)), Some(p.to_path_buf())];
        if let Some((f, b)) = candidates
            .into_iter()
            .flatten()
            .find_map(|c| std::fs::read(&c).ok().map(|b| (c, b)))
        {
            out.push(digest("catalog", f.display().to_string(), &b));
        }
    }
    let mut frames: Vec<&str> = Vec::new();
    for c in &campaign.cases {
        if !frames.contains(&c.frame.name.as_str()) {
            frames.push(&c.frame.name);
        }
    }
    for name in frames {
        if let Some((file, b)) = crate::frame::frame_source(name, dir) {
            out.push(digest("frame", file, &b));
        }
    }
    out
}

/// Peak resident memory of this process (MB), from /proc (Linux); None elsewhere.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Ctrl-C during a run: say how to resume, then end (exit 130, as a shell reports SIGINT).
/// The journal needs no flushing: every finished case is a whole line already, and a torn last
/// line is dropped on resume.
mod interrupt {
    use std::sync::atomic::{AtomicPtr, AtomicUsize, Ordering};

    static MESSAGE: AtomicPtr<u8> = AtomicPtr::new(std::ptr::null_mut());
    static LEN: AtomicUsize = AtomicUsize::new(0);

    extern "C" fn handle(_: libc::c_int) {
        let p = MESSAGE.load(Ordering::Acquire);
        let n = LEN.load(Ordering::Acquire);
        // SAFETY: write(2) and _exit(2) are async-signal-safe; `p` is null or points at a
        // leaked buffer of `n` bytes that is never freed.
        unsafe {
            if !p.is_null() {
                libc::write(2, p as *const libc::c_void, n);
            }
            libc::_exit(130);
        }
    }

    /// Install the handler with the resume command `resume` in its message.
    pub fn on_sigint(resume: &str) {
        let text = format!(
            "\ninterrupted: finished cases are kept in the journal; resume with:\n  {resume}\n"
        );
        let bytes: &'static mut [u8] = Box::leak(text.into_bytes().into_boxed_slice());
        LEN.store(bytes.len(), Ordering::Release);
        MESSAGE.store(bytes.as_mut_ptr(), Ordering::Release);
        // SAFETY: installing a handler that only calls async-signal-safe functions.
        unsafe {
            libc::signal(
                libc::SIGINT,
                handle as extern "C" fn(libc::c_int) as libc::sighandler_t,
            );
        }
    }
}
