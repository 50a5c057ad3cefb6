//! The shipped data-set campaign against the real flights (docs/sensor-faults.md): the
//! faulted channel's noise std of each SIL sensor-noise case against its HITL ULog, the
//! vehicle's response, and the safety level of all 29 cases against the data set's README
//! (§5, the reference's strict-rule levels of the HITL and SITL runs). Each figure is
//! printed; the assertions pin what is reached so it cannot regress.

use crate::logs_common::{dataset, rflysat};
use rflysat::logs::stats;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// Level agreement reached by the shipped campaign (seed 1, flown with the data-set
/// firmware's own autopilot parameters): with the HITL and the SITL runs, and fall / no fall
/// with HITL (docs/sensor-faults.md; issue 19 asks for >= 18, >= 20 and >= 27).
const MIN_LEVELS_HITL: usize = 20;
const MIN_LEVELS_SITL: usize = 20;
const MIN_FALLS_HITL: usize = 28;

/// README §5 rows: (set, case) → (level of the strict rule, ended by fall).
fn readme_levels(readme: &str) -> BTreeMap<(String, String), (String, bool)> {
    let mut m = BTreeMap::new();
    for line in readme.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 15 || !(cells[1] == "HITL" || cells[1] == "SITL") {
            continue;
        }
        if !cells[2].starts_with("ST") {
            continue;
        }
        // "0.586 Serious": the strict column is the second but last.
        let strict = cells[cells.len() - 3];
        let level = strict.split_whitespace().last().unwrap().to_lowercase();
        m.insert(
            (cells[1].to_string(), cells[2].to_string()),
            (level, cells[10] == "yes"),
        );
    }
    m
}

/// Level agreement of `campaign`'s 29 cases with the README's HITL and SITL levels, and fall /
/// no fall with HITL; None without the data set.
fn level_agreement(campaign: &str) -> Option<(usize, usize, usize)> {
    let ds = dataset()?;
    let readme = std::fs::read_to_string(ds.join("README.md")).unwrap();
    let real = readme_levels(&readme);
    assert_eq!(real.len(), 58, "README §5 has 58 rows");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let (code, _, err) = rflysat(&["run", campaign, "--out", out.to_str().unwrap(), "-q"]);
    assert!(code == 0 || code == 1, "{err}");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 29);
    let (mut hitl, mut sitl, mut falls) = (0, 0, 0);
    for c in cases {
        let id = c["id"].as_str().unwrap().to_string();
        let level = c["safety_level"].as_str().unwrap().to_lowercase();
        let (h, h_fell) = &real[&("HITL".to_string(), id.clone())];
        let (s, _) = &real[&("SITL".to_string(), id.clone())];
        hitl += usize::from(&level == h);
        sitl += usize::from(&level == s);
        falls += usize::from(c["is_fall"].as_bool().unwrap() == *h_fell);
        eprintln!("{id}: SIL {level}, HITL {h}, SITL {s}");
    }
    eprintln!(
        "{campaign}: levels {hitl}/29 with HITL, {sitl}/29 with SITL; falls {falls}/29 with HITL"
    );
    Some((hitl, sitl, falls))
}

#[test]
fn sil_levels_and_falls_agree_with_the_real_runs_as_far_as_reached() {
    let Some((hitl, sitl, falls)) = level_agreement("campaigns/rflysimsafe-dataset.yaml") else {
        return;
    };
    assert!(hitl >= MIN_LEVELS_HITL, "{hitl}/29 levels agree with HITL");
    assert!(sitl >= MIN_LEVELS_SITL, "{sitl}/29 levels agree with SITL");
    assert!(falls >= MIN_FALLS_HITL, "{falls}/29 falls agree with HITL");
}

/// The data set's noise-gain cases and the channel each one faults.
const NOISE_GAIN_CASES: [(&str, &str); 6] = [
    ("ST022", "accel_x"),
    ("ST023", "accel_x"),
    ("ST024", "accel_x"),
    ("ST025", "gyro_z"),
    ("ST026", "gyro_z"),
    ("ST027", "gyro_z"),
];

/// Case `id` of `campaign` flown with its trace in `dir`, and the post-injection statistics
/// of that trace and of the HITL log, both taken on `channel`.
fn sil_and_hitl(
    ds: &Path,
    dir: &Path,
    campaign: &str,
    id: &str,
    channel: &str,
) -> (stats::InjectionStats, stats::InjectionStats) {
    let trace = dir.join(format!("{id}.csv"));
    let (code, _, err) = rflysat(&[
        "fly",
        campaign,
        "--case",
        id,
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{id}: {err}");
    let sil = stats::stats_of(&trace, None, 10.0, Some(channel)).unwrap();
    let real = stats::stats_of(&ds.join("HITL").join(id), None, 10.0, Some(channel)).unwrap();
    (sil, real)
}

/// Body-rate RMS after the injection, SIL / HITL, of ST022–ST027 flown by `campaign`
/// (statistics as docs/sensor-faults.md takes them), printed with the noise std.
fn rate_ratios(campaign: &str) -> Option<Vec<(&'static str, f64)>> {
    let ds = dataset()?;
    let tmp = tempfile::tempdir().unwrap();
    let mut out = vec![];
    for (id, channel) in NOISE_GAIN_CASES {
        let (sil, real) = sil_and_hitl(ds, tmp.path(), campaign, id, channel);
        let ratio = sil.response.rate_rms_radps / real.response.rate_rms_radps;
        eprintln!(
            "{campaign} {id}: body-rate RMS SIL {:.3} HITL {:.3} rad/s (SIL/HITL {ratio:.2})",
            sil.response.rate_rms_radps, real.response.rate_rms_radps
        );
        out.push((id, ratio));
    }
    Some(out)
}

#[test]
fn the_gyro_noise_response_is_within_a_factor_1_5_of_hitl_as_far_as_reached() {
    let Some(hp) = rate_ratios("campaigns/rflysimsafe-dataset.yaml") else {
        return;
    };
    // Reached (docs/sensor-faults.md): ST026 and ST027 within a factor 1.5 of HITL.
    for (id, r) in &hp {
        if *id == "ST026" || *id == "ST027" {
            assert!((1.0 / 1.5..=1.5).contains(r), "{id}: SIL/HITL {r}");
        }
    }
}

#[test]
fn sil_noise_std_is_within_20_percent_of_the_hitl_ulog_for_st022_to_st027() {
    let Some(ds) = dataset() else { return };
    let tmp = tempfile::tempdir().unwrap();
    for (id, channel) in NOISE_GAIN_CASES {
        let (sil, real) = sil_and_hitl(
            ds,
            tmp.path(),
            "campaigns/rflysimsafe-dataset.yaml",
            id,
            channel,
        );
        let (a, b) = (
            sil.faulted_channel().unwrap().post_std,
            real.faulted_channel().unwrap().post_std,
        );
        let ratio_rates = sil.response.rate_rms_radps / real.response.rate_rms_radps;
        eprintln!(
            "{id} {channel}: noise std SIL {a:.4} HITL {b:.4} ({:+.1} %); body-rate RMS SIL {:.3} \
             HITL {:.3} rad/s (SIL/HITL {ratio_rates:.2})",
            100.0 * (a / b - 1.0),
            sil.response.rate_rms_radps,
            real.response.rate_rms_radps
        );
        assert!((a / b - 1.0).abs() <= 0.2, "{id}: {a} vs {b}");
    }
}

/// The cases where PX4 in the loop, fed as the HITL rig fed its autopilot
/// (`campaigns/rflysimsafe-dataset-px4-hitl.yaml`: one HIL sensor sample every 15 ms, the HITL
/// firmware's parameters), shakes within a factor 1.5 of the HITL run with a margin the
/// run-to-run spread does not eat (docs/sensor-faults.md, 2026-12-18, four runs: ST022
/// 0.88–0.89, ST023 0.92–0.97 against the bound's 0.667). ST024 (0.73–0.87) was within it in
/// all four runs but with 0.06 to spare, ST027 (0.66–0.85) in three of four, ST025 and ST026
/// (0.47–0.59) in none: not required.
const PX4_HITL_RIG_REACHED: [(&str, &str); 2] = [("ST022", "accel_x"), ("ST023", "accel_x")];

#[test]
fn px4_at_the_hitl_rig_s_sensor_rate_shakes_within_a_factor_1_5_of_hitl_where_reached() {
    let Some(ds) = dataset() else { return };
    let Some(px4) = crate::px4_common::px4_dir("px4_at_the_hitl_rig_s_sensor_rate") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let filter = PX4_HITL_RIG_REACHED
        .iter()
        .map(|(id, _)| *id)
        .collect::<Vec<_>>()
        .join(" | ");
    let (code, _, err) = rflysat(&[
        "run",
        "campaigns/rflysimsafe-dataset-px4-hitl.yaml",
        "--px4",
        px4.to_str().unwrap(),
        "--filter",
        &filter,
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    // 1: a case broke a gate (PX4 may refuse the first arm until its estimator is ready):
    // the flight still counts; a rig error or bad input does not.
    assert!(code == 0 || code == 1, "run exited {code}: {err}");
    for (id, channel) in PX4_HITL_RIG_REACHED {
        let ulog = out.join("flights").join(format!("{id}.ulg"));
        let px4 = stats::stats_of(&ulog, None, 10.0, Some(channel)).unwrap();
        let real = stats::stats_of(&ds.join("HITL").join(id), None, 10.0, Some(channel)).unwrap();
        let (a, b) = (px4.response.rate_rms_radps, real.response.rate_rms_radps);
        eprintln!(
            "PX4 at 66.7 Hz {id}: body-rate RMS {a:.3} HITL {b:.3} rad/s (PX4/HITL {:.2}); \
             noise std {:.3} HITL {:.3}",
            a / b,
            px4.faulted_channel().unwrap().post_std,
            real.faulted_channel().unwrap().post_std
        );
        assert!(
            (1.0 / 1.5..=1.5).contains(&(a / b)),
            "{id}: PX4/HITL {}",
            a / b
        );
    }
}
