//! `rflysat assess …`: safety assessment commands, one subcommand per kind of input.

use crate::assess::profust::{self, ProfustInput};
use crate::basics::diag::{Diagnostic, EXIT_INFRA, EXIT_INVALID_INPUT};
use crate::campaign;
use crate::campaign::{FallRule, FallRuleKind};
use crate::logs::dataset;
use crate::logs::offline::{self, InjectionTime, OfflineOptions};
use clap::{Args, Subcommand};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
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
    /// mitigations, ELOS parameters and largest fault penalty k.
    #[arg(long, value_name = "FILE")]
    pub campaign: Option<PathBuf>,
    /// Penalty k of Eq. 5 (default 0.6).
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
    match args.command {
        Some(AssessCommand::Profust(a)) => run_profust(&a),
        Some(AssessCommand::Dataset(a)) => run_dataset(&a),
        None => match &args.log.log {
            Some(_) => run_log(&args.log),
            None => {
                eprintln!(
                    "error: expected a LOG to assess, or a subcommand (profust, dataset); see `rflysat assess --help`"
                );
                ExitCode::from(EXIT_INVALID_INPUT)
            }
        },
    }
}

fn print_json<T: serde::Serialize>(value: &T) -> Result<(), ExitCode> {
    let s = serde_json::to_string(value).map_err(|_| ExitCode::from(EXIT_INFRA))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{s}").map_err(|_| ExitCode::from(EXIT_INFRA))
}

fn run_dataset(args: &DatasetArgs) -> ExitCode {
    let rows = match dataset::replay_dataset(
        &args.dir,
        &FallRule {
            rule: args.fall_rule,
            ..FallRule::default()
        },
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    let mut text = String::new();
    if args.json {
        for r in &rows {
            match serde_json::to_string(r) {
                Ok(s) => text.push_str(&format!("{s}\n")),
                Err(_) => return ExitCode::from(EXIT_INFRA),
            }
        }
    } else {
        text.push_str(&format!(
            "{:<5} {:<6} {:>5} {:>8} {:>7} {:>6} {:>8} {:>6} {:<11} {}\n",
            "set",
            "case",
            "N",
            "DataFreq",
            "inject",
            "fall",
            "E_J",
            "score",
            "level",
            "ended_by_fall"
        ));
        for r in &rows {
            text.push_str(&format!(
                "{:<5} {:<6} {:>5} {:>8} {:>7} {:>6} {:>8} {:>6} {:<11} {}\n",
                r.set,
                r.case,
                r.rows,
                r.data_freq,
                r.inject_index,
                r.fall_index,
                r.fall_energy_j,
                r.score,
                r.level.as_str(),
                if r.ended_by_fall { "yes" } else { "no" }
            ));
        }
    }
    let mut out = std::io::stdout().lock();
    if out
        .write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .is_err()
    {
        return ExitCode::from(EXIT_INFRA);
    }
    ExitCode::SUCCESS
}

fn run_log(args: &LogArgs) -> ExitCode {
    let Some(path) = &args.log else {
        return ExitCode::from(EXIT_INVALID_INPUT);
    };
    let mut opt = OfflineOptions::default();
    if let Some(t) = args.fault_at {
        opt.injection = InjectionTime::At(t);
    }
    if let Some(file) = &args.campaign {
        let c = match campaign::load(file) {
            Ok(c) => c,
            Err(diags) => {
                for d in diags {
                    eprintln!("{d}");
                }
                return ExitCode::from(EXIT_INVALID_INPUT);
            }
        };
        opt.densities = c.densities.clone();
        opt.mitigations = c.mitigations.clone();
        opt.elos = c.elos.clone();
        opt.assessment = c.assessment.clone();
        // The largest penalty among the campaign's faults.
        let k = c
            .cases
            .iter()
            .flat_map(|case| case.faults.iter().map(|f| f.penalty_k))
            .fold(f64::NAN, f64::max);
        if k.is_finite() {
            opt.penalty = k;
        }
    }
    if let Some(k) = args.penalty {
        opt.penalty = k;
    }
    let a = match offline::assess_log(path, &opt) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if args.json {
        return match print_json(&a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(c) => c,
        };
    }
    let opt_s = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3} s"));
    let c = &a.case;
    let mut t = String::new();
    t.push_str(&format!("log            {} ({})\n", path.display(), a.kind));
    t.push_str(&format!(
        "recorded       {} samples, {:.3}…{:.3} s, DataFreq {} Hz\n",
        a.samples, a.start_t_s, a.end_t_s, a.rate_hz
    ));
    t.push_str(&format!(
        "injection      {:.3} s ({}), inject index {}, exit index {}\n",
        a.injection_t_s, a.injection_source, a.inject_index, a.exit_index
    ));
    t.push_str(&format!(
        "fall           {}{} (index {}, at {}, {} after injection), FallVel {} m/s, E {} J\n",
        if c.is_fall { "yes" } else { "no" },
        c.fall_rule
            .as_ref()
            .map(|r| format!(" by the {r} rule"))
            .unwrap_or_default(),
        a.fall_index,
        opt_s(c.fall_time_s),
        opt_s(c.fall_time_since_injection_s),
        c.fall_vel_mps,
        c.fall_energy_j
    ));
    if let (Some(v), Some(e)) = (c.impact_speed_mps, c.impact_energy_j) {
        t.push_str(&format!("impact         {v:.2} m/s, {e} J\n"));
    }
    t.push_str(&format!(
        "status         {}\n",
        c.status_after_fault.as_deref().unwrap_or("-")
    ));
    t.push_str(&format!(
        "profust        score {} level {} (crash score {})\n",
        c.safety_score, c.safety_level, c.crash_score
    ));
    t.push_str(&format!(
        "P_crash        {:.6} (penalty k {}, eta {})\n",
        c.p_crash, c.penalty_k, c.eta
    ));
    for m in &c.mtbf_required_h {
        t.push_str(&format!(
            "MTBF required  {:<16} rho {:.6} /m2, P_mit {}: {:.1} h\n",
            m.district, m.density_per_m2, m.mitigation, m.hours
        ));
    }
    t.push_str(&format!(
        "FMEA           O {} S {} D {}, RPN {} ({})\n",
        c.fmea.o, c.fmea.s, c.fmea.d, c.fmea.rpn, c.fmea.effect
    ));
    let mut out = std::io::stdout().lock();
    if out
        .write_all(t.as_bytes())
        .and_then(|_| out.flush())
        .is_err()
    {
        return ExitCode::from(EXIT_INFRA);
    }
    ExitCode::SUCCESS
}

fn run_profust(args: &ProfustArgs) -> ExitCode {
    let from_stdin = args.input.as_os_str() == "-";
    let name = if from_stdin {
        Path::new("<stdin>")
    } else {
        args.input.as_path()
    };
    let mut text = String::new();
    let read = if from_stdin {
        std::io::stdin().read_to_string(&mut text).map(|_| ())
    } else {
        std::fs::File::open(&args.input).and_then(|mut f| f.read_to_string(&mut text).map(|_| ()))
    };
    if let Err(e) = read {
        eprintln!("{}: cannot read: {e}", name.display());
        return ExitCode::from(EXIT_INFRA);
    }

    match assess_lines(name, &text) {
        Ok(lines) => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            for line in lines {
                if writeln!(out, "{line}").is_err() {
                    return ExitCode::from(EXIT_INFRA);
                }
            }
            if out.flush().is_err() {
                return ExitCode::from(EXIT_INFRA);
            }
            ExitCode::SUCCESS
        }
        Err(diagnostics) => {
            for d in diagnostics {
                eprintln!("{d}");
            }
            ExitCode::from(EXIT_INVALID_INPUT)
        }
    }
}

/// Assesses every non-blank line, returning the output lines, or a diagnostic per bad line.
pub fn assess_lines(file: &Path, text: &str) -> Result<Vec<String>, Vec<Diagnostic>> {
    let mut outputs = Vec::new();
    let mut diagnostics = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match assess_line(line) {
            Ok(json) => outputs.push(json),
            Err((col, message)) => diagnostics.push(Diagnostic::new(file, i + 1, col, message)),
        }
    }
    if diagnostics.is_empty() {
        Ok(outputs)
    } else {
        Err(diagnostics)
    }
}

/// One line: parse, assess, serialise. Errors carry the 1-based column and a message.
fn assess_line(line: &str) -> Result<String, (usize, String)> {
    let input: ProfustInput = serde_json::from_str(line).map_err(|e| {
        let message = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = message
            .strip_suffix(&suffix)
            .unwrap_or(&message)
            .to_string();
        (e.column(), message)
    })?;
    let output = profust::assess(&input).map_err(|e| (1, e.to_string()))?;
    serde_json::to_string(&output).map_err(|e| (1, format!("cannot serialise the result: {e}")))
}
