//! The built-in autopilot's fault detection and failsafes, flown in SIL: faults act on the
//! simulated sensors and the autopilot only learns of them through its estimator.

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
fn gps_loss_switches_to_altitude_hold_and_keeps_flying() {
    let c = hover_with(FaultKind::GpsDegraded {
        fix_type: 0,
        satellites: 0,
    });
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    assert!(
        o.failsafes
            .iter()
            .any(|(k, t)| k == "gps_loss" && *t >= 10.0)
    );
    assert!(o.detected);
    let last = sink.rows.last().expect("rows");
    assert!(
        (last.pos_ned_m[2] + 5.0).abs() < 1.0,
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
