//! The paper's four HIL cases (Table VII, FS-X200) flown in SIL from the shipped campaign:
//! RT001 (accelerometer x Gaussian noise) must not fall; RT002 (accelerometer x bias),
//! RT003 (gyroscope Gaussian noise) and RT004 (motor 1 stop) must fall. The outcomes come
//! from physics + estimator + controller, not from the fault or case names.

use rflysat::flight::fly;
use rflysat::flight::outcome::{FlightOutcome, StatusAfterFault};
use rflysat::trace::NullSink;
use std::path::Path;

fn fly_case(id: &str) -> FlightOutcome {
    let c = rflysat::campaign::load(Path::new("campaigns/paper-rt.yaml")).expect("campaign loads");
    let case = c.cases.iter().find(|c| c.id == id).expect("case exists");
    let o = fly(case, &mut NullSink).expect("flies");
    eprintln!(
        "{id}: fall {} ({:?}) at {:?} s ({:?} s after injection), FallVel {} m/s, impact {:?} m/s, status {:?}, detected {} at {:?}, effective {:?}",
        o.is_fall,
        o.fall_rule,
        o.fall_time_s,
        o.fall_time_since_injection_s,
        o.fall_vel_mps,
        o.impact_speed_mps,
        o.status_after_fault,
        o.detected,
        o.detection_time_s,
        o.fault_effective
    );
    o
}

#[test]
fn rt001_accelerometer_noise_shakes_but_does_not_fall() {
    let o = fly_case("RT001");
    assert!(!o.is_fall);
    assert_eq!(o.fault_effective, Some(true));
    assert_ne!(
        o.status_after_fault,
        Some(StatusAfterFault::LostControlCrashed)
    );
}

#[test]
fn rt002_accelerometer_bias_falls() {
    let o = fly_case("RT002");
    assert!(o.is_fall);
    assert!(
        o.fall_time_since_injection_s
            .is_some_and(|t| t > 0.0 && t < 8.0)
    );
    assert_eq!(
        o.status_after_fault,
        Some(StatusAfterFault::LostControlCrashed)
    );
}

#[test]
fn rt003_gyroscope_noise_falls() {
    let o = fly_case("RT003");
    assert!(o.is_fall);
    assert!(
        o.fall_time_since_injection_s
            .is_some_and(|t| t > 0.0 && t < 12.0)
    );
}

#[test]
fn rt004_motor_one_stop_falls_within_seconds() {
    let o = fly_case("RT004");
    assert!(o.is_fall);
    assert!(
        o.fall_time_since_injection_s
            .is_some_and(|t| t > 0.0 && t < 4.0)
    );
    // FallVel follows the reference definition: ≥ 0, two decimals.
    assert!(o.fall_vel_mps > 0.0);
    assert_eq!(o.fall_vel_mps, (o.fall_vel_mps * 100.0).round() / 100.0);
    assert!(o.profust.fall_index > o.profust.inject_index);
}
