//! Crash probability (Eq. 5) and required MTBF (Eq. 6) against the paper's Table VI.

use rflysat::assess::elos::{
    self, ElosQuery, GroundRisk, PAPER_DENSITIES_PER_M2, PAPER_MITIGATIONS, crash_probability,
    required_mtbf_h,
};
use std::process::Command;

/// The paper's four failure modes (Table VII scores S, penalty k) and the P_crash that Table
/// VI's footer prints for each (percent).
const MODES: [(f64, f64, f64); 4] = [
    (0.251, 0.6, 87.00),
    (0.097, 0.6, 95.18),
    (0.079, 0.6, 95.23),
    (0.093, 0.9, 98.90),
];

/// Table VI: required MTBF (h) per density row; per mode the columns P_mit = 0.8, 0.6, 0.4.
const TABLE_VI: [[[f64; 3]; 4]; 5] = [
    [
        [152.0, 305.0, 457.0],
        [166.0, 333.0, 500.0],
        [166.0, 333.0, 500.0],
        [173.0, 346.0, 519.0],
    ],
    [
        [625.0, 1250.0, 1875.0],
        [683.0, 1368.0, 2051.0],
        [684.0, 1368.0, 2053.0],
        [710.0, 1421.0, 2132.0],
    ],
    [
        [845.0, 1691.0, 2537.0],
        [925.0, 1850.0, 2775.0],
        [925.0, 1851.0, 2777.0],
        [961.0, 1923.0, 2884.0],
    ],
    [
        [50.0, 102.0, 152.0],
        [55.0, 111.0, 167.0],
        [55.0, 111.0, 167.0],
        [57.0, 116.0, 173.0],
    ],
    [
        [242.0, 485.0, 728.0],
        [265.0, 531.0, 796.0],
        [265.0, 531.0, 797.0],
        [275.0, 552.0, 827.0],
    ],
];

#[test]
fn crash_probabilities_match_table_vi_footer_to_the_printed_digit() {
    for (s, k, percent) in MODES {
        let p = crash_probability(s, k, elos::DEFAULT_ETA).unwrap();
        assert!(
            (100.0 * p - percent).abs() < 0.005,
            "S = {s}, k = {k}: {:.4} %, paper {percent} %",
            100.0 * p
        );
    }
}

#[test]
fn every_table_vi_cell_is_reproduced_within_2_5_percent() {
    let risk = GroundRisk::default();
    let mut worst = 0.0f64;
    for (row, density) in TABLE_VI.iter().zip(PAPER_DENSITIES_PER_M2) {
        for (cells, (s, k, _)) in row.iter().zip(MODES) {
            let p = crash_probability(s, k, elos::DEFAULT_ETA).unwrap();
            for (&paper_h, mitigation) in cells.iter().zip(PAPER_MITIGATIONS) {
                let h = required_mtbf_h(p, density, mitigation, &risk).unwrap();
                let rel = (h - paper_h).abs() / paper_h;
                assert!(
                    rel <= 0.025,
                    "ρ = {density}, P_mit = {mitigation}, S = {s}: {h:.1} h vs paper {paper_h} h"
                );
                worst = worst.max(rel);
            }
        }
    }
    println!("largest deviation from Table VI: {:.2} %", 100.0 * worst);
}

#[test]
fn a_known_mtbf_passes_exactly_when_it_reaches_the_required_one() {
    let mut q = ElosQuery {
        safety_score: 0.251,
        penalty: 0.6,
        eta: 5.0,
        densities_per_m2: vec![2753e-6],
        mitigations: vec![0.8],
        risk: GroundRisk::default(),
        mtbf_h: Some(160.0),
    };
    let r = elos::elos_report(&q).unwrap();
    let cell = &r.mtbf_required_h[0];
    assert_eq!(cell.passed, Some(true));
    assert!(cell.p_elos.unwrap() <= 1e-7);
    q.mtbf_h = Some(140.0);
    let r = elos::elos_report(&q).unwrap();
    assert_eq!(r.passed, Some(false));
    assert!(r.mtbf_required_h[0].p_elos.unwrap() > 1e-7);
}

fn rflysat(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn the_command_prints_p_crash_and_one_cell_per_density_and_mitigation() {
    let out = rflysat(&[
        "elos",
        "--safety-score",
        "0.093",
        "--penalty",
        "0.9",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["p_crash"].as_f64().unwrap() - 0.9890).abs() < 5e-5);
    let cells = v["mtbf_required_h"].as_array().unwrap();
    assert_eq!(
        cells.len(),
        15,
        "5 paper densities × 3 mitigations by default"
    );
    assert_eq!(cells[0]["density"], 2753e-6);
    assert_eq!(cells[0]["mitigation"], 0.8);
    assert_eq!(cells[1]["mitigation"], 0.6);
    let h = cells[0]["hours"].as_f64().unwrap();
    assert!((h - 173.0).abs() / 173.0 < 0.025, "{h}");
    assert!(cells[0].get("p_elos").is_none(), "no P_elos without --mtbf");
}

#[test]
fn the_command_takes_districts_and_an_mtbf_and_fails_the_gate_below_it() {
    let args = [
        "elos",
        "--safety-score",
        "0.251",
        "--penalty",
        "0.6",
        "--density",
        "0.002753",
        "--mitigation",
        "0.8",
        "0.4",
        "--json",
        "--mtbf",
        "200",
    ];
    let out = rflysat(&args);
    assert_eq!(out.status.code(), Some(1), "0.4 needs ≈457 h > 200 h");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cells = v["mtbf_required_h"].as_array().unwrap();
    assert_eq!(cells.len(), 2);
    assert_eq!(cells[0]["passed"], true);
    assert_eq!(cells[1]["passed"], false);
    assert_eq!(v["passed"], false);
}

#[test]
fn the_command_rejects_out_of_domain_inputs_with_status_2() {
    for bad in [
        ["--safety-score", "1.2", "--penalty", "0.6"],
        ["--safety-score", "0.5", "--penalty", "1"],
        ["--safety-score", "0.5", "--density", "-1"],
        ["--safety-score", "0.5", "--mitigation", "1.0"],
    ] {
        let mut args = vec!["elos"];
        args.extend(bad);
        if !args.contains(&"--penalty") {
            args.extend(["--penalty", "0.6"]);
        }
        let out = rflysat(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("expected"),
            "{args:?}"
        );
    }
}

#[test]
fn the_readable_table_has_a_row_per_density() {
    let out = rflysat(&["elos", "--safety-score", "0.251", "--penalty", "0.6"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("P_crash = 0.8700"), "{text}");
    assert_eq!(text.lines().count(), 3 + 5, "{text}");
}
