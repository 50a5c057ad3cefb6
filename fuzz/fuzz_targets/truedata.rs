//! TrueData folders: the input is split at 0xFF bytes into the velocity, position, angle,
//! time-stamp and GPS CSVs (the last two only when present).
#![no_main]
use libfuzzer_sys::fuzz_target;

const FILES: [&str; 5] = [
    "truedata_vel.csv",
    "truedata_pos.csv",
    "truedata_ang.csv",
    "true_timestmp.csv",
    "truedata_gps.csv",
];

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("rflysat-fuzz-td-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    for (name, part) in FILES.iter().zip(data.split(|&b| b == 0xFF)) {
        if std::fs::write(dir.join(name), part).is_err() {
            return;
        }
    }
    if let Ok(log) = rflysat::logs::truedata::read_truedata(&dir) {
        for r in 0..log.rows() {
            let _ = log.alt_above_start_m(r);
        }
        let _ = log.has_stamps();
    }
});
