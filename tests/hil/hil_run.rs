//! `rflysat run` on HIL campaigns: the binary flies cases through rigs played by the emulated
//! autopilot (`rflysat rig emulate`, a separate process connecting to the rig's port as PX4
//! SITL does), including rigs that fail on purpose; and the same case flown SIL and through
//! an emulated rig gives the same outcome.
//!
//! Every wait is bounded: processes are killed and the test fails past a generous watchdog.

use crate::hil_common;

use rflysat::campaign::{self, Campaign};
use rflysat::case::{Case, Mode};
use rflysat::flight::outcome::FlightOutcome;
use rflysat::flight::{self, FlightOptions};
use rflysat::hil::emulator::EmulatorConfig;
use rflysat::hil::rig::fly_on_rig_via;
use rflysat::trace::MemorySink;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");
/// No-hang watchdog for one `rflysat run` (generous: the machine is shared).
const RUN_WATCHDOG: Duration = Duration::from_secs(300);

/// The one hover case most tests fly (the `cases:` entry of [`campaign_yaml`]).
const HOVER_CASE: &str =
    "  - {id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover}\n";

/// How long a test waits for `rflysat run` to announce a rig's port (generous: loaded machine).
const ANNOUNCE_WATCHDOG: Duration = Duration::from_secs(120);

/// A HIL campaign: `rigs` are named rigs listening on loopback port 0 (the run binds a port
/// once and announces it: no port is picked, released and bound again), `extra_rig` YAML is
/// appended to each rig map, `cases` is YAML for the `cases:` list.
fn campaign_yaml(rigs: &[&str], extra_rig: &str, cases: &str) -> String {
    let mut y = String::from(
        "name: HIL run test\nid: hil-run\n\
         defaults: {mode: hil, seed: 3, max_time_s: 20}\n\
         frames: [rflysim-quadx-default]\n\
         faults:\n  motor1_dead: {kind: motor_efficiency, with: {efficiency: [0.2, 1.0, 1.0, 1.0]}}\n\
         sequences:\n\
         \x20 hover:\n    - arm\n    - takeoff: {alt_m: 2}\n    - wait: {s: 6}\n    - land\n    - wait: {s: 1}\n\
         \x20 hover_inject:\n    - arm\n    - takeoff: {alt_m: 3}\n    - wait: {s: 5}\n    - inject: {fault: motor1_dead}\n    - wait: {s: 8}\n\
         gates: {no_fall: true}\n",
    );
    y.push_str("cases:\n");
    y.push_str(cases);
    y.push_str("rigs:\n");
    for name in rigs {
        y.push_str(&format!(
            "  - {{name: {name}, transport: tcp, address: \"127.0.0.1:0\", autopilot: builtin{extra_rig}}}\n"
        ));
    }
    y
}

/// A child process killed when dropped (no stray emulators).
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

/// `rflysat rig emulate` connecting to `port`, serving `flights` connections.
fn emulator_process(campaign: &Path, port: u16, flights: u32, misbehave: Option<&str>) -> Proc {
    let mut cmd = Command::new(BIN);
    cmd.args(["rig", "emulate", "--connect"])
        .arg(format!("tcp:127.0.0.1:{port}"))
        .arg("--campaign")
        .arg(campaign)
        .args(["--timeout-s", "60", "--flights"])
        .arg(flights.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if let Some(m) = misbehave {
        cmd.args(["--misbehave", m]);
    }
    Proc(cmd.spawn().expect("start rflysat rig emulate"))
}

/// `rflysat run CAMPAIGN --out DIR -q` in the background; its standard error is read line by
/// line (rig port announcements) by a thread.
struct Run {
    child: Proc,
    started: Instant,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
    reader: std::thread::JoinHandle<()>,
}

fn start_run(campaign: &Path, out: &Path, extra: &[&str]) -> Run {
    let mut child = Proc(
        Command::new(BIN)
            .arg("run")
            .arg(campaign)
            .arg("--out")
            .arg(out)
            .arg("-q")
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start rflysat run"),
    );
    let stderr = child.0.stderr.take().expect("piped stderr");
    let (tx, lines) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    Run {
        child,
        started: Instant::now(),
        lines,
        seen: Vec::new(),
        reader,
    }
}

impl Run {
    /// The port rig `name` listens on, as the run announces it (`rig NAME: listening on A`).
    /// The rigs start in parallel and announce in any order: an announcement read while
    /// waiting for another rig is kept in `seen` and found here first.
    fn rig_port(&mut self, name: &str) -> u16 {
        let prefix = format!("rig {name}: listening on ");
        let port_in = |line: &str| -> Option<u16> {
            let addr: std::net::SocketAddr = line
                .strip_prefix(&prefix)?
                .parse()
                .expect("announced address");
            Some(addr.port())
        };
        if let Some(port) = self.seen.iter().find_map(|l| port_in(l)) {
            return port;
        }
        let deadline = Instant::now() + ANNOUNCE_WATCHDOG;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = self.lines.recv_timeout(left).unwrap_or_else(|e| {
                panic!(
                    "rig {name}'s port was not announced ({e:?}); stderr so far:\n{}",
                    self.seen.join("\n")
                )
            });
            let port = port_in(&line);
            self.seen.push(line);
            if let Some(port) = port {
                return port;
            }
        }
    }

    /// Wait (under the watchdog) for the run to end; (exit code, results.json).
    fn finish(mut self, out: &Path) -> (i32, Value) {
        let status = loop {
            if let Some(s) = self.child.0.try_wait().expect("wait") {
                break s;
            }
            assert!(
                self.started.elapsed() < RUN_WATCHDOG,
                "rflysat run did not terminate within {RUN_WATCHDOG:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        // The pipe closes with the process: the reader ends.
        self.reader.join().expect("stderr reader");
        self.seen.extend(self.lines.try_iter());
        eprintln!(
            "rflysat run: {status} after {:.2} s\n{}",
            self.started.elapsed().as_secs_f64(),
            self.seen.join("\n")
        );
        let results = std::fs::read_to_string(out.join("results.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(Value::Null);
        (status.code().unwrap_or(-1), results)
    }
}

/// Run a campaign whose every rig (named in `rigs`) is played by one `rflysat rig emulate`
/// serving one flight, started once the rig announces its port.
fn run_with_emulators(campaign: &Path, out: &Path, rigs: &[&str], extra: &[&str]) -> (i32, Value) {
    let mut run = start_run(campaign, out, extra);
    let mut emulators = Vec::new();
    for rig in rigs {
        let port = run.rig_port(rig);
        emulators.push(emulator_process(campaign, port, 1, None));
    }
    run.finish(out)
}

/// The hover case on rig `sitl-0` played by the pymavlink peer (`--tcp 127.0.0.1:PORT` then
/// `peer_args`), started once the run announces the port: (temp dir, exit code, results.json,
/// the peer). `None`, with a notice, when python3 with pymavlink is missing.
fn hover_on_python_peer(
    test: &str,
    peer_args: &[&str],
) -> Option<(tempfile::TempDir, i32, Value, hil_common::Peer)> {
    if !hil_common::python_peer_available(test) {
        return None;
    }
    let (dir, c) = hil_campaign(&["sitl-0"], ", connect_timeout_s: 10", HOVER_CASE);
    let out = dir.path().join("out");
    let mut run = start_run(&c, &out, &[]);
    let addr = format!("127.0.0.1:{}", run.rig_port("sitl-0"));
    let mut args = vec!["--tcp", addr.as_str()];
    args.extend_from_slice(peer_args);
    let peer = hil_common::Peer::spawn(&args);
    let (code, r) = run.finish(&out);
    Some((dir, code, r, peer))
}

/// A temp dir holding the [`campaign_yaml`] of `rigs`, `extra_rig` and `cases`, and its path.
fn hil_campaign(rigs: &[&str], extra_rig: &str, cases: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let c = write_campaign(dir.path(), &campaign_yaml(rigs, extra_rig, cases));
    (dir, c)
}

fn write_campaign(dir: &Path, yaml: &str) -> PathBuf {
    let p = dir.join("campaign.yaml");
    std::fs::write(&p, yaml).expect("write campaign");
    p
}

/// A case's event log: since results format 3 it is in `OUT/flights/CASE.json`.
fn events_of(out: &Path, case: &Value) -> Vec<Value> {
    let id = case["id"].as_str().expect("id");
    let text = std::fs::read_to_string(out.join("flights").join(format!("{id}.json")))
        .expect("flights/CASE.json");
    let d: Value = serde_json::from_str(&text).expect("detail JSON");
    d["events"].as_array().expect("events").clone()
}

fn case0(results: &Value) -> &Value {
    &results["cases"][0]
}

fn attempts(case: &Value) -> Vec<String> {
    case["attempts"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn run_flies_a_hil_hover_through_an_emulated_rig_and_passes() {
    let (dir, c) = hil_campaign(&["emu-0"], ", connect_timeout_s: 30", HOVER_CASE);
    let (code, r) = run_with_emulators(&c, &dir.path().join("out"), &["emu-0"], &[]);
    let case = case0(&r);
    assert_eq!(code, 0, "{case}");
    assert_eq!(case["verdict"], "pass");
    assert_eq!(case["mode"], "hil");
    assert_eq!(case["rig"], "emu-0");
    assert_eq!(case["is_fall"], false);
    assert!(attempts(case).is_empty(), "{case}");
    let log = events_of(&dir.path().join("out"), case);
    let events: Vec<&str> = log.iter().filter_map(|e| e["event"].as_str()).collect();
    for e in ["armed", "takeoff", "landed"] {
        assert!(events.contains(&e), "no {e} event in {events:?}");
    }
    // The run defaulted to one job per rig.
    let run: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/run.json")).expect("run.json"),
    )
    .expect("json");
    assert_eq!(run["jobs"], 1);
}

/// Fly `case` SIL and through an emulated rig (library emulator in a thread, connecting to
/// the rig's port); returns both outcomes and traces.
fn sil_and_rig(c: &Campaign, id: &str) -> (FlightOutcome, MemorySink, FlightOutcome, MemorySink) {
    let hil_case: Case = c.cases.iter().find(|x| x.id == id).expect("case").clone();
    let mut sil_case = hil_case.clone();
    sil_case.mode = Mode::Sil;
    let mut sil_trace = MemorySink::default();
    let sil = flight::fly_with(&sil_case, &FlightOptions::default(), &mut sil_trace).expect("SIL");

    let rig = c.rigs[0].clone();
    // The rig's socket, bound once here and handed to the flight.
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind the rig's port");
    let peer = hil_common::Emulator::spawn(
        listener.local_addr().expect("bound address"),
        EmulatorConfig::for_case(&hil_case),
        Duration::from_secs(30),
    );
    let mut rig_trace = MemorySink::default();
    let flown = fly_on_rig_via(
        &hil_case,
        &rig,
        Some(&listener),
        &FlightOptions::default(),
        &mut rig_trace,
    );
    let rep = peer.finish();
    eprintln!("{id}: emulator {rep:?}");
    let hil = flown.expect("flight through the rig");
    (sil, sil_trace, hil, rig_trace)
}

/// (max, RMS) of the position difference between two traces at the times both have.
fn trajectory_difference(a: &MemorySink, b: &MemorySink) -> (f64, f64, usize) {
    let key = |t: f64| (t * 1000.0).round() as i64;
    let bt: std::collections::HashMap<i64, [f64; 3]> =
        b.rows.iter().map(|r| (key(r.t_s), r.pos_ned_m)).collect();
    let (mut max, mut sum2, mut n) = (0.0f64, 0.0, 0usize);
    for r in &a.rows {
        if let Some(p) = bt.get(&key(r.t_s)) {
            let d = ((r.pos_ned_m[0] - p[0]).powi(2)
                + (r.pos_ned_m[1] - p[1]).powi(2)
                + (r.pos_ned_m[2] - p[2]).powi(2))
            .sqrt();
            max = max.max(d);
            sum2 += d * d;
            n += 1;
        }
    }
    (max, (sum2 / n.max(1) as f64).sqrt(), n)
}

#[test]
fn sil_and_the_emulated_rig_agree_on_hover_and_on_a_motor_fault() {
    let (_dir, c) = hil_campaign(
        &["emu-0"],
        ", connect_timeout_s: 30",
        "  - {id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover}\n\
             \x20 - {id: MOTOR, frame: rflysim-quadx-default, faults: [motor1_dead], sequence: hover_inject}\n",
    );
    let camp = campaign::load(&c).expect("campaign");
    let (sil, st, hil, ht) = sil_and_rig(&camp, "HOVER");
    let (max_m, rms_m, n) = trajectory_difference(&st, &ht);
    let peak_alt = |t: &MemorySink| t.rows.iter().map(|r| -r.pos_ned_m[2]).fold(0.0, f64::max);
    eprintln!(
        "HOVER SIL vs emulated rig: {n} common trace rows, position difference max {max_m:.4} m, RMS {rms_m:.4} m; \
         peak altitude SIL {:.3} m, rig {:.3} m; end {} / {}",
        peak_alt(&st),
        peak_alt(&ht),
        sil.end_reason,
        hil.end_reason
    );
    assert!(n > 100, "the traces share too few rows ({n})");
    assert!(!sil.is_fall && !hil.is_fall, "hover must not fall");
    assert!(
        peak_alt(&ht) > 1.5,
        "the rig flight climbed to the take-off height"
    );
    assert!(max_m < 0.3, "SIL and rig trajectories differ by {max_m} m");

    let (sil, st, hil, ht) = sil_and_rig(&camp, "MOTOR");
    let (max_m, rms_m, n) = trajectory_difference(&st, &ht);
    eprintln!(
        "MOTOR SIL vs emulated rig: fall {}/{} (rules {:?}/{:?}, at {:?}/{:?} s), \
         position difference over {n} rows max {max_m:.3} m, RMS {rms_m:.3} m",
        sil.is_fall, hil.is_fall, sil.fall_rule, hil.fall_rule, sil.fall_time_s, hil.fall_time_s
    );
    assert!(sil.is_fall, "a motor at 20 % brings the quad down in SIL");
    assert_eq!(hil.is_fall, sil.is_fall, "the rig flight falls like SIL");
}

/// One rig played by a misbehaving emulator: every attempt ends as a rig error.
fn misbehaving_rig(misbehave: &str, extra_rig: &str) -> (i32, Value) {
    let (dir, c) = hil_campaign(&["sitl-0"], extra_rig, HOVER_CASE);
    let out = dir.path().join("out");
    let mut run = start_run(&c, &out, &[]);
    let _emu = emulator_process(&c, run.rig_port("sitl-0"), 3, Some(misbehave));
    run.finish(&out)
}

fn assert_rig_error(code: i32, r: &Value, what: &str, expect_in_attempt: &str) {
    let case = case0(r);
    assert_eq!(code, 3, "{what}: exit code; {case}");
    assert_eq!(case["verdict"], "rig-error", "{what}: {case}");
    let a = attempts(case);
    assert_eq!(a.len(), 3, "{what}: one attempt and two retries: {a:?}");
    for line in &a {
        assert!(line.starts_with("rig sitl-0: at t="), "{what}: {line}");
        assert!(
            line.contains(expect_in_attempt),
            "{what}: `{line}` should mention `{expect_in_attempt}`"
        );
    }
    assert!(
        case["is_fall"].is_null(),
        "a rig error carries no assessment"
    );
}

#[test]
fn a_peer_that_stalls_mid_case_is_a_rig_error() {
    let (code, r) = misbehaving_rig("stall@2", ", connect_timeout_s: 20");
    assert_rig_error(code, &r, "stall", "stalled");
}

#[test]
fn a_peer_that_hangs_up_mid_case_is_a_rig_error() {
    let (code, r) = misbehaving_rig("hangup@2", ", connect_timeout_s: 20");
    assert_rig_error(code, &r, "hang-up", "link lost");
}

#[test]
fn a_peer_that_sends_only_garbage_is_a_rig_error() {
    let (code, r) = misbehaving_rig("garbage@1", ", connect_timeout_s: 20");
    assert_rig_error(code, &r, "garbage", "stalled");
}

#[test]
fn a_peer_too_slow_for_the_watchdog_is_a_rig_error() {
    // 30 ms per reply: 13 s of flight take over 3 minutes; the 3 s watchdog ends each attempt.
    let (code, r) = misbehaving_rig(
        "slow:0.03@0.5",
        ", connect_timeout_s: 20, case_timeout_s: 3",
    );
    assert_rig_error(code, &r, "slow", "watchdog");
}

#[test]
fn a_rig_nobody_connects_to_is_a_rig_error_and_resume_retries_it() {
    let (dir, c) = hil_campaign(&["sitl-0"], ", connect_timeout_s: 0.5", HOVER_CASE);
    let out = dir.path().join("out");
    let (code, r) = start_run(&c, &out, &[]).finish(&out);
    assert_rig_error(code, &r, "no autopilot", "connect");
    // --resume flies the rig error again; this time an autopilot is there.
    let c = write_campaign(
        dir.path(),
        &campaign_yaml(&["sitl-0"], ", connect_timeout_s: 30", HOVER_CASE),
    );
    let (code, r) = run_with_emulators(&c, &out, &["sitl-0"], &["--resume"]);
    assert_eq!(code, 0, "{}", case0(&r));
    assert_eq!(case0(&r)["verdict"], "pass");
}

#[test]
fn a_case_retries_on_the_healthy_rig_when_the_first_one_breaks() {
    let (dir, c) = hil_campaign(
        &["broken", "healthy"],
        ", connect_timeout_s: 20",
        HOVER_CASE,
    );
    // One job, so the case first checks out the first rig (the broken one); the healthy rig
    // listens (and announces its port) when the case moves on to it.
    let out = dir.path().join("out");
    let mut run = start_run(&c, &out, &["--jobs", "1"]);
    let _broken = emulator_process(&c, run.rig_port("broken"), 3, Some("hangup@1"));
    let _healthy = emulator_process(&c, run.rig_port("healthy"), 1, None);
    let (code, r) = run.finish(&out);
    let case = case0(&r);
    assert_eq!(code, 0, "{case}");
    assert_eq!(case["verdict"], "pass");
    assert_eq!(case["rig"], "healthy");
    let a = attempts(case);
    assert_eq!(a.len(), 1, "{a:?}");
    assert!(a[0].starts_with("rig broken: at t="), "{}", a[0]);
    assert!(a[0].contains("link lost"), "{}", a[0]);
}

#[test]
fn plan_time_checks_name_the_case_the_rig_and_the_fault_kind() {
    let (dir, c) = hil_campaign(
        &["bench"],
        ", supports: [gps_noise]",
        "  - {id: WEAK, frame: rflysim-quadx-default, faults: [motor1_dead], sequence: hover_inject, rig: bench}\n",
    );
    let out = Command::new(BIN)
        .arg("run")
        .arg(&c)
        .arg("--out")
        .arg(dir.path().join("out"))
        .arg("-q")
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for word in ["WEAK", "bench", "motor_efficiency"] {
        assert!(err.contains(word), "`{word}` missing from: {err}");
    }
    assert!(!dir.path().join("out/results.json").exists());
}

#[test]
fn a_pymavlink_autopilot_that_hangs_up_is_a_rig_error() {
    // The independent MAVLink implementation answers 200 lockstep steps, then disconnects;
    // the retries find nobody connecting (connect time-out).
    let Some((_dir, code, r, peer)) = hover_on_python_peer(
        "a_pymavlink_autopilot_that_hangs_up_is_a_rig_error",
        &["--mode", "disconnect", "--after", "200"],
    ) else {
        return;
    };
    let case = case0(&r);
    assert_eq!(code, 3, "{case}");
    assert_eq!(case["verdict"], "rig-error");
    let a = attempts(case);
    assert_eq!(a.len(), 3, "{a:?}");
    assert!(a[0].contains("link lost"), "{}", a[0]);
    assert!(a[1].contains("connect"), "{}", a[1]);
    let rep = peer.finish();
    eprintln!("pymavlink peer: {rep}");
}

#[test]
fn the_shipped_px4_sitl_campaign_flies_on_the_emulated_autopilot() {
    let dir = tempfile::tempdir().expect("temp dir");
    let shipped = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/campaigns/px4-sitl.yaml"
    ))
    .expect("campaigns/px4-sitl.yaml");
    assert!(shipped.contains("127.0.0.1:4560"));
    // Same campaign on a system-chosen port (4560 may belong to a real PX4 on this machine).
    let c = write_campaign(
        dir.path(),
        &shipped
            .replace("127.0.0.1:4560", "127.0.0.1:0")
            .replace("connect_timeout_s: 60", "connect_timeout_s: 30"),
    );
    let (code, r) = run_with_emulators(&c, &dir.path().join("out"), &["sitl-0"], &[]);
    let case = case0(&r);
    assert_eq!(code, 0, "{case}");
    assert_eq!(case["id"], "SITL-HOVER");
    assert_eq!(case["rig"], "sitl-0");
    assert_eq!(case["verdict"], "pass");
}

#[test]
fn a_px4_failure_the_autopilot_refuses_is_injected_on_the_simulator_instead() {
    let dir = tempfile::tempdir().expect("temp dir");
    // GPS with no satellites (123548, params [0, 3, 0]) maps to MAV_CMD_INJECT_FAILURE
    // GPS/off. Case GPS: rflysat sets SYS_FAILURE_EN = 1 first (confirmed by PARAM_VALUE);
    // the emulated autopilot then handles injections but implements no GPS failure, so it
    // answers UNSUPPORTED, as PX4 does for a failure it does not implement. Case GPS-OFF sets
    // SYS_FAILURE_EN = 0 itself: the emulator answers DENIED, as PX4's MAVLink receiver does
    // while failure injection is disabled. Either way the fault goes to the simulator side.
    // Battery power off (123453) has a PX4 mapping too (battery/off), but PX4's only fakes
    // its battery reading: it goes to the simulated battery, never to PX4.
    let rigs = ["px4-0", "px4-1", "px4-2"];
    let yaml = campaign_yaml(
        &rigs,
        ", connect_timeout_s: 30",
        "  - {id: GPS, frame: rflysim-quadx-default, faults: [gps_no_fix], sequence: hover_gps}\n\
         \x20 - {id: GPS-OFF, frame: rflysim-quadx-default, faults: [gps_no_fix], sequence: hover_gps, params: {SYS_FAILURE_EN: 0}}\n\
         \x20 - {id: BATT, frame: rflysim-quadx-default, faults: [battery_off], sequence: hover_batt}\n",
    )
    .replace("autopilot: builtin", "autopilot: px4")
    .replace(
        "faults:\n",
        "faults:\n  battery_off: {id: 123453}\n  gps_no_fix: {id: 123548, params: [0, 3, 0]}\n",
    )
    .replace(
        "sequences:\n",
        "sequences:\n  hover_batt:\n    - arm\n    - takeoff: {alt_m: 3}\n    - wait: {s: 5}\n    - inject: {fault: battery_off}\n    - wait: {s: 8}\n\
         \x20 hover_gps:\n    - arm\n    - takeoff: {alt_m: 3}\n    - wait: {s: 5}\n    - inject: {fault: gps_no_fix}\n    - wait: {s: 3}\n",
    );
    let c = write_campaign(dir.path(), &yaml);
    // One emulator per rig, one flight each: the three cases fly on the three rigs.
    let (code, r) = run_with_emulators(&c, &dir.path().join("out"), &rigs, &[]);
    let cases = r["cases"].as_array().expect("cases");
    let case = |id: &str| {
        cases
            .iter()
            .find(|c| c["id"] == id)
            .unwrap_or_else(|| panic!("no case {id}: {r}"))
    };
    let out = dir.path().join("out");
    let events = |c: &Value, kind: &str| -> Vec<String> {
        events_of(&out, c)
            .iter()
            .filter(|e| e["event"] == kind)
            .map(|e| e["detail"].as_str().unwrap_or("").to_string())
            .collect()
    };
    let failure_en = |c: &Value| -> Option<(f64, String)> {
        c["rig_run"]["params"]
            .as_array()?
            .iter()
            .find(|p| p["name"] == "SYS_FAILURE_EN")
            .map(|p| {
                (
                    p["value"].as_f64().unwrap_or(f64::NAN),
                    p["type"].as_str().unwrap_or("").to_string(),
                )
            })
    };
    for (id, value, answer) in [("GPS", 1.0, "unsupported"), ("GPS-OFF", 0.0, "denied")] {
        let gps = case(id);
        // The parameter was read, set with its own type and confirmed by the emulator.
        assert_eq!(
            failure_en(gps),
            Some((value, "int32".to_string())),
            "{id}: {}",
            gps["rig_run"]
        );
        let rejected = events(gps, "command_rejected");
        assert!(
            rejected.iter().any(|d| {
                d.contains("inject_failure") && d.contains(answer) && d.contains("simulator side")
            }),
            "{id}: {rejected:?}"
        );
        // Injected on the simulator instead: the simulated GPS lost its fix (the effect the
        // PX4 mapping stands for; 123548's noise part is at level 0 here, so it adds none).
        let checks = gps["effect_checks"].as_array().expect("effect checks");
        assert!(
            checks
                .iter()
                .any(|c| c["kind"] == "gps_degraded" && c["effective"] == true),
            "{id}: {checks:?}"
        );
    }
    let batt = case("BATT");
    // Never sent to the autopilot: no injection answered, none refused, and no reason to
    // enable PX4's failure injection.
    assert!(events(batt, "autopilot_injection").is_empty(), "{batt}");
    assert!(
        !events(batt, "command_rejected")
            .iter()
            .any(|d| d.contains("inject_failure")),
        "{batt}"
    );
    assert_eq!(failure_en(batt), None, "{}", batt["rig_run"]);
    // The simulated battery lost its power: the quad falls, as in SIL.
    assert_eq!(batt["is_fall"], true, "{batt}");
    assert_eq!(code, 1, "the no_fall gate fails");
}

#[test]
fn an_autopilot_that_never_acknowledges_arming_is_a_rig_error() {
    // pymavlink autopilot that answers every HIL_SENSOR but never acknowledges command 400.
    let Some((_dir, code, r, _peer)) = hover_on_python_peer(
        "an_autopilot_that_never_acknowledges_arming_is_a_rig_error",
        &["--ignore", "400"],
    ) else {
        return;
    };
    let case = case0(&r);
    assert_eq!(code, 3, "{case}");
    let a = attempts(case);
    assert!(
        a[0].contains("did not acknowledge arm after 3 transmission(s)"),
        "{a:?}"
    );
}

#[test]
fn a_late_but_real_acknowledgement_is_not_a_rig_error() {
    // The peer holds its ACK of the takeoff (22) until 1.5 s of wall time AND 1.2 s of
    // simulated time have passed since the first transmission: past the 1 s budget on both
    // clocks, so at least one transmission goes unanswered, but well within the three
    // transmissions' budget on both. (A give-up on either clock alone ended this as a rig
    // error whenever the lockstep ran faster than real time.)
    let Some((_dir, code, r, peer)) = hover_on_python_peer(
        "a_late_but_real_acknowledgement_is_not_a_rig_error",
        &[
            "--late-ack",
            "22",
            "--late-ack-s",
            "1.5",
            "--late-ack-sim-s",
            "1.2",
        ],
    ) else {
        return;
    };
    let case = case0(&r);
    let rep = peer.finish();
    assert_ne!(code, 3, "{case}");
    assert_ne!(case["verdict"], "rig-error", "{case}");
    assert!(attempts(case).is_empty(), "{case}");
    let late = rep["late_acks"].as_array().expect("late_acks");
    assert_eq!(late.len(), 1, "{rep}");
    assert_eq!(late[0]["command"], 22);
    assert!(late[0]["wall_s"].as_f64().unwrap_or(0.0) >= 1.5, "{late:?}");
    assert!(late[0]["sim_s"].as_f64().unwrap_or(0.0) >= 1.2, "{late:?}");
}

#[test]
fn one_campaign_mixes_sil_and_hil_cases() {
    let (dir, c) = hil_campaign(
        &["emu-0"],
        ", connect_timeout_s: 30",
        "  - {id: ON-RIG, frame: rflysim-quadx-default, faults: [], sequence: hover}\n\
             \x20 - {id: IN-PROCESS, frame: rflysim-quadx-default, faults: [], sequence: hover, mode: sil}\n",
    );
    let (code, r) = run_with_emulators(&c, &dir.path().join("out"), &["emu-0"], &[]);
    let cases = r["cases"].as_array().expect("cases");
    assert_eq!(code, 0, "{r}");
    assert_eq!(cases.len(), 2);
    assert_eq!(
        (&cases[0]["id"], &cases[0]["mode"]),
        (&"ON-RIG".into(), &"hil".into())
    );
    assert_eq!(cases[0]["rig"], "emu-0");
    assert_eq!(
        (&cases[1]["id"], &cases[1]["mode"]),
        (&"IN-PROCESS".into(), &"sil".into())
    );
    assert!(cases[1]["rig"].is_null());
    assert!(cases.iter().all(|c| c["verdict"] == "pass"));
}
