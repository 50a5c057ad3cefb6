//! Per-case flight detail beside `results.json`: `DIR/flights/CASE.json` holds a flown case's
//! event log, plot series and hold profile, which grow with the flight, and its effect checks
//! with their evidence text, so `results.json` keeps only what grows with the number of cases
//! (verdicts, assessment fields, small summaries).
//!
//! The executor writes the file when the case is assessed and drops the detail from the
//! record it keeps; the reporters read it back for the cases they show in full (the event
//! log of a failing case in `junit.xml`, the plots of the failing and worst cases in
//! `report.html`). A missing or unreadable file means "no detail", never a wrong report.

use super::{EventRecord, PlotSeries, hold::HoldProfile};
use crate::fault::EffectCheck;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Folder of the per-case files, inside the output directory.
pub const FLIGHTS_DIR: &str = "flights";

/// A flown case's detail.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseDetail {
    pub id: String,
    pub events: Vec<EventRecord>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plots: Option<PlotSeries>,
    /// Station and heading keeping after the injection (see [`HoldProfile`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<HoldProfile>,
    /// The effect checks with every evidence text (results.json keeps an ineffective
    /// check's only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub effect_checks: Vec<EffectCheck>,
}

/// `flights_dir/ID.json`, the id made file-safe.
pub fn path(flights_dir: &Path, id: &str) -> PathBuf {
    flights_dir.join(format!("{}.json", crate::basics::ids::sanitize(id)))
}

impl CaseDetail {
    /// Writes the detail atomically (compact JSON, trailing newline).
    pub fn write(&self, flights_dir: &Path) -> std::io::Result<()> {
        use std::io::Write;
        std::fs::create_dir_all(flights_dir)?;
        crate::basics::fs::write_atomic_with(&path(flights_dir, &self.id), |w| {
            serde_json::to_writer(&mut *w, self).map_err(std::io::Error::other)?;
            w.write_all(b"\n")
        })
    }

    /// The detail of case `id`, if its file exists and reads.
    pub fn read(flights_dir: &Path, id: &str) -> Option<CaseDetail> {
        let bytes = std::fs::read(path(flights_dir, id)).ok()?;
        serde_json::from_slice::<CaseDetail>(&bytes)
            .ok()
            .filter(|d| d.id == id)
    }
}
