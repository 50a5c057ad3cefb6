//! The outcome of one flight, computed while the trace streams past.
//!
//! [`OutcomeAccumulator`] sees the ground truth at every physics step (through
//! [`OutcomeAccumulator::tick`]) and the flight's events (it is a [`TraceSink`]). It keeps
//! only running statistics plus the **profust indicator series** of this one flight, which
//! are bounded by the flight's length, never by the campaign's size.
//!
//! Rules (all thresholds are fields of [`OutcomeParams`]):
//!
//! * **Take-off**: the vehicle counts as airborne once its true height exceeds
//!   `airborne_alt_m`; fall rules apply only after that.
//! * **Fall** (`is_fall`), first rule to fire, evaluated on live truth:
//!   1. `descent` — the reference's rule: height < `fall_alt_m` (1.2 m) and descent rate
//!      > `fall_descent_mps` (3.5 m/s), checked at each recording tick;
//!   2. `impact` — a ground contact at a true speed > `fall_descent_mps`;
//!   3. `loss_of_control` — a ground contact that was not a commanded landing, with a true
//!      tilt > `loss_tilt_rad` at contact or within 0.5 s after it, or at a speed >
//!      `unplanned_contact_mps`.
//! * **fall_vel_mps** — the reference's FallVel (profust.md §6): the maximum over *all*
//!   N/E/D elements of the recorded velocity array up to the fall row, including its
//!   artificial zero row, rounded half-even to 2 decimals. It is ≥ 0 and is *not* the impact
//!   speed; that is `impact_speed_mps` (true speed just before the first ground contact after
//!   take-off, or after the fall once one is detected).
//! * **fall_energy_j** = round_half_even(0.5·m·FallVel², 2) with the frame's mass (0.5·m
//!   first, as the reference); `impact_energy_j` likewise from the impact speed.
//! * **status_after_fault** over the window from the first injection to the end of the
//!   flight, first match wins: `lost_control_crashed` (a fall); `failsafe_landing` (the
//!   autopilot took a failsafe after the injection: descend, landing or disarm);
//!   `shakes` (RMS of the true body-rate jitter — rates minus their 0.5 s running mean, so
//!   commanded manoeuvres do not count — > `shake_rms_radps` and > `shake_ratio` × the same
//!   RMS over the last 5 s before the injection); `drifts_off_track` (true position ever more than
//!   `drift_m` from the mission's commanded path after the injection, see
//!   `crate::mission::reference`: a leg flown as commanded is no drift); otherwise `stable`.
//! * **hold profile** ([`HoldProfile`]) from the first injection to the fall or the end, in
//!   bins of [`HOLD_BIN_S`]: per bin the largest position error (m) from the hold point (the
//!   mission setpoint while it lies within 5 m of the injection position, else the injection
//!   position itself), the largest |body yaw rate| (rad/s) and the largest |heading change|
//!   (deg, wrapped to ±180) since the injection. It lets a criterion ask "does it still
//!   *hover*" (hold station and heading after a settling time), not only "does it not fall":
//!   a quadrotor that lost yaw authority can survive spinning (see `crate::search`).
//! * **Profust series** (reference conventions, profust.md §6): rows of true NED velocity,
//!   NED position and body rates recorded at `recording_hz` from the first tick after the
//!   arm; index 0 is an artificial zero row; `inject_index` = the last row recorded before
//!   the first fault acts; `exit_index` = the last row; `fall_index` = the row recorded when
//!   the fall was detected (0 = none). Recording stops at the fall, as on the platform.
//!   Beside them, the deviation of the true position and velocity from the mission's command
//!   at that instant (`pos_dev`, `vel_dev`), which the default indicators score.

use crate::basics::math;
use crate::basics::num::round_np;
use crate::campaign::{FallRule, FallRuleKind};
use crate::fault::EffectCheck;
use crate::mission::reference::{Commanded, Deviation, PathReference};
pub use crate::results::hold::{HOLD_BIN_S, HoldProfile};
use crate::signals::TruthState;
use crate::trace::{AssessmentRow, EventKind, TraceEvent, TraceRow, TraceSink};
use nalgebra::Vector3;
use serde::Serialize;

/// Heading (yaw, rad, ±π) of a body→NED attitude: the Z-Y-X yaw angle, from the quaternion
/// directly (one atan2; the step loop calls it after every injection).
fn heading_rad(att: &nalgebra::UnitQuaternion<f64>) -> f64 {
    let q = att.quaternion();
    math::atan2(
        2.0 * (q.w * q.k + q.i * q.j),
        1.0 - 2.0 * (q.j * q.j + q.k * q.k),
    )
}

/// `a − b` for two angles in ±π, wrapped to ±π (rad).
fn angle_diff_rad(a: f64, b: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let d = a - b;
    if d > PI {
        d - TAU
    } else if d < -PI {
        d + TAU
    } else {
        d
    }
}

/// Thresholds of the outcome rules.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutcomeParams {
    pub recording_hz: f64,
    pub airborne_alt_m: f64,
    pub fall_alt_m: f64,
    pub fall_descent_mps: f64,
    /// The campaign's `fall_at_end` rule: a flight that ends airborne and descending faster
    /// than `fall_descent_mps` is a fall (rule `fall_at_end`) even if no other rule fired.
    pub fall_at_end: bool,
    pub loss_tilt_rad: f64,
    pub unplanned_contact_mps: f64,
    pub shake_rms_radps: f64,
    pub shake_ratio: f64,
    pub drift_m: f64,
}

impl Default for OutcomeParams {
    fn default() -> Self {
        OutcomeParams {
            recording_hz: 125.0,
            airborne_alt_m: 0.5,
            fall_alt_m: 1.2,
            fall_descent_mps: 3.5,
            fall_at_end: false,
            loss_tilt_rad: 60f64.to_radians(),
            unplanned_contact_mps: 1.0,
            shake_rms_radps: 0.15,
            shake_ratio: 2.0,
            drift_m: 2.0,
        }
    }
}

impl OutcomeParams {
    /// The default thresholds with the campaign's fall rule (`assessment.fall`): its height and
    /// descent speed drive the descent and impact rules, `rule: fall_at_end` adds the rule at
    /// the end of the flight.
    pub fn with_fall(fall: &FallRule) -> OutcomeParams {
        OutcomeParams {
            fall_alt_m: fall.max_alt_m,
            fall_descent_mps: fall.min_descent_mps,
            fall_at_end: fall.rule == FallRuleKind::FallAtEnd,
            ..OutcomeParams::default()
        }
    }
}

/// A sensor the autopilot flagged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detection {
    pub sensor: String,
    pub reason: String,
    pub t_s: f64,
    /// Seconds after the first injection (negative: flagged before it).
    pub since_injection_s: Option<f64>,
}

/// How the vehicle behaved after the fault (see the module rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StatusAfterFault {
    Stable,
    Shakes,
    DriftsOffTrack,
    FailsafeLanding,
    LostControlCrashed,
}

impl StatusAfterFault {
    /// FMEA severity 1–5 from the outcome (safety-math.md §3): crash 5, failsafe 4,
    /// mission lost (drift) 3, degraded (shakes) 2, unaffected 1.
    pub fn severity(self) -> u8 {
        match self {
            StatusAfterFault::Stable => 1,
            StatusAfterFault::Shakes => 2,
            StatusAfterFault::DriftsOffTrack => 3,
            StatusAfterFault::FailsafeLanding => 4,
            StatusAfterFault::LostControlCrashed => 5,
        }
    }
}

/// The indicator series for the per-case profust assessment, in the reference's form.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ProfustSeries {
    pub rate_hz: f64,
    /// True NED velocity rows (m/s); row 0 is the artificial zero row.
    pub vel: Vec<[f64; 3]>,
    /// True NED position rows (m); row 0 = zeros.
    pub pos: Vec<[f64; 3]>,
    /// True body rates (rad/s); row 0 = zeros.
    pub ang: Vec<[f64; 3]>,
    /// True position minus the mission's commanded path (m, NED; `crate::mission::reference`);
    /// row 0 = zeros.
    pub pos_dev: Vec<[f64; 3]>,
    /// True velocity minus the mission's commanded motion (m/s, NED); row 0 = zeros.
    pub vel_dev: Vec<[f64; 3]>,
    pub inject_index: usize,
    pub exit_index: usize,
    /// 0 = no fall.
    pub fall_index: usize,
    /// FallEnergy as the reference passes it (J).
    pub fall_energy_j: f64,
}

impl ProfustSeries {
    /// An empty series at `rate_hz`: only the reference's artificial zero row (row 0).
    fn with_zero_row(rate_hz: f64) -> ProfustSeries {
        ProfustSeries {
            rate_hz,
            vel: vec![[0.0; 3]],
            pos: vec![[0.0; 3]],
            ang: vec![[0.0; 3]],
            pos_dev: vec![[0.0; 3]],
            vel_dev: vec![[0.0; 3]],
            ..Default::default()
        }
    }
}

/// Post-injection statistics behind `status_after_fault`.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct PostFaultMetrics {
    pub rate_rms_radps: f64,
    pub pre_rate_rms_radps: f64,
    /// Largest distance from the mission's commanded path after the injection (m).
    pub max_path_deviation_m: f64,
    pub max_tilt_deg: f64,
    /// Station and heading keeping per bin after the injection (empty without injection).
    pub hold: HoldProfile,
}

pub use crate::results::{MissionCompletion, MissionProblem};

/// Everything known about one flight's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightOutcome {
    pub case_id: String,
    pub seed: u64,
    pub end_t_s: f64,
    pub end_reason: String,
    pub injection_t_s: Option<f64>,
    pub is_fall: bool,
    pub fall_rule: Option<String>,
    pub fall_time_s: Option<f64>,
    pub fall_time_since_injection_s: Option<f64>,
    pub fall_vel_mps: f64,
    pub fall_energy_j: f64,
    pub impact_speed_mps: Option<f64>,
    pub impact_energy_j: Option<f64>,
    pub status_after_fault: Option<StatusAfterFault>,
    pub post_fault: PostFaultMetrics,
    /// All effects effective (None: nothing injected).
    pub fault_effective: Option<bool>,
    pub fault_effects: Vec<EffectCheck>,
    /// A faulted sensor was flagged at or after the injection.
    pub detected: bool,
    pub detection_time_s: Option<f64>,
    pub detections: Vec<Detection>,
    pub failsafes: Vec<(String, f64)>,
    /// Whether the case's steps completed as written (set by the flight loop; `None` for a
    /// flight assessed from a log, which has no sequence to check).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mission: Option<MissionCompletion>,
    #[serde(skip)]
    pub profust: ProfustSeries,
}

/// Builds a [`FlightOutcome`] from the streamed truth and events.
#[derive(Debug, Clone)]
pub struct OutcomeAccumulator {
    prm: OutcomeParams,
    mass_kg: f64,
    series: ProfustSeries,
    armed_t: Option<f64>,
    next_rec_t: f64,
    recording: bool,
    airborne: bool,
    prev_vel: Vector3<f64>,
    prev_on_ground: bool,
    injection_t: Option<f64>,
    inject_pos: Option<Vector3<f64>>,
    inject_heading_rad: f64,
    hold: HoldProfile,
    fall: Option<(&'static str, f64)>,
    contact_t: Option<f64>,
    contact_planned: bool,
    impact_speed: Option<f64>,
    post_sq: f64,
    post_n: u64,
    pre_ring: Box<[f64]>,
    pre_i: usize,
    pre_n: usize,
    /// Least cos(tilt) after the injection: the largest tilt is its acos, taken once at the end.
    min_tilt_cos: f64,
    failsafes: Vec<(String, f64)>,
    detections: Vec<Detection>,
    faulted_sensors: Vec<&'static str>,
    last_t: f64,
    prev_t: f64,
    rate_mean: Vector3<f64>,
    /// Record a row at every tick (real logs) instead of at `recording_hz`.
    every_tick: bool,
    /// The mission's command in force (set by the flight loop before each tick).
    commanded: Commanded,
    reference: PathReference,
    deviation: Deviation,
    /// Largest distance from the commanded path after the injection (m).
    max_path_dev: f64,
    /// The last tick recorded a row not yet taken by [`Self::take_recorded_row`].
    row_pending: bool,
}

impl OutcomeAccumulator {
    /// `faulted_sensors`: names of the sensors the case's faults act on (for `detected`).
    pub fn new(mass_kg: f64, prm: OutcomeParams, faulted_sensors: Vec<&'static str>) -> Self {
        let rate = prm.recording_hz.max(1.0);
        OutcomeAccumulator {
            series: ProfustSeries::with_zero_row(rate),
            prm,
            mass_kg,
            armed_t: None,
            next_rec_t: 0.0,
            recording: false,
            airborne: false,
            prev_vel: Vector3::zeros(),
            prev_on_ground: true,
            injection_t: None,
            inject_pos: None,
            inject_heading_rad: 0.0,
            hold: HoldProfile {
                bin_s: HOLD_BIN_S,
                ..Default::default()
            },
            fall: None,
            contact_t: None,
            contact_planned: false,
            impact_speed: None,
            post_sq: 0.0,
            post_n: 0,
            // 5 s of pre-injection rate magnitudes at the recording rate.
            pre_ring: vec![0.0; (5.0 * rate) as usize + 1].into_boxed_slice(),
            pre_i: 0,
            pre_n: 0,
            min_tilt_cos: 1.0,
            failsafes: Vec::new(),
            detections: Vec::new(),
            faulted_sensors,
            last_t: 0.0,
            prev_t: 0.0,
            rate_mean: Vector3::zeros(),
            every_tick: false,
            commanded: Commanded::Nothing,
            reference: PathReference::default(),
            deviation: Deviation::default(),
            max_path_dev: 0.0,
            row_pending: false,
        }
    }

    /// Records one row per [`tick`](Self::tick) instead of one per `1/recording_hz`: for a
    /// real log, whose samples already are the recording (one log sample = one row, as the
    /// reference replays a log). `rate_hz` is the log's sample rate: the profust DataFreq and
    /// the size of the 5 s pre-injection window. Every fall and status rule stays the same.
    pub fn recording_every_tick(mut self, rate_hz: f64) -> Self {
        let rate = if rate_hz.is_finite() {
            rate_hz.clamp(1.0, 10_000.0)
        } else {
            1.0
        };
        self.every_tick = true;
        self.series.rate_hz = rate;
        self.pre_ring = vec![0.0; (5.0 * rate) as usize + 1].into_boxed_slice();
        self.pre_i = 0;
        self.pre_n = 0;
        self
    }

    pub fn fall(&self) -> Option<(&'static str, f64)> {
        self.fall
    }

    pub fn airborne(&self) -> bool {
        self.airborne
    }

    /// The mission's command in force from now on: the reference the default indicators and
    /// the drift rule measure the flight against (`crate::mission::reference`).
    pub fn set_command(&mut self, c: Commanded) {
        self.commanded = c;
    }

    fn record(&mut self, tr: &TruthState) {
        let v = tr.vel_ned_mps;
        let p = tr.pos_ned_m;
        let w = tr.rates_radps;
        self.series.vel.push([v.x, v.y, v.z]);
        self.series.pos.push([p.x, p.y, p.z]);
        self.series.ang.push([w.x, w.y, w.z]);
        let (dp, dv) = (self.deviation.pos_m, self.deviation.vel_mps);
        self.series.pos_dev.push([dp.x, dp.y, dp.z]);
        self.series.vel_dev.push([dv.x, dv.y, dv.z]);
        self.row_pending = true;
    }

    /// The row the last [`tick`](Self::tick) recorded into the indicator series, once (so a
    /// flight log can keep the assessment's input exactly; see [`AssessmentRow`]).
    pub fn take_recorded_row(&mut self) -> Option<AssessmentRow> {
        if !std::mem::take(&mut self.row_pending) {
            return None;
        }
        let s = &self.series;
        let last = s.vel.len() - 1;
        Some(AssessmentRow {
            t_s: self.last_t,
            vel_ned_mps: s.vel[last],
            pos_ned_m: s.pos[last],
            rates_radps: s.ang[last],
            pos_dev_m: s.pos_dev[last],
            vel_dev_mps: s.vel_dev[last],
        })
    }

    /// Replaces the indicator series by `rows` (the rows a flight recorded, read back from
    /// its log), recorded at `rate_hz`, before [`finish`](Self::finish): the profust input,
    /// FallVel and the fall energy then come from exactly the samples the flight was assessed
    /// on, while the fall and status rules keep what this accumulator saw. The injection row
    /// is the last of the first `rows_before_injection` rows; when this accumulator found a
    /// fall, the fall row is the last row (a flight's recording stops at its fall).
    pub fn use_recorded_rows(
        &mut self,
        rows: &[AssessmentRow],
        rate_hz: f64,
        rows_before_injection: usize,
    ) {
        let mut s = ProfustSeries::with_zero_row(rate_hz);
        for r in rows {
            s.vel.push(r.vel_ned_mps);
            s.pos.push(r.pos_ned_m);
            s.ang.push(r.rates_radps);
            s.pos_dev.push(r.pos_dev_m);
            s.vel_dev.push(r.vel_dev_mps);
        }
        s.inject_index = rows_before_injection.min(rows.len());
        if self.fall.is_some() {
            s.fall_index = rows.len();
        }
        self.series = s;
        self.row_pending = false;
    }

    /// One physics step of truth. `mission_sp` = the mission's position setpoint, if any;
    /// `landing` = a landing is commanded (mission or autopilot). Returns the fall rule when
    /// a fall is detected at this step.
    pub fn tick(
        &mut self,
        tr: &TruthState,
        mission_sp: Option<Vector3<f64>>,
        landing: bool,
    ) -> Option<&'static str> {
        let t = tr.t_s;
        self.last_t = t;
        let alt = tr.alt_m();
        if alt > self.prm.airborne_alt_m {
            self.airborne = true;
        }
        // Tilt from the vertical, rad; computed only where a rule needs it (acos is a
        // library call, and most steps need none).
        // cos of the tilt from the vertical; the tilt (rad) only where a rule needs it (acos is
        // a library call, and most steps need none).
        let tilt_cos = || {
            let up = tr.att.transform_vector(&Vector3::new(0.0, 0.0, -1.0));
            (-up.z).clamp(-1.0, 1.0)
        };
        let tilt = || math::acos(tilt_cos());
        let dt = (t - self.prev_t).max(0.0);
        self.prev_t = t;
        self.rate_mean += (tr.rates_radps - self.rate_mean) * (dt / 0.5).min(1.0);
        let jitter = (tr.rates_radps - self.rate_mean).norm();
        if self.recording {
            self.deviation =
                self.reference
                    .update(t, self.commanded, &tr.pos_ned_m, &tr.vel_ned_mps);
        }
        let mut fired = None;
        // Recording at the fixed rate, from the first tick after the arm.
        let rec_tick = self.recording && (self.every_tick || t + 1e-9 >= self.next_rec_t);
        if rec_tick {
            self.record(tr);
            self.next_rec_t += 1.0 / self.series.rate_hz;
            let wn = jitter;
            if self.injection_t.is_none() {
                let len = self.pre_ring.len();
                self.pre_ring[self.pre_i] = wn * wn;
                self.pre_i = (self.pre_i + 1) % len;
                self.pre_n = (self.pre_n + 1).min(len);
            }
            if self.fall.is_none()
                && self.airborne
                && alt < self.prm.fall_alt_m
                && tr.vel_ned_mps.z > self.prm.fall_descent_mps
            {
                fired = Some("descent");
            }
        }
        // Ground contact.
        if tr.on_ground && !self.prev_on_ground && self.airborne {
            let speed = self.prev_vel.norm();
            if self.impact_speed.is_none() {
                self.impact_speed = Some(speed);
            }
            self.contact_t = Some(t);
            self.contact_planned = landing;
            if self.fall.is_none() && fired.is_none() {
                if speed > self.prm.fall_descent_mps {
                    fired = Some("impact");
                } else if !landing
                    && (speed > self.prm.unplanned_contact_mps || tilt() > self.prm.loss_tilt_rad)
                {
                    fired = Some("loss_of_control");
                }
            }
        }
        if let Some(tc) = self.contact_t
            && self.fall.is_none()
            && fired.is_none()
            && tr.on_ground
            && !self.contact_planned
            && t - tc <= 0.5
            && tilt() > self.prm.loss_tilt_rad
        {
            fired = Some("loss_of_control");
        }
        if let Some(rule) = fired {
            self.fall = Some((rule, t));
            if self.recording {
                if !rec_tick {
                    self.record(tr);
                }
                self.series.fall_index = self.series.vel.len() - 1;
                self.recording = false;
            }
            // The impact that belongs to the fall.
            if rule != "descent" {
                self.impact_speed = Some(self.prev_vel.norm());
            } else {
                self.impact_speed = None;
            }
        }
        if self.fall.is_some()
            && self.impact_speed.is_none()
            && tr.on_ground
            && !self.prev_on_ground
        {
            self.impact_speed = Some(self.prev_vel.norm());
        }
        // Post-injection statistics (up to the fall).
        if let Some(ti) = self.injection_t
            && self.fall.is_none()
        {
            self.max_path_dev = self.max_path_dev.max(self.deviation.pos_m.norm());
            if let Some(p0) = self.inject_pos {
                // The mission setpoint is the hold point while it lies within 5 m of where the
                // fault struck; otherwise (a new leg) the injection position is.
                let held_sp = mission_sp
                    .filter(|sp| sp.iter().all(|v| v.is_finite()) && (sp - p0).norm() < 5.0);
                let d_heading = angle_diff_rad(heading_rad(&tr.att), self.inject_heading_rad);
                let k = ((t - ti).max(0.0) / HOLD_BIN_S) as usize;
                self.hold.push_max(
                    k,
                    (tr.pos_ned_m - held_sp.unwrap_or(p0)).norm(),
                    tr.rates_radps.z.abs(),
                    d_heading.abs().to_degrees(),
                );
            }
            let wn = jitter;
            self.post_sq += wn * wn;
            self.post_n += 1;
            self.min_tilt_cos = self.min_tilt_cos.min(tilt_cos());
        }
        self.prev_vel = tr.vel_ned_mps;
        self.prev_on_ground = tr.on_ground;
        if self.injection_t.is_some() && self.inject_pos.is_none() {
            self.inject_pos = Some(tr.pos_ned_m);
            self.inject_heading_rad = heading_rad(&tr.att);
        }
        fired
    }

    /// Builds the outcome. `effects` = the simulator's effect checks.
    pub fn finish(
        mut self,
        case_id: &str,
        seed: u64,
        end_reason: &str,
        effects: Vec<EffectCheck>,
    ) -> FlightOutcome {
        if self.prm.fall_at_end
            && self.fall.is_none()
            && self.airborne
            && !self.prev_on_ground
            && self.prev_vel.z > self.prm.fall_descent_mps
        {
            self.fall = Some(("fall_at_end", self.prev_t));
            if self.recording {
                self.series.fall_index = self.series.vel.len() - 1;
                self.recording = false;
            }
        }
        let s = &mut self.series;
        s.exit_index = s.vel.len() - 1;
        let fall_vel = if s.fall_index > 0 {
            let m = s.vel[..=s.fall_index]
                .iter()
                .flat_map(|r| r.iter().copied())
                .fold(0.0f64, f64::max);
            round_np(m, 2)
        } else {
            0.0
        };
        let fall_energy = if s.fall_index > 0 || self.fall.is_some() {
            round_np(0.5 * self.mass_kg * fall_vel.powi(2), 2)
        } else {
            0.0
        };
        s.fall_energy_j = fall_energy;
        let post_rms = if self.post_n > 0 {
            (self.post_sq / self.post_n as f64).sqrt()
        } else {
            0.0
        };
        let pre_rms = if self.pre_n > 0 {
            (self.pre_ring[..self.pre_n].iter().sum::<f64>() / self.pre_n as f64).sqrt()
        } else {
            0.0
        };
        let inj = self.injection_t;
        let post_failsafe = inj.is_some_and(|ti| self.failsafes.iter().any(|(_, t)| *t >= ti));
        let status = inj.map(|_| {
            if self.fall.is_some() {
                StatusAfterFault::LostControlCrashed
            } else if post_failsafe {
                StatusAfterFault::FailsafeLanding
            } else if post_rms > self.prm.shake_rms_radps
                && post_rms > self.prm.shake_ratio * pre_rms
            {
                StatusAfterFault::Shakes
            } else if self.max_path_dev > self.prm.drift_m {
                StatusAfterFault::DriftsOffTrack
            } else {
                StatusAfterFault::Stable
            }
        });
        for d in self.detections.iter_mut() {
            d.since_injection_s = inj.map(|ti| d.t_s - ti);
        }
        let det = self
            .detections
            .iter()
            .filter(|d| {
                inj.is_some_and(|ti| d.t_s >= ti)
                    && self.faulted_sensors.iter().any(|s| *s == d.sensor)
            })
            .map(|d| d.t_s)
            .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))));
        let fault_effective = if effects.is_empty() {
            None
        } else {
            Some(effects.iter().all(|e| e.effective))
        };
        FlightOutcome {
            case_id: case_id.to_string(),
            seed,
            end_t_s: self.last_t,
            end_reason: end_reason.to_string(),
            injection_t_s: inj,
            is_fall: self.fall.is_some(),
            fall_rule: self.fall.map(|f| f.0.to_string()),
            fall_time_s: self.fall.map(|f| f.1),
            fall_time_since_injection_s: self.fall.and_then(|f| inj.map(|ti| f.1 - ti)),
            fall_vel_mps: fall_vel,
            fall_energy_j: fall_energy,
            impact_speed_mps: self.impact_speed,
            impact_energy_j: self
                .impact_speed
                .map(|v| round_np(0.5 * self.mass_kg * v.powi(2), 2)),
            status_after_fault: status,
            post_fault: PostFaultMetrics {
                rate_rms_radps: post_rms,
                pre_rate_rms_radps: pre_rms,
                max_path_deviation_m: self.max_path_dev,
                max_tilt_deg: math::acos(self.min_tilt_cos).to_degrees(),
                hold: std::mem::take(&mut self.hold).rounded(),
            },
            fault_effective,
            fault_effects: effects,
            detected: det.is_some(),
            detection_time_s: det,
            detections: self.detections,
            failsafes: self.failsafes,
            mission: None,
            profust: self.series,
        }
    }
}

impl TraceSink for OutcomeAccumulator {
    fn row(&mut self, _row: &TraceRow) {}

    fn event(&mut self, ev: &TraceEvent) {
        match &ev.kind {
            EventKind::Armed if self.armed_t.is_none() => {
                self.armed_t = Some(ev.t_s);
                self.recording = true;
                // The first row is recorded at the first tick after the arm.
                self.next_rec_t = ev.t_s + 1e-6;
            }
            EventKind::FaultInjected { .. } if self.injection_t.is_none() => {
                self.injection_t = Some(ev.t_s);
                self.series.inject_index = self.series.vel.len() - 1;
            }
            EventKind::Failsafe { kind } => self.failsafes.push((kind.to_string(), ev.t_s)),
            EventKind::AutopilotFailsafe { text } => self.failsafes.push((text.clone(), ev.t_s)),
            EventKind::AutopilotDetected { sensor, text } => self.detections.push(Detection {
                sensor: sensor.to_string(),
                reason: text.clone(),
                t_s: ev.t_s,
                since_injection_s: None,
            }),
            EventKind::FaultDetected { sensor, reason } => self.detections.push(Detection {
                sensor: sensor.to_string(),
                reason: reason.to_string(),
                t_s: ev.t_s,
                since_injection_s: None,
            }),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::MAX_MOTORS;
    use nalgebra::UnitQuaternion;

    fn truth(t: f64, z: f64, vz: f64, on_ground: bool) -> TruthState {
        TruthState {
            t_s: t,
            pos_ned_m: Vector3::new(0.0, 0.0, z),
            vel_ned_mps: Vector3::new(0.0, 0.0, vz),
            att: UnitQuaternion::identity(),
            rates_radps: Vector3::zeros(),
            specific_force_mps2: Vector3::zeros(),
            rotor_speed_radps: [0.0; MAX_MOTORS],
            motor_cmd: [0.0; MAX_MOTORS],
            motor_count: 4,
            battery_v: 16.0,
            battery_soc: 1.0,
            mass_kg: 1.515,
            wind_ned_mps: Vector3::zeros(),
            on_ground,
        }
    }

    fn ev(t: f64, kind: EventKind) -> TraceEvent {
        TraceEvent { t_s: t, kind }
    }

    #[test]
    fn round_np_rounds_ties_to_even_like_numpy() {
        assert_eq!(round_np(0.125, 2), 0.12);
        assert_eq!(round_np(0.135, 2), 0.14);
        assert_eq!(round_np(2.5, 0), 2.0);
    }

    /// Free fall from 15 m after an injection at 10 s: the descent rule fires below 1.2 m,
    /// FallVel is the largest recorded element, FallEnergy uses the frame mass.
    #[test]
    fn a_free_fall_is_a_fall_with_the_reference_fall_velocity() {
        let mut acc = OutcomeAccumulator::new(1.515, OutcomeParams::default(), vec![]);
        acc.event(&ev(0.0, EventKind::Armed));
        let dt: f64 = 0.001;
        let mut t: f64 = 0.0;
        let mut z: f64 = -15.0;
        let mut vz = 0.0;
        let mut fired = None;
        while t < 20.0 {
            t += dt;
            if (t - 10.0).abs() < dt / 2.0 {
                acc.event(&ev(
                    t,
                    EventKind::FaultInjected {
                        slot: 0,
                        kind: "battery_power_off",
                    },
                ));
            }
            if t > 10.0 && z < 0.0 {
                vz += 9.8 * dt;
                z = (z + vz * dt).min(0.0);
            }
            let ground = z >= 0.0;
            if let Some(r) = acc.tick(
                &truth(t, z, if ground { 0.0 } else { vz }, ground),
                None,
                false,
            ) {
                fired = Some(r);
            }
        }
        assert_eq!(fired, Some("descent"));
        let o = acc.finish("X", 1, "max_time", vec![]);
        assert!(o.is_fall);
        let s = &o.profust;
        assert_eq!(s.vel[0], [0.0; 3]);
        assert!(s.fall_index > s.inject_index && s.fall_index == s.exit_index);
        let max = s.vel[..=s.fall_index]
            .iter()
            .flatten()
            .fold(0.0f64, |a, &b| a.max(b));
        assert_eq!(o.fall_vel_mps, round_np(max, 2));
        assert_eq!(
            o.fall_energy_j,
            round_np(0.5 * 1.515 * o.fall_vel_mps.powi(2), 2)
        );
        // The impact speed is the true speed at contact: √(2·9.8·15) ≈ 17.1 m/s.
        let v = o.impact_speed_mps.unwrap();
        assert!((v - (2.0f64 * 9.8 * 15.0).sqrt()).abs() < 0.1, "impact {v}");
        assert!(o.fall_time_since_injection_s.unwrap() > 1.0);
        assert_eq!(
            o.status_after_fault,
            Some(StatusAfterFault::LostControlCrashed)
        );
    }

    /// Arm, hover at `from_m`, then descend at a steady `vz` (m/s) from t = 1 s until the ground
    /// or `end_s`; `landing` says whether the descent is a commanded landing.
    fn steady_descent(
        prm: OutcomeParams,
        from_m: f64,
        vz: f64,
        end_s: f64,
        landing: bool,
    ) -> FlightOutcome {
        let mut acc = OutcomeAccumulator::new(1.515, prm, vec![]);
        acc.event(&ev(0.0, EventKind::Armed));
        let dt = 0.001;
        let mut z = -from_m;
        for i in 1..=(end_s / dt) as usize {
            let t = i as f64 * dt;
            let v = if t > 1.0 && z < 0.0 { vz } else { 0.0 };
            z = (z + v * dt).min(0.0);
            let ground = z >= 0.0;
            acc.tick(
                &truth(t, z, if ground { 0.0 } else { v }, ground),
                None,
                landing,
            );
        }
        acc.finish("D", 1, "sequence_end", vec![])
    }

    #[test]
    fn the_campaign_fall_thresholds_decide_the_descent_rule() {
        // A commanded landing at 3 m/s: slower than the reference's 3.5 m/s, so no fall …
        let reference = FallRule::default();
        let o = steady_descent(OutcomeParams::with_fall(&reference), 5.0, 3.0, 4.0, true);
        assert!(!o.is_fall);
        // … but a fall for a campaign that counts 2.5 m/s below 1.2 m as one.
        let stricter = FallRule {
            min_descent_mps: 2.5,
            ..FallRule::default()
        };
        let o = steady_descent(OutcomeParams::with_fall(&stricter), 5.0, 3.0, 4.0, true);
        assert_eq!(o.fall_rule.as_deref(), Some("descent"));
        // Only below `max_alt_m`: at 4 m/s the descent rule fires once under 1.2 m by default,
        // and never with a 1 µm ceiling (from 5.002 m in 4 mm steps the last airborne step is
        // 2 mm up; the contact at 4 m/s is then the impact rule, whose speed is
        // `min_descent_mps` too).
        let o = steady_descent(OutcomeParams::with_fall(&reference), 5.002, 4.0, 4.0, true);
        assert_eq!(o.fall_rule.as_deref(), Some("descent"));
        let low = FallRule {
            max_alt_m: 1e-6,
            ..FallRule::default()
        };
        let o = steady_descent(OutcomeParams::with_fall(&low), 5.002, 4.0, 4.0, true);
        assert_eq!(o.fall_rule.as_deref(), Some("impact"));
    }

    #[test]
    fn fall_at_end_calls_a_flight_that_ends_falling_a_fall() {
        // Descending at 6 m/s from 20 m, the flight ends at 2 s, still 14 m up.
        let strict = FallRule::default();
        let o = steady_descent(OutcomeParams::with_fall(&strict), 20.0, 6.0, 2.0, false);
        assert!(!o.is_fall, "strict: no rule fired in flight");
        let at_end = FallRule {
            rule: FallRuleKind::FallAtEnd,
            ..FallRule::default()
        };
        let o = steady_descent(OutcomeParams::with_fall(&at_end), 20.0, 6.0, 2.0, false);
        assert_eq!(o.fall_rule.as_deref(), Some("fall_at_end"));
        assert_eq!(o.profust.fall_index, o.profust.exit_index);
        // A flight that ends hovering is no fall under either rule.
        let o = steady_descent(OutcomeParams::with_fall(&at_end), 20.0, 0.0, 2.0, false);
        assert!(!o.is_fall);
    }

    #[test]
    fn hovering_without_faults_is_no_fall_and_has_no_status() {
        let mut acc = OutcomeAccumulator::new(1.0, OutcomeParams::default(), vec![]);
        acc.event(&ev(0.0, EventKind::Armed));
        for i in 1..5000 {
            acc.tick(&truth(i as f64 * 0.001, -1.0, 0.0, false), None, false);
        }
        let o = acc.finish("H", 1, "sequence_end", vec![]);
        assert!(!o.is_fall);
        assert_eq!(o.fall_vel_mps, 0.0);
        assert_eq!(o.status_after_fault, None);
        // 5 s at 125 Hz from the arm: ≈ 625 rows plus the zero row.
        assert!((o.profust.vel.len() as i64 - 626).abs() <= 1);
    }

    /// A real log's samples are its recording: one row per tick, however they are spaced,
    /// with the zero row first and the inject index at the last row before the injection.
    #[test]
    fn recording_every_tick_keeps_one_row_per_log_sample() {
        let mut acc = OutcomeAccumulator::new(1.515, OutcomeParams::default(), vec![])
            .recording_every_tick(40.0);
        acc.event(&ev(0.0, EventKind::Armed));
        // Irregular spacing, 10 samples before the injection and 20 after.
        let mut t = 0.0;
        for i in 0..30 {
            t += if i % 2 == 0 { 0.02 } else { 0.03 };
            if i == 10 {
                acc.event(&ev(
                    t,
                    EventKind::FaultInjected {
                        slot: 0,
                        kind: "log",
                    },
                ));
            }
            acc.tick(&truth(t, -15.0, 0.0, false), None, false);
        }
        let o = acc.finish("L", 0, "log_end", vec![]);
        let s = &o.profust;
        assert_eq!(s.vel.len(), 31);
        assert_eq!(s.inject_index, 10);
        assert_eq!(s.exit_index, 30);
        assert_eq!(s.rate_hz, 40.0);
        assert!(!o.is_fall);
        assert_eq!(o.status_after_fault, Some(StatusAfterFault::Stable));
    }

    /// Every row recorded into the series is handed out once, as recorded; and a replay given
    /// those rows scores them, not its own samples (rate, rows and injection row).
    #[test]
    fn recorded_rows_are_handed_out_once_and_replace_a_replays_rows() {
        let mut acc = OutcomeAccumulator::new(1.515, OutcomeParams::default(), vec![]);
        acc.event(&ev(0.0, EventKind::Armed));
        let mut rows = Vec::new();
        for i in 1..=1000 {
            let t = i as f64 * 0.001;
            if i == 500 {
                acc.event(&ev(t, EventKind::FaultInjected { slot: 0, kind: "x" }));
            }
            acc.tick(&truth(t, -10.0, 0.001 * i as f64, false), None, false);
            rows.extend(acc.take_recorded_row());
            assert!(
                acc.take_recorded_row().is_none(),
                "a row is handed out once"
            );
        }
        let o = acc.clone().finish("A", 0, "end", vec![]);
        // 125 Hz over 1 s: one row per 8 ms from the first tick after the arm.
        assert_eq!(rows.len(), o.profust.vel.len() - 1);
        assert_eq!(rows.len(), 125);
        for (r, v) in rows.iter().zip(&o.profust.vel[1..]) {
            assert_eq!(r.vel_ned_mps, *v);
        }
        let before = rows.iter().filter(|r| r.t_s <= 0.5).count();
        assert_eq!(before, o.profust.inject_index);

        // A replay at another rate, given the rows, ends with the recorded series.
        let mut replay = OutcomeAccumulator::new(1.515, OutcomeParams::default(), vec![])
            .recording_every_tick(100.0);
        replay.event(&ev(0.0, EventKind::Armed));
        for i in 1..=100 {
            let t = i as f64 * 0.01;
            replay.tick(&truth(t, -10.0, 0.0, false), None, false);
        }
        replay.use_recorded_rows(&rows, 125.0, before);
        let r = replay.finish("A", 0, "end", vec![]);
        assert_eq!(r.profust.rate_hz, 125.0);
        assert_eq!(r.profust.vel, o.profust.vel);
        assert_eq!(r.profust.inject_index, o.profust.inject_index);
        assert_eq!(r.profust.exit_index, o.profust.exit_index);
    }

    #[test]
    fn a_gentle_commanded_landing_is_not_a_fall() {
        let mut acc = OutcomeAccumulator::new(1.0, OutcomeParams::default(), vec![]);
        acc.event(&ev(0.0, EventKind::Armed));
        let mut z: f64 = -3.0;
        for i in 1..10000 {
            z = (z + 0.0007).min(0.0);
            let g = z >= 0.0;
            acc.tick(
                &truth(i as f64 * 0.001, z, if g { 0.0 } else { 0.7 }, g),
                None,
                true,
            );
        }
        let o = acc.finish("L", 1, "sequence_end", vec![]);
        assert!(!o.is_fall);
        assert!((o.impact_speed_mps.unwrap() - 0.7).abs() < 1e-9);
    }
}
