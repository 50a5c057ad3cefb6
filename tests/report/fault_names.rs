//! Faults appear in every report under the name the campaign gave them (their key under
//! `faults:`), followed by what they are: two motor faults of one kind are told apart as the
//! user wrote them, not shown twice as `motor_efficiency`.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

const CAMPAIGN: &str = "\
name: Fault names
id: names
defaults: {mode: sil, catalog: rflysim-default, seed: 1}
frames: [rflysim-quadx-default]
faults:
  m1_weak: {kind: motor_efficiency, with: {efficiency: [0.6, 1, 1, 1]}, onset: {at_s: 4}}
  m2_weak: {kind: motor_efficiency, with: {efficiency: [1, 0.6, 1, 1]}, onset: {at_s: 4}}
  acc_noise: {id: 1E298, params: [2], onset: {at_s: 4}}
sequences:
  hover: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 5}}, land]
population: [{name: rural, people_per_m2: 0.0001}]
cases:
  - {id: M1, frame: rflysim-quadx-default, faults: [m1_weak], sequence: hover, max_time_s: 20}
  - {id: M2, frame: rflysim-quadx-default, faults: [m2_weak], sequence: hover, max_time_s: 20}
  - {id: ACC, frame: rflysim-quadx-default, faults: [acc_noise], sequence: hover, max_time_s: 20}
gates: {no_fall: true}
";

fn run(dir: &Path) -> String {
    std::fs::write(dir.join("c.yaml"), CAMPAIGN).unwrap();
    let o = Command::new(BIN)
        .args(["run", "c.yaml", "--out", "out", "--quiet"])
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(dir.join("out/results.json").exists(), "no results: {err}");
    err
}

fn read(dir: &Path, f: &str) -> String {
    std::fs::read_to_string(dir.join("out").join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))
}

#[test]
fn reports_name_each_fault_as_the_campaign_does() {
    let tmp = tempfile::tempdir().unwrap();
    let err = run(tmp.path());
    // Through the library's reader: results.json (format 3) names each case's fault list by
    // `fault_set`; serde's plain layout has it inline.
    let r: rflysat::results::Results =
        serde_json::from_str(&read(tmp.path(), "results.json")).unwrap();
    let r = serde_json::to_value(&r).unwrap();
    let keys: Vec<(&str, &str)> = r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let f = &c["faults"][0];
            (f["key"].as_str().unwrap(), f["name"].as_str().unwrap())
        })
        .collect();
    assert_eq!(keys[0], ("m1_weak", "motor_efficiency"), "{err}");
    assert_eq!(keys[1], ("m2_weak", "motor_efficiency"));
    assert_eq!(keys[2].0, "acc_noise");

    let html = read(tmp.path(), "report.html");
    let cert = read(tmp.path(), "certification.md");
    for shown in ["m1_weak (motor_efficiency)", "m2_weak (motor_efficiency)"] {
        assert!(html.contains(shown), "report.html lacks {shown}");
        assert!(cert.contains(shown), "certification.md lacks {shown}");
    }
    let acc = format!("acc_noise ({}, 1E298)", keys[2].1);
    assert!(html.contains(&acc), "report.html lacks {acc}");
    assert!(cert.contains(&acc), "certification.md lacks {acc}");

    let junit = read(tmp.path(), "junit.xml");
    assert!(
        junit.contains(r#"name="fault.0.key" value="m2_weak""#),
        "junit.xml lacks the fault key"
    );
}
