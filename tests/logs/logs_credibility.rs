//! Credibility (Eq. 7) of a simulated flight against a real one on their tracking errors.

use rflysat::assess::credibility::credibility;
use rflysat::logs::credibility::{CompareOptions, Metric, compare_tracks};
use rflysat::logs::track::{Track, read_track};
use std::io::Write;
use std::path::Path;

const DATASET: &str = "../shared/data/rflysimsafe";

/// A hover at (0, 0, −15) with a constant tracking error `err` (m) per axis.
fn hover(err: [f64; 3], t0: f64, secs: f64) -> Track {
    let n = (secs * 50.0) as usize;
    let t_s: Vec<f64> = (0..n).map(|i| t0 + i as f64 / 50.0).collect();
    let sp = [0.0, 0.0, -15.0];
    Track {
        kind: "trace",
        pos_ned_m: t_s
            .iter()
            .map(|_| [sp[0] + err[0], sp[1] + err[1], sp[2] + err[2]])
            .collect(),
        vel_ned_mps: vec![[0.0; 3]; n],
        sp_ned_m: vec![sp; n],
        t_s,
        fault_t_s: None,
        arm_source: "first row",
    }
}

#[test]
fn known_constant_errors_give_the_eq7_credibility_per_axis() {
    let real = hover([0.4, 0.2, 0.1], 0.0, 20.0);
    let sim = hover([0.5, 0.2, 0.3], 0.0, 20.0);
    let opt = CompareOptions {
        threshold_percent: 50.0,
        ..CompareOptions::default()
    };
    let c = compare_tracks(&sim, &real, &opt).unwrap();
    let axis = |n: &str| c.axes.iter().find(|a| a.axis == n).unwrap();
    // North: e = 0.5 − 0.4, ε = 0.5·0.4.
    let n = axis("north").result.clone().unwrap();
    assert!((n.error - 0.1).abs() < 1e-9);
    assert!((n.threshold - 0.2).abs() < 1e-12);
    assert!((n.credibility - credibility(0.1, 0.2, 0.74).unwrap()).abs() < 1e-9);
    assert!(n.passed);
    // East matches exactly.
    assert!((axis("east").result.clone().unwrap().credibility - 1.0).abs() < 1e-12);
    // Down: 0.3 against 0.1 is far outside 50 %.
    let d = axis("down").result.clone().unwrap();
    assert!(!d.passed, "{}", d.credibility);
    // Overall: norms √0.38 vs √0.21.
    let o = axis("overall").result.clone().unwrap();
    let (s, r) = (0.38f64.sqrt(), 0.21f64.sqrt());
    assert!((o.credibility - credibility(s - r, 0.5 * r, 0.74).unwrap()).abs() < 1e-9);
    assert_eq!(c.passed, o.passed);
}

#[test]
fn identical_flights_are_fully_credible_and_an_offset_realigns_a_shifted_one() {
    let real = hover([0.3, 0.1, 0.2], 0.0, 10.0);
    let c = compare_tracks(&real, &real, &CompareOptions::default()).unwrap();
    assert!(c.passed);
    assert!(
        c.axes
            .iter()
            .all(|a| a.result.as_ref().unwrap().credibility == 1.0)
    );
    // A track whose clock starts 3 s late overlaps only partly; the offset shifts it back.
    let late = hover([0.3, 0.1, 0.2], 3.0, 10.0);
    let shifted = compare_tracks(
        &late,
        &real,
        &CompareOptions {
            offset_s: -3.0,
            ..CompareOptions::default()
        },
    )
    .unwrap();
    assert!(shifted.window_s.1 - shifted.window_s.0 > 9.9);
}

#[test]
fn the_std_metric_compares_spreads_and_no_overlap_is_an_error() {
    let mut real = hover([0.0; 3], 0.0, 10.0);
    for (i, p) in real.pos_ned_m.iter_mut().enumerate() {
        p[0] += if i % 2 == 0 { 0.2 } else { -0.2 };
    }
    let sim = real.clone();
    let c = compare_tracks(
        &sim,
        &real,
        &CompareOptions {
            metric: Metric::Std,
            grid_step_s: 0.02,
            ..CompareOptions::default()
        },
    )
    .unwrap();
    assert!(c.axes[0].real.std_dev > 0.0);
    let far = hover([0.0; 3], 100.0, 5.0);
    assert!(compare_tracks(&far, &real, &CompareOptions::default()).is_err());
}

#[test]
fn a_trace_csv_is_read_by_column_name() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("trace.csv");
    let mut f = std::fs::File::create(&p).unwrap();
    writeln!(
        f,
        "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,sp_x_m,sp_y_m,sp_z_m"
    )
    .unwrap();
    for i in 0..100 {
        writeln!(f, "{},0.1,0,-15,0,0,0,0,0,-15", i as f64 * 0.01).unwrap();
    }
    drop(f);
    let t = read_track(&p).unwrap();
    assert_eq!(t.len(), 100);
    assert!((t.tracking_error(3)[0] - 0.1).abs() < 1e-12);
    let bad = tmp.path().join("bad.csv");
    std::fs::write(
        &bad,
        "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps\n0,1,2,x,0,0,0\n",
    )
    .unwrap();
    let e = read_track(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.csv:2:") && e.contains("z_m"), "{e}");
}

#[test]
fn hitl_and_sitl_logs_of_the_same_case_are_compared_per_axis() {
    let d = Path::new(DATASET);
    if !d.is_dir() {
        println!("skipping: {DATASET} is not available");
        return;
    }
    for case in ["ST001", "ST020", "ST022", "ST025"] {
        let hitl = std::fs::read_dir(d.join("HITL").join(case).join("log"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|e| e == "ulg"))
            .unwrap();
        let sitl = std::fs::read_dir(d.join("SITL").join(case).join("log"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|e| e == "ulg"))
            .unwrap();
        let (real, sim) = (read_track(&hitl).unwrap(), read_track(&sitl).unwrap());
        let c = compare_tracks(&sim, &real, &CompareOptions::default()).unwrap();
        assert_eq!(c.axes.len(), 4);
        assert!(c.samples > 500, "{case}: {}", c.samples);
        for a in &c.axes {
            let eta = a.result.as_ref().map(|r| r.credibility);
            println!(
                "{case} {}: sim {:.3} real {:.3} η {:?}",
                a.axis, a.sim.mean, a.real.mean, eta
            );
            if let Some(e) = eta {
                assert!(e > 0.0 && e <= 1.0);
            }
        }
        // Truth folders of the same case compare too (setpoints from the control sequence).
        let c2 = compare_tracks(
            &read_track(&d.join("SITL").join(case)).unwrap(),
            &read_track(&d.join("HITL").join(case)).unwrap(),
            &CompareOptions::default(),
        )
        .unwrap();
        assert!(c2.samples > 500);
    }
}

#[test]
fn aligning_at_the_fault_shifts_the_simulated_track_onto_the_real_injection() {
    let mut real = hover([0.2, 0.2, 0.2], 0.0, 30.0);
    let mut sim = hover([0.2, 0.2, 0.2], 0.0, 30.0);
    real.fault_t_s = Some(20.0);
    sim.fault_t_s = Some(17.0);
    let opt = CompareOptions {
        align_fault: true,
        ..CompareOptions::default()
    };
    let c = compare_tracks(&sim, &real, &opt).unwrap();
    assert!((c.applied_offset_s - 3.0).abs() < 1e-12);
    assert!((c.window_s.0 - 3.0).abs() < 1e-9);
    sim.fault_t_s = None;
    assert!(compare_tracks(&sim, &real, &opt).is_err());
}

#[test]
fn a_hitl_ulog_and_its_own_truth_aligned_at_the_fault_agree() {
    let d = Path::new(DATASET);
    if !d.is_dir() {
        println!("skipping: {DATASET} is not available");
        return;
    }
    let case = d.join("HITL").join("ST001");
    let log = read_track(&case.join("log").join("ST001.ulg")).unwrap();
    let truth = read_track(&case).unwrap();
    let c = compare_tracks(
        &log,
        &truth,
        &CompareOptions {
            align_fault: true,
            ..CompareOptions::default()
        },
    )
    .unwrap();
    // The marker comes a few loop iterations after the schedule: the shift is the time from
    // the sequence's own Arm command back to the log's first arm (~3.9 s in this log).
    assert!(c.applied_offset_s.abs() < 6.0, "{}", c.applied_offset_s);
    assert!(c.passed, "{c:?}");
}

#[test]
fn compare_outcome_reports_fall_agreement_and_pre_fault_credibility() {
    let d = Path::new(DATASET);
    if !d.is_dir() {
        println!("skipping: {DATASET} is not available");
        return;
    }
    let sim = read_track(&d.join("SITL").join("ST005")).unwrap();
    let c = rflysat::logs::compare_outcome(
        &sim,
        true,
        &d.join("HITL").join("ST005"),
        &CompareOptions::default(),
    )
    .unwrap();
    assert!(c.real_is_fall && c.fall_agrees);
    let pre = c.pre_fault.unwrap();
    assert!(pre.window_s.1 <= 20.0 + 1e-9);
    let no = rflysat::logs::compare_outcome(
        &sim,
        false,
        &d.join("HITL").join("ST005"),
        &CompareOptions::default(),
    )
    .unwrap();
    assert!(!no.fall_agrees);
}
