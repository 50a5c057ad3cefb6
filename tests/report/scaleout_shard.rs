//! Shard math of `--shard K/N`: a case lands in exactly one shard, by its content hash alone,
//! and shards are roughly balanced.

use rflysat::campaign;
use rflysat::case::Case;
use rflysat::runner::{Shard, shard_of};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;

/// A campaign whose matrix expands to `seeds` cases (one per seed), without flying anything.
fn campaign_cases(seeds: &[u64]) -> Vec<Case> {
    let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let text = format!(
        "name: shard math\nid: shard-math\nframes: [rflysim-quadx-default]\n\
         sequences:\n  hover:\n    - arm\n    - takeoff: {{alt_m: 1}}\n    - wait: {{s: 2}}\n\
         matrix:\n  frames: [rflysim-quadx-default]\n  faults: [[]]\n  sequences: [hover]\n  seeds: [{}]\n",
        list.join(", ")
    );
    campaign::parse_str(&text, Path::new("shard-math.yaml"))
        .unwrap_or_else(|d| panic!("{d:?}"))
        .cases
}

fn shards(n: u64) -> Vec<Shard> {
    (1..=n)
        .map(|k| Shard::parse(&format!("{k}/{n}")).unwrap())
        .collect()
}

#[test]
fn every_case_is_in_exactly_one_shard_for_n_from_1_to_7() {
    let cases = campaign_cases(&(1..=40).collect::<Vec<_>>());
    assert_eq!(cases.len(), 40);
    for n in 1..=7 {
        let shards = shards(n);
        for c in &cases {
            let owners: Vec<u64> = shards
                .iter()
                .filter(|s| s.contains(c))
                .map(|s| s.k)
                .collect();
            assert_eq!(
                owners.len(),
                1,
                "case {} with N = {n}: shards {owners:?}",
                c.id
            );
            assert_eq!(owners[0], shard_of(&c.hash, n));
        }
    }
}

#[test]
fn a_cases_shard_does_not_depend_on_the_other_cases() {
    let small = campaign_cases(&[5, 9, 13]);
    // The same cases among many others, in another order.
    let mut seeds: Vec<u64> = (1..=60).rev().collect();
    seeds.retain(|s| ![5, 9, 13].contains(s));
    seeds.splice(10..10, [13, 5]);
    seeds.push(9);
    let big = campaign_cases(&seeds);
    for n in 1..=7 {
        for c in &small {
            let same = big
                .iter()
                .find(|b| b.hash == c.hash)
                .expect("same case, same hash");
            assert_eq!(same.id, c.id);
            let of = |case: &Case| shards(n).iter().find(|s| s.contains(case)).map(|s| s.k);
            assert_eq!(of(c), of(same), "case {} with N = {n}", c.id);
        }
    }
}

#[test]
fn a_thousand_hashes_spread_evenly_over_the_shards() {
    let hashes: Vec<String> = (0..1000u32)
        .map(|i| {
            let d = Sha256::digest(i.to_le_bytes());
            d.iter().take(8).map(|b| format!("{b:02x}")).collect()
        })
        .collect();
    for n in 2..=7u64 {
        let mut count: BTreeMap<u64, usize> = BTreeMap::new();
        for h in &hashes {
            *count.entry(shard_of(h, n)).or_default() += 1;
        }
        assert_eq!(
            count.keys().copied().collect::<Vec<_>>(),
            (1..=n).collect::<Vec<_>>()
        );
        let mean = 1000.0 / n as f64;
        for (k, c) in &count {
            let dev = (*c as f64 - mean).abs() / mean;
            assert!(
                dev < 0.25,
                "N = {n}: shard {k} has {c} of 1000 (mean {mean:.0})"
            );
        }
    }
}

#[test]
fn shard_specs_outside_one_to_n_are_refused() {
    for bad in ["0/3", "4/3", "1/0", "3", "a/b", "", "1/3/5", "-1/3"] {
        assert!(Shard::parse(bad).is_err(), "{bad:?} accepted");
    }
    assert_eq!(Shard::parse(" 2 / 3 ").map(|s| (s.k, s.n)), Ok((2, 3)));
}
