//! Malformed campaigns, checked through the real binary: each file in
//! `tests/data/bad-campaigns/` starts with `# expect: LINE:COL: message`; `rflysat validate`
//! must exit 2, print that located message, not panic, and write nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rflysat(args: &[&std::ffi::OsStr], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the rflysat binary runs")
}

fn validate(file: &Path, cwd: &Path) -> Output {
    rflysat(&["validate".as_ref(), file.as_os_str()], cwd)
}

fn assert_rejected_cleanly(out: &Output, cwd: &Path) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "exit status, stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "panic:\n{stderr}");
    assert!(out.stdout.is_empty(), "validate printed to stdout on error");
    let written: Vec<_> = std::fs::read_dir(cwd).unwrap().collect();
    assert!(written.is_empty(), "validate wrote files: {written:?}");
    stderr
}

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad-campaigns")
}

#[test]
fn every_malformed_campaign_is_rejected_with_its_located_message() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(bad_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "the bad-campaign directory lost files");
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} has no `# expect:` line", f.display()));
        let cwd = tempfile::tempdir().unwrap();
        let out = validate(&f, cwd.path());
        let stderr = assert_rejected_cleanly(&out, cwd.path());
        let wanted = format!("{}:{expect}", f.display());
        assert!(
            stderr.lines().any(|l| l.starts_with(&wanted)),
            "{}: expected a line starting with\n  {wanted}\ngot\n{stderr}",
            f.display()
        );
    }
}

#[test]
fn hostile_inputs_give_a_located_error_and_no_panic() {
    let inputs = tempfile::tempdir().unwrap();
    let deep = format!("name: {}{}", "[".repeat(100_000), "]".repeat(100_000));
    let huge = "name: x\nid: y\ndefaults: {seed: 99999999999999999999999999999}\n".to_string();
    let huge_float = "name: x\nid: y\ndefaults: {max_time_s: 1e999}\ncases: []\n".to_string();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.yaml", vec![]),
        ("garbage.yaml", vec![0, 159, 146, 150, 255, 1, 2, 3]),
        ("deep.yaml", deep.into_bytes()),
        ("huge-int.yaml", huge.into_bytes()),
        ("huge-float.yaml", huge_float.into_bytes()),
        ("scalar.yaml", b"just a string\n".to_vec()),
        ("list.yaml", b"- 1\n- 2\n".to_vec()),
    ];
    for (name, bytes) in cases {
        let p = inputs.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let cwd = tempfile::tempdir().unwrap();
        let out = validate(&p, cwd.path());
        let stderr = assert_rejected_cleanly(&out, cwd.path());
        let prefix = format!("{}:", p.display());
        let first = stderr.lines().next().unwrap_or_default();
        let rest = first
            .strip_prefix(&prefix)
            .unwrap_or_else(|| panic!("{name}: {stderr}"));
        let mut parts = rest.splitn(3, ':');
        let line: usize = parts.next().unwrap().parse().expect("a line number");
        let col: usize = parts.next().unwrap().parse().expect("a column number");
        assert!(line >= 1 && col >= 1, "{name}: {first}");
    }
}

#[test]
fn a_missing_file_is_an_error_not_a_panic() {
    let cwd = tempfile::tempdir().unwrap();
    let out = validate(Path::new("/nonexistent/campaign.yaml"), cwd.path());
    let stderr = assert_rejected_cleanly(&out, cwd.path());
    assert!(
        stderr.contains("/nonexistent/campaign.yaml:1:1: cannot read file"),
        "{stderr}"
    );
}

#[test]
fn the_shipped_campaigns_validate_with_a_one_line_summary() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (file, n) in [
        ("campaigns/paper-rt.yaml", 4),
        ("campaigns/rflysimsafe-dataset.yaml", 29),
    ] {
        let cwd = tempfile::tempdir().unwrap();
        let out = validate(&root.join(file), cwd.path());
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(stdout.lines().count(), 1, "{stdout}");
        assert!(stdout.contains(&format!(": {n} cases,")), "{stdout}");
        let cases = rflysat(&["cases".as_ref(), root.join(file).as_os_str()], cwd.path());
        let listing = String::from_utf8_lossy(&cases.stdout);
        assert!(
            listing.trim_end().ends_with(&format!("{n} cases")),
            "{listing}"
        );
    }
}

/// Every problem past the YAML parse is reported in one pass, each located.
#[test]
fn all_problems_of_a_file_are_reported_in_one_pass() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("many.yaml");
    std::fs::write(
        &f,
        "name: b\nid: b\nfaults:\n  w: {kind: motor_efficiency, with: {efficiency: [1.5]}}\n  g: {kind: wind_gust, with: {peak_mps: 5, gust_per_min: 3}}\nsequences:\n  s: [arm, {inject: {fault: w}}, {wait: {s: 5}}]\ncases:\n  - {id: C1, frame: nope, faults: [w], sequence: s}\nmitigations: [1.5]\n",
    )
    .unwrap();
    let cwd = tempfile::tempdir().unwrap();
    let out = validate(&f, cwd.path());
    let stderr = assert_rejected_cleanly(&out, cwd.path());
    for want in [
        "many.yaml:4:37: fault `w` (kind `motor_efficiency`): efficiency[0] (motor 1) = 1.5 is out of range",
        "many.yaml:5:30: fault `g`: unknown parameter `gust_per_min` for kind `wind_gust` (did you mean `gusts_per_min`?)",
        "many.yaml:9:21: unknown frame `nope`",
        "many.yaml:10:15: mitigation 1.5 out of range",
    ] {
        assert!(
            stderr.lines().any(|l| l.contains(want)),
            "expected `{want}` in\n{stderr}"
        );
    }
}

/// A density above 1 person per m² is a warning (almost surely a per-km² figure), located at
/// its entry; the campaign stays valid.
#[test]
fn an_implausible_density_is_a_located_warning() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("dense.yaml");
    std::fs::write(
        &f,
        "name: b\nid: b\nsequences:\n  s: [arm, {wait: {s: 5}}]\ncases:\n  - {id: C1, frame: feisi-fs-x200, sequence: s}\npopulation:\n  - {name: town, people_per_m2: 1500}\n  - {name: city, people_per_km2: 1500}\ngates: {no_fall: true}\n",
    )
    .unwrap();
    let out = validate(&f, dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(
        warnings[0].contains(
            "dense.yaml:8:6: warning: population `town`: 1500 people per m² is implausible"
        ) && warnings[0].contains("did you mean people_per_km2?"),
        "{stderr}"
    );
}

/// A file whose YAML is well formed but has type errors in several items (an unknown top-level
/// key, a misspelt key in a fault, in a case and in a step, a wrong type in another case) gets
/// every one of them in one pass, each located, not only the first serde meets.
#[test]
fn every_type_error_of_a_well_formed_file_is_reported_in_one_pass() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("typos.yaml");
    std::fs::write(
        &f,
        "name: b
id: b
faults:
  w: {kind: motor_efficiency, with: {efficiency: [0.5]}, onsett: step}
  g: {kind: wind_gust, with: {peak_mps: 5, gusts_per_min: 3}}
sequences:
  s: [arm, {wiat: {s: 5}}]
  t: [arm, {wait: {s: 5}}]
cases:
- {id: C1, frame: feisi-fs-x200, faults: [w], sequenc: s}
- {id: C2, frame: feisi-fs-x200, sequence: t, seed: -3}
- {id: C3, frame: feisi-fs-x200, sequence: t}
gate: {no_fall: true}
",
    )
    .unwrap();
    let cwd = tempfile::tempdir().unwrap();
    let out = validate(&f, cwd.path());
    let stderr = assert_rejected_cleanly(&out, cwd.path());
    for (at, want) in [
        ("4:", "unknown field `onsett`"),
        ("7:", "unknown variant `wiat`"),
        ("10:", "unknown field `sequenc`"),
        ("11:", "expected a whole number, zero or more"),
        ("13:1:", "unknown field `gate`"),
    ] {
        let prefix = format!("{}:{at}", f.display());
        assert!(
            stderr
                .lines()
                .any(|l| l.starts_with(&prefix) && l.contains(want)),
            "expected `{prefix}… {want}` in\n{stderr}"
        );
    }
    assert!(!stderr.contains(":12:"), "C3 is fine:\n{stderr}");
    // A syntax error is reported alone.
    std::fs::write(&f, "name: b\nid: b\ncases: [\ngate: {no_fall: true}\n").unwrap();
    let stderr = assert_rejected_cleanly(&validate(&f, cwd.path()), cwd.path());
    assert_eq!(
        stderr.lines().filter(|l| l.contains("typos.yaml:")).count(),
        1,
        "{stderr}"
    );
}
