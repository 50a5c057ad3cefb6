//! Frame files: loading `frames/NAME.yaml`, validating a frame, finding frames by name.
//!
//! Search order for a frame named in a campaign: the campaign's sibling `frames/` directory,
//! then `./frames`, then the frames shipped inside the binary, so the binary works from anywhere.

use super::{Frame, Layout, MotorModel};
use crate::basics::diag::Diagnostic;
use crate::basics::yaml;
use std::path::{Path, PathBuf};

/// Most motors a frame may have (RflySim and PX4 mixers handle up to 8).
pub const MAX_MOTORS: usize = 8;

/// The frames shipped in `frames/`, embedded so the binary needs no data directory.
const BUILTIN: &[(&str, &str)] = &[
    (
        "rflysim-quadx-default",
        include_str!("../../frames/rflysim-quadx-default.yaml"),
    ),
    (
        "rflysim-classic-f450",
        include_str!("../../frames/rflysim-classic-f450.yaml"),
    ),
    (
        "feisi-fs-x200",
        include_str!("../../frames/feisi-fs-x200.yaml"),
    ),
    (
        "feisi-fs-x450",
        include_str!("../../frames/feisi-fs-x450.yaml"),
    ),
];

/// Names of the frames shipped in the binary.
pub fn builtin_frame_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// A frame shipped in the binary, by name (`feisi-fs-x200`, ...). Each is parsed once per
/// process and handed out as a copy.
pub fn builtin_frame(name: &str) -> Option<Frame> {
    static PARSED: std::sync::OnceLock<Vec<Option<Frame>>> = std::sync::OnceLock::new();
    let parsed = PARSED.get_or_init(|| {
        BUILTIN
            .iter()
            .map(|(n, text)| {
                parse_frame_str(text, Path::new(&format!("<builtin>/frames/{n}.yaml"))).ok()
            })
            .collect()
    });
    let i = BUILTIN.iter().position(|(n, _)| *n == name)?;
    parsed[i].clone()
}

/// Read, parse and validate a frame file.
pub fn load_frame_file(path: &Path) -> Result<Frame, Diagnostic> {
    let text = yaml::read_text(path)?;
    parse_frame_str(&text, path)
}

/// Parse and validate frame YAML; `path` is only used in diagnostics.
pub fn parse_frame_str(text: &str, path: &Path) -> Result<Frame, Diagnostic> {
    let frame: Frame = yaml::parse(text, path)?;
    validate_frame(&frame).map_err(|m| {
        let (line, col) = key_position(text, &m).unwrap_or((1, 1));
        Diagnostic::new(
            path,
            line,
            col,
            format!("invalid frame `{}`: {m}", frame.name),
        )
    })?;
    Ok(frame)
}

/// Where the top-level key named first in a validation message (`mass_kg must ...`) is written.
fn key_position(text: &str, message: &str) -> Option<(usize, usize)> {
    let key: String = message
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    if key.is_empty() {
        return None;
    }
    text.lines().enumerate().find_map(|(i, l)| {
        let t = l.trim_start();
        let rest = t.strip_prefix(key.as_str())?;
        rest.trim_start()
            .starts_with(':')
            .then(|| (i + 1, l.chars().count() - t.chars().count() + 1))
    })
}

/// Look a frame up by name: `<campaign dir>/frames/NAME.yaml`, `./frames/NAME.yaml`, built-in.
///
/// Returns `Ok(None)` when no frame of that name exists anywhere; a file that exists but is
/// invalid is an error.
pub fn find_frame(name: &str, campaign_dir: Option<&Path>) -> Result<Option<Frame>, Diagnostic> {
    if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
        return Ok(None);
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = campaign_dir {
        dirs.push(d.join("frames"));
    }
    dirs.push(PathBuf::from("frames"));
    for d in dirs {
        let p = d.join(format!("{name}.yaml"));
        if p.is_file() {
            return load_frame_file(&p).map(Some);
        }
    }
    Ok(builtin_frame(name))
}

/// Where [`find_frame`] takes the frame `name` from, and the bytes there: a frame file
/// (its path) or the copy shipped in the binary (`<builtin>/frames/NAME.yaml`).
pub fn frame_source(name: &str, campaign_dir: Option<&Path>) -> Option<(String, Vec<u8>)> {
    if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
        return None;
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = campaign_dir {
        dirs.push(d.join("frames"));
    }
    dirs.push(PathBuf::from("frames"));
    for d in dirs {
        let p = d.join(format!("{name}.yaml"));
        if p.is_file() {
            return std::fs::read(&p).ok().map(|b| (p.display().to_string(), b));
        }
    }
    let (n, text) = BUILTIN.iter().find(|(n, _)| *n == name)?;
    Some((
        format!("<builtin>/frames/{n}.yaml"),
        text.as_bytes().to_vec(),
    ))
}

/// Check a frame for physical sense and internal consistency; the message names the field.
pub fn validate_frame(f: &Frame) -> Result<(), String> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    let nonneg = |v: f64| v.is_finite() && v >= 0.0;
    if f.name.trim().is_empty() {
        return Err("name must not be empty".into());
    }
    if !pos(f.mass_kg) {
        return Err(format!(
            "mass_kg must be positive and finite, got {}",
            f.mass_kg
        ));
    }
    if !f.inertia_kg_m2.iter().all(|&j| pos(j)) {
        return Err(format!(
            "inertia_kg_m2 must be three positive finite values, got {:?}",
            f.inertia_kg_m2
        ));
    }
    if !pos(f.arm_length_m) {
        return Err(format!(
            "arm_length_m must be positive and finite, got {}",
            f.arm_length_m
        ));
    }
    let expected = match f.layout {
        Layout::QuadX | Layout::QuadPlus => Some(4),
        Layout::HexaX => Some(6),
        Layout::OctaX => Some(8),
        Layout::Custom => None,
    };
    if f.layout == Layout::Custom && f.rotors.is_empty() {
        return Err("rotors must be listed for layout `custom`".into());
    }
    if let Some(n) = expected
        && !f.rotors.is_empty()
        && f.rotors.len() != n
    {
        return Err(format!(
            "rotors lists {} rotors but layout {:?} has {n}",
            f.rotors.len(),
            f.layout
        ));
    }
    let rotors = f.rotor_list();
    if rotors.len() > MAX_MOTORS {
        return Err(format!(
            "rotors lists {} rotors: at most {MAX_MOTORS} motors are supported",
            rotors.len()
        ));
    }
    let mut seen = vec![false; rotors.len()];
    for r in &rotors {
        let i = usize::from(r.id);
        if i == 0 || i > rotors.len() {
            return Err(format!(
                "rotors: id {} out of range, expected ids 1..{}",
                r.id,
                rotors.len()
            ));
        }
        if seen[i - 1] {
            return Err(format!("rotors: id {} appears twice", r.id));
        }
        seen[i - 1] = true;
        if !r.angle_deg.is_finite() {
            return Err(format!("rotors: rotor {} angle_deg must be finite", r.id));
        }
        if let Some(a) = r.arm_m
            && !pos(a)
        {
            return Err(format!("rotors: rotor {} arm_m must be positive", r.id));
        }
    }
    let ordered =
        |lo: f64, hi: f64| lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi && hi <= 1.0;
    match &f.motor {
        MotorModel::AffineSpeedFirstOrder {
            cr_rad_s,
            wb_rad_s,
            time_constant_s,
            min_throttle,
            max_throttle,
            rotor_inertia_kg_m2,
            input_delay_s,
        } => {
            if !pos(*cr_rad_s) || !wb_rad_s.is_finite() {
                return Err("motor: cr_rad_s must be positive and wb_rad_s finite".into());
            }
            if !time_constant_s.is_finite() || *time_constant_s < 0.0 {
                return Err("motor: time_constant_s must be zero or positive".into());
            }
            if !ordered(*min_throttle, *max_throttle) {
                return Err(format!(
                    "motor: throttle limits must satisfy 0 <= min_throttle < max_throttle <= 1, got {min_throttle}, {max_throttle}"
                ));
            }
            if !(nonneg(*rotor_inertia_kg_m2) && nonneg(*input_delay_s)) {
                return Err(
                    "motor: rotor_inertia_kg_m2 and input_delay_s must be zero or positive".into(),
                );
            }
            match &f.propeller {
                None => {
                    return Err(
                        "propeller is required by motor model affine_speed_first_order".into(),
                    );
                }
                Some(p) if !pos(p.ct_n_per_rad2_s2) || !pos(p.cm_nm_per_rad2_s2) => {
                    return Err("propeller: coefficients must be positive and finite".into());
                }
                Some(_) => {}
            }
        }
        MotorModel::StaticLinearThrust {
            a_t_n,
            b_t_n,
            a_m_nm,
            b_m_nm,
            speed_poly_rad_s,
            min_throttle,
            max_throttle,
            time_constant_s,
            rotor_inertia_kg_m2,
        } => {
            if !pos(*a_t_n) {
                return Err("motor: aT_n must be positive".into());
            }
            if ![b_t_n, a_m_nm, b_m_nm].iter().all(|v| v.is_finite())
                || speed_poly_rad_s.is_some_and(|p| !p.iter().all(|v| v.is_finite()))
            {
                return Err("motor: coefficients must be finite".into());
            }
            if !ordered(*min_throttle, *max_throttle) {
                return Err(format!(
                    "motor: throttle limits must satisfy 0 <= min_throttle < max_throttle <= 1, got {min_throttle}, {max_throttle}"
                ));
            }
            if !(nonneg(*time_constant_s) && nonneg(*rotor_inertia_kg_m2)) {
                return Err(
                    "motor: time_constant_s and rotor_inertia_kg_m2 must be zero or positive"
                        .into(),
                );
            }
        }
    }
    let nonneg3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite() && *x >= 0.0);
    if !nonneg3(&f.aero.body_drag.cd) || !nonneg3(&f.aero.rotational_drag.ccm) {
        return Err("aero: drag coefficients must be finite and not negative".into());
    }
    if !f.aero.aero_center_below_cg_m.is_finite() {
        return Err("aero: aero_center_below_cg_m must be finite".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_frame_parses_and_validates() {
        for name in builtin_frame_names() {
            let f = builtin_frame(name).unwrap_or_else(|| panic!("{name} does not load"));
            assert_eq!(f.name, name);
        }
    }
}
