//! End to end through the binary: a small campaign flown whole, and as 3 shards merged, gives
//! byte-identical results.json and the same gate exit code.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

/// Six 3-second hovers on the default quadrotor; at 1.5 s motor 1 drops to the case's
/// efficiency (0 = a motor stop, expected to break the no-fall gate).
const CAMPAIGN: &str = "\
name: Scale-out end-to-end
id: scaleout-e2e
defaults: {mode: sil, catalog: rflysim-default, seed: 7, max_time_s: 6}
frames: [rflysim-quadx-default]
faults:
  eff_100: {id: 123450, params: [1.0], onset: {at_s: 1.5}}
  eff_95: {id: 123450, params: [0.95], onset: {at_s: 1.5}}
  eff_90: {id: 123450, params: [0.9], onset: {at_s: 1.5}}
  eff_85: {id: 123450, params: [0.85], onset: {at_s: 1.5}}
  eff_80: {id: 123450, params: [0.8], onset: {at_s: 1.5}}
  eff_0: {id: 123450, params: [0.0], onset: {at_s: 1.5}}
sequences:
  hover:
    - arm
    - takeoff: {alt_m: 1}
    - wait: {s: 3}
matrix:
  frames: [rflysim-quadx-default]
  faults: [eff_100, eff_95, eff_90, eff_85, eff_80, eff_0]
  sequences: [hover]
gates:
  no_fall: true
";

fn rflysat(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn show(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn three_shards_merged_equal_the_whole_run_byte_for_byte_with_the_same_gate() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("campaign.yaml"), CAMPAIGN).unwrap();

    let whole = rflysat(
        dir,
        &[
            "run",
            "campaign.yaml",
            "--out",
            "whole",
            "--jobs",
            "2",
            "--quiet",
        ],
    );
    let whole_code = whole.status.code();
    assert!(
        matches!(whole_code, Some(0 | 1)),
        "whole run: {}",
        show(&whole)
    );

    let mut in_shards = 0;
    for k in 1..=3 {
        let spec = format!("{k}/3");
        let out = format!("shard-{k}");
        let o = rflysat(
            dir,
            &[
                "run",
                "campaign.yaml",
                "--shard",
                &spec,
                "--out",
                &out,
                "--quiet",
            ],
        );
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "shard {spec}: {}",
            show(&o)
        );
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(&out).join("results.json")).unwrap())
                .unwrap();
        assert_eq!(r["campaign"]["shard"], spec.as_str());
        in_shards += r["cases"].as_array().unwrap().len();
    }
    assert_eq!(in_shards, 6, "every case flown in exactly one shard");

    let merged = rflysat(
        dir,
        &["merge", "shard-1", "shard-2", "shard-3", "--out", "merged"],
    );
    assert_eq!(
        merged.status.code(),
        whole_code,
        "same gate: {}",
        show(&merged)
    );
    let a = std::fs::read(dir.join("whole/results.json")).unwrap();
    let b = std::fs::read(dir.join("merged/results.json")).unwrap();
    assert!(a == b, "merged results differ from the whole run's");
    let v: serde_json::Value = serde_json::from_slice(&a).unwrap();
    assert_eq!(v["cases"].as_array().unwrap().len(), 6);
}
