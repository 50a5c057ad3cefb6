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

/// A shard that flew fewer of a family's seeds than `min_seeds` still records the family's
/// gate as deferred: otherwise no shard mentions the family, every shard passes, and a merge
/// that cannot load the campaign any more passes a family that breaks its bound (it had no
/// deferred gate to refuse on). With `min_seeds: 4`, the 4 seeds of HOV split 1 + 3 over
/// two shards (by their case hashes), so neither shard alone has a family of 4.
#[test]
fn a_shard_with_fewer_seeds_than_min_seeds_still_defers_the_family_gate() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let text = format!("{CAMPAIGN}monte_carlo: {{min_seeds: 4}}\n");
    std::fs::write(dir.join("c.yaml"), &text).unwrap();
    let mut shards = Vec::new();
    let mut flown = Vec::new();
    for k in 1..=2 {
        let out = format!("shard-{k}");
        let o = rflysat(
            dir,
            &["run", "c.yaml", "--shard", &format!("{k}/2"), "--out", &out],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{err}");
        let r: serde_json::Value =
            serde_json::from_str(&read(&dir.join(&out).join("results.json"))).unwrap();
        let cases = r["cases"].as_array().map_or(0, Vec::len);
        flown.push(cases);
        if cases > 0 {
            let f = &r["monte_carlo"][0];
            assert_eq!(f["family"], "HOV", "shard {k} flew {cases} seeds: {r}");
            assert_eq!(f["flights"], cases, "{f}");
            assert_eq!(f["gate_deferred"], true, "{f}");
            assert!(f.get("gate_passed").is_none(), "{f}");
            assert!(err.contains("DEFERRED monte carlo HOV"), "{err}");
        }
        shards.push(out);
    }
    assert!(
        flown.iter().all(|n| *n < 4),
        "the seeds split over both shards: {flown:?}"
    );
    // The campaign file changed since: the merge cannot decide the deferred gate.
    std::fs::write(dir.join("c.yaml"), format!("{text}# edited\n")).unwrap();
    let merged = rflysat(dir, &["merge", &shards[0], &shards[1], "--out", "merged"]);
    assert_eq!(merged.status.code(), Some(2), "{}", stderr(&merged));
    assert!(stderr(&merged).contains("deferred"), "{}", stderr(&merged));
    // With the campaign the shards ran, the merge decides it: 0 of 4 crashed, upper 0.49 > 0.3.
    std::fs::write(dir.join("c.yaml"), &text).unwrap();
    let merged = rflysat(dir, &["merge", &shards[0], &shards[1], "--out", "merged"]);
    let err = stderr(&merged);
    assert_eq!(merged.status.code(), Some(1), "{err}");
    assert!(err.contains("merge decided monte carlo HOV"), "{err}");
    assert!(err.contains("FAIL monte carlo HOV"), "{err}");
}

/// The Monte Carlo table names a family's faults as every other table does: the campaign's
/// key, then what it is (`breeze (wind_gust)`), not the bare kind that results.json's
/// family record carries.
#[test]
fn the_monte_carlo_table_names_faults_by_their_campaign_key() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let text = CAMPAIGN
        .replace(
            "sequences:",
            "faults:\n  breeze: {kind: wind_gust, with: {peak_mps: 2, gusts_per_min: 10}, onset: {at_s: 1}}\nsequences:",
        )
        .replace("faults: [], sequence: hover", "faults: [breeze], sequence: hover");
    std::fs::write(dir.join("c.yaml"), text).unwrap();
    let o = rflysat(dir, &["run", "c.yaml", "--out", "out", "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let cert = read(&dir.join("out/certification.md"));
    let row = cert
        .lines()
        .find(|l| l.starts_with("| HOV |"))
        .unwrap_or_else(|| panic!("no Monte Carlo row for HOV in {cert}"));
    assert!(row.contains("| breeze (wind_gust) |"), "{row}");
    // Every chart title of report.html fits its chart: 498 px of a 560 px chart at 12.5 px
    // bold (about 8.8 px a character), so at most 56 characters; a longer one is cut off on
    // screen (the health chart's said "…(its indicators, we").
    let html = read(&dir.join("out/report.html"));
    let titles: Vec<&str> = html
        .split("class=\"ct\">")
        .skip(1)
        .filter_map(|s| s.split('<').next())
        .collect();
    assert!(
        titles.iter().any(|t| t.starts_with("Profust")),
        "{titles:?}"
    );
    for t in titles {
        assert!(t.chars().count() <= 56, "chart title too long to show: {t}");
    }
}
