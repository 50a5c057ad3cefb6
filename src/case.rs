//! A case: one fully resolved flight to fly and assess.
//!
//! The campaign module expands a campaign's matrix into [`Case`]s; everything downstream
//! (runner, SIL flight, HIL rig, assessment, reports) consumes this plain data and never
//! looks back at the campaign file. Frames and faults are resolved (no names left to look
//! up), times are seconds, positions NED metres.

use crate::fault::{FaultId, FaultKind, FmeaInfo};
use crate::frame::Frame;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Where a case runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// In-process software in the loop (the default).
    #[default]
    Sil,
    /// A real (or emulated) autopilot over MAVLink on a rig.
    Hil,
}

/// A condition a `wait_until` step waits for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Condition {
    /// Altitude above the take-off point at least this (m).
    AltitudeAbove { alt_m: f64 },
    /// Altitude above the take-off point at most this (m).
    AltitudeBelow { alt_m: f64 },
    /// Within `tolerance_m` of the current position setpoint.
    AtSetpoint { tolerance_m: f64 },
    /// Speed below this (m/s).
    SpeedBelow { speed_mps: f64 },
    /// The vehicle is landed (or disarmed).
    Landed,
    /// Simulation time reached (s since start).
    TimeAtLeast { t_s: f64 },
}

/// One step of a control sequence, executed by the mission executor (upper controller).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Step {
    Arm,
    Disarm,
    /// Climb to `alt_m` above the take-off point and hold.
    Takeoff {
        alt_m: f64,
    },
    /// Fly to a NED position (m) and hold it.
    Goto {
        ned_m: [f64; 3],
    },
    /// Fly at a NED velocity (m/s).
    Velocity {
        ned_mps: [f64; 3],
    },
    /// Keep the current setpoint for `s` seconds.
    Wait {
        s: f64,
    },
    /// Wait until the condition holds, at most `timeout_s`.
    WaitUntil {
        condition: Condition,
        timeout_s: f64,
    },
    /// Inject the case's fault number `fault` (index into [`Case::faults`]).
    Inject {
        fault: usize,
    },
    /// Clear the case's fault number `fault`.
    Clear {
        fault: usize,
    },
    /// Land (at the current horizontal position), then disarm on touchdown.
    Land,
}

/// When a fault starts or stops acting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Trigger {
    /// At this simulation time (s since the start of the flight).
    AtTime { t_s: f64 },
    /// When the sequence reaches its `Inject`/`Clear` step for this fault.
    AtStep,
    /// `duration_s` after the fault's onset (clear only).
    AfterDuration { duration_s: f64 },
    /// Never (clear only: the fault latches, as in RflySim).
    Never,
}

/// A resolved fault of a case: what it does, and when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaseFault {
    /// The RflySim ID it was given by, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<FaultId>,
    /// Human name (catalog name or kind).
    pub name: String,
    /// The name the campaign gave it (its key under `faults:`), which `--filter fault(NAME)`
    /// matches; None for a fault no campaign entry names. Not part of the case hash.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub campaign_key: Option<String>,
    /// One or more effects (an ID may carry several, e.g. GPS noise + degraded fix).
    pub effects: Vec<FaultKind>,
    /// The float parameters as the ID carried them (for the report; empty for kind faults).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub raw_params: Vec<f64>,
    pub onset: Trigger,
    pub clear: Trigger,
    /// Penalty factor k for P_crash (Eq. 5).
    pub penalty_k: f64,
    #[serde(default)]
    pub fmea: FmeaInfo,
    /// PX4 MAV_CMD_INJECT_FAILURE mapping (unit, type, instance) for HIL rigs, if the catalog
    /// maps this ID to an autopilot-internal failure instead of a simulator-side one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub px4_failure: Option<[u16; 3]>,
}

/// Simulation and controller rates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Rates {
    /// Physics integration rate (RK4), Hz.
    pub physics_hz: f64,
    /// Rate loop (and IMU), Hz.
    pub rate_loop_hz: f64,
    /// Attitude loop, Hz.
    pub attitude_loop_hz: f64,
    /// Position/velocity loop, Hz.
    pub position_loop_hz: f64,
    /// Trace recording rate, Hz.
    pub trace_hz: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Rates {
            physics_hz: 1000.0,
            rate_loop_hz: 500.0,
            attitude_loop_hz: 250.0,
            position_loop_hz: 50.0,
            trace_hz: 100.0,
        }
    }
}

impl Rates {
    /// The period of something run at `hz` in this simulation, µs: at least one physics step
    /// and a whole number of them (the loop runs on physics steps).
    pub fn period_us(&self, hz: f64) -> u64 {
        let dt_us = (1e6 / self.physics_hz).round().max(1.0);
        let want_us = (1e6 / hz).round().max(dt_us);
        ((want_us / dt_us).round().max(1.0) * dt_us) as u64
    }
}

/// The site the vehicle flies at (gravity, magnetic field, GPS origin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Site {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Altitude of the take-off point above mean sea level, m.
    pub alt_m: f64,
    /// Gravity override (m/s²); computed from latitude and altitude when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_mps2: Option<f64>,
}

impl Default for Site {
    /// RflySim's reference site (40.154° N, 116.259° E, 50 m).
    fn default() -> Self {
        Site {
            lat_deg: 40.1540302,
            lon_deg: 116.2593683,
            alt_m: 50.0,
            gravity_mps2: None,
        }
    }
}

/// [`Case::frame`] (de)serialised as the frame itself (serde's `rc` feature would rebuild
/// every serde user for this one field).
mod shared_frame {
    use crate::frame::Frame;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use std::sync::Arc;

    pub fn serialize<S: Serializer>(f: &Arc<Frame>, s: S) -> Result<S::Ok, S::Error> {
        Frame::serialize(f, s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Arc<Frame>, D::Error> {
        Frame::deserialize(d).map(Arc::new)
    }
}

/// A part of a case that other cases share: a matrix of 100,000 cases has a handful of fault
/// lists, sequences, trace lists and parameter sets, and each case holds a pointer to its
/// own instead of a copy. It behaves as the value it holds: reading goes through `Deref`;
/// changing it through `DerefMut` changes this case's alone (the value is copied first when
/// another case shares it, `Arc::make_mut`), so code that edits a case's faults or steps
/// (searches, the twin's lead-in, tests) needs no care for the others. Serialised as the
/// value itself: the JSON is that of the plain value.
#[derive(Debug, Default, PartialEq)]
pub struct Shared<T>(std::sync::Arc<T>);

impl<T> Shared<T> {
    pub fn new(value: T) -> Shared<T> {
        Shared(std::sync::Arc::new(value))
    }
    /// Whether `a` and `b` hold the same instance (not merely equal values).
    pub fn ptr_eq(a: &Shared<T>, b: &Shared<T>) -> bool {
        std::sync::Arc::ptr_eq(&a.0, &b.0)
    }
}

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(self.0.clone())
    }
}

impl<T> std::ops::Deref for Shared<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: Clone> std::ops::DerefMut for Shared<T> {
    fn deref_mut(&mut self) -> &mut T {
        std::sync::Arc::make_mut(&mut self.0)
    }
}

/// A shared list equals a list of the same elements (as `Vec`'s comparisons go).
impl<E: PartialEq<F>, F> PartialEq<Vec<F>> for Shared<Vec<E>> {
    fn eq(&self, other: &Vec<F>) -> bool {
        self.0[..] == other[..]
    }
}

impl<E: PartialEq<F>, F, const N: usize> PartialEq<[F; N]> for Shared<Vec<E>> {
    fn eq(&self, other: &[F; N]) -> bool {
        self.0[..] == other[..]
    }
}

impl<T> From<T> for Shared<T> {
    fn from(value: T) -> Self {
        Shared::new(value)
    }
}

impl<'a, E> IntoIterator for &'a Shared<Vec<E>> {
    type Item = &'a E;
    type IntoIter = std::slice::Iter<'a, E>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl<'a, E: Clone> IntoIterator for &'a mut Shared<Vec<E>> {
    type Item = &'a mut E;
    type IntoIter = std::slice::IterMut<'a, E>;
    fn into_iter(self) -> Self::IntoIter {
        std::ops::DerefMut::deref_mut(self).iter_mut()
    }
}

impl<T: Serialize> Serialize for Shared<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        T::serialize(&self.0, s)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Shared<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        T::deserialize(d).map(Shared::new)
    }
}

impl<T: JsonSchema> JsonSchema for Shared<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> std::borrow::Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> std::borrow::Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        T::json_schema(g)
    }
}

fn is_empty_list<T>(v: &Shared<Vec<T>>) -> bool {
    v.is_empty()
}

fn is_empty_map<K, V>(m: &Shared<std::collections::BTreeMap<K, V>>) -> bool {
    m.is_empty()
}

/// One case: a frame, its faults, a control sequence, a seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Stable case id (explicit, e.g. `RT001`, or generated from the matrix position).
    pub id: String,
    /// Content hash of everything that determines the flight (hex SHA-256 prefix).
    pub hash: String,
    pub mode: Mode,
    /// Shared by every case of the campaign that flies it (a frame is ~1 KB; a matrix of
    /// 100,000 cases flies a handful of frames).
    #[serde(with = "shared_frame")]
    #[schemars(with = "Frame")]
    pub frame: std::sync::Arc<Frame>,
    /// Shared by the cases of the campaign with the same fault list and sequence.
    pub faults: Shared<Vec<CaseFault>>,
    /// Shared by the cases of the campaign with the same fault list and sequence.
    pub sequence: Shared<Vec<Step>>,
    /// The legacy RflySim sequence string, when the case was written that way (shared by the
    /// cases flying that sequence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub legacy_sequence: Option<Shared<String>>,
    pub seed: u64,
    pub rates: Rates,
    pub site: Site,
    /// Requirement/hazard ids this case traces to (shared by the cases with the same list).
    #[serde(default, skip_serializing_if = "is_empty_list")]
    pub traces: Shared<Vec<String>>,
    /// Rig name for HIL cases (or a rig pool tag), if pinned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<String>,
    /// Hard limit on simulated time (s); the flight ends when the sequence ends or at this limit.
    pub max_time_s: f64,
    /// Autopilot parameters by their PX4 names: in SIL the built-in autopilot's
    /// ([`BUILTIN_AUTOPILOT_PARAMS`]); in HIL set on the PX4 rig before arming, over the rig's.
    /// Shared by the cases with the same parameters.
    #[serde(default, skip_serializing_if = "is_empty_map")]
    pub params: Shared<std::collections::BTreeMap<String, f64>>,
}

impl CaseFault {
    /// A fault given by its kind alone, injected by an `inject` step and never cleared, with
    /// the kind's default penalty and FMEA ratings (what a campaign's `kind:` fault starts as).
    pub fn of_kind(kind: FaultKind) -> CaseFault {
        CaseFault {
            id: None,
            name: kind.name().to_string(),
            campaign_key: None,
            penalty_k: kind.default_penalty_k(),
            fmea: kind.default_fmea(),
            effects: vec![kind],
            raw_params: vec![],
            onset: Trigger::AtStep,
            clear: Trigger::Never,
            px4_failure: None,
        }
    }
}

impl Case {
    /// A case built in code (tests, benchmarks, `rflysat bench`) rather than expanded from a
    /// campaign: SIL, seed 1, default rates and site, no faults, an empty sequence, 60 s.
    /// The content hash is the campaign layer's (`campaign::case_hash`); it starts empty.
    pub fn builder(id: impl Into<String>, frame: impl Into<std::sync::Arc<Frame>>) -> CaseBuilder {
        CaseBuilder {
            case: Case {
                id: id.into(),
                hash: String::new(),
                mode: Mode::Sil,
                frame: frame.into(),
                faults: Shared::default(),
                sequence: Shared::default(),
                legacy_sequence: None,
                seed: 1,
                rates: Rates::default(),
                site: Site::default(),
                traces: Shared::default(),
                rig: None,
                max_time_s: 60.0,
                params: Default::default(),
            },
        }
    }
}

/// Builds a [`Case`] field by field; see [`Case::builder`].
#[derive(Debug, Clone)]
pub struct CaseBuilder {
    case: Case,
}

impl CaseBuilder {
    pub fn mode(mut self, mode: Mode) -> Self {
        self.case.mode = mode;
        self
    }
    pub fn seed(mut self, seed: u64) -> Self {
        self.case.seed = seed;
        self
    }
    pub fn hash(mut self, hash: impl Into<String>) -> Self {
        self.case.hash = hash.into();
        self
    }
    pub fn sequence(mut self, steps: Vec<Step>) -> Self {
        self.case.sequence = steps.into();
        self
    }
    /// Adds a fault (its index is the next `Step::Inject { fault }` number).
    pub fn fault(mut self, fault: CaseFault) -> Self {
        self.case.faults.push(fault);
        self
    }
    pub fn rates(mut self, rates: Rates) -> Self {
        self.case.rates = rates;
        self
    }
    pub fn site(mut self, site: Site) -> Self {
        self.case.site = site;
        self
    }
    pub fn max_time_s(mut self, max_time_s: f64) -> Self {
        self.case.max_time_s = max_time_s;
        self
    }
    pub fn build(self) -> Case {
        self.case
    }
}

/// One parameter of the built-in autopilot, by its PX4 name (`params:` of a SIL case): what
/// it sets, its unit and its valid range. The conversion to the built-in's own quantities is
/// the autopilot's (`AutopilotParams::apply_px4_params`); this table is what a campaign is
/// checked against, so that the campaign layer needs no autopilot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuiltinParam {
    /// PX4's name.
    pub name: &'static str,
    /// PX4's unit.
    pub unit: &'static str,
    /// Least and greatest accepted value (inclusive).
    pub min: f64,
    pub max: f64,
    /// What it sets in the built-in autopilot.
    pub meaning: &'static str,
}

/// The PX4 parameters the built-in autopilot understands (see docs/sensor-faults.md,
/// "Autopilot parameters").
pub const BUILTIN_AUTOPILOT_PARAMS: &[BuiltinParam] = &[
    BuiltinParam {
        name: "MC_ROLLRATE_P",
        unit: "1/(rad/s)",
        min: 0.0,
        max: 10.0,
        meaning: "roll-rate P: normalised torque per rate error",
    },
    BuiltinParam {
        name: "MC_ROLLRATE_I",
        unit: "1/rad",
        min: 0.0,
        max: 10.0,
        meaning: "roll-rate I: normalised torque per integrated rate error",
    },
    BuiltinParam {
        name: "MC_ROLLRATE_D",
        unit: "1/(rad/s²)",
        min: 0.0,
        max: 1.0,
        meaning: "roll-rate D: normalised torque per rate derivative",
    },
    BuiltinParam {
        name: "MC_PITCHRATE_P",
        unit: "1/(rad/s)",
        min: 0.0,
        max: 10.0,
        meaning: "pitch-rate P",
    },
    BuiltinParam {
        name: "MC_PITCHRATE_I",
        unit: "1/rad",
        min: 0.0,
        max: 10.0,
        meaning: "pitch-rate I",
    },
    BuiltinParam {
        name: "MC_PITCHRATE_D",
        unit: "1/(rad/s²)",
        min: 0.0,
        max: 1.0,
        meaning: "pitch-rate D",
    },
    BuiltinParam {
        name: "MC_YAWRATE_P",
        unit: "1/(rad/s)",
        min: 0.0,
        max: 10.0,
        meaning: "yaw-rate P",
    },
    BuiltinParam {
        name: "MC_YAWRATE_I",
        unit: "1/rad",
        min: 0.0,
        max: 10.0,
        meaning: "yaw-rate I",
    },
    BuiltinParam {
        name: "MC_YAWRATE_D",
        unit: "1/(rad/s²)",
        min: 0.0,
        max: 1.0,
        meaning: "yaw-rate D",
    },
    BuiltinParam {
        name: "MC_DTERM_CUTOFF",
        unit: "Hz",
        min: 0.0,
        max: 1000.0,
        meaning: "low-pass of the rate loop's D term (PX4 1.10's name; 0: none)",
    },
    BuiltinParam {
        name: "IMU_DGYRO_CUTOFF",
        unit: "Hz",
        min: 0.0,
        max: 1000.0,
        meaning: "low-pass of the rate loop's D term (PX4 1.15's name; 0: none)",
    },
    BuiltinParam {
        name: "IMU_GYRO_CUTOFF",
        unit: "Hz",
        min: 0.0,
        max: 1000.0,
        meaning: "low-pass of the body rates the controllers use (0: none)",
    },
    BuiltinParam {
        name: "MC_ROLL_P",
        unit: "1/s",
        min: 0.0,
        max: 50.0,
        meaning: "roll attitude P: rate setpoint per attitude error",
    },
    BuiltinParam {
        name: "MC_PITCH_P",
        unit: "1/s",
        min: 0.0,
        max: 50.0,
        meaning: "pitch attitude P",
    },
    BuiltinParam {
        name: "MC_YAW_P",
        unit: "1/s",
        min: 0.0,
        max: 50.0,
        meaning: "yaw attitude P",
    },
    BuiltinParam {
        name: "MPC_TILTMAX_AIR",
        unit: "deg",
        min: 1.0,
        max: 89.0,
        meaning: "greatest tilt in the air",
    },
    BuiltinParam {
        name: "MPC_XY_P",
        unit: "1/s",
        min: 0.0,
        max: 2.0,
        meaning: "horizontal position P: velocity setpoint per position error",
    },
    BuiltinParam {
        name: "MPC_Z_P",
        unit: "1/s",
        min: 0.0,
        max: 1.5,
        meaning: "vertical position P: velocity setpoint per position error",
    },
    BuiltinParam {
        name: "MPC_XY_VEL_P_ACC",
        unit: "1/s",
        min: 1.2,
        max: 5.0,
        meaning: "horizontal velocity P: acceleration per velocity error",
    },
    BuiltinParam {
        name: "MPC_XY_VEL_I_ACC",
        unit: "1/s²",
        min: 0.0,
        max: 60.0,
        meaning: "horizontal velocity I: acceleration per integrated velocity error",
    },
    BuiltinParam {
        name: "MPC_XY_VEL_D_ACC",
        unit: "",
        min: 0.0,
        max: 2.0,
        meaning: "horizontal velocity D: acceleration per unit of the velocity estimate's low-passed derivative",
    },
    BuiltinParam {
        name: "MPC_Z_VEL_P_ACC",
        unit: "1/s",
        min: 2.0,
        max: 15.0,
        meaning: "vertical velocity P: acceleration per velocity error",
    },
    BuiltinParam {
        name: "MPC_Z_VEL_I_ACC",
        unit: "1/s²",
        min: 0.2,
        max: 3.0,
        meaning: "vertical velocity I: acceleration per integrated velocity error",
    },
    BuiltinParam {
        name: "MPC_VELD_LP",
        unit: "Hz",
        min: 0.1,
        max: 10.0,
        meaning: "first-order low-pass cutoff of the velocity derivative the horizontal velocity D term uses",
    },
    BuiltinParam {
        name: "EKF2_ACC_NOISE",
        unit: "m/s²",
        min: 0.01,
        max: 10.0,
        meaning: "accelerometer noise of the position filters, fixed (not raised with the measured variance)",
    },
    BuiltinParam {
        name: "EKF2_GPS_P_GATE",
        unit: "SD",
        min: 1.0,
        max: 100.0,
        meaning: "GPS horizontal position innovation gate (a fix failing it is not fused)",
    },
    BuiltinParam {
        name: "EKF2_GPS_V_GATE",
        unit: "SD",
        min: 1.0,
        max: 100.0,
        meaning: "GPS velocity innovation gate (a fix failing it is not fused)",
    },
    BuiltinParam {
        name: "EKF2_NOAID_TOUT",
        unit: "us",
        min: 500_000.0,
        max: 10_000_000.0,
        meaning: "time without GPS position or velocity fusion after which the horizontal estimate is invalid",
    },
    BuiltinParam {
        name: "COM_POS_FS_EPH",
        unit: "m",
        min: -1.0,
        max: 400.0,
        meaning: "horizontal accuracy limit of a valid position (invalid above 2.5 times it; -1: no check)",
    },
    BuiltinParam {
        name: "EKF2_GPS_CHECK",
        unit: "bitmask",
        min: 0.0,
        max: 511.0,
        meaning: "GPS receiver checks applied to each fix (bit 0 satellites, 2 eph, 3 epv; PX4's other bits have no input in SIL)",
    },
    BuiltinParam {
        name: "EKF2_REQ_NSATS",
        unit: "satellites",
        min: 4.0,
        max: 12.0,
        meaning: "least satellites of a usable GPS fix (check bit 0)",
    },
    BuiltinParam {
        name: "EKF2_REQ_EPH",
        unit: "m",
        min: 2.0,
        max: 100.0,
        meaning: "largest reported horizontal accuracy of a usable GPS fix (check bit 2)",
    },
    BuiltinParam {
        name: "EKF2_REQ_EPV",
        unit: "m",
        min: 2.0,
        max: 100.0,
        meaning: "largest reported vertical accuracy of a usable GPS fix (check bit 3)",
    },
    BuiltinParam {
        name: "EKF2_REQ_GPS_H",
        unit: "s",
        min: 0.1,
        max: 100.0,
        meaning: "GPS health time: a passing fix is used once the last failing fix is half of it old",
    },
    BuiltinParam {
        name: "SYS_MC_EST_GROUP",
        unit: "",
        min: 1.0,
        max: 2.0,
        meaning: "estimator: 1 the complementary attitude filter with per-axis position filters (the default), 2 the error-state Kalman filter (EKF2's formulation); integers only",
    },
];

/// The parameters of [`BUILTIN_AUTOPILOT_PARAMS`] that take whole numbers only.
const INTEGER_PARAMS: [&str; 3] = ["EKF2_GPS_CHECK", "EKF2_REQ_NSATS", "SYS_MC_EST_GROUP"];

/// The entry of `name` in [`BUILTIN_AUTOPILOT_PARAMS`].
pub fn builtin_param(name: &str) -> Option<&'static BuiltinParam> {
    BUILTIN_AUTOPILOT_PARAMS.iter().find(|p| p.name == name)
}

/// Checks built-in autopilot parameters: every name known, every value in its range, and
/// the D-term cutoff not given under both of its names. The message says what was expected.
pub fn check_builtin_params(
    params: &std::collections::BTreeMap<String, f64>,
) -> Result<(), String> {
    for (name, &v) in params {
        let Some(p) = builtin_param(name) else {
            let names: Vec<&str> = BUILTIN_AUTOPILOT_PARAMS.iter().map(|p| p.name).collect();
            return Err(format!(
                "parameter `{name}` is not a parameter of the built-in autopilot: expected one of {}",
                names.join(", ")
            ));
        };
        if !(v.is_finite() && v >= p.min && v <= p.max) {
            return Err(format!(
                "parameter `{name}`: value {v} out of range: expected {} to {} {}",
                p.min, p.max, p.unit
            ));
        }
        if INTEGER_PARAMS.contains(&name.as_str()) && v.fract() != 0.0 {
            return Err(format!(
                "parameter `{name}`: value {v} is not an integer: expected a whole number from {} to {}",
                p.min, p.max
            ));
        }
    }
    if params.contains_key("MC_DTERM_CUTOFF") && params.contains_key("IMU_DGYRO_CUTOFF") {
        return Err("parameters `MC_DTERM_CUTOFF` and `IMU_DGYRO_CUTOFF` set the same D-term low-pass: give one".into());
    }
    Ok(())
}
