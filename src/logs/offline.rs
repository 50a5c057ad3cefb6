//! Offline assessment of one real flight log: the per-case safety fields of a SIL case
//! (injection time, fall, fall velocity and energy, impact, status after the fault, profust
//! score and level, P_crash, required MTBF, FMEA row), computed from a ULog or a truth folder.
//!
//! There is one implementation of the outcome rules: the log's samples are fed, one per
//! tick, to the same [`OutcomeAccumulator`] a SIL flight streams its truth into (recording
//! one row per log sample, so row 0 is the reference's artificial zero row, the inject
//! index is the last row recorded before the injection and recording stops at the fall),
//! and its [`FlightOutcome`] goes through the same per-case assessment
//! ([`crate::assess::case::assess_faults`]) as a SIL case. The result therefore has exactly
//! the fields of a case in `results.json`, plus what is particular to a log.
//!
//! What a log cannot tell is supplied conservatively, and documented here:
//! * **Ground contact** (for the `impact` and `loss_of_control` rules): the vehicle counts as
//!   on the ground when it is less than [`GROUND_CONTACT_ALT_M`] above its take-off point
//!   (a log written by rflysat states it: `rflysat_ground_contact`).
//! * **rflysat's own ULogs** (`OUT/flights/CASE.ulg`) also state the truth
//!   (`*_groundtruth` topics, preferred over the estimate), the injection (`rflysat_fault`)
//!   and the failsafes (`rflysat_failsafe`); a landing mode there is a commanded landing.
//!   Their info messages name the case, its catalog and fault IDs (the penalty k comes from
//!   their catalog entries) and the take-off mass (the fall energy's).
//! * **Attitude** (tilt at contact, max tilt): the ULog's `vehicle_attitude`; a truth folder
//!   has none, so its tilt is taken as level and only the speed rules can fire at contact.
//! * **Commanded landing**: a ULog `vehicle_status` landing/descend/RTL mode entered before
//!   the sample; a truth folder never lands in the data set's sequences.
//! * **Mission setpoint** (for `drifts_off_track`): the ULog's position setpoint, or the data
//!   set's control sequence for a truth folder; without either, the position held at the
//!   injection (the data set's faults are injected while holding station).

use super::LogError;
use super::dataset;
use super::flight_ulog::AssessmentColumns;
use super::truedata::read_truedata;
use super::ulog::read_ulog;
use crate::assess::case::{AssessContext, assess_faults};
use crate::campaign::{Assessment, Density, Elos};
use crate::flight::outcome::{OutcomeAccumulator, OutcomeParams};
use crate::results::CaseAssessment;
use crate::signals::{MAX_MOTORS, TruthState};
use crate::trace::{AssessmentRow, EventKind, TraceEvent, TraceSink};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Serialize;
use std::path::Path;

/// Height above the take-off point (m) below which a log's vehicle counts as on the ground.
pub const GROUND_CONTACT_ALT_M: f64 = 0.15;
/// Vehicle mass of the data set's quadrotor (kg), the reference's FallEnergy mass.
pub const DATASET_MASS_KG: f64 = 1.515;
/// Default penalty k of Eq. 5 when neither a campaign nor `--penalty` gives one.
pub const DEFAULT_PENALTY: f64 = 0.6;

/// One sample of a log, on the log's time axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogSample {
    pub t_s: f64,
    /// NED from the take-off point (m).
    pub pos_ned_m: [f64; 3],
    pub vel_ned_mps: [f64; 3],
    /// Body rates FRD (rad/s); zeros where the log has none.
    pub rates_radps: [f64; 3],
    /// Attitude quaternion (w, x, y, z), if the log has one.
    pub att_q: Option<[f64; 4]>,
    /// Mission position setpoint, NED from the take-off point (m); NaN where unknown.
    pub sp_ned_m: [f64; 3],
    /// Ground contact as the log states it (rflysat's own logs); `None`: judged from the
    /// height ([`GROUND_CONTACT_ALT_M`]).
    pub on_ground: Option<bool>,
}

/// A log reduced to what the assessment needs.
#[derive(Debug, Clone, PartialEq)]
pub struct LogFlight {
    pub kind: &'static str,
    pub samples: Vec<LogSample>,
    /// Fault marker (s, log time axis) if the log has one.
    pub fault_marker_t_s: Option<f64>,
    /// Arm time (s, log time axis) if known.
    pub arm_t_s: Option<f64>,
    /// Autopilot failsafe/landing mode entries (name, t_s) — ULog `vehicle_status` only.
    pub failsafes: Vec<(&'static str, f64)>,
    /// For a log that states its own failsafes (written by rflysat): when a landing was
    /// commanded (PX4 AUTO_LAND / DESCEND entered: true, left: false). Empty otherwise, and
    /// then the failsafe entries above say when a landing began.
    pub landing: Vec<(f64, bool)>,
    /// What a ULog written by rflysat (`OUT/flights/CASE.ulg`) states about its flight; `None`
    /// for other logs.
    pub own: Option<OwnFlight>,
    /// The assessment's input rows a ULog written by rflysat keeps; `None` for other logs.
    pub recorded: Option<RecordedRows>,
}

/// The profust input rows a flight recorded (`rflysat_assessment`), at the rate it recorded
/// them: assessing these gives the flight's own score, where the truth topics (at the trace
/// rate) would give a score of different samples.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedRows {
    pub rate_hz: f64,
    pub rows: Vec<AssessmentRow>,
    /// The columns the rows hold (those the flight's own indicators read).
    pub columns: AssessmentColumns,
}

/// The flight a ULog written by rflysat describes (its info messages, see
/// [`crate::logs::flight_ulog`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OwnFlight {
    pub case_id: Option<String>,
    /// The campaign's fault catalog, as the campaign names it.
    pub catalog: Option<String>,
    /// The case's catalog fault IDs as written (decimal), in the case's fault order.
    pub fault_ids: Vec<String>,
    /// Take-off mass (kg).
    pub mass_kg: Option<f64>,
}

/// PX4 `nav_state` values that mean a failsafe reaction (hold, RTL, land, descend,
/// termination).
fn failsafe_nav_state(nav: u8) -> Option<&'static str> {
    match nav {
        4 => Some("hold"),
        5 => Some("rtl"),
        13 => Some("descend"),
        18 => Some("land"),
        8 | 9 => Some("land"),
        16 => Some("termination"),
        _ => None,
    }
}

/// The last value at or before `t` of a time-ordered series.
fn held<T: Copy>(series: &[(f64, T)], t: f64) -> Option<T> {
    let j = series.partition_point(|x| x.0 <= t);
    (j > 0).then(|| series[j - 1].1)
}

/// Reads a ULog or truth folder into a [`LogFlight`]. A damaged ULog is refused.
pub fn read_log_flight(path: &Path) -> Result<LogFlight, LogError> {
    if path.is_dir() {
        let truth = read_truedata(path)?;
        let n = truth.rows();
        let case_dir = if path.join("TrueData").is_dir() {
            path.to_path_buf()
        } else {
            path.parent().unwrap_or(path).to_path_buf()
        };
        let readme = dataset::readme_case_for(&case_dir);
        let t: Vec<f64> = match &truth.stamps_ms {
            Some(st) => st.iter().map(|ms| ms / 1000.0).collect(),
            None => {
                let f = readme
                    .as_ref()
                    .filter(|_| !dataset::ended_by_fall(&truth))
                    .map(|c| (n - 1) as f64 / c.sequence.scheduled_s())
                    .filter(|f| f.is_finite() && *f > 0.0)
                    .unwrap_or(dataset::SITL_POOLED_RATE_HZ);
                (0..n).map(|r| r as f64 / f).collect()
            }
        };
        let o = truth.pos_ned_m[0];
        let samples = (0..n)
            .map(|r| {
                let p = truth.pos_ned_m[r];
                LogSample {
                    t_s: t[r],
                    pos_ned_m: [p[0] - o[0], p[1] - o[1], p[2] - o[2]],
                    vel_ned_mps: truth.vel_ned_mps[r],
                    rates_radps: truth.rates_radps[r],
                    att_q: None,
                    sp_ned_m: readme
                        .as_ref()
                        .and_then(|c| c.sequence.position_setpoint_at(t[r] - t[0]))
                        .unwrap_or([f64::NAN; 3]),
                    on_ground: None,
                }
            })
            .collect();
        return Ok(LogFlight {
            kind: "truedata",
            samples,
            fault_marker_t_s: None,
            arm_t_s: Some(t[0]),
            failsafes: Vec::new(),
            landing: Vec::new(),
            own: None,
            recorded: None,
        });
    }
    let mut u = read_ulog(path)?;
    u.require_complete()?;
    if u.local_position.is_empty() {
        return Err(LogError::new(
            path,
            "the ULog has no vehicle_local_position samples",
        ));
    }
    let arm = u.first_arm_t_s();
    // Take-off point: the last position before the arm (else the first sample).
    let origin = arm
        .and_then(|ta| u.local_position.iter().rev().find(|s| s.t_s <= ta))
        .unwrap_or(&u.local_position[0])
        .pos_ned_m;
    let rates: Vec<(f64, [f64; 3])> = u.rates.iter().map(|r| (r.t_s, r.v)).collect();
    let setpoints: Vec<(f64, [f64; 3])> =
        u.position_setpoint.iter().map(|s| (s.t_s, s.v)).collect();
    let samples = u
        .local_position
        .iter()
        .filter(|s| arm.is_none_or(|ta| s.t_s > ta))
        .map(|s| {
            let p = s.pos_ned_m;
            let sp = held(&setpoints, s.t_s)
                .filter(|v| v.iter().all(|x| x.is_finite()))
                .map_or([f64::NAN; 3], |v| {
                    [v[0] - origin[0], v[1] - origin[1], v[2] - origin[2]]
                });
            LogSample {
                t_s: s.t_s,
                pos_ned_m: [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]],
                vel_ned_mps: s.vel_ned_mps,
                rates_radps: held(&rates, s.t_s)
                    .or_else(|| rates.first().map(|r| r.1))
                    .unwrap_or([0.0; 3]),
                att_q: held(&u.attitude, s.t_s),
                sp_ned_m: sp,
                on_ground: held(&u.ground_contact, s.t_s),
            }
        })
        .collect();
    let mut failsafes = Vec::new();
    let mut landing = Vec::new();
    let mut prev = None;
    if u.states_own_events() {
        // rflysat's own log: failsafes as it recorded them; a landing mode is a commanded
        // landing, not a failsafe by itself.
        failsafes.extend(u.failsafe_events.iter().map(|t| ("failsafe", *t)));
        for st in &u.status {
            let lands = matches!(st.nav_state, 12 | 18);
            if prev.is_none_or(|p| matches!(p, 12 | 18) != lands) {
                landing.push((st.t_s, lands));
            }
            prev = Some(st.nav_state);
        }
    } else {
        for st in &u.status {
            if prev != Some(st.nav_state)
                && let Some(name) = failsafe_nav_state(st.nav_state)
            {
                failsafes.push((name, st.t_s));
            }
            prev = Some(st.nav_state);
        }
    }
    let own = u.info("rflysat_case").map(|case| OwnFlight {
        case_id: Some(case.to_string()),
        catalog: u.info("rflysat_catalog").map(str::to_string),
        fault_ids: u.info_all("rflysat_fault_id").map(str::to_string).collect(),
        mass_kg: u
            .info("rflysat_mass_kg")
            .and_then(|m| m.parse::<f64>().ok())
            .filter(|m| m.is_finite() && *m > 0.0),
    });
    let recorded = u
        .info("rflysat_recording_hz")
        .and_then(|r| r.parse::<f64>().ok())
        .filter(|r| r.is_finite() && *r >= 1.0 && !u.assessment.is_empty())
        .map(|rate_hz| RecordedRows {
            rate_hz,
            rows: std::mem::take(&mut u.assessment),
            columns: u.assessment_columns,
        });
    Ok(LogFlight {
        kind: "ulog",
        samples,
        fault_marker_t_s: u.fault_marker_t_s(),
        arm_t_s: arm,
        failsafes,
        landing,
        own,
        recorded,
    })
}

/// Where the injection time comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InjectionTime {
    /// The log's fault marker (ULog `vehicle_command` 183); for a data-set truth folder, the
    /// schedule (arm + W_pre).
    Marker,
    /// Seconds on the log's time axis.
    At(f64),
}

/// Settings of [`assess_log`]: what a campaign would give a case.
#[derive(Debug, Clone, PartialEq)]
pub struct OfflineOptions {
    pub injection: InjectionTime,
    pub mass_kg: f64,
    /// Penalty k of Eq. 5.
    pub penalty: f64,
    /// Profust indicators, η and the fall rule that decides the log's fall (the campaign's
    /// `assessment:`).
    pub assessment: Assessment,
    /// Population densities and mitigations for the MTBF table, and the ELOS parameters.
    pub densities: Vec<Density>,
    pub mitigations: Vec<f64>,
    pub elos: Elos,
}

impl Default for OfflineOptions {
    fn default() -> Self {
        OfflineOptions {
            injection: InjectionTime::Marker,
            mass_kg: DATASET_MASS_KG,
            penalty: DEFAULT_PENALTY,
            assessment: Assessment::default(),
            densities: Vec::new(),
            mitigations: Vec::new(),
            elos: Elos::default(),
        }
    }
}

/// The per-case fields of one log: what is particular to the log, then (flattened) exactly
/// the fields of a SIL case's assessment in `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogAssessment {
    /// `ulog` or `truedata`.
    pub kind: &'static str,
    pub samples: usize,
    /// First and last sample on the log's time axis (s).
    pub start_t_s: f64,
    pub end_t_s: f64,
    /// Injection on the log's time axis (s), and where it came from: `marker`, `schedule`
    /// or `given`.
    pub injection_t_s: f64,
    pub injection_source: &'static str,
    /// DataFreq of the profust call: the recording rate of the rows the log keeps
    /// (`rows_source` `recorded`), else rows per second up to the exit row.
    pub rate_hz: f64,
    /// The profust input: `recorded` (the flight's own rows, `rflysat_assessment`) or
    /// `samples` (one row per log sample).
    pub rows_source: &'static str,
    pub inject_index: usize,
    pub exit_index: usize,
    pub fall_index: usize,
    #[serde(flatten)]
    pub case: CaseAssessment,
}

/// Assesses a log read with [`read_log_flight`] through the SIL outcome rules and the SIL
/// per-case assessment. `schedule_injection_t_s` is the injection a data-set truth folder's
/// schedule implies (used without a marker or a given time).
pub fn assess_flight(
    flight: &LogFlight,
    opt: &OfflineOptions,
    schedule_injection_t_s: Option<f64>,
) -> Result<LogAssessment, String> {
    let s = &flight.samples;
    if s.len() < 4 {
        return Err(format!(
            "only {} samples after the arm: expected a flight",
            s.len()
        ));
    }
    if !(opt.mass_kg > 0.0 && opt.mass_kg.is_finite()) {
        return Err(format!(
            "mass {} kg: expected a positive number",
            opt.mass_kg
        ));
    }
    let (injection_t_s, injection_source) = match opt.injection {
        InjectionTime::At(t) => (t, "given"),
        InjectionTime::Marker => match (flight.fault_marker_t_s, schedule_injection_t_s) {
            (Some(t), _) => (t, "marker"),
            (None, Some(t)) => (t, "schedule"),
            (None, None) => {
                return Err(
                    "the log has no fault-injection marker (vehicle_command 183): give --fault-at SECONDS"
                        .into(),
                );
            }
        },
    };
    let (t0, t_end) = (s[0].t_s, s[s.len() - 1].t_s);
    if !(injection_t_s >= t0 && injection_t_s <= t_end) {
        return Err(format!(
            "the injection at {injection_t_s:.3} s lies outside the recorded {t0:.3}…{t_end:.3} s"
        ));
    }
    if s.iter().any(|x| !x.t_s.is_finite()) || s.windows(2).any(|w| w[1].t_s < w[0].t_s) {
        return Err("the log's sample times are not finite and non-decreasing".into());
    }
    let nominal_hz = (s.len() - 1) as f64 / (t_end - t0).max(1e-9);
    let mut acc = OutcomeAccumulator::new(
        opt.mass_kg,
        OutcomeParams::with_fall(&opt.assessment.fall),
        Vec::new(),
    )
    .recording_every_tick(nominal_hz);
    acc.event(&TraceEvent {
        t_s: t0,
        kind: EventKind::Armed,
    });
    let mut injected = false;
    let mut failsafes = flight.failsafes.iter().peekable();
    let mut landing = false;
    let mut landing_changes = flight.landing.iter().peekable();
    let mut hold: Option<Vector3<f64>> = None;
    for x in s {
        while let Some(&&(tl, on)) = landing_changes.peek() {
            if tl > x.t_s {
                break;
            }
            landing = on;
            landing_changes.next();
        }
        while let Some(&&(kind, tf)) = failsafes.peek() {
            if tf > x.t_s {
                break;
            }
            acc.event(&TraceEvent {
                t_s: tf,
                kind: EventKind::Failsafe { kind },
            });
            landing |= matches!(kind, "land" | "descend" | "rtl" | "termination");
            failsafes.next();
        }
        if !injected && x.t_s >= injection_t_s {
            injected = true;
            acc.event(&TraceEvent {
                t_s: x.t_s,
                kind: EventKind::FaultInjected {
                    slot: 0,
                    kind: "log",
                },
            });
        }
        let pos = Vector3::from(x.pos_ned_m);
        if injected && hold.is_none() {
            hold = Some(pos);
        }
        let sp = Vector3::from(x.sp_ned_m);
        let mission_sp = if sp.iter().all(|v| v.is_finite()) {
            Some(sp)
        } else {
            hold
        };
        let att = x
            .att_q
            .filter(|q| q.iter().all(|v| v.is_finite()) && q.iter().any(|v| *v != 0.0))
            .map_or_else(UnitQuaternion::identity, |q| {
                UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
            });
        let truth = TruthState {
            t_s: x.t_s,
            pos_ned_m: pos,
            vel_ned_mps: Vector3::from(x.vel_ned_mps),
            att,
            rates_radps: Vector3::from(x.rates_radps),
            specific_force_mps2: Vector3::zeros(),
            rotor_speed_radps: [0.0; MAX_MOTORS],
            motor_cmd: [0.0; MAX_MOTORS],
            motor_count: 0,
            battery_v: 0.0,
            battery_soc: 0.0,
            mass_kg: opt.mass_kg,
            wind_ned_mps: Vector3::zeros(),
            on_ground: x
                .on_ground
                .unwrap_or(-x.pos_ned_m[2] < GROUND_CONTACT_ALT_M),
        };
        acc.set_command(match mission_sp {
            _ if landing => crate::mission::reference::Commanded::Land,
            Some(sp) => crate::mission::reference::Commanded::Position(sp),
            None => crate::mission::reference::Commanded::Nothing,
        });
        acc.tick(&truth, mission_sp, landing);
    }
    // A flight's own rows replace the samples' rows (its profust input exactly; the injection
    // row is the last row at or before the injection) when they hold what these indicators read:
    // another assessment may need a column the log does not keep, and then the samples' rows
    // serve, as for any log.
    let needed = AssessmentColumns::for_indicators(&opt.assessment.indicators);
    let recorded = flight
        .recorded
        .as_ref()
        .filter(|rec| rec.columns.covers(&needed));
    if let Some(rec) = recorded {
        let before = rec.rows.iter().filter(|r| r.t_s <= injection_t_s).count();
        acc.use_recorded_rows(&rec.rows, rec.rate_hz, before);
    }
    let mut outcome = acc.finish("log", 0, "log_end", Vec::new());
    let series = &mut outcome.profust;
    if recorded.is_none() {
        // DataFreq as the reference derives it: rows per second up to the exit row.
        let exit_index = series.exit_index;
        let span = s[exit_index.clamp(1, s.len()) - 1].t_s - t0;
        series.rate_hz = if span > 0.0 {
            (exit_index as f64 / span).round_ties_even()
        } else {
            0.0
        };
    }
    let (inject_index, exit_index, fall_index, rate_hz) = (
        series.inject_index,
        series.exit_index,
        series.fall_index,
        series.rate_hz,
    );
    let ctx = AssessContext {
        assessment: &opt.assessment,
        densities: &opt.densities,
        mitigations: &opt.mitigations,
        elos: &opt.elos,
    };
    let case = assess_faults(&[], Some(opt.penalty), &outcome, Vec::new(), None, &ctx)?;
    Ok(LogAssessment {
        kind: flight.kind,
        samples: s.len(),
        start_t_s: t0,
        end_t_s: t_end,
        injection_t_s,
        injection_source,
        rate_hz,
        rows_source: if recorded.is_some() {
            "recorded"
        } else {
            "samples"
        },
        inject_index,
        exit_index,
        fall_index,
        case,
    })
}

/// Reads and assesses a ULog, a truth folder or a data-set case folder. For a data-set truth
/// folder without a marker the injection is the schedule's (arm + W_pre).
pub fn assess_log(path: &Path, opt: &OfflineOptions) -> Result<LogAssessment, LogError> {
    let flight = read_log_flight(path)?;
    assess_read_log(path, &flight, opt)
}

/// [`assess_log`] of a log already read from `path` with [`read_log_flight`].
pub fn assess_read_log(
    path: &Path,
    flight: &LogFlight,
    opt: &OfflineOptions,
) -> Result<LogAssessment, LogError> {
    let schedule = if flight.kind == "truedata" {
        let case_dir = if path.join("TrueData").is_dir() {
            path.to_path_buf()
        } else {
            path.parent().unwrap_or(path).to_path_buf()
        };
        dataset::readme_case_for(&case_dir)
            .map(|c| flight.samples[0].t_s + c.sequence.pre_fault_wait_s())
    } else {
        None
    };
    assess_flight(flight, opt, schedule).map_err(|m| LogError::new(path, m))
}
