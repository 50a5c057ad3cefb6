//! `rflysat assess LOG`, `rflysat assess dataset` and `rflysat credibility --sim --real`
//! through the binary.

use std::path::Path;

use crate::logs_common;

use logs_common::{DATASET, dataset, rflysat};

fn ulog(set: &str, case: &str) -> String {
    let dir = Path::new(DATASET).join(set).join(case).join("log");
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "ulg"))
        .unwrap()
        .display()
        .to_string()
}

#[test]
fn a_crashed_motor_fault_log_is_a_fall_at_disaster_level() {
    if dataset().is_none() {
        return;
    }
    let (code, out, err) = rflysat(&["assess", &ulog("HITL", "ST005"), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["injection_source"], "marker");
    assert_eq!(v["is_fall"], true, "{out}");
    assert_eq!(v["safety_level"], "disaster");
    assert_eq!(v["status_after_fault"], "lost_control_crashed");
    assert!(v["fall_energy_j"].as_f64().unwrap() > 0.0);
    assert!(v["p_crash"].as_f64().unwrap() > 0.5);
}

#[test]
fn a_benign_fault_log_is_no_fall_and_the_campaign_gives_an_mtbf_table() {
    if dataset().is_none() {
        return;
    }
    let (code, out, err) = rflysat(&[
        "assess",
        &ulog("HITL", "ST001"),
        "--campaign",
        "campaigns/paper-rt.yaml",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["is_fall"], false, "{out}");
    assert!(
        !v["mtbf_required_h"].as_array().unwrap().is_empty(),
        "{out}"
    );
    // An explicit injection time on the log's axis overrides the marker.
    let t = v["injection_t_s"].as_f64().unwrap() - 1.0;
    let (code, out, _) = rflysat(&[
        "assess",
        &ulog("HITL", "ST001"),
        "--fault-at",
        &t.to_string(),
        "--penalty",
        "0.3",
        "--json",
    ]);
    assert_eq!(code, 0);
    let w: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(w["injection_source"], "given");
    assert_eq!(w["penalty_k"], 0.3);
}

#[test]
fn a_truth_folder_is_assessed_with_the_scheduled_injection() {
    let Some(d) = dataset() else { return };
    let case = d.join("HITL").join("ST009");
    let (code, out, err) = rflysat(&["assess", case.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(schedule)"), "{out}");
    assert!(out.contains("fall           no"), "{out}");
}

#[test]
fn unreadable_input_exits_2_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("garbage.ulg");
    std::fs::write(&bad, b"garbage").unwrap();
    let (code, _, err) = rflysat(&["assess", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("garbage.ulg"), "{err}");
    let (code, _, err) = rflysat(&["assess", tmp.path().to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("TrueData"), "{err}");
    let (code, _, _) = rflysat(&["assess"]);
    assert_eq!(code, 2);
}

#[test]
fn a_truncated_ulog_exits_2_and_says_what_was_readable() {
    if dataset().is_none() {
        return;
    }
    let bytes = std::fs::read(ulog("HITL", "ST001")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let cut = tmp.path().join("cut.ulg");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3 + 3]).unwrap();
    let (code, _, err) = rflysat(&["assess", cut.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("cut.ulg") && err.contains("readable before the damage"),
        "{err}"
    );
}

#[test]
fn the_dataset_command_prints_one_row_per_case() {
    let Some(d) = dataset() else { return };
    let (code, out, err) = rflysat(&["assess", "dataset", d.join("SITL").to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 30, "header + 29 rows");
    assert!(lines[0].starts_with("set"));
    assert!(
        lines
            .iter()
            .any(|l| l.contains("ST002") && l.contains("disaster") && l.ends_with("yes"))
    );
    let (code, out, _) = rflysat(&[
        "assess",
        "dataset",
        d.join("SITL").to_str().unwrap(),
        "--fall-rule",
        "fall-at-end",
        "--json",
    ]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), 29);
    let (code, _, _) = rflysat(&["assess", "dataset", "/nonexistent/dir"]);
    assert_eq!(code, 2);
}

#[test]
fn credibility_compares_two_logs_and_keeps_the_error_form() {
    let (code, out, _) = rflysat(&["credibility", "--error", "0.33", "--threshold", "0.6"]);
    assert_eq!(code, 0);
    assert!(out.contains("80.3 %"), "{out}");
    if dataset().is_none() {
        return;
    }
    let (code, out, err) = rflysat(&[
        "credibility",
        "--sim",
        &ulog("SITL", "ST001"),
        "--real",
        &ulog("HITL", "ST001"),
        "--json",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["axes"].as_array().unwrap().len(), 4);
    assert_eq!(v["passed"].as_bool().unwrap(), code == 0);
}
