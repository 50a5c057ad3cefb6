//! The default profust indicators measure deviation from the mission's own command (issue 14
//! item 5): every shipped sequence flown fault-free scores `unaffected`, a fault that does
//! nothing (zero wind) is `stable` and `unaffected`, and a GPS loss scores below the nominal
//! flight of the same mission. Before, with the reference's East velocity against 0 as the
//! default, a fault-free box mission scored 0.319 "disaster" and a zero-wind fault was
//! `drifts_off_track`.

use rflysat::assess::case::{AssessContext, assess};
use rflysat::campaign::{Assessment, Elos, SafetyLevel};
use rflysat::case::{Case, Step};
use rflysat::fault::FaultKind;
use rflysat::flight::fly;
use rflysat::results::CaseAssessment;
use rflysat::trace::NullSink;
use std::path::Path;

fn assess_default(case: &Case) -> CaseAssessment {
    let o = fly(case, &mut NullSink).expect("flies");
    let assessment = Assessment::default();
    let elos = Elos::default();
    let ctx = AssessContext {
        assessment: &assessment,
        densities: &[],
        mitigations: &[],
        elos: &elos,
    };
    assess(case, &o, vec![], None, &ctx).expect("assessed")
}

/// The case without its faults: no fault, and no inject or clear step.
fn fault_free(case: &Case) -> Case {
    let mut c = case.clone();
    c.faults.clear();
    c.sequence
        .retain(|s| !matches!(s, Step::Inject { .. } | Step::Clear { .. }));
    c
}

/// The case with every fault replaced by a constant wind of 0 m/s, injected where the
/// case injects its faults: a fault that changes nothing.
fn zero_wind(case: &Case) -> Case {
    let mut c = case.clone();
    for f in &mut c.faults {
        f.effects = vec![FaultKind::WindConstant {
            wind_ned_mps: [0.0; 3],
        }];
    }
    c
}

fn shipped_cases() -> Vec<Case> {
    let mut files: Vec<_> = std::fs::read_dir("campaigns")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "shipped campaigns: {files:?}");
    let mut seen = Vec::new();
    let mut out = Vec::new();
    for f in files {
        let c = rflysat::campaign::load(Path::new(&f))
            .unwrap_or_else(|e| panic!("{}: {e:?}", f.display()));
        for case in c.cases {
            let free = fault_free(&case);
            let key = (free.frame.name.clone(), format!("{:?}", free.sequence));
            if !seen.contains(&key) {
                seen.push(key);
                out.push(case);
            }
        }
    }
    out
}

#[test]
fn every_shipped_sequence_flown_fault_free_is_unaffected() {
    let cases = shipped_cases();
    assert!(cases.len() >= 10, "{} distinct sequences", cases.len());
    let mut bad = Vec::new();
    for case in &cases {
        let a = assess_default(&fault_free(case));
        eprintln!(
            "{} ({}): score {} {}",
            case.id, case.frame.name, a.safety_score, a.safety_level
        );
        if a.is_fall || a.safety_level != SafetyLevel::Unaffected {
            bad.push(format!(
                "{}: score {} {}, fall {}",
                case.id, a.safety_score, a.safety_level, a.is_fall
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "fault-free flights not unaffected: {bad:#?}"
    );
}

#[test]
fn a_fault_that_changes_nothing_is_stable_and_unaffected() {
    let mut checked = 0;
    for case in shipped_cases()
        .iter()
        .filter(|c| c.sequence.iter().any(|s| matches!(s, Step::Inject { .. })))
    {
        let a = assess_default(&zero_wind(case));
        assert_eq!(
            a.status_after_fault.as_deref(),
            Some("stable"),
            "{}: {:?}",
            case.id,
            a.status_after_fault
        );
        assert_eq!(a.safety_level, SafetyLevel::Unaffected, "{}", case.id);
        checked += 1;
    }
    assert!(checked >= 5, "{checked} injecting sequences");
}

const BOX: &str = r#"
name: box
id: box
faults:
  calm: {kind: wind_constant, with: {wind_ned_mps: [0, 0, 0]}}
  gps_lost: {kind: gps_degraded, with: {fix_type: 0, satellites: 0}}
sequences:
  box:
    - arm
    - takeoff: {alt_m: 5}
    - wait: {s: 6}
    - goto: {ned_m: [0, 10, -5]}
    - wait: {s: 6}
    - inject: {fault: calm}
    - inject: {fault: gps_lost}
    - goto: {ned_m: [10, 10, -5]}
    - wait: {s: 6}
    - goto: {ned_m: [10, 0, -5]}
    - wait: {s: 6}
    - goto: {ned_m: [0, 0, -5]}
    - wait: {s: 6}
    - land
cases:
  - {id: calm, frame: rflysim-quadx-default, sequence: box, faults: [calm, gps_lost]}
"#;

#[test]
fn a_box_mission_scores_by_deviation_and_a_gps_loss_scores_below_it() {
    let c = rflysat::campaign::parse_str(BOX, Path::new("box.yaml")).expect("parses");
    let case = &c.cases[0];
    let nominal = assess_default(&fault_free(case));
    assert_eq!(nominal.safety_level, SafetyLevel::Unaffected);
    // Only the zero wind: the same flight, a fault that does nothing.
    let mut calm = case.clone();
    calm.faults.truncate(1);
    calm.sequence
        .retain(|s| !matches!(s, Step::Inject { fault: 1 }));
    let calm = assess_default(&calm);
    assert_eq!(calm.status_after_fault.as_deref(), Some("stable"));
    assert_eq!(calm.safety_level, SafetyLevel::Unaffected);
    let lost = assess_default(case);
    eprintln!(
        "box: nominal {} {}, zero wind {} {}, GPS lost {} {} ({:?})",
        nominal.safety_score,
        nominal.safety_level,
        calm.safety_score,
        calm.safety_level,
        lost.safety_score,
        lost.safety_level,
        lost.status_after_fault
    );
    assert!(
        lost.safety_score < nominal.safety_score,
        "GPS loss {} vs nominal {}",
        lost.safety_score,
        nominal.safety_score
    );
}
