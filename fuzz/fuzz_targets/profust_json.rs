//! profust JSON input (one line of `rflysat assess profust`): parse, assess, serialise.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rflysat::assess::profust::{self, ProfustInput};

fuzz_target!(|data: &[u8]| {
    let Ok(input) = serde_json::from_slice::<ProfustInput>(data) else {
        return;
    };
    if let Ok(out) = profust::assess(&input) {
        let _ = serde_json::to_string(&out);
    }
});
