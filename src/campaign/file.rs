//! The campaign file as written (YAML), before resolution: names are not yet looked up and
//! values keep their source locations for error messages. `rflysat schema` prints the JSON
//! Schema of [`CampaignFile`].

use super::model::{
    Assessment, CredibilitySettings, Criterion, Elos, Gates, HoverLimits, MonteCarlo, Rig,
    TraceItem,
};
use crate::basics::yaml::{At, Scalar};
use crate::case::{Condition, Mode};
use crate::frame::Frame;
use schemars::JsonSchema;
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;
use std::fmt;

/// A campaign file.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// Human name.
    pub name: At<String>,
    /// Short stable id (used in report file names).
    pub id: At<String>,
    #[serde(default)]
    pub description: String,
    /// Requirements cases trace to.
    #[serde(default)]
    pub requirements: Vec<At<TraceItem>>,
    /// Hazards cases trace to.
    #[serde(default)]
    pub hazards: Vec<At<TraceItem>>,
    #[serde(default)]
    pub defaults: Defaults,
    /// Frames by name (from `frames/` or built in), or inline frame maps.
    #[serde(default)]
    pub frames: Vec<At<FrameRef>>,
    /// Named fault definitions.
    #[serde(default)]
    pub faults: BTreeMap<String, At<FaultDef>>,
    /// Named control sequences: a list of steps or a legacy RflySim string.
    #[serde(default)]
    pub sequences: BTreeMap<String, At<SequenceDef>>,
    /// Frames × faults × sequences × seeds.
    #[serde(default)]
    pub matrix: Option<At<MatrixDef>>,
    /// Explicit cases.
    #[serde(default)]
    pub cases: Vec<At<CaseDef>>,
    /// Population densities of named districts.
    #[serde(default)]
    pub population: Vec<At<DensityDef>>,
    /// Mitigation factors P_mit (each 0 ≤ P_mit < 1).
    #[serde(default)]
    pub mitigations: Vec<At<f64>>,
    #[serde(default)]
    pub elos: Option<At<Elos>>,
    #[serde(default)]
    pub assessment: Option<At<Assessment>>,
    #[serde(default)]
    pub gates: Option<At<Gates>>,
    /// HIL rigs.
    #[serde(default)]
    pub rigs: Vec<At<Rig>>,
    /// Safety-margin searches: bisect a fault parameter to where a criterion breaks.
    #[serde(default)]
    pub search: Vec<At<SearchDef>>,
    /// Monte Carlo aggregation of seed families.
    #[serde(default)]
    pub monte_carlo: Option<At<MonteCarlo>>,
    /// Simulated-versus-real credibility against real flight logs (see `real_log`).
    #[serde(default)]
    pub credibility: Option<At<CredibilitySettings>>,
}

/// A safety-margin search: fly `fault` at parameter values in `range`, bisecting to the value
/// where `criterion` stops holding, to `tolerance`, on each frame.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SearchDef {
    pub name: At<String>,
    /// One frame, or several with `frames`.
    #[serde(default)]
    pub frame: Option<At<String>>,
    #[serde(default)]
    pub frames: Vec<At<String>>,
    /// A named fault of the campaign (given by kind or by ID).
    pub fault: At<String>,
    /// Parameter of the fault's effect: `gain`, or `efficiency[0]` (motor 1) for a list element.
    pub parameter: At<String>,
    /// `[lo, hi]`: the criterion must hold at one end and break at the other.
    pub range: At<[f64; 2]>,
    /// `no_fall`, `hover`, `{score_ge: 0.7}` or `verdict_pass`.
    pub criterion: At<Criterion>,
    /// Limits of the `hover` criterion (settle_s, max_hold_error_m, max_yaw_rate_radps,
    /// max_heading_error_deg); each defaults as documented in `HoverLimits`.
    #[serde(default)]
    pub hover: Option<At<HoverLimits>>,
    /// Stop when the bracket is at most this wide.
    pub tolerance: At<f64>,
    /// Sequence flown (it must inject the fault).
    pub sequence: At<String>,
    #[serde(default)]
    pub seed: Option<u64>,
    /// Upper bound on flights, bracket included (default 64).
    #[serde(default)]
    pub max_flights: Option<At<u32>>,
    #[serde(default)]
    pub max_time_s: Option<At<f64>>,
}

/// Defaults applied to every case.
#[derive(Debug, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct Defaults {
    #[serde(default)]
    pub mode: Option<Mode>,
    /// Fault catalog: a built-in name (`rflysim-default`) or a file path.
    #[serde(default)]
    pub catalog: Option<At<String>>,
    /// Seed of cases that give none (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
    #[serde(default)]
    pub rates: Option<At<RatesDef>>,
    #[serde(default)]
    pub site: Option<At<SiteDef>>,
    /// Hard limit on simulated time per case, s (default 120).
    #[serde(default)]
    pub max_time_s: Option<At<f64>>,
    /// Autopilot parameters (PX4 names) of every case; a case's own `params` win per name.
    /// SIL: the built-in autopilot's (`case::BUILTIN_AUTOPILOT_PARAMS`); HIL: set on the PX4 rig.
    #[serde(default)]
    pub params: Option<At<std::collections::BTreeMap<String, f64>>>,
}

/// Rates, each optional (default: physics 1000, rate loop 500, attitude 250, position 50, trace 100 Hz).
#[derive(Debug, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct RatesDef {
    pub physics_hz: Option<f64>,
    pub rate_loop_hz: Option<f64>,
    pub attitude_loop_hz: Option<f64>,
    pub position_loop_hz: Option<f64>,
    pub trace_hz: Option<f64>,
}

/// Site, each optional (default RflySim's 40.1540302 N, 116.2593683 E, 50 m).
#[derive(Debug, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct SiteDef {
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    pub alt_m: Option<f64>,
    pub gravity_mps2: Option<f64>,
}

/// A frame entry: a name, or an inline frame.
#[derive(Debug)]
pub enum FrameRef {
    Name(String),
    Inline(Box<Frame>),
}

impl<'de> Deserialize<'de> for FrameRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FrameRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a frame name or an inline frame mapping")
            }
            fn visit_str<E>(self, v: &str) -> Result<FrameRef, E> {
                Ok(FrameRef::Name(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<FrameRef, A::Error> {
                Frame::deserialize(de::value::MapAccessDeserializer::new(m))
                    .map(|f| FrameRef::Inline(Box::new(f)))
            }
        }
        d.deserialize_any(V)
    }
}

impl JsonSchema for FrameRef {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "FrameRef".into()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let frame = g.subschema_for::<Frame>();
        schemars::json_schema!({
            "description": "A frame name (frames/NAME.yaml or built in) or an inline frame.",
            "anyOf": [{"type": "string"}, frame]
        })
    }
}

/// When a fault starts.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum OnsetDef {
    /// At the sequence's `inject` step (the default).
    Step,
    /// At this time, s since the start.
    AtS(f64),
}

/// When a fault stops.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ClearDef {
    /// At the sequence's `clear` step.
    Step,
    /// Never (latches, as in RflySim; the default without a clear step).
    Never,
    /// At this time, s since the start.
    AtS(f64),
    /// This long after onset, s.
    AfterS(f64),
}

/// FMEA overrides for a fault (each optional).
#[derive(Debug, Clone, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct FmeaOverride {
    pub component: Option<String>,
    pub failure_mode: Option<String>,
    /// Occurrence rating O, 1–5.
    pub occurrence: Option<u8>,
    /// Detection rating D, 1–5.
    pub detection: Option<u8>,
    /// Claimed MTBF of the component, h.
    pub mtbf_h: Option<f64>,
}

/// A named fault: by catalog `id` with the floats as the ID carries them, or by `kind` with
/// the kind's named parameters under `with`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultDef {
    /// RflySim fault ID, decimal (`123544`) or hex (`1E298`, `0x1E298`).
    #[serde(default)]
    pub id: Option<At<Scalar>>,
    /// Float parameters in the order the ID carries them.
    #[serde(default)]
    pub params: Vec<f64>,
    /// A fault kind by name (see `rflysat faults list` and shared/spec/faults.md).
    #[serde(default)]
    pub kind: Option<At<String>>,
    /// The kind's named parameters, e.g. `{wind_ned_mps: [3, 4, 5]}`.
    #[serde(default)]
    pub with: Option<At<serde_json::Value>>,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub onset: Option<At<OnsetDef>>,
    #[serde(default)]
    pub clear: Option<At<ClearDef>>,
    /// Shortcut for `clear: {after_s: ...}`.
    #[serde(default)]
    pub duration_s: Option<At<f64>>,
    /// Penalty factor k override (0 ≤ k < 1).
    #[serde(default)]
    pub penalty_k: Option<At<f64>>,
    #[serde(default)]
    pub fmea: Option<At<FmeaOverride>>,
    /// Requirement/hazard ids this fault traces to (added to every case that has it).
    #[serde(default)]
    pub traces: Vec<At<String>>,
}

/// One step of a structured sequence; faults are named.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum StepDef {
    Arm,
    Disarm,
    Takeoff {
        alt_m: f64,
    },
    Goto {
        ned_m: [f64; 3],
    },
    Velocity {
        ned_mps: [f64; 3],
    },
    Wait {
        s: f64,
    },
    WaitUntil {
        condition: Condition,
        timeout_s: f64,
    },
    Inject {
        fault: String,
    },
    Clear {
        fault: String,
    },
    Land,
}

/// One written step: a named step, or a bare `inject`, which injects the case's own faults
/// (those that start at their inject step and no step of the sequence injects by name).
#[derive(Debug, Clone)]
pub enum StepItem {
    Step(StepDef),
    InjectCaseFaults,
}

impl<'de> Deserialize<'de> for StepItem {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = StepItem;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a step: `arm`, `inject`, `{wait: {s: 5}}`, ...")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<StepItem, E> {
                if v == "inject" {
                    return Ok(StepItem::InjectCaseFaults);
                }
                StepDef::deserialize(de::value::StrDeserializer::<E>::new(v)).map(StepItem::Step)
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<StepItem, A::Error> {
                let step = StepDef::deserialize(de::value::MapAccessDeserializer::new(&mut m))?;
                if m.next_key::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::custom(
                        "a step is one key (`- wait: {s: 5}`); put each step in its own list item",
                    ));
                }
                Ok(StepItem::Step(step))
            }
        }
        d.deserialize_any(V)
    }
}

impl JsonSchema for StepItem {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "StepItem".into()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let step = g.subschema_for::<StepDef>();
        schemars::json_schema!({
            "description": "A step; a bare `inject` injects the case's own faults.",
            "anyOf": [step, {"const": "inject"}]
        })
    }
}

/// A sequence: structured steps, or a legacy RflySim control-sequence string.
#[derive(Debug)]
pub enum SequenceDef {
    Steps(Vec<At<StepItem>>),
    Legacy(String),
}

impl<'de> Deserialize<'de> for SequenceDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SequenceDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of steps or a legacy RflySim string like \"2,1;1,1,5\"")
            }
            fn visit_str<E>(self, v: &str) -> Result<SequenceDef, E> {
                Ok(SequenceDef::Legacy(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<SequenceDef, A::Error> {
                Vec::<At<StepItem>>::deserialize(de::value::SeqAccessDeserializer::new(s))
                    .map(SequenceDef::Steps)
            }
        }
        d.deserialize_any(V)
    }
}

impl JsonSchema for SequenceDef {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SequenceDef".into()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let steps = g.subschema_for::<Vec<StepItem>>();
        schemars::json_schema!({
            "description": "Structured steps, or a legacy RflySim control sequence (\"2,1;1,1,5;2,3,0,0,-15;...\").",
            "anyOf": [{"type": "string"}, steps]
        })
    }
}

/// A set of faults flown together in one case: one name, or a list (empty = no fault).
#[derive(Debug, Clone, PartialEq)]
pub struct FaultSet(pub Vec<String>);

impl<'de> Deserialize<'de> for FaultSet {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FaultSet;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a fault name or a list of fault names")
            }
            fn visit_str<E>(self, v: &str) -> Result<FaultSet, E> {
                Ok(FaultSet(vec![v.to_string()]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<FaultSet, A::Error> {
                Vec::<String>::deserialize(de::value::SeqAccessDeserializer::new(s)).map(FaultSet)
            }
        }
        d.deserialize_any(V)
    }
}

impl JsonSchema for FaultSet {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "FaultSet".into()
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A fault name, or a list of fault names flown together ([] = no fault).",
            "anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]
        })
    }
}

/// Seeds: an explicit list, `{count, start}`, or a count `N` (seeds 0 to N−1, as `{count: N}`).
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum SeedsDef {
    List(Vec<u64>),
    Range {
        count: u64,
        #[serde(default)]
        start: u64,
    },
    Count(u64),
}

/// The case matrix.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MatrixDef {
    /// Frames by name; absent: every frame of the campaign's `frames:`, in file order.
    #[serde(default)]
    pub frames: Option<Vec<At<String>>>,
    pub faults: Vec<At<FaultSet>>,
    pub sequences: Vec<At<String>>,
    #[serde(default)]
    pub seeds: Option<At<SeedsDef>>,
    /// Requirement/hazard ids every matrix case traces to.
    #[serde(default)]
    pub traces: Vec<At<String>>,
}

/// An explicit case.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaseDef {
    pub id: At<String>,
    pub frame: At<String>,
    #[serde(default)]
    pub faults: Vec<At<String>>,
    pub sequence: At<String>,
    #[serde(default)]
    pub seed: Option<u64>,
    /// Monte Carlo: fly this case once per seed (ids `<id>-s<seed>`); excludes `seed`.
    #[serde(default)]
    pub seeds: Option<At<SeedsDef>>,
    #[serde(default)]
    pub mode: Option<Mode>,
    #[serde(default)]
    pub max_time_s: Option<At<f64>>,
    #[serde(default)]
    pub rig: Option<At<String>>,
    #[serde(default)]
    pub traces: Vec<At<String>>,
    /// The real flight log of this case (ULog, TrueData folder or data-set case folder),
    /// relative to the campaign file: the SIL flight is compared with it (`credibility:`).
    #[serde(default)]
    pub real_log: Option<At<String>>,
    /// Autopilot parameters (PX4 names) of this case, over `defaults.params` and the rig's
    /// `params`: the built-in autopilot's in SIL, set on the PX4 rig in HIL.
    #[serde(default)]
    pub params: Option<At<std::collections::BTreeMap<String, f64>>>,
}

/// A population density: exactly one of `people_per_km2` or `people_per_m2`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DensityDef {
    pub name: String,
    #[serde(default)]
    pub people_per_km2: Option<f64>,
    #[serde(default)]
    pub people_per_m2: Option<f64>,
}
