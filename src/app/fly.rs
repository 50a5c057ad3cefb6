//! `rflysat fly`: one case of a campaign flown in SIL exactly as `rflysat run` flies it
//! (same flight options, assessment and gates), printed in detail, with the gate's outcome.

use super::{Failure, outln};
use crate::flight::outcome::FlightOutcome;
use crate::gate::Outcome;
use crate::results::{CaseResult, Results};
use crate::runner::sil::SilExecutor;
use crate::trace::{CsvSink, TraceSink};
use serde::Serialize;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

/// What to fly.
#[derive(Debug, Clone)]
pub struct FlyRequest {
    pub campaign: PathBuf,
    /// Case id as listed by `rflysat cases`.
    pub case: String,
    /// Trace rows as CSV here (events next to it, `.events.csv`).
    pub trace: Option<PathBuf>,
    pub json: bool,
}

/// The profust series, summarised for printing.
#[derive(Serialize)]
struct SeriesSummary {
    rate_hz: f64,
    rows: usize,
    inject_index: usize,
    exit_index: usize,
    fall_index: usize,
    fall_energy_j: f64,
}

/// The `--json` document: the flight's outcome, its profust series and the case's verdict.
#[derive(Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    outcome: &'a FlightOutcome,
    profust: SeriesSummary,
    verdict: &'static str,
    safety_score: Option<f64>,
    safety_level: Option<&'static str>,
    p_crash: Option<f64>,
    gate_failures: &'a [crate::results::GateFailure],
    error: Option<&'a str>,
}

/// Fly the case, print it, and return the gate's outcome over this one case (its code is the
/// exit code `rflysat run --filter ID` would have).
pub fn fly(req: &FlyRequest) -> Result<Outcome, Failure> {
    let checked =
        crate::gate::load_campaign(&req.campaign).map_err(|d| Failure::diagnostics(&d))?;
    for w in &checked.warnings {
        super::note(&w.to_string());
    }
    let campaign = checked.campaign;
    let Some(case) = campaign.cases.iter().find(|c| c.id == req.case) else {
        let ids: Vec<&str> = campaign.cases.iter().map(|c| c.id.as_str()).collect();
        return Err(Failure::invalid(format!(
            "{}: no case `{}`; expected one of: {}",
            req.campaign.display(),
            req.case,
            ids.join(", ")
        )));
    };
    let mut exec = SilExecutor::new(&campaign, 1);
    exec.plots = crate::assess::plots::PlotPolicy::None;
    let (result, flown) = match &req.trace {
        Some(path) => {
            let open = |p: &PathBuf| File::create(p).map(BufWriter::new);
            let ev_path = path.with_extension("events.csv");
            let (rows, events) = match (open(path), open(&ev_path)) {
                (Ok(r), Ok(e)) => (r, e),
                (Err(e), _) | (_, Err(e)) => {
                    return Err(Failure::infra(format!(
                        "{}: cannot create: {e}",
                        path.display()
                    )));
                }
            };
            let mut sink =
                CsvSink::new(rows, case.frame.motor_count()).with_events(Box::new(events));
            exec.execute_traced(case, Some(&mut sink as &mut dyn TraceSink))
        }
        None => exec.execute_traced(case, None),
    };
    let results = Results {
        campaign: super::run::campaign_meta(&campaign, &req.campaign, 1, Some(&case.id), None),
        cases: vec![result],
        searches: vec![],
        monte_carlo: vec![],
        twin: None,
    };
    let r = &results.cases[0];
    match &flown {
        Some(o) if req.json => {
            let s = &o.profust;
            let a = r.assessment.as_ref();
            let report = Report {
                outcome: o,
                profust: SeriesSummary {
                    rate_hz: s.rate_hz,
                    rows: s.vel.len(),
                    inject_index: s.inject_index,
                    exit_index: s.exit_index,
                    fall_index: s.fall_index,
                    fall_energy_j: s.fall_energy_j,
                },
                verdict: r.verdict.as_str(),
                safety_score: a.map(|a| a.safety_score),
                safety_level: a.map(|a| a.safety_level.as_str()),
                p_crash: a.map(|a| a.p_crash),
                gate_failures: &r.gate_failures,
                error: r.error.as_deref(),
            };
            let j = serde_json::to_string_pretty(&report)
                .map_err(|e| Failure::infra(format!("cannot serialise the outcome: {e}")))?;
            outln(&j)?;
        }
        Some(o) => super::out(&summary(o, r))?,
        None => {}
    }
    Ok(super::print_outcome(&results))
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("-".into(), |x| format!("{x:.3} {unit}"))
}

/// The text summary: the flight, then verdict, score and level.
fn summary(o: &FlightOutcome, r: &CaseResult) -> String {
    let mut t = format!(
        "case {} (seed {}), ended at {:.3} s: {}\n",
        o.case_id, o.seed, o.end_t_s, o.end_reason
    );
    t.push_str(&format!(
        "  injection        {}\n",
        opt(o.injection_t_s, "s")
    ));
    t.push_str(&format!(
        "  fall             {}{}\n",
        o.is_fall,
        o.fall_rule
            .as_ref()
            .map_or(String::new(), |r| format!(" ({r})"))
    ));
    t.push_str(&format!(
        "  fall time        {} (since injection {})\n",
        opt(o.fall_time_s, "s"),
        opt(o.fall_time_since_injection_s, "s")
    ));
    t.push_str(&format!(
        "  fall velocity    {:.2} m/s, fall energy {:.2} J\n",
        o.fall_vel_mps, o.fall_energy_j
    ));
    t.push_str(&format!(
        "  impact           {}, {}\n",
        opt(o.impact_speed_mps, "m/s"),
        opt(o.impact_energy_j, "J")
    ));
    t.push_str(&format!(
        "  after the fault  {}\n",
        o.status_after_fault
            .map_or("-".into(), |s| serde_json::to_string(&s)
                .unwrap_or_default()
                .trim_matches('"')
                .to_string())
    ));
    t.push_str(&format!(
        "  fault effective  {}\n",
        o.fault_effective.map_or("-".into(), |b| b.to_string())
    ));
    t.push_str(&format!(
        "  detected         {} at {}\n",
        o.detected,
        opt(o.detection_time_s, "s")
    ));
    if let Some(m) = r.assessment.as_ref().and_then(|a| a.mission.as_ref()) {
        let problems: Vec<&str> = m.problems.iter().map(|p| p.detail.as_str()).collect();
        t.push_str(&format!(
            "  mission          {} of {} steps completed as written{}\n",
            m.steps_completed,
            m.steps,
            if problems.is_empty() {
                String::new()
            } else {
                format!(": {}", problems.join("; "))
            }
        ));
    }
    if let Some(a) = &r.assessment {
        t.push_str(&format!(
            "  profust          score {:.3}, level {}, P_crash {:.3} (penalty k {})\n",
            a.safety_score, a.safety_level, a.p_crash, a.penalty_k
        ));
    }
    t.push_str(&format!("  verdict          {}\n", r.verdict.as_str()));
    t
}
