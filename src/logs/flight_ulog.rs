//! A flight's trace as a PX4 ULog (`OUT/flights/CASE.ulg`), so the tools of the field
//! (pyulog, PlotJuggler, Flight Review) open rflysat's flights like PX4's.
//!
//! [`FlightUlogSink`] is a [`TraceSink`]: it writes each trace row and event as it streams
//! past (nothing of the flight is kept), to `PATH.partial`, renamed to `PATH` when the flight
//! ends, so a file under its final name is always complete. Topics carry PX4's names and
//! field names where they mean the same thing (units SI, NED / FRD, PX4's conventions):
//!
//! | topic | what | rate |
//! |---|---|---|
//! | `vehicle_local_position_groundtruth`, `vehicle_attitude_groundtruth`, `vehicle_angular_velocity_groundtruth` | the simulator's truth (what the assessment reads) | every trace row |
//! | `vehicle_local_position` (x y z vx vy vz heading, validity flags), `vehicle_attitude` (q, w first) | the autopilot's estimate | ≤ [`ULOG_HZ`] |
//! | `vehicle_angular_velocity` (`xyz`), `sensor_combined` (`gyro_rad`, `accelerometer_m_s2`) | the IMU as the autopilot received it (noise and sensor faults included) | ≤ [`ULOG_HZ`] |
//! | `vehicle_local_position_setpoint` (x y z) | the autopilot's position setpoint (NaN where the mode has none) | ≤ [`ULOG_HZ`] |
//! | `actuator_outputs` (`noutputs`, `output[16]`) | motor commands, normalised 0–1 (not PWM) | ≤ [`ULOG_HZ`] |
//! | `rflysat_rotor_speed` (`rotor_speed_radps[8]`) | true rotor speeds | ≤ [`ULOG_HZ`] |
//! | `battery_status` (`voltage_v`, `remaining` 0–1, `connected`) | battery | 10 Hz |
//! | `vehicle_status` (`arming_state` 1 standby / 2 armed, `nav_state`, `failsafe`) | on every change | |
//! | `vehicle_command` (`command` 400, `param1` 1 arm / 0 disarm) | arming | on the event |
//! | `rflysat_fault` (`fault_mask` of active slots, `slot`, `active`) | each injection and clearing | on the event |
//! | `rflysat_failsafe` (`count` so far) | each failsafe the autopilot took | on the event |
//! | `rflysat_ground_contact` (`on_ground`) | the simulator's ground contact | on every change |
//! | `rflysat_assessment` (`vel_ned_m_s`, and those of `pos_ned_m`, `rates_rad_s`, `pos_dev_m`, `vel_dev_m_s` the campaign's indicators read; all `double[3]`) | the per-case assessment's input rows (true velocity, position and body rates, deviations from the mission's commanded path and motion), exactly as the flight recorded them | the recording rate (`rflysat_recording_hz`), from the arm to the fall or the end |
//!
//! With those rows `rflysat assess FILE.ulg` scores the flight on the very samples the flight
//! was scored on, so it gives the flight's own outcome: profust's score depends on the
//! sampling (its errors are differences of pair means of consecutive rows), and the truth
//! topics come at the trace rate, not the recording rate. The injection row is the last row
//! at or before the injection's time. A log without the rows (PX4's) is scored on its truth
//! topics as logged.
//!
//! The definitions state what the flight was (info messages): `rflysat_case` (the case id),
//! `rflysat_catalog` (the campaign's fault catalog, as the campaign names it),
//! `rflysat_mass_kg` (the vehicle's take-off mass, `double`), `rflysat_recording_hz` (the
//! rate of the `rflysat_assessment` rows, `double`) and one multi-info
//! `rflysat_fault_id` per injected catalog fault, in the case's fault order (the ID in
//! decimal, as the catalogs write it), so `rflysat assess` finds each fault's catalog entry
//! (its penalty k) and the mass of the fall energy from the log alone.
//!
//! Every trace event is also a logged string (`event: detail`), fault injections and
//! failsafes at warning level. The file's start time is 0 and timestamps are µs since the
//! start of the flight: the bytes depend only on the flight, never on the clock.
//!
//! `nav_state` follows PX4's numbering: take-off 17 (AUTO_TAKEOFF), hold and the idle/disarmed
//! states 4 (AUTO_LOITER), position/velocity control by the mission 14 (OFFBOARD), land 18
//! (AUTO_LAND), the position-loss failsafe's descend 12 (DESCEND).

use super::ulog_write::{Level, Record, UlogWriter};
use crate::autopilot::ApMode;
use crate::basics::math;
use crate::campaign::{Indicator, Quantity, Reference};
use crate::signals::MAX_MOTORS;
use crate::trace::{AssessmentRow, EventKind, TraceEvent, TraceRow, TraceSink};
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

/// Highest rate (Hz) of the estimate, sensor and actuator topics (truth topics follow every
/// trace row).
pub const ULOG_HZ: f64 = 50.0;
/// Rate of `battery_status`, Hz.
pub const BATTERY_HZ: f64 = 10.0;

/// PX4 `arming_state` values.
pub const ARMING_STATE_STANDBY: u8 = 1;
pub const ARMING_STATE_ARMED: u8 = 2;
/// PX4 `nav_state` values used here.
pub const NAV_AUTO_LOITER: u8 = 4;
pub const NAV_OFFBOARD: u8 = 14;
pub const NAV_AUTO_TAKEOFF: u8 = 17;
pub const NAV_AUTO_LAND: u8 = 18;
pub const NAV_DESCEND: u8 = 12;

/// PX4 `nav_state` of an autopilot mode code ([`ApMode::code`]).
pub fn nav_state_of(mode_code: u8) -> u8 {
    const MODES: [(ApMode, u8); 8] = [
        (ApMode::Disarmed, NAV_AUTO_LOITER),
        (ApMode::Idle, NAV_AUTO_LOITER),
        (ApMode::Takeoff, NAV_AUTO_TAKEOFF),
        (ApMode::Hold, NAV_AUTO_LOITER),
        (ApMode::Position, NAV_OFFBOARD),
        (ApMode::Velocity, NAV_OFFBOARD),
        (ApMode::Land, NAV_AUTO_LAND),
        (ApMode::Descend, NAV_DESCEND),
    ];
    MODES
        .iter()
        .find(|(m, _)| m.code() == mode_code)
        .map_or(NAV_AUTO_LOITER, |(_, n)| *n)
}

const POSITION_FIELDS: [(&str, &str); 11] = [
    ("float", "x"),
    ("float", "y"),
    ("float", "z"),
    ("float", "vx"),
    ("float", "vy"),
    ("float", "vz"),
    ("float", "heading"),
    ("bool", "xy_valid"),
    ("bool", "z_valid"),
    ("bool", "v_xy_valid"),
    ("bool", "v_z_valid"),
];

/// Subscription ids, in the order they are declared.
struct Ids {
    lpos: u16,
    lpos_gt: u16,
    att: u16,
    att_gt: u16,
    angvel: u16,
    angvel_gt: u16,
    sensors: u16,
    setpoint: u16,
    outputs: u16,
    rotors: u16,
    battery: u16,
    status: u16,
    command: u16,
    fault: u16,
    failsafe: u16,
    ground: u16,
    assessment: u16,
}

/// Which series of the assessment's input rows a flight's ULog keeps besides the velocity
/// (which FallVel always reads): those the campaign's indicators read, so a log holds no
/// column its own assessment does not use (a full row is 15 doubles at 125 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AssessmentColumns {
    pub pos: bool,
    pub rates: bool,
    pub pos_dev: bool,
    pub vel_dev: bool,
}

impl AssessmentColumns {
    /// The columns `indicators` read.
    pub fn for_indicators(indicators: &[Indicator]) -> AssessmentColumns {
        let mut c = AssessmentColumns::default();
        for i in indicators {
            match (i.quantity, i.reference) {
                (Quantity::Ang, _) => c.rates = true,
                (Quantity::Pos, Reference::Target) => c.pos = true,
                (Quantity::Pos, Reference::Mission) => c.pos_dev = true,
                (Quantity::Vel, Reference::Mission) => c.vel_dev = true,
                (Quantity::Vel, Reference::Target) => {}
            }
        }
        c
    }

    /// Whether these columns hold everything `other` needs.
    pub fn covers(&self, other: &AssessmentColumns) -> bool {
        (self.pos || !other.pos)
            && (self.rates || !other.rates)
            && (self.pos_dev || !other.pos_dev)
            && (self.vel_dev || !other.vel_dev)
    }
}

/// What a flight's ULog states about the flight (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct FlightInfo {
    pub case_id: String,
    /// The campaign's fault catalog (built-in name or path, as the campaign gives it).
    pub catalog: String,
    /// The IDs of the case's catalog faults, in the case's fault order (kind faults have none).
    pub fault_ids: Vec<crate::fault::FaultId>,
    /// Take-off mass (kg).
    pub mass_kg: f64,
    /// The rate the outcome records its assessment rows at (Hz,
    /// `crate::flight::outcome::OutcomeParams::recording_hz`).
    pub recording_hz: f64,
    /// The assessment rows' columns to keep.
    pub columns: AssessmentColumns,
}

fn declare<W: io::Write>(w: &mut UlogWriter<W>, flight: &FlightInfo) -> io::Result<Ids> {
    w.info("sys_name", "rflysat")?;
    w.info("ver_sw", env!("CARGO_PKG_VERSION"))?;
    w.info_u32("ver_sw_release", release_number(env!("CARGO_PKG_VERSION")))?;
    w.info("ver_hw", "RFLYSAT_SIL")?;
    w.info("rflysat_case", &flight.case_id)?;
    w.info("rflysat_catalog", &flight.catalog)?;
    w.info_f64("rflysat_mass_kg", flight.mass_kg)?;
    w.info_f64("rflysat_recording_hz", flight.recording_hz)?;
    for id in &flight.fault_ids {
        w.multi_info("rflysat_fault_id", &id.to_string())?;
    }
    w.format("vehicle_local_position", &POSITION_FIELDS)?;
    w.format("vehicle_local_position_groundtruth", &POSITION_FIELDS)?;
    let q = [("float[4]", "q")];
    w.format("vehicle_attitude", &q)?;
    w.format("vehicle_attitude_groundtruth", &q)?;
    let xyz = [("float[3]", "xyz")];
    w.format("vehicle_angular_velocity", &xyz)?;
    w.format("vehicle_angular_velocity_groundtruth", &xyz)?;
    w.format(
        "sensor_combined",
        &[("float[3]", "gyro_rad"), ("float[3]", "accelerometer_m_s2")],
    )?;
    w.format(
        "vehicle_local_position_setpoint",
        &[("float", "x"), ("float", "y"), ("float", "z")],
    )?;
    w.format(
        "actuator_outputs",
        &[("uint32_t", "noutputs"), ("float[16]", "output")],
    )?;
    w.format("rflysat_rotor_speed", &[("float[8]", "rotor_speed_radps")])?;
    w.format(
        "battery_status",
        &[
            ("float", "voltage_v"),
            ("float", "remaining"),
            ("bool", "connected"),
        ],
    )?;
    w.format(
        "vehicle_status",
        &[
            ("uint8_t", "arming_state"),
            ("uint8_t", "nav_state"),
            ("bool", "failsafe"),
        ],
    )?;
    w.format(
        "vehicle_command",
        &[
            ("float", "param1"),
            ("float", "param2"),
            ("float", "param3"),
            ("float", "param4"),
            ("float", "param5"),
            ("float", "param6"),
            ("float", "param7"),
            ("uint32_t", "command"),
        ],
    )?;
    w.format(
        "rflysat_fault",
        &[
            ("uint32_t", "fault_mask"),
            ("uint8_t", "slot"),
            ("bool", "active"),
        ],
    )?;
    w.format("rflysat_failsafe", &[("uint8_t", "count")])?;
    w.format("rflysat_ground_contact", &[("bool", "on_ground")])?;
    let c = flight.columns;
    let columns: Vec<(&str, &str)> = [
        (true, "vel_ned_m_s"),
        (c.pos, "pos_ned_m"),
        (c.rates, "rates_rad_s"),
        (c.pos_dev, "pos_dev_m"),
        (c.vel_dev, "vel_dev_m_s"),
    ]
    .into_iter()
    .filter(|(keep, _)| *keep)
    .map(|(_, name)| ("double[3]", name))
    .collect();
    w.format("rflysat_assessment", &columns)?;
    Ok(Ids {
        lpos: w.subscribe("vehicle_local_position", 0)?,
        lpos_gt: w.subscribe("vehicle_local_position_groundtruth", 0)?,
        att: w.subscribe("vehicle_attitude", 0)?,
        att_gt: w.subscribe("vehicle_attitude_groundtruth", 0)?,
        angvel: w.subscribe("vehicle_angular_velocity", 0)?,
        angvel_gt: w.subscribe("vehicle_angular_velocity_groundtruth", 0)?,
        sensors: w.subscribe("sensor_combined", 0)?,
        setpoint: w.subscribe("vehicle_local_position_setpoint", 0)?,
        outputs: w.subscribe("actuator_outputs", 0)?,
        rotors: w.subscribe("rflysat_rotor_speed", 0)?,
        battery: w.subscribe("battery_status", 0)?,
        status: w.subscribe("vehicle_status", 0)?,
        command: w.subscribe("vehicle_command", 0)?,
        fault: w.subscribe("rflysat_fault", 0)?,
        failsafe: w.subscribe("rflysat_failsafe", 0)?,
        ground: w.subscribe("rflysat_ground_contact", 0)?,
        assessment: w.subscribe("rflysat_assessment", 0)?,
    })
}

/// PX4's release number encoding, `0xMMmmppTT` (type 0xFF = release), of `major.minor.patch`.
fn release_number(version: &str) -> u32 {
    let mut parts = version
        .split(['.', '-', '+'])
        .map(|p| p.parse::<u32>().unwrap_or(0).min(255));
    let (a, b, c) = (
        parts.next().unwrap_or(0),
        parts.next().unwrap_or(0),
        parts.next().unwrap_or(0),
    );
    (a << 24) | (b << 16) | (c << 8) | 0xFF
}

/// Quaternion (w, x, y, z) of roll, pitch, yaw (Z-Y-X), body FRD → NED.
fn quaternion(e: &[f64; 3]) -> [f64; 4] {
    let (sr, cr) = math::sin_cos(e[0] / 2.0);
    let (sp, cp) = math::sin_cos(e[1] / 2.0);
    let (sy, cy) = math::sin_cos(e[2] / 2.0);
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

fn us(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e6).round() as u64
}

/// Writes a flight's trace as a ULog at `path` (see the module documentation).
pub struct FlightUlogSink {
    path: PathBuf,
    partial: PathBuf,
    w: Option<UlogWriter<BufWriter<File>>>,
    ids: Option<Ids>,
    rec: Record,
    next_fast_t: f64,
    next_battery_t: f64,
    armed: bool,
    failsafes: u8,
    fault_mask: u32,
    last_mode: u8,
    status_written: Option<(u8, u8, bool)>,
    on_ground: Option<bool>,
    columns: AssessmentColumns,
    error: Option<io::Error>,
}

impl FlightUlogSink {
    /// Creates `path`'s directory and starts writing `path.partial` for the flight `info`
    /// describes.
    pub fn create(path: &Path, info: &FlightInfo) -> io::Result<FlightUlogSink> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let mut partial = path.as_os_str().to_owned();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let file = File::create(&partial)?;
        let mut w = UlogWriter::new(BufWriter::with_capacity(64 * 1024, file), 0)?;
        let ids = declare(&mut w, info)?;
        Ok(FlightUlogSink {
            path: path.to_path_buf(),
            partial,
            w: Some(w),
            ids: Some(ids),
            rec: Record::default(),
            next_fast_t: 0.0,
            next_battery_t: 0.0,
            armed: false,
            failsafes: 0,
            fault_mask: 0,
            last_mode: ApMode::Disarmed.code(),
            status_written: None,
            on_ground: None,
            columns: info.columns,
            error: None,
        })
    }

    fn status(&mut self, t_s: f64) -> io::Result<()> {
        let now = (
            if self.armed {
                ARMING_STATE_ARMED
            } else {
                ARMING_STATE_STANDBY
            },
            nav_state_of(self.last_mode),
            self.failsafes > 0,
        );
        if self.status_written == Some(now) {
            return Ok(());
        }
        self.status_written = Some(now);
        let (Some(w), Some(ids)) = (self.w.as_mut(), self.ids.as_ref()) else {
            return Ok(());
        };
        self.rec.start(us(t_s)).u8(now.0).u8(now.1).bool(now.2);
        w.data(ids.status, &self.rec)
    }

    fn write_row(&mut self, r: &TraceRow) -> io::Result<()> {
        self.last_mode = r.mode;
        self.status(r.t_s)?;
        let (Some(w), Some(ids)) = (self.w.as_mut(), self.ids.as_ref()) else {
            return Ok(());
        };
        let t = us(r.t_s);
        let rec = &mut self.rec;
        if self.on_ground != Some(r.on_ground) {
            self.on_ground = Some(r.on_ground);
            rec.start(t).bool(r.on_ground);
            w.data(ids.ground, rec)?;
        }
        let position = |rec: &mut Record, p: &[f64; 3], v: &[f64; 3], heading: f64| {
            rec.start(t)
                .f32s(p)
                .f32s(v)
                .f32(heading)
                .bool(true)
                .bool(true)
                .bool(true)
                .bool(true);
        };
        position(rec, &r.pos_ned_m, &r.vel_ned_mps, r.euler_rad[2]);
        w.data(ids.lpos_gt, rec)?;
        rec.start(t).f32s(&quaternion(&r.euler_rad));
        w.data(ids.att_gt, rec)?;
        rec.start(t).f32s(&r.rates_radps);
        w.data(ids.angvel_gt, rec)?;
        if r.t_s + 1e-9 >= self.next_fast_t {
            self.next_fast_t = r.t_s + 1.0 / ULOG_HZ;
            position(
                rec,
                &r.est_pos_ned_m,
                &r.est_vel_ned_mps,
                r.est_euler_rad[2],
            );
            w.data(ids.lpos, rec)?;
            rec.start(t).f32s(&quaternion(&r.est_euler_rad));
            w.data(ids.att, rec)?;
            rec.start(t).f32s(&r.sensor_gyro_radps);
            w.data(ids.angvel, rec)?;
            rec.start(t)
                .f32s(&r.sensor_gyro_radps)
                .f32s(&r.sensor_accel_mps2);
            w.data(ids.sensors, rec)?;
            rec.start(t).f32s(&r.sp_pos_ned_m);
            w.data(ids.setpoint, rec)?;
            let n = r.motor_count.min(MAX_MOTORS);
            rec.start(t).u32(n as u32).f32s(&r.motor_cmd[..n]);
            for _ in n..16 {
                rec.f32(0.0);
            }
            w.data(ids.outputs, rec)?;
            rec.start(t).f32s(&r.rotor_speed_radps[..n]);
            for _ in n..8 {
                rec.f32(0.0);
            }
            w.data(ids.rotors, rec)?;
        }
        if r.t_s + 1e-9 >= self.next_battery_t {
            self.next_battery_t = r.t_s + 1.0 / BATTERY_HZ;
            rec.start(t).f32(r.battery_v).f32(r.battery_soc).bool(true);
            w.data(ids.battery, rec)?;
        }
        Ok(())
    }

    fn write_event(&mut self, ev: &TraceEvent) -> io::Result<()> {
        let t = us(ev.t_s);
        match &ev.kind {
            EventKind::Armed | EventKind::Disarmed => {
                self.armed = matches!(ev.kind, EventKind::Armed);
                if let (Some(w), Some(ids)) = (self.w.as_mut(), self.ids.as_ref()) {
                    let p1 = if self.armed { 1.0 } else { 0.0 };
                    self.rec
                        .start(t)
                        .f32s(&[p1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
                        .u32(400);
                    w.data(ids.command, &self.rec)?;
                }
                self.status(ev.t_s)?;
            }
            EventKind::FaultInjected { slot, .. } | EventKind::FaultCleared { slot } => {
                let active = matches!(ev.kind, EventKind::FaultInjected { .. });
                let bit = 1u32.checked_shl(*slot as u32).unwrap_or(0);
                if active {
                    self.fault_mask |= bit;
                } else {
                    self.fault_mask &= !bit;
                }
                if let (Some(w), Some(ids)) = (self.w.as_mut(), self.ids.as_ref()) {
                    self.rec
                        .start(t)
                        .u32(self.fault_mask)
                        .u8((*slot).min(255) as u8)
                        .bool(active);
                    w.data(ids.fault, &self.rec)?;
                }
            }
            EventKind::Failsafe { .. } | EventKind::AutopilotFailsafe { .. } => {
                self.failsafes = self.failsafes.saturating_add(1);
                if let (Some(w), Some(ids)) = (self.w.as_mut(), self.ids.as_ref()) {
                    self.rec.start(t).u8(self.failsafes);
                    w.data(ids.failsafe, &self.rec)?;
                }
                self.status(ev.t_s)?;
            }
            _ => {}
        }
        let level = match ev.kind {
            EventKind::FaultInjected { .. }
            | EventKind::Failsafe { .. }
            | EventKind::AutopilotFailsafe { .. }
            | EventKind::FaultDetected { .. }
            | EventKind::AutopilotDetected { .. }
            | EventKind::CommandRejected { .. } => Level::Warning,
            EventKind::FallDetected { .. } | EventKind::GroundImpact { .. } => Level::Critical,
            _ => Level::Info,
        };
        let detail = ev.kind.detail();
        let text = if detail.is_empty() {
            format!("rflysat: {}", ev.kind.name())
        } else {
            format!("rflysat: {}: {detail}", ev.kind.name())
        };
        if let Some(w) = self.w.as_mut() {
            w.log(level, t, &text)?;
        }
        Ok(())
    }
}

impl TraceSink for FlightUlogSink {
    fn row(&mut self, row: &TraceRow) {
        if self.error.is_none()
            && let Err(e) = self.write_row(row)
        {
            self.error = Some(e);
        }
    }

    fn event(&mut self, ev: &TraceEvent) {
        if self.error.is_none()
            && let Err(e) = self.write_event(ev)
        {
            self.error = Some(e);
        }
    }

    fn assessment_row(&mut self, row: &AssessmentRow) {
        if self.error.is_some() {
            return;
        }
        let (Some(w), Some(ids)) = (self.w.as_mut(), self.ids.as_ref()) else {
            return;
        };
        let c = self.columns;
        self.rec.start(us(row.t_s)).f64s(&row.vel_ned_mps);
        for (keep, v) in [
            (c.pos, &row.pos_ned_m),
            (c.rates, &row.rates_radps),
            (c.pos_dev, &row.pos_dev_m),
            (c.vel_dev, &row.vel_dev_mps),
        ] {
            if keep {
                self.rec.f64s(v);
            }
        }
        if let Err(e) = w.data(ids.assessment, &self.rec) {
            self.error = Some(e);
        }
    }

    fn finish(&mut self) -> io::Result<()> {
        if let Some(e) = self.error.take() {
            let _ = std::fs::remove_file(&self.partial);
            return Err(e);
        }
        let Some(mut w) = self.w.take() else {
            return Ok(());
        };
        w.sync()?;
        let file = w.finish()?.into_inner().map_err(|e| e.into_error())?;
        drop(file);
        std::fs::rename(&self.partial, &self.path)
    }
}

impl Drop for FlightUlogSink {
    /// A flight that never finished leaves no file under the final name.
    fn drop(&mut self) {
        if self.w.is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quaternion_of_a_yaw_is_a_rotation_about_down() {
        let q = quaternion(&[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[0] - h).abs() < 1e-12 && q[1].abs() < 1e-12 && (q[3] - h).abs() < 1e-12);
    }

    #[test]
    fn versions_are_encoded_as_px4_release_numbers() {
        assert_eq!(release_number("1.15.2"), 0x010F_02FF);
        assert_eq!(release_number("0.1.0-dev"), 0x0001_00FF);
    }

    #[test]
    fn modes_map_onto_px4_nav_states() {
        assert_eq!(nav_state_of(ApMode::Land.code()), NAV_AUTO_LAND);
        assert_eq!(nav_state_of(ApMode::Takeoff.code()), NAV_AUTO_TAKEOFF);
        assert_eq!(nav_state_of(ApMode::Position.code()), NAV_OFFBOARD);
        assert_eq!(nav_state_of(ApMode::Descend.code()), NAV_DESCEND);
    }
}
