//! `report.html`: one self-contained page (inline CSS and SVG, no network; one small inline
//! script filters the searchable table of a large campaign) with the
//! campaign summary, worst cases first, every case's fields, plots around the injection, the
//! required-MTBF table in the form of paper Table VI, the FMEA table, the certification
//! section and what it takes to reproduce the run. Text is escaped by minijinja's HTML
//! autoescape; the SVG is built by [`super::svg`], which escapes its own labels.

use super::certification::{Certification, fault_list};
use super::fmea::FmeaTable;
use super::summary::{VerdictCounts, worst_first};
use super::svg::{Chart, Marker, Series, render as render_svg};
use super::text::{fixed, opt_fixed, percent, yes_no};
use crate::results::stream::ResultsStream;
use crate::results::{CaseResult, PlotSeries};
use minijinja::Value;
use serde::Serialize;

/// Campaigns up to this many cases get every case's full row, worst row and plots; larger
/// ones get those for their worst cases only and a searchable compact table of every case.
pub const FULL_REPORT_CASES: usize = 500;
/// Rows of the worst-cases table and full case rows of a large campaign.
pub const WORST_ROWS: usize = 100;
/// Rows the searchable table of a large campaign shows at once (the first matches).
pub const COMPACT_SHOWN: usize = 200;
/// Cases plotted in a large campaign (worst first: errors and failures come first).
pub const PLOTTED_CASES: usize = 20;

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

/// The certification section of a large campaign's report.html: its per-case tables cut to
/// what a reviewer reads there (every case's verdict stays in the searchable case table, and
/// certification.md lists every case in full).
#[derive(Serialize)]
struct CertLarge {
    /// The test matrix by case group (cases that differ in their seed only), every case
    /// counted once.
    matrix: Vec<MatrixGroup>,
    /// Result rows of the worst cases, worst first.
    results: Vec<super::certification::ResultRow>,
    /// Requirements and hazards with their non-passing cases, and how many passing ones.
    traceability: Vec<TraceView>,
    /// Cases tracing to no requirement or hazard: listed when few, else counted.
    untraced: Vec<String>,
    untraced_count: usize,
}

/// Cases of the test matrix that differ in their seed only.
#[derive(Serialize)]
struct MatrixGroup {
    frame: String,
    mode: String,
    faults: String,
    traces: String,
    cases: usize,
    /// The seeds, as ranges (`1–50`).
    seeds: String,
    /// Verdict counts (`48 pass, 2 fail`), and the worst verdict for the badge.
    verdicts: String,
    worst: String,
}

#[derive(Serialize)]
struct TraceView {
    kind: &'static str,
    id: String,
    text: String,
    /// The non-passing cases that test it.
    links: Vec<super::certification::TraceLink>,
    /// Passing cases that test it (not listed).
    passing: usize,
}

/// Most cases listed by id in a large campaign's untraced-cases note.
const UNTRACED_LISTED: usize = 100;

/// `1–3, 7, 9–10`: sorted distinct seeds as ranges.
fn seed_ranges(seeds: &mut [u64]) -> String {
    seeds.sort_unstable();
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] <= seeds[j].saturating_add(1) {
            j += 1;
        }
        out.push(if seeds[i] == seeds[j] {
            seeds[i].to_string()
        } else {
            format!("{}–{}", seeds[i], seeds[j])
        });
        i = j + 1;
    }
    out.join(", ")
}

fn cert_large(
    results: &ResultsStream,
    cert: &Certification,
    worst: &[CaseResult],
    shown: usize,
) -> CertLarge {
    use crate::results::Verdict;
    // Groups in order of first appearance.
    let mut groups: Vec<(MatrixGroup, Vec<u64>, [usize; 4])> = Vec::new();
    let mut at: std::collections::HashMap<(String, String, String, String), usize> =
        std::collections::HashMap::new();
    for c in results.cases() {
        let m = super::certification::matrix_row(&c);
        let key = (
            m.frame.clone(),
            m.mode.to_string(),
            m.faults.clone(),
            m.traces.clone(),
        );
        let i = *at.entry(key).or_insert_with(|| {
            groups.push((
                MatrixGroup {
                    frame: m.frame.clone(),
                    mode: m.mode.to_string(),
                    faults: m.faults.clone(),
                    traces: m.traces.clone(),
                    cases: 0,
                    seeds: String::new(),
                    verdicts: String::new(),
                    worst: String::new(),
                },
                Vec::new(),
                [0; 4],
            ));
            groups.len() - 1
        });
        let g = &mut groups[i];
        g.0.cases += 1;
        g.1.push(c.seed);
        g.2[match c.verdict {
            Verdict::Pass => 0,
            Verdict::Fail => 1,
            Verdict::Error => 2,
            Verdict::RigError => 3,
        }] += 1;
    }
    let names = ["pass", "fail", "error", "rig-error"];
    let matrix = groups
        .into_iter()
        .map(|(mut g, mut seeds, n)| {
            g.seeds = seed_ranges(&mut seeds);
            g.verdicts = names
                .iter()
                .zip(n)
                .filter(|(_, k)| *k > 0)
                .map(|(v, k)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ");
            g.worst = [2, 3, 1, 0]
                .iter()
                .find(|&&i| n[i] > 0)
                .map_or("pass", |&i| names[i])
                .to_string();
            g
        })
        .collect();
    let results_rows = worst
        .iter()
        .take(shown)
        .map(super::certification::result_row)
        .collect();
    let traceability = cert
        .traceability
        .iter()
        .map(|t| TraceView {
            kind: t.kind,
            id: t.id.clone(),
            text: t.text.clone(),
            links: t
                .links
                .iter()
                .filter(|l| l.verdict != Verdict::Pass.as_str())
                .cloned()
                .collect(),
            passing: t
                .links
                .iter()
                .filter(|l| l.verdict == Verdict::Pass.as_str())
                .count(),
        })
        .collect();
    CertLarge {
        matrix,
        results: results_rows,
        traceability,
        untraced: if cert.untraced_cases.len() <= UNTRACED_LISTED {
            cert.untraced_cases.iter().collect()
        } else {
            Vec::new()
        },
        untraced_count: cert.untraced_cases.len(),
    }
}

#[derive(Serialize)]
struct CaseRow {
    id: String,
    verdict: String,
    cells: Vec<String>,
    /// The autopilot's own records (PX4's console and ULogs), relative to the output folder
    /// where report.html is: linked from the rig cell.
    files: Vec<String>,
}

/// 1-based position of the rig cell in [`CASE_COLUMNS`] (the template's `loop.index`).
fn rig_column() -> usize {
    CASE_COLUMNS
        .iter()
        .position(|c| *c == "rig / attempts")
        .map_or(0, |i| i + 1)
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
    if let Some(v) = c.rig_run.as_ref().and_then(|r| r.firmware_version.as_ref()) {
        rig.push_str(&format!("; firmware {v}"));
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
            "Profust health h: indicators weighted as in the score",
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
fn credibility_table(results: &ResultsStream) -> Option<CredTable> {
    let summary = crate::results::credibility::CredibilitySummary::of(results.cases())?;
    // The cases with a credibility entry (the few a campaign compares with real logs).
    let with: Vec<(String, crate::results::CaseCredibility)> = results
        .cases()
        .filter_map(|c| Some((c.id, c.assessment?.credibility?)))
        .collect();
    let yn = |b: Option<bool>| yes_no(b).to_string();
    let rows = with
        .iter()
        .map(|(id, k)| CredRow {
            id: id.clone(),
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
    let first = with.first().map(|(_, k)| k);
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
fn twin_table(results: &ResultsStream) -> Option<Value> {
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
    results: &ResultsStream,
    fmea: &FmeaTable,
    cert: &Certification,
) -> Result<String, minijinja::Error> {
    render_compared(results, fmea, cert, None)
}

/// Renders `report.html` with a "Regression against baseline" section when `baseline` is
/// given: counts, then every case whose verdict, fall, level or score changed (beyond the
/// comparison's score tolerance), regressions first, and cases added or removed.
pub fn render_compared(
    results: &ResultsStream,
    fmea: &FmeaTable,
    cert: &Certification,
    baseline: Option<Baseline<'_>>,
) -> Result<String, minijinja::Error> {
    render_compared_with(results, fmea, cert, baseline, None)
}

/// [`render_compared`], reading the plots of the plotted cases from their per-case files in
/// `flights` (see [`crate::results::detail`]) when the records do not carry them.
pub fn render_compared_with(
    results: &ResultsStream,
    fmea: &FmeaTable,
    cert: &Certification,
    baseline: Option<Baseline<'_>>,
    flights: Option<&std::path::Path>,
) -> Result<String, minijinja::Error> {
    let mut out = Vec::new();
    write_compared_with(results, fmea, cert, baseline, flights, &mut out)?;
    String::from_utf8(out)
        .map_err(|e| minijinja::Error::new(minijinja::ErrorKind::InvalidOperation, e.to_string()))
}

/// [`render_compared_with`] written straight to `w` as it is rendered (the page is never
/// one string in memory: 20+ MB at 100,000 cases).
pub fn write_compared_with(
    results: &ResultsStream,
    fmea: &FmeaTable,
    cert: &Certification,
    baseline: Option<Baseline<'_>>,
    flights: Option<&std::path::Path>,
    w: &mut dyn std::io::Write,
) -> Result<(), minijinja::Error> {
    let large = results.len() > FULL_REPORT_CASES;
    let shown = if large { WORST_ROWS } else { usize::MAX };
    // The worst cases (all of a small campaign), worst first: the only records kept.
    let ordered = worst_first(results, shown);
    let full: std::collections::HashSet<&str> =
        ordered.iter().take(shown).map(|c| c.id.as_str()).collect();
    let worst: Vec<WorstRow> = ordered
        .iter()
        .take(shown)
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
        .cases()
        .filter(|c| full.contains(c.id.as_str()))
        .map(|c| CaseRow {
            id: c.id.clone(),
            verdict: c.verdict.as_str().to_string(),
            cells: case_cells(&c),
            files: c
                .rig_run
                .as_ref()
                .map(|r| r.artifacts.clone())
                .unwrap_or_default(),
        })
        .collect();
    let compact_json = if large {
        compact_json(results, &full)
    } else {
        String::new()
    };
    let plotted = if large { PLOTTED_CASES } else { usize::MAX };
    let mut no_plots: Vec<String> = Vec::new();
    let plots: Vec<PlotBlock> = ordered
        .iter()
        .take(plotted)
        .filter_map(|c| {
            let block = super::case_detail(flights, c)
                .and_then(|d| d.plots)
                .and_then(|p| plot_block(c, &p));
            if block.is_none() {
                no_plots.push(c.id.clone());
            }
            block
        })
        .collect();
    let counts = VerdictCounts::of_cases(&results.campaign, results.cases());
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
        rig_column => rig_column(),
        rows => v(&rows),
        plots => v(&plots),
        no_plots => v(&no_plots),
        large => large,
        cases_total => results.len(),
        worst_rows => WORST_ROWS.min(results.len()),
        plotted_cases => PLOTTED_CASES,
        compact_json => Value::from_safe_string(compact_json),
        compact_shown => COMPACT_SHOWN,
        cert_large => large.then(|| v(cert_large(results, cert, &ordered, shown))),
        fmea => v(fmea),
        cert => cert.template_value(),
        cred => v(credibility_table(results)),
        twin => v(twin_table(results)),
    };
    super::templates::environment()?
        .get_template("report.html")?
        .render_captured_to(ctx, w)
        .map(|_| ())
}

/// The searchable table's data, JSON for a `<script type="application/json">` element:
/// `{"frames": [...], "faults": [...], "cases": [[id, verdict, frame index, faults index,
/// fall, status after fault, score, level, has a full row], ...]}` in campaign order, with
/// `</` written `<\/` so that no value can end the script element.
fn compact_json(results: &ResultsStream, full: &std::collections::HashSet<&str>) -> String {
    type Table = (Vec<String>, std::collections::HashMap<String, usize>);
    fn index(t: &mut Table, s: String) -> usize {
        if let Some(&i) = t.1.get(&s) {
            return i;
        }
        t.0.push(s.clone());
        t.1.insert(s, t.0.len() - 1);
        t.0.len() - 1
    }
    fn json<T: Serialize + ?Sized>(out: &mut String, v: &T) {
        // Serialising plain strings, numbers and lists of them cannot fail.
        out.push_str(&serde_json::to_string(v).unwrap_or_default());
    }
    let mut frames: Table = Default::default();
    let mut faults: Table = Default::default();
    // Each case's row is written as it is made (a JSON value per case cost ~1 KB a case);
    // the keys in serde_json's order (sorted), as the object was written before.
    let mut out = String::from("{\"cases\":[");
    for (i, c) in results.cases().enumerate() {
        let c = &c;
        let a = c.assessment.as_ref();
        if i > 0 {
            out.push(',');
        }
        json(
            &mut out,
            &(
                &c.id,
                c.verdict.as_str(),
                index(&mut frames, c.frame.clone()),
                index(&mut faults, fault_list(c)),
                a.map_or("", |a| yes_no(Some(a.is_fall))),
                a.and_then(|a| a.status_after_fault.as_deref())
                    .unwrap_or_default(),
                a.map_or(String::new(), |a| fixed(a.safety_score, 3)),
                a.map_or("", |a| a.safety_level.as_str()),
                u8::from(full.contains(c.id.as_str())),
            ),
        );
    }
    out.push_str("],\"faults\":");
    json(&mut out, &faults.0);
    out.push_str(",\"frames\":");
    json(&mut out, &frames.0);
    out.push('}');
    out.replace("</", "<\\/")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::Results;

    /// The compact table written row by row equals the JSON value it was built as before.
    #[test]
    fn the_compact_table_is_the_json_value_written_row_by_row() {
        use crate::results::sample;
        let mut cases: Vec<CaseResult> = (0..7)
            .map(|i| {
                let v = if i % 3 == 0 {
                    crate::results::Verdict::Fail
                } else {
                    crate::results::Verdict::Pass
                };
                let mut c = sample::case(
                    i,
                    &format!("C</{i}"),
                    v,
                    Some(sample::assessment(
                        i % 3 == 0,
                        0.1 * i as f64,
                        crate::results::SafetyLevel::Slight,
                    )),
                );
                c.frame = format!("f{}", i % 2);
                c
            })
            .collect();
        cases[4].assessment = None;
        cases[4].verdict = crate::results::Verdict::Error;
        let results = Results {
            campaign: sample::meta("k", 7),
            cases,
            searches: vec![],
            monte_carlo: vec![],
            twin: None,
        };
        let full: std::collections::HashSet<&str> = ["C</1", "C</4"].into_iter().collect();
        let mut frames: Vec<String> = vec![];
        let mut faults: Vec<String> = vec![];
        let rows: Vec<serde_json::Value> = results
            .cases
            .iter()
            .map(|c| {
                let a = c.assessment.as_ref();
                let at = |t: &mut Vec<String>, s: String| {
                    t.iter().position(|x| *x == s).unwrap_or_else(|| {
                        t.push(s);
                        t.len() - 1
                    })
                };
                serde_json::json!([
                    c.id,
                    c.verdict.as_str(),
                    at(&mut frames, c.frame.clone()),
                    at(&mut faults, fault_list(c)),
                    a.map_or("", |a| yes_no(Some(a.is_fall))),
                    a.and_then(|a| a.status_after_fault.as_deref())
                        .unwrap_or_default(),
                    a.map_or(String::new(), |a| fixed(a.safety_score, 3)),
                    a.map_or("", |a| a.safety_level.as_str()),
                    u8::from(full.contains(c.id.as_str())),
                ])
            })
            .collect();
        let value = serde_json::json!({"frames": frames, "faults": faults, "cases": rows})
            .to_string()
            .replace("</", "<\\/");
        assert_eq!(compact_json(&ResultsStream::from(results), &full), value);
        assert!(!value.contains("</"));
    }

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
