//! `rflysat validate` reports every problem of a well-formed file in one pass: a type error
//! in one case does not hide a range error, a misspelt parameter or a bad reference elsewhere,
//! each with its FILE:LINE:COL — and nothing that only follows from the part that failed to
//! parse (no "unknown fault `gps`" because the entry defining `gps` had the type error).

use std::process::Command;

const CAMPAIGN: &str = "\
name: multi
id: multi
frames: [rflysim-quadx-default]
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [1.5, 1, 1, 1]}}
  gust: {kind: wind_gust, with: {peak_mps: 5, gusts_per_minute: 30}}
  gps: {id: 123548, params: [1, 2], penalty_k: high}
sequences:
  s: [arm, {takeoff: {alt_m: 2}}, inject, {wait: {s: 2}}, land]
cases:
  - {id: A, frame: rflysim-quadx-default, faults: [weak], sequence: s, max_time_s: fast}
  - {id: B, frame: rflysim-quadx-default, faults: [weak], sequence: s}
  - {id: C, frame: rflysim-quadx-default, faults: [gust], sequence: nosuch}
  - {id: D, frame: rflysim-quadx-default, faults: [gps], sequence: s}
gates: {no_fall: true}
";

#[test]
fn every_problem_of_a_file_is_reported_in_one_pass_without_cascades() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("c.yaml"), CAMPAIGN).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["validate", "c.yaml"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("c.yaml:")).collect();
    let expected = [
        // The two type errors: a fault entry (`penalty_k: high`) and a case
        // (`max_time_s: fast`), each at its value.
        ("c.yaml:7:48:", "wrong type: expected a number"),
        ("c.yaml:11:84:", "wrong type: expected a number"),
        // The value checks of the rest: a range, a misspelt parameter, a reference.
        ("c.yaml:5:", "efficiency"),
        ("c.yaml:6:", "gusts_per_minute"),
        ("c.yaml:13:", "nosuch"),
    ];
    for (at, what) in expected {
        assert!(
            lines.iter().any(|l| l.starts_with(at) && l.contains(what)),
            "no {at} … {what} in\n{err}"
        );
    }
    assert!(err.contains("did you mean `gusts_per_min`"), "{err}");
    assert!(
        err.contains("out of range"),
        "the efficiency range error is the range check's message: {err}"
    );
    // Nothing follows from the parts that failed: case D's fault `gps` is the entry with the
    // type error, case A is the case with one.
    for l in &lines {
        assert!(
            !l.contains("`gps`") || l.starts_with("c.yaml:7:"),
            "cascade: {l}\n{err}"
        );
        assert!(
            !l.starts_with("c.yaml:14:"),
            "cascade on case D: {l}\n{err}"
        );
    }
    let located: Vec<&&str> = lines
        .iter()
        .filter(|l| {
            l.split(':')
                .nth(2)
                .is_some_and(|c| c.parse::<usize>().is_ok())
        })
        .collect();
    assert_eq!(
        located.len(),
        lines.len(),
        "every message is FILE:LINE:COL:\n{err}"
    );
}
