//! A small quadrotor plant for unit tests of the closed loop (not the product simulator):
//! rigid body, motor law with first-order lag, body drag, hard ground, RflySim-like sensor
//! noise, and a handful of fault kinds. Semi-implicit Euler at 1 kHz.

use super::Plant;
use crate::basics::math;
use crate::fault::EffectCheck;
use crate::fault::{FaultKind, NoiseModel};
use crate::frame::{DragModel, Frame, MotorModel, Spin};
use crate::signals::*;
use nalgebra::{UnitQuaternion, Vector3};

pub struct TestPlant {
    frame: Frame,
    g: f64,
    t_us: u64,
    pos: Vector3<f64>,
    vel: Vector3<f64>,
    att: UnitQuaternion<f64>,
    w: Vector3<f64>,
    rotor: [f64; MAX_MOTORS],
    cmd: [f64; MAX_MOTORS],
    geo: Vec<(f64, f64, f64)>,
    n: usize,
    on_ground: bool,
    sf: Vector3<f64>,
    rng: u64,
    eff: [f64; MAX_MOTORS],
    power_off: bool,
    accel_bias: Vector3<f64>,
    accel_sigma: Vector3<f64>,
    gyro_sigma: Vector3<f64>,
    gps_fix: (u8, u8),
    injected: Vec<(usize, &'static str)>,
}

impl TestPlant {
    pub fn new(frame: &Frame, seed: u64) -> TestPlant {
        let rotors = frame.rotor_list();
        let (k_yaw, _) = match &frame.motor {
            MotorModel::AffineSpeedFirstOrder { .. } => {
                let p = frame.propeller.as_ref().map_or((1e-5, 1.6e-7), |p| {
                    (p.ct_n_per_rad2_s2, p.cm_nm_per_rad2_s2)
                });
                (p.1 / p.0, 0)
            }
            MotorModel::StaticLinearThrust { a_t_n, a_m_nm, .. } => (a_m_nm / a_t_n, 0),
        };
        let geo = rotors
            .iter()
            .map(|r| {
                let a = r.angle_deg.to_radians();
                let l = r.arm_m.unwrap_or(frame.arm_length_m);
                let s = if r.spin == Spin::Ccw { k_yaw } else { -k_yaw };
                (l * math::cos(a), l * math::sin(a), s)
            })
            .collect::<Vec<_>>();
        TestPlant {
            n: geo.len(),
            frame: frame.clone(),
            g: 9.80162,
            t_us: 0,
            pos: Vector3::zeros(),
            vel: Vector3::zeros(),
            att: UnitQuaternion::identity(),
            w: Vector3::zeros(),
            rotor: [0.0; MAX_MOTORS],
            cmd: [0.0; MAX_MOTORS],
            geo,
            on_ground: true,
            sf: Vector3::new(0.0, 0.0, -9.80162),
            rng: seed ^ 0x9E37_79B9_7F4A_7C15,
            eff: [1.0; MAX_MOTORS],
            power_off: false,
            accel_bias: Vector3::zeros(),
            accel_sigma: Vector3::zeros(),
            gyro_sigma: Vector3::zeros(),
            gps_fix: (3, 10),
            injected: vec![],
        }
    }

    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }

    fn sym(&mut self, a: f64) -> f64 {
        (self.uniform() * 2.0 - 1.0) * a
    }

    fn gauss(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * math::ln(u1)).sqrt() * math::cos(std::f64::consts::TAU * u2)
    }

    /// Thrust (N) and steady target of rotor state from the applied command.
    fn rotor_thrust(&self, i: usize) -> f64 {
        match &self.frame.motor {
            MotorModel::AffineSpeedFirstOrder { .. } => {
                let ct = self
                    .frame
                    .propeller
                    .as_ref()
                    .map_or(1e-5, |p| p.ct_n_per_rad2_s2);
                ct * self.rotor[i] * self.rotor[i]
            }
            MotorModel::StaticLinearThrust { .. } => self.rotor[i],
        }
    }
}

impl Plant for TestPlant {
    fn dt_s(&self) -> f64 {
        0.001
    }

    fn time_us(&self) -> u64 {
        self.t_us
    }

    fn step(&mut self, cmd: &ActuatorCommand) {
        let dt = 0.001;
        for i in 0..self.n {
            let u = if cmd.armed && !self.power_off {
                cmd.motors[i] * self.eff[i]
            } else {
                0.0
            };
            self.cmd[i] = u;
            match self.frame.motor.clone() {
                MotorModel::AffineSpeedFirstOrder {
                    cr_rad_s,
                    wb_rad_s,
                    time_constant_s,
                    min_throttle,
                    max_throttle,
                    ..
                } => {
                    let u = u.min(max_throttle);
                    let ss = if u >= min_throttle {
                        (cr_rad_s * u + wb_rad_s).max(0.0)
                    } else {
                        0.0
                    };
                    self.rotor[i] += (ss - self.rotor[i]) * (dt / time_constant_s.max(dt));
                }
                MotorModel::StaticLinearThrust {
                    a_t_n,
                    b_t_n,
                    min_throttle,
                    max_throttle,
                    time_constant_s,
                    ..
                } => {
                    let u = u.min(max_throttle);
                    let ss = if u >= min_throttle {
                        a_t_n * u + b_t_n
                    } else {
                        0.0
                    };
                    self.rotor[i] += (ss - self.rotor[i]) * (dt / time_constant_s.max(dt));
                }
            }
        }
        let mut f_b = Vector3::zeros();
        let mut tau = Vector3::zeros();
        for i in 0..self.n {
            let t = self.rotor_thrust(i);
            let (x, y, s) = self.geo[i];
            f_b.z -= t;
            tau += Vector3::new(-y * t, x * t, s * t);
        }
        let v_b = self.att.inverse_transform_vector(&self.vel);
        let cd = Vector3::from(self.frame.aero.body_drag.cd);
        let drag = match self.frame.aero.body_drag.model {
            DragModel::Linear => -cd.component_mul(&v_b),
            DragModel::Quadratic => -cd.component_mul(&v_b.component_mul(&v_b.abs())),
        };
        let ccm = Vector3::from(self.frame.aero.rotational_drag.ccm);
        tau -= match self.frame.aero.rotational_drag.model {
            DragModel::Linear => ccm.component_mul(&self.w),
            DragModel::Quadratic => ccm.component_mul(&self.w.component_mul(&self.w.abs())),
        };
        let m = self.frame.mass_kg;
        let j = Vector3::from(self.frame.inertia_kg_m2);
        let mut f_ned =
            self.att.transform_vector(&(f_b + drag)) + Vector3::new(0.0, 0.0, m * self.g);
        let mut contact = Vector3::zeros();
        if self.pos.z >= 0.0 && f_ned.z > 0.0 {
            contact.z = -f_ned.z;
            f_ned.z = 0.0;
        }
        let acc = f_ned / m;
        self.vel += acc * dt;
        self.pos += self.vel * dt;
        let wdot = (tau - self.w.cross(&self.w.component_mul(&j))).component_div(&j);
        self.w += wdot * dt;
        if self.pos.z >= 0.0 {
            self.pos.z = 0.0;
            if self.vel.z > 0.0 {
                self.vel.z = 0.0;
            }
            self.vel.x *= 0.9;
            self.vel.y *= 0.9;
            self.w *= 0.9;
            // Ground levels the vehicle.
            let (r, p, y) = math::euler_angles(&self.att);
            self.att = math::quat_from_euler(r * 0.98, p * 0.98, y);
            self.on_ground = true;
        } else {
            self.on_ground = false;
        }
        self.att *= math::quat_from_scaled_axis(self.w * dt);
        let _ = contact;
        self.sf = self
            .att
            .inverse_transform_vector(&(acc - Vector3::new(0.0, 0.0, self.g)));
        self.t_us += 1000;
    }

    fn truth(&self) -> TruthState {
        TruthState {
            t_s: self.t_us as f64 * 1e-6,
            pos_ned_m: self.pos,
            vel_ned_mps: self.vel,
            att: self.att,
            rates_radps: self.w,
            specific_force_mps2: self.sf,
            rotor_speed_radps: self.rotor,
            motor_cmd: self.cmd,
            motor_count: self.n,
            battery_v: 16.8,
            battery_soc: 1.0,
            mass_kg: self.frame.mass_kg,
            wind_ned_mps: Vector3::zeros(),
            on_ground: self.on_ground,
        }
    }

    fn sensors(&mut self) -> SensorFrame {
        let t = self.t_us;
        let mut s = SensorFrame {
            time_us: t,
            ..Default::default()
        };
        if t.is_multiple_of(2000) {
            let mut a = self.sf + Vector3::new(self.sym(0.1), self.sym(0.1), self.sym(0.2));
            a += self.accel_bias;
            for k in 0..3 {
                let sg = self.accel_sigma[k];
                if sg > 0.0 {
                    a[k] += sg * self.gauss();
                }
            }
            let mut w = self.w + Vector3::new(self.sym(0.01), self.sym(0.01), self.sym(0.01));
            for k in 0..3 {
                let sg = self.gyro_sigma[k];
                if sg > 0.0 {
                    w[k] += sg * self.gauss();
                }
                w[k] = w[k].clamp(-4.36, 4.36);
            }
            s.imu = Some(ImuSample {
                accel_mps2: a.map(|x| x.clamp(-160.0, 160.0)),
                gyro_radps: w,
            });
        }
        if t.is_multiple_of(10_000) {
            let m = self
                .att
                .inverse_transform_vector(&Vector3::new(0.3, 0.0, 0.45));
            let m = m + Vector3::new(self.sym(0.004), self.sym(0.004), self.sym(0.004));
            s.mag = Some(MagSample { field_gauss: m });
            let alt = 50.0 - self.pos.z + self.sym(0.12);
            s.baro = Some(BaroSample {
                pressure_pa: 101325.0,
                pressure_alt_m: alt,
                temperature_c: 15.0,
            });
        }
        if t.is_multiple_of(200_000) {
            let n = self.pos.x + self.sym(0.06);
            let e = self.pos.y + self.sym(0.06);
            let d = self.pos.z + self.sym(0.12);
            let lat0: f64 = 40.0;
            let v = self.vel + Vector3::new(self.sym(0.1), self.sym(0.1), self.sym(0.2));
            s.gps = Some(GpsSample {
                lat_deg: lat0 + (n / 6_378_137.0).to_degrees(),
                lon_deg: 116.0 + (e / (6_378_137.0 * math::cos(lat0.to_radians()))).to_degrees(),
                alt_msl_m: 50.0 - d,
                vel_ned_mps: v,
                fix_type: self.gps_fix.0,
                satellites: self.gps_fix.1,
                eph_m: 0.3,
                epv_m: 0.4,
            });
        }
        s
    }

    fn inject(&mut self, slot: usize, kind: &FaultKind) {
        match kind {
            FaultKind::MotorEfficiency { efficiency } => {
                for (i, e) in efficiency.iter().enumerate().take(MAX_MOTORS) {
                    self.eff[i] = *e;
                }
            }
            FaultKind::BatteryPowerOff => self.power_off = true,
            FaultKind::AccelBias { bias_mps2 } => self.accel_bias = Vector3::from(*bias_mps2),
            FaultKind::AccelNoise {
                noise: NoiseModel::Gaussian { variance, .. },
            } => self.accel_sigma = Vector3::from(*variance).map(f64::sqrt),
            FaultKind::GyroNoise {
                noise: NoiseModel::Gaussian { variance, .. },
            } => self.gyro_sigma = Vector3::from(*variance).map(f64::sqrt),
            FaultKind::GpsDegraded {
                fix_type,
                satellites,
            } => self.gps_fix = (*fix_type, *satellites),
            _ => {}
        }
        self.injected.push((slot, kind.name()));
    }

    fn clear(&mut self, _slot: usize) {
        self.eff = [1.0; MAX_MOTORS];
        self.power_off = false;
        self.accel_bias = Vector3::zeros();
        self.accel_sigma = Vector3::zeros();
        self.gyro_sigma = Vector3::zeros();
        self.gps_fix = (3, 10);
    }

    fn effect_checks(&self) -> Vec<EffectCheck> {
        self.injected
            .iter()
            .map(|&(slot, kind)| EffectCheck {
                slot,
                kind: kind.to_string(),
                effective: true,
                metric: 1.0,
                evidence: "test plant applies every fault it knows".into(),
            })
            .collect()
    }
}
