//! Safety-margin search: campaign syntax, parameter setting and the bisection itself, flown by
//! a synthetic flyer with a known threshold (real SIL flights need `flight::fly`).

use rflysat::campaign::SafetyLevel;
use rflysat::campaign::{self, Criterion};
use rflysat::case::Case;
use rflysat::fault::FaultKind;
use rflysat::results::Verdict;
use rflysat::results::{CaseResult, sample};
use rflysat::search;
use std::path::Path;

fn shipped() -> campaign::Campaign {
    campaign::load(Path::new("campaigns/safety-margin.yaml")).expect("safety-margin.yaml is valid")
}

/// The shipped motor-1 search with the `no_fall` criterion (the synthetic flyers below report
/// falls and scores, not hold profiles).
fn no_fall_search() -> campaign::SearchSpec {
    shipped().searches[1].clone()
}

fn motor1_efficiency(c: &Case) -> f64 {
    match &c.faults[0].effects[0] {
        FaultKind::MotorEfficiency { efficiency } => efficiency[0],
        k => panic!("unexpected effect {k:?}"),
    }
}

/// A vehicle that falls below the given motor-1 efficiency.
fn flyer(threshold: f64) -> impl Fn(&Case) -> CaseResult + Sync {
    move |c: &Case| {
        let fall = motor1_efficiency(c) < threshold;
        let score = if fall { 0.1 } else { 0.8 };
        sample::case(
            0,
            &c.id,
            Verdict::Pass,
            Some(sample::assessment(fall, score, SafetyLevel::Slight)),
        )
    }
}

#[test]
fn shipped_campaign_declares_both_searches_on_the_default_quad() {
    let c = shipped();
    assert!(c.cases.is_empty());
    let names: Vec<&str> = c.searches.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "motor1_least_efficiency",
            "motor1_least_efficiency_no_fall",
            "gyro_noise_largest_gain",
            "gyro_noise_largest_gain_hover"
        ]
    );
    let s = &c.searches[0];
    assert_eq!(
        (s.frame.as_str(), s.fault_kind.as_str()),
        ("rflysim-quadx-default", "motor_efficiency")
    );
    assert_eq!(
        (s.range, s.tolerance, &s.criterion),
        ([0.3, 1.0], 0.01, &Criterion::Hover)
    );
    assert_eq!(s.hover, campaign::HoverLimits::default());
    assert_eq!(c.searches[1].criterion, Criterion::NoFall);
    assert_eq!(c.searches[2].fault_kind, "gyro_noise");
    assert_eq!(c.searches[3].criterion, Criterion::Hover);
}

#[test]
fn setting_a_list_element_changes_only_that_motor_and_the_hash() {
    let s = &shipped().searches[0];
    let c = search::with_parameter(&s.case, "efficiency[0]", 0.55).unwrap();
    match &c.faults[0].effects[0] {
        FaultKind::MotorEfficiency { efficiency } => assert_eq!(efficiency, &[0.55, 1.0, 1.0, 1.0]),
        k => panic!("{k:?}"),
    }
    assert_ne!(c.hash, s.case.hash);
    assert_eq!(
        c.hash,
        search::with_parameter(&s.case, "efficiency[0]", 0.55)
            .unwrap()
            .hash
    );
    assert!(search::with_parameter(&s.case, "efficiency", 0.5).is_err());
    assert!(search::with_parameter(&s.case, "gain", 0.5).is_err());
}

#[test]
fn bisection_lands_within_tolerance_of_a_known_threshold() {
    let s = &no_fall_search();
    let truth = 0.5637;
    let r = search::run(s, &flyer(truth));
    assert_eq!(r.status, "found", "{}", r.message);
    let t = r.threshold.unwrap();
    assert!(t >= truth && t - truth <= s.tolerance, "threshold {t}");
    assert!(r.bracket[1] - r.bracket[0] <= s.tolerance);
    assert_eq!(r.safe_end.as_deref(), Some("hi"));
    // 2 bracket flights + ⌈log2(0.7 / 0.01)⌉ = 7 bisections.
    assert_eq!(r.flights, 9);
    assert_eq!(r.log.len(), 9);
    assert!(r.log.iter().all(|f| f.holds == Some(f.value >= truth)));
}

#[test]
fn a_range_where_the_criterion_always_holds_is_reported_not_bracketed() {
    let s = &no_fall_search();
    let r = search::run(s, &flyer(0.1));
    assert_eq!(r.status, "not_bracketed");
    assert!(r.message.contains("holds at both ends"), "{}", r.message);
    assert_eq!((r.flights, r.threshold), (2, None));
}

#[test]
fn score_criterion_breaks_on_the_score_not_the_fall() {
    let mut s = no_fall_search();
    s.criterion = Criterion::ScoreGe(0.9);
    let r = search::run(&s, &flyer(0.5));
    assert_eq!(
        r.status, "not_bracketed",
        "scores 0.8 and 0.1 never reach 0.9"
    );
}

#[test]
fn search_is_deterministic() {
    let s = &no_fall_search();
    let a = serde_json::to_string(&search::run(s, &flyer(0.6))).unwrap();
    let b = serde_json::to_string(&search::run(s, &flyer(0.6))).unwrap();
    assert_eq!(a, b);
}

fn parse_err(text: &str) -> String {
    match campaign::parse_str(text, Path::new("t.yaml")) {
        Ok(_) => panic!("expected an error"),
        Err(d) => d
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join("\n"),
    }
}

const BASE: &str = "name: t\nid: t\nfaults:\n  m: {kind: motor_efficiency, with: {efficiency: [1, 1, 1, 1]}}\nsequences:\n  s: [arm, {takeoff: {alt_m: 2}}, {inject: {fault: m}}, {wait: {s: 2}}]\n";

#[test]
fn bad_search_blocks_are_located_errors() {
    let e = parse_err(&format!(
        "{BASE}search:\n  - {{name: a, frame: rflysim-quadx-default, fault: m, parameter: gain, range: [0.3, 1], criterion: no_fall, tolerance: 0.01, sequence: s}}\n"
    ));
    assert!(
        e.contains("t.yaml:") && e.contains("no numeric parameter"),
        "{e}"
    );
    let e = parse_err(&format!(
        "{BASE}search:\n  - {{name: a, frame: rflysim-quadx-default, fault: m, parameter: \"efficiency[0]\", range: [1, 0.3], criterion: no_fall, tolerance: 0, sequence: s}}\n"
    ));
    assert!(e.contains("lo < hi") && e.contains("tolerance 0"), "{e}");
    let e = parse_err(&format!(
        "{BASE}search:\n  - {{name: a, frame: rflysim-quadx-default, fault: m, parameter: \"efficiency[0]\", range: [0.3, 1], criterion: {{score_ge: 2}}, tolerance: 0.01, sequence: s}}\n"
    ));
    assert!(e.contains("score_ge 2 out of range"), "{e}");
}

#[test]
fn hover_criterion_without_a_hold_profile_is_an_error_not_a_verdict() {
    // The synthetic assessments carry no hold profile: `hover` cannot be judged.
    let s = &shipped().searches[0];
    let r = search::run(s, &flyer(0.5));
    assert_eq!(r.status, "error", "{}", r.message);
    assert!(
        r.log.iter().any(|f| f
            .error
            .as_deref()
            .is_some_and(|e| e.contains("no injection to hold against"))),
        "{:?}",
        r.log
    );
}

#[test]
fn hover_limits_are_checked_after_the_settling_time_only() {
    use rflysat::flight::outcome::HoldProfile;
    let limits = campaign::HoverLimits::default();
    // 30 bins: a spin (2 rad/s, heading swept) for 10 s, then held.
    let n = 30;
    let yaw: Vec<f64> = (0..n).map(|k| if k < 10 { 2.0 } else { 0.01 }).collect();
    let heading: Vec<f64> = (0..n).map(|k| if k < 10 { 180.0 } else { 1.0 }).collect();
    let hold = HoldProfile {
        bin_s: 1.0,
        hold_error_m: vec![0.2; n],
        yaw_rate_radps: yaw,
        heading_error_deg: heading,
    };
    let mut a = sample::assessment(false, 0.8, SafetyLevel::Slight);
    a.hold = Some(hold.clone());
    let r = sample::case(0, "c", Verdict::Pass, Some(a.clone()));
    let c = search::hover_check(&limits, &r).unwrap().unwrap();
    assert_eq!((c.max_yaw_rate_radps, c.max_heading_error_deg), (0.01, 1.0));
    assert_eq!(search::holds(&Criterion::Hover, &limits, &r), Some(true));
    // Judged from 5 s the spin counts: no hover, though it never fell.
    let early = campaign::HoverLimits {
        settle_s: 5.0,
        ..limits
    };
    assert_eq!(search::holds(&Criterion::Hover, &early, &r), Some(false));
    assert_eq!(search::holds(&Criterion::NoFall, &early, &r), Some(true));
    // A flight shorter than the settling time cannot be judged.
    let late = campaign::HoverLimits {
        settle_s: 31.0,
        ..limits
    };
    let e = search::hover_check(&late, &r).unwrap_err();
    assert!(e.contains("before settle_s"), "{e}");
    assert_eq!(search::holds(&Criterion::Hover, &late, &r), None);
    // A fall is never a hover.
    a.is_fall = true;
    let r = sample::case(0, "c", Verdict::Fail, Some(a));
    assert_eq!(search::holds(&Criterion::Hover, &limits, &r), Some(false));
}

#[test]
fn hover_limits_are_settable_and_validated() {
    let ok = campaign::parse_str(
        &format!(
            "{BASE}search:\n  - {{name: a, frame: rflysim-quadx-default, fault: m, parameter: \"efficiency[0]\", range: [0.3, 1], criterion: hover, hover: {{settle_s: 1, max_yaw_rate_radps: 0.5}}, tolerance: 0.01, sequence: s}}\n"
        ),
        Path::new("t.yaml"),
    )
    .expect("valid");
    let h = ok.searches[0].hover;
    assert_eq!((h.settle_s, h.max_yaw_rate_radps), (1.0, 0.5));
    assert_eq!(
        h.max_hold_error_m,
        campaign::HoverLimits::default().max_hold_error_m
    );
    let e = parse_err(&format!(
        "{BASE}search:\n  - {{name: a, frame: rflysim-quadx-default, fault: m, parameter: \"efficiency[0]\", range: [0.3, 1], criterion: no_fall, hover: {{settle_s: -1}}, tolerance: 0.01, sequence: s}}\n"
    ));
    assert!(
        e.contains("only read by `criterion: hover`") && e.contains("settle_s -1"),
        "{e}"
    );
}

/// The least motor-1 efficiency at which the frame can hover, from its static model.
///
/// Derivation (quad X, PX4 order: 1 front-right CCW, 2 back-left CCW, 3 front-left CW,
/// 4 back-right CW; rotor i at (x_i, y_i) with thrust T_i and reaction torque ±κ·T_i,
/// κ = Cm/Ct):
/// * roll  Σ y_i·T_i = 0 → T1 + T4 = T2 + T3; pitch Σ x_i·T_i = 0 → T1 + T3 = T2 + T4;
///   together T1 = T2 and T3 = T4;
/// * yaw   κ·(T1 + T2 − T3 − T4) = 0 → T1 + T2 = T3 + T4; so every rotor carries m·g/4;
/// * the fault scales motor 1's command (u_applied = e·u) and the autopilot's command is at
///   most u_max, so motor 1 reaches hover thrust only if e·u_max ≥ u_hover, where
///   Ct·(cr·u_hover + wb)² = m·g/4.
///
/// Hence e_min = u_hover / u_max: 0.5309 / 0.95 = 0.559 for the RflySim default quad
/// (1.515 kg, g 9.80162, Ct 1.681e-5, ω = 842.1·u + 22.83 rad/s).
fn least_hover_efficiency(case: &Case) -> f64 {
    use rflysat::autopilot::mixer::ThrustLaw;
    let (law, _yaw_per_n) = ThrustLaw::of(&case.frame);
    let g = rflysat::flight::site_gravity(&case.site);
    let u_hover = law.command_for(case.frame.mass_kg * g / 4.0);
    u_hover / law.u_max()
}

#[test]
fn the_analytic_hover_limit_of_the_reference_quad_is_the_spec_value() {
    let e = least_hover_efficiency(&shipped().searches[0].case);
    // vehicle-model.md: "least motor efficiency that still hovers | 0.559".
    assert!((e - 0.559).abs() < 5e-4, "analytic limit {e}");
}

#[test]
fn hover_search_on_the_reference_quad_lands_within_tolerance_of_the_analytic_limit() {
    use rflysat::runner::CaseExecutor;
    let c = shipped();
    let exec = rflysat::runner::sil::SilExecutor::new(&c, 0);
    let fly = |case: &Case| exec.execute(case);
    let s = &c.searches[0];
    let analytic = least_hover_efficiency(&s.case);
    let r = search::run(s, &fly);
    eprintln!("{} (analytic {analytic:.4})", r.message);
    assert_eq!(r.status, "found", "{}", r.message);
    let t = r.threshold.unwrap();
    assert!(
        (t - analytic).abs() <= s.tolerance,
        "hover threshold {t} vs analytic {analytic} (tolerance {})",
        s.tolerance
    );
    // The closed loop cannot hover below the static limit.
    assert!(t >= analytic, "threshold {t} below the physics {analytic}");
    // Every flight above the threshold hovered, every one below did not.
    for f in &r.log {
        assert_eq!(f.holds, Some(f.value >= t), "{f:?}");
    }
    // PX4's allocation (the built-in autopilot's): when motor 1 saturates, yaw keeps its
    // authority and the collective gives way, so the vehicle cannot survive far below the
    // hover limit by giving up yaw and spinning (the old mixer's way, 0.44): it sinks, and
    // avoids a fall only just below the limit.
    let nf = search::run(&c.searches[1], &fly);
    eprintln!("{}", nf.message);
    assert_eq!(nf.status, "found", "{}", nf.message);
    let nf_t = nf.threshold.unwrap();
    assert!(
        nf_t <= t && nf_t > analytic - 0.05,
        "no_fall threshold {nf_t} should lie at most at the hover threshold {t} and within 0.05 \
         of the hover limit {analytic}: the vehicle gives up collective, not yaw"
    );
    // Between the two, the vehicle lives but does not hover: flights there did not fall.
    assert!(
        r.log
            .iter()
            .any(|f| f.value < t && f.is_fall == Some(false))
    );
}
