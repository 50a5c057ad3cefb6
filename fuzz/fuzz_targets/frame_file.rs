//! Frame YAML files: parse, then the physical validation a campaign applies.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(f) = rflysat::frame::parse_frame_str(&text, Path::new("fuzz-frame.yaml")) {
        let _ = rflysat::frame::validate_frame(&f);
        let _ = f.rotor_list();
    }
});
