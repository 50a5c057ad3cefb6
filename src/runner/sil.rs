//! The SIL executor: fly a case in-process, assess it, check the gates.

use super::CaseExecutor;
use crate::assess::case::{AssessContext, assess};
use crate::assess::plots::{PlotPolicy, ReportSink};
use crate::campaign::Campaign;
use crate::case::Case;
use crate::flight::outcome::FlightOutcome;
use crate::flight::{self, FlightOptions};
use crate::logs::compare::{self, TrackSink};
use crate::logs::flight_ulog::{AssessmentColumns, FlightInfo, FlightUlogSink};
use crate::results::Verdict;
use crate::results::gates;
use crate::results::{CaseAssessment, CaseResult, FaultSummary};
use crate::trace::{Tee, TraceSink};
use std::path::{Path, PathBuf};

/// Flies SIL cases of one campaign.
pub struct SilExecutor<'a> {
    pub campaign: &'a Campaign,
    /// Case id → position in the campaign's expansion.
    index_of: CaseIndex<'a>,
    pub plots: PlotPolicy,
    pub options: FlightOptions,
    /// Where each flown case's ULog goes (`OUT/flights/`); `None` writes none.
    pub flights_dir: Option<PathBuf>,
    /// Where each assessed case's event log and plots go (`OUT/flights/CASE.json`, see
    /// [`crate::results::detail`]); `None` keeps them in the record.
    pub details_dir: Option<PathBuf>,
}

/// Moves the event log, plots and effective checks' evidence of an assessment into
/// `dir/CASE.json` (when `dir` is given), with a copy of the hold profile (a search reads it
/// from the record), so the record kept for results.json stays small.
pub fn keep_detail(dir: Option<&Path>, id: &str, a: &mut CaseAssessment) -> Result<(), String> {
    let Some(dir) = dir else { return Ok(()) };
    let d = crate::results::detail::CaseDetail {
        id: id.to_string(),
        events: std::mem::take(&mut a.events),
        plots: a.plots.take(),
        hold: a.hold.clone(),
        effect_checks: a.effect_checks.clone(),
    };
    for e in a.effect_checks.iter_mut().filter(|e| e.effective) {
        e.evidence.clear();
    }
    d.write(dir).map_err(|e| {
        format!(
            "flight detail {}: {e}",
            crate::results::detail::path(dir, id).display()
        )
    })
}

/// The ULog of case `id` in `dir`: `dir/ID.ulg` with the id made file-safe.
pub fn flight_ulog_path(dir: &Path, id: &str) -> PathBuf {
    dir.join(format!("{}.ulg", crate::basics::ids::sanitize(id)))
}

/// Starts the ULog of `case` (its faults from `catalog`) when `dir` is given; an error names
/// the file.
pub fn flight_ulog_sink(
    dir: Option<&Path>,
    campaign: &Campaign,
    case: &Case,
    recording_hz: f64,
) -> Result<Option<FlightUlogSink>, String> {
    let Some(dir) = dir else { return Ok(None) };
    let path = flight_ulog_path(dir, &case.id);
    let info = FlightInfo {
        case_id: case.id.clone(),
        catalog: campaign.catalog.to_string(),
        fault_ids: case.faults.iter().filter_map(|f| f.id).collect(),
        mass_kg: case.frame.mass_kg,
        recording_hz,
        columns: AssessmentColumns::for_indicators(&campaign.assessment.indicators),
    };
    FlightUlogSink::create(&path, &info)
        .map(Some)
        .map_err(|e| format!("flight log {}: {e}", path.display()))
}

impl<'a> SilExecutor<'a> {
    pub fn new(campaign: &'a Campaign, selected_cases: usize) -> SilExecutor<'a> {
        SilExecutor {
            campaign,
            index_of: CaseIndex::new(campaign),
            plots: PlotPolicy::auto(selected_cases),
            options: FlightOptions::for_campaign(campaign),
            flights_dir: None,
            details_dir: None,
        }
    }

    fn context(&self) -> AssessContext<'_> {
        assess_context(self.campaign)
    }
}

impl SilExecutor<'_> {
    /// [`CaseExecutor::execute`], also streaming the trace to `extra` (`rflysat fly --trace`)
    /// and returning the flight's outcome (None when the case did not fly).
    pub fn execute_traced(
        &self,
        case: &Case,
        extra: Option<&mut dyn TraceSink>,
    ) -> (CaseResult, Option<FlightOutcome>) {
        let index = self.index_of.of(&case.id).unwrap_or(usize::MAX);
        let shell = result_shell(index, case);
        let mut sink = ReportSink::new(self.plots);
        // The flown track, only for cases compared with a real log (`credibility:`).
        let mut track = compare::wants_track(self.campaign, &case.id).then(TrackSink::default);
        let mut ulog = match flight_ulog_sink(
            self.flights_dir.as_deref(),
            self.campaign,
            case,
            self.options.outcome.recording_hz,
        ) {
            Ok(u) => u,
            Err(e) => return (with_error(shell, Verdict::Error, e), None),
        };
        let flown = if track.is_none() && extra.is_none() && ulog.is_none() {
            flight::fly_with(case, &self.options, &mut sink)
        } else {
            let mut sinks: Vec<&mut dyn TraceSink> = vec![&mut sink];
            if let Some(t) = track.as_mut() {
                sinks.push(t);
            }
            if let Some(u) = ulog.as_mut() {
                sinks.push(u);
            }
            if let Some(x) = extra {
                sinks.push(x);
            }
            flight::fly_with(case, &self.options, &mut Tee { sinks })
        };
        let outcome = match flown {
            Ok(o) => o,
            Err(e) => {
                return (
                    with_error(shell, Verdict::Error, format!("flight: {e}")),
                    None,
                );
            }
        };
        let (plots, events) = sink.into_parts();
        let result = match assess(case, &outcome, events, plots, &self.context()) {
            Ok(mut a) => {
                if let Some(t) = track {
                    a.credibility = compare::campaign_case_credibility(
                        self.campaign,
                        &case.id,
                        &t.into_track(),
                        a.is_fall,
                    );
                }
                match keep_detail(self.details_dir.as_deref(), &case.id, &mut a) {
                    Ok(()) => with_assessment(shell, a, self.campaign),
                    Err(e) => with_error(shell, Verdict::Error, e),
                }
            }
            Err(e) => with_error(shell, Verdict::Error, e),
        };
        (result, Some(outcome))
    }
}

/// Case id → position in the campaign's expansion (results keep campaign order): the
/// positions sorted by id, searched by halving (8 bytes a case, where a map of the ids held a
/// copy of each), built when first asked (a run of SIL cases never asks its HIL executor).
pub struct CaseIndex<'a> {
    cases: &'a [Case],
    by_id: std::sync::OnceLock<Vec<usize>>,
}

impl<'a> CaseIndex<'a> {
    pub fn new(campaign: &'a Campaign) -> CaseIndex<'a> {
        CaseIndex {
            cases: &campaign.cases,
            by_id: std::sync::OnceLock::new(),
        }
    }

    /// The position of the case with this id (the last such, should two share it).
    pub fn of(&self, id: &str) -> Option<usize> {
        let cases = self.cases;
        let by_id = self.by_id.get_or_init(|| {
            let mut v: Vec<usize> = (0..cases.len()).collect();
            // Stable: cases with the same id stay in campaign order.
            v.sort_by(|&a, &b| cases[a].id.cmp(&cases[b].id));
            v
        });
        let end = by_id.partition_point(|&i| cases[i].id.as_str() <= id);
        let i = *by_id.get(end.checked_sub(1)?)?;
        (cases[i].id == id).then_some(i)
    }
}

/// What the assessment of any case of `campaign` needs from the campaign.
pub fn assess_context(campaign: &Campaign) -> AssessContext<'_> {
    AssessContext {
        assessment: &campaign.assessment,
        densities: &campaign.densities,
        mitigations: &campaign.mitigations,
        elos: &campaign.elos,
    }
}

/// The parts of a case result that do not depend on the flight.
pub fn result_shell(index: usize, case: &Case) -> CaseResult {
    CaseResult {
        index,
        id: case.id.clone(),
        hash: case.hash.clone(),
        seed: case.seed,
        mode: case.mode,
        frame: case.frame.name.clone(),
        traces: case.traces.to_vec(),
        faults: case
            .faults
            .iter()
            .map(|f| FaultSummary {
                id: f.id.map(|i| i.0),
                hex: f.id.map(|i| i.hex()),
                name: f.name.clone(),
                key: f.campaign_key.clone(),
                effects: f.effects.clone(),
                params: f.raw_params.clone(),
                penalty_k: f.penalty_k,
            })
            .collect(),
        legacy_sequence: case.legacy_sequence.as_deref().cloned(),
        verdict: Verdict::Error,
        gate_failures: vec![],
        error: None,
        rig: case.rig.clone(),
        attempts: vec![],
        flaky: false,
        rig_run: None,
        assessment: None,
    }
}

/// Finish a result from an assessment: gates and verdict.
pub fn with_assessment(mut r: CaseResult, a: CaseAssessment, campaign: &Campaign) -> CaseResult {
    r.gate_failures = gates::check(&campaign.gates, &a);
    r.verdict = if r.gate_failures.is_empty() {
        Verdict::Pass
    } else {
        Verdict::Fail
    };
    r.assessment = Some(a);
    r
}

/// A result for a case that produced no evidence.
pub fn with_error(mut r: CaseResult, verdict: Verdict, message: String) -> CaseResult {
    r.verdict = verdict;
    r.error = Some(message);
    r
}

impl CaseExecutor for SilExecutor<'_> {
    type Record = CaseResult;

    fn execute(&self, case: &Case) -> CaseResult {
        self.execute_traced(case, None).0
    }

    fn verdict(&self, r: &CaseResult) -> Verdict {
        r.verdict
    }

    fn summary(&self, r: &CaseResult) -> String {
        summary_line(r)
    }
}

/// One line describing a result: fall, score, level, broken gates or error.
pub fn summary_line(r: &CaseResult) -> String {
    if let Some(e) = &r.error {
        return e.clone();
    }
    let Some(a) = &r.assessment else {
        return String::new();
    };
    let mut s = if a.is_fall {
        format!(
            "FALL{} ",
            a.fall_time_since_injection_s
                .map(|t| format!(" +{t:.1}s"))
                .unwrap_or_default()
        )
    } else {
        "no fall ".to_string()
    };
    s.push_str(&format!(
        "score {:.3} {}  P_crash {:.3} (k {})",
        a.safety_score, a.safety_level, a.p_crash, a.penalty_k
    ));
    if !r.gate_failures.is_empty() {
        let g: Vec<&str> = r.gate_failures.iter().map(|g| g.gate.as_str()).collect();
        s.push_str(&format!("  broke {}", g.join(", ")));
    }
    s
}
