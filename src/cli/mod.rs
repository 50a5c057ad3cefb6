//! Command-line front end: argument parsing and dispatch to one module per command.
//!
//! Commands print machine-readable JSON where asked (`--json`) and use the exit codes in
//! [`crate::basics::diag`].

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` that ends quietly on a closed pipe (`rflysat cases FILE | head -1`): see
/// [`crate::app::out`].
macro_rules! say {
    ($($t:tt)*) => {{
        let _ = crate::app::outln(&format!($($t)*));
    }};
}

pub mod assess;
pub mod bench;
mod cases;
mod compare;
mod completions;
pub mod credibility;
pub mod elos;
mod faults;
pub mod fly;
pub mod fmea;
pub mod gate;
mod merge;
pub mod report;
pub mod rig;
pub mod run;
mod schema;
pub mod stats;
mod validate;

/// Declarative UAV safety-test campaigns: SIL and MAVLink HIL flights turned into safety evidence.
#[derive(Debug, Parser)]
#[command(name = "rflysat", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the JSON Schema of a fault kind list (internal data model).
    #[command(hide = true)]
    KindsSchema,
    /// Check a campaign file; print every error as FILE:LINE:COL (exit 2). Writes nothing.
    Validate { file: PathBuf },
    /// List a campaign's expanded cases (id, hash, frame, faults, seed, sequence).
    Cases {
        file: PathBuf,
        /// Print the full case list as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Fault catalogs: list IDs, show one.
    Faults {
        #[command(subcommand)]
        command: faults::FaultsCommand,
    },
    /// Print the JSON Schema of the campaign file format.
    Schema,
    /// Assess flights (profust failure-safety score and level).
    Assess(assess::AssessArgs),
    /// Crash probability and required MTBF (equivalent level of safety).
    Elos(elos::ElosArgs),
    /// FMEA: RPN, risk level and action priority of failure modes.
    Fmea(fmea::FmeaArgs),
    /// Credibility of a simulation metric against real flight.
    Credibility(credibility::CredibilityArgs),
    /// Run a campaign: fly every case in parallel, assess, journal, write results, gate.
    Run(run::RunArgs),
    /// Merge the results of shards (or repeated runs): keep-worst, flaky marked; then gate.
    Merge(merge::MergeArgs),
    /// Compare results against a baseline: regressions in verdict, fall, level or score.
    Compare(compare::CompareArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions { shell: clap_complete::Shell },
    /// MAVLink HIL rig (PX4 SITL/HITL): benchmarks and link tools.
    Rig(rig::RigArgs),
    /// Fly one case in SIL with the built-in autopilot and print its outcome.
    Fly(fly::FlyArgs),
    /// Closed-loop SIL speed: hover and motor-fault flights, median of repeated runs.
    Bench(bench::BenchArgs),
    /// Regenerate every report (JUnit, FMEA, certification, HTML) from a results file.
    Report(report::ReportArgs),
    /// Apply the gate to a results file again (exit 0 pass, 1 fail, 2 unreadable, 3 rig errors).
    Gate(gate::GateArgs),
    /// Post-injection sensor noise and response of one flight (real log or rflysat trace).
    Stats(stats::StatsArgs),
}

/// Parse the process arguments and run the command.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::KindsSchema => {
            let schema = schemars::schema_for!(Vec<crate::fault::FaultKind>);
            say!(
                "{}",
                serde_json::to_string_pretty(&schema).unwrap_or_default()
            );
            ExitCode::SUCCESS
        }
        Command::Validate { file } => validate::run(&file),
        Command::Cases { file, json } => cases::run(&file, json),
        Command::Faults { command } => faults::run(&command),
        Command::Schema => schema::run(),
        Command::Assess(args) => assess::run(args),
        Command::Elos(args) => elos::run(args),
        Command::Fmea(args) => fmea::run(args),
        Command::Credibility(args) => credibility::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Run(args) => run::run(args),
        Command::Completions { shell } => completions::run(shell),
        Command::Compare(args) => compare::run(args),
        Command::Rig(args) => rig::run(args),
        Command::Fly(args) => fly::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Report(args) => report::run(args),
        Command::Gate(args) => gate::run(args),
        Command::Stats(args) => stats::run(args),
    }
}

/// The exit code of a command's result: its outcome's code, or the failure's after printing
/// its message on standard error.
fn exit(result: Result<u8, crate::app::Failure>) -> ExitCode {
    match result {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            crate::app::note(&f.message);
            ExitCode::from(f.code)
        }
    }
}
