//! `results.json`: the assessed cases of a run, the input of every reporter.
//!
//! The file is `{"campaign": {...}, "cases": [...]}`. It holds no wall-clock data (timings
//! go to `run.json`), so the same campaign gives byte-identical results whatever `--jobs`,
//! and a run resumed after a crash equals an uninterrupted one. Field names are stable; each
//! is documented where it is defined. Units are SI and carried in the names.

pub mod comparison;
pub mod credibility;
pub mod detail;
pub mod fmea;
pub mod gates;
pub mod hold;
pub mod montecarlo;
pub mod outcome;
pub mod search;
pub mod stream;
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
/// every indicator). 3: a case's event log, plot series, hold profile and effective-check
/// evidence left results.json for the per-case file `flights/CASE.json` ([`detail`]), so the
/// file grows with the number of cases only (issue 18: 48 long cases had made a 13 MB
/// results.json); the file is compact JSON with one case per line, absent fields mean none /
/// empty, and each distinct fault list is written once (`fault_sets`, named by a case's
/// `fault_set`).
pub const RESULTS_FORMAT: u32 = 3;

/// The whole results file. Read from either layout: [`Results::write_json`]'s (fault lists
/// shared through `fault_sets`) or the plain serde one (faults inline in every case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ResultsFile")]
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

/// `x == 0.0` (either sign): a zero that results.json leaves out (read back as 0.0). Only for
/// fields whose zero means "nothing", e.g. no fall velocity without a fall.
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Everything assessed from a flown case. Absent when the case errored. Its optional and
/// list fields are left out of results.json when none / empty, and so are `detected` when
/// false and the fall figures when 0 (read back as such).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseAssessment {
    /// Time the first fault acted (s since the start), if one was injected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub injection_time_s: Option<f64>,
    /// End of the flight (s) and why it ended (`sequence_end`, `max_time`, `at_rest_after_crash`).
    pub end_time_s: f64,
    pub end_reason: String,
    /// Did the vehicle fall (crash)? Rule: see `crate::flight::outcome`. Always written
    /// (readers tell an assessed case by it).
    pub is_fall: bool,
    /// Which fall rule fired (`descent`, `impact`, `loss_of_control`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fall_rule: Option<String>,
    /// Time of the fall, s since the start, and since the injection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fall_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fall_time_since_injection_s: Option<f64>,
    /// The reference's FallVel (profust.md §6): max recorded N/E/D velocity component up to the
    /// fall, rounded to 2 decimals. Not the impact speed. Absent = 0 (no fall).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fall_vel_mps: f64,
    /// True speed at ground impact, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_speed_mps: Option<f64>,
    /// The reference's FallEnergy: ½·m·FallVel², rounded to 2 decimals (J). Absent = 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub fall_energy_j: f64,
    /// ½·m·impact_speed², J.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_energy_j: Option<f64>,
    /// `stable` / `shakes` / `drifts_off_track` / `failsafe_landing` / `lost_control_crashed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status_after_fault: Option<String>,
    /// Station and heading keeping after the injection, per second (absent without an
    /// injection); what the search criterion `hover` reads. A series that grows with the
    /// flight: kept in the record for the search, written to `flights/CASE.json` ([`detail`]),
    /// not to results.json (format 3).
    #[serde(default, skip_serializing)]
    pub hold: Option<hold::HoldProfile>,
    /// Whether every injected fault visibly acted (None when no fault was injected).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_effective: Option<bool>,
    /// One check per injected fault kind. The `evidence` text of an effective check is in
    /// `flights/CASE.json` only; an ineffective check keeps it here (the certification report's
    /// deviations quote it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub effect_checks: Vec<EffectCheck>,
    /// Whether the autopilot's estimator flagged a faulted sensor (absent = false), and when.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub detected: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detection_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub detections: Vec<DetectionRecord>,
    /// Failsafes the autopilot took: (kind, time s).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failsafes: Vec<(String, f64)>,
    /// Whether the case's steps completed as written, and every way they did not (what the
    /// `mission_completed` gate reads; absent for a flight assessed from a log).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission: Option<MissionCompletion>,
    /// Profust failure-safety score and level (reference-exact over the campaign's indicators).
    pub safety_score: f64,
    /// `unaffected` / `slight` / `serious` / `dangerous` / `disaster`.
    pub safety_level: SafetyLevel,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub indicator_scores: Vec<f64>,
    pub crash_score: f64,
    /// Crash probability (Eq. 5) with the fault's penalty `penalty_k` and the campaign's η.
    pub p_crash: f64,
    pub penalty_k: f64,
    pub eta: f64,
    /// Required MTBF per district × mitigation (Eq. 6).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mtbf_required_h: Vec<MtbfRow>,
    /// Claimed MTBF of the failed component (h), if the campaign states one, and whether the
    /// achieved P_elos meets the target in every district × mitigation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub claimed_mtbf_h: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elos_passed: Option<bool>,
    pub fmea: FmeaRecord,
    /// The flight's event log. Not written to results.json (format 3): it lives in the
    /// per-case file `flights/CASE.json` ([`detail`]); empty once moved there.
    #[serde(default, skip_serializing)]
    pub events: Vec<EventRecord>,
    /// Plot series (see `crate::assess::plots`); like `events`, kept in `flights/CASE.json`.
    #[serde(default, skip_serializing)]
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
    /// The case's faults (none: a fault-free flight). results.json writes each distinct list
    /// once, in `fault_sets`, and a case names its list by `fault_set` (see [`Results::write_json`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSummary>,
    /// The control sequence in legacy form, if it was given that way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legacy_sequence: Option<String>,
    /// `pass` / `fail` / `error` / `rig-error`.
    pub verdict: Verdict,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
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

/// The digest of a file as it was written: what the certification report cites, known
/// without reading the file back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenDigest {
    /// Lower-case hex SHA-256 of the bytes written.
    pub sha256: String,
    pub bytes: usize,
}

/// A writer that hashes and counts what passes through it.
struct HashingWriter<'a> {
    inner: &'a mut dyn std::io::Write,
    hasher: sha2::Sha256,
    bytes: usize,
}

impl std::io::Write for HashingWriter<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        use sha2::Digest;
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.bytes += n;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes the results file `path` atomically with `fill` (streaming: no copy of the whole
/// text in memory) and returns the digest of the bytes written.
pub fn write_results_file(
    path: &std::path::Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<WrittenDigest> {
    use sha2::Digest;
    let mut digest = None;
    crate::basics::fs::write_atomic_with(path, |w| {
        let mut h = HashingWriter {
            inner: w,
            hasher: sha2::Sha256::new(),
            bytes: 0,
        };
        fill(&mut h)?;
        let sha256 = h
            .hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        digest = Some(WrittenDigest {
            sha256,
            bytes: h.bytes,
        });
        Ok(())
    })?;
    digest.ok_or_else(|| std::io::Error::other("results.json: nothing was written"))
}

impl Results {
    /// Write `DIR/results.json` ([`Results::write_json`]) atomically, streaming (no copy of
    /// the whole text in memory), and return the digest of the bytes written.
    pub fn write_to_dir(&self, dir: &std::path::Path) -> std::io::Result<WrittenDigest> {
        write_results_file(&dir.join("results.json"), |w| self.write_json(w))
    }

    /// The bytes of results.json: compact JSON, one line for the campaign, one per case,
    /// search, family and fault list, and a final newline, so that the file stays small
    /// and a case is one `grep` away. A case's fault list is written once per distinct list
    /// in `fault_sets` (the seeds of a family share theirs) and the case names it by index
    /// (`fault_set`, last on the case's line); a fault-free case has neither.
    pub fn write_json(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut out = ResultsWriter::begin(w, &self.campaign)?;
        for c in &self.cases {
            out.case(c)?;
        }
        out.finish(&self.searches, &self.monte_carlo, self.twin.as_ref())
    }
}

/// results.json written as the run goes ([`Results::write_json`]'s bytes): the campaign line
/// first, then each case's line as it is handed over, then the fault lists, searches,
/// families and twin. It keeps only the distinct fault lists (the seeds of a family share
/// theirs), so `rflysat run` need not hold the cases' records to write the file.
pub struct ResultsWriter<'w> {
    w: &'w mut dyn std::io::Write,
    cases: usize,
    /// Distinct fault lists in order of first use, and their index keyed by their JSON text.
    sets: Vec<Vec<FaultSummary>>,
    index: std::collections::HashMap<String, usize>,
}

fn json<T: Serialize + ?Sized>(w: &mut dyn std::io::Write, v: &T) -> std::io::Result<()> {
    serde_json::to_writer(&mut *w, v).map_err(std::io::Error::other)
}

impl<'w> ResultsWriter<'w> {
    /// Writes the head of the file (the campaign line) and opens the `cases` array.
    pub fn begin(
        w: &'w mut dyn std::io::Write,
        campaign: &CampaignMeta,
    ) -> std::io::Result<ResultsWriter<'w>> {
        w.write_all(b"{\"campaign\":")?;
        json(w, campaign)?;
        w.write_all(b",\n\"cases\":[")?;
        Ok(ResultsWriter {
            w,
            cases: 0,
            sets: Vec::new(),
            index: std::collections::HashMap::new(),
        })
    }

    /// Cases written so far.
    pub fn cases(&self) -> usize {
        self.cases
    }

    /// Writes the next case's line: its fault list, if any, as the index of that list in
    /// `fault_sets` (`fault_set`, last on the line).
    pub fn case(&mut self, c: &CaseResult) -> std::io::Result<()> {
        let w = &mut *self.w;
        w.write_all(if self.cases == 0 { b"\n" } else { b",\n" })?;
        self.cases += 1;
        if c.faults.is_empty() {
            return json(w, c);
        }
        let key = serde_json::to_string(&c.faults).map_err(std::io::Error::other)?;
        let next = self.sets.len();
        let set = *self.index.entry(key).or_insert(next);
        if set == next {
            self.sets.push(c.faults.clone());
        }
        json(
            w,
            &CaseLineOut {
                case: &c.without_faults(),
                fault_set: Some(set),
            },
        )
    }

    /// Closes the `cases` array and writes the fault lists, searches, families and twin.
    pub fn finish(
        self,
        searches: &[search::SearchResult],
        monte_carlo: &[montecarlo::FamilyResult],
        twin: Option<&twin::TwinSummary>,
    ) -> std::io::Result<()> {
        fn lines<T: Serialize>(
            w: &mut dyn std::io::Write,
            key: &str,
            items: &[T],
        ) -> std::io::Result<()> {
            write!(w, ",\n\"{key}\":[")?;
            for (i, item) in items.iter().enumerate() {
                w.write_all(if i == 0 { b"\n" } else { b",\n" })?;
                json(w, item)?;
            }
            w.write_all(b"\n]")
        }
        let w = self.w;
        if self.cases == 0 {
            w.write_all(b"]")?;
        } else {
            w.write_all(b"\n]")?;
        }
        if !self.sets.is_empty() {
            lines(w, "fault_sets", &self.sets)?;
        }
        if !searches.is_empty() {
            lines(w, "searches", searches)?;
        }
        if !monte_carlo.is_empty() {
            // A family's case ids are left out when they are `FAMILY-sSEED` for its seeds (the
            // ids seeds: families get); the reader rebuilds them.
            let families: Vec<std::borrow::Cow<'_, montecarlo::FamilyResult>> = monte_carlo
                .iter()
                .map(|f| {
                    if !f.case_ids.is_empty() && f.case_ids == montecarlo::seed_ids(f) {
                        std::borrow::Cow::Owned(montecarlo::FamilyResult {
                            case_ids: vec![],
                            ..f.clone()
                        })
                    } else {
                        std::borrow::Cow::Borrowed(f)
                    }
                })
                .collect();
            lines(w, "monte_carlo", &families)?;
        }
        if let Some(t) = twin {
            w.write_all(b",\n\"twin\":")?;
            json(w, t)?;
        }
        w.write_all(b"}\n")
    }
}

impl CaseResult {
    /// The case without its fault list (what its results.json line carries besides
    /// `fault_set`); a shallow copy of everything else.
    fn without_faults(&self) -> CaseResult {
        CaseResult {
            faults: vec![],
            ..self.clone()
        }
    }
}

/// A case's line in results.json: the case without its faults, and the index of its fault
/// list in `fault_sets`.
#[derive(Serialize)]
struct CaseLineOut<'a> {
    #[serde(flatten)]
    case: &'a CaseResult,
    #[serde(skip_serializing_if = "Option::is_none")]
    fault_set: Option<usize>,
}

/// A case as read from results.json: `fault_set`, when given, names its fault list.
#[derive(Deserialize)]
struct CaseLineIn {
    #[serde(flatten)]
    case: CaseResult,
    #[serde(default)]
    fault_set: Option<usize>,
}

impl CaseLineIn {
    /// A case's line as [`CaseLineIn`] deserialises it, faster for the lines the writer
    /// writes: `fault_set`, when given, is the last key (`,"fault_set":N}`), and the case is
    /// parsed from the line directly (a `CaseResult` ignores the key it does not know), not
    /// through serde's `flatten`, which buffers the whole line once more. Any other line
    /// (the key elsewhere or more than once) goes through `flatten` as before.
    fn parse(text: &str) -> serde_json::Result<CaseLineIn> {
        const KEY: &str = "\"fault_set\":";
        // In JSON text `"fault_set":` can only be a key: a quote inside a string is escaped.
        let fault_set = match text.match_indices(KEY).map(|(i, _)| i).collect::<Vec<_>>()[..] {
            [] => None,
            [i] if i > 0 && text[..i].ends_with(',') && text.ends_with('}') => {
                match serde_json::from_str::<usize>(&text[i + KEY.len()..text.len() - 1]) {
                    Ok(n) => Some(n),
                    Err(_) => return serde_json::from_str(text),
                }
            }
            _ => return serde_json::from_str(text),
        };
        Ok(CaseLineIn {
            case: serde_json::from_str(text)?,
            fault_set,
        })
    }
}

/// results.json as written ([`Results::write_json`]) or as serde writes [`Results`].
#[derive(Deserialize)]
struct ResultsFile {
    campaign: CampaignMeta,
    cases: Vec<CaseLineIn>,
    #[serde(default)]
    fault_sets: Vec<Vec<FaultSummary>>,
    #[serde(default)]
    searches: Vec<search::SearchResult>,
    #[serde(default)]
    monte_carlo: Vec<montecarlo::FamilyResult>,
    #[serde(default)]
    twin: Option<twin::TwinSummary>,
}

impl TryFrom<ResultsFile> for Results {
    type Error = String;

    /// Resolves each case's `fault_set` and rebuilds the case ids a family left out; an index outside `fault_sets`, or a case with both a
    /// `fault_set` and its own `faults`, is an error naming the case.
    fn try_from(f: ResultsFile) -> Result<Results, String> {
        let sets = f.fault_sets;
        let cases = f
            .cases
            .into_iter()
            .map(|line| {
                let mut c = line.case;
                if let Some(i) = line.fault_set {
                    if !c.faults.is_empty() {
                        return Err(format!(
                            "case {}: both `faults` and `fault_set` given; expected one",
                            c.id
                        ));
                    }
                    c.faults = sets.get(i).cloned().ok_or_else(|| {
                        format!(
                            "case {}: fault_set {i} is not in fault_sets ({} lists)",
                            c.id,
                            sets.len()
                        )
                    })?;
                }
                Ok(c)
            })
            .collect::<Result<Vec<_>, String>>()?;
        let monte_carlo = montecarlo::with_seed_ids(f.monte_carlo);
        Ok(Results {
            campaign: f.campaign,
            cases,
            searches: f.searches,
            monte_carlo,
            twin: f.twin,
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
    /// `ended_by_fall`, `fell_during_sequence`, `link_lost_no_failsafe` or `command_refused`.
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
    /// Every way the flight fell short of the sequence, in time order; empty (and not
    /// written) = completed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub problems: Vec<MissionProblem>,
}

impl MissionCompletion {
    /// Every step completed as written.
    pub fn completed(&self) -> bool {
        self.problems.is_empty()
    }
}
