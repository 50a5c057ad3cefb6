//! Simulation credibility (Eq. 7) against the paper's Table V.

use rflysat::assess::credibility::{self, DEFAULT_MAPPING_COEFFICIENT, compare_metric};
use std::process::Command;

/// Table V: ε_p = 0.6; error e_p → published credibility (percent).
const TABLE_V: [(f64, f64); 4] = [(0.33, 80.3), (0.35, 78.4), (0.22, 89.6), (0.28, 84.4)];

#[test]
fn table_v_is_reproduced_within_0_3_points() {
    for (error, percent) in TABLE_V {
        let eta = credibility::credibility(error, 0.6, DEFAULT_MAPPING_COEFFICIENT).unwrap();
        assert!(
            (100.0 * eta - percent).abs() <= 0.3,
            "e = {error}: {:.2} %, paper {percent} %",
            100.0 * eta
        );
    }
}

#[test]
fn a_metric_passes_at_60_percent() {
    // η = 0.6 exactly when e = K_e·ε·sqrt(1/0.36 − 1) = K_e·ε·4/3.
    let tolerated = 0.74 * 0.6;
    assert!(
        credibility::assess(tolerated * 4.0 / 3.0 * 0.999, 0.6, 0.74)
            .unwrap()
            .passed
    );
    assert!(
        !credibility::assess(tolerated * 4.0 / 3.0 * 1.001, 0.6, 0.74)
            .unwrap()
            .passed
    );
}

#[test]
fn comparing_metrics_uses_the_real_value_for_the_threshold() {
    let r = compare_metric(1.53, 1.2, 0.5, 0.74).unwrap();
    assert!((r.threshold - 0.6).abs() < 1e-15);
    assert!((r.error - 0.33).abs() < 1e-12);
    assert!((r.credibility - 0.8026).abs() < 1e-4);
}

fn rflysat(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .arg("credibility")
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn the_command_prints_credibility_and_verdict() {
    let out = rflysat(&["--error", "0.33", "--threshold", "0.6", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["credibility"].as_f64().unwrap() - 0.803).abs() < 0.003);
    assert_eq!(v["passed"], true);
}

#[test]
fn the_threshold_can_come_from_the_real_value() {
    let out = rflysat(&[
        "--error",
        "0.22",
        "--real-value",
        "-1.2",
        "--kp",
        "0.5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["threshold"], 0.6);
    assert!((v["credibility"].as_f64().unwrap() - 0.896).abs() < 0.003);
}

#[test]
fn a_failing_metric_exits_1_and_bad_input_exits_2() {
    let out = rflysat(&["--error", "2", "--threshold", "0.6", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["passed"], false);
    assert_eq!(
        rflysat(&["--error", "0.3", "--threshold", "0"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        rflysat(&["--error", "0.3", "--real-value", "0", "--kp", "0.5"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        rflysat(&["--error", "0.3", "--threshold", "0.6", "--kp", "0.5"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(rflysat(&["--error", "0.3"]).status.code(), Some(2));
}
