//! Vehicle frames: mass, inertia, rotor layout, motor/propeller law, aerodynamics, battery.
//!
//! A frame is a small typed YAML file in `frames/` (see `frames/README.md`), referenced by
//! name from campaigns or written inline. The simulator ([`crate::sim`]) consumes [`Frame`]
//! directly; everything is SI, body axes FRD.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

mod file;
pub use file::{
    MAX_MOTORS, builtin_frame, builtin_frame_names, find_frame, frame_source, load_frame_file,
    parse_frame_str, validate_frame,
};

/// Rotor spin direction seen from above (looking down the body −z axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Spin {
    /// Counter-clockwise seen from above: reaction torque on the body is clockwise (+z FRD, i.e. yaw right).
    Ccw,
    /// Clockwise seen from above.
    Cw,
}

/// Standard layouts; `custom` needs an explicit `rotors` list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// Quad X, PX4 motor order: front-right, back-left, front-left, back-right.
    QuadX,
    /// Quad +, PX4 order: front, back, right... (generated from the arm length).
    QuadPlus,
    /// Hexa X, PX4 order.
    HexaX,
    /// Octa X, PX4 order (motor 1 front-right at 22.5°, CW).
    OctaX,
    /// Rotors listed explicitly.
    Custom,
}

/// One rotor: where it sits and which way it spins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    /// Motor number, 1-based, in the autopilot's motor order.
    pub id: u8,
    /// Angle from body +x towards +y (FRD), degrees.
    pub angle_deg: f64,
    pub spin: Spin,
    /// Distance from the CG, metres; defaults to the frame's `arm_length_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm_m: Option<f64>,
}

/// The motor + propeller law: from normalised command u ∈ [0, 1] to thrust and torque.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotorModel {
    /// RflySim's law: ω_ss = Cr·u + ωb for u ≥ min_throttle, else 0; first-order lag T;
    /// thrust Ct·ω², torque Cm·ω² (needs `propeller`).
    AffineSpeedFirstOrder {
        cr_rad_s: f64,
        wb_rad_s: f64,
        time_constant_s: f64,
        min_throttle: f64,
        max_throttle: f64,
        #[serde(default)]
        rotor_inertia_kg_m2: f64,
        #[serde(default)]
        input_delay_s: f64,
    },
    /// Identified static fit per rotor: T = aT·u + bT (N), Q = aM·u + bM (N·m), zero below
    /// `min_throttle` (the fit is only valid in the flight range); optional lag and speed
    /// polynomial ω = w1·u³ + w2·u² + w3·u (for gyroscopic moment and speed telemetry).
    StaticLinearThrust {
        #[serde(rename = "aT_n")]
        a_t_n: f64,
        #[serde(rename = "bT_n")]
        b_t_n: f64,
        #[serde(rename = "aM_nm")]
        a_m_nm: f64,
        #[serde(rename = "bM_nm")]
        b_m_nm: f64,
        #[serde(default)]
        speed_poly_rad_s: Option<[f64; 3]>,
        #[serde(default = "default_min_throttle")]
        min_throttle: f64,
        #[serde(default = "default_max_throttle")]
        max_throttle: f64,
        #[serde(default)]
        time_constant_s: f64,
        #[serde(default)]
        rotor_inertia_kg_m2: f64,
    },
}

fn default_min_throttle() -> f64 {
    0.05
}
fn default_max_throttle() -> f64 {
    1.0
}

/// Propeller coefficients for the speed-based motor law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Propeller {
    /// Thrust coefficient, N/(rad/s)².
    pub ct_n_per_rad2_s2: f64,
    /// Drag-torque coefficient, N·m/(rad/s)².
    pub cm_nm_per_rad2_s2: f64,
}

/// Drag law: linear `F = −cd∘v` or quadratic `F = −cd∘v∘|v|`, per body axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Drag {
    pub model: DragModel,
    pub cd: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DragModel {
    Linear,
    Quadratic,
}

/// Rotational drag law, `M = −ccm∘ω` or `M = −ccm∘ω∘|ω|`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RotationalDrag {
    pub model: DragModel,
    pub ccm: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Aero {
    pub body_drag: Drag,
    /// Aerodynamic centre below the CG (m, +z FRD): body drag then makes a moment.
    #[serde(default)]
    pub aero_center_below_cg_m: f64,
    pub rotational_drag: RotationalDrag,
}

/// Battery model of the frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum BatteryModel {
    /// SoC equivalent circuit: open-circuit voltage curve per cell, internal resistance,
    /// current from motor power. The default.
    EquivalentCircuit {
        cells: u8,
        capacity_mah: f64,
        /// Internal resistance of the pack, ohm.
        #[serde(default = "default_r_int")]
        internal_resistance_ohm: f64,
        /// State of charge at take-off, 0–1.
        #[serde(default = "default_soc")]
        initial_soc: f64,
        /// Constant avionics load, A.
        #[serde(default)]
        aux_current_a: f64,
    },
    /// RflySim's normalised curve: ideal 4.2 V/cell until a battery fault is injected, then
    /// the published discharge polynomial over the used fraction.
    RflysimNormalised {
        hover_minutes: f64,
        hover_throttle: f64,
        #[serde(default)]
        aux_current_norm: f64,
    },
}

fn default_r_int() -> f64 {
    0.02
}
fn default_soc() -> f64 {
    1.0
}

/// A vehicle frame, as loaded from `frames/NAME.yaml` or written inline in a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub layout: Layout,
    pub mass_kg: f64,
    /// Principal moments of inertia about body x, y, z (FRD), kg·m².
    pub inertia_kg_m2: [f64; 3],
    pub arm_length_m: f64,
    /// Rotor list; generated from `layout` and `arm_length_m` when omitted.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rotors: Vec<Rotor>,
    pub motor: MotorModel,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub propeller: Option<Propeller>,
    pub aero: Aero,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery: Option<BatteryModel>,
}

impl Frame {
    /// The rotors in motor order, generated from the layout when not listed.
    pub fn rotor_list(&self) -> Vec<Rotor> {
        if !self.rotors.is_empty() {
            return self.rotors.clone();
        }
        layout_rotors(self.layout)
    }

    /// Number of motors.
    pub fn motor_count(&self) -> usize {
        self.rotor_list().len()
    }
}

/// PX4 standard rotor tables (angle from +x towards +y, spin) for the built-in layouts.
pub fn layout_rotors(layout: Layout) -> Vec<Rotor> {
    use Spin::*;
    let table: &[(f64, Spin)] = match layout {
        Layout::QuadX => &[(45.0, Ccw), (225.0, Ccw), (315.0, Cw), (135.0, Cw)],
        Layout::QuadPlus => &[(90.0, Ccw), (270.0, Ccw), (0.0, Cw), (180.0, Cw)],
        Layout::HexaX => &[
            (90.0, Cw),
            (270.0, Ccw),
            (330.0, Cw),
            (150.0, Ccw),
            (30.0, Ccw),
            (210.0, Cw),
        ],
        // PX4 octa_x geometry: front-right, rear-left, mid-front-right, rear-right,
        // front-left, mid-rear-left, mid-front-left, mid-rear-right.
        Layout::OctaX => &[
            (22.5, Cw),
            (202.5, Cw),
            (67.5, Ccw),
            (157.5, Ccw),
            (337.5, Ccw),
            (247.5, Ccw),
            (292.5, Cw),
            (112.5, Cw),
        ],
        Layout::Custom => &[],
    };
    table
        .iter()
        .enumerate()
        .map(|(i, &(angle_deg, spin))| Rotor {
            id: (i + 1) as u8,
            angle_deg,
            spin,
            arm_m: None,
        })
        .collect()
}
