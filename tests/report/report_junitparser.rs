//! The JUnit output read by junitparser (PyPI), the library many CI reporters use: an
//! independent parser must see the same suites, statuses and messages. Skips (with a
//! message) when python3 or junitparser is missing; `.ci/run` installs junitparser.

use crate::report_fixture;

use rflysat::report;
use std::process::Command;

#[test]
fn junitparser_reads_the_suites_failures_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let results = report_fixture::results();
    report::write_all(&results, dir.path()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/report_junitparser.py");
    let out = match Command::new("python3")
        .arg(script)
        .arg(dir.path().join("junit.xml"))
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("skipping: python3 not available ({e})");
            return;
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    if out.status.code() == Some(77) {
        println!("skipping: {stdout}");
        return;
    }
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
