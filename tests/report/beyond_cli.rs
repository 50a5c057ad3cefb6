//! Issue #9 through the real binary: a deliberate regression is caught by `rflysat compare`
//! and `rflysat report --baseline` (exit 1, and report.html shows it), and `rflysat merge`
//! aggregates a Monte Carlo family split across shards whole.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

fn rflysat(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("runs rflysat")
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A one-case campaign: the default quad hovers and motor 1 drops to `efficiency`. The case id
/// depends only on the names, so two efficiencies give the same case (a changed definition).
fn hover_campaign(efficiency: f64) -> String {
    format!(
        "name: regression demo\nid: regress\ndescription: motor 1 at {efficiency}\n\
defaults: {{mode: sil, seed: 1, max_time_s: 20}}\n\
faults:\n  m1: {{kind: motor_efficiency, with: {{efficiency: [{efficiency}, 1.0, 1.0, 1.0]}}}}\n\
sequences:\n  hover: [arm, {{takeoff: {{alt_m: 5}}}}, {{wait: {{s: 4}}}}, {{inject: {{fault: m1}}}}, {{wait: {{s: 8}}}}]\n\
cases:\n  - {{id: motor1, frame: rflysim-quadx-default, faults: [m1], sequence: hover}}\n"
    )
}

fn run_campaign(dir: &Path, name: &str, yaml: &str, extra: &[&str]) -> std::path::PathBuf {
    let file = dir.join(format!("{name}.yaml"));
    std::fs::write(&file, yaml).unwrap();
    let out = dir.join(name);
    let mut args = vec![
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let o = rflysat(&args);
    assert!(code(&o) <= 1, "run {name}: {}", text(&o));
    out
}

#[test]
fn a_deliberate_regression_is_caught_end_to_end_and_shown_in_the_html_report() {
    let tmp = tempfile::tempdir().unwrap();
    let base = run_campaign(tmp.path(), "base", &hover_campaign(0.9), &[]);
    // The "new software": motor 1 far weaker, the vehicle now falls.
    let new = run_campaign(tmp.path(), "new", &hover_campaign(0.3), &[]);
    let (b, n) = (base.to_str().unwrap(), new.to_str().unwrap());

    // Same results: no regression, the gate passes.
    let o = rflysat(&["compare", b, b, "--fail-on-regression"]);
    assert_eq!(code(&o), 0, "{}", text(&o));
    assert!(text(&o).contains("0 regressions"), "{}", text(&o));

    // The regression: listed, exit 1 with the gate, 0 without it.
    let html_dir = tmp.path().join("cmp");
    let o = rflysat(&[
        "compare",
        b,
        n,
        "--fail-on-regression",
        "--html",
        html_dir.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 1, "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("1 regressions") && t.contains("REGRESSION") && t.contains("now falls"),
        "{t}"
    );
    assert!(
        t.contains("[case definition changed]"),
        "the fault changed: {t}"
    );
    assert_eq!(code(&rflysat(&["compare", b, n])), 0);
    let html = std::fs::read_to_string(html_dir.join("report.html")).unwrap();
    assert!(
        html.contains("<h2>Regression against baseline</h2>"),
        "{html}"
    );
    assert!(html.contains("1 regression against the baseline"));
    assert!(html.contains("<td>motor1</td>") && html.contains("now falls"));

    // `rflysat report --baseline`: the same section in the run's own report directory.
    let results = new.join("results.json");
    let o = rflysat(&[
        "report",
        results.to_str().unwrap(),
        "--baseline",
        b,
        "--fail-on-regression",
    ]);
    assert_eq!(code(&o), 1, "{}", text(&o));
    let html = std::fs::read_to_string(new.join("report.html")).unwrap();
    assert!(html.contains("<h2>Regression against baseline</h2>"));
    assert!(html.contains("regression</span>"), "badge of the row");
    // Without a baseline the report has no such section; a bad baseline is a clear error.
    let o = rflysat(&["report", results.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", text(&o));
    let html = std::fs::read_to_string(new.join("report.html")).unwrap();
    assert!(!html.contains("Regression against baseline"));
    let missing = tmp.path().join("nope.json");
    let o = rflysat(&[
        "report",
        results.to_str().unwrap(),
        "--baseline",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", text(&o));
    assert!(text(&o).contains("nope.json"), "{}", text(&o));
}

/// A family of 8 seeds of one short case (motor 1 near the no-fall margin, so seeds differ).
const FAMILY: &str = "name: mc merge\nid: mc-merge\ndescription: family split over shards\n\
defaults: {mode: sil, max_time_s: 20}\n\
faults:\n  m1: {kind: motor_efficiency, with: {efficiency: [0.423, 1.0, 1.0, 1.0]}}\n\
sequences:\n  hover: [arm, {takeoff: {alt_m: 5}}, {wait: {s: 4}}, {inject: {fault: m1}}, {wait: {s: 8}}]\n\
cases:\n  - {id: weak, frame: rflysim-quadx-default, faults: [m1], sequence: hover, seeds: {start: 1, count: 8}}\n\
monte_carlo: {min_seeds: 2, histogram_bins: 5}\n\
gates: {max_crash_rate_upper: 0.01}\n";

fn monte_carlo_of(dir: &Path) -> serde_json::Value {
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    r.get("monte_carlo")
        .cloned()
        .unwrap_or(serde_json::Value::Null)
}

#[test]
fn merge_aggregates_a_monte_carlo_family_split_across_shards_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = run_campaign(tmp.path(), "whole", FAMILY, &[]);
    let expected = monte_carlo_of(&whole);
    assert_eq!(expected[0]["flights"], 8, "{expected}");
    let shards: Vec<_> = ["1/2", "2/2"]
        .iter()
        .enumerate()
        .map(|(i, s)| run_campaign(tmp.path(), &format!("shard{i}"), FAMILY, &["--shard", s]))
        .collect();
    // The family really is split: no shard saw all 8 seeds.
    for s in &shards {
        let mc = monte_carlo_of(s);
        let seen = mc.get(0).and_then(|f| f["flights"].as_u64()).unwrap_or(0);
        assert!(seen < 8, "shard {} saw the whole family", s.display());
    }
    // The campaign found from the results' source path, and given explicitly.
    let campaign = tmp.path().join("whole.yaml");
    for extra in [vec![], vec!["--campaign", campaign.to_str().unwrap()]] {
        let out = tmp.path().join(format!("merged{}", extra.len()));
        let mut args = vec![
            "merge",
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra.iter().copied());
        let o = rflysat(&args);
        // 8 flights cannot show a Wilson upper bound ≤ 0.01: the merged gate fails.
        assert_eq!(code(&o), 1, "{}", text(&o));
        assert!(
            text(&o).contains("FAIL monte carlo") && !text(&o).contains("warning"),
            "{}",
            text(&o)
        );
        assert_eq!(monte_carlo_of(&out), expected);
    }
    // A campaign that is not the one the shards ran is refused.
    let other = tmp.path().join("other.yaml");
    std::fs::write(&other, FAMILY.replace("count: 8", "count: 9")).unwrap();
    let o = rflysat(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        tmp.path().join("bad").to_str().unwrap(),
        "--campaign",
        other.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", text(&o));
    assert!(
        text(&o).contains("differs from the campaign"),
        "{}",
        text(&o)
    );
}
