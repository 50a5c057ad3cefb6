//! A flight's trajectory as one time series, whatever the log kind: PX4 ULog, RflySim truth
//! folder, or an rflysat trace CSV (`rflysat fly --trace`). Times are seconds since the arm,
//! so two flights of the same sequence line up; positions are NED metres from the take-off
//! point (truth folders are shifted from the map origin to their first row).

use super::LogError;
use super::dataset::{self, SITL_POOLED_RATE_HZ};
use super::truedata::read_truedata;
use super::ulog::read_ulog;
use serde::Serialize;
use std::path::Path;

/// One trajectory, time-ordered.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Track {
    /// What was read, for reports (`ulog`, `truedata`, `trace`).
    pub kind: &'static str,
    /// Seconds since the arm.
    pub t_s: Vec<f64>,
    /// NED position from the take-off point (m).
    pub pos_ned_m: Vec<[f64; 3]>,
    /// NED velocity (m/s).
    pub vel_ned_mps: Vec<[f64; 3]>,
    /// Commanded position (m, same frame); NaN where none is known.
    pub sp_ned_m: Vec<[f64; 3]>,
    /// Fault injection, seconds since the arm, when known.
    pub fault_t_s: Option<f64>,
    /// Where the arm time came from (`arm command`, `first stamp`, `first row`…).
    pub arm_source: &'static str,
}

impl Track {
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Tracking error position − setpoint (m) of sample i; NaN without a setpoint.
    pub fn tracking_error(&self, i: usize) -> [f64; 3] {
        let (p, s) = (self.pos_ned_m[i], self.sp_ned_m[i]);
        [p[0] - s[0], p[1] - s[1], p[2] - s[2]]
    }

    /// The tracking error interpolated linearly at `t` (NaN outside the track, or where a
    /// neighbouring sample has no setpoint).
    pub fn tracking_error_at(&self, t: f64) -> [f64; 3] {
        let n = self.len();
        if n == 0 || !(t >= self.t_s[0] && t <= self.t_s[n - 1]) {
            return [f64::NAN; 3];
        }
        let j = self.t_s.partition_point(|&x| x <= t).clamp(1, n.max(2) - 1);
        let i = j - 1;
        if n == 1 || j >= n {
            return self.tracking_error(n - 1);
        }
        let (a, b) = (self.tracking_error(i), self.tracking_error(j));
        let dt = self.t_s[j] - self.t_s[i];
        let w = if dt > 0.0 {
            (t - self.t_s[i]) / dt
        } else {
            0.0
        };
        [0, 1, 2].map(|k| a[k] + w * (b[k] - a[k]))
    }
}

fn hold<T: Copy>(times: &[f64], values: &[T], t: f64) -> Option<T> {
    let j = times.partition_point(|&x| x <= t);
    (j > 0).then(|| values[j - 1])
}

/// Reads a track from a ULog (`.ulg`), a truth folder (or case folder), or a trace CSV.
pub fn read_track(path: &Path) -> Result<Track, LogError> {
    if path.is_dir() {
        return track_from_truedata(path);
    }
    if path.extension().is_some_and(|e| e == "ulg") {
        return track_from_ulog(path);
    }
    if path.extension().is_some_and(|e| e == "csv") {
        return track_from_trace_csv(path);
    }
    Err(LogError::new(
        path,
        "expected a PX4 ULog (.ulg), a TrueData folder or case folder, or a trace CSV (.csv)",
    ))
}

/// From a ULog: `vehicle_local_position` against the logged position setpoint, times from the
/// first arm command (else the first sample).
pub fn track_from_ulog(path: &Path) -> Result<Track, LogError> {
    let u = read_ulog(path)?;
    u.require_complete()?;
    if u.local_position.is_empty() {
        return Err(LogError::new(
            path,
            "the ULog has no vehicle_local_position samples",
        ));
    }
    let (t0, arm_source) = match u.first_arm_t_s() {
        Some(t) => (t, "arm command"),
        None => (u.local_position[0].t_s, "first sample"),
    };
    let sp_t: Vec<f64> = u.position_setpoint.iter().map(|s| s.t_s).collect();
    let sp_v: Vec<[f64; 3]> = u.position_setpoint.iter().map(|s| s.v).collect();
    let mut tr = Track {
        kind: "ulog",
        t_s: Vec::new(),
        pos_ned_m: Vec::new(),
        vel_ned_mps: Vec::new(),
        sp_ned_m: Vec::new(),
        fault_t_s: u.fault_marker_t_s().map(|t| t - t0),
        arm_source,
    };
    for s in &u.local_position {
        tr.t_s.push(s.t_s - t0);
        tr.pos_ned_m.push(s.pos_ned_m);
        tr.vel_ned_mps.push(s.vel_ned_mps);
        tr.sp_ned_m
            .push(hold(&sp_t, &sp_v, s.t_s).unwrap_or([f64::NAN; 3]));
    }
    Ok(tr)
}

/// From a truth folder: HITL rows are timed by their stamps (the first stamp is the arm),
/// SITL rows by the uniform rate of profust.md §7. The setpoint is the data set's control
/// sequence (from the set's `readme.txt`) when the folder is a data-set case.
pub fn track_from_truedata(path: &Path) -> Result<Track, LogError> {
    let truth = read_truedata(path)?;
    let n = truth.rows();
    let case_dir = if path.join("TrueData").is_dir() {
        path.to_path_buf()
    } else {
        path.parent().unwrap_or(path).to_path_buf()
    };
    let readme = dataset::readme_case_for(&case_dir);
    let t_s: Vec<f64> = match &truth.stamps_ms {
        Some(st) => st.iter().map(|&ms| (ms - st[0]) / 1000.0).collect(),
        None => {
            let f = match &readme {
                Some(c) if !dataset::ended_by_fall(&truth) && c.sequence.scheduled_s() > 0.0 => {
                    (n - 1) as f64 / c.sequence.scheduled_s()
                }
                _ => SITL_POOLED_RATE_HZ,
            };
            (0..n).map(|r| r as f64 / f).collect()
        }
    };
    let origin = truth.pos_ned_m[0];
    let pos: Vec<[f64; 3]> = truth
        .pos_ned_m
        .iter()
        .map(|p| [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]])
        .collect();
    let sp = t_s
        .iter()
        .map(|&t| {
            readme
                .as_ref()
                .and_then(|c| c.sequence.position_setpoint_at(t))
                .unwrap_or([f64::NAN; 3])
        })
        .collect();
    Ok(Track {
        kind: "truedata",
        t_s,
        pos_ned_m: pos,
        vel_ned_mps: truth.vel_ned_mps.clone(),
        sp_ned_m: sp,
        fault_t_s: readme.as_ref().map(|c| c.sequence.pre_fault_wait_s()),
        arm_source: if truth.has_stamps() {
            "first stamp"
        } else {
            "first row"
        },
    })
}

/// From a trace CSV written by `rflysat fly --trace`: columns `t_s`, `x_m`, `y_m`, `z_m`,
/// `vx_mps`, `vy_mps`, `vz_mps` and (optional) `sp_x_m`, `sp_y_m`, `sp_z_m`, found by header
/// name. The flight arms at its start, so times are taken as they are.
pub fn track_from_trace_csv(path: &Path) -> Result<Track, LogError> {
    let text = super::read_text_log(path, "a trace CSV")?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| LogError::new(path, "empty file: expected a trace CSV header"))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| LogError {
            path: path.to_path_buf(),
            at: Some((1, 1)),
            message: format!("expected a trace CSV header with a `{name}` column"),
        })
    };
    let cols = [
        need("t_s")?,
        need("x_m")?,
        need("y_m")?,
        need("z_m")?,
        need("vx_mps")?,
        need("vy_mps")?,
        need("vz_mps")?,
    ];
    let sp_cols = [col("sp_x_m"), col("sp_y_m"), col("sp_z_m")];
    let mut tr = Track {
        kind: "trace",
        t_s: Vec::new(),
        pos_ned_m: Vec::new(),
        vel_ned_mps: Vec::new(),
        sp_ned_m: Vec::new(),
        fault_t_s: None,
        arm_source: "first row",
    };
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
        let v: Vec<f64> = cols.iter().map(|&c| get(c)).collect::<Result<_, _>>()?;
        let sp = sp_cols.map(|c| c.map_or(Ok(f64::NAN), get));
        let sp = [sp[0].clone()?, sp[1].clone()?, sp[2].clone()?];
        tr.t_s.push(v[0]);
        tr.pos_ned_m.push([v[1], v[2], v[3]]);
        tr.vel_ned_mps.push([v[4], v[5], v[6]]);
        tr.sp_ned_m.push(sp);
    }
    if tr.is_empty() {
        return Err(LogError::new(path, "the trace has a header but no rows"));
    }
    if tr.t_s.windows(2).any(|w| w[1] < w[0] || w[1].is_nan()) {
        return Err(LogError::new(path, "`t_s` must not decrease"));
    }
    Ok(tr)
}
