//! [`PointMass`]: a small [`Plant`] for HIL driver tests and benchmarks, where the full
//! simulator would only cost time. It has no fault model.

use super::messages::GeoOrigin;
use crate::basics::math;
use crate::fault::{EffectCheck, FaultKind};
use crate::signals::{
    ActuatorCommand, BaroSample, GpsSample, ImuSample, MAX_MOTORS, MagSample, SensorFrame,
    TruthState,
};
use crate::sim::Plant;
use nalgebra::{UnitQuaternion, Vector3};

const G_MPS2: f64 = 9.80665;

/// A vertical point mass lifted by the mean of its motor commands: hovers at
/// `hover_throttle`, rests on the ground (z = 0) otherwise. Level attitude, no noise.
#[derive(Debug, Clone)]
pub struct PointMass {
    pub mass_kg: f64,
    pub motor_count: usize,
    /// Mean motor command that balances gravity.
    pub hover_throttle: f64,
    pub origin: GeoOrigin,
    dt_s: f64,
    step: u64,
    pos_ned_m: Vector3<f64>,
    vel_ned_mps: Vector3<f64>,
    specific_force_mps2: Vector3<f64>,
    last_cmd: [f64; MAX_MOTORS],
    /// Faults injected so far (slot, kind): recorded, never applied.
    injected: Vec<(usize, &'static str)>,
}

impl PointMass {
    /// A 1.5 kg quad with a physics step of `dt_s` seconds.
    pub fn new(dt_s: f64) -> Self {
        PointMass {
            mass_kg: 1.5,
            motor_count: 4,
            hover_throttle: 0.5,
            origin: GeoOrigin::default(),
            dt_s,
            step: 0,
            pos_ned_m: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            specific_force_mps2: Vector3::new(0.0, 0.0, -G_MPS2),
            last_cmd: [0.0; MAX_MOTORS],
            injected: Vec::new(),
        }
    }

    pub fn alt_m(&self) -> f64 {
        -self.pos_ned_m.z
    }
}

impl Plant for PointMass {
    fn dt_s(&self) -> f64 {
        self.dt_s
    }

    fn time_us(&self) -> u64 {
        (self.step as f64 * self.dt_s * 1e6).round() as u64
    }

    fn step(&mut self, cmd: &ActuatorCommand) {
        let n = cmd.count.clamp(1, MAX_MOTORS);
        let mean = if cmd.armed {
            cmd.motors[..n].iter().sum::<f64>() / n as f64
        } else {
            0.0
        };
        self.last_cmd = cmd.motors;
        let thrust_up_mps2 = G_MPS2 * mean / self.hover_throttle.max(1e-3);
        let mut acc_z = G_MPS2 - thrust_up_mps2;
        let on_ground = self.pos_ned_m.z >= 0.0;
        if on_ground && acc_z > 0.0 {
            acc_z = 0.0; // the ground carries the rest
            self.vel_ned_mps = Vector3::zeros();
        }
        self.vel_ned_mps.z += acc_z * self.dt_s;
        self.pos_ned_m += self.vel_ned_mps * self.dt_s;
        if self.pos_ned_m.z > 0.0 {
            self.pos_ned_m.z = 0.0;
            self.vel_ned_mps.z = 0.0;
        }
        // Specific force = acceleration minus gravity, body = NED (level).
        self.specific_force_mps2 = Vector3::new(0.0, 0.0, acc_z - G_MPS2);
        self.step += 1;
    }

    fn sensors(&mut self) -> SensorFrame {
        let alt_msl_m = self.origin.alt_msl_m + self.alt_m();
        let (lat_deg, lon_deg) = self.origin.offset(self.pos_ned_m.x, self.pos_ned_m.y);
        SensorFrame {
            time_us: self.time_us(),
            imu: Some(ImuSample {
                accel_mps2: self.specific_force_mps2,
                gyro_radps: Vector3::zeros(),
            }),
            mag: Some(MagSample {
                field_gauss: Vector3::new(0.21, 0.015, 0.43),
            }),
            baro: Some(BaroSample {
                pressure_pa: isa_pressure_pa(alt_msl_m),
                pressure_alt_m: alt_msl_m,
                temperature_c: 15.0 - 0.0065 * alt_msl_m,
            }),
            gps: Some(GpsSample {
                lat_deg,
                lon_deg,
                alt_msl_m,
                vel_ned_mps: self.vel_ned_mps,
                fix_type: 3,
                satellites: 12,
                eph_m: 0.5,
                epv_m: 0.8,
            }),
            diff_pressure_pa: None,
        }
    }

    fn truth(&self) -> TruthState {
        TruthState {
            t_s: self.time_us() as f64 * 1e-6,
            pos_ned_m: self.pos_ned_m,
            vel_ned_mps: self.vel_ned_mps,
            att: UnitQuaternion::identity(),
            rates_radps: Vector3::zeros(),
            specific_force_mps2: self.specific_force_mps2,
            rotor_speed_radps: [0.0; MAX_MOTORS],
            motor_cmd: self.last_cmd,
            motor_count: self.motor_count,
            battery_v: 16.8,
            battery_soc: 1.0,
            mass_kg: self.mass_kg,
            wind_ned_mps: Vector3::zeros(),
            on_ground: self.pos_ned_m.z >= 0.0,
        }
    }

    /// Recorded only: the point mass has no fault model.
    fn inject(&mut self, slot: usize, kind: &FaultKind) {
        self.injected.push((slot, kind.name()));
    }

    fn clear(&mut self, _slot: usize) {}

    /// Every injected fault, as not effective (nothing models it).
    fn effect_checks(&self) -> Vec<EffectCheck> {
        self.injected
            .iter()
            .map(|&(slot, kind)| EffectCheck {
                slot,
                kind: kind.to_string(),
                effective: false,
                metric: 0.0,
                evidence: "the point mass has no fault model".into(),
            })
            .collect()
    }
}

/// ISA static pressure at `alt_m` above mean sea level (troposphere), Pa.
pub fn isa_pressure_pa(alt_m: f64) -> f64 {
    101_325.0 * math::powf(1.0 - 2.255_77e-5 * alt_m, 5.255_88)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(throttle: f64, armed: bool) -> ActuatorCommand {
        let mut c = ActuatorCommand::disarmed(4);
        c.armed = armed;
        c.motors[..4].fill(throttle);
        c
    }

    #[test]
    fn point_mass_rests_on_the_ground_when_disarmed() {
        let mut p = PointMass::new(0.001);
        for _ in 0..1000 {
            p.step(&cmd(0.9, false));
        }
        assert_eq!(p.alt_m(), 0.0);
        assert!((p.sensors().imu.unwrap().accel_mps2.z + G_MPS2).abs() < 1e-9);
        assert_eq!(p.time_us(), 1_000_000);
    }

    #[test]
    fn point_mass_climbs_above_hover_throttle() {
        let mut p = PointMass::new(0.001);
        for _ in 0..1000 {
            p.step(&cmd(0.6, true));
        }
        // a = g·(0.6/0.5 − 1) ≈ 1.96 m/s² for 1 s: about 0.98 m.
        assert!((p.alt_m() - 0.98).abs() < 0.02, "{}", p.alt_m());
    }

    #[test]
    fn isa_pressure_matches_the_standard_atmosphere_table() {
        assert!((isa_pressure_pa(0.0) - 101_325.0).abs() < 1e-6);
        // ISA table: 500 m → 95 461 Pa, 1000 m → 89 875 Pa.
        assert!((isa_pressure_pa(500.0) - 95_461.0).abs() < 5.0);
        assert!((isa_pressure_pa(1000.0) - 89_875.0).abs() < 5.0);
    }
}
