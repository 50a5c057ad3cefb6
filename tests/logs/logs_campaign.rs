//! The campaign credibility option end to end through the binary (`credibility:` and case
//! `real_log:`), `rflysat assess LOG` against a SIL case (same fields), and the fall rules on
//! the shared data set's real runs.

use rflysat::basics::math;
use rflysat::campaign::{FallRule, FallRuleKind};
use rflysat::logs::dataset::replay_dataset;
use rflysat::logs::offline::{OfflineOptions, assess_log};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::logs_common;

use logs_common::{dataset, rflysat};

/// The data set's control sequence of a battery power-off at 15 m (ST006).
const SEQUENCE: &str = "2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123453;1,1,10";

/// Writes a data-set-like real flight the test controls: `SET/readme.txt` with the control
/// sequence, and `SET/SY001/TrueData` at 100 Hz — 5 s on the ground, a first-order climb
/// to 15 m, and from the scheduled injection (20 s) a free fall to the ground, where the
/// recording stops (as the data set's crashed runs do). North/East stay exactly on the
/// setpoint.
fn write_synthetic_set(dir: &Path) -> PathBuf {
    let set = dir.join("SYN");
    let td = set.join("SY001").join("TrueData");
    std::fs::create_dir_all(&td).unwrap();
    std::fs::write(
        set.join("readme.txt"),
        format!("Data Set: SY001\nSubsystem: Battery\nFaultID: 123453\nFaultType: Battery Fault\nControlSequence: {SEQUENCE}\n"),
    )
    .unwrap();
    let (mut pos, mut vel, mut ang, mut stamp) =
        (String::new(), String::new(), String::new(), String::new());
    let dt = 0.01;
    let mut z_fall_start = None;
    for i in 0.. {
        let t = i as f64 * dt;
        let (z, vz) = if t < 5.0 {
            (0.0, 0.0)
        } else if t < 20.0 {
            let e = math::exp(-(t - 5.0) / 2.0);
            (-15.0 * (1.0 - e), -7.5 * e)
        } else {
            let z0 = *z_fall_start.get_or_insert(-15.0 * (1.0 - math::exp(-7.5f64)));
            let tf = t - 20.0;
            (z0 + 4.9 * tf * tf, 9.8 * tf)
        };
        if z > 0.0 {
            break;
        }
        pos.push_str(&format!("0.0,0.0,{z}\n"));
        vel.push_str(&format!("0.0,0.0,{vz}\n"));
        ang.push_str("0.0,0.0,0.0\n");
        stamp.push_str(&format!("{}\n", 1000 + i * 10));
    }
    std::fs::write(td.join("truedata_pos.csv"), pos).unwrap();
    std::fs::write(td.join("truedata_vel.csv"), vel).unwrap();
    std::fs::write(td.join("truedata_ang.csv"), ang).unwrap();
    std::fs::write(td.join("true_timestmp.csv"), stamp).unwrap();
    set.join("SY001")
}

fn write_synthetic_campaign(dir: &Path) -> PathBuf {
    write_synthetic_set(dir);
    let file = dir.join("syn.yaml");
    std::fs::write(
        &file,
        format!(
            r#"name: synthetic credibility
id: syn-cred
defaults: {{mode: sil, catalog: rflysim-default, seed: 1, max_time_s: 40}}
frames: [rflysim-classic-f450]
credibility:
  metric: mean
  threshold_percent: 50
sequences:
  s: "{SEQUENCE}"
cases:
  - {{id: SY001, frame: rflysim-classic-f450, sequence: s, real_log: SYN/SY001}}
  - {{id: SY002, frame: rflysim-classic-f450, sequence: s, real_log: SYN/missing}}
  - {{id: SY003, frame: rflysim-classic-f450, sequence: s}}
"#
        ),
    )
    .unwrap();
    file
}

fn run_campaign(file: &Path, out: &Path, jobs: &str) -> (Value, String) {
    let (code, _, err) = rflysat(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        // Not -q: the credibility summary line is checked.
        "-j",
        jobs,
    ]);
    assert!(code == 0 || code == 1, "run exited {code}: {err}");
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    (serde_json::from_str(&text).unwrap(), err)
}

fn case<'a>(results: &'a Value, id: &str) -> &'a Value {
    results["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no case {id}"))
}

#[test]
fn the_campaign_option_compares_each_case_with_its_real_log() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_synthetic_campaign(tmp.path());
    let (r, err) = run_campaign(&file, &tmp.path().join("out"), "1");

    // SY001: the SIL battery power-off falls, so did the synthetic real flight.
    let c = &case(&r, "SY001")["credibility"];
    assert_eq!(c["status"], "compared", "{c}");
    assert_eq!(c["real_log"], "SYN/SY001");
    assert_eq!(c["sim_is_fall"], true);
    assert_eq!(c["real_is_fall"], true);
    assert_eq!(c["fall_agrees"], true);
    let axes = c["axes"].as_array().unwrap();
    let names: Vec<&str> = axes.iter().map(|a| a["axis"].as_str().unwrap()).collect();
    assert_eq!(names, ["north", "east", "down", "overall"]);
    // The real flight is exactly on the North/East setpoint: Eq. 7 has no tolerance there.
    for a in &axes[..2] {
        assert_eq!(a["real_m"], 0.0, "{a}");
        assert!(a["eta"].is_null(), "{a}");
    }
    // Down and overall carry the take-off's error: defined, in (0, 1], pass at 60 %.
    let eta = c["eta_overall"].as_f64().expect("overall η");
    assert!(eta > 0.0 && eta <= 1.0, "{eta}");
    assert_eq!(c["passed"].as_bool().unwrap(), eta >= 0.6);
    // The window ends at the real injection (arm + 5 s + 15 s).
    let w = c["window_s"].as_array().unwrap();
    assert!((w[1].as_f64().unwrap() - 20.0).abs() < 1e-6, "{w:?}");

    // SY002: the log is missing; the case still flew and was assessed.
    let m = case(&r, "SY002");
    assert_eq!(m["credibility"]["status"], "real log not found");
    assert!(m["credibility"]["real_is_fall"].is_null());
    assert!(m["safety_level"].is_string(), "{m}");
    assert_ne!(m["verdict"], "error");
    // SY003 names no log: no entry.
    assert!(case(&r, "SY003").get("credibility").is_none());

    // Summary on stderr and in the HTML report.
    assert!(
        err.contains("credibility: fall/no-fall agrees with the real log in 1/1 cases"),
        "{err}"
    );
    assert!(err.contains("real log not found/unreadable: 1"), "{err}");
    let html = std::fs::read_to_string(tmp.path().join("out").join("report.html")).unwrap();
    assert!(html.contains("id=\"credibility-table\""));
    assert!(html.contains("<strong>1/1</strong>"));

    // Byte-deterministic whatever the number of jobs.
    let (_, _) = run_campaign(&file, &tmp.path().join("out2"), "3");
    assert_eq!(
        std::fs::read(tmp.path().join("out").join("results.json")).unwrap(),
        std::fs::read(tmp.path().join("out2").join("results.json")).unwrap()
    );
}

#[test]
fn a_bad_credibility_block_is_refused_with_its_location() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad.yaml");
    std::fs::write(
        &file,
        format!(
            "name: bad\nid: bad\nframes: [rflysim-classic-f450]\ncredibility:\n  threshold_percent: -5\nsequences:\n  s: \"{SEQUENCE}\"\ncases:\n  - {{id: A, frame: rflysim-classic-f450, sequence: s}}\n"
        ),
    )
    .unwrap();
    let (code, _, err) = rflysat(&["validate", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.yaml:") && err.contains("threshold_percent"),
        "{err}"
    );
}

/// Keys of a results.json case that belong to the case, not to its assessment.
const CASE_SHELL_KEYS: [&str; 15] = [
    "index",
    "id",
    "hash",
    "seed",
    "mode",
    "frame",
    "traces",
    "faults",
    "legacy_sequence",
    "verdict",
    "gate_failures",
    "error",
    "rig",
    "attempts",
    "flaky",
];

/// Keys `assess LOG` adds about the log itself.
const LOG_KEYS: [&str; 11] = [
    "kind",
    "samples",
    "start_t_s",
    "end_t_s",
    "injection_t_s",
    "injection_source",
    "rate_hz",
    "rows_source",
    "inject_index",
    "exit_index",
    "fall_index",
];

#[test]
fn assess_log_gives_the_fields_of_a_sil_case() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_synthetic_campaign(tmp.path());
    let (r, _) = run_campaign(&file, &tmp.path().join("out"), "1");
    let sil = case(&r, "SY003");
    let sil_keys: BTreeSet<&str> = sil
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        // `mission` checks a case's sequence, which a flight log does not have.
        .filter(|k| !CASE_SHELL_KEYS.contains(k) && !["plots", "mission", "fault_set"].contains(k))
        .collect();

    let log = tmp.path().join("SYN").join("SY001");
    let (code, out, err) = rflysat(&["assess", log.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    let log_keys: BTreeSet<&str> = v
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .filter(|k| !LOG_KEYS.contains(k))
        .collect();
    // results.json leaves empty and none fields out (format 3): the log gives no field a SIL
    // case lacks, and the SIL case has beyond it only what a log cannot fill: the simulator's
    // fault-effect checks, the autopilot's detections and failsafes, the true impact speed.
    assert!(
        log_keys.is_subset(&sil_keys),
        "{log_keys:?} vs {sil_keys:?}"
    );
    let only_sil: BTreeSet<&str> = sil_keys.difference(&log_keys).copied().collect();
    let fault_side: BTreeSet<&str> = [
        "detections",
        "effect_checks",
        "failsafes",
        "fault_effective",
        "detected",
        "detection_time_s",
        "impact_speed_mps",
        "impact_energy_j",
    ]
    .into_iter()
    .collect();
    assert!(only_sil.is_subset(&fault_side), "{only_sil:?}");

    // The same fall rules: the synthetic free fall is a `descent` fall, FallVel is the largest
    // recorded velocity element, and FallEnergy uses the data set's 1.515 kg.
    assert_eq!(v["is_fall"], true);
    assert_eq!(v["fall_rule"], "descent");
    assert_eq!(v["injection_source"], "schedule");
    assert!((v["injection_t_s"].as_f64().unwrap() - 21.0).abs() < 1e-9);
    let fv = v["fall_vel_mps"].as_f64().unwrap();
    assert!(fv > 3.5, "{fv}");
    let e = v["fall_energy_j"].as_f64().unwrap();
    assert!((e - (0.5 * 1.515 * fv * fv * 100.0).round_ties_even() / 100.0).abs() < 1e-9);
    assert_eq!(v["status_after_fault"], "lost_control_crashed");
    assert_eq!(v["safety_level"], "disaster");
    // The same assessment of the same log through the library.
    let a = assess_log(&log, &OfflineOptions::default()).unwrap();
    assert_eq!(a.case.fall_vel_mps, fv);
    assert_eq!(a.fall_index, a.exit_index);
}

/// HITL cases that ended by a fall (shared/data/rflysimsafe/README.md §5).
const HITL_FELL: [&str; 9] = [
    "ST002", "ST003", "ST004", "ST005", "ST006", "ST007", "ST008", "ST010", "ST016",
];

#[test]
fn the_sil_fall_rules_on_every_real_truth_folder_agree_with_the_crashed_runs() {
    let Some(d) = dataset() else { return };
    let replay = replay_dataset(
        d,
        &FallRule {
            rule: FallRuleKind::FallAtEnd,
            ..FallRule::default()
        },
    )
    .unwrap();
    assert_eq!(replay.len(), 58);
    for row in &replay {
        let dir = d.join(&row.set).join(&row.case);
        let a = assess_log(&dir, &OfflineOptions::default()).unwrap();
        assert_eq!(
            a.case.is_fall, row.ended_by_fall,
            "{} {}: SIL rules say fall {}, the run ended by a fall {}",
            row.set, row.case, a.case.is_fall, row.ended_by_fall
        );
        if row.set == "HITL" {
            assert_eq!(a.case.is_fall, HITL_FELL.contains(&row.case.as_str()));
        }
    }
}

#[test]
fn the_sil_fall_rules_on_the_hitl_ulogs_agree_except_where_the_estimate_diverged() {
    let Some(d) = dataset() else { return };
    let mut agree = 0;
    let mut differ = Vec::new();
    for i in 1..=29 {
        let id = format!("ST{i:03}");
        let Some(ulog) = rflysat::logs::dataset::ulog_in(&d.join("HITL").join(&id)) else {
            panic!("HITL {id} has no ULog");
        };
        let a = assess_log(&ulog, &OfflineOptions::default()).unwrap();
        if a.case.is_fall == HITL_FELL.contains(&id.as_str()) {
            agree += 1;
        } else {
            differ.push(id);
        }
    }
    eprintln!("HITL ULogs: {agree}/29 agree with the crashed runs; differ: {differ:?}");
    // The ULog positions are PX4's estimate, not truth: under ST027's 30× gyro noise the
    // estimate reports a fast descent near the ground that the truth does not show.
    assert!(agree >= 28, "differ: {differ:?}");
}

#[test]
fn the_shipped_dataset_campaign_reports_credibility_against_the_hitl_runs() {
    let Some(d) = dataset() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let real = std::fs::canonicalize(d.join("HITL")).unwrap();
    // Three cases of the shipped campaign, with the logs given by an absolute pattern.
    let text = std::fs::read_to_string("campaigns/rflysimsafe-dataset.yaml").unwrap();
    let text = text.replace(
        "\"../../shared/data/rflysimsafe/HITL/{id}\"",
        &format!("\"{}/{{id}}\"", real.display()),
    );
    assert!(text.contains(&real.display().to_string()));
    let file = tmp.path().join("ds.yaml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.path().join("out");
    let (code, _, err) = rflysat(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        // Not -q: the credibility summary line is checked.
        "--filter",
        "ST001 | ST003 | ST017",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for c in cases {
        let k = &c["credibility"];
        let id = c["id"].as_str().unwrap();
        assert_eq!(k["status"], "compared", "{id}: {k}");
        assert_eq!(k["real_is_fall"], HITL_FELL.contains(&id), "{id}");
        assert_eq!(k["sim_is_fall"], c["is_fall"]);
        assert_eq!(k["fall_agrees"], true, "{id}: {k}");
        for a in k["axes"].as_array().unwrap() {
            let eta = a["eta"].as_f64().unwrap();
            assert!(eta > 0.0 && eta <= 1.0, "{id} {a}");
        }
        eprintln!("{id}: η overall {}", k["eta_overall"]);
    }
    assert!(
        err.contains("agrees with the real log in 3/3 cases"),
        "{err}"
    );
}
