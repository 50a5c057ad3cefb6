//! `rflysat schema`: the JSON Schema of the campaign file format (from the campaign types).

use crate::basics::diag::{EXIT_INFRA, EXIT_OK};
use std::process::ExitCode;

pub fn run() -> ExitCode {
    match serde_json::to_string_pretty(&crate::campaign::schema()) {
        Ok(s) => {
            say!("{s}");
            ExitCode::from(EXIT_OK)
        }
        Err(e) => {
            eprintln!("cannot serialise the schema: {e}");
            ExitCode::from(EXIT_INFRA)
        }
    }
}
