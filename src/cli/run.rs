//! `rflysat run CAMPAIGN`: expand, fly in parallel, assess, journal, write results and reports,
//! and gate (exit 0 all gates hold, 1 a gate failed, 2 invalid input, 3 infrastructure error).

use crate::assess::plots::PlotPolicy;
use crate::basics::diag::{EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::basics::fs::write_atomic;
use crate::campaign::Campaign;
use crate::case::{Case, Mode};
use crate::hil::rig::unsupported_kind;
use crate::results::{CampaignMeta, CaseResult, RESULTS_FORMAT, Results};
use crate::runner::hil::{CampaignExecutor, HilExecutor};
use crate::runner::progress::Progress;
use crate::runner::sil::SilExecutor;
use crate::runner::{self, Filter, RunOptions, Shard};
use clap::{Args, ValueEnum};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlotsArg {
    /// Plots for campaigns up to 500 cases.
    Auto,
    All,
    None,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The campaign file.
    pub campaign: PathBuf,
    /// Output directory (default: reports/<campaign id>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Parallel jobs (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Run only the cases this filterset selects, e.g. `RT00*` or `kind(motor_*) & !frame(*x450*)`.
    #[arg(long)]
    pub filter: Option<String>,
    /// Run only shard K of N (`K/N`, 1-based): a case always lands in the same shard.
    #[arg(long)]
    pub shard: Option<String>,
    /// Continue an interrupted run: reuse the cases its journal holds, fly the rest.
    #[arg(long)]
    pub resume: bool,
    /// Stop starting new cases after the first case that does not pass.
    #[arg(long)]
    pub fail_fast: bool,
    /// Keep per-case plot series in the results.
    #[arg(long, value_enum, default_value_t = PlotsArg::Auto)]
    pub plots: PlotsArg,
    /// No progress output.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// PX4 SITL tree (bin/px4 + etc/, e.g. PX4-Autopilot/build/px4_sitl_default) to start for
    /// every PX4 SITL rig (tcp, autopilot px4, port 4560 + i). Lookup: this option, else the
    /// rig's `px4_dir`, else the environment variable RFLYSAT_PX4.
    #[arg(long, value_name = "DIR")]
    pub px4: Option<PathBuf>,
}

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

pub fn run(args: RunArgs) -> ExitCode {
    match run_inner(&args) {
        Ok(code) => ExitCode::from(code),
        Err((code, msg)) => {
            eprintln!("{msg}");
            ExitCode::from(code)
        }
    }
}

fn run_inner(args: &RunArgs) -> Result<u8, (u8, String)> {
    let started = std::time::SystemTime::now();
    let invalid = |m: String| (EXIT_INVALID_INPUT, m);
    let checked = crate::gate::load_campaign(&args.campaign).map_err(|diags| {
        (
            EXIT_INVALID_INPUT,
            diags
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        )
    })?;
    for w in &checked.warnings {
        eprintln!("{w}");
    }
    let campaign = checked.campaign;
    let filter = match &args.filter {
        Some(f) => Filter::parse(f).map_err(|e| invalid(e.to_string()))?,
        None => Filter::All,
    };
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(invalid)?;
    let selected: Vec<Case> = campaign
        .cases
        .iter()
        .filter(|c| filter.matches(c) && shard.is_none_or(|s| s.contains(c)))
        .cloned()
        .collect();
    if selected.is_empty() && shard.is_none() && campaign.searches.is_empty() {
        return Err(invalid(format!(
            "{}: the filter selects none of the campaign's {} cases",
            args.campaign.display(),
            campaign.cases.len()
        )));
    }
    check_rigs(&campaign, &selected)
        .map_err(|m| invalid(format!("{}: {m}", args.campaign.display())))?;
    let hil_only = !selected.is_empty() && selected.iter().all(|c| c.mode == Mode::Hil);
    let jobs = args.jobs.unwrap_or_else(|| {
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
        return Err(invalid("--jobs must be at least 1".into()));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&campaign.id));
    std::fs::create_dir_all(&out)
        .map_err(|e| (EXIT_INFRA, format!("creating {}: {e}", out.display())))?;

    let plots = match args.plots {
        PlotsArg::Auto => PlotPolicy::auto(selected.len()),
        PlotsArg::All => PlotPolicy::All,
        PlotsArg::None => PlotPolicy::None,
    };
    let mut exec = CampaignExecutor {
        sil: SilExecutor::new(&campaign, selected.len()),
        hil: HilExecutor::new(&campaign, selected.len()),
    };
    exec.sil.plots = plots;
    exec.hil.plots = plots;
    exec.hil.out_dir = Some(out.clone());
    if selected.iter().any(|c| c.mode == Mode::Hil) {
        exec.hil
            .find_px4(args.px4.as_deref())
            .map_err(|m| invalid(format!("{}: {m}", args.campaign.display())))?;
    }
    let mut progress = Progress::new(args.quiet);
    let opts = RunOptions {
        jobs,
        resume: args.resume,
        fail_fast: args.fail_fast,
    };
    let journal_key = format!(
        "{}@{}",
        campaign.id,
        sha256_file(&args.campaign).unwrap_or_default()
    );
    let output = runner::run(&journal_key, &selected, &out, &opts, &exec, &mut progress)
        .map_err(|e| (EXIT_INFRA, format!("run: {e}")))?;

    let meta = campaign_meta(
        &campaign,
        &args.campaign,
        selected.len(),
        args.filter.as_deref(),
        args.shard.as_deref(),
    );
    let pairs: Vec<(&Case, Option<&CaseResult>)> = selected
        .iter()
        .zip(output.records.iter().map(Option::as_ref))
        .collect();
    let mut monte_carlo = crate::montecarlo::aggregate(&campaign, &pairs);
    if shard.is_some() {
        // A shard holds only some seeds of a family: the merge decides the family gates.
        crate::montecarlo::defer_gates(&mut monte_carlo);
    }
    // Searches run once: in an unsharded run, or in shard 1.
    let searches = if shard.is_none_or(|s| s.k == 1) {
        run_searches(&campaign, &exec.sil, jobs, args.quiet)?
    } else {
        vec![]
    };
    let cases: Vec<CaseResult> = output.records.into_iter().flatten().collect();
    let results = Results {
        campaign: meta,
        cases,
        searches,
        monte_carlo,
    };
    results.write_to_dir(&out).map_err(|e| {
        (
            EXIT_INFRA,
            format!("writing {}: {e}", out.join("results.json").display()),
        )
    })?;
    write_run_json(
        &out,
        &args.campaign,
        &campaign,
        started,
        jobs,
        &selected,
        &output.wall,
        &output.reused,
        output.total_wall,
    )
    .map_err(|e| (EXIT_INFRA, format!("writing run.json: {e}")))?;

    match crate::report::write_all(&results, &out) {
        Ok(paths) => {
            let names: Vec<String> = paths
                .iter()
                .filter_map(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned())
                .collect();
            eprintln!("reports: {}", names.join(", "));
        }
        Err(e) => {
            return Err((
                EXIT_INFRA,
                format!("writing reports to {}: {e}", out.display()),
            ));
        }
    }
    if let Some(c) = crate::logs::compare::CredibilitySummary::of(&results.cases) {
        eprintln!("{}", c.line());
    }
    eprintln!("results: {}", out.join("results.json").display());
    Ok(super::gate::print_outcome(&results))
}

/// Plan-time checks of HIL cases against the rigs (exit 2 before anything flies): a pinned
/// rig must exist and support the case's fault kinds; an unpinned case needs at least one
/// rig that supports them (an empty `supports` list means every simulator-side kind).
fn check_rigs(campaign: &Campaign, selected: &[Case]) -> Result<(), String> {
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
) -> Result<Vec<crate::search::SearchResult>, (u8, String)> {
    use crate::runner::CaseExecutor;
    use rayon::prelude::*;
    if campaign.searches.is_empty() {
        return Ok(vec![]);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| (EXIT_INFRA, format!("search thread pool: {e}")))?;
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
            eprintln!(
                "search {} [{}]: {}: {}",
                r.name, r.frame, r.status, r.message
            );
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
) -> std::io::Result<()> {
    let per_case: Vec<serde_json::Value> = cases
        .iter()
        .zip(wall)
        .zip(reused)
        .map(|((c, w), r)| serde_json::json!({"id": c.id, "wall_s": w.map(|d| d.as_secs_f64()), "reused": r}))
        .collect();
    use crate::report::provenance;
    let v = serde_json::json!({
        "campaign": campaign.display().to_string(),
        "started_utc": provenance::utc_iso(started),
        "finished_utc": provenance::utc_iso(std::time::SystemTime::now()),
        "rflysat_version": env!("CARGO_PKG_VERSION"),
        "rflysat_commit": provenance::COMMIT,
        "binary_sha256": provenance::binary_sha256(),
        "inputs": provenance::input_digests(loaded, campaign),
        "jobs": jobs,
        "total_wall_s": total.as_secs_f64(),
        "cases": per_case,
        "argv": std::env::args().collect::<Vec<_>>(),
        "peak_rss_mb": peak_rss_mb(),
    });
    let mut text = serde_json::to_string_pretty(&v).map_err(std::io::Error::other)?;
    text.push('\n');
    write_atomic(&dir.join("run.json"), text.as_bytes())
}

/// Peak resident memory of this process (MB), from /proc (Linux); None elsewhere.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
