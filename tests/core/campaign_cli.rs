//! The campaign commands through the real binary: `cases --json` prints the full case list,
//! `schema` prints the JSON Schema of the campaign types.

use rflysat::case::Case;
use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the rflysat binary runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cases_json_is_the_full_case_list_and_reads_back_as_cases() {
    let (code, stdout, stderr) = run(&["cases", "campaigns/paper-rt.yaml", "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let cases: Vec<Case> = serde_json::from_str(&stdout).expect("a JSON list of cases");
    assert_eq!(cases.len(), 4);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/paper-rt.yaml");
    let mut direct = rflysat::campaign::load(&path).expect("the shipped campaign loads");
    // Which FMEA ratings the campaign (not the catalog) set is report provenance (the FMEA
    // row's o_source/d_source), not part of a case's JSON.
    for c in &mut direct.cases {
        for f in &mut c.faults {
            f.fmea.occurrence_from_campaign = false;
            f.fmea.detection_from_campaign = false;
        }
    }
    assert_eq!(cases, direct.cases);
    let (_, again, _) = run(&["cases", "campaigns/paper-rt.yaml", "--json"]);
    assert_eq!(stdout, again, "same input, byte-identical output");
}

#[test]
fn schema_describes_the_campaign_file() {
    let (code, stdout, _) = run(&["schema"]);
    assert_eq!(code, Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    assert_eq!(v["title"], "CampaignFile");
    for key in [
        "faults",
        "sequences",
        "matrix",
        "cases",
        "population",
        "gates",
        "rigs",
    ] {
        assert!(v["properties"].get(key).is_some(), "schema lacks `{key}`");
    }
    assert_eq!(v["required"], serde_json::json!(["name", "id"]));
}

#[test]
fn faults_show_accepts_decimal_and_hex_and_list_names_every_id() {
    let (code, hex, _) = run(&["faults", "show", "1E298", "--json"]);
    assert_eq!(code, Some(0));
    let (_, dec, _) = run(&["faults", "show", "123544", "--json"]);
    let (_, pre, _) = run(&["faults", "show", "0x1e298", "--json"]);
    assert_eq!(hex, dec);
    assert_eq!(hex, pre);
    let e: serde_json::Value = serde_json::from_str(&hex).unwrap();
    assert_eq!(e["kind"], "accel_noise");
    let (code, list, _) = run(&["faults", "list", "--catalog", "rflysim-2022-code", "--json"]);
    assert_eq!(code, Some(0));
    let c: serde_json::Value = serde_json::from_str(&list).unwrap();
    assert_eq!(c["name"], "rflysim-2022-code");
    assert_eq!(c["entries"].as_array().map(Vec::len), Some(19));
    let (code, _, err) = run(&["faults", "show", "999999"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("unknown fault ID 999999"), "{err}");
    let (code, _, err) = run(&["faults", "list", "--catalog", "nope"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no catalog `nope`"), "{err}");
}
