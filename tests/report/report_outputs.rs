//! The reporters on a synthetic `Results`: snapshots of every text output, determinism, the
//! JUnit round trip, FMEA rows against the paper's rating rules, HTML escaping, the CLI.

use crate::report_fixture;

use quick_junit::{NonSuccessKind, Report, TestCaseStatus};
use rflysat::report::fmea::FmeaTable;
use rflysat::report::{self, ReportOptions};
use rflysat::results::fmea::Scale;

fn rendered(opts: &ReportOptions) -> Vec<(&'static str, String)> {
    let results = report_fixture::results();
    let bytes = report::results_bytes(&results).unwrap();
    report::render_all(&results, &bytes, opts)
        .unwrap()
        .files
        .into_iter()
        .map(|(n, b)| (n, String::from_utf8(b).unwrap()))
        .collect()
}

fn file(name: &str) -> String {
    rendered(&ReportOptions::default())
        .into_iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| s)
        .unwrap()
}

#[test]
fn junit_snapshot() {
    insta::assert_snapshot!("junit.xml", file("junit.xml"));
}

#[test]
fn fmea_csv_snapshot() {
    insta::assert_snapshot!("fmea.csv", file("fmea.csv"));
}

#[test]
fn fmea_md_snapshot() {
    insta::assert_snapshot!("fmea.md", file("fmea.md"));
}

#[test]
fn fmea_aiag_vda_csv_snapshot() {
    let files = rendered(&ReportOptions {
        fmea_scale: Scale::AiagVda,
        ..ReportOptions::default()
    });
    let csv = files.iter().find(|(n, _)| *n == "fmea.csv").unwrap();
    insta::assert_snapshot!("fmea-aiag-vda.csv", csv.1);
}

#[test]
fn certification_snapshot() {
    insta::assert_snapshot!("certification.md", file("certification.md"));
}

#[test]
fn the_same_results_give_byte_identical_reports() {
    let a = rendered(&ReportOptions::default());
    let b = rendered(&ReportOptions::default());
    assert_eq!(a, b);
}

#[test]
fn write_all_writes_every_report_and_hashes_the_results_file_on_disk() {
    let dir = tempfile::tempdir().unwrap();
    let results = report_fixture::results();
    let bytes = report::results_bytes(&results).unwrap();
    std::fs::write(dir.path().join("results.json"), &bytes).unwrap();
    let paths = report::write_all(&results, dir.path()).unwrap();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "junit.xml",
            "fmea.csv",
            "fmea.md",
            "certification.md",
            "report.html"
        ]
    );
    let cert = std::fs::read_to_string(dir.path().join("certification.md")).unwrap();
    let sha = report::sha256_hex(&bytes);
    assert!(
        cert.contains(&format!("synthetic-rt-{}", &sha[..12])),
        "{cert}"
    );
}

#[test]
fn junit_parses_back_with_one_suite_per_frame_and_the_right_statuses() {
    let xml = file("junit.xml");
    let report = Report::deserialize_from_str(&xml).unwrap();
    let suites: Vec<&str> = report.test_suites.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        suites,
        [
            "synthetic-rt.fs-x200",
            "synthetic-rt.fs-x450",
            "synthetic-rt.campaign"
        ]
    );
    // Six cases, and the selected case that was not run: a failing `run:not_run` test case.
    assert_eq!(report.tests, 7);
    assert_eq!(report.failures, 3);
    assert_eq!(report.errors, 2);
    let case = |id: &str| {
        report
            .test_suites
            .iter()
            .flat_map(|s| &s.test_cases)
            .find(|c| c.name.as_str() == id)
            .unwrap()
    };
    let rt2 = case("RT002");
    assert_eq!(
        rt2.classname.as_ref().unwrap().as_str(),
        "synthetic-rt.fs-x200"
    );
    match &rt2.status {
        TestCaseStatus::NonSuccess {
            kind: NonSuccessKind::Failure,
            message,
            description,
            ..
        } => {
            assert_eq!(
                message.as_ref().unwrap().as_str(),
                "min_safety_score: safety score 0.097 < 0.2"
            );
            let text = description.as_ref().unwrap().as_str();
            assert_eq!(text.lines().count(), 4, "{text}");
            assert!(text.contains("no_fall: the vehicle fell 5.00 s"));
        }
        other => panic!("RT002 should fail, got {other:?}"),
    }
    let prop = |c: &quick_junit::TestCase, k: &str| {
        c.properties
            .iter()
            .find(|p| p.name.as_str() == k)
            .map(|p| p.value.as_str().to_string())
    };
    assert_eq!(prop(rt2, "seed").as_deref(), Some("12"));
    assert_eq!(prop(rt2, "fault.0.hex").as_deref(), Some("1E297"));
    assert_eq!(prop(rt2, "fault.0.kind").as_deref(), Some("accel_bias"));
    assert_eq!(prop(rt2, "is_fall").as_deref(), Some("true"));
    assert_eq!(prop(rt2, "p_crash").as_deref(), Some("0.9518"));
    let out = rt2.system_out.as_ref().unwrap().as_str();
    assert!(
        out.contains("22.000 fall descent below 1.2 m at 3.6 m/s"),
        "{out}"
    );
    assert!(matches!(
        case("RT004").status,
        TestCaseStatus::NonSuccess {
            kind: NonSuccessKind::Error,
            ..
        }
    ));
    assert!(matches!(
        case("RT001").status,
        TestCaseStatus::Success { .. }
    ));
}

/// Table III of the paper, written out from `shared/spec/safety-math.md` §3 (rows O 1..5,
/// columns S 1..5), independently of the implementation.
const TABLE_III: [&str; 5] = ["GGGYY", "GGYYR", "GYYRR", "YYRRR", "YYRRR"];

/// Table IV as the spec reads it, one predicate per row.
fn table_iv(s: u8, o: u8, d: u8) -> &'static str {
    match s {
        1 => "L",
        2 if o == 5 && d >= 4 => "M",
        2 => "L",
        3 if o == 5 && d >= 4 => "H",
        3 if o == 5 || o == 4 => "M",
        3 if o == 3 && d >= 3 => "M",
        3 => "L",
        4 if o >= 4 => "H",
        4 if o == 3 && d >= 3 => "H",
        4 if o == 3 => "M",
        4 if o == 2 && d >= 4 => "M",
        4 => "L",
        5 if o >= 3 => "H",
        5 if o == 2 && d >= 3 => "H",
        5 if o == 2 => "M",
        _ => "L",
    }
}

#[test]
fn fmea_rows_follow_the_paper_rating_rules() {
    let results = report_fixture::results();
    let table = FmeaTable::from_results(&results, Scale::Paper);
    assert!(!table.rows.is_empty());
    for r in &table.rows {
        let rl = TABLE_III[usize::from(r.o - 1)].as_bytes()[usize::from(r.s - 1)] as char;
        assert_eq!(r.risk_level, rl.to_string(), "RL of {r:?}");
        assert_eq!(r.action_priority, table_iv(r.s, r.o, r.d), "AP of {r:?}");
        assert_eq!(r.rpn, u32::from(r.o) * u32::from(r.s) * u32::from(r.d));
    }
    // RT002 and RT003 share IMU / Large bias: one row, the worst ratings, both cases.
    let bias = table
        .rows
        .iter()
        .find(|r| r.failure_mode == "Large bias")
        .unwrap();
    assert_eq!(bias.cases, ["RT002", "RT003"]);
    assert_eq!((bias.o, bias.s, bias.d), (4, 5, 5));
    assert_eq!(bias.effects.len(), 2);
    // Sorted: AP H first, then by RPN.
    let order: Vec<(&str, u32)> = table
        .rows
        .iter()
        .map(|r| (r.action_priority.as_str(), r.rpn))
        .collect();
    assert_eq!(order, [("H", 100), ("M", 12), ("L", 40)]);
    // The errored and rig-error cases have no row and are named.
    assert_eq!(table.unassessed_cases, ["RT004", "RT005"]);
}

#[test]
fn severity_follows_the_outcome_the_simulation_showed() {
    // crash 5, failsafe 4, shakes 2, stable 1 (the fixture's S ratings per status).
    let results = report_fixture::results();
    for c in &results.cases {
        let Some(a) = &c.assessment else { continue };
        let expected = match a.status_after_fault.as_deref() {
            Some("lost_control_crashed") => 5,
            Some("failsafe_landing") => 4,
            Some("drifts_off_track") => 3,
            Some("shakes") => 2,
            _ => 1,
        };
        assert_eq!(a.fmea.s, expected, "{}", c.id);
    }
}

#[test]
fn html_escapes_text_and_embeds_plots_for_the_cases_that_carry_them() {
    let mut results = report_fixture::results();
    results.cases[0].id = "RT<script>alert(1)</script>".into();
    let bytes = report::results_bytes(&results).unwrap();
    let files = report::render_all(&results, &bytes, &ReportOptions::default()).unwrap();
    let html = String::from_utf8(files.files.last().unwrap().1.clone()).unwrap();
    assert!(!html.contains("<script>"));
    assert!(html.contains("RT&lt;script&gt;"));
    assert!(html.contains("Synthetic RT campaign &lt;&amp;&gt;"));
    // Three cases carry plots: 5 charts each (altitude, velocity, attitude, rotors, profust).
    assert_eq!(html.matches("<svg class=\"chart\"").count(), 15);
    assert!(html.contains("injection 17.0 s"));
    assert!(
        !html.contains("http://")
            || html.matches("http://").count()
                == html.matches("http://www.w3.org/2000/svg").count()
    );
    // The all-fields table has one cell per column on every row.
    let table = html.split("id=\"case-table\"").nth(1).unwrap();
    let table = table.split("</table>").next().unwrap();
    let header_cells = table
        .split("</thead>")
        .next()
        .unwrap()
        .matches("<th>")
        .count();
    assert_eq!(header_cells, rflysat::report::html::CASE_COLUMNS.len());
    for row in table.split("<tr id=").skip(1) {
        assert_eq!(row.matches("<td>").count(), header_cells, "{row}");
    }
}

#[test]
fn the_report_command_regenerates_everything_from_results_alone() {
    let dir = tempfile::tempdir().unwrap();
    let results = report_fixture::results();
    let path = dir.path().join("results.json");
    std::fs::write(&path, report::results_bytes(&results).unwrap()).unwrap();
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_rflysat"))
            .arg("report")
            .arg(&path)
            .args(extra)
            .output()
            .unwrap()
    };
    // `report` exits with the gate's code, as `rflysat gate` does: the fixture keeps a rig
    // error (3), after writing every report.
    let out = run(&[]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let first = std::fs::read(dir.path().join("report.html")).unwrap();
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(
        first,
        std::fs::read(dir.path().join("report.html")).unwrap()
    );
    let alt = dir.path().join("aiag");
    let out = run(&["--out", alt.to_str().unwrap(), "--fmea-scale", "aiag-vda"]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(alt.join("fmea.csv")).unwrap();
    assert!(
        csv.lines().skip(1).all(|l| l.contains(",aiag-vda,")),
        "{csv}"
    );
}

#[test]
fn a_malformed_results_file_is_reported_with_its_position_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.json");
    std::fs::write(&path, "{\n  \"campaign\": 3\n}\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .arg("report")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("results.json:2:"), "{err}");
    assert!(!dir.path().join("report.html").exists());
}

#[test]
fn reports_from_the_digest_of_the_results_just_written_equal_those_from_the_file() {
    // `rflysat run` reports from the digest `write_to_dir` returns, reading the cases back a
    // pass at a time from the file: the reports must be those `write_all` makes from the
    // same results read whole.
    let results = report_fixture::results();
    let a = tempfile::tempdir().unwrap();
    let digest = results.write_to_dir(a.path()).unwrap();
    let on_disk = std::fs::read(a.path().join("results.json")).unwrap();
    assert_eq!(digest.sha256, report::sha256_hex(&on_disk));
    assert_eq!(digest.bytes, on_disk.len());
    let b = tempfile::tempdir().unwrap();
    std::fs::write(b.path().join("results.json"), &on_disk).unwrap();
    let streamed = std::sync::Arc::new(
        rflysat::results::stream::ResultsStream::open(&a.path().join("results.json")).unwrap(),
    );
    assert!(streamed.streams(), "the written file is read line by line");
    let from_digest = report::write_all_digested(&streamed, &digest, a.path()).unwrap();
    // What the file holds (event logs and plots live in the per-case files, not in it).
    let read_back: rflysat::results::Results = serde_json::from_slice(&on_disk).unwrap();
    report::write_all(&read_back, b.path()).unwrap();
    assert_eq!(from_digest.len(), 5);
    for p in &from_digest {
        let name = p.file_name().unwrap();
        assert_eq!(
            std::fs::read(p).unwrap(),
            std::fs::read(b.path().join(name)).unwrap(),
            "{name:?} differs"
        );
    }
}
