//! Gates that cannot fail are errors, not passes: `validate` (and `run`) refuse them with
//! exit 2 at the offending key. A campaign with no gate at all is allowed, with a warning.
//! One registry names every gate the campaign format has.

use rflysat::results::gates::{REGISTRY, Scope};
use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

const HEAD: &str = "\
name: Gates
id: gates
defaults: {mode: sil, catalog: rflysim-default, max_time_s: 6}
frames: [rflysim-quadx-default]
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [0.8, 1, 1, 1]}, onset: {at_s: 1}}
sequences:
  hover: [arm, {takeoff: {alt_m: 1}}, {wait: {s: 2}}]
";

fn validate(dir: &Path, body: &str, command: &str) -> Output {
    std::fs::write(dir.join("c.yaml"), format!("{HEAD}{body}")).unwrap();
    let mut c = Command::new(BIN);
    c.arg(command).arg("c.yaml").current_dir(dir);
    if command == "run" {
        c.args(["--out", "out", "--quiet"]);
    }
    c.output().unwrap()
}

/// `rflysat validate` on a campaign of the whole `text` (not built on HEAD).
fn validate_text(dir: &Path, text: &str) -> Output {
    std::fs::write(dir.join("c.yaml"), text).unwrap();
    Command::new(BIN)
        .args(["validate", "c.yaml"])
        .current_dir(dir)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Line number (1-based) of the first line of HEAD + body containing `needle`.
fn line_of(body: &str, needle: &str) -> usize {
    format!("{HEAD}{body}")
        .lines()
        .position(|l| l.contains(needle))
        .unwrap()
        + 1
}

#[test]
fn an_mtbf_gate_without_population_or_claimed_mtbf_is_refused_at_its_key() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover}
gates:
  no_fall: true
  mtbf_required_le_claimed: true
";
    let o = validate(tmp.path(), body, "validate");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let at = format!(
        "c.yaml:{}:3: gates.mtbf_required_le_claimed: mtbf_required_le_claimed cannot fail: the campaign has no `population`",
        line_of(body, "mtbf_required_le_claimed")
    );
    assert!(err.contains(&at), "expected `{at}` in: {err}");

    // With a population but no claimed MTBF, it still has nothing to compare with.
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover}
population: [{name: d1, people_per_m2: 0.002753}]
mitigations: [0.8]
gates: {no_fall: true, mtbf_required_le_claimed: true}
";
    let o = validate(tmp.path(), body, "validate");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let line = line_of(body, "mtbf_required_le_claimed");
    assert!(
        err.contains(&format!("c.yaml:{line}:24: gates.mtbf_required_le_claimed"))
            && err.contains("no fault claims an MTBF"),
        "{err}"
    );
    // `run` refuses it the same way, before flying anything.
    let o = validate(tmp.path(), body, "run");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!tmp.path().join("out/results.json").exists());

    // A claimed MTBF makes it a gate that can fail: accepted.
    let body = "\
faults:
  claimed: {kind: motor_efficiency, with: {efficiency: [0.8, 1, 1, 1]}, onset: {at_s: 1}, fmea: {mtbf_h: 1000}}
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [claimed], sequence: hover}
population: [{name: d1, people_per_m2: 0.002753}]
mitigations: [0.8]
gates: {no_fall: true, mtbf_required_le_claimed: true}
";
    let text = HEAD.replace(
        "faults:\n  weak: {kind: motor_efficiency, with: {efficiency: [0.8, 1, 1, 1]}, onset: {at_s: 1}}\n",
        "",
    );
    let o = validate_text(tmp.path(), &format!("{text}{body}"));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_crash_rate_gate_on_single_seed_cases_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover, seed: 3}
gates: {no_fall: true, max_crash_rate_upper: 0.1}
";
    let o = validate(tmp.path(), body, "validate");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "c.yaml:{}:24: gates.max_crash_rate_upper: max_crash_rate_upper cannot fail: no case has 2 or more seeds",
            line_of(body, "max_crash_rate_upper")
        )),
        "{err}"
    );
    // Seeds make a family the gate can fail.
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover, seeds: {count: 3}}
gates: {no_fall: true, max_crash_rate_upper: 0.1}
";
    let o = validate(tmp.path(), body, "validate");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn elos_parameters_with_no_population_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover}
elos: {exposed_area_m2: 0.5}
gates: {no_fall: true}
";
    let o = validate(tmp.path(), body, "validate");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "c.yaml:{}:1: elos: no `population`",
            line_of(body, "elos:")
        )),
        "{err}"
    );
}

#[test]
fn a_campaign_with_no_gate_is_valid_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover}
";
    let o = validate(tmp.path(), body, "validate");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning: no gate configured: every flown case will pass"),
        "{err}"
    );
}

/// A search fails the run when it is not `found`, so a campaign of searches only (like the
/// shipped safety-margin.yaml) is not told that every case will pass.
#[test]
fn a_campaign_of_searches_only_gets_no_no_gate_warning() {
    let o = Command::new(BIN)
        .args(["validate", "campaigns/safety-margin.yaml"])
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("no gate configured"), "{err}");
}

#[test]
fn the_registry_names_every_gate_of_the_campaign_format_once() {
    let schema = serde_json::to_value(rflysat::campaign::schema()).unwrap();
    let gates = &schema["$defs"]["Gates"]["properties"];
    let mut keys: Vec<&str> = gates
        .as_object()
        .expect("Gates in the schema")
        .keys()
        .map(String::as_str)
        .collect();
    keys.sort_unstable();
    let mut names: Vec<&str> = REGISTRY.iter().map(|g| g.name).collect();
    names.sort_unstable();
    assert_eq!(keys, names);
    for g in REGISTRY {
        assert!(
            !g.meaning.is_empty() && !g.traces_to.is_empty(),
            "{}",
            g.name
        );
    }
    assert!(
        REGISTRY
            .iter()
            .any(|g| g.name == "max_crash_rate_upper" && g.scope == Scope::Family)
    );
}

/// `max_crash_rate_upper: 1` passes every family (a Wilson upper bound is never above 1), as
/// `max_p_crash: 1` passes every case: refused at its key.
#[test]
fn a_crash_rate_bound_of_one_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "\
cases:
  - {id: W, frame: rflysim-quadx-default, faults: [weak], sequence: hover, seeds: {count: 3}}
gates: {no_fall: true, max_crash_rate_upper: 1}
";
    let o = validate(tmp.path(), body, "validate");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "c.yaml:{}:24: gates.max_crash_rate_upper: max_crash_rate_upper 1 cannot fail",
            line_of(body, "max_crash_rate_upper")
        )),
        "{err}"
    );
    let o = validate(
        tmp.path(),
        &body.replace("upper: 1}", "upper: 0.99}"),
        "validate",
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// A link loss has no effect check (`fault_effective` stays unset: what it did shows in the
/// mission's completion), so `require_fault_effective` over link losses alone cannot fail.
#[test]
fn require_fault_effective_over_link_losses_alone_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "\
cases:
  - {id: L, frame: rflysim-quadx-default, faults: [cut], sequence: hover}
gates: {no_fall: true, require_fault_effective: true}
";
    let text = HEAD.replace(
        "weak: {kind: motor_efficiency, with: {efficiency: [0.8, 1, 1, 1]}, onset: {at_s: 1}}",
        "cut: {kind: link_loss, onset: {at_s: 1}}",
    );
    let o = validate_text(tmp.path(), &format!("{text}{body}"));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let line = format!("{text}{body}")
        .lines()
        .position(|l| l.contains("require_fault_effective"))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!(
            "c.yaml:{line}:24: gates.require_fault_effective: require_fault_effective cannot fail: the only faults injected are link losses"
        )),
        "{err}"
    );
    // With a fault the flight checks beside it, the gate can fail: accepted.
    let both = text.replace(
        "  cut: {kind: link_loss, onset: {at_s: 1}}\n",
        "  cut: {kind: link_loss, onset: {at_s: 1}}\n  weak: {kind: motor_efficiency, with: {efficiency: [0.8, 1, 1, 1]}, onset: {at_s: 1}}\n",
    );
    let body = body.replace("faults: [cut]", "faults: [cut, weak]");
    let o = validate_text(tmp.path(), &format!("{both}{body}"));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
