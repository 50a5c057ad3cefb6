//! The built-in autopilot's parameters by their PX4 names (`params:` of a SIL case): every
//! supported name changes the flight, and the gains, filters and tilt limit act as
//! campaigns/README.md and docs/sensor-faults.md say.

use rflysat::basics::math;
use rflysat::case::{BUILTIN_AUTOPILOT_PARAMS, Case, CaseFault, Rates, Step};
use rflysat::fault::{FaultKind, NoiseModel};
use rflysat::flight::fly;
use rflysat::frame::builtin_frame;
use rflysat::trace::MemorySink;
use std::collections::BTreeMap;

/// The data set's vehicle at `rate_hz` (rate loop and IMU): hover at 5 m, gyroscope noise
/// (RflySim gain 5, as ST025) from 8 s, then a 20 m move north at 14 s (so the tilt limit
/// matters).
fn case(params: &[(&str, f64)], rate_hz: f64) -> Case {
    case_with(
        params,
        rate_hz,
        FaultKind::GyroNoise {
            noise: NoiseModel::Gain { gain: 5.0 },
        },
    )
}

fn case_with(params: &[(&str, f64)], rate_hz: f64, fault: FaultKind) -> Case {
    let frame = builtin_frame("rflysim-classic-f450").expect("frame");
    let mut c = Case::builder("params", frame)
        .fault(CaseFault::of_kind(fault))
        .sequence(vec![
            Step::Arm,
            Step::Wait { s: 1.0 },
            Step::Takeoff { alt_m: 5.0 },
            Step::Wait { s: 7.0 },
            Step::Inject { fault: 0 },
            Step::Wait { s: 6.0 },
            Step::Goto {
                ned_m: [20.0, 0.0, -5.0],
            },
            Step::Wait { s: 6.0 },
        ])
        .seed(7)
        .rates(Rates {
            rate_loop_hz: rate_hz,
            attitude_loop_hz: rate_hz.min(250.0),
            ..Rates::default()
        })
        .max_time_s(23.0)
        .build();
    c.params = params
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect::<BTreeMap<_, _>>()
        .into();
    c
}

/// What a flight shows: per axis the RMS of the true body rate in hover with the noise
/// (8.5–14 s, rad/s), and the largest true tilt of the move (deg).
struct Figures {
    rate_rms: [f64; 3],
    /// RMS of the velocity estimate's error in hover with the noise (m/s).
    vel_est_err_rms_mps: f64,
    /// Standard deviation of the estimated roll in hover with the noise (deg).
    est_roll_std_deg: f64,
    tilt_max_deg: f64,
    fell: bool,
}

fn fly_figures(params: &[(&str, f64)]) -> Figures {
    fly_at(params, 500.0)
}

fn fly_at(params: &[(&str, f64)], rate_hz: f64) -> Figures {
    fly_case(&case(params, rate_hz))
}

fn fly_case(c: &Case) -> Figures {
    let mut sink = MemorySink::default();
    let o = fly(c, &mut sink).expect("flies");
    let mut sq = [0.0; 3];
    let mut n = 0.0;
    let mut tilt_max: f64 = 0.0;
    for r in sink.rows.iter().filter(|r| r.t_s >= 8.5) {
        if r.t_s < 14.0 {
            for (k, s) in sq.iter_mut().enumerate() {
                *s += r.rates_radps[k] * r.rates_radps[k];
            }
            n += 1.0;
        }
        let (roll, pitch) = (r.euler_rad[0], r.euler_rad[1]);
        tilt_max = tilt_max
            .max(math::acos((math::cos(roll) * math::cos(pitch)).clamp(-1.0, 1.0)).to_degrees());
    }
    let hover: Vec<f64> = sink
        .rows
        .iter()
        .filter(|r| (8.5..14.0).contains(&r.t_s))
        .map(|r| r.est_euler_rad[0].to_degrees())
        .collect();
    let mean = hover.iter().sum::<f64>() / hover.len() as f64;
    let est_roll_std_deg =
        (hover.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / hover.len() as f64).sqrt();
    let mut v = 0.0;
    let mut m = 0.0;
    for r in sink.rows.iter().filter(|r| (8.5..14.0).contains(&r.t_s)) {
        let e: f64 = (0..3)
            .map(|k| (r.est_vel_ned_mps[k] - r.vel_ned_mps[k]).powi(2))
            .sum();
        v += e;
        m += 1.0;
    }
    Figures {
        rate_rms: sq.map(|s| (s / n).sqrt()),
        vel_est_err_rms_mps: (v / m).sqrt(),
        est_roll_std_deg,
        tilt_max_deg: tilt_max,
        fell: o.is_fall,
    }
}

/// A value for each supported name, away from the built-in's default, and the axis whose
/// body-rate RMS it must change (None: the tilt limit, checked on the largest tilt). The GPS
/// innovation, receiver-check and position-validity parameters have no effect on this flight
/// (its fixes pass the gates and the checks): `None` here, their effects are the estimator's
/// unit tests (`the_gps_gates_and_the_no_aid_time_out_are_parameters`,
/// `a_fix_passes_the_receiver_checks_as_ekf2_gps_check_selects_them`,
/// `a_passing_fix_is_used_again_once_the_last_failure_is_half_the_health_time_old`),
/// `the_no_aid_time_out_and_the_accuracy_limit_decide_the_position_loss_failsafe` and
/// `the_receiver_check_parameters_decide_whether_a_degraded_receiver_takes_the_failsafe` below.
fn test_value(name: &str) -> Option<(f64, Option<usize>)> {
    Some(match name {
        "MC_ROLLRATE_P" => (0.04, Some(0)),
        "MC_ROLLRATE_I" => (0.4, Some(0)),
        "MC_ROLLRATE_D" => (0.003, Some(0)),
        "MC_PITCHRATE_P" => (0.04, Some(1)),
        "MC_PITCHRATE_I" => (0.4, Some(1)),
        "MC_PITCHRATE_D" => (0.003, Some(1)),
        "MC_YAWRATE_P" => (0.2, Some(2)),
        "MC_YAWRATE_I" => (1.5, Some(2)),
        "MC_YAWRATE_D" => (0.01, Some(2)),
        "MC_DTERM_CUTOFF" | "IMU_DGYRO_CUTOFF" => (5.0, Some(0)),
        "IMU_GYRO_CUTOFF" => (10.0, Some(0)),
        "MC_ROLL_P" => (3.0, Some(0)),
        "MC_PITCH_P" => (3.0, Some(1)),
        "MC_YAW_P" => (0.8, Some(2)),
        "MPC_TILTMAX_AIR" => (8.0, None),
        "EKF2_ACC_NOISE" => (2.0, Some(0)),
        // The position controller's gains and the velocity-derivative filter: their effects
        // are `the_position_controller_gains_act_as_px4_s` and the two accelerometer-noise
        // tests below (the D term is 0 by default, so its filter alone changes nothing).
        "MPC_XY_P" | "MPC_Z_P" | "MPC_XY_VEL_P_ACC" | "MPC_XY_VEL_I_ACC" | "MPC_XY_VEL_D_ACC"
        | "MPC_Z_VEL_P_ACC" | "MPC_Z_VEL_I_ACC" | "MPC_VELD_LP" => return None,
        // The estimator's choice: its effect is
        // `sys_mc_est_group_2_flies_the_error_state_filter_whose_tilt_follows_the_accelerometer`.
        "EKF2_GPS_P_GATE" | "EKF2_GPS_V_GATE" | "EKF2_NOAID_TOUT" | "COM_POS_FS_EPH"
        | "EKF2_GPS_CHECK" | "EKF2_REQ_NSATS" | "EKF2_REQ_EPH" | "EKF2_REQ_EPV"
        | "EKF2_REQ_GPS_H" | "SYS_MC_EST_GROUP" => {
            return None;
        }
        other => panic!("no test value for the supported parameter {other}: add one"),
    })
}

#[test]
fn every_supported_parameter_changes_the_flight() {
    let base = fly_figures(&[]);
    assert!(!base.fell);
    for p in BUILTIN_AUTOPILOT_PARAMS {
        let Some((v, axis)) = test_value(p.name) else {
            continue;
        };
        let f = fly_figures(&[(p.name, v)]);
        match axis {
            Some(k) => {
                let change = f.rate_rms[k] / base.rate_rms[k] - 1.0;
                eprintln!(
                    "{} = {v}: axis {k} rate RMS {:.4} -> {:.4} rad/s ({:+.1} %)",
                    p.name,
                    base.rate_rms[k],
                    f.rate_rms[k],
                    100.0 * change
                );
                assert!(
                    change.abs() > 0.02,
                    "{} = {v} changed axis {k} by {change}",
                    p.name
                );
            }
            None => {
                eprintln!(
                    "{} = {v}: largest tilt {:.1} -> {:.1} deg",
                    p.name, base.tilt_max_deg, f.tilt_max_deg
                );
                assert!(f.tilt_max_deg < base.tilt_max_deg - 1.0, "{}", p.name);
            }
        }
    }
}

#[test]
fn the_filters_change_the_noise_response_little_next_to_the_gains() {
    // The data set's 65.7 Hz with the HITL firmware's D (0.003): the built-in's 30 Hz D-term
    // filter against none (the HITL firmware's MC_DTERM_CUTOFF 0) moves the hover rate RMS
    // under gyro noise by a few per cent, the D gain itself (0.003 against the built-in's
    // 0.0008) by tens of per cent (docs/sensor-faults.md).
    let d = [("MC_ROLLRATE_D", 0.003), ("MC_PITCHRATE_D", 0.003)];
    let on = fly_at(&d, 65.7);
    let off = fly_at(&[d[0], d[1], ("MC_DTERM_CUTOFF", 0.0)], 65.7);
    let builtin = fly_at(&[], 65.7);
    eprintln!(
        "65.7 Hz: D 0.003 unfiltered {:?}, D 0.003 30 Hz {:?}, built-in {:?}",
        off.rate_rms, on.rate_rms, builtin.rate_rms
    );
    for k in 0..2 {
        let filter = (off.rate_rms[k] / on.rate_rms[k] - 1.0).abs();
        let gain = on.rate_rms[k] / builtin.rate_rms[k] - 1.0;
        assert!(
            filter < 0.05 && gain > 0.1,
            "axis {k}: filter {filter}, gain {gain}"
        );
    }
    // The two names of the D-term filter are one parameter.
    let a = fly_figures(&[("MC_DTERM_CUTOFF", 12.0)]);
    let b = fly_figures(&[("IMU_DGYRO_CUTOFF", 12.0)]);
    assert_eq!(a.rate_rms, b.rate_rms);
    assert_eq!(a.tilt_max_deg, b.tilt_max_deg);
}

#[test]
fn a_larger_rate_d_turns_more_gyro_noise_into_motion() {
    let base = fly_figures(&[]);
    let f = fly_figures(&[("MC_ROLLRATE_D", 0.004), ("MC_PITCHRATE_D", 0.004)]);
    eprintln!("D 0.004: {:?} vs {:?}", f.rate_rms, base.rate_rms);
    for k in 0..2 {
        assert!(
            f.rate_rms[k] > base.rate_rms[k] * 1.1,
            "axis {k}: {} vs {}",
            f.rate_rms[k],
            base.rate_rms[k]
        );
    }
}

#[test]
fn the_tilt_limit_bounds_the_move() {
    let f = fly_figures(&[("MPC_TILTMAX_AIR", 8.0)]);
    assert!(!f.fell);
    // The limit is on the attitude setpoint; rate noise and the response add a little.
    assert!(f.tilt_max_deg < 13.0, "largest tilt {}", f.tilt_max_deg);
}

#[test]
fn a_sil_case_with_an_unknown_parameter_is_refused_before_flying() {
    let mut c = case(&[], 500.0);
    c.params.insert("SYS_FAILURE_EN".into(), 1.0);
    let e = fly(&c, &mut MemorySink::default()).unwrap_err().to_string();
    assert!(
        e.contains("SYS_FAILURE_EN") && e.contains("MC_ROLLRATE_P"),
        "{e}"
    );
}

#[test]
fn an_estimator_group_other_than_1_or_2_is_refused_before_flying() {
    for v in [1.5, 3.0, 0.0] {
        let mut c = case(&[], 500.0);
        c.params.insert("SYS_MC_EST_GROUP".into(), v);
        let e = fly(&c, &mut MemorySink::default()).unwrap_err().to_string();
        assert!(e.contains("SYS_MC_EST_GROUP"), "{v}: {e}");
    }
}

#[test]
fn a_fixed_accelerometer_noise_keeps_weighting_a_noisy_accelerometer() {
    // Accelerometer noise at RflySim gain 30 (as ST024), the data set's 65.7 Hz.
    let noisy = |params: &[(&str, f64)]| {
        fly_case(&case_with(
            params,
            65.7,
            FaultKind::AccelNoise {
                noise: NoiseModel::Gain { gain: 30.0 },
            },
        ))
    };
    let adaptive = noisy(&[]);
    let fixed = noisy(&[("EKF2_ACC_NOISE", 0.35)]);
    eprintln!(
        "velocity estimate error {:.3} -> {:.3} m/s, rate RMS {:?} -> {:?}",
        adaptive.vel_est_err_rms_mps, fixed.vel_est_err_rms_mps, adaptive.rate_rms, fixed.rate_rms
    );
    assert!(fixed.vel_est_err_rms_mps > adaptive.vel_est_err_rms_mps * 1.1);
}

#[test]
fn sys_mc_est_group_2_flies_the_error_state_filter_whose_tilt_follows_the_accelerometer() {
    // ST024's accelerometer noise (RflySim gain 30) at the data set's 65.7 Hz. The
    // complementary filter (default, and SYS_MC_EST_GROUP 1) keeps its tilt out of the noise;
    // the error-state filter (2, EKF2's formulation) moves the tilt with every GPS velocity
    // correction of the noisy velocity (docs/sensor-faults.md).
    let noisy = |params: &[(&str, f64)]| {
        fly_case(&case_with(
            params,
            65.7,
            FaultKind::AccelNoise {
                noise: NoiseModel::Gain { gain: 30.0 },
            },
        ))
    };
    let default = noisy(&[]);
    let one = noisy(&[("SYS_MC_EST_GROUP", 1.0)]);
    let eskf = noisy(&[("SYS_MC_EST_GROUP", 2.0)]);
    eprintln!(
        "estimated roll std {:.2}° (default) {:.2}° (1) {:.2}° (2); rate RMS {:?} / {:?}; \
         falls {} / {}",
        default.est_roll_std_deg,
        one.est_roll_std_deg,
        eskf.est_roll_std_deg,
        default.rate_rms,
        eskf.rate_rms,
        default.fell,
        eskf.fell
    );
    assert_eq!(
        default.rate_rms.map(f64::to_bits),
        one.rate_rms.map(f64::to_bits),
        "1 is the default estimator"
    );
    // (Whether it falls later, in the move, is measured, not pinned: with the built-in's own
    // gains this flight falls with the error-state filter, docs/sensor-faults.md.)
    assert!(!default.fell);
    assert_ne!(
        default.rate_rms.map(f64::to_bits),
        eskf.rate_rms.map(f64::to_bits),
        "2 flies another estimator"
    );
    assert!(eskf.est_roll_std_deg > 1.5 * default.est_roll_std_deg);
}

#[test]
fn the_no_aid_time_out_and_the_accuracy_limit_decide_the_position_loss_failsafe() {
    // An accelerometer bias of 2 m/s² on x from 8 s: the position estimate drifts, the GPS
    // fixes fail their gates and are not fused (GPS is not flagged). The position is invalid
    // EKF2_NOAID_TOUT after the last fusion, and the position-loss failsafe (`gps_loss`)
    // follows; at 1 s instead of PX4's 5 s it comes about 4 s sooner. COM_POS_FS_EPH 0.01 m:
    // the estimate's accuracy (decimetres) never meets it, so the position is never valid and
    // is never lost (a position that has not been valid takes no failsafe, as before a first
    // fix); the failsafe is not taken.
    let gps_loss = |params: &[(&str, f64)]| {
        let mut sink = MemorySink::default();
        let c = case_with(
            params,
            500.0,
            FaultKind::AccelBias {
                bias_mps2: [2.0, 0.0, 0.0],
            },
        );
        let o = fly(&c, &mut sink).expect("flies");
        eprintln!("{params:?}: failsafes {:?}", o.failsafes);
        o.failsafes
            .iter()
            .find(|(n, _)| n == "gps_loss")
            .map(|(_, t)| *t)
    };
    let px4 = gps_loss(&[]).expect("position lost with PX4's defaults");
    assert!(px4 >= 8.0 + 5.0, "lost at {px4} s, fault at 8 s");
    let short = gps_loss(&[("EKF2_NOAID_TOUT", 1_000_000.0)]).expect("lost");
    assert!(short >= 8.0 && short < px4 - 3.0, "{short} vs {px4}");
    assert_eq!(gps_loss(&[("COM_POS_FS_EPH", 0.01)]), None);
}

#[test]
fn the_receiver_check_parameters_decide_whether_a_degraded_receiver_takes_the_failsafe() {
    // From 8 s the simulated receiver degrades: GPS noise gain 20 reports eph 14.3 m and epv
    // 19.1 m; a degraded receiver with 5 satellites reports fewer than EKF2_REQ_NSATS. With
    // PX4's defaults those fixes fail the receiver checks, are not fused, and the position
    // is lost EKF2_NOAID_TOUT later (`gps_loss`). Each check's parameter lets them through:
    // EKF2_REQ_EPH 20 m or EKF2_GPS_CHECK 0 for the noise, EKF2_REQ_NSATS 4 for the
    // satellites (or EKF2_GPS_CHECK 0 for both); EKF2_REQ_EPV (5 m) fails the noisy fixes
    // only with bit 3 of EKF2_GPS_CHECK.
    let gps_loss = |fault: FaultKind, params: &[(&str, f64)]| {
        let c = case_with(params, 500.0, fault);
        let o = fly(&c, &mut MemorySink::default()).expect("flies");
        eprintln!("{params:?}: failsafes {:?}", o.failsafes);
        o.failsafes
            .iter()
            .find(|(n, _)| n == "gps_loss")
            .map(|(_, t)| *t)
    };
    let noise = FaultKind::GpsNoise { gain: 20.0 };
    let few = FaultKind::GpsDegraded {
        fix_type: 3,
        satellites: 5,
    };
    let lost = gps_loss(noise.clone(), &[]).expect("noisy receiver: position lost");
    assert!(
        (12.8..13.5).contains(&lost),
        "lost at {lost} s, fault at 8 s"
    );
    assert_eq!(gps_loss(noise.clone(), &[("EKF2_REQ_EPH", 20.0)]), None);
    assert_eq!(gps_loss(noise.clone(), &[("EKF2_GPS_CHECK", 0.0)]), None);
    let epv = gps_loss(
        noise.clone(),
        &[("EKF2_REQ_EPH", 20.0), ("EKF2_GPS_CHECK", 253.0)],
    );
    assert!(epv.is_some_and(|t| (12.8..13.5).contains(&t)), "{epv:?}");
    assert_eq!(
        gps_loss(
            noise,
            &[
                ("EKF2_REQ_EPH", 20.0),
                ("EKF2_REQ_EPV", 20.0),
                ("EKF2_GPS_CHECK", 253.0)
            ]
        ),
        None
    );
    let t = gps_loss(few.clone(), &[]).expect("5 satellites: position lost");
    assert!((12.8..13.5).contains(&t), "lost at {t} s");
    assert_eq!(gps_loss(few.clone(), &[("EKF2_REQ_NSATS", 4.0)]), None);
    assert_eq!(gps_loss(few, &[("EKF2_GPS_CHECK", 0.0)]), None);
}

/// The flight of `case` recorded row by row.
fn fly_rows(c: &Case) -> Vec<rflysat::trace::TraceRow> {
    let mut sink = MemorySink::default();
    fly(c, &mut sink).expect("flies");
    sink.rows
}

/// The first row at or after `t_s`.
fn at(rows: &[rflysat::trace::TraceRow], t_s: f64) -> &rflysat::trace::TraceRow {
    rows.iter()
        .find(|r| r.t_s >= t_s)
        .expect("the flight reaches t_s")
}

#[test]
fn the_position_controller_gains_act_as_px4_s() {
    // No fault: the same hover and 20 m move north (goto at 14 s), each gain changed alone.
    let quiet = |params: &[(&str, f64)]| {
        let mut c = case(params, 500.0);
        c.faults.clear();
        c.sequence.retain(|s| !matches!(s, Step::Inject { .. }));
        fly_rows(&c)
    };
    let base = quiet(&[]);
    // Position P: velocity setpoint per position error. A lower one approaches the target
    // more slowly (north position 3 s after the goto) and climbs more slowly (height 2.5 s
    // after the take-off command at 1 s).
    let xy = quiet(&[("MPC_XY_P", 0.1)]);
    let (n_base, n_xy) = (at(&base, 17.0).pos_ned_m[0], at(&xy, 17.0).pos_ned_m[0]);
    eprintln!("MPC_XY_P 0.1: north at 17 s {n_base:.2} -> {n_xy:.2} m");
    assert!(n_xy < n_base - 1.0, "{n_xy} vs {n_base}");
    let z = quiet(&[("MPC_Z_P", 0.3)]);
    let (h_base, h_z) = (-at(&base, 3.5).pos_ned_m[2], -at(&z, 3.5).pos_ned_m[2]);
    eprintln!("MPC_Z_P 0.3: height at 3.5 s {h_base:.2} -> {h_z:.2} m");
    assert!(h_z < h_base - 0.3, "{h_z} vs {h_base}");
    // Velocity P, I and D: acceleration per velocity error, integrated error and (low-passed)
    // derivative. Each one changes the move.
    let track_err = |rows: &[rflysat::trace::TraceRow]| {
        let w: Vec<_> = rows
            .iter()
            .filter(|r| (14.0..20.0).contains(&r.t_s))
            .collect();
        (w.iter()
            .map(|r| (r.pos_ned_m[0] - at(&base, r.t_s).pos_ned_m[0]).powi(2))
            .sum::<f64>()
            / w.len() as f64)
            .sqrt()
    };
    for (name, v) in [
        ("MPC_XY_VEL_P_ACC", 1.2),
        ("MPC_XY_VEL_I_ACC", 3.0),
        ("MPC_XY_VEL_D_ACC", 0.5),
    ] {
        let f = quiet(&[(name, v)]);
        let d = track_err(&f);
        eprintln!("{name} {v}: north position differs from the default's by {d:.3} m RMS");
        assert!(d > 0.02, "{name}: {d}");
    }
    // Vertical velocity P and I: the climb of the take-off.
    for (name, v) in [("MPC_Z_VEL_P_ACC", 2.0), ("MPC_Z_VEL_I_ACC", 0.2)] {
        let f = quiet(&[(name, v)]);
        let d: f64 = (10..60)
            .map(|k| {
                let t = f64::from(k) * 0.1;
                (at(&f, t).pos_ned_m[2] - at(&base, t).pos_ned_m[2]).abs()
            })
            .fold(0.0, f64::max);
        eprintln!("{name} {v}: height differs from the default's by up to {d:.3} m in the climb");
        assert!(d > 0.02, "{name}: {d}");
    }
}

/// ST022's accelerometer noise (RflySim gain 5) at the data set's 65.7 Hz.
fn accel_noise_st022(params: &[(&str, f64)]) -> Figures {
    fly_case(&case_with(
        params,
        65.7,
        FaultKind::AccelNoise {
            noise: NoiseModel::Gain { gain: 5.0 },
        },
    ))
}

#[test]
fn the_velocity_d_term_turns_accelerometer_noise_into_shaking() {
    // The velocity estimate's derivative carries the accelerometer's noise; PX4's D term on it
    // (MPC_XY_VEL_D_ACC, 0.2 by default in PX4, 0.156 in the data set's firmware on its
    // vehicle) tilts the vehicle with it (docs/sensor-faults.md, "The velocity controller's D
    // term").
    let without = accel_noise_st022(&[]);
    let with = accel_noise_st022(&[("MPC_XY_VEL_D_ACC", 0.2)]);
    eprintln!(
        "rate RMS without the D term {:?}, with 0.2 {:?}",
        without.rate_rms, with.rate_rms
    );
    for k in 0..2 {
        assert!(
            with.rate_rms[k] > 1.3 * without.rate_rms[k],
            "axis {k}: {} vs {}",
            with.rate_rms[k],
            without.rate_rms[k]
        );
    }
}

#[test]
fn a_lower_velocity_derivative_cutoff_passes_less_accelerometer_noise() {
    let d = ("MPC_XY_VEL_D_ACC", 0.2);
    let low = accel_noise_st022(&[d, ("MPC_VELD_LP", 1.0)]);
    let default = accel_noise_st022(&[d]);
    let high = accel_noise_st022(&[d, ("MPC_VELD_LP", 10.0)]);
    eprintln!(
        "rate RMS with the derivative at 1 Hz {:?}, 5 Hz (PX4's) {:?}, 10 Hz {:?}",
        low.rate_rms, default.rate_rms, high.rate_rms
    );
    for k in 0..2 {
        assert!(
            low.rate_rms[k] < 0.9 * default.rate_rms[k] && default.rate_rms[k] < high.rate_rms[k],
            "axis {k}: {} {} {}",
            low.rate_rms[k],
            default.rate_rms[k],
            high.rate_rms[k]
        );
    }
}
