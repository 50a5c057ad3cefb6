//! The built-in autopilot's fault detection and failsafes, flown in SIL: faults act on the
//! simulated sensors and the autopilot only learns of them through its estimator.

use rflysat::autopilot::ApMode;
use rflysat::case::{Case, CaseFault, Step, Trigger};

use rflysat::fault::FmeaInfo;
use rflysat::fault::{FaultKind, NoiseModel};
use rflysat::flight::fly;
use rflysat::frame::builtin_frame;
use rflysat::trace::MemorySink;

fn fault(kind: FaultKind, onset: Trigger) -> CaseFault {
    CaseFault {
        id: None,
        name: kind.name().into(),
        campaign_key: None,
        effects: vec![kind],
        raw_params: vec![],
        onset,
        clear: Trigger::Never,
        penalty_k: 0.6,
        fmea: FmeaInfo::default(),
        px4_failure: None,
    }
}

/// Hover at 5 m, inject at 10 s, hold 10 s more.
fn hover_with(kind: FaultKind) -> Case {
    let frame = builtin_frame("rflysim-quadx-default").expect("frame");
    Case::builder(format!("ap-{}", kind.name()), frame)
        .fault(fault(kind, Trigger::AtStep))
        .sequence(vec![
            Step::Arm,
            Step::Wait { s: 1.0 },
            Step::Takeoff { alt_m: 5.0 },
            Step::Wait { s: 9.0 },
            Step::Inject { fault: 0 },
            Step::Wait { s: 10.0 },
        ])
        .seed(3)
        .max_time_s(30.0)
        .build()
}

#[test]
fn a_gps_without_fix_takes_px4s_descend_after_the_no_aid_time_out_and_lands() {
    // No fix from 10 s: the fixes fail the receiver checks and are not fused, GPS is not
    // flagged (the failing checks are the detection); the position is invalid
    // EKF2_NOAID_TOUT (5 s) after the last fused fix, and the position-loss failsafe is
    // PX4's mode fallback without manual control: descend, level, at the landing speed,
    // until landed and disarmed.
    let mut c = hover_with(FaultKind::GpsDegraded {
        fix_type: 0,
        satellites: 0,
    });
    c.sequence = vec![
        Step::Arm,
        Step::Wait { s: 1.0 },
        Step::Takeoff { alt_m: 5.0 },
        Step::Wait { s: 9.0 },
        Step::Inject { fault: 0 },
        Step::Wait { s: 18.0 },
    ]
    .into();
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    let t_fs = o
        .failsafes
        .iter()
        .find(|(k, _)| k == "gps_loss")
        .map(|(_, t)| *t)
        .expect("gps_loss failsafe");
    assert!((14.8..15.3).contains(&t_fs), "failsafe at {t_fs} s");
    let d = o
        .detections
        .iter()
        .find(|d| d.sensor == "gps")
        .expect("detected");
    assert!((10.0..10.3).contains(&d.t_s), "detected at {} s", d.t_s);
    let at = |t: f64| sink.rows.iter().find(|r| r.t_s >= t).expect("row");
    assert!(
        (at(t_fs - 0.1).pos_ned_m[2] + 5.0).abs() < 0.5,
        "held 5 m until the failsafe"
    );
    let descend = ApMode::Descend.code();
    assert_eq!(at(t_fs + 0.1).mode, descend);
    // Descending at about the landing speed (0.7 m/s).
    let vz: Vec<f64> = sink
        .rows
        .iter()
        .filter(|r| r.t_s > t_fs + 2.0 && r.t_s < t_fs + 4.0)
        .map(|r| r.vel_ned_mps[2])
        .collect();
    let mean = vz.iter().sum::<f64>() / vz.len() as f64;
    assert!((0.5..0.9).contains(&mean), "descent {mean} m/s");
    let last = sink.rows.last().expect("rows");
    assert!(
        last.pos_ned_m[2].abs() < 0.3,
        "altitude {}",
        -last.pos_ned_m[2]
    );
    assert_eq!(last.mode, ApMode::Disarmed.code(), "landed and disarmed");
}

#[test]
fn the_position_loss_failsafe_clears_when_the_position_is_valid_again() {
    // No fix from 10 s to 11 s: the position is invalid at 14.9 s (5 s after the last fused
    // fix), the fixes are used again 5 s after the last failing one (EKF2_REQ_GPS_H / 2),
    // the position is valid 1 s later (commander) and the fallback ends, as PX4's mode
    // fallback does when its condition clears: the take-off to 5 m (holding there) resumes.
    let mut c = hover_with(FaultKind::GpsDegraded {
        fix_type: 0,
        satellites: 0,
    });
    c.faults[0].clear = Trigger::AfterDuration { duration_s: 1.0 };
    c.sequence = vec![
        Step::Arm,
        Step::Wait { s: 1.0 },
        Step::Takeoff { alt_m: 5.0 },
        Step::Wait { s: 9.0 },
        Step::Inject { fault: 0 },
        Step::Wait { s: 20.0 },
    ]
    .into();
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    assert_eq!(o.failsafes.len(), 1, "{:?}", o.failsafes);
    let t_fs = o.failsafes[0].1;
    assert!((14.8..15.3).contains(&t_fs), "failsafe at {t_fs} s");
    let cleared = sink
        .rows
        .iter()
        .find(|r| r.t_s > t_fs && r.failsafe == 0)
        .map(|r| r.t_s)
        .expect("the failsafe clears");
    assert!((16.8..17.4).contains(&cleared), "cleared at {cleared} s");
    let low = sink
        .rows
        .iter()
        .filter(|r| r.t_s > t_fs && r.t_s < cleared)
        .map(|r| -r.pos_ned_m[2])
        .fold(f64::INFINITY, f64::min);
    assert!(low < 4.3, "descended to {low} m before clearing");
    let last = sink.rows.last().expect("rows");
    assert_eq!(
        last.mode,
        ApMode::Takeoff.code(),
        "the take-off to 5 m resumed"
    );
    assert!(
        (last.pos_ned_m[2] + 5.0).abs() < 0.5,
        "altitude {}",
        -last.pos_ned_m[2]
    );
}

#[test]
fn a_noisy_gyroscope_is_detected_soon_after_injection() {
    let c = hover_with(FaultKind::GyroNoise {
        noise: NoiseModel::Gain { gain: 15.0 },
    });
    let o = fly(&c, &mut MemorySink::default()).expect("flies");
    let t = o.detection_time_s.expect("detected");
    assert!((10.0..11.0).contains(&t), "detected at {t}");
    assert!(o.detections.iter().any(|d| d.sensor == "gyro"));
}

#[test]
fn without_faults_no_sensor_is_flagged() {
    let mut c = hover_with(FaultKind::WindConstant {
        wind_ned_mps: [0.0; 3],
    });
    c.faults.clear();
    c.sequence.retain(|s| !matches!(s, Step::Inject { .. }));
    let o = fly(&c, &mut MemorySink::default()).expect("flies");
    assert!(o.detections.is_empty(), "{:?}", o.detections);
    assert!(o.failsafes.is_empty(), "{:?}", o.failsafes);
}

#[test]
fn commands_wait_while_the_link_is_lost() {
    let mut c = hover_with(FaultKind::LinkLoss {
        duration_s: Some(3.0),
    });
    c.faults[0].onset = Trigger::AtTime { t_s: 5.0 };
    c.sequence = vec![
        Step::Arm,
        Step::Wait { s: 1.0 },
        Step::Takeoff { alt_m: 5.0 },
        Step::Wait { s: 5.0 },
        Step::Goto {
            ned_m: [2.0, 0.0, -5.0],
        },
        Step::Wait { s: 5.0 },
    ]
    .into();
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    let goto_t = sink
        .events
        .iter()
        .find(|e| e.kind.detail().contains("step=goto"))
        .map(|e| e.t_s)
        .expect("goto started");
    assert!(
        goto_t >= 8.0 - 1e-6,
        "goto sent at {goto_t} while the link was lost"
    );
    let before = sink.rows.iter().filter(|r| r.t_s < 8.0 && r.t_s > 6.0);
    assert!(before.into_iter().all(|r| r.pos_ned_m[0].abs() < 0.3));
}
