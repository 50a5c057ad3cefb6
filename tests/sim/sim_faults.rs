//! Every fault kind acts on the model or its sensors as shared/spec/faults.md says, starts and
//! stops at any time, combines with others, and its effect check reports what it did.

use nalgebra::Vector3;
use rflysat::basics::math;
use rflysat::case::{Rates, Site};
use rflysat::fault::EffectCheck;
use rflysat::fault::{BaroFault, FaultKind, NoiseModel, Sensor};
use rflysat::signals::{ActuatorCommand, SensorFrame};
use rflysat::sim::reference_frames::{feisi_x200, rflysim_quadx};
use rflysat::sim::{InitialState, Simulator, gain_scale};

fn hovering(seed: u64) -> Simulator {
    Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        seed,
        InitialState::hovering_at(50.0),
    )
    .unwrap()
}

fn hover_cmd(sim: &Simulator) -> ActuatorCommand {
    let mut c = ActuatorCommand::disarmed(sim.motor_count());
    c.armed = true;
    let u = sim.hover_throttle();
    for m in c.motors.iter_mut().take(sim.motor_count()) {
        *m = u;
    }
    c
}

/// Flies `steps` physics steps at the hover command, sampling the sensors every step.
fn fly(sim: &mut Simulator, steps: usize) -> Vec<SensorFrame> {
    let c = hover_cmd(sim);
    (0..steps)
        .map(|_| {
            sim.step(&c);
            sim.sensors()
        })
        .collect()
}

fn check_of(sim: &Simulator, slot: usize, kind: &str) -> EffectCheck {
    sim.effect_checks()
        .into_iter()
        .find(|c| c.slot == slot && c.kind == kind)
        .unwrap_or_else(|| panic!("no effect check for slot {slot} {kind}"))
}

/// Standard deviation per axis of a set of vectors.
fn std3(v: &[Vector3<f64>]) -> Vector3<f64> {
    let n = v.len() as f64;
    let mean = v.iter().sum::<Vector3<f64>>() / n;
    (v.iter()
        .map(|x| (x - mean).component_mul(&(x - mean)))
        .sum::<Vector3<f64>>()
        / (n - 1.0))
        .map(f64::sqrt)
}

fn accels(frames: &[SensorFrame]) -> Vec<Vector3<f64>> {
    frames
        .iter()
        .filter_map(|f| f.imu.map(|i| i.accel_mps2))
        .collect()
}

#[test]
fn accel_noise_gain_5_raises_the_accel_std_by_21() {
    let mut nominal = hovering(5);
    let base = std3(&accels(&fly(&mut nominal, 4000)));
    let mut sim = hovering(5);
    sim.inject(
        0,
        &FaultKind::AccelNoise {
            noise: NoiseModel::Gain { gain: 5.0 },
        },
    );
    let faulted = std3(&accels(&fly(&mut sim, 4000)));
    let expect = gain_scale(0.2, 5.0);
    assert_eq!(expect, (0.2 + 0.8 * 5.0) / 0.2);
    // Uniform ±(0.1, 0.1, 0.2) has std (0.058, 0.058, 0.115); 1300 independent draws → ±5 %.
    let ratio = faulted.norm() / base.norm();
    assert!(
        (ratio / expect - 1.0).abs() < 0.08,
        "ratio {ratio} vs {expect}"
    );
    let c = check_of(&sim, 0, "accel_noise");
    assert!(
        c.effective && (c.metric / expect - 1.0).abs() < 0.08,
        "{c:?}"
    );
}

#[test]
fn accel_gaussian_noise_adds_its_variance_on_its_axis() {
    let mut sim = hovering(6);
    sim.inject(
        0,
        &FaultKind::AccelNoise {
            noise: NoiseModel::Gaussian {
                mean: [0.0; 3],
                variance: [50.0, 0.0, 0.0],
            },
        },
    );
    let s = std3(&accels(&fly(&mut sim, 4000)));
    assert!((s.x - 50f64.sqrt()).abs() < 0.4, "x std {}", s.x);
    assert!(s.y < 0.1, "y untouched {}", s.y);
}

#[test]
fn accel_bias_offsets_the_accelerometer() {
    let mut sim = hovering(7);
    sim.inject(
        2,
        &FaultKind::AccelBias {
            bias_mps2: [40.0, 0.0, 0.0],
        },
    );
    let a = accels(&fly(&mut sim, 1000));
    let mean_x = a.iter().map(|v| v.x).sum::<f64>() / a.len() as f64;
    assert!((mean_x - 40.0).abs() < 0.05, "{mean_x}");
    let c = check_of(&sim, 2, "accel_bias");
    assert!(c.effective && (c.metric - 40.0).abs() < 0.05, "{c:?}");
}

#[test]
fn gyro_noise_and_bias_act_on_the_gyro() {
    let mut sim = hovering(8);
    sim.inject(
        0,
        &FaultKind::GyroNoise {
            noise: NoiseModel::Gain { gain: 5.0 },
        },
    );
    sim.inject(
        1,
        &FaultKind::GyroBias {
            bias_radps: [0.0, 0.0, 0.1],
        },
    );
    let frames = fly(&mut sim, 4000);
    let g: Vec<_> = frames
        .iter()
        .filter_map(|f| f.imu.map(|i| i.gyro_radps))
        .collect();
    let s = std3(&g);
    // ±0.01·21 uniform: std 0.121 per axis.
    assert!((s.x / (0.21 / 3f64.sqrt()) - 1.0).abs() < 0.08, "{}", s.x);
    let mean_z = g.iter().map(|v| v.z).sum::<f64>() / g.len() as f64;
    assert!((mean_z - 0.1).abs() < 0.01);
    assert!(check_of(&sim, 0, "gyro_noise").effective);
    assert!(check_of(&sim, 1, "gyro_bias").effective);
}

#[test]
fn mag_noise_gain_scales_the_magnetometer_noise() {
    let mut sim = hovering(9);
    let before = fly(&mut sim, 2000);
    sim.inject(0, &FaultKind::MagNoise { gain: 10.0 });
    let after = fly(&mut sim, 2000);
    let m = |f: &[SensorFrame]| {
        std3(
            &f.iter()
                .filter_map(|s| s.mag.map(|m| m.field_gauss))
                .collect::<Vec<_>>(),
        )
    };
    let r = m(&after).norm() / m(&before).norm();
    assert!((r / gain_scale(0.2, 10.0) - 1.0).abs() < 0.15, "ratio {r}");
    let c = check_of(&sim, 0, "mag_noise");
    assert!(c.effective, "{c:?}");
}

#[test]
fn the_field_is_the_sites_and_turns_with_the_vehicle() {
    let mut sim = hovering(9);
    let f = fly(&mut sim, 20);
    let b = f.iter().find_map(|s| s.mag).unwrap().field_gauss;
    let ned = sim.env().mag_ned_gauss;
    assert!(
        (b - ned).norm() < 0.01,
        "level, heading north: body field = NED field"
    );
}

#[test]
fn baro_noise_amplitude_and_dynamic_pressure_move_the_pressure_altitude() {
    let mut sim = hovering(10);
    sim.inject(
        0,
        &FaultKind::BaroNoise {
            fault: BaroFault::Noise { amplitude_m: 2.0 },
        },
    );
    let frames = fly(&mut sim, 3000);
    let alts: Vec<f64> = frames
        .iter()
        .filter_map(|f| f.baro.map(|b| b.pressure_alt_m))
        .collect();
    let n = alts.len() as f64;
    let mean = alts.iter().sum::<f64>() / n;
    let std = (alts.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!((mean - 100.0).abs() < 0.5, "site 50 m + 50 m: {mean}");
    assert!((std / (2.0 / 3f64.sqrt()) - 1.0).abs() < 0.15, "std {std}");
    assert!(check_of(&sim, 0, "baro_noise").effective);

    // Dynamic pressure needs airspeed: a 10 m/s wind raises the pressure → reads lower.
    let mut sim = hovering(10);
    sim.inject(
        0,
        &FaultKind::WindConstant {
            wind_ned_mps: [10.0, 0.0, 0.0],
        },
    );
    sim.inject(
        1,
        &FaultKind::BaroNoise {
            fault: BaroFault::DynamicPressure { coefficient: 1.0 },
        },
    );
    let frames = fly(&mut sim, 200);
    let b = frames.iter().rev().find_map(|f| f.baro).unwrap();
    let t = sim.truth();
    let q = 0.5 * 1.2 * 100.0; // ½ρV², ≈ 60 Pa ≈ 5 m
    assert!(
        b.pressure_alt_m < 50.0 + t.alt_m() - 0.6 * q / 12.0,
        "{}",
        b.pressure_alt_m
    );
    assert!(check_of(&sim, 1, "baro_noise").effective);
}

#[test]
fn gps_noise_gain_and_degraded_fix_change_what_the_receiver_reports() {
    let mut sim = hovering(11);
    sim.inject(0, &FaultKind::GpsNoise { gain: 20.0 });
    sim.inject(
        0,
        &FaultKind::GpsDegraded {
            fix_type: 3,
            satellites: 5,
        },
    );
    let frames = fly(&mut sim, 20_000);
    let gps: Vec<_> = frames.iter().filter_map(|f| f.gps).collect();
    assert!(
        (gps.len() as i64 - 100).abs() <= 1,
        "5 Hz for 20 s: {}",
        gps.len()
    );
    assert!(gps.iter().all(|g| g.fix_type == 3 && g.satellites == 5));
    let c = check_of(&sim, 0, "gps_noise");
    assert!(
        c.effective && (c.metric / gain_scale(0.3, 20.0) - 1.0).abs() < 0.3,
        "{c:?}"
    );
    let c = check_of(&sim, 0, "gps_degraded");
    assert!(c.effective && c.metric >= 99.0, "{c:?}");
    assert!(gps[50].eph_m > 0.3 * 40.0);
}

#[test]
fn gps_without_satellites_reports_no_accuracy() {
    let mut sim = hovering(12);
    sim.inject(
        0,
        &FaultKind::GpsDegraded {
            fix_type: 0,
            satellites: 0,
        },
    );
    let g = fly(&mut sim, 1000)
        .iter()
        .rev()
        .find_map(|f| f.gps)
        .unwrap();
    assert_eq!((g.fix_type, g.satellites), (0, 0));
    assert_eq!(g.eph_m, 99.99);
}

#[test]
fn sensor_dropout_removes_samples_for_its_duration_then_they_return() {
    let mut sim = hovering(13);
    fly(&mut sim, 1000);
    sim.inject(
        0,
        &FaultKind::SensorDropout {
            sensor: Sensor::Gps,
            duration_s: Some(1.0),
        },
    );
    let during = fly(&mut sim, 990);
    assert!(during.iter().all(|f| f.gps.is_none()));
    assert!(
        during
            .iter()
            .all(|f| f.baro.is_some() || f.time_us % 10_000 != 0)
    );
    let after = fly(&mut sim, 1000);
    assert!(after.iter().filter(|f| f.gps.is_some()).count() >= 4);
    let c = check_of(&sim, 0, "sensor_dropout");
    assert!(c.effective && c.metric == 5.0, "{c:?}");
}

#[test]
fn a_stuck_sensor_repeats_its_value_until_cleared() {
    let mut sim = hovering(14);
    fly(&mut sim, 100);
    sim.inject(
        0,
        &FaultKind::SensorStuck {
            sensor: Sensor::Accel,
        },
    );
    let a = accels(&fly(&mut sim, 500));
    assert!(a.windows(2).all(|w| w[0] == w[1]));
    sim.clear(0);
    let b = accels(&fly(&mut sim, 100));
    assert!(b.windows(2).any(|w| w[0] != w[1]));
    assert!(check_of(&sim, 0, "sensor_stuck").effective);
}

#[test]
fn motor_efficiency_scales_the_command_before_the_motor_law() {
    let mut sim = hovering(15);
    let uh = sim.hover_throttle();
    sim.inject(
        0,
        &FaultKind::MotorEfficiency {
            efficiency: vec![0.5, 1.0, 1.0, 1.0],
        },
    );
    fly(&mut sim, 300);
    let t = sim.truth();
    let expect = 842.1 * 0.5 * uh + 22.83;
    assert!(
        (t.rotor_speed_radps[0] - expect).abs() < 0.5,
        "{}",
        t.rotor_speed_radps[0]
    );
    assert!((t.rotor_speed_radps[1] - 469.94).abs() < 0.5);
    assert!((t.motor_cmd[0] - 0.5 * uh).abs() < 1e-12);
    let c = check_of(&sim, 0, "motor_efficiency");
    assert!(c.effective && c.metric > 0.4, "{c:?}");
    assert!(c.evidence.contains("motor 1"), "{}", c.evidence);
}

#[test]
fn a_nominal_efficiency_list_is_reported_as_not_effective() {
    let mut sim = hovering(15);
    sim.inject(
        0,
        &FaultKind::MotorEfficiency {
            efficiency: vec![1.0; 4],
        },
    );
    sim.inject(
        1,
        &FaultKind::AccelNoise {
            noise: NoiseModel::Gain { gain: 0.0 },
        },
    );
    fly(&mut sim, 500);
    assert!(!check_of(&sim, 0, "motor_efficiency").effective);
    assert!(!check_of(&sim, 1, "accel_noise").effective);
}

#[test]
fn a_stuck_motor_ignores_its_command() {
    let mut sim = hovering(16);
    sim.inject(
        0,
        &FaultKind::MotorStuck {
            motor: 2,
            command: 0.8,
        },
    );
    fly(&mut sim, 300);
    let t = sim.truth();
    assert!((t.rotor_speed_radps[1] - (842.1 * 0.8 + 22.83)).abs() < 0.5);
    assert!(check_of(&sim, 0, "motor_stuck").effective);
}

#[test]
fn prop_damage_scales_rotor_speed_and_vibrates() {
    let mut sim = hovering(17);
    fly(&mut sim, 200);
    let calm = std3(
        &(0..200)
            .map(|_| {
                sim.step(&hover_cmd(&sim));
                sim.truth().specific_force_mps2
            })
            .collect::<Vec<_>>(),
    );
    sim.inject(
        0,
        &FaultKind::PropDamage {
            factor: vec![1.0, 1.0, 0.8, 1.0],
            vibration: true,
        },
    );
    let c = hover_cmd(&sim);
    let mut sf = Vec::new();
    for _ in 0..200 {
        sim.step(&c);
        sf.push(sim.truth().specific_force_mps2);
    }
    let t = sim.truth();
    assert!((t.rotor_speed_radps[2] / t.rotor_speed_radps[0] - 0.8).abs() < 1e-9);
    let shaky = std3(&sf);
    assert!(
        shaky.xy().norm() > 10.0 * calm.xy().norm() + 0.1,
        "vibration {shaky} vs {calm}"
    );
    let e = check_of(&sim, 0, "prop_damage");
    assert!(
        e.effective && (e.metric - (1.0 - 0.64)).abs() < 0.01,
        "{e:?}"
    );
}

#[test]
fn battery_power_off_stops_every_motor() {
    let mut sim = hovering(18);
    sim.inject(0, &FaultKind::BatteryPowerOff);
    fly(&mut sim, 500);
    let t = sim.truth();
    assert!(t.rotor_speed_radps[..4].iter().all(|w| *w < 1e-3));
    assert_eq!(t.battery_v, 0.0);
    assert!(check_of(&sim, 0, "battery_power_off").effective);
    sim.clear(0);
    fly(&mut sim, 300);
    assert!(
        sim.truth().rotor_speed_radps[0] > 400.0,
        "power back after clear"
    );
}

#[test]
fn battery_low_voltage_scales_every_command() {
    let mut sim = hovering(19);
    let uh = sim.hover_throttle();
    sim.inject(0, &FaultKind::BatteryLowVoltage { ratio: 0.8 });
    fly(&mut sim, 10);
    let t = sim.truth();
    assert!((t.motor_cmd[3] - 0.8 * uh).abs() < 1e-12);
    assert!((t.battery_v - 0.8 * 16.8).abs() < 1e-9);
    let c = check_of(&sim, 0, "battery_low_voltage");
    assert!(c.effective && (c.metric - 0.2).abs() < 1e-9, "{c:?}");
}

#[test]
fn battery_custom_hover_time_and_low_capacity_discharge_the_rflysim_battery() {
    let mut sim = hovering(20);
    sim.inject(0, &FaultKind::BatteryCustomHoverTime { minutes: 1.0 });
    fly(&mut sim, 30_000);
    let t = sim.truth();
    assert!((t.battery_soc - 0.5).abs() < 1e-3, "{}", t.battery_soc);
    assert!(
        (t.battery_v / 4.0 - 3.64).abs() < 0.01,
        "curve at d = 0.5: {}",
        t.battery_v
    );
    assert!(check_of(&sim, 0, "battery_custom_hover_time").effective);

    let mut sim = hovering(20);
    sim.inject(0, &FaultKind::BatteryLowCapacity { ratio: 0.5 });
    fly(&mut sim, 10_000);
    let soc = sim.truth().battery_soc;
    assert!(soc < 0.995 && soc > 0.97, "{soc}");
    assert!(check_of(&sim, 0, "battery_low_capacity").effective);
}

#[test]
fn the_equivalent_circuit_sags_and_drains_and_low_capacity_cuts_the_charge() {
    let frame = feisi_x200();
    let mut sim = Simulator::new_at(
        &frame,
        &Site::default(),
        &Rates::default(),
        1,
        InitialState::hovering_at(10.0),
    )
    .unwrap();
    fly(&mut sim, 1000);
    let t = sim.truth();
    assert!(t.battery_v < 16.8 && t.battery_v > 15.5, "{}", t.battery_v);
    assert!(sim.battery_current_a() > 1.0, "{}", sim.battery_current_a());
    let soc0 = t.battery_soc;
    sim.inject(0, &FaultKind::BatteryLowCapacity { ratio: 0.3 });
    fly(&mut sim, 10);
    assert!((sim.truth().battery_soc - 0.3 * soc0).abs() < 0.01);
    let c = check_of(&sim, 0, "battery_low_capacity");
    assert!(c.effective, "{c:?}");
}

#[test]
fn load_drop_removes_mass_at_once_and_clamps_at_95_percent() {
    let mut sim = hovering(21);
    let u0 = sim.hover_throttle();
    sim.inject(0, &FaultKind::LoadDrop { fraction: 0.3 });
    fly(&mut sim, 2);
    assert!((sim.truth().mass_kg - 0.7 * 1.515).abs() < 1e-12);
    assert!(sim.hover_throttle() < u0);
    let c = check_of(&sim, 0, "load_drop");
    assert!(c.effective && (c.metric - 0.3 * 1.515).abs() < 1e-9);
    sim.inject(0, &FaultKind::LoadDrop { fraction: 1.5 });
    fly(&mut sim, 2);
    assert!((sim.truth().mass_kg - 0.05 * 1.515).abs() < 1e-12);
}

#[test]
fn load_leak_loses_mass_linearly_until_its_fraction_is_gone() {
    let mut sim = hovering(22);
    sim.inject(
        0,
        &FaultKind::LoadLeak {
            fraction: 0.2,
            rate_per_s: 0.5,
        },
    );
    fly(&mut sim, 1000);
    let m = sim.truth().mass_kg;
    assert!((m - 1.515 * (1.0 - 0.2 * 0.5 * 1.0)).abs() < 0.002, "{m}");
    fly(&mut sim, 2000);
    assert!((sim.truth().mass_kg - 0.8 * 1.515).abs() < 1e-9);
    assert!(check_of(&sim, 0, "load_leak").effective);
}

#[test]
fn load_shift_moves_the_cg_and_pitches_the_vehicle_by_the_gravity_moment() {
    let mut sim = hovering(23);
    sim.inject(
        0,
        &FaultKind::LoadShift {
            fraction: 0.2,
            offset_arm: [1.0, 0.0, 0.0],
        },
    );
    let q0 = sim.truth().rates_radps.y;
    fly(&mut sim, 1);
    let qdot = (sim.truth().rates_radps.y - q0) / 0.001;
    // CG 0.2·0.225 m forward; thrust at the geometric centre pitches the nose down.
    let d: f64 = 0.225;
    let jyy = 0.0219 + 1.515 * 0.2 * 0.8 * d * d;
    let expect = -(0.2 * d) * 1.515 * sim.env().gravity_mps2(50.0) / jyy;
    assert!((qdot / expect - 1.0).abs() < 0.03, "{qdot} vs {expect}");
    let c = check_of(&sim, 0, "load_shift");
    assert!(c.effective && (c.metric - 0.045).abs() < 1e-9);
}

#[test]
fn constant_wind_blows_the_vehicle_downwind() {
    let mut sim = hovering(24);
    sim.inject(
        0,
        &FaultKind::WindConstant {
            wind_ned_mps: [3.0, 4.0, 0.0],
        },
    );
    fly(&mut sim, 2000);
    let t = sim.truth();
    assert_eq!(t.wind_ned_mps, Vector3::new(3.0, 4.0, 0.0));
    assert!(
        t.vel_ned_mps.x > 0.2 && t.vel_ned_mps.y > 0.2,
        "{}",
        t.vel_ned_mps
    );
    let c = check_of(&sim, 0, "wind_constant");
    assert!(c.effective && (c.metric - 5.0).abs() < 1e-9);
    sim.clear(0);
    fly(&mut sim, 1);
    assert_eq!(sim.truth().wind_ned_mps, Vector3::zeros());
}

#[test]
fn gusts_turbulence_and_shear_put_wind_at_the_vehicle() {
    let mut sim = hovering(25);
    sim.inject(
        0,
        &FaultKind::WindGust {
            peak_mps: 15.0,
            gusts_per_min: 30.0,
        },
    );
    fly(&mut sim, 5000);
    let c = check_of(&sim, 0, "wind_gust");
    assert!(c.effective && c.metric > 10.0, "{c:?}");

    let mut sim = hovering(25);
    sim.inject(0, &FaultKind::WindTurbulence { scale: 1.0 });
    fly(&mut sim, 3000);
    assert!(check_of(&sim, 0, "wind_turbulence").effective);

    let mut sim = hovering(25);
    sim.inject(
        0,
        &FaultKind::WindShear {
            w6_mps: 5.0,
            direction_deg: 90.0,
            scale: 1.0,
        },
    );
    fly(&mut sim, 1);
    let w = sim.truth().wind_ned_mps;
    let z0 = 0.15 * 0.3048;
    let expect = 5.0 * math::ln(50.0f64 / z0) / math::ln(6.0f64 / z0);
    assert!(w.x.abs() < 1e-9 && (w.y - expect).abs() < 0.01, "{w}");
    assert!(check_of(&sim, 0, "wind_shear").effective);
}

#[test]
fn airspeed_noise_perturbs_the_air_relative_velocity_only_when_there_is_airspeed() {
    let mut sim = hovering(26);
    sim.inject(0, &FaultKind::AirspeedNoise { gain: 0.5 });
    fly(&mut sim, 1000);
    assert!(
        !check_of(&sim, 0, "airspeed_noise").effective,
        "no airspeed at hover in still air"
    );
    sim.inject(
        1,
        &FaultKind::WindConstant {
            wind_ned_mps: [8.0, 0.0, 0.0],
        },
    );
    fly(&mut sim, 1000);
    let c = check_of(&sim, 0, "airspeed_noise");
    assert!(c.effective && c.metric > 1.0, "{c:?}");
}

#[test]
fn link_loss_changes_nothing_physical_and_has_no_vehicle_check() {
    let mut a = hovering(27);
    let mut b = hovering(27);
    b.inject(
        0,
        &FaultKind::LinkLoss {
            duration_s: Some(1.0),
        },
    );
    let fa = fly(&mut a, 1500);
    let fb = fly(&mut b, 1500);
    assert_eq!(fa, fb);
    assert_eq!(a.truth(), b.truth());
    assert!(b.effect_checks().is_empty());
}

#[test]
fn several_faults_act_together_and_each_stops_when_cleared() {
    let motor = FaultKind::MotorEfficiency {
        efficiency: vec![0.9, 1.0, 1.0, 1.0],
    };
    let wind = FaultKind::WindConstant {
        wind_ned_mps: [0.0, 2.0, 0.0],
    };
    let mut sim = hovering(28);
    // The twin has the same physical faults but no accelerometer fault.
    let mut twin = hovering(28);
    sim.inject(0, &motor);
    sim.inject(
        1,
        &FaultKind::AccelNoise {
            noise: NoiseModel::Gain { gain: 5.0 },
        },
    );
    sim.inject(2, &wind);
    twin.inject(0, &motor);
    twin.inject(2, &wind);
    let noisy = accels(&fly(&mut sim, 1000));
    let calm = accels(&fly(&mut twin, 1000));
    assert!(noisy.iter().zip(&calm).all(|(a, b)| a != b));
    sim.clear(1);
    let after = accels(&fly(&mut sim, 1000));
    let twin_after = accels(&fly(&mut twin, 1000));
    assert_eq!(
        after, twin_after,
        "accel noise gone after clear, physics untouched"
    );
    assert_eq!(sim.truth().wind_ned_mps.y, 2.0);
    assert!(sim.truth().rotor_speed_radps[0] < sim.truth().rotor_speed_radps[1]);
    let checks = sim.effect_checks();
    assert_eq!(checks.len(), 3);
    assert!(checks.iter().all(|c| c.effective), "{checks:?}");
    assert!(
        checks[1].evidence.contains("0.000–1.000 s"),
        "{}",
        checks[1].evidence
    );
}

#[test]
fn non_finite_fault_parameters_neither_panic_nor_poison_the_state() {
    let nan = f64::NAN;
    let mut sim = hovering(29);
    let kinds = [
        FaultKind::MotorEfficiency {
            efficiency: vec![nan, f64::INFINITY],
        },
        FaultKind::MotorStuck {
            motor: 9,
            command: nan,
        },
        FaultKind::PropDamage {
            factor: vec![nan],
            vibration: true,
        },
        FaultKind::BatteryLowVoltage { ratio: nan },
        FaultKind::LoadShift {
            fraction: nan,
            offset_arm: [nan, 1.0, 0.0],
        },
        FaultKind::LoadLeak {
            fraction: nan,
            rate_per_s: nan,
        },
        FaultKind::WindConstant {
            wind_ned_mps: [nan, 1.0, 0.0],
        },
        FaultKind::WindGust {
            peak_mps: nan,
            gusts_per_min: 0.0,
        },
        FaultKind::AccelNoise {
            noise: NoiseModel::Gaussian {
                mean: [nan; 3],
                variance: [nan; 3],
            },
        },
        FaultKind::GpsNoise { gain: nan },
        FaultKind::SensorDropout {
            sensor: Sensor::Mag,
            duration_s: Some(nan),
        },
    ];
    for (slot, k) in kinds.iter().enumerate() {
        sim.inject(slot, k);
    }
    let frames = fly(&mut sim, 500);
    let t = sim.truth();
    assert!(
        t.pos_ned_m
            .iter()
            .chain(t.vel_ned_mps.iter())
            .all(|x| x.is_finite())
    );
    assert!(t.mass_kg.is_finite() && t.battery_v.is_finite());
    assert!(
        frames
            .iter()
            .filter_map(|f| f.imu)
            .all(|i| i.accel_mps2.iter().all(|a| a.is_finite()))
    );
    assert!(
        sim.effect_checks().iter().all(|c| c.metric.is_finite()),
        "{:?}",
        sim.effect_checks()
    );
}
