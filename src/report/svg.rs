//! A small line-chart renderer for the HTML report: inline SVG with axes, "nice" ticks, unit
//! labels, a legend and a marked injection time. Deterministic (fixed-precision coordinates)
//! and self-contained (no script, no external font).

use super::text::xml_escape;
use crate::basics::math;
use std::fmt::Write;

/// Colours of successive series (colour-blind-safe palette).
pub const PALETTE: [&str; 8] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442",
];

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    pub name: String,
    pub t_s: &'a [f64],
    pub y: &'a [f64],
}

/// A vertical marker (the injection time, a fall).
#[derive(Debug, Clone)]
pub struct Marker {
    pub t_s: f64,
    pub label: String,
    pub color: &'static str,
}

/// A chart: title, y-axis label with its unit, the series, the markers, and the time window.
#[derive(Debug, Clone)]
pub struct Chart<'a> {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
    pub markers: Vec<Marker>,
    /// Time window shown, s; `None` = the data's extent.
    pub window_s: Option<(f64, f64)>,
}

const W: f64 = 560.0;
const H: f64 = 230.0;
const LEFT: f64 = 62.0;
const RIGHT: f64 = 14.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 58.0;

/// "Nice" tick positions covering `[lo, hi]`: steps of 1, 2 or 5 × 10ⁿ, about `target` ticks.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = math::powf(10f64, math::log10(raw).floor());
    // The 1/2/5 step whose tick count is nearest the target.
    let count = |s: f64| ((hi - lo) / s - target as f64).abs();
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .min_by(|a, b| count(*a).total_cmp(&count(*b)))
        .unwrap_or(mag);
    let first = (lo / step).ceil();
    let last = (hi / step).floor();
    let n = (last - first).max(0.0) as usize;
    (0..=n.min(50))
        .map(|i| {
            let v = (first + i as f64) * step;
            // Snap float noise (0.6000000000000001 → 0.6) to the step's decimals.
            tick_label(v, step).parse().unwrap_or(v)
        })
        .collect()
}

/// Label of a tick with just enough decimals for the step.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-math::log10(step).floor()) as usize
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// The y range of the data inside the window, padded; a flat or empty series gets a unit span.
fn y_range(chart: &Chart<'_>, t0: f64, t1: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &chart.series {
        for (t, y) in s.t_s.iter().zip(s.y) {
            if *t >= t0 && *t <= t1 && y.is_finite() {
                lo = lo.min(*y);
                hi = hi.max(*y);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let pad = if lo.abs() > 1e-9 { lo.abs() * 0.1 } else { 0.5 };
        return (lo - pad, hi + pad);
    }
    let pad = (hi - lo) * 0.06;
    (lo - pad, hi + pad)
}

/// The time extent of the data.
fn t_range(chart: &Chart<'_>) -> (f64, f64) {
    if let Some(w) = chart.window_s {
        return w;
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &chart.series {
        for t in s.t_s.iter().filter(|t| t.is_finite()) {
            lo = lo.min(*t);
            hi = hi.max(*t);
        }
    }
    if !lo.is_finite() || hi <= lo {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

/// Renders the chart as an `<svg>` element. A chart with no finite sample says so.
pub fn render(chart: &Chart<'_>) -> String {
    let (t0, t1) = t_range(chart);
    let (y0, y1) = y_range(chart, t0, t1);
    let pw = W - LEFT - RIGHT;
    let ph = H - TOP - BOTTOM;
    let x_of = |t: f64| LEFT + (t - t0) / (t1 - t0) * pw;
    let y_of = |y: f64| TOP + (1.0 - (y - y0) / (y1 - y0)) * ph;

    let mut s = String::new();
    let title = xml_escape(&chart.title);
    let _ = write!(
        s,
        "<svg class=\"chart\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {W} {H}\" width=\"{W}\" height=\"{H}\" role=\"img\" aria-label=\"{title}\">"
    );
    let _ = write!(s, "<title>{title}</title>");
    let _ = write!(
        s,
        "<rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"#fcfcfd\" stroke=\"#c8ccd4\"/>"
    );
    let _ = write!(s, "<text x=\"{LEFT}\" y=\"18\" class=\"ct\">{title}</text>");

    // Grid and ticks.
    let yt = nice_ticks(y0, y1, 5);
    let ystep = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    for v in &yt {
        let y = y_of(*v);
        let _ = write!(
            s,
            "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" class=\"grid\"/>",
            LEFT + pw
        );
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" class=\"tk\" text-anchor=\"end\">{}</text>",
            LEFT - 5.0,
            y + 3.5,
            tick_label(*v, ystep)
        );
    }
    let xt = nice_ticks(t0, t1, 8);
    let xstep = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
    for v in &xt {
        let x = x_of(*v);
        let _ = write!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" class=\"grid\"/>",
            TOP + ph
        );
        let _ = write!(
            s,
            "<text x=\"{x:.1}\" y=\"{:.1}\" class=\"tk\" text-anchor=\"middle\">{}</text>",
            TOP + ph + 14.0,
            tick_label(*v, xstep)
        );
    }
    let _ = write!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" class=\"al\" text-anchor=\"middle\">time (s)</text>",
        LEFT + pw / 2.0,
        TOP + ph + 30.0
    );
    let _ = write!(
        s,
        "<text transform=\"translate(14 {:.1}) rotate(-90)\" class=\"al\" text-anchor=\"middle\">{}</text>",
        TOP + ph / 2.0,
        xml_escape(&chart.y_label)
    );

    // Markers.
    for m in &chart.markers {
        if m.t_s < t0 || m.t_s > t1 || !m.t_s.is_finite() {
            continue;
        }
        let x = x_of(m.t_s);
        let _ = write!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"/>",
            TOP + ph,
            m.color
        );
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" class=\"mk\" fill=\"{}\">{}</text>",
            x + 3.0,
            TOP + 11.0,
            m.color,
            xml_escape(&m.label)
        );
    }

    // Lines, clipped to the plot area; non-finite samples break the line.
    let mut any = false;
    for (i, ser) in chart.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let mut d = String::new();
        let mut pen_down = false;
        for (t, y) in ser.t_s.iter().zip(ser.y) {
            if !(t.is_finite() && y.is_finite()) || *t < t0 || *t > t1 {
                pen_down = false;
                continue;
            }
            let _ = write!(
                d,
                "{}{:.1} {:.1}",
                if pen_down { " L" } else { " M" },
                x_of(*t),
                y_of(*y)
            );
            pen_down = true;
            any = true;
        }
        if !d.is_empty() {
            let _ = write!(
                s,
                "<path d=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.4\" stroke-linejoin=\"round\"/>",
                d.trim_start()
            );
        }
    }
    if !any {
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" class=\"al\" text-anchor=\"middle\">no data in this window</text>",
            LEFT + pw / 2.0,
            TOP + ph / 2.0
        );
    }

    // Legend below the axis label.
    let mut lx = LEFT;
    let ly = H - 8.0;
    for (i, ser) in chart.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let _ = write!(
            s,
            "<line x1=\"{lx:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{color}\" stroke-width=\"2.5\"/>",
            ly - 4.0,
            lx + 16.0,
            ly - 4.0
        );
        let name = xml_escape(&ser.name);
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{ly:.1}\" class=\"lg\">{name}</text>",
            lx + 20.0
        );
        lx += 30.0 + 6.5 * ser.name.chars().count() as f64;
    }
    s.push_str("</svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        let t = nice_ticks(-0.37, 0.81, 5);
        assert_eq!(t, vec![-0.2, 0.0, 0.2, 0.4, 0.6, 0.8]);
        assert!(t.iter().all(|v| *v >= -0.37 && *v <= 0.81));
    }

    #[test]
    fn tick_labels_use_the_decimals_of_the_step() {
        assert_eq!(tick_label(0.4, 0.2), "0.4");
        assert_eq!(tick_label(-0.0, 0.2), "0.0");
        assert_eq!(tick_label(15.0, 5.0), "15");
    }

    #[test]
    fn a_chart_marks_the_injection_and_escapes_its_labels() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 1.0, f64::NAN, 2.0];
        let svg = render(&Chart {
            title: "alt <m>".into(),
            y_label: "altitude (m)".into(),
            series: vec![Series {
                name: "alt".into(),
                t_s: &t,
                y: &y,
            }],
            markers: vec![Marker {
                t_s: 1.5,
                label: "injection".into(),
                color: "#b00020",
            }],
            window_s: None,
        });
        assert!(svg.contains("alt &lt;m&gt;"));
        assert!(svg.contains(">injection</text>"));
        // The NaN breaks the line into two pieces.
        assert_eq!(svg.matches(" M").count() + svg.matches("d=\"M").count(), 2);
    }

    #[test]
    fn an_empty_chart_says_so_instead_of_drawing_nothing() {
        let svg = render(&Chart {
            title: "x".into(),
            y_label: "y".into(),
            series: vec![],
            markers: vec![],
            window_s: None,
        });
        assert!(svg.contains("no data in this window"));
    }
}
