//! The closed-form checks of shared/spec/vehicle-model.md on the reference quad, plus
//! layouts, ground contact and determinism.

use nalgebra::Vector3;
use rflysat::case::{Rates, Site};
use rflysat::fault::FaultKind;
use rflysat::frame::Layout;
use rflysat::signals::{ActuatorCommand, MAX_MOTORS, SensorFrame};
use rflysat::sim::reference_frames::{rflysim_multi, rflysim_quadx};
use rflysat::sim::{InitialState, Simulator};

const G_REF: f64 = 9.80162;

fn hovering(alt_m: f64) -> Simulator {
    Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        1,
        InitialState::hovering_at(alt_m),
    )
    .unwrap()
}

fn cmd(u: &[f64]) -> ActuatorCommand {
    let mut c = ActuatorCommand::disarmed(u.len());
    c.armed = true;
    c.motors[..u.len()].copy_from_slice(u);
    c
}

/// Kinematic acceleration NED of the current state (specific force rotated + gravity).
fn accel_ned(sim: &Simulator) -> Vector3<f64> {
    let t = sim.truth();
    let g = sim.env().gravity_mps2(t.alt_m());
    t.att * t.specific_force_mps2 + Vector3::new(0.0, 0.0, g)
}

#[test]
fn hover_command_is_0_5309_at_469_9_rad_s_and_holds_the_vehicle() {
    let sim = hovering(20.0);
    let u = sim.hover_throttle();
    assert!((u - 0.5309).abs() < 1e-4, "hover u {u}");
    let w = sim.truth().rotor_speed_radps[0];
    assert!((w - 469.9).abs() < 0.05, "hover speed {w}");
    assert!(accel_ned(&sim).norm() < 0.002, "{}", accel_ned(&sim).norm());
}

#[test]
fn full_command_gives_20_mps2_up_and_a_23_62_mps_climb() {
    let mut sim = hovering(50.0);
    let c = cmd(&[0.95; 4]);
    for _ in 0..200 {
        sim.step(&c);
    }
    // After spin-up (≈ 9 time constants): thrust-limited acceleration minus the small drag.
    let t = sim.truth();
    let v = t.vel_ned_mps.z;
    let up = -accel_ned(&sim).z;
    let drag = 0.055 * v * v / 1.515;
    assert!((up + drag - 20.0).abs() < 0.3, "up {up} (+drag {drag})");
    for _ in 0..9800 {
        sim.step(&c);
    }
    let climb = -sim.truth().vel_ned_mps.z;
    assert!((climb - 23.62).abs() < 0.03, "climb speed {climb}");
}

#[test]
fn free_fall_from_15_m_hits_at_13_38_mps_after_1_912_s_with_135_7_j() {
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        1,
        InitialState {
            pos_ned_m: Vector3::new(0.0, 0.0, -15.0),
            rotor_speed_radps: Some([0.0; MAX_MOTORS]),
            ..InitialState::default()
        },
    )
    .unwrap();
    let off = ActuatorCommand::disarmed(4);
    let mut steps = 0;
    let mut before = sim.truth();
    while sim.truth().pos_ned_m.z < 0.0 && steps < 5000 {
        before = sim.truth();
        sim.step(&off);
        steps += 1;
    }
    // Impact: the last state above the ground (the next step is already in contact).
    let t = sim.truth();
    let v = before.vel_ned_mps.z;
    let ke = 0.5 * 1.515 * v * v;
    assert!((t.t_s - 1.912).abs() < 0.0015, "impact at {} s", t.t_s);
    assert!((v - 13.38).abs() < 0.02, "impact speed {v}");
    assert!((ke - 135.7).abs() < 0.3, "impact energy {ke}");
    // Soft ground: it stops within centimetres and never bounces back above the ground.
    let mut max_pen: f64 = 0.0;
    let mut min_z = f64::MAX;
    for _ in 0..5000 {
        sim.step(&off);
        let z = sim.truth().pos_ned_m.z;
        max_pen = max_pen.max(z);
        min_z = min_z.min(z);
    }
    let t = sim.truth();
    assert!(max_pen < 0.2, "sank {max_pen} m");
    assert!(min_z > -0.005, "bounced to {} m", -min_z);
    assert!(t.vel_ned_mps.norm() < 0.01 && t.on_ground);
}

#[test]
fn terminal_velocity_is_16_43_mps() {
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        1,
        InitialState {
            pos_ned_m: Vector3::new(0.0, 0.0, -3000.0),
            rotor_speed_radps: Some([0.0; MAX_MOTORS]),
            ..InitialState::default()
        },
    )
    .unwrap();
    let off = ActuatorCommand::disarmed(4);
    for _ in 0..20_000 {
        sim.step(&off);
    }
    let v = sim.truth().vel_ned_mps.z;
    assert!((v - 16.43).abs() < 0.02, "terminal {v}");
}

#[test]
fn yaw_torque_imbalance_gives_1_20_rad_s2() {
    let mut sim = hovering(50.0);
    let uh = sim.hover_throttle();
    let c = cmd(&[uh + 0.05, uh + 0.05, uh - 0.05, uh - 0.05]);
    for _ in 0..200 {
        sim.step(&c);
    }
    let r0 = sim.truth().rates_radps.z;
    for _ in 0..10 {
        sim.step(&c);
    }
    let rdot = (sim.truth().rates_radps.z - r0) / 0.010;
    assert!((rdot - 1.20).abs() < 0.02, "yaw acceleration {rdot}");
}

#[test]
fn motor_one_stopping_at_hover_rolls_pitches_and_yaws_as_the_closed_form() {
    // Instantaneous: rotor 1 speed zero at t = 0.
    let mut w = [469.9389; MAX_MOTORS];
    w[0] = 0.0;
    let sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        1,
        InitialState {
            pos_ned_m: Vector3::new(0.0, 0.0, -50.0),
            rotor_speed_radps: Some(w),
            ..InitialState::default()
        },
    )
    .unwrap();
    // Angular acceleration from one step of rates (starting at rest).
    let mut s = sim.clone();
    let uh = s.hover_throttle();
    s.step(&cmd(&[0.0, uh, uh, uh]));
    let wdot = s.truth().rates_radps / 0.001;
    assert!((wdot.x - 28.0).abs() < 0.15, "pdot {}", wdot.x);
    assert!((wdot.y + 27.0).abs() < 0.15, "qdot {}", wdot.y);
    assert!((wdot.z + 1.68).abs() < 0.02, "rdot {}", wdot.z);
    assert!((accel_ned(&sim).z - 2.45).abs() < 0.01);

    // Through the motor lag: motor 1's efficiency drops to 0 at hover; at 22 ms.
    let mut s = hovering(50.0);
    let uh = s.hover_throttle();
    let c = cmd(&[uh; 4]);
    s.inject(
        0,
        &FaultKind::MotorEfficiency {
            efficiency: vec![0.0, 1.0, 1.0, 1.0],
        },
    );
    for _ in 0..21 {
        s.step(&c);
    }
    let r0 = s.truth().rates_radps;
    s.step(&c);
    let wdot = (s.truth().rates_radps - r0) / 0.001;
    assert!((wdot.x - 23.1).abs() < 0.6, "pdot {}", wdot.x);
    assert!((wdot.y + 23.3).abs() < 0.6, "qdot {}", wdot.y);
    assert!((wdot.z + 1.42).abs() < 0.1, "rdot {}", wdot.z);
}

#[test]
fn least_efficiency_that_still_hovers_is_0_559() {
    let climbs = |e: f64| {
        let mut s = hovering(50.0);
        s.inject(
            0,
            &FaultKind::MotorEfficiency {
                efficiency: vec![e; 4],
            },
        );
        // Full command is 0.95, the motor's input saturation.
        let c = cmd(&[0.95; 4]);
        for _ in 0..300 {
            s.step(&c);
        }
        accel_ned(&s).z < 0.0
    };
    let (mut lo, mut hi) = (0.3, 1.0);
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        if climbs(mid) { hi = mid } else { lo = mid }
    }
    assert!((hi - 0.559).abs() < 0.002, "least efficiency {hi}");
}

#[test]
fn on_the_ground_disarmed_the_vehicle_rests_and_lifts_off_above_hover() {
    let mut sim = Simulator::new(&rflysim_quadx(), &Site::default(), &Rates::default(), 3).unwrap();
    let off = ActuatorCommand::disarmed(4);
    for _ in 0..1000 {
        sim.step(&off);
    }
    let t = sim.truth();
    assert!(t.on_ground && t.pos_ned_m.norm() < 1e-6 && t.vel_ned_mps.norm() < 1e-9);
    let uh = sim.hover_throttle();
    let c = cmd(&[uh - 0.05; 4]);
    for _ in 0..1000 {
        sim.step(&c);
    }
    assert!(
        sim.truth().pos_ned_m.z.abs() < 1e-4,
        "stays down below hover"
    );
    let c = cmd(&[uh + 0.1; 4]);
    for _ in 0..1000 {
        sim.step(&c);
    }
    let t = sim.truth();
    assert!(t.alt_m() > 1.0 && !t.on_ground, "lifted to {}", t.alt_m());
}

#[test]
fn hexa_and_octa_layouts_hover_level_and_balance_yaw() {
    for layout in [Layout::HexaX, Layout::OctaX, Layout::QuadPlus] {
        let frame = rflysim_multi(layout);
        let mut sim = Simulator::new_at(
            &frame,
            &Site::default(),
            &Rates::default(),
            1,
            InitialState::hovering_at(30.0),
        )
        .unwrap();
        let n = sim.motor_count();
        assert_eq!(n, frame.rotor_list().len());
        let uh = sim.hover_throttle();
        assert!((uh - 0.5309).abs() < 1e-3, "{layout:?} hover {uh}");
        let c = cmd(&vec![uh; n]);
        for _ in 0..2000 {
            sim.step(&c);
        }
        let t = sim.truth();
        assert!(
            t.rates_radps.norm() < 1e-9,
            "{layout:?} rates {}",
            t.rates_radps
        );
        assert!(
            t.vel_ned_mps.norm() < 0.05,
            "{layout:?} drift {}",
            t.vel_ned_mps
        );
    }
}

fn sensor_bytes(seed: u64) -> Vec<u8> {
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        seed,
        InitialState::hovering_at(10.0),
    )
    .unwrap();
    let uh = sim.hover_throttle();
    let c = cmd(&[uh; 4]);
    sim.inject(0, &FaultKind::WindTurbulence { scale: 1.0 });
    let mut out = Vec::new();
    let push = |out: &mut Vec<u8>, f: &SensorFrame| {
        out.extend(f.time_us.to_le_bytes());
        if let Some(i) = f.imu {
            for x in i.accel_mps2.iter().chain(i.gyro_radps.iter()) {
                out.extend(x.to_bits().to_le_bytes());
            }
        }
        if let Some(m) = f.mag {
            for x in m.field_gauss.iter() {
                out.extend(x.to_bits().to_le_bytes());
            }
        }
        if let Some(b) = f.baro {
            out.extend(b.pressure_pa.to_bits().to_le_bytes());
        }
        if let Some(g) = f.gps {
            out.extend(g.lat_deg.to_bits().to_le_bytes());
            out.extend(g.lon_deg.to_bits().to_le_bytes());
            out.extend(g.vel_ned_mps.x.to_bits().to_le_bytes());
        }
    };
    for _ in 0..2000 {
        sim.step(&c);
        let f = sim.sensors();
        push(&mut out, &f);
    }
    out
}

#[test]
fn same_seed_gives_identical_sensor_bytes_and_another_seed_does_not() {
    let a = sensor_bytes(11);
    assert!(a.len() > 20_000);
    assert_eq!(a, sensor_bytes(11));
    assert_ne!(a, sensor_bytes(12));
}

#[test]
fn invalid_frames_and_rates_are_errors_not_panics() {
    let mut f = rflysim_quadx();
    f.mass_kg = -1.0;
    assert!(Simulator::new(&f, &Site::default(), &Rates::default(), 0).is_err());
    let mut f = rflysim_quadx();
    f.propeller = None;
    let e = Simulator::new(&f, &Site::default(), &Rates::default(), 0).unwrap_err();
    assert!(e.to_string().contains("propeller"), "{e}");
    assert_eq!(e.exit_code(), 2);
    let mut f = rflysim_quadx();
    f.layout = Layout::Custom;
    assert!(Simulator::new(&f, &Site::default(), &Rates::default(), 0).is_err());
    let r = Rates {
        physics_hz: 0.0,
        ..Rates::default()
    };
    assert!(Simulator::new(&rflysim_quadx(), &Site::default(), &r, 0).is_err());
    // NaN commands are treated as zero, not propagated.
    let mut sim = hovering(10.0);
    sim.step(&cmd(&[f64::NAN; 4]));
    assert!(sim.truth().pos_ned_m.z.is_finite());
    let _ = G_REF;
}

#[test]
fn the_physics_rate_is_configurable_and_500_hz_gives_the_same_fall() {
    let fall = |hz: f64| {
        let rates = Rates {
            physics_hz: hz,
            ..Rates::default()
        };
        let mut sim = Simulator::new_at(
            &rflysim_quadx(),
            &Site::default(),
            &rates,
            1,
            InitialState {
                pos_ned_m: Vector3::new(0.0, 0.0, -15.0),
                rotor_speed_radps: Some([0.0; MAX_MOTORS]),
                ..InitialState::default()
            },
        )
        .unwrap();
        assert!((sim.dt_s() - 1.0 / hz).abs() < 1e-15);
        let off = ActuatorCommand::disarmed(4);
        while sim.truth().pos_ned_m.z < -1.0 {
            sim.step(&off);
        }
        (sim.time_us(), sim.truth().vel_ned_mps.z)
    };
    let (t1, v1) = fall(1000.0);
    let (t2, v2) = fall(500.0);
    assert!(t1.abs_diff(t2) <= 2000, "{t1} vs {t2} µs");
    assert!((v1 - v2).abs() < 0.05);
}

#[test]
fn gps_velocity_lags_the_truth_through_its_20_rad_s_filter() {
    let mut sim = hovering(50.0);
    let c = cmd(&[0.95; 4]);
    let mut last = None;
    for _ in 0..600 {
        sim.step(&c);
        if let Some(g) = sim.sensors().gps {
            last = Some((g, sim.truth()));
        }
    }
    let (g, t) = last.expect("GPS samples at 5 Hz");
    // Climbing at ≈ 20 m/s² through 20/(s + 20): the filtered velocity trails by a·(1/20) s.
    let lag = g.vel_ned_mps.z - t.vel_ned_mps.z;
    assert!((lag - 1.0).abs() < 0.3, "lag {lag}");
    assert_eq!((g.fix_type, g.satellites), (3, 10));
    assert!((g.alt_msl_m - (50.0 + t.alt_m())).abs() < 0.5);
}

#[test]
fn identified_feisi_frames_hover_at_their_static_fit_commands() {
    use rflysat::sim::reference_frames::{feisi_x200, feisi_x450};
    // Drafts' derived values: FS-X200 0.277, FS-X450 0.272 (T = aT·u + bT per rotor).
    for (frame, expect) in [(feisi_x200(), 0.277), (feisi_x450(), 0.272)] {
        let mut sim = Simulator::new_at(
            &frame,
            &Site::default(),
            &Rates::default(),
            1,
            InitialState::hovering_at(10.0),
        )
        .unwrap();
        let g = sim.env().gravity_mps2(10.0);
        let (a_t, b_t) = match frame.motor {
            rflysat::frame::MotorModel::StaticLinearThrust { a_t_n, b_t_n, .. } => (a_t_n, b_t_n),
            _ => unreachable!("static fits"),
        };
        let analytic = (frame.mass_kg * g / 4.0 - b_t) / a_t;
        // The battery's sag under load raises the command a little above the ideal fit.
        let u = sim.hover_throttle();
        assert!(
            (analytic - expect).abs() < 0.002,
            "{} fit {analytic}",
            frame.name
        );
        assert!(
            u >= analytic && u < analytic * 1.05,
            "{} hover {u}",
            frame.name
        );
        let c = cmd(&[u; 4]);
        for _ in 0..1000 {
            sim.step(&c);
        }
        assert!(
            sim.truth().vel_ned_mps.norm() < 0.02,
            "{} drifts",
            frame.name
        );
    }
}

/// `motion_truth` (what the flight loop reads at every step) agrees bit for bit with `truth`
/// on every field it fills, through a climb, a cut-motor fall, the impact and rest on the
/// ground; the fields it leaves out are NaN, not stale values.
#[test]
fn motion_truth_is_truth_bit_for_bit_through_a_fall_and_the_ground_contact() {
    let mut sim = hovering(3.0);
    let bits = |v: &Vector3<f64>| v.map(f64::to_bits);
    let mut on_ground_steps = 0;
    let mut airborne_steps = 0;
    for k in 0..4000 {
        let c = if k < 500 {
            cmd(&[0.6; 4])
        } else {
            cmd(&[0.0, 0.3, 0.0, 0.3])
        };
        sim.step(&c);
        let (m, t) = (sim.motion_truth(), sim.truth());
        assert_eq!(m.t_s.to_bits(), t.t_s.to_bits(), "step {k}");
        assert_eq!(bits(&m.pos_ned_m), bits(&t.pos_ned_m), "step {k}");
        assert_eq!(bits(&m.vel_ned_mps), bits(&t.vel_ned_mps), "step {k}");
        assert_eq!(bits(&m.rates_radps), bits(&t.rates_radps), "step {k}");
        assert_eq!(bits(&m.wind_ned_mps), bits(&t.wind_ned_mps), "step {k}");
        assert_eq!(
            m.att.coords.map(f64::to_bits),
            t.att.coords.map(f64::to_bits),
            "step {k}"
        );
        assert_eq!(m.motor_cmd.map(f64::to_bits), t.motor_cmd.map(f64::to_bits));
        assert_eq!(
            (m.motor_count, m.mass_kg.to_bits()),
            (t.motor_count, t.mass_kg.to_bits())
        );
        assert_eq!(m.on_ground, t.on_ground, "step {k}");
        assert!(m.specific_force_mps2.iter().all(|x| x.is_nan()));
        assert!(m.battery_v.is_nan() && m.battery_soc.is_nan());
        assert!(m.rotor_speed_radps.iter().all(|x| x.is_nan()));
        if t.on_ground {
            on_ground_steps += 1;
        } else {
            airborne_steps += 1;
        }
    }
    assert!(
        on_ground_steps > 100 && airborne_steps > 100,
        "the flight must cover both: {on_ground_steps} on the ground, {airborne_steps} airborne"
    );
}
