//! Fault kinds: what the simulator can do to the vehicle, with physical parameters in SI units.
//!
//! A kind is independent of any RflySim ID: catalogs (see [`super::catalog`]) map IDs and their
//! packed float parameters onto these kinds. Campaigns may also name a kind directly.
//! The table of kinds and their meaning is `shared/spec/faults.md`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A sensor of the simulated vehicle, as seen by the autopilot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    Accel,
    Gyro,
    Mag,
    Baro,
    Gps,
}

impl Sensor {
    pub const ALL: [Sensor; 5] = [
        Sensor::Accel,
        Sensor::Gyro,
        Sensor::Mag,
        Sensor::Baro,
        Sensor::Gps,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Sensor::Accel => "accel",
            Sensor::Gyro => "gyro",
            Sensor::Mag => "mag",
            Sensor::Baro => "baro",
            Sensor::Gps => "gps",
        }
    }
}

/// How a noise fault changes a three-axis sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum NoiseModel {
    /// RflySim's gain law: the nominal uniform noise amplitude is scaled by
    /// `(base + (1 - base)·gain) / base` (base 0.2 for IMU/mag, 0.3 for GPS); gain 0 = nominal.
    Gain { gain: f64 },
    /// Additive Gaussian noise per axis, on top of the nominal noise (the paper's RT001/RT003):
    /// `mean` in the sensor's unit, `variance` in the unit squared.
    Gaussian { mean: [f64; 3], variance: [f64; 3] },
}

/// How the barometer fault is parameterised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum BaroFault {
    /// RflySim 123547: adds `coefficient · ½ρV²` (Pa) to the static pressure.
    DynamicPressure { coefficient: f64 },
    /// Uniform altitude noise of this amplitude (m), instead of the nominal ±0.12 m.
    Noise { amplitude_m: f64 },
}

/// One fault kind with its physical parameters.
///
/// Motors and rotors are numbered from 1 in the frame's motor order (PX4 order for quad X).
/// Lists shorter than the frame's motor count leave the remaining motors nominal; a catalog
/// decoder that follows RflySim's "unlisted rotors are 0" rule writes the zeros explicitly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FaultKind {
    /// Scales each motor's command before the motor law (0 = dead, 1 = nominal).
    MotorEfficiency { efficiency: Vec<f64> },
    /// The motor ignores its command and runs at `command` (normalised 0–1).
    MotorStuck { motor: u8, command: f64 },
    /// Scales each rotor's speed (thrust ∝ factor²); optional vibration from blade imbalance.
    PropDamage {
        factor: Vec<f64>,
        #[serde(default)]
        vibration: bool,
    },
    /// Cell voltage 0: every motor stops.
    BatteryPowerOff,
    /// Every motor command multiplied by `ratio` (0–1).
    BatteryLowVoltage { ratio: f64 },
    /// Remaining capacity × `ratio` (0–1): hover time shrinks, then the battery discharges.
    BatteryLowCapacity { ratio: f64 },
    /// Linear discharge over `minutes` of hover.
    BatteryCustomHoverTime { minutes: f64 },
    /// A fraction of the mass is lost at once (clamped to 0.95); inertia kept.
    LoadDrop { fraction: f64 },
    /// A fraction of the mass moves by `offset_arm` arm lengths (body FRD): CG shift,
    /// parallel-axis inertia change and gravity moment.
    LoadShift { fraction: f64, offset_arm: [f64; 3] },
    /// `fraction` of the mass leaks away at `rate_per_s` (fraction of that mass per second).
    LoadLeak { fraction: f64, rate_per_s: f64 },
    /// Constant wind, NED, m/s (velocity of the air).
    WindConstant { wind_ned_mps: [f64; 3] },
    /// 1−cos gusts of random period and direction, peak speed in m/s, plus light turbulence.
    WindGust { peak_mps: f64, gusts_per_min: f64 },
    /// MIL-F-8785C Dryden turbulence, low altitude; `scale` multiplies the base intensity
    /// (RflySim's 3 m/s at 6 m).
    WindTurbulence { scale: f64 },
    /// Logarithmic wind shear: `w6_mps` at 6 m height, blowing towards `direction_deg`
    /// (from north, clockwise); `scale` multiplies it (RflySim's p1).
    WindShear {
        w6_mps: f64,
        direction_deg: f64,
        scale: f64,
    },
    /// Multiplicative noise on the air-relative velocity.
    AirspeedNoise { gain: f64 },
    /// Accelerometer noise (m/s²).
    AccelNoise {
        #[serde(flatten)]
        noise: NoiseModel,
    },
    /// Constant accelerometer offset, body FRD, m/s².
    AccelBias { bias_mps2: [f64; 3] },
    /// Gyroscope noise (rad/s).
    GyroNoise {
        #[serde(flatten)]
        noise: NoiseModel,
    },
    /// Constant gyroscope offset, body FRD, rad/s.
    GyroBias { bias_radps: [f64; 3] },
    /// Magnetometer noise gain.
    MagNoise { gain: f64 },
    /// Barometric altitude error.
    BaroNoise {
        #[serde(flatten)]
        fault: BaroFault,
    },
    /// GPS position noise gain.
    GpsNoise { gain: f64 },
    /// Satellite-search failure or loss of fix: the receiver reports this fix type
    /// (0/1 = no fix, 2 = 2D, 3 = 3D) and satellite count.
    GpsDegraded { fix_type: u8, satellites: u8 },
    /// The sensor delivers no data (for `duration_s`, or until cleared).
    SensorDropout {
        sensor: Sensor,
        #[serde(default)]
        duration_s: Option<f64>,
    },
    /// The sensor's output freezes at its value at onset.
    SensorStuck { sensor: Sensor },
    /// No commands from the upper controller (for `duration_s`, or until cleared).
    LinkLoss {
        #[serde(default)]
        duration_s: Option<f64>,
    },
}

/// The kinds by name, for listings, schema and error messages.
pub const KIND_NAMES: &[&str] = &[
    "motor_efficiency",
    "motor_stuck",
    "prop_damage",
    "battery_power_off",
    "battery_low_voltage",
    "battery_low_capacity",
    "battery_custom_hover_time",
    "load_drop",
    "load_shift",
    "load_leak",
    "wind_constant",
    "wind_gust",
    "wind_turbulence",
    "wind_shear",
    "airspeed_noise",
    "accel_noise",
    "accel_bias",
    "gyro_noise",
    "gyro_bias",
    "mag_noise",
    "baro_noise",
    "gps_noise",
    "gps_degraded",
    "sensor_dropout",
    "sensor_stuck",
    "link_loss",
];

impl FaultKind {
    /// The kind's snake_case name, as in campaigns and catalogs.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::MotorEfficiency { .. } => "motor_efficiency",
            FaultKind::MotorStuck { .. } => "motor_stuck",
            FaultKind::PropDamage { .. } => "prop_damage",
            FaultKind::BatteryPowerOff => "battery_power_off",
            FaultKind::BatteryLowVoltage { .. } => "battery_low_voltage",
            FaultKind::BatteryLowCapacity { .. } => "battery_low_capacity",
            FaultKind::BatteryCustomHoverTime { .. } => "battery_custom_hover_time",
            FaultKind::LoadDrop { .. } => "load_drop",
            FaultKind::LoadShift { .. } => "load_shift",
            FaultKind::LoadLeak { .. } => "load_leak",
            FaultKind::WindConstant { .. } => "wind_constant",
            FaultKind::WindGust { .. } => "wind_gust",
            FaultKind::WindTurbulence { .. } => "wind_turbulence",
            FaultKind::WindShear { .. } => "wind_shear",
            FaultKind::AirspeedNoise { .. } => "airspeed_noise",
            FaultKind::AccelNoise { .. } => "accel_noise",
            FaultKind::AccelBias { .. } => "accel_bias",
            FaultKind::GyroNoise { .. } => "gyro_noise",
            FaultKind::GyroBias { .. } => "gyro_bias",
            FaultKind::MagNoise { .. } => "mag_noise",
            FaultKind::BaroNoise { .. } => "baro_noise",
            FaultKind::GpsNoise { .. } => "gps_noise",
            FaultKind::GpsDegraded { .. } => "gps_degraded",
            FaultKind::SensorDropout { .. } => "sensor_dropout",
            FaultKind::SensorStuck { .. } => "sensor_stuck",
            FaultKind::LinkLoss { .. } => "link_loss",
        }
    }

    /// Default penalty factor k of the failure mode for P_crash (paper Eq. 5): 0.9 for loss of
    /// thrust (motor/power), 0.6 for sensor faults and disturbances (the paper's values).
    /// Catalogs and campaigns may override it.
    pub fn default_penalty_k(&self) -> f64 {
        match self {
            FaultKind::MotorEfficiency { .. }
            | FaultKind::MotorStuck { .. }
            | FaultKind::PropDamage { .. }
            | FaultKind::BatteryPowerOff
            | FaultKind::BatteryLowVoltage { .. } => 0.9,
            _ => 0.6,
        }
    }

    /// The kind's own random stream: with the case seed and the fault's slot it seeds the noise
    /// of this kind (gust timing, …), so it is part of every result's reproducibility. Each
    /// kind's number is fixed here once and never reused or renumbered: adding a kind takes the
    /// next free number and leaves every other kind's noise as it was. (The numbers are the
    /// kinds' positions in the list of 2026-12, when the id was still derived from that list.)
    pub fn stream_id(&self) -> u64 {
        match self {
            FaultKind::MotorEfficiency { .. } => 0,
            FaultKind::MotorStuck { .. } => 1,
            FaultKind::PropDamage { .. } => 2,
            FaultKind::BatteryPowerOff => 3,
            FaultKind::BatteryLowVoltage { .. } => 4,
            FaultKind::BatteryLowCapacity { .. } => 5,
            FaultKind::BatteryCustomHoverTime { .. } => 6,
            FaultKind::LoadDrop { .. } => 7,
            FaultKind::LoadShift { .. } => 8,
            FaultKind::LoadLeak { .. } => 9,
            FaultKind::WindConstant { .. } => 10,
            FaultKind::WindGust { .. } => 11,
            FaultKind::WindTurbulence { .. } => 12,
            FaultKind::WindShear { .. } => 13,
            FaultKind::AirspeedNoise { .. } => 14,
            FaultKind::AccelNoise { .. } => 15,
            FaultKind::AccelBias { .. } => 16,
            FaultKind::GyroNoise { .. } => 17,
            FaultKind::GyroBias { .. } => 18,
            FaultKind::MagNoise { .. } => 19,
            FaultKind::BaroNoise { .. } => 20,
            FaultKind::GpsNoise { .. } => 21,
            FaultKind::GpsDegraded { .. } => 22,
            FaultKind::SensorDropout { .. } => 23,
            FaultKind::SensorStuck { .. } => 24,
            FaultKind::LinkLoss { .. } => 25,
        }
    }

    /// How long the kind lasts by its own parameter (`duration_s` of a dropout or link loss),
    /// from its onset; `None` = until the fault is cleared. The simulator and the flight loop
    /// both end the fault from this one rule.
    pub fn own_duration_s(&self) -> Option<f64> {
        match self {
            FaultKind::SensorDropout {
                duration_s: Some(d),
                ..
            }
            | FaultKind::LinkLoss {
                duration_s: Some(d),
            } if d.is_finite() => Some(d.max(0.0)),
            _ => None,
        }
    }

    /// What is out of range in the kind's parameters, one message each (empty: all in
    /// range). The ranges are the kinds' definitions: factors and ratios are fractions of
    /// nominal (0–1); rates, speeds, gains, variances and durations are finite and not negative.
    pub fn range_problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut frac = |name: &str, v: f64| {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                out.push(format!(
                    "{name} = {v} is out of range: expected 0 to 1 (a fraction of nominal)"
                ));
            }
        };
        match self {
            FaultKind::MotorEfficiency { efficiency: l }
            | FaultKind::PropDamage { factor: l, .. } => {
                let name = if matches!(self, FaultKind::MotorEfficiency { .. }) {
                    "efficiency"
                } else {
                    "factor"
                };
                for (i, v) in l.iter().enumerate() {
                    frac(&format!("{name}[{i}] (motor {})", i + 1), *v);
                }
            }
            FaultKind::MotorStuck { command, .. } => frac("command", *command),
            FaultKind::BatteryLowVoltage { ratio } | FaultKind::BatteryLowCapacity { ratio } => {
                frac("ratio", *ratio)
            }
            FaultKind::LoadDrop { fraction }
            | FaultKind::LoadShift { fraction, .. }
            | FaultKind::LoadLeak { fraction, .. } => frac("fraction", *fraction),
            _ => {}
        }
        let mut nonneg = |name: &str, v: f64| {
            if !(v.is_finite() && v >= 0.0) {
                out.push(format!(
                    "{name} = {v} is out of range: expected a finite number, zero or more"
                ));
            }
        };
        match self {
            FaultKind::MotorStuck { motor, .. } if *motor == 0 => {
                out.push("motor = 0 is out of range: motors are numbered from 1".into())
            }
            FaultKind::BatteryCustomHoverTime { minutes } => nonneg("minutes", *minutes),
            FaultKind::LoadLeak { rate_per_s, .. } => nonneg("rate_per_s", *rate_per_s),
            FaultKind::WindGust {
                peak_mps,
                gusts_per_min,
            } => {
                nonneg("peak_mps", *peak_mps);
                nonneg("gusts_per_min", *gusts_per_min);
            }
            FaultKind::WindTurbulence { scale } => nonneg("scale", *scale),
            FaultKind::WindShear { w6_mps, scale, .. } => {
                nonneg("w6_mps", *w6_mps);
                nonneg("scale", *scale);
            }
            FaultKind::AirspeedNoise { gain }
            | FaultKind::MagNoise { gain }
            | FaultKind::GpsNoise { gain } => nonneg("gain", *gain),
            FaultKind::AccelNoise { noise } | FaultKind::GyroNoise { noise } => match noise {
                NoiseModel::Gain { gain } => nonneg("gain", *gain),
                NoiseModel::Gaussian { variance, .. } => {
                    for (i, v) in variance.iter().enumerate() {
                        nonneg(&format!("variance[{i}]"), *v);
                    }
                }
            },
            FaultKind::BaroNoise {
                fault: BaroFault::Noise { amplitude_m },
            } => nonneg("amplitude_m", *amplitude_m),
            FaultKind::GpsDegraded { fix_type, .. } if *fix_type > 3 => out.push(format!(
                "fix_type = {fix_type} is out of range: expected 0 to 3 (0/1 no fix, 2 2D, 3 3D)"
            )),
            FaultKind::SensorDropout {
                duration_s: Some(d),
                ..
            }
            | FaultKind::LinkLoss {
                duration_s: Some(d),
            } => nonneg("duration_s", *d),
            _ => {}
        }
        out.dedup();
        out
    }

    /// Whether the flight checks this kind's effect (an `EffectCheck` in the case's
    /// `effect_checks`, see `sim::effects`). A link loss withholds the mission's commands
    /// rather than acting on the vehicle: it has no check, and what it did shows in the
    /// mission's completion (`mission_completed`) instead.
    pub fn effect_checked(&self) -> bool {
        !matches!(self, FaultKind::LinkLoss { .. })
    }

    /// The sensor this kind acts on, if it is a sensor fault.
    pub fn sensor(&self) -> Option<Sensor> {
        match self {
            FaultKind::AccelNoise { .. } | FaultKind::AccelBias { .. } => Some(Sensor::Accel),
            FaultKind::GyroNoise { .. } | FaultKind::GyroBias { .. } => Some(Sensor::Gyro),
            FaultKind::MagNoise { .. } => Some(Sensor::Mag),
            FaultKind::BaroNoise { .. } => Some(Sensor::Baro),
            FaultKind::GpsNoise { .. } | FaultKind::GpsDegraded { .. } => Some(Sensor::Gps),
            FaultKind::SensorDropout { sensor, .. } | FaultKind::SensorStuck { sensor } => {
                Some(*sensor)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_name_is_listed() {
        let samples = [
            FaultKind::MotorEfficiency {
                efficiency: vec![0.0],
            },
            FaultKind::BatteryPowerOff,
            FaultKind::AccelNoise {
                noise: NoiseModel::Gain { gain: 5.0 },
            },
            FaultKind::LinkLoss { duration_s: None },
        ];
        for k in samples {
            assert!(KIND_NAMES.contains(&k.name()));
        }
        assert_eq!(KIND_NAMES.len(), 26);
    }

    #[test]
    fn kinds_round_trip_through_json_with_their_names() {
        let k = FaultKind::WindConstant {
            wind_ned_mps: [3.0, 4.0, 5.0],
        };
        let j = serde_json::to_string(&k).unwrap();
        assert_eq!(
            j,
            r#"{"kind":"wind_constant","wind_ned_mps":[3.0,4.0,5.0]}"#
        );
        let back: FaultKind = serde_json::from_str(&j).unwrap();
        assert_eq!(back, k);
    }

    /// One value of every kind (parameters arbitrary).
    fn sample_of_every_kind() -> Vec<FaultKind> {
        let g = NoiseModel::Gain { gain: 1.0 };
        vec![
            FaultKind::MotorEfficiency {
                efficiency: vec![0.5],
            },
            FaultKind::MotorStuck {
                motor: 1,
                command: 0.3,
            },
            FaultKind::PropDamage {
                factor: vec![0.9],
                vibration: false,
            },
            FaultKind::BatteryPowerOff,
            FaultKind::BatteryLowVoltage { ratio: 0.5 },
            FaultKind::BatteryLowCapacity { ratio: 0.5 },
            FaultKind::BatteryCustomHoverTime { minutes: 3.0 },
            FaultKind::LoadDrop { fraction: 0.1 },
            FaultKind::LoadShift {
                fraction: 0.1,
                offset_arm: [0.1, 0.0, 0.0],
            },
            FaultKind::LoadLeak {
                fraction: 0.1,
                rate_per_s: 0.1,
            },
            FaultKind::WindConstant {
                wind_ned_mps: [1.0, 0.0, 0.0],
            },
            FaultKind::WindGust {
                peak_mps: 5.0,
                gusts_per_min: 2.0,
            },
            FaultKind::WindTurbulence { scale: 1.0 },
            FaultKind::WindShear {
                w6_mps: 3.0,
                direction_deg: 90.0,
                scale: 1.0,
            },
            FaultKind::AirspeedNoise { gain: 1.0 },
            FaultKind::AccelNoise { noise: g.clone() },
            FaultKind::AccelBias {
                bias_mps2: [0.1, 0.0, 0.0],
            },
            FaultKind::GyroNoise { noise: g },
            FaultKind::GyroBias {
                bias_radps: [0.01, 0.0, 0.0],
            },
            FaultKind::MagNoise { gain: 1.0 },
            FaultKind::BaroNoise {
                fault: BaroFault::Noise { amplitude_m: 1.0 },
            },
            FaultKind::GpsNoise { gain: 1.0 },
            FaultKind::GpsDegraded {
                fix_type: 1,
                satellites: 3,
            },
            FaultKind::SensorDropout {
                sensor: Sensor::Mag,
                duration_s: None,
            },
            FaultKind::SensorStuck {
                sensor: Sensor::Baro,
            },
            FaultKind::LinkLoss { duration_s: None },
        ]
    }

    #[test]
    fn parameters_out_of_their_range_are_named() {
        let p = FaultKind::MotorEfficiency {
            efficiency: vec![1.0, 1.5],
        }
        .range_problems();
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].contains("efficiency[1] (motor 2) = 1.5"), "{p:?}");
        assert!(
            FaultKind::WindGust {
                peak_mps: -1.0,
                gusts_per_min: 3.0
            }
            .range_problems()[0]
                .contains("peak_mps = -1")
        );
        for k in sample_of_every_kind() {
            assert!(
                k.range_problems().is_empty(),
                "{k:?}: {:?}",
                k.range_problems()
            );
        }
    }

    #[test]
    fn stream_ids_are_fixed_per_kind_and_distinct() {
        // Pinned: changing a number reseeds that kind's noise in every stored result.
        let pinned: [(&str, u64); 26] = [
            ("motor_efficiency", 0),
            ("motor_stuck", 1),
            ("prop_damage", 2),
            ("battery_power_off", 3),
            ("battery_low_voltage", 4),
            ("battery_low_capacity", 5),
            ("battery_custom_hover_time", 6),
            ("load_drop", 7),
            ("load_shift", 8),
            ("load_leak", 9),
            ("wind_constant", 10),
            ("wind_gust", 11),
            ("wind_turbulence", 12),
            ("wind_shear", 13),
            ("airspeed_noise", 14),
            ("accel_noise", 15),
            ("accel_bias", 16),
            ("gyro_noise", 17),
            ("gyro_bias", 18),
            ("mag_noise", 19),
            ("baro_noise", 20),
            ("gps_noise", 21),
            ("gps_degraded", 22),
            ("sensor_dropout", 23),
            ("sensor_stuck", 24),
            ("link_loss", 25),
        ];
        let mut seen = std::collections::BTreeSet::new();
        for k in sample_of_every_kind() {
            let id = k.stream_id();
            assert!(seen.insert(id), "{} shares stream id {id}", k.name());
            let want = pinned.iter().find(|(n, _)| *n == k.name()).map(|(_, i)| *i);
            assert_eq!(Some(id), want, "stream id of {}", k.name());
        }
        assert_eq!(seen.len(), KIND_NAMES.len(), "a sample of every kind");
    }

    #[test]
    fn a_kind_lasts_its_own_duration_only_when_it_has_one() {
        let d = FaultKind::SensorDropout {
            sensor: Sensor::Gps,
            duration_s: Some(2.5),
        };
        assert_eq!(d.own_duration_s(), Some(2.5));
        let l = FaultKind::LinkLoss {
            duration_s: Some(-1.0),
        };
        assert_eq!(l.own_duration_s(), Some(0.0));
        assert_eq!(
            FaultKind::LinkLoss { duration_s: None }.own_duration_s(),
            None
        );
        assert_eq!(FaultKind::BatteryPowerOff.own_duration_s(), None);
    }
}
