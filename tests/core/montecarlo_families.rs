//! Monte Carlo: seeds expand to cases, families aggregate them, the gate reads the upper bound.

use rflysat::campaign;
use rflysat::campaign::SafetyLevel;
use rflysat::montecarlo;
use rflysat::results::Verdict;
use rflysat::results::sample;
use std::path::Path;

const TEXT: &str = "\
name: mc
id: mc
frames: [rflysim-quadx-default]
faults:
  m: {kind: motor_efficiency, with: {efficiency: [0.6, 1, 1, 1]}}
sequences:
  s: [arm, {takeoff: {alt_m: 2}}, {inject: {fault: m}}, {wait: {s: 2}}]
  hover: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}]
population: [{name: d1, people_per_m2: 0.002753}]
mitigations: [0.8]
monte_carlo: {histogram_bins: 4}
gates: {max_crash_rate_upper: 0.05}
cases:
  - {id: MC1, frame: rflysim-quadx-default, faults: [m], sequence: s, seeds: {start: 10, count: 20}}
  - {id: ONE, frame: rflysim-quadx-default, faults: [m], sequence: s, seed: 3, max_time_s: 20}
matrix:
  frames: [rflysim-quadx-default]
  faults: [[]]
  sequences: [hover]
  seeds: 5
";

/// Every case of `c` passed without a fall, scored 0.9 at `level`.
fn all_pass(c: &campaign::Campaign, level: SafetyLevel) -> Vec<rflysat::results::CaseResult> {
    c.cases
        .iter()
        .enumerate()
        .map(|(i, case)| {
            sample::case(
                i,
                &case.id,
                Verdict::Pass,
                Some(sample::assessment(false, 0.9, level)),
            )
        })
        .collect()
}

fn load() -> campaign::Campaign {
    campaign::parse_str(TEXT, Path::new("mc.yaml")).expect("valid")
}

#[test]
fn case_seeds_and_a_matrix_seed_count_expand_to_one_case_per_seed() {
    let c = load();
    assert_eq!(c.cases.len(), 20 + 1 + 5);
    assert_eq!(c.cases[0].id, "MC1-s10");
    assert_eq!(c.cases[19].seed, 29);
    assert_eq!(c.cases[21].seed, 0, "seeds: N means {{count: N}} from 0");
}

#[test]
fn families_aggregate_crash_rate_with_wilson_interval_and_gate_on_the_upper_bound() {
    let c = load();
    // Family MC1: 3 of 20 seeds crash. The baseline family never crashes.
    let results: Vec<_> = c
        .cases
        .iter()
        .enumerate()
        .map(|(i, case)| {
            let fall = case.id.starts_with("MC1") && case.seed % 7 == 0; // seeds 14, 21, 28
            let score = if fall {
                0.1
            } else {
                0.5 + 0.01 * (case.seed % 10) as f64
            };
            sample::case(
                i,
                &case.id,
                Verdict::Pass,
                Some(sample::assessment(fall, score, SafetyLevel::Slight)),
            )
        })
        .collect();
    let pairs: Vec<_> = c.cases.iter().zip(results.iter().map(Some)).collect();
    let fams = montecarlo::aggregate(&c, &pairs);
    assert_eq!(
        fams.len(),
        2,
        "ONE (another max_time_s) is a family of one seed: none"
    );
    let f = &fams[0];
    assert_eq!((f.family.as_str(), f.flights, f.crashes), ("MC1", 20, 3));
    assert_eq!(f.crash_rate, 0.15);
    let w = montecarlo::wilson(3, 20, montecarlo::Z_95);
    assert_eq!(f.crash_rate_interval, w);
    assert!(w.lo < 0.15 && 0.15 < w.hi);
    assert_eq!(f.gate_passed, Some(false));
    let s = f.safety_score.as_ref().unwrap();
    assert_eq!((s.n, s.min), (20, 0.1));
    assert_eq!(s.histogram.counts.iter().sum::<u64>(), 20);
    assert_eq!(f.fall_vel_mps.as_ref().unwrap().n, 3);
    // MTBF from the measured rate scales with it: upper bound needs more hours.
    assert_eq!(f.mtbf_required_h_measured.len(), 1);
    assert!(f.mtbf_required_h_measured_upper[0].hours > f.mtbf_required_h_measured[0].hours);
    assert!(f.p_crash_eq5_mean_score.is_some());
    let base = &fams[1];
    assert_eq!((base.flights, base.crashes), (5, 0));
    // 0 of 5 still leaves an upper bound of 43 %: five flights prove little.
    assert!(base.crash_rate_interval.hi > 0.4);
    assert_eq!(base.gate_passed, Some(false));
}

#[test]
fn errored_flights_are_counted_apart_from_the_rate() {
    let c = load();
    let mut results = all_pass(&c, SafetyLevel::Slight);
    results[0] = sample::case(0, &c.cases[0].id, Verdict::Error, None);
    let pairs: Vec<_> = c.cases.iter().zip(results.iter().map(Some)).collect();
    let f = &montecarlo::aggregate(&c, &pairs)[0];
    assert_eq!((f.flights, f.errors, f.crashes), (19, 1, 0));
}

#[test]
fn an_explicit_case_that_repeats_a_family_seed_is_one_flight_not_two() {
    // OK1 is seed 1 of the fault-free hover; FAM flies seeds 0..3 of the same hover, so its
    // seed 1 is the very same flight (same case hash) and must not be counted twice.
    let text = "\
name: mc
id: mc
frames: [rflysim-quadx-default]
sequences:
  hover: [arm, {takeoff: {alt_m: 2}}, {wait: {s: 2}}]
cases:
  - {id: OK1, frame: rflysim-quadx-default, sequence: hover, seed: 1}
  - {id: FAM, frame: rflysim-quadx-default, sequence: hover, seeds: {start: 0, count: 3}}
";
    let c = campaign::parse_str(text, Path::new("mc.yaml")).expect("valid");
    assert_eq!(c.cases.len(), 4);
    assert_eq!(
        c.cases[0].hash, c.cases[2].hash,
        "OK1 and FAM-s1 are one flight"
    );
    let results = all_pass(&c, SafetyLevel::Unaffected);
    let pairs: Vec<_> = c.cases.iter().zip(results.iter().map(Some)).collect();
    let fams = montecarlo::aggregate(&c, &pairs);
    assert_eq!(fams.len(), 1);
    assert_eq!(fams[0].flights, 3, "three distinct flights: {:?}", fams[0]);
}
