//! RflySim truth folders (`TrueData/`): the simulator's ground truth recorded by the Python
//! test runner, one row per loop iteration (README of the data set, §2).
//!
//! Conventions kept here: no header; the runner's artificial zero row is *not* in the files
//! (CSV row r is the runner's index r + 1); truth rows repeat because the truth arrives slower
//! than the loop; at rest on the pad z_D = −1.0267 m (UE4 map origin, not the take-off point).
//! HITL folders carry `true_timestmp.csv` (ms, PX4 boot clock = the ULog time axis), SITL
//! folders carry `truedata_gps.csv` instead and have no row times.

use super::LogError;
use crate::basics::diag::Diagnostic;
use std::path::{Path, PathBuf};

/// z_D of the vehicle at rest on the pad in every data-set case (m, NED, map origin).
pub const PAD_Z_M: f64 = -1.0267;

/// The truth of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthLog {
    /// The `TrueData` folder.
    pub dir: PathBuf,
    /// True NED velocity (m/s), one row per loop iteration.
    pub vel_ned_mps: Vec<[f64; 3]>,
    /// True NED position (m) relative to the map origin.
    pub pos_ned_m: Vec<[f64; 3]>,
    /// True body rates p, q, r (rad/s).
    pub rates_radps: Vec<[f64; 3]>,
    /// HITL: row time stamps, ms on the PX4 boot clock.
    pub stamps_ms: Option<Vec<f64>>,
    /// SITL: latitude (deg), longitude (deg), altitude (m).
    pub gps: Option<Vec<[f64; 3]>>,
}

impl TruthLog {
    /// Number of rows N.
    pub fn rows(&self) -> usize {
        self.vel_ned_mps.len()
    }

    /// True for a HITL folder (rows carry time stamps).
    pub fn has_stamps(&self) -> bool {
        self.stamps_ms.is_some()
    }

    /// Height above the pad (m) of row r: the first row's z minus z_r.
    pub fn alt_above_start_m(&self, r: usize) -> f64 {
        self.pos_ned_m[0][2] - self.pos_ned_m[r][2]
    }
}

/// The `TrueData` folder of `path`: `path` itself if it holds `truedata_vel.csv`, else
/// `path/TrueData`.
pub fn truedata_dir(path: &Path) -> Option<PathBuf> {
    if path.join("truedata_vel.csv").is_file() {
        Some(path.to_path_buf())
    } else if path.join("TrueData").join("truedata_vel.csv").is_file() {
        Some(path.join("TrueData"))
    } else {
        None
    }
}

/// Parses a headerless numeric CSV with exactly `cols` columns per row.
pub fn parse_rows<const C: usize>(file: &Path, text: &str) -> Result<Vec<[f64; C]>, Diagnostic> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let mut row = [0.0; C];
        let mut col = 1;
        let mut n = 0;
        for cell in line.split(',') {
            if n == C {
                return Err(Diagnostic::new(
                    file,
                    i + 1,
                    col,
                    format!("expected {C} comma-separated numbers, found more"),
                ));
            }
            row[n] = cell.trim().parse::<f64>().map_err(|_| {
                Diagnostic::new(
                    file,
                    i + 1,
                    col,
                    format!("expected a number, found `{cell}`"),
                )
            })?;
            n += 1;
            col += cell.len() + 1;
        }
        if n < C {
            return Err(Diagnostic::new(
                file,
                i + 1,
                line.len() + 1,
                format!("expected {C} comma-separated numbers, found {n}"),
            ));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// The texts of one truth folder's CSV files, as read (or as a fuzzer makes them).
#[derive(Debug, Clone, Default)]
pub struct TruthTexts {
    /// `truedata_vel.csv`.
    pub vel: String,
    /// `truedata_pos.csv`.
    pub pos: String,
    /// `truedata_ang.csv`.
    pub ang: String,
    /// `true_timestmp.csv` (HITL folders only).
    pub stamps: Option<String>,
    /// `truedata_gps.csv` (SITL folders only).
    pub gps: Option<String>,
}

/// Reads a truth folder (a `TrueData` folder or a case folder holding one).
pub fn read_truedata(path: &Path) -> Result<TruthLog, LogError> {
    let dir = truedata_dir(path).ok_or_else(|| {
        LogError::new(
            path,
            "expected a TrueData folder (truedata_vel.csv, truedata_pos.csv, truedata_ang.csv) or a case folder holding one",
        )
    })?;
    let read = |name: &str| super::read_text_log(&dir.join(name), "a TrueData CSV");
    let optional = |name: &str| {
        let p = dir.join(name);
        if p.is_file() {
            read(name).map(Some)
        } else {
            Ok(None)
        }
    };
    let texts = TruthTexts {
        vel: read("truedata_vel.csv")?,
        pos: read("truedata_pos.csv")?,
        ang: read("truedata_ang.csv")?,
        stamps: optional("true_timestmp.csv")?,
        gps: optional("truedata_gps.csv")?,
    };
    parse_truedata(dir, &texts)
}

/// Parses the CSV texts of the truth folder `dir` (named in messages) and checks that every
/// file has one row per loop iteration and that time stamps do not decrease.
pub fn parse_truedata(dir: PathBuf, texts: &TruthTexts) -> Result<TruthLog, LogError> {
    let csv3 = |name: &str, text: &str| parse_rows::<3>(&dir.join(name), text);
    let vel = csv3("truedata_vel.csv", &texts.vel)?;
    let pos = csv3("truedata_pos.csv", &texts.pos)?;
    let ang = csv3("truedata_ang.csv", &texts.ang)?;
    let stamps_path = dir.join("true_timestmp.csv");
    let stamps = match &texts.stamps {
        Some(t) => Some(
            parse_rows::<1>(&stamps_path, t)?
                .into_iter()
                .map(|r| r[0])
                .collect::<Vec<_>>(),
        ),
        None => None,
    };
    let gps = match &texts.gps {
        Some(t) => Some(csv3("truedata_gps.csv", t)?),
        None => None,
    };
    let n = vel.len();
    if n < 2 {
        return Err(LogError::new(
            dir.join("truedata_vel.csv"),
            format!("expected at least 2 rows, found {n}"),
        ));
    }
    let check = |name: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(LogError::new(
                dir.join(name),
                format!(
                    "has {len} rows but truedata_vel.csv has {n}: every TrueData file must have one row per loop iteration"
                ),
            ))
        }
    };
    check("truedata_pos.csv", pos.len())?;
    check("truedata_ang.csv", ang.len())?;
    if let Some(s) = &stamps {
        check("true_timestmp.csv", s.len())?;
        if let Some(i) = s.windows(2).position(|w| w[1] < w[0]) {
            return Err(LogError::new(
                &stamps_path,
                format!(
                    "line {}: time stamps must not decrease ({} after {})",
                    i + 2,
                    s[i + 1],
                    s[i]
                ),
            ));
        }
    }
    if let Some(g) = &gps {
        check("truedata_gps.csv", g.len())?;
    }
    Ok(TruthLog {
        dir,
        vel_ned_mps: vel,
        pos_ned_m: pos,
        rates_radps: ang,
        stamps_ms: stamps,
        gps,
    })
}
