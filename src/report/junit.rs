//! `junit.xml`: one testsuite per campaign (per campaign × frame when the campaign flies
//! several frames), one testcase per case.
//!
//! * name = case id, classname = `<campaign id>.<frame>`;
//! * a failed case carries `<failure>`: message = its first broken gate, type = that gate's
//!   name, text = every broken gate with its numbers, one per line;
//! * an errored case (`error`, `rig-error`) carries `<error>` with the reason;
//! * properties: case hash, seed, frame, mode, every fault's id/hex/name/kind/params, and the
//!   safety results (score, level, P_crash, fall, fall velocity, status, fault effective);
//! * system-out: the case's event log, one `t_s event detail` line per event.
//!
//! Beyond the cases, a testsuite `<campaign id>.campaign` (only when there is something to
//! put in it) holds one testcase per gated Monte Carlo family (`monte_carlo:<family>`, failing
//! when its crash-rate bound broke `max_crash_rate_upper`, skipped when a shard deferred it to
//! the merge), one per search (`search:<name>[<frame>]`, failing when no threshold was found),
//! and one `run:<gate>` per run-level failure (cases not run, shards missing): a CI that reads
//! only JUnit goes red exactly when `rflysat gate` fails (see [`crate::results::outcome::Outcome`]).
//!
//! No timestamps or durations: the results carry no wall clock, and simulated time is not a
//! test's run time.

use crate::results::Verdict;
use crate::results::{CaseResult, Results};
use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};

use super::summary::frames;

/// Class name of a case's testcase.
pub fn classname(campaign_id: &str, frame: &str) -> String {
    format!("{campaign_id}.{frame}")
}

/// Builds the JUnit report.
pub fn build(results: &Results) -> Report {
    build_with(results, None)
}

/// [`build`], reading the event logs of failing cases from their per-case files in
/// `flights` (see [`crate::results::detail`]) when the records do not carry them.
pub fn build_with(results: &Results, flights: Option<&std::path::Path>) -> Report {
    let id = &results.campaign.id;
    let mut report = Report::new(id.as_str());
    let frames = frames(results);
    if frames.is_empty() {
        report.add_test_suite(TestSuite::new(id.as_str()));
    }
    for frame in &frames {
        let mut suite = suite_head(results, frames.len(), frame);
        for case in results.cases.iter().filter(|c| c.frame == *frame) {
            suite.add_test_case(test_case(id, case, flights));
        }
        report.add_test_suite(suite);
    }
    if let Some(suite) = campaign_suite(results) {
        report.add_test_suite(suite);
    }
    report
}

/// The testsuite of what is not one case: families, searches, run-level failures.
fn campaign_suite(results: &Results) -> Option<TestSuite> {
    let id = &results.campaign.id;
    let outcome = crate::results::outcome::Outcome::of(results);
    let classname = format!("{id}.campaign");
    let mut cases = Vec::new();
    let failing = |message: &str, kind: &str, text: &str| {
        let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
        st.set_message(message);
        st.set_type(kind);
        st.set_description(text);
        st
    };
    for f in results
        .monte_carlo
        .iter()
        .filter(|f| f.max_crash_rate_upper.is_some())
    {
        let bound = f.max_crash_rate_upper.unwrap_or(f64::NAN);
        let rate = crate::results::outcome::crash_rate_text(f);
        let text = format!("max_crash_rate_upper {bound}: {rate}");
        let failure = outcome.failures.iter().find(|x| {
            x.subject == crate::results::outcome::Subject::MonteCarlo && x.id == f.family
        });
        let status = match failure {
            Some(x) => failing(&format!("{}: {}", x.gate, x.message), &x.gate, &text),
            None if f.gate_deferred => {
                let mut st = TestCaseStatus::skipped();
                st.set_message("max_crash_rate_upper deferred to merge (a shard holds some seeds)");
                st.set_description(text);
                st
            }
            None => TestCaseStatus::success(),
        };
        let mut tc = TestCase::new(format!("monte_carlo:{}", f.family), status);
        tc.set_classname(classname.as_str());
        for (k, v) in [
            ("frame", f.frame.clone()),
            ("faults", f.faults.join(",")),
            ("flights", f.flights.to_string()),
            ("errors", f.errors.to_string()),
            ("crashes", f.crashes.to_string()),
            ("crash_rate", f.crash_rate.to_string()),
            ("crash_rate_lo", f.crash_rate_interval.lo.to_string()),
            ("crash_rate_hi", f.crash_rate_interval.hi.to_string()),
            ("confidence", f.confidence.to_string()),
            ("max_crash_rate_upper", bound.to_string()),
        ] {
            tc.add_property(Property::new(k, v));
        }
        cases.push(tc);
    }
    for s in &results.searches {
        let status = if s.status == "found" {
            TestCaseStatus::success()
        } else {
            failing(
                &format!("search: {}: {}", s.status, s.message),
                "search",
                &s.message,
            )
        };
        let mut tc = TestCase::new(format!("search:{}[{}]", s.name, s.frame), status);
        tc.set_classname(classname.as_str());
        tc.add_property(Property::new("status", s.status.as_str()));
        cases.push(tc);
    }
    for f in outcome
        .failures
        .iter()
        .filter(|f| f.subject == crate::results::outcome::Subject::Run)
    {
        let mut tc = TestCase::new(
            format!("run:{}", f.gate),
            failing(&f.message, &f.gate, &f.message),
        );
        tc.set_classname(classname.as_str());
        cases.push(tc);
    }
    if cases.is_empty() {
        return None;
    }
    let mut suite = TestSuite::new(classname.as_str());
    suite.add_property(Property::new("campaign", id.as_str()));
    suite.add_test_cases(cases);
    Some(suite)
}

/// Writes `junit.xml` to `w` case by case, each testcase serialised on its own as it is
/// written, so memory does not grow with the number of cases (quick-junit's [`Report`] holds
/// every testcase and its serialised text at once: hundreds of MB at 100,000 cases). The
/// bytes are those of [`render_with`]: the suites' start tags and properties, the campaign
/// suite and the closing tags come from quick-junit's serialisation of the report without its
/// testcases (their counts set), and each testcase from quick-junit's serialisation of a
/// one-testcase report, cut at its element.
pub fn write_with(
    results: &Results,
    flights: Option<&std::path::Path>,
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let id = &results.campaign.id;
    let frames = frames(results);
    let xml = |r: &Report| r.to_string().map_err(std::io::Error::other);
    if frames.is_empty() {
        return w.write_all(
            render_with(results, flights)
                .map_err(std::io::Error::other)?
                .as_bytes(),
        );
    }
    // The report without its testcases: each frame's suite with its counts and properties.
    let mut skeleton = Report::new(id.as_str());
    for frame in &frames {
        let mut suite = suite_head(results, frames.len(), frame);
        for case in results.cases.iter().filter(|c| c.frame == *frame) {
            suite.tests += 1;
            match case.verdict {
                Verdict::Pass => {}
                Verdict::Fail => suite.failures += 1,
                Verdict::Error | Verdict::RigError => suite.errors += 1,
            }
        }
        skeleton.add_test_suite(suite);
    }
    if let Some(suite) = campaign_suite(results) {
        skeleton.add_test_suite(suite);
    }
    let text = xml(&skeleton)?;
    // Every frame suite has properties, so each ends with its own closing tag, in order.
    const SUITE_END: &str = "\n    </testsuite>";
    const CASE_START: &str = "\n        <testcase";
    let mut at = 0;
    for frame in &frames {
        // `at` is the previous suite's end tag (or the start): look past it.
        let from = if at == 0 { 0 } else { at + SUITE_END.len() };
        let end = from
            + text[from..]
                .find(SUITE_END)
                .ok_or_else(|| std::io::Error::other("junit: a testsuite without its end tag"))?;
        w.write_all(&text.as_bytes()[at..end])?;
        for case in results.cases.iter().filter(|c| c.frame == *frame) {
            let mut one = TestSuite::new("");
            one.add_test_case(test_case(id, case, flights));
            let mut r = Report::new("");
            r.add_test_suite(one);
            let t = xml(&r)?;
            let (Some(from), Some(to)) = (t.find(CASE_START), t.rfind(SUITE_END)) else {
                return Err(std::io::Error::other(
                    "junit: a testcase not in its testsuite",
                ));
            };
            w.write_all(&t.as_bytes()[from..to])?;
        }
        at = end;
    }
    w.write_all(&text.as_bytes()[at..])?;
    if !text.ends_with('\n') {
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// A frame's testsuite without its testcases: name and properties.
fn suite_head(results: &Results, n_frames: usize, frame: &str) -> TestSuite {
    let id = &results.campaign.id;
    let name = if n_frames > 1 {
        classname(id, frame)
    } else {
        id.clone()
    };
    let mut suite = TestSuite::new(name);
    suite.add_property(Property::new("campaign", id.as_str()));
    suite.add_property(Property::new("frame", frame));
    suite.add_property(Property::new(
        "rflysat_version",
        results.campaign.rflysat_version.as_str(),
    ));
    suite.add_property(Property::new(
        "campaign_sha256",
        results.campaign.source_sha256.as_str(),
    ));
    suite.add_property(Property::new("catalog", results.campaign.catalog.as_str()));
    suite
}

/// Renders `junit.xml`.
pub fn render(results: &Results) -> Result<String, quick_junit::SerializeError> {
    render_with(results, None)
}

/// [`render`] with the failing cases' event logs read from `flights` where needed.
pub fn render_with(
    results: &Results,
    flights: Option<&std::path::Path>,
) -> Result<String, quick_junit::SerializeError> {
    let mut s = build_with(results, flights).to_string()?;
    if !s.ends_with('\n') {
        s.push('\n');
    }
    Ok(s)
}

fn status(case: &CaseResult) -> TestCaseStatus {
    match case.verdict {
        Verdict::Pass => TestCaseStatus::success(),
        Verdict::Fail => {
            let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
            if let Some(first) = case.gate_failures.first() {
                st.set_message(format!("{}: {}", first.gate, first.message));
                st.set_type(first.gate.as_str());
            }
            let text: Vec<String> = case
                .gate_failures
                .iter()
                .map(|g| format!("{}: {}", g.gate, g.message))
                .collect();
            st.set_description(text.join("\n"));
            st
        }
        Verdict::Error | Verdict::RigError => {
            let mut st = TestCaseStatus::non_success(NonSuccessKind::Error);
            let why = case.error.as_deref().unwrap_or("(no message recorded)");
            st.set_message(why);
            st.set_type(case.verdict.as_str());
            let mut text = why.to_string();
            for a in &case.attempts {
                text.push_str(&format!("\nearlier attempt: {a}"));
            }
            st.set_description(text);
            st
        }
    }
}

/// A case's test case. Only a case that did not pass carries its event log (system-out):
/// a passing case's log is in its `flights/CASE.json`, and repeating it for every case made
/// junit.xml grow with the campaign.
fn test_case(campaign_id: &str, case: &CaseResult, flights: Option<&std::path::Path>) -> TestCase {
    let mut tc = TestCase::new(case.id.as_str(), status(case));
    tc.set_classname(classname(campaign_id, &case.frame));
    for (k, v) in properties(case) {
        tc.add_property(Property::new(k, v));
    }
    if case.verdict != Verdict::Pass
        && let Some(d) = super::case_detail(flights, case)
        && !d.events.is_empty()
    {
        let log: Vec<String> = d
            .events
            .iter()
            .map(|e| {
                let line = format!("{:.3} {} {}", e.t_s, e.event, e.detail);
                line.trim_end().to_string()
            })
            .collect();
        tc.set_system_out(log.join("\n") + "\n");
    }
    tc
}

/// The properties of a case, in a fixed order.
pub fn properties(case: &CaseResult) -> Vec<(String, String)> {
    let mut p: Vec<(String, String)> = vec![
        ("verdict".into(), case.verdict.as_str().into()),
        ("case_hash".into(), case.hash.clone()),
        ("seed".into(), case.seed.to_string()),
        ("frame".into(), case.frame.clone()),
        (
            "mode".into(),
            match case.mode {
                crate::results::Mode::Sil => "sil".into(),
                crate::results::Mode::Hil => "hil".into(),
            },
        ),
    ];
    if let Some(rig) = &case.rig {
        p.push(("rig".into(), rig.clone()));
    }
    if !case.attempts.is_empty() {
        p.push(("earlier_attempts".into(), case.attempts.len().to_string()));
    }
    if !case.traces.is_empty() {
        p.push(("traces".into(), case.traces.join(",")));
    }
    for (i, f) in case.faults.iter().enumerate() {
        let key = |k: &str| format!("fault.{i}.{k}");
        if let Some(id) = f.id {
            p.push((key("id"), id.to_string()));
        }
        if let Some(hex) = &f.hex {
            p.push((key("hex"), hex.clone()));
        }
        if let Some(k) = &f.key {
            p.push((key("key"), k.clone()));
        }
        p.push((key("name"), f.name.clone()));
        let kinds: Vec<&str> = f.effects.iter().map(|k| k.name()).collect();
        p.push((key("kind"), kinds.join(",")));
        if !f.params.is_empty() {
            let params: Vec<String> = f.params.iter().map(|x| x.to_string()).collect();
            p.push((key("params"), params.join(",")));
        }
        p.push((key("penalty_k"), f.penalty_k.to_string()));
    }
    if let Some(a) = &case.assessment {
        p.push(("safety_score".into(), a.safety_score.to_string()));
        p.push(("safety_level".into(), a.safety_level.to_string()));
        p.push(("p_crash".into(), a.p_crash.to_string()));
        p.push(("penalty_k".into(), a.penalty_k.to_string()));
        p.push(("eta".into(), a.eta.to_string()));
        p.push(("is_fall".into(), a.is_fall.to_string()));
        p.push(("fall_vel_mps".into(), a.fall_vel_mps.to_string()));
        if let Some(t) = a.fall_time_s {
            p.push(("fall_time_s".into(), t.to_string()));
        }
        p.push((
            "status_after_fault".into(),
            a.status_after_fault
                .clone()
                .unwrap_or_else(|| "none".into()),
        ));
        p.push((
            "fault_effective".into(),
            a.fault_effective
                .map_or_else(|| "none".into(), |b| b.to_string()),
        ));
        p.push(("fmea_rpn".into(), a.fmea.rpn.to_string()));
        p.push(("fmea_ap".into(), a.fmea.action_priority.clone()));
    }
    p
}
