//! The public RflySimSafe data set replayed through the profust reference protocol
//! (profust.md §7) reproduces every score and level of the data set's README §5 table, for
//! both fall rules, and its fall detection agrees with the "ended by fall" column.

use rflysat::campaign::{FallRule, FallRuleKind};
use rflysat::logs::dataset::{ReplayRow, replay_dataset};

use crate::logs_common;

use logs_common::dataset;

/// (set, case, N, ended by fall, strict fall index, E strict, E fall_at_end,
///  score strict, level strict, score fall_at_end, level fall_at_end) — README §5.
#[allow(clippy::type_complexity)]
#[rustfmt::skip]
const TABLE: [(&str, &str, usize, bool, usize, f64, f64, f64, &str, f64, &str); 58] = [
    ("HITL", "ST001", 3942, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST002", 3311, true, 0, 0.0, 14.4, 0.167, "disaster", 0.078, "disaster"),
    ("HITL", "ST003", 2938, true, 0, 0.0, 94.34, 0.488, "serious", 0.002, "disaster"),
    ("HITL", "ST004", 2902, true, 0, 0.0, 124.3, 0.299, "disaster", 0.0, "disaster"),
    ("HITL", "ST005", 2892, true, 0, 0.0, 125.28, 0.297, "disaster", 0.0, "disaster"),
    ("HITL", "ST006", 2879, true, 0, 0.0, 135.0, 0.833, "slight", 0.0, "disaster"),
    ("HITL", "ST007", 2980, true, 2980, 62.04, 62.04, 0.012, "disaster", 0.012, "disaster"),
    ("HITL", "ST008", 2866, true, 0, 0.0, 141.35, 0.106, "disaster", 0.0, "disaster"),
    ("HITL", "ST009", 3942, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST010", 2968, true, 0, 0.0, 119.12, 1.0, "unaffected", 0.0, "disaster"),
    ("HITL", "ST011", 4600, false, 0, 0.0, 0.0, 0.757, "serious", 0.757, "serious"),
    ("HITL", "ST012", 4598, false, 0, 0.0, 0.0, 0.728, "unaffected", 0.728, "unaffected"),
    ("HITL", "ST013", 4606, false, 0, 0.0, 0.0, 0.78, "unaffected", 0.78, "unaffected"),
    ("HITL", "ST014", 4604, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST015", 4602, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST016", 3724, true, 0, 0.0, 234.91, 0.158, "disaster", 0.0, "disaster"),
    ("HITL", "ST017", 4604, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST018", 4605, false, 0, 0.0, 0.0, 0.152, "disaster", 0.152, "disaster"),
    ("HITL", "ST019", 4600, false, 0, 0.0, 0.0, 0.863, "unaffected", 0.863, "unaffected"),
    ("HITL", "ST020", 4600, false, 0, 0.0, 0.0, 0.535, "serious", 0.535, "serious"),
    ("HITL", "ST021", 4598, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST022", 4602, false, 0, 0.0, 0.0, 0.586, "serious", 0.586, "serious"),
    ("HITL", "ST023", 4602, false, 0, 0.0, 0.0, 0.33, "dangerous", 0.33, "dangerous"),
    ("HITL", "ST024", 4600, false, 0, 0.0, 0.0, 0.193, "disaster", 0.193, "disaster"),
    ("HITL", "ST025", 4606, false, 0, 0.0, 0.0, 0.418, "dangerous", 0.418, "dangerous"),
    ("HITL", "ST026", 4598, false, 0, 0.0, 0.0, 0.151, "disaster", 0.151, "disaster"),
    ("HITL", "ST027", 4602, false, 0, 0.0, 0.0, 0.131, "disaster", 0.131, "disaster"),
    ("HITL", "ST028", 4600, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("HITL", "ST029", 4606, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST001", 3853, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST002", 3248, true, 3248, 14.4, 14.4, 0.078, "disaster", 0.078, "disaster"),
    ("SITL", "ST003", 2878, true, 2878, 88.85, 88.85, 0.003, "disaster", 0.003, "disaster"),
    ("SITL", "ST004", 2832, true, 2832, 119.5, 119.5, 0.0, "disaster", 0.0, "disaster"),
    ("SITL", "ST005", 2828, true, 2828, 124.3, 124.3, 0.0, "disaster", 0.0, "disaster"),
    ("SITL", "ST006", 2822, true, 2822, 135.61, 135.61, 0.0, "disaster", 0.0, "disaster"),
    ("SITL", "ST007", 3170, true, 0, 0.0, 15.54, 1.0, "unaffected", 0.076, "disaster"),
    ("SITL", "ST008", 2814, true, 2814, 135.81, 135.81, 0.0, "disaster", 0.0, "disaster"),
    ("SITL", "ST009", 3850, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST010", 2965, true, 0, 0.0, 90.0, 1.0, "unaffected", 0.003, "disaster"),
    ("SITL", "ST011", 4494, false, 0, 0.0, 0.0, 0.96, "unaffected", 0.96, "unaffected"),
    ("SITL", "ST012", 4494, false, 0, 0.0, 0.0, 0.727, "unaffected", 0.727, "unaffected"),
    ("SITL", "ST013", 4494, false, 0, 0.0, 0.0, 0.557, "unaffected", 0.557, "unaffected"),
    ("SITL", "ST014", 4496, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST015", 4494, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST016", 4504, false, 0, 0.0, 0.0, 0.984, "unaffected", 0.984, "unaffected"),
    ("SITL", "ST017", 4494, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST018", 4496, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST019", 4493, false, 0, 0.0, 0.0, 0.932, "unaffected", 0.932, "unaffected"),
    ("SITL", "ST020", 4494, false, 0, 0.0, 0.0, 0.702, "serious", 0.702, "serious"),
    ("SITL", "ST021", 4497, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST022", 4496, false, 0, 0.0, 0.0, 0.951, "unaffected", 0.951, "unaffected"),
    ("SITL", "ST023", 4496, false, 0, 0.0, 0.0, 0.653, "serious", 0.653, "serious"),
    ("SITL", "ST024", 4502, false, 0, 0.0, 0.0, 0.339, "dangerous", 0.339, "dangerous"),
    ("SITL", "ST025", 4496, false, 0, 0.0, 0.0, 0.882, "slight", 0.882, "slight"),
    ("SITL", "ST026", 4494, false, 0, 0.0, 0.0, 0.463, "dangerous", 0.463, "dangerous"),
    ("SITL", "ST027", 4498, false, 0, 0.0, 0.0, 0.154, "disaster", 0.154, "disaster"),
    ("SITL", "ST028", 4492, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
    ("SITL", "ST029", 4498, false, 0, 0.0, 0.0, 1.0, "unaffected", 1.0, "unaffected"),
];

fn find<'a>(rows: &'a [ReplayRow], set: &str, case: &str) -> &'a ReplayRow {
    rows.iter()
        .find(|r| r.set == set && r.case == case)
        .unwrap_or_else(|| panic!("{set} {case} was not replayed"))
}

#[test]
fn every_case_reproduces_the_reference_scores_and_levels_under_both_fall_rules() {
    let Some(dir) = dataset() else { return };
    for rule in [FallRuleKind::Strict, FallRuleKind::FallAtEnd] {
        let fall = FallRule {
            rule,
            ..FallRule::default()
        };
        let rows = replay_dataset(dir, &fall).unwrap();
        assert_eq!(rows.len(), 58, "{rule:?}: all 58 cases are replayed");
        let mut mismatches = Vec::new();
        for &(set, case, n, fell, strict_idx, e_strict, e_end, s_strict, l_strict, s_end, l_end) in
            &TABLE
        {
            let r = find(&rows, set, case);
            let (score, level, energy) = match rule {
                FallRuleKind::Strict => (s_strict, l_strict, e_strict),
                FallRuleKind::FallAtEnd => (s_end, l_end, e_end),
            };
            let fall_index = match rule {
                FallRuleKind::Strict => strict_idx,
                FallRuleKind::FallAtEnd if strict_idx == 0 && fell => n,
                FallRuleKind::FallAtEnd => strict_idx,
            };
            if r.rows != n
                || r.ended_by_fall != fell
                || r.fall_index != fall_index
                || r.fall_energy_j != energy
                || r.score != score
                || r.level.as_str() != level
            {
                mismatches.push(format!(
                    "{set} {case}: got N {} fell {} fall {} E {} score {} {}, expected N {n} fell {fell} fall {fall_index} E {energy} score {score} {level}",
                    r.rows, r.ended_by_fall, r.fall_index, r.fall_energy_j, r.score, r.level
                ));
            }
        }
        assert!(
            mismatches.is_empty(),
            "{rule:?}: {} of 58 cases differ from the reference:\n{}",
            mismatches.len(),
            mismatches.join("\n")
        );
    }
}

#[test]
fn the_fall_thresholds_decide_which_stored_row_is_the_fall() {
    let Some(dir) = dataset() else { return };
    let reference = replay_dataset(&dir.join("HITL"), &FallRule::default()).unwrap();
    // No stored row descends faster than 1000 m/s: under that rule nothing falls.
    let never = FallRule {
        min_descent_mps: 1000.0,
        ..FallRule::default()
    };
    let none = replay_dataset(&dir.join("HITL"), &never).unwrap();
    assert!(
        reference.iter().any(|r| r.fall_index > 0),
        "the data set has falls"
    );
    assert!(none.iter().all(|r| r.fall_index == 0));
}

#[test]
fn hitl_inject_indices_sit_just_before_the_ulog_fault_marker() {
    let Some(dir) = dataset() else { return };
    let rows = replay_dataset(&dir.join("HITL"), &FallRule::default()).unwrap();
    assert_eq!(rows.len(), 29);
    for r in &rows {
        let x = r
            .inject_index_ulog_crosscheck
            .unwrap_or_else(|| panic!("{}: the ULog marker maps onto the rows", r.case));
        // The schedule's index precedes the marker by a few loop iterations (30–110 ms).
        assert!(
            x >= r.inject_index && x <= r.inject_index + 20,
            "{}: schedule {} vs marker {x}",
            r.case,
            r.inject_index
        );
        // DataFreq = round(N / span) ≈ 131 Hz; what matters is the sampling step 13.
        assert_eq!(
            (r.data_freq as f64 / 10.0).round_ties_even(),
            13.0,
            "{}: DataFreq {}",
            r.case,
            r.data_freq
        );
    }
}

#[test]
fn sitl_rates_follow_the_uniform_rate_model() {
    let Some(dir) = dataset() else { return };
    let rows = replay_dataset(&dir.join("SITL"), &FallRule::default()).unwrap();
    for r in &rows {
        if !r.ended_by_fall {
            assert!((r.span_s - r.scheduled_s).abs() < 1e-9, "{}", r.case);
        } else {
            // The pooled rate of the completed runs (profust.md §7).
            assert!(
                (r.row_rate_hz - 128.41931034482758).abs() < 1e-9,
                "{}: {}",
                r.case,
                r.row_rate_hz
            );
        }
        assert!(r.inject_index_ulog_crosscheck.is_none());
    }
}
