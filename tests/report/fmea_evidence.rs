//! FMEA and effect evidence from the flight: O and D say `campaign` when the campaign set
//! them, components have one spelling (Motor, IMU, GPS…) whoever names them, a visible effect
//! is never S = 1 "no visible effect" (nor is a link lost for good), and the motor evidence is
//! sampled while the fault acts in flight, not after the vehicle landed and disarmed.

use crate::report_fixture::case;
use serde_json::Value;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

const CAMPAIGN: &str = "\
name: FMEA evidence
id: fmea-evidence
defaults: {mode: sil, catalog: rflysim-default, seed: 2, max_time_s: 30}
frames: [rflysim-quadx-default]
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [0.7, 1, 1, 1]}, onset: {at_s: 3}, fmea: {occurrence: 2, detection: 3}}
  weak_id: {id: 123450, params: [0.7], onset: {at_s: 3}}
  noise: {kind: accel_noise, with: {gain: 3}, onset: {at_s: 3}}
  gps: {kind: gps_noise, with: {gain: 3}, onset: {at_s: 3}, fmea: {component: gps}}
  cut: {kind: link_loss, onset: {at_s: 3}}
sequences:
  hover: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 6}}]
  hover_land: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 6}}, land, {wait_until: {condition: landed, timeout_s: 15}}, disarm, {wait: {s: 1}}]
cases:
  - {id: CAMPAIGN_OD, frame: rflysim-quadx-default, faults: [weak], sequence: hover_land}
  - {id: CATALOG_OD, frame: rflysim-quadx-default, faults: [weak_id], sequence: hover}
  - {id: NOISE, frame: rflysim-quadx-default, faults: [noise], sequence: hover}
  - {id: GPS, frame: rflysim-quadx-default, faults: [gps], sequence: hover}
  - {id: LINK, frame: rflysim-quadx-default, faults: [cut], sequence: hover_land}
gates: {no_fall: true}
";

fn results() -> Value {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("c.yaml"), CAMPAIGN).unwrap();
    let o = Command::new(BIN)
        .args(["run", "c.yaml", "--out", "out", "--quiet"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let text = std::fs::read_to_string(tmp.path().join("out/results.json"))
        .unwrap_or_else(|e| panic!("no results ({e}): {err}"));
    let mut r: Value = serde_json::from_str(&text).unwrap();
    // Since results format 3 a case's event log and its effect checks' evidence are in
    // OUT/flights/CASE.json: read them back into the case for the checks below.
    for c in r["cases"].as_array_mut().unwrap() {
        let id = c["id"].as_str().unwrap().to_string();
        let d = std::fs::read_to_string(tmp.path().join(format!("out/flights/{id}.json")))
            .unwrap_or_else(|e| panic!("no flights/{id}.json ({e})"));
        let d: Value = serde_json::from_str(&d).unwrap();
        c["events"] = d["events"].clone();
        c["effect_checks"] = d["effect_checks"].clone();
    }
    r
}

#[test]
fn fmea_rows_and_effect_evidence_come_from_the_flight_and_the_campaign() {
    let r = results();

    // O and D the campaign set are `campaign`; the catalog's are `catalog`.
    let f = &case(&r, "CAMPAIGN_OD")["fmea"];
    assert_eq!(
        (f["o"].as_u64(), f["d"].as_u64()),
        (Some(2), Some(3)),
        "{f}"
    );
    assert_eq!(f["o_source"], "campaign", "{f}");
    assert_eq!(f["d_source"], "campaign", "{f}");
    let f = &case(&r, "CATALOG_OD")["fmea"];
    assert_eq!(f["o_source"], "catalog", "{f}");
    assert_eq!(f["d_source"], "catalog", "{f}");

    // One spelling for components, from the catalog, a kind or the campaign's own name.
    for (id, component) in [
        ("CAMPAIGN_OD", "Motor"),
        ("CATALOG_OD", "Motor"),
        ("NOISE", "IMU"),
        ("GPS", "GPS"),
        ("LINK", "Link"),
    ] {
        assert_eq!(case(&r, id)["fmea"]["component"], component, "{id}");
    }

    // A visible effect is never S = 1.
    for c in r["cases"].as_array().unwrap() {
        if c["fault_effective"] == true {
            let s = c["fmea"]["s"].as_u64().unwrap();
            assert!(
                s >= 2,
                "{}: effective fault rated S {s}: {}",
                c["id"],
                c["fmea"]
            );
            assert_ne!(c["fmea"]["effect"], "no visible effect; mission continued");
        }
    }
    // A link lost for good, with no failsafe, strands the vehicle: the mission is lost (S 3).
    let link = case(&r, "LINK");
    assert!(link["fmea"]["s"].as_u64().unwrap() >= 3, "{}", link["fmea"]);
    assert!(
        link["fmea"]["effect"]
            .as_str()
            .unwrap()
            .contains("mission not completed"),
        "{}",
        link["fmea"]
    );

    // The weak motor's evidence is from the flight: the case landed and disarmed at the end,
    // but the speeds reported are those where the fault acted, not 0 rad/s.
    let c = case(&r, "CAMPAIGN_OD");
    let e = c["effect_checks"][0]["evidence"].as_str().unwrap();
    assert!(c["effect_checks"][0]["effective"] == true, "{e}");
    assert!(e.contains("at the largest deviation"), "{e}");
    assert!(!e.contains("motor 1: 0.0 rad/s"), "{e}");
    let events: Vec<&str> = c["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["event"].as_str().unwrap())
        .collect();
    assert!(
        events.contains(&"disarmed"),
        "the case does end disarmed: {events:?}"
    );
}
