//! Effect checks: did an injected fault visibly act on the vehicle or its sensors?
//!
//! Each fault entry carries a [`Monitor`] that starts with the pre-fault values and
//! accumulates evidence while the fault is active (per step for physical effects, per sample
//! for sensor effects; fixed-size, no allocation). [`super::Simulator::effect_checks`] turns
//! them into [`EffectCheck`]s with the number that decided.

use super::Simulator;
use super::faults::FaultEntry;
use super::motor::RotorOut;
use super::sensors::{
    ACCEL_NOISE_MPS2, BARO_NOISE_M, GPS_FIX, GPS_POS_NOISE_M, GPS_SATS, GYRO_NOISE_RADPS,
    MAG_NOISE_GAUSS, SampleErrors, sensor_index,
};
use crate::fault::{EffectCheck, FaultKind, Sensor};
use crate::signals::MAX_MOTORS;
use nalgebra::Vector3;

/// Running mean and variance of a three-axis error.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats3 {
    n: u64,
    sum: Vector3<f64>,
    sumsq: Vector3<f64>,
}

impl Stats3 {
    fn add(&mut self, x: &Vector3<f64>) {
        self.n += 1;
        self.sum += x;
        self.sumsq += x.component_mul(x);
    }
    fn mean(&self) -> Vector3<f64> {
        if self.n == 0 {
            Vector3::zeros()
        } else {
            self.sum / self.n as f64
        }
    }
    /// √(Σ per-axis variance): the standard deviation of the error vector.
    fn std_norm(&self) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        let n = self.n as f64;
        let m = self.mean();
        let var = self.sumsq / n - m.component_mul(&m);
        (var.map(|v| v.max(0.0)).sum() * n / (n - 1.0)).sqrt()
    }
    fn rms_norm(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.sumsq.sum() / self.n as f64).sqrt()
        }
    }
}

/// Nominal error standard deviation (norm over axes) of a sensor: uniform ±A has std A/√3.
fn nominal_std(sensor: Sensor) -> f64 {
    let a: [f64; 3] = match sensor {
        Sensor::Accel => ACCEL_NOISE_MPS2,
        Sensor::Gyro => [GYRO_NOISE_RADPS; 3],
        Sensor::Mag => [MAG_NOISE_GAUSS; 3],
        Sensor::Baro => [BARO_NOISE_M, 0.0, 0.0],
        Sensor::Gps => GPS_POS_NOISE_M,
    };
    (a.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt()
}

fn unit(sensor: Sensor) -> &'static str {
    match sensor {
        Sensor::Accel => "m/s²",
        Sensor::Gyro => "rad/s",
        Sensor::Mag => "G",
        Sensor::Baro | Sensor::Gps => "m",
    }
}

/// Evidence gathered for one fault entry.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Monitor {
    /// Motor faults: thrust deviation of the faulted motors from what the unfaulted law gives
    /// for the same command, in units of the per-rotor hover thrust.
    Motor {
        faulted: [bool; MAX_MOTORS],
        hover_thrust_n: f64,
        max_dev: f64,
        pre_speed: [f64; MAX_MOTORS],
        last_speed: [f64; MAX_MOTORS],
    },
    Battery {
        pre_v: f64,
        pre_soc: f64,
        min_v: f64,
        min_soc: f64,
    },
    Mass {
        pre_kg: f64,
        max_change_kg: f64,
    },
    Shift {
        offset_m: f64,
    },
    Wind {
        max_mps: f64,
    },
    Airspeed {
        sumsq: f64,
        n: u64,
    },
    Noise {
        sensor: Sensor,
        stats: Stats3,
    },
    Bias {
        sensor: Sensor,
        expected: Vector3<f64>,
        stats: Stats3,
    },
    GpsReport {
        samples: u64,
        changed: u64,
        last: (u8, u8),
    },
    Dropout {
        sensor: Sensor,
        dropped: u64,
    },
    Stuck {
        sensor: Sensor,
        frozen: u64,
    },
    /// No vehicle-side effect (link loss).
    Executor,
}

impl Monitor {
    /// A monitor with the pre-fault values of `sim`.
    pub(super) fn start(kind: &FaultKind, sim: &Simulator) -> Monitor {
        let n = sim.motors.count;
        let truth_speed = |sim: &Simulator| {
            let mut out = [RotorOut::default(); MAX_MOTORS];
            sim.motors.outputs(&sim.agg.prop_factor, &mut out);
            out.map(|o| o.speed_radps)
        };
        let motor = |faulted: [bool; MAX_MOTORS]| {
            let g = sim.env.gravity_mps2(-sim.body.pos_ned_m.z);
            let speed = truth_speed(sim);
            Monitor::Motor {
                faulted,
                hover_thrust_n: sim.mass0_kg * g / n as f64,
                max_dev: 0.0,
                pre_speed: speed,
                last_speed: speed,
            }
        };
        let mask = |v: &Vec<f64>| {
            let mut m = [false; MAX_MOTORS];
            for (i, x) in v.iter().enumerate().take(n) {
                m[i] = (x - 1.0).abs() > 1e-9;
            }
            m
        };
        match kind {
            FaultKind::MotorEfficiency { efficiency } => motor(mask(efficiency)),
            FaultKind::PropDamage { factor, .. } => motor(mask(factor)),
            FaultKind::MotorStuck { motor: m, .. } => {
                let mut f = [false; MAX_MOTORS];
                let i = usize::from(*m);
                if (1..=n).contains(&i) {
                    f[i - 1] = true;
                }
                motor(f)
            }
            FaultKind::BatteryPowerOff
            | FaultKind::BatteryLowVoltage { .. }
            | FaultKind::BatteryLowCapacity { .. }
            | FaultKind::BatteryCustomHoverTime { .. } => {
                let (v, s) = (sim.battery.pack_v(), sim.battery.soc());
                Monitor::Battery {
                    pre_v: v,
                    pre_soc: s,
                    min_v: v,
                    min_soc: s,
                }
            }
            FaultKind::LoadDrop { .. } | FaultKind::LoadLeak { .. } => Monitor::Mass {
                pre_kg: sim.mass.mass_kg,
                max_change_kg: 0.0,
            },
            FaultKind::LoadShift {
                fraction,
                offset_arm,
            } => {
                let d = Vector3::from(*offset_arm) * sim.arm_m;
                let m = (d * fraction.clamp(0.0, 1.0)).norm();
                Monitor::Shift {
                    offset_m: if m.is_finite() { m } else { 0.0 },
                }
            }
            FaultKind::WindConstant { .. }
            | FaultKind::WindGust { .. }
            | FaultKind::WindTurbulence { .. }
            | FaultKind::WindShear { .. } => Monitor::Wind { max_mps: 0.0 },
            FaultKind::AirspeedNoise { .. } => Monitor::Airspeed { sumsq: 0.0, n: 0 },
            FaultKind::AccelNoise { .. } => Monitor::Noise {
                sensor: Sensor::Accel,
                stats: Stats3::default(),
            },
            FaultKind::GyroNoise { .. } => Monitor::Noise {
                sensor: Sensor::Gyro,
                stats: Stats3::default(),
            },
            FaultKind::MagNoise { .. } => Monitor::Noise {
                sensor: Sensor::Mag,
                stats: Stats3::default(),
            },
            FaultKind::BaroNoise { .. } => Monitor::Noise {
                sensor: Sensor::Baro,
                stats: Stats3::default(),
            },
            FaultKind::GpsNoise { .. } => Monitor::Noise {
                sensor: Sensor::Gps,
                stats: Stats3::default(),
            },
            FaultKind::AccelBias { bias_mps2 } => Monitor::Bias {
                sensor: Sensor::Accel,
                expected: Vector3::from(*bias_mps2),
                stats: Stats3::default(),
            },
            FaultKind::GyroBias { bias_radps } => Monitor::Bias {
                sensor: Sensor::Gyro,
                expected: Vector3::from(*bias_radps),
                stats: Stats3::default(),
            },
            FaultKind::GpsDegraded { .. } => Monitor::GpsReport {
                samples: 0,
                changed: 0,
                last: (GPS_FIX, GPS_SATS),
            },
            FaultKind::SensorDropout { sensor, .. } => Monitor::Dropout {
                sensor: *sensor,
                dropped: 0,
            },
            FaultKind::SensorStuck { sensor } => Monitor::Stuck {
                sensor: *sensor,
                frozen: 0,
            },
            FaultKind::LinkLoss { .. } => Monitor::Executor,
        }
    }
}

impl Simulator {
    /// Per-step evidence for the active physical faults.
    pub(super) fn monitor_step(&mut self, out: &[RotorOut; MAX_MOTORS]) {
        if self.faults.is_empty() {
            return;
        }
        let n = self.motors.count;
        let factor = self.battery.command_factor();
        // Battery, mass and airspeed terms are taken only by the monitors that read them.
        let mass = self.mass.mass_kg;
        for e in self.faults.iter_mut().filter(|e| e.active) {
            match &mut e.monitor {
                Monitor::Motor {
                    faulted,
                    hover_thrust_n,
                    max_dev,
                    last_speed,
                    ..
                } => {
                    // The speeds are evidence from the step where the fault acted most (the
                    // largest thrust deviation), not from the end of the flight (a vehicle
                    // disarmed on the ground shows every motor at 0).
                    let mut step_dev = 0.0f64;
                    for i in 0..n {
                        if !faulted[i] {
                            continue;
                        }
                        let expect = self.motors.steady_thrust_n(self.commanded[i] * factor);
                        let f = self.agg.prop_factor[i];
                        let actual = self.motors.steady_thrust_n(self.applied[i]) * f * f;
                        step_dev = step_dev.max((expect - actual).abs() / hover_thrust_n.max(1e-9));
                    }
                    if step_dev > *max_dev {
                        *max_dev = step_dev;
                        for i in 0..n {
                            last_speed[i] = out[i].speed_radps;
                        }
                    }
                }
                Monitor::Battery { min_v, min_soc, .. } => {
                    *min_v = min_v.min(self.battery.pack_v());
                    *min_soc = min_soc.min(self.battery.soc());
                }
                Monitor::Mass {
                    pre_kg,
                    max_change_kg,
                } => *max_change_kg = max_change_kg.max((mass - *pre_kg).abs()),
                Monitor::Wind { max_mps } => *max_mps = max_mps.max(e.wind_now.norm()),
                Monitor::Airspeed { sumsq, n } => {
                    let airspeed = (self.body.vel_ned_mps - self.inputs.wind_ned_mps).norm();
                    let air_err = (self.airspeed_factor - 1.0) * airspeed;
                    *sumsq += air_err * air_err;
                    *n += 1;
                }
                _ => {}
            }
        }
    }

    /// Per-sample evidence for the active sensor faults.
    pub(super) fn monitor_sensors(&mut self, err: &SampleErrors) {
        if self.faults.is_empty() {
            return;
        }
        let pick = |s: Sensor| -> Option<Vector3<f64>> {
            match s {
                Sensor::Accel => err.accel,
                Sensor::Gyro => err.gyro,
                Sensor::Mag => err.mag,
                Sensor::Baro => err.baro_alt_m.map(|h| Vector3::new(h, 0.0, 0.0)),
                Sensor::Gps => err.gps_pos_m,
            }
        };
        for e in self.faults.iter_mut().filter(|e| e.active) {
            match &mut e.monitor {
                Monitor::Noise { sensor, stats } | Monitor::Bias { sensor, stats, .. } => {
                    if let Some(x) = pick(*sensor) {
                        stats.add(&x);
                    }
                }
                Monitor::GpsReport {
                    samples,
                    changed,
                    last,
                } => {
                    if let Some(r) = err.gps_report {
                        *samples += 1;
                        *last = r;
                        if r != (GPS_FIX, GPS_SATS) {
                            *changed += 1;
                        }
                    }
                }
                Monitor::Dropout { sensor, dropped } if err.dropped[sensor_index(*sensor)] => {
                    *dropped += 1;
                }
                Monitor::Stuck { sensor, frozen } if err.frozen[sensor_index(*sensor)] => {
                    *frozen += 1;
                }
                _ => {}
            }
        }
    }
}

/// Least noise-std ratio (either way) that counts as a visible change, and least samples.
const NOISE_RATIO: f64 = 1.2;
const MIN_SAMPLES: u64 = 20;
const MIN_GPS_SAMPLES: u64 = 3;

impl FaultEntry {
    /// The effect check of this entry (`None` for link loss, which the executor checks).
    pub(super) fn check(&self, sim: &Simulator) -> Option<EffectCheck> {
        let window = match self.end_s {
            Some(t) => format!("{:.3}–{:.3} s", self.onset_s, t),
            None => format!("{:.3} s on", self.onset_s),
        };
        let (effective, metric, evidence) = match &self.monitor {
            Monitor::Executor => return None,
            Monitor::Motor {
                faulted,
                max_dev,
                pre_speed,
                last_speed,
                ..
            } => {
                let n = sim.motors.count;
                let ids: Vec<usize> = (0..n).filter(|&i| faulted[i]).collect();
                if ids.is_empty() {
                    (
                        false,
                        0.0,
                        "no motor of the frame is changed by this fault".to_string(),
                    )
                } else {
                    let others: Vec<f64> = (0..n)
                        .filter(|&i| !faulted[i])
                        .map(|i| last_speed[i])
                        .collect();
                    let others_mean = if others.is_empty() {
                        f64::NAN
                    } else {
                        others.iter().sum::<f64>() / others.len() as f64
                    };
                    let detail: Vec<String> = ids
                        .iter()
                        .map(|&i| {
                            format!(
                                "motor {}: {:.1} rad/s at the largest deviation (pre-fault {:.1})",
                                i + 1,
                                last_speed[i],
                                pre_speed[i]
                            )
                        })
                        .collect();
                    let others_txt = if others.is_empty() {
                        String::new()
                    } else {
                        format!(", others mean {others_mean:.1} rad/s then")
                    };
                    (
                        *max_dev > 0.02,
                        *max_dev,
                        format!(
                            "max thrust deviation from the unfaulted law {:.1} % of hover thrust ({window}); {}{others_txt}",
                            max_dev * 100.0,
                            detail.join(", ")
                        ),
                    )
                }
            }
            Monitor::Battery {
                pre_v,
                pre_soc,
                min_v,
                min_soc,
            } => {
                let dv = if *pre_v > 0.0 {
                    (pre_v - min_v) / pre_v
                } else {
                    0.0
                };
                let ds = pre_soc - min_soc;
                let m = dv.max(ds);
                (
                    m > 0.005,
                    m,
                    format!(
                        "pack voltage {pre_v:.2} → min {min_v:.2} V ({:.1} % drop), state of charge {pre_soc:.3} → min {min_soc:.3} ({window})",
                        dv * 100.0
                    ),
                )
            }
            Monitor::Mass {
                pre_kg,
                max_change_kg,
            } => (
                *max_change_kg > 1e-6,
                *max_change_kg,
                format!("mass {pre_kg:.3} kg changed by up to {max_change_kg:.3} kg ({window})"),
            ),
            Monitor::Shift { offset_m } => (
                *offset_m > 1e-4,
                *offset_m,
                format!(
                    "centre of mass moved {:.1} mm ({window})",
                    offset_m * 1000.0
                ),
            ),
            Monitor::Wind { max_mps } => (
                *max_mps > 0.05,
                *max_mps,
                format!("wind at the vehicle from this fault up to {max_mps:.2} m/s ({window})"),
            ),
            Monitor::Airspeed { sumsq, n } => {
                let rms = if *n > 0 {
                    (sumsq / *n as f64).sqrt()
                } else {
                    0.0
                };
                (
                    rms > 0.05,
                    rms,
                    format!(
                        "air-relative velocity perturbed by {rms:.3} m/s rms over {n} steps ({window})"
                    ),
                )
            }
            Monitor::Noise { sensor, stats } => {
                let nominal = nominal_std(*sensor);
                let (std, label) = if *sensor == Sensor::Baro {
                    // Baro faults may shift the mean (dynamic pressure): use the rms.
                    (stats.rms_norm(), "rms")
                } else {
                    (stats.std_norm(), "std")
                };
                let ratio = std / nominal;
                let need = if *sensor == Sensor::Gps {
                    MIN_GPS_SAMPLES
                } else {
                    MIN_SAMPLES
                };
                (
                    stats.n >= need && !(1.0 / NOISE_RATIO..NOISE_RATIO).contains(&ratio),
                    ratio,
                    format!(
                        "{} error {label} {std:.4} {} vs nominal {nominal:.4} (×{ratio:.2}) over {} samples ({window})",
                        sensor.name(),
                        unit(*sensor),
                        stats.n
                    ),
                )
            }
            Monitor::Bias {
                sensor,
                expected,
                stats,
            } => {
                let mean = stats.mean();
                let along = if expected.norm() > 0.0 {
                    mean.dot(expected) / expected.norm()
                } else {
                    0.0
                };
                (
                    stats.n >= MIN_SAMPLES
                        && expected.norm() > 0.0
                        && along >= 0.5 * expected.norm(),
                    along,
                    format!(
                        "{} mean error {along:.4} {} along the bias of {:.4} over {} samples ({window})",
                        sensor.name(),
                        unit(*sensor),
                        expected.norm(),
                        stats.n
                    ),
                )
            }
            Monitor::GpsReport {
                samples,
                changed,
                last,
            } => (
                *changed > 0,
                *changed as f64,
                format!(
                    "{changed} of {samples} GPS samples reported fix {} / {} satellites instead of {GPS_FIX} / {GPS_SATS} ({window})",
                    last.0, last.1
                ),
            ),
            Monitor::Dropout { sensor, dropped } => (
                *dropped > 0,
                *dropped as f64,
                format!("{dropped} {} samples dropped ({window})", sensor.name()),
            ),
            Monitor::Stuck { sensor, frozen } => (
                *frozen >= 2,
                *frozen as f64,
                format!(
                    "{frozen} frozen {} samples delivered ({window})",
                    sensor.name()
                ),
            ),
        };
        Some(EffectCheck {
            slot: self.slot,
            kind: self.kind.name().to_string(),
            effective,
            metric,
            evidence,
        })
    }
}
