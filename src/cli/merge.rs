//! `rflysat merge DIR... --out DIR`: combine shard results, then gate on the merged results.

use crate::basics::diag::{EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::merge::merge;
use crate::results::Results;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Result directories (or results.json files) to merge, e.g. one per shard.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory for the merged results.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Merge even when some shards of a sharded run are missing; the gate then fails (exit 1),
    /// because the missing shards' cases were not run.
    #[arg(long)]
    pub allow_missing_shards: bool,
    /// The campaign file the shards ran, to recompute the Monte Carlo families over the merged
    /// cases (default: the results' `campaign.source`, if it still exists unchanged).
    #[arg(long)]
    pub campaign: Option<PathBuf>,
}

/// Read a results file, given either the file or its directory.
pub fn read_results(path: &Path) -> Result<Results, String> {
    let file = if path.is_dir() {
        path.join("results.json")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}:{}:{}: not a results file: {e}",
            file.display(),
            e.line(),
            e.column()
        )
    })
}

/// Recompute the merged results' Monte Carlo families from the campaign: the one given with
/// `--campaign` (an error if it cannot be used), else the results' source file when it still
/// hashes the same. Without it the families are left out (a warning) rather than reported from
/// partial shards — unless the shards deferred family gates to this merge: those must be
/// decided, so that is invalid input (exit 2).
fn monte_carlo(
    args: &MergeArgs,
    had_families: bool,
    deferred: usize,
    merged: &mut Results,
) -> Result<(), u8> {
    let (path, explicit) = match &args.campaign {
        Some(p) => (p.clone(), true),
        None => (PathBuf::from(&merged.campaign.source), false),
    };
    let mut load = || -> Result<(), String> {
        let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let sha = crate::report::sha256_hex(&bytes);
        if sha != merged.campaign.source_sha256 {
            return Err(format!(
                "{}: sha256 {sha} differs from the campaign the shards ran ({})",
                path.display(),
                merged.campaign.source_sha256
            ));
        }
        let campaign = crate::campaign::load(&path).map_err(|d| {
            d.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        })?;
        crate::merge::recompute_monte_carlo(&campaign, &sha, merged)
    };
    match load() {
        Ok(()) => {
            if deferred > 0 {
                for f in merged
                    .monte_carlo
                    .iter()
                    .filter(|f| f.gate_passed.is_some())
                {
                    eprintln!(
                        "merge decided monte carlo {}: gate max_crash_rate_upper {} over {} seeds: {}: {}",
                        f.family,
                        f.max_crash_rate_upper.unwrap_or(f64::NAN),
                        f.seeds.len(),
                        crate::gate::crash_rate_text(f),
                        if f.gate_passed == Some(true) {
                            "pass"
                        } else {
                            "FAIL"
                        }
                    );
                }
            }
            Ok(())
        }
        Err(e) if explicit => {
            eprintln!("--campaign {e}");
            Err(EXIT_INVALID_INPUT)
        }
        Err(e) if deferred > 0 => {
            eprintln!(
                "merge: the shards deferred {deferred} Monte Carlo family gate(s) to the merge, \
                 which needs the campaign to decide them over every seed: {e}; pass --campaign FILE"
            );
            Err(EXIT_INVALID_INPUT)
        }
        Err(e) => {
            if had_families {
                eprintln!(
                    "warning: Monte Carlo families not recomputed ({e}); pass --campaign FILE"
                );
            }
            Ok(())
        }
    }
}

pub fn run(args: MergeArgs) -> ExitCode {
    let mut inputs = Vec::new();
    for p in &args.inputs {
        match read_results(p) {
            Ok(r) => inputs.push(r),
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(EXIT_INVALID_INPUT);
            }
        }
    }
    let coverage = match crate::merge::shard_coverage(&inputs) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("merge: {e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let missing_list = |c: &crate::merge::ShardCoverage| {
        let n = c.of.unwrap_or(0);
        c.missing
            .iter()
            .map(|k| format!("{k}/{n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !coverage.is_complete() && !args.allow_missing_shards {
        eprintln!(
            "merge: shard {} missing from the inputs: the merged results would lack its cases \
             (pass --allow-missing-shards to merge what is there; the gate then fails)",
            missing_list(&coverage)
        );
        return ExitCode::from(EXIT_INVALID_INPUT);
    }
    let had_families = inputs.iter().any(|r| !r.monte_carlo.is_empty());
    let deferred = inputs
        .iter()
        .flat_map(|r| &r.monte_carlo)
        .filter(|f| f.gate_deferred)
        .count();
    let mut merged = match merge(inputs) {
        Ok(mut m) => {
            if !coverage.is_complete() {
                // Say in the results which shards they hold, rather than passing for a whole run.
                let n = coverage.of.unwrap_or(0);
                let present: Vec<String> = (1..=n)
                    .filter(|k| !coverage.missing.contains(k))
                    .map(|k| k.to_string())
                    .collect();
                m.campaign.shard = Some(format!(
                    "{}/{n}{}",
                    present.join(","),
                    crate::gate::PARTIAL_MERGE
                ));
            }
            m
        }
        Err(e) => {
            eprintln!("merge: {e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if let Err(code) = monte_carlo(&args, had_families, deferred, &mut merged) {
        return ExitCode::from(code);
    }
    if let Err(e) = std::fs::create_dir_all(&args.out).and_then(|_| merged.write_to_dir(&args.out))
    {
        eprintln!("writing {}: {e}", args.out.display());
        return ExitCode::from(EXIT_INFRA);
    }
    eprintln!(
        "merged {} cases into {}",
        merged.cases.len(),
        args.out.join("results.json").display()
    );
    // Missing shards or cases fail the gate, as cases a run did not fly do.
    ExitCode::from(super::gate::print_outcome(&merged))
}
