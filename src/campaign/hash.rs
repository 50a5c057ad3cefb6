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
use crate::frame::Frame;
use serde_json::{Value, json};
use sha2::{Digest, Sha256};

/// Hex digits kept of the SHA-256.
pub const HASH_HEX_LEN: usize = 16;

/// The canonical JSON text that [`case_hash`] hashes.
pub fn canonical_flight_json(case: &Case) -> String {
    canonical_flight_json_with_frame(case, &canonical_frame_json(&case.frame))
}

/// The canonical JSON of a frame as [`canonical_flight_json`] embeds it (without `name` and
/// `description`, rotors expanded). A campaign's cases share a few frames, so the expansion
/// computes this once per frame and hashes each case with [`case_hash_with_frame`].
pub fn canonical_frame_json(frame: &Frame) -> String {
    let mut v = serde_json::to_value(frame).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        m.remove("name");
        m.remove("description");
        m.insert(
            "rotors".into(),
            serde_json::to_value(frame.rotor_list()).unwrap_or(Value::Null),
        );
    }
    let mut out = String::new();
    write_canonical(&v, &mut out);
    out
}

/// [`canonical_flight_json`] with the case's frame given as its [`canonical_frame_json`].
fn canonical_flight_json_with_frame(case: &Case, frame_json: &str) -> String {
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
        "frame": Value::Null,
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
    write_canonical_with(&v, &mut out, Some(("frame", frame_json)));
    out
}

/// The case's content hash (first [`HASH_HEX_LEN`] hex digits of SHA-256).
pub fn case_hash(case: &Case) -> String {
    digest_hex(&canonical_flight_json(case))
}

/// [`case_hash`] with the case's frame already in canonical form (the same hash, without
/// serialising the frame again for every case).
pub fn case_hash_with_frame(case: &Case, frame_json: &str) -> String {
    digest_hex(&canonical_flight_json_with_frame(case, frame_json))
}

fn digest_hex(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    let mut hex = String::with_capacity(HASH_HEX_LEN);
    for b in &digest[..HASH_HEX_LEN / 2] {
        hex.push_str(&format!("{b:02x}"));
    }
    hex
}

fn write_canonical(v: &Value, out: &mut String) {
    write_canonical_with(v, out, None);
}

/// Canonical JSON of `v`; `splice` = (key, text) writes `text` as the value of that key of the
/// top-level object (already canonical) instead of the value held there.
fn write_canonical_with(v: &Value, out: &mut String, splice: Option<(&str, &str)>) {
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
                match splice {
                    Some((key, text)) if key == k.as_str() => out.push_str(text),
                    _ => write_canonical(&m[k.as_str()], out),
                }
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
