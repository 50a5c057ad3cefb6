//! Memory held by steps whose inputs grow (issue 18: a run's peak memory must not grow with
//! what it reads whole). Measured per thread by a counting allocator: bytes live at the peak
//! of a call, above what was live when it began.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Tracking;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: the thread-locals may be gone while a thread is torn down.
        let _ = LIVE.try_with(|l| {
            let now = l.get() + layout.size() as isize;
            l.set(now);
            let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
        });
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        let _ = LIVE.try_with(|l| l.set(l.get() - layout.size() as isize));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

/// Bytes allocated on this thread at the peak of `f`, above those live before it.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let out = f();
    (out, (PEAK.with(Cell::get) - base).max(0) as usize)
}

#[test]
fn hashing_the_binary_for_run_json_holds_no_copy_of_it() {
    // run.json's binary_sha256 hashes the running executable: a release binary with debug
    // information is ~55 MB, which reading it whole added to every run's peak memory.
    let exe = std::env::current_exe().unwrap();
    let size = std::fs::metadata(&exe).unwrap().len() as usize;
    assert!(
        size > 4 << 20,
        "the test binary is {size} bytes: too small to tell hashing in blocks from reading it whole"
    );
    let (sha, peak) = peak_of(rflysat::report::provenance::binary_sha256);
    let sha = sha.expect("the test binary reads");
    assert_eq!(sha.len(), 64);
    assert!(
        peak < 1 << 20,
        "hashing a {size}-byte binary held {peak} bytes at its peak"
    );
}

/// A campaign of `n` short SIL cases (4 frames × 5 faults × n/20 seeds, 3 s each): what a
/// run keeps per case does not depend on how long a case flies.
fn short_campaign(n: usize) -> String {
    format!(
        "name: memory {n}
id: memory-{n}
description: short cases whose count is all that changes
defaults: {{mode: sil, catalog: rflysim-default, max_time_s: 3}}
frames: [rflysim-quadx-default, rflysim-classic-f450, feisi-fs-x200, feisi-fs-x450]
faults:
  motor2_weak: {{id: 123450, params: [1, 0.7], onset: {{at_s: 1}}}}
  accel_noise: {{id: 123544, params: [15], onset: {{at_s: 1}}}}
  gyro_noise: {{id: 123545, params: [5], onset: {{at_s: 1}}}}
  gusts: {{id: 123540, params: [8, 20], onset: {{at_s: 1}}}}
  wind: {{kind: wind_constant, with: {{wind_ned_mps: [3, 4, 0]}}, onset: {{at_s: 1}}}}
sequences:
  short: [arm, {{takeoff: {{alt_m: 2}}}}, {{wait: {{s: 2}}}}]
gates: {{no_fall: true}}
matrix:
  frames: [rflysim-quadx-default, rflysim-classic-f450, feisi-fs-x200, feisi-fs-x450]
  faults: [motor2_weak, accel_noise, gyro_noise, gusts, wind]
  sequences: [short]
  seeds: {{count: {}, start: 1}}
",
        n / 20
    )
}

/// Peak resident memory of a run, MB, by phase.
struct Peaks {
    /// run.json's `peak_rss_loaded_mb`: once the campaign is loaded, expanded and planned.
    loaded: f64,
    /// run.json's `peak_rss_mb`: when run.json is written (the flying and results.json
    /// included, the reports not).
    flown: f64,
    /// The whole process, reports included (the kernel's `ru_maxrss` of the child).
    whole: f64,
}

/// Flies `n` short cases on 2 jobs and returns the run's peaks.
fn run_peaks_mb(n: usize) -> Peaks {
    let dir = tempfile::tempdir().unwrap();
    let campaign = dir.path().join("c.yaml");
    std::fs::write(&campaign, short_campaign(n)).unwrap();
    let out = dir.path().join("out");
    let stderr = dir.path().join("stderr.txt");
    // Reaped by wait4 below (which `Child` does not know of).
    #[allow(clippy::zombie_processes)]
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_rflysat"))
        .args(["run", campaign.to_str().unwrap(), "--jobs", "2", "--quiet"])
        .args([
            "--no-ulog",
            "--plots",
            "none",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .unwrap();
    // wait4, not `Child::wait`: it gives this child's own resource usage (other tests of
    // this binary run children of their own at the same time).
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value for the kernel to fill in.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: the pid is our own child's, not yet waited for; both pointers are valid.
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as libc::pid_t, "wait4 on the run");
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    // Exit 1: a case fell (a gate outcome, not a failure of the run).
    assert!(
        matches!(code, Some(0 | 1)),
        "rflysat run of {n} cases: status {status}\n{}",
        std::fs::read_to_string(&stderr).unwrap_or_default()
    );
    let results = std::fs::read_to_string(out.join("results.json")).unwrap();
    assert_eq!(
        results
            .lines()
            .filter(|l| l.starts_with("{\"index\":"))
            .count(),
        n,
        "results.json holds every case"
    );
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let mb = |k: &str| {
        run[k]
            .as_f64()
            .unwrap_or_else(|| panic!("run.json's {k} (Linux /proc): {run}"))
    };
    Peaks {
        loaded: mb("peak_rss_loaded_mb"),
        flown: mb("peak_rss_mb"),
        // Linux reports ru_maxrss in KiB.
        whole: usage.ru_maxrss as f64 / 1024.0,
    }
}

#[test]
fn flying_keeps_no_record_per_case() {
    // What the flying adds to the loaded campaign's peak must not grow with the number of
    // cases: each record goes to results.json as it arrives and only a few bytes of it (its
    // Monte Carlo sample, its wall time) are kept. A record is ~2.6 KB in memory
    // (docs/performance.md); a run keeping even one record in five would add over 0.5 KB a
    // case. Before, every record was kept (and half of them twice, in the runner's reorder
    // buffer): the peak grew by 6.0 KB a case, 14.1 MB at 400 cases, 35.2 MB at 4,000.
    if !std::path::Path::new("/proc/self/status").exists() {
        eprintln!("skipped: no /proc (run.json records no peak RSS)");
        return;
    }
    let (s, l) = (run_peaks_mb(400), run_peaks_mb(4000));
    let (small_loaded, small, large_loaded, large) = (s.loaded, s.flown, l.loaded, l.flown);
    let added = |loaded: f64, peak: f64| peak - loaded;
    let per_case_kb = (added(large_loaded, large) - added(small_loaded, small)) * 1024.0 / 3600.0;
    eprintln!(
        "peak RSS loaded / flown: {small_loaded:.1} / {small:.1} MB at 400 cases, \
         {large_loaded:.1} / {large:.1} MB at 4,000: the flying adds {per_case_kb:.2} KB a case"
    );
    assert!(
        per_case_kb < 0.5,
        "the flying adds {per_case_kb:.2} KB a case to the loaded campaign's peak RSS \
         ({small_loaded:.1} -> {small:.1} MB at 400 cases, {large_loaded:.1} -> {large:.1} MB \
         at 4,000): it keeps something of every record"
    );
}

/// A results file of `n` cases in `dir` (4 frames, 5 fault lists, one case in ten failing),
/// as `rflysat run` writes it, and its digest.
fn results_file(dir: &std::path::Path, n: usize) -> rflysat::results::WrittenDigest {
    use rflysat::results::{FaultSummary, GateFailure, SafetyLevel, Verdict, sample};
    let meta = sample::meta("memory-reports", n);
    let frames = ["quadx", "f450", "fs-x200", "fs-x450"];
    rflysat::results::write_results_file(&dir.join("results.json"), |w| {
        let mut out = rflysat::results::ResultsWriter::begin(w, &meta)?;
        for i in 0..n {
            let fail = i % 10 == 3;
            let mut c = sample::case(
                i,
                &format!("MEM-{i:06}"),
                if fail { Verdict::Fail } else { Verdict::Pass },
                Some(sample::assessment(
                    fail,
                    (i % 97) as f64 / 97.0,
                    SafetyLevel::Slight,
                )),
            );
            c.frame = frames[i % 4].to_string();
            c.seed = (i / 20) as u64 + 1;
            c.faults = vec![FaultSummary {
                id: Some(123450 + (i % 5) as u32),
                hex: None,
                name: format!("fault {}", i % 5),
                key: Some(format!("f{}", i % 5)),
                effects: vec![],
                params: vec![1.0, 0.7],
                penalty_k: 0.6,
            }];
            if fail {
                c.gate_failures = vec![GateFailure {
                    gate: "no_fall".into(),
                    message: "fell".into(),
                }];
            }
            out.case(&c)?;
        }
        out.finish(&[], &[], None)
    })
    .unwrap()
}

/// Bytes live at the peak of writing every report of an `n`-case results file, its cases
/// read a pass at a time from the file.
fn reports_peak(n: usize) -> usize {
    let dir = tempfile::tempdir().unwrap();
    let digest = results_file(dir.path(), n);
    let results = std::sync::Arc::new(
        rflysat::results::stream::ResultsStream::open(&dir.path().join("results.json")).unwrap(),
    );
    assert!(
        results.streams(),
        "the writer's layout is read a pass at a time"
    );
    let (paths, peak) =
        peak_of(|| rflysat::report::write_all_digested(&results, &digest, dir.path()));
    assert_eq!(paths.unwrap().len(), 5);
    let junit = std::fs::read_to_string(dir.path().join("junit.xml")).unwrap();
    assert_eq!(
        junit.matches("<testcase ").count(),
        n,
        "junit.xml has every case"
    );
    peak
}

#[test]
fn the_reports_keep_no_record_per_case() {
    // The reporters read the cases a pass at a time and keep tallies, the worst cases shown
    // in full (100 of a large campaign) and the failing cases. A record is ~2.6 KB in memory
    // (docs/performance.md): holding every record, as the reporters did when they were
    // functions of the whole results, costs more than 2.6 KB a case (measured: the whole
    // results of 10,000 such cases held ~25 MB). What is still kept per case is written
    // per case: each case's id in the FMEA table's case lists and the report's searchable
    // table (~0.2 KB); the bound leaves room for that and fails at one record in four.
    let small = reports_peak(1_000);
    let large = reports_peak(10_000);
    let per_case = (large as f64 - small as f64) / 9_000.0;
    eprintln!(
        "reports' peak heap: {:.1} MB at 1,000 cases, {:.1} MB at 10,000: {per_case:.0} bytes a case",
        small as f64 / 1e6,
        large as f64 / 1e6
    );
    assert!(
        per_case < 650.0,
        "writing the reports holds {per_case:.0} bytes a case ({small} bytes at 1,000 cases, \
         {large} at 10,000): they keep something of every record"
    );
}

#[test]
fn a_whole_run_grows_by_less_than_the_goals_budget_per_case() {
    // Issue 18's goal is 100,000 cases under 150 MB of peak RSS: above the ~10 MB any run
    // holds (the binary, the allocator, a frame), that is 1.4 KB a case for everything that
    // grows with the campaign, the loaded cases, the flying and the reports together. The
    // whole run's peak (reports included) must grow by less than that from 1,000 to 4,000
    // cases (both above report.html's 500 cases shown in full). Before the reporters read the cases a pass at a time and the selection stopped
    // copying every case, the reports alone held ~2.5 KB a case and the loading ~1.9 KB.
    if !std::path::Path::new("/proc/self/status").exists() {
        eprintln!("skipped: no /proc (run.json records no peak RSS)");
        return;
    }
    let (s, l) = (run_peaks_mb(1000), run_peaks_mb(4000));
    let kb = |a: f64, b: f64| (b - a) * 1024.0 / 3000.0;
    let (loaded, whole) = (kb(s.loaded, l.loaded), kb(s.whole, l.whole));
    eprintln!(
        "peak RSS loaded / flown / whole run: {:.1} / {:.1} / {:.1} MB at 1,000 cases, \
         {:.1} / {:.1} / {:.1} MB at 4,000: {loaded:.2} KB a case loaded, {whole:.2} KB a case \
         for the whole run",
        s.loaded, s.flown, s.whole, l.loaded, l.flown, l.whole
    );
    assert!(
        whole < 1.4,
        "the whole run's peak grows by {whole:.2} KB a case ({:.1} MB at 1,000 cases, {:.1} MB \
         at 4,000; loaded {loaded:.2} KB a case): 100,000 cases would not fit in 150 MB",
        s.whole,
        l.whole
    );
}

/// Heap bytes of `n` short cases once loaded (live after the loading), and at the loading's
/// peak, both above what was live before.
fn loaded_heap(n: usize) -> (usize, usize) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.yaml");
    let text = short_campaign(n);
    std::fs::write(&path, &text).unwrap();
    let base = LIVE.with(Cell::get);
    let (campaign, peak) = peak_of(|| rflysat::campaign::parse_str(&text, &path).unwrap());
    let live = (LIVE.with(Cell::get) - base).max(0) as usize;
    assert_eq!(campaign.cases.len(), n);
    drop(campaign);
    (live, peak)
}

#[test]
fn the_loaded_campaign_shares_what_its_cases_share() {
    // A case holds its own id, hash, seed, rates and site, and pointers to what it shares
    // with the other cases of its frame, fault list and sequence: the frame, the fault list,
    // the steps, the traces and parameters, built once in the expansion. So the loaded
    // campaign grows by the case's own size (`size_of::<Case>()`) and its id's and hash's
    // text, under 400 bytes a case; before, each case owned its fault list and steps, which
    // for these cases are more again (measured below, the test's allocator): a case holding
    // a copy of them, or of anything else of that size, fails the bound.
    let (live_s, peak_s) = loaded_heap(1_000);
    let (live_l, peak_l) = loaded_heap(10_000);
    let per = |s: usize, l: usize| (l as f64 - s as f64) / 9_000.0;
    let (live, peak) = (per(live_s, live_l), per(peak_s, peak_l));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.yaml");
    let one = rflysat::campaign::parse_str(&short_campaign(20), &path).unwrap();
    let (_, owned) = peak_of(|| {
        one.cases
            .iter()
            .map(|c| ((*c.faults).clone(), (*c.sequence).clone()))
            .collect::<Vec<_>>()
    });
    let owned = owned as f64 / 20.0;
    let inline = std::mem::size_of::<rflysat::case::Case>();
    eprintln!(
        "loaded campaign: {live:.0} bytes a case live, {peak:.0} at the loading's peak; a Case \
         is {inline} bytes inline; a case's own copy of its fault list and steps would be \
         {owned:.0} bytes more"
    );
    assert!(
        live < 400.0,
        "the loaded campaign holds {live:.0} bytes a case ({live_s} bytes at 1,000 cases, \
         {live_l} at 10,000; a Case is {inline} bytes inline): its cases hold more than their \
         own id and hash"
    );
    assert!(
        owned > 400.0 - inline as f64,
        "a case's fault list and steps are {owned:.0} bytes: too small for the bound to see a \
         case that copies them"
    );
}
