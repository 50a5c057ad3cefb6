//! A step whose command the autopilot refuses — here a `disarm` in the air — does not
//! complete as written: the sequence goes on (as RflySim's does), but `mission_completed`
//! fails the case, and the summary, junit.xml, report.html and certification.md say why.

use serde_json::Value;
use std::process::Command;

const CAMPAIGN: &str = "\
name: refused disarm
id: refused
defaults: {seed: 1}
frames: [rflysim-quadx-default]
sequences:
  early_disarm: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 3}}, disarm, {wait: {s: 1}}, land]
  ok: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 3}}, land, disarm]
cases:
  - {id: AIR, frame: rflysim-quadx-default, faults: [], sequence: early_disarm, max_time_s: 30}
  - {id: GROUND, frame: rflysim-quadx-default, faults: [], sequence: ok, max_time_s: 30}
gates: {no_fall: true, mission_completed: true}
";

#[test]
fn a_disarm_refused_in_the_air_is_not_a_completed_step_and_every_report_says_why() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("c.yaml"), CAMPAIGN).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["run", "c.yaml", "--out", "out"])
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    let read = |f: &str| std::fs::read_to_string(dir.join("out").join(f)).unwrap();
    let r: Value = serde_json::from_str(&read("results.json")).unwrap();
    let case = |id: &str| {
        r["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["id"] == id)
            .unwrap()
            .clone()
    };

    let air = case("AIR");
    assert_eq!(air["verdict"], "fail", "{air}");
    let m = &air["mission"];
    assert_eq!(m["steps"], 6, "{m}");
    assert_eq!(
        m["steps_completed"], 5,
        "the refused disarm is not completed: {m}"
    );
    assert_eq!(m["problems"][0]["kind"], "command_refused", "{m}");
    assert_eq!(m["problems"][0]["step"], 3, "{m}");
    let why = "step 4 of 6 (disarm) was refused by the autopilot at";
    let reason = "in the air (use force)";
    let detail = m["problems"][0]["detail"].as_str().unwrap();
    assert!(
        detail.starts_with(why) && detail.ends_with(reason),
        "{detail}"
    );

    // A disarm after the landing is accepted and completes.
    let ground = case("GROUND");
    assert_eq!(ground["verdict"], "pass", "{ground}");
    assert_eq!(ground["mission"]["steps_completed"], 5, "{ground}");

    let summary =
        format!("FAIL AIR: gate mission_completed: 5 of 6 steps completed as written: {why}");
    assert!(err.contains(&summary), "summary: {err}");
    for report in ["junit.xml", "report.html", "certification.md"] {
        let text = read(report);
        assert!(
            text.contains(why) && text.contains(reason),
            "{report} does not say why AIR failed"
        );
    }
    let junit = read("junit.xml");
    assert!(junit.contains("failures=\"1\""), "{junit}");
}
