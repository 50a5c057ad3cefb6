//! The commands as library functions: what `rflysat run`, `merge`, `report`, `compare`, `fly`,
//! `assess`, `credibility` and `rig` do, above every stage they drive.
//!
//! Each command is one function taking a plain request (no argument parsing: that is `cli/`)
//! and returning what it decided, or a [`Failure`] with its exit code and message. The
//! function prints what the command reports (results on standard output, progress and notes on
//! standard error, through [`out`] and [`note`], which end quietly on a closed pipe), so that
//! `cli/` only parses, calls one function and maps the outcome to an exit code.

use crate::basics::diag::{Diagnostic, EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::results::Results;
use std::io::Write;
use std::path::Path;

pub mod assess;
pub mod compare;
pub mod credibility;
pub mod fly;
pub mod merge;
pub mod report;
pub mod rig;
pub mod run;
pub mod twin;

/// Why a command stopped without an outcome: the exit code (2 invalid input, 3 infrastructure)
/// and the message for standard error (possibly several lines).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// Invalid input (exit 2).
    pub fn invalid(message: impl Into<String>) -> Failure {
        Failure {
            code: EXIT_INVALID_INPUT,
            message: message.into(),
        }
    }

    /// An infrastructure error (exit 3).
    pub fn infra(message: impl Into<String>) -> Failure {
        Failure {
            code: EXIT_INFRA,
            message: message.into(),
        }
    }

    /// Every diagnostic, one per line (exit 2).
    pub fn diagnostics(diags: &[Diagnostic]) -> Failure {
        Failure::invalid(
            diags
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        )
    }
}

/// Write `text` to standard output. A closed pipe (`rflysat … | head -1`) is not an error of
/// the command: the rest is dropped quietly and `Ok` returned. Other write errors are exit 3.
pub fn out(text: &str) -> Result<(), Failure> {
    let mut o = std::io::stdout().lock();
    match o.write_all(text.as_bytes()).and_then(|_| o.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Failure::infra(format!("writing to standard output: {e}"))),
    }
}

/// [`out`] with a line end.
pub fn outln(text: &str) -> Result<(), Failure> {
    out(&format!("{text}\n"))
}

/// A line on standard error; a closed standard error is ignored.
pub fn note(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// Read a results file, given either the file or its directory.
pub fn read_results(path: &Path) -> Result<Results, String> {
    let file = if path.is_dir() {
        path.join("results.json")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}:{}:{}: not a results file: {e}",
            file.display(),
            e.line(),
            e.column()
        )
    })
}

/// Print the outcome of `results` on standard error — a line per failure and deferred gate,
/// then the headline — and return it.
pub fn print_outcome(results: &Results) -> crate::gate::Outcome {
    print(crate::gate::Outcome::of(results))
}

/// [`print_outcome`] of results read a pass at a time.
pub fn print_outcome_of_stream(
    results: &crate::results::stream::ResultsStream,
) -> crate::gate::Outcome {
    print(crate::gate::Outcome::of_stream(results))
}

fn print(outcome: crate::gate::Outcome) -> crate::gate::Outcome {
    for line in outcome.lines() {
        note(&line);
    }
    outcome
}
