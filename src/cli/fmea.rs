//! `rflysat fmea`: RPN, risk level and action priority of the failure modes in a CSV file.

use crate::basics::diag::{Diagnostic, EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::results::fmea::{self, FmeaRow, Scale};
use clap::{Args, ValueEnum};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

/// Rate failure modes: RPN, risk level (paper scale) and action priority, sorted by priority.
///
/// The CSV needs a header with the columns component,failure_mode,effect,o,s,d (any order);
/// fields with commas go in double quotes.
#[derive(Debug, Args)]
pub struct FmeaArgs {
    /// CSV file of failure modes.
    #[arg(long, value_name = "FILE.csv")]
    pub input: PathBuf,
    /// Rating scale: the paper's 1–5 (Tables II–IV) or AIAG-VDA 1–10 (2019 handbook AP table).
    #[arg(long, value_enum, default_value_t = ScaleArg::Paper)]
    pub scale: ScaleArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `--scale` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScaleArg {
    Paper,
    AiagVda,
}

impl From<ScaleArg> for Scale {
    fn from(s: ScaleArg) -> Scale {
        match s {
            ScaleArg::Paper => Scale::Paper,
            ScaleArg::AiagVda => Scale::AiagVda,
        }
    }
}

#[derive(Serialize)]
struct Report<'a> {
    scale: Scale,
    rows: &'a [FmeaRow],
}

/// Runs `rflysat fmea`.
pub fn run(args: FmeaArgs) -> ExitCode {
    let scale = Scale::from(args.scale);
    let text = match std::fs::read_to_string(&args.input) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{}: cannot read: {e}", args.input.display());
            return ExitCode::from(EXIT_INFRA);
        }
    };
    let modes = match fmea::read_failure_modes(&text, scale) {
        Ok(m) => m,
        Err(errors) => {
            for e in errors {
                eprintln!("{}", Diagnostic::new(&args.input, e.line, e.col, e.message));
            }
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let rows = match fmea::rate_all(scale, modes) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{}: {e}", args.input.display());
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if args.json {
        match serde_json::to_string(&Report { scale, rows: &rows }) {
            Ok(s) => say!("{s}"),
            Err(e) => {
                eprintln!("error: cannot serialise the report: {e}");
                return ExitCode::from(EXIT_INFRA);
            }
        }
    } else {
        let _ = crate::app::out(&table(&rows));
    }
    ExitCode::SUCCESS
}

fn table(rows: &[FmeaRow]) -> String {
    let width = |f: fn(&FmeaRow) -> &str, title: &str| {
        rows.iter()
            .map(|r| f(r).chars().count())
            .chain([title.len()])
            .max()
            .unwrap_or(0)
    };
    let wc = width(|r| &r.mode.component, "component");
    let wf = width(|r| &r.mode.failure_mode, "failure mode");
    let mut s = format!(
        "{:<wc$}  {:<wf$}   O  S  D  RPN  RL  AP\n",
        "component", "failure mode"
    );
    for r in rows {
        let rl = r.risk_level.map_or("-".to_string(), |l| l.to_string());
        s += &format!(
            "{:<wc$}  {:<wf$}  {:>2} {:>2} {:>2} {:>4}  {:>2}  {:>2}\n",
            r.mode.component.replace('\n', " "),
            r.mode.failure_mode.replace('\n', " "),
            r.mode.o,
            r.mode.s,
            r.mode.d,
            r.rpn,
            rl,
            r.action_priority
        );
    }
    s
}
