//! `rflysat fly CAMPAIGN --case ID`: fly one case in SIL as `run` does, print its outcome,
//! verdict, score and level, and exit like `run` (0 pass, 1 a gate failed or the case
//! errored, 2 invalid input, 3 infrastructure). The work is [`crate::app::fly`].

use crate::app::fly::FlyRequest;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Fly one case of a campaign with the built-in autopilot and print its outcome.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// Campaign file.
    pub campaign: PathBuf,
    /// Case id (as listed by `rflysat cases`).
    #[arg(long)]
    pub case: String,
    /// Write the trace rows as CSV here (events go to the same name with `.events.csv`).
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Print JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs `rflysat fly`.
pub fn run(args: FlyArgs) -> ExitCode {
    let req = FlyRequest {
        campaign: args.campaign,
        case: args.case,
        trace: args.trace,
        json: args.json,
    };
    super::exit(crate::app::fly::fly(&req).map(|o| o.code))
}
