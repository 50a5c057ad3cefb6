//! The reference's documented behaviour (`shared/spec/profust.md`), pinned case by case with
//! inputs built here: constants, rounding rules, the worked example, quirks and the inputs on
//! which the reference raises or hangs.

use rflysat::assess::profust::{
    self, CRASH_K, Indicator, ProfustError, ProfustInput, Quantity, SafetyLevel, c_pow,
    crash_score, decay_models, platform_fall_energy_j, round_np, round_py3, sampling_step,
};

fn vel_indicator(east: &[f64]) -> Indicator {
    Indicator {
        quantity: Quantity::Vel,
        axis: 1,
        weight: 1.0,
        target: 0.0,
        samples: east.iter().map(|&e| [0.0, e, 0.0]).collect(),
    }
}

fn input(rate_hz: f64, start: i64, end: i64, indicators: Vec<Indicator>) -> ProfustInput {
    ProfustInput {
        rate_hz,
        start,
        end,
        fall_index: 0,
        fall_energy_j: 0.0,
        indicators,
    }
}

#[test]
fn the_folded_k_constant_is_not_the_literal_5e_minus_6() {
    assert_eq!(CRASH_K, 4.9999999999999996e-06);
    assert_ne!(CRASH_K.to_bits(), 5e-6f64.to_bits());
}

#[test]
fn decay_parameters_match_the_published_table_bit_for_bit() {
    #[rustfmt::skip]
    let table: [(Quantity, [[f64; 2]; 4]); 3] = [
        (Quantity::Ang, [[0.00016777264533080787, 5.9634294470995854],
                         [-0.010163337968200353, 14.360824473194636],
                         [-0.023846255496193947, 31.978045024881304],
                         [-0.04093312916973557, 79.21682063542228]]),
        (Quantity::Vel, [[0.0001438051245692639, 6.9573343549495155],
                         [-0.004519054240286215, 10.052577131236246],
                         [0.036482819454670135, 4.663464899461855],
                         [0.06472777613085161, 4.077336356234972]]),
        (Quantity::Pos, [[8.628307474155833e-06, 115.95557258249194],
                         [0.03645409068761992, 2.8205884206611245],
                         [0.08208634377300782, 2.072651066427491],
                         [0.06301699036395599, 2.1660849392498287]]),
    ];
    for (q, rows) in table {
        for (model, [k, a]) in decay_models(q).iter().zip(rows) {
            assert_eq!(model.k.to_bits(), k.to_bits(), "{q:?} K");
            assert_eq!(model.a.to_bits(), a.to_bits(), "{q:?} A");
        }
    }
}

#[test]
fn the_crash_score_falls_with_impact_energy_as_documented() {
    for (energy_j, c) in [
        (0.0, 0.1),
        (0.5, 0.1),
        (5.0, 0.094),
        (14.4, 0.078),
        (50.0, 0.022),
        (90.0, 0.003),
        (100.0, 0.001),
        (117.0, 0.0),
        (1e6, 0.0),
        (f64::INFINITY, 0.0),
    ] {
        assert_eq!(crash_score(energy_j).unwrap(), c, "E = {energy_j} J");
    }
}

#[test]
fn an_energy_too_small_to_raise_to_the_power_gives_the_no_energy_score() {
    // (β/E)^2.5 overflows to inf; numpy float semantics then give P = 0 and C = 0.1.
    assert_eq!(crash_score(1e-200).unwrap(), 0.1);
}

#[test]
fn numpy_rounding_and_python_rounding_differ_on_binary_ties() {
    assert_eq!(round_np(0.0025, 3), 0.002);
    assert_eq!(round_py3(0.0025), 0.003);
    assert_eq!(
        round_py3(0.0625),
        0.062,
        "an exact decimal tie rounds to even"
    );
    assert_eq!(round_np(0.7025, 3), 0.702);
}

#[test]
fn the_sampling_step_rounds_half_to_even() {
    for (rate, step) in [
        (15.0, 2),
        (25.0, 2),
        (35.0, 4),
        (45.0, 4),
        (105.0, 10),
        (115.0, 12),
        (125.0, 12),
        (135.0, 14),
        (6.0, 1),
        (131.0, 13),
    ] {
        assert_eq!(sampling_step(rate).unwrap(), step, "rate {rate}");
    }
}

#[test]
fn a_rate_of_5_hz_or_less_is_rejected_instead_of_looping_forever() {
    for rate in [5.0, 4.9, 0.0, -3.0, -100.0, f64::NAN, f64::INFINITY] {
        let case = input(rate, 0, 40, vec![vel_indicator(&[0.0; 40])]);
        assert!(
            matches!(profust::assess(&case), Err(ProfustError::RateTooLow { .. })),
            "rate {rate}"
        );
    }
}

#[test]
#[allow(clippy::disallowed_methods)] // the reference's C library `exp`, as the library uses it
fn squared_errors_use_the_c_library_pow_not_a_product() {
    // Find a deviation whose glibc pow(x, 2) differs from the rounded product x*x by enough to
    // change the decay score, then check that the assessment follows pow.
    let models = decay_models(Quantity::Vel);
    let decay = |e: f64| {
        let m = models.iter().find(|m| m.e_lo <= e && e < m.e_hi).unwrap();
        ((-m.a) * (e + m.k)).exp()
    };
    let mut x = 0.123456789f64;
    let mut found = None;
    for _ in 0..1_000_000 {
        x = (x * 1.000_013_7 + 1e-4) % 0.19 + 0.125; // squares stay inside Slight/Serious
        if c_pow(x, 2.0) != x * x && decay(c_pow(x, 2.0)) != decay(x * x) {
            found = Some(x);
            break;
        }
    }
    let x = found.expect("a deviation where pow and the product give different scores");
    // Pairs (0,0), (x,x): one error value, (x − 0)² via pow.
    let case = input(100.0, 0, 4, vec![vel_indicator(&[0.0, 0.0, x, x])]);
    let out = profust::assess(&case).unwrap();
    assert_eq!(out.realtime[0], vec![decay(c_pow(x, 2.0))], "x = {x:?}");
}

#[test]
#[allow(clippy::disallowed_methods)] // the reference's C library `exp`, as the library uses it
fn the_worked_example_s62_scores_0_917_and_ties_go_to_the_less_severe_level() {
    let east = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.15, 0.15];
    let case = input(10.0, 0, 10, vec![vel_indicator(&east)]);
    let out = profust::assess(&case).unwrap();
    let slight = decay_models(Quantity::Vel)[1];
    let s = ((-slight.a) * (0.0225 + slight.k)).exp();
    assert_eq!(out.realtime[0][..3], [1.0, 1.0, 1.0]);
    assert_eq!(out.realtime[0][3], 1.0 * (1.0 - (1.0 - s)));
    assert_eq!(out.indicator_scores[0], 0.917319975244714);
    assert_eq!(out.level_distribution[0], [0.5, 0.5, 0.0, 0.0, 0.0]);
    assert_eq!(out.level, SafetyLevel::Unaffected);
    assert_eq!(out.score, 0.917);
}

#[test]
fn an_error_beyond_the_hazard_band_takes_the_crash_score_even_without_a_crash() {
    // Pairs (0,0), (1,1): error 1 (m/s)² ≥ 0.5, beyond every Vel band.
    let mut case = input(100.0, 0, 4, vec![vel_indicator(&[0.0, 0.0, 1.0, 1.0])]);
    case.fall_energy_j = 50.0;
    let out = profust::assess(&case).unwrap();
    assert_eq!(out.realtime[0], vec![0.022]);
    assert_eq!(out.level, SafetyLevel::Disaster);
    assert_eq!(out.score, 0.022);
    case.fall_energy_j = 0.0;
    let out = profust::assess(&case).unwrap();
    assert_eq!(out.realtime[0], vec![0.1], "0.1 is not above 0.1: Disaster");
    assert_eq!(out.level, SafetyLevel::Disaster);
}

#[test]
fn nan_samples_take_the_fallback_score() {
    let case = input(100.0, 0, 4, vec![vel_indicator(&[0.0, 0.0, f64::NAN, 0.0])]);
    assert_eq!(profust::assess(&case).unwrap().realtime[0], vec![0.1]);
}

#[test]
fn a_crash_overrides_the_data_with_the_energy_score_and_disaster() {
    let mut case = input(100.0, 0, 40, vec![vel_indicator(&[0.0; 40])]);
    case.fall_index = 39;
    case.fall_energy_j = 14.4;
    let out = profust::assess(&case).unwrap();
    assert_eq!(out.indicator_scores, vec![1.0]);
    assert_eq!(out.score, 0.078);
    assert_eq!(out.level, SafetyLevel::Disaster);
    case.fall_index = -5;
    let out = profust::assess(&case).unwrap();
    assert_eq!(
        out.level,
        SafetyLevel::Unaffected,
        "a negative fall index is no crash"
    );
    assert_eq!(out.score, 1.0);
}

#[test]
fn weights_are_not_normalised() {
    let case = input(
        100.0,
        0,
        40,
        vec![vel_indicator(&[0.0; 40]), vel_indicator(&[0.0; 40])],
    );
    assert_eq!(profust::assess(&case).unwrap().score, 2.0);
}

#[test]
fn slices_follow_python_semantics() {
    // 0.15 m/s on the last 4 samples: a negative start picks them; an end beyond the data
    // is clamped.
    let mut east = vec![0.0; 36];
    east.extend([0.15; 4]);
    let tail = profust::assess(&input(100.0, -4, 1000, vec![vel_indicator(&east)])).unwrap();
    assert_eq!(tail.realtime[0].len(), 1);
    assert!(tail.realtime[0][0] < 0.9);
    let head = profust::assess(&input(100.0, 0, -4, vec![vel_indicator(&east)])).unwrap();
    assert_eq!(head.score, 1.0);
}

#[test]
fn slices_shorter_than_three_samples_are_rejected() {
    for (start, end) in [(5, 5), (5, 6), (5, 7), (9, 3), (100, 200)] {
        let case = input(100.0, start, end, vec![vel_indicator(&[0.0; 40])]);
        assert!(
            matches!(profust::assess(&case), Err(ProfustError::ShortSlice { .. })),
            "[{start}:{end}]"
        );
    }
    let three = input(100.0, 5, 8, vec![vel_indicator(&[0.0; 40])]);
    assert_eq!(profust::assess(&three).unwrap().realtime[0].len(), 1);
}

#[test]
fn invalid_axes_energies_and_empty_indicator_lists_are_rejected() {
    let mut bad_axis = vel_indicator(&[0.0; 40]);
    bad_axis.axis = 3;
    assert!(matches!(
        profust::assess(&input(100.0, 0, 40, vec![bad_axis])),
        Err(ProfustError::AxisOutOfRange {
            indicator: 0,
            axis: 3
        })
    ));
    let mut negative = input(100.0, 0, 40, vec![vel_indicator(&[0.0; 40])]);
    negative.fall_energy_j = -1.0;
    assert!(matches!(
        profust::assess(&negative),
        Err(ProfustError::InvalidEnergy { .. })
    ));
    negative.fall_energy_j = f64::NAN;
    assert!(profust::assess(&negative).is_err());
    assert_eq!(
        profust::assess(&input(100.0, 0, 40, vec![])),
        Err(ProfustError::NoIndicators)
    );
}

#[test]
#[allow(clippy::disallowed_methods)] // the reference's C library `exp`, as the library uses it
fn angular_rate_errors_are_differences_of_consecutive_pair_means() {
    // Pair means 0, 0.02, 0.02: errors 0.02 (Slight) then 0 (Normal).
    let case = input(
        10.0,
        0,
        6,
        vec![Indicator {
            quantity: Quantity::Ang,
            axis: 0,
            weight: 1.0,
            target: 123.0, // ignored for Ang
            samples: [0.0, 0.0, 0.02, 0.02, 0.02, 0.02]
                .iter()
                .map(|&p| [p, 0.0, 0.0])
                .collect(),
        }],
    );
    let out = profust::assess(&case).unwrap();
    let slight = decay_models(Quantity::Ang)[1];
    let s = ((-slight.a) * (0.02 + slight.k)).exp();
    assert_eq!(
        out.realtime[0],
        vec![s, s],
        "the recovery shows the lagged value"
    );
}

#[test]
fn levels_order_by_severity_and_print_in_lower_case() {
    assert!(SafetyLevel::Unaffected < SafetyLevel::Slight);
    assert!(SafetyLevel::Dangerous < SafetyLevel::Disaster);
    let names: Vec<&str> = SafetyLevel::ALL.iter().map(|l| l.as_str()).collect();
    assert_eq!(
        names,
        ["unaffected", "slight", "serious", "dangerous", "disaster"]
    );
    assert_eq!("serious".parse::<SafetyLevel>(), Ok(SafetyLevel::Serious));
}

#[test]
fn the_platform_fall_energy_rounds_the_velocity_then_the_energy() {
    // FallVel = 4.29, E = round(0.7575 · 4.29², 2) = 13.94 J.
    assert_eq!(platform_fall_energy_j(4.2861), 13.94);
    assert_eq!(platform_fall_energy_j(0.0), 0.0);
}
