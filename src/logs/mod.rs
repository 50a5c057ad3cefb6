//! Real flight logs: reading PX4 ULogs and RflySim truth folders, replaying the public
//! RflySimSafe data set through the profust reference protocol, and comparing a simulated
//! flight with a real one (credibility, Eq. 7).
//!
//! * [`ulog`]: PX4 ULog → position/velocity, attitude, rates, IMU and magnetometer samples,
//!   motor outputs, battery, `vehicle_command` markers, `vehicle_status`, read through
//!   [`ulog_read`], our own streaming ULog reader (every malformed input an error at its byte
//!   offset).
//! * [`truedata`]: `TrueData/*.csv` truth folders with the data set's conventions.
//! * [`dataset`]: the data-set replay of `shared/spec/profust.md` §7.
//! * [`track`]: one time series of position, velocity and setpoint from any of the log kinds,
//!   aligned and resampled onto a common grid.
//! * [`credibility`]: Eq. 7 on the tracking errors of two tracks, per axis and overall.
//! * [`offline`]: the per-case safety fields of one real log (`rflysat assess LOG`).
//! * [`compare`]: a simulated flight against its real log ([`compare_outcome`]).
//! * [`stats`]: post-injection sensor noise, spectrum and response of a log or a trace
//!   (`rflysat stats LOG`), one definition for real and simulated flights.
//! * [`ulog_write`]: a small ULog writer (PX4's container format); [`flight_ulog`]: a
//!   flight's trace as a PX4-shaped ULog (`OUT/flights/CASE.ulg`).

pub mod compare;
pub mod credibility;
pub mod dataset;
pub mod flight_ulog;
pub mod offline;
pub mod stats;
pub mod track;
pub mod truedata;
pub mod ulog;
pub mod ulog_read;
pub mod ulog_write;

pub use compare::{OutcomeComparison, compare_outcome};

use crate::basics::diag::Diagnostic;
use std::fmt;
use std::path::{Path, PathBuf};

/// A log that cannot be read (or only partly), naming the file and what broke.
#[derive(Debug, Clone, PartialEq)]
pub struct LogError {
    pub path: PathBuf,
    /// Line and column when the problem is located in a text file.
    pub at: Option<(usize, usize)>,
    pub message: String,
}

impl LogError {
    pub fn new(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        LogError {
            path: path.as_ref().to_path_buf(),
            at: None,
            message: message.into(),
        }
    }
}

/// Largest ULog read, bytes (1 GiB: over eight hours of a default PX4 log profile). The
/// reader streams the file, but keeps the series it extracts in memory.
pub const MAX_ULOG_BYTES: u64 = 1 << 30;
/// Largest text log (TrueData CSV, trace CSV, data-set readme) read, bytes: they are read
/// whole.
pub const MAX_TEXT_LOG_BYTES: u64 = 256 << 20;

/// Refuse `path` when it is larger than `limit` bytes (before reading any of it).
pub(crate) fn check_size(path: &Path, limit: u64, what: &str) -> Result<(), LogError> {
    let len = std::fs::metadata(path)
        .map_err(|e| LogError::new(path, format!("cannot read: {e}")))?
        .len();
    if len > limit {
        return Err(LogError::new(
            path,
            format!("{what} of {len} bytes exceeds the limit of {limit} bytes; refused unread"),
        ));
    }
    Ok(())
}

/// Read a text log whole, after [`check_size`] against [`MAX_TEXT_LOG_BYTES`].
pub(crate) fn read_text_log(path: &Path, what: &str) -> Result<String, LogError> {
    check_size(path, MAX_TEXT_LOG_BYTES, what)?;
    std::fs::read_to_string(path)
        .map_err(|e| LogError::new(path, format!("cannot read {what}: {e}")))
}

impl From<Diagnostic> for LogError {
    fn from(d: Diagnostic) -> Self {
        LogError {
            path: d.file,
            at: Some((d.line, d.col)),
            message: d.message,
        }
    }
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for LogError {}
