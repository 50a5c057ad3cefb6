//! One outcome, reported everywhere: a Monte Carlo family that breaks `max_crash_rate_upper`
//! while every one of its cases passes fails `run`, `gate`, `report` and `merge` alike, and
//! shows — with its crash rate and Wilson interval — in the terminal summary, in JUnit (as a
//! failing test case, read back by junitparser), in report.html and in certification.md.
//! A shard holds only some seeds: it defers the family gate, and the merge decides it.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// Four seeds of a fault-free hover: no crash, every case passes its gates. 0 crashes in 4
/// flights still leaves a Wilson 95 % upper bound of 0.49, above the 0.3 the gate allows.
const CAMPAIGN: &str = "\
name: One outcome
id: one-outcome
defaults: {mode: sil, catalog: rflysim-default, max_time_s: 6}
frames: [rflysim-quadx-default]
sequences:
  hover: [arm, {takeoff: {alt_m: 1}}, {wait: {s: 2}}]
cases:
  - {id: HOV, frame: rflysim-quadx-default, faults: [], sequence: hover, seeds: {start: 1, count: 4}}
gates:
  no_fall: true
  max_crash_rate_upper: 0.3
";

fn rflysat(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The Wilson upper bound of 0 crashes in 4 flights, as the reports print it.
fn upper() -> String {
    format!(
        "{:.4}",
        rflysat::montecarlo::wilson(0, 4, rflysat::montecarlo::Z_95).hi
    )
}

/// junitparser's view of a junit.xml: tests, failures, errors, skipped and the failing
/// names; `None` (with a notice) when python3 or junitparser is missing.
fn junitparser(path: &Path) -> Option<serde_json::Value> {
    const SCRIPT: &str = "
import json, sys
try:
    from junitparser import JUnitXml, Failure, Error, Skipped
except ImportError:
    sys.exit(77)
xml = JUnitXml.fromfile(sys.argv[1])
out = {'tests': 0, 'failures': 0, 'errors': 0, 'skipped': 0, 'failing': [], 'messages': []}
for s in xml:
    for c in s:
        out['tests'] += 1
        for r in c.result:
            if isinstance(r, Failure):
                out['failures'] += 1
                out['failing'].append(c.name)
                out['messages'].append(r.message)
            elif isinstance(r, Error):
                out['errors'] += 1
            elif isinstance(r, Skipped):
                out['skipped'] += 1
print(json.dumps(out))
";
    let o = match Command::new("python3")
        .arg("-c")
        .arg(SCRIPT)
        .arg(path)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("skipping the junitparser check: python3 not available ({e})");
            return None;
        }
    };
    if o.status.code() == Some(77) {
        println!("skipping the junitparser check: junitparser is not installed");
        return None;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    Some(serde_json::from_slice(&o.stdout).unwrap())
}

#[test]
fn a_failed_family_gate_fails_every_command_and_shows_in_every_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("c.yaml"), CAMPAIGN).unwrap();

    let run = rflysat(dir, &["run", "c.yaml", "--out", "out", "--quiet"]);
    let err = stderr(&run);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains("FAIL monte carlo HOV: gate max_crash_rate_upper: crash rate 0/4 = 0.0000"),
        "{err}"
    );
    assert!(
        err.contains(&upper()),
        "the Wilson bound is in the summary: {err}"
    );
    assert!(
        err.contains("gate failed: 4 cases (4 pass, 0 fail")
            && err.contains("1 of 1 Monte Carlo families failed max_crash_rate_upper"),
        "the summary does not pass what the exit code fails: {err}"
    );

    let out = dir.join("out");
    let cert = read(&out.join("certification.md"));
    assert!(cert.contains("Not passed: 4 of 4 cases passed"), "{cert}");
    assert!(
        cert.contains("1 of 1 Monte Carlo families broke max_crash_rate_upper"),
        "{cert}"
    );
    assert!(
        cert.contains("| HOV |") && cert.contains(&upper()),
        "{cert}"
    );
    assert!(cert.contains("Gate outcome: **not passed**"), "{cert}");
    assert!(
        cert.contains("max_crash_rate_upper: every Monte Carlo family"),
        "the pass criteria name the family gate: {cert}"
    );

    let html = read(&out.join("report.html"));
    assert!(html.contains("verdict-banner bad"), "banner");
    assert!(html.contains("id=\"montecarlo-table\""), "family table");
    assert!(html.contains(&upper()), "Wilson bound in report.html");
    assert!(
        html.contains("FAIL monte carlo HOV"),
        "failure listed in report.html"
    );

    let junit = read(&out.join("junit.xml"));
    assert!(junit.contains("monte_carlo:HOV"), "{junit}");
    if let Some(j) = junitparser(&out.join("junit.xml")) {
        assert_eq!(j["tests"], 5, "4 cases + the family: {j}");
        assert_eq!(j["failures"], 1, "{j}");
        assert_eq!(j["failing"][0], "monte_carlo:HOV", "{j}");
        assert!(
            j["messages"][0]
                .as_str()
                .unwrap()
                .starts_with("max_crash_rate_upper: crash rate 0/4"),
            "{j}"
        );
    }

    // `gate` and `report` decide from results.json alone, with the same function.
    let gate = rflysat(dir, &["gate", "out"]);
    assert_eq!(gate.status.code(), Some(1), "{}", stderr(&gate));
    assert!(stderr(&gate).contains("FAIL monte carlo HOV"));
    let report = rflysat(dir, &["report", "out/results.json", "--out", "again"]);
    assert_eq!(report.status.code(), Some(1), "{}", stderr(&report));
    assert_eq!(
        read(&dir.join("again/certification.md")),
        cert,
        "the same certification report from the results alone"
    );
}

#[test]
fn shards_defer_the_family_gate_and_the_merge_decides_it_over_every_seed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("c.yaml"), CAMPAIGN).unwrap();
    let whole = rflysat(dir, &["run", "c.yaml", "--out", "whole", "--quiet"]);
    assert_eq!(whole.status.code(), Some(1), "{}", stderr(&whole));

    let mut shards = Vec::new();
    let mut deferred = 0;
    for k in 1..=2 {
        let out = format!("shard-{k}");
        let o = rflysat(
            dir,
            &[
                "run",
                "c.yaml",
                "--shard",
                &format!("{k}/2"),
                "--out",
                &out,
                "--quiet",
            ],
        );
        let err = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(0),
            "a shard's cases pass; it does not gate the family on its part of the seeds: {err}"
        );
        assert!(!err.contains("FAIL"), "{err}");
        let r: serde_json::Value =
            serde_json::from_str(&read(&dir.join(&out).join("results.json"))).unwrap();
        for f in r["monte_carlo"].as_array().into_iter().flatten() {
            assert_eq!(f["gate_deferred"], true, "{f}");
            assert!(f.get("gate_passed").is_none(), "{f}");
            assert!(err.contains("DEFERRED monte carlo HOV"), "{err}");
            let cert = read(&dir.join(&out).join("certification.md"));
            assert!(cert.contains("deferred to merge"), "{cert}");
            deferred += 1;
        }
        shards.push(out);
    }

    let merged = rflysat(dir, &["merge", &shards[0], &shards[1], "--out", "merged"]);
    let err = stderr(&merged);
    assert_eq!(merged.status.code(), Some(1), "the merge decides: {err}");
    if deferred > 0 {
        assert!(
            err.contains(
                "merge decided monte carlo HOV: gate max_crash_rate_upper 0.3 over 4 seeds"
            ),
            "{err}"
        );
    }
    assert!(err.contains("FAIL monte carlo HOV"), "{err}");
    assert_eq!(
        read(&dir.join("whole/results.json")),
        read(&dir.join("merged/results.json")),
        "the merged results are the whole run's"
    );
}
