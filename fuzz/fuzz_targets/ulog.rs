//! ULog reading: the bytes through rflysat's own reader in memory (every message, field
//! look-ups on each subscription), then through `read_ulog` over a file (the reader takes a
//! path): any bytes are an error or a flight whose accessors work.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rflysat::logs::ulog_read::{Message, UlogReader};
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    if let Ok(mut reader) = UlogReader::new(data) {
        let mut formats = Vec::new();
        loop {
            match reader.next_message() {
                Ok(Some(Message::Subscribe { subscription, .. })) => {
                    formats.push(subscription.format)
                }
                Ok(Some(_)) => {}
                Ok(None) | Err(_) => break,
            }
        }
        for f in formats {
            for path in ["timestamp", "x", "q[0]", "xyz[2]", "a.b", "a[1].b[0]", "output[15]"] {
                let _ = reader.field(f, path);
            }
            let _ = reader.format_name(f);
        }
    }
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
