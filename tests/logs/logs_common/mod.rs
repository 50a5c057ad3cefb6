//! Helpers shared by the `logs_*` integration tests: the public data set read in place, and
//! the binary.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

/// The public RflySimSafe data set, beside the project (absent in a user's clone).
pub const DATASET: &str = "../shared/data/rflysimsafe";

/// The data set, or `None` after saying why the test skips.
pub fn dataset() -> Option<&'static Path> {
    let p = Path::new(DATASET);
    if p.is_dir() {
        Some(p)
    } else {
        println!("skipping: {DATASET} is not available");
        None
    }
}

/// Run the rflysat binary: (exit code, stdout, stderr).
pub fn rflysat(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(args)
        .output()
        .expect("run rflysat");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

pub mod pyulog_fields;
