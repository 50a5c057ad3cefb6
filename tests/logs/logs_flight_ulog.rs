//! `rflysat run` writes one ULog per flown case (`OUT/flights/CASE.ulg`): pyulog (PX4's own
//! reader, installed by `.ci/run`) reads it and sees the flight's trace, `rflysat assess` on
//! it gives the flight's outcome, the bytes depend only on the input, and `--no-ulog` writes
//! none. The pyulog checks skip (with a message) when python3 or pyulog is missing.

use crate::logs_common::pyulog_fields::pyulog_script;
use crate::logs_common::rflysat;
use serde_json::Value;
use std::path::{Path, PathBuf};

const CAMPAIGN: &str = "campaigns/paper-rt.yaml";
/// An IMU fault the vehicle survives and a motor stop it does not.
const FILTER: &str = "id(RT001) | id(RT004)";

fn run(out: &Path, extra: &[&str]) {
    let out_s = out.to_str().unwrap();
    let mut args = vec!["run", CAMPAIGN, "--out", out_s, "-q", "--filter", FILTER];
    args.extend_from_slice(extra);
    let (code, _, err) = rflysat(&args);
    // RT004 breaks the campaign's no_fall gate: exit 1, everything written.
    assert_eq!(code, 1, "{err}");
}

fn case<'a>(results: &'a Value, id: &str) -> &'a Value {
    results["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap()
}

fn results(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap()
}

/// pyulog's view of a ULog, or `None` after saying why the test skips.
fn pyulog(path: &Path) -> Option<Value> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/flight_ulog_pyulog.py");
    let stdout = pyulog_script(script, path, &[])?;
    Some(serde_json::from_str(&stdout).unwrap())
}

/// The trace of `id` as `rflysat fly --trace` writes it: header and rows. `fly` exits like
/// `run`: 0 for a passing case, 1 for one that breaks a gate (RT004 falls).
fn trace(dir: &Path, id: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let csv: PathBuf = dir.join(format!("{id}.csv"));
    let (code, _, err) = rflysat(&[
        "fly",
        CAMPAIGN,
        "--case",
        id,
        "--trace",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, if id == "RT004" { 1 } else { 0 }, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn pyulog_reads_each_flights_ulog_with_the_traces_topics_times_and_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run(&out, &[]);
    let res = results(&out);
    let flights = out.join("flights");
    let mut names: Vec<String> = std::fs::read_dir(&flights)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ulg"))
        .collect();
    names.sort();
    assert_eq!(names, ["RT001.ulg", "RT004.ulg"], "one ULog per flown case");
    for id in ["RT001", "RT004"] {
        let Some(log) = pyulog(&flights.join(format!("{id}.ulg"))) else {
            return;
        };
        assert_eq!(log["info"]["sys_name"], "rflysat");
        assert_eq!(log["info"]["rflysat_case"], id);
        assert_eq!(log["info"]["rflysat_recording_hz"], "125.0");
        assert_eq!(log["dropouts"], 0);
        let topics = &log["topics"];
        for t in [
            "vehicle_local_position",
            "vehicle_local_position_groundtruth",
            "vehicle_attitude",
            "vehicle_angular_velocity",
            "sensor_combined",
            "actuator_outputs",
            "battery_status",
            "vehicle_status",
            "vehicle_command",
            "rflysat_fault",
            "rflysat_assessment",
        ] {
            assert!(topics.get(t).is_some(), "{id}: topic {t} missing");
            assert!(
                log["ulog2csv_files"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|f| f.as_str().unwrap().contains(t)),
                "{id}: ulog2csv wrote no CSV for {t}"
            );
        }
        assert_eq!(log["ulog2csv_exit"], 0);

        // Truth position: one record per trace row, same times and values.
        let (header, rows) = trace(dir.path(), id);
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let gt = &topics["vehicle_local_position_groundtruth"];
        let ts: Vec<u64> = gt["timestamp"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_u64().unwrap())
            .collect();
        assert_eq!(ts.len(), rows.len(), "{id}: one record per trace row");
        let (x, z, vz) = (
            floats(&gt["fields"]["x"]),
            floats(&gt["fields"]["z"]),
            floats(&gt["fields"]["vz"]),
        );
        for (i, r) in rows.iter().enumerate() {
            assert!(
                (ts[i] as f64 / 1e6 - r[col("t_s")]).abs() < 1e-4,
                "{id} row {i}"
            );
            for (got, want) in [(x[i], r[col("x_m")]), (z[i], r[col("z_m")])] {
                assert!(
                    (got - want).abs() < 1e-4 + 1e-6 * want.abs(),
                    "{id} row {i}"
                );
            }
            assert!((vz[i] - r[col("vz_mps")]).abs() < 1e-4, "{id} row {i}");
        }
        assert!(ts.windows(2).all(|w| w[0] < w[1]), "times increase");

        // Motors: four outputs, the trace's commands.
        let ao = &topics["actuator_outputs"];
        assert!(floats(&ao["fields"]["noutputs"]).iter().all(|n| *n == 4.0));
        let t0 = ao["timestamp"][100].as_u64().unwrap() as f64 / 1e6;
        let row = rows
            .iter()
            .find(|r| (r[col("t_s")] - t0).abs() < 1e-4)
            .unwrap();
        assert!((floats(&ao["fields"]["output[0]"])[100] - row[col("u1")]).abs() < 1e-4);

        // The injection: one `rflysat_fault` record at the case's injection time, and a
        // logged warning saying which fault.
        let inj = case(&res, id)["injection_time_s"].as_f64().unwrap();
        let f = &topics["rflysat_fault"];
        assert_eq!(floats(&f["fields"]["active"]), [1.0]);
        assert_eq!(floats(&f["fields"]["fault_mask"]), [1.0]);
        let tf = f["timestamp"][0].as_u64().unwrap() as f64 / 1e6;
        assert!((tf - inj).abs() < 1e-6, "{id}: injection {tf} vs {inj}");
        let msgs = log["messages"].as_array().unwrap();
        assert!(msgs.iter().any(|m| m[1] == "WARNING"
            && m[2].as_str().unwrap().contains("fault_injected")
            && (m[0].as_f64().unwrap() / 1e6 - inj).abs() < 1e-6));

        // Arming: vehicle_command 400 and vehicle_status armed.
        let st = &topics["vehicle_status"];
        assert!(floats(&st["fields"]["arming_state"]).contains(&2.0));
        assert_eq!(
            floats(&topics["vehicle_command"]["fields"]["command"])[0],
            400.0
        );
    }
}

#[test]
fn assessing_a_flights_ulog_gives_the_flights_outcome() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run(&out, &[]);
    let res = results(&out);
    for id in ["RT001", "RT004"] {
        let a = assess_json(&out.join("flights").join(format!("{id}.ulg")), CAMPAIGN);
        let c = case(&res, id);
        assert_eq!(a["injection_source"], "marker");
        assert!(
            (a["injection_t_s"].as_f64().unwrap() - c["injection_time_s"].as_f64().unwrap()).abs()
                < 1e-6
        );
        assert_same_assessment(&a, c, id);
    }
    // The two cases differ, so the comparison above can fail.
    assert_ne!(
        case(&res, "RT001")["is_fall"],
        case(&res, "RT004")["is_fall"]
    );
    // The log keeps only the columns its campaign's indicators read (velocity and body rates
    // here): indicators against the mission's path (twin-matrix's defaults) are scored on the
    // log's samples instead, and the JSON says so.
    let a = assess_json(&out.join("flights/RT001.ulg"), "campaigns/twin-matrix.yaml");
    assert_eq!(a["rows_source"], "samples");
    assert_eq!(a["rate_hz"], 100.0, "one row per truth sample");
}

/// `rflysat assess ULG --campaign CAMPAIGN --json`, which must succeed, parsed.
fn assess_json(ulg: &Path, campaign: &str) -> Value {
    let (code, stdout, err) = rflysat(&[
        "assess",
        ulg.to_str().unwrap(),
        "--campaign",
        campaign,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&stdout).unwrap()
}

/// `assess --json` of a flight's ULog against the flight's own case in results.json: every
/// number of the verdict exactly, not approximately (the log keeps the very rows the flight
/// was scored on, `rflysat_assessment`, at the recording rate).
fn assert_same_assessment(a: &Value, c: &Value, id: &str) {
    assert_eq!(a["rows_source"], "recorded", "{id}");
    assert_eq!(a["rate_hz"], 125.0, "{id}: the outcome's recording rate");
    for field in [
        "is_fall",
        "fall_rule",
        "status_after_fault",
        "safety_score",
        "safety_level",
        "indicator_scores",
        "crash_score",
        "fall_energy_j",
        "p_crash",
        "penalty_k",
    ] {
        assert_eq!(a[field], c[field], "{id}: {field}");
    }
}

/// The data set's cases as the campaign flies them: a hover that keeps flying, a fall, the
/// moving mission (indicators against the commanded path) and accelerometer noise. Scored from
/// the truth topics at the trace rate, these gave other scores (ST001 0.944 against 0.941,
/// ST014 0.872 against 0.864) and fall energies (ST006 129.99 J against 129.6 J).
#[test]
fn assessing_data_set_flights_ulogs_gives_their_scores_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let ids = ["ST001", "ST006", "ST014", "ST024"];
    let filter = ids.map(|i| format!("id({i})")).join(" | ");
    let out_s = out.to_str().unwrap();
    let campaign = "campaigns/rflysimsafe-dataset.yaml";
    let (code, _, err) = rflysat(&["run", campaign, "--out", out_s, "-q", "--filter", &filter]);
    assert!(code == 0 || code == 1, "{err}");
    let res = results(&out);
    for id in ids {
        let a = assess_json(&out.join("flights").join(format!("{id}.ulg")), campaign);
        assert_same_assessment(&a, case(&res, id), id);
    }
    // A fall and flights that keep flying: the comparison covers both branches of profust.
    assert_eq!(case(&res, "ST006")["is_fall"], true);
    assert_eq!(case(&res, "ST014")["is_fall"], false);
}

#[test]
fn ulogs_are_byte_identical_per_input_and_no_ulog_writes_none() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, none) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("none"),
    );
    run(&a, &["--jobs", "1"]);
    run(&b, &["--jobs", "2"]);
    for id in ["RT001", "RT004"] {
        let f = format!("flights/{id}.ulg");
        let (x, y) = (
            std::fs::read(a.join(&f)).unwrap(),
            std::fs::read(b.join(&f)).unwrap(),
        );
        assert!(x.len() > 10_000);
        assert!(x == y, "{id}: the ULog differs between two runs");
    }
    run(&none, &["--no-ulog"]);
    assert!(none.join("results.json").is_file());
    // flights/ still holds each case's event log and plots (CASE.json), but no ULog.
    let ulogs = std::fs::read_dir(none.join("flights"))
        .map(|d| {
            d.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".ulg"))
            })
            .count()
        })
        .unwrap_or(0);
    assert_eq!(ulogs, 0, "--no-ulog wrote a ULog");
}
