//! Post-injection statistics of one flight, measured the same way on a real log and on a
//! rflysat trace (`rflysat stats LOG`): the sensor noise of each inertial/magnetic channel
//! and its coarse spectrum at the rate the samples were logged, and the vehicle's response
//! (body-rate RMS, tilt, velocity and position error).
//!
//! Definitions (docs/sensor-faults.md):
//! * **Noise std** of a channel: the standard deviation of the samples minus their centred
//!   [`MOVING_MEAN_SAMPLES`]-sample moving mean, over the window (so slow motion is removed
//!   and what is left is the sample-to-sample noise at the logged rate). The same over the
//!   window before the injection gives the healthy level.
//! * **Spectrum**: Welch's estimate (Hann window, [`SPECTRUM_SEGMENT`]-sample segments, half
//!   overlap, each segment's mean removed) in [`SPECTRUM_BANDS`] equal bands from 0 to the
//!   Nyquist frequency, as each band's share of the power. White noise gives equal shares.
//!   The lag-1 autocorrelation of the residual tells whether consecutive samples share a
//!   noise draw (≈ 0 for noise redrawn every sample).
//! * **Faulted channel**: the channel whose noise std rose most (post / pre), unless named.
//! * **Response**: RMS of ‖ω‖ (true body rates where the log has truth: a data-set truth
//!   folder or a rflysat trace; else the ULog's rates), tilt of the autopilot's attitude
//!   estimate (ULog `vehicle_attitude`, trace `est_roll/pitch`), velocity and position error
//!   as the distance from their mean over the last [`REFERENCE_S`] s before the injection.
//!
//! Times are relative to the injection: a ULog's fault marker (`vehicle_command` 183), the
//! schedule of a data-set truth folder (arm + W_pre), or a trace's first row with a fault
//! active (`fault_mask` ≠ 0).

use super::LogError;
use super::dataset;
use super::truedata::read_truedata;
use super::ulog::{UlogFlight, read_ulog};
use crate::basics::math;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Samples of the centred moving mean removed before the noise std.
pub const MOVING_MEAN_SAMPLES: usize = 25;
/// Welch segment length, samples.
pub const SPECTRUM_SEGMENT: usize = 64;
/// Equal-width bands from 0 to Nyquist.
pub const SPECTRUM_BANDS: usize = 4;
/// Reference span for the velocity and position error, s before the injection.
pub const REFERENCE_S: f64 = 5.0;
/// Default statistics window after (and before) the injection, s.
pub const DEFAULT_WINDOW_S: f64 = 10.0;

/// One sampled scalar channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// `accel_x`, `gyro_z`, `mag_y`, …
    pub name: String,
    pub unit: &'static str,
    /// Seconds since the injection.
    pub t_s: Vec<f64>,
    pub v: Vec<f64>,
}

/// One sample of the vehicle's motion, seconds since the injection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSample {
    pub t_s: f64,
    pub rates_radps: [f64; 3],
    pub pos_ned_m: [f64; 3],
    pub vel_ned_mps: [f64; 3],
}

/// What a log holds for the statistics, on the injection's time axis.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightSeries {
    pub path: PathBuf,
    /// `ulog`, `case folder` (ULog sensors + truth motion), `truedata`, `trace`.
    pub kind: &'static str,
    /// Injection on the log's own time axis (s), and where it came from.
    pub injection_t_s: f64,
    pub injection_source: &'static str,
    pub channels: Vec<Channel>,
    pub motion: Vec<MotionSample>,
    /// Where rates / position / velocity come from (`truth` or the estimate's topic).
    pub motion_source: &'static str,
    /// Tilt samples (s since injection, rad) of the autopilot's attitude estimate.
    pub tilt: Vec<(f64, f64)>,
}

/// Noise statistics of one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelStats {
    pub name: String,
    pub unit: &'static str,
    /// Samples per second in the window after the injection (as logged).
    pub rate_hz: f64,
    pub samples: usize,
    pub pre_std: f64,
    pub post_std: f64,
    /// post_std / pre_std.
    pub rise: f64,
    /// Lag-1 autocorrelation of the post-injection residual.
    pub lag1_autocorr: f64,
    /// Share of the power in each band (lower edge, upper edge in Hz, share 0–1).
    pub bands: Vec<(f64, f64, f64)>,
}

/// The vehicle's response after the injection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseStats {
    pub source: &'static str,
    pub samples: usize,
    /// RMS of ‖ω‖ before and after the injection (rad/s), and per axis after.
    pub pre_rate_rms_radps: f64,
    pub rate_rms_radps: f64,
    pub rate_rms_axes_radps: [f64; 3],
    /// Tilt of the attitude estimate after the injection (deg); NaN without attitude.
    pub tilt_mean_deg: f64,
    pub tilt_max_deg: f64,
    /// ‖v − v_ref‖ and ‖p − p_ref‖ after the injection: RMS and largest.
    pub vel_err_rms_mps: f64,
    pub vel_err_max_mps: f64,
    pub pos_err_rms_m: f64,
    pub pos_err_max_m: f64,
}

/// Everything `rflysat stats` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InjectionStats {
    pub path: String,
    pub kind: &'static str,
    pub injection_t_s: f64,
    pub injection_source: &'static str,
    pub window_s: f64,
    /// The faulted channel: the one named, else the one whose noise rose most.
    pub faulted: Option<String>,
    pub channels: Vec<ChannelStats>,
    pub response: ResponseStats,
}

impl InjectionStats {
    /// The faulted channel's statistics.
    pub fn faulted_channel(&self) -> Option<&ChannelStats> {
        let f = self.faulted.as_deref()?;
        self.channels.iter().find(|c| c.name == f)
    }
}

/// The residual of `x` after removing its centred `w`-sample moving mean (`w` odd; the
/// `w/2` samples at each end, which have no centred window, are left out).
pub fn moving_mean_residual(x: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1) | 1;
    if x.len() < w {
        return Vec::new();
    }
    let h = w / 2;
    let mut sum: f64 = x[..w].iter().sum();
    let mut out = Vec::with_capacity(x.len() - 2 * h);
    for i in h..x.len() - h {
        if i > h {
            sum += x[i + h] - x[i - h - 1];
        }
        out.push(x[i] - sum / w as f64);
    }
    out
}

/// Population standard deviation (NaN for fewer than two values).
pub fn std_dev(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64).sqrt()
}

/// The noise std of `x` as defined in the module documentation.
pub fn noise_std(x: &[f64]) -> f64 {
    std_dev(&moving_mean_residual(x, MOVING_MEAN_SAMPLES))
}

fn lag1(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return f64::NAN;
    }
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let var: f64 = x.iter().map(|v| (v - m) * (v - m)).sum();
    if var <= 0.0 {
        return f64::NAN;
    }
    x.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>() / var
}

/// Welch power spectrum of `x` (one value per frequency bin 0..=seg/2).
fn welch(x: &[f64], seg: usize) -> Option<Vec<f64>> {
    if x.len() < seg || seg < 4 {
        return None;
    }
    let win: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * math::cos(2.0 * std::f64::consts::PI * i as f64 / seg as f64))
        .collect();
    let bins = seg / 2 + 1;
    let mut p = vec![0.0; bins];
    let mut count = 0;
    let mut start = 0;
    while start + seg <= x.len() {
        let s = &x[start..start + seg];
        let m = s.iter().sum::<f64>() / seg as f64;
        for (k, pk) in p.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in s.iter().enumerate() {
                let a = 2.0 * std::f64::consts::PI * (k * i) as f64 / seg as f64;
                let y = (v - m) * win[i];
                re += y * math::cos(a);
                im -= y * math::sin(a);
            }
            *pk += re * re + im * im;
        }
        count += 1;
        start += seg / 2;
    }
    Some(p.into_iter().map(|v| v / count as f64).collect())
}

/// Share of the power of `x` in [`SPECTRUM_BANDS`] equal bands up to Nyquist (bin 0, the
/// mean, left out), with the band edges in Hz at `rate_hz`.
pub fn band_shares(x: &[f64], rate_hz: f64) -> Vec<(f64, f64, f64)> {
    let Some(p) = welch(x, SPECTRUM_SEGMENT) else {
        return Vec::new();
    };
    let nyq = rate_hz / 2.0;
    let last = p.len() - 1;
    let mut bands = [0.0; SPECTRUM_BANDS];
    for (k, v) in p.iter().enumerate().skip(1) {
        let b = ((k as f64 / last as f64) * SPECTRUM_BANDS as f64).ceil() as usize;
        bands[b.clamp(1, SPECTRUM_BANDS) - 1] += v;
    }
    let total: f64 = bands.iter().sum();
    (0..SPECTRUM_BANDS)
        .map(|b| {
            let lo = nyq * b as f64 / SPECTRUM_BANDS as f64;
            let hi = nyq * (b + 1) as f64 / SPECTRUM_BANDS as f64;
            let share = if total > 0.0 {
                bands[b] / total
            } else {
                f64::NAN
            };
            (lo, hi, share)
        })
        .collect()
}

/// Values of `t`/`v` with `lo <= t < hi`.
fn window<'a>(t: &[f64], v: &'a [f64], lo: f64, hi: f64) -> (&'a [f64], usize) {
    let a = t.partition_point(|&x| x < lo);
    let b = t.partition_point(|&x| x < hi).max(a);
    (&v[a..b], a)
}

fn median_rate_hz(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if d.is_empty() {
        return f64::NAN;
    }
    d.sort_by(f64::total_cmp);
    1.0 / d[d.len() / 2]
}

/// The statistics of `s` over `window_s` after (and, for the healthy level, before) the
/// injection. `channel` names the faulted channel; otherwise the one whose noise rose most.
pub fn injection_stats(
    s: &FlightSeries,
    window_s: f64,
    channel: Option<&str>,
) -> Result<InjectionStats, LogError> {
    if !(window_s > 0.0 && window_s.is_finite()) {
        return Err(LogError::new(
            &s.path,
            format!("the window must be a positive number of seconds, got {window_s}"),
        ));
    }
    let mut channels = Vec::new();
    for c in &s.channels {
        let (post, a) = window(&c.t_s, &c.v, 0.0, window_s);
        let (pre, _) = window(&c.t_s, &c.v, -window_s, 0.0);
        if post.len() < MOVING_MEAN_SAMPLES || post.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let rate = median_rate_hz(&c.t_s[a..a + post.len()]);
        let res = moving_mean_residual(post, MOVING_MEAN_SAMPLES);
        let pre_std = if pre.iter().all(|v| v.is_finite()) {
            noise_std(pre)
        } else {
            f64::NAN
        };
        let post_std = std_dev(&res);
        channels.push(ChannelStats {
            name: c.name.clone(),
            unit: c.unit,
            rate_hz: rate,
            samples: post.len(),
            pre_std,
            post_std,
            rise: post_std / pre_std,
            lag1_autocorr: lag1(&res),
            bands: band_shares(post, rate),
        });
    }
    let faulted = match channel {
        Some(name) => {
            if !channels.iter().any(|c| c.name == name) {
                let have: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
                return Err(LogError::new(
                    &s.path,
                    format!(
                        "no channel `{name}` with samples after the injection; expected one of: {}",
                        if have.is_empty() {
                            "(none)".to_string()
                        } else {
                            have.join(", ")
                        }
                    ),
                ));
            }
            Some(name.to_string())
        }
        None => channels
            .iter()
            .filter(|c| c.rise.is_finite())
            .max_by(|a, b| a.rise.total_cmp(&b.rise))
            .map(|c| c.name.clone()),
    };
    Ok(InjectionStats {
        path: s.path.display().to_string(),
        kind: s.kind,
        injection_t_s: s.injection_t_s,
        injection_source: s.injection_source,
        window_s,
        faulted,
        channels,
        response: response(s, window_s),
    })
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v * v;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

fn response(s: &FlightSeries, window_s: f64) -> ResponseStats {
    let post: Vec<&MotionSample> = s
        .motion
        .iter()
        .filter(|m| m.t_s >= 0.0 && m.t_s < window_s)
        .collect();
    let pre: Vec<&MotionSample> = s
        .motion
        .iter()
        .filter(|m| m.t_s >= -window_s && m.t_s < 0.0)
        .collect();
    let reference: Vec<&MotionSample> = s
        .motion
        .iter()
        .filter(|m| m.t_s >= -REFERENCE_S && m.t_s < 0.0)
        .collect();
    let mean3 = |f: &dyn Fn(&MotionSample) -> [f64; 3]| {
        let mut m = [0.0; 3];
        for r in &reference {
            let v = f(r);
            for k in 0..3 {
                m[k] += v[k] / reference.len() as f64;
            }
        }
        if reference.is_empty() {
            [f64::NAN; 3]
        } else {
            m
        }
    };
    let p_ref = mean3(&|m| m.pos_ned_m);
    let v_ref = mean3(&|m| m.vel_ned_mps);
    let d = |a: [f64; 3], b: [f64; 3]| norm(&[a[0] - b[0], a[1] - b[1], a[2] - b[2]]);
    let vel_err: Vec<f64> = post.iter().map(|m| d(m.vel_ned_mps, v_ref)).collect();
    let pos_err: Vec<f64> = post.iter().map(|m| d(m.pos_ned_m, p_ref)).collect();
    let max = |x: &[f64]| x.iter().copied().fold(f64::NAN, f64::max);
    let tilt: Vec<f64> = s
        .tilt
        .iter()
        .filter(|(t, _)| *t >= 0.0 && *t < window_s)
        .map(|(_, a)| a.to_degrees())
        .collect();
    ResponseStats {
        source: s.motion_source,
        samples: post.len(),
        pre_rate_rms_radps: rms(pre.iter().map(|m| norm(&m.rates_radps))),
        rate_rms_radps: rms(post.iter().map(|m| norm(&m.rates_radps))),
        rate_rms_axes_radps: [0, 1, 2].map(|k| rms(post.iter().map(|m| m.rates_radps[k]))),
        tilt_mean_deg: if tilt.is_empty() {
            f64::NAN
        } else {
            tilt.iter().sum::<f64>() / tilt.len() as f64
        },
        tilt_max_deg: max(&tilt),
        vel_err_rms_mps: rms(vel_err.iter().copied()),
        vel_err_max_mps: max(&vel_err),
        pos_err_rms_m: rms(pos_err.iter().copied()),
        pos_err_max_m: max(&pos_err),
    }
}

/// Tilt (rad) of the attitude quaternion (w, x, y, z), body FRD → NED: the angle between
/// the body's z axis and the vertical.
pub fn tilt_of_quaternion(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    let n2 = w * w + x * x + y * y + z * z;
    // R[2][2] of the rotation, normalised.
    let c = (w * w - x * x - y * y + z * z) / n2;
    math::acos(c.clamp(-1.0, 1.0))
}

/// Tilt (rad) of roll and pitch Euler angles.
pub fn tilt_of_euler(roll_rad: f64, pitch_rad: f64) -> f64 {
    math::acos((math::cos(roll_rad) * math::cos(pitch_rad)).clamp(-1.0, 1.0))
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn push3(
    out: &mut Vec<Channel>,
    prefix: &str,
    unit: &'static str,
    t: &[f64],
    v: impl Fn(usize) -> [f64; 3],
) {
    for (k, ax) in AXES.iter().enumerate() {
        out.push(Channel {
            name: format!("{prefix}_{ax}"),
            unit,
            t_s: t.to_vec(),
            v: (0..t.len()).map(|i| v(i)[k]).collect(),
        });
    }
}

fn ulog_channels(u: &UlogFlight, t0: f64) -> Vec<Channel> {
    let mut out = Vec::new();
    let t: Vec<f64> = u.imu.iter().map(|s| s.t_s - t0).collect();
    push3(&mut out, "accel", "m/s²", &t, |i| u.imu[i].accel_mps2);
    push3(&mut out, "gyro", "rad/s", &t, |i| u.imu[i].gyro_radps);
    let tm: Vec<f64> = u.mag.iter().map(|s| s.t_s - t0).collect();
    push3(&mut out, "mag", "gauss", &tm, |i| u.mag[i].v);
    out
}

fn ulog_tilt(u: &UlogFlight, t0: f64) -> Vec<(f64, f64)> {
    u.attitude
        .iter()
        .map(|(t, q)| (t - t0, tilt_of_quaternion(*q)))
        .collect()
}

fn marker(u: &UlogFlight, fault_at: Option<f64>) -> Result<(f64, &'static str), LogError> {
    if let Some(t) = fault_at {
        return Ok((t, "given"));
    }
    u.fault_marker_t_s().map(|t| (t, "marker")).ok_or_else(|| {
        LogError::new(
            &u.path,
            "the ULog has no fault-injection marker (vehicle_command 183 with param1 999); \
             give the injection time with --fault-at T",
        )
    })
}

/// Reads a PX4 ULog, a data-set case folder (`log/*.ulg` for the sensors, `TrueData/` for
/// the true motion) or a rflysat trace CSV (`rflysat fly --trace`). `fault_at` overrides the
/// injection time (seconds on the log's own time axis).
pub fn read_series(path: &Path, fault_at: Option<f64>) -> Result<FlightSeries, LogError> {
    if path.is_dir() {
        return read_case_folder(path, fault_at);
    }
    // A ULog starts with its magic bytes; anything else is read as a trace CSV.
    let is_ulog = std::fs::File::open(path)
        .and_then(|mut f| {
            let mut magic = [0u8; 7];
            std::io::Read::read_exact(&mut f, &mut magic).map(|_| magic)
        })
        .is_ok_and(|m| &m == b"ULog\x01\x12\x35");
    if is_ulog {
        let u = read_ulog(path)?;
        u.require_complete()?;
        let (t0, source) = marker(&u, fault_at)?;
        let rates: Vec<(f64, [f64; 3])> = u.rates.iter().map(|r| (r.t_s, r.v)).collect();
        let motion = u
            .local_position
            .iter()
            .map(|s| MotionSample {
                t_s: s.t_s - t0,
                rates_radps: held(&rates, s.t_s).unwrap_or([f64::NAN; 3]),
                pos_ned_m: s.pos_ned_m,
                vel_ned_mps: s.vel_ned_mps,
            })
            .collect();
        return Ok(FlightSeries {
            path: path.to_path_buf(),
            kind: "ulog",
            injection_t_s: t0,
            injection_source: source,
            channels: ulog_channels(&u, t0),
            motion,
            motion_source: u.rates_source.unwrap_or("vehicle_local_position"),
            tilt: ulog_tilt(&u, t0),
        });
    }
    read_trace(path, fault_at)
}

fn held<T: Copy>(series: &[(f64, T)], t: f64) -> Option<T> {
    let j = series.partition_point(|x| x.0 <= t);
    (j > 0).then(|| series[j - 1].1)
}

fn read_case_folder(path: &Path, fault_at: Option<f64>) -> Result<FlightSeries, LogError> {
    let truth = read_truedata(path)?;
    let case_dir = if path.join("TrueData").is_dir() {
        path.to_path_buf()
    } else {
        path.parent().unwrap_or(path).to_path_buf()
    };
    let ulog = match dataset::ulog_in(&case_dir) {
        Some(p) => {
            let u = read_ulog(&p)?;
            u.require_complete()?;
            Some(u)
        }
        None => None,
    };
    let n = truth.rows();
    let readme = dataset::readme_case_for(&case_dir);
    let w_pre = readme.as_ref().map(|c| c.sequence.pre_fault_wait_s());
    // Injection on the ULog axis (marker) when there is a ULog, else on the truth's axis.
    let (t0_log, source) = match (&ulog, fault_at) {
        (_, Some(t)) => (Some(t), "given"),
        (Some(u), None) => match u.fault_marker_t_s() {
            Some(t) => (Some(t), "marker"),
            None => (None, "schedule"),
        },
        (None, None) => (None, "schedule"),
    };
    // Truth row times relative to the injection.
    let rel: Vec<f64> = match &truth.stamps_ms {
        // HITL: stamps are on the ULog's boot clock.
        Some(st) => {
            let t0 = match t0_log {
                Some(t) => t,
                None => st[0] / 1000.0 + w_pre.unwrap_or(0.0),
            };
            st.iter().map(|ms| ms / 1000.0 - t0).collect()
        }
        // SITL: rows at a uniform rate from the arm; the injection at arm + W_pre.
        None => {
            let f = readme
                .as_ref()
                .filter(|_| !dataset::ended_by_fall(&truth))
                .map(|c| (n - 1) as f64 / c.sequence.scheduled_s())
                .filter(|f| f.is_finite() && *f > 0.0)
                .unwrap_or(dataset::SITL_POOLED_RATE_HZ);
            let w = w_pre.ok_or_else(|| {
                LogError::new(
                    path,
                    "a truth folder without time stamps needs the data set's readme.txt \
                     (for the injection time)",
                )
            })?;
            (0..n).map(|r| r as f64 / f - w).collect()
        }
    };
    if w_pre.is_none() && t0_log.is_none() && truth.stamps_ms.is_some() {
        return Err(LogError::new(
            path,
            "no injection time: no ULog marker and no data-set readme; give --fault-at T",
        ));
    }
    let motion = (0..n)
        .map(|r| MotionSample {
            t_s: rel[r],
            rates_radps: truth.rates_radps[r],
            pos_ned_m: truth.pos_ned_m[r],
            vel_ned_mps: truth.vel_ned_mps[r],
        })
        .collect();
    let (channels, tilt, t0, kind) = match &ulog {
        Some(u) => {
            // A SITL ULog has no marker-free alignment with the truth; its own marker
            // places its sensors.
            let t0 = t0_log.or_else(|| u.fault_marker_t_s());
            match t0 {
                Some(t0) => (ulog_channels(u, t0), ulog_tilt(u, t0), t0, "case folder"),
                None => (Vec::new(), Vec::new(), f64::NAN, "truedata"),
            }
        }
        None => (Vec::new(), Vec::new(), f64::NAN, "truedata"),
    };
    let injection_t_s = if t0.is_finite() {
        t0
    } else {
        t0_log.unwrap_or(f64::NAN)
    };
    Ok(FlightSeries {
        path: path.to_path_buf(),
        kind,
        injection_t_s,
        injection_source: source,
        channels,
        motion,
        motion_source: "truth",
        tilt,
    })
}

fn read_trace(path: &Path, fault_at: Option<f64>) -> Result<FlightSeries, LogError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| LogError::new(path, format!("cannot read: {e}")))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| LogError::new(path, "empty file: expected a ULog or a trace CSV"))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| LogError {
            path: path.to_path_buf(),
            at: Some((1, 1)),
            message: format!(
                "expected a ULog, or a trace CSV (`rflysat fly --trace`) with a `{name}` column"
            ),
        })
    };
    let names = [
        "t_s",
        "x_m",
        "y_m",
        "z_m",
        "vx_mps",
        "vy_mps",
        "vz_mps",
        "p_radps",
        "q_radps",
        "r_radps",
        "est_roll_rad",
        "est_pitch_rad",
        "fault_mask",
    ];
    let cols: Vec<usize> = names.iter().map(|n| need(n)).collect::<Result<_, _>>()?;
    let sensor_names = [
        ("acc_x_mps2", "accel_x", "m/s²"),
        ("acc_y_mps2", "accel_y", "m/s²"),
        ("acc_z_mps2", "accel_z", "m/s²"),
        ("gyro_x_radps", "gyro_x", "rad/s"),
        ("gyro_y_radps", "gyro_y", "rad/s"),
        ("gyro_z_radps", "gyro_z", "rad/s"),
        ("mag_x_gauss", "mag_x", "gauss"),
        ("mag_y_gauss", "mag_y", "gauss"),
        ("mag_z_gauss", "mag_z", "gauss"),
    ];
    let scols: Vec<Option<usize>> = sensor_names.iter().map(|(c, _, _)| col(c)).collect();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut sensors: Vec<Vec<f64>> = vec![Vec::new(); sensor_names.len()];
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let get = |c: usize| -> Result<f64, LogError> {
            let cell = cells.get(c).ok_or_else(|| LogError {
                path: path.to_path_buf(),
                at: Some((i + 2, line.len() + 1)),
                message: format!("expected {} columns, found {}", header.len(), cells.len()),
            })?;
            let s = cell.trim();
            if s.eq_ignore_ascii_case("nan") {
                return Ok(f64::NAN);
            }
            s.parse::<f64>().map_err(|_| LogError {
                path: path.to_path_buf(),
                at: Some((
                    i + 2,
                    cells[..c].iter().map(|x| x.len() + 1).sum::<usize>() + 1,
                )),
                message: format!("column `{}`: expected a number, found `{s}`", header[c]),
            })
        };
        rows.push(cols.iter().map(|&c| get(c)).collect::<Result<_, _>>()?);
        for (k, sc) in scols.iter().enumerate() {
            sensors[k].push(match sc {
                Some(c) => get(*c)?,
                None => f64::NAN,
            });
        }
    }
    if rows.is_empty() {
        return Err(LogError::new(path, "the trace has a header but no rows"));
    }
    let (t0, source) = match fault_at {
        Some(t) => (t, "given"),
        None => match rows.iter().find(|r| r[12] != 0.0) {
            Some(r) => (r[0], "fault_mask"),
            None => {
                return Err(LogError::new(
                    path,
                    "no fault is active in any row of the trace (fault_mask is 0 throughout); \
                     give the injection time with --fault-at T",
                ));
            }
        },
    };
    let t: Vec<f64> = rows.iter().map(|r| r[0] - t0).collect();
    let channels = sensor_names
        .iter()
        .zip(sensors)
        .filter(|(_, v)| v.iter().any(|x| x.is_finite()))
        .map(|((_, name, unit), v)| Channel {
            name: name.to_string(),
            unit,
            t_s: t.clone(),
            v,
        })
        .collect();
    let motion = rows
        .iter()
        .zip(&t)
        .map(|(r, &ts)| MotionSample {
            t_s: ts,
            rates_radps: [r[7], r[8], r[9]],
            pos_ned_m: [r[1], r[2], r[3]],
            vel_ned_mps: [r[4], r[5], r[6]],
        })
        .collect();
    let tilt = rows
        .iter()
        .zip(&t)
        .map(|(r, &ts)| (ts, tilt_of_euler(r[10], r[11])))
        .collect();
    Ok(FlightSeries {
        path: path.to_path_buf(),
        kind: "trace",
        injection_t_s: t0,
        injection_source: source,
        channels,
        motion,
        motion_source: "truth",
        tilt,
    })
}

/// The statistics of a log file or folder: [`read_series`] then [`injection_stats`].
pub fn stats_of(
    path: &Path,
    fault_at: Option<f64>,
    window_s: f64,
    channel: Option<&str>,
) -> Result<InjectionStats, LogError> {
    let s = read_series(path, fault_at)?;
    injection_stats(&s, window_s, channel)
}

impl InjectionStats {
    /// The statistics as plain text (what `rflysat stats` prints).
    pub fn text(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "{} ({}): injection at {:.3} s ({}), window {:.1} s",
            self.path, self.kind, self.injection_t_s, self.injection_source, self.window_s
        );
        let _ = writeln!(
            o,
            "{:<8} {:>7} {:>6} {:>10} {:>10} {:>7} {:>6}  band shares (0..Nyquist)",
            "channel", "rate_hz", "n", "pre_std", "post_std", "rise", "lag1"
        );
        for c in &self.channels {
            let mark = if Some(&c.name) == self.faulted.as_ref() {
                " *"
            } else {
                ""
            };
            let bands: Vec<String> = c.bands.iter().map(|b| format!("{:.2}", b.2)).collect();
            let _ = writeln!(
                o,
                "{:<8} {:>7.1} {:>6} {:>10.4} {:>10.4} {:>7.1} {:>6.2}  {} {}{mark}",
                c.name,
                c.rate_hz,
                c.samples,
                c.pre_std,
                c.post_std,
                c.rise,
                c.lag1_autocorr,
                bands.join(" "),
                c.unit
            );
        }
        if self.channels.is_empty() {
            let _ = writeln!(o, "(no sensor channels in this log)");
        }
        if let Some(c) = self.faulted_channel() {
            let _ = writeln!(
                o,
                "faulted channel: {} noise std {:.4} {} (before {:.4})",
                c.name, c.post_std, c.unit, c.pre_std
            );
        }
        let r = &self.response;
        let _ = writeln!(
            o,
            "response ({}, {} samples): body-rate RMS {:.3} rad/s (before {:.3}; p q r {:.3} {:.3} {:.3}), \
             tilt mean {:.2}° max {:.2}°, velocity error RMS {:.3} max {:.3} m/s, \
             position error RMS {:.3} max {:.3} m",
            r.source,
            r.samples,
            r.rate_rms_radps,
            r.pre_rate_rms_radps,
            r.rate_rms_axes_radps[0],
            r.rate_rms_axes_radps[1],
            r.rate_rms_axes_radps[2],
            r.tilt_mean_deg,
            r.tilt_max_deg,
            r.vel_err_rms_mps,
            r.vel_err_max_mps,
            r.pos_err_rms_m,
            r.pos_err_max_m
        );
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_moving_mean_residual_removes_a_ramp_and_keeps_alternating_noise() {
        let ramp: Vec<f64> = (0..100).map(|i| 0.5 * i as f64).collect();
        let r = moving_mean_residual(&ramp, 25);
        assert_eq!(r.len(), 76);
        assert!(r.iter().all(|v| v.abs() < 1e-9));
        let alt: Vec<f64> = (0..100)
            .map(|i| 0.5 * i as f64 + if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = noise_std(&alt);
        // ±1 alternating minus its 25-sample mean (±1/25): std = 1 − 1/25 (to rounding).
        assert!((s - 0.96).abs() < 0.01, "{s}");
    }

    #[test]
    fn white_noise_spreads_evenly_and_a_sine_lands_in_its_band() {
        let mut rng = crate::sim::Rng::new(7, 1);
        let white: Vec<f64> = (0..4000).map(|_| rng.symmetric()).collect();
        let b = band_shares(&white, 100.0);
        assert_eq!(b.len(), SPECTRUM_BANDS);
        for (lo, hi, share) in &b {
            assert!((share - 0.25).abs() < 0.05, "{lo}–{hi} Hz: {share}");
        }
        let sine: Vec<f64> = (0..4000)
            .map(|i| math::sin(2.0 * std::f64::consts::PI * 40.0 * i as f64 / 100.0))
            .collect();
        let b = band_shares(&sine, 100.0);
        // 40 Hz at 100 Hz: Nyquist 50 Hz, last band 37.5–50 Hz.
        assert!(b[3].2 > 0.9, "{b:?}");
        assert!(lag1(&white).abs() < 0.05);
    }

    #[test]
    fn tilt_of_a_quaternion_and_of_euler_angles_agree() {
        let q = math::quat_from_euler(0.2, -0.1, 1.0);
        let c = q.quaternion().coords;
        let t = tilt_of_quaternion([c.w, c.x, c.y, c.z]);
        assert!((t - tilt_of_euler(0.2, -0.1)).abs() < 1e-12);
    }
}
