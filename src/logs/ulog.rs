//! PX4 ULog reader: the handful of topics the offline assessment needs, as time series on the
//! log's own time axis (PX4 boot clock, seconds).
//!
//! Reading streams the file once through `px4-ulog` and decodes only the fields named here,
//! whatever their stored type (PX4 changed several field types between releases). A damaged
//! or truncated file keeps everything read before the damage; [`UlogFlight::damage`] says
//! what broke, so callers can refuse it with a clear message or use the readable prefix.

use super::LogError;
use px4_ulog::stream_parser::model::{Completeness, FlattenedFieldType, FlattenedFormat};
use px4_ulog::stream_parser::{Message, SimpleCallbackResult, read_file_with_simple_callback};
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// MAVLink command id of the fault-injection marker (`MAV_CMD_DO_SET_PARAMETER`, sent with
/// all parameters 999 by RflySim's `FaultInject`).
pub const CMD_FAULT_MARKER: u32 = 183;
/// `MAV_CMD_COMPONENT_ARM_DISARM` (param1 = 1 arm, 0 disarm).
pub const CMD_ARM_DISARM: u32 = 400;
/// `MAV_CMD_DO_SET_MODE`.
pub const CMD_SET_MODE: u32 = 176;

/// Estimated local position and velocity (`vehicle_local_position`), NED, m and m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalPosition {
    pub t_s: f64,
    pub pos_ned_m: [f64; 3],
    pub vel_ned_mps: [f64; 3],
}

/// One `vehicle_command` message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub t_s: f64,
    pub command: u32,
    /// param1 … param7.
    pub params: [f64; 7],
}

impl Command {
    /// RflySim's fault-injection marker: command 183 with param1 = 999.
    pub fn is_fault_marker(&self) -> bool {
        self.command == CMD_FAULT_MARKER && self.params[0] == 999.0
    }

    /// An arm command (400 with param1 = 1).
    pub fn is_arm(&self) -> bool {
        self.command == CMD_ARM_DISARM && self.params[0] == 1.0
    }

    /// A disarm command (400 with param1 = 0).
    pub fn is_disarm(&self) -> bool {
        self.command == CMD_ARM_DISARM && self.params[0] == 0.0
    }
}

/// One `vehicle_status` message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    pub t_s: f64,
    /// PX4 `arming_state` (2 = armed).
    pub arming_state: u8,
    /// PX4 `nav_state` (e.g. 14 offboard, 18 land, 5 hold after a failsafe).
    pub nav_state: u8,
    /// PX4 `failsafe` flag (false where the log has no such field).
    pub failsafe: bool,
}

/// A three-component sample on the log's time axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample3 {
    pub t_s: f64,
    pub v: [f64; 3],
}

/// One `sensor_combined` message: accelerometer and gyroscope as the autopilot used them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuRecord {
    pub t_s: f64,
    pub accel_mps2: [f64; 3],
    pub gyro_radps: [f64; 3],
}

/// One `battery_status` message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    pub t_s: f64,
    pub voltage_v: f64,
    /// Remaining charge 0–1 (negative where the firmware does not estimate it).
    pub remaining: f64,
}

/// What was read from one ULog.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UlogFlight {
    pub path: PathBuf,
    /// Every topic that had at least one data message (name, sorted).
    pub topics: Vec<String>,
    pub local_position: Vec<LocalPosition>,
    /// Position setpoint NED (m) from `vehicle_local_position_setpoint` or `trajectory_setpoint`.
    pub position_setpoint: Vec<Sample3>,
    /// Attitude quaternion (w, x, y, z), body FRD → NED.
    pub attitude: Vec<(f64, [f64; 4])>,
    /// Body rates FRD (rad/s): `vehicle_angular_velocity`, else `sensor_combined.gyro_rad`.
    pub rates: Vec<Sample3>,
    /// Name of the topic `rates` came from.
    pub rates_source: Option<&'static str>,
    /// `sensor_combined` instance 0 as logged: accelerometer (m/s²) and gyroscope (rad/s),
    /// body FRD — the sensor stream the estimator consumed.
    pub imu: Vec<ImuRecord>,
    /// `vehicle_magnetometer` instance 0 (gauss, body FRD).
    pub mag: Vec<Sample3>,
    /// `actuator_outputs` instance 0: the used outputs of each message.
    pub actuator_outputs: Vec<(f64, Vec<f64>)>,
    pub battery: Vec<Battery>,
    pub commands: Vec<Command>,
    pub status: Vec<Status>,
    /// Where position, attitude and rates came from: `groundtruth` (the
    /// `*_groundtruth` topics of a simulated flight, preferred when logged) or `estimate`.
    pub truth_source: &'static str,
    /// Injections a log written by rflysat states (`rflysat_fault` with `active`), s.
    pub fault_injections: Vec<f64>,
    /// Failsafes a log written by rflysat states (`rflysat_failsafe`), s.
    pub failsafe_events: Vec<f64>,
    /// Ground contact changes a log written by rflysat states (`rflysat_ground_contact`).
    pub ground_contact: Vec<(f64, bool)>,
    /// `None` for a complete file; otherwise what broke (the data above is what preceded it).
    pub damage: Option<String>,
}

impl UlogFlight {
    /// The first injection: rflysat's own `rflysat_fault` record if the log has one, else
    /// the first fault-injection marker (`vehicle_command` 183, param1 999).
    pub fn fault_marker_t_s(&self) -> Option<f64> {
        self.fault_injections.first().copied().or_else(|| {
            self.commands
                .iter()
                .find(|c| c.is_fault_marker())
                .map(|c| c.t_s)
        })
    }

    /// Whether the log was written by rflysat (it states its injections and failsafes in
    /// `rflysat_fault` / `rflysat_failsafe`).
    pub fn states_own_events(&self) -> bool {
        self.topics
            .iter()
            .any(|t| t == "rflysat_fault" || t == "rflysat_failsafe")
    }

    /// The first arm command.
    pub fn first_arm_t_s(&self) -> Option<f64> {
        self.commands.iter().find(|c| c.is_arm()).map(|c| c.t_s)
    }

    /// First and last time stamps of the local position (the flight's time span).
    pub fn span_s(&self) -> Option<(f64, f64)> {
        Some((
            self.local_position.first()?.t_s,
            self.local_position.last()?.t_s,
        ))
    }

    /// One line summarising what was read (for damage reports).
    pub fn summary(&self) -> String {
        let span = match self.span_s() {
            Some((a, b)) => format!("{:.3}–{:.3} s", a, b),
            None => "no time span".to_string(),
        };
        format!(
            "{} topics, {} local-position samples ({span}), {} commands",
            self.topics.len(),
            self.local_position.len(),
            self.commands.len()
        )
    }

    /// Fails on a damaged file, naming the file, what broke and what could be read.
    pub fn require_complete(&self) -> Result<(), LogError> {
        match &self.damage {
            None => Ok(()),
            Some(d) => Err(LogError::new(
                &self.path,
                format!("{d}; readable before the damage: {}", self.summary()),
            )),
        }
    }
}

/// Which decoded record a topic feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sink {
    LocalPosition,
    LocalPositionGt,
    AttitudeGt,
    AngularVelocityGt,
    RflysatFault,
    RflysatFailsafe,
    RflysatGround,
    LocalPositionSetpoint,
    TrajectorySetpoint,
    Attitude,
    AngularVelocity,
    SensorCombined,
    Magnetometer,
    ActuatorOutputs,
    Battery,
    Command,
    Status,
}

/// The fields of each topic, in the order the record is filled. Alternatives are separated
/// by `|` (first present wins). Missing fields decode as NaN.
fn topic_fields(topic: &str) -> Option<(Sink, Vec<&'static str>)> {
    let f = |s: &[&'static str]| s.to_vec();
    Some(match topic {
        "vehicle_local_position" => (Sink::LocalPosition, f(&["x", "y", "z", "vx", "vy", "vz"])),
        "vehicle_local_position_groundtruth" => {
            (Sink::LocalPositionGt, f(&["x", "y", "z", "vx", "vy", "vz"]))
        }
        "vehicle_attitude_groundtruth" => (Sink::AttitudeGt, f(&["q[0]", "q[1]", "q[2]", "q[3]"])),
        "vehicle_angular_velocity_groundtruth" => {
            (Sink::AngularVelocityGt, f(&["xyz[0]", "xyz[1]", "xyz[2]"]))
        }
        "rflysat_fault" => (Sink::RflysatFault, f(&["active"])),
        "rflysat_failsafe" => (Sink::RflysatFailsafe, f(&["count"])),
        "rflysat_ground_contact" => (Sink::RflysatGround, f(&["on_ground"])),
        "vehicle_local_position_setpoint" => (Sink::LocalPositionSetpoint, f(&["x", "y", "z"])),
        "trajectory_setpoint" => (
            Sink::TrajectorySetpoint,
            f(&["x|position[0]", "y|position[1]", "z|position[2]"]),
        ),
        "vehicle_attitude" => (Sink::Attitude, f(&["q[0]", "q[1]", "q[2]", "q[3]"])),
        "vehicle_angular_velocity" => (Sink::AngularVelocity, f(&["xyz[0]", "xyz[1]", "xyz[2]"])),
        "sensor_combined" => (
            Sink::SensorCombined,
            f(&[
                "gyro_rad[0]",
                "gyro_rad[1]",
                "gyro_rad[2]",
                "accelerometer_m_s2[0]",
                "accelerometer_m_s2[1]",
                "accelerometer_m_s2[2]",
            ]),
        ),
        "vehicle_magnetometer" => (
            Sink::Magnetometer,
            f(&[
                "magnetometer_ga[0]",
                "magnetometer_ga[1]",
                "magnetometer_ga[2]",
            ]),
        ),
        "actuator_outputs" => {
            let mut v = vec!["noutputs"];
            v.extend_from_slice(&OUTPUT_FIELDS);
            (Sink::ActuatorOutputs, v)
        }
        "battery_status" => (Sink::Battery, f(&["voltage_v", "remaining"])),
        "vehicle_command" => (
            Sink::Command,
            f(&[
                "command", "param1", "param2", "param3", "param4", "param5", "param6", "param7",
            ]),
        ),
        "vehicle_status" => (Sink::Status, f(&["arming_state", "nav_state", "failsafe"])),
        _ => return None,
    })
}

const OUTPUT_FIELDS: [&str; 16] = [
    "output[0]",
    "output[1]",
    "output[2]",
    "output[3]",
    "output[4]",
    "output[5]",
    "output[6]",
    "output[7]",
    "output[8]",
    "output[9]",
    "output[10]",
    "output[11]",
    "output[12]",
    "output[13]",
    "output[14]",
    "output[15]",
];

/// A decoding plan for one subscription (msg_id): where each wanted field sits.
struct Plan {
    sink: Sink,
    multi_id: u8,
    ts_offset: Option<usize>,
    fields: Vec<Option<(usize, FlattenedFieldType)>>,
}

fn plan_for(format: &FlattenedFormat, multi_id: u8) -> Option<Plan> {
    let (sink, names) = topic_fields(format.message_name())?;
    let lookup = |name: &str| {
        name.split('|').find_map(|n| {
            format
                .fields
                .iter()
                .find(|f| f.flattened_field_name == n)
                .map(|f| (f.offset as usize, f.field_type.clone()))
        })
    };
    Some(Plan {
        sink,
        multi_id,
        ts_offset: format.timestamp_field.as_ref().map(|t| t.offset as usize),
        fields: names.iter().map(|n| lookup(n)).collect(),
    })
}

/// Decodes one little-endian scalar as f64; NaN when the bytes are missing.
fn decode(data: &[u8], offset: usize, ty: &FlattenedFieldType) -> f64 {
    fn take<const N: usize>(data: &[u8], offset: usize) -> Option<[u8; N]> {
        data.get(offset..offset + N)?.try_into().ok()
    }
    use FlattenedFieldType as T;
    let v = match ty {
        T::Int8 => take::<1>(data, offset).map(|b| i8::from_le_bytes(b) as f64),
        T::UInt8 | T::Char => take::<1>(data, offset).map(|b| b[0] as f64),
        T::Bool => take::<1>(data, offset).map(|b| (b[0] != 0) as u8 as f64),
        T::Int16 => take::<2>(data, offset).map(|b| i16::from_le_bytes(b) as f64),
        T::UInt16 => take::<2>(data, offset).map(|b| u16::from_le_bytes(b) as f64),
        T::Int32 => take::<4>(data, offset).map(|b| i32::from_le_bytes(b) as f64),
        T::UInt32 => take::<4>(data, offset).map(|b| u32::from_le_bytes(b) as f64),
        T::Int64 => take::<8>(data, offset).map(|b| i64::from_le_bytes(b) as f64),
        T::UInt64 => take::<8>(data, offset).map(|b| u64::from_le_bytes(b) as f64),
        T::Float => take::<4>(data, offset).map(|b| f32::from_le_bytes(b) as f64),
        T::Double => take::<8>(data, offset).map(f64::from_le_bytes),
    };
    v.unwrap_or(f64::NAN)
}

fn push(flight: &mut UlogFlight, plan: &Plan, t_s: f64, v: &[f64]) {
    let v3 = |i: usize| [v[i], v[i + 1], v[i + 2]];
    match plan.sink {
        Sink::LocalPosition => flight.local_position.push(LocalPosition {
            t_s,
            pos_ned_m: v3(0),
            vel_ned_mps: v3(3),
        }),
        Sink::LocalPositionSetpoint => flight.position_setpoint.push(Sample3 { t_s, v: v3(0) }),
        // Collected separately by the reader (used only without the topic above).
        Sink::TrajectorySetpoint => {}
        Sink::Attitude => flight.attitude.push((t_s, [v[0], v[1], v[2], v[3]])),
        Sink::AngularVelocity | Sink::SensorCombined => {
            flight.rates.push(Sample3 { t_s, v: v3(0) })
        }
        Sink::ActuatorOutputs => {
            if plan.multi_id == 0 {
                let n = if v[0].is_finite() {
                    (v[0] as usize).min(OUTPUT_FIELDS.len())
                } else {
                    0
                };
                flight.actuator_outputs.push((t_s, v[1..1 + n].to_vec()));
            }
        }
        Sink::Magnetometer => {
            if plan.multi_id == 0 {
                flight.mag.push(Sample3 { t_s, v: v3(0) })
            }
        }
        Sink::Battery => {
            if plan.multi_id == 0 {
                flight.battery.push(Battery {
                    t_s,
                    voltage_v: v[0],
                    remaining: v[1],
                })
            }
        }
        Sink::Command => flight.commands.push(Command {
            t_s,
            command: if v[0].is_finite() && v[0] >= 0.0 {
                v[0] as u32
            } else {
                u32::MAX
            },
            params: [v[1], v[2], v[3], v[4], v[5], v[6], v[7]],
        }),
        Sink::Status => flight.status.push(Status {
            t_s,
            arming_state: v[0] as u8,
            nav_state: v[1] as u8,
            failsafe: v[2] == 1.0,
        }),
        Sink::RflysatFault => {
            if v[0] == 1.0 {
                flight.fault_injections.push(t_s)
            }
        }
        Sink::RflysatFailsafe => flight.failsafe_events.push(t_s),
        Sink::RflysatGround => flight.ground_contact.push((t_s, v[0] == 1.0)),
        // Collected separately by the reader (they replace the estimate when present).
        Sink::LocalPositionGt | Sink::AttitudeGt | Sink::AngularVelocityGt => {}
    }
}

/// A message the ULog parser would index past its end (px4-ulog 0.6.1 reads an
/// add-logged-message's multi id and msg id, and a parameter's key, without checking that
/// their bytes are there; found by the `ulog` fuzz target): its offset and what was expected,
/// or `None`. Walks
/// the 3-byte message headers after the 16-byte file header, skipping each body.
fn too_short_message(path: &Path) -> std::io::Result<Option<String>> {
    use std::io::{BufReader, Read, Seek, SeekFrom};
    let mut r = BufReader::new(std::fs::File::open(path)?);
    r.seek(SeekFrom::Start(16))?;
    let mut offset: u64 = 16;
    let mut head = [0u8; 3];
    loop {
        match r.read_exact(&mut head) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
            Err(e) => return Err(e),
        }
        let size = u16::from_le_bytes([head[0], head[1]]);
        if head[2] == b'A' && size < 3 {
            return Ok(Some(format!(
                "the add-logged-message at byte {offset} holds {size} byte(s), at least 3 expected (multi id, msg id)"
            )));
        }
        let mut skip = i64::from(size);
        if head[2] == b'P' {
            // A parameter: key length, key, 4-byte value (found by the ulog fuzz target).
            let mut key_len = [0u8; 1];
            if size == 0 || r.read_exact(&mut key_len).is_err() {
                return Ok(Some(format!(
                    "the parameter message at byte {offset} holds no key length"
                )));
            }
            if 1 + usize::from(key_len[0]) > usize::from(size) {
                return Ok(Some(format!(
                    "the parameter message at byte {offset} holds {size} byte(s), but its key alone is {} byte(s) long",
                    key_len[0]
                )));
            }
            skip -= 1;
        }
        r.seek_relative(skip)?;
        offset += 3 + u64::from(size);
    }
}

/// Keeps a panic raised inside the ULog parser (px4-ulog; [`read_ulog`] catches it and reports
/// the file as unreadable) from printing a backtrace over that message. Installed once; every
/// other panic goes to the hook that was there before. The `ulog` fuzz target found inputs on
/// which px4-ulog's own framing indexes past a message, where the pre-check
/// ([`too_short_message`]) cannot follow it.
fn quiet_parser_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_parser = info
                .location()
                .is_some_and(|l| l.file().contains("px4-ulog"));
            if !in_parser {
                previous(info);
            }
        }));
    });
}

/// Reads a ULog. `Err` only when nothing usable could be read (missing file, not a ULog,
/// broken header or definitions); a damaged data section gives `Ok` with
/// [`UlogFlight::damage`] set.
pub fn read_ulog(path: &Path) -> Result<UlogFlight, LogError> {
    let mut flight = UlogFlight {
        path: path.to_path_buf(),
        ..Default::default()
    };
    /// The first bytes of every ULog: `ULog`, then 0x01 0x12 0x35.
    const ULOG_MAGIC: [u8; 7] = [0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35];
    let Some(path_str) = path.to_str() else {
        return Err(LogError::new(path, "the path is not valid UTF-8"));
    };
    let meta =
        std::fs::metadata(path).map_err(|e| LogError::new(path, format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(LogError::new(
            path,
            "expected a ULog file, found a directory",
        ));
    }
    super::check_size(path, super::MAX_ULOG_BYTES, "a ULog")?;
    let mut magic = [0u8; 7];
    let starts_as_ulog = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok_and(|()| magic == ULOG_MAGIC);
    if !starts_as_ulog {
        return Err(LogError::new(
            path,
            "not a ULog: the file does not start with the ULog header (`ULog` magic bytes); \
             expected a PX4 .ulg file, a TrueData folder or a data-set case folder",
        ));
    }
    match too_short_message(path) {
        Ok(None) => {}
        Ok(Some(why)) => return Err(LogError::new(path, format!("not a readable ULog: {why}"))),
        Err(e) => return Err(LogError::new(path, format!("cannot read: {e}"))),
    }
    let mut plans: HashMap<u16, Option<Plan>> = HashMap::new();
    let mut topics = BTreeSet::new();
    // Angular velocity wins over sensor_combined when both are logged.
    let mut gyro_rates: Vec<Sample3> = Vec::new();
    let mut angvel_rates: Vec<Sample3> = Vec::new();
    let mut trajectory_sp: Vec<Sample3> = Vec::new();
    let mut gt_position: Vec<LocalPosition> = Vec::new();
    let mut gt_attitude: Vec<(f64, [f64; 4])> = Vec::new();
    let mut gt_rates: Vec<Sample3> = Vec::new();
    let mut values = Vec::with_capacity(17);
    // The parser is a dependency: should it still panic on some input nobody has found yet,
    // that input is an unreadable file, not a crash of the run (nothing else is shared with
    // the closure, so no state is left half-updated for the caller).
    quiet_parser_panics();
    let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_file_with_simple_callback(path_str, &mut |msg| {
            if let Message::Data(d) = msg {
                let format = d.flattened_format;
                if !topics.contains(format.message_name()) {
                    topics.insert(format.message_name().to_string());
                }
                let plan = plans
                    .entry(d.msg_id)
                    .or_insert_with(|| plan_for(format, d.multi_id.value()));
                if let Some(plan) = plan {
                    let t_s = plan
                        .ts_offset
                        .map(|o| decode(d.data, o, &FlattenedFieldType::UInt64) / 1e6)
                        .unwrap_or(f64::NAN);
                    values.clear();
                    values.extend(plan.fields.iter().map(|f| {
                        f.as_ref()
                            .map_or(f64::NAN, |(o, ty)| decode(d.data, *o, ty))
                    }));
                    match plan.sink {
                        Sink::AngularVelocity if plan.multi_id == 0 => angvel_rates.push(Sample3 {
                            t_s,
                            v: [values[0], values[1], values[2]],
                        }),
                        Sink::SensorCombined if plan.multi_id == 0 => {
                            gyro_rates.push(Sample3 {
                                t_s,
                                v: [values[0], values[1], values[2]],
                            });
                            flight.imu.push(ImuRecord {
                                t_s,
                                accel_mps2: [values[3], values[4], values[5]],
                                gyro_radps: [values[0], values[1], values[2]],
                            });
                        }
                        Sink::TrajectorySetpoint => trajectory_sp.push(Sample3 {
                            t_s,
                            v: [values[0], values[1], values[2]],
                        }),
                        Sink::AngularVelocity | Sink::SensorCombined => {}
                        Sink::LocalPositionGt if plan.multi_id == 0 => {
                            gt_position.push(LocalPosition {
                                t_s,
                                pos_ned_m: [values[0], values[1], values[2]],
                                vel_ned_mps: [values[3], values[4], values[5]],
                            })
                        }
                        Sink::AttitudeGt if plan.multi_id == 0 => {
                            gt_attitude.push((t_s, [values[0], values[1], values[2], values[3]]))
                        }
                        Sink::AngularVelocityGt if plan.multi_id == 0 => gt_rates.push(Sample3 {
                            t_s,
                            v: [values[0], values[1], values[2]],
                        }),
                        Sink::LocalPositionGt | Sink::AttitudeGt | Sink::AngularVelocityGt => {}
                        _ => push(&mut flight, plan, t_s, &values),
                    }
                }
            }
            SimpleCallbackResult::KeepReading
        })
    }));
    let Ok(result) = parsed else {
        return Err(LogError::new(
            path,
            "not a readable ULog: the ULog parser (px4-ulog) failed on its messages",
        ));
    };
    match result {
        Ok(Completeness::Complete) => {}
        Ok(Completeness::Truncated) => {
            flight.damage = Some(format!(
                "truncated: the file ({} bytes) ends inside a record",
                meta.len()
            ))
        }
        Ok(Completeness::MalformedRecord(why)) => {
            flight.damage = Some(format!("malformed record: {why}"))
        }
        Err(e) => {
            return Err(LogError::new(
                path,
                format!(
                    "not a readable ULog (header or message definitions broken): {}",
                    parse_error_text(&e)
                ),
            ));
        }
    }
    if topics.is_empty() && flight.damage.is_none() {
        return Err(LogError::new(path, "the ULog holds no data messages"));
    }
    if !angvel_rates.is_empty() {
        flight.rates = angvel_rates;
        flight.rates_source = Some("vehicle_angular_velocity");
    } else if !gyro_rates.is_empty() {
        flight.rates = gyro_rates;
        flight.rates_source = Some("sensor_combined");
    }
    if flight.position_setpoint.is_empty() {
        flight.position_setpoint = trajectory_sp;
    }
    flight.truth_source = "estimate";
    // A simulated flight's ground truth is what happened to the vehicle: prefer it.
    if !gt_position.is_empty() {
        flight.local_position = gt_position;
        flight.truth_source = "groundtruth";
        if !gt_attitude.is_empty() {
            flight.attitude = gt_attitude;
        }
        if !gt_rates.is_empty() {
            flight.rates = gt_rates;
            flight.rates_source = Some("vehicle_angular_velocity_groundtruth");
        }
    }
    flight.topics = topics.into_iter().collect();
    Ok(flight)
}

/// The parser's error as a sentence: px4-ulog wraps its `UlogParseError` into an I/O error
/// by its debug form (`err: UlogParseError { error_type: …, description: "…" }`); keep the
/// description alone.
fn parse_error_text(e: &std::io::Error) -> String {
    let text = e.to_string();
    let described = text
        .split_once("description: \"")
        .and_then(|(_, rest)| rest.rsplit_once('"'))
        .map(|(d, _)| d.replace("\\\"", "\""));
    described.unwrap_or(text)
}
