//! `rflysat merge` through the real binary, on results files these tests build: merging the
//! shards of a run gives the unsharded run's bytes, the exit code is the gate, and repeated
//! attempts keep the worst verdict and are marked flaky.

use rflysat::results::Verdict;
use rflysat::results::{CampaignMeta, CaseResult, GateFailure, RESULTS_FORMAT, Results};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// Campaign metadata as `rflysat run` writes it for the whole campaign or for one shard.
fn meta(cases: usize, selected: usize, shard: Option<&str>) -> CampaignMeta {
    let reproduce = match shard {
        Some(s) => format!("rflysat run campaigns/demo.yaml --shard {s}"),
        None => "rflysat run campaigns/demo.yaml".to_string(),
    };
    CampaignMeta {
        results_format: RESULTS_FORMAT,
        id: "demo".into(),
        name: "Scale-out demo".into(),
        description: "built by tests/scaleout_merge.rs".into(),
        source: "campaigns/demo.yaml".into(),
        source_sha256: hex(&Sha256::digest(b"demo campaign")),
        rflysat_version: env!("CARGO_PKG_VERSION").into(),
        catalog: "rflysim-default".into(),
        requirements: vec![],
        hazards: vec![],
        densities: vec![],
        mitigations: vec![0.8],
        elos: Default::default(),
        assessment: Default::default(),
        gates: Default::default(),
        filter: None,
        shard: shard.map(str::to_string),
        cases_in_campaign: cases,
        cases_selected: selected,
        reproduce,
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Case `index` of the demo campaign with a content-hash-like hash (16 hex digits).
fn case(index: usize, verdict: Verdict) -> CaseResult {
    let hash = hex(&Sha256::digest(format!("case {index}").as_bytes()))[..16].to_string();
    CaseResult {
        index,
        id: format!("D{index:03}"),
        hash,
        seed: 1 + index as u64,
        mode: Default::default(),
        frame: "rflysim-quadx-default".into(),
        traces: vec![],
        faults: vec![],
        legacy_sequence: None,
        verdict,
        gate_failures: match verdict {
            Verdict::Fail => vec![GateFailure {
                gate: "no_fall".into(),
                message: "fell at 3.20 s".into(),
            }],
            _ => vec![],
        },
        error: match verdict {
            Verdict::Error => Some("simulator diverged".into()),
            Verdict::RigError => Some("rig link lost".into()),
            _ => None,
        },
        rig: None,
        attempts: vec![],
        flaky: false,
        rig_run: None,
        assessment: None,
    }
}

/// The whole run, and the same run as `n` shards (case `i` in shard `i % n + 1`, as a hash
/// partition would scatter them: not contiguous).
fn whole_and_shards(verdicts: &[Verdict], n: usize) -> (Results, Vec<Results>) {
    let all: Vec<CaseResult> = verdicts
        .iter()
        .enumerate()
        .map(|(i, v)| case(i, *v))
        .collect();
    let whole = Results {
        campaign: meta(all.len(), all.len(), None),
        cases: all.clone(),
        searches: vec![],
        monte_carlo: vec![],
        twin: None,
    };
    let shards = (1..=n)
        .map(|k| {
            let cases: Vec<CaseResult> = all
                .iter()
                .filter(|c| c.index % n + 1 == k)
                .cloned()
                .collect();
            let spec = format!("{k}/{n}");
            Results {
                campaign: meta(all.len(), cases.len(), Some(&spec)),
                cases,
                searches: vec![],
                monte_carlo: vec![],
                twin: None,
            }
        })
        .collect();
    (whole, shards)
}

fn write(dir: &Path, name: &str, r: &Results) -> PathBuf {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).unwrap();
    r.write_to_dir(&d).unwrap();
    d
}

fn merge(inputs: &[PathBuf], out: &Path) -> Output {
    Command::new(BIN)
        .arg("merge")
        .args(inputs)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn merged(out: &Path) -> Results {
    serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap()
}

#[test]
fn merging_every_shard_gives_the_unsharded_results_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let verdicts = [Verdict::Pass; 7];
    let (whole, shards) = whole_and_shards(&verdicts, 3);
    let whole_dir = write(tmp.path(), "whole", &whole);
    // Given in reverse order: the merge restores campaign order.
    let inputs: Vec<PathBuf> = shards
        .iter()
        .enumerate()
        .rev()
        .map(|(i, s)| write(tmp.path(), &format!("shard-{}", i + 1), s))
        .collect();
    let out = tmp.path().join("merged");
    let o = merge(&inputs, &out);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(out.join("results.json")).unwrap(),
        std::fs::read(whole_dir.join("results.json")).unwrap(),
        "merged shards differ from the unsharded run"
    );
}

#[test]
fn an_empty_shard_merges_like_any_other() {
    let tmp = tempfile::tempdir().unwrap();
    // Two cases in four shards: shards 3 and 4 are empty, as a hash partition may leave them.
    let (whole, shards) = whole_and_shards(&[Verdict::Pass, Verdict::Pass], 4);
    assert!(shards[2].cases.is_empty() && shards[3].cases.is_empty());
    let inputs: Vec<PathBuf> = shards
        .iter()
        .enumerate()
        .map(|(i, s)| write(tmp.path(), &format!("shard-{}", i + 1), s))
        .collect();
    let out = tmp.path().join("merged");
    assert_eq!(merge(&inputs, &out).status.code(), Some(0));
    assert_eq!(merged(&out), whole);
}

#[test]
fn the_merge_exit_code_is_the_gate_of_the_merged_results() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, Vec<Verdict>, i32); 4] = [
        ("pass", vec![Verdict::Pass; 5], 0),
        ("fail", vec![Verdict::Pass, Verdict::Fail, Verdict::Pass], 1),
        (
            "error",
            vec![Verdict::Pass, Verdict::Pass, Verdict::Error],
            1,
        ),
        // A rig error outranks a failed gate in the exit code: the evidence is incomplete.
        (
            "rig",
            vec![Verdict::Fail, Verdict::RigError, Verdict::Pass],
            3,
        ),
    ];
    for (name, verdicts, code) in cases {
        let (whole, shards) = whole_and_shards(&verdicts, 2);
        let inputs: Vec<PathBuf> = shards
            .iter()
            .enumerate()
            .map(|(i, s)| write(&tmp.path().join(name), &format!("shard-{}", i + 1), s))
            .collect();
        let out = tmp.path().join(name).join("merged");
        let o = merge(&inputs, &out);
        assert_eq!(
            o.status.code(),
            Some(code),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(merged(&out), whole, "{name}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        if name == "fail" {
            assert!(
                stderr.contains("FAIL D001: gate no_fall"),
                "the summary names the failing case: {stderr}"
            );
        }
    }
}

#[test]
fn a_retried_shard_keeps_the_worst_verdict_and_disagreements_are_flaky() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, first) = whole_and_shards(&[Verdict::RigError, Verdict::Pass, Verdict::Pass], 1);
    let (_, retry) = whole_and_shards(&[Verdict::Pass, Verdict::Fail, Verdict::Pass], 1);
    let a = write(tmp.path(), "night-1", &first[0]);
    let b = write(tmp.path(), "night-1-retry", &retry[0]);
    // Per-case files of each attempt (event logs, plots, ULogs): the merge takes the kept
    // attempt's.
    for (dir, night) in [(&a, "first"), (&b, "retry")] {
        std::fs::create_dir_all(dir.join("flights")).unwrap();
        for id in ["D000", "D001", "D002"] {
            std::fs::write(
                dir.join(format!("flights/{id}.json")),
                format!("{night} {id}"),
            )
            .unwrap();
        }
        std::fs::write(dir.join("flights/D001.ulg"), format!("{night} ulog")).unwrap();
    }
    let out = tmp.path().join("merged");
    let o = merge(&[a, b], &out);
    let flight = |f: &str| std::fs::read_to_string(out.join("flights").join(f)).unwrap();
    // D000: the retry's pass outranks the rig error; D001: the retry's fail; D002: equal
    // attempts, the first given.
    assert_eq!(flight("D000.json"), "retry D000");
    assert_eq!(flight("D001.json"), "retry D001");
    assert_eq!(flight("D001.ulg"), "retry ulog");
    assert_eq!(flight("D002.json"), "first D002");
    let m = merged(&out);
    let by_id = |id: &str| m.cases.iter().find(|c| c.id == id).unwrap();
    // A rig error is no evidence: the retry's pass stands, but the case is flaky.
    assert_eq!(by_id("D000").verdict, Verdict::Pass);
    assert!(by_id("D000").flaky);
    assert!(
        by_id("D000")
            .attempts
            .iter()
            .any(|a| a.contains("rig-error"))
    );
    // Pass then fail: keep-worst.
    assert_eq!(by_id("D001").verdict, Verdict::Fail);
    assert!(by_id("D001").flaky);
    // Agreeing attempts are not flaky.
    assert_eq!(by_id("D002").verdict, Verdict::Pass);
    assert!(!by_id("D002").flaky);
    assert_eq!(o.status.code(), Some(1), "the kept fail breaks the gate");
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert_eq!(text.matches("\"flaky\":true").count(), 2);
}

#[test]
fn shards_of_another_campaign_file_are_refused_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, shards) = whole_and_shards(&[Verdict::Pass, Verdict::Pass], 2);
    let mut edited = shards[1].clone();
    edited.campaign.source_sha256 = hex(&Sha256::digest(b"edited campaign"));
    let a = write(tmp.path(), "shard-1", &shards[0]);
    let b = write(tmp.path(), "shard-2", &edited);
    let out = tmp.path().join("merged");
    let o = merge(&[a, b], &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("campaign"));
    assert!(
        !out.join("results.json").exists(),
        "nothing written on invalid input"
    );
}

#[test]
fn a_damaged_results_file_is_invalid_input_with_its_location() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("shard-1");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("results.json"),
        "{\"campaign\": {\"id\": \"demo\"},\n  \"cases\": 7}\n",
    )
    .unwrap();
    let o = merge(std::slice::from_ref(&d), &tmp.path().join("merged"));
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let prefix = format!("{}:", d.join("results.json").display());
    assert!(stderr.starts_with(&prefix), "FILE:LINE:COL: {stderr}");
}

#[test]
fn a_missing_shard_is_refused_rather_than_merged_into_a_passing_gate() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, shards) = whole_and_shards(&[Verdict::Pass; 6], 3);
    // Shard 2 of 3 never came back (its CI job died before uploading).
    let inputs = vec![
        write(tmp.path(), "shard-1", &shards[0]),
        write(tmp.path(), "shard-3", &shards[2]),
    ];
    let out = tmp.path().join("merged");
    let o = merge(&inputs, &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("shard 2/3 missing"), "{stderr}");
    assert!(!out.join("results.json").exists(), "nothing is written");

    // Asked to merge what is there, it does, says which shards it holds, and fails the gate.
    let o = Command::new(BIN)
        .arg("merge")
        .args(&inputs)
        .arg("--out")
        .arg(&out)
        .arg("--allow-missing-shards")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("FAIL run: shard 2/3 missing"), "{stderr}");
    let m = merged(&out);
    assert_eq!(m.campaign.shard.as_deref(), Some("1,3/3 merged"));
    // The partial merge fails `gate` too: it is the results file that says shards are missing.
    let o = Command::new(BIN).arg("gate").arg(&out).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(m.cases.len(), shards[0].cases.len() + shards[2].cases.len());
}

#[test]
fn shards_of_different_shard_counts_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, three) = whole_and_shards(&[Verdict::Pass; 4], 3);
    let (_, two) = whole_and_shards(&[Verdict::Pass; 4], 2);
    let inputs = vec![
        write(tmp.path(), "a", &three[0]),
        write(tmp.path(), "b", &two[1]),
    ];
    let o = merge(&inputs, &tmp.path().join("merged"));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("of 3 shards"), "{stderr}");
}

#[test]
fn the_gate_command_reapplies_the_gate_to_a_results_file() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, verdicts, code) in [
        ("pass", vec![Verdict::Pass; 3], 0),
        ("fail", vec![Verdict::Pass, Verdict::Fail], 1),
        ("rig", vec![Verdict::Pass, Verdict::RigError], 3),
    ] {
        let (whole, _) = whole_and_shards(&verdicts, 1);
        let dir = write(tmp.path(), name, &whole);
        let o = Command::new(BIN).arg("gate").arg(&dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{name}: {stderr}");
        // The file itself works as well as its directory.
        let o = Command::new(BIN)
            .arg("gate")
            .arg(dir.join("results.json"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(code), "{name}");
    }
    let garbage = tmp.path().join("garbage.json");
    std::fs::write(&garbage, "{not json").unwrap();
    let o = Command::new(BIN)
        .arg("gate")
        .arg(&garbage)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("garbage.json:1:"));
}

#[test]
fn the_merge_copies_each_rig_case_s_px4_files_from_its_shard() {
    // A PX4 rig case keeps PX4's console and ULog in OUT/artifacts/CASE/ (every attempt's);
    // its results name them relative to OUT, so the merged directory must hold them too.
    let tmp = tempfile::tempdir().unwrap();
    let (_, mut shards) = whole_and_shards(&[Verdict::Pass, Verdict::Pass, Verdict::Pass], 2);
    let d001 = shards[1].cases.iter_mut().find(|c| c.id == "D001").unwrap();
    d001.rig_run = Some(rflysat::results::RigRun {
        artifacts: vec![
            "artifacts/D001/attempt-2/px4-console.txt".into(),
            "artifacts/D001/attempt-2/px4-12_00_00.ulg".into(),
        ],
        ..Default::default()
    });
    let a = write(tmp.path(), "shard-1", &shards[0]);
    let b = write(tmp.path(), "shard-2", &shards[1]);
    let files = [
        ("artifacts/D001/px4-console.txt", "first attempt console"),
        (
            "artifacts/D001/attempt-2/px4-console.txt",
            "kept attempt console",
        ),
        ("artifacts/D001/attempt-2/px4-12_00_00.ulg", "ULog bytes"),
    ];
    for (f, text) in files {
        let p = b.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let out = tmp.path().join("merged");
    let o = merge(&[a, b], &out);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    for (f, text) in files {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}")),
            text
        );
    }
    let m = merged(&out);
    let kept = m.cases.iter().find(|c| c.id == "D001").unwrap();
    for rel in &kept.rig_run.as_ref().unwrap().artifacts {
        assert!(
            out.join(rel).is_file(),
            "{rel} is named but not in the merge"
        );
    }
    // Cases without PX4 files get no folder.
    assert!(!out.join("artifacts/D000").exists());
}
