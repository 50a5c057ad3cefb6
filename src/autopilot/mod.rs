//! The built-in autopilot (the lower controller): sensors in, motor commands out.
//!
//! The interface is shaped like a MAVLink autopilot so that the HIL link can wrap it
//! unchanged: [`Autopilot::update`] consumes one [`SensorFrame`] (HIL_SENSOR/HIL_GPS) and
//! returns an [`ActuatorCommand`] (HIL_ACTUATOR_CONTROLS); [`Autopilot::command`] takes an
//! [`ApCommand`] (COMMAND_LONG / SET_POSITION_TARGET) and answers like a COMMAND_ACK
//! (`Err` = not accepted). It never sees ground truth: everything it knows comes through
//! the [`estimator`].
//!
//! Loops run at PX4-like rates, scheduled on sample time stamps: the rate loop on every IMU
//! sample (up to `rate_loop_hz`), attitude at `attitude_loop_hz`, position/velocity at
//! `position_loop_hz`. No heap is touched per update.
//!
//! Failsafes (latched for the rest of the flight, except the position loss):
//! * **GPS loss** (position no longer valid, as PX4's commander decides it) — the GPS
//!   stopped or froze; or the estimator has fused no GPS position or velocity for
//!   `EKF2_NOAID_TOUT` (fixes failing the receiver checks or the innovation gates are not
//!   fused); or the horizontal accuracy `eph` exceeds 2.5 × `COM_POS_FS_EPH` (docs/twin.md,
//!   "GPS innovation failure", "GPS receiver checks and the position-loss failsafe"): PX4's
//!   mode fallback without manual control, take-off / hold / mission → RTL → land →
//!   **descend** (level attitude, `land_speed_mps` down, no horizontal control; landing, if
//!   already landing, goes on level). It clears, as PX4's mode fallback does, once the
//!   position is valid again: the mode flown before the loss resumes with its setpoints.
//! * **Low battery** — state of charge below `low_battery_soc` or cell voltage below
//!   `low_battery_cell_v` for 1 s: land.
//! * **Crash** — estimated tilt beyond `crash_tilt_rad` for 0.3 s, or an accelerometer impact
//!   spike near the ground (≥ 3 consecutive samples above `impact_accel_mps2` below 2 m
//!   estimated height, accelerometer not flagged): disarm.
//! * **Landed** — in a landing, vertical speed ≈ 0 with the thrust well below hover for 1 s:
//!   disarm.

pub mod control;
pub mod eskf;
pub mod estimator;
pub mod filters;
pub mod mixer;

use crate::basics::math;
use crate::case::Rates;
use crate::fault::Sensor;
use crate::frame::{BatteryModel, Frame, MotorModel};
use crate::signals::{ActuatorCommand, MAX_MOTORS, SensorFrame};
use control::{ControlParams, OuterSetpoint, PosVelCtl, RateCtl};
use eskf::{EskfParams, EstimatorGroup, Navigator};
use estimator::{Estimate, EstimatorParams, SensorFlags};
use mixer::{Mixer, Saturation};
use nalgebra::{UnitQuaternion, Vector3};

/// Parameters of the autopilot.
#[derive(Debug, Clone, PartialEq)]
pub struct AutopilotParams {
    pub estimator: EstimatorParams,
    /// Which estimator flies (PX4's `SYS_MC_EST_GROUP`; the complementary filter by default).
    pub estimator_group: EstimatorGroup,
    /// The error-state filter's noise parameters (used when it is selected).
    pub eskf: EskfParams,
    pub control: ControlParams,
    pub rate_loop_hz: f64,
    pub attitude_loop_hz: f64,
    pub position_loop_hz: f64,
    pub low_battery_soc: f64,
    pub low_battery_cell_v: f64,
    /// Cells of the pack (for the per-cell voltage check), if known.
    pub battery_cells: Option<u8>,
    pub crash_tilt_rad: f64,
    pub impact_accel_mps2: f64,
    /// Horizontal accuracy limit of a valid position (m; PX4's `COM_POS_FS_EPH`): a valid
    /// position becomes invalid above 2.5 times it, an invalid one valid again below it for
    /// 1 s. Negative: no accuracy check.
    pub pos_fs_eph_m: f64,
}

impl AutopilotParams {
    /// Parameters for a frame flown at the given loop rates and gravity.
    pub fn for_frame(frame: &Frame, rates: &Rates, gravity_mps2: f64) -> AutopilotParams {
        let tau = match &frame.motor {
            MotorModel::AffineSpeedFirstOrder {
                time_constant_s, ..
            } => *time_constant_s,
            MotorModel::StaticLinearThrust {
                time_constant_s, ..
            } => *time_constant_s,
        };
        let cells = match &frame.battery {
            Some(BatteryModel::EquivalentCircuit { cells, .. }) => Some(*cells),
            _ => None,
        };
        AutopilotParams {
            estimator: EstimatorParams {
                gravity_mps2,
                // The IMU is sampled at the rate loop's rate (SIL and HIL alike).
                imu_rate_hz: rates.rate_loop_hz,
                ..EstimatorParams::default()
            },
            estimator_group: EstimatorGroup::default(),
            eskf: EskfParams::default(),
            control: ControlParams::for_motor_lag(tau),
            rate_loop_hz: rates.rate_loop_hz.max(250.0),
            attitude_loop_hz: rates.attitude_loop_hz,
            position_loop_hz: rates.position_loop_hz,
            low_battery_soc: 0.10,
            low_battery_cell_v: 3.3,
            battery_cells: cells,
            crash_tilt_rad: 75f64.to_radians(),
            impact_accel_mps2: 3.0 * gravity_mps2,
            pos_fs_eph_m: 5.0,
        }
    }
}

impl AutopilotParams {
    /// Sets the parameters given by their PX4 names (`params:` of a SIL case; the names,
    /// units and ranges are [`crate::case::BUILTIN_AUTOPILOT_PARAMS`], checked before a
    /// flight). Rate-loop gains are PX4's, on its normalised torque: the built-in gain
    /// (angular acceleration per rate error, …) is the PX4 gain times the angular
    /// acceleration one unit of PX4's torque command gives `frame` at its hover command
    /// ([`Mixer::torque_per_unit_command`] over the inertia). Names not in the table are
    /// left to the caller's check and do nothing here.
    pub fn apply_px4_params(
        &mut self,
        frame: &Frame,
        params: &std::collections::BTreeMap<String, f64>,
    ) {
        if params.is_empty() {
            return;
        }
        let k = px4_torque_unit_radps2(frame, self.estimator.gravity_mps2);
        let c = &mut self.control;
        for (name, &v) in params {
            let axis = |n: &str| match n {
                "ROLL" => 0,
                "PITCH" => 1,
                _ => 2,
            };
            match name.as_str() {
                "MC_DTERM_CUTOFF" | "IMU_DGYRO_CUTOFF" => c.dgyro_cutoff_hz = v,
                "IMU_GYRO_CUTOFF" => self.estimator.gyro_cutoff_hz = v,
                "MC_ROLL_P" => c.att_p[0] = v,
                "MC_PITCH_P" => c.att_p[1] = v,
                "MC_YAW_P" => c.att_p[2] = v,
                "MPC_TILTMAX_AIR" => c.tilt_max_rad = v.to_radians(),
                "MPC_XY_P" => c.pos_p_xy = v,
                "MPC_Z_P" => c.pos_p_z = v,
                "MPC_XY_VEL_P_ACC" => c.vel_p_xy = v,
                "MPC_XY_VEL_I_ACC" => c.vel_i_xy = v,
                "MPC_XY_VEL_D_ACC" => c.vel_d_xy = v,
                "MPC_Z_VEL_P_ACC" => c.vel_p_z = v,
                "MPC_Z_VEL_I_ACC" => c.vel_i_z = v,
                "MPC_VELD_LP" => c.vel_deriv_cutoff_hz = v,
                "EKF2_GPS_P_GATE" => self.estimator.gps_pos_gate_sigma = v,
                "EKF2_GPS_V_GATE" => self.estimator.gps_vel_gate_sigma = v,
                "EKF2_NOAID_TOUT" => self.estimator.noaid_timeout_s = v * 1e-6,
                "COM_POS_FS_EPH" => self.pos_fs_eph_m = v,
                "EKF2_GPS_CHECK" => self.estimator.gps_check_mask = v as u32,
                "EKF2_REQ_NSATS" => self.estimator.gps_req_nsats = v as u8,
                "EKF2_REQ_EPH" => self.estimator.gps_req_eph_m = v,
                "EKF2_REQ_EPV" => self.estimator.gps_req_epv_m = v,
                "EKF2_REQ_GPS_H" => self.estimator.gps_health_time_s = v,
                "EKF2_ACC_NOISE" => {
                    self.estimator.accel_sigma_mps2 = v;
                    self.estimator.accel_sigma_adaptive = false;
                    self.eskf.acc_noise_mps2 = v;
                }
                "SYS_MC_EST_GROUP" => {
                    if let Some(g) = EstimatorGroup::from_px4(v) {
                        self.estimator_group = g;
                    }
                }
                n => {
                    let Some((ax, term)) =
                        n.strip_prefix("MC_").and_then(|r| r.split_once("RATE_"))
                    else {
                        continue;
                    };
                    if !matches!(ax, "ROLL" | "PITCH" | "YAW") {
                        continue;
                    }
                    let i = axis(ax);
                    match term {
                        "P" => c.rate_p[i] = v * k[i],
                        "I" => c.rate_i[i] = v * k[i],
                        "D" => c.rate_d[i] = v * k[i],
                        _ => {}
                    }
                }
            }
        }
    }
}

/// Angular acceleration (rad/s², roll, pitch, yaw) one unit of PX4's normalised torque
/// command gives `frame` at its hover command: the conversion of PX4's rate gains.
pub fn px4_torque_unit_radps2(frame: &Frame, gravity_mps2: f64) -> Vector3<f64> {
    let mixer = Mixer::new(frame);
    let n = mixer.motor_count().max(1) as f64;
    let u_hover = mixer.law().command_for(frame.mass_kg * gravity_mps2 / n);
    let t = mixer.torque_per_unit_command(u_hover);
    let j = Vector3::from(frame.inertia_kg_m2);
    Vector3::new(t.x / j.x, t.y / j.y, t.z / j.z)
}

/// A command to the autopilot (MAVLink-shaped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ApCommand {
    Arm,
    /// Disarm; without `force` only accepted when landed.
    Disarm {
        force: bool,
    },
    /// Climb to `alt_m` above the home point at the current horizontal position.
    Takeoff {
        alt_m: f64,
    },
    Land,
    /// Hold the current estimated position.
    Hold,
    SetpointPosition {
        ned_m: [f64; 3],
        yaw_rad: f64,
    },
    SetpointVelocity {
        ned_mps: [f64; 3],
    },
}

/// Why a command was not accepted (≈ a COMMAND_ACK result other than ACCEPTED).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ApReject {
    #[error("not armed")]
    NotArmed,
    #[error("estimator not ready")]
    NotReady,
    #[error("in the air (use force)")]
    InAir,
    #[error("failsafe active: {0:?}")]
    Failsafe(Failsafe),
    #[error("invalid parameter")]
    InvalidParam,
}

/// Flight mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ApMode {
    Disarmed,
    /// Armed on the ground, motors idle.
    Idle,
    Takeoff,
    Hold,
    Position,
    Velocity,
    Land,
    /// Failsafe descent without horizontal aiding (PX4's Descend): level, at the landing
    /// speed, on the barometer.
    Descend,
}

impl ApMode {
    pub fn name(self) -> &'static str {
        match self {
            ApMode::Disarmed => "disarmed",
            ApMode::Idle => "idle",
            ApMode::Takeoff => "takeoff",
            ApMode::Hold => "hold",
            ApMode::Position => "position",
            ApMode::Velocity => "velocity",
            ApMode::Land => "land",
            ApMode::Descend => "descend",
        }
    }
    /// Small integer code for traces.
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// A failsafe the autopilot took.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Failsafe {
    GpsLoss,
    LowBattery,
    Crash,
}

impl Failsafe {
    pub fn name(self) -> &'static str {
        match self {
            Failsafe::GpsLoss => "gps_loss",
            Failsafe::LowBattery => "low_battery",
            Failsafe::Crash => "crash",
        }
    }
    pub fn code(self) -> u8 {
        self as u8 + 1
    }
}

/// What the autopilot reports about itself (≈ HEARTBEAT + SYS_STATUS + LOCAL_POSITION_NED).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApStatus {
    pub armed: bool,
    pub mode: ApMode,
    /// The latest failsafe taken, if any.
    pub failsafe: Option<Failsafe>,
    pub landed: bool,
    pub estimate: Estimate,
    pub sensors: SensorFlags,
    /// Current position setpoint (NED, m), if the mode has one.
    pub pos_sp_ned_m: Option<Vector3<f64>>,
    /// Current velocity setpoint (NED, m/s).
    pub vel_sp_ned_mps: Vector3<f64>,
}

/// The autopilot.
#[derive(Debug, Clone)]
pub struct Autopilot {
    prm: AutopilotParams,
    est: Navigator,
    mixer: Mixer,
    mass_kg: f64,
    inertia: Vector3<f64>,
    armed: bool,
    mode: ApMode,
    failsafe: Option<Failsafe>,
    landed: bool,
    pos_sp: Vector3<f64>,
    vel_sp_cmd: Vector3<f64>,
    vel_sp_out: Vector3<f64>,
    yaw_sp: f64,
    /// The mode and setpoints (position, velocity) flown when the position was lost: resumed
    /// when it is valid again (PX4's user-intended mode).
    fs_resume: Option<(ApMode, Vector3<f64>, Vector3<f64>)>,
    posvel: PosVelCtl,
    rate: RateCtl,
    /// The allocation's latest saturation report (read by the next rate-loop step).
    sat: Saturation,
    acc_sp: Vector3<f64>,
    att_sp: UnitQuaternion<f64>,
    thrust_n: f64,
    rates_sp: Vector3<f64>,
    out: ActuatorCommand,
    last_rate_us: Option<u64>,
    last_att_us: Option<u64>,
    last_pos_us: Option<u64>,
    tilt_since_us: Option<u64>,
    impact_count: u32,
    landed_since_us: Option<u64>,
    low_batt_since_us: Option<u64>,
    /// Commander's position validity (`local_position_invalid` negated), whether it has been
    /// valid since arming, and its last failed check (µs).
    pos_valid: bool,
    pos_was_valid: bool,
    pos_last_fail_us: u64,
    battery: Option<(f64, f64)>,
    now_us: u64,
    hover_thrust_n: f64,
    /// cos(crash tilt) plus a margin far above acos/cos rounding: a tilt cosine above this
    /// is certainly below the crash tilt, so the monitor skips the acos.
    crash_cos_margin: f64,
}

impl Autopilot {
    /// An autopilot for `frame`, disarmed, on the ground.
    pub fn new(frame: &Frame, prm: AutopilotParams) -> Autopilot {
        let mixer = Mixer::new(frame);
        let n = mixer.motor_count();
        let g = prm.estimator.gravity_mps2;
        let est = Navigator::new(prm.estimator_group, prm.estimator.clone(), prm.eskf.clone());
        Autopilot {
            est,
            mixer,
            mass_kg: frame.mass_kg,
            inertia: Vector3::from(frame.inertia_kg_m2),
            armed: false,
            mode: ApMode::Disarmed,
            failsafe: None,
            landed: true,
            pos_sp: Vector3::zeros(),
            vel_sp_cmd: Vector3::zeros(),
            vel_sp_out: Vector3::zeros(),
            yaw_sp: 0.0,
            fs_resume: None,
            posvel: PosVelCtl::default(),
            rate: RateCtl::new(&prm.control, prm.estimator.imu_rate_hz),
            sat: Saturation::default(),
            acc_sp: Vector3::zeros(),
            att_sp: UnitQuaternion::identity(),
            thrust_n: 0.0,
            rates_sp: Vector3::zeros(),
            out: ActuatorCommand::disarmed(n),
            last_rate_us: None,
            last_att_us: None,
            last_pos_us: None,
            tilt_since_us: None,
            impact_count: 0,
            landed_since_us: None,
            low_batt_since_us: None,
            pos_valid: false,
            pos_was_valid: false,
            pos_last_fail_us: 0,
            battery: None,
            now_us: 0,
            hover_thrust_n: frame.mass_kg * g,
            // (cos is decreasing on [0, π] only; a non-positive threshold always compares.)
            crash_cos_margin: if prm.crash_tilt_rad > 0.0 {
                math::cos(prm.crash_tilt_rad) + 1e-9
            } else {
                f64::INFINITY
            },
            prm,
        }
    }

    pub fn params(&self) -> &AutopilotParams {
        &self.prm
    }

    /// Total thrust (N) of all motors at the frame's hover command (from the motor law).
    pub fn hover_thrust_n(&self) -> f64 {
        self.hover_thrust_n
    }

    /// The frame's hover command from the motor law (0–1).
    pub fn hover_command(&self) -> f64 {
        let n = self.mixer.motor_count().max(1) as f64;
        self.mixer.law().command_for(self.hover_thrust_n / n)
    }

    pub fn status(&self) -> ApStatus {
        let pos_sp = match self.mode {
            ApMode::Takeoff | ApMode::Hold | ApMode::Position | ApMode::Idle => Some(self.pos_sp),
            ApMode::Land => Some(Vector3::new(self.pos_sp.x, self.pos_sp.y, 0.0)),
            _ => None,
        };
        ApStatus {
            armed: self.armed,
            mode: self.mode,
            failsafe: self.failsafe,
            landed: self.landed,
            estimate: self.est.estimate(),
            sensors: *self.est.flags(),
            pos_sp_ned_m: pos_sp,
            vel_sp_ned_mps: self.vel_sp_out,
        }
    }

    /// Battery telemetry (power module): pack voltage (V) and remaining charge (0–1).
    pub fn battery(&mut self, voltage_v: f64, remaining: f64) {
        self.battery = Some((voltage_v, remaining));
    }

    /// Handles a command; `Err` is the negative acknowledgement.
    pub fn command(&mut self, c: ApCommand) -> Result<(), ApReject> {
        let e = self.est.estimate();
        let gps_lost = self.failsafe == Some(Failsafe::GpsLoss);
        let landing_fs = self.failsafe == Some(Failsafe::LowBattery);
        match c {
            ApCommand::Arm => {
                if self.armed {
                    return Ok(());
                }
                if !e.valid {
                    return Err(ApReject::NotReady);
                }
                if self.failsafe == Some(Failsafe::Crash) {
                    return Err(ApReject::Failsafe(Failsafe::Crash));
                }
                self.armed = true;
                self.mode = ApMode::Idle;
                self.landed = true;
                self.pos_sp = e.pos_ned_m;
                self.yaw_sp = math::euler_angles(&e.att).2;
                self.posvel.reset();
                self.rate.reset();
                self.sat = Saturation::default();
                self.pos_valid = false;
                self.pos_was_valid = false;
                self.pos_last_fail_us = 0;
                Ok(())
            }
            ApCommand::Disarm { force } => {
                if !self.armed {
                    return Ok(());
                }
                if !force && !self.landed {
                    return Err(ApReject::InAir);
                }
                self.disarm();
                Ok(())
            }
            _ if !self.armed => Err(ApReject::NotArmed),
            ApCommand::Land => {
                self.pos_sp = e.pos_ned_m;
                self.mode = ApMode::Land;
                Ok(())
            }
            _ if landing_fs => Err(ApReject::Failsafe(Failsafe::LowBattery)),
            _ if gps_lost => Err(ApReject::Failsafe(Failsafe::GpsLoss)),
            ApCommand::Takeoff { alt_m } => {
                if !alt_m.is_finite() || alt_m <= 0.0 {
                    return Err(ApReject::InvalidParam);
                }
                let base = if self.mode == ApMode::Idle {
                    e.pos_ned_m
                } else {
                    self.pos_sp
                };
                self.pos_sp = Vector3::new(base.x, base.y, -alt_m);
                self.mode = ApMode::Takeoff;
                Ok(())
            }
            ApCommand::Hold => {
                self.pos_sp = e.pos_ned_m;
                self.mode = ApMode::Hold;
                Ok(())
            }
            ApCommand::SetpointPosition { ned_m, yaw_rad } => {
                if !ned_m.iter().all(|v| v.is_finite()) {
                    return Err(ApReject::InvalidParam);
                }
                self.pos_sp = Vector3::from(ned_m);
                if yaw_rad.is_finite() {
                    self.yaw_sp = yaw_rad;
                }
                self.mode = ApMode::Position;
                Ok(())
            }
            ApCommand::SetpointVelocity { ned_mps } => {
                if !ned_mps.iter().all(|v| v.is_finite()) {
                    return Err(ApReject::InvalidParam);
                }
                self.vel_sp_cmd = Vector3::from(ned_mps);
                self.mode = ApMode::Velocity;
                Ok(())
            }
        }
    }

    fn disarm(&mut self) {
        self.armed = false;
        self.mode = ApMode::Disarmed;
        self.landed = true;
        self.out = ActuatorCommand::disarmed(self.mixer.motor_count());
        self.posvel.reset();
        self.rate.reset();
        self.sat = Saturation::default();
    }

    fn due(last: &mut Option<u64>, t_us: u64, hz: f64) -> Option<f64> {
        let period_us = (1e6 / hz.max(1.0)) as u64;
        match *last {
            Some(t0) if t_us < t0 + period_us.saturating_sub(period_us / 10) => None,
            Some(t0) => {
                *last = Some(t_us);
                Some(((t_us - t0) as f64 * 1e-6).min(0.1))
            }
            None => {
                *last = Some(t_us);
                Some(1.0 / hz.max(1.0))
            }
        }
    }

    /// Consumes one sensor frame and returns the motor commands to apply until the next.
    pub fn update(&mut self, s: &SensorFrame) -> ActuatorCommand {
        let t = s.time_us;
        self.now_us = t;
        if let Some(m) = &s.mag {
            self.est.on_mag(t, m);
        }
        if let Some(b) = &s.baro {
            self.est.on_baro(t, b);
        }
        if let Some(g) = &s.gps {
            self.est.on_gps(t, g);
        }
        let Some(imu) = &s.imu else {
            self.est.check_timeouts(t);
            return self.out;
        };
        self.est.set_on_ground(self.landed);
        self.est.on_imu(t, imu);
        self.est.check_timeouts(t);
        let Some(dt_rate) = Self::due(&mut self.last_rate_us, t, self.prm.rate_loop_hz) else {
            return self.out;
        };
        if !self.armed {
            return self.out;
        }
        self.monitor(t, &imu.accel_mps2);
        if !self.armed {
            return self.out;
        }
        let e = self.est.estimate();
        if let Some(dt) = Self::due(&mut self.last_pos_us, t, self.prm.position_loop_hz) {
            self.position_loop(&e, dt, t);
        }
        if Self::due(&mut self.last_att_us, t, self.prm.attitude_loop_hz).is_some() {
            let g = self.prm.estimator.gravity_mps2;
            let (q, thr) = control::thrust_and_attitude(
                &self.prm.control,
                &self.acc_sp,
                self.yaw_sp,
                self.mass_kg,
                g,
                self.mixer.max_total_thrust_n(),
            );
            self.att_sp = q;
            self.thrust_n = thr;
            self.rates_sp = control::attitude_rates(&self.prm.control, &e.att, &self.att_sp);
        }
        if self.landed {
            self.rate.reset();
            self.sat = Saturation::default();
            self.posvel.reset();
            let u = self.mixer.law().u_min();
            let n = self.mixer.motor_count();
            let mut m = [0.0; MAX_MOTORS];
            m[..n].fill(u);
            self.out = ActuatorCommand {
                motors: m,
                count: n,
                armed: true,
            };
            return self.out;
        }
        let tau = self.rate.update(
            &self.prm.control,
            &self.inertia,
            &self.rates_sp,
            &e.rates_radps,
            dt_rate,
            true,
            &self.sat,
        );
        let mut m = [0.0; MAX_MOTORS];
        self.sat = self.mixer.mix(self.thrust_n, &tau, &mut m);
        self.out = ActuatorCommand {
            motors: m,
            count: self.mixer.motor_count(),
            armed: true,
        };
        self.out
    }

    /// Failsafe and land/crash detectors (at the rate-loop rate).
    fn monitor(&mut self, t: u64, accel: &Vector3<f64>) {
        let e = self.est.estimate();
        let flags = *self.est.flags();
        // Crash: tilt or impact.
        let up = e.att.transform_vector(&Vector3::new(0.0, 0.0, -1.0));
        let cos_tilt = (-up.z).clamp(-1.0, 1.0);
        // acos is a library call: skip it when the tilt is clearly below the crash tilt
        // (cos well above its cosine); near the threshold the exact comparison decides.
        let tilted = !self.landed
            && cos_tilt <= self.crash_cos_margin
            && math::acos(cos_tilt) > self.prm.crash_tilt_rad;
        if tilted {
            let since = *self.tilt_since_us.get_or_insert(t);
            if t - since > 300_000 {
                self.failsafe = Some(Failsafe::Crash);
                self.disarm();
                return;
            }
        } else {
            self.tilt_since_us = None;
        }
        let low = -e.pos_ned_m.z < 2.0;
        if low && !flags.is_flagged(Sensor::Accel) && accel.norm() > self.prm.impact_accel_mps2 {
            self.impact_count += 1;
            if self.impact_count >= 3 && !self.landed {
                self.failsafe = Some(Failsafe::Crash);
                self.disarm();
                return;
            }
        } else {
            self.impact_count = 0;
        }
        // Low battery.
        if let Some((v, soc)) = self.battery {
            let cell_low = self
                .prm
                .battery_cells
                .is_some_and(|c| c > 0 && v / f64::from(c) < self.prm.low_battery_cell_v);
            if soc < self.prm.low_battery_soc || cell_low {
                let since = *self.low_batt_since_us.get_or_insert(t);
                if t - since > 1_000_000 && self.failsafe.is_none() && !self.landed {
                    self.failsafe = Some(Failsafe::LowBattery);
                    self.pos_sp = e.pos_ned_m;
                    self.mode = ApMode::Land;
                }
            } else {
                self.low_batt_since_us = None;
            }
        }
        // Position validity as PX4's commander checks it: valid estimate and accuracy below the
        // limit (2.5 times it while valid); invalid at once, valid after 1 s of passing. A
        // position that has not yet been valid is not lost (no fix yet: the position loop flies
        // altitude only, as before a first fix); one that was valid and is no longer is.
        let eph_limit = if self.prm.pos_fs_eph_m < 0.0 {
            f64::INFINITY
        } else if self.pos_valid {
            2.5 * self.prm.pos_fs_eph_m
        } else {
            self.prm.pos_fs_eph_m
        };
        let gps_flagged = flags.is_flagged(Sensor::Gps);
        if !gps_flagged && e.horizontal_valid && e.eph_m < eph_limit {
            if !self.pos_valid && t > self.pos_last_fail_us + 1_000_000 {
                self.pos_valid = true;
                self.pos_was_valid = true;
            }
        } else {
            self.pos_valid = false;
            self.pos_last_fail_us = t;
        }
        // GPS loss: PX4's mode fallback. Take-off, hold and mission need the local position,
        // so do RTL and land; without manual control the fallback ends in descend.
        if (gps_flagged || (self.pos_was_valid && !self.pos_valid))
            && !self.landed
            && matches!(
                self.mode,
                ApMode::Takeoff | ApMode::Hold | ApMode::Position | ApMode::Velocity
            )
        {
            self.failsafe = Some(Failsafe::GpsLoss);
            self.fs_resume = Some((self.mode, self.pos_sp, self.vel_sp_cmd));
            self.mode = ApMode::Descend;
        } else if self.failsafe == Some(Failsafe::GpsLoss)
            && !gps_flagged
            && self.pos_valid
            && self.armed
            && !self.landed
        {
            // The fallback clears with its condition: the mode flown before resumes.
            self.failsafe = None;
            if self.mode == ApMode::Descend
                && let Some((mode, pos_sp, vel_sp)) = self.fs_resume
            {
                self.mode = mode;
                self.pos_sp = pos_sp;
                self.vel_sp_cmd = vel_sp;
            }
            self.fs_resume = None;
        }
        // Landing detection.
        if matches!(self.mode, ApMode::Land | ApMode::Descend) && !self.landed {
            let still = e.vel_ned_mps.z.abs() < 0.25;
            let low_thrust = self.thrust_n < 0.7 * self.hover_thrust_n;
            if still && low_thrust {
                let since = *self.landed_since_us.get_or_insert(t);
                if t - since > 1_000_000 {
                    self.disarm();
                }
            } else {
                self.landed_since_us = None;
            }
        }
    }

    fn position_loop(&mut self, e: &Estimate, dt: f64, _t: u64) {
        let p = &self.prm.control;
        let horizontal_ok = e.horizontal_valid;
        let sp = match self.mode {
            ApMode::Idle | ApMode::Disarmed => OuterSetpoint::Position(self.pos_sp),
            ApMode::Takeoff | ApMode::Hold | ApMode::Position => {
                if horizontal_ok {
                    OuterSetpoint::Position(self.pos_sp)
                } else {
                    OuterSetpoint::Altitude(self.pos_sp.z)
                }
            }
            ApMode::Velocity => {
                if horizontal_ok {
                    OuterSetpoint::Velocity(self.vel_sp_cmd)
                } else {
                    OuterSetpoint::DescendLevel(self.vel_sp_cmd.z)
                }
            }
            ApMode::Descend => OuterSetpoint::DescendLevel(p.land_speed_mps),
            ApMode::Land => {
                if horizontal_ok && self.failsafe != Some(Failsafe::GpsLoss) {
                    OuterSetpoint::Velocity(Vector3::new(
                        (self.pos_sp.x - e.pos_ned_m.x) * p.pos_p_xy,
                        (self.pos_sp.y - e.pos_ned_m.y) * p.pos_p_xy,
                        p.land_speed_mps,
                    ))
                } else {
                    OuterSetpoint::DescendLevel(p.land_speed_mps)
                }
            }
        };
        if self.landed {
            // Take-off starts when the setpoint asks for a climb.
            let climb = match sp {
                OuterSetpoint::Position(t) => t.z < e.pos_ned_m.z - 0.3,
                OuterSetpoint::Altitude(z) => z < e.pos_ned_m.z - 0.3,
                OuterSetpoint::Velocity(v) => v.z < -0.2,
                OuterSetpoint::DescendLevel(vz) => vz < -0.2,
            };
            if climb && !matches!(self.mode, ApMode::Land | ApMode::Descend) {
                self.landed = false;
                self.posvel.reset();
            } else {
                self.acc_sp = Vector3::zeros();
                self.vel_sp_out = Vector3::zeros();
                return;
            }
        }
        let (a, v_sp) = self.posvel.update(p, sp, &e.pos_ned_m, &e.vel_ned_mps, dt);
        self.acc_sp = a;
        self.vel_sp_out = v_sp;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_before_arming_are_rejected() {
        let f = mixer::test_frames::f450();
        let mut ap = Autopilot::new(&f, AutopilotParams::for_frame(&f, &Rates::default(), 9.8));
        assert_eq!(
            ap.command(ApCommand::Takeoff { alt_m: 2.0 }),
            Err(ApReject::NotArmed)
        );
        assert_eq!(ap.command(ApCommand::Arm), Err(ApReject::NotReady));
    }

    #[test]
    fn px4_s_torque_unit_is_its_mix_matrix_through_the_motor_slope_at_hover() {
        let f = mixer::test_frames::f450();
        let m = Mixer::new(&f);
        // PX4's quad X mix (as the HITL ULog ST024 shows it): ±0.707 roll/pitch, ±1 yaw.
        for i in 0..4 {
            let e = m.mix_entries(i);
            assert!(
                (e[1].abs() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
                "{e:?}"
            );
            assert!(
                (e[2].abs() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
                "{e:?}"
            );
            assert!((e[3].abs() - 1.0).abs() < 1e-9, "{e:?}");
        }
        // By hand: hover u from T = ct·(cr·u + wb)² = m·g/4; slope 2·ct·ω·cr; roll torque of
        // one unit = 4 rotors × 0.707 × slope × arm·sin 45°.
        let g = 9.80665;
        let w = (1.515 * g / 4.0 / 1.105e-5_f64).sqrt();
        let slope = 2.0 * 1.105e-5 * w * 1148.0;
        let arm = 0.225 * std::f64::consts::FRAC_1_SQRT_2;
        let roll = 4.0 * std::f64::consts::FRAC_1_SQRT_2 * slope * arm / 0.0211;
        let yaw = 4.0 * slope * (1.779e-7 / 1.105e-5) / 0.0366;
        let k = px4_torque_unit_radps2(&f, g);
        assert!((k.x / roll - 1.0).abs() < 1e-6, "{k} vs {roll}");
        assert!((k.y / (roll * 0.0211 / 0.0219) - 1.0).abs() < 1e-6, "{k}");
        assert!((k.z / yaw - 1.0).abs() < 1e-6, "{k} vs {yaw}");
    }

    #[test]
    fn px4_names_set_the_matching_parameters() {
        let f = mixer::test_frames::f450();
        let base = AutopilotParams::for_frame(&f, &Rates::default(), 9.8);
        let k = px4_torque_unit_radps2(&f, 9.8);
        let mut p = base.clone();
        let set: std::collections::BTreeMap<String, f64> = [
            ("MC_ROLLRATE_P", 0.15),
            ("MC_PITCHRATE_I", 0.2),
            ("MC_YAWRATE_D", 0.001),
            ("MC_DTERM_CUTOFF", 0.0),
            ("IMU_GYRO_CUTOFF", 80.0),
            ("MC_YAW_P", 2.0),
            ("MPC_TILTMAX_AIR", 45.0),
            ("EKF2_GPS_P_GATE", 3.0),
            ("EKF2_GPS_V_GATE", 4.0),
            ("EKF2_NOAID_TOUT", 2_500_000.0),
            ("COM_POS_FS_EPH", 8.0),
        ]
        .into_iter()
        .map(|(n, v)| (n.to_string(), v))
        .collect();
        p.apply_px4_params(&f, &set);
        assert_eq!(p.control.rate_p[0], 0.15 * k.x);
        assert_eq!(p.control.rate_p[1], base.control.rate_p[1]);
        assert_eq!(p.control.rate_i[1], 0.2 * k.y);
        assert_eq!(p.control.rate_d[2], 0.001 * k.z);
        assert_eq!(p.control.dgyro_cutoff_hz, 0.0);
        assert_eq!(p.estimator.gyro_cutoff_hz, 80.0);
        assert_eq!(p.control.att_p, [6.5, 6.5, 2.0]);
        assert!((p.control.tilt_max_rad - 45f64.to_radians()).abs() < 1e-15);
        assert_eq!(p.estimator.gps_pos_gate_sigma, 3.0);
        assert_eq!(p.estimator.gps_vel_gate_sigma, 4.0);
        assert!((p.estimator.noaid_timeout_s - 2.5).abs() < 1e-12, "µs to s");
        assert_eq!(p.pos_fs_eph_m, 8.0);
        // PX4's defaults are the built-in's.
        assert_eq!(base.estimator.gps_pos_gate_sigma, 5.0);
        assert_eq!(base.estimator.gps_vel_gate_sigma, 5.0);
        assert_eq!(base.estimator.noaid_timeout_s, 5.0);
        assert_eq!(base.estimator.gps_reset_timeout_s, 7.0);
        assert_eq!(base.pos_fs_eph_m, 5.0);
        // The built-in's own defaults, in PX4's units on this frame (docs/sensor-faults.md).
        let px4 = |v: f64, k: f64| (v / k * 1e4).round() / 1e4;
        assert_eq!(px4(base.control.rate_p[0], k.x), 0.0702);
        assert_eq!(px4(base.control.rate_i[0], k.x), 0.0561);
        assert_eq!(px4(base.control.rate_d[0], k.x), 0.0008);
        assert_eq!(px4(base.control.rate_p[2], k.z), 0.5102);
        assert_eq!(px4(base.control.rate_i[2], k.z), 0.2551);
    }

    #[test]
    fn the_hover_command_follows_the_motor_law() {
        let f = mixer::test_frames::f450();
        let ap = Autopilot::new(
            &f,
            AutopilotParams::for_frame(&f, &Rates::default(), 9.80162),
        );
        assert!((ap.hover_command() - 0.628).abs() < 0.002);
    }
}
