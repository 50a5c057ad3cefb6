//! `rflysat merge DIR... --out DIR`: combine shard results, then gate on the merged results.

use crate::app::merge::MergeRequest;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Result directories (or results.json files) to merge, e.g. one per shard.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory for the merged results.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Merge even when some shards of a sharded run are missing; the gate then fails (exit 1),
    /// because the missing shards' cases were not run.
    #[arg(long)]
    pub allow_missing_shards: bool,
    /// The campaign file the shards ran, to recompute the Monte Carlo families over the merged
    /// cases (default: the results' `campaign.source`, if it still exists unchanged).
    #[arg(long)]
    pub campaign: Option<PathBuf>,
}

/// Runs `rflysat merge`.
pub fn run(args: MergeArgs) -> ExitCode {
    let req = MergeRequest {
        inputs: args.inputs,
        out: args.out,
        allow_missing_shards: args.allow_missing_shards,
        campaign: args.campaign,
    };
    super::exit(crate::app::merge::merge_results(&req).map(|o| o.code))
}
