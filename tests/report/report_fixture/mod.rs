//! A synthetic `Results` for the report tests: built here, not read from a run, so the tests
//! always run and pin every reporter on known data.
//!
//! Cases: RT001 passes (accelerometer noise, shakes, plots); RT002 fails three gates after a
//! fall (accelerometer bias, plots); RT003 fails because its fault had no visible effect (a
//! second frame, no plots); RT004 errored in the simulator; RT005 is a HIL case whose rig
//! failed after an earlier attempt on another rig; RT006 passes with a motor fault caught by
//! a failsafe landing and a claimed MTBF.
#![allow(dead_code)]

use rflysat::basics::math;
use rflysat::campaign::{Assessment, Density, Elos, Gates, SafetyLevel, TraceItem};
use rflysat::case::Mode;
use rflysat::fault::EffectCheck;
use rflysat::fault::FaultKind;
use rflysat::fault::NoiseModel;
use rflysat::results::Verdict;
use rflysat::results::{
    CampaignMeta, CaseAssessment, CaseResult, EventRecord, FaultSummary, FmeaRecord, GateFailure,
    MtbfRow, PlotSeries, RESULTS_FORMAT, Results,
};

fn item(id: &str, text: &str) -> TraceItem {
    TraceItem {
        id: id.into(),
        text: text.into(),
        gates: vec![],
        hazards: vec![],
    }
}

pub fn meta() -> CampaignMeta {
    CampaignMeta {
        results_format: RESULTS_FORMAT,
        id: "synthetic-rt".into(),
        name: "Synthetic RT campaign <&>".into(),
        description: "Report fixture: passing, failing and erroring cases.".into(),
        source: "campaigns/synthetic-rt.yaml".into(),
        source_sha256: "5f1c".repeat(16),
        rflysat_version: "0.1.0".into(),
        catalog: "rflysim-v1".into(),
        requirements: vec![
            item(
                "REQ-1",
                "The vehicle shall not fall after a single IMU fault.",
            ),
            item("REQ-2", "A motor failure shall end in a failsafe landing."),
            item("REQ-3", "GPS loss shall be detected."),
        ],
        hazards: vec![item("HAZ-1", "Loss of control over people")],
        densities: vec![
            Density {
                name: "Yuelu".into(),
                people_per_m2: 2753e-6,
            },
            Density {
                name: "Furong".into(),
                people_per_m2: 15286e-6,
            },
        ],
        mitigations: vec![0.8, 0.6, 0.4],
        elos: Elos::default(),
        assessment: Assessment::default(),
        gates: Gates {
            min_safety_score: Some(0.2),
            max_p_crash: Some(0.95),
            forbidden_levels: vec![SafetyLevel::Disaster],
            no_fall: true,
            mtbf_required_le_claimed: true,
            no_action_priority_h: false,
            require_fault_effective: true,
            mission_completed: false,
            max_crash_rate_upper: None,
        },
        filter: Some("!id(RT9*)".into()),
        shard: None,
        cases_in_campaign: 8,
        cases_selected: 7,
        reproduce: "rflysat run campaigns/synthetic-rt.yaml --filter '!id(RT9*)'".into(),
    }
}

fn mtbf_rows(p_crash: f64, claimed: Option<f64>) -> Vec<MtbfRow> {
    let m = meta();
    let mut rows = Vec::new();
    for d in &m.densities {
        for pm in &m.mitigations {
            let hours = p_crash * 0.64 * d.people_per_m2 * 0.05 * (1.0 - pm) / 1e-7;
            let (p_elos, passed) = match claimed {
                Some(h) => {
                    let pe = p_crash * 0.64 * d.people_per_m2 * 0.05 * (1.0 - pm) / h;
                    (Some(pe), Some(pe <= 1e-7))
                }
                None => (None, None),
            };
            rows.push(MtbfRow {
                district: d.name.clone(),
                density_per_m2: d.people_per_m2,
                mitigation: *pm,
                hours: (hours * 1e6).round() / 1e6,
                p_elos,
                passed,
            });
        }
    }
    rows
}

/// A hover with the fault at `inj_s`; optionally a fall at `fall_s`.
fn plots(inj_s: f64, end_s: f64, fall_s: Option<f64>, motors: usize) -> PlotSeries {
    let mut p = PlotSeries {
        rotor_speed_radps: vec![Vec::new(); motors],
        ..Default::default()
    };
    let n = (end_s * 10.0).round() as usize;
    for i in 0..=n {
        let t = i as f64 / 10.0;
        let after = (t - inj_s).max(0.0);
        let falling = fall_s.is_some_and(|f| t >= f - 1.0);
        let alt = if t < 1.0 {
            t
        } else if falling {
            (1.0 - (t - fall_s.unwrap_or(0.0) + 1.0) * 0.8).max(0.0)
        } else {
            1.0 + 0.05 * math::sin(after * 3.0) * after.min(1.0)
        };
        p.t_s.push(t);
        p.alt_m.push((alt * 1e4_f64).round() / 1e4);
        p.vel_n_mps
            .push((math::sin(0.3 * after) * after.min(2.0) * 1e4).round() / 1e4);
        p.vel_e_mps
            .push((math::cos(0.7 * after) * 0.2 * after.min(1.0) * 1e4).round() / 1e4);
        p.vel_d_mps.push(if falling { 3.2 } else { 0.0 });
        p.roll_deg
            .push((math::sin(after * 5.0) * 8.0 * after.min(1.0) * 1e2).round() / 1e2);
        p.pitch_deg
            .push((math::cos(after * 4.0) * 5.0 * after.min(1.0) * 1e2).round() / 1e2);
        p.yaw_deg.push((after * 2.0 * 1e2).round() / 1e2);
        for (k, m) in p.rotor_speed_radps.iter_mut().enumerate() {
            let w = if k == 0 && after > 0.0 && motors == 4 && fall_s.is_some() {
                0.0
            } else {
                900.0 + 40.0 * math::sin((after + k as f64) * 2.0) * after.min(1.0)
            };
            m.push(w);
        }
    }
    let mut t = inj_s + 0.2;
    while t <= end_s {
        p.profust_t_s.push((t * 1e4_f64).round() / 1e4);
        p.profust_h
            .push((math::exp(-(t - inj_s) / 3.0) * 1e4).round() / 1e4);
        t += 0.2;
    }
    p
}

fn events(inj_s: f64, extra: &[(f64, &str, &str)]) -> Vec<EventRecord> {
    let mut e = vec![
        EventRecord {
            t_s: 0.0,
            event: "armed".into(),
            detail: String::new(),
        },
        EventRecord {
            t_s: 1.0,
            event: "takeoff".into(),
            detail: "hover at 1 m".into(),
        },
        EventRecord {
            t_s: inj_s,
            event: "fault_injected".into(),
            detail: "slot 0".into(),
        },
    ];
    for (t, ev, d) in extra {
        e.push(EventRecord {
            t_s: *t,
            event: (*ev).into(),
            detail: (*d).into(),
        });
    }
    e
}

fn fault(id: u32, name: &str, kind: FaultKind, params: Vec<f64>, k: f64) -> FaultSummary {
    FaultSummary {
        id: Some(id),
        hex: Some(format!("{id:X}")),
        name: name.into(),
        key: None,
        effects: vec![kind],
        params,
        penalty_k: k,
    }
}

#[allow(clippy::too_many_arguments)]
fn fmea(
    component: &str,
    mode: &str,
    effect: &str,
    o: u8,
    s: u8,
    d: u8,
    rl: &str,
    ap: &str,
) -> FmeaRecord {
    FmeaRecord {
        component: component.into(),
        failure_mode: mode.into(),
        effect: effect.into(),
        o,
        s,
        d,
        o_source: "catalog".into(),
        d_source: "autopilot_detection".into(),
        rpn: u32::from(o) * u32::from(s) * u32::from(d),
        risk_level: rl.into(),
        action_priority: ap.into(),
    }
}

fn base(
    id: &str,
    frame: &str,
    seed: u64,
    faults: Vec<FaultSummary>,
    traces: &[&str],
) -> CaseResult {
    CaseResult {
        index: 0,
        id: id.into(),
        hash: format!("{:016x}{:016x}", seed * 0x9e37_79b9, seed ^ 0xabcd),
        seed,
        mode: Mode::Sil,
        frame: frame.into(),
        traces: traces.iter().map(|s| s.to_string()).collect(),
        faults,
        legacy_sequence: None,
        verdict: Verdict::Pass,
        gate_failures: vec![],
        error: None,
        rig: None,
        attempts: vec![],
        flaky: false,
        rig_run: None,
        assessment: None,
    }
}

fn assessment(
    inj: f64,
    end: f64,
    score: f64,
    level: &str,
    p_crash: f64,
    f: FmeaRecord,
) -> CaseAssessment {
    CaseAssessment {
        injection_time_s: Some(inj),
        end_time_s: end,
        end_reason: "sequence_end".into(),
        is_fall: false,
        fall_rule: None,
        fall_time_s: None,
        fall_time_since_injection_s: None,
        fall_vel_mps: 0.42,
        impact_speed_mps: None,
        fall_energy_j: 0.13,
        impact_energy_j: None,
        status_after_fault: Some("shakes".into()),
        hold: None,
        fault_effective: Some(true),
        effect_checks: vec![EffectCheck {
            slot: 0,
            kind: "accel_noise".into(),
            effective: true,
            metric: 4.2,
            evidence: "accel std 4.2 m/s² vs 0.05 nominal".into(),
        }],
        detected: false,
        detection_time_s: None,
        detections: vec![],
        failsafes: vec![],
        mission: None,
        safety_score: score,
        safety_level: level.parse().expect("a level name"),
        indicator_scores: vec![score],
        crash_score: 0.0,
        p_crash,
        penalty_k: 0.6,
        eta: 5.0,
        mtbf_required_h: mtbf_rows(p_crash, None),
        claimed_mtbf_h: None,
        elos_passed: None,
        fmea: f,
        events: events(inj, &[]),
        plots: None,
        credibility: None,
    }
}

pub fn results() -> Results {
    let accel_noise = FaultKind::AccelNoise {
        noise: NoiseModel::Gaussian {
            mean: [0.0; 3],
            variance: [50.0, 0.0, 0.0],
        },
    };

    // RT001: passes; shakes; plots.
    let mut rt1 = base(
        "RT001",
        "fs-x200",
        11,
        vec![fault(
            123544,
            "accel x Gaussian noise",
            accel_noise,
            vec![0.0, 50.0],
            0.6,
        )],
        &["REQ-1"],
    );
    let mut a1 = assessment(
        8.0,
        30.0,
        0.251,
        "serious",
        0.87,
        fmea(
            "IMU",
            "Large noise",
            "vehicle shakes but keeps its mission",
            4,
            2,
            5,
            "Y",
            "L",
        ),
    );
    a1.plots = Some(plots(8.0, 30.0, None, 4));
    rt1.assessment = Some(a1);

    // RT002: falls and breaks three gates; plots.
    let mut rt2 = base(
        "RT002",
        "fs-x200",
        12,
        vec![fault(
            123543,
            "accel x bias",
            FaultKind::AccelBias {
                bias_mps2: [40.0, 0.0, 0.0],
            },
            vec![40.0],
            0.6,
        )],
        &["REQ-1", "HAZ-1"],
    );
    let mut a2 = assessment(
        17.0,
        23.0,
        0.097,
        "disaster",
        0.9518,
        fmea(
            "IMU",
            "Large bias",
            "loss of control and crash (5.0 s after injection, impact 4.1 m/s)",
            4,
            5,
            5,
            "R",
            "H",
        ),
    );
    a2.is_fall = true;
    a2.fall_rule = Some("descent".into());
    a2.fall_time_s = Some(22.0);
    a2.fall_time_since_injection_s = Some(5.0);
    a2.fall_vel_mps = 1.88;
    a2.impact_speed_mps = Some(4.1);
    a2.impact_energy_j = Some(12.6);
    a2.fall_energy_j = 2.65;
    a2.end_reason = "at_rest_after_crash".into();
    a2.status_after_fault = Some("lost_control_crashed".into());
    a2.crash_score = 0.097;
    a2.events = events(
        17.0,
        &[
            (22.0, "fall", "descent below 1.2 m at 3.6 m/s"),
            (23.0, "end", "at_rest_after_crash"),
        ],
    );
    a2.plots = Some(plots(17.0, 23.0, Some(22.0), 4));
    rt2.assessment = Some(a2);
    rt2.verdict = Verdict::Fail;
    rt2.gate_failures = vec![
        GateFailure {
            gate: "min_safety_score".into(),
            message: "safety score 0.097 < 0.2".into(),
        },
        GateFailure {
            gate: "max_p_crash".into(),
            message: "P_crash 0.9518 > 0.95".into(),
        },
        GateFailure {
            gate: "forbidden_levels".into(),
            message: "safety level disaster is forbidden".into(),
        },
        GateFailure {
            gate: "no_fall".into(),
            message: "the vehicle fell 5.00 s after injection (fall vel 1.88 m/s)".into(),
        },
    ];

    // RT003: a second frame; the fault had no visible effect; no plots.
    let mut rt3 = base(
        "RT003",
        "fs-x450",
        13,
        vec![fault(
            123545,
            "gyro x bias",
            FaultKind::GyroBias {
                bias_radps: [0.001, 0.0, 0.0],
            },
            vec![0.001],
            0.6,
        )],
        &["REQ-1"],
    );
    let mut a3 = assessment(
        16.0,
        28.0,
        0.93,
        "unaffected",
        0.0123,
        fmea(
            "IMU",
            "Large bias",
            "no visible effect; mission continued; fault had no visible effect",
            4,
            1,
            5,
            "Y",
            "L",
        ),
    );
    a3.status_after_fault = Some("stable".into());
    a3.fault_effective = Some(false);
    a3.effect_checks = vec![EffectCheck {
        slot: 0,
        kind: "gyro_bias".into(),
        effective: false,
        metric: 0.0004,
        evidence: "rate error 0.0004 rad/s < 0.01 threshold".into(),
    }];
    rt3.assessment = Some(a3);
    rt3.verdict = Verdict::Fail;
    rt3.gate_failures = vec![GateFailure {
        gate: "require_fault_effective".into(),
        message:
            "the fault had no visible effect: gyro_bias (rate error 0.0004 rad/s < 0.01 threshold)"
                .into(),
    }];

    // RT004: the simulator errored: no assessment.
    let mut rt4 = base(
        "RT004",
        "fs-x200",
        14,
        vec![fault(
            123450,
            "motor 1 stop",
            FaultKind::MotorEfficiency {
                efficiency: vec![0.0],
            },
            vec![0.0],
            0.9,
        )],
        &["REQ-2"],
    );
    rt4.verdict = Verdict::Error;
    rt4.error = Some(
        "flight: state became non-finite at t = 17.42 s (rotor 1 speed NaN) <check frame>".into(),
    );

    // RT005: HIL rig error after a retry on another rig.
    let mut rt5 = base("RT005", "fs-x200", 15, vec![], &[]);
    rt5.mode = Mode::Hil;
    rt5.rig = Some("rig-b".into());
    rt5.attempts = vec!["rig-a: heartbeat lost at 3.2 s".into()];
    rt5.verdict = Verdict::RigError;
    rt5.error = Some("rig-b: no HEARTBEAT within 5 s".into());

    // RT006: motor fault, failsafe landing, claimed MTBF; passes.
    let mut rt6 = base(
        "RT006",
        "fs-x200",
        16,
        vec![fault(
            123451,
            "motor 2 loss of efficiency",
            FaultKind::MotorEfficiency {
                efficiency: vec![1.0, 0.5],
            },
            vec![1.0, 0.5],
            0.9,
        )],
        &["REQ-2"],
    );
    let mut a6 = assessment(
        10.0,
        30.0,
        0.62,
        "slight",
        0.31,
        fmea(
            "Motor",
            "Loss of efficiency",
            "failsafe: hold or emergency landing without ground harm",
            3,
            4,
            1,
            "R",
            "M",
        ),
    );
    a6.status_after_fault = Some("failsafe_landing".into());
    a6.detected = true;
    a6.detection_time_s = Some(10.4);
    a6.failsafes = vec![("land".into(), 10.5)];
    a6.penalty_k = 0.9;
    a6.claimed_mtbf_h = Some(5000.0);
    a6.mtbf_required_h = mtbf_rows(0.31, Some(5000.0));
    a6.elos_passed = Some(true);
    a6.effect_checks[0].kind = "motor_efficiency".into();
    a6.effect_checks[0].evidence = "rotor 2 speed −29 %".into();
    a6.plots = Some(plots(10.0, 30.0, None, 4));
    rt6.assessment = Some(a6);

    Results {
        campaign: meta(),
        cases: vec![rt1, rt2, rt3, rt4, rt5, rt6],
        searches: vec![],
        monte_carlo: vec![],
        twin: None,
    }
}

/// The case `id` of a results.json read as JSON (panics naming it when absent).
pub fn case<'a>(r: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    r["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no case {id} in results.json"))
}
