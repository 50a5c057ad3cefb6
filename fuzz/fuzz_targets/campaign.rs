//! Campaign YAML: parse, resolve and validate (every diagnostic path), never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = rflysat::campaign::parse_str(&text, Path::new("fuzz.yaml"));
});
