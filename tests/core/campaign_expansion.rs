//! Campaign expansion as a specification: fault ID spellings, the shipped campaigns, the
//! legacy grammar, the matrix, and content hashes.

use rflysat::campaign::{self, Campaign};
use rflysat::case::{Step, Trigger};
use rflysat::fault::{FaultId, FaultKind, NoiseModel};
use std::path::Path;

fn parse(text: &str) -> Campaign {
    campaign::parse_str(text, Path::new("test.yaml")).unwrap_or_else(|e| {
        panic!(
            "{}",
            e.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        )
    })
}

fn errors(text: &str) -> Vec<String> {
    match campaign::parse_str(text, Path::new("test.yaml")) {
        Ok(_) => panic!("campaign unexpectedly valid"),
        Err(e) => e.iter().map(|d| d.to_string()).collect(),
    }
}

fn shipped(name: &str) -> Campaign {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("campaigns")
        .join(name);
    campaign::load(&p).unwrap_or_else(|e| {
        panic!(
            "{}",
            e.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        )
    })
}

const ONE_CASE: &str = "
name: t
id: t
sequences:
  s: [arm, {inject: {fault: f}}, {wait: {s: 5}}]
cases:
  - {id: C1, frame: feisi-fs-x200, faults: [f], sequence: s}
faults:
";

#[test]
fn unquoted_hex_quoted_hex_prefixed_hex_and_decimal_ids_are_the_same_fault() {
    for spelling in ["1E298", "'1E298'", "\"1e298\"", "0x1E298", "123544"] {
        let c = parse(&format!("{ONE_CASE}  f: {{id: {spelling}, params: [5]}}\n"));
        let f = &c.cases[0].faults[0];
        assert_eq!(f.id, Some(FaultId(123544)), "spelling {spelling}");
        assert_eq!(
            f.effects,
            vec![FaultKind::AccelNoise {
                noise: NoiseModel::Gain { gain: 5.0 }
            }]
        );
    }
}

#[test]
fn a_fault_given_by_kind_takes_named_parameters_and_a_timed_onset() {
    let c = parse(
        "name: t\nid: t\nfaults:\n  w: {kind: wind_constant, with: {wind_ned_mps: [3, 4, 5]}, onset: {at_s: 2}, duration_s: 3}\n\
         sequences:\n  s: [arm, {wait: {s: 5}}]\ncases:\n  - {id: C1, frame: feisi-fs-x200, faults: [w], sequence: s}\n",
    );
    let f = &c.cases[0].faults[0];
    assert_eq!(
        f.effects,
        vec![FaultKind::WindConstant {
            wind_ned_mps: [3.0, 4.0, 5.0]
        }]
    );
    assert_eq!(f.onset, Trigger::AtTime { t_s: 2.0 });
    assert_eq!(f.clear, Trigger::AfterDuration { duration_s: 3.0 });
    let e = errors(
        "name: t\nid: t\nfaults:\n  w: {kind: wind_constant, with: {wind_ned: [3, 4, 5]}, onset: {at_s: 2}}\n\
         sequences:\n  s: [arm, {wait: {s: 5}}]\ncases:\n  - {id: C1, frame: feisi-fs-x200, faults: [w], sequence: s}\n",
    );
    assert!(e[0].starts_with("test.yaml:4:"), "{e:?}");
    assert!(e[0].contains("wind_ned_mps"), "{e:?}");
}

#[test]
fn the_paper_campaign_expands_to_rt001_to_rt004_with_table_vii_timing() {
    let c = shipped("paper-rt.yaml");
    let ids: Vec<&str> = c.cases.iter().map(|k| k.id.as_str()).collect();
    assert_eq!(ids, ["RT001", "RT002", "RT003", "RT004"]);
    // RT003 is written by kind (Gaussian gyro noise on all three axes; the paper names no axis),
    // the others by their catalog IDs.
    let expected_ids = [Some(123544), Some(123543), None, Some(123450)];
    let inject_end = [(8.0, 30.0), (17.0, 25.0), (16.0, 28.0), (17.0, 21.0)];
    for (k, (id, (t_inj, t_end))) in c.cases.iter().zip(expected_ids.iter().zip(inject_end)) {
        assert_eq!(k.frame.name, "feisi-fs-x200");
        assert_eq!(k.faults.len(), 1);
        assert_eq!(k.faults[0].id, id.map(FaultId));
        assert_eq!(k.sequence.first(), Some(&Step::Arm));
        let mut t = 0.0;
        let mut injected_at = None;
        for s in &k.sequence {
            match s {
                Step::Wait { s } => t += s,
                Step::Takeoff { alt_m } => {
                    assert_eq!(*alt_m, 1.0);
                    assert_eq!(t, 1.0, "{}: take-off time", k.id);
                }
                Step::Inject { fault: 0 } => injected_at = Some(t),
                _ => {}
            }
        }
        assert_eq!(injected_at, Some(t_inj), "{}: inject time", k.id);
        assert_eq!(t, t_end, "{}: end time", k.id);
    }
    assert_eq!(
        c.cases[0].faults[0].effects,
        vec![FaultKind::AccelNoise {
            noise: NoiseModel::Gaussian {
                mean: [0.0; 3],
                variance: [50.0, 0.0, 0.0]
            }
        }]
    );
    assert_eq!(
        c.cases[1].faults[0].effects,
        vec![FaultKind::AccelBias {
            bias_mps2: [40.0, 0.0, 0.0]
        }]
    );
    assert_eq!(
        c.cases[3].faults[0].effects,
        vec![FaultKind::MotorEfficiency {
            efficiency: vec![0.0]
        }]
    );
    assert_eq!(c.cases[3].faults[0].penalty_k, 0.9);
    assert_eq!(c.cases[0].faults[0].penalty_k, 0.6);
    let per_km2: Vec<f64> = c
        .densities
        .iter()
        .map(|d| (d.people_per_m2 * 1e6).round())
        .collect();
    assert_eq!(per_km2, [2753.0, 11299.0, 15286.0, 918.0, 4385.0]);
    assert_eq!(c.mitigations, [0.8, 0.6, 0.4]);
    assert_eq!(
        (
            c.elos.exposed_area_m2,
            c.elos.penetration,
            c.elos.target_fatality_rate_per_h
        ),
        (0.64, 0.05, 1e-7)
    );
}

#[test]
fn the_dataset_campaign_expands_to_the_29_cases_with_their_legacy_sequences() {
    let c = shipped("rflysimsafe-dataset.yaml");
    assert_eq!(c.cases.len(), 29);
    for (i, k) in c.cases.iter().enumerate() {
        assert_eq!(k.id, format!("ST{:03}", i + 1));
        assert_eq!(k.frame.name, "rflysim-classic-f450");
        assert_eq!(k.frame.mass_kg, 1.515);
        assert!(
            k.legacy_sequence
                .as_deref()
                .is_some_and(|s| s.starts_with("2,1;1,1,5;2,3,0,0,-15;1,1,15;"))
        );
    }
    let st001 = &c.cases[0];
    assert_eq!(
        st001.legacy_sequence.as_deref().map(String::as_str),
        Some("2,1;1,1,5;2,3,0,0,-15;1,1,15;2,6,123450,1,0.8;1,1,10")
    );
    assert_eq!(
        st001.sequence,
        vec![
            Step::Arm,
            Step::Wait { s: 5.0 },
            Step::Goto {
                ned_m: [0.0, 0.0, -15.0]
            },
            Step::Wait { s: 15.0 },
            Step::Inject { fault: 0 },
            Step::Wait { s: 10.0 },
        ]
    );
    assert_eq!(
        st001.faults[0].effects,
        vec![FaultKind::MotorEfficiency {
            efficiency: vec![1.0, 0.8]
        }]
    );
    // ST011: the repeated GPS ID carries (20, 3, 10): noise only, fix and satellites nominal.
    assert_eq!(c.cases[10].faults.len(), 1);
    assert_eq!(c.cases[10].faults[0].raw_params, vec![20.0, 3.0, 10.0]);
    assert_eq!(
        c.cases[10].faults[0].effects,
        vec![FaultKind::GpsNoise { gain: 20.0 }]
    );
    // ST015: "search star" (0, 3, 0): no satellites.
    assert_eq!(
        c.cases[14].faults[0].effects,
        vec![
            FaultKind::GpsNoise { gain: 0.0 },
            FaultKind::GpsDegraded {
                fix_type: 3,
                satellites: 0
            }
        ]
    );
    assert_eq!(
        c.cases[14].faults[0].fmea.failure_mode,
        "Satellite search failed"
    );
    // ST016: load drop 1.5 clamps to 0.95; ST019: constant wind from a repeated ID.
    assert_eq!(
        c.cases[15].faults[0].effects,
        vec![FaultKind::LoadDrop { fraction: 0.95 }]
    );
    assert_eq!(
        c.cases[18].faults[0].effects,
        vec![FaultKind::WindConstant {
            wind_ned_mps: [3.0, 4.0, 5.0]
        }]
    );
}

const MATRIX: &str = "
name: m
id: m
hazards: [{id: H1, text: falls}]
faults:
  noise: {id: 123544, params: [5]}
  bias: {id: 1E297, params: [40]}
sequences:
  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 3}}, {inject: {fault: noise}}, {inject: {fault: bias}}, {wait: {s: 3}}]
  quiet: [arm, {wait: {s: 3}}]
matrix:
  frames: [feisi-fs-x200, rflysim-quadx-default]
  faults: [[noise, bias], []]
  sequences: [s, quiet]
  seeds: {count: 2, start: 7}
  traces: [H1]
";

#[test]
fn a_matrix_expands_to_frames_times_faults_times_sequences_times_seeds_with_stable_ids() {
    // `quiet` with [noise, bias] is invalid (never injected) — so only use valid pairs here.
    let text = MATRIX.replace(
        "  faults: [[noise, bias], []]\n  sequences: [s, quiet]",
        "  faults: [[noise, bias]]\n  sequences: [s]",
    );
    let c = parse(&text);
    let ids: Vec<&str> = c.cases.iter().map(|k| k.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "feisi-fs-x200-noise+bias-s-s7",
            "feisi-fs-x200-noise+bias-s-s8",
            "rflysim-quadx-default-noise+bias-s-s7",
            "rflysim-quadx-default-noise+bias-s-s8",
        ]
    );
    assert!(c.cases.iter().all(|k| k.traces == ["H1"]));
    assert_eq!(c.cases[0].sequence[3], Step::Inject { fault: 0 });
    assert_eq!(c.cases[0].sequence[4], Step::Inject { fault: 1 });
    let e = errors(MATRIX);
    assert!(e.iter().any(|m| m.contains("never injects it")), "{e:?}");
}

#[test]
fn a_no_fault_baseline_is_an_empty_fault_set() {
    let text = MATRIX.replace(
        "  faults: [[noise, bias], []]\n  sequences: [s, quiet]",
        "  faults: [[]]\n  sequences: [quiet]",
    );
    let c = parse(&text);
    assert_eq!(c.cases.len(), 4);
    assert_eq!(c.cases[0].id, "feisi-fs-x200-nofault-quiet-s7");
    assert!(c.cases[0].faults.is_empty());
}

#[test]
fn content_hashes_are_stable_ignore_ids_key_order_and_comments_and_follow_content() {
    let a = parse(&format!("{ONE_CASE}  f: {{id: 1E298, params: [5]}}\n"));
    let b = parse(
        "# a comment\nid: t\nname: t\nfaults:\n  f: {params: [5], id: 123544}   # same fault\n\
         cases:\n  - {sequence: s, faults: [f], frame: feisi-fs-x200, id: OTHER}\nsequences:\n  s: [arm, {inject: {fault: f}}, {wait: {s: 5}}]\n",
    );
    assert_eq!(a.cases[0].hash, b.cases[0].hash);
    assert_eq!(a.cases[0].hash.len(), 16);
    assert!(a.cases[0].hash.chars().all(|c| c.is_ascii_hexdigit()));
    let again = parse(&format!("{ONE_CASE}  f: {{id: 1E298, params: [5]}}\n"));
    assert_eq!(a.cases[0].hash, again.cases[0].hash);
    let other_param = parse(&format!("{ONE_CASE}  f: {{id: 1E298, params: [6]}}\n"));
    assert_ne!(a.cases[0].hash, other_param.cases[0].hash);
    let other_seed = parse(
        &format!("{ONE_CASE}  f: {{id: 1E298, params: [5]}}\n")
            .replace("sequence: s}", "sequence: s, seed: 2}"),
    );
    assert_ne!(a.cases[0].hash, other_seed.cases[0].hash);
    let other_frame = parse(
        &format!("{ONE_CASE}  f: {{id: 1E298, params: [5]}}\n")
            .replace("feisi-fs-x200", "feisi-fs-x450"),
    );
    assert_ne!(a.cases[0].hash, other_frame.cases[0].hash);
}

#[test]
fn a_legacy_sequence_error_points_at_the_column_inside_the_string() {
    let e = errors(
        "name: t\nid: t\nsequences:\n  s: \"2,1;1,1,5;2,7\"\ncases:\n  - {id: C1, frame: feisi-fs-x200, sequence: s}\n",
    );
    // `  s: "` is 6 characters; `2,7` starts at character 11 of the string, its `7` at 13.
    assert!(
        e[0].starts_with("test.yaml:4:19: bad legacy sequence: unknown function `7`"),
        "{e:?}"
    );
}

#[test]
fn legacy_inject_with_a_repeated_id_is_one_fault_with_three_floats() {
    let c = parse(
        "name: t\nid: t\nsequences:\n  s: 2,1;2,6,123548,123548,20,3,10;1,1,1\ncases:\n  - {id: C1, frame: feisi-fs-x200, sequence: s}\n",
    );
    let k = &c.cases[0];
    assert_eq!(k.faults.len(), 1);
    assert_eq!(k.faults[0].id, Some(FaultId(123548)));
    assert_eq!(k.faults[0].raw_params, [20.0, 3.0, 10.0]);
    assert_eq!(
        k.sequence,
        vec![Step::Arm, Step::Inject { fault: 0 }, Step::Wait { s: 1.0 }]
    );
}

#[test]
fn the_catalog_named_by_the_campaign_decides_what_an_id_means() {
    let text = "name: t\nid: t\ndefaults: {catalog: rflysim-2022-code}\nsequences:\n  s: 2,1;2,6,123543,2;1,1,1\ncases:\n  - {id: C1, frame: feisi-fs-x200, sequence: s}\n";
    let c = parse(text);
    assert_eq!(c.catalog, "rflysim-2022-code");
    assert_eq!(
        c.cases[0].faults[0].effects,
        vec![FaultKind::AirspeedNoise { gain: 2.0 }]
    );
    let e = errors(&text.replace("rflysim-2022-code", "no-such-catalog"));
    assert!(
        e[0].starts_with("test.yaml:3:21: no catalog `no-such-catalog`"),
        "{e:?}"
    );
}

#[test]
fn unknown_traces_rigs_and_hil_without_rigs_are_errors() {
    let base = "name: t\nid: t\nsequences:\n  s: [arm, {wait: {s: 1}}]\ncases:\n";
    let e = errors(&format!(
        "{base}  - {{id: C1, frame: feisi-fs-x200, sequence: s, traces: [REQ-9]}}\n"
    ));
    assert!(e[0].contains("unknown requirement/hazard `REQ-9`"), "{e:?}");
    let e = errors(&format!(
        "{base}  - {{id: C1, frame: feisi-fs-x200, sequence: s, mode: hil}}\n"
    ));
    assert!(
        e[0].contains("mode hil but the campaign defines no `rigs`"),
        "{e:?}"
    );
    let e = errors(&format!(
        "{base}  - {{id: C1, frame: feisi-fs-x200, sequence: s, mode: hil, rig: bench}}\nrigs:\n  - {{name: bench1, transport: tcp, address: 'localhost:5760'}}\n  - {{name: usb, transport: serial}}\n"
    ));
    assert!(
        e.iter()
            .any(|m| m.contains("unknown rig `bench` (did you mean `bench1`?)")),
        "{e:?}"
    );
    assert!(
        e.iter()
            .any(|m| m.contains("transport serial needs `path`")),
        "{e:?}"
    );
}

#[test]
fn a_px4_rig_sending_sensors_faster_than_the_rate_loop_is_refused_at_its_line() {
    let campaign = |rate_loop_hz: f64, autopilot: &str, sensor: &str| {
        format!(
            "name: t\nid: t\ndefaults: {{rates: {{rate_loop_hz: {rate_loop_hz}}}}}\nsequences:\n  s: [arm, {{wait: {{s: 1}}}}]\ncases:\n  - {{id: C1, frame: feisi-fs-x200, sequence: s, mode: hil}}\nrigs:\n  - {{name: px4, autopilot: {autopilot}, transport: tcp, address: 'localhost:4560'{sensor}}}\n"
        )
    };
    // 250 Hz of HIL_SENSOR against a 66.7 Hz IMU: three frames in four without a gyro sample.
    let e = errors(&campaign(66.7, "px4", ", sensor_rate_hz: 250"));
    assert!(
        e.iter().any(|m| m.contains(":9:")
            && m.contains("rig `px4`: sensor_rate_hz 250 Hz is faster than the rate loop")
            && m.contains("expected at most 66.7 Hz")),
        "{e:?}"
    );
    // At the rate loop's rate, slower, or left to the default: accepted.
    parse(&campaign(66.7, "px4", ", sensor_rate_hz: 66.7"));
    parse(&campaign(500.0, "px4", ", sensor_rate_hz: 250"));
    parse(&campaign(66.7, "px4", ""));
    // Rounded to whole physics steps first: 67 Hz and 66.7 Hz are both 15 ms at 1 kHz.
    parse(&campaign(66.7, "px4", ", sensor_rate_hz: 67"));
    // The built-in autopilot on a rig takes every frame.
    parse(&campaign(66.7, "builtin", ", sensor_rate_hz: 250"));
}

#[test]
fn a_sequence_longer_than_max_time_is_an_error() {
    let e = errors(
        "name: t\nid: t\ndefaults: {max_time_s: 10}\nsequences:\n  s: [arm, {wait: {s: 11}}]\ncases:\n  - {id: C1, frame: feisi-fs-x200, sequence: s}\n",
    );
    assert!(
        e[0].contains("waits 11 s in total, longer than max_time_s 10"),
        "{e:?}"
    );
}

#[test]
fn the_dataset_campaign_sequences_are_exactly_those_of_the_data_set_readme() {
    let readme =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/rflysimsafe/HITL/readme.txt");
    let Ok(text) = std::fs::read_to_string(&readme) else {
        println!("skipping: {} not found", readme.display());
        return;
    };
    let from_readme: Vec<&str> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("ControlSequence: "))
        .map(str::trim)
        .collect();
    let c = shipped("rflysimsafe-dataset.yaml");
    let ours: Vec<&str> = c
        .cases
        .iter()
        .filter_map(|k| k.legacy_sequence.as_deref().map(String::as_str))
        .collect();
    assert_eq!(ours.len(), 29);
    assert_eq!(from_readme, ours);
}

/// A campaign of `cases` listed cases with `seeds` seeds each, plus `extra` YAML.
fn seeded_cases(cases: usize, seeds: u64, extra: &str) -> String {
    let mut y = String::from(
        "name: t\nid: t\nsequences:\n  s: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}]\ncases:\n",
    );
    for i in 0..cases {
        y.push_str(&format!(
            "  - {{id: C{i}, frame: feisi-fs-x200, sequence: s, seeds: {{count: {seeds}}}}}\n"
        ));
    }
    y.push_str(extra);
    y
}

#[test]
fn the_case_limit_counts_monte_carlo_seeds_the_matrix_and_searches_together_before_building() {
    assert_eq!(campaign::MAX_CASES, 100_000);
    // 11 cases × 10,000 seeds: each case is within the limit, the campaign is not.
    let started = std::time::Instant::now();
    let e = errors(&seeded_cases(11, 10_000, ""));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].starts_with("test.yaml:6:5: ")
            && e[0].contains("expands to 110000 cases (110000 from `cases` with their seeds, 0 from `matrix`, up to 0 search flights): at most 100000 are allowed"),
        "{e:?}"
    );
    // A seed count of 10^18 is counted, not expanded (refused without allocating for it).
    let e = errors(&seeded_cases(1, 1_000_000_000_000_000_000, ""));
    assert!(
        e[0].contains("expands to 1000000000000000000 cases"),
        "{e:?}"
    );
    eprintln!(
        "two oversized campaigns refused in {:.3} s",
        started.elapsed().as_secs_f64()
    );
    // Parts add up: 60,000 seeded cases + a 50,000-case matrix.
    let matrix = "matrix:\n  frames: [feisi-fs-x200]\n  faults: [[]]\n  sequences: [s]\n  seeds: {count: 50000}\n";
    let e = errors(&seeded_cases(6, 10_000, matrix));
    assert!(
        e[0].contains(
            "expands to 110000 cases (60000 from `cases` with their seeds, 50000 from `matrix`"
        ),
        "{e:?}"
    );
    // Search flights count with their `max_flights` per frame: 2 frames × 60,000.
    let search = "faults:\n  w: {id: 123450, params: [1, 0.7], onset: {at_s: 1}}\nsearch:\n  - {name: m, frames: [feisi-fs-x200, rflysim-quadx-default], fault: w, sequence: s, parameter: gain, range: [0, 1], criterion: no_fall, tolerance: 0.01, max_flights: 60000}\n";
    let e = errors(&seeded_cases(1, 1, search));
    assert!(
        e[0].contains("expands to 120001 cases (1 from `cases` with their seeds, 0 from `matrix`, up to 120000 search flights)"),
        "{e:?}"
    );
    // Under the limit, the same shapes expand: 11 cases × 100 seeds.
    assert_eq!(parse(&seeded_cases(11, 100, "")).cases.len(), 1100);
}

/// Three faults × one sequence with a bare `inject`: each case injects its own faults at that
/// step, as the same sequence with named injects would (same hash); the faults listed after a
/// named inject or with their own onset are left to it.
const BARE: &str = "
name: t
id: t
faults:
  noise: {id: 1E298, params: [5]}
  bias: {id: 1E297, params: [40]}
  late: {id: 1E297, params: [20], onset: {at_s: 4}}
sequences:
  bare: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 3}}, inject, {wait: {s: 3}}]
  named: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 3}}, {inject: {fault: noise}}, {inject: {fault: bias}}, {wait: {s: 3}}]
matrix:
  frames: [feisi-fs-x200]
  faults: [noise, bias, [noise, bias], [bias, late]]
  sequences: [bare]
";

#[test]
fn a_bare_inject_injects_the_cases_own_faults() {
    let c = parse(BARE);
    let ids: Vec<&str> = c.cases.iter().map(|k| k.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "feisi-fs-x200-noise-bare-s1",
            "feisi-fs-x200-bias-bare-s1",
            "feisi-fs-x200-noise+bias-bare-s1",
            "feisi-fs-x200-bias+late-bare-s1",
        ]
    );
    assert_eq!(c.cases[0].sequence[3], Step::Inject { fault: 0 });
    assert_eq!(c.cases[1].sequence[3], Step::Inject { fault: 0 });
    assert_eq!(c.cases[2].sequence[3], Step::Inject { fault: 0 });
    assert_eq!(c.cases[2].sequence[4], Step::Inject { fault: 1 });
    assert!(matches!(c.cases[2].sequence[5], Step::Wait { .. }));
    // `late` keeps its own onset; the bare inject takes only `bias`.
    let bl = &c.cases[3];
    assert_eq!(bl.sequence[3], Step::Inject { fault: 0 });
    assert!(matches!(bl.sequence[4], Step::Wait { .. }));
    assert_eq!(bl.faults[0].onset, Trigger::AtStep);
    assert_eq!(bl.faults[1].onset, Trigger::AtTime { t_s: 4.0 });
    // The same flight written with named injects has the same hash.
    let named = parse(
        &BARE
            .replace("  sequences: [bare]", "  sequences: [named]")
            .replace(
                "  faults: [noise, bias, [noise, bias], [bias, late]]",
                "  faults: [[noise, bias]]",
            ),
    );
    assert_eq!(named.cases[0].hash, c.cases[2].hash);
    assert_eq!(named.cases[0].sequence, c.cases[2].sequence);
}

#[test]
fn a_bare_inject_with_a_named_one_takes_the_rest() {
    let text = BARE
        .replace(
            "  bare: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 3}}, inject, {wait: {s: 3}}]",
            "  bare: [arm, {inject: {fault: bias}}, {wait: {s: 3}}, inject, {wait: {s: 3}}]",
        )
        .replace(
            "  faults: [noise, bias, [noise, bias], [bias, late]]",
            "  faults: [[noise, bias]]",
        );
    let c = parse(&text);
    assert_eq!(
        c.cases[0].sequence,
        [
            Step::Arm,
            Step::Inject { fault: 1 },
            Step::Wait { s: 3.0 },
            Step::Inject { fault: 0 },
            Step::Wait { s: 3.0 }
        ]
    );
}

#[test]
fn a_bare_inject_in_the_no_fault_baseline_injects_nothing() {
    // `[]` in a matrix of faults × one sequence is the baseline: it flies the same sequence
    // fault-free, as the sequence without its `inject` step would (same steps, same hash).
    let text = BARE.replace(
        "  faults: [noise, bias, [noise, bias], [bias, late]]",
        "  faults: [noise, []]",
    );
    let c = parse(&text);
    let base = &c.cases[1];
    assert_eq!(base.id, "feisi-fs-x200-nofault-bare-s1");
    assert!(base.faults.is_empty());
    assert!(
        !base
            .sequence
            .iter()
            .any(|s| matches!(s, Step::Inject { .. }))
    );
    let plain = parse(
        &text
            .replace(", inject, {wait: {s: 3}}]", ", {wait: {s: 3}}]")
            .replace("  faults: [noise, []]", "  faults: [[]]"),
    );
    assert_eq!(plain.cases[0].sequence, base.sequence);
    assert_eq!(plain.cases[0].hash, base.hash);
    assert_eq!(c.cases[0].sequence[3], Step::Inject { fault: 0 });
}

#[test]
fn a_bare_inject_with_nothing_left_to_inject_is_a_located_error() {
    // Only faults with their own onset: nothing is left for the bare inject.
    let text = BARE.replace(
        "  faults: [noise, bias, [noise, bias], [bias, late]]",
        "  faults: [late]",
    );
    let e = errors(&text);
    assert!(
        e.iter().any(
            |m| m.starts_with("test.yaml:9:54:") && m.contains("has none left to inject: late")
        ),
        "{e:?}"
    );
    // A fault the case lists and the sequence never injects stays an error.
    let text = BARE
        .replace(
            "  faults: [noise, bias, [noise, bias], [bias, late]]",
            "  faults: [noise]",
        )
        .replace("{wait: {s: 3}}, inject,", "{wait: {s: 3}},");
    let e = errors(&text);
    assert!(e.iter().any(|m| m.contains("never injects it")), "{e:?}");
}

#[test]
fn a_matrix_without_frames_flies_every_frame_the_campaign_declares() {
    // campaigns/README.md's bare-`inject` example gives the matrix no `frames`.
    let text = BARE
        .replace(
            "name: t\n",
            "name: t\nframes: [rflysim-quadx-default, feisi-fs-x200]\n",
        )
        .replace("  frames: [feisi-fs-x200]\n", "")
        .replace(
            "  faults: [noise, bias, [noise, bias], [bias, late]]",
            "  faults: [noise]",
        );
    let ids: Vec<String> = parse(&text).cases.into_iter().map(|c| c.id).collect();
    assert_eq!(
        ids,
        [
            "rflysim-quadx-default-noise-bare-s1",
            "feisi-fs-x200-noise-bare-s1"
        ],
        "file order of the campaign's frames"
    );
    // An explicit `frames: []` is still an empty matrix, and no frames anywhere is an error.
    let e = errors(&text.replace("matrix:\n", "matrix:\n  frames: []\n"));
    assert!(
        e.iter()
            .any(|m| m.contains("empty matrix: `matrix.frames`")),
        "{e:?}"
    );
    let e = errors(&BARE.replace("  frames: [feisi-fs-x200]\n", ""));
    assert!(
        e.iter().any(|m| m.starts_with("test.yaml:")
            && m.contains(
                "the matrix has no frames: give `matrix.frames` or the campaign's `frames:`"
            )),
        "{e:?}"
    );
}

#[test]
fn cases_naming_the_same_frame_share_it_and_each_hash_is_the_case_s_own() {
    let c = parse(
        "name: t\nid: t\nsequences:\n  s: [arm, {wait: {s: 5}}]\ncases:\n\
         - {id: A, frame: feisi-fs-x200, sequence: s}\n\
         - {id: B, frame: feisi-fs-x200, sequence: s, seed: 2}\n\
         - {id: C, frame: feisi-fs-x450, sequence: s}\n",
    );
    assert_eq!(c.cases.len(), 3);
    // One frame in memory for both cases that name it (a built-in frame, not in `frames`).
    assert!(std::sync::Arc::ptr_eq(&c.cases[0].frame, &c.cases[1].frame));
    assert!(!std::sync::Arc::ptr_eq(
        &c.cases[0].frame,
        &c.cases[2].frame
    ));
    // The expansion hashes each frame once; the hash is still the whole case's.
    for case in &c.cases {
        assert_eq!(case.hash, campaign::case_hash(case), "case {}", case.id);
    }
    assert_ne!(c.cases[0].hash, c.cases[1].hash);
    assert_ne!(c.cases[0].hash, c.cases[2].hash);
}

const SHARING: &str = "
name: t
id: t
defaults: {params: {MC_ROLL_P: 6.5}}
requirements: [{id: R1, text: r}]
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [0.7, 1, 1, 1]}, onset: {at_s: 4}, traces: [R1]}
  noise: {id: 123544, params: [15], onset: {at_s: 2}}
sequences:
  hover: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 6}}]
  climb: [arm, {takeoff: {alt_m: 5}}, {wait: {s: 6}}]
matrix:
  frames: [rflysim-quadx-default, feisi-fs-x200]
  faults: [weak, noise]
  sequences: [hover, climb]
  seeds: {count: 3, start: 1}
";

#[test]
fn cases_with_the_same_faults_and_sequence_share_their_lists_and_each_keeps_its_hash() {
    use rflysat::case::Shared;
    let c = parse(SHARING);
    assert_eq!(c.cases.len(), 2 * 2 * 2 * 3);
    let faults_of = |k: &rflysat::case::Case| {
        c.cases
            .iter()
            .filter(|o| Shared::ptr_eq(&o.faults, &k.faults))
            .count()
    };
    for k in &c.cases {
        // Same fault names and sequence, any frame and seed: one list in memory.
        for o in &c.cases {
            let same = k.faults == o.faults && k.sequence == o.sequence;
            assert_eq!(
                Shared::ptr_eq(&k.faults, &o.faults) && Shared::ptr_eq(&k.sequence, &o.sequence),
                same,
                "{} and {}",
                k.id,
                o.id
            );
        }
        assert_eq!(faults_of(k), 2 * 3, "{}: 2 frames x 3 seeds", k.id);
        // Traces and parameters: one list for every case that has them.
        assert!(Shared::ptr_eq(&k.params, &c.cases[0].params));
        assert_eq!(k.params.get("MC_ROLL_P"), Some(&6.5));
        assert_eq!(k.traces.is_empty(), !k.id.contains("weak"), "{}", k.id);
        // The hash is the case's own, from its shared parts.
        assert_eq!(k.hash, campaign::case_hash(k), "{}", k.id);
    }
    // Serialised as the plain values (the JSON of `rflysat cases --json`, the case hash).
    let k = &c.cases[0];
    let json = serde_json::to_value(k).unwrap();
    assert_eq!(json["faults"], serde_json::to_value(&*k.faults).unwrap());
    assert_eq!(
        json["sequence"],
        serde_json::to_value(&*k.sequence).unwrap()
    );
    assert_eq!(json["traces"], serde_json::json!(["R1"]));
    assert_eq!(json["params"], serde_json::json!({"MC_ROLL_P": 6.5}));
    let back: rflysat::case::Case = serde_json::from_value(json).unwrap();
    assert_eq!(&back, k);
}

#[test]
fn changing_one_case_s_shared_faults_or_steps_leaves_the_others_alone() {
    let c = parse(SHARING);
    let (first, second) = (&c.cases[0], &c.cases[1]);
    assert!(rflysat::case::Shared::ptr_eq(&first.faults, &second.faults));
    let mut edited = first.clone();
    edited.faults[0].onset = Trigger::AtTime { t_s: 1.0 };
    edited.sequence.push(Step::Land);
    assert_eq!(edited.faults[0].onset, Trigger::AtTime { t_s: 1.0 });
    assert_eq!(edited.sequence.len(), first.sequence.len() + 1);
    assert_eq!(first.faults[0].onset, Trigger::AtTime { t_s: 4.0 });
    assert_eq!(second.faults[0].onset, Trigger::AtTime { t_s: 4.0 });
    assert_eq!(second.sequence.last(), Some(&Step::Wait { s: 6.0 }));
    assert_ne!(campaign::case_hash(&edited), first.hash);
}

#[test]
fn a_case_sharing_another_s_faults_is_checked_against_its_own_length() {
    // C1 builds the fault list and steps; C2 shares them but ends before the fault starts
    // and before the sequence's waiting is over.
    let text = "
name: t
id: t
faults:
  weak: {kind: motor_efficiency, with: {efficiency: [0.7, 1, 1, 1]}, onset: {at_s: 4}}
sequences:
  hover: [arm, {takeoff: {alt_m: 3}}, {wait: {s: 6}}]
cases:
  - {id: C1, frame: feisi-fs-x200, faults: [weak], sequence: hover, max_time_s: 10}
  - {id: C2, frame: feisi-fs-x200, faults: [weak], sequence: hover, max_time_s: 3}
";
    let e = errors(text);
    assert!(
        e.iter()
            .any(|m| m.contains("fault `weak` starts at 4 s, after case `C2` ends (3 s)")),
        "{e:?}"
    );
    assert!(
        e.iter()
            .any(|m| m.contains("waits 6 s in total, longer than max_time_s 3 of case `C2`")),
        "{e:?}"
    );
    assert!(!e.iter().any(|m| m.contains("`C1`")), "{e:?}");
}
