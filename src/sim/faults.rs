//! Fault bookkeeping: injecting and clearing kinds per slot, and the aggregate the step loop
//! reads (computed on every inject/clear/expiry, never per step).

use super::Simulator;
use super::battery::Drain;
use super::effects::Monitor;
use super::rng::Rng;
use super::sensors::{SensorFaults, gain_scale, sensor_index};
use super::wind::{Dryden, Gusts, WindSource};
use crate::basics::math;
use crate::fault::{BaroFault, FaultKind, NoiseModel, Sensor};
use crate::signals::MAX_MOTORS;
use nalgebra::{Matrix3, Vector3};

/// RflySim's base turbulence intensity: 3 m/s at 6 m (W20 of the Dryden model).
const TURBULENCE_BASE_W20_MPS: f64 = 3.0;
/// Largest share of the mass a load drop may remove.
const MAX_DROP: f64 = 0.95;

/// One injected fault kind and what it has done so far.
#[derive(Debug, Clone)]
pub(super) struct FaultEntry {
    pub slot: usize,
    pub kind: FaultKind,
    pub active: bool,
    pub onset_s: f64,
    /// When it was cleared or expired.
    pub end_s: Option<f64>,
    /// Auto-clear time (dropout/link loss with a duration).
    pub expires_s: Option<f64>,
    pub wind: Option<(WindSource, Rng)>,
    /// This fault's wind contribution in the last step, NED.
    pub wind_now: Vector3<f64>,
    /// Mass this fault has leaked so far, kg.
    pub leaked_kg: f64,
    pub monitor: Monitor,
}

/// What the active faults do, combined.
#[derive(Debug, Clone)]
pub(super) struct Aggregate {
    pub efficiency: [f64; MAX_MOTORS],
    pub stuck: [Option<f64>; MAX_MOTORS],
    pub prop_factor: [f64; MAX_MOTORS],
    pub vibration: [bool; MAX_MOTORS],
    pub airspeed_gain: f64,
    pub drop_fraction: f64,
    /// Any leak active (mass changes every step).
    pub leaking: bool,
    pub any_wind: bool,
}

impl Default for Aggregate {
    fn default() -> Self {
        Aggregate {
            efficiency: [1.0; MAX_MOTORS],
            stuck: [None; MAX_MOTORS],
            prop_factor: [1.0; MAX_MOTORS],
            vibration: [false; MAX_MOTORS],
            airspeed_gain: 0.0,
            drop_fraction: 0.0,
            leaking: false,
            any_wind: false,
        }
    }
}

/// A ratio clamped to 0–1; a non-finite one counts as 1 (nominal).
fn clamp01(x: f64) -> f64 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// A fraction clamped to 0–1; a non-finite one counts as 0 (nothing happens).
fn fraction01(x: f64) -> f64 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

fn fin(x: f64, default: f64) -> f64 {
    if x.is_finite() { x } else { default }
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(fin(a[0], 0.0), fin(a[1], 0.0), fin(a[2], 0.0))
}

impl Simulator {
    fn now_s(&self) -> f64 {
        self.time_us as f64 * 1e-6
    }

    pub(super) fn inject_fault(&mut self, slot: usize, kind: &FaultKind) {
        let now = self.now_s();
        // Re-injecting the same kind in the same slot replaces it.
        let name = kind.name();
        let mut replaced = false;
        for e in self.faults.iter_mut() {
            if e.slot == slot && e.active && e.kind.name() == name {
                e.active = false;
                e.end_s = Some(now);
                replaced = true;
            }
        }
        if replaced {
            self.recompute();
        }
        let mut rng = Rng::new(self.seed, 1000 + slot as u64 * 64 + kind.stream_id());
        let wind = match kind {
            FaultKind::WindConstant { wind_ned_mps } => {
                Some(WindSource::Constant(v3(wind_ned_mps)))
            }
            FaultKind::WindGust {
                peak_mps,
                gusts_per_min,
            } => Some(WindSource::Gust(Box::new(Gusts::new(
                fin(*peak_mps, 0.0),
                fin(*gusts_per_min, 1.0),
                now,
                &mut rng,
            )))),
            FaultKind::WindTurbulence { scale } => Some(WindSource::Turbulence(Box::new(
                Dryden::new(TURBULENCE_BASE_W20_MPS * fin(*scale, 0.0)),
            ))),
            FaultKind::WindShear {
                w6_mps,
                direction_deg,
                scale,
            } => {
                let d = fin(*direction_deg, 0.0).to_radians();
                Some(WindSource::Shear {
                    w6_mps: fin(*w6_mps, 0.0) * fin(*scale, 1.0),
                    dir: Vector3::new(math::cos(d), math::sin(d), 0.0),
                })
            }
            _ => None,
        };
        let expires_s = kind.own_duration_s().map(|d| now + d);
        match kind {
            FaultKind::BatteryLowCapacity { ratio } => {
                self.battery.start_low_capacity(clamp01(*ratio))
            }
            FaultKind::BatteryCustomHoverTime { minutes } => {
                self.battery.start_linear_drain(fin(*minutes, 1.0))
            }
            FaultKind::SensorStuck { sensor } => self.sensors.freeze(*sensor),
            _ => {}
        }
        let monitor = Monitor::start(kind, self);
        self.faults.push(FaultEntry {
            slot,
            kind: kind.clone(),
            active: true,
            onset_s: now,
            end_s: None,
            expires_s,
            wind: wind.map(|w| (w, rng)),
            wind_now: Vector3::zeros(),
            leaked_kg: 0.0,
            monitor,
        });
        self.recompute();
    }

    pub(super) fn clear_slot(&mut self, slot: usize) {
        let now = self.now_s();
        let mut changed = false;
        for e in self.faults.iter_mut() {
            if e.slot == slot && e.active {
                e.active = false;
                e.end_s = Some(now);
                changed = true;
            }
        }
        if changed {
            self.recompute();
        }
    }

    /// Expiries and leaks; called at the start of every step.
    pub(super) fn update_faults(&mut self, t_s: f64) {
        if self.faults.is_empty() {
            return;
        }
        let mut changed = false;
        for e in self.faults.iter_mut() {
            if e.active && e.expires_s.is_some_and(|x| t_s >= x) {
                e.active = false;
                e.end_s = Some(t_s);
                changed = true;
            }
        }
        if changed {
            self.recompute();
        }
        if self.agg.leaking {
            let m0 = self.mass0_kg;
            for e in self.faults.iter_mut() {
                if let (
                    true,
                    FaultKind::LoadLeak {
                        fraction,
                        rate_per_s,
                    },
                ) = (e.active, &e.kind)
                {
                    let f = fraction01(*fraction);
                    let rate = fin(*rate_per_s, 0.0).max(0.0);
                    e.leaked_kg = (f * m0 * rate * (t_s - e.onset_s)).min(f * m0);
                }
            }
            self.update_mass();
        }
    }

    /// The wind at the vehicle this step: the sum of the active wind faults.
    pub(super) fn advance_winds(
        &mut self,
        t_s: f64,
        alt_m: f64,
        airspeed_mps: f64,
    ) -> Vector3<f64> {
        if !self.agg.any_wind {
            return Vector3::zeros();
        }
        let dt = self.dt_s;
        let mut total = Vector3::zeros();
        for e in self.faults.iter_mut() {
            if !e.active {
                continue;
            }
            if let Some((src, rng)) = e.wind.as_mut() {
                let w = src.advance(t_s, dt, alt_m.max(0.0), airspeed_mps, rng);
                e.wind_now = w;
                total += w;
            }
        }
        total
    }

    fn update_mass(&mut self) {
        let leaked: f64 = self
            .faults
            .iter()
            .filter(|e| e.active)
            .map(|e| e.leaked_kg)
            .sum();
        let m = self.mass0_kg * (1.0 - self.agg.drop_fraction) - leaked;
        self.mass.mass_kg = m.max(0.05 * self.mass0_kg);
    }

    /// Rebuilds the aggregate, the battery flags, the sensor faults and the mass properties
    /// from the active entries.
    pub(super) fn recompute(&mut self) {
        let mut a = Aggregate::default();
        let mut sf = SensorFaults::default();
        let mut power_off = false;
        let mut voltage_ratio = 1.0;
        let mut draining = false;
        let mut keep_drop = 1.0;
        let mut cg = Vector3::zeros();
        let mut shift_inertia = Matrix3::zeros();
        let mut stuck = [false; 5];
        let n = self.motors.count;
        for e in self.faults.iter().filter(|e| e.active) {
            match &e.kind {
                FaultKind::MotorEfficiency { efficiency } => {
                    for (i, x) in efficiency.iter().enumerate().take(n) {
                        a.efficiency[i] *= fin(*x, 1.0).max(0.0);
                    }
                }
                FaultKind::MotorStuck { motor, command } => {
                    let i = usize::from(*motor);
                    if (1..=n).contains(&i) {
                        a.stuck[i - 1] = Some(fraction01(*command));
                    }
                }
                FaultKind::PropDamage { factor, vibration } => {
                    for (i, x) in factor.iter().enumerate().take(n) {
                        a.prop_factor[i] *= fin(*x, 1.0).max(0.0);
                        a.vibration[i] |= *vibration;
                    }
                }
                FaultKind::BatteryPowerOff => power_off = true,
                FaultKind::BatteryLowVoltage { ratio } => voltage_ratio *= clamp01(*ratio),
                FaultKind::BatteryLowCapacity { .. } | FaultKind::BatteryCustomHoverTime { .. } => {
                    draining = true
                }
                FaultKind::LoadDrop { fraction } => {
                    keep_drop *= 1.0 - fin(*fraction, 0.0).clamp(0.0, MAX_DROP)
                }
                FaultKind::LoadShift {
                    fraction,
                    offset_arm,
                } => {
                    let f = fraction01(*fraction);
                    let d = v3(offset_arm) * self.arm_m;
                    cg += d * f;
                    // A point mass f·m moved by d: inertia about the new CG grows by
                    // m·f·(1 − f)·(|d|²I − d·dᵀ) (parallel axes, two-body reduced mass).
                    let m = self.mass0_kg;
                    shift_inertia += (Matrix3::identity() * d.norm_squared() - d * d.transpose())
                        * (m * f * (1.0 - f));
                }
                FaultKind::LoadLeak { .. } => a.leaking = true,
                FaultKind::WindConstant { .. }
                | FaultKind::WindGust { .. }
                | FaultKind::WindTurbulence { .. }
                | FaultKind::WindShear { .. } => a.any_wind = true,
                FaultKind::AirspeedNoise { gain } => {
                    a.airspeed_gain = a.airspeed_gain.max(fin(*gain, 0.0).abs())
                }
                FaultKind::AccelNoise { noise } => match noise {
                    NoiseModel::Gain { gain } => {
                        sf.accel_scale = sf.accel_scale.max(gain_scale(0.2, fin(*gain, 0.0)))
                    }
                    NoiseModel::Gaussian { mean, variance } => {
                        sf.accel_gauss_mean += v3(mean);
                        sf.accel_gauss_std = add_std(&sf.accel_gauss_std, variance);
                    }
                },
                FaultKind::AccelBias { bias_mps2 } => sf.accel_bias += v3(bias_mps2),
                FaultKind::GyroNoise { noise } => match noise {
                    NoiseModel::Gain { gain } => {
                        sf.gyro_scale = sf.gyro_scale.max(gain_scale(0.2, fin(*gain, 0.0)))
                    }
                    NoiseModel::Gaussian { mean, variance } => {
                        sf.gyro_gauss_mean += v3(mean);
                        sf.gyro_gauss_std = add_std(&sf.gyro_gauss_std, variance);
                    }
                },
                FaultKind::GyroBias { bias_radps } => sf.gyro_bias += v3(bias_radps),
                FaultKind::MagNoise { gain } => {
                    sf.mag_scale = sf.mag_scale.max(gain_scale(0.2, fin(*gain, 0.0)))
                }
                FaultKind::BaroNoise { fault } => match fault {
                    BaroFault::DynamicPressure { coefficient } => {
                        sf.baro_dyn_coeff += fin(*coefficient, 0.0)
                    }
                    BaroFault::Noise { amplitude_m } => {
                        sf.baro_amplitude_m = fin(*amplitude_m, 0.12).abs()
                    }
                },
                FaultKind::GpsNoise { gain } => {
                    sf.gps_scale = sf.gps_scale.max(gain_scale(0.3, fin(*gain, 0.0)))
                }
                FaultKind::GpsDegraded {
                    fix_type,
                    satellites,
                } => sf.gps_report = Some((*fix_type, *satellites)),
                FaultKind::SensorDropout { sensor, .. } => sf.dropout[sensor_index(*sensor)] = true,
                FaultKind::SensorStuck { sensor } => stuck[sensor_index(*sensor)] = true,
                FaultKind::LinkLoss { .. } => {}
            }
        }
        a.drop_fraction = 1.0 - keep_drop;
        for s in Sensor::ALL {
            if !stuck[sensor_index(s)] {
                self.sensors.unfreeze(s);
            }
        }
        self.sensors.faults = sf;
        self.battery.power_off = power_off;
        self.battery.voltage_ratio = voltage_ratio;
        if !draining {
            self.battery.drain = Drain::Load;
        }
        self.agg = a;
        // Mass properties: CG offset and inertia change only here; the mass also per step
        // while a leak runs.
        self.mass.cg_body_m = cg;
        self.mass.inertia = self.inertia0 + shift_inertia;
        self.mass.inertia_inv =
            self.mass.inertia.try_inverse().unwrap_or_else(|| {
                Matrix3::from_diagonal(&self.inertia0.diagonal().map(|j| 1.0 / j))
            });
        self.update_mass();
    }
}

/// Standard deviations combined with added variances.
fn add_std(std: &Vector3<f64>, variance: &[f64; 3]) -> Vector3<f64> {
    let v = v3(variance).map(f64::abs);
    Vector3::new(
        (std.x * std.x + v.x).sqrt(),
        (std.y * std.y + v.y).sqrt(),
        (std.z * std.z + v.z).sqrt(),
    )
}
