//! ULog reader over a file (the reader takes a path): any bytes are an error or a flight
//! whose accessors work.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir();
    let path = dir.join(format!("rflysat-fuzz-{}.ulg", std::process::id()));
    let Ok(mut f) = std::fs::File::create(&path) else {
        return;
    };
    if f.write_all(data).is_err() {
        return;
    }
    drop(f);
    if let Ok(flight) = rflysat::logs::ulog::read_ulog(&path) {
        let _ = flight.summary();
        let _ = flight.require_complete();
        let _ = flight.span_s();
        let _ = flight.fault_marker_t_s();
        let _ = flight.first_arm_t_s();
    }
});
