//! `results.json`: the assessed cases of a run, the input of every reporter.
//!
//! The file is `{"campaign": {...}, "cases": [...]}`. It holds no wall-clock data (timings
//! go to `run.json`), so the same campaign gives byte-identical results whatever `--jobs`,
//! and a run resumed after a crash equals an uninterrupted one. Field names are stable; each
//! is documented where it is defined. Units are SI and carried in the names.

pub mod comparison;
pub mod credibility;
pub mod fmea;
pub mod gates;
pub mod hold;
pub mod montecarlo;
pub mod outcome;
pub mod search;
pub mod twin;

/// Vocabulary of the campaign and case that results carry, re-exported so that reporters name
/// it through the results they render (`report` depends on `results` alone).
pub use crate::campaign::{FallRuleKind, SafetyLevel};
pub use crate::case::Mode;

use crate::campaign::{Assessment, Density, Elos, Gates, TraceItem};
use crate::fault::{EffectCheck, FaultKind};
use serde::{Deserialize, Serialize};

/// The verdict of one case against the campaign's gates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Every gate held.
    Pass,
    /// At least one gate failed.
    Fail,
    /// The case could not be flown or assessed (bad case, simulator error): no evidence.
    Error,
    /// The rig failed (link lost, no answer): infrastructure, never pass or fail.
    RigError,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::Error => "error",
            Verdict::RigError => "rig-error",
        }
    }
}

/// Version of the results format. 2: an indicator may carry `reference: mission` (the default
/// indicators measure deviation from the mission's command; the health plot is weighted over
/// every indicator).
pub const RESULTS_FORMAT: u32 = 2;

/// The whole results file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    pub campaign: CampaignMeta,
    /// One entry per planned case, in campaign order.
    pub cases: Vec<CaseResult>,
    /// Safety-margin searches (`search:` blocks), one per search × frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub searches: Vec<search::SearchResult>,
    /// Monte Carlo aggregates, one per case family of several seeds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub monte_carlo: Vec<montecarlo::FamilyResult>,
    /// The twin comparison (`rflysat run --twin`): each case flown by the built-in autopilot
    /// and by PX4 SITL; evidence, the `cases` gate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub twin: Option<twin::TwinSummary>,
}

/// What was run: enough to identify, trace and reproduce it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignMeta {
    pub results_format: u32,
    pub id: String,
    pub name: String,
    pub description: String,
    /// The campaign file as given on the command line.
    pub source: String,
    /// SHA-256 of the campaign file's bytes.
    pub source_sha256: String,
    pub rflysat_version: String,
    /// Fault catalog name (or path) the campaign used.
    pub catalog: String,
    pub requirements: Vec<TraceItem>,
    pub hazards: Vec<TraceItem>,
    pub densities: Vec<Density>,
    pub mitigations: Vec<f64>,
    pub elos: Elos,
    pub assessment: Assessment,
    pub gates: Gates,
    /// `--filter` expression, if the run was filtered.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<String>,
    /// `--shard K/N`, if the run was a shard.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<String>,
    /// Cases the campaign expands to, and how many of them this run selected.
    pub cases_in_campaign: usize,
    pub cases_selected: usize,
    /// The command that reproduces this run (without output or parallelism options).
    pub reproduce: String,
}

/// One fault of a case, as reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultSummary {
    /// Decimal RflySim ID, if the fault was given by ID.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<u32>,
    /// Hex spelling of the ID (`1E298`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hex: Option<String>,
    /// Catalog name (ID faults), the kind (kind faults), or the campaign's `name:`.
    pub name: String,
    /// The name the campaign gave the fault (its key under `faults:`), which the reports show
    /// first, as the user wrote it; absent for a fault no campaign entry names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key: Option<String>,
    /// The typed effects the simulator applied.
    pub effects: Vec<FaultKind>,
    /// The floats as the ID carried them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<f64>,
    pub penalty_k: f64,
}

/// A gate a case broke.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GateFailure {
    /// Gate name as in the campaign (`no_fall`, `min_safety_score`, ...).
    pub gate: String,
    /// What broke it, with the numbers.
    pub message: String,
}

/// The estimator flagging a sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionRecord {
    pub sensor: String,
    pub reason: String,
    pub t_s: f64,
}

/// One row of the MTBF-required table (Eq. 6) for this case's failure mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MtbfRow {
    /// District name.
    pub district: String,
    /// ρ_peo, people/m².
    pub density_per_m2: f64,
    /// P_mit.
    pub mitigation: f64,
    /// Least MTBF (hours) keeping P_elos ≤ P_clos.
    pub hours: f64,
    /// Achieved P_elos (per flight hour) at the claimed MTBF, if one is claimed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_elos: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub passed: Option<bool>,
}

/// The FMEA row of the case's failure mode (paper Tables II–IV).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FmeaRecord {
    pub component: String,
    pub failure_mode: String,
    /// What the simulation showed.
    pub effect: String,
    pub o: u8,
    pub s: u8,
    pub d: u8,
    /// Where O and D came from (`catalog`, `campaign`, `mtbf`, `autopilot_detection`, `default`).
    pub o_source: String,
    pub d_source: String,
    pub rpn: u32,
    /// G / Y / R (Table III).
    pub risk_level: String,
    /// H / M / L (Table IV).
    pub action_priority: String,
}

/// A trace event, for the report's event log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventRecord {
    pub t_s: f64,
    pub event: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub detail: String,
}

/// Series for the report's plots, decimated (see [`crate::assess::plots`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PlotSeries {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    pub alt_m: Vec<f64>,
    /// NED velocity components, m/s.
    pub vel_n_mps: Vec<f64>,
    pub vel_e_mps: Vec<f64>,
    pub vel_d_mps: Vec<f64>,
    pub roll_deg: Vec<f64>,
    pub pitch_deg: Vec<f64>,
    pub yaw_deg: Vec<f64>,
    /// Rotor speeds per motor, rad/s.
    pub rotor_speed_radps: Vec<Vec<f64>>,
    /// The profust real-time health series the score measured (its indicators combined with
    /// the score's weights), with its times.
    pub profust_t_s: Vec<f64>,
    pub profust_h: Vec<f64>,
}

/// Everything assessed from a flown case. Absent when the case errored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseAssessment {
    /// Time the first fault acted (s since the start), if one was injected.
    pub injection_time_s: Option<f64>,
    /// End of the flight (s) and why it ended (`sequence_end`, `max_time`, `at_rest_after_crash`).
    pub end_time_s: f64,
    pub end_reason: String,
    /// Did the vehicle fall (crash)? Rule: see `crate::flight::outcome`.
    pub is_fall: bool,
    /// Which fall rule fired (`descent`, `impact`, `loss_of_control`).
    pub fall_rule: Option<String>,
    /// Time of the fall, s since the start, and since the injection.
    pub fall_time_s: Option<f64>,
    pub fall_time_since_injection_s: Option<f64>,
    /// The reference's FallVel (profust.md §6): max recorded N/E/D velocity component up to the
    /// fall, rounded to 2 decimals. Not the impact speed.
    pub fall_vel_mps: f64,
    /// True speed at ground impact, m/s.
    pub impact_speed_mps: Option<f64>,
    /// The reference's FallEnergy: ½·m·FallVel², rounded to 2 decimals (J).
    pub fall_energy_j: f64,
    /// ½·m·impact_speed², J.
    pub impact_energy_j: Option<f64>,
    /// `stable` / `shakes` / `drifts_off_track` / `failsafe_landing` / `lost_control_crashed`.
    pub status_after_fault: Option<String>,
    /// Station and heading keeping after the injection, per second (absent without an
    /// injection); what the search criterion `hover` reads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<hold::HoldProfile>,
    /// Whether every injected fault visibly acted (None when no fault was injected).
    pub fault_effective: Option<bool>,
    pub effect_checks: Vec<EffectCheck>,
    /// Whether the autopilot's estimator flagged a faulted sensor, and when.
    pub detected: bool,
    pub detection_time_s: Option<f64>,
    pub detections: Vec<DetectionRecord>,
    /// Failsafes the autopilot took: (kind, time s).
    pub failsafes: Vec<(String, f64)>,
    /// Whether the case's steps completed as written, and every way they did not (what the
    /// `mission_completed` gate reads; absent for a flight assessed from a log).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission: Option<MissionCompletion>,
    /// Profust failure-safety score and level (reference-exact over the campaign's indicators).
    pub safety_score: f64,
    /// `unaffected` / `slight` / `serious` / `dangerous` / `disaster`.
    pub safety_level: SafetyLevel,
    pub indicator_scores: Vec<f64>,
    pub crash_score: f64,
    /// Crash probability (Eq. 5) with the fault's penalty `penalty_k` and the campaign's η.
    pub p_crash: f64,
    pub penalty_k: f64,
    pub eta: f64,
    /// Required MTBF per district × mitigation (Eq. 6).
    pub mtbf_required_h: Vec<MtbfRow>,
    /// Claimed MTBF of the failed component (h), if the campaign states one, and whether the
    /// achieved P_elos meets the target in every district × mitigation.
    pub claimed_mtbf_h: Option<f64>,
    pub elos_passed: Option<bool>,
    pub fmea: FmeaRecord,
    pub events: Vec<EventRecord>,
    /// Plot series (omitted for large campaigns, see `crate::assess::plots`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plots: Option<PlotSeries>,
    /// The SIL flight against the case's real flight log (campaign `credibility:` /
    /// case `real_log:`), when the campaign gives one for this case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub credibility: Option<CaseCredibility>,
}

/// Credibility of one SIL case against its real flight log: does it end the same way (fall /
/// no fall), and how close is its pre-fault tracking error (paper Eq. 7, time-aligned at the
/// arm, compared up to the real injection)?
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseCredibility {
    /// The real log as the campaign names it (relative to the campaign file).
    pub real_log: String,
    /// `compared`, `real log not found` or `real log unreadable`.
    pub status: String,
    /// Why something is missing (unreadable log, no setpoint, no overlap…).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    pub sim_is_fall: bool,
    /// Whether the real flight fell (the SIL fall rules on the log's samples).
    pub real_is_fall: Option<bool>,
    pub fall_agrees: Option<bool>,
    /// `mean` or `std` of the tracking error.
    pub metric: String,
    /// K_p (percent) and K_e of Eq. 7.
    pub threshold_percent: f64,
    pub mapping_coefficient: f64,
    /// Compared window, seconds since the arm, and grid points in it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_s: Option<(f64, f64)>,
    pub samples: usize,
    /// η per axis (`north`, `east`, `down`) and `overall` (‖e‖).
    pub axes: Vec<AxisCredibilityRecord>,
    /// η of the overall tracking error (0–1), and whether it reaches the pass mark (60 %).
    pub eta_overall: Option<f64>,
    pub passed: Option<bool>,
}

/// One axis of [`CaseCredibility`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisCredibilityRecord {
    pub axis: String,
    /// The metric of the simulated and real tracking errors (m).
    pub sim_m: f64,
    pub real_m: f64,
    /// η (0–1); `None` where Eq. 7 is undefined (real metric 0).
    pub eta: Option<f64>,
    pub passed: Option<bool>,
}

/// One case's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Position of the case in the campaign's expansion (merges restore campaign order by it).
    pub index: usize,
    pub id: String,
    /// Content hash of the case (see `crate::campaign::hash`).
    pub hash: String,
    pub seed: u64,
    pub mode: Mode,
    pub frame: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub traces: Vec<String>,
    pub faults: Vec<FaultSummary>,
    /// The control sequence in legacy form, if it was given that way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legacy_sequence: Option<String>,
    /// `pass` / `fail` / `error` / `rig-error`.
    pub verdict: Verdict,
    pub gate_failures: Vec<GateFailure>,
    /// Why the case errored (verdict `error` or `rig-error`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Rig the case ran on (HIL), and earlier attempts on failed rigs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attempts: Vec<String>,
    /// Set by `rflysat merge` when the case ran more than once with different verdicts
    /// (e.g. a rig error, then a pass on retry).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub flaky: bool,
    /// The autopilot the HIL case flew against and what its last attempt left behind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_run: Option<RigRun>,
    #[serde(flatten)]
    pub assessment: Option<CaseAssessment>,
}

/// One attempt of a HIL case on a rig: the autopilot as it reported itself (AUTOPILOT_VERSION),
/// files kept from it, and measured costs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RigRun {
    /// Firmware version the autopilot reported (e.g. `1.15.0-dev` for PX4 v1.15.0-dev),
    /// and the first 8 bytes of its git hash in hex.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub firmware_version: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub firmware_git_hash: Option<String>,
    /// Files kept from the attempt (PX4's console, its ULog), relative to the output directory.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub artifacts: Vec<String>,
    /// PX4 started by rflysat: wall time from its start to its connection, s, and the CPU
    /// time it used over the attempt, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub px4_startup_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub px4_cpu_s: Option<f64>,
    /// Simulated seconds flown and wall seconds the flight took (the attempt's real-time
    /// factor is their ratio).
    pub sim_s: f64,
    pub wall_s: f64,
    /// Lockstep steps before the autopilot's first output, and steps taken without a reply.
    pub preroll_steps: u64,
    pub missed_replies: u64,
    /// Autopilot parameters set before arming, as the autopilot confirmed them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<ParamRecord>,
    /// The parameter that could not be set (not written: the case's error says it).
    #[serde(skip)]
    pub param_failed: Option<String>,
}

/// A parameter as the autopilot confirmed it (for the attempt's record).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamRecord {
    pub name: String,
    pub value: f64,
    /// `int32` or `float`, as the autopilot reported the parameter.
    #[serde(rename = "type")]
    pub kind: String,
    /// Simulated time the confirming PARAM_VALUE arrived, s.
    pub confirmed_t_s: f64,
}

impl Results {
    /// Write `DIR/results.json` (pretty, trailing newline) atomically, streaming (no copy of
    /// the whole text in memory).
    pub fn write_to_dir(&self, dir: &std::path::Path) -> std::io::Result<()> {
        use std::io::Write;
        crate::basics::fs::write_atomic_with(&dir.join("results.json"), |w| {
            serde_json::to_writer_pretty(&mut *w, self).map_err(std::io::Error::other)?;
            w.write_all(b"\n")
        })
    }
}

/// Small builders for tests and examples: a plausible assessment with the given outcome.
pub mod sample {
    use super::*;

    /// An assessment with the given fall flag, score and level; other fields neutral.
    pub fn assessment(
        is_fall: bool,
        safety_score: f64,
        safety_level: SafetyLevel,
    ) -> CaseAssessment {
        CaseAssessment {
            injection_time_s: Some(10.0),
            end_time_s: 20.0,
            end_reason: "sequence_end".into(),
            is_fall,
            fall_rule: is_fall.then(|| "descent".to_string()),
            fall_time_s: is_fall.then_some(12.0),
            fall_time_since_injection_s: is_fall.then_some(2.0),
            fall_vel_mps: if is_fall { 5.2 } else { 0.3 },
            impact_speed_mps: is_fall.then_some(6.0),
            fall_energy_j: if is_fall { 20.48 } else { 0.0 },
            impact_energy_j: is_fall.then_some(27.3),
            status_after_fault: Some(
                if is_fall {
                    "lost_control_crashed"
                } else {
                    "stable"
                }
                .to_string(),
            ),
            hold: None,
            fault_effective: Some(true),
            effect_checks: vec![],
            detected: false,
            detection_time_s: None,
            detections: vec![],
            failsafes: vec![],
            mission: None,
            safety_score,
            safety_level,
            indicator_scores: vec![safety_score],
            crash_score: 0.1,
            p_crash: 0.5,
            penalty_k: 0.6,
            eta: 5.0,
            mtbf_required_h: vec![],
            claimed_mtbf_h: None,
            elos_passed: None,
            fmea: FmeaRecord {
                component: "motor".into(),
                failure_mode: "loss of efficiency".into(),
                effect: "test".into(),
                o: 3,
                s: if is_fall { 5 } else { 1 },
                d: 4,
                o_source: "catalog".into(),
                d_source: "catalog".into(),
                rpn: if is_fall { 60 } else { 12 },
                risk_level: if is_fall { "R" } else { "G" }.into(),
                action_priority: if is_fall { "H" } else { "L" }.into(),
            },
            events: vec![],
            plots: None,
            credibility: None,
        }
    }

    /// A case result with an assessment (or none, for errors).
    pub fn case(
        index: usize,
        id: &str,
        verdict: Verdict,
        assessment: Option<CaseAssessment>,
    ) -> CaseResult {
        CaseResult {
            index,
            id: id.to_string(),
            hash: format!("{:064x}", index + 1),
            seed: 1,
            mode: Mode::Sil,
            frame: "rflysim-quadx-default".into(),
            traces: vec![],
            faults: vec![],
            legacy_sequence: None,
            verdict,
            gate_failures: vec![],
            error: None,
            rig: None,
            attempts: vec![],
            flaky: false,
            rig_run: None,
            assessment,
        }
    }

    /// Campaign metadata with defaults.
    pub fn meta(id: &str, cases: usize) -> CampaignMeta {
        CampaignMeta {
            results_format: RESULTS_FORMAT,
            id: id.to_string(),
            name: id.to_string(),
            description: String::new(),
            source: format!("{id}.yaml"),
            source_sha256: "0".repeat(64),
            rflysat_version: env!("CARGO_PKG_VERSION").to_string(),
            catalog: "rflysim-default".into(),
            requirements: vec![],
            hazards: vec![],
            densities: vec![],
            mitigations: vec![],
            elos: Elos::default(),
            assessment: Assessment::default(),
            gates: Gates::default(),
            filter: None,
            shard: None,
            cases_in_campaign: cases,
            cases_selected: cases,
            reproduce: format!("rflysat run {id}.yaml"),
        }
    }
}

/// One way a flight's steps did not complete as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionProblem {
    /// When it showed (s since the start).
    pub t_s: f64,
    /// The step (index into the sequence) it concerns, if one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<usize>,
    /// `wait_until_timeout`, `land_not_completed`, `max_time_airborne`, `sequence_incomplete`,
    /// `ended_by_fall` or `link_lost_no_failsafe`.
    pub kind: String,
    pub detail: String,
}

/// Did the case's steps complete as written? Recorded by the flight loop (SIL and HIL); what
/// the `mission_completed` gate reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct MissionCompletion {
    /// Steps in the sequence, and how many of them completed as written (a `wait_until` that
    /// timed out let the sequence go on but does not count).
    pub steps: usize,
    pub steps_completed: usize,
    /// Every way the flight fell short of the sequence, in time order; empty = completed.
    pub problems: Vec<MissionProblem>,
}

impl MissionCompletion {
    /// Every step completed as written.
    pub fn completed(&self) -> bool {
        self.problems.is_empty()
    }
}
