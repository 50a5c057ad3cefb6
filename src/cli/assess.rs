//! `rflysat assess …`: safety assessment commands, one subcommand per kind of input.

use crate::app::assess as app;
use crate::campaign::{FallRule, FallRuleKind};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Assess flights: profust scores and levels.
///
/// `rflysat assess LOG` assesses one real flight log (a PX4 ULog, a TrueData folder or a
/// data-set case folder) like a SIL case; the subcommands take other kinds of input.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct AssessArgs {
    #[command(subcommand)]
    pub command: Option<AssessCommand>,
    #[command(flatten)]
    pub log: LogArgs,
}

/// `rflysat assess LOG`.
#[derive(Debug, Args)]
pub struct LogArgs {
    /// PX4 ULog (.ulg), TrueData folder, or data-set case folder.
    #[arg(value_name = "LOG")]
    pub log: Option<PathBuf>,
    /// Injection time, seconds on the log's time axis (ULog: PX4 boot clock).
    #[arg(long, value_name = "T", conflicts_with = "fault_marker")]
    pub fault_at: Option<f64>,
    /// Take the injection from the log's fault marker (vehicle_command 183; the default).
    #[arg(long)]
    pub fault_marker: bool,
    /// Campaign file: its assessment (profust indicators, η), population densities,
    /// mitigations, ELOS parameters, catalog and largest fault penalty k.
    #[arg(long, value_name = "FILE")]
    pub campaign: Option<PathBuf>,
    /// Penalty k of Eq. 5. Default: the catalog entry of the fault the log's data-set readme
    /// names (the campaign's catalog, else the default), else the campaign's largest fault
    /// penalty, else 0.6.
    #[arg(long, value_name = "K")]
    pub penalty: Option<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum AssessCommand {
    /// Reference profust assessment (bit-exact with RflySim) of JSON lines.
    ///
    /// Reads one JSON object per line: {"rate_hz", "start", "end", "fall": {"index",
    /// "energy_j"}, "indicators": [{"quantity": "ang"|"vel"|"pos", "axis", "weight", "target"
    /// (optional, default 0), "samples": [[x, y, z], ...]}]}. Prints one JSON object per input
    /// line: {"score", "level", "indicator_scores", "crash_score", "level_distribution",
    /// "realtime"}. Blank lines are skipped. Every line is checked before anything is printed:
    /// if any line is invalid, each bad line is reported as FILE:LINE:COL on stderr, nothing
    /// is printed on stdout, and the exit status is 2.
    Profust(ProfustArgs),
    /// Replay the public RflySimSafe data set through the profust reference protocol.
    ///
    /// DIR is the data set folder (with HITL/ and SITL/) or one of its halves. Prints one row
    /// per case: set, case, N, DataFreq, inject index, fall index, E (J), score, level, and
    /// whether the run ended by a fall (profust.md §7).
    Dataset(DatasetArgs),
}

#[derive(Debug, Args)]
pub struct DatasetArgs {
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// `strict`: the platform's rule on the stored rows; `fall-at-end`: also a run that ended
    /// by a fall whose last stored row no longer meets the rule.
    #[arg(long, value_enum, default_value_t = FallRuleKind::Strict)]
    pub fall_rule: FallRuleKind,
    /// Print JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ProfustArgs {
    /// JSON-lines file, or `-` for standard input.
    #[arg(default_value = "-", value_name = "FILE|-")]
    pub input: PathBuf,
}

/// Runs an `assess` subcommand.
pub fn run(args: AssessArgs) -> ExitCode {
    let result = match args.command {
        Some(AssessCommand::Profust(a)) => app::assess_profust(&a.input),
        Some(AssessCommand::Dataset(a)) => app::assess_dataset(
            &a.dir,
            &FallRule {
                rule: a.fall_rule,
                ..FallRule::default()
            },
            a.json,
        ),
        None => match args.log.log {
            Some(log) => app::assess_log(&app::LogRequest {
                log,
                fault_at: args.log.fault_at,
                campaign: args.log.campaign,
                penalty: args.log.penalty,
                json: args.log.json,
            }),
            None => Err(crate::app::Failure::invalid(
                "error: expected a LOG to assess, or a subcommand (profust, dataset); see `rflysat assess --help`",
            )),
        },
    };
    super::exit(result.map(|()| crate::basics::diag::EXIT_OK))
}
