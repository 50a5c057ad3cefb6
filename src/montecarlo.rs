//! Monte Carlo aggregation: every seed of a case is one flight; cases that differ only in their
//! seed form a *family*. Per family: the measured crash rate with a Wilson score interval, the
//! distribution of safety scores and fall velocities, P_crash and the Eq. 6 MTBF table from the
//! measured crash rate and from Eq. 5 at the mean score, and the `max_crash_rate_upper` gate.

use crate::assess::elos::{GroundRisk, crash_probability, required_mtbf_h};
use crate::campaign::Campaign;
use crate::case::Case;
pub use crate::results::montecarlo::{Distribution, FamilyResult, Histogram, Interval};
use crate::results::{CaseResult, MtbfRow};

/// z of a two-sided 95 % normal interval (Φ⁻¹(0.975)).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval for `successes` out of `n` trials at normal quantile `z`
/// (Wilson 1927). Unlike the Wald interval it stays inside [0, 1] and does not collapse to a
/// point at 0 or n successes, which is what a crash-rate bound needs. `n = 0` gives [0, 1].
pub fn wilson(successes: u64, n: u64, z: f64) -> Interval {
    if n == 0 {
        return Interval { lo: 0.0, hi: 1.0 };
    }
    let n_f = n as f64;
    let p = successes.min(n) as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    // At 0 (n) successes the bound is exactly 0 (1); clamp rounding either side.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes >= n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Interval { lo, hi }
}

/// Summarise finite values (non-finite ones are dropped); `None` for an empty sample.
/// `range` fixes the histogram range (e.g. [0, 1] for scores); otherwise [min, max].
pub fn distribution(
    values: &[f64],
    bins: usize,
    range: Option<(f64, f64)>,
) -> Option<Distribution> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
    let (lo, hi) = range.unwrap_or((v[0], v[n - 1]));
    let bins = bins.max(1);
    let mut counts = vec![0u64; bins];
    let width = hi - lo;
    for &x in &v {
        let b = if width > 0.0 {
            ((x - lo) / width * bins as f64).floor()
        } else {
            0.0
        };
        let b = if b.is_finite() {
            b.clamp(0.0, (bins - 1) as f64) as usize
        } else {
            0
        };
        counts[b] += 1;
    }
    Some(Distribution {
        n,
        min: v[0],
        median,
        p95: v[rank - 1],
        max: v[n - 1],
        mean: v.iter().sum::<f64>() / n as f64,
        histogram: Histogram { lo, hi, counts },
    })
}

/// The family key of a case: its content hash with the seed set to 0.
pub fn family_hash(case: &Case) -> String {
    crate::campaign::hash::family_hash(case)
}

/// The family name: the id without a trailing `-s<seed>`.
pub fn family_name(case: &Case) -> String {
    let suffix = format!("-s{}", case.seed);
    case.id
        .strip_suffix(&suffix)
        .unwrap_or(&case.id)
        .to_string()
}

fn mtbf_rows(campaign: &Campaign, p_crash: f64) -> Vec<MtbfRow> {
    let e = &campaign.elos;
    let risk = GroundRisk {
        exposed_area_m2: e.exposed_area_m2,
        penetration: e.penetration,
        target_per_h: e.target_fatality_rate_per_h,
    };
    let mut rows = Vec::new();
    for d in &campaign.densities {
        for &m in &campaign.mitigations {
            // The campaign was validated on load; a cell outside the domain is left out.
            let Ok(hours) = required_mtbf_h(p_crash, d.people_per_m2, m, &risk) else {
                continue;
            };
            rows.push(MtbfRow {
                district: d.name.clone(),
                density_per_m2: d.people_per_m2,
                mitigation: m,
                hours,
                p_elos: None,
                passed: None,
            });
        }
    }
    rows
}

/// Defer every family gate of a shard's results to `merge`: a shard that flew 2 of 20 seeds
/// without a crash must neither pass nor fail the family's crash-rate bound.
pub fn defer_gates(families: &mut [FamilyResult]) {
    for f in families
        .iter_mut()
        .filter(|f| f.max_crash_rate_upper.is_some())
    {
        f.gate_passed = None;
        f.gate_deferred = true;
    }
}

/// The campaign's `monte_carlo.min_seeds` (at least 1).
fn min_seeds(campaign: &Campaign) -> usize {
    campaign
        .monte_carlo
        .as_ref()
        .map_or_else(
            || crate::campaign::MonteCarlo::default().min_seeds,
            |m| m.min_seeds,
        )
        .max(1)
}

/// Aggregate the flown cases into families of at least `min_seeds` cases, in order of first
/// appearance. `pairs` holds each case with its result (`None` if it was not run); a case
/// whose hash repeats an earlier one is the same flight and is counted once.
pub fn aggregate(campaign: &Campaign, pairs: &[(&Case, Option<&CaseResult>)]) -> Vec<FamilyResult> {
    aggregate_samples(campaign, &samples_of(pairs))
}

/// What a family's aggregate reads of one flown case: its score, and whether and how fast it
/// fell; `None` inside a [`Sample`] for a case flown without an assessment (an error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessed {
    pub safety_score: f64,
    pub is_fall: bool,
    pub fall_vel_mps: f64,
}

/// One case's part in its family: `None` = not run, `Some(None)` = run but not assessed.
pub type Sample = Option<Option<Assessed>>;

impl Assessed {
    /// The part of a case's record a family's aggregate reads (`None` = an error).
    pub fn of(r: &CaseResult) -> Option<Assessed> {
        r.assessment.as_ref().map(|a| Assessed {
            safety_score: a.safety_score,
            is_fall: a.is_fall,
            fall_vel_mps: a.fall_vel_mps,
        })
    }
}

fn samples_of<'a>(pairs: &[(&'a Case, Option<&CaseResult>)]) -> Vec<(&'a Case, Sample)> {
    pairs
        .iter()
        .map(|&(c, r)| (c, r.map(Assessed::of)))
        .collect()
}

/// [`aggregate`] from each case's [`Sample`] instead of its record: what `rflysat run` keeps
/// of a flown case (24 bytes) once its line is in results.json.
pub fn aggregate_samples(campaign: &Campaign, pairs: &[(&Case, Sample)]) -> Vec<FamilyResult> {
    let min_seeds = min_seeds(campaign);
    aggregate_where(campaign, pairs, |_, members| members >= min_seeds)
}

/// A shard's families, every gate deferred (see [`defer_gates`]): the families of the whole
/// selection `all` (every shard's cases) of at least `min_seeds` cases, each over the seeds
/// this shard flew (`pairs`), however few. A shard that flew 1 of a family's 4 seeds records
/// it too, so the shard says the gate is deferred and the merge must decide it (it cannot
/// drop a family no shard recorded).
pub fn aggregate_shard(
    campaign: &Campaign,
    pairs: &[(&Case, Option<&CaseResult>)],
    all: &[Case],
) -> Vec<FamilyResult> {
    aggregate_shard_samples(campaign, &samples_of(pairs), all)
}

/// [`aggregate_shard`] from each case's [`Sample`].
pub fn aggregate_shard_samples(
    campaign: &Campaign,
    pairs: &[(&Case, Sample)],
    all: &[Case],
) -> Vec<FamilyResult> {
    let min_seeds = min_seeds(campaign);
    let mut sizes: std::collections::HashMap<String, usize> = Default::default();
    let mut seen = std::collections::HashSet::new();
    for c in all.iter().filter(|c| seen.insert(c.hash.as_str())) {
        *sizes.entry(family_hash(c)).or_default() += 1;
    }
    let mut families = aggregate_where(campaign, pairs, |h, _| {
        sizes.get(h).is_some_and(|n| *n >= min_seeds)
    });
    defer_gates(&mut families);
    families
}

/// The families of `pairs` (in order of first appearance) that `keep(family hash, members)`
/// accepts.
fn aggregate_where(
    campaign: &Campaign,
    pairs: &[(&Case, Sample)],
    keep: impl Fn(&str, usize) -> bool,
) -> Vec<FamilyResult> {
    let settings = campaign.monte_carlo.clone().unwrap_or_default();
    let mut order: Vec<String> = Vec::new();
    let mut groups: std::collections::HashMap<String, Vec<(&Case, Sample)>> =
        std::collections::HashMap::new();
    // One flight counts once: an explicit case identical to a member of a `seeds:` family
    // (same case hash) is the same flight, not another sample of the family.
    let mut seen = std::collections::HashSet::new();
    for &(c, r) in pairs {
        if !seen.insert(c.hash.as_str()) {
            continue;
        }
        let h = family_hash(c);
        if !groups.contains_key(&h) {
            order.push(h.clone());
        }
        groups.entry(h).or_default().push((c, r));
    }
    let mut out = Vec::new();
    for h in order {
        let members = &groups[&h];
        if !keep(&h, members.len()) {
            continue;
        }
        out.push(family(campaign, &settings, &h, members));
    }
    out
}

fn family(
    campaign: &Campaign,
    settings: &crate::campaign::MonteCarlo,
    hash: &str,
    members: &[(&Case, Sample)],
) -> FamilyResult {
    let first = members[0].0;
    let mut flights = 0u64;
    let mut errors = 0u64;
    let mut crashes = 0u64;
    let mut scores = Vec::new();
    let mut fall_vels = Vec::new();
    for (_, r) in members {
        match r.flatten() {
            Some(a) => {
                flights += 1;
                scores.push(a.safety_score);
                if a.is_fall {
                    crashes += 1;
                    fall_vels.push(a.fall_vel_mps);
                }
            }
            None => errors += 1,
        }
    }
    let crash_rate = if flights > 0 {
        crashes as f64 / flights as f64
    } else {
        0.0
    };
    let interval = wilson(crashes, flights, Z_95);
    let bins = settings.histogram_bins;
    let safety_score = distribution(&scores, bins, Some((0.0, 1.0)));
    let penalty_k = first.faults.first().map_or(0.0, |f| f.penalty_k);
    let p_eq5 = safety_score
        .as_ref()
        .and_then(|d| crash_probability(d.mean, penalty_k, campaign.assessment.eta).ok());
    let gate = campaign.gates.max_crash_rate_upper;
    FamilyResult {
        family: family_name(first),
        family_hash: hash.to_string(),
        frame: first.frame.name.clone(),
        faults: first.faults.iter().map(|f| f.name.clone()).collect(),
        case_ids: members.iter().map(|(c, _)| c.id.clone()).collect(),
        seeds: members.iter().map(|(c, _)| c.seed).collect(),
        flights,
        errors,
        crashes,
        crash_rate,
        confidence: 0.95,
        crash_rate_interval: interval,
        safety_score,
        fall_vel_mps: distribution(&fall_vels, bins, None),
        penalty_k,
        p_crash_measured: crash_rate,
        p_crash_measured_upper: interval.hi,
        p_crash_eq5_mean_score: p_eq5,
        mtbf_required_h_measured: mtbf_rows(campaign, crash_rate),
        mtbf_required_h_measured_upper: mtbf_rows(campaign, interval.hi),
        mtbf_required_h_eq5: p_eq5.map(|p| mtbf_rows(campaign, p)).unwrap_or_default(),
        max_crash_rate_upper: gate,
        gate_passed: gate.map(|g| flights > 0 && interval.hi <= g),
        gate_deferred: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn wilson_matches_newcombe_1998_table() {
        // Newcombe, Statistics in Medicine 17 (1998) 857-872, Table I, method 3 (score).
        for (x, n, lo, hi) in [
            (81, 263, 0.2553, 0.3662),
            (15, 148, 0.0624, 0.1605),
            (0, 20, 0.0, 0.1611),
            (1, 29, 0.0061, 0.1718),
        ] {
            let i = wilson(x, n, Z_95);
            assert!(
                close(i.lo, lo, 5e-5) && close(i.hi, hi, 5e-5),
                "{x}/{n}: {i:?}"
            );
        }
    }

    #[test]
    fn wilson_of_all_or_nothing_touches_the_end() {
        let i = wilson(10, 10, Z_95);
        assert_eq!(i.hi, 1.0);
        assert!(i.lo > 0.6 && i.lo < 0.8);
        assert_eq!(wilson(0, 0, Z_95), Interval { lo: 0.0, hi: 1.0 });
    }

    #[test]
    fn distribution_takes_nearest_rank_p95_and_midpoint_median() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        let d = distribution(&v, 4, Some((0.0, 20.0))).unwrap();
        assert_eq!((d.min, d.median, d.p95, d.max), (1.0, 10.5, 19.0, 20.0));
        assert_eq!(d.histogram.counts, vec![4, 5, 5, 6]);
        assert_eq!(d.histogram.counts.iter().sum::<u64>(), 20);
        assert!(distribution(&[f64::NAN], 3, None).is_none());
    }
}
