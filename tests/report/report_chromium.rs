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

/// A large campaign: the fixture's cases (passing, failing, erroring), then its passing cases
/// repeated under new ids (`ID-rK`) up to `n` cases.
fn large(n: usize) -> rflysat::results::Results {
    let mut r = report_fixture::results();
    let passing: Vec<_> = r
        .cases
        .iter()
        .filter(|c| c.verdict == rflysat::results::Verdict::Pass)
        .cloned()
        .collect();
    let first = r.cases.len();
    for i in first..n {
        let mut c = passing[i % passing.len()].clone();
        c.id = format!("{}-r{i}", c.id);
        r.cases.push(c);
    }
    for (i, c) in r.cases.iter_mut().enumerate() {
        c.index = i;
    }
    r.campaign.cases_in_campaign = n;
    r.campaign.cases_selected = n;
    r
}

#[test]
fn a_large_report_is_searchable_in_chromium_and_every_case_is_in_its_table() {
    let n = report::html::FULL_REPORT_CASES + 100;
    let results = large(n);
    let dir = tempfile::tempdir().unwrap();
    report::write_all(&results, dir.path()).unwrap();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();

    // The searchable table's data holds every case with its verdict.
    let start = html
        .find(r#"<script type="application/json" id="case-data">"#)
        .unwrap();
    let body = &html[start..];
    let data = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let data: serde_json::Value = serde_json::from_str(data).unwrap();
    let rows = data["cases"].as_array().unwrap();
    assert_eq!(rows.len(), n);
    for (c, row) in results.cases.iter().zip(rows) {
        assert_eq!(row[0], c.id.as_str());
        assert_eq!(row[1], c.verdict.as_str());
    }
    // The certification section groups the matrix (every case counted once), lists the worst
    // result rows, and every non-passing case is among them here (fewer than 100).
    let cert = &html[html.find("<section id=\"certification\">").unwrap()..];
    assert!(cert.contains("id=\"matrix-groups\""));
    let non_pass: Vec<&str> = results
        .cases
        .iter()
        .filter(|c| c.verdict != rflysat::results::Verdict::Pass)
        .map(|c| c.id.as_str())
        .collect();
    assert!(!non_pass.is_empty() && non_pass.len() < report::html::WORST_ROWS);
    let results_section = &cert[cert.find("<h3>6. Results</h3>").unwrap()..];
    let results_section = &results_section[..results_section.find("<h3>7.").unwrap()];
    for id in &non_pass {
        assert!(
            results_section.contains(&format!("<td>{id}</td>")),
            "{id} not in the results rows"
        );
    }
    // The groups count every case once.
    let groups = &cert[cert.find("id=\"matrix-groups\"").unwrap()..];
    let groups = &groups[..groups.find("</table>").unwrap()];
    let counted: usize = groups
        .split("<td class=\"num\">")
        .skip(1)
        .map(|s| s[..s.find('<').unwrap()].parse::<usize>().unwrap())
        .sum();
    assert_eq!(counted, n);

    let Some(bin) = chromium() else {
        println!("skipping the browser part: chromium is not installed");
        return;
    };
    let url = format!("file://{}", dir.path().join("report.html").display());
    let dom = headless(bin, &dir.path().join("profile-dom"))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .unwrap();
    assert!(dom.status.success());
    let dom = String::from_utf8_lossy(&dom.stdout);
    let table = &dom[dom.find("id=\"compact-table\"").unwrap()..];
    let table = &table[..table.find("</table>").unwrap()];
    // The script drew the first matches (every case matches the empty search) and said so.
    assert_eq!(
        table.matches("<tr>").count(),
        1 + report::html::COMPACT_SHOWN.min(n),
        "header row and the shown rows"
    );
    assert!(
        dom.contains(&format!("{n} of {n} cases match")),
        "the match count"
    );
}
