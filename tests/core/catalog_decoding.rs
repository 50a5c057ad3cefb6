//! Fault catalogs as a specification: every shipped entry decodes, the paper/data-set
//! conventions hold, and the 2022-code catalog differs where the sources conflict.

use rflysat::fault::{Catalog, FaultId, FaultKind, NoiseModel};
use std::path::Path;

fn catalog(name: &str) -> Catalog {
    Catalog::builtin(name).unwrap_or_else(|| panic!("built-in catalog {name} missing or invalid"))
}

#[test]
fn every_entry_of_every_shipped_catalog_decodes_its_sample_parameters() {
    for name in Catalog::builtin_names() {
        let c = catalog(name);
        assert!(
            c.entries.len() >= 19,
            "{name} has {} entries",
            c.entries.len()
        );
        for e in &c.entries {
            let (kinds, entry) = c
                .decode(e.id, &e.decoder.sample_floats())
                .unwrap_or_else(|m| panic!("{name} {}: {m}", e.id));
            assert_eq!(entry.id, e.id);
            assert!(!kinds.is_empty());
            assert_eq!(kinds[0].name(), e.kind, "{name} {}", e.id);
            assert!((0.0..1.0).contains(&e.penalty_k));
            assert_eq!(e.hex, e.id.hex());
            assert!(!e.params.is_empty() || kinds[0] == FaultKind::BatteryPowerOff);
        }
    }
}

#[test]
fn the_shipped_catalog_files_are_the_embedded_ones() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fault-catalog");
    for name in Catalog::builtin_names() {
        let from_file = Catalog::load(&dir.join(format!("{name}.yaml"))).expect("loads");
        assert_eq!(from_file, catalog(name));
    }
}

#[test]
fn motor_fault_lists_motors_in_order_and_leaves_the_rest_nominal() {
    let c = catalog("rflysim-default");
    let (k, _) = c.decode(FaultId(123450), &[1.0, 0.8]).unwrap();
    assert_eq!(
        k,
        vec![FaultKind::MotorEfficiency {
            efficiency: vec![1.0, 0.8]
        }]
    );
    let (k, _) = c.decode("1E23A".parse().unwrap(), &[0.0]).unwrap();
    assert_eq!(
        k,
        vec![FaultKind::MotorEfficiency {
            efficiency: vec![0.0]
        }]
    );
}

#[test]
fn propeller_fault_sets_unlisted_rotors_to_zero_as_rflysim_does() {
    let c = catalog("rflysim-default");
    let (k, _) = c.decode(FaultId(123451), &[1.0, 0.5]).unwrap();
    assert_eq!(
        k,
        vec![FaultKind::PropDamage {
            factor: vec![1.0, 0.5, 0.0, 0.0],
            vibration: false
        }]
    );
}

#[test]
fn the_paper_and_the_data_set_share_accelerometer_noise_id_1e298() {
    let c = catalog("rflysim-default");
    let id: FaultId = "1E298".parse().unwrap();
    let (gain, _) = c.decode(id, &[15.0]).unwrap();
    assert_eq!(
        gain,
        vec![FaultKind::AccelNoise {
            noise: NoiseModel::Gain { gain: 15.0 }
        }]
    );
    let (gauss, _) = c.decode(id, &[0.0, 50.0]).unwrap();
    assert_eq!(
        gauss,
        vec![FaultKind::AccelNoise {
            noise: NoiseModel::Gaussian {
                mean: [0.0; 3],
                variance: [50.0, 0.0, 0.0]
            }
        }]
    );
}

#[test]
fn id_123543_is_accelerometer_bias_for_the_paper_and_airspeed_noise_in_the_2022_code() {
    let (paper, e) = catalog("rflysim-default")
        .decode(FaultId(123543), &[40.0])
        .map(|(k, e)| (k, e.fmea.clone()))
        .unwrap();
    assert_eq!(
        paper,
        vec![FaultKind::AccelBias {
            bias_mps2: [40.0, 0.0, 0.0]
        }]
    );
    assert_eq!(
        (e.occurrence, e.detection),
        (Some(4), Some(3)),
        "Table VIII: IMU large bias"
    );
    let (code, _) = catalog("rflysim-2022-code")
        .decode(FaultId(123543), &[2.0])
        .unwrap();
    assert_eq!(code, vec![FaultKind::AirspeedNoise { gain: 2.0 }]);
    let (shear, _) = catalog("rflysim-2022-code")
        .decode(FaultId(123542), &[5.0])
        .unwrap();
    assert!(matches!(shear[0], FaultKind::WindShear { scale, .. } if scale == 5.0));
    let (turb, _) = catalog("rflysim-default")
        .decode(FaultId(123542), &[5.0])
        .unwrap();
    assert_eq!(turb, vec![FaultKind::WindTurbulence { scale: 5.0 }]);
}

#[test]
fn gps_search_star_failure_degrades_the_fix_and_rates_as_satellite_search_failed() {
    let c = catalog("rflysim-default");
    let (k, e) = c.decode(FaultId(123548), &[0.0, 3.0, 5.0]).unwrap();
    assert_eq!(
        k[1],
        FaultKind::GpsDegraded {
            fix_type: 3,
            satellites: 5
        }
    );
    let fmea = e.fmea_for(&k);
    assert_eq!(fmea.failure_mode, "Satellite search failed");
    assert_eq!((fmea.occurrence, fmea.detection), (Some(2), Some(2)));
    let (noise, e) = c.decode(FaultId(123548), &[20.0, 3.0, 10.0]).unwrap();
    assert_eq!(noise, vec![FaultKind::GpsNoise { gain: 20.0 }]);
    assert_eq!(
        e.fmea_for(&noise).failure_mode,
        "Electromagnetic interference"
    );
    // The 2022 model code reads p1 only.
    let (code, _) = catalog("rflysim-2022-code")
        .decode(FaultId(123548), &[0.0, 3.0, 5.0])
        .unwrap();
    assert_eq!(code, vec![FaultKind::GpsNoise { gain: 0.0 }]);
}

#[test]
fn unknown_ids_and_bad_parameters_are_explained() {
    let c = catalog("rflysim-default");
    let e = c.decode(FaultId(999), &[]).unwrap_err();
    assert!(
        e.contains("unknown fault ID 999 (3E7) in catalog `rflysim-default`"),
        "{e}"
    );
    let e = c.decode(FaultId(123540), &[15.0]).unwrap_err();
    assert!(e.contains("expected 2 parameters"), "{e}");
    let e = c.decode(FaultId(123453), &[1.0]).unwrap_err();
    assert!(e.contains("expected 0 parameters"), "{e}");
    let e = c.decode(FaultId(123454), &[f64::NAN]).unwrap_err();
    assert!(e.contains("not a finite number"), "{e}");
}

#[test]
fn a_user_catalog_file_is_checked_with_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("mine.yaml");
    std::fs::write(
        &p,
        "name: mine\ndescription: test\nentries:\n  - id: 1E298\n    name: n\n    subsystem: s\n    kind: accel_noize\n    decoder: {scalar: {}}\n    fmea: {component: IMU, failure_mode: noise}\n",
    )
    .unwrap();
    let e = Catalog::load(&p).unwrap_err();
    assert_eq!(e[0].line, 7);
    assert!(
        e[0].message.contains("did you mean `accel_noise`?"),
        "{}",
        e[0]
    );
    std::fs::write(
        &p,
        std::fs::read_to_string(&p)
            .unwrap()
            .replace("accel_noize", "accel_noise"),
    )
    .unwrap();
    let c = Catalog::load(&p).unwrap();
    assert_eq!(
        c.entries[0].id,
        FaultId(123544),
        "an unquoted 1E298 is the hex ID"
    );
}
