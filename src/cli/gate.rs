//! `rflysat gate RESULTS`: print the outcome of a results file (a run's or a merge's) and exit
//! with its code. The outcome itself is [`crate::gate::Outcome`], shared by `run`, `merge`
//! and `report`.

/// `rflysat gate RESULTS`: apply the gate to a results file (a run's or a merge's) again.
#[derive(Debug, clap::Args)]
pub struct GateArgs {
    /// A results.json, or the directory holding it.
    pub results: std::path::PathBuf,
}

/// Print the gate summary of a results file and exit with its code: 3 if rig errors remain,
/// 1 if a case failed or errored, a search found no threshold, a Monte Carlo gate broke or
/// cases are missing, else 0; 2 if the file is no results file.
pub fn run(args: GateArgs) -> std::process::ExitCode {
    super::exit(
        crate::app::read_results(&args.results)
            .map_err(crate::app::Failure::invalid)
            .map(|r| crate::app::print_outcome(&r).code),
    )
}
