//! `rflysat validate FILE`: check a campaign without running anything; nothing is written.

use crate::basics::diag::{EXIT_INVALID_INPUT, EXIT_OK};
use std::path::Path;
use std::process::ExitCode;

/// Print a one-line summary (exit 0) or every error as `FILE:LINE:COL: message` (exit 2).
/// Gates that cannot fail on the campaign are errors ([`crate::gate::check_campaign`]).
pub fn run(file: &Path) -> ExitCode {
    match crate::gate::load_campaign(file) {
        Ok(checked) => {
            for w in &checked.warnings {
                eprintln!("{w}");
            }
            let c = checked.campaign;
            let faults: usize = c.cases.iter().map(|k| k.faults.len()).sum();
            say!(
                "{}: valid campaign `{}` ({}): {} case{}, {} fault injection{}, catalog {}",
                file.display(),
                c.id,
                c.name,
                c.cases.len(),
                if c.cases.len() == 1 { "" } else { "s" },
                faults,
                if faults == 1 { "" } else { "s" },
                c.catalog
            );
            ExitCode::from(EXIT_OK)
        }
        Err(errors) => {
            print_errors(&errors);
            ExitCode::from(EXIT_INVALID_INPUT)
        }
    }
}

/// Every diagnostic on stderr, then a count.
pub fn print_errors(errors: &[crate::basics::diag::Diagnostic]) {
    for e in errors {
        eprintln!("{e}");
    }
    eprintln!(
        "{} error{}",
        errors.len(),
        if errors.len() == 1 { "" } else { "s" }
    );
}
