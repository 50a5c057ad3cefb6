//! The twin comparison (`rflysat run --twin`): every selected case flown by the built-in
//! autopilot and by PX4 SITL on the same vehicle model, faults and seed, one row per case and
//! the agreement computed from the rows.
//!
//! Evidence, not a gate: the case results (`cases` of results.json) gate as the campaign says;
//! this object says how far the built-in autopilot's verdicts match PX4's. A twin flight that
//! gave no evidence (an error or a rig error) is a run failure (`results::outcome`), so it
//! shows in the exit code and every report rather than silently shrinking `n`.

use super::{CaseResult, SafetyLevel, Verdict};
use serde::{Deserialize, Serialize};

/// How many rows the summary lists as the worst differences.
pub const WORST_SHOWN: usize = 5;

/// One autopilot's flight of a case, as the twin row reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwinSide {
    pub verdict: Verdict,
    /// Fall / no fall (None: the flight gave no assessment).
    pub is_fall: Option<bool>,
    /// Fall time, s after the injection.
    pub fall_time_since_injection_s: Option<f64>,
    /// The reference's FallVel, m/s.
    pub fall_vel_mps: Option<f64>,
    pub status_after_fault: Option<String>,
    pub safety_score: Option<f64>,
    pub safety_level: Option<SafetyLevel>,
    /// Failsafes the autopilot took (kind), in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failsafes: Vec<String>,
    /// Why there is no assessment (case error or rig error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The rig it flew on (PX4 side).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<String>,
}

impl TwinSide {
    /// The row side of a case result.
    pub fn of(r: &CaseResult) -> TwinSide {
        let a = r.assessment.as_ref();
        TwinSide {
            verdict: r.verdict,
            is_fall: a.map(|a| a.is_fall),
            fall_time_since_injection_s: a.and_then(|a| a.fall_time_since_injection_s),
            fall_vel_mps: a.map(|a| a.fall_vel_mps),
            status_after_fault: a.and_then(|a| a.status_after_fault.clone()),
            safety_score: a.map(|a| a.safety_score),
            safety_level: a.map(|a| a.safety_level),
            failsafes: a
                .map(|a| a.failsafes.iter().map(|(k, _)| k.clone()).collect())
                .unwrap_or_default(),
            error: r.error.clone(),
            rig: r.rig.clone(),
        }
    }

    /// Did this flight give an assessment?
    pub fn assessed(&self) -> bool {
        self.is_fall.is_some()
    }
}

/// One case flown by both autopilots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwinRow {
    pub id: String,
    /// Which of the two flights is the case's result in `cases` (the campaign's mode:
    /// `builtin` for a SIL case, `px4` for a HIL case); the other is evidence only.
    pub gates: String,
    pub builtin: TwinSide,
    pub px4: TwinSide,
    /// Wait added before the PX4 flight's first command so PX4's estimator can converge
    /// before arming (0 when the sequence already waits long enough), s; every later time of
    /// the PX4 flight is shifted by it. Fall times are counted from the injection.
    pub px4_lead_s: f64,
    /// Both flights assessed and fall / no fall the same (None: a side gave no assessment).
    pub fall_agrees: Option<bool>,
    /// Both flights assessed and the same profust level.
    pub level_agrees: Option<bool>,
    /// PX4's score minus the built-in's.
    pub score_diff: Option<f64>,
    /// PX4's fall time after injection minus the built-in's, s (both fell).
    pub fall_time_diff_s: Option<f64>,
    /// PX4's level minus the built-in's, in steps of [`SafetyLevel::ALL`] (positive: PX4
    /// judged it more severe).
    pub level_steps: Option<i32>,
}

fn level_rank(l: SafetyLevel) -> i32 {
    SafetyLevel::ALL.iter().position(|x| *x == l).unwrap_or(0) as i32
}

impl TwinRow {
    /// The row of one case from its two results.
    pub fn of(builtin: &CaseResult, px4: &CaseResult, px4_lead_s: f64, gates: &str) -> TwinRow {
        let b = TwinSide::of(builtin);
        let p = TwinSide::of(px4);
        let both = b.assessed() && p.assessed();
        let fall_agrees = both.then(|| b.is_fall == p.is_fall);
        let level_agrees = both.then(|| b.safety_level == p.safety_level);
        let score_diff = match (b.safety_score, p.safety_score) {
            (Some(x), Some(y)) => Some(y - x),
            _ => None,
        };
        let fall_time_diff_s = match (b.fall_time_since_injection_s, p.fall_time_since_injection_s)
        {
            (Some(x), Some(y)) => Some(y - x),
            _ => None,
        };
        let level_steps = match (b.safety_level, p.safety_level) {
            (Some(x), Some(y)) => Some(level_rank(y) - level_rank(x)),
            _ => None,
        };
        TwinRow {
            id: builtin.id.clone(),
            gates: gates.to_string(),
            builtin: b,
            px4: p,
            px4_lead_s,
            fall_agrees,
            level_agrees,
            score_diff,
            fall_time_diff_s,
            level_steps,
        }
    }
}

/// A row among the worst differences, with why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwinWorst {
    pub id: String,
    pub what: String,
}

/// The `twin` object of results.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwinSummary {
    /// Which results gate the run (`cases`): the text says it (the campaign's own mode per
    /// case; the other autopilot's flights are evidence only).
    pub gating: String,
    /// PX4 build flown (`firmware_version` PX4 reported, if any flight reported it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub px4_version: Option<String>,
    /// Rows where both flights were assessed (the denominators).
    pub n: usize,
    /// Rows whose fall / no fall agree, and whose level agree.
    pub fall_agree: usize,
    pub level_agree: usize,
    /// fall_agree / n and level_agree / n (None when n = 0).
    pub fall_agreement: Option<f64>,
    pub level_agreement: Option<f64>,
    /// Rows where a side gave no assessment (error or rig error), by side.
    pub builtin_errors: usize,
    pub px4_errors: usize,
    pub px4_rig_errors: usize,
    /// Largest |score difference| and |fall-time difference| over the rows.
    pub max_abs_score_diff: Option<f64>,
    pub max_abs_fall_time_diff_s: Option<f64>,
    /// The worst rows: fall disagreements first, then the largest level and score gaps.
    pub worst: Vec<TwinWorst>,
    /// One row per selected case, in campaign order.
    pub cases: Vec<TwinRow>,
}

fn ratio(k: usize, n: usize) -> Option<f64> {
    (n > 0).then(|| k as f64 / n as f64)
}

fn max_abs(it: impl Iterator<Item = f64>) -> Option<f64> {
    it.map(f64::abs)
        .fold(None, |m, x| Some(m.map_or(x, |m: f64| m.max(x))))
}

fn yes(b: Option<bool>) -> &'static str {
    match b {
        Some(true) => "fall",
        Some(false) => "no fall",
        None => "no assessment",
    }
}

impl TwinSummary {
    /// The summary of `rows`: every number is counted from them.
    pub fn of(rows: Vec<TwinRow>, gating: String, px4_version: Option<String>) -> TwinSummary {
        let both: Vec<&TwinRow> = rows.iter().filter(|r| r.fall_agrees.is_some()).collect();
        let n = both.len();
        let fall_agree = both.iter().filter(|r| r.fall_agrees == Some(true)).count();
        let level_agree = both.iter().filter(|r| r.level_agrees == Some(true)).count();
        let mut ranked: Vec<&TwinRow> = both.clone();
        // Fall disagreement first, then level steps apart, then score gap (stable: campaign
        // order among equals).
        let key = |r: &TwinRow| {
            (
                u8::from(r.fall_agrees == Some(false)),
                r.level_steps.map_or(0, i32::abs),
                r.score_diff.map_or(0.0, f64::abs),
            )
        };
        ranked.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            kb.0.cmp(&ka.0)
                .then(kb.1.cmp(&ka.1))
                .then(kb.2.total_cmp(&ka.2))
        });
        let worst = ranked
            .iter()
            .filter(|r| {
                r.fall_agrees == Some(false)
                    || r.level_agrees == Some(false)
                    || r.score_diff.is_some_and(|d| d != 0.0)
            })
            .take(WORST_SHOWN)
            .map(|r| TwinWorst {
                id: r.id.clone(),
                what: Self::difference_text(r),
            })
            .collect();
        TwinSummary {
            gating,
            px4_version,
            n,
            fall_agree,
            level_agree,
            fall_agreement: ratio(fall_agree, n),
            level_agreement: ratio(level_agree, n),
            builtin_errors: rows.iter().filter(|r| !r.builtin.assessed()).count(),
            px4_errors: rows
                .iter()
                .filter(|r| !r.px4.assessed() && r.px4.verdict != Verdict::RigError)
                .count(),
            px4_rig_errors: rows
                .iter()
                .filter(|r| r.px4.verdict == Verdict::RigError)
                .count(),
            max_abs_score_diff: max_abs(rows.iter().filter_map(|r| r.score_diff)),
            max_abs_fall_time_diff_s: max_abs(rows.iter().filter_map(|r| r.fall_time_diff_s)),
            worst,
            cases: rows,
        }
    }

    /// `built-in fall +0.9 s / 0.095 disaster, PX4 no fall / 0.812 slight` for a row.
    pub fn difference_text(r: &TwinRow) -> String {
        let side = |s: &TwinSide| {
            let mut t = yes(s.is_fall).to_string();
            if let Some(ft) = s.fall_time_since_injection_s {
                t.push_str(&format!(" +{ft:.2} s"));
            }
            if let (Some(sc), Some(l)) = (s.safety_score, s.safety_level) {
                t.push_str(&format!(" / score {sc:.3} {}", l.as_str()));
            }
            if let Some(st) = &s.status_after_fault {
                t.push_str(&format!(" / {st}"));
            }
            t
        };
        format!("built-in {}; PX4 {}", side(&r.builtin), side(&r.px4))
    }

    /// The terminal summary: agreement, errors, worst differences.
    pub fn lines(&self) -> Vec<String> {
        let pct = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{:.1} %", 100.0 * x));
        let mut out = vec![format!(
            "twin: built-in vs PX4 SITL{} on {} cases: fall / no fall agrees {}/{} ({}), level {}/{} ({})",
            self.px4_version
                .as_deref()
                .map(|v| format!(" {v}"))
                .unwrap_or_default(),
            self.cases.len(),
            self.fall_agree,
            self.n,
            pct(self.fall_agreement),
            self.level_agree,
            self.n,
            pct(self.level_agreement),
        )];
        if let (Some(s), t) = (self.max_abs_score_diff, self.max_abs_fall_time_diff_s) {
            out.push(format!(
                "twin: largest score difference {s:.3}{}",
                t.map(|t| format!(", largest fall-time difference {t:.2} s"))
                    .unwrap_or_default()
            ));
        }
        let missing = self.builtin_errors + self.px4_errors + self.px4_rig_errors;
        if missing > 0 {
            out.push(format!(
                "twin: {missing} case(s) not compared: {} built-in error(s), {} PX4 error(s), {} PX4 rig error(s)",
                self.builtin_errors, self.px4_errors, self.px4_rig_errors
            ));
        }
        for w in &self.worst {
            out.push(format!("twin: worst {}: {}", w.id, w.what));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::sample;

    fn result(id: &str, fall: bool, score: f64, level: SafetyLevel) -> CaseResult {
        let a = sample::assessment(fall, score, level);
        sample::case(0, id, Verdict::Pass, Some(a))
    }

    #[test]
    fn agreement_is_counted_from_the_rows_and_errors_are_left_out_of_n() {
        let rows = vec![
            TwinRow::of(
                &result("A", true, 0.1, SafetyLevel::Disaster),
                &result("A", true, 0.1, SafetyLevel::Disaster),
                0.0,
                "builtin",
            ),
            TwinRow::of(
                &result("B", false, 0.9, SafetyLevel::Slight),
                &result("B", true, 0.1, SafetyLevel::Disaster),
                8.0,
                "builtin",
            ),
            TwinRow::of(
                &result("C", false, 1.0, SafetyLevel::Unaffected),
                &{
                    let mut r = sample::case(2, "C", Verdict::RigError, None);
                    r.error = Some("link lost".into());
                    r
                },
                8.0,
                "builtin",
            ),
        ];
        let s = TwinSummary::of(rows, "g".into(), None);
        assert_eq!((s.n, s.fall_agree, s.level_agree), (2, 1, 1));
        assert_eq!(s.fall_agreement, Some(0.5));
        assert_eq!(s.px4_rig_errors, 1);
        assert_eq!(s.worst[0].id, "B");
        assert_eq!(s.cases[1].level_steps, Some(3));
        assert!((s.max_abs_score_diff.unwrap() - 0.8).abs() < 1e-12);
        assert!(s.lines().iter().any(|l| l.contains("1 PX4 rig error")));
    }
}
