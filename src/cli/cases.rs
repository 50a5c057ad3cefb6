//! `rflysat cases FILE [--json]`: list a campaign's expanded cases.

use super::validate::print_errors;
use crate::basics::diag::{EXIT_INVALID_INPUT, EXIT_OK};
use crate::campaign;
use crate::case::{Case, Step, Trigger};
use std::path::Path;
use std::process::ExitCode;

/// A table (id, hash, frame, faults, seed, sequence) or, with `json`, the full case list.
pub fn run(file: &Path, json: bool) -> ExitCode {
    let c = match campaign::load(file) {
        Ok(c) => c,
        Err(errors) => {
            print_errors(&errors);
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
    };
    if json {
        match serde_json::to_string_pretty(&c.cases) {
            Ok(s) => say!("{s}"),
            Err(e) => {
                eprintln!("cannot serialise cases: {e}");
                return ExitCode::from(crate::basics::diag::EXIT_INFRA);
            }
        }
        return ExitCode::from(EXIT_OK);
    }
    let rows: Vec<[String; 6]> = c
        .cases
        .iter()
        .map(|k| {
            [
                k.id.clone(),
                k.hash.clone(),
                k.frame.name.clone(),
                faults_summary(k),
                k.seed.to_string(),
                sequence_summary(k),
            ]
        })
        .collect();
    let header = ["ID", "HASH", "FRAME", "FAULTS", "SEED", "SEQUENCE"];
    let mut widths = header.map(str::len);
    for r in &rows {
        for (w, cell) in widths.iter_mut().zip(r.iter()) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: [&str; 6]| {
        let mut s = String::new();
        for (i, (cell, w)) in cells.iter().zip(widths).enumerate() {
            if i == 5 {
                s.push_str(cell);
            } else {
                s.push_str(&format!("{cell:<w$}  "));
            }
        }
        say!("{}", s.trim_end());
    };
    line(header);
    for r in &rows {
        line([&r[0], &r[1], &r[2], &r[3], &r[4], &r[5]]);
    }
    say!(
        "{} case{}",
        rows.len(),
        if rows.len() == 1 { "" } else { "s" }
    );
    ExitCode::from(EXIT_OK)
}

/// `1E298(0,50)@step` style list of the case's faults.
fn faults_summary(k: &Case) -> String {
    if k.faults.is_empty() {
        return "-".into();
    }
    k.faults
        .iter()
        .map(|f| {
            let what = match f.id {
                Some(id) => {
                    let p: Vec<String> = f.raw_params.iter().map(|v| v.to_string()).collect();
                    format!("{}({})", id.hex(), p.join(","))
                }
                None => f
                    .effects
                    .first()
                    .map(|e| e.name().to_string())
                    .unwrap_or_default(),
            };
            match f.onset {
                Trigger::AtTime { t_s } => format!("{what}@{t_s}s"),
                _ => what,
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Compact step list: `arm wait1 takeoff1 wait7 inject#0 wait22` (times in s, heights in m).
fn sequence_summary(k: &Case) -> String {
    k.sequence
        .iter()
        .map(|s| match s {
            Step::Arm => "arm".to_string(),
            Step::Disarm => "disarm".to_string(),
            Step::Takeoff { alt_m } => format!("takeoff{alt_m}"),
            Step::Goto { ned_m } => format!("goto({},{},{})", ned_m[0], ned_m[1], ned_m[2]),
            Step::Velocity { ned_mps } => {
                format!("vel({},{},{})", ned_mps[0], ned_mps[1], ned_mps[2])
            }
            Step::Wait { s } => format!("wait{s}"),
            Step::WaitUntil { timeout_s, .. } => format!("wait_until(<={timeout_s})"),
            Step::Inject { fault } => format!("inject#{fault}"),
            Step::Clear { fault } => format!("clear#{fault}"),
            Step::Land => "land".to_string(),
        })
        .collect::<Vec<_>>()
        .join(" ")
}
