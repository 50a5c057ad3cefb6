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

/// The penalty k of the catalog entry the data set's readme names for a case.
fn catalog_k(id: u32) -> f64 {
    rflysat::fault::Catalog::builtin(rflysat::fault::DEFAULT_CATALOG)
        .unwrap()
        .lookup(rflysat::fault::FaultId(id))
        .unwrap()
        .penalty_k
}

#[test]
fn a_data_set_log_takes_k_from_the_catalog_entry_of_its_fault() {
    if dataset().is_none() {
        return;
    }
    // ST006 is a battery fault (123453): its catalog k, not the default 0.6.
    let k = catalog_k(123453);
    assert_ne!(k, 0.6, "the test needs an entry whose k is not the default");
    for log in [
        Path::new(DATASET).join("SITL/ST006").display().to_string(),
        ulog("HITL", "ST006"),
    ] {
        let (code, out, err) = rflysat(&["assess", &log, "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["penalty_k"].as_f64(), Some(k), "{log}: {out}");
        let (_, text, _) = rflysat(&["assess", &log]);
        assert!(
            text.contains(&format!(
                "penalty k {k} from catalog rflysim-default, fault 123453"
            )),
            "{text}"
        );
        // --penalty still wins.
        let (_, out, _) = rflysat(&["assess", &log, "--penalty", "0.25", "--json"]);
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v["penalty_k"].as_f64(), Some(0.25));
    }
}

#[test]
fn unreadable_input_is_a_message_not_a_debug_struct() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.ulg");
    std::fs::write(&junk, [0x13u8; 300]).unwrap();
    let csv = dir.path().join("flight.csv");
    std::fs::write(&csv, "t,x\n0,1\n").unwrap();
    for p in [&junk, &csv] {
        let (code, _, err) = rflysat(&["assess", &p.display().to_string()]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("not a ULog"), "{err}");
        assert!(
            !err.contains("Error {") && !err.contains("error_type"),
            "{err}"
        );
    }
    // A ULog header with broken definitions: the parser's description, without its struct.
    let broken = dir.path().join("broken.ulg");
    let mut bytes = vec![0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35, 0x01];
    bytes.extend_from_slice(&[0u8; 8]);
    bytes.extend_from_slice(&[0xff; 64]);
    std::fs::write(&broken, bytes).unwrap();
    let (code, _, err) = rflysat(&["assess", &broken.display().to_string()]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("error_type"), "{err}");
}
