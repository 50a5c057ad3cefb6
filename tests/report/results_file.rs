//! results.json's own layout (results format 3): one line per case, each distinct fault list
//! written once in `fault_sets` and named by a case's `fault_set`, absent fields read back as
//! none / empty, family case ids rebuilt from their seeds; the plain serde layout reads too,
//! and a `fault_set` outside the table is an error naming the case, never a panic.

use crate::report_fixture;
use rflysat::report;
use rflysat::results::Results;

#[test]
fn results_json_reads_back_as_the_results_it_was_written_from() {
    let mut results = report_fixture::results();
    // What results.json does not hold (format 3: in flights/CASE.json) is left out of the
    // comparison.
    for a in results
        .cases
        .iter_mut()
        .filter_map(|c| c.assessment.as_mut())
    {
        a.events.clear();
        a.plots = None;
        a.hold = None;
    }
    let bytes = report::results_bytes(&results).unwrap();
    let text = String::from_utf8(bytes.clone()).unwrap();
    let back: Results = serde_json::from_str(&text).unwrap();
    assert_eq!(back, results);
    // Writing what was read gives the same bytes.
    assert_eq!(report::results_bytes(&back).unwrap(), bytes);
    // One line per case, each naming its id.
    for c in &results.cases {
        let lines = text
            .lines()
            .filter(|l| l.contains(&format!("\"id\":\"{}\"", c.id)))
            .count();
        assert_eq!(lines, 1, "{}", c.id);
    }
    // Each distinct fault list once.
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let sets = v["fault_sets"].as_array().unwrap();
    let mut distinct: Vec<String> = results
        .cases
        .iter()
        .filter(|c| !c.faults.is_empty())
        .map(|c| serde_json::to_string(&c.faults).unwrap())
        .collect();
    distinct.sort();
    distinct.dedup();
    assert_eq!(sets.len(), distinct.len());
    for (c, line) in results.cases.iter().zip(v["cases"].as_array().unwrap()) {
        assert!(line.get("faults").is_none(), "{line}");
        assert_eq!(
            line.get("fault_set").is_some(),
            !c.faults.is_empty(),
            "{line}"
        );
    }
    // The plain serde layout (faults inline) is read as the same results.
    let plain = serde_json::to_string_pretty(&results).unwrap();
    assert!(!plain.contains("fault_set"));
    assert_eq!(serde_json::from_str::<Results>(&plain).unwrap(), results);
}

#[test]
fn a_fault_set_outside_the_table_is_an_error_naming_the_case() {
    let results = report_fixture::results();
    let text = String::from_utf8(report::results_bytes(&results).unwrap()).unwrap();
    let (i, c) = results
        .cases
        .iter()
        .enumerate()
        .find(|(_, c)| !c.faults.is_empty())
        .expect("a case with faults");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["cases"][i]["fault_set"] = serde_json::json!(99);
    let e = serde_json::from_value::<Results>(v.clone())
        .unwrap_err()
        .to_string();
    assert!(e.contains(&c.id) && e.contains("fault_set 99"), "{e}");
    v["cases"][i]["fault_set"] = serde_json::json!(0);
    v["cases"][i]["faults"] = serde_json::to_value(&c.faults).unwrap();
    let e = serde_json::from_value::<Results>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("both `faults` and `fault_set`"), "{e}");
}

#[test]
fn a_family_of_seed_ids_leaves_them_out_and_gets_them_back() {
    let mut results = report_fixture::results();
    // A family of three seeds as `rflysat run` writes one (bench-1000's first, cut short).
    let mut f: rflysat::results::montecarlo::FamilyResult = serde_json::from_str(
        r#"{"family": "quad-motor2_weak-hover30", "family_hash": "0195e81815285ba3",
        "frame": "rflysim-quadx-default", "faults": ["Motor fault"], "seeds": [1, 2, 3],
        "flights": 3, "errors": 0, "crashes": 0, "crash_rate": 0.0, "confidence": 0.95,
        "crash_rate_interval": {"lo": 0.0, "hi": 0.5615},
        "safety_score": {"n": 3, "min": 0.629, "median": 0.651, "p95": 0.663, "max": 0.664,
        "mean": 0.648, "histogram": {"lo": 0.0, "hi": 1.0, "counts": [0, 0, 0, 0, 0, 0, 3, 0, 0, 0]}},
        "fall_vel_mps": null, "penalty_k": 0.9, "p_crash_measured": 0.0,
        "p_crash_measured_upper": 0.5615, "p_crash_eq5_mean_score": 0.971,
        "mtbf_required_h_measured": [], "mtbf_required_h_measured_upper": [],
        "mtbf_required_h_eq5": []}"#,
    )
    .unwrap();
    f.case_ids = rflysat::results::montecarlo::seed_ids(&f);
    assert_eq!(f.case_ids[2], "quad-motor2_weak-hover30-s3");
    results.monte_carlo = vec![f.clone()];
    let text = String::from_utf8(report::results_bytes(&results).unwrap()).unwrap();
    assert!(!text.contains("\"case_ids\""), "{text}");
    let back: Results = serde_json::from_str(&text).unwrap();
    assert_eq!(back.monte_carlo[0].case_ids, f.case_ids);
    // Other ids are written as they are.
    f.case_ids[0] = "explicit-case".into();
    results.monte_carlo = vec![f.clone()];
    let text = String::from_utf8(report::results_bytes(&results).unwrap()).unwrap();
    assert!(text.contains("\"explicit-case\""));
    let back: Results = serde_json::from_str(&text).unwrap();
    assert_eq!(back.monte_carlo[0].case_ids, f.case_ids);
}
