//! Regression against a baseline: which cases changed verdict, level, fall or score between
//! two results files.
//!
//! Cases are matched by id. A change is a **regression** when the new result is worse: the
//! verdict went from pass to fail/error, the vehicle now falls, the safety level is more
//! severe, or the score dropped by more than the tolerance. Improvements are listed too.
//! Cases only in one file are reported as added/removed; a changed content hash is noted
//! (the case itself changed, not only the software under test).

pub use crate::results::comparison::{CaseChange, Comparison};

use crate::campaign::SafetyLevel;
use crate::results::Verdict;
use crate::results::{CaseResult, Results};
use std::collections::BTreeMap;

/// Options of a comparison.
#[derive(Debug, Clone, Copy)]
pub struct CompareOptions {
    /// A score change within ± this is not a change.
    pub score_tolerance: f64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            score_tolerance: 0.05,
        }
    }
}

fn level_of(c: &CaseResult) -> Option<SafetyLevel> {
    c.assessment.as_ref().map(|a| a.safety_level)
}

fn verdict_rank(v: Verdict) -> u8 {
    match v {
        Verdict::Pass => 0,
        Verdict::RigError => 1,
        Verdict::Error => 2,
        Verdict::Fail => 3,
    }
}

/// Compare `new` against `baseline`.
pub fn compare(baseline: &Results, new: &Results, opts: CompareOptions) -> Comparison {
    let base: BTreeMap<&str, &CaseResult> =
        baseline.cases.iter().map(|c| (c.id.as_str(), c)).collect();
    let newm: BTreeMap<&str, &CaseResult> = new.cases.iter().map(|c| (c.id.as_str(), c)).collect();
    let mut changes = Vec::new();
    let mut unchanged = 0;
    // Baseline order first, then cases only in the new results.
    let ids: Vec<&str> = baseline
        .cases
        .iter()
        .map(|c| c.id.as_str())
        .chain(
            new.cases
                .iter()
                .map(|c| c.id.as_str())
                .filter(|id| !base.contains_key(id)),
        )
        .collect();
    for id in ids {
        let (b, n) = (base.get(id).copied(), newm.get(id).copied());
        let mut ch = CaseChange {
            id: id.to_string(),
            change: "changed",
            baseline_verdict: b.map(|c| c.verdict),
            new_verdict: n.map(|c| c.verdict),
            baseline_level: b.and_then(level_of),
            new_level: n.and_then(level_of),
            baseline_score: b.and_then(|c| c.assessment.as_ref().map(|a| a.safety_score)),
            new_score: n.and_then(|c| c.assessment.as_ref().map(|a| a.safety_score)),
            baseline_fall: b.and_then(|c| c.assessment.as_ref().map(|a| a.is_fall)),
            new_fall: n.and_then(|c| c.assessment.as_ref().map(|a| a.is_fall)),
            case_changed: matches!((b, n), (Some(b), Some(n)) if b.hash != n.hash),
            reasons: vec![],
        };
        let (Some(b), Some(n)) = (b, n) else {
            ch.change = if b.is_none() { "added" } else { "removed" };
            changes.push(ch);
            continue;
        };
        let (mut worse, mut better) = (false, false);
        if b.verdict != n.verdict {
            ch.reasons.push(format!(
                "verdict {} → {}",
                b.verdict.as_str(),
                n.verdict.as_str()
            ));
            match verdict_rank(n.verdict).cmp(&verdict_rank(b.verdict)) {
                std::cmp::Ordering::Greater => worse = true,
                std::cmp::Ordering::Less => better = true,
                _ => {}
            }
        }
        if let (Some(bf), Some(nf)) = (ch.baseline_fall, ch.new_fall)
            && bf != nf
        {
            ch.reasons.push(if nf {
                "now falls".into()
            } else {
                "no longer falls".into()
            });
            if nf { worse = true } else { better = true }
        }
        if let (Some(bl), Some(nl)) = (level_of(b), level_of(n))
            && bl != nl
        {
            ch.reasons
                .push(format!("level {} → {}", bl.as_str(), nl.as_str()));
            if nl > bl { worse = true } else { better = true }
        }
        if let (Some(bs), Some(ns)) = (ch.baseline_score, ch.new_score)
            && (ns - bs).abs() > opts.score_tolerance
        {
            ch.reasons.push(format!("score {bs:.3} → {ns:.3}"));
            if ns < bs { worse = true } else { better = true }
        }
        if ch.reasons.is_empty() {
            unchanged += 1;
            continue;
        }
        ch.change = if worse {
            "regression"
        } else if better {
            "improvement"
        } else {
            "changed"
        };
        changes.push(ch);
    }
    Comparison {
        baseline: baseline.campaign.id.clone(),
        new: new.campaign.id.clone(),
        score_tolerance: opts.score_tolerance,
        unchanged,
        regressions: changes.iter().filter(|c| c.change == "regression").count(),
        improvements: changes.iter().filter(|c| c.change == "improvement").count(),
        changes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::sample;

    fn results(cases: Vec<CaseResult>) -> Results {
        Results {
            campaign: sample::meta("k", cases.len()),
            cases,
            searches: vec![],
            monte_carlo: vec![],
            twin: None,
        }
    }

    #[test]
    fn a_deliberate_regression_is_caught_and_noise_within_tolerance_is_not() {
        let base = results(vec![
            sample::case(
                0,
                "A",
                Verdict::Pass,
                Some(sample::assessment(false, 0.95, SafetyLevel::Unaffected)),
            ),
            sample::case(
                1,
                "B",
                Verdict::Pass,
                Some(sample::assessment(false, 0.90, SafetyLevel::Unaffected)),
            ),
            sample::case(
                2,
                "C",
                Verdict::Fail,
                Some(sample::assessment(true, 0.02, SafetyLevel::Disaster)),
            ),
        ]);
        let new = results(vec![
            sample::case(
                0,
                "A",
                Verdict::Pass,
                Some(sample::assessment(false, 0.93, SafetyLevel::Unaffected)),
            ),
            sample::case(
                1,
                "B",
                Verdict::Fail,
                Some(sample::assessment(true, 0.01, SafetyLevel::Disaster)),
            ),
            sample::case(
                2,
                "C",
                Verdict::Pass,
                Some(sample::assessment(false, 0.80, SafetyLevel::Slight)),
            ),
            sample::case(
                3,
                "D",
                Verdict::Pass,
                Some(sample::assessment(false, 0.99, SafetyLevel::Unaffected)),
            ),
        ]);
        let c = compare(&base, &new, CompareOptions::default());
        assert_eq!(c.unchanged, 1, "A moved 0.02, within the 0.05 tolerance");
        assert_eq!(c.regressions, 1);
        let b = c.changes.iter().find(|x| x.id == "B").unwrap();
        assert_eq!(b.change, "regression");
        assert!(
            b.reasons.iter().any(|r| r == "now falls"),
            "{:?}",
            b.reasons
        );
        assert_eq!(
            c.changes.iter().find(|x| x.id == "C").unwrap().change,
            "improvement"
        );
        assert_eq!(
            c.changes.iter().find(|x| x.id == "D").unwrap().change,
            "added"
        );
        let strict = compare(
            &base,
            &new,
            CompareOptions {
                score_tolerance: 0.01,
            },
        );
        assert_eq!(
            strict.regressions, 2,
            "A's 0.02 drop counts with a 0.01 tolerance"
        );
    }
}
