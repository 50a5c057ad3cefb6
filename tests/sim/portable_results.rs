//! Results do not depend on the host CPU (issue 17 item 4): the same campaign flown twice through
//! the binary, once as this machine is and once with glibc told to ignore the CPU's AVX, AVX2
//! and FMA (`GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX`), must write the same
//! results.json bytes. glibc picks its builds of sin, cos, atan2, pow, exp … by CPU feature when
//! a program loads (ifunc), and the builds differ in the last bit on some arguments; with the
//! tunable this machine runs the builds an x86-64 CPU without FMA would. Any libm call left on
//! a result's path shows here as a byte difference.
//!
//! The control (`the_tunable_changes_what_glibc_computes_here`) shows the tunable bites on this
//! machine: the C library's own functions, called from this test binary, give other bits under
//! it.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");
/// glibc ≥ 2.33 spells the features `AVX2`, `FMA`, `AVX`; older ones `AVX2_Usable` …; each
/// ignores the names it does not know, so both spellings go in.
const NO_FMA: &str = "glibc.cpu.hwcaps=-AVX2_Usable,-FMA_Usable,-AVX_Usable,-AVX2,-FMA,-AVX";

/// The moving-mission cases of the twin matrix that exercise most of the model: a motor at half
/// efficiency, wind, a strong gust, gyroscope and accelerometer faults, GPS noise, no fault.
const MISSION_FILTER: &str = "id(*-m1_050-mission-s1) | id(*-wind_08-mission-s1) \
    | id(*-gust_12-mission-s1) | id(*-gyr_n100-mission-s1) | id(*-acc_bx10-mission-s1) \
    | id(*-gps_g50-mission-s1) | id(*-baro_2m-mission-s1) | id(*-nofault-mission-s1)";

/// Flies `campaign` (with an optional filter) into `out`, with or without the tunable, and
/// returns results.json's bytes.
fn results(campaign: &str, filter: Option<&str>, out: &Path, no_fma: bool) -> Vec<u8> {
    let mut cmd = Command::new(BIN);
    cmd.args([
        "run",
        campaign,
        "--quiet",
        "--no-ulog",
        "--jobs",
        "2",
        "--out",
    ])
    .arg(out);
    if let Some(f) = filter {
        cmd.args(["--filter", f]);
    }
    if no_fma {
        cmd.env("GLIBC_TUNABLES", NO_FMA);
    } else {
        cmd.env_remove("GLIBC_TUNABLES");
    }
    let o = cmd.output().expect("rflysat runs");
    // Exit 1 is a gate the campaign's faults break, as they should (paper-rt).
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{campaign}: exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(out.join("results.json")).expect("results.json written")
}

/// Where two results.json first differ, with a little context, for the failure message.
fn first_difference(a: &[u8], b: &[u8]) -> String {
    let i = a
        .iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len()));
    let from = i.saturating_sub(80);
    let show = |s: &[u8]| String::from_utf8_lossy(&s[from..(i + 40).min(s.len())]).into_owned();
    format!(
        "first difference at byte {i} of {} / {}:\n  as is : …{}\n  no FMA: …{}",
        a.len(),
        b.len(),
        show(a),
        show(b)
    )
}

fn assert_same_bytes(campaign: &str, filter: Option<&str>) {
    let tmp = tempfile::tempdir().unwrap();
    let native = results(campaign, filter, &tmp.path().join("native"), false);
    let generic = results(campaign, filter, &tmp.path().join("generic"), true);
    assert!(
        native == generic,
        "{campaign}: results.json depends on the CPU's FMA/AVX ({}); a transcendental call \
         goes to the C library instead of rflysat::basics::math",
        first_difference(&native, &generic)
    );
}

#[test]
fn the_paper_campaign_gives_the_same_bytes_without_fma() {
    assert_same_bytes("campaigns/paper-rt.yaml", None);
}

#[test]
fn moving_missions_with_faults_give_the_same_bytes_without_fma() {
    assert_same_bytes("campaigns/twin-matrix.yaml", Some(MISSION_FILTER));
}

/// The bits of the C library's sin, cos, tan, atan2, asin, exp, ln and pow on 20,000 arguments
/// each, hashed (FNV-1a), printed for the control below. Not a check of its own.
#[test]
#[ignore = "helper: run as a child process by the_tunable_changes_what_glibc_computes_here"]
#[allow(clippy::disallowed_methods)] // the C library's functions are what this measures
fn glibc_math_fingerprint() {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..20_000 {
        let (x, y, u) = (8.0 * next() - 4.0, 8.0 * next() - 4.0, 2.0 * next() - 1.0);
        let x = std::hint::black_box(x);
        mix(x.sin());
        mix(x.cos());
        mix(x.tan());
        mix(y.atan2(x));
        mix(u.asin());
        mix(x.exp());
        mix((x.abs() + 0.01).ln());
        mix((x.abs() + 0.01).powf(y));
    }
    println!("glibc-math-fingerprint {h:016x}");
}

fn fingerprint(no_fma: bool) -> Option<String> {
    let me = std::env::current_exe().ok()?;
    let mut cmd = Command::new(me);
    cmd.args([
        "portable_results::glibc_math_fingerprint",
        "--exact",
        "--ignored",
        "--nocapture",
        "--test-threads",
        "1",
    ]);
    if no_fma {
        cmd.env("GLIBC_TUNABLES", NO_FMA);
    } else {
        cmd.env_remove("GLIBC_TUNABLES");
    }
    let o = cmd.output().ok()?;
    // libtest prints its own "test … " before the helper's line on the same line.
    let out = String::from_utf8_lossy(&o.stdout);
    let (_, rest) = out.split_once("glibc-math-fingerprint ")?;
    rest.split_whitespace().next().map(str::to_owned)
}

/// The control: on a CPU with FMA the tunable must make the C library compute other bits, or the
/// two byte comparisons above compare a build with itself. A CPU without FMA runs glibc's
/// generic builds either way: a notice, and nothing to check.
#[test]
fn the_tunable_changes_what_glibc_computes_here() {
    #[cfg(target_arch = "x86_64")]
    let fma = std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let fma = false;
    if !fma {
        eprintln!(
            "notice: this CPU has no FMA, so glibc runs its generic builds either way and the \
             results.json comparisons cannot show a CPU dependence here"
        );
        return;
    }
    let (Some(native), Some(generic)) = (fingerprint(false), fingerprint(true)) else {
        panic!("the fingerprint helper printed nothing");
    };
    eprintln!("glibc's sin/cos/atan2/pow/… bits: {native} as is, {generic} without FMA/AVX");
    assert_ne!(
        native, generic,
        "GLIBC_TUNABLES={NO_FMA} leaves glibc's results unchanged on an FMA CPU (a glibc without \
         the tunable or without ifunc math?): the results.json comparisons are not live"
    );
}
