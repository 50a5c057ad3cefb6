//! `report.html`: one self-contained page (inline CSS and SVG, no script, no network) with the
//! campaign summary, worst cases first, every case's fields, plots around the injection, the
//! required-MTBF table in the form of paper Table VI, the FMEA table, the certification
//! section and what it takes to reproduce the run. Text is escaped by minijinja's HTML
//! autoescape; the SVG is built by [`super::svg`], which escapes its own labels.

use super::certification::{Certification, fault_list};
use super::fmea::FmeaTable;
use super::summary::{VerdictCounts, worst_first};
use super::svg::{Chart, Marker, Series, render as render_svg};
use super::text::{fixed, opt_fixed, percent, yes_no};
use crate::results::{CaseResult, PlotSeries, Results};
use minijinja::Value;
use serde::Serialize;

/// Seconds of flight shown before the injection.
pub const PLOT_BEFORE_INJECTION_S: f64 = 5.0;

/// Headers of the all-fields case table.
pub const CASE_COLUMNS: [&str; 40] = [
    "case",
    "verdict",
    "frame",
    "mode",
    "seed",
    "hash",
    "faults",
    "fault ids",
    "fault kinds",
    "k",
    "injection t (s)",
    "end t (s)",
    "end reason",
    "fall",
    "fall rule",
    "fall t (s)",
    "fall t after inj. (s)",
    "fall vel (m/s)",
    "impact speed (m/s)",
    "fall energy (J)",
    "impact energy (J)",
    "status after fault",
    "fault effective",
    "detected",
    "detection t (s)",
    "failsafes",
    "safety score",
    "level",
    "indicator scores",
    "crash score",
    "P_crash",
    "η",
    "claimed MTBF (h)",
    "ELOS passed",
    "FMEA O/S/D",
    "RPN / RL / AP",
    "broken gates",
    "error",
    "rig / attempts",
    "traces",
];

#[derive(Serialize)]
struct WorstRow {
    id: String,
    verdict: String,
    faults: String,
    outcome: String,
    detail: String,
}

#[derive(Serialize)]
struct CaseRow {
    id: String,
    verdict: String,
    cells: Vec<String>,
}

#[derive(Serialize)]
struct PlotBlock {
    id: String,
    verdict: String,
    caption: String,
    charts: Vec<Value>,
}

fn join_f(v: &[f64], d: usize) -> String {
    v.iter()
        .map(|x| fixed(*x, d))
        .collect::<Vec<_>>()
        .join(", ")
}

fn case_cells(c: &CaseResult) -> Vec<String> {
    let dash = || "–".to_string();
    let ids: Vec<String> = c
        .faults
        .iter()
        .map(|f| match (f.id, &f.hex) {
            (Some(id), Some(h)) => format!("{h} ({id})"),
            (Some(id), None) => id.to_string(),
            _ => "–".into(),
        })
        .collect();
    let kinds: Vec<String> = c
        .faults
        .iter()
        .map(|f| {
            f.effects
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join("+")
        })
        .collect();
    let ks: Vec<String> = c.faults.iter().map(|f| f.penalty_k.to_string()).collect();
    let gates: Vec<String> = c
        .gate_failures
        .iter()
        .map(|g| format!("{}: {}", g.gate, g.message))
        .collect();
    let mut rig = c.rig.clone().unwrap_or_else(dash);
    if !c.attempts.is_empty() {
        rig.push_str(&format!(" (earlier: {})", c.attempts.join(", ")));
    }
    if let Some(run) = &c.rig_run {
        if let Some(v) = &run.firmware_version {
            rig.push_str(&format!("; firmware {v}"));
        }
        if !run.artifacts.is_empty() {
            // Relative to the output directory, where report.html is.
            rig.push_str(&format!("; files: {}", run.artifacts.join(", ")));
        }
    }
    let mut cells = vec![
        c.id.clone(),
        c.verdict.as_str().to_string(),
        c.frame.clone(),
        format!("{:?}", c.mode).to_lowercase(),
        c.seed.to_string(),
        c.hash.chars().take(12).collect(),
        fault_list(c),
        ids.join(", "),
        kinds.join(", "),
        ks.join(", "),
    ];
    match &c.assessment {
        Some(a) => cells.extend([
            opt_fixed(a.injection_time_s, 2),
            fixed(a.end_time_s, 2),
            a.end_reason.clone(),
            yes_no(Some(a.is_fall)).to_string(),
            a.fall_rule.clone().unwrap_or_else(dash),
            opt_fixed(a.fall_time_s, 2),
            opt_fixed(a.fall_time_since_injection_s, 2),
            fixed(a.fall_vel_mps, 2),
            opt_fixed(a.impact_speed_mps, 2),
            fixed(a.fall_energy_j, 2),
            opt_fixed(a.impact_energy_j, 2),
            a.status_after_fault.clone().unwrap_or_else(dash),
            yes_no(a.fault_effective).to_string(),
            yes_no(Some(a.detected)).to_string(),
            opt_fixed(a.detection_time_s, 2),
            a.failsafes
                .iter()
                .map(|(k, t)| format!("{k} @ {} s", fixed(*t, 2)))
                .collect::<Vec<_>>()
                .join(", "),
            fixed(a.safety_score, 3),
            a.safety_level.to_string(),
            join_f(&a.indicator_scores, 3),
            fixed(a.crash_score, 3),
            percent(a.p_crash),
            a.eta.to_string(),
            opt_fixed(a.claimed_mtbf_h, 0),
            yes_no(a.elos_passed).to_string(),
            format!("{}/{}/{}", a.fmea.o, a.fmea.s, a.fmea.d),
            format!(
                "{} / {} / {}",
                a.fmea.rpn, a.fmea.risk_level, a.fmea.action_priority
            ),
        ]),
        None => cells.extend((0..26).map(|_| dash())),
    }
    cells.extend([
        gates.join("; "),
        c.error.clone().unwrap_or_default(),
        rig,
        c.traces.join(", "),
    ]);
    cells
}

/// Index range of samples whose time lies in `[t0, t1]`.
fn window(t: &[f64], t0: f64, t1: f64) -> (f64, f64) {
    let lo = t
        .iter()
        .copied()
        .filter(|x| *x >= t0)
        .fold(f64::NAN, f64::min);
    let hi = t
        .iter()
        .copied()
        .filter(|x| *x <= t1)
        .fold(f64::NAN, f64::max);
    (lo, hi)
}

fn plot_block(c: &CaseResult, p: &PlotSeries) -> Option<PlotBlock> {
    let a = c.assessment.as_ref()?;
    if p.t_s.is_empty() {
        return None;
    }
    let t_end = p.t_s.iter().copied().fold(f64::NAN, f64::max);
    let t0 = a
        .injection_time_s
        .map_or(f64::NEG_INFINITY, |t| t - PLOT_BEFORE_INJECTION_S);
    let (lo, hi) = window(&p.t_s, t0, t_end);
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return None;
    }
    let win = Some((lo, hi));
    let mut markers = Vec::new();
    if let Some(t) = a.injection_time_s {
        markers.push(Marker {
            t_s: t,
            label: format!("injection {} s", fixed(t, 1)),
            color: "#b00020",
        });
    }
    if let Some(t) = a.fall_time_s {
        markers.push(Marker {
            t_s: t,
            label: "fall".into(),
            color: "#222222",
        });
    }
    let chart = |title: &str, y_label: &str, series: Vec<Series<'_>>, markers: &[Marker]| {
        Value::from_safe_string(render_svg(&Chart {
            title: title.into(),
            y_label: y_label.into(),
            series,
            markers: markers.to_vec(),
            window_s: win,
        }))
    };
    let t = &p.t_s;
    let mut charts = vec![
        chart(
            "Altitude above ground",
            "altitude (m)",
            vec![s("alt", t, &p.alt_m)],
            &markers,
        ),
        chart(
            "Velocity (NED)",
            "velocity (m/s)",
            vec![
                s("north", t, &p.vel_n_mps),
                s("east", t, &p.vel_e_mps),
                s("down", t, &p.vel_d_mps),
            ],
            &markers,
        ),
        chart(
            "Attitude",
            "angle (deg)",
            vec![
                s("roll", t, &p.roll_deg),
                s("pitch", t, &p.pitch_deg),
                s("yaw", t, &p.yaw_deg),
            ],
            &markers,
        ),
    ];
    if !p.rotor_speed_radps.is_empty() {
        let names: Vec<String> = (1..=p.rotor_speed_radps.len())
            .map(|i| format!("motor {i}"))
            .collect();
        let series = p
            .rotor_speed_radps
            .iter()
            .zip(&names)
            .map(|(y, n)| s(n, t, y))
            .collect();
        charts.push(chart(
            "Rotor speeds",
            "rotor speed (rad/s)",
            series,
            &markers,
        ));
    }
    if !p.profust_h.is_empty() {
        charts.push(chart(
            "Profust real-time health h: what the score measured (its indicators, weighted as in the score)",
            "health h (–)",
            vec![s("h", &p.profust_t_s, &p.profust_h)],
            &markers,
        ));
    }
    Some(PlotBlock {
        id: c.id.clone(),
        verdict: c.verdict.as_str().to_string(),
        caption: format!(
            "{} — {}; from {} s (injection − {} s) to the end of the flight.",
            fault_list(c),
            super::certification::outcome_text(c),
            fixed(lo, 1),
            PLOT_BEFORE_INJECTION_S
        ),
        charts,
    })
}

/// A template value from any serialisable report structure.
fn v<T: Serialize>(x: T) -> Value {
    Value::from(minijinja::value::Serde(x))
}

fn s<'a>(name: &str, t: &'a [f64], y: &'a [f64]) -> Series<'a> {
    Series {
        name: name.into(),
        t_s: t,
        y,
    }
}

/// A baseline the results are compared against, for the "Regression against baseline"
/// section: how to name it on the page (the path given) and the comparison itself.
#[derive(Debug, Clone, Copy)]
pub struct Baseline<'a> {
    pub label: &'a str,
    pub comparison: &'a crate::results::comparison::Comparison,
}

/// One row of the regression table, with the numbers formatted for display.
#[derive(Debug, Serialize)]
struct RegressionRow {
    id: String,
    change: &'static str,
    verdict: String,
    level: String,
    score: String,
    fall: String,
    case_changed: bool,
    reasons: String,
}

fn before_after<T>(b: Option<T>, n: Option<T>, f: impl Fn(T) -> String) -> String {
    let show = |x: Option<T>| x.map_or_else(|| "—".to_string(), &f);
    format!("{} → {}", show(b), show(n))
}

fn regression_rows(c: &crate::results::comparison::Comparison) -> Vec<RegressionRow> {
    c.changes
        .iter()
        .map(|ch| RegressionRow {
            id: ch.id.clone(),
            change: ch.change,
            verdict: before_after(ch.baseline_verdict, ch.new_verdict, |v| {
                v.as_str().to_string()
            }),
            level: before_after(ch.baseline_level, ch.new_level, |l| l.to_string()),
            score: before_after(ch.baseline_score, ch.new_score, |x| fixed(x, 3)),
            fall: before_after(ch.baseline_fall, ch.new_fall, |b| {
                yes_no(Some(b)).to_string()
            }),
            case_changed: ch.case_changed,
            reasons: ch.reasons.join(", "),
        })
        .collect()
}

/// Renders `report.html`.
#[derive(Serialize)]
struct CredRow {
    id: String,
    real_log: String,
    status: String,
    sim_fall: String,
    real_fall: String,
    agrees: String,
    /// η north, east, down, overall (percent text, `-` where undefined).
    eta: Vec<String>,
    passed: String,
    note: String,
}

#[derive(Serialize)]
struct CredTable {
    summary: crate::results::credibility::CredibilitySummary,
    metric: String,
    threshold: String,
    rows: Vec<CredRow>,
}

/// The simulated-versus-real section (cases with a `credibility` entry), if any.
fn credibility_table(results: &Results) -> Option<CredTable> {
    let summary = crate::results::credibility::CredibilitySummary::of(&results.cases)?;
    let with: Vec<(&CaseResult, &crate::results::CaseCredibility)> = results
        .cases
        .iter()
        .filter_map(|c| Some((c, c.assessment.as_ref()?.credibility.as_ref()?)))
        .collect();
    let yn = |b: Option<bool>| yes_no(b).to_string();
    let rows = with
        .iter()
        .map(|(c, k)| CredRow {
            id: c.id.clone(),
            real_log: k.real_log.clone(),
            status: k.status.clone(),
            sim_fall: yes_no(Some(k.sim_is_fall)).to_string(),
            real_fall: yn(k.real_is_fall),
            agrees: yn(k.fall_agrees),
            eta: ["north", "east", "down", "overall"]
                .iter()
                .map(|n| {
                    k.axes
                        .iter()
                        .find(|a| a.axis == *n)
                        .and_then(|a| a.eta)
                        .map_or("-".to_string(), |e| format!("{:.1} %", 100.0 * e))
                })
                .collect(),
            passed: yn(k.passed),
            note: k.note.clone().unwrap_or_default(),
        })
        .collect();
    let first = with.first().map(|(_, k)| *k);
    Some(CredTable {
        summary,
        metric: first.map(|k| k.metric.clone()).unwrap_or_default(),
        threshold: first
            .map(|k| format!("{}", k.threshold_percent))
            .unwrap_or_default(),
        rows,
    })
}

/// One row of the twin section (`rflysat run --twin`), cells already formatted.
#[derive(Serialize)]
struct TwinCells {
    id: String,
    gates: String,
    builtin: Vec<String>,
    px4: Vec<String>,
    fall_agrees: String,
    level_agrees: String,
    score_diff: String,
    lead_s: String,
}

/// The twin section: the summary numbers and a row per case, from `results.twin` alone.
fn twin_table(results: &Results) -> Option<Value> {
    use crate::results::twin::TwinSide;
    let t = results.twin.as_ref()?;
    let side = |s: &TwinSide| {
        if !s.assessed() {
            return vec![
                s.verdict.as_str().to_string(),
                s.error.clone().unwrap_or_default(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ];
        }
        vec![
            yes_no(s.is_fall).to_string(),
            opt_fixed(s.fall_time_since_injection_s, 2),
            opt_fixed(s.fall_vel_mps, 2),
            s.status_after_fault.clone().unwrap_or_default(),
            opt_fixed(s.safety_score, 3),
            s.safety_level
                .map(|l| l.as_str().to_string())
                .unwrap_or_default(),
        ]
    };
    let rows: Vec<TwinCells> = t
        .cases
        .iter()
        .map(|r| TwinCells {
            id: r.id.clone(),
            gates: r.gates.clone(),
            builtin: side(&r.builtin),
            px4: side(&r.px4),
            fall_agrees: yes_no(r.fall_agrees).to_string(),
            level_agrees: yes_no(r.level_agrees).to_string(),
            score_diff: opt_fixed(r.score_diff, 3),
            lead_s: fixed(r.px4_lead_s, 1),
        })
        .collect();
    let pct = |x: Option<f64>| x.map_or("n/a".to_string(), percent);
    Some(v(minijinja::context! {
        summary => v(t),
        fall_pct => pct(t.fall_agreement),
        level_pct => pct(t.level_agreement),
        max_score => opt_fixed(t.max_abs_score_diff, 3),
        max_fall_t => opt_fixed(t.max_abs_fall_time_diff_s, 2),
        rows => v(&rows),
    }))
}

pub fn render(
    results: &Results,
    fmea: &FmeaTable,
    cert: &Certification,
) -> Result<String, minijinja::Error> {
    render_compared(results, fmea, cert, None)
}

/// Renders `report.html` with a "Regression against baseline" section when `baseline` is
/// given: counts, then every case whose verdict, fall, level or score changed (beyond the
/// comparison's score tolerance), regressions first, and cases added or removed.
pub fn render_compared(
    results: &Results,
    fmea: &FmeaTable,
    cert: &Certification,
    baseline: Option<Baseline<'_>>,
) -> Result<String, minijinja::Error> {
    let worst: Vec<WorstRow> = worst_first(results)
        .into_iter()
        .map(|c| WorstRow {
            id: c.id.clone(),
            verdict: c.verdict.as_str().to_string(),
            faults: fault_list(c),
            outcome: super::certification::outcome_text(c),
            detail: match c.verdict {
                crate::results::Verdict::Pass => "all gates hold".into(),
                crate::results::Verdict::Fail => c
                    .gate_failures
                    .iter()
                    .map(|g| format!("{}: {}", g.gate, g.message))
                    .collect::<Vec<_>>()
                    .join("; "),
                _ => c.error.clone().unwrap_or_default(),
            },
        })
        .collect();
    let rows: Vec<CaseRow> = results
        .cases
        .iter()
        .map(|c| CaseRow {
            id: c.id.clone(),
            verdict: c.verdict.as_str().to_string(),
            cells: case_cells(c),
        })
        .collect();
    let plots: Vec<PlotBlock> = worst_first(results)
        .into_iter()
        .filter_map(|c| {
            let p = c.assessment.as_ref()?.plots.as_ref()?;
            plot_block(c, p)
        })
        .collect();
    let no_plots: Vec<String> = results
        .cases
        .iter()
        .filter(|c| c.assessment.as_ref().is_none_or(|a| a.plots.is_none()))
        .map(|c| c.id.clone())
        .collect();
    let counts = VerdictCounts::of(results);
    let regression = baseline.map(|b| {
        let mut rows = regression_rows(b.comparison);
        // Regressions first, then the rest in comparison order (stable sort).
        rows.sort_by_key(|r| r.change != "regression");
        minijinja::context! {
            label => b.label,
            baseline_id => b.comparison.baseline.clone(),
            score_tolerance => b.comparison.score_tolerance,
            regressions => b.comparison.regressions,
            improvements => b.comparison.improvements,
            added => b.comparison.changes.iter().filter(|c| c.change == "added").count(),
            removed => b.comparison.changes.iter().filter(|c| c.change == "removed").count(),
            unchanged => b.comparison.unchanged,
            rows => v(&rows),
        }
    });
    let ctx = minijinja::context! {
        regression => regression,
        meta => v(&results.campaign),
        counts => v(counts),
        worst => v(&worst),
        columns => v(&CASE_COLUMNS[..]),
        rows => v(&rows),
        plots => v(&plots),
        no_plots => v(&no_plots),
        fmea => v(fmea),
        cert => v(cert),
        cred => v(credibility_table(results)),
        twin => v(twin_table(results)),
    };
    super::templates::environment()?
        .get_template("report.html")?
        .render(ctx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_case_table_has_one_cell_per_column() {
        let c = CaseResult {
            index: 0,
            id: "x".into(),
            hash: "ab".into(),
            seed: 1,
            mode: crate::results::Mode::Sil,
            frame: "f".into(),
            traces: vec![],
            faults: vec![],
            legacy_sequence: None,
            verdict: crate::results::Verdict::Error,
            gate_failures: vec![],
            error: Some("boom".into()),
            rig: None,
            attempts: vec![],
            flaky: false,
            rig_run: None,
            assessment: None,
        };
        assert_eq!(case_cells(&c).len(), CASE_COLUMNS.len());
    }
}
