//! `rflysat run CAMPAIGN --twin --px4 DIR` through the binary: every case flown by the built-in
//! autopilot and by PX4 SITL, the `twin` object of results.json (its shape, and agreement
//! numbers that are counted from its rows), the terminal summary and the report section; a
//! missing PX4 is exit 2; a PX4 that cannot fly is a reported rig error (exit 3), not a
//! smaller denominator. The real-PX4 test skips with a notice when ../shared/px4-sitl is
//! absent. PX4 instances are claimed by rflysat itself (lock files), so these tests share
//! no instance with each other or with tests/px4_sitl.rs (same allocator).

use crate::px4_common::{broken_px4_tree, px4_dir};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// Two SIL cases: a hover that arms at once (the PX4 flight gets PX4's 8 s lead) and a
/// motor-1 stop whose sequence already waits 8 s (no lead).
const CAMPAIGN: &str = "name: twin test\nid: twin-test\n\
    defaults: {mode: sil, catalog: rflysim-default, seed: 1, max_time_s: 40}\n\
    frames: [rflysim-quadx-default]\n\
    faults:\n  motor1_stop: {kind: motor_efficiency, with: {efficiency: [0.0, 1.0, 1.0, 1.0]}}\n\
    sequences:\n\
    \x20 hover:\n    - arm\n    - takeoff: {alt_m: 3}\n    - wait_until: {condition: {altitude_above: {alt_m: 2.7}}, timeout_s: 15}\n    - wait: {s: 4}\n\
    \x20 motor_stop:\n    - wait: {s: 8}\n    - arm\n    - takeoff: {alt_m: 5}\n    - wait_until: {condition: {altitude_above: {alt_m: 4.5}}, timeout_s: 15}\n    - wait: {s: 2}\n    - inject: {fault: motor1_stop}\n    - wait: {s: 8}\n\
    cases:\n\
    \x20 - {id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover}\n\
    \x20 - {id: MOTOR1, frame: rflysim-quadx-default, faults: [motor1_stop], sequence: motor_stop}\n\
    gates: {no_fall: true}\n";

fn write_campaign(dir: &Path) -> PathBuf {
    let p = dir.join("twin.yaml");
    std::fs::write(&p, CAMPAIGN).expect("write campaign");
    p
}

fn run(campaign: &Path, out: &Path, px4: Option<&Path>, jobs: &str) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.arg("run")
        .arg(campaign)
        .arg("--out")
        .arg(out)
        .arg("--twin")
        .args(["--jobs", jobs])
        .env_remove("RFLYSAT_PX4");
    if let Some(p) = px4 {
        cmd.arg("--px4").arg(p);
    }
    cmd.output().expect("run rflysat")
}

fn results(out: &Path) -> Value {
    let text = std::fs::read_to_string(out.join("results.json")).expect("results.json");
    serde_json::from_str(&text).expect("results.json parses")
}

#[test]
fn twin_without_a_px4_build_is_exit_2_saying_how_to_give_one() {
    let dir = tempfile::tempdir().unwrap();
    let c = write_campaign(dir.path());
    let out = run(&c, &dir.path().join("out"), None, "1");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for word in ["--twin", "--px4", "RFLYSAT_PX4"] {
        assert!(err.contains(word), "`{word}` missing: {err}");
    }
    assert!(
        !dir.path().join("out/results.json").exists(),
        "nothing may fly"
    );
}

#[test]
fn a_px4_that_cannot_fly_is_a_reported_rig_error_not_a_smaller_denominator() {
    let dir = tempfile::tempdir().unwrap();
    let c = write_campaign(dir.path());
    let px4 = broken_px4_tree(dir.path());
    let out_dir = dir.path().join("out");
    let out = run(&c, &out_dir, Some(&px4), "1");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "a rig error is exit 3: {err}");
    let r = results(&out_dir);
    // The built-in flights still gate: their results are there.
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert!(cases.iter().all(|c| c["verdict"] != "rig-error"), "{r}");
    let t = &r["twin"];
    assert_eq!(t["n"], 0, "{t}");
    assert_eq!(t["px4_rig_errors"], 2, "{t}");
    assert!(
        t["fall_agreement"].is_null(),
        "no agreement from no pairs: {t}"
    );
    for row in t["cases"].as_array().unwrap() {
        assert_eq!(row["px4"]["verdict"], "rig-error", "{row}");
        assert!(
            row["px4"]["error"].as_str().unwrap().contains("PX4 exited"),
            "{row}"
        );
        assert!(row["fall_agrees"].is_null());
    }
    // In the summary, JUnit and HTML.
    assert!(
        err.contains("twin: the PX4 flight of case HOVER gave no evidence"),
        "{err}"
    );
    assert!(err.contains("2 PX4 rig error(s)"), "{err}");
    let junit = std::fs::read_to_string(out_dir.join("junit.xml")).unwrap();
    assert!(
        junit.contains("twin: the PX4 flight of case MOTOR1"),
        "{junit}"
    );
    let html = std::fs::read_to_string(out_dir.join("report.html")).unwrap();
    assert!(html.contains("id=\"twin-table\""));
    assert!(html.contains("2 PX4 rig error(s)"));
}

/// The ratio the summary must hold, counted here from the rows.
fn counted(rows: &[Value], key: &str) -> (usize, usize) {
    let both: Vec<&Value> = rows.iter().filter(|r| !r[key].is_null()).collect();
    let agree = both.iter().filter(|r| r[key] == true).count();
    (agree, both.len())
}

#[test]
fn twin_on_real_px4_pairs_each_case_and_the_agreement_is_counted_from_the_rows() {
    let Some(px4) = px4_dir("twin_on_real_px4") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let c = write_campaign(dir.path());
    let out_dir = dir.path().join("out");
    let out = run(&c, &out_dir, Some(&px4), "2");
    let err = String::from_utf8_lossy(&out.stderr);
    // The built-in MOTOR1 falls: the no_fall gate fails (exit 1), as in a normal run.
    assert_eq!(out.status.code(), Some(1), "{err}");
    let r = results(&out_dir);
    for c in r["cases"].as_array().unwrap() {
        assert_eq!(c["mode"], "sil", "the campaign's mode gates: {c}");
    }
    let t = &r["twin"];
    let rows = t["cases"].as_array().expect("twin.cases");
    let ids: Vec<&str> = rows.iter().map(|x| x["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["HOVER", "MOTOR1"]);
    for row in rows {
        assert_eq!(row["gates"], "builtin");
        for side in ["builtin", "px4"] {
            let s = &row[side];
            for k in [
                "is_fall",
                "fall_vel_mps",
                "status_after_fault",
                "safety_score",
                "safety_level",
            ] {
                assert!(s.get(k).is_some(), "{side}.{k} missing: {row}");
            }
            assert!(s.get("fall_time_since_injection_s").is_some(), "{row}");
            assert!(s["is_fall"].is_boolean(), "{side} not assessed: {row}");
        }
        assert!(
            row["px4"]["rig"]
                .as_str()
                .is_some_and(|g| g.starts_with("twin-px4-")),
            "{row}"
        );
        assert!(row["fall_agrees"].is_boolean() && row["level_agrees"].is_boolean());
    }
    // HOVER arms at once: PX4's flight waited 8 s first; MOTOR1 already waits.
    assert_eq!(rows[0]["px4_lead_s"], 8.0);
    assert_eq!(rows[1]["px4_lead_s"], 0.0);
    // A hover without a fault is no fall for both; a stopped motor a fall for both.
    assert_eq!(rows[0]["px4"]["is_fall"], false, "{}", rows[0]);
    assert_eq!(rows[1]["px4"]["is_fall"], true, "{}", rows[1]);
    // The summary's numbers are the rows' counts.
    let (fa, n) = counted(rows, "fall_agrees");
    let (la, n2) = counted(rows, "level_agrees");
    assert_eq!(n, n2);
    assert_eq!(t["n"], n);
    assert_eq!(t["fall_agree"], fa);
    assert_eq!(t["level_agree"], la);
    let close = |v: &Value, x: f64| (v.as_f64().unwrap() - x).abs() < 1e-12;
    assert!(close(&t["fall_agreement"], fa as f64 / n as f64), "{t}");
    assert!(close(&t["level_agreement"], la as f64 / n as f64), "{t}");
    let max_score = rows
        .iter()
        .filter_map(|x| x["score_diff"].as_f64())
        .fold(0.0f64, |m, d| m.max(d.abs()));
    assert!(close(&t["max_abs_score_diff"], max_score), "{t}");
    // Terminal summary and report section.
    assert!(
        err.contains(&format!("fall / no fall agrees {fa}/{n}")),
        "{err}"
    );
    let html = std::fs::read_to_string(out_dir.join("report.html")).unwrap();
    assert!(html.contains("id=\"twin-table\""));
    assert!(html.contains(&format!("<strong>{fa}/{n}</strong>")));
    // PX4's files are kept per case; no PX4 is left running.
    assert!(out_dir.join("artifacts/MOTOR1/px4-console.txt").is_file());
}
