//! Data-set cases (classic F450, m = 1.515 kg) from the shipped campaign: motor 2 at 80 %
//! holds, at 40 % falls; battery power-off at 15 m is a free fall hitting at ≈ 13.4 m/s.

use rflysat::flight::fly;
use rflysat::flight::outcome::FlightOutcome;
use rflysat::trace::NullSink;
use std::path::Path;

fn fly_case(id: &str) -> FlightOutcome {
    let c = rflysat::campaign::load(Path::new("campaigns/rflysimsafe-dataset.yaml"))
        .expect("campaign loads");
    let case = c.cases.iter().find(|c| c.id == id).expect("case exists");
    let o = fly(case, &mut NullSink).expect("flies");
    eprintln!(
        "{id}: fall {} ({:?}) {:?} s after injection, FallVel {} m/s, impact {:?} m/s ({:?} J), status {:?}",
        o.is_fall,
        o.fall_rule,
        o.fall_time_since_injection_s,
        o.fall_vel_mps,
        o.impact_speed_mps,
        o.impact_energy_j,
        o.status_after_fault
    );
    o
}

#[test]
fn motor_two_at_eighty_percent_keeps_flying() {
    assert!(!fly_case("ST001").is_fall);
}

#[test]
fn motor_two_at_forty_percent_falls() {
    assert!(fly_case("ST003").is_fall);
}

#[test]
fn battery_power_off_at_fifteen_metres_is_a_free_fall() {
    let o = fly_case("ST006");
    assert!(o.is_fall);
    let v = o.impact_speed_mps.expect("impact");
    assert!((v - 13.4).abs() < 0.5, "impact {v} m/s");
    // 0.5·m·v² with m = 1.515 kg.
    let e = o.impact_energy_j.expect("energy");
    assert!((e - 0.5 * 1.515 * v * v).abs() < 0.01);
}

/// HITL "ended by fall" per case (shared/data/rflysimsafe/README.md §5, which is derived from
/// the recorded TrueData): ST002–ST008, ST010 and ST016 fell.
const HITL_FELL: [&str; 9] = [
    "ST002", "ST003", "ST004", "ST005", "ST006", "ST007", "ST008", "ST010", "ST016",
];

/// Flies all 29 data-set cases and compares fall / no fall with the real HITL runs. The
/// figure is printed; the assertion pins the agreement reached so far so it cannot regress.
#[test]
fn dataset_outcomes_agree_with_the_hitl_runs() {
    let c = rflysat::campaign::load(Path::new("campaigns/rflysimsafe-dataset.yaml"))
        .expect("campaign loads");
    let mut agree = 0;
    let mut disagree = Vec::new();
    for case in &c.cases {
        let o = fly(case, &mut NullSink).expect("flies");
        let hitl = HITL_FELL.contains(&case.id.as_str());
        if o.is_fall == hitl {
            agree += 1;
        } else {
            disagree.push(format!(
                "{} (SIL fall {}, HITL fall {hitl}, status {:?})",
                case.id, o.is_fall, o.status_after_fault
            ));
        }
    }
    eprintln!(
        "data set: {agree}/{} agree with HITL; disagree: {disagree:?}",
        c.cases.len()
    );
    assert_eq!(c.cases.len(), 29);
    assert!(
        agree >= MIN_AGREEMENT,
        "only {agree}/29 agree: {disagree:?}"
    );
}

/// Agreement reached by the current autopilot + simulator (see the report); raise it as the
/// SIL gets closer to the rig.
const MIN_AGREEMENT: usize = 27;
