//! Report material collected while a trace streams past: decimated plot series and the
//! event log. Both are bounded by the flight's length (plots at [`PLOT_HZ`]), never by the
//! campaign's size; they are written to the per-case file `flights/CASE.json`.

use crate::results::{EventRecord, PlotSeries};
use crate::trace::{TraceEvent, TraceRow, TraceSink};

/// Rate of the plot series, Hz.
pub const PLOT_HZ: f64 = 10.0;

/// Whether to keep plot series in the results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotPolicy {
    All,
    None,
}

impl PlotPolicy {
    /// Plots for every case: since results format 2 they go to the per-case file
    /// (`flights/CASE.json`), not results.json, so they no longer grow it with the campaign
    /// (bounded per flight: [`PLOT_HZ`]). `cases` is kept for callers; it no longer matters.
    pub fn auto(_cases: usize) -> PlotPolicy {
        PlotPolicy::All
    }
}

/// Collects plot series (if enabled) and every event.
pub struct ReportSink {
    plots: Option<PlotSeries>,
    next_t_s: f64,
    pub events: Vec<EventRecord>,
}

/// Round to 4 decimals: plots need no more, and it keeps results small.
fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

impl ReportSink {
    pub fn new(policy: PlotPolicy) -> ReportSink {
        ReportSink {
            plots: (policy == PlotPolicy::All).then(PlotSeries::default),
            next_t_s: 0.0,
            events: Vec::new(),
        }
    }

    pub fn into_parts(self) -> (Option<PlotSeries>, Vec<EventRecord>) {
        (self.plots, self.events)
    }
}

impl TraceSink for ReportSink {
    fn row(&mut self, row: &TraceRow) {
        let Some(p) = self.plots.as_mut() else { return };
        if row.t_s + 1e-9 < self.next_t_s {
            return;
        }
        self.next_t_s = row.t_s + 1.0 / PLOT_HZ;
        p.t_s.push(r4(row.t_s));
        p.alt_m.push(r4(-row.pos_ned_m[2]));
        p.vel_n_mps.push(r4(row.vel_ned_mps[0]));
        p.vel_e_mps.push(r4(row.vel_ned_mps[1]));
        p.vel_d_mps.push(r4(row.vel_ned_mps[2]));
        p.roll_deg.push(r4(row.euler_rad[0].to_degrees()));
        p.pitch_deg.push(r4(row.euler_rad[1].to_degrees()));
        p.yaw_deg.push(r4(row.euler_rad[2].to_degrees()));
        if p.rotor_speed_radps.len() < row.motor_count {
            p.rotor_speed_radps.resize(row.motor_count, Vec::new());
        }
        for (i, s) in p.rotor_speed_radps.iter_mut().enumerate() {
            s.push(r4(row.rotor_speed_radps[i]));
        }
    }

    fn event(&mut self, ev: &TraceEvent) {
        self.events.push(EventRecord {
            t_s: r4(ev.t_s),
            event: ev.kind.name().to_string(),
            detail: ev.kind.detail(),
        });
    }
}
