//! Mission completion: a `wait_until` that times out, a `land` never completed, a flight ended
//! by `max_time_s` while airborne, a link lost for good without a failsafe — each recorded in
//! results.json (`mission.problems`), and the `mission_completed` gate fails such a case. A
//! mission flown as written passes it.

use crate::report_fixture::case;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

fn campaign(gate: bool) -> String {
    format!(
        "\
name: Mission completion
id: mission
defaults: {{mode: sil, catalog: rflysim-default, seed: 1}}
frames: [rflysim-quadx-default]
faults:
  cut: {{kind: link_loss, onset: {{at_s: 3}}}}
sequences:
  done: [arm, {{takeoff: {{alt_m: 1}}}}, {{wait: {{s: 3}}}}]
  too_high: [arm, {{takeoff: {{alt_m: 2}}}}, {{wait_until: {{condition: {{altitude_above: {{alt_m: 50}}}}, timeout_s: 2}}}}, {{wait: {{s: 1}}}}]
  late_land: [arm, {{takeoff: {{alt_m: 5}}}}, {{wait: {{s: 3}}}}, land]
  hang: [arm, {{takeoff: {{alt_m: 2}}}}, {{wait_until: {{condition: {{altitude_above: {{alt_m: 50}}}}, timeout_s: 60}}}}]
  cut_then_land: [arm, {{takeoff: {{alt_m: 2}}}}, {{wait: {{s: 4}}}}, land]
cases:
  - {{id: DONE, frame: rflysim-quadx-default, faults: [], sequence: done, max_time_s: 10}}
  - {{id: TIMEOUT, frame: rflysim-quadx-default, faults: [], sequence: too_high, max_time_s: 10}}
  - {{id: LAND, frame: rflysim-quadx-default, faults: [], sequence: late_land, max_time_s: 5}}
  - {{id: AIRBORNE, frame: rflysim-quadx-default, faults: [], sequence: hang, max_time_s: 6}}
  - {{id: LINK, frame: rflysim-quadx-default, faults: [cut], sequence: cut_then_land, max_time_s: 10}}
gates: {{no_fall: true, mission_completed: {gate}}}
"
    )
}

fn run(dir: &Path, gate: bool) -> (Option<i32>, String, Value) {
    std::fs::write(dir.join("c.yaml"), campaign(gate)).unwrap();
    let o = Command::new(BIN)
        .args(["run", "c.yaml", "--out", "out", "--quiet"])
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let text = std::fs::read_to_string(dir.join("out/results.json"))
        .unwrap_or_else(|e| panic!("no results ({e}): {err}"));
    (o.status.code(), err, serde_json::from_str(&text).unwrap())
}

/// The kinds of a case's mission problems; results.json leaves an empty list out (format 3),
/// but the mission record itself must be there.
fn kinds(c: &Value) -> Vec<&str> {
    assert!(c["mission"].is_object(), "no mission record: {c}");
    c["mission"]["problems"]
        .as_array()
        .map_or(&[][..], |v| v.as_slice())
        .iter()
        .map(|p| p["kind"].as_str().unwrap())
        .collect()
}

#[test]
fn every_way_a_mission_falls_short_is_recorded_and_fails_the_gate() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, err, r) = run(tmp.path(), true);
    assert_eq!(code, Some(1), "{err}");

    let done = case(&r, "DONE");
    assert_eq!(done["verdict"], "pass", "{done}");
    assert_eq!(done["mission"]["steps_completed"], 3);
    assert!(kinds(done).is_empty());

    let c = case(&r, "TIMEOUT");
    assert_eq!(kinds(c), ["wait_until_timeout"], "{}", c["mission"]);
    assert_eq!(c["mission"]["problems"][0]["step"], 2);
    assert_eq!(
        c["mission"]["steps_completed"], 3,
        "the timed-out wait_until is not counted as completed"
    );
    assert_eq!(c["verdict"], "fail");
    assert!(
        err.contains("FAIL TIMEOUT: gate mission_completed: 3 of 4 steps completed as written: step 3 of 4 (wait_until altitude above 50 m) timed out after 2 s"),
        "{err}"
    );

    let c = case(&r, "LAND");
    assert_eq!(kinds(c), ["land_not_completed"], "{}", c["mission"]);
    assert_eq!(c["mission"]["steps_completed"], 3);
    assert_eq!(c["verdict"], "fail");

    let c = case(&r, "AIRBORNE");
    assert_eq!(kinds(c), ["max_time_airborne"], "{}", c["mission"]);
    assert_eq!(c["verdict"], "fail");

    // The link goes at 3 s, before `land`: the command never reaches the autopilot, which
    // takes no failsafe and hovers until max_time_s.
    let c = case(&r, "LINK");
    assert_eq!(
        kinds(c),
        ["link_lost_no_failsafe", "land_not_completed"],
        "{}",
        c["mission"]
    );
    assert_eq!(c["verdict"], "fail");

    let cert = std::fs::read_to_string(tmp.path().join("out/certification.md")).unwrap();
    assert!(
        cert.contains("mission_completed: every step of the sequence completed as written"),
        "the pass criteria name the gate"
    );
}

#[test]
fn without_the_gate_the_problems_are_still_recorded_but_do_not_fail_the_case() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, err, r) = run(tmp.path(), false);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(kinds(case(&r, "TIMEOUT")), ["wait_until_timeout"]);
    assert_eq!(case(&r, "TIMEOUT")["verdict"], "pass");
}

/// A fall that does not end the flight before the sequence does (here motor 1 stops at 2 s,
/// the vehicle falls at about 2.5 s and the 3 s wait runs out on the ground) did not fly the
/// sequence as written: recorded, counted short, and the gate fails it — not "3 of 3 steps".
#[test]
fn a_fall_while_the_sequence_still_runs_is_a_mission_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "\
name: Mission completion
id: mission-fall
defaults: {mode: sil, catalog: rflysim-default, seed: 1}
frames: [rflysim-quadx-default]
faults:
  out: {kind: motor_efficiency, with: {efficiency: [0, 1, 1, 1]}, onset: {at_s: 2}}
sequences:
  done: [arm, {takeoff: {alt_m: 1}}, {wait: {s: 3}}]
cases:
  - {id: FALL, frame: rflysim-quadx-default, faults: [out], sequence: done, max_time_s: 10}
gates: {mission_completed: true}
";
    std::fs::write(tmp.path().join("c.yaml"), text).unwrap();
    let o = Command::new(BIN)
        .args(["run", "c.yaml", "--out", "out", "--quiet"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    let r: Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("out/results.json")).unwrap(),
    )
    .unwrap();
    let c = case(&r, "FALL");
    assert_eq!(c["is_fall"], true, "{c}");
    assert_eq!(c["end_reason"], "sequence_end", "{c}");
    assert_eq!(kinds(c), ["fell_during_sequence"], "{}", c["mission"]);
    assert_eq!(c["mission"]["problems"][0]["step"], 2, "{}", c["mission"]);
    assert_eq!(c["mission"]["steps_completed"], 2, "{}", c["mission"]);
    assert!(
        err.contains("FAIL FALL: gate mission_completed: 2 of 3 steps completed as written: the vehicle fell at"),
        "{err}"
    );
}
