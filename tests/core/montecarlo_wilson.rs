//! The Wilson score interval: published values and its coverage on a Bernoulli process.

use rflysat::montecarlo::{Z_95, wilson};

/// SplitMix64: a small, seeded, reproducible PRNG for the synthetic experiments.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Fraction of `experiments` runs of `n` Bernoulli(p) trials whose 95 % interval covers p.
fn coverage(p: f64, n: u64, experiments: u32, seed: u64) -> f64 {
    let mut rng = SplitMix(seed);
    let mut covered = 0u32;
    for _ in 0..experiments {
        let x = (0..n).filter(|_| rng.next_f64() < p).count() as u64;
        let i = wilson(x, n, Z_95);
        if i.lo <= p && p <= i.hi {
            covered += 1;
        }
    }
    f64::from(covered) / f64::from(experiments)
}

#[test]
fn wilson_95_covers_a_known_crash_rate_in_about_95_percent_of_experiments() {
    for (p, n, seed) in [(0.05, 200, 1), (0.1, 100, 2), (0.3, 50, 3), (0.02, 500, 4)] {
        let c = coverage(p, n, 2000, seed);
        println!("p = {p}, n = {n}: coverage {c:.4} over 2000 experiments");
        assert!((0.92..=0.98).contains(&c), "p = {p}, n = {n}: coverage {c}");
    }
}

#[test]
fn wilson_reproduces_published_score_intervals() {
    // Newcombe (1998), Statistics in Medicine 17:857-872, Table I, method 3 (Wilson score).
    let published = [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0000, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ];
    for (x, n, lo, hi) in published {
        let i = wilson(x, n, Z_95);
        assert!((i.lo - lo).abs() < 5e-5, "{x}/{n}: lo {} vs {lo}", i.lo);
        assert!((i.hi - hi).abs() < 5e-5, "{x}/{n}: hi {} vs {hi}", i.hi);
    }
}

#[test]
fn no_crash_in_n_flights_bounds_the_rate_by_about_z_squared_over_n() {
    // 0 of n: upper = z²/(n + z²); for n = 100 that is 3.70 %, the "rule of three" ballpark.
    let i = wilson(0, 100, Z_95);
    assert_eq!(i.lo, 0.0);
    assert!((i.hi - Z_95 * Z_95 / (100.0 + Z_95 * Z_95)).abs() < 1e-12);
    // More flights, a tighter bound.
    assert!(wilson(0, 1000, Z_95).hi < i.hi);
}
