//! TrueData folders: the input is split at 0xFF bytes into the velocity, position, angle,
//! time-stamp and GPS CSV texts (the last two only when present), parsed in memory as
//! `read_truedata` parses the files it reads.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rflysat::logs::truedata::{TruthTexts, parse_truedata};
use std::path::PathBuf;

fuzz_target!(|data: &[u8]| {
    let mut parts = data
        .split(|&b| b == 0xFF)
        .map(|p| String::from_utf8_lossy(p).into_owned());
    let texts = TruthTexts {
        vel: parts.next().unwrap_or_default(),
        pos: parts.next().unwrap_or_default(),
        ang: parts.next().unwrap_or_default(),
        stamps: parts.next(),
        gps: parts.next(),
    };
    if let Ok(log) = parse_truedata(PathBuf::from("fuzz/TrueData"), &texts) {
        for r in 0..log.rows() {
            let _ = log.alt_above_start_m(r);
        }
        let _ = log.has_stamps();
    }
});
