//! Records the git commit rflysat is built from as `RFLYSAT_COMMIT`, for the provenance of
//! the certification report (run.json, certification.md). `RFLYSAT_COMMIT` in the build
//! environment overrides it (e.g. a Docker build without `.git`); outside a git checkout it is
//! `unknown`. Uncommitted changes are not reflected: the binary's SHA-256, also recorded,
//! identifies the build exactly.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=RFLYSAT_COMMIT");
    let commit = std::env::var("RFLYSAT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
        .or_else(|| git(&["rev-parse", "HEAD"]))
        .unwrap_or_else(|| "unknown".to_string());
    // Re-run when HEAD moves (a commit or checkout appends to logs/HEAD).
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        for f in ["HEAD", "logs/HEAD"] {
            let p = std::path::Path::new(&dir).join(f);
            if p.exists() {
                println!("cargo:rerun-if-changed={}", p.display());
            }
        }
    }
    println!("cargo:rustc-env=RFLYSAT_COMMIT={commit}");
}
