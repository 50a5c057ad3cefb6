//! The plant: what the flight loop and the HIL driver fly, and the product simulator as one.

use super::Simulator;
use crate::fault::{EffectCheck, FaultKind};
use crate::signals::{ActuatorCommand, SensorFrame, TruthState};

/// The simulated vehicle, as the flight loop and the HIL driver see it: integrate actuator
/// commands into motion, report sensors and truth, take fault injections and say whether they
/// acted. The product simulator is one; tests use smaller ones.
pub trait Plant {
    /// Physics step, s.
    fn dt_s(&self) -> f64;
    /// Integrate one physics step under `cmd`.
    fn step(&mut self, cmd: &ActuatorCommand);
    /// Current simulation time, µs since the start of the flight.
    fn time_us(&self) -> u64;
    /// Ground truth at the current time.
    fn truth(&self) -> TruthState;
    /// The truth the flight loop reads at every step (time, position, velocity, attitude,
    /// rates, ground contact, motor command, mass, wind), bit-identical to [`Plant::truth`]'s
    /// fields; a plant may leave the rest (specific force, rotor speeds, battery) NaN to save
    /// their computation. The loop takes [`Plant::truth`] where it writes a trace row.
    fn motion_truth(&self) -> TruthState {
        self.truth()
    }
    /// The sensor samples at the current time.
    fn sensors(&mut self) -> SensorFrame;
    /// Start fault kind `kind` under the case's fault index `slot`.
    fn inject(&mut self, slot: usize, kind: &FaultKind);
    /// End every kind injected under `slot`.
    fn clear(&mut self, slot: usize);
    /// Did each injected fault visibly act?
    fn effect_checks(&self) -> Vec<EffectCheck>;
    /// The last accelerometer, gyroscope and magnetometer samples the sensors produced
    /// (faults included), for the trace; NaN for a plant without sensors of that kind.
    fn last_sensor_values(&self) -> SensorValues {
        SensorValues::default()
    }
}

/// The latest sample of each inertial/magnetic sensor, body FRD (what the autopilot was
/// given; a dropped sample is still shown, a stuck sensor shows its frozen value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorValues {
    pub accel_mps2: [f64; 3],
    pub gyro_radps: [f64; 3],
    pub mag_gauss: [f64; 3],
}

impl Default for SensorValues {
    fn default() -> Self {
        SensorValues {
            accel_mps2: [f64::NAN; 3],
            gyro_radps: [f64::NAN; 3],
            mag_gauss: [f64::NAN; 3],
        }
    }
}

impl Plant for Simulator {
    fn dt_s(&self) -> f64 {
        Simulator::dt_s(self)
    }
    fn step(&mut self, cmd: &ActuatorCommand) {
        Simulator::step(self, cmd)
    }
    fn time_us(&self) -> u64 {
        Simulator::time_us(self)
    }
    fn truth(&self) -> TruthState {
        Simulator::truth(self)
    }
    fn motion_truth(&self) -> TruthState {
        Simulator::motion_truth(self)
    }
    fn sensors(&mut self) -> SensorFrame {
        Simulator::sensors(self)
    }
    fn inject(&mut self, slot: usize, kind: &FaultKind) {
        Simulator::inject(self, slot, kind)
    }
    fn clear(&mut self, slot: usize) {
        Simulator::clear(self, slot)
    }
    fn effect_checks(&self) -> Vec<EffectCheck> {
        Simulator::effect_checks(self)
    }
    fn last_sensor_values(&self) -> SensorValues {
        self.sensors.last_values()
    }
}
