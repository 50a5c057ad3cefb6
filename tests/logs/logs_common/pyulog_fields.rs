//! rflysat's ULog reader (`logs::ulog_read`) against pyulog (PX4's own Python reader) on a
//! few topics and fields of one file: same records, same timestamps, same values, bit for bit.
//! Shared by tests/logs and tests/px4_sitl.rs (PX4's own v1.15 logs).
#![allow(dead_code)]

use rflysat::logs::ulog_read::{Message, Scalar, UlogReader};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::process::Command;

/// Fields compared: every log kind read here (PX4 1.10 HITL, 1.12 SITL, 1.15 SITL, rflysat's
/// flight ULogs) has them.
pub const FIELDS: &[(&str, &[&str])] = &[
    ("vehicle_local_position", &["x", "y", "z", "vx", "vy", "vz"]),
    ("vehicle_attitude", &["q[0]", "q[1]", "q[2]", "q[3]"]),
    ("vehicle_angular_velocity", &["xyz[0]", "xyz[1]", "xyz[2]"]),
    (
        "sensor_combined",
        &[
            "gyro_rad[0]",
            "gyro_rad[2]",
            "accelerometer_m_s2[0]",
            "accelerometer_m_s2[2]",
        ],
    ),
    (
        "actuator_outputs",
        &[
            "noutputs",
            "output[0]",
            "output[1]",
            "output[2]",
            "output[3]",
        ],
    ),
    ("vehicle_status", &["arming_state", "nav_state", "failsafe"]),
    ("vehicle_command", &["command", "param1", "param2"]),
    ("battery_status", &["voltage_v", "remaining"]),
    ("vehicle_local_position_setpoint", &["x", "y", "z"]),
];

/// Where the fields of one subscription sit: topic, then (field, offset, type).
type Plan = (String, Vec<(String, usize, Scalar)>);

/// topic → field → values (instance 0), `timestamp` among the fields.
type Series = BTreeMap<String, BTreeMap<String, Vec<f64>>>;

/// The standard output of the pyulog script `script` run on `path` with `args`, or `None`
/// after saying why the caller skips (no python3, or the script's exit 77: no pyulog).
pub fn pyulog_script(script: &str, path: &Path, args: &[String]) -> Option<String> {
    let out = match Command::new("python3")
        .arg(script)
        .arg(path)
        .args(args)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("skipping the pyulog comparison: python3 not available ({e})");
            return None;
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if out.status.code() == Some(77) {
        println!("skipping the pyulog comparison: {stdout}");
        return None;
    }
    assert!(
        out.status.success(),
        "pyulog failed on {}: {stdout}{}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(stdout)
}

/// pyulog's decode of [`FIELDS`], or `None` after saying why the caller skips.
fn pyulog_series(path: &Path) -> Option<Series> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ulog_fields_pyulog.py");
    let args: Vec<String> = FIELDS
        .iter()
        .map(|(t, f)| format!("{t}:{}", f.join(",")))
        .collect();
    let stdout = pyulog_script(script, path, &args)?;
    let mut series = Series::new();
    for line in stdout.lines() {
        let mut words = line.split(' ');
        let (Some(topic), Some(field)) = (words.next(), words.next()) else {
            panic!("unexpected pyulog line `{line}`");
        };
        let values = words.map(|w| w.parse::<f64>().unwrap()).collect();
        series
            .entry(topic.to_string())
            .or_default()
            .insert(field.to_string(), values);
    }
    Some(series)
}

/// Our reader's decode of the same fields.
fn our_series(path: &Path) -> Series {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = UlogReader::new(std::io::BufReader::new(file)).unwrap();
    // msg id → (topic, [(field, offset, type)])
    let mut plans: HashMap<u16, Plan> = HashMap::new();
    let mut series = Series::new();
    loop {
        match reader.next_message() {
            Ok(None) => break,
            Ok(Some(Message::Subscribe {
                msg_id,
                subscription,
            })) => {
                let name = reader.format_name(subscription.format).unwrap().to_string();
                let Some((_, fields)) = FIELDS.iter().find(|(t, _)| *t == name) else {
                    continue;
                };
                if subscription.multi_id != 0 {
                    continue;
                }
                let plan = std::iter::once("timestamp")
                    .chain(fields.iter().copied())
                    .filter_map(|f| {
                        let (o, ty) = reader.field(subscription.format, f)?;
                        Some((f.to_string(), o, ty))
                    })
                    .collect();
                plans.insert(msg_id, (name, plan));
            }
            Ok(Some(Message::Data { msg_id, bytes, .. })) => {
                let Some((topic, plan)) = plans.get(&msg_id) else {
                    continue;
                };
                let t = series.entry(topic.clone()).or_default();
                for (field, o, ty) in plan {
                    t.entry(field.clone())
                        .or_default()
                        .push(ty.decode(bytes, *o).unwrap());
                }
            }
            Ok(Some(_)) => {}
            // A log PX4 was killed while writing ends inside a record: pyulog drops it too.
            Err(e) if e.kind == rflysat::logs::ulog_read::ErrorKind::Truncated => break,
            Err(e) => panic!("{}: {e}", path.display()),
        }
    }
    series
}

/// Compares our decode of [`FIELDS`] with pyulog's; the number of values compared, or `None`
/// when pyulog is not available. Every topic of [`FIELDS`] must be in the file.
pub fn agree_with_pyulog(path: &Path) -> Option<usize> {
    let theirs = pyulog_series(path)?;
    let ours = our_series(path);
    let name = path.display();
    let mut compared = 0;
    for (topic, fields) in FIELDS {
        let (Some(a), Some(b)) = (ours.get(*topic), theirs.get(*topic)) else {
            panic!(
                "{name}: `{topic}` ours {} / pyulog {}",
                ours.contains_key(*topic),
                theirs.contains_key(*topic)
            );
        };
        assert_eq!(
            a.keys().collect::<Vec<_>>(),
            b.keys().collect::<Vec<_>>(),
            "{name}: fields of `{topic}`"
        );
        assert!(a.len() > fields.len() / 2, "{name}: `{topic}` fields {a:?}");
        for (field, va) in a {
            let vb = &b[field];
            assert_eq!(va.len(), vb.len(), "{name}: {topic}.{field} records");
            assert!(!va.is_empty(), "{name}: {topic}.{field} has records");
            for (i, (x, y)) in va.iter().zip(vb).enumerate() {
                assert!(
                    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                    "{name}: {topic}.{field}[{i}]: ours {x}, pyulog {y}"
                );
            }
            compared += va.len();
        }
    }
    Some(compared)
}
