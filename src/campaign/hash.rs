//! The content hash of a case: hex SHA-256 of a canonical JSON of everything that determines
//! the flight, so the same flight gets the same hash whatever its id, key order or comments.
//!
//! Hashed: the frame (without `name`/`description`, rotors expanded from the layout), each
//! fault's effects, onset, clear and PX4 mapping (not its name, penalty or FMEA ratings, which
//! change the assessment, not the flight), the step list, seed, rates, site, mode and
//! `max_time_s`. Not hashed: id, traces, rig, the legacy spelling of the sequence.
//! Canonical JSON: object keys sorted, no whitespace, numbers as serde_json prints them
//! (shortest round-trip form), −0 written as 0. The hash is the first 16 hex digits.

use crate::case::Case;
use serde_json::{Value, json};
use sha2::{Digest, Sha256};

/// Hex digits kept of the SHA-256.
pub const HASH_HEX_LEN: usize = 16;

/// The canonical JSON text that [`case_hash`] hashes.
pub fn canonical_flight_json(case: &Case) -> String {
    let mut frame = serde_json::to_value(&*case.frame).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut frame {
        m.remove("name");
        m.remove("description");
        m.insert(
            "rotors".into(),
            serde_json::to_value(case.frame.rotor_list()).unwrap_or(Value::Null),
        );
    }
    let faults: Vec<Value> = case
        .faults
        .iter()
        .map(|f| {
            json!({
                "effects": f.effects,
                "onset": f.onset,
                "clear": f.clear,
                "px4_failure": f.px4_failure,
            })
        })
        .collect();
    let mut v = json!({
        "frame": frame,
        "faults": faults,
        "sequence": case.sequence,
        "seed": case.seed,
        "rates": case.rates,
        "site": case.site,
        "mode": case.mode,
        "max_time_s": case.max_time_s,
    });
    // Only when given, so cases without autopilot parameters keep their hashes.
    if !case.params.is_empty() {
        v["params"] = json!(case.params);
    }
    let mut out = String::new();
    write_canonical(&v, &mut out);
    out
}

/// The case's content hash (first [`HASH_HEX_LEN`] hex digits of SHA-256).
pub fn case_hash(case: &Case) -> String {
    let digest = Sha256::digest(canonical_flight_json(case).as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    hex[..HASH_HEX_LEN].to_string()
}

fn write_canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String((*k).clone()).to_string());
                out.push(':');
                write_canonical(&m[k.as_str()], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(x, out);
            }
            out.push(']');
        }
        Value::Number(n) if n.as_f64() == Some(0.0) && n.is_f64() => out.push_str("0.0"),
        other => out.push_str(&other.to_string()),
    }
}

/// Content hash of a case's Monte Carlo family: the case hash with the seed set to 0.
pub fn family_hash(case: &crate::case::Case) -> String {
    let mut c = case.clone();
    c.seed = 0;
    case_hash(&c)
}
