//! `rflysat merge`: combine the results of shards (or of repeated runs) into one results file.
//!
//! Rules:
//! * Inputs must come from the same campaign (same id and campaign file digest).
//! * Cases are keyed by id and content hash and restored to campaign order (`index`).
//! * A case present in several inputs keeps its **worst** real verdict (fail > error > pass);
//!   rig errors only count when no real verdict exists. When the attempts disagree (e.g. a rig
//!   error, then a pass on retry) the kept result is marked `flaky` and the other attempts'
//!   verdicts are listed in `attempts`.
//! * The merged campaign metadata is the unsharded one, so merging every shard of a run gives
//!   the bytes of the unsharded run's results.

use crate::results::Verdict;
use crate::results::{CaseResult, Results};
use std::collections::BTreeMap;

/// Why inputs cannot be merged.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MergeError {
    #[error("nothing to merge")]
    Empty,
    #[error(
        "input {index} is from campaign `{found}` (file sha256 {found_sha}), the first from `{expected}` ({expected_sha})"
    )]
    OtherCampaign {
        index: usize,
        expected: String,
        expected_sha: String,
        found: String,
        found_sha: String,
    },
    #[error("input {index} was run with --filter `{found}`, the first with `{expected}`")]
    OtherFilter {
        index: usize,
        expected: String,
        found: String,
    },
}

/// Severity rank for keep-worst: higher is worse. Rig errors are not evidence.
fn rank(v: Verdict) -> u8 {
    match v {
        Verdict::RigError => 0,
        Verdict::Pass => 1,
        Verdict::Error => 2,
        Verdict::Fail => 3,
    }
}

/// Merge results (in the order given).
pub fn merge(inputs: Vec<Results>) -> Result<Results, MergeError> {
    merge_with_sources(inputs).map(|(r, _)| r)
}

/// [`merge`], and for each merged case the input (0-based, in the order given) whose attempt
/// was kept, so that the case's per-case files (`flights/CASE.*`) can be taken from it.
pub fn merge_with_sources(inputs: Vec<Results>) -> Result<(Results, Vec<usize>), MergeError> {
    let mut it = inputs.into_iter();
    let first = it.next().ok_or(MergeError::Empty)?;
    let mut meta = first.campaign.clone();
    let mut groups: BTreeMap<(usize, String, String), Vec<(usize, CaseResult)>> = BTreeMap::new();
    // Searches run once (unsharded or shard 1): keep the first input's that has them. Monte
    // Carlo families need the campaign's cases: see [`recompute_monte_carlo`].
    let mut searches = Vec::new();
    let mut add = |input: usize, r: Results| {
        if searches.is_empty() {
            searches = r.searches;
        }
        for c in r.cases {
            groups
                .entry((c.index, c.id.clone(), c.hash.clone()))
                .or_default()
                .push((input, c));
        }
    };
    add(0, first);
    for (i, r) in it.enumerate() {
        let index = i + 1;
        if r.campaign.id != meta.id || r.campaign.source_sha256 != meta.source_sha256 {
            return Err(MergeError::OtherCampaign {
                index,
                expected: meta.id.clone(),
                expected_sha: meta.source_sha256.clone(),
                found: r.campaign.id.clone(),
                found_sha: r.campaign.source_sha256.clone(),
            });
        }
        if r.campaign.filter != meta.filter {
            return Err(MergeError::OtherFilter {
                index,
                expected: meta.filter.clone().unwrap_or_default(),
                found: r.campaign.filter.clone().unwrap_or_default(),
            });
        }
        add(index, r);
    }
    let (sources, cases): (Vec<usize>, Vec<CaseResult>) =
        groups.into_values().map(keep_worst).unzip();
    meta.shard = None;
    meta.cases_selected = cases.len();
    meta.reproduce = match &meta.filter {
        Some(f) => format!("rflysat run {} --filter '{f}'", meta.source),
        None => format!("rflysat run {}", meta.source),
    };
    Ok((
        Results {
            campaign: meta,
            cases,
            searches,
            monte_carlo: vec![],
            twin: None,
        },
        sources,
    ))
}

/// Recompute the Monte Carlo families of merged results from the campaign they came from, so
/// a family whose seeds were split across shards is aggregated whole (a shard alone sees only
/// its part, and drops a family with fewer than `min_seeds` members there). Every campaign
/// case that has a merged result takes part, in campaign order, exactly as in an unsharded
/// run. `Err` if the campaign is not the one the results came from.
pub fn recompute_monte_carlo(
    campaign: &crate::campaign::Campaign,
    campaign_sha256: &str,
    merged: &mut Results,
) -> Result<(), String> {
    if campaign.id != merged.campaign.id || campaign_sha256 != merged.campaign.source_sha256 {
        return Err(format!(
            "campaign {} (sha256 {campaign_sha256}) is not the one the results came from ({}, sha256 {})",
            campaign.id, merged.campaign.id, merged.campaign.source_sha256
        ));
    }
    let by_id: std::collections::HashMap<&str, &CaseResult> =
        merged.cases.iter().map(|c| (c.id.as_str(), c)).collect();
    let pairs: Vec<(&crate::case::Case, Option<&CaseResult>)> = campaign
        .cases
        .iter()
        .filter_map(|c| by_id.get(c.id.as_str()).map(|r| (c, Some(*r))))
        .collect();
    merged.monte_carlo = crate::montecarlo::aggregate(campaign, &pairs);
    Ok(())
}

/// The worst attempt (with the input it came from), marked flaky when the verdicts differ.
fn keep_worst(mut attempts: Vec<(usize, CaseResult)>) -> (usize, CaseResult) {
    if attempts.len() == 1 {
        return attempts.remove(0);
    }
    // Stable: among equally bad attempts the first one given wins.
    let worst = (0..attempts.len())
        .max_by_key(|&i| (rank(attempts[i].1.verdict), usize::MAX - i))
        .unwrap_or(0);
    let verdicts: Vec<Verdict> = attempts.iter().map(|a| a.1.verdict).collect();
    let (source, mut kept) = attempts.swap_remove(worst);
    let differ = verdicts.iter().any(|v| *v != kept.verdict);
    if differ {
        kept.flaky = true;
        for (i, v) in verdicts.iter().enumerate() {
            if i != worst {
                kept.attempts
                    .push(format!("merged attempt: {}", v.as_str()));
            }
        }
    }
    (source, kept)
}

/// Which shards of a sharded run the inputs hold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardCoverage {
    /// `N` of `--shard K/N`, when every input is a shard (`None` if any input is a whole run).
    pub of: Option<u64>,
    /// Shards (1-based) that are in none of the inputs, in order.
    pub missing: Vec<u64>,
}

impl ShardCoverage {
    pub fn is_complete(&self) -> bool {
        self.missing.is_empty()
    }
}

/// Why the inputs' shards do not fit together.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("input {index} has shard `{found}`, which is not K/N")]
    Unreadable { index: usize, found: String },
    #[error("input {index} is shard {found}, the first shard input is one of {expected} shards")]
    OtherCount {
        index: usize,
        expected: u64,
        found: String,
    },
}

/// Check that sharded inputs cover every shard: merging shards 1/3 and 3/3 without 2/3 would
/// silently lose a third of the campaign. An unsharded input covers everything.
pub fn shard_coverage(inputs: &[Results]) -> Result<ShardCoverage, ShardError> {
    let mut of = None;
    let mut present = std::collections::BTreeSet::new();
    for (index, r) in inputs.iter().enumerate() {
        let Some(s) = r.campaign.shard.as_deref() else {
            return Ok(ShardCoverage {
                of: None,
                missing: vec![],
            });
        };
        let parsed = s.split_once('/').and_then(|(k, n)| {
            let k: u64 = k.trim().parse().ok()?;
            let n: u64 = n.trim().parse().ok()?;
            (k >= 1 && k <= n).then_some((k, n))
        });
        let Some((k, n)) = parsed else {
            return Err(ShardError::Unreadable {
                index,
                found: s.to_string(),
            });
        };
        match of {
            None => of = Some(n),
            Some(expected) if expected != n => {
                return Err(ShardError::OtherCount {
                    index,
                    expected,
                    found: s.to_string(),
                });
            }
            Some(_) => {}
        }
        present.insert(k);
    }
    let missing = match of {
        Some(n) => (1..=n).filter(|k| !present.contains(k)).collect(),
        None => vec![],
    };
    Ok(ShardCoverage { of, missing })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::{CampaignMeta, RESULTS_FORMAT};

    fn meta() -> CampaignMeta {
        CampaignMeta {
            results_format: RESULTS_FORMAT,
            id: "k".into(),
            name: "K".into(),
            description: String::new(),
            source: "k.yaml".into(),
            source_sha256: "abc".into(),
            rflysat_version: "0".into(),
            catalog: "rflysim-default".into(),
            requirements: vec![],
            hazards: vec![],
            densities: vec![],
            mitigations: vec![],
            elos: Default::default(),
            assessment: Default::default(),
            gates: Default::default(),
            filter: None,
            shard: None,
            cases_in_campaign: 3,
            cases_selected: 3,
            reproduce: "rflysat run k.yaml".into(),
        }
    }

    fn case(index: usize, v: Verdict) -> CaseResult {
        CaseResult {
            index,
            id: format!("C{index}"),
            hash: format!("h{index}"),
            seed: 1,
            mode: Default::default(),
            frame: "f".into(),
            traces: vec![],
            faults: vec![],
            legacy_sequence: None,
            verdict: v,
            gate_failures: vec![],
            error: None,
            rig: None,
            attempts: vec![],
            flaky: false,
            rig_run: None,
            assessment: None,
        }
    }

    fn results(shard: Option<&str>, cases: Vec<CaseResult>) -> Results {
        let mut m = meta();
        m.shard = shard.map(str::to_string);
        m.cases_selected = cases.len();
        Results {
            campaign: m,
            cases,
            searches: vec![],
            monte_carlo: vec![],
            twin: None,
        }
    }

    #[test]
    fn shard_coverage_names_the_missing_shards() {
        let shard = |s: &str| results(Some(s), vec![]);
        let all = [shard("1/3"), shard("2/3"), shard("3/3")];
        assert!(shard_coverage(&all).unwrap().is_complete());
        let gap = shard_coverage(&[shard("3/3"), shard("1/3")]).unwrap();
        assert_eq!(gap.of, Some(3));
        assert_eq!(gap.missing, vec![2]);
        // A whole run covers every case, whatever shards come with it.
        let whole = shard_coverage(&[shard("1/3"), results(None, vec![])]).unwrap();
        assert!(whole.is_complete());
        assert!(matches!(
            shard_coverage(&[shard("1/3"), shard("2/4")]),
            Err(ShardError::OtherCount { index: 1, .. })
        ));
        assert!(matches!(
            shard_coverage(&[shard("two of three")]),
            Err(ShardError::Unreadable { index: 0, .. })
        ));
    }

    #[test]
    fn shards_merge_back_into_campaign_order_with_unsharded_metadata() {
        let whole = results(
            None,
            vec![
                case(0, Verdict::Pass),
                case(1, Verdict::Fail),
                case(2, Verdict::Pass),
            ],
        );
        let a = results(Some("1/2"), vec![case(1, Verdict::Fail)]);
        let b = results(
            Some("2/2"),
            vec![case(0, Verdict::Pass), case(2, Verdict::Pass)],
        );
        let merged = merge(vec![a, b]).unwrap();
        assert_eq!(
            serde_json::to_string(&merged).unwrap(),
            serde_json::to_string(&whole).unwrap()
        );
    }

    #[test]
    fn duplicates_keep_the_worst_verdict_and_a_retried_pass_is_flaky() {
        let a = results(
            None,
            vec![case(0, Verdict::RigError), case(1, Verdict::Pass)],
        );
        let b = results(None, vec![case(0, Verdict::Pass), case(1, Verdict::Fail)]);
        let m = merge(vec![a, b]).unwrap();
        assert_eq!(m.cases[0].verdict, Verdict::Pass);
        assert!(m.cases[0].flaky, "rig error then pass is flaky");
        assert_eq!(m.cases[1].verdict, Verdict::Fail, "keep-worst");
        assert!(m.cases[1].flaky);
        let same = merge(vec![
            results(None, vec![case(0, Verdict::Pass)]),
            results(None, vec![case(0, Verdict::Pass)]),
        ])
        .unwrap();
        assert!(!same.cases[0].flaky);
    }

    #[test]
    fn results_of_another_campaign_are_refused() {
        let a = results(None, vec![case(0, Verdict::Pass)]);
        let mut b = results(None, vec![case(1, Verdict::Pass)]);
        b.campaign.source_sha256 = "other".into();
        assert!(matches!(
            merge(vec![a, b]),
            Err(MergeError::OtherCampaign { .. })
        ));
        assert_eq!(merge(vec![]), Err(MergeError::Empty));
    }
}
