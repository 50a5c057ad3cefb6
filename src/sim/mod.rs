//! The SIL vehicle model: a 6-DOF multicopter with motors, battery, environment, sensors and
//! every [`FaultKind`].
//!
//! [`Simulator`] is the whole vehicle. The physics step is RK4 at the physics rate (1 kHz by
//! default) and allocates nothing; sensors are sampled at their own rates when
//! [`Simulator::sensors`] is called. Same frame, site, rates, seed and inputs give
//! bit-identical outputs. Conventions: NED world (origin at the take-off point, ground at
//! z = 0), FRD body, SI units, quaternion body → NED.
//!
//! Deliberate departures from RflySim's QuadModelv (the reference): the ground is a
//! over-damped contact that sinks centimetres on landing (RflySim's sinks ~0.5 m after a 15 m
//! drop);
//! drag coefficients are absolute (no density scaling), as RflySim's. Two of RflySim's sign
//! conventions are kept because the reference trajectories need them (flipping either breaks
//! the motor-1-stop replay by 0.01–1.7 rad): the drag moment `[F_y·D, −F_x·D, 0]` and the
//! gyroscopic moment `[q·h, −p·h, 0]` with h = Σ dirᵢ·Jm·ωᵢ.
//!
//! Fault semantics where faults.md leaves a choice (see `faults.rs`, `effects.rs`):
//! - several kinds may share a slot (one catalog ID with several effects); `clear(slot)` stops
//!   them all; re-injecting a kind in its slot replaces it. Efficiencies and prop factors of
//!   different slots multiply, biases add, noise gains take the largest.
//! - `motor_stuck` holds while armed (disarming cuts the ESCs).
//! - clearing a load fault restores the nominal mass (RflySim restores on a neutral re-send);
//!   clearing `battery_low_capacity`/`battery_custom_hover_time` stops the extra drain, the
//!   charge already lost stays lost.
//! - `prop_damage` with vibration: blade imbalance 5e-5·(1 − factor) kg·m, a rotating in-plane
//!   force at the rotor's speed.
//! - `airspeed_noise`: the air-relative velocity × (1 + gain·U(−1, 1)), redrawn every 10 ms.
//! - `wind_turbulence`: Dryden with W20 = 3 m/s × scale; `wind_gust` adds Dryden at 10 % of the
//!   peak.
//! - `sensor_dropout` of the accelerometer or the gyro drops the whole IMU sample.
//! - `link_loss` has no vehicle effect and no effect check: the mission executor applies it.

// Per-motor and per-axis loops index several fixed-size arrays in step; index loops read
// better there than zipped iterators.
#![allow(clippy::needless_range_loop)]

mod battery;
mod body;
mod effects;
mod env;
mod faults;
mod motor;
mod plant;
pub mod reference_frames;
mod rng;
mod sensors;
mod wind;

pub use battery::{ocv_cell_v, rflysim_cell_v};
pub use env::{Atmosphere, SiteEnv, geomagnetic_field_ned_gauss, isa, isa_pressure_altitude_m};
pub use plant::{Plant, SensorValues};
pub use rng::Rng;
pub use sensors::{SensorRates, gain_scale};

use crate::basics::math;
use crate::case::{Rates, Site};
use crate::fault::{EffectCheck, FaultKind};
use crate::frame::Frame;
use crate::signals::{ActuatorCommand, MAX_MOTORS, SensorFrame, TruthState};
use battery::Battery;
use body::{AeroParams, BodyState, MassProps, StepInputs};
use faults::{Aggregate, FaultEntry};
use motor::{MotorBank, RotorOut};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use sensors::{SampleInputs, Sensors};

/// Why a simulator could not be built (invalid input: exit code 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("invalid frame: {0}")]
    Frame(String),
    #[error("invalid rates: {0}")]
    Rates(String),
    #[error("invalid site: {0}")]
    Site(String),
    #[error("invalid initial state: {0}")]
    Initial(String),
}

impl SimError {
    /// Process exit code for this error (always invalid input).
    pub fn exit_code(&self) -> u8 {
        crate::basics::diag::EXIT_INVALID_INPUT
    }
}

/// Where and how the vehicle starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_mps: Vector3<f64>,
    /// Body → NED.
    pub att: UnitQuaternion<f64>,
    pub rates_radps: Vector3<f64>,
    /// Rotor speeds, rad/s, motor order. `None`: the hover speed when above the ground
    /// (z < 0), stopped on the ground.
    pub rotor_speed_radps: Option<[f64; MAX_MOTORS]>,
}

impl Default for InitialState {
    /// On the ground at the take-off point, level, at rest, rotors stopped.
    fn default() -> Self {
        InitialState {
            pos_ned_m: Vector3::zeros(),
            vel_ned_mps: Vector3::zeros(),
            att: UnitQuaternion::identity(),
            rates_radps: Vector3::zeros(),
            rotor_speed_radps: None,
        }
    }
}

impl InitialState {
    /// Level, at rest, `alt_m` above the take-off point, rotors at the hover speed.
    pub fn hovering_at(alt_m: f64) -> InitialState {
        InitialState {
            pos_ned_m: Vector3::new(0.0, 0.0, -alt_m),
            ..InitialState::default()
        }
    }
}

/// Default sensor rates besides the IMU (which runs at the rate loop's rate).
pub const MAG_HZ: f64 = 100.0;
pub const BARO_HZ: f64 = 100.0;
pub const GPS_HZ: f64 = 5.0;
/// Blade-imbalance of a damaged propeller per unit of lost speed factor, kg·m
/// (vibration force = this × (1 − factor) × ω²).
const PROP_IMBALANCE_KG_M: f64 = 5e-5;

/// The simulated vehicle.
#[derive(Debug, Clone)]
pub struct Simulator {
    dt_s: f64,
    steps: u64,
    time_us: u64,
    env: SiteEnv,
    motors: MotorBank,
    aero: AeroParams,
    mass0_kg: f64,
    inertia0: Matrix3<f64>,
    arm_m: f64,
    mass: MassProps,
    body: BodyState,
    battery: Battery,
    sensors: Sensors,
    /// Every fault injected so far (active or not), in injection order.
    faults: Vec<FaultEntry>,
    agg: Aggregate,
    airspeed_rng: Rng,
    airspeed_factor: f64,
    airspeed_next_us: u64,
    /// Last step's values, for truth and the effect checks.
    applied: [f64; MAX_MOTORS],
    commanded: [f64; MAX_MOTORS],
    inputs: StepInputs,
    seed: u64,
}

fn finite(x: f64) -> bool {
    x.is_finite()
}

fn validate_frame(frame: &Frame) -> Result<(), SimError> {
    if !(frame.mass_kg > 0.0 && finite(frame.mass_kg)) {
        return Err(SimError::Frame(format!(
            "frame `{}`: mass_kg must be a positive number, got {}",
            frame.name, frame.mass_kg
        )));
    }
    if frame.inertia_kg_m2.iter().any(|&j| !(j > 0.0 && finite(j))) {
        return Err(SimError::Frame(format!(
            "frame `{}`: inertia_kg_m2 must be three positive numbers",
            frame.name
        )));
    }
    if !(frame.arm_length_m > 0.0 && finite(frame.arm_length_m)) {
        return Err(SimError::Frame(format!(
            "frame `{}`: arm_length_m must be positive",
            frame.name
        )));
    }
    let aero = &frame.aero;
    let coeffs = aero
        .body_drag
        .cd
        .iter()
        .chain(aero.rotational_drag.ccm.iter());
    if coeffs.clone().any(|c| !(finite(*c) && *c >= 0.0)) || !finite(aero.aero_center_below_cg_m) {
        return Err(SimError::Frame(format!(
            "frame `{}`: drag coefficients must be finite and ≥ 0, the aero centre finite",
            frame.name
        )));
    }
    if let Some(p) = &frame.propeller {
        let ok = |x: f64| finite(x) && x >= 0.0;
        if !(ok(p.ct_n_per_rad2_s2) && p.ct_n_per_rad2_s2 > 0.0 && ok(p.cm_nm_per_rad2_s2)) {
            return Err(SimError::Frame(format!(
                "frame `{}`: propeller needs ct > 0 and cm ≥ 0",
                frame.name
            )));
        }
    }
    motor::validate(frame).map_err(SimError::Frame)
}

impl Simulator {
    /// On the ground at the take-off point, at rest, disarmed.
    pub fn new(
        frame: &Frame,
        site: &Site,
        rates: &Rates,
        seed: u64,
    ) -> Result<Simulator, SimError> {
        Simulator::new_at(frame, site, rates, seed, InitialState::default())
    }

    /// At a given initial state (e.g. hovering at 20 m for open-loop replays).
    pub fn new_at(
        frame: &Frame,
        site: &Site,
        rates: &Rates,
        seed: u64,
        init: InitialState,
    ) -> Result<Simulator, SimError> {
        validate_frame(frame)?;
        if !(rates.physics_hz >= 50.0 && rates.physics_hz <= 100_000.0) {
            return Err(SimError::Rates(format!(
                "physics_hz must be between 50 and 100000, got {}",
                rates.physics_hz
            )));
        }
        if !(rates.rate_loop_hz > 0.0 && finite(rates.rate_loop_hz)) {
            return Err(SimError::Rates(format!(
                "rate_loop_hz (the IMU rate) must be positive, got {}",
                rates.rate_loop_hz
            )));
        }
        if !(site.lat_deg.abs() <= 90.0 && site.lon_deg.abs() <= 360.0 && finite(site.alt_m)) {
            return Err(SimError::Site(format!(
                "expected latitude in [−90, 90] and longitude in [−360, 360], got {}, {}",
                site.lat_deg, site.lon_deg
            )));
        }
        let v = [
            init.pos_ned_m.norm(),
            init.vel_ned_mps.norm(),
            init.rates_radps.norm(),
            init.att.norm(),
        ];
        if v.iter().any(|x| !finite(*x)) {
            return Err(SimError::Initial(
                "position, velocity, attitude and rates must be finite".into(),
            ));
        }
        let dt_s = 1.0 / rates.physics_hz;
        let env = SiteEnv::new(site);
        let mut motors = MotorBank::new(frame, dt_s).map_err(SimError::Frame)?;
        let inertia0 = Matrix3::from_diagonal(&Vector3::from(frame.inertia_kg_m2));
        let mass = MassProps::principal(frame.mass_kg, frame.inertia_kg_m2);
        let body = BodyState {
            pos_ned_m: init.pos_ned_m,
            vel_ned_mps: init.vel_ned_mps,
            att: *init.att.quaternion(),
            rates_radps: init.rates_radps,
        };
        let aero = AeroParams {
            drag_model: frame.aero.body_drag.model,
            cd: Vector3::from(frame.aero.body_drag.cd),
            rot_model: frame.aero.rotational_drag.model,
            ccm: Vector3::from(frame.aero.rotational_drag.ccm),
            aero_center_m: frame.aero.aero_center_below_cg_m,
        };
        let g0 = env.gravity_mps2(-init.pos_ned_m.z);
        let u_hover = hover_command(&motors, frame.mass_kg * g0, 1.0);
        match init.rotor_speed_radps {
            Some(w) => {
                if w.iter().any(|x| !finite(*x)) {
                    return Err(SimError::Initial("rotor speeds must be finite".into()));
                }
                motors.set_speeds(&w);
            }
            None if init.pos_ned_m.z < 0.0 => motors.set_steady(u_hover),
            None => {}
        }
        let mut hover_out = [RotorOut::default(); MAX_MOTORS];
        let mut tmp = motors.clone();
        tmp.set_steady(u_hover);
        tmp.outputs(&[1.0; MAX_MOTORS], &mut hover_out);
        let hover_power_w: f64 = hover_out[..motors.count].iter().map(|o| o.power_w).sum();
        let mut battery = Battery::new(frame.battery.as_ref(), hover_power_w);
        if init.pos_ned_m.z < 0.0 && init.rotor_speed_radps.is_none() {
            // Hovering start: the pack is already under hover load (sagged), not at rest.
            battery.advance(0.0, u_hover, hover_power_w);
        }
        let inputs = StepInputs {
            rotor_force_b: Vector3::zeros(),
            rotor_moment_b: Vector3::zeros(),
            rotor_momentum_z: 0.0,
            wind_ned_mps: Vector3::zeros(),
            airspeed_factor: 1.0,
            gravity_mps2: g0,
        };
        let sensor_rates = SensorRates {
            imu_hz: rates.rate_loop_hz,
            mag_hz: MAG_HZ,
            baro_hz: BARO_HZ,
            gps_hz: GPS_HZ,
        };
        let mut sim = Simulator {
            dt_s,
            steps: 0,
            time_us: 0,
            env,
            motors,
            aero,
            mass0_kg: frame.mass_kg,
            inertia0,
            arm_m: frame.arm_length_m,
            mass,
            body,
            battery,
            // Placeholder until the initial specific force is known (below).
            sensors: Sensors::new(
                sensor_rates,
                dt_s,
                seed,
                Vector3::zeros(),
                init.rates_radps,
                init.vel_ned_mps,
            ),
            faults: Vec::new(),
            agg: Aggregate::default(),
            airspeed_rng: Rng::new(seed, 5),
            airspeed_factor: 1.0,
            airspeed_next_us: 0,
            applied: [0.0; MAX_MOTORS],
            commanded: [0.0; MAX_MOTORS],
            inputs,
            seed,
        };
        // Settle the IMU filters on the initial specific force.
        sim.inputs = sim.step_inputs();
        let l = body::loads(&sim.body, &sim.inputs, &sim.mass, &sim.aero);
        sim.sensors = Sensors::new(
            sensor_rates,
            dt_s,
            seed,
            l.specific_force_b,
            init.rates_radps,
            init.vel_ned_mps,
        );
        Ok(sim)
    }

    /// Physics step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Simulation time, µs since the start.
    pub fn time_us(&self) -> u64 {
        self.time_us
    }

    /// Number of motors of the frame.
    pub fn motor_count(&self) -> usize {
        self.motors.count
    }

    /// The site environment (gravity, field, geodetic conversion).
    pub fn env(&self) -> &SiteEnv {
        &self.env
    }

    /// Battery current, A (equivalent-circuit model; 0 for RflySim's normalised battery).
    pub fn battery_current_a(&self) -> f64 {
        self.battery.current_a()
    }

    /// The seed the simulator was built with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Rotor forces and moments of the current motor state, with prop damage and vibration.
    fn rotor_outputs(&self, out: &mut [RotorOut; MAX_MOTORS]) -> StepInputs {
        self.motors.outputs(&self.agg.prop_factor, out);
        let n = self.motors.count;
        let mut thrust = [0.0; MAX_MOTORS];
        let mut yaw = [0.0; MAX_MOTORS];
        let mut vib = [Vector3::zeros(); MAX_MOTORS];
        let mut h = 0.0;
        for i in 0..n {
            thrust[i] = out[i].thrust_n;
            yaw[i] = out[i].yaw_torque_nm;
            h += self.motors.dir[i] * self.motors.rotor_inertia * out[i].speed_radps;
            if self.agg.vibration[i] {
                let w = out[i].speed_radps;
                let f = PROP_IMBALANCE_KG_M * (1.0 - self.agg.prop_factor[i]).abs() * w * w;
                let (s, c) = math::sin_cos(self.motors.phase_rad[i]);
                vib[i] = Vector3::new(f * c, f * s, 0.0);
            }
        }
        let (force, moment) = body::rotor_wrench(n, &self.motors.hub_m, &thrust, &yaw, &vib);
        StepInputs {
            rotor_force_b: force,
            rotor_moment_b: moment,
            rotor_momentum_z: h,
            wind_ned_mps: self.inputs.wind_ned_mps,
            airspeed_factor: self.airspeed_factor,
            gravity_mps2: self.env.gravity_mps2(-self.body.pos_ned_m.z),
        }
    }

    fn step_inputs(&self) -> StepInputs {
        let mut out = [RotorOut::default(); MAX_MOTORS];
        self.rotor_outputs(&mut out)
    }

    /// One physics step under `cmd`; advances time by [`Self::dt_s`].
    pub fn step(&mut self, cmd: &ActuatorCommand) {
        let t_s = self.steps as f64 * self.dt_s;
        self.update_faults(t_s);
        let n = self.motors.count;
        let factor = self.battery.command_factor();
        for i in 0..n {
            let raw = if cmd.armed && i < cmd.count {
                cmd.motors[i]
            } else {
                0.0
            };
            let u = if raw.is_finite() {
                raw.clamp(0.0, 1.0)
            } else {
                0.0
            };
            self.commanded[i] = u;
            let u = match self.agg.stuck[i] {
                Some(s) if cmd.armed => s,
                _ => u,
            };
            self.applied[i] = u * self.agg.efficiency[i] * factor;
        }
        if self.motors.advance_first() {
            self.motors.advance(&self.applied, self.dt_s);
        }
        let mut out = [RotorOut::default(); MAX_MOTORS];
        let mut inputs = self.rotor_outputs(&mut out);
        let alt_m = -self.body.pos_ned_m.z;
        let airspeed = (self.body.vel_ned_mps - self.inputs.wind_ned_mps).norm();
        inputs.wind_ned_mps = self.advance_winds(t_s, alt_m, airspeed);
        if self.agg.airspeed_gain > 0.0 {
            if self.time_us >= self.airspeed_next_us {
                self.airspeed_next_us = self.time_us + 10_000;
                self.airspeed_factor = 1.0 + self.agg.airspeed_gain * self.airspeed_rng.symmetric();
            }
        } else {
            self.airspeed_factor = 1.0;
        }
        inputs.airspeed_factor = self.airspeed_factor;
        let (next, start_loads) = body::rk4(&self.body, &inputs, &self.mass, &self.aero, self.dt_s);
        self.body = next;
        self.inputs = inputs;
        if !self.motors.advance_first() {
            self.motors.advance(&self.applied, self.dt_s);
        }
        let mean_cmd = self.applied[..n].iter().sum::<f64>() / n as f64;
        let power: f64 = out[..n].iter().map(|o| o.power_w).sum();
        self.battery.advance(self.dt_s, mean_cmd, power);
        self.steps += 1;
        self.time_us = round_u64(self.steps as f64 * self.dt_s * 1e6);
        self.sensors.advance(
            self.time_us,
            &start_loads.specific_force_b,
            &self.body.rates_radps,
            &self.body.vel_ned_mps,
        );
        self.monitor_step(&out);
    }

    /// Ground truth at the current time.
    /// The specific force is that of the current state under the rotor forces of the last
    /// step (RflySim's output convention; the reference CSVs' `acc` columns are this).
    pub fn truth(&self) -> TruthState {
        let (specific_force_b, ground_normal_n) =
            body::specific_force(&self.body, &self.inputs, &self.mass, &self.aero);
        let mut speeds = [0.0; MAX_MOTORS];
        self.motors.speeds(&self.agg.prop_factor, &mut speeds);
        TruthState {
            t_s: self.time_us as f64 * 1e-6,
            pos_ned_m: self.body.pos_ned_m,
            vel_ned_mps: self.body.vel_ned_mps,
            att: self.body.unit_att(),
            rates_radps: self.body.rates_radps,
            specific_force_mps2: specific_force_b,
            rotor_speed_radps: speeds,
            motor_cmd: self.applied,
            motor_count: self.motors.count,
            battery_v: self.battery.pack_v(),
            battery_soc: self.battery.soc(),
            mass_kg: self.mass.mass_kg,
            wind_ned_mps: self.inputs.wind_ned_mps,
            on_ground: ground_normal_n > 0.0,
        }
    }

    /// [`Self::truth`] without the terms the flight loop reads only at trace rows: the
    /// specific force, the rotor speeds and the battery are NaN. Time, position, velocity,
    /// attitude, rates, motor command, mass, wind and ground contact are bit-identical to
    /// [`Self::truth`]'s; the ground force is evaluated only at or below the ground plane
    /// (above it, it is zero by construction).
    pub fn motion_truth(&self) -> TruthState {
        let on_ground = self.body.pos_ned_m.z >= 0.0
            && body::specific_force(&self.body, &self.inputs, &self.mass, &self.aero).1 > 0.0;
        TruthState {
            t_s: self.time_us as f64 * 1e-6,
            pos_ned_m: self.body.pos_ned_m,
            vel_ned_mps: self.body.vel_ned_mps,
            att: self.body.unit_att(),
            rates_radps: self.body.rates_radps,
            specific_force_mps2: Vector3::repeat(f64::NAN),
            rotor_speed_radps: [f64::NAN; MAX_MOTORS],
            motor_cmd: self.applied,
            motor_count: self.motors.count,
            battery_v: f64::NAN,
            battery_soc: f64::NAN,
            mass_kg: self.mass.mass_kg,
            wind_ned_mps: self.inputs.wind_ned_mps,
            on_ground,
        }
    }

    /// The sensor samples due at the current time (`None` = not due, or dropped by a fault).
    pub fn sensors(&mut self) -> SensorFrame {
        if !self.sensors.any_due(self.time_us) {
            // Nothing due: an empty frame (what `sample` returns then, without building the
            // sample inputs; the effect monitors see no sample either way).
            return SensorFrame {
                time_us: self.time_us,
                ..SensorFrame::default()
            };
        }
        let att = self.body.unit_att();
        let airspeed = (self.body.vel_ned_mps - self.inputs.wind_ned_mps).norm();
        let x = SampleInputs {
            att: &att,
            pos_ned_m: &self.body.pos_ned_m,
            airspeed_mps: airspeed,
            env: &self.env,
        };
        let (frame, errors) = self.sensors.sample(self.time_us, &x);
        self.monitor_sensors(&errors);
        frame
    }

    /// Analytic hover command (0–1) for the current mass and gravity with nominal motors and
    /// the battery's present (unfaulted) voltage: the controller's thrust feed-forward.
    pub fn hover_throttle(&self) -> f64 {
        let g = self.env.gravity_mps2(-self.body.pos_ned_m.z);
        hover_command(
            &self.motors,
            self.mass.mass_kg * g,
            self.battery.nominal_command_factor(),
        )
    }

    /// Starts fault `kind` in slot `slot` (the case's fault index). A slot may hold several
    /// kinds (one catalog ID with several effects); injecting a kind again replaces it.
    pub fn inject(&mut self, slot: usize, kind: &FaultKind) {
        self.inject_fault(slot, kind);
    }

    /// Stops every fault kind of slot `slot`.
    pub fn clear(&mut self, slot: usize) {
        self.clear_slot(slot);
    }

    /// Did each injected fault visibly act? One check per (slot, kind) injected so far.
    /// `link_loss` has none: it is the mission executor's effect, not the vehicle's.
    pub fn effect_checks(&self) -> Vec<EffectCheck> {
        self.faults.iter().filter_map(|f| f.check(self)).collect()
    }
}

/// `x.round() as u64` without the float rounding call (the default x86-64 target has no
/// rounding instruction, so `f64::round` is a library call on the per-step path). Exact: for
/// 0 ≤ x < 2⁵³ the fractional part `x − trunc(x)` is representable, and ties round up (away
/// from zero) as `f64::round` does; NaN and negatives give 0, huge values saturate.
#[inline]
pub(crate) fn round_u64(x: f64) -> u64 {
    let i = x as u64;
    if x - i as f64 >= 0.5 {
        i.saturating_add(1)
    } else {
        i
    }
}

/// Hover command for total weight `weight_n` with command factor `factor` (battery).
fn hover_command(motors: &MotorBank, weight_n: f64, factor: f64) -> f64 {
    let per_rotor = weight_n / motors.count as f64;
    let u = match motors.law {
        motor::Law::Affine {
            cr,
            wb,
            ct,
            min_u,
            max_u,
            ..
        } => {
            let w = (per_rotor / ct).sqrt();
            ((w - wb) / cr).clamp(min_u, max_u)
        }
        motor::Law::Static {
            a_t,
            b_t,
            min_u,
            max_u,
            ..
        } => ((per_rotor - b_t) / a_t).clamp(min_u, max_u),
    };
    if factor > 0.0 {
        (u / factor).min(1.0)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_u64_is_f64_round_for_every_kind_of_input() {
        let mut rng = Rng::new(11, 0);
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            1.5,
            2.5,
            0.49999999999999994,
            4503599627370495.5,
            4503599627370497.0,
            9007199254740993.0,
            -0.4,
            -0.6,
            -7.0,
            1e30,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            18446744073709551615.0,
        ];
        for _ in 0..100_000 {
            xs.push(rng.range(0.0, 1e9));
            xs.push((rng.range(0.0, 1e7)).floor() + 0.5);
        }
        for x in xs {
            assert_eq!(round_u64(x), x.round() as u64, "{x:?}");
        }
    }
}
