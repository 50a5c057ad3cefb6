//! Diagnostics for bad input, and the process exit codes every command shares.

use std::fmt;
use std::path::{Path, PathBuf};

/// Exit status: every gate held / command succeeded.
pub const EXIT_OK: u8 = 0;
/// Exit status: a gate failed (the summary says which case broke which gate).
pub const EXIT_GATE_FAILED: u8 = 1;
/// Exit status: invalid input (nothing written).
pub const EXIT_INVALID_INPUT: u8 = 2;
/// Exit status: infrastructure error (I/O, rig or link failure).
pub const EXIT_INFRA: u8 = 3;

/// A problem in an input file, located at a line and column (both 1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    pub file: PathBuf,
    pub line: usize,
    pub col: usize,
    pub message: String,
}

impl Diagnostic {
    pub fn new(
        file: impl AsRef<Path>,
        line: usize,
        col: usize,
        message: impl Into<String>,
    ) -> Self {
        Diagnostic {
            file: file.as_ref().to_path_buf(),
            line: line.max(1),
            col: col.max(1),
            message: message.into(),
        }
    }
}

impl fmt::Display for Diagnostic {
    /// `FILE:LINE:COL: message`, the form editors and CI annotators understand.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.file.display(),
            self.line,
            self.col,
            self.message
        )
    }
}

impl std::error::Error for Diagnostic {}
