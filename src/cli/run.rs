//! `rflysat run CAMPAIGN`: expand, fly in parallel, assess, journal, write results and reports,
//! and gate (exit 0 all gates hold, 1 a gate failed, 2 invalid input, 3 infrastructure error).
//! The work is [`crate::app::run`].

use crate::app::run::{PlotsChoice, RunRequest};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlotsArg {
    /// Plots for every case (in `OUT/flights/CASE.json`, not in results.json).
    Auto,
    All,
    None,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The campaign file.
    pub campaign: PathBuf,
    /// Output directory (default: reports/<campaign id>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Parallel jobs (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Run only the cases this filterset selects, e.g. `RT00*` or `kind(motor_*) & !frame(*x450*)`.
    #[arg(long)]
    pub filter: Option<String>,
    /// Run only shard K of N (`K/N`, 1-based): a case always lands in the same shard.
    #[arg(long)]
    pub shard: Option<String>,
    /// Continue an interrupted run: reuse the cases its journal holds, fly the rest.
    #[arg(long)]
    pub resume: bool,
    /// Stop starting new cases after the first case that does not pass.
    #[arg(long)]
    pub fail_fast: bool,
    /// Keep per-case plot series in the results.
    #[arg(long, value_enum, default_value_t = PlotsArg::Auto)]
    pub plots: PlotsArg,
    /// Write no per-case ULog (`OUT/flights/CASE.ulg`).
    #[arg(long)]
    pub no_ulog: bool,
    /// Quiet: no progress and no list of written files; only warnings, errors, and the
    /// failures (with the headline) when a gate fails or is deferred.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// PX4 SITL tree (bin/px4 + etc/, e.g. PX4-Autopilot/build/px4_sitl_default) to start for
    /// every PX4 SITL rig (tcp, autopilot px4, port 4560 + i). Lookup: this option, else the
    /// rig's `px4_dir`, else the environment variable RFLYSAT_PX4.
    #[arg(long, value_name = "DIR")]
    pub px4: Option<PathBuf>,
    /// Twin comparison: fly every selected case with the built-in autopilot and with PX4
    /// SITL (started by rflysat, --jobs instances; needs --px4 or RFLYSAT_PX4) on the same
    /// vehicle model, faults and seed; results.json gets a `twin` object (docs/twin.md).
    /// Cases gate as the campaign says; the other flight is evidence.
    #[arg(long)]
    pub twin: bool,
}

/// Runs `rflysat run`.
pub fn run(args: RunArgs) -> ExitCode {
    let req = RunRequest {
        campaign: args.campaign,
        out: args.out,
        jobs: args.jobs,
        filter: args.filter,
        shard: args.shard,
        resume: args.resume,
        fail_fast: args.fail_fast,
        plots: match args.plots {
            PlotsArg::Auto => PlotsChoice::Auto,
            PlotsArg::All => PlotsChoice::All,
            PlotsArg::None => PlotsChoice::None,
        },
        quiet: args.quiet,
        px4: args.px4,
        no_ulog: args.no_ulog,
        twin: args.twin,
    };
    super::exit(crate::app::run::run(&req).map(|o| o.code))
}
