//! Runs that survive faults, through the binary: `kill -9` at seeded moments and `--resume`,
//! an output folder that fills up or cannot be written, and a soak of HIL cases on the
//! emulated rig whose link misbehaves every 10th flight.
//!
//! Every wait is bounded: processes are killed and the test fails past a generous watchdog.

use serde_json::Value;
use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");
/// No-hang watchdog for one `rflysat run` (generous: the machine is shared).
const WATCHDOG: Duration = Duration::from_secs(300);

/// 200 short SIL cases (4 frames × 5 faults × 10 seeds, 4 s each): a full run takes seconds.
const CAMPAIGN_200: &str = "\
name: Fault-tolerance test, 200 short cases
id: survive-200
defaults: {mode: sil, catalog: rflysim-default, max_time_s: 4}
frames: [rflysim-quadx-default, rflysim-classic-f450, feisi-fs-x200, feisi-fs-x450]
faults:
  motor2_weak: {id: 123450, params: [1, 0.7], onset: {at_s: 2}}
  accel_noise: {id: 123544, params: [15], onset: {at_s: 2}}
  gyro_noise: {id: 123545, params: [5], onset: {at_s: 2}}
  gusts: {id: 123540, params: [8, 20], onset: {at_s: 2}}
  wind: {kind: wind_constant, with: {wind_ned_mps: [3, 4, 0]}, onset: {at_s: 2}}
sequences:
  short: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 3}}]
matrix:
  frames: [rflysim-quadx-default, rflysim-classic-f450, feisi-fs-x200, feisi-fs-x450]
  faults: [motor2_weak, accel_noise, gyro_noise, gusts, wind]
  sequences: [short]
  seeds: {count: 10, start: 1}
";

/// The files a run writes whose bytes must not depend on interruptions.
const OUTPUTS: [&str; 4] = ["results.json", "junit.xml", "fmea.csv", "fmea.md"];
/// Reports that also carry the run's wall-clock dates (provenance from run.json, and in
/// certification.md the digest of report.html, which shows those dates): identical except
/// for those lines.
const DATED_OUTPUTS: [&str; 2] = ["certification.md", "report.html"];

/// A child process killed when dropped (no strays when a test fails).
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

impl Proc {
    /// Wait for the process under the watchdog.
    fn wait(&mut self, what: &str) -> ExitStatus {
        let started = Instant::now();
        loop {
            if let Some(s) = self.0.try_wait().expect("wait") {
                return s;
            }
            assert!(
                started.elapsed() < WATCHDOG,
                "{what} did not terminate within {WATCHDOG:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// SplitMix64: the seeded moments.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn write_campaign(dir: &Path) -> PathBuf {
    let p = dir.join("campaign.yaml");
    std::fs::write(&p, CAMPAIGN_200).expect("write campaign");
    p
}

fn run_cmd(campaign: &Path, out: &Path, resume: bool) -> Command {
    let mut cmd = Command::new(BIN);
    cmd.arg("run").arg(campaign).arg("--out").arg(out).arg("-q");
    if resume {
        cmd.arg("--resume");
    }
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    cmd
}

/// Run to the end; (exit code, standard error).
fn run_to_end(mut cmd: Command, what: &str) -> (i32, String) {
    let mut p = Proc(cmd.spawn().expect("start rflysat"));
    let stderr = p.0.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        use std::io::Read;
        let _ = BufReader::new(stderr).read_to_string(&mut s);
        s
    });
    let status = p.wait(what);
    let err = reader.join().expect("stderr reader");
    (status.code().unwrap_or(-1), err)
}

/// Case ids in the journal's whole lines (a torn last line is no finished case).
fn journalled(out: &Path) -> BTreeSet<String> {
    let Ok(f) = std::fs::File::open(out.join("journal.jsonl")) else {
        return BTreeSet::new();
    };
    BufReader::new(f)
        .lines()
        .map_while(Result::ok)
        .skip(1)
        .map_while(|l| serde_json::from_str::<Value>(&l).ok())
        .filter_map(|v| v["id"].as_str().map(str::to_string))
        .collect()
}

fn reused_cases(out: &Path) -> usize {
    let run: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).expect("run.json"))
            .expect("run.json is JSON");
    run["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .filter(|c| c["reused"] == true)
        .count()
}

/// An uninterrupted run of the 200-case campaign: (exit code, journal size in bytes).
fn reference(campaign: &Path, out: &Path) -> (i32, u64) {
    let (code, err) = run_to_end(run_cmd(campaign, out, false), "reference run");
    assert!(code == 0 || code == 1, "reference run: exit {code}\n{err}");
    assert_eq!(journalled(out).len(), 200);
    let size = std::fs::metadata(out.join("journal.jsonl"))
        .expect("journal")
        .len();
    (code, size)
}

fn assert_same_outputs(reference: &Path, resumed: &Path) {
    let read = |dir: &Path, f: &str| {
        std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
    };
    for f in OUTPUTS {
        assert!(
            read(reference, f) == read(resumed, f),
            "{f} of the resumed run differs from the uninterrupted run"
        );
    }
    // The dated lines: the run's dates and the digest of the (dated) report.html.
    let undated = |bytes: Vec<u8>| -> Vec<String> {
        String::from_utf8(bytes)
            .expect("UTF-8 report")
            .lines()
            .filter(|l| !l.contains("(run.json)") && !l.starts_with("| report.html |"))
            .map(str::to_string)
            .collect()
    };
    for f in DATED_OUTPUTS {
        let (a, b) = (read(reference, f), read(resumed, f));
        assert_eq!(a.len(), b.len(), "{f}: the resumed run's differs in length");
        let (a, b) = (undated(a), undated(b));
        assert!(
            a == b,
            "{f} of the resumed run differs from the uninterrupted run beyond its dates"
        );
    }
}

#[test]
fn kill_9_at_twenty_seeded_moments_then_resume_loses_nothing_and_changes_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let campaign = write_campaign(dir.path());
    let ref_out = dir.path().join("reference");
    let (ref_code, journal_bytes) = reference(&campaign, &ref_out);

    // 20 moments: 16 while cases finish (the journal has grown past a seeded size), 4 after
    // the last case (a seeded delay into writing results and reports, or a cold start).
    let mut rng = Rng(0x16_2026);
    let mut moments: Vec<(u64, Duration)> = (0..16)
        .map(|_| {
            (
                (rng.next_f64() * journal_bytes as f64) as u64,
                Duration::ZERO,
            )
        })
        .collect();
    moments.sort();
    moments.extend((0..4).map(|_| {
        (
            journal_bytes,
            Duration::from_secs_f64(0.05 * rng.next_f64()),
        )
    }));

    let out = dir.path().join("interrupted");
    let mut finished = BTreeSet::new();
    let mut killed = 0;
    for (k, (bytes, delay)) in moments.iter().enumerate() {
        let mut p = Proc(
            run_cmd(&campaign, &out, k > 0)
                .stderr(Stdio::null())
                .spawn()
                .expect("start rflysat run"),
        );
        let started = Instant::now();
        let journal = out.join("journal.jsonl");
        let exited = loop {
            if p.0.try_wait().expect("wait").is_some() {
                break true;
            }
            let len = std::fs::metadata(&journal).map(|m| m.len()).unwrap_or(0);
            if len >= *bytes {
                std::thread::sleep(*delay);
                break false;
            }
            assert!(started.elapsed() < WATCHDOG, "moment {k}: run hung");
            std::thread::sleep(Duration::from_millis(1));
        };
        if !exited {
            // SIGKILL: no destructor, no flush, no clean-up runs.
            let _ = p.0.kill();
            if let Some(sig) = std::os::unix::process::ExitStatusExt::signal(&p.wait("kill")) {
                assert_eq!(sig, 9);
                killed += 1;
            }
        }
        let now = journalled(&out);
        assert!(
            now.is_superset(&finished),
            "moment {k}: finished cases lost from the journal: {:?}",
            finished.difference(&now).collect::<Vec<_>>()
        );
        finished = now;
    }
    eprintln!(
        "{killed} of 20 moments killed a running process; {} of 200 cases journalled before the last resume",
        finished.len()
    );
    assert!(killed >= 16, "only {killed} moments interrupted a run");

    let (code, err) = run_to_end(run_cmd(&campaign, &out, true), "final resume");
    assert_eq!(code, ref_code, "{err}");
    assert_eq!(
        reused_cases(&out),
        finished.len(),
        "every journalled case is reused"
    );
    assert_same_outputs(&ref_out, &out);
}

/// `rflysat run` with a file-size limit of `limit_bytes` (RLIMIT_FSIZE, as a full disk: with
/// SIGXFSZ ignored a write past the limit fails with EFBIG instead of killing the process).
fn run_with_size_limit(
    campaign: &Path,
    out: &Path,
    limit_bytes: u64,
    resume: bool,
) -> (i32, String) {
    let mut cmd = Command::new("bash");
    cmd.arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {}; exec \"$0\" \"$@\"",
            limit_bytes / 1024
        ))
        .arg(BIN)
        .arg("run")
        .arg(campaign)
        .arg("--out")
        .arg(out)
        .arg("-q")
        .args(resume.then_some("--resume"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    run_to_end(cmd, "size-limited run")
}

#[test]
fn a_disk_that_fills_up_mid_run_exits_3_with_the_journal_intact_and_resumable() {
    let dir = tempfile::tempdir().expect("temp dir");
    let campaign = write_campaign(dir.path());
    let ref_out = dir.path().join("reference");
    let (ref_code, journal_bytes) = reference(&campaign, &ref_out);
    let results_bytes = std::fs::metadata(ref_out.join("results.json"))
        .expect("results.json")
        .len();
    assert!(results_bytes > 64 * 1024, "limits below");

    // Full half-way through the cases, then full while writing results.json. results.json
    // (compact, fault lists shared) is smaller than the journal, so a per-file limit cannot
    // let the journal through and stop results.json: the second run resumes a run whose
    // every case is journalled (a copy of the reference: nothing is appended), under a limit
    // half results.json's size.
    for (what, limit) in [
        ("mid-run", journal_bytes / 2),
        ("at results.json", results_bytes / 2),
    ] {
        let out = dir.path().join(what.replace(' ', "-"));
        let resume = what != "mid-run";
        if resume {
            let cp = Command::new("cp")
                .arg("-a")
                .arg(&ref_out)
                .arg(&out)
                .status()
                .expect("cp");
            assert!(cp.success(), "copy of the reference run");
        }
        let (code, err) = run_with_size_limit(&campaign, &out, limit, resume);
        assert_eq!(
            code, 3,
            "{what}: a full disk is an infrastructure error\n{err}"
        );
        assert!(err.contains("File too large"), "{what}: {err}");
        let kept = journalled(&out);
        if what == "mid-run" {
            assert!(err.contains("journal"), "{what}: {err}");
            assert!(
                !kept.is_empty() && kept.len() < 200,
                "{what}: {} cases",
                kept.len()
            );
        } else {
            assert!(err.contains("results.json"), "{what}: {err}");
            assert_eq!(kept.len(), 200, "{what}");
        }
        assert!(
            std::fs::read_dir(&out)
                .expect("out")
                .filter_map(Result::ok)
                .all(|e| !e.file_name().to_string_lossy().contains(".tmp-")),
            "{what}: a temporary file was left behind"
        );
        // Space again: resume reuses every journalled case and ends as an uninterrupted run.
        let (code, err) = run_to_end(run_cmd(&campaign, &out, true), "resume");
        assert_eq!(code, ref_code, "{what}: {err}");
        assert_eq!(reused_cases(&out), kept.len(), "{what}");
        assert_same_outputs(&ref_out, &out);
    }
}

#[test]
fn an_output_file_that_cannot_be_written_exits_3_and_resume_completes_the_run() {
    let dir = tempfile::tempdir().expect("temp dir");
    let campaign = write_campaign(dir.path());
    let ref_out = dir.path().join("reference");
    let (ref_code, _) = reference(&campaign, &ref_out);
    // A directory where results.json goes: the file cannot be created (as root, permission
    // bits would not stop the write).
    let out = dir.path().join("blocked");
    std::fs::create_dir_all(out.join("results.json")).expect("obstacle");
    let (code, err) = run_to_end(run_cmd(&campaign, &out, false), "blocked run");
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("results.json"), "{err}");
    assert_eq!(journalled(&out).len(), 200);
    std::fs::remove_dir(out.join("results.json")).expect("remove obstacle");
    let (code, err) = run_to_end(run_cmd(&campaign, &out, true), "resume");
    assert_eq!(code, ref_code, "{err}");
    assert_eq!(reused_cases(&out), 200);
    assert_same_outputs(&ref_out, &out);
}

/// Threads and open file descriptors of a live process (Linux /proc).
fn threads_and_fds(pid: u32) -> Option<(usize, usize)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let threads = status
        .lines()
        .find_map(|l| l.strip_prefix("Threads:"))?
        .trim()
        .parse()
        .ok()?;
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count();
    Some((threads, fds))
}

#[test]
fn a_soak_of_100_hil_cases_with_a_link_failure_every_10th_flight_neither_hangs_nor_leaks() {
    if !Path::new("/proc/self/status").exists() {
        println!("soak: skipped, needs /proc to count threads and descriptors");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let mut y = String::from(
        "name: HIL soak\nid: hil-soak\n\
         defaults: {mode: hil, seed: 5, max_time_s: 3}\n\
         frames: [rflysim-quadx-default]\n\
         sequences:\n  hop: [arm, {takeoff: {alt_m: 1.5}}, {wait: {s: 1.5}}]\n\
         gates: {no_fall: true}\n\
         rigs:\n  - {name: emu, transport: tcp, address: \"127.0.0.1:0\", autopilot: builtin, connect_timeout_s: 30}\n\
         cases:\n",
    );
    for i in 0..100 {
        y.push_str(&format!(
            "  - {{id: SOAK-{i:03}, frame: rflysim-quadx-default, faults: [], sequence: hop}}\n"
        ));
    }
    let campaign = dir.path().join("soak.yaml");
    std::fs::write(&campaign, y).expect("write campaign");
    let out = dir.path().join("out");

    let mut run = Proc(
        run_cmd(&campaign, &out, false)
            .spawn()
            .expect("start rflysat run"),
    );
    let mut lines = BufReader::new(run.0.stderr.take().expect("stderr")).lines();
    let port: u16 = loop {
        let line = lines
            .next()
            .expect("the run announces the rig's port")
            .expect("stderr");
        if let Some(a) = line.strip_prefix("rig emu: listening on ") {
            break a
                .parse::<std::net::SocketAddr>()
                .expect("announced address")
                .port();
        }
    };
    // The rest of stderr, drained so the run never blocks on a full pipe.
    let drain = std::thread::spawn(move || lines.map_while(Result::ok).collect::<Vec<_>>());
    // 100 cases + one retry per hung-up flight (10th, 20th, …, 110th): 111 flights.
    let mut emulator = Proc(
        Command::new(BIN)
            .args(["rig", "emulate", "--connect"])
            .arg(format!("tcp:127.0.0.1:{port}"))
            .arg("--campaign")
            .arg(&campaign)
            .args(["--timeout-s", "60", "--flights", "111"])
            .args(["--misbehave", "hangup@0.5", "--misbehave-every", "10"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start rflysat rig emulate"),
    );

    // Sample threads and descriptors of both processes while cases finish.
    let (pid_run, pid_emu) = (run.0.id(), emulator.0.id());
    let (mut samples_run, mut samples_emu) = (Vec::new(), Vec::new());
    let started = Instant::now();
    let status = loop {
        if let Some(s) = run.0.try_wait().expect("wait") {
            break s;
        }
        assert!(started.elapsed() < WATCHDOG, "the soak hung");
        let done = journalled(&out).len();
        if let Some(s) = threads_and_fds(pid_run) {
            samples_run.push((done, s));
        }
        if let Some(s) = threads_and_fds(pid_emu) {
            samples_emu.push((done, s));
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let emu_status = emulator.wait("the emulator");
    let err = drain.join().expect("stderr").join("\n");
    eprintln!(
        "soak: {:.1} s; run (cases done, (threads, fds)) first {:?} last {:?}; emulator first {:?} last {:?}",
        started.elapsed().as_secs_f64(),
        samples_run.first(),
        samples_run.last(),
        samples_emu.first(),
        samples_emu.last()
    );
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(
        emu_status.success(),
        "the emulator served exactly 111 flights"
    );

    let results: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("results.json")).expect("results.json"),
    )
    .expect("JSON");
    let cases = results["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), 100);
    assert!(cases.iter().all(|c| c["verdict"] == "pass"));
    let failed_attempts: usize = cases
        .iter()
        .map(|c| c["attempts"].as_array().map_or(0, Vec::len))
        .sum();
    assert_eq!(failed_attempts, 11, "one failed attempt per hung-up flight");

    // No leak: past the first cases, neither threads nor descriptors grow with cases flown.
    for (who, samples) in [("run", &samples_run), ("emulator", &samples_emu)] {
        let early: Vec<_> = samples
            .iter()
            .filter(|(d, _)| (5..30).contains(d))
            .collect();
        let late: Vec<_> = samples.iter().filter(|(d, _)| *d >= 70).collect();
        assert!(
            !early.is_empty() && !late.is_empty(),
            "{who}: too few samples"
        );
        let max = |v: &[&(usize, (usize, usize))], f: fn(&(usize, usize)) -> usize| {
            v.iter().map(|(_, s)| f(s)).max().unwrap_or(0)
        };
        for (what, f) in [
            (
                "threads",
                (|s: &(usize, usize)| s.0) as fn(&(usize, usize)) -> usize,
            ),
            ("descriptors", |s: &(usize, usize)| s.1),
        ] {
            let (e, l) = (max(&early, f), max(&late, f));
            assert!(
                l <= e + 2,
                "{who}: {what} grew from {e} (cases 5-30) to {l} (cases 70+)"
            );
        }
    }
}
