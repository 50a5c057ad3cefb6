//! Frame files as a specification: the shipped frames carry the documented numbers, the
//! loader finds frames by name, and validation rejects nonsense with located errors.

use rflysat::frame::{self, Layout, MotorModel};
use std::path::Path;

#[test]
fn the_shipped_frames_carry_the_documented_parameters() {
    let names = frame::builtin_frame_names();
    assert_eq!(names.len(), 4);
    let d = frame::builtin_frame("rflysim-quadx-default").unwrap();
    assert_eq!(
        (d.mass_kg, d.arm_length_m, d.inertia_kg_m2),
        (1.515, 0.225, [0.0211, 0.0219, 0.0366])
    );
    let p = d.propeller.clone().unwrap();
    assert_eq!(
        (p.ct_n_per_rad2_s2, p.cm_nm_per_rad2_s2),
        (1.681e-5, 2.783e-7)
    );
    // Hover: Ct (Cr u + wb)^2 * 4 = m g gives u = 0.5309 at g = 9.80162.
    if let MotorModel::AffineSpeedFirstOrder {
        cr_rad_s, wb_rad_s, ..
    } = d.motor
    {
        let w = (d.mass_kg * 9.80162 / (4.0 * p.ct_n_per_rad2_s2)).sqrt();
        assert!(((w - wb_rad_s) / cr_rad_s - 0.5309).abs() < 5e-4);
    } else {
        panic!("default frame uses the affine speed law");
    }
    let c = frame::builtin_frame("rflysim-classic-f450").unwrap();
    assert_eq!(c.mass_kg, 1.515);
    let p = c.propeller.clone().unwrap();
    if let MotorModel::AffineSpeedFirstOrder {
        cr_rad_s, wb_rad_s, ..
    } = c.motor
    {
        let w = (c.mass_kg * 9.80162 / (4.0 * p.ct_n_per_rad2_s2)).sqrt();
        assert!(
            ((w - wb_rad_s) / cr_rad_s - 0.628).abs() < 1e-3,
            "data-set hover u 0.628"
        );
    } else {
        panic!("classic frame uses the affine speed law");
    }
    for (name, m, a_t) in [
        ("feisi-fs-x200", 1.0192, 4.0568),
        ("feisi-fs-x450", 1.8446, 10.3223),
    ] {
        let f = frame::builtin_frame(name).unwrap();
        assert_eq!(f.mass_kg, m);
        assert!(matches!(f.motor, MotorModel::StaticLinearThrust { a_t_n, .. } if a_t_n == a_t));
        assert_eq!(f.motor_count(), 4);
    }
}

#[test]
fn the_files_in_frames_match_the_embedded_frames() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("frames");
    for name in frame::builtin_frame_names() {
        let f = frame::load_frame_file(&dir.join(format!("{name}.yaml"))).unwrap();
        assert_eq!(Some(f), frame::builtin_frame(name));
    }
}

#[test]
fn a_campaign_sibling_frames_directory_overrides_the_built_in_frame() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("frames")).unwrap();
    let text =
        include_str!("../../frames/feisi-fs-x200.yaml").replace("mass_kg: 1.0192", "mass_kg: 1.2");
    std::fs::write(dir.path().join("frames/feisi-fs-x200.yaml"), text).unwrap();
    let f = frame::find_frame("feisi-fs-x200", Some(dir.path()))
        .unwrap()
        .unwrap();
    assert_eq!(f.mass_kg, 1.2);
    assert!(
        frame::find_frame("no-such-frame", Some(dir.path()))
            .unwrap()
            .is_none()
    );
    assert!(
        frame::find_frame("../etc/passwd", Some(dir.path()))
            .unwrap()
            .is_none()
    );
}

fn bad(edit: (&str, &str)) -> String {
    let text = include_str!("../../frames/rflysim-quadx-default.yaml").replace(edit.0, edit.1);
    assert_ne!(
        text,
        include_str!("../../frames/rflysim-quadx-default.yaml"),
        "edit {edit:?} did not apply"
    );
    let e = frame::parse_frame_str(&text, Path::new("f.yaml")).unwrap_err();
    e.to_string()
}

#[test]
fn invalid_frames_are_rejected_with_the_field_named() {
    assert!(bad(("mass_kg: 1.515", "mass_kg: -1")).starts_with(
        "f.yaml:8:1: invalid frame `rflysim-quadx-default`: mass_kg must be positive"
    ));
    assert!(
        bad(("{id: 2, angle_deg: 225", "{id: 1, angle_deg: 225")).contains("id 1 appears twice")
    );
    assert!(
        bad(("layout: quad_x ", "layout: hexa_x "))
            .contains("rotors lists 4 rotors but layout HexaX has 6")
    );
    assert!(
        bad(("max_throttle: 0.95", "max_throttle: 0.01")).contains("min_throttle < max_throttle")
    );
    assert!(
        bad((
            "propeller:\n  ct_n_per_rad2_s2: 1.681e-5\n  cm_nm_per_rad2_s2: 2.783e-7\n",
            ""
        ))
        .contains("propeller is required")
    );
    assert!(
        bad(("arm_length_m: 0.225", "arm_lenght_m: 0.225"))
            .contains("did you mean `arm_length_m`?")
    );
    assert!(bad(("angle_deg: 45,", "angle_deg: .nan,")).contains("angle_deg must be finite"));
}

#[test]
fn layouts_generate_their_rotor_tables_and_custom_needs_rotors() {
    let text = include_str!("../../frames/rflysim-quadx-default.yaml");
    let start = text.find("rotors:").unwrap();
    let end = text.find("motor:").unwrap();
    let no_rotors = format!("{}{}", &text[..start], &text[end..]);
    for (layout, n) in [("quad_x", 4), ("hexa_x", 6), ("octa_x", 8)] {
        let t = no_rotors.replace("layout: quad_x", &format!("layout: {layout}"));
        let f = frame::parse_frame_str(&t, Path::new("f.yaml")).unwrap();
        assert_eq!(f.motor_count(), n);
    }
    let t = no_rotors.replace("layout: quad_x", "layout: custom");
    let e = frame::parse_frame_str(&t, Path::new("f.yaml")).unwrap_err();
    assert!(
        e.message
            .contains("rotors must be listed for layout `custom`")
    );
    let f = frame::parse_frame_str(&no_rotors, Path::new("f.yaml")).unwrap();
    assert_eq!(f.layout, Layout::QuadX);
}
