//! `rflysat merge`: combine shard results (keep-worst, flaky marked), decide the family gates
//! the shards deferred, write the merged results.json and return the gate's outcome.

use super::{Failure, note, read_results};
use crate::gate::Outcome;
use crate::merge::merge_with_sources;
use crate::results::Results;
use std::path::PathBuf;

/// What to merge.
#[derive(Debug, Clone)]
pub struct MergeRequest {
    /// Result directories or results.json files.
    pub inputs: Vec<PathBuf>,
    /// Output directory for the merged results.json.
    pub out: PathBuf,
    /// Merge even when shards are missing (the gate then fails).
    pub allow_missing_shards: bool,
    /// The campaign the shards ran (default: the results' `campaign.source`).
    pub campaign: Option<PathBuf>,
}

/// Recompute the merged results' Monte Carlo families from the campaign: the one given with
/// `--campaign` (an error if it cannot be used), else the results' source file when it still
/// hashes the same. Without it the families are left out (a warning) rather than reported from
/// partial shards — unless the shards deferred family gates to this merge: those must be
/// decided, so that is invalid input (exit 2).
fn monte_carlo(
    req: &MergeRequest,
    had_families: bool,
    deferred: usize,
    merged: &mut Results,
) -> Result<(), Failure> {
    let (path, explicit) = match &req.campaign {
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
                    note(&format!(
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
                    ));
                }
            }
            Ok(())
        }
        Err(e) if explicit => Err(Failure::invalid(format!("--campaign {e}"))),
        Err(e) if deferred > 0 => Err(Failure::invalid(format!(
            "merge: the shards deferred {deferred} Monte Carlo family gate(s) to the merge, \
             which needs the campaign to decide them over every seed: {e}; pass --campaign FILE"
        ))),
        Err(e) => {
            if had_families {
                note(&format!(
                    "warning: Monte Carlo families not recomputed ({e}); pass --campaign FILE"
                ));
            }
            Ok(())
        }
    }
}

/// Copies each merged case's per-case files (`flights/CASE.json`, `flights/CASE.ulg`) from the
/// input whose attempt was kept into `OUT/flights/`, so the merged reports show the same event
/// logs and plots as the shards', and its PX4 files (`artifacts/CASE/`: PX4's console and
/// ULogs, every attempt's) into `OUT/artifacts/CASE/`, where the case's `rig_run.artifacts`
/// paths (relative to the output directory) point. A file the input does not have
/// (`--no-ulog`, an errored case, a SIL case) is not copied; an input that is the output
/// directory itself is left as it is.
fn copy_flights(req: &MergeRequest, merged: &Results, sources: &[usize]) -> std::io::Result<()> {
    use crate::results::detail::FLIGHTS_DIR;
    let out = req.out.join(FLIGHTS_DIR);
    let same = |a: &std::path::Path, b: &std::path::Path| match (a.canonicalize(), b.canonicalize())
    {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    for (c, &i) in merged.cases.iter().zip(sources) {
        let input = &req.inputs[i];
        let dir = if input.is_dir() {
            input.as_path()
        } else {
            input.parent().unwrap_or(std::path::Path::new("."))
        };
        let from_dir = dir.join(FLIGHTS_DIR);
        let stem = crate::basics::ids::sanitize(&c.id);
        for ext in ["json", "ulg"] {
            let from = from_dir.join(format!("{stem}.{ext}"));
            if !from.is_file() {
                continue;
            }
            std::fs::create_dir_all(&out)?;
            let to = out.join(format!("{stem}.{ext}"));
            if same(&from, &to) {
                continue;
            }
            link_or_copy(&from, &to)?;
        }
        let artifacts = dir.join(ARTIFACTS_DIR).join(&stem);
        if artifacts.is_dir() {
            let to = req.out.join(ARTIFACTS_DIR).join(&stem);
            std::fs::create_dir_all(&to)?;
            if !same(&artifacts, &to) {
                copy_tree(&artifacts, &to)?;
            }
        }
    }
    Ok(())
}

/// Folder of a rig case's kept PX4 files, inside the output directory (see
/// [`crate::results::RigRun::artifacts`]).
const ARTIFACTS_DIR: &str = "artifacts";

/// A hard link where the file system allows it (a ULog is ~0.7 MB), else a copy; replaces `to`.
fn link_or_copy(from: &std::path::Path, to: &std::path::Path) -> std::io::Result<()> {
    let _ = std::fs::remove_file(to);
    if std::fs::hard_link(from, to).is_err() {
        std::fs::copy(from, to)?;
    }
    Ok(())
}

/// Every file under `from` into `to` (which exists), sub-folders (`attempt-2/`) included.
fn copy_tree(from: &std::path::Path, to: &std::path::Path) -> std::io::Result<()> {
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            std::fs::create_dir_all(&target)?;
            copy_tree(&entry.path(), &target)?;
        } else {
            link_or_copy(&entry.path(), &target)?;
        }
    }
    Ok(())
}

/// Merge `req.inputs` into `req.out`; the outcome is the gate's on the merged results
/// (missing shards or cases fail it, as cases a run did not fly do).
pub fn merge_results(req: &MergeRequest) -> Result<Outcome, Failure> {
    let inputs = req
        .inputs
        .iter()
        .map(|p| read_results(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::invalid)?;
    let coverage = crate::merge::shard_coverage(&inputs)
        .map_err(|e| Failure::invalid(format!("merge: {e}")))?;
    if !coverage.is_complete() && !req.allow_missing_shards {
        let n = coverage.of.unwrap_or(0);
        let missing = coverage
            .missing
            .iter()
            .map(|k| format!("{k}/{n}"))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(Failure::invalid(format!(
            "merge: shard {missing} missing from the inputs: the merged results would lack its cases \
             (pass --allow-missing-shards to merge what is there; the gate then fails)"
        )));
    }
    let had_families = inputs.iter().any(|r| !r.monte_carlo.is_empty());
    let deferred = inputs
        .iter()
        .flat_map(|r| &r.monte_carlo)
        .filter(|f| f.gate_deferred)
        .count();
    let (mut merged, sources) =
        merge_with_sources(inputs).map_err(|e| Failure::invalid(format!("merge: {e}")))?;
    if !coverage.is_complete() {
        // Say in the results which shards they hold, rather than passing for a whole run.
        let n = coverage.of.unwrap_or(0);
        let present: Vec<String> = (1..=n)
            .filter(|k| !coverage.missing.contains(k))
            .map(|k| k.to_string())
            .collect();
        merged.campaign.shard = Some(format!(
            "{}/{n}{}",
            present.join(","),
            crate::gate::PARTIAL_MERGE
        ));
    }
    monte_carlo(req, had_families, deferred, &mut merged)?;
    std::fs::create_dir_all(&req.out)
        .and_then(|_| copy_flights(req, &merged, &sources))
        .and_then(|_| merged.write_to_dir(&req.out))
        .map_err(|e| Failure::infra(format!("writing {}: {e}", req.out.display())))?;
    note(&format!(
        "merged {} cases into {}",
        merged.cases.len(),
        req.out.join("results.json").display()
    ));
    Ok(super::print_outcome(&merged))
}
