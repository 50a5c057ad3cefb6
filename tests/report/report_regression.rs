//! The "Regression against baseline" section of report.html, on the synthetic results of the
//! report fixture against a baseline with deliberate differences.

use crate::report_fixture;

use rflysat::compare::{CompareOptions, compare};
use rflysat::report::{self, ReportOptions, html::Baseline};
use rflysat::results::Verdict;

/// The fixture as "new" results; the baseline had the first case passing with a high score
/// and no fall, lacked the last case, and had one case since removed.
fn baseline_and_new() -> (rflysat::results::Results, rflysat::results::Results) {
    let new = report_fixture::results();
    let mut base = new.clone();
    let first = &mut base.cases[0];
    first.verdict = Verdict::Pass;
    first.gate_failures.clear();
    if let Some(a) = first.assessment.as_mut() {
        a.is_fall = false;
        a.safety_score = 0.99;
        a.safety_level = rflysat::campaign::SafetyLevel::Unaffected;
    }
    base.cases.pop();
    let mut gone = base.cases[1].clone();
    gone.id = "RT-REMOVED".into();
    base.cases.push(gone);
    (base, new)
}

fn section(html: &str) -> &str {
    let start = html
        .find("<section id=\"regression\">")
        .expect("a regression section");
    let end = start + html[start..].find("</section>").unwrap() + "</section>".len();
    &html[start..end]
}

fn html_with(base: &rflysat::results::Results, new: &rflysat::results::Results) -> String {
    let c = compare(base, new, CompareOptions::default());
    let bytes = report::results_bytes(new).unwrap();
    let files = report::render_all_compared(
        new,
        &bytes,
        &ReportOptions::default(),
        Some(Baseline {
            label: "baseline/results.json",
            comparison: &c,
        }),
    )
    .unwrap();
    let (_, html) = files
        .files
        .into_iter()
        .find(|(n, _)| *n == report::HTML_FILE)
        .unwrap();
    String::from_utf8(html).unwrap()
}

#[test]
fn regression_section_snapshot() {
    let (base, new) = baseline_and_new();
    let html = html_with(&base, &new);
    insta::assert_snapshot!("regression.html", section(&html));
}

#[test]
fn the_regression_is_listed_first_and_counted() {
    let (base, new) = baseline_and_new();
    let html = html_with(&base, &new);
    let s = section(&html);
    let first_row = s.find("<tr class=").unwrap();
    assert!(
        s[first_row..].starts_with("<tr class=\"regression\">"),
        "{s}"
    );
    assert!(s.contains(&format!("<td>{}</td>", new.cases[0].id)));
    assert!(s.contains("RT-REMOVED") && s.contains("removed"));
    assert!(s.contains(&format!("<td>{}</td>", new.cases.last().unwrap().id)));
    assert!(!s.contains("0 regressions against"), "{s}");
    // The same results as their own baseline: the section says nothing changed.
    let html = html_with(&new, &new);
    let s = section(&html);
    assert!(
        s.contains("0 regressions against the baseline") && s.contains("No case changed."),
        "{s}"
    );
    // And without a baseline the page has no section at all.
    let bytes = report::results_bytes(&new).unwrap();
    let plain = report::render_all(&new, &bytes, &ReportOptions::default()).unwrap();
    let html = String::from_utf8(plain.files.last().unwrap().1.clone()).unwrap();
    assert!(!html.contains("id=\"regression\""));
}
