//! PX4 ULog reading: every shared data-set log parses, carries the topics the assessment
//! needs and RflySim's fault marker; damaged files give a clear error and their readable part.

use crate::logs_common::rflysat;
use rflysat::logs::dataset::ulog_in;
use rflysat::logs::truedata::read_truedata;
use rflysat::logs::ulog::{UlogFlight, read_ulog};
use std::path::{Path, PathBuf};

const DATASET: &str = "../shared/data/rflysimsafe";

fn case_dirs(set: &str) -> Option<Vec<PathBuf>> {
    let dir = Path::new(DATASET).join(set);
    if !dir.is_dir() {
        println!("skipping: {} is not available", dir.display());
        return None;
    }
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    Some(v)
}

fn check_complete(u: &UlogFlight) {
    let name = u.path.display();
    assert_eq!(u.damage, None, "{name}");
    assert!(
        u.local_position.len() > 200,
        "{name}: local position (logged at ~10 Hz)"
    );
    assert!(!u.attitude.is_empty(), "{name}: attitude");
    assert!(u.rates.len() > 500, "{name}: rates");
    assert!(!u.actuator_outputs.is_empty(), "{name}: actuator outputs");
    assert!(!u.battery.is_empty(), "{name}: battery");
    assert!(!u.status.is_empty(), "{name}: vehicle_status");
    assert!(u.first_arm_t_s().is_some(), "{name}: arm command");
    assert!(u.fault_marker_t_s().is_some(), "{name}: fault marker");
    assert!(
        u.local_position.windows(2).all(|w| w[1].t_s >= w[0].t_s),
        "{name}: time order"
    );
}

#[test]
fn every_hitl_log_parses_and_its_fault_marker_comes_20_s_after_the_first_truth_stamp() {
    let Some(cases) = case_dirs("HITL") else {
        return;
    };
    let mut parsed = 0;
    for case in &cases {
        let log = ulog_in(case).expect("a HITL case has a ULog");
        let u = read_ulog(&log).unwrap();
        check_complete(&u);
        let truth = read_truedata(case).unwrap();
        let first_stamp_s = truth.stamps_ms.as_ref().unwrap()[0] / 1000.0;
        let dt = u.fault_marker_t_s().unwrap() - first_stamp_s;
        assert!(
            (20.0..=20.15).contains(&dt),
            "{}: marker {dt:.3} s after the first stamp",
            case.display()
        );
        // The first stamp lies within a few tens of ms of an arm command.
        let near_arm = u
            .commands
            .iter()
            .filter(|c| c.is_arm())
            .any(|c| (c.t_s - first_stamp_s).abs() < 0.05);
        assert!(
            near_arm,
            "{}: an arm command near the first stamp",
            case.display()
        );
        parsed += 1;
    }
    assert_eq!(parsed, 29);
}

#[test]
fn every_sitl_log_parses() {
    let Some(cases) = case_dirs("SITL") else {
        return;
    };
    let mut parsed = 0;
    for case in &cases {
        if let Some(log) = ulog_in(case) {
            let u = read_ulog(&log).unwrap();
            check_complete(&u);
            assert_eq!(u.rates_source, Some("vehicle_angular_velocity"));
            parsed += 1;
        }
    }
    assert_eq!(
        parsed, 5,
        "ST001, ST005, ST020, ST022, ST025 have a SITL ULog"
    );
}

#[test]
fn a_truncated_log_reports_the_damage_and_keeps_what_preceded_it() {
    let Some(cases) = case_dirs("HITL") else {
        return;
    };
    let log = ulog_in(&cases[0]).unwrap();
    let bytes = std::fs::read(&log).unwrap();
    let full = read_ulog(&log).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let cut = tmp.path().join("cut.ulg");
    // Cut in the middle of the data section, at an odd offset (inside a record).
    std::fs::write(&cut, &bytes[..bytes.len() / 2 + 7]).unwrap();
    let part = read_ulog(&cut).unwrap();
    assert!(part.damage.is_some());
    assert!(!part.local_position.is_empty());
    assert!(part.local_position.len() < full.local_position.len());
    assert_eq!(
        part.local_position[..],
        full.local_position[..part.local_position.len()]
    );
    let err = part.require_complete().unwrap_err().to_string();
    assert!(err.contains("cut.ulg"), "{err}");
    assert!(
        err.contains("truncated") || err.contains("malformed"),
        "{err}"
    );
    assert!(err.contains("local-position samples"), "{err}");
}

#[test]
fn a_file_that_is_not_a_ulog_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.ulg");
    std::fs::write(&bad, b"this is not a ULog file at all").unwrap();
    let err = read_ulog(&bad).unwrap_err().to_string();
    assert!(err.contains("bad.ulg"), "{err}");
    let missing = read_ulog(&tmp.path().join("missing.ulg"))
        .unwrap_err()
        .to_string();
    assert!(
        missing.contains("missing.ulg") && missing.contains("cannot read"),
        "{missing}"
    );
}

#[test]
fn a_header_cut_short_is_an_error_not_a_panic() {
    let Some(cases) = case_dirs("HITL") else {
        return;
    };
    let bytes = std::fs::read(ulog_in(&cases[0]).unwrap()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    for n in [0usize, 5, 16, 100, 1000] {
        let p = tmp.path().join(format!("head{n}.ulg"));
        std::fs::write(&p, &bytes[..n]).unwrap();
        match read_ulog(&p) {
            Ok(u) => assert!(u.damage.is_some() || u.local_position.is_empty(), "{n}"),
            Err(e) => assert!(e.to_string().contains(&format!("head{n}.ulg"))),
        }
    }
}

#[test]
fn an_oversized_ulog_or_truth_csv_is_refused_unread_naming_the_limit() {
    let tmp = tempfile::tempdir().unwrap();
    // Sparse files: one byte over each limit, without writing (or reading) a gigabyte.
    let big = tmp.path().join("big.ulg");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(rflysat::logs::MAX_ULOG_BYTES + 1)
        .unwrap();
    let err = read_ulog(&big).unwrap_err().to_string();
    assert!(err.contains("big.ulg"), "{err}");
    assert!(
        err.contains(&format!("limit of {} bytes", rflysat::logs::MAX_ULOG_BYTES)),
        "{err}"
    );
    let truth = tmp.path().join("TrueData");
    std::fs::create_dir(&truth).unwrap();
    for f in ["truedata_pos.csv", "truedata_ang.csv"] {
        std::fs::write(truth.join(f), "0,0,0\n").unwrap();
    }
    std::fs::File::create(truth.join("truedata_vel.csv"))
        .unwrap()
        .set_len(rflysat::logs::MAX_TEXT_LOG_BYTES + 1)
        .unwrap();
    let err = read_truedata(&truth).unwrap_err().to_string();
    assert!(err.contains("truedata_vel.csv"), "{err}");
    assert!(err.contains("exceeds the limit"), "{err}");
}

/// One ULog message: 2-byte little-endian size, 1-byte type, body.
fn ulog_message(kind: u8, body: &[u8]) -> Vec<u8> {
    let mut m = (body.len() as u16).to_le_bytes().to_vec();
    m.push(kind);
    m.extend_from_slice(body);
    m
}

#[test]
fn an_add_logged_message_too_short_for_its_ids_is_an_error_not_a_panic() {
    // Found by the `ulog` fuzz target when px4-ulog read ULogs: it indexed the multi id and
    // msg id of an 'A' message without checking that its 3 bytes are there.
    let mut bytes = b"ULog\x01\x12\x35\x01".to_vec();
    bytes.extend_from_slice(&1000u64.to_le_bytes());
    bytes.extend(ulog_message(b'B', &[0; 40]));
    bytes.extend(ulog_message(
        b'F',
        b"vehicle_status:uint64_t timestamp;uint8_t arming_state;",
    ));
    bytes.extend(ulog_message(b'A', &[]));
    bytes.extend(ulog_message(b'A', b"\x00\x01\x00vehicle_status"));
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("short-add.ulg");
    std::fs::write(&bad, &bytes).unwrap();
    let err = read_ulog(&bad).unwrap_err().to_string();
    assert!(
        err.contains("short-add.ulg") && err.contains("add-logged-message at byte"),
        "{err}"
    );
}

/// Found by the `ulog` fuzz target (284 bytes) when px4-ulog read ULogs: its framing reached
/// an add-logged-message with no bytes and indexed it (a panic). `assess` now reports the
/// file as unreadable with the offset our reader stops at, exit 2, and prints no panic.
#[test]
fn the_fuzz_find_that_made_px4_ulog_panic_is_a_clear_error_through_assess() {
    let (code, out, err) = rflysat(&["assess", "tests/data/ulog/px4-ulog-resync-panic.ulg"]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains("px4-ulog-resync-panic.ulg: not a readable ULog: the "),
        "{err}"
    );
    assert!(err.contains(" at byte "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_parameter_whose_key_runs_past_its_message_is_an_error_not_a_panic() {
    // Found by the `ulog` fuzz target when px4-ulog read ULogs: it sliced a parameter's value
    // at 1 + key length without checking that the message holds that many bytes.
    let mut bytes = b"ULog\x01\x12\x35\x01".to_vec();
    bytes.extend_from_slice(&1000u64.to_le_bytes());
    bytes.extend(ulog_message(b'B', &[0; 40]));
    let mut param = vec![80u8];
    param.extend_from_slice(b"int32_t SYS_AUTOSTART");
    bytes.extend(ulog_message(b'P', &param));
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("long-key.ulg");
    std::fs::write(&bad, &bytes).unwrap();
    let err = read_ulog(&bad).unwrap_err().to_string();
    assert!(
        err.contains("long-key.ulg") && err.contains("parameter message at byte 59"),
        "{err}"
    );
}
