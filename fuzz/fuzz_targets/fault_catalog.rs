//! Fault catalog YAML files.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = rflysat::fault::Catalog::parse_str(&text, Path::new("fuzz-catalog.yaml"));
});
