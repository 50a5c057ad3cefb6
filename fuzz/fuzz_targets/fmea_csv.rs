//! FMEA CSV reader (RFC 4180 with line:col positions).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = rflysat::results::fmea::parse_csv(&text);
});
