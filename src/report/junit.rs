//! `junit.xml`: one testsuite per campaign (per campaign × frame when the campaign flies
//! several frames), one testcase per case.
//!
//! * name = case id, classname = `<campaign id>.<frame>`;
//! * a failed case carries `<failure>`: message = its first broken gate, type = that gate's
//!   name, text = every broken gate with its numbers, one per line;
//! * an errored case (`error`, `rig-error`) carries `<error>` with the reason;
//! * properties: case hash, seed, frame, mode, rig, for a PX4 rig case the firmware version and
//!   git hash and the files kept from it (`autopilot_file.N`: its console and ULog, relative to
//!   the output directory), every fault's id/hex/name/kind/params, and the safety results
//!   (score, level, P_crash, fall, fall velocity, status, fault effective);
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
//!
//! The file is written by our own small writer, case by case, straight to its output (memory
//! does not grow with the number of cases): the elements, attributes, their order and the
//! four-space indentation are those quick-junit 0.8 wrote (the file's bytes did not change
//! when the writer replaced it), and every attribute value and text is escaped for XML
//! ([`escape`]).

use crate::results::CaseResult;
use crate::results::Verdict;
use crate::results::stream::ResultsStream;
use std::borrow::Cow;
use std::io::{self, Write};

/// Class name of a case's testcase.
pub fn classname(campaign_id: &str, frame: &str) -> String {
    format!("{campaign_id}.{frame}")
}

/// `s` escaped for an XML attribute value (`attr`) or element text: `< > & ' "` as entities;
/// in attributes also tab, line feed and carriage return as character references (a parser
/// would otherwise normalise them to spaces), in text the carriage return (else read back as
/// a line feed); characters XML 1.0 does not allow (C0 controls but tab, line feed and
/// carriage return; U+FFFE, U+FFFF) are left out.
pub fn escape(s: &str, attr: bool) -> Cow<'_, str> {
    let special = |c: char| {
        matches!(
            c,
            '<' | '>' | '&' | '\'' | '"' | '\r' | '\u{FFFE}' | '\u{FFFF}'
        ) || (c < ' ' && (attr || c != '\n') && (attr || c != '\t'))
    };
    if !s.contains(special) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '\'' => out.push_str("&apos;"),
            '"' => out.push_str("&quot;"),
            '\r' => out.push_str("&#13;"),
            '\n' if attr => out.push_str("&#10;"),
            '\t' if attr => out.push_str("&#9;"),
            '\n' | '\t' => out.push(c),
            '\u{FFFE}' | '\u{FFFF}' => {}
            c if c < ' ' => {}
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// How a testcase ended.
enum Status {
    Success,
    /// `<failure>`, `<error>` or `<skipped>` with its optional attributes and text.
    NonSuccess {
        tag: &'static str,
        message: Option<String>,
        ty: Option<String>,
        text: Option<String>,
    },
}

impl Status {
    fn failure(message: Option<String>, ty: Option<String>, text: String) -> Status {
        Status::NonSuccess {
            tag: "failure",
            message,
            ty,
            text: Some(text),
        }
    }
}

/// One testcase as written.
struct TestCase {
    name: String,
    classname: String,
    properties: Vec<(String, String)>,
    status: Status,
    system_out: Option<String>,
}

/// Suite counts, as the `testsuite` and `testsuites` attributes give them.
#[derive(Default, Clone, Copy)]
struct Counts {
    tests: usize,
    skipped: usize,
    failures: usize,
    errors: usize,
}

impl Counts {
    fn add(&mut self, o: Counts) {
        self.tests += o.tests;
        self.skipped += o.skipped;
        self.failures += o.failures;
        self.errors += o.errors;
    }
    fn of(tc: &TestCase) -> Counts {
        let mut c = Counts {
            tests: 1,
            ..Counts::default()
        };
        match &tc.status {
            Status::Success => {}
            Status::NonSuccess { tag: "failure", .. } => c.failures = 1,
            Status::NonSuccess { tag: "error", .. } => c.errors = 1,
            Status::NonSuccess { .. } => c.skipped = 1,
        }
        c
    }
}

/// Writes `<name a="v" ...` (no closing `>`), at `indent` spaces.
fn open(w: &mut dyn Write, indent: usize, name: &str, attrs: &[(&str, &str)]) -> io::Result<()> {
    write!(w, "{:indent$}<{name}", "")?;
    for (k, v) in attrs {
        write!(w, " {k}=\"{}\"", escape(v, true))?;
    }
    Ok(())
}

fn properties_element(
    w: &mut dyn Write,
    indent: usize,
    props: &[(impl AsRef<str>, impl AsRef<str>)],
) -> io::Result<()> {
    if props.is_empty() {
        return Ok(());
    }
    writeln!(w, "{:indent$}<properties>", "")?;
    for (k, v) in props {
        open(
            w,
            indent + 4,
            "property",
            &[("name", k.as_ref()), ("value", v.as_ref())],
        )?;
        w.write_all(b"/>\n")?;
    }
    writeln!(w, "{:indent$}</properties>", "")
}

/// Writes one testcase (at the indentation of a suite's children).
fn write_test_case(w: &mut dyn Write, tc: &TestCase) -> io::Result<()> {
    const IN: usize = 8;
    open(
        w,
        IN,
        "testcase",
        &[("name", &tc.name), ("classname", &tc.classname)],
    )?;
    if tc.properties.is_empty() && tc.system_out.is_none() && matches!(tc.status, Status::Success) {
        return w.write_all(b"/>\n");
    }
    w.write_all(b">\n")?;
    properties_element(w, IN + 4, &tc.properties)?;
    if let Status::NonSuccess {
        tag,
        message,
        ty,
        text,
    } = &tc.status
    {
        let mut attrs: Vec<(&str, &str)> = Vec::new();
        if let Some(m) = message {
            attrs.push(("message", m));
        }
        if let Some(t) = ty {
            attrs.push(("type", t));
        }
        open(w, IN + 4, tag, &attrs)?;
        match text {
            Some(t) => writeln!(w, ">{}</{tag}>", escape(t, false))?,
            None => w.write_all(b"/>\n")?,
        }
    }
    if let Some(out) = &tc.system_out {
        writeln!(
            w,
            "{:i$}<system-out>{}</system-out>",
            "",
            escape(out, false),
            i = IN + 4
        )?;
    }
    writeln!(w, "{:IN$}</testcase>", "")
}

/// Writes a testsuite's start tag and properties (`children`: it has any).
fn write_suite_head(
    w: &mut dyn Write,
    name: &str,
    c: Counts,
    props: &[(&str, &str)],
    children: bool,
) -> io::Result<()> {
    let (t, s, e, f) = (
        c.tests.to_string(),
        c.skipped.to_string(),
        c.errors.to_string(),
        c.failures.to_string(),
    );
    open(
        w,
        4,
        "testsuite",
        &[
            ("name", name),
            ("tests", &t),
            ("skipped", &s),
            ("errors", &e),
            ("failures", &f),
        ],
    )?;
    if !children && props.is_empty() {
        return w.write_all(b"/>\n");
    }
    w.write_all(b">\n")?;
    properties_element(w, 8, props)
}

/// Writes `junit.xml` to `w`, case by case: a first pass over the cases counts each frame's
/// suite, a pass per frame writes its testcases, each built, written and dropped in turn, so
/// memory does not grow with the number of cases.
pub fn write_with(
    results: &ResultsStream,
    flights: Option<&std::path::Path>,
    w: &mut dyn Write,
) -> io::Result<()> {
    let id = &results.campaign.id;
    // Frames in order of first appearance, and each one's counts.
    let mut frames: Vec<String> = Vec::new();
    let mut suites: Vec<Counts> = Vec::new();
    for case in results.cases() {
        let k = match frames.iter().position(|f| *f == case.frame) {
            Some(k) => k,
            None => {
                frames.push(case.frame.clone());
                suites.push(Counts::default());
                frames.len() - 1
            }
        };
        {
            let c = &mut suites[k];
            c.tests += 1;
            match case.verdict {
                Verdict::Pass => {}
                Verdict::Fail => c.failures += 1,
                Verdict::Error | Verdict::RigError => c.errors += 1,
            }
        }
    }
    let campaign = campaign_cases(results);
    let mut campaign_counts = Counts::default();
    for tc in &campaign {
        campaign_counts.add(Counts::of(tc));
    }
    let mut total = Counts::default();
    for c in &suites {
        total.add(*c);
    }
    total.add(campaign_counts);

    w.write_all(b"<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n")?;
    let (t, s, f, e) = (
        total.tests.to_string(),
        total.skipped.to_string(),
        total.failures.to_string(),
        total.errors.to_string(),
    );
    open(
        w,
        0,
        "testsuites",
        &[
            ("name", id),
            ("tests", &t),
            ("skipped", &s),
            ("failures", &f),
            ("errors", &e),
        ],
    )?;
    w.write_all(b">\n")?;
    if frames.is_empty() {
        // No case: one empty suite named after the campaign.
        write_suite_head(w, id, Counts::default(), &[], false)?;
    }
    for (frame, counts) in frames.iter().zip(&suites) {
        let name = if frames.len() > 1 {
            classname(id, frame)
        } else {
            id.clone()
        };
        let meta = &results.campaign;
        let props = [
            ("campaign", id.as_str()),
            ("frame", frame),
            ("rflysat_version", meta.rflysat_version.as_str()),
            ("campaign_sha256", meta.source_sha256.as_str()),
            ("catalog", meta.catalog.as_str()),
        ];
        write_suite_head(w, &name, *counts, &props, true)?;
        for case in results.cases().filter(|c| c.frame == *frame) {
            write_test_case(w, &test_case(id, &case, flights))?;
        }
        w.write_all(b"    </testsuite>\n")?;
    }
    if !campaign.is_empty() {
        let name = format!("{id}.campaign");
        write_suite_head(w, &name, campaign_counts, &[("campaign", id)], true)?;
        for tc in &campaign {
            write_test_case(w, tc)?;
        }
        w.write_all(b"    </testsuite>\n")?;
    }
    w.write_all(b"</testsuites>\n")
}

/// The testcases of what is not one case (the `<campaign id>.campaign` suite): gated Monte
/// Carlo families, searches, run-level failures.
fn campaign_cases(results: &ResultsStream) -> Vec<TestCase> {
    let id = &results.campaign.id;
    let outcome = crate::results::outcome::Outcome::of_stream(results);
    let classname = format!("{id}.campaign");
    let mut cases = Vec::new();
    let failing = |message: &str, kind: &str, text: &str| {
        Status::failure(
            Some(message.to_string()),
            Some(kind.to_string()),
            text.into(),
        )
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
            None if f.gate_deferred => Status::NonSuccess {
                tag: "skipped",
                message: Some(
                    "max_crash_rate_upper deferred to merge (a shard holds some seeds)".into(),
                ),
                ty: None,
                text: Some(text),
            },
            None => Status::Success,
        };
        let properties = [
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
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        cases.push(TestCase {
            name: format!("monte_carlo:{}", f.family),
            classname: classname.clone(),
            properties,
            status,
            system_out: None,
        });
    }
    for s in &results.searches {
        let status = if s.status == "found" {
            Status::Success
        } else {
            failing(
                &format!("search: {}: {}", s.status, s.message),
                "search",
                &s.message,
            )
        };
        cases.push(TestCase {
            name: format!("search:{}[{}]", s.name, s.frame),
            classname: classname.clone(),
            properties: vec![("status".into(), s.status.clone())],
            status,
            system_out: None,
        });
    }
    for f in outcome
        .failures
        .iter()
        .filter(|f| f.subject == crate::results::outcome::Subject::Run)
    {
        cases.push(TestCase {
            name: format!("run:{}", f.gate),
            classname: classname.clone(),
            properties: vec![],
            status: failing(&f.message, &f.gate, &f.message),
            system_out: None,
        });
    }
    cases
}

fn status(case: &CaseResult) -> Status {
    match case.verdict {
        Verdict::Pass => Status::Success,
        Verdict::Fail => {
            let first = case.gate_failures.first();
            let text: Vec<String> = case
                .gate_failures
                .iter()
                .map(|g| format!("{}: {}", g.gate, g.message))
                .collect();
            Status::failure(
                first.map(|g| format!("{}: {}", g.gate, g.message)),
                first.map(|g| g.gate.clone()),
                text.join("\n"),
            )
        }
        Verdict::Error | Verdict::RigError => {
            let why = case.error.as_deref().unwrap_or("(no message recorded)");
            let mut text = why.to_string();
            for a in &case.attempts {
                text.push_str(&format!("\nearlier attempt: {a}"));
            }
            Status::NonSuccess {
                tag: "error",
                message: Some(why.to_string()),
                ty: Some(case.verdict.as_str().to_string()),
                text: Some(text),
            }
        }
    }
}

/// A case's test case. Only a case that did not pass carries its event log (system-out):
/// a passing case's log is in its `flights/CASE.json`, and repeating it for every case made
/// junit.xml grow with the campaign.
fn test_case(campaign_id: &str, case: &CaseResult, flights: Option<&std::path::Path>) -> TestCase {
    let mut system_out = None;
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
        system_out = Some(log.join("\n") + "\n");
    }
    TestCase {
        name: case.id.clone(),
        classname: classname(campaign_id, &case.frame),
        properties: properties(case),
        status: status(case),
        system_out,
    }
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
    if let Some(run) = &case.rig_run {
        if let Some(v) = &run.firmware_version {
            p.push(("autopilot_version".into(), v.clone()));
        }
        if let Some(g) = &run.firmware_git_hash {
            p.push(("autopilot_git_hash".into(), g.clone()));
        }
        // PX4's console and its own ULog, relative to the output directory.
        for (i, f) in run.artifacts.iter().enumerate() {
            p.push((format!("autopilot_file.{i}"), f.clone()));
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::sample;
    use crate::results::{GateFailure, Results, SafetyLevel};

    /// A PX4 rig case names the firmware and the files kept from PX4, so a CI that shows
    /// only junit.xml points at PX4's console and ULog.
    #[test]
    fn a_px4_rig_case_names_its_firmware_and_px4s_files() {
        let mut c = sample::case(0, "HOVER", Verdict::Pass, None);
        assert!(
            !properties(&c)
                .iter()
                .any(|(k, _)| k.starts_with("autopilot")),
            "a SIL case has none"
        );
        c.rig_run = Some(crate::results::RigRun {
            firmware_version: Some("1.15.0-dev".into()),
            firmware_git_hash: Some("9ececfdd".into()),
            artifacts: vec![
                "artifacts/HOVER/px4-console.txt".into(),
                "artifacts/HOVER/log_0.ulg".into(),
            ],
            ..Default::default()
        });
        let p = properties(&c);
        let get = |k: &str| p.iter().find(|(key, _)| key == k).map(|(_, v)| v.as_str());
        assert_eq!(get("autopilot_version"), Some("1.15.0-dev"));
        assert_eq!(get("autopilot_git_hash"), Some("9ececfdd"));
        assert_eq!(
            get("autopilot_file.0"),
            Some("artifacts/HOVER/px4-console.txt")
        );
        assert_eq!(get("autopilot_file.1"), Some("artifacts/HOVER/log_0.ulg"));
    }

    #[test]
    fn escape_quotes_markup_and_drops_what_xml_does_not_allow() {
        assert_eq!(escape("plain text", true), "plain text");
        assert_eq!(
            escape("a<b & c>d 'e' \"f\"", false),
            "a&lt;b &amp; c&gt;d &apos;e&apos; &quot;f&quot;"
        );
        // Attributes keep line breaks and tabs as character references; text keeps them
        // as they are, but a carriage return (which a parser turns into a line feed).
        assert_eq!(escape("l1\nl2\tx\r", true), "l1&#10;l2&#9;x&#13;");
        assert_eq!(escape("l1\nl2\tx\r", false), "l1\nl2\tx&#13;");
        assert_eq!(
            escape("bell\u{7}nul\u{0}esc\u{1b}\u{FFFF}", true),
            "bellnulesc"
        );
        assert_eq!(escape("bell\u{7}", false), "bell");
    }

    /// Results with one passing case, one failing case and one errored case whose message has
    /// markup, quotes, a line break and a control character.
    fn results() -> Results {
        let mut fail = sample::case(
            1,
            "C<2>",
            Verdict::Fail,
            Some(sample::assessment(true, 0.1, SafetyLevel::Disaster)),
        );
        fail.gate_failures = vec![
            GateFailure {
                gate: "no_fall".into(),
                message: "fell at 12 s & \"hard\"".into(),
            },
            GateFailure {
                gate: "min_safety_score".into(),
                message: "0.1 < 0.5".into(),
            },
        ];
        let mut err = sample::case(2, "C3", Verdict::Error, None);
        err.error = Some("flight: bad <frame>\nsecond line\u{7}".into());
        Results {
            campaign: sample::meta("K&'1", 3),
            cases: vec![
                sample::case(
                    0,
                    "C1",
                    Verdict::Pass,
                    Some(sample::assessment(false, 0.9, SafetyLevel::Slight)),
                ),
                fail,
                err,
            ],
            searches: vec![],
            monte_carlo: vec![],
            twin: None,
        }
    }

    fn written(r: &Results) -> String {
        let mut out = Vec::new();
        write_with(&ResultsStream::from(r.clone()), None, &mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    /// quick-junit, an independent reader, gets every name, status, message and text back
    /// as written (the control character left out).
    #[test]
    fn quick_junit_reads_back_the_statuses_messages_and_texts() {
        let xml = written(&results());
        let report = quick_junit::Report::deserialize_from_str(&xml).unwrap();
        assert_eq!(report.name.as_ref().unwrap().as_str(), "K&'1");
        assert_eq!((report.tests, report.failures, report.errors), (3, 1, 1));
        let cases: Vec<&quick_junit::TestCase> = report
            .test_suites
            .iter()
            .flat_map(|s| &s.test_cases)
            .collect();
        assert_eq!(cases[1].name.as_str(), "C<2>");
        match &cases[1].status {
            quick_junit::TestCaseStatus::NonSuccess {
                kind: quick_junit::NonSuccessKind::Failure,
                message,
                ty,
                description,
                ..
            } => {
                assert_eq!(
                    message.as_ref().unwrap().as_str(),
                    "no_fall: fell at 12 s & \"hard\""
                );
                assert_eq!(ty.as_ref().unwrap().as_str(), "no_fall");
                assert_eq!(
                    description.as_ref().unwrap().as_str(),
                    "no_fall: fell at 12 s & \"hard\"\nmin_safety_score: 0.1 < 0.5"
                );
            }
            other => panic!("C<2> should fail: {other:?}"),
        }
        match &cases[2].status {
            quick_junit::TestCaseStatus::NonSuccess {
                kind: quick_junit::NonSuccessKind::Error,
                message,
                ty,
                ..
            } => {
                assert_eq!(
                    message.as_ref().unwrap().as_str(),
                    "flight: bad <frame>\nsecond line"
                );
                assert_eq!(ty.as_ref().unwrap().as_str(), "error");
            }
            other => panic!("C3 should be an error: {other:?}"),
        }
        assert!(matches!(
            cases[0].status,
            quick_junit::TestCaseStatus::Success { .. }
        ));
    }

    /// junitparser (PyPI) reads the same file: the suite counts and the error's message with
    /// its line break. Skips with a notice when python3 or junitparser is missing.
    #[test]
    fn junitparser_reads_back_the_messages() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("junit.xml");
        std::fs::write(&path, written(&results())).unwrap();
        let script = r#"
import sys, json
try:
    from junitparser import JUnitXml, Failure, Error
except ImportError:
    print("junitparser is not installed"); sys.exit(77)
xml = JUnitXml.fromfile(sys.argv[1])
out = []
for suite in xml:
    for case in suite:
        out.append([case.name, [[type(r).__name__, r.message, r.type] for r in case.result]])
print(json.dumps(out))
"#;
        let out = match std::process::Command::new("python3")
            .arg("-c")
            .arg(script)
            .arg(&path)
            .output()
        {
            Ok(o) => o,
            Err(e) => {
                println!("skipping: python3 not available ({e})");
                return;
            }
        };
        if out.status.code() == Some(77) {
            println!("skipping: junitparser is not installed");
            return;
        }
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(
            v,
            serde_json::json!([
                ["C1", []],
                [
                    "C<2>",
                    [["Failure", "no_fall: fell at 12 s & \"hard\"", "no_fall"]]
                ],
                [
                    "C3",
                    [["Error", "flight: bad <frame>\nsecond line", "error"]]
                ]
            ])
        );
    }

    /// A campaign without cases still gives a well-formed file: one empty suite.
    #[test]
    fn no_case_gives_one_empty_suite() {
        let mut r = results();
        r.cases.clear();
        r.campaign.cases_selected = 0;
        r.campaign.cases_in_campaign = 0;
        let xml = written(&r);
        let report = quick_junit::Report::deserialize_from_str(&xml).unwrap();
        assert_eq!(report.test_suites.len(), 1);
        assert_eq!(report.tests, 0);
        assert!(xml.contains("<testsuite name=\"K&amp;&apos;1\" tests=\"0\" skipped=\"0\" errors=\"0\" failures=\"0\"/>"), "{xml}");
    }
}
