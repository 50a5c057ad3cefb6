//! Campaign-level data the runner and the reports consume: traceability, population,
//! ELOS parameters, assessment settings, gates and HIL rigs. These types are also the YAML
//! form (with defaults), so the schema and the documentation describe one thing.

use crate::basics::num::round_np;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A requirement or hazard, referenced by id from cases (`traces`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TraceItem {
    pub id: String,
    pub text: String,
    /// A requirement's evidence: the gates whose verdicts show it holds (default: every gate
    /// of the cases tracing to it). "Shall not fall" traces to `no_fall`, not to an MTBF gate.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gates: Vec<String>,
    /// The hazards (ids) a requirement mitigates.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hazards: Vec<String>,
}

/// A population density of a named district, in people per m² (Eq. 6's ρ_peo).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Density {
    pub name: String,
    pub people_per_m2: f64,
}

/// Parameters of the equivalent level of safety (paper Eq. 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Elos {
    /// Exposed area A_exp, m² (paper 0.64).
    pub exposed_area_m2: f64,
    /// Probability that an impact penetrates / is fatal, P_pen (paper 0.05).
    pub penetration: f64,
    /// Target fatality rate P_clos per flight hour (paper 1e-7).
    pub target_fatality_rate_per_h: f64,
}

impl Default for Elos {
    fn default() -> Self {
        Elos {
            exposed_area_m2: 0.64,
            penetration: 0.05,
            target_fatality_rate_per_h: 1e-7,
        }
    }
}

impl Elos {
    /// What is out of range, one message each (empty: every value is in range).
    pub fn range_problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.exposed_area_m2.is_finite() && self.exposed_area_m2 > 0.0) {
            out.push(format!(
                "elos.exposed_area_m2 {} must be a positive area in m^2",
                self.exposed_area_m2
            ));
        }
        if !(self.penetration.is_finite() && (0.0..=1.0).contains(&self.penetration)) {
            out.push(format!(
                "elos.penetration {} out of range: expected a probability 0 to 1",
                self.penetration
            ));
        }
        if !(self.target_fatality_rate_per_h.is_finite() && self.target_fatality_rate_per_h > 0.0) {
            out.push(format!(
                "elos.target_fatality_rate_per_h {} must be positive",
                self.target_fatality_rate_per_h
            ));
        }
        out
    }
}

/// The measured quantity of an assessment indicator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Body angular rates (rad/s).
    Ang,
    /// NED velocity (m/s).
    Vel,
    /// NED position (m).
    Pos,
}

/// What an indicator's error is measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The constant `target` (the reference platform's way: East velocity against 0).
    #[default]
    Target,
    /// What the mission commanded at that instant: the deviation of the true position (or
    /// velocity) from the commanded path (`rflysat::mission::reference`); vel and pos only.
    Mission,
}

impl Reference {
    fn is_target(&self) -> bool {
        *self == Reference::Target
    }
}

/// One profust indicator: a quantity, the axis (column 0, 1, 2), a weight, and what the
/// error is measured against (a constant `target`, or the mission's command).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Indicator {
    pub quantity: Quantity,
    pub axis: u8,
    #[serde(default = "one")]
    pub weight: f64,
    /// Commanded value for vel/pos with `reference: target` (unused for ang).
    #[serde(default)]
    pub target: f64,
    /// `target` (default for a written indicator) or `mission`.
    #[serde(default, skip_serializing_if = "Reference::is_target")]
    pub reference: Reference,
}

impl Indicator {
    /// The default indicators: the reference's quantity (velocity, with its error standard)
    /// measured against the mission's command instead of a fixed 0, one per NED axis, weights
    /// summing to 1 (so the score stays in [0, 1]).
    pub fn mission_defaults() -> Vec<Indicator> {
        (0..3)
            .map(|axis| Indicator {
                quantity: Quantity::Vel,
                axis,
                weight: 1.0 / 3.0,
                target: 0.0,
                reference: Reference::Mission,
            })
            .collect()
    }

    /// What the error is measured against, in words (`target 0`, `reference mission`).
    pub fn against_text(&self) -> String {
        match self.reference {
            Reference::Target => format!("target {}", self.target),
            Reference::Mission => "reference mission".to_string(),
        }
    }

    /// What this indicator measures, in words (`East velocity against 0 m/s`).
    pub fn describe(&self) -> String {
        let axis = ["North", "East", "Down"]
            .get(self.axis as usize)
            .copied()
            .unwrap_or("?");
        match (self.quantity, self.reference) {
            (Quantity::Ang, _) => {
                let axis = ["roll", "pitch", "yaw"]
                    .get(self.axis as usize)
                    .copied()
                    .unwrap_or("?");
                format!("{axis} rate change")
            }
            (Quantity::Vel, Reference::Target) => {
                format!("{axis} velocity against {} m/s", self.target)
            }
            (Quantity::Pos, Reference::Target) => {
                format!("{axis} position against {} m", self.target)
            }
            (Quantity::Vel, Reference::Mission) => {
                format!("{axis} velocity off the mission's command")
            }
            (Quantity::Pos, Reference::Mission) => {
                format!("{axis} distance from the mission's path")
            }
        }
    }
}

fn one() -> f64 {
    1.0
}

/// How a fall (crash) is detected in a trace.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum FallRuleKind {
    /// The reference: the first sample below `max_alt_m` descending faster than `min_descent_mps`.
    #[default]
    Strict,
    /// Also a fall when the run ended by falling even if no stored sample met the strict rule
    /// (a log whose truth says it fell; a flight that ends airborne, descending faster than
    /// `min_descent_mps`).
    FallAtEnd,
}

/// Fall detection options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FallRule {
    pub rule: FallRuleKind,
    /// Height above ground below which a fast descent counts as a fall (m; reference 1.2).
    pub max_alt_m: f64,
    /// Descent speed above which it counts (m/s; reference 3.5).
    pub min_descent_mps: f64,
}

impl Default for FallRule {
    fn default() -> Self {
        FallRule {
            rule: FallRuleKind::Strict,
            max_alt_m: 1.2,
            min_descent_mps: 3.5,
        }
    }
}

/// Assessment settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Assessment {
    /// Profust indicators; default [`Indicator::mission_defaults`] (velocity off the
    /// mission's command, N/E/D, weights 1/3).
    pub indicators: Vec<Indicator>,
    /// Adjustment coefficient η of Eq. 5 (5 reproduces the paper).
    pub eta: f64,
    pub fall: FallRule,
}

impl Default for Assessment {
    fn default() -> Self {
        Assessment {
            indicators: Indicator::mission_defaults(),
            eta: 5.0,
            fall: FallRule::default(),
        }
    }
}

impl Assessment {
    /// What the safety score and level measure, in words, with the weights and η:
    /// `profust over North velocity off the mission's command (weight 0.333), …; P_crash (Eq. 5) with η 5`.
    pub fn measured_text(&self) -> String {
        let parts: Vec<String> = self
            .indicators
            .iter()
            .map(|i| format!("{} (weight {})", i.describe(), round_np(i.weight, 3)))
            .collect();
        format!(
            "profust over {}; P_crash (Eq. 5) with η {} and each case's penalty k",
            parts.join(", "),
            self.eta
        )
    }

    /// What is out of range, one message each (empty: every value is in range).
    pub fn range_problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.indicators.is_empty() {
            out.push("assessment.indicators is empty: expected at least one {quantity, axis, weight, target}".into());
        }
        for (i, ind) in self.indicators.iter().enumerate() {
            if ind.axis > 2 {
                out.push(format!(
                    "assessment.indicators[{i}].axis {} out of range: expected 0, 1 or 2",
                    ind.axis
                ));
            }
            if ind.reference == Reference::Mission && ind.quantity == Quantity::Ang {
                out.push(format!(
                    "assessment.indicators[{i}]: `reference: mission` applies to vel and pos, not ang (a mission commands no body rates)"
                ));
            }
            if ind.reference == Reference::Mission && ind.target != 0.0 {
                out.push(format!(
                    "assessment.indicators[{i}]: `target` {} has no meaning with `reference: mission` (the mission's command is the target)",
                    ind.target
                ));
            }
            if !(ind.weight.is_finite() && ind.weight >= 0.0 && ind.target.is_finite()) {
                out.push(format!(
                    "assessment.indicators[{i}]: weight must be zero or positive and target finite"
                ));
            }
        }
        if !(self.eta.is_finite() && self.eta >= 0.0) {
            out.push(format!(
                "assessment.eta {} must be zero or positive",
                self.eta
            ));
        }
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !(pos(self.fall.max_alt_m) && pos(self.fall.min_descent_mps)) {
            out.push("assessment.fall: max_alt_m and min_descent_mps must be positive".into());
        }
        out
    }
}

/// Profust safety level of a flight (and of one health value), ordered by severity: what
/// the assessment computes, results carry and gates forbid.
///
/// `Dangerous` is the reference's `Hazard` state; `Disaster` is the paper's "Catastrophic".
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum SafetyLevel {
    Unaffected,
    Slight,
    Serious,
    Dangerous,
    /// The paper's Table VII calls it "catastrophic".
    #[serde(alias = "catastrophic")]
    Disaster,
}

impl SafetyLevel {
    /// All levels, least severe first (the order of `level_distribution` columns).
    pub const ALL: [SafetyLevel; 5] = [
        SafetyLevel::Unaffected,
        SafetyLevel::Slight,
        SafetyLevel::Serious,
        SafetyLevel::Dangerous,
        SafetyLevel::Disaster,
    ];

    /// Lower-case name used in every rflysat output.
    pub fn as_str(self) -> &'static str {
        match self {
            SafetyLevel::Unaffected => "unaffected",
            SafetyLevel::Slight => "slight",
            SafetyLevel::Serious => "serious",
            SafetyLevel::Dangerous => "dangerous",
            SafetyLevel::Disaster => "disaster",
        }
    }

    /// Severity weight of the level (§2.3): 1, 3, 6, 9, 12.
    pub fn weight(self) -> u32 {
        match self {
            SafetyLevel::Unaffected => 1,
            SafetyLevel::Slight => 3,
            SafetyLevel::Serious => 6,
            SafetyLevel::Dangerous => 9,
            SafetyLevel::Disaster => 12,
        }
    }

    /// Position in [`SafetyLevel::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Level of one transferred health value h (§3.7). Interval tops are inclusive; h ≤ 0.1,
    /// h > 1 and NaN are `Disaster`.
    pub fn of_health(h: f64) -> SafetyLevel {
        if 0.9 < h && h <= 1.0 {
            SafetyLevel::Unaffected
        } else if 0.7 < h && h <= 0.9 {
            SafetyLevel::Slight
        } else if 0.4 < h && h <= 0.7 {
            SafetyLevel::Serious
        } else if 0.1 < h && h <= 0.4 {
            SafetyLevel::Dangerous
        } else {
            SafetyLevel::Disaster
        }
    }
}

impl std::fmt::Display for SafetyLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for SafetyLevel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SafetyLevel::ALL
            .into_iter()
            .find(|l| l.as_str() == s)
            .ok_or_else(|| {
                format!("unknown safety level `{s}`: expected unaffected, slight, serious, dangerous or disaster")
            })
    }
}

/// Pass/fail gates over the campaign's results (all optional; absent = not checked).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Gates {
    /// Every case's safety score at least this (0–1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_safety_score: Option<f64>,
    /// Every case's P_crash at most this (0–1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_p_crash: Option<f64>,
    /// No case may end in one of these levels.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub forbidden_levels: Vec<SafetyLevel>,
    /// No case may fall.
    pub no_fall: bool,
    /// The MTBF required by Eq. 6 must not exceed the claimed `mtbf_h` of a fault.
    pub mtbf_required_le_claimed: bool,
    /// No FMEA row may have action priority H.
    pub no_action_priority_h: bool,
    /// Every fault must be shown to have taken effect.
    pub require_fault_effective: bool,
    /// Every case's steps must complete as written: no `wait_until` time-out, no `land` left
    /// uncompleted, no flight ended by `max_time_s` or a fall before the sequence's end, no link
    /// lost for good without a failsafe.
    pub mission_completed: bool,
    /// Monte Carlo: every case family's crash-rate Wilson 95 % upper bound at most this (0–1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_crash_rate_upper: Option<f64>,
}

impl Gates {
    /// What is out of range, one message each (empty: every value is in range).
    pub fn range_problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (x, what) in [
            (self.min_safety_score, "min_safety_score"),
            (self.max_p_crash, "max_p_crash"),
            (self.max_crash_rate_upper, "max_crash_rate_upper"),
        ] {
            if let Some(x) = x
                && !(x.is_finite() && (0.0..=1.0).contains(&x))
            {
                out.push(format!("gates.{what} {x} out of range: expected 0 to 1"));
            }
        }
        out
    }
}

/// Link transport of a HIL rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Transport {
    Tcp,
    Udp,
    Serial,
}

/// The autopilot on a rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum Autopilot {
    #[default]
    Px4,
    /// rflysat's own controller behind a MAVLink link (emulated rig).
    Builtin,
}

fn default_baud() -> u32 {
    921_600
}
fn default_connect_timeout() -> f64 {
    10.0
}

/// A HIL rig (parsed and validated; the HIL runner uses it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Rig {
    pub name: String,
    pub transport: Transport,
    /// `host:port` for tcp/udp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub address: Option<String>,
    /// Device path for serial (`/dev/ttyACM0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    #[serde(default = "default_baud")]
    pub baud: u32,
    #[serde(default)]
    pub autopilot: Autopilot,
    /// Fault kinds the rig can inject (empty = all the simulator side supports).
    #[serde(default)]
    pub supports: Vec<String>,
    #[serde(default = "default_connect_timeout")]
    pub connect_timeout_s: f64,
    /// Wall-clock limit of one attempt of a case on this rig, s (a watchdog so a rig can
    /// never hang a run). Default: connect_timeout_s + 60 + 20 × the case's max_time_s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub case_timeout_s: Option<f64>,
    /// HIL_SENSOR rate, Hz, rounded to whole physics steps. Default: for PX4 250 (the
    /// IMU_INTEG_RATE PX4 sets for simulators) or the rate loop's rate if that is slower; the
    /// rate loop's rate for `builtin`. A PX4 rig's may not exceed `rates.rate_loop_hz`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_rate_hz: Option<f64>,
    /// `host:port` of the autopilot's ground-station UDP port, for commands,
    /// acknowledgements, parameters and telemetry (PX4 SITL handles only HIL messages on
    /// its simulator link). Default for a tcp PX4 rig on port 4560 + i (PX4 SITL instance
    /// i, i < 256): `127.0.0.1:18570 + i`, PX4's own port; otherwise one link carries all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_address: Option<String>,
    /// A PX4 SITL tree (with `bin/px4` and `etc/`) rflysat starts for every attempt on this
    /// rig, as instance i of the rig's port 4560 + i. Overridden by `rflysat run --px4`;
    /// the environment variable `RFLYSAT_PX4` is used when neither is given. Relative
    /// paths are relative to the campaign file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub px4_dir: Option<std::path::PathBuf>,
    /// The autopilot is started outside rflysat (a PX4 you run yourself, a board,
    /// `rflysat rig emulate`): rflysat only listens/connects. Serial, UDP and `builtin`
    /// rigs always are; a PX4 SITL rig (tcp, port 4560 + i) is started by rflysat unless
    /// this is set.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub external: bool,
    /// PX4 parameters set on every case flown on this rig (`{SYS_FAILURE_EN: 1}`), over
    /// MAVLink before arming, each confirmed by PX4's PARAM_VALUE; a case's own `params`
    /// override these. PX4 rigs only.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub params: std::collections::BTreeMap<String, f64>,
}

/// Monte Carlo aggregation settings (`monte_carlo:`): cases that differ only in their seed are
/// one family; families of at least `min_seeds` cases get a crash rate with a Wilson interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MonteCarlo {
    /// Least number of seeds that makes a family (default 2).
    pub min_seeds: usize,
    /// Histogram bins of the score and fall-velocity distributions (default 10).
    pub histogram_bins: usize,
}

impl Default for MonteCarlo {
    fn default() -> Self {
        MonteCarlo {
            min_seeds: 2,
            histogram_bins: 10,
        }
    }
}

/// What a safety-margin search asks of each flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Criterion {
    /// The vehicle does not fall.
    NoFall,
    /// The profust safety score is at least this.
    ScoreGe(f64),
    /// The case passes the campaign's gates.
    VerdictPass,
    /// The vehicle still *hovers*: no fall, and after a settling time it holds station and
    /// heading within the search's [`HoverLimits`]. Stricter than `no_fall`: a quadrotor that
    /// lost yaw authority (one weak motor) can survive by spinning, which is no hover.
    Hover,
}

/// Limits of the `hover` criterion, read from the flight's [`HoldProfile`] bins that start
/// at least `settle_s` after the injection.
///
/// Defaults and why (reference quad `rflysim-quadx-default` hovering at 5 m, motor 1 weakened;
/// measured with seeds 1–3, 30 s flown after the injection):
/// * `settle_s` 20 s: far from the limit the injection transient is over in 2–3 s, but near
///   the torque-balance limit the yaw recovery is slow because the yaw authority left is
///   small — heading regained about 8 s after injection at e = 0.58, 10 s at 0.575, 14 s at
///   0.57. 20 s lets every vehicle that will hover get there. Fly at least a few seconds more
///   than `settle_s` after the injection (the campaign flies 30 s).
/// * `max_yaw_rate_radps` 0.3: without yaw authority the vehicle spins until rotor reaction
///   torque κ·ΔT (κ = Cm/Ct = 0.0166 m) equals rotational drag c·r² (c = 0.0034 N·m·s²),
///   r = √(κ·ΔT/c); 0.3 rad/s is a thrust imbalance ΔT of only 0.018 N, a motor efficiency
///   within 0.0004 of the balance limit. Measured: spinning vehicles 2.6–2.9 rad/s, settled
///   ones below 0.01 rad/s.
/// * `max_heading_error_deg` 30: a spinning vehicle sweeps ±180°; settled ones held heading
///   within 2°.
/// * `max_hold_error_m` 1.0: half the `drifts_off_track` distance (2 m); settled vehicles
///   held their setpoint within 0.25 m, spinning ones wandered 1.0–1.4 m.
///
/// [`HoldProfile`]: crate::flight::outcome::HoldProfile
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct HoverLimits {
    /// Seconds after the injection before the limits apply.
    pub settle_s: f64,
    /// Largest distance from the hold point, m.
    pub max_hold_error_m: f64,
    /// Largest |yaw rate|, rad/s.
    pub max_yaw_rate_radps: f64,
    /// Largest |heading change| since the injection, deg.
    pub max_heading_error_deg: f64,
}

impl Default for HoverLimits {
    fn default() -> Self {
        HoverLimits {
            settle_s: 20.0,
            max_hold_error_m: 1.0,
            max_yaw_rate_radps: 0.3,
            max_heading_error_deg: 30.0,
        }
    }
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Criterion::NoFall => f.write_str("no_fall"),
            Criterion::ScoreGe(x) => write!(f, "score_ge {x}"),
            Criterion::VerdictPass => f.write_str("verdict_pass"),
            Criterion::Hover => f.write_str("hover"),
        }
    }
}

/// One resolved safety-margin search on one frame: the template case (carrying the one
/// fault searched) and how to vary it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SearchSpec {
    pub name: String,
    pub frame: String,
    /// Name of the campaign fault varied, and its (first) effect's kind.
    pub fault: String,
    pub fault_kind: String,
    /// Parameter of the effect: a field name, or `field[i]` for element i (0-based) of a list.
    pub parameter: String,
    pub range: [f64; 2],
    pub criterion: Criterion,
    /// Limits of the `hover` criterion (defaults unless the search sets `hover:`).
    pub hover: HoverLimits,
    pub tolerance: f64,
    /// Upper bound on flights, bracket included.
    pub max_flights: u32,
    pub case: crate::case::Case,
}

/// The metric of the tracking error compared by a campaign's credibility check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum CredibilityMetric {
    /// Mean tracking error (the default).
    #[default]
    Mean,
    /// Standard deviation of the tracking error.
    Std,
}

/// Simulated-versus-real credibility (campaign `credibility:`): each case that has a real
/// flight log is flown in SIL as usual, then compared with its log — fall / no-fall
/// agreement, and paper Eq. 7 on the pre-fault trajectory-tracking error (the two flights
/// aligned at their arms, compared up to the real injection), per axis and overall, passing
/// at 60 %. A missing log never fails the run: the case's entry says `real log not found`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CredibilitySettings {
    /// Real log of every case: a PX4 ULog, a TrueData folder or a data-set case folder, relative
    /// to the campaign file; `{id}` stands for the case id. A case's own `real_log:` wins.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub real_log: Option<String>,
    pub metric: CredibilityMetric,
    /// K_p of Eq. 7 in percent: the tolerance is K_p % of the real metric (default 50).
    pub threshold_percent: f64,
    /// K_e of Eq. 7 (default 0.74).
    pub mapping_coefficient: f64,
    /// Start of the compared window, seconds since the arm (default: the arm, so the take-off
    /// is compared too; e.g. the end of the climb compares the hover only). The window
    /// always ends at the real flight's injection.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
}

/// K_e of Eq. 7 when a campaign gives none (not printed in the paper; 0.74 reproduces its
/// Table V).
pub const DEFAULT_MAPPING_COEFFICIENT: f64 = 0.74;

impl Default for CredibilitySettings {
    fn default() -> Self {
        CredibilitySettings {
            real_log: None,
            metric: CredibilityMetric::Mean,
            threshold_percent: 50.0,
            mapping_coefficient: DEFAULT_MAPPING_COEFFICIENT,
            from_s: None,
        }
    }
}

/// The resolved credibility settings of a campaign: the settings, and the real log (as the
/// campaign writes it, relative to the campaign file) of every case that has one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CampaignCredibility {
    pub settings: CredibilitySettings,
    /// Case id → real log path as written (`{id}` substituted).
    pub real_logs: std::collections::BTreeMap<String, String>,
}
