//! Fault IDs as users write them: decimal `123544`, hex `1E298` or `0x1E298`.

use crate::basics::yaml::{At, Scalar};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A RflySim fault ID. The number is the identity; how it was written is not kept.
///
/// Parsing rule: `0x`/`0X` prefix → hex; any of the letters A–F → hex; only decimal
/// digits → decimal. So `123544` and `1E298` and `0x1E298` are the same ID.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(transparent)]
pub struct FaultId(pub u32);

impl FaultId {
    /// Upper-case hex form without prefix, e.g. `1E298`.
    pub fn hex(self) -> String {
        format!("{:X}", self.0)
    }
}

impl fmt::Display for FaultId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Why a fault ID did not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not a fault ID: expected decimal digits (123544) or hex (1E298, 0x1E298)")]
pub struct FaultIdError {
    pub text: String,
}

impl FromStr for FaultId {
    type Err = FaultIdError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let err = || FaultIdError {
            text: s.to_string(),
        };
        let (digits, hex) =
            if let Some(rest) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
                (rest, true)
            } else {
                (t, t.chars().any(|c| matches!(c, 'a'..='f' | 'A'..='F')))
            };
        if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err(err());
        }
        let radix = if hex { 16 } else { 10 };
        u32::from_str_radix(digits, radix)
            .map(FaultId)
            .map_err(|_| err())
    }
}

impl FaultId {
    /// The fault ID written at `at`, read from the source text when it is available, so that an
    /// unquoted `1E298` (a float to YAML) still means hex 1E298.
    pub fn from_yaml(at: &At<Scalar>, text: &str) -> Result<FaultId, String> {
        if let Some(src) = at.source(text) {
            let t = src.trim().trim_matches(|c| c == '"' || c == '\'');
            return t.parse().map_err(|e: FaultIdError| e.to_string());
        }
        let spelled = match &at.value {
            Scalar::Int(i) => i.to_string(),
            Scalar::Str(s) => s.clone(),
            Scalar::Float(f) if f.fract() == 0.0 && *f >= 0.0 && *f < 4.3e9 => format!("{f:.0}"),
            Scalar::Float(f) => {
                return Err(format!(
                    "`{f}` is not a fault ID: expected decimal digits (123544) or hex (1E298, 0x1E298); quote hex IDs"
                ));
            }
            Scalar::Bool(b) => b.to_string(),
            Scalar::Null => String::new(),
        };
        spelled.parse().map_err(|e: FaultIdError| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_and_hex_spellings_are_the_same_id() {
        let a: FaultId = "123544".parse().unwrap();
        let b: FaultId = "1E298".parse().unwrap();
        let c: FaultId = "0x1E298".parse().unwrap();
        let d: FaultId = "1e298".parse().unwrap();
        assert_eq!(a, FaultId(123544));
        assert_eq!(a, b);
        assert_eq!(b, c);
        assert_eq!(c, d);
        assert_eq!(a.hex(), "1E298");
    }

    #[test]
    fn rejects_non_ids() {
        for bad in ["", "0x", "12.5", "1G298", "-5", "99999999999"] {
            assert!(bad.parse::<FaultId>().is_err(), "{bad} parsed");
        }
    }
}
