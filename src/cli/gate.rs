//! `rflysat gate RESULTS`: print the outcome of a results file (a run's or a merge's) and exit
//! with its code. The outcome itself is [`crate::gate::Outcome`], shared by `run`, `merge`
//! and `report`.

use crate::gate::Outcome;
use crate::results::Results;

/// Print the outcome of `results` on standard error — a line per failure and deferred gate,
/// then the headline — and return its exit code.
pub fn print_outcome(results: &Results) -> u8 {
    let outcome = Outcome::of(results);
    for line in outcome.lines() {
        eprintln!("{line}");
    }
    outcome.code
}

/// `rflysat gate RESULTS`: apply the gate to a results file (a run's or a merge's) again.
#[derive(Debug, clap::Args)]
pub struct GateArgs {
    /// A results.json, or the directory holding it.
    pub results: std::path::PathBuf,
}

/// Print the gate summary of a results file and exit with its code: 3 if rig errors remain,
/// 1 if a case failed or errored, a search found no threshold, a Monte Carlo gate broke or
/// cases are missing, else 0.
pub fn run(args: GateArgs) -> std::process::ExitCode {
    let results = match super::merge::read_results(&args.results) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            return std::process::ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
        }
    };
    std::process::ExitCode::from(print_outcome(&results))
}
