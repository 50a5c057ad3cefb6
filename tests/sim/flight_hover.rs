//! Closed-loop SIL flights without faults: hover accuracy, step response, every shipped frame,
//! determinism. Cases are built in code on the built-in frames.

use rflysat::case::{Case, Step};
use rflysat::flight::fly;
use rflysat::frame::{builtin_frame, builtin_frame_names};
use rflysat::trace::{CsvSink, MemorySink, TraceRow};

fn case(frame: &str, sequence: Vec<Step>, max_time_s: f64, seed: u64) -> Case {
    Case::builder(
        format!("{frame}-test"),
        builtin_frame(frame).expect("built-in frame"),
    )
    .sequence(sequence)
    .seed(seed)
    .max_time_s(max_time_s)
    .build()
}

fn hover_case(frame: &str, alt_m: f64, hold_s: f64) -> Case {
    case(
        frame,
        vec![
            Step::Arm,
            Step::Wait { s: 1.0 },
            Step::Takeoff { alt_m },
            Step::Wait { s: hold_s },
        ],
        hold_s + 5.0,
        1,
    )
}

fn err_to(r: &TraceRow, target: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| (r.pos_ned_m[k] - target[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn hover_holds_position_within_a_decimetre() {
    let c = hover_case("rflysim-quadx-default", 5.0, 30.0);
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    // After 10 s to climb and settle.
    let max_err = sink
        .rows
        .iter()
        .filter(|r| r.t_s >= 11.0)
        .map(|r| err_to(r, [0.0, 0.0, -5.0]))
        .fold(0.0, f64::max);
    let mut axes = [0.0f64; 6];
    for r in sink.rows.iter().filter(|r| r.t_s >= 11.0) {
        for k in 0..3 {
            axes[k] = axes[k].max((r.pos_ned_m[k] - [0.0, 0.0, -5.0][k]).abs());
            axes[k + 3] = axes[k + 3].max((r.pos_ned_m[k] - r.est_pos_ned_m[k]).abs());
        }
    }
    eprintln!(
        "hover: max position error {max_err:.3} m over 11–31 s; per axis and estimate error {axes:.3?}"
    );
    assert!(max_err < 0.1, "max hover error {max_err} m");
}

#[test]
fn a_two_metre_step_settles_without_more_than_ten_percent_overshoot() {
    let c = case(
        "rflysim-quadx-default",
        vec![
            Step::Arm,
            Step::Wait { s: 1.0 },
            Step::Takeoff { alt_m: 5.0 },
            Step::Wait { s: 10.0 },
            Step::Goto {
                ned_m: [2.0, 0.0, -5.0],
            },
            Step::Wait { s: 10.0 },
        ],
        25.0,
        1,
    );
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    let after: Vec<&TraceRow> = sink.rows.iter().filter(|r| r.t_s >= 11.0).collect();
    let max_x = after
        .iter()
        .map(|r| r.pos_ned_m[0])
        .fold(f64::MIN, f64::max);
    let overshoot = (max_x - 2.0).max(0.0) / 2.0;
    let settled = after
        .iter()
        .filter(|r| r.t_s >= 17.0)
        .all(|r| (r.pos_ned_m[0] - 2.0).abs() < 0.1);
    eprintln!(
        "step: max x {max_x:.3} m, overshoot {:.1} %",
        overshoot * 100.0
    );
    assert!(overshoot <= 0.10, "overshoot {:.1} %", overshoot * 100.0);
    assert!(settled, "not within 0.1 m of the target 6 s after the step");
}

#[test]
fn every_shipped_frame_takes_off_and_hovers() {
    for name in builtin_frame_names() {
        let c = hover_case(name, 3.0, 10.0);
        let mut sink = MemorySink::default();
        let o = fly(&c, &mut sink).expect("flies");
        assert!(!o.is_fall, "{name} fell");
        let max_err = sink
            .rows
            .iter()
            .filter(|r| r.t_s >= 7.0)
            .map(|r| err_to(r, [0.0, 0.0, -3.0]))
            .fold(0.0, f64::max);
        eprintln!("{name}: max hover error {max_err:.3} m");
        assert!(max_err < 0.3, "{name}: max hover error {max_err} m");
    }
}

#[test]
fn the_same_case_and_seed_give_identical_trace_bytes() {
    let c = hover_case("feisi-fs-x200", 2.0, 4.0);
    let fly_bytes = || {
        let mut buf = Vec::new();
        {
            let mut sink = CsvSink::new(&mut buf, 4);
            fly(&c, &mut sink).expect("flies");
        }
        buf
    };
    let a = fly_bytes();
    let b = fly_bytes();
    assert!(a.len() > 1000);
    assert!(a == b, "traces differ");
}

#[test]
fn a_landing_ends_disarmed_on_the_ground_without_a_fall() {
    let c = case(
        "rflysim-quadx-default",
        vec![
            Step::Arm,
            Step::Wait { s: 1.0 },
            Step::Takeoff { alt_m: 3.0 },
            Step::Wait { s: 6.0 },
            Step::Land,
        ],
        30.0,
        1,
    );
    let mut sink = MemorySink::default();
    let o = fly(&c, &mut sink).expect("flies");
    assert!(!o.is_fall);
    assert!(sink.events.iter().any(|e| e.kind.name() == "disarmed"));
    let last = sink.rows.last().expect("rows");
    assert!(last.pos_ned_m[2].abs() < 0.05);
    assert!(o.impact_speed_mps.is_some_and(|v| v < 1.0));
}
