//! Real PX4 in the loop: `rflysat run --px4 ../shared/px4-sitl` starts PX4 SITL (v1.15.0-dev)
//! itself and flies it in lockstep. Skipped with a notice when the PX4 build is not there.
//!
//! The PX4 tests take one lock (the machine has two cores; PX4 is the expensive part) and
//! claim their PX4 instances from rflysat's own allocator (`rflysat::hil::px4_instances`: a
//! lock file per instance), held while the `rflysat run` they start uses them (it sees its
//! parent holding them), so instance ports (4560 + i, 18570 + i, 14580 + i) clash neither
//! between test processes nor with another rflysat run. After every run no PX4 process of
//! that run may be left (they are found by their working directory under the run's output).

mod px4_common;
#[path = "logs/logs_common/pyulog_fields.rs"]
mod pyulog_fields;

use px4_common::px4_dir;
use rflysat::hil::px4_instances::{self, Px4Instance};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");
/// No-hang watchdog for one `rflysat run` (generous: the machine is shared).
const RUN_WATCHDOG: Duration = Duration::from_secs(900);

static PX4_LOCK: Mutex<()> = Mutex::new(());

/// What every PX4 test starts from: the PX4 build, the lock, the PX4 instances claimed for
/// it, a temporary directory with the campaign written into it, and the run's output
/// directory.
struct Setup {
    px4: PathBuf,
    campaign: PathBuf,
    out: PathBuf,
    dir: tempfile::TempDir,
    /// The test's rig labels and the instance claimed for each.
    labels: Vec<u16>,
    claims: Vec<Px4Instance>,
    _lock: std::sync::MutexGuard<'static, ()>,
}

impl Setup {
    /// `None` (with a notice) when the PX4 build is absent. `labels`: one per rig, naming it
    /// in [`Setup::rig_name`]; each rig gets an instance claimed from the allocator.
    fn new(test: &str, labels: &[u16], cases: &str, extra_rig: &str) -> Option<Setup> {
        let px4 = px4_dir(test)?;
        let lock = lock();
        let dir = tempfile::tempdir().expect("temp dir");
        let claims = px4_instances::claim_free(labels.len()).expect("free PX4 instances");
        let instances: Vec<u16> = claims.iter().map(Px4Instance::number).collect();
        let campaign = campaign(dir.path(), &instances, cases, extra_rig);
        Some(Setup {
            px4,
            campaign,
            out: dir.path().join("out"),
            dir,
            labels: labels.to_vec(),
            claims,
            _lock: lock,
        })
    }

    /// `rflysat run` into `out` (or into `self.out`).
    fn run_into(&self, out: &Path, extra: &[&str]) -> (i32, Value) {
        run(&self.campaign, out, &self.px4, extra)
    }

    fn run(&self) -> (i32, Value) {
        self.run_into(&self.out, &[])
    }

    /// The name of the rig labelled `label`.
    fn rig_name(&self, label: u16) -> String {
        let k = self
            .labels
            .iter()
            .position(|&l| l == label)
            .expect("a label of this setup");
        format!("px4-{}", self.claims[k].number())
    }
}

/// A campaign of `cases` (YAML list entries) on PX4 SITL rigs at `instances` (4560 + i).
fn campaign(dir: &Path, instances: &[u16], cases: &str, extra_rig: &str) -> PathBuf {
    let mut y = String::from(
        "name: PX4 SITL test\nid: px4-test\n\
         defaults: {mode: hil, catalog: rflysim-default, seed: 1, max_time_s: 45}\n\
         frames: [rflysim-quadx-default]\n\
         faults:\n  motor1_stop: {kind: motor_efficiency, with: {efficiency: [0.0, 1.0, 1.0, 1.0]}}\n\
         \x20 gps_no_fix: {id: 123548, params: [0, 3, 0]}\n\
         sequences:\n\
         \x20 hover:\n    - wait: {s: 8}\n    - arm\n    - takeoff: {alt_m: 2.5}\n    - wait_until: {condition: {altitude_above: {alt_m: 2.2}}, timeout_s: 15}\n    - wait: {s: 4}\n    - land\n    - wait: {s: 2}\n\
         \x20 motor_stop:\n    - wait: {s: 8}\n    - arm\n    - takeoff: {alt_m: 5}\n    - wait_until: {condition: {altitude_above: {alt_m: 4.5}}, timeout_s: 15}\n    - wait: {s: 2}\n    - inject: {fault: motor1_stop}\n    - wait: {s: 10}\n\
         \x20 gps_off:\n    - wait: {s: 8}\n    - arm\n    - takeoff: {alt_m: 5}\n    - wait_until: {condition: {altitude_above: {alt_m: 4.5}}, timeout_s: 15}\n    - wait: {s: 2}\n    - inject: {fault: gps_no_fix}\n    - wait: {s: 12}\n\
         gates: {no_fall: true}\n",
    );
    y.push_str("cases:\n");
    y.push_str(cases);
    y.push_str("rigs:\n");
    for i in instances {
        y.push_str(&format!(
            "  - {{name: px4-{i}, transport: tcp, address: \"127.0.0.1:{}\", autopilot: px4, connect_timeout_s: 60{extra_rig}}}\n",
            4560 + i
        ));
    }
    let p = dir.join("campaign.yaml");
    std::fs::write(&p, y).expect("write campaign");
    p
}

/// A child process killed when dropped.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

fn start_run(campaign: &Path, out: &Path, px4: &Path, extra: &[&str]) -> Proc {
    let child = Command::new(BIN)
        .arg("run")
        .arg(campaign)
        .arg("--out")
        .arg(out)
        .arg("--px4")
        .arg(px4)
        .arg("-q")
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start rflysat");
    Proc(child)
}

fn finish_run(mut p: Proc, out: &Path) -> (i32, Value) {
    let deadline = Instant::now() + RUN_WATCHDOG;
    let code = loop {
        if let Some(st) = p.0.try_wait().expect("wait") {
            break st.code().unwrap_or(-1);
        }
        assert!(Instant::now() < deadline, "rflysat run did not finish");
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    if let Some(mut e) = p.0.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    eprintln!("{err}");
    assert_no_px4_left(out);
    let text = std::fs::read_to_string(out.join("results.json"))
        .unwrap_or_else(|e| panic!("results.json: {e}\n{err}"));
    let mut r: Value = serde_json::from_str(&text).expect("results.json parses");
    // Since results format 3 a case's event log and its effect checks' evidence are in
    // OUT/flights/CASE.json (when it was assessed): read them back into the case.
    for c in r["cases"].as_array_mut().expect("cases") {
        let id = c["id"].as_str().expect("id").to_string();
        if let Ok(d) = std::fs::read_to_string(out.join(format!("flights/{id}.json"))) {
            let d: Value = serde_json::from_str(&d).expect("flights/CASE.json parses");
            c["events"] = d["events"].clone();
            c["effect_checks"] = d["effect_checks"].clone();
        }
    }
    (code, r)
}

fn run(campaign: &Path, out: &Path, px4: &Path, extra: &[&str]) -> (i32, Value) {
    finish_run(start_run(campaign, out, px4, extra), out)
}

/// PIDs of processes whose command line mentions `needle` or whose working directory is
/// under it (PX4's start-up script and module clients name no path, but run in PX4's
/// working directory).
fn processes_mentioning(needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let in_cmdline = std::fs::read(e.path().join("cmdline"))
            .is_ok_and(|cmd| String::from_utf8_lossy(&cmd).contains(needle));
        let in_cwd = std::fs::read_link(e.path().join("cwd"))
            .is_ok_and(|d| d.display().to_string().starts_with(needle));
        if in_cmdline || in_cwd {
            out.push(pid);
        }
    }
    out
}

/// PIDs of PX4 itself (`…/bin/px4`, not its guard or module clients) whose command line
/// mentions `needle`.
fn px4_servers_mentioning(needle: &str) -> Vec<u32> {
    processes_mentioning(needle)
        .into_iter()
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|cmd| {
                let argv0 = cmd.split(|&b| b == 0).next().unwrap_or(&[]);
                String::from_utf8_lossy(argv0).ends_with("/bin/px4")
            })
        })
        .collect()
}

fn assert_no_px4_left(out: &Path) {
    let left = processes_mentioning(&out.join("artifacts").display().to_string());
    assert!(left.is_empty(), "PX4 processes left behind: {left:?}");
}

fn case<'a>(r: &'a Value, id: &str) -> &'a Value {
    r["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no case {id}"))
}

fn event_details(c: &Value, event: &str) -> Vec<String> {
    c["events"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter(|e| e["event"] == event)
                .map(|e| e["detail"].as_str().unwrap_or("").to_string())
                .collect()
        })
        .unwrap_or_default()
}

fn lock() -> std::sync::MutexGuard<'static, ()> {
    PX4_LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

const HOVER: &str = "  - {id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover}\n";

#[test]
fn a_hover_on_real_px4_passes_and_keeps_px4s_console_ulog_and_version() {
    let Some(t) = Setup::new("a_hover_on_real_px4_passes", &[1], HOVER, "") else {
        return;
    };
    let (code, r) = t.run();
    let out = &t.out;
    let h = case(&r, "HOVER");
    assert_eq!(code, 0, "{h}");
    assert_eq!(h["verdict"], "pass");
    assert_eq!(h["is_fall"], false);
    assert!(h["attempts"].is_null(), "{h}");
    // PX4 in its own words: it armed on our command, took off and landed.
    let said = event_details(h, "autopilot_message").join("\n");
    for line in [
        "Armed by external command",
        "Takeoff detected",
        "Landing detected",
    ] {
        assert!(said.contains(line), "PX4 never said `{line}`:\n{said}");
    }
    assert!(
        event_details(h, "mode_changed")
            .iter()
            .any(|m| m == "mode=AUTO.LAND")
    );
    let rr = &h["rig_run"];
    assert_eq!(rr["firmware_version"], "1.15.0-dev");
    assert!(
        rr["firmware_git_hash"]
            .as_str()
            .is_some_and(|g| "9ececfdd6514f4f39be531e29b25ed43eabac815".starts_with(g)),
        "{rr}"
    );
    assert_eq!(rr["missed_replies"], 0, "{rr}");
    assert!(rr["preroll_steps"].as_u64().is_some_and(|n| n > 0), "{rr}");
    assert!(
        rr["params"].is_null(),
        "no parameter asked for, none set: {rr}"
    );
    let arts: Vec<&str> = rr["artifacts"]
        .as_array()
        .expect("artifacts")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(
        arts.contains(&"artifacts/HOVER/px4-console.txt"),
        "{arts:?}"
    );
    let console = std::fs::read_to_string(out.join("artifacts/HOVER/px4-console.txt")).unwrap();
    assert!(console.contains("Disarmed by landing"), "{console}");
    // junit.xml points at PX4's files too (a CI may show nothing else).
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert!(
        junit.contains(r#"<property name="autopilot_version" value="1.15.0-dev"/>"#),
        "{junit}"
    );
    for (i, a) in arts.iter().enumerate() {
        let prop = format!(r#"<property name="autopilot_file.{i}" value="{a}"/>"#);
        assert!(junit.contains(&prop), "{prop} not in {junit}");
    }
    // PX4 runs only the ground-station link rflysat talks to (rflysat's px4-rc.mavlink), not
    // its offboard-API, payload and gimbal links.
    let links: Vec<&str> = console
        .lines()
        .filter(|l| l.contains("[mavlink] mode:"))
        .collect();
    assert_eq!(links.len(), 1, "{links:?}");
    assert!(links[0].contains("mode: Normal"), "{links:?}");
    let ulog = arts
        .iter()
        .find(|a| a.ends_with(".ulg"))
        .expect("PX4's ULog kept");
    let bytes = std::fs::read(out.join(ulog)).expect("ULog readable");
    assert!(bytes.starts_with(b"ULog"), "not a ULog file");
    // rflysat's own ULog reader decodes PX4's v1.15 log as pyulog does, bit for bit (skipped
    // with a notice where pyulog is not installed).
    if let Some(n) = pyulog_fields::agree_with_pyulog(&out.join(ulog)) {
        assert!(n > 10_000, "only {n} values compared");
    }
    // Linked from the reports (relative to OUT, where they are), not only named: report.html
    // has a link per file in the case's rig cell (its `/` written as `&#x2f;`), certification.md
    // a row per case in its reproducibility bundle.
    let html = std::fs::read_to_string(out.join("report.html"))
        .unwrap()
        .replace("&#x2f;", "/");
    let cert = std::fs::read_to_string(out.join("certification.md")).unwrap();
    for a in &arts {
        assert!(
            html.contains(&format!("<a href=\"{a}\">{a}</a>")),
            "{a} not linked in report.html"
        );
        assert!(
            cert.contains(&format!("[{a}]({a})")),
            "{a} not linked in certification.md"
        );
    }
    // PX4's working directory (parameters, dataman) is gone.
    assert!(
        !out.join("artifacts/.px4-work")
            .read_dir()
            .is_ok_and(|mut d| d.next().is_some())
    );
}

#[test]
fn px4_killed_mid_case_is_a_rig_error_and_the_retry_on_a_fresh_px4_passes() {
    let Some(t) = Setup::new("px4_killed_mid_case", &[2], HOVER, "") else {
        return;
    };
    let out = &t.out;
    let p = start_run(&t.campaign, out, &t.px4, &[]);
    // Kill the first PX4 once it has taken off (its console says so).
    let work = out.join("artifacts/.px4-work");
    let deadline = Instant::now() + RUN_WATCHDOG;
    let victim = loop {
        assert!(Instant::now() < deadline, "PX4 never took off");
        let took_off = std::fs::read_dir(&work)
            .into_iter()
            .flatten()
            .flatten()
            .find(|e| {
                std::fs::read_to_string(e.path().join("px4-console.txt"))
                    .is_ok_and(|t| t.contains("Takeoff detected"))
            });
        if let Some(e) = took_off {
            let pids = px4_servers_mentioning(&e.path().display().to_string());
            if let Some(&pid) = pids.first() {
                break pid;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let killed = Command::new("kill")
        .arg("-KILL")
        .arg(victim.to_string())
        .status()
        .expect("kill");
    assert!(killed.success());
    let (code, r) = finish_run(p, out);
    let h = case(&r, "HOVER");
    assert_eq!(code, 0, "{h}");
    assert_eq!(h["verdict"], "pass", "{h}");
    let attempts: Vec<&str> = h["attempts"]
        .as_array()
        .expect("one failed attempt recorded")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert_eq!(attempts.len(), 1, "{attempts:?}");
    let prefix = format!("rig {}: at t=", t.rig_name(2));
    assert!(attempts[0].starts_with(&prefix), "{}", attempts[0]);
    assert!(
        attempts[0].contains("PX4 exited") || attempts[0].contains("link lost"),
        "{}",
        attempts[0]
    );
    // The retry's files are kept apart from the killed attempt's.
    assert!(out.join("artifacts/HOVER/px4-console.txt").is_file());
    assert!(
        out.join("artifacts/HOVER/attempt-2/px4-console.txt")
            .is_file()
    );
}

#[test]
fn without_a_px4_build_the_run_says_how_to_point_rflysat_at_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let c = campaign(dir.path(), &[3], HOVER, "");
    let out = Command::new(BIN)
        .arg("run")
        .arg(&c)
        .arg("--out")
        .arg(dir.path().join("out"))
        .env_remove("RFLYSAT_PX4")
        .output()
        .expect("run rflysat");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let rig = "px4-3";
    for word in [rig, "--px4", "px4_dir", "RFLYSAT_PX4", "external"] {
        assert!(err.contains(word), "`{word}` missing from: {err}");
    }
    // A directory that is not a PX4 tree is refused just as clearly.
    let out = Command::new(BIN)
        .arg("run")
        .arg(&c)
        .arg("--out")
        .arg(dir.path().join("out"))
        .env("RFLYSAT_PX4", dir.path())
        .output()
        .expect("run rflysat");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bin/px4"), "{err}");
}

#[test]
fn motor_1_stopped_on_px4_falls_and_px4s_own_failsafe_is_recorded() {
    let cases = "  - {id: MOTOR1, frame: rflysim-quadx-default, faults: [motor1_stop], sequence: motor_stop}\n";
    let Some(t) = Setup::new("motor_1_stopped_on_px4", &[4], cases, "") else {
        return;
    };
    let (code, r) = t.run();
    let m = case(&r, "MOTOR1");
    assert_eq!(m["is_fall"], true, "{m}");
    assert_eq!(m["verdict"], "fail", "{m}");
    assert_eq!(code, 1, "the no_fall gate fails");
    // A simulator-side fault: its effect is checked on the simulated motor.
    assert_eq!(m["fault_effective"], true, "{}", m["effect_checks"]);
    // What PX4 itself made of it, in its words. Deterministic: with motor 1 stopped at 5 m the
    // quad rolls past PX4's FD_FAIL_R (60°) and stays there (it lands upside down), so PX4's
    // failure detector trips once FD_FAIL_R_TTRI (0.3 s) has passed and, still armed, PX4 says
    // "Failsafe activated" (CBRK_FLIGHTTERM keeps it a warning). Measured on this build in 9 of 9
    // runs: 0.76–0.77 s after injection, before the ground impact (1.15 s); the flight goes
    // on until the vehicle has rested 0.5 s.
    let failsafes = m["failsafes"].as_array().expect("failsafes");
    assert!(!failsafes.is_empty(), "PX4's failsafe not recorded: {m}");
    assert!(
        !event_details(m, "autopilot_failsafe").is_empty(),
        "{:?}",
        event_details(m, "autopilot_message")
    );
}

#[test]
fn two_px4_instances_in_parallel_give_the_verdicts_of_one_at_a_time() {
    let cases = "  - {id: HOVER-A, frame: rflysim-quadx-default, faults: [], sequence: hover}\n\
                 \x20 - {id: MOTOR1, frame: rflysim-quadx-default, faults: [motor1_stop], sequence: motor_stop}\n";
    let Some(t) = Setup::new("two_px4_instances_in_parallel", &[6, 7], cases, "") else {
        return;
    };
    let par_out = t.dir.path().join("parallel");
    let tm = Instant::now();
    let (par_code, par) = t.run_into(&par_out, &[]);
    let par_s = tm.elapsed().as_secs_f64();
    let seq_out = t.dir.path().join("sequential");
    let tm = Instant::now();
    let (seq_code, seq) = t.run_into(&seq_out, &["--jobs", "1"]);
    let seq_s = tm.elapsed().as_secs_f64();
    assert_eq!(par_code, seq_code);
    for id in ["HOVER-A", "MOTOR1"] {
        let (a, b) = (case(&par, id), case(&seq, id));
        assert_eq!(a["verdict"], b["verdict"], "{id}: {a} vs {b}");
        assert_eq!(a["is_fall"], b["is_fall"], "{id}");
    }
    let rigs: Vec<&str> = ["HOVER-A", "MOTOR1"]
        .iter()
        .filter_map(|id| case(&par, id)["rig"].as_str())
        .collect();
    let (r6, r7) = (t.rig_name(6), t.rig_name(7));
    assert!(
        rigs.contains(&r6.as_str()) && rigs.contains(&r7.as_str()),
        "{rigs:?}"
    );
    eprintln!(
        "benchmark: 2 cases on 2 PX4 instances {par_s:.1} s, one at a time {seq_s:.1} s: {:.2}x throughput",
        seq_s / par_s
    );
}

#[test]
fn parameters_of_the_rig_and_the_case_are_set_and_confirmed_by_px4_before_arming() {
    // The rig sets one float parameter, the case an integer one and overrides the rig's.
    let cases = "  - {id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover, \
                 params: {SYS_FAILURE_EN: 1, MPC_XY_VEL_MAX: 9.5}}\n";
    let rig = ", params: {MPC_XY_VEL_MAX: 11, MPC_TKO_SPEED: 1.25}";
    let Some(t) = Setup::new("parameters_are_set_and_confirmed", &[8], cases, rig) else {
        return;
    };
    let (code, r) = t.run();
    let h = case(&r, "HOVER");
    assert_eq!(code, 0, "{h}");
    assert_eq!(h["verdict"], "pass", "{h}");
    let params = h["rig_run"]["params"].as_array().expect("params recorded");
    let get = |n: &str| {
        params
            .iter()
            .find(|p| p["name"] == n)
            .unwrap_or_else(|| panic!("{n} not confirmed: {params:?}"))
    };
    assert_eq!(params.len(), 3, "{params:?}");
    assert_eq!(get("SYS_FAILURE_EN")["type"], "int32");
    assert_eq!(get("SYS_FAILURE_EN")["value"], 1.0);
    assert_eq!(get("MPC_XY_VEL_MAX")["type"], "float");
    assert_eq!(get("MPC_XY_VEL_MAX")["value"], 9.5, "the case's value wins");
    assert_eq!(get("MPC_TKO_SPEED")["value"], 1.25);
    // Every one confirmed before PX4 armed.
    let armed_s = h["events"]
        .as_array()
        .expect("events")
        .iter()
        .find(|e| {
            e["event"] == "autopilot_message"
                && e["detail"]
                    .as_str()
                    .is_some_and(|d| d.contains("Armed by external command"))
        })
        .and_then(|e| e["t_s"].as_f64())
        .expect("PX4 armed");
    for p in params {
        assert!(
            p["confirmed_t_s"].as_f64().unwrap() < armed_s,
            "{p} vs armed {armed_s}"
        );
    }
}

/// Fly the hover with the case's `params` (a YAML map) and return the case's error text and
/// its record, checking that the case ended as an error (not a rig error, not retried).
fn hover_error_with_params(test: &str, offset: u16, params: &str) -> Option<(String, Value)> {
    let cases = format!(
        "  - {{id: HOVER, frame: rflysim-quadx-default, faults: [], sequence: hover, params: {params}}}\n"
    );
    let t = Setup::new(test, &[offset], &cases, "")?;
    let (code, r) = t.run();
    let h = case(&r, "HOVER");
    assert_eq!(h["verdict"], "error", "{h}");
    assert_ne!(code, 0);
    assert!(h["attempts"].is_null(), "a case error is not retried: {h}");
    Some((
        h["error"].as_str().expect("error text").to_string(),
        h.clone(),
    ))
}

#[test]
fn an_unknown_parameter_is_a_case_error_naming_it() {
    let Some((err, h)) = hover_error_with_params("an_unknown_parameter", 9, "{RFLYSAT_NO_SUCH: 1}")
    else {
        return;
    };
    assert!(err.contains("unknown parameter RFLYSAT_NO_SUCH"), "{err}");
    // The errored case still records which PX4 it ran on (the certification report's
    // configuration names it): found missing in a held-out walk.
    assert_eq!(h["rig_run"]["firmware_version"], "1.15.0-dev", "{h}");
}

#[test]
fn a_parameter_that_blocks_arming_is_a_case_error_with_px4s_reason() {
    // COM_OBS_AVOID = 1 makes PX4 require an obstacle-avoidance system before arming; SITL
    // has none, so PX4 refuses to arm and says why.
    let Some((err, _)) =
        hover_error_with_params("a_parameter_that_blocks_arming", 10, "{COM_OBS_AVOID: 1}")
    else {
        return;
    };
    assert!(err.contains("refused to arm"), "{err}");
    assert!(
        err.contains("Avoidance system not ready"),
        "PX4's reason missing: {err}"
    );
    // PX4's lines longer than one STATUSTEXT (50 bytes) come in chunks: quoted whole, not cut
    // at 50 ("… health failures firs"; found in a held-out walk).
    assert!(
        err.contains("Arming denied: Resolve system health failures first"),
        "{err}"
    );
}

#[test]
fn a_catalog_fault_mapped_to_px4s_failure_injection_goes_to_px4_and_its_reaction_is_recorded() {
    // 123548 with no satellites: the catalog maps it to PX4's GPS off; rflysat enables
    // SYS_FAILURE_EN itself and sends MAV_CMD_INJECT_FAILURE on the command link.
    let cases =
        "  - {id: GPSOFF, frame: rflysim-quadx-default, faults: [gps_no_fix], sequence: gps_off}\n";
    let Some(t) = Setup::new(
        "a_catalog_fault_mapped_to_px4s_failure_injection",
        &[11],
        cases,
        "",
    ) else {
        return;
    };
    let (_code, r) = t.run();
    let g = case(&r, "GPSOFF");
    assert!(g["error"].is_null(), "{g}");
    let params = g["rig_run"]["params"].as_array().expect("params recorded");
    assert!(
        params
            .iter()
            .any(|p| p["name"] == "SYS_FAILURE_EN" && p["value"] == 1.0),
        "SYS_FAILURE_EN not set automatically: {params:?}"
    );
    let answers = event_details(g, "autopilot_injection");
    assert!(
        answers
            .iter()
            .any(|a| a.contains("command=inject_failure") && a.contains("result=accepted")),
        "PX4's acknowledgement not recorded: {answers:?}"
    );
    let checks = g["effect_checks"].as_array().expect("effect checks");
    let c = checks.first().expect("one effect check");
    let evidence = c["evidence"].as_str().unwrap_or("");
    assert!(
        evidence.contains("MAV_CMD_INJECT_FAILURE unit 4 type 1"),
        "{c}"
    );
    // PX4's reaction, in its words, makes the effect visible.
    assert_eq!(c["effective"], true, "{c}");
    assert!(evidence.contains("PX4 reacted"), "{c}");
    // The simulator did not also degrade the GPS: PX4 carried the fault.
    assert!(
        !event_details(g, "command_rejected")
            .iter()
            .any(|d| d.contains("simulator side")),
        "{g}"
    );
}

/// A seeded xorshift64 generator: the kill schedule is the same on every run.
struct Seeded(u64);

impl Seeded {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// PX4 working directories of the run under `out` that have a live PX4, as (directory,
/// PX4's PIDs), in name order.
fn live_px4_workdirs(out: &Path) -> Vec<(PathBuf, Vec<u32>)> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(out.join("artifacts/.px4-work"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .collect();
    dirs.sort();
    dirs.into_iter()
        .filter_map(|d| {
            let pids = px4_servers_mentioning(&d.display().to_string());
            (!pids.is_empty()).then_some((d, pids))
        })
        .collect()
}

/// The case id in a PX4 working directory's name (`CASE-iN-aN-PID`).
fn workdir_case(dir: &Path) -> String {
    let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
    name.rsplitn(4, '-').nth(3).unwrap_or("").to_string()
}

#[test]
fn px4_killed_at_random_moments_loses_no_case_and_leaves_no_process() {
    // Issue 16 item 3 with PX4 rigs: five hover cases on two PX4 instances; PX4 is killed
    // (SIGKILL) at seeded random moments of its attempts — from start-up to the landing —
    // three times, at most once per case (a case has three attempts). Each hit attempt must
    // be a rig error retried on a fresh PX4, and the run must lose nothing.
    let ids = ["K1", "K2", "K3", "K4", "K5"];
    let cases: String = ids
        .iter()
        .map(|id| {
            format!("  - {{id: {id}, frame: rflysim-quadx-default, faults: [], sequence: hover}}\n")
        })
        .collect();
    let Some(t) = Setup::new("px4_killed_at_random_moments", &[0, 5], &cases, "") else {
        return;
    };
    let out = &t.out;
    let started = Instant::now();
    let run = start_run(&t.campaign, out, &t.px4, &[]);
    let mut rng = Seeded(0x5EED_1603);
    const KILLS: usize = 3;
    // (case hit, seconds into the run when its PX4 was killed)
    let mut hits: Vec<(String, f64)> = Vec::new();
    let mut misses = 0usize;
    // The next victim: (directory, when to kill it).
    let mut aim: Option<(PathBuf, Instant)> = None;
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut run = run;
    let deadline = Instant::now() + RUN_WATCHDOG;
    while hits.len() < KILLS {
        assert!(Instant::now() < deadline, "run did not finish");
        if run.0.try_wait().expect("wait").is_some() {
            break; // the run ended first: fewer kills
        }
        let live = live_px4_workdirs(out);
        if aim.is_none() {
            // The next PX4 attempt not aimed at yet, of a case not hit yet.
            if let Some((d, _)) = live.iter().find(|(d, _)| {
                !seen.contains(d) && !hits.iter().any(|(c, _)| *c == workdir_case(d))
            }) {
                seen.push(d.clone());
                // A moment in its attempt: PX4's start-up, pre-roll, the estimator's wait,
                // take-off or the hover (wall seconds after its process was first seen).
                let after = Duration::from_secs_f64(rng.uniform(0.0, 3.0));
                aim = Some((d.clone(), Instant::now() + after));
            }
        }
        if let Some((d, at)) = aim.clone()
            && Instant::now() >= at
        {
            aim = None;
            let console = std::fs::read_to_string(d.join("px4-console.txt")).unwrap_or_default();
            let pids = live
                .iter()
                .find(|(l, _)| *l == d)
                .map(|(_, p)| p.clone())
                .unwrap_or_default();
            // Gone already, or landing: too late to be sure the attempt is still flying.
            if pids.is_empty() || console.contains("Landing detected") {
                misses += 1;
                continue;
            }
            for pid in &pids {
                let _ = Command::new("kill")
                    .arg("-KILL")
                    .arg(pid.to_string())
                    .status();
            }
            hits.push((workdir_case(&d), started.elapsed().as_secs_f64()));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let (code, r) = finish_run(run, out); // also: no PX4 process of the run left
    let wall_s = started.elapsed().as_secs_f64();
    eprintln!(
        "PX4 killed {} times ({misses} aimed too late), at {hits:?}; run {wall_s:.1} s",
        hits.len()
    );
    let summary: Vec<String> = r["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| {
            format!(
                "{} {} attempts={} {}",
                c["id"],
                c["verdict"],
                c["attempts"].as_array().map_or(0, Vec::len),
                c["error"].as_str().unwrap_or("")
            )
        })
        .collect();
    eprintln!("{summary:#?}");
    assert!(!hits.is_empty(), "no PX4 attempt could be hit");
    assert_eq!(code, 0, "every case passes on its retry: {summary:#?}");
    // results.json complete: every case, flown, passed.
    let mut retried = 0usize;
    let all = r["cases"].as_array().expect("cases");
    assert_eq!(all.len(), ids.len(), "{r}");
    for id in ids {
        let c = case(&r, id);
        assert_eq!(c["verdict"], "pass", "{id}: {summary:#?}");
        assert!(
            c["rig_run"]["sim_s"].as_f64().is_some_and(|s| s > 10.0),
            "{id}: {}",
            c["rig_run"]
        );
        let failed: Vec<&str> = c["attempts"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        // Every failed attempt is a rig error naming the rig and what ended it; a hit case
        // has at least one. (A loaded machine can add a rig error of its own, e.g. an
        // unacknowledged command: retried like the others, so not counted against the run.)
        for a in &failed {
            assert!(a.starts_with("rig px4-"), "{id}: {a}");
        }
        if hits.iter().any(|(h, _)| h == id) {
            assert!(
                failed
                    .iter()
                    .any(|a| a.contains("PX4 exited") || a.contains("link lost")),
                "{id}: hit, but no attempt ended by PX4's end: {failed:?}"
            );
        }
        retried += failed.len();
    }
    assert!(
        retried >= hits.len(),
        "{retried} retries for {} kills",
        hits.len()
    );
}

/// Wait up to `within` for no process of the run under `out` to be left; kill (and name)
/// whatever is left then.
fn assert_px4_gone_within(out: &Path, within: Duration, what: &str) {
    let needle = out.join("artifacts").display().to_string();
    let deadline = Instant::now() + within;
    loop {
        let left = processes_mentioning(&needle);
        if left.is_empty() {
            return;
        }
        if Instant::now() >= deadline {
            for pid in &left {
                let _ = Command::new("kill")
                    .arg("-KILL")
                    .arg(pid.to_string())
                    .status();
            }
            panic!("PX4 outlived rflysat ({what}): {left:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn px4_does_not_outlive_an_interrupted_or_killed_rflysat() {
    // Ctrl-C ends a run at once (exit 130, resume with --resume) and SIGKILL gives rflysat no
    // say at all: either way the PX4 it started must end with it, not fly on as an orphan
    // holding its instance's ports (found in a held-out walk: both left PX4 running).
    let Some(t) = Setup::new("px4_does_not_outlive", &[12], HOVER, "") else {
        return;
    };
    for signal in ["INT", "KILL"] {
        let out = t.dir.path().join(format!("out-{signal}"));
        let mut p = start_run(&t.campaign, &out, &t.px4, &[]);
        let needle = out.join("artifacts").display().to_string();
        let deadline = Instant::now() + RUN_WATCHDOG;
        while processes_mentioning(&needle).is_empty() {
            assert!(Instant::now() < deadline, "PX4 never started");
            assert!(
                p.0.try_wait().expect("wait").is_none(),
                "the run ended before PX4 started"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let sent = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(p.0.id().to_string())
            .status()
            .expect("kill");
        assert!(sent.success());
        let st = p.0.wait().expect("rflysat ends");
        assert!(!st.success(), "SIG{signal}: {st:?}");
        // The kernel ends PX4 with its parent; give a loaded machine time to reap it.
        assert_px4_gone_within(&out, Duration::from_secs(60), &format!("SIG{signal}"));
    }
}

#[test]
fn the_px4_tree_is_looked_up_in_the_documented_order() {
    // --px4 DIR, else the rig's px4_dir (relative to the campaign file), else RFLYSAT_PX4. Each
    // source is shown by a tree that is not a PX4 tree: the error names the one used and where
    // it came from. No PX4 needed.
    let dir = tempfile::tempdir().expect("temp dir");
    let not_trees: Vec<PathBuf> = ["cli", "rig", "env"]
        .iter()
        .map(|n| {
            let d = dir.path().join(format!("not-px4-{n}"));
            std::fs::create_dir_all(&d).unwrap();
            d
        })
        .collect();
    let sub = dir.path().join("campaigns");
    std::fs::create_dir_all(&sub).unwrap();
    let plain = campaign(&sub, &[13], HOVER, "");
    let with_rig_dir = sub.join("rig-dir.yaml");
    let text = std::fs::read_to_string(&plain).unwrap();
    std::fs::write(
        &with_rig_dir,
        text.replace(
            "connect_timeout_s: 60}",
            "connect_timeout_s: 60, px4_dir: ../not-px4-rig}",
        ),
    )
    .unwrap();
    let run = |c: &Path, cli: Option<&Path>, env: Option<&Path>| {
        let mut cmd = Command::new(BIN);
        cmd.arg("run")
            .arg(c)
            .arg("--out")
            .arg(dir.path().join("out"))
            .env_remove("RFLYSAT_PX4");
        if let Some(p) = cli {
            cmd.arg("--px4").arg(p);
        }
        if let Some(e) = env {
            cmd.env("RFLYSAT_PX4", e);
        }
        let o = cmd.output().expect("run rflysat");
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{err}");
        err
    };
    let names = |err: &str, tree: &Path, source: &str| {
        let shown = tree.file_name().unwrap().to_str().unwrap();
        assert!(err.contains(shown), "`{shown}` not named: {err}");
        assert!(err.contains(source), "source `{source}` not named: {err}");
    };
    let [cli, rig, env] = [&not_trees[0], &not_trees[1], &not_trees[2]];
    // All three given: --px4 wins.
    let err = run(&with_rig_dir, Some(cli), Some(env));
    names(&err, cli, "--px4");
    // The rig's px4_dir, relative to the campaign's folder, wins over the environment.
    let err = run(&with_rig_dir, None, Some(env));
    names(&err, rig, "px4_dir");
    // The environment alone.
    let err = run(&plain, None, Some(env));
    names(&err, env, "RFLYSAT_PX4");
    assert!(
        !dir.path().join("out/results.json").exists(),
        "nothing flown"
    );
}
