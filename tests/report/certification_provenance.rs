//! A certification report a reviewer can accept: the run's date (from run.json; results.json
//! stays free of wall-clock data), rflysat's version, commit and binary SHA-256, the digests
//! of every input and of report.html, requirement-level verdicts through the gates each
//! requirement traces to, requirement → hazard links, and an MTBF table that stays one row
//! per fault at 50+ cases with small hours not rounded to 0.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// 52 cases: two weak-motor faults × 26 seeds. The motors keep the vehicle up (REQ-FALL holds)
/// but the claimed MTBF of 0.01 h is far below what Eq. 6 requires (REQ-MTBF fails).
const CAMPAIGN: &str = "\
name: Provenance
id: prov
defaults: {mode: sil, catalog: rflysim-default, max_time_s: 6}
frames: [rflysim-quadx-default]
requirements:
  - {id: REQ-FALL, text: The vehicle shall not fall after a weak motor., gates: [no_fall], hazards: [HAZ-1]}
  - {id: REQ-MTBF, text: The motor MTBF shall meet the ELOS target., gates: [mtbf_required_le_claimed]}
hazards:
  - {id: HAZ-1, text: The vehicle falls on people}
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [0.9, 1, 1, 1]}, onset: {at_s: 1}, fmea: {mtbf_h: 0.01}, traces: [REQ-FALL, REQ-MTBF]}
  weaker: {kind: motor_efficiency, with: {efficiency: [0.85, 1, 1, 1]}, onset: {at_s: 1}, fmea: {mtbf_h: 0.01}, traces: [REQ-FALL, REQ-MTBF]}
sequences:
  hover: [arm, {takeoff: {alt_m: 1}}, {wait: {s: 3}}]
matrix:
  frames: [rflysim-quadx-default]
  faults: [weak, weaker]
  sequences: [hover]
  seeds: 26
population: [{name: sparse, people_per_m2: 0.00001}, {name: dense, people_per_m2: 0.01}]
mitigations: [0.8]
gates: {no_fall: true, mtbf_required_le_claimed: true}
";

fn rflysat(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn sha256(bytes: &[u8]) -> String {
    rflysat::report::sha256_hex(bytes)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The cells of the markdown table row whose first cell is `first`.
fn row<'a>(md: &'a str, first: &str) -> Vec<&'a str> {
    md.lines()
        .find(|l| l.starts_with(&format!("| {first} |")))
        .unwrap_or_else(|| panic!("no row `{first}` in:\n{md}"))
        .trim_matches('|')
        .split(" | ")
        .map(str::trim)
        .collect()
}

#[test]
fn the_certification_report_carries_provenance_requirement_verdicts_and_a_readable_mtbf_table() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("c.yaml"), CAMPAIGN).unwrap();
    let o = rflysat(
        dir,
        &["run", "c.yaml", "--out", "a", "--quiet", "--jobs", "2"],
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cert = read(&dir.join("a/certification.md"));

    // Date from run.json, and results.json without it: a second run gives the same bytes.
    let date = row(&cert, "Date");
    assert!(
        date[1].ends_with("Z (run.json)") && date[1].contains("T") && date[1].contains(" to "),
        "{date:?}"
    );
    let o = rflysat(dir, &["run", "c.yaml", "--out", "b", "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        read(&dir.join("a/results.json")),
        read(&dir.join("b/results.json")),
        "results.json holds no wall clock"
    );

    // Which rflysat: version, commit, and the SHA-256 of the very binary that ran.
    let exe = std::fs::read(BIN).unwrap();
    let who = row(&cert, "rflysat")[1];
    assert!(
        who.contains(&format!("binary SHA-256 {}", sha256(&exe))),
        "{who}"
    );
    assert!(
        who.contains(concat!("version ", env!("CARGO_PKG_VERSION"))),
        "{who}"
    );
    assert!(who.contains("commit "), "{who}");

    // Every input by digest, and report.html.
    let campaign = row(&cert, "campaign");
    assert_eq!(campaign[1], "`c.yaml`");
    assert_eq!(campaign[3], format!("`{}`", sha256(CAMPAIGN.as_bytes())));
    // File names are code spans: `<builtin>` reads as written, rendered and as plain text
    // (no `&lt;` entities, which a code span or a text viewer shows literally).
    assert_eq!(
        row(&cert, "catalog")[1],
        "`<builtin>/fault-catalog/rflysim-default.yaml`"
    );
    assert_eq!(
        row(&cert, "frame")[1],
        "`<builtin>/frames/rflysim-quadx-default.yaml`"
    );
    let html = std::fs::read(dir.join("a/report.html")).unwrap();
    assert_eq!(
        row(&cert, "report.html")[2],
        format!("`{}`", sha256(&html)),
        "the digest of report.html as written"
    );

    // Requirement verdicts through the gates they trace to, with their hazards.
    let fall = row(&cert, "REQ-FALL");
    assert_eq!(fall[5], "**holds**", "{fall:?}");
    assert_eq!(fall[2], "HAZ-1 (The vehicle falls on people)");
    assert_eq!(fall[3], "no_fall");
    assert_eq!(fall[4], "52");
    let mtbf = row(&cert, "REQ-MTBF");
    assert_eq!(mtbf[5], "**fails**", "{mtbf:?}");
    assert!(
        mtbf[6].contains("broke mtbf_required_le_claimed"),
        "{mtbf:?}"
    );

    // The MTBF table: one row per fault (both are `motor_efficiency`, told apart by the names
    // the campaign gave them), worst first, 26 cases each, no hours shown as 0.
    let rows: Vec<Vec<&str>> = cert
        .lines()
        .filter(|l| {
            l.starts_with("| weak (motor_efficiency)")
                || l.starts_with("| weaker (motor_efficiency)")
        })
        .map(|l| l.trim_matches('|').split(" | ").map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{cert}");
    assert!(
        rows[0][0].starts_with("weaker") && rows[1][0].starts_with("weak "),
        "{rows:?}"
    );
    for r in &rows {
        assert!(r[1].ends_with("(26)"), "{r:?}");
        for h in &r[5..] {
            assert!(*h != "0" && *h != "–", "{r:?}");
        }
        assert!(
            r[5].starts_with("0."),
            "sparse district: a fraction of an hour, {r:?}"
        );
    }
    let dense = |r: &Vec<&str>| r[6].parse::<f64>().unwrap();
    assert!(dense(&rows[0]) >= dense(&rows[1]), "worst first: {rows:?}");
}

#[test]
fn requirement_links_to_unknown_gates_or_hazards_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = CAMPAIGN.replace(
        "gates: [no_fall], hazards: [HAZ-1]",
        "gates: [no_falls], hazards: [HAZ-9]",
    );
    std::fs::write(tmp.path().join("c.yaml"), bad).unwrap();
    let o = rflysat(tmp.path(), &["validate", "c.yaml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "c.yaml:6:6: requirement REQ-FALL: traces to gate `no_falls`, which is no gate"
        ),
        "{err}"
    );
    assert!(
        err.contains("requirement REQ-FALL: mitigates hazard `HAZ-9`, which is not defined"),
        "{err}"
    );
}
