//! `report.html` in a real browser: headless Chromium loads it from disk (no network), the
//! DOM holds every table, and a screenshot is taken for review. Skips with a message when
//! Chromium is not installed (`.ci/run` installs it).

use crate::report_fixture;

use rflysat::report;
use std::path::Path;
use std::process::Command;

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

fn headless(bin: &str, profile: &Path) -> Command {
    let mut c = Command::new(bin);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
    ]);
    c.arg(format!("--user-data-dir={}", profile.display()));
    c
}

#[test]
fn chromium_renders_the_report_with_every_table_and_takes_a_screenshot() {
    let Some(bin) = chromium() else {
        println!("skipping: chromium is not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let results = report_fixture::results();
    report::write_all(&results, dir.path()).unwrap();
    let html = dir.path().join("report.html");
    let url = format!("file://{}", html.display());

    let dom = headless(bin, &dir.path().join("profile-dom"))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .unwrap();
    assert!(
        dom.status.success(),
        "{}",
        String::from_utf8_lossy(&dom.stderr)
    );
    let dom = String::from_utf8_lossy(&dom.stdout);
    for id in [
        "worst",
        "case-table",
        "mtbf-table",
        "fmea-table",
        "trace-table",
    ] {
        assert!(
            dom.contains(&format!("id=\"{id}\"")),
            "table {id} missing from the DOM"
        );
    }
    assert_eq!(dom.matches("<svg class=\"chart\"").count(), 15);

    // Keep the page and its screenshot where a reviewer can find them (target/tmp/).
    let shots = Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::copy(&html, shots.join("report-screenshot.html")).unwrap();
    let png = shots.join("report-screenshot.png");
    let _ = std::fs::remove_file(&png);
    let shot = headless(bin, &dir.path().join("profile-shot"))
        .arg(format!("--screenshot={}", png.display()))
        .arg("--window-size=1280,2000")
        .arg("--hide-scrollbars")
        .arg(&url)
        .output()
        .unwrap();
    assert!(
        shot.status.success(),
        "{}",
        String::from_utf8_lossy(&shot.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    assert!(
        bytes.len() > 20_000,
        "screenshot suspiciously small: {} bytes",
        bytes.len()
    );
    println!("screenshot: {}", png.display());
}
