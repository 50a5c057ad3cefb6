//! CLI behaviour people rely on (issue 14 item 8), each through the binary: a closed pipe ends
//! a command quietly; `fly` prints verdict, score and level and exits like `run`; `report`,
//! `compare` and `gate` agree on exit codes; Ctrl-C says how to resume and `--resume` says
//! what it flies again and why; `compare` of two campaigns warns (and fails with
//! `--fail-on-regression`); `--filter fault(NAME)` takes the campaign's fault names; `-q` is
//! quiet.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// Two short hovers: HOVER passes, STOP loses motor 1 and falls (gate `no_fall` fails).
fn campaign(id: &str) -> String {
    format!(
        "\
name: CLI behaviour
id: {id}
defaults: {{mode: sil, catalog: rflysim-default, seed: 1, max_time_s: 6}}
frames: [rflysim-quadx-default]
faults:
  motor_one_out: {{kind: motor_efficiency, with: {{efficiency: [0, 1, 1, 1]}}, onset: {{at_s: 2}}}}
sequences:
  hover: [arm, {{takeoff: {{alt_m: 1}}}}, {{wait: {{s: 3}}}}]
cases:
  - {{id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover}}
  - {{id: STOP, frame: rflysim-quadx-default, faults: [motor_one_out], sequence: hover}}
gates: {{no_fall: true}}
"
    )
}

fn rflysat(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `args` with standard output (and, with `close_stderr`, standard error) on a pipe whose
/// reading end is closed before the command starts: every write meets a closed pipe.
fn with_closed_pipe(dir: &Path, args: &[&str], close_stderr: bool) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let mut cmd = Command::new(BIN);
    cmd.args(args).current_dir(dir).stdout(writer);
    if close_stderr {
        let (r2, w2) = std::io::pipe().unwrap();
        drop(r2);
        cmd.stderr(w2);
    } else {
        cmd.stderr(Stdio::piped());
    }
    cmd.output().unwrap()
}

#[test]
fn a_closed_pipe_ends_every_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("c.yaml"), campaign("pipe")).unwrap();
    for args in [
        &["cases", "c.yaml"][..],
        &["cases", "c.yaml", "--json"],
        &["faults", "list"],
        &["schema"],
        &["validate", "c.yaml"],
    ] {
        let o = with_closed_pipe(d, args, false);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // `run` writes its summary to standard error: closed too, the run still ends with the
    // gate's code (STOP falls: 1) and its results, not a panic (101).
    let o = with_closed_pipe(d, &["run", "c.yaml", "--out", "out", "-j", "1"], true);
    assert_eq!(o.status.code(), Some(1));
    assert!(d.join("out/results.json").is_file());
    // The table printers too: a flight's statistics, FMEA and ELOS tables, as text and JSON.
    std::fs::write(
        d.join("modes.csv"),
        "component,failure_mode,effect,o,s,d\nmotor,stops,falls,2,5,3\n",
    )
    .unwrap();
    for args in [
        &["stats", "out/flights/STOP.ulg"][..],
        &["stats", "out/flights/STOP.ulg", "--json"],
        &["fmea", "--input", "modes.csv"],
        &["fmea", "--input", "modes.csv", "--json"],
        &["elos", "--safety-score", "0.5", "--penalty", "0.6"],
        &[
            "elos",
            "--safety-score",
            "0.5",
            "--penalty",
            "0.6",
            "--json",
        ],
    ] {
        let o = with_closed_pipe(d, args, false);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn fly_prints_verdict_score_and_level_and_exits_like_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("c.yaml"), campaign("fly")).unwrap();
    for (case, code) in [("HOVER", 0), ("STOP", 1)] {
        let fly = rflysat(d, &["fly", "c.yaml", "--case", case]);
        let out = text(&fly.stdout);
        assert_eq!(fly.status.code(), Some(code), "{out}{}", text(&fly.stderr));
        let verdict = if code == 0 { "pass" } else { "fail" };
        assert!(
            out.contains(&format!("verdict          {verdict}")),
            "{out}"
        );
        // Whether the steps completed as written, and why not; plain words, no JSON quoting.
        assert!(out.contains("  mission          "), "{out}");
        if code == 1 {
            assert!(
                out.contains("2 of 3 steps completed as written: the vehicle fell at"),
                "{out}"
            );
            assert!(
                out.contains("  after the fault  lost_control_crashed\n"),
                "{out}"
            );
        }
        assert!(!out.contains('"'), "{out}");
        let run = rflysat(d, &["run", "c.yaml", "--filter", case, "--out", case, "-q"]);
        assert_eq!(run.status.code(), fly.status.code(), "{case}");
        // The same score and level as the run's results.
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(case).join("results.json")).unwrap())
                .unwrap();
        let a = &r["cases"][0];
        let score = a["safety_score"].as_f64().unwrap();
        let level = a["safety_level"].as_str().unwrap();
        assert!(
            out.contains(&format!("score {score:.3}, level {level}")),
            "{out}"
        );
        let json = rflysat(d, &["fly", "c.yaml", "--case", case, "--json"]);
        let j: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
        assert_eq!(j["verdict"], verdict);
        assert_eq!(j["safety_score"].as_f64(), Some(score));
        assert_eq!(j["safety_level"], level);
    }
}

#[test]
fn report_compare_and_gate_agree_on_exit_codes_and_compare_warns_across_campaigns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("a.yaml"), campaign("camp-a")).unwrap();
    std::fs::write(d.join("b.yaml"), campaign("camp-b")).unwrap();
    for (c, out) in [("a.yaml", "A"), ("b.yaml", "B")] {
        let o = rflysat(d, &["run", c, "--out", out, "--filter", "HOVER", "-q"]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    }
    // Unreadable results: 2 for gate, report and compare alike.
    std::fs::write(d.join("junk.json"), "{\"not\": \"results\"}").unwrap();
    for args in [
        &["gate", "junk.json"][..],
        &["report", "junk.json", "--out", "R"],
        &["compare", "A", "junk.json"],
        &["gate", "missing.json"],
        &["report", "missing.json"],
        &["compare", "A", "missing"],
    ] {
        let o = rflysat(d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
    }
    // Same campaign: no warning, exit 0 with or without --fail-on-regression.
    let o = rflysat(d, &["compare", "A", "A", "--fail-on-regression"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!text(&o.stderr).contains("warning"));
    // Two campaigns: a warning; with --fail-on-regression exit 1.
    let o = rflysat(d, &["compare", "A", "B"]);
    assert_eq!(o.status.code(), Some(0));
    let err = text(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("camp-a") && err.contains("camp-b"),
        "{err}"
    );
    let o = rflysat(d, &["compare", "A", "B", "--fail-on-regression"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    // report takes the gate's code (0 here), and 1 for a baseline of another campaign with
    // --fail-on-regression.
    let o = rflysat(d, &["report", "B/results.json", "--baseline", "A"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("warning"));
    let o = rflysat(
        d,
        &[
            "report",
            "B/results.json",
            "--baseline",
            "A",
            "--fail-on-regression",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn filter_fault_takes_the_campaigns_fault_names_and_q_is_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("c.yaml"), campaign("filter")).unwrap();
    let o = rflysat(
        d,
        &[
            "run",
            "c.yaml",
            "--filter",
            "fault(motor_one_out)",
            "--out",
            "F",
            "-q",
        ],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    // -q on a failing run: the failures and the headline, nothing else.
    assert!(err.contains("FAIL STOP: gate no_fall"), "{err}");
    assert!(
        err.lines()
            .all(|l| l.starts_with("FAIL ") || l.starts_with("gate failed")),
        "{err}"
    );
    assert_eq!(text(&o.stdout), "");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("F/results.json")).unwrap()).unwrap();
    let ids: Vec<&str> = r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["STOP"]);
    // -q on a passing run: nothing at all; without -q the run reports.
    let pass = [
        "run",
        "c.yaml",
        "--filter",
        "!fault(motor_one_out)",
        "--out",
        "G",
    ];
    let o = rflysat(d, &[&pass[..], &["-q"]].concat());
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(
        text(&o.stderr),
        "",
        "-q prints nothing when every gate holds"
    );
    let o = rflysat(d, &pass);
    assert_eq!(o.status.code(), Some(0));
    let err = text(&o.stderr);
    assert!(
        err.contains("gate passed") && err.contains("reports: "),
        "{err}"
    );
}

#[test]
fn ctrl_c_says_how_to_resume_and_resume_says_what_it_flies_again() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Thirty seeds of a 20 s hover on one job: a few seconds of work after the first case.
    let long = campaign("intr")
        .replace("max_time_s: 6", "max_time_s: 30")
        .replace("{wait: {s: 3}}", "{wait: {s: 20}}")
        .replace(
            "sequence: hover}\n  - {id: STOP",
            "sequence: hover, seeds: {start: 1, count: 30}}\n  - {id: STOP",
        );
    std::fs::write(d.join("c.yaml"), &long).unwrap();
    let mut child = Command::new(BIN)
        .args(["run", "c.yaml", "--out", "out", "-j", "1"])
        .current_dir(d)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    // Wait for the first finished case (a progress line `[ 1/31] PASS …`), then interrupt.
    loop {
        let mut line = String::new();
        if err.read_line(&mut line).unwrap() == 0 {
            panic!("the run ended before a case finished: {seen}");
        }
        seen.push_str(&line);
        if line.starts_with("[ 1/") {
            break;
        }
    }
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{seen}{rest}");
    assert!(
        rest.contains("interrupted") && rest.contains("rflysat run c.yaml --out out --resume"),
        "{rest}"
    );
    // Resume: the journal gives back what finished; the rest is named, with the reason.
    let o = rflysat(d, &["run", "c.yaml", "--out", "out", "-j", "2", "--resume"]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("resume: ") && e.contains("cases reused from"),
        "{e}"
    );
    assert!(
        e.contains("(not in the journal (not finished before the stop))"),
        "{e}"
    );
    assert!(e.contains("flown again:"), "{e}");
    // An edited campaign file: nothing is reused, and the message says why.
    std::fs::write(d.join("c.yaml"), format!("{long}# edited\n")).unwrap();
    let o = rflysat(
        d,
        &[
            "run", "c.yaml", "--out", "out", "--filter", "STOP", "--resume",
        ],
    );
    let e = text(&o.stderr);
    assert!(
        e.contains("cannot be reused: the campaign file changed since"),
        "{e}"
    );
}
