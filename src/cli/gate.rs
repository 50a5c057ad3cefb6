//! The gate: which cases broke which gates, and the exit code of a run.

use crate::basics::diag::{EXIT_GATE_FAILED, EXIT_INFRA, EXIT_OK};
use crate::results::Results;
use crate::results::Verdict;

/// Name every case that broke a gate or errored, on standard error.
pub fn print_summary(results: &Results) {
    for c in &results.cases {
        match c.verdict {
            Verdict::Pass => {}
            Verdict::Fail => {
                for g in &c.gate_failures {
                    eprintln!("FAIL {}: gate {}: {}", c.id, g.gate, g.message);
                }
            }
            Verdict::Error | Verdict::RigError => {
                eprintln!(
                    "{} {}: {}",
                    c.verdict.as_str().to_uppercase(),
                    c.id,
                    c.error.as_deref().unwrap_or("(no message)")
                );
            }
        }
    }
}

/// 3 if a rig failed, else 1 if any case failed, errored or was not run, else 0.
pub fn exit_code(results: &Results, not_run: usize) -> u8 {
    if results.cases.iter().any(|c| c.verdict == Verdict::RigError) {
        EXIT_INFRA
    } else if not_run > 0 || results.cases.iter().any(|c| c.verdict != Verdict::Pass) {
        EXIT_GATE_FAILED
    } else {
        EXIT_OK
    }
}

/// The beyond-the-cases checks of a results file: searches that found no threshold and Monte
/// Carlo families whose crash-rate interval broke `max_crash_rate_upper`, one line each.
pub fn beyond_failures(results: &Results) -> Vec<String> {
    let mut out = Vec::new();
    for s in results.searches.iter().filter(|s| s.status != "found") {
        out.push(format!(
            "FAIL search {} [{}]: {}: {}",
            s.name, s.frame, s.status, s.message
        ));
    }
    for f in results
        .monte_carlo
        .iter()
        .filter(|f| f.gate_passed == Some(false))
    {
        out.push(format!(
            "FAIL monte carlo {}: gate max_crash_rate_upper: crash rate {}/{} = {:.4}, Wilson 95 % upper {:.4} > {}",
            f.family,
            f.crashes,
            f.flights,
            f.crash_rate,
            f.crash_rate_interval.hi,
            f.max_crash_rate_upper.unwrap_or(f64::NAN)
        ));
    }
    out
}

/// `rflysat gate RESULTS`: apply the gate to a results file (a run's or a merge's) again.
#[derive(Debug, clap::Args)]
pub struct GateArgs {
    /// A results.json, or the directory holding it.
    pub results: std::path::PathBuf,
}

/// Print the gate summary of a results file and exit with its code: 3 if rig errors remain,
/// 1 if a case failed or errored, a search found no threshold or a Monte Carlo gate broke, else 0.
pub fn run(args: GateArgs) -> std::process::ExitCode {
    let results = match super::merge::read_results(&args.results) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            return std::process::ExitCode::from(crate::basics::diag::EXIT_INVALID_INPUT);
        }
    };
    print_summary(&results);
    let beyond = beyond_failures(&results);
    for line in &beyond {
        eprintln!("{line}");
    }
    let mut code = exit_code(&results, 0);
    if code == EXIT_OK && !beyond.is_empty() {
        code = EXIT_GATE_FAILED;
    }
    let verdict = match code {
        EXIT_OK => "gate passed",
        EXIT_INFRA => "gate incomplete: rig errors",
        _ => "gate failed",
    };
    eprintln!(
        "{verdict}: {} cases ({} pass)",
        results.cases.len(),
        results
            .cases
            .iter()
            .filter(|c| c.verdict == Verdict::Pass)
            .count()
    );
    std::process::ExitCode::from(code)
}
