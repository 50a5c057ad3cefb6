//! FMEA ratings against the paper's Table VIII (FS-X450), and the AIAG-VDA action priority.

use rflysat::results::fmea::{
    self, ActionPriority, FlightOutcome, RiskLevel, Scale, action_priority_aiag_vda,
    action_priority_paper, detection_from_autopilot, severity_from_outcome,
};
use std::process::Command;

/// Table VIII as a CSV file (effects with commas are quoted), with the published RL, RPN, AP.
const TABLE_VIII_CSV: &str = "\
component,failure_mode,effect,o,s,d
Motor,Circuit failure,Motor stop and crash,3,5,4
Motor,Loss of efficiency,Low control efficiency,3,3,4
Motor,Bearing failure,Shaky and unstable flight,3,4,3
Battery,Low voltage,Low-pressure alarm,3,2,3
Battery,Battery failure,Lose power and crash,2,5,5
Environment,Gust interference,Attitude instability,4,3,1
Environment,Atmospheric turbulence,Completely out of control,2,5,1
IMU,Large noise,Low flight performance,4,4,3
IMU,Large bias,Low flight performance,4,4,3
IMU,Data loss,Out of control and crash,2,5,3
IMU,Data error,Out of control and crash,2,5,3
GPS,Satellite search failed,Positioning failed,2,5,2
GPS,Signal Loss,\"Off track, mission failed\",3,5,4
GPS,Electromagnetic Interference,Large positioning error,4,4,4
GPS,Data error,\"Off track, out of control\",2,5,5
";

const TABLE_VIII_RESULTS: [(&str, RiskLevel, u32, ActionPriority); 15] = {
    use ActionPriority::{H, L, M};
    use RiskLevel::{R, Y};
    [
        ("Circuit failure", R, 60, H),
        ("Loss of efficiency", Y, 36, M),
        ("Bearing failure", R, 36, H),
        ("Low voltage", Y, 18, L),
        ("Battery failure", R, 50, H),
        ("Gust interference", R, 12, M),
        ("Atmospheric turbulence", R, 10, M),
        ("Large noise", R, 48, H),
        ("Large bias", R, 48, H),
        ("Data loss", R, 30, H),
        ("Data error", R, 30, H),
        ("Satellite search failed", R, 20, M),
        ("Signal Loss", R, 60, H),
        ("Electromagnetic Interference", R, 64, H),
        ("Data error", R, 50, H),
    ]
};

#[test]
fn all_15_rows_of_table_viii_are_reproduced() {
    let modes = fmea::read_failure_modes(TABLE_VIII_CSV, Scale::Paper).unwrap();
    assert_eq!(modes.len(), 15);
    assert_eq!(modes[12].effect, "Off track, mission failed");
    for (mode, (name, rl, rpn, ap)) in modes.into_iter().zip(TABLE_VIII_RESULTS) {
        assert_eq!(mode.failure_mode, name);
        let row = fmea::rate(Scale::Paper, mode).unwrap();
        assert_eq!(row.risk_level, Some(rl), "{name}: RL");
        assert_eq!(row.rpn, rpn, "{name}: RPN");
        assert_eq!(row.action_priority, ap, "{name}: AP");
    }
}

#[test]
fn rows_are_sorted_by_action_priority_then_rpn() {
    let modes = fmea::read_failure_modes(TABLE_VIII_CSV, Scale::Paper).unwrap();
    let rows = fmea::rate_all(Scale::Paper, modes).unwrap();
    let order: Vec<(ActionPriority, u32)> =
        rows.iter().map(|r| (r.action_priority, r.rpn)).collect();
    let mut sorted = order.clone();
    sorted.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));
    assert_eq!(order, sorted);
    assert_eq!(rows[0].mode.failure_mode, "Electromagnetic Interference");
    assert_eq!(rows[14].mode.failure_mode, "Low voltage");
    // Ties keep the input order: Circuit failure comes before Signal Loss (both H, 60).
    assert_eq!(rows[1].mode.failure_mode, "Circuit failure");
    assert_eq!(rows[2].mode.failure_mode, "Signal Loss");
}

/// Ratings on a 1–`max` scale, enumerated.
fn all(max: u8) -> impl Iterator<Item = (u8, u8, u8)> {
    (1..=max).flat_map(move |s| (1..=max).flat_map(move |o| (1..=max).map(move |d| (s, o, d))))
}

#[test]
fn action_priority_never_drops_when_a_rating_gets_worse() {
    type Ap = fn(u8, u8, u8) -> Option<ActionPriority>;
    for (ap, max) in [
        (action_priority_paper as Ap, 5),
        (action_priority_aiag_vda as Ap, 10),
    ] {
        for (s, o, d) in all(max) {
            let here = ap(s, o, d).unwrap();
            for (s2, o2, d2) in [(s + 1, o, d), (s, o + 1, d), (s, o, d + 1)] {
                if let Some(worse) = ap(s2, o2, d2) {
                    assert!(
                        worse <= here,
                        "AP({s2},{o2},{d2}) = {worse} below AP({s},{o},{d}) = {here}"
                    );
                }
            }
        }
        assert_eq!(ap(0, 1, 1), None);
        assert_eq!(ap(1, max + 1, 1), None);
    }
}

#[test]
fn the_aiag_vda_table_matches_the_handbook_cells() {
    use ActionPriority::{H, L, M};
    for ((s, o, d), want) in [
        ((10, 10, 1), H),
        ((9, 6, 1), H),
        ((9, 4, 1), M),
        ((9, 3, 7), H),
        ((9, 2, 5), M),
        ((9, 3, 4), L),
        ((10, 1, 10), L),
        ((8, 7, 1), M),
        ((7, 5, 7), H),
        ((7, 5, 6), M),
        ((8, 2, 5), M),
        ((8, 3, 4), L),
        ((6, 8, 5), H),
        ((4, 8, 4), M),
        ((5, 6, 2), M),
        ((5, 6, 1), L),
        ((4, 5, 7), M),
        ((6, 4, 6), L),
        ((6, 3, 10), L),
        ((3, 8, 5), M),
        ((2, 10, 4), L),
        ((3, 7, 10), L),
        ((1, 10, 10), L),
    ] {
        assert_eq!(
            action_priority_aiag_vda(s, o, d),
            Some(want),
            "S{s} O{o} D{d}"
        );
    }
}

#[test]
fn campaign_outcomes_map_to_severities_and_detection() {
    assert_eq!(severity_from_outcome(FlightOutcome::Crash), 5);
    assert_eq!(severity_from_outcome(FlightOutcome::FailsafeNoHarm), 4);
    assert_eq!(severity_from_outcome(FlightOutcome::MissionLost), 3);
    assert_eq!(severity_from_outcome(FlightOutcome::DegradedMissionKept), 2);
    assert_eq!(severity_from_outcome(FlightOutcome::Unaffected), 1);
    assert_eq!(detection_from_autopilot(true), 1);
    assert_eq!(detection_from_autopilot(false), 5);
}

fn rflysat(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .arg("fmea")
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn the_command_rates_and_sorts_a_csv_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fmea.csv");
    std::fs::write(&path, TABLE_VIII_CSV).unwrap();
    let out = rflysat(&["--input", path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scale"], "paper");
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 15);
    assert_eq!(rows[0]["failure_mode"], "Electromagnetic Interference");
    assert_eq!(rows[0]["rpn"], 64);
    assert_eq!(rows[0]["risk_level"], "R");
    assert_eq!(rows[0]["action_priority"], "H");
    assert_eq!(rows[2]["effect"], "Off track, mission failed");

    let table = rflysat(&["--input", path.to_str().unwrap()]);
    assert!(table.status.success());
    assert_eq!(String::from_utf8(table.stdout).unwrap().lines().count(), 16);
}

#[test]
fn the_aiag_vda_scale_accepts_ratings_to_10_and_has_no_risk_level() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fmea.csv");
    std::fs::write(
        &path,
        "component,failure_mode,effect,o,s,d\nMotor,Stop,Crash,4,10,2\n",
    )
    .unwrap();
    let out = rflysat(&[
        "--input",
        path.to_str().unwrap(),
        "--scale",
        "aiag-vda",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scale"], "aiag-vda");
    assert_eq!(v["rows"][0]["action_priority"], "H");
    assert!(v["rows"][0].get("risk_level").is_none());
    let paper = rflysat(&["--input", path.to_str().unwrap(), "--json"]);
    assert_eq!(
        paper.status.code(),
        Some(2),
        "10 is off the paper's 1–5 scale"
    );
    let err = String::from_utf8_lossy(&paper.stderr);
    assert!(err.starts_with(&format!("{}:2:", path.display())), "{err}");
}

#[test]
fn a_malformed_csv_is_reported_with_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fmea.csv");
    std::fs::write(
        &path,
        "component,failure_mode,effect,o,s,d\nMotor,Stop,\"Crash\n",
    )
    .unwrap();
    let out = rflysat(&["--input", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with(&format!(
            "{}:2:12: unterminated quoted field",
            path.display()
        )),
        "{err}"
    );
    std::fs::write(&path, "component,failure_mode,effect,o,s\n").unwrap();
    assert_eq!(
        rflysat(&["--input", path.to_str().unwrap()]).status.code(),
        Some(2)
    );
}

#[test]
fn a_run_s_own_fmea_csv_is_read_back_and_rated_again_from_its_ratings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("c.yaml"),
        "name: FMEA round trip\nid: fmea-rt\n\
         defaults: {mode: sil, catalog: rflysim-default, seed: 1, max_time_s: 6}\n\
         frames: [rflysim-quadx-default]\n\
         faults:\n  motor_one_out: {kind: motor_efficiency, with: {efficiency: [0, 1, 1, 1]}, onset: {at_s: 2}}\n\
         sequences:\n  hover: [arm, {takeoff: {alt_m: 1}}, {wait: {s: 3}}]\n\
         cases:\n  - {id: STOP, frame: rflysim-quadx-default, faults: [motor_one_out], sequence: hover}\n",
    )
    .unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["run", "c.yaml", "--out", "out", "-q"])
        .current_dir(d)
        .output()
        .unwrap();
    let written = std::fs::read_to_string(d.join("out/fmea.csv")).unwrap();
    assert!(
        written.starts_with("component,failure_mode,effects,"),
        "{written}"
    );
    assert!(run.status.code().is_some());
    let rated = rflysat(&[
        "--input",
        d.join("out/fmea.csv").to_str().unwrap(),
        "--json",
    ]);
    assert!(
        rated.status.success(),
        "{}",
        String::from_utf8_lossy(&rated.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&rated.stdout).unwrap();
    let row = &v["rows"][0];
    // The run's own figures, worked out again from its ratings (counted from the end: the
    // effect text may hold commas).
    let record: Vec<&str> = written.lines().nth(1).unwrap().split(',').collect();
    let (o, s, dd): (u64, u64, u64) = (
        record[record.len() - 10].parse().unwrap(),
        record[record.len() - 9].parse().unwrap(),
        record[record.len() - 8].parse().unwrap(),
    );
    assert_eq!(row["rpn"], o * s * dd, "{written}");
    assert_eq!(
        row["rpn"].to_string(),
        record[record.len() - 7],
        "{written}"
    );
    assert_eq!(
        row["action_priority"],
        record[record.len() - 5],
        "{written}"
    );
    // An edited rating is rated again; the stale RPN beside it is not read.
    let edited = written.replacen(
        &format!(",{o},{s},{dd},"),
        &format!(",{},{s},{dd},", if o == 1 { 2 } else { 1 }),
        1,
    );
    std::fs::write(d.join("edited.csv"), &edited).unwrap();
    let again = rflysat(&["--input", d.join("edited.csv").to_str().unwrap(), "--json"]);
    let w: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(w["rows"][0]["rpn"], (if o == 1 { 2 } else { 1 }) * s * dd);
    // Other columns are still refused.
    std::fs::write(d.join("bad.csv"), written.replacen("rpn", "rpm", 1)).unwrap();
    let bad = rflysat(&["--input", d.join("bad.csv").to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown column `rpm`"));
}
