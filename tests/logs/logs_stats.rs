//! `rflysat stats`: post-injection noise and response statistics, checked against numbers
//! computed independently with pyulog + numpy on a data-set log, and on a rflysat trace.

use crate::logs_common::{dataset, rflysat};
use rflysat::logs::stats::{self, MOVING_MEAN_SAMPLES};
use std::process::Command;

/// The Python check: pyulog reads the ULog, numpy takes the 25-sample centred moving mean
/// off the samples in [marker, marker + 10 s) and prints the std of the rest per channel,
/// then the RMS of the true body-rate norm from TrueData over the same window.
const PY: &str = r#"
import sys, glob, numpy as np
from pyulog import ULog
case = sys.argv[1]; w = int(sys.argv[2])
u = ULog(glob.glob(case + '/log/*.ulg')[0])
cmd = u.get_dataset('vehicle_command').data
t0 = [cmd['timestamp'][i] / 1e6 for i in range(len(cmd['command']))
      if cmd['command'][i] == 183 and cmd['param1'][i] == 999][0]
sc = u.get_dataset('sensor_combined').data
t = sc['timestamp'] / 1e6
m = (t >= t0) & (t < t0 + 10.0)
for k in ['accelerometer_m_s2[0]', 'accelerometer_m_s2[1]', 'accelerometer_m_s2[2]',
          'gyro_rad[0]', 'gyro_rad[1]', 'gyro_rad[2]']:
    x = sc[k][m].astype(float)
    r = x[w // 2: len(x) - w // 2] - np.convolve(x, np.ones(w) / w, mode='valid')
    print(k, r.std())
ang = np.loadtxt(case + '/TrueData/truedata_ang.csv', delimiter=',')
ts = np.loadtxt(case + '/TrueData/true_timestmp.csv', delimiter=',') / 1000.0
mm = (ts >= t0) & (ts < t0 + 10.0)
print('rate_rms', np.sqrt((ang[mm] ** 2).sum(axis=1).mean()))
"#;

fn pyulog_numbers(case: &std::path::Path) -> Option<Vec<(String, f64)>> {
    let out = Command::new("python3")
        .arg("-c")
        .arg(PY)
        .arg(case)
        .arg(MOVING_MEAN_SAMPLES.to_string())
        .output()
        .ok()?;
    if !out.status.success() {
        println!(
            "skipping the pyulog cross-check: {}",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        );
        return None;
    }
    Some(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| {
                let (k, v) = l.split_once(' ')?;
                Some((k.to_string(), v.trim().parse().ok()?))
            })
            .collect(),
    )
}

#[test]
fn hitl_st024_noise_and_rate_rms_agree_with_pyulog_and_numpy() {
    let Some(ds) = dataset() else { return };
    let case = ds.join("HITL/ST024");
    let s = stats::stats_of(&case, None, 10.0, None).unwrap();
    assert_eq!(s.kind, "case folder");
    assert_eq!(s.injection_source, "marker");
    // Accelerometer noise × 30: the faulted channel is an accelerometer axis, 6–8 m/s².
    let f = s.faulted_channel().unwrap();
    assert!(f.name.starts_with("accel_"), "{}", f.name);
    let ax = s.channels.iter().find(|c| c.name == "accel_x").unwrap();
    assert!(ax.post_std > 6.0 && ax.post_std < 8.0, "{}", ax.post_std);
    assert!(ax.pre_std < 0.1, "{}", ax.pre_std);
    assert!((60.0..70.0).contains(&ax.rate_hz), "{}", ax.rate_hz);
    // Independent draws per logged sample: no correlation, power spread over the bands.
    assert!(ax.lag1_autocorr.abs() < 0.15, "{}", ax.lag1_autocorr);
    assert!(ax.bands.iter().all(|b| b.2 > 0.15), "{:?}", ax.bands);
    // The vehicle shakes: true body rates well above 1 rad/s RMS.
    assert!(s.response.rate_rms_radps > 1.0, "{:?}", s.response);
    assert!(s.response.pre_rate_rms_radps < 0.1, "{:?}", s.response);
    let Some(py) = pyulog_numbers(&case) else {
        return;
    };
    let names = [
        ("accelerometer_m_s2[0]", "accel_x"),
        ("accelerometer_m_s2[1]", "accel_y"),
        ("accelerometer_m_s2[2]", "accel_z"),
        ("gyro_rad[0]", "gyro_x"),
        ("gyro_rad[1]", "gyro_y"),
        ("gyro_rad[2]", "gyro_z"),
    ];
    for (pyname, ours) in names {
        let want = py.iter().find(|(k, _)| k == pyname).unwrap().1;
        let got = s.channels.iter().find(|c| c.name == ours).unwrap().post_std;
        assert!(
            (got - want).abs() <= 1e-6 * want.abs().max(1e-3),
            "{ours}: rflysat {got}, numpy {want}"
        );
    }
    let want = py.iter().find(|(k, _)| k == "rate_rms").unwrap().1;
    let got = s.response.rate_rms_radps;
    assert!(
        (got - want).abs() <= 1e-9 * want,
        "rate RMS: {got} vs {want}"
    );
}

#[test]
fn the_command_prints_text_json_and_honours_window_and_channel() {
    let Some(ds) = dataset() else { return };
    let case = ds.join("HITL/ST025");
    let case = case.to_str().unwrap();
    let (code, out, err) = rflysat(&["stats", case]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("faulted channel: gyro_"), "{out}");
    assert!(out.contains("body-rate RMS"), "{out}");
    let (code, out, _) = rflysat(&["stats", case, "--json", "--channel", "accel_x"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["faulted"], "accel_x");
    let n10 = v["channels"][0]["samples"].as_u64().unwrap();
    let (_, out, _) = rflysat(&["stats", case, "--json", "--window", "5"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["window_s"], 5.0);
    let n5 = v["channels"][0]["samples"].as_u64().unwrap();
    // Half the window, about half the samples (the HITL link's rate varies a little).
    assert!(n5 < n10 && 10 * n5 > 4 * n10, "{n5} vs {n10}");
    // --fault-at moves the window: 10 s earlier, the noise is not there yet.
    let t0 = v["injection_t_s"].as_f64().unwrap();
    let early = format!("{}", t0 - 12.0);
    let (_, out, _) = rflysat(&["stats", case, "--json", "--fault-at", &early]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["injection_source"], "given");
    let gz = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "gyro_z")
        .unwrap();
    assert!(gz["post_std"].as_f64().unwrap() < 0.02, "{gz}");
    let (code, _, err) = rflysat(&["stats", case, "--channel", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("no channel `nope`"), "{err}");
    let (code, _, err) = rflysat(&["stats", case, "--window", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("positive"), "{err}");
}

#[test]
fn a_sil_trace_gives_the_same_statistics_from_its_sensor_columns() {
    let dir = std::env::temp_dir().join(format!("rflysat-stats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("st024.csv");
    let (code, _, err) = rflysat(&[
        "fly",
        "campaigns/rflysimsafe-dataset.yaml",
        "--case",
        "ST024",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let s = stats::stats_of(&trace, None, 10.0, None).unwrap();
    assert_eq!(s.kind, "trace");
    assert_eq!(s.injection_source, "fault_mask");
    let ax = s.channels.iter().find(|c| c.name == "accel_x").unwrap();
    // Gain 30: uniform ±0.1 × (0.2 + 0.8·30)/0.2 → std 7.0 m/s² per sample.
    assert!(ax.post_std > 5.0 && ax.post_std < 9.0, "{ax:?}");
    assert!(ax.pre_std < 0.2, "{ax:?}");
    assert!(s.faulted_channel().unwrap().name.starts_with("accel_"));
    assert!(s.response.rate_rms_radps.is_finite());
    // A trace without any fault is refused with the way out.
    let (code, _, err) = rflysat(&["stats", "Cargo.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("trace CSV"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
