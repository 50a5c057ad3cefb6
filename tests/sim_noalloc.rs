//! The step loop allocates nothing: physics, sensors, winds, faults and their effect monitors
//! run on fixed-size state (allocation happens only in `new`, `inject` and `effect_checks`);
//! so does the built-in autopilot's update with either estimator.

use rflysat::autopilot::eskf::EstimatorGroup;
use rflysat::autopilot::{ApCommand, Autopilot, AutopilotParams};
use rflysat::case::{Rates, Site};
use rflysat::fault::{FaultKind, NoiseModel, Sensor};
use rflysat::signals::ActuatorCommand;
use rflysat::sim::reference_frames::rflysim_quadx;
use rflysat::sim::{InitialState, Simulator};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations made by the current thread.
struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_and_sampling_with_faults_active_does_not_allocate() {
    let mut sim = Simulator::new_at(
        &rflysim_quadx(),
        &Site::default(),
        &Rates::default(),
        1,
        InitialState::hovering_at(30.0),
    )
    .unwrap();
    let kinds = [
        FaultKind::WindGust {
            peak_mps: 5.0,
            gusts_per_min: 30.0,
        },
        FaultKind::WindTurbulence { scale: 1.0 },
        FaultKind::AccelNoise {
            noise: NoiseModel::Gain { gain: 5.0 },
        },
        FaultKind::PropDamage {
            factor: vec![1.0, 0.9],
            vibration: true,
        },
        FaultKind::LoadLeak {
            fraction: 0.1,
            rate_per_s: 0.1,
        },
        FaultKind::SensorDropout {
            sensor: Sensor::Gps,
            duration_s: Some(0.5),
        },
        FaultKind::BatteryCustomHoverTime { minutes: 5.0 },
    ];
    for (slot, k) in kinds.iter().enumerate() {
        sim.inject(slot, k);
    }
    let mut cmd = ActuatorCommand::disarmed(4);
    cmd.armed = true;
    cmd.motors[..4].fill(sim.hover_throttle());
    let before = ALLOCS.with(|c| c.get());
    for _ in 0..5000 {
        sim.step(&cmd);
        let _ = sim.sensors();
        let _ = sim.truth();
        let _ = sim.hover_throttle();
    }
    let after = ALLOCS.with(|c| c.get());
    assert_eq!(after - before, 0, "allocations in the step loop");
    assert_eq!(sim.effect_checks().len(), kinds.len());
}

#[test]
fn the_built_in_autopilot_updates_without_allocating_with_either_estimator() {
    for group in [EstimatorGroup::Complementary, EstimatorGroup::Eskf] {
        let frame = rflysim_quadx();
        let rates = Rates::default();
        let mut sim = Simulator::new_at(
            &frame,
            &Site::default(),
            &rates,
            1,
            InitialState::hovering_at(30.0),
        )
        .unwrap();
        sim.inject(
            0,
            &FaultKind::AccelNoise {
                noise: NoiseModel::Gain { gain: 5.0 },
            },
        );
        let mut prm = AutopilotParams::for_frame(&frame, &rates, 9.80665);
        prm.estimator_group = group;
        let mut ap = Autopilot::new(&frame, prm);
        let mut cmd = ActuatorCommand::disarmed(4);
        for i in 0..2000 {
            sim.step(&cmd);
            cmd = ap.update(&sim.sensors());
            if i == 1000 {
                ap.command(ApCommand::Arm).expect("arms");
                ap.command(ApCommand::Takeoff { alt_m: 5.0 })
                    .expect("takes off");
            }
        }
        let before = ALLOCS.with(|c| c.get());
        for _ in 0..5000 {
            sim.step(&cmd);
            cmd = ap.update(&sim.sensors());
        }
        let after = ALLOCS.with(|c| c.get());
        assert_eq!(
            after - before,
            0,
            "{group:?}: allocations in the update loop"
        );
        assert!(ap.status().armed, "{group:?}");
    }
}
