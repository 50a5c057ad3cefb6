//! The paper's four HIL cases (Table VII, FS-X200) flown in SIL from the shipped campaign:
//! RT001 (accelerometer x Gaussian noise) must not fall; RT002 (accelerometer x bias) and
//! RT004 (motor 1 stop) must fall; RT003 (gyroscope Gaussian noise) is detected and falls, as
//! in the paper and as PX4 does (see the test). The outcomes come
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

/// RT003: Table VII has a fall (a collision at 28 s, the end of the flight), and PX4 SITL on
/// rflysat's model falls on 10 of 10 seeds. The built-in autopilot detects the noisy
/// gyroscope at once; its position estimate then fails the GPS innovation gates. Until
/// 2026-12-18 that flagged GPS after 5 rejected fixes and the vehicle held altitude level and
/// survived on every seed; as PX4's EKF2 does, rejected fixes are now only skipped and the
/// position stays valid until `EKF2_NOAID_TOUT` (docs/twin.md, "GPS innovation failure"), so
/// the vehicle keeps its position mode under the noise and, on the shipped seed, loses control
/// 7.6 s after the injection (4 of seeds 1–10 fall, twin-paper-rt). This test pins that: the
/// fault acts, is detected within 0.1 s, and the vehicle falls out of control.
#[test]
fn rt003_gyroscope_noise_is_detected_at_once_and_the_vehicle_falls() {
    let o = fly_case("RT003");
    assert_eq!(o.fault_effective, Some(true));
    let inj = o.injection_t_s.expect("injected");
    assert!(
        o.detected
            && o.detection_time_s
                .is_some_and(|t| t >= inj && t - inj < 0.1),
        "detected {} at {:?}, injected {inj}",
        o.detected,
        o.detection_time_s
    );
    assert!(o.is_fall, "no fall");
    assert_eq!(
        o.status_after_fault,
        Some(StatusAfterFault::LostControlCrashed)
    );
    // No position-loss failsafe before the fall: GPS was not flagged for its rejected fixes.
    let fall = o.fall_time_s.expect("fall time");
    assert!(
        o.failsafes.iter().all(|(_, t)| *t >= fall),
        "{:?} before the fall at {fall} s",
        o.failsafes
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
