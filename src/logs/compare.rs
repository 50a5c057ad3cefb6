//! Simulated-vs-real comparison of one data-set case: does the simulated flight end the way
//! the real one did (fall or no fall), and how credible is its pre-fault tracking (Eq. 7)?

use super::LogError;
use super::credibility::{CompareOptions, TrackCredibility, compare_tracks};
use super::offline::{OfflineOptions, assess_log};
use super::track::{Track, read_track};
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
