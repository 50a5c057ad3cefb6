//! `rflysat assess OUT/flights/CASE.ulg` on rflysat's own per-case ULog: the log records its
//! case, catalog, fault IDs and mass, so the assessment takes k from the catalog entries of the
//! faults it records (or, with `--campaign`, from the case itself, overrides included) and the
//! fall energy from the vehicle's mass — the k, score, level and P_crash of results.json.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// Motor 2 at 55 %: the vehicle falls about 1.6 s after the injection. `weak` keeps the
/// catalog's k (0.9, not the default 0.6); `weak_k` overrides it in the campaign.
const CAMPAIGN: &str = "\
name: own ULog k
id: ownk
defaults: {max_time_s: 30}
frames: [rflysim-classic-f450]
faults:
  weak: {id: 123450, params: [1, 0.55]}
  weak_k: {id: 123450, params: [1, 0.55], penalty_k: 0.75}
sequences:
  hover: [arm, {takeoff: {alt_m: 5}}, {wait: {s: 4}}, inject, {wait: {s: 10}}, land]
matrix:
  faults: [weak, weak_k]
  sequences: [hover]
gates: {no_fall: true}
";

fn rflysat(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the rflysat binary runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn case<'a>(r: &'a Value, id: &str) -> &'a Value {
    r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no case {id} in results.json"))
}

/// `assess LOG [extra…] --json`, parsed.
fn assess_json(dir: &Path, log: &str, extra: &[&str]) -> Value {
    let mut args = vec!["assess", log, "--json"];
    args.extend_from_slice(extra);
    let (code, out, err) = rflysat(dir, &args);
    assert_eq!(code, Some(0), "assess {log}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("assess --json: {e}: {out}"))
}

fn assert_same_verdict_numbers(sil: &Value, log: &Value, what: &str) {
    for key in [
        "penalty_k",
        "safety_score",
        "safety_level",
        "is_fall",
        "fall_energy_j",
    ] {
        assert_eq!(log[key], sil[key], "{what}: {key} (log vs results.json)");
    }
    let (a, b) = (
        log["p_crash"].as_f64().unwrap(),
        sil["p_crash"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-12, "{what}: p_crash {a} vs {b}");
}

#[test]
fn assess_of_a_flown_case_ulog_takes_k_from_its_recorded_faults() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("c.yaml"), CAMPAIGN).unwrap();
    let (code, _, err) = rflysat(dir, &["run", "c.yaml", "--out", "out", "--quiet"]);
    assert_eq!(code, Some(1), "both cases fall: {err}");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/results.json")).unwrap())
            .unwrap();

    // The catalog's k (0.9), found from the log alone.
    let id = "rflysim-classic-f450-weak-hover-s1";
    let sil = case(&r, id);
    assert_eq!(sil["penalty_k"], 0.9, "{sil}");
    assert_eq!(sil["is_fall"], true, "{sil}");
    let log = format!("out/flights/{id}.ulg");
    assert_same_verdict_numbers(sil, &assess_json(dir, &log, &[]), id);
    let (code, text, err) = rflysat(dir, &["assess", &log]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        text.contains(
            "penalty k 0.9 from catalog rflysim-default, fault 123450 Motor fault recorded in the log"
        ),
        "{text}"
    );
    assert!(
        text.contains(&format!("case           {id} (recorded in the log)")),
        "{text}"
    );
    assert!(
        text.contains("(mass 1.515 kg, recorded in the log)"),
        "{text}"
    );

    // The campaign overrides k: with --campaign the case's own k, as results.json has it;
    // without, the catalog entry's (said so).
    let id = "rflysim-classic-f450-weak_k-hover-s1";
    let sil = case(&r, id);
    assert_eq!(sil["penalty_k"], 0.75, "{sil}");
    let log = format!("out/flights/{id}.ulg");
    assert_same_verdict_numbers(sil, &assess_json(dir, &log, &["--campaign", "c.yaml"]), id);
    let (_, text, _) = rflysat(dir, &["assess", &log, "--campaign", "c.yaml"]);
    assert!(
        text.contains(&format!(
            "penalty k 0.75 from the campaign's case {id} (the case the log records)"
        )),
        "{text}"
    );
    assert_eq!(assess_json(dir, &log, &[])["penalty_k"], 0.9);
}
