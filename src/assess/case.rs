//! The per-case assessment: from a flight's outcome to every safety field of `results.json`.
//!
//! Inputs are plain data — the case, its [`FlightOutcome`] (which carries the profust
//! indicator series recorded the reference's way) and the campaign's assessment settings —
//! so the same code assesses SIL flights, HIL rig runs and real logs.
//!
//! Rules (each documented where it is applied):
//! * **Profust** is the reference implementation over the campaign's indicators, on the slice
//!   from the injection row to the exit row (profust.md §6). Without an injection the slice
//!   starts at the first recorded row. A fall too close to the injection to leave the three
//!   samples the reference needs gets the crash override directly (score = crash score,
//!   level disaster), which is what the reference's crash branch returns for any data.
//! * **P_crash** (Eq. 5) uses the largest penalty k among the case's faults and the
//!   campaign's η.
//! * **Required MTBF** (Eq. 6) for every district × mitigation; with a claimed MTBF, the
//!   achieved P_elos and pass/fail against P_clos.
//! * **FMEA**: S from the outcome (crash 5, failsafe 4, drift 3, shakes 2, stable 1); O from
//!   the catalog/campaign rating, else from the claimed MTBF (≥ 10⁵ h → 1, ≥ 10⁴ → 2,
//!   ≥ 10³ → 3, ≥ 10² → 4, else 5), else 3 (medium, marked `default`); D from the
//!   catalog/campaign rating, else from the autopilot's detection (detected → 1, not → 5).

use crate::assess::elos::{self, ElosQuery, GroundRisk};
use crate::assess::profust::{self, ProfustInput};
use crate::campaign::{Assessment, Density, Elos, Quantity, Reference};
use crate::case::{Case, CaseFault};
use crate::flight::outcome::FlightOutcome;
use crate::results::fmea::{self, FailureMode, Scale};
use crate::results::{CaseAssessment, DetectionRecord, EventRecord, FmeaRecord, PlotSeries};

/// Campaign-level settings the assessment needs.
#[derive(Debug, Clone)]
pub struct AssessContext<'a> {
    pub assessment: &'a Assessment,
    pub densities: &'a [Density],
    pub mitigations: &'a [f64],
    pub elos: &'a Elos,
}

/// Assess one flown case. `Err` only when the reference profust cannot be evaluated on the
/// recorded data (a case error, reported as such).
pub fn assess(
    case: &Case,
    outcome: &FlightOutcome,
    events: Vec<EventRecord>,
    plots: Option<PlotSeries>,
    ctx: &AssessContext<'_>,
) -> Result<CaseAssessment, String> {
    assess_faults(&case.faults, None, outcome, events, plots, ctx)
}

/// [`assess`] from the case's faults alone, so flights that are not campaign cases (a real
/// flight log, `rflysat assess LOG`) go through the same path and get the same fields.
/// `penalty_k` overrides the faults' largest penalty (the default without faults is 0.6).
pub fn assess_faults(
    faults: &[CaseFault],
    penalty_k: Option<f64>,
    outcome: &FlightOutcome,
    events: Vec<EventRecord>,
    plots: Option<PlotSeries>,
    ctx: &AssessContext<'_>,
) -> Result<CaseAssessment, String> {
    let pf = profust_of(outcome, ctx.assessment)?;
    let largest = faults.iter().map(|f| f.penalty_k).fold(f64::NAN, f64::max);
    let penalty_k = match penalty_k {
        Some(k) => k,
        None if largest.is_finite() => largest,
        None => 0.6,
    };
    let eta = ctx.assessment.eta;

    let claimed_mtbf_h = faults.iter().find_map(|f| f.fmea.mtbf_h);
    let risk = GroundRisk {
        exposed_area_m2: ctx.elos.exposed_area_m2,
        penetration: ctx.elos.penetration,
        target_per_h: ctx.elos.target_fatality_rate_per_h,
    };
    // The profust score may exceed 1 with unnormalised weights; Eq. 5 takes S in [0, 1].
    let s_for_eq5 = pf.score.clamp(0.0, 1.0);
    let report = elos::elos_report(&ElosQuery {
        safety_score: s_for_eq5,
        penalty: penalty_k,
        eta,
        densities_per_m2: ctx.densities.iter().map(|d| d.people_per_m2).collect(),
        mitigations: ctx.mitigations.to_vec(),
        risk,
        mtbf_h: claimed_mtbf_h,
    })
    .map_err(|e| format!("ELOS: {e}"))?;
    let per_density = ctx.mitigations.len().max(1);
    let mtbf_required_h = report
        .mtbf_required_h
        .iter()
        .enumerate()
        .map(|(i, c)| c.row(&ctx.densities[i / per_density].name))
        .collect();

    let fmea = fmea_row(faults, outcome, claimed_mtbf_h)?;

    let mut plots = plots;
    if let Some(p) = plots.as_mut()
        && let Some(h) = weighted_health(&pf.realtime, &ctx.assessment.indicators)
    {
        let (t, v) = realtime_times(outcome, &h);
        p.profust_t_s = t;
        p.profust_h = v;
    }

    Ok(CaseAssessment {
        injection_time_s: outcome.injection_t_s,
        end_time_s: outcome.end_t_s,
        end_reason: outcome.end_reason.clone(),
        is_fall: outcome.is_fall,
        fall_rule: outcome.fall_rule.clone(),
        fall_time_s: outcome.fall_time_s,
        fall_time_since_injection_s: outcome.fall_time_since_injection_s,
        fall_vel_mps: outcome.fall_vel_mps,
        impact_speed_mps: outcome.impact_speed_mps,
        fall_energy_j: outcome.fall_energy_j,
        impact_energy_j: outcome.impact_energy_j,
        status_after_fault: outcome
            .status_after_fault
            .map(|s| status_name(s).to_string()),
        hold: outcome
            .injection_t_s
            .map(|_| outcome.post_fault.hold.clone()),
        fault_effective: outcome.fault_effective,
        effect_checks: outcome.fault_effects.clone(),
        detected: outcome.detected,
        detection_time_s: outcome.detection_time_s,
        detections: outcome
            .detections
            .iter()
            .map(|d| DetectionRecord {
                sensor: d.sensor.clone(),
                reason: d.reason.clone(),
                t_s: d.t_s,
            })
            .collect(),
        failsafes: outcome.failsafes.clone(),
        mission: outcome.mission.clone(),
        safety_score: pf.score,
        safety_level: pf.level,
        indicator_scores: pf.indicator_scores.clone(),
        crash_score: pf.crash_score,
        p_crash: report.p_crash,
        penalty_k,
        eta,
        mtbf_required_h,
        claimed_mtbf_h,
        elos_passed: report.passed,
        fmea,
        events,
        plots,
        credibility: None,
    })
}

/// Snake-case name of a status, as in results.json.
pub fn status_name(s: crate::flight::outcome::StatusAfterFault) -> &'static str {
    use crate::flight::outcome::StatusAfterFault::*;
    match s {
        Stable => "stable",
        Shakes => "shakes",
        DriftsOffTrack => "drifts_off_track",
        FailsafeLanding => "failsafe_landing",
        LostControlCrashed => "lost_control_crashed",
    }
}

/// The reference profust over the campaign's indicators, called as the platform calls it.
fn profust_of(outcome: &FlightOutcome, a: &Assessment) -> Result<profust::ProfustOutput, String> {
    let s = &outcome.profust;
    let start = if s.inject_index > 0 {
        s.inject_index
    } else {
        1
    };
    let indicators = a
        .indicators
        .iter()
        .map(|ind| profust::Indicator {
            quantity: match ind.quantity {
                Quantity::Ang => profust::Quantity::Ang,
                Quantity::Vel => profust::Quantity::Vel,
                Quantity::Pos => profust::Quantity::Pos,
            },
            axis: ind.axis as usize,
            weight: ind.weight,
            target: ind.target,
            samples: match (ind.quantity, ind.reference) {
                (Quantity::Ang, _) => s.ang.clone(),
                (Quantity::Vel, Reference::Target) => s.vel.clone(),
                (Quantity::Pos, Reference::Target) => s.pos.clone(),
                (Quantity::Vel, Reference::Mission) => s.vel_dev.clone(),
                (Quantity::Pos, Reference::Mission) => s.pos_dev.clone(),
            },
        })
        .collect();
    let input = ProfustInput {
        rate_hz: s.rate_hz,
        start: start as i64,
        end: s.exit_index as i64,
        fall_index: s.fall_index as i64,
        fall_energy_j: s.fall_energy_j,
        indicators,
    };
    match profust::assess(&input) {
        Ok(o) => Ok(o),
        Err(e) if s.fall_index > 0 => {
            // The reference's crash branch ignores the data: score = crash score, level disaster.
            let c = profust::crash_score(s.fall_energy_j).map_err(|e2| format!("profust: {e2}"))?;
            let _ = e;
            Ok(profust::ProfustOutput {
                score: profust::round_np(c, 3),
                level: profust::SafetyLevel::Disaster,
                indicator_scores: vec![],
                crash_score: c,
                level_distribution: vec![],
                realtime: vec![],
            })
        }
        Err(e) => Err(format!("profust on the recorded data: {e}")),
    }
}

/// The health series the score is made of, combined as the score combines indicators: at
/// each visited point Σ wᵢ hᵢ / Σ wᵢ (one indicator: its own series). `None` without series.
fn weighted_health(
    realtime: &[Vec<f64>],
    indicators: &[crate::campaign::Indicator],
) -> Option<Vec<f64>> {
    let first = realtime.first()?;
    if realtime.len() == 1 {
        return Some(first.clone());
    }
    let total: f64 = indicators.iter().map(|i| i.weight).sum();
    let n = realtime.iter().map(Vec::len).min().unwrap_or(0);
    Some(
        (0..n)
            .map(|k| {
                if total > 0.0 {
                    realtime
                        .iter()
                        .zip(indicators)
                        .map(|(h, i)| i.weight * h[k])
                        .sum::<f64>()
                        / total
                } else {
                    realtime.iter().map(|h| h[k]).sum::<f64>() / realtime.len() as f64
                }
            })
            .collect(),
    )
}

/// Times of the profust real-time series: the visited points are every Num-th error value
/// from the injection row (≈ every 0.1 s), the last one at the exit row.
fn realtime_times(outcome: &FlightOutcome, h: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = &outcome.profust;
    let t0 = outcome.injection_t_s.unwrap_or(0.0);
    let num = (s.rate_hz / 10.0).round_ties_even().max(1.0);
    // Each error value spans a pair of rows.
    let dt = 2.0 * num / s.rate_hz.max(1e-9);
    let t: Vec<f64> = (0..h.len()).map(|i| t0 + dt * (i as f64 + 1.0)).collect();
    (t, h.to_vec())
}

/// The FMEA row of the case's (first) failure mode.
fn fmea_row(
    faults: &[CaseFault],
    outcome: &FlightOutcome,
    claimed_mtbf_h: Option<f64>,
) -> Result<FmeaRecord, String> {
    let info = faults.first().map(|f| f.fmea.clone()).unwrap_or_default();
    let s = severity(outcome);
    let (o, o_source) = match (info.occurrence, claimed_mtbf_h) {
        (Some(o), _) if info.occurrence_from_campaign => (o, "campaign"),
        (Some(o), _) => (o, "catalog"),
        (None, Some(h)) => (occurrence_from_mtbf(h), "mtbf"),
        (None, None) => (3, "default"),
    };
    let (d, d_source) = match info.detection {
        Some(d) if info.detection_from_campaign => (d, "campaign"),
        Some(d) => (d, "catalog"),
        None => (
            fmea::detection_from_autopilot(outcome.detected),
            "autopilot_detection",
        ),
    };
    let effect = effect_text(outcome);
    // One spelling for components (Motor, IMU, GPS, …) whether the catalog, the campaign or
    // the fault's kind names them.
    let component = if info.component.is_empty() {
        faults
            .first()
            .map(|f| match f.effects.first() {
                Some(k) => fmea::component_name(k.sensor().map_or(k.name(), |s| s.name())),
                None => fmea::component_name(&f.name),
            })
            .unwrap_or_else(|| "none".into())
    } else {
        fmea::component_name(&info.component)
    };
    let failure_mode = if info.failure_mode.is_empty() {
        faults
            .first()
            .and_then(|f| f.effects.first())
            .map(|k| k.name().to_string())
            .unwrap_or_default()
    } else {
        info.failure_mode.clone()
    };
    let row = fmea::rate(
        Scale::Paper,
        FailureMode {
            component: component.clone(),
            failure_mode: failure_mode.clone(),
            effect: effect.clone(),
            o,
            s,
            d,
        },
    )
    .map_err(|e| format!("FMEA: {e}"))?;
    Ok(FmeaRecord {
        component,
        failure_mode,
        effect,
        o,
        s,
        d,
        o_source: o_source.to_string(),
        d_source: d_source.to_string(),
        rpn: row.rpn,
        risk_level: row.risk_level.map(|r| r.to_string()).unwrap_or_default(),
        action_priority: row.action_priority.to_string(),
    })
}

/// Severity (paper Table II) from what the flight showed: the status after the fault, raised
/// to 3 ("mission lost") when the steps did not complete as written (a permanent link loss
/// that strands the vehicle is no "no visible effect"), and to 2 when the effect check saw the
/// fault act although the flight kept its track — a visible effect is never S = 1.
fn severity(outcome: &FlightOutcome) -> u8 {
    let mut s = outcome
        .status_after_fault
        .map(|s| s.severity())
        .unwrap_or(if outcome.is_fall { 5 } else { 1 });
    let injected = outcome.injection_t_s.is_some();
    if injected && outcome.mission.as_ref().is_some_and(|m| !m.completed()) {
        s = s.max(3);
    }
    if outcome.fault_effective == Some(true) {
        s = s.max(2);
    }
    s
}

/// O rating (1–5) from a component's MTBF: one decade per step, from ≥ 10⁵ h (never) down.
pub fn occurrence_from_mtbf(mtbf_h: f64) -> u8 {
    match mtbf_h {
        h if h >= 1e5 => 1,
        h if h >= 1e4 => 2,
        h if h >= 1e3 => 3,
        h if h >= 1e2 => 4,
        _ => 5,
    }
}

/// What the simulation showed, in words, for the FMEA "effect" column.
pub fn effect_text(o: &FlightOutcome) -> String {
    use crate::flight::outcome::StatusAfterFault::*;
    let incomplete = o
        .mission
        .as_ref()
        .filter(|m| !m.completed() && o.injection_t_s.is_some());
    let mut t = match o.status_after_fault {
        Some(Stable) if incomplete.is_some() => {
            "vehicle kept its attitude but the mission did not complete as written".to_string()
        }
        Some(Stable) if o.fault_effective == Some(true) => {
            "fault visibly acted; vehicle kept its track and mission".to_string()
        }
        Some(Stable) => "no visible effect; mission continued".to_string(),
        Some(Shakes) => "vehicle shakes but keeps its mission".to_string(),
        Some(DriftsOffTrack) => "vehicle drifts off track; mission lost".to_string(),
        Some(FailsafeLanding) => {
            "failsafe: hold or emergency landing without ground harm".to_string()
        }
        Some(LostControlCrashed) => "loss of control and crash".to_string(),
        None => "no fault injected".to_string(),
    };
    if let (true, Some(dt)) = (o.is_fall, o.fall_time_since_injection_s) {
        t.push_str(&format!(" ({dt:.1} s after injection"));
        if let Some(v) = o.impact_speed_mps {
            t.push_str(&format!(", impact {v:.1} m/s"));
        }
        t.push(')');
    }
    if o.fault_effective == Some(false) {
        t.push_str("; fault had no visible effect");
    }
    if let Some(m) = incomplete {
        let kinds: Vec<&str> = m.problems.iter().map(|p| p.kind.as_str()).collect();
        t.push_str(&format!("; mission not completed ({})", kinds.join(", ")));
    }
    t
}
