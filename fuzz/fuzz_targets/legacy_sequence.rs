//! Legacy control sequences (`arm;takeoff 5;inject 123450 1 0.7;…`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = rflysat::campaign::legacy::parse(&text);
});
