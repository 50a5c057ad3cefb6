//! `rflysat assess profust`: the JSON-lines contract and its error reporting.

use std::io::Write;
use std::process::{Command, Output, Stdio};

const GOOD: &str = r#"{"rate_hz": 10, "start": 0, "end": 10, "fall": {"index": 0, "energy_j": 0}, "indicators": [{"quantity": "vel", "axis": 1, "weight": 1, "samples": [[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0.15,0],[0,0.15,0]]}]}"#;

fn run(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary starts");
    let mut pipe = child.stdin.take().expect("stdin is piped");
    let data = stdin.to_string();
    let writer = std::thread::spawn(move || pipe.write_all(data.as_bytes()));
    let out = child.wait_with_output().expect("binary finishes");
    // The binary may stop reading early on bad input; a broken pipe is fine then.
    let _ = writer.join();
    out
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn one_result_line_is_printed_per_input_line_and_blank_lines_are_skipped() {
    let out = run(&["assess", "profust"], &format!("{GOOD}\n\n{GOOD}\n"));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2);
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(v["score"], 0.917);
    assert_eq!(v["level"], "unaffected");
    assert_eq!(v["indicator_scores"][0], 0.917319975244714);
    assert_eq!(v["crash_score"], 0.1);
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(
        keys.len(),
        6,
        "score, level, indicator_scores, crash_score, level_distribution, realtime"
    );
}

#[test]
fn a_file_argument_is_read_like_standard_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cases.jsonl");
    std::fs::write(&path, format!("{GOOD}\n")).unwrap();
    let out = run(&["assess", "profust", path.to_str().unwrap()], "");
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 1);
}

#[test]
fn a_bad_line_is_reported_with_file_line_and_column_and_nothing_is_printed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cases.jsonl");
    let bad = GOOD.replace("\"vel\"", "\"acc\"");
    std::fs::write(&path, format!("{GOOD}\n{bad}\n")).unwrap();
    let out = run(&["assess", "profust", path.to_str().unwrap()], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty(), "nothing is printed on invalid input");
    let col = bad.find("\"acc\"").unwrap() + "\"acc\"".len();
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!(
            "{}:2:{col}: unknown variant `acc`",
            path.display()
        )),
        "{err}"
    );
}

#[test]
fn every_bad_line_is_reported() {
    let input = format!("{{\n{GOOD}\nnot json\n");
    let out = run(&["assess", "profust", "-"], &input);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("<stdin>:1:"), "{err}");
    assert!(err.contains("<stdin>:3:"), "{err}");
    assert_eq!(err.lines().count(), 2, "{err}");
}

#[test]
fn a_rate_that_would_hang_the_reference_is_an_error_at_its_column() {
    let bad = GOOD.replace("\"rate_hz\": 10", "\"rate_hz\": 5");
    let out = run(&["assess", "profust"], &format!("{bad}\n"));
    assert_eq!(out.status.code(), Some(2));
    let col = bad.find("5,").unwrap() + 1; // the column of the value
    let err = stderr(&out);
    assert!(
        err.starts_with(&format!("<stdin>:1:{col}: rate_hz = 5")),
        "{err}"
    );
}

#[test]
fn a_slice_too_short_names_the_indicator_and_the_bounds() {
    let bad = GOOD.replace("\"end\": 10", "\"end\": 2");
    let out = run(&["assess", "profust"], &format!("{bad}\n"));
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("<stdin>:1:1: indicators[0]: the slice [0:2] of 10 samples holds 2"),
        "{err}"
    );
}

#[test]
fn negative_energies_wrong_axes_short_rows_and_float_indices_are_errors() {
    for (from, to, expect) in [
        ("\"energy_j\": 0", "\"energy_j\": -1", "energy_j = -1"),
        ("\"axis\": 1", "\"axis\": 3", "axis 3 is out of range"),
        ("[0,0.15,0]]", "[0,0.15]]", "invalid length 2"),
        (
            "\"start\": 0",
            "\"start\": 0.0",
            "invalid type: floating point",
        ),
        (
            "\"weight\": 1",
            "\"weight\": 1, \"extra\": 2",
            "unknown field `extra`",
        ),
    ] {
        let bad = GOOD.replacen(from, to, 1);
        assert_ne!(bad, GOOD);
        let out = run(&["assess", "profust"], &format!("{bad}\n"));
        assert_eq!(out.status.code(), Some(2), "{to}");
        let err = stderr(&out);
        assert!(err.contains(expect), "{to}: {err}");
    }
}

#[test]
fn a_missing_file_is_an_infrastructure_error() {
    let out = run(&["assess", "profust", "/nonexistent/cases.jsonl"], "");
    assert_eq!(out.status.code(), Some(3));
}
