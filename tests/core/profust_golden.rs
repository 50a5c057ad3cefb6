//! The 35 public golden cases of the RflySim profust reference (`shared/golden/
//! profust-public.jsonl`), through the library and through the real binary: levels must match
//! exactly and every float must be bit-identical to the reference's.

use rflysat::assess::profust::{self, ProfustInput, ProfustOutput};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

const GOLDEN: &str = "../shared/golden/profust-public.jsonl";

struct Case {
    id: String,
    input_json: String,
    input: ProfustInput,
    expected: ProfustOutput,
}

fn load() -> Option<Vec<Case>> {
    if !Path::new(GOLDEN).exists() {
        println!("skipping: {GOLDEN} is not available");
        return None;
    }
    let text = std::fs::read_to_string(GOLDEN).expect("golden file is readable");
    let cases = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let v: serde_json::Value = serde_json::from_str(line).expect("golden line is JSON");
            let id = v["id"].as_str().expect("golden case has an id").to_string();
            Case {
                input_json: v["input"].to_string(),
                input: serde_json::from_value(v["input"].clone())
                    .unwrap_or_else(|e| panic!("{id}: input does not parse: {e}")),
                expected: serde_json::from_value(v["expected"].clone())
                    .unwrap_or_else(|e| panic!("{id}: expected output does not parse: {e}")),
                id,
            }
        })
        .collect();
    Some(cases)
}

/// All floats of an output, in a fixed order, labelled for messages.
fn floats(o: &ProfustOutput) -> Vec<(String, f64)> {
    let mut v = vec![
        ("score".to_string(), o.score),
        ("crash_score".to_string(), o.crash_score),
    ];
    for (i, s) in o.indicator_scores.iter().enumerate() {
        v.push((format!("indicator_scores[{i}]"), *s));
    }
    for (i, row) in o.level_distribution.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            v.push((format!("level_distribution[{i}][{j}]"), *x));
        }
    }
    for (i, series) in o.realtime.iter().enumerate() {
        for (t, x) in series.iter().enumerate() {
            v.push((format!("realtime[{i}][{t}]"), *x));
        }
    }
    v
}

/// Compares one output with the reference's; returns whether it is bit-exact, panics when a
/// level differs, a shape differs or a float is off by more than 1e-12.
fn compare(id: &str, got: &ProfustOutput, want: &ProfustOutput) -> bool {
    assert_eq!(got.level, want.level, "{id}: level");
    assert_eq!(
        got.realtime.iter().map(Vec::len).collect::<Vec<_>>(),
        want.realtime.iter().map(Vec::len).collect::<Vec<_>>(),
        "{id}: number of visited points per indicator"
    );
    assert_eq!(
        got.indicator_scores.len(),
        want.indicator_scores.len(),
        "{id}"
    );
    assert_eq!(
        got.level_distribution.len(),
        want.level_distribution.len(),
        "{id}"
    );
    let mut exact = true;
    for ((name, g), (_, w)) in floats(got).into_iter().zip(floats(want)) {
        assert!(
            (g - w).abs() <= 1e-12,
            "{id}: {name} = {g:?}, reference {w:?}"
        );
        exact &= g.to_bits() == w.to_bits();
    }
    exact
}

#[test]
fn every_public_golden_case_is_reproduced_bit_for_bit_by_the_library() {
    let Some(cases) = load() else { return };
    assert_eq!(cases.len(), 35, "the public golden file holds 35 cases");
    let mut inexact = Vec::new();
    for case in &cases {
        let got = profust::assess(&case.input)
            .unwrap_or_else(|e| panic!("{}: assessment failed: {e}", case.id));
        if !compare(&case.id, &got, &case.expected) {
            inexact.push(case.id.clone());
        }
    }
    println!(
        "bit-exact: {} of {} golden cases",
        cases.len() - inexact.len(),
        cases.len()
    );
    assert!(inexact.is_empty(), "not bit-exact: {inexact:?}");
}

#[test]
fn every_public_golden_case_is_reproduced_bit_for_bit_by_the_binary() {
    let Some(cases) = load() else { return };
    let stdin: String = cases
        .iter()
        .map(|c| format!("{}\n", c.input_json))
        .collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["assess", "profust", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary starts");
    let mut pipe = child.stdin.take().expect("stdin is piped");
    let writer = std::thread::spawn(move || pipe.write_all(stdin.as_bytes()));
    let out = child.wait_with_output().expect("binary finishes");
    writer
        .join()
        .expect("writer thread")
        .expect("stdin accepted");
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("UTF-8 output");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), cases.len(), "one output line per input line");
    let mut exact = 0;
    for (case, line) in cases.iter().zip(lines) {
        let got: ProfustOutput = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("{}: output is not the documented JSON: {e}", case.id));
        exact += usize::from(compare(&case.id, &got, &case.expected));
    }
    println!("bit-exact through the binary: {exact} of {}", cases.len());
    assert_eq!(exact, cases.len());
}
