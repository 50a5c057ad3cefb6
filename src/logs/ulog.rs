//! PX4 ULog reader: the handful of topics the offline assessment needs, as time series on the
//! log's own time axis (PX4 boot clock, seconds).
//!
//! Reading streams the file once through our own reader ([`super::ulog_read`]) and decodes
//! only the fields named here, whatever their stored type (PX4 changed several field types
//! between releases). A damaged or truncated file keeps everything read before the damage;
//! [`UlogFlight::damage`] says what broke (with its byte offset), so callers can refuse it
//! with a clear message or use the readable prefix.

use super::LogError;
use super::flight_ulog::AssessmentColumns;
use super::ulog_read::{ErrorKind, Message, Scalar, UlogReader};
use crate::trace::AssessmentRow;
use std::collections::{BTreeSet, HashMap};
use std::io::Read;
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
    /// Info (`I`) and multi-info (`M`) values, in file order: (key without its type, value
    /// as text: a `char[]` value as written, a number in decimal). A multi-info key may
    /// repeat (one entry per value; continued fragments are joined).
    pub info: Vec<(String, String)>,
    /// The assessment's input rows a log written by rflysat keeps (`rflysat_assessment`,
    /// see [`crate::logs::flight_ulog`]), in file order; a column the log does not keep is NaN.
    pub assessment: Vec<AssessmentRow>,
    /// The columns of `assessment` the log keeps (besides the velocity).
    pub assessment_columns: AssessmentColumns,
    /// `None` for a complete file; otherwise what broke (the data above is what preceded it).
    pub damage: Option<String>,
}

impl UlogFlight {
    /// The first value of info key `key` (e.g. `sys_name`, `rflysat_case`).
    pub fn info(&self, key: &str) -> Option<&str> {
        self.info
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Every value of a (multi-)info key, in file order.
    pub fn info_all<'a>(&'a self, key: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        self.info
            .iter()
            .filter(move |(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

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
    RflysatAssessment,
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
        "rflysat_assessment" => (Sink::RflysatAssessment, f(&ASSESSMENT_FIELDS)),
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

const ASSESSMENT_FIELDS: [&str; 15] = [
    "vel_ned_m_s[0]",
    "vel_ned_m_s[1]",
    "vel_ned_m_s[2]",
    "pos_ned_m[0]",
    "pos_ned_m[1]",
    "pos_ned_m[2]",
    "rates_rad_s[0]",
    "rates_rad_s[1]",
    "rates_rad_s[2]",
    "pos_dev_m[0]",
    "pos_dev_m[1]",
    "pos_dev_m[2]",
    "vel_dev_m_s[0]",
    "vel_dev_m_s[1]",
    "vel_dev_m_s[2]",
];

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

/// A decoding plan for one subscription (msg_id): where each wanted field sits in a data
/// record.
struct Plan {
    sink: Sink,
    multi_id: u8,
    ts_offset: Option<usize>,
    fields: Vec<Option<(usize, Scalar)>>,
}

fn plan_for<R: Read>(reader: &UlogReader<R>, format: usize, multi_id: u8) -> Option<Plan> {
    let (sink, names) = topic_fields(reader.format_name(format)?)?;
    let lookup = |name: &str| name.split('|').find_map(|n| reader.field(format, n));
    Some(Plan {
        sink,
        multi_id,
        // PX4's timestamp: the top-level `timestamp` field, µs, as `uint64_t`.
        ts_offset: reader
            .field(format, "timestamp")
            .filter(|&(_, ty)| ty == Scalar::U64)
            .map(|(o, _)| o),
        fields: names.iter().map(|n| lookup(n)).collect(),
    })
}

/// Decodes one little-endian scalar as f64; NaN when the bytes are missing.
fn decode(data: &[u8], offset: usize, ty: Scalar) -> f64 {
    ty.decode(data, offset).unwrap_or(f64::NAN)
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
        Sink::RflysatAssessment => {
            let has = |i: usize| plan.fields[i].is_some();
            flight.assessment_columns = AssessmentColumns {
                pos: has(3),
                rates: has(6),
                pos_dev: has(9),
                vel_dev: has(12),
            };
            flight.assessment.push(AssessmentRow {
                t_s,
                vel_ned_mps: v3(0),
                pos_ned_m: v3(3),
                rates_radps: v3(6),
                pos_dev_m: v3(9),
                vel_dev_mps: v3(12),
            })
        }
        // Collected separately by the reader (they replace the estimate when present).
        Sink::LocalPositionGt | Sink::AttitudeGt | Sink::AngularVelocityGt => {}
    }
}

/// An info value as text: `char[N]` as written (lossy UTF-8), a scalar number in decimal,
/// anything else as its bytes in hex.
fn info_text(type_str: &str, value: &[u8]) -> String {
    fn num<const N: usize>(v: &[u8]) -> Option<[u8; N]> {
        v.get(..N)?.try_into().ok()
    }
    let n = match type_str {
        t if t.starts_with("char") => return String::from_utf8_lossy(value).into_owned(),
        "double" => num::<8>(value).map(|b| f64::from_le_bytes(b).to_string()),
        "float" => num::<4>(value).map(|b| f32::from_le_bytes(b).to_string()),
        "int32_t" => num::<4>(value).map(|b| i32::from_le_bytes(b).to_string()),
        "uint32_t" => num::<4>(value).map(|b| u32::from_le_bytes(b).to_string()),
        "int64_t" => num::<8>(value).map(|b| i64::from_le_bytes(b).to_string()),
        "uint64_t" => num::<8>(value).map(|b| u64::from_le_bytes(b).to_string()),
        "uint8_t" => value.first().map(|b| b.to_string()),
        _ => None,
    };
    n.unwrap_or_else(|| value.iter().map(|b| format!("{b:02x}")).collect())
}

/// An info key split into its type and its name (`char[7] sys_name` → (`char[7]`, `sys_name`));
/// a key without a space is all name.
fn split_info_key(key: &str) -> (&str, &str) {
    key.split_once(' ').unwrap_or(("", key))
}

/// Reads a ULog. `Err` when nothing usable could be read (missing file, not a ULog, broken
/// header or definitions, damage before the first data record); a data section damaged
/// later gives `Ok` with [`UlogFlight::damage`] set and the records that preceded it.
pub fn read_ulog(path: &Path) -> Result<UlogFlight, LogError> {
    let mut flight = UlogFlight {
        path: path.to_path_buf(),
        ..Default::default()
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
    let file =
        std::fs::File::open(path).map_err(|e| LogError::new(path, format!("cannot read: {e}")))?;
    let mut reader = UlogReader::new(std::io::BufReader::with_capacity(1 << 16, file)).map_err(
        |e| match e.kind {
            ErrorKind::NotUlog => LogError::new(
                path,
                "not a ULog: the file does not start with the ULog header (`ULog` magic bytes); \
                 expected a PX4 .ulg file, a TrueData folder or a data-set case folder",
            ),
            ErrorKind::Io => LogError::new(path, e.message),
            _ => LogError::new(path, format!("not a readable ULog: {e}")),
        },
    )?;
    /// What read_ulog keeps of one subscription: its format and, for a topic read here,
    /// where its fields sit.
    struct Sub {
        format: usize,
        plan: Option<Plan>,
    }
    let mut subs: HashMap<u16, Sub> = HashMap::new();
    // Formats (by index) that had at least one data record.
    let mut topic_formats = BTreeSet::new();
    let mut any_data = false;
    // Angular velocity wins over sensor_combined when both are logged.
    let mut gyro_rates: Vec<Sample3> = Vec::new();
    let mut angvel_rates: Vec<Sample3> = Vec::new();
    let mut trajectory_sp: Vec<Sample3> = Vec::new();
    let mut gt_position: Vec<LocalPosition> = Vec::new();
    let mut gt_attitude: Vec<(f64, [f64; 4])> = Vec::new();
    let mut gt_rates: Vec<Sample3> = Vec::new();
    let mut values = Vec::with_capacity(17);
    let mut info: Vec<(String, String)> = Vec::new();
    loop {
        let (msg_id, bytes) = match reader.next_message() {
            Ok(None) => break,
            Ok(Some(Message::Info { key, value })) => {
                let (ty, name) = split_info_key(key);
                info.push((name.to_string(), info_text(ty, value)));
                continue;
            }
            Ok(Some(Message::InfoMulti {
                continued,
                key,
                value,
            })) => {
                let (ty, name) = split_info_key(key);
                let text = info_text(ty, value);
                // A continued fragment is part of the previous value of its key.
                match info.last_mut() {
                    Some((k, v)) if continued && k == name => v.push_str(&text),
                    _ => info.push((name.to_string(), text)),
                }
                continue;
            }
            Ok(Some(Message::Subscribe {
                msg_id,
                subscription,
            })) => {
                let plan = plan_for(&reader, subscription.format, subscription.multi_id);
                subs.insert(
                    msg_id,
                    Sub {
                        format: subscription.format,
                        plan,
                    },
                );
                continue;
            }
            Ok(Some(Message::Unsubscribe { msg_id })) => {
                subs.remove(&msg_id);
                continue;
            }
            Ok(Some(Message::Data { msg_id, bytes, .. })) => (msg_id, bytes),
            Ok(Some(_)) => continue,
            Err(e) if e.kind == ErrorKind::Io => return Err(LogError::new(path, e.message)),
            Err(e) if !any_data => {
                return Err(LogError::new(path, format!("not a readable ULog: {e}")));
            }
            Err(e) => {
                flight.damage = Some(match e.kind {
                    ErrorKind::Truncated => format!(
                        "truncated: the file ({} bytes) ends inside a record: {e}",
                        meta.len()
                    ),
                    _ => format!("malformed record: {e}"),
                });
                break;
            }
        };
        any_data = true;
        // The reader yields data only for a msg id it holds a subscription of; so do we.
        let Some(sub) = subs.get(&msg_id) else {
            continue;
        };
        topic_formats.insert(sub.format);
        let Some(plan) = &sub.plan else {
            continue;
        };
        let t_s = plan
            .ts_offset
            .map(|o| decode(bytes, o, Scalar::U64) / 1e6)
            .unwrap_or(f64::NAN);
        values.clear();
        values.extend(
            plan.fields
                .iter()
                .map(|f| f.as_ref().map_or(f64::NAN, |&(o, ty)| decode(bytes, o, ty))),
        );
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
            Sink::LocalPositionGt if plan.multi_id == 0 => gt_position.push(LocalPosition {
                t_s,
                pos_ned_m: [values[0], values[1], values[2]],
                vel_ned_mps: [values[3], values[4], values[5]],
            }),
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
    let topics: BTreeSet<String> = topic_formats
        .into_iter()
        .filter_map(|i| reader.format_name(i).map(str::to_string))
        .collect();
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
    flight.info = info;
    Ok(flight)
}
