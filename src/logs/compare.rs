//! Simulated-vs-real comparison of one data-set case: does the simulated flight end the way
//! the real one did (fall or no fall), and how credible is its pre-fault tracking (Eq. 7)?

pub use crate::results::credibility::CredibilitySummary;

use super::LogError;
use super::credibility::{CompareOptions, Metric, TrackCredibility, compare_tracks};
use super::offline::{OfflineOptions, assess_log};
use super::track::{Track, read_track};
use crate::campaign::{Campaign, CredibilityMetric, CredibilitySettings};
use crate::results::{AxisCredibilityRecord, CaseCredibility};
use crate::trace::{EventKind, TraceEvent, TraceRow, TraceSink};
use serde::Serialize;
use std::path::Path;

/// The comparison of a simulated flight with its real log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutcomeComparison {
    pub sim_is_fall: bool,
    pub real_is_fall: bool,
    /// Both fell or neither did.
    pub fall_agrees: bool,
    /// Eq. 7 on the tracking error from the arm to the real injection time.
    pub pre_fault: Option<TrackCredibility>,
    /// Why `pre_fault` is missing (no setpoint, no overlap…).
    pub pre_fault_note: Option<String>,
}

/// Compares a simulated flight (its track and whether it fell) with the real log at `real`
/// (a ULog, truth folder or case folder). The credibility window ends at the real flight's
/// injection (its marker, or the schedule for a truth folder).
pub fn compare_outcome(
    sim: &Track,
    sim_is_fall: bool,
    real: &Path,
    opt: &CompareOptions,
) -> Result<OutcomeComparison, LogError> {
    let real_assessment = assess_log(real, &OfflineOptions::default())?;
    let real_track = read_track(real)?;
    let mut window = opt.clone();
    if let Some(tf) = real_track.fault_t_s {
        window.to_s = Some(window.to_s.map_or(tf, |t| t.min(tf)));
    }
    let (pre_fault, pre_fault_note) = match compare_tracks(sim, &real_track, &window) {
        Ok(c) => (Some(c), None),
        Err(e) => (None, Some(e.message)),
    };
    Ok(OutcomeComparison {
        sim_is_fall,
        real_is_fall: real_assessment.case.is_fall,
        fall_agrees: sim_is_fall == real_assessment.case.is_fall,
        pre_fault,
        pre_fault_note,
    })
}

/// Collects a SIL flight's track while it flies (a [`TraceSink`]): times since the arm, true
/// position and velocity, the position setpoint, and the first injection. Rows before the
/// arm are left out, as a real log's track starts at its arm.
#[derive(Debug, Clone)]
pub struct TrackSink {
    armed_t_s: Option<f64>,
    track: Track,
}

impl Default for TrackSink {
    fn default() -> Self {
        TrackSink {
            armed_t_s: None,
            track: Track {
                kind: "sil",
                t_s: Vec::new(),
                pos_ned_m: Vec::new(),
                vel_ned_mps: Vec::new(),
                sp_ned_m: Vec::new(),
                fault_t_s: None,
                arm_source: "arm event",
            },
        }
    }
}

impl TrackSink {
    /// The track flown (empty if the vehicle never armed).
    pub fn into_track(self) -> Track {
        self.track
    }
}

impl TraceSink for TrackSink {
    fn row(&mut self, row: &TraceRow) {
        let Some(ta) = self.armed_t_s else { return };
        let tr = &mut self.track;
        tr.t_s.push(row.t_s - ta);
        tr.pos_ned_m.push(row.pos_ned_m);
        tr.vel_ned_mps.push(row.vel_ned_mps);
        tr.sp_ned_m.push(row.sp_pos_ned_m);
    }

    fn event(&mut self, ev: &TraceEvent) {
        match ev.kind {
            EventKind::Armed if self.armed_t_s.is_none() => self.armed_t_s = Some(ev.t_s),
            EventKind::FaultInjected { .. } if self.track.fault_t_s.is_none() => {
                self.track.fault_t_s = self.armed_t_s.map(|ta| ev.t_s - ta);
            }
            _ => {}
        }
    }
}

/// Status of a [`CaseCredibility`] whose log is absent.
pub const REAL_LOG_NOT_FOUND: &str = "real log not found";

/// The credibility entry of one SIL case against its real log: `written` is the log as the
/// campaign names it, `path` where it resolves to. Never fails: a missing or unreadable log
/// gives an entry that says so.
pub fn case_credibility(
    sim: &Track,
    sim_is_fall: bool,
    written: &str,
    path: &Path,
    settings: &CredibilitySettings,
) -> CaseCredibility {
    let opt = CompareOptions {
        metric: match settings.metric {
            CredibilityMetric::Mean => Metric::Mean,
            CredibilityMetric::Std => Metric::Std,
        },
        threshold_percent: settings.threshold_percent,
        mapping_coefficient: settings.mapping_coefficient,
        from_s: settings.from_s,
        ..CompareOptions::default()
    };
    let mut c = CaseCredibility {
        real_log: written.to_string(),
        status: "compared".into(),
        note: None,
        sim_is_fall,
        real_is_fall: None,
        fall_agrees: None,
        metric: match settings.metric {
            CredibilityMetric::Mean => "mean",
            CredibilityMetric::Std => "std",
        }
        .into(),
        threshold_percent: settings.threshold_percent,
        mapping_coefficient: settings.mapping_coefficient,
        window_s: None,
        samples: 0,
        axes: Vec::new(),
        eta_overall: None,
        passed: None,
    };
    if !path.exists() {
        c.status = REAL_LOG_NOT_FOUND.into();
        c.note = Some(format!("{written}: no such file or folder"));
        return c;
    }
    let cmp = match compare_outcome(sim, sim_is_fall, path, &opt) {
        Ok(x) => x,
        Err(e) => {
            c.status = "real log unreadable".into();
            c.note = Some(e.message);
            return c;
        }
    };
    c.real_is_fall = Some(cmp.real_is_fall);
    c.fall_agrees = Some(cmp.fall_agrees);
    c.note = cmp.pre_fault_note;
    if let Some(t) = cmp.pre_fault {
        c.window_s = Some(t.window_s);
        c.samples = t.samples;
        c.axes = t
            .axes
            .iter()
            .map(|a| {
                let (sim_m, real_m) = match opt.metric {
                    Metric::Mean => (a.sim.mean, a.real.mean),
                    Metric::Std => (a.sim.std_dev, a.real.std_dev),
                };
                AxisCredibilityRecord {
                    axis: a.axis.to_string(),
                    sim_m,
                    real_m,
                    eta: a.result.as_ref().map(|r| r.credibility),
                    passed: a.result.as_ref().map(|r| r.passed),
                }
            })
            .collect();
        let overall = c.axes.iter().find(|a| a.axis == "overall");
        c.eta_overall = overall.and_then(|a| a.eta);
        c.passed = overall.and_then(|a| a.passed);
    }
    c
}

/// The credibility entry of `case_id` in `campaign` (its real log resolved against the
/// campaign file's folder), or `None` when the campaign gives that case no real log.
pub fn campaign_case_credibility(
    campaign: &Campaign,
    case_id: &str,
    sim: &Track,
    sim_is_fall: bool,
) -> Option<CaseCredibility> {
    let cc = campaign.credibility.as_ref()?;
    let written = cc.real_logs.get(case_id)?;
    let dir = campaign.source.parent().unwrap_or(Path::new(""));
    Some(case_credibility(
        sim,
        sim_is_fall,
        written,
        &dir.join(written),
        &cc.settings,
    ))
}

/// Does the campaign give `case_id` a real log (so its track must be collected)?
pub fn wants_track(campaign: &Campaign, case_id: &str) -> bool {
    campaign
        .credibility
        .as_ref()
        .is_some_and(|c| c.real_logs.contains_key(case_id))
}
