//! Every documented campaign option acts (issue 14 item 1): one row per option of
//! campaigns/README.md. Each row flies a tiny campaign twice through the real binary — a base
//! and the same file with only that option changed — and shows that the result it claims to
//! change did change. Options this table does not fly are listed at the end of the file with
//! the test that shows their effect.

use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

/// One hover with a weak motor injected at 2 s, then a landing.
const BASE: &str = "name: opts
id: opts
defaults: {max_time_s: 20}
faults:
  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}}
sequences:
  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait: {s: 3}}, land]
cases:
  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s}
gates: {no_fall: true}
";
const D: &str = "defaults: {max_time_s: 20}";
const F: &str = "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}}";
const S: &str = "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait: {s: 3}}, land]";
const C: &str = "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s}";
const G: &str = "gates: {no_fall: true}";
/// Motor 2 dead: the vehicle falls.
const FALL: &str = "  w: {kind: motor_efficiency, with: {efficiency: [1, 0, 1, 1]}}";
const STRICT: &str = "gates: {}\nassessment: {fall: {rule: strict}}";
const SEEDS2: &str =
    "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s, seeds: 2}";
const MATRIX: &str = "matrix:\n  frames: [rflysim-quadx-default]\n  faults: [w]\n  sequences: [s]";
const SEARCH: &str = "search:\n  - {name: m, frame: rflysim-quadx-default, fault: w, parameter: \"efficiency[1]\", range: [0.0, 1.0], criterion: no_fall, tolerance: 0.2, sequence: s}";
const TOWN: &str = "population: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]";
const INLINE_FRAME: &str = "frames:\n  - {name: light, layout: quad_x, mass_kg: 1.515, inertia_kg_m2: [0.0211, 0.0219, 0.0366], arm_length_m: 0.225, motor: {model: affine_speed_first_order, cr_rad_s: 842.1, wb_rad_s: 22.83, time_constant_s: 0.0214, min_throttle: 0.05, max_throttle: 0.95}, propeller: {ct_n_per_rad2_s2: 1.681e-5, cm_nm_per_rad2_s2: 2.783e-7}, aero: {body_drag: {model: quadratic, cd: [0.055, 0.055, 0.055]}, aero_center_below_cg_m: 0.12, rotational_drag: {model: quadratic, ccm: [0.0035, 0.0039, 0.0034]}}, battery: {model: rflysim_normalised, hover_minutes: 18, hover_throttle: 0.609, aux_current_norm: 0.5}}\ngates:";
/// A hover without a landing, for the hover criterion of searches.
const HOVER_ONLY: &str =
    "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait: {s: 5}}]";
const REQ: &str = "requirements: [{id: REQ-1, text: shall keep its score}]";
const REQ_CASE: &str =
    "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s, traces: [REQ-1]}";

/// The sequence with a `goto` after the injection.
const GOTO: &str = "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {goto: {ned_m: [0, 0, -2]}}, {wait: {s: 3}}, land]";
/// The sequence with a `velocity` step after the injection.
const VELOCITY: &str = "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {velocity: {ned_mps: [0, 0, 0]}}, {wait: {s: 3}}, land]";
/// The sequence injecting when a condition holds (the condition [`WU`], time-out 8 s).
const WAIT_UNTIL: &str = "  s: [arm, {takeoff: {alt_m: 2}}, {wait_until: {condition: {altitude_above: {alt_m: 1.0}}, timeout_s: 8}}, inject, {wait: {s: 3}}, land]";
const WU: &str = "{altitude_above: {alt_m: 1.0}}";

/// What a row reads from the run.
enum Read {
    /// A JSON pointer into results.json (absent = null).
    Json(&'static str),
    /// The variant's output file contains this text and the base's does not.
    Contains(&'static str, &'static str),
    /// Rows of `rflysat fly --case C1 --trace` (trace_hz).
    TraceRows,
}

struct Row {
    option: &'static str,
    /// Edits (old, new) applied to BASE for both flights.
    setup: &'static [(&'static str, &'static str)],
    /// The one edit of the variant.
    change: (&'static str, &'static str),
    read: Read,
}

const fn row(
    option: &'static str,
    setup: &'static [(&'static str, &'static str)],
    change: (&'static str, &'static str),
    read: Read,
) -> Row {
    Row {
        option,
        setup,
        change,
        read,
    }
}

use Read::*;

const ROWS: &[Row] = &[
    // defaults
    row(
        "defaults.catalog",
        &[(F, "  w: {id: 123542, params: [1]}")],
        (D, "defaults: {max_time_s: 20, catalog: rflysim-2022-code}"),
        Json("/cases/0/faults/0/effects/0/kind"),
    ),
    row(
        "defaults.catalog (a file path)",
        &[(F, "  w: {id: 123542, params: [1]}")],
        (
            D,
            concat!(
                "defaults: {max_time_s: 20, catalog: \"",
                env!("CARGO_MANIFEST_DIR"),
                "/fault-catalog/rflysim-2022-code.yaml\"}"
            ),
        ),
        Json("/cases/0/faults/0/effects/0/kind"),
    ),
    row(
        "defaults.seed",
        &[],
        (D, "defaults: {max_time_s: 20, seed: 2}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.max_time_s",
        &[],
        (D, "defaults: {max_time_s: 6}"),
        Json("/cases/0/end_time_s"),
    ),
    row(
        "defaults.rates.physics_hz",
        &[],
        (D, "defaults: {max_time_s: 20, rates: {physics_hz: 800}}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.rates.rate_loop_hz",
        &[],
        (D, "defaults: {max_time_s: 20, rates: {rate_loop_hz: 250}}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.rates.attitude_loop_hz",
        &[],
        (
            D,
            "defaults: {max_time_s: 20, rates: {attitude_loop_hz: 100}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.rates.position_loop_hz",
        &[],
        (
            D,
            "defaults: {max_time_s: 20, rates: {position_loop_hz: 20}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.rates.trace_hz",
        &[],
        (D, "defaults: {max_time_s: 20, rates: {trace_hz: 20}}"),
        TraceRows,
    ),
    row(
        "defaults.site.lat_deg",
        &[],
        (D, "defaults: {max_time_s: 20, site: {lat_deg: 0}}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.site.lon_deg",
        &[],
        (D, "defaults: {max_time_s: 20, site: {lon_deg: 0}}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.site.alt_m",
        &[],
        (D, "defaults: {max_time_s: 20, site: {alt_m: 3000}}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.site.gravity_mps2",
        &[],
        (D, "defaults: {max_time_s: 20, site: {gravity_mps2: 9.5}}"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "defaults.params (built-in autopilot, SIL)",
        &[],
        (
            D,
            "defaults: {max_time_s: 20, params: {MC_ROLLRATE_P: 0.3}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "cases.params (built-in autopilot, SIL)",
        &[],
        ("sequence: s}", "sequence: s, params: {MPC_TILTMAX_AIR: 5}}"),
        Json("/cases/0/indicator_scores"),
    ),
    // frames
    row(
        "frames (inline frame map)",
        &[
            ("gates:", INLINE_FRAME),
            ("frame: rflysim-quadx-default", "frame: light"),
        ],
        ("mass_kg: 1.515", "mass_kg: 1.3"),
        Json("/cases/0/indicator_scores"),
    ),
    // faults
    row(
        "faults.id/params",
        &[(F, "  w: {id: 123450, params: [1, 0.7]}")],
        (
            "  w: {id: 123450, params: [1, 0.7]}",
            "  w: {id: 123450, params: [1, 0.5]}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "faults.kind/with",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.6, 1, 1]}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "faults.onset",
        &[
            (S, "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 5}}, land]"),
            (
                F,
                "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, onset: {at_s: 3}}",
            ),
        ],
        ("onset: {at_s: 3}", "onset: {at_s: 4}"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "faults.duration_s",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, duration_s: 1}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "faults.clear",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, clear: {at_s: 3}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "faults.penalty_k",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, penalty_k: 0.3}",
        ),
        Json("/cases/0/p_crash"),
    ),
    row(
        "faults.fmea.occurrence",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, fmea: {occurrence: 5}}",
        ),
        Json("/cases/0/fmea/rpn"),
    ),
    row(
        "faults.fmea.detection",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, fmea: {detection: 2}}",
        ),
        Json("/cases/0/fmea/rpn"),
    ),
    row(
        "faults.fmea.mtbf_h",
        &[(
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]",
        )],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, fmea: {mtbf_h: 1500}}",
        ),
        Json("/cases/0/elos_passed"),
    ),
    row(
        "faults.fmea.component",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, fmea: {component: Rotor}}",
        ),
        Json("/cases/0/fmea/component"),
    ),
    row(
        "faults.fmea.failure_mode",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, fmea: {failure_mode: worn}}",
        ),
        Json("/cases/0/fmea/failure_mode"),
    ),
    row(
        "faults.name",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, name: Weak motor}",
        ),
        Json("/cases/0/faults/0/name"),
    ),
    row(
        "faults.traces",
        &[(
            G,
            "gates: {no_fall: true}\nhazards: [{id: HAZ-9, text: hits a person}]",
        )],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, traces: [HAZ-9]}",
        ),
        Contains(
            "certification.md",
            "| hazard | HAZ-9 | hits a person | C1 |",
        ),
    ),
    // sequences: the step list itself
    row(
        "sequences (steps)",
        &[],
        (
            S,
            "  s: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 2}}, inject, {wait: {s: 3}}, land]",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "sequences (legacy string)",
        &[(
            S,
            "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait: {s: 3}}, land]\n  l: \"2,1;1,1,2;2,3,0,0,-3;1,1,3\"",
        )],
        (
            C,
            "cases:\n  - {id: C1, frame: rflysim-quadx-default, sequence: l}",
        ),
        Json("/cases/0/end_time_s"),
    ),
    row(
        "sequences: goto",
        &[(S, GOTO)],
        ("ned_m: [0, 0, -2]", "ned_m: [3, 1, -4]"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "sequences: velocity",
        &[(S, VELOCITY)],
        ("ned_mps: [0, 0, 0]", "ned_mps: [1, 0, 0]"),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "sequences: wait",
        &[],
        ("{wait: {s: 3}}", "{wait: {s: 4}}"),
        Json("/cases/0/end_time_s"),
    ),
    row(
        "sequences: land",
        &[],
        (", land]", "]"),
        Json("/cases/0/end_time_s"),
    ),
    row(
        "sequences: clear (and faults.clear: step)",
        &[
            (
                F,
                "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, clear: step}",
            ),
            (
                "inject, {wait: {s: 3}}",
                "inject, {wait: {s: 1}}, {clear: {fault: w}}, {wait: {s: 2}}",
            ),
        ],
        (
            "{wait: {s: 1}}, {clear: {fault: w}}, {wait: {s: 2}}",
            "{wait: {s: 2}}, {clear: {fault: w}}, {wait: {s: 1}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "sequences: wait_until altitude_above",
        &[(S, WAIT_UNTIL)],
        (WU, "{altitude_above: {alt_m: 1.5}}"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "sequences: wait_until altitude_below",
        &[(S, WAIT_UNTIL)],
        (WU, "{altitude_below: {alt_m: 0.5}}"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "sequences: wait_until at_setpoint",
        &[(S, WAIT_UNTIL)],
        (WU, "{at_setpoint: {tolerance_m: 0.05}}"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "sequences: wait_until speed_below",
        &[(S, WAIT_UNTIL)],
        (WU, "{speed_below: {speed_mps: 0.05}}"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "sequences: wait_until time_at_least",
        &[(S, WAIT_UNTIL)],
        (WU, "{time_at_least: {t_s: 4}}"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "sequences: wait_until landed",
        &[(S, WAIT_UNTIL)],
        (WU, "landed"),
        Json("/cases/0/injection_time_s"),
    ),
    row(
        "sequences: wait_until timeout_s",
        &[(S, WAIT_UNTIL), (WU, "{altitude_above: {alt_m: 50}}")],
        ("timeout_s: 8", "timeout_s: 6"),
        Json("/cases/0/injection_time_s"),
    ),
    // explicit cases
    row(
        "cases.sequence",
        &[(
            S,
            "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait: {s: 3}}, land]\n  s2: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 2}}, inject, {wait: {s: 4}}, land]",
        )],
        ("sequence: s}", "sequence: s2}"),
        Json("/cases/0/end_time_s"),
    ),
    row(
        "cases.frame",
        &[],
        (
            C,
            "cases:\n  - {id: C1, frame: feisi-fs-x200, faults: [w], sequence: s}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "cases.seed",
        &[],
        (
            C,
            "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s, seed: 5}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "cases.seeds",
        &[],
        (
            C,
            "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s, seeds: 3}",
        ),
        Json("/campaign/cases_in_campaign"),
    ),
    row(
        "cases.max_time_s",
        &[],
        (
            C,
            "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w], sequence: s, max_time_s: 6}",
        ),
        Json("/cases/0/end_time_s"),
    ),
    row(
        "cases.faults",
        &[],
        (
            C,
            "cases:\n  - {id: C1, frame: rflysim-quadx-default, faults: [w, v], sequence: s}",
        ),
        Json("/cases/0/faults"),
    ),
    row(
        "cases.traces",
        &[(
            G,
            "gates: {no_fall: true}\nrequirements: [{id: REQ-1, text: shall keep its score}]",
        )],
        (C, REQ_CASE),
        Contains(
            "certification.md",
            "| requirement | REQ-1 | shall keep its score | C1 |",
        ),
    ),
    // matrix
    row(
        "matrix.frames",
        &[(C, MATRIX)],
        (
            "  frames: [rflysim-quadx-default]",
            "  frames: [rflysim-quadx-default, feisi-fs-x200]",
        ),
        Json("/campaign/cases_in_campaign"),
    ),
    row(
        "matrix.faults",
        &[(C, MATRIX)],
        ("  faults: [w]", "  faults: [w, v]"),
        Json("/campaign/cases_in_campaign"),
    ),
    row(
        "matrix.sequences",
        &[
            (C, MATRIX),
            (
                S,
                "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait: {s: 3}}, land]\n  s2: [arm, {takeoff: {alt_m: 3}}, inject, {wait: {s: 2}}]",
            ),
        ],
        ("  sequences: [s]", "  sequences: [s, s2]"),
        Json("/campaign/cases_in_campaign"),
    ),
    row(
        "matrix.seeds",
        &[(C, MATRIX)],
        (
            "  sequences: [s]",
            "  sequences: [s]\n  seeds: {count: 2, start: 4}",
        ),
        Json("/cases/1/seed"),
    ),
    row(
        "matrix.traces",
        &[
            (C, MATRIX),
            (
                G,
                "gates: {no_fall: true}\nrequirements: [{id: REQ-1, text: shall keep its score}]",
            ),
        ],
        ("  sequences: [s]", "  sequences: [s]\n  traces: [REQ-1]"),
        Contains(
            "certification.md",
            "| requirement | REQ-1 | shall keep its score | rflysim-quadx-default-w-s-s1 |",
        ),
    ),
    // safety analysis
    row(
        "population",
        &[],
        (
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]",
        ),
        Json("/cases/0/mtbf_required_h"),
    ),
    row(
        "population (people_per_m2)",
        &[(
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_m2: 0.001}]",
        )],
        ("people_per_m2: 0.001", "people_per_m2: 0.002"),
        Json("/cases/0/mtbf_required_h"),
    ),
    row(
        "frames (the matrix's frames when it names none)",
        &[
            (C, "matrix:\n  faults: [w]\n  sequences: [s]"),
            (G, "gates: {no_fall: true}\nframes: [rflysim-quadx-default]"),
        ],
        (
            "frames: [rflysim-quadx-default]",
            "frames: [rflysim-quadx-default, feisi-fs-x200]",
        ),
        Json("/campaign/cases_in_campaign"),
    ),
    row(
        "mitigations",
        &[(
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]",
        )],
        (
            "population: [{name: town, people_per_km2: 1000}]",
            "population: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]",
        ),
        Json("/cases/0/mtbf_required_h"),
    ),
    row(
        "elos.exposed_area_m2",
        &[(
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]",
        )],
        (
            TOWN,
            "population: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]\nelos: {exposed_area_m2: 2}",
        ),
        Json("/cases/0/mtbf_required_h"),
    ),
    row(
        "elos.penetration",
        &[(
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]",
        )],
        (
            TOWN,
            "population: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]\nelos: {penetration: 0.5}",
        ),
        Json("/cases/0/mtbf_required_h"),
    ),
    row(
        "elos.target_fatality_rate_per_h",
        &[(
            G,
            "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]",
        )],
        (
            TOWN,
            "population: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]\nelos: {target_fatality_rate_per_h: 1e-5}",
        ),
        Json("/cases/0/mtbf_required_h"),
    ),
    // assessment
    row(
        "assessment.indicators",
        &[],
        (
            G,
            "gates: {no_fall: true}\nassessment: {indicators: [{quantity: ang, axis: 0}]}",
        ),
        Json("/cases/0/safety_score"),
    ),
    row(
        "assessment.indicators.quantity",
        &[(
            G,
            "gates: {no_fall: true}\nassessment: {indicators: [{quantity: ang, axis: 0}]}",
        )],
        ("{quantity: ang, axis: 0}", "{quantity: vel, axis: 0}"),
        Json("/cases/0/safety_score"),
    ),
    row(
        "assessment.indicators.axis",
        &[(
            G,
            "gates: {no_fall: true}\nassessment: {indicators: [{quantity: ang, axis: 0}]}",
        )],
        ("{quantity: ang, axis: 0}", "{quantity: ang, axis: 1}"),
        Json("/cases/0/safety_score"),
    ),
    row(
        "assessment.indicators.weight",
        &[(
            G,
            "gates: {no_fall: true}\nassessment: {indicators: [{quantity: vel, axis: 0, weight: 0.5}, {quantity: vel, axis: 1, weight: 0.5}]}",
        )],
        (
            "axis: 0, weight: 0.5}, {quantity: vel, axis: 1, weight: 0.5}",
            "axis: 0, weight: 0.2}, {quantity: vel, axis: 1, weight: 0.8}",
        ),
        Json("/cases/0/safety_score"),
    ),
    row(
        "assessment.indicators.target",
        &[(
            G,
            "gates: {no_fall: true}\nassessment: {indicators: [{quantity: vel, axis: 0}]}",
        )],
        (
            "{quantity: vel, axis: 0}",
            "{quantity: vel, axis: 0, target: 0.3}",
        ),
        Json("/cases/0/safety_score"),
    ),
    row(
        "assessment.indicators.reference",
        &[
            (
                G,
                "gates: {no_fall: true}\nassessment: {indicators: [{quantity: vel, axis: 0}]}",
            ),
            (
                S,
                "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {velocity: {ned_mps: [1, 0, 0]}}, {wait: {s: 3}}, land]",
            ),
        ],
        (
            "{quantity: vel, axis: 0}",
            "{quantity: vel, axis: 0, reference: mission}",
        ),
        Json("/cases/0/safety_score"),
    ),
    row(
        "assessment.eta",
        &[],
        (G, "gates: {no_fall: true}\nassessment: {eta: 2}"),
        Json("/cases/0/p_crash"),
    ),
    row(
        "assessment.fall.rule",
        &[
            (F, FALL),
            (G, STRICT),
            (
                S,
                "  s: [arm, {takeoff: {alt_m: 10}}, {wait_until: {condition: {altitude_above: {alt_m: 9}}, timeout_s: 15}}, inject, {wait: {s: 1.2}}]",
            ),
        ],
        ("{rule: strict}", "{rule: fall_at_end}"),
        Json("/cases/0/is_fall"),
    ),
    row(
        "assessment.fall.max_alt_m",
        &[(F, FALL), (G, STRICT)],
        ("{rule: strict}", "{rule: strict, max_alt_m: 0.3}"),
        Json("/cases/0/fall_time_s"),
    ),
    row(
        "assessment.fall.min_descent_mps",
        &[(F, FALL), (G, STRICT)],
        // Motor 2 dead: the vehicle drops at more than the default 3.5 m/s within a second,
        // so only a stricter descent speed moves the fall time.
        ("{rule: strict}", "{rule: strict, min_descent_mps: 6.0}"),
        Json("/cases/0/fall_time_s"),
    ),
    // gates: each changes the verdict of a case that breaks it, alone
    row(
        "gates.min_safety_score",
        &[],
        (G, "gates: {no_fall: true, min_safety_score: 0.9}"),
        Json("/cases/0/verdict"),
    ),
    row(
        "gates.max_p_crash",
        &[],
        (G, "gates: {no_fall: true, max_p_crash: 0.5}"),
        Json("/cases/0/verdict"),
    ),
    row(
        "gates.forbidden_levels",
        &[],
        (
            G,
            "gates: {no_fall: true, forbidden_levels: [slight, serious, dangerous]}",
        ),
        Json("/cases/0/verdict"),
    ),
    row(
        "gates.no_fall",
        &[(F, FALL), (G, "gates: {min_safety_score: 0.01}")],
        (
            "gates: {min_safety_score: 0.01}",
            "gates: {min_safety_score: 0.01, no_fall: true}",
        ),
        Json("/cases/0/gate_failures"),
    ),
    row(
        "gates.mtbf_required_le_claimed",
        &[
            (
                F,
                "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, fmea: {mtbf_h: 1}}",
            ),
            (
                G,
                "gates: {no_fall: true}\npopulation: [{name: town, people_per_km2: 1000}]\nmitigations: [0.5]",
            ),
        ],
        (
            "gates: {no_fall: true}",
            "gates: {no_fall: true, mtbf_required_le_claimed: true}",
        ),
        Json("/cases/0/verdict"),
    ),
    row(
        "gates.no_action_priority_h",
        &[(F, FALL), (G, "gates: {min_safety_score: 0.01}")],
        (
            "gates: {min_safety_score: 0.01}",
            "gates: {min_safety_score: 0.01, no_action_priority_h: true}",
        ),
        Json("/cases/0/gate_failures"),
    ),
    row(
        "gates.require_fault_effective",
        &[(
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 1, 1, 1]}}",
        )],
        (G, "gates: {no_fall: true, require_fault_effective: true}"),
        Json("/cases/0/verdict"),
    ),
    row(
        "gates.mission_completed",
        &[(
            S,
            "  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}, inject, {wait_until: {condition: {altitude_above: {alt_m: 50}}, timeout_s: 2}}]",
        )],
        (G, "gates: {no_fall: true, mission_completed: true}"),
        Json("/cases/0/verdict"),
    ),
    row(
        "gates.max_crash_rate_upper",
        &[(C, SEEDS2)],
        (G, "gates: {no_fall: true, max_crash_rate_upper: 0.5}"),
        Json("/monte_carlo/0/gate_passed"),
    ),
    // Monte Carlo
    row(
        "monte_carlo.min_seeds",
        &[(C, SEEDS2)],
        (G, "gates: {no_fall: true}\nmonte_carlo: {min_seeds: 3}"),
        Json("/monte_carlo/0/family"),
    ),
    row(
        "monte_carlo.histogram_bins",
        &[(C, SEEDS2)],
        (
            G,
            "gates: {no_fall: true}\nmonte_carlo: {histogram_bins: 3}",
        ),
        Json("/monte_carlo/0/safety_score/histogram/counts"),
    ),
    // requirements and hazards
    row(
        "requirements.gates",
        &[
            (C, REQ_CASE),
            (
                G,
                "gates: {no_fall: true, min_safety_score: 0.9}\nrequirements: [{id: REQ-1, text: shall keep its score}]",
            ),
        ],
        (
            REQ,
            "requirements: [{id: REQ-1, text: shall keep its score, gates: [no_fall]}]",
        ),
        Contains("certification.md", "| no_fall | 1 | **holds** |"),
    ),
    row(
        "requirements.hazards",
        &[
            (C, REQ_CASE),
            (
                G,
                "gates: {no_fall: true}\nhazards: [{id: HAZ-1, text: hits a person}]\nrequirements: [{id: REQ-1, text: shall keep its score}]",
            ),
        ],
        (
            REQ,
            "requirements: [{id: REQ-1, text: shall keep its score, hazards: [HAZ-1]}]",
        ),
        Contains("certification.md", "| HAZ-1 (hits a person) |"),
    ),
    row(
        "requirements.hazards (the hazard is tested through the requirement)",
        &[
            (C, REQ_CASE),
            (
                G,
                "gates: {no_fall: true}\nhazards: [{id: HAZ-1, text: hits a person}]\nrequirements: [{id: REQ-1, text: shall keep its score}]",
            ),
        ],
        (
            REQ,
            "requirements: [{id: REQ-1, text: shall keep its score, hazards: [HAZ-1]}]",
        ),
        Contains(
            "certification.md",
            "| hazard | HAZ-1 | hits a person | C1 |",
        ),
    ),
    row(
        "description",
        &[],
        ("id: opts", "id: opts\ndescription: a tiny campaign"),
        Json("/campaign/description"),
    ),
    // search
    row(
        "search.range",
        &[(C, SEARCH)],
        ("range: [0.0, 1.0]", "range: [0.4, 1.0]"),
        Json("/searches/0/log"),
    ),
    row(
        "search.tolerance",
        &[(C, SEARCH)],
        ("tolerance: 0.2", "tolerance: 0.1"),
        Json("/searches/0/flights"),
    ),
    row(
        "search.criterion",
        &[(C, SEARCH)],
        ("criterion: no_fall", "criterion: {score_ge: 0.7}"),
        Json("/searches/0/threshold"),
    ),
    row(
        "search.criterion (verdict_pass)",
        &[
            (C, SEARCH),
            (G, "gates: {no_fall: true, min_safety_score: 0.8}"),
        ],
        ("criterion: no_fall", "criterion: verdict_pass"),
        Json("/searches/0/threshold"),
    ),
    row(
        "search.frames",
        &[(C, SEARCH)],
        (
            "frame: rflysim-quadx-default,",
            "frames: [rflysim-quadx-default, feisi-fs-x200],",
        ),
        Json("/searches/1/frame"),
    ),
    row(
        "faults.clear ({after_s})",
        &[],
        (
            F,
            "  w: {kind: motor_efficiency, with: {efficiency: [1, 0.7, 1, 1]}, clear: {after_s: 1}}",
        ),
        Json("/cases/0/indicator_scores"),
    ),
    row(
        "search.max_flights",
        &[(C, SEARCH)],
        ("tolerance: 0.2", "tolerance: 0.2, max_flights: 3"),
        Json("/searches/0/status"),
    ),
    row(
        "search.seed",
        // From 0.6 up the vehicle survives (just above the no-fall limit, 0.546), so the
        // sensor noise of the seed moves the first probe's score.
        &[(C, SEARCH), ("range: [0.0, 1.0]", "range: [0.6, 1.0]")],
        ("tolerance: 0.2", "tolerance: 0.2, seed: 3"),
        Json("/searches/0/log/0/safety_score"),
    ),
    row(
        "search.frame",
        &[(C, SEARCH)],
        ("frame: rflysim-quadx-default", "frame: feisi-fs-x200"),
        Json("/searches/0/log/0/safety_score"),
    ),
    row(
        "search.parameter",
        &[(C, SEARCH)],
        ("\"efficiency[1]\"", "\"efficiency[0]\""),
        Json("/searches/0/log"),
    ),
    row(
        "search.hover.max_hold_error_m",
        &[
            (C, SEARCH),
            (S, HOVER_ONLY),
            (
                "criterion: no_fall",
                "criterion: hover, hover: {settle_s: 1}",
            ),
        ],
        (
            "hover: {settle_s: 1}",
            "hover: {settle_s: 1, max_hold_error_m: 0.01}",
        ),
        Json("/searches/0/threshold"),
    ),
    row(
        "search.hover.settle_s",
        &[
            (C, SEARCH),
            (S, HOVER_ONLY),
            (
                "criterion: no_fall",
                "criterion: hover, hover: {settle_s: 1}",
            ),
        ],
        ("hover: {settle_s: 1}", "hover: {settle_s: 3}"),
        Json("/searches/0/log"),
    ),
    row(
        "search.hover.max_yaw_rate_radps",
        &[
            (C, SEARCH),
            (S, HOVER_ONLY),
            (
                "criterion: no_fall",
                "criterion: hover, hover: {settle_s: 1}",
            ),
        ],
        (
            "hover: {settle_s: 1}",
            "hover: {settle_s: 1, max_yaw_rate_radps: 0.001}",
        ),
        Json("/searches/0/threshold"),
    ),
    row(
        "search.hover.max_heading_error_deg",
        &[
            (C, SEARCH),
            (S, HOVER_ONLY),
            (
                "criterion: no_fall",
                "criterion: hover, hover: {settle_s: 1}",
            ),
        ],
        (
            "hover: {settle_s: 1}",
            "hover: {settle_s: 1, max_heading_error_deg: 0.01}",
        ),
        Json("/searches/0/threshold"),
    ),
];

/// A second fault some rows add to a case or the matrix.
const EXTRA_FAULT: &str = "  v: {kind: wind_constant, with: {wind_ned_mps: [2, 0, 0]}}";

fn campaign(setup: &[(&str, &str)], change: Option<(&str, &str)>, what: &str) -> String {
    let mut text = BASE.replace(F, &format!("{F}\n{EXTRA_FAULT}"));
    for (old, new) in setup.iter().chain(change.iter()) {
        assert!(text.contains(old), "{what}: `{old}` not in\n{text}");
        text = text.replacen(old, new, 1);
    }
    text
}

/// Fly a campaign; the results.json and the output directory.
fn fly(text: &str, dir: &Path, what: &str) -> Value {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("c.yaml"), text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["run", "c.yaml", "--out", "out", "-q"])
        .current_dir(dir)
        .output()
        .expect("rflysat runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{what}: run exited {:?}\n{stderr}\n{text}",
        out.status.code()
    );
    let results = std::fs::read_to_string(dir.join("out/results.json"))
        .unwrap_or_else(|e| panic!("{what}: no results.json ({e})\n{stderr}"));
    results_value(&results)
}

/// results.json as the library reads it, in serde's plain layout (every case with its own
/// `faults`, not the file's shared `fault_sets`), so pointers name a case's fields directly.
fn results_value(text: &str) -> Value {
    let r: rflysat::results::Results = serde_json::from_str(text).unwrap();
    serde_json::to_value(&r).unwrap()
}

fn trace_rows(text: &str, dir: &Path) -> usize {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("c.yaml"), text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["fly", "c.yaml", "--case", "C1", "--trace", "t.csv"])
        .current_dir(dir)
        .output()
        .expect("rflysat runs");
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read_to_string(dir.join("t.csv"))
        .unwrap()
        .lines()
        .count()
}

#[test]
fn every_documented_campaign_option_changes_a_result() {
    let tmp = tempfile::tempdir().unwrap();
    let mut base_runs: HashMap<String, std::path::PathBuf> = HashMap::new();
    let mut inert = Vec::new();
    for (i, r) in ROWS.iter().enumerate() {
        let base = campaign(r.setup, None, r.option);
        let variant = campaign(r.setup, Some(r.change), r.option);
        let (a, b) = match r.read {
            TraceRows => (
                Value::from(trace_rows(&base, &tmp.path().join(format!("{i}-base")))),
                Value::from(trace_rows(&variant, &tmp.path().join(format!("{i}-var")))),
            ),
            Json(ptr) | Contains(_, ptr) => {
                let bdir = base_runs
                    .entry(base.clone())
                    .or_insert_with(|| tmp.path().join(format!("{i}-base")))
                    .clone();
                let rb = if bdir.join("out/results.json").exists() {
                    results_value(&std::fs::read_to_string(bdir.join("out/results.json")).unwrap())
                } else {
                    fly(&base, &bdir, r.option)
                };
                let vdir = tmp.path().join(format!("{i}-var"));
                let rv = fly(&variant, &vdir, r.option);
                match r.read {
                    Json(_) => (
                        rb.pointer(ptr).cloned().unwrap_or(Value::Null),
                        rv.pointer(ptr).cloned().unwrap_or(Value::Null),
                    ),
                    Contains(file, needle) => {
                        let has = |d: &Path| {
                            std::fs::read_to_string(d.join("out").join(file))
                                .unwrap()
                                .contains(needle)
                        };
                        (Value::from(has(&bdir)), Value::from(has(&vdir)))
                    }
                    TraceRows => unreachable!(),
                }
            }
        };
        if a == b || (matches!(r.read, Contains(..)) && b != true) {
            inert.push(format!("{}: base {a} = variant {b}", r.option));
        }
    }
    assert!(
        inert.is_empty(),
        "documented options without effect:\n{}",
        inert.join("\n")
    );
}

// Options not flown here, and the tests that show their effect:
// - defaults.mode / cases.mode, cases.rig, cases.params, rigs.* (HIL): tests/hil (hil_run.rs,
//   hil_emulate.rs, hil_sim.rs) and tests/px4_sitl.rs fly them on rigs.
// - credibility, cases.real_log: tests/logs/logs_credibility.rs.
// - name, id: tests/report (report titles, file names); requirements/hazards `text`:
//   certification.md tables (tests/report/certification_provenance.rs).
// - search.name, search.fault, search.sequence: structural (which search, which fault is
//   bisected); tests/core/search_bisection.rs.
// - Values that restate a default change nothing by design: `onset: step`, `clear: never`,
//   `mitigations: [0]`, `mode: sil`, a bare `inject` against the same named injections (the
//   same hash), an ID in decimal or hex. `disarm` in the air is refused by the autopilot (as by
//   PX4; a `command_rejected` event) and after `land` the vehicle is already disarmed.
