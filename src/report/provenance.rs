//! Provenance of a run for the certification report: when it ran, which rflysat (version,
//! commit, binary SHA-256) and which inputs (campaign, catalog, frames, by digest).
//!
//! The date and the binary are facts of one run, not of its results: `rflysat run` writes
//! them to `run.json` next to `results.json` (which stays free of wall-clock data, so the same
//! campaign keeps giving byte-identical results). The reports read them back from there;
//! without a `run.json` they say so.

use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// The commit this binary was built from (see `build.rs`), `unknown` outside a checkout.
pub const COMMIT: &str = env!("RFLYSAT_COMMIT");

/// The SHA-256 of one input file as the run read it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputDigest {
    /// `campaign`, `catalog` or `frame`.
    pub role: String,
    /// The file (a path, or `<builtin>/…` for a copy shipped in the binary).
    pub file: String,
    pub sha256: String,
    pub bytes: usize,
}

/// What `run.json` records about the run, as the reports need it.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Provenance {
    /// Start and end of the run, UTC, ISO 8601 (`2026-12-17T08:14:02Z`).
    #[serde(default)]
    pub started_utc: Option<String>,
    #[serde(default)]
    pub finished_utc: Option<String>,
    #[serde(default)]
    pub rflysat_version: Option<String>,
    #[serde(default)]
    pub rflysat_commit: Option<String>,
    #[serde(default)]
    pub binary_sha256: Option<String>,
    #[serde(default)]
    pub inputs: Vec<InputDigest>,
    /// Where this was read from (`run.json`); `None` when there was nothing to read.
    #[serde(skip)]
    pub source: Option<String>,
}

impl Provenance {
    /// The provenance in `dir/run.json`; empty (every field `None`) when there is none or it
    /// cannot be read.
    pub fn from_dir(dir: &Path) -> Provenance {
        let path = dir.join("run.json");
        let Ok(bytes) = std::fs::read(&path) else {
            return Provenance::default();
        };
        match serde_json::from_slice::<Provenance>(&bytes) {
            Ok(mut p) => {
                p.source = Some("run.json".into());
                p
            }
            Err(_) => Provenance::default(),
        }
    }
}

/// `t` as UTC ISO 8601 to the second (`2026-12-17T08:14:02Z`).
pub fn utc_iso(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// SHA-256 of the running binary, if it can be read. Streamed through the hash in small
/// blocks: a release binary with debug information is ~55 MB, which reading it whole added
/// to every run's peak memory.
pub fn binary_sha256() -> Option<String> {
    let exe = std::env::current_exe().ok()?;
    file_sha256(&exe).ok()
}

/// Lower-case hex SHA-256 of a file's bytes, read in blocks (constant memory).
pub fn file_sha256(path: &std::path::Path) -> std::io::Result<String> {
    use sha2::{Digest, Sha256};
    let mut hasher = Sha256::new();
    std::io::copy(&mut std::fs::File::open(path)?, &mut hasher)?;
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn utc_dates_follow_the_civil_calendar() {
        let at = |s: u64| utc_iso(UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_797_495_242), "2026-12-17T08:14:02Z");
    }
}
