//! The environment at the site: gravity, ISA atmosphere, geomagnetic field, NED ↔ geodetic.
//!
//! Everything that depends only on the site is computed once, in [`SiteEnv::new`]; the step
//! loop only evaluates the cheap height terms.

use crate::basics::math;
use crate::case::Site;
use nalgebra::Vector3;

/// WGS84 semi-major axis, m.
const WGS84_A_M: f64 = 6_378_137.0;
/// WGS84 flattening.
const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_14e-3;
/// Normal gravity at the equator, m/s².
const WGS84_GAMMA_E: f64 = 9.780_325_335_9;
/// Somigliana constant k = (b·γp − a·γe)/(a·γe).
const WGS84_K: f64 = 1.931_852_652_41e-3;
/// m = ω²a²b/GM.
const WGS84_M: f64 = 3.449_786_003_08e-3;

/// ISA sea-level temperature (K), pressure (Pa), lapse rate (K/m), gas constant (J/(kg·K)).
pub const ISA_T0_K: f64 = 288.15;
pub const ISA_P0_PA: f64 = 101_325.0;
pub const ISA_LAPSE_K_PER_M: f64 = 0.0065;
pub const ISA_R: f64 = 287.053;
/// Standard gravity used by the ISA pressure–height relation, m/s².
const ISA_G0: f64 = 9.806_65;

/// ISA troposphere at a geopotential altitude `h_m` above mean sea level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Atmosphere {
    pub temperature_k: f64,
    pub pressure_pa: f64,
    pub density_kgpm3: f64,
}

/// ISA troposphere (valid to 11 km; heights are clamped there).
pub fn isa(h_m: f64) -> Atmosphere {
    let h = h_m.clamp(-1000.0, 11_000.0);
    let t = ISA_T0_K - ISA_LAPSE_K_PER_M * h;
    let p = ISA_P0_PA * math::powf(t / ISA_T0_K, ISA_G0 / (ISA_R * ISA_LAPSE_K_PER_M));
    Atmosphere {
        temperature_k: t,
        pressure_pa: p,
        density_kgpm3: p / (ISA_R * t),
    }
}

/// ISA pressure altitude (m above mean sea level) of a static pressure.
pub fn isa_pressure_altitude_m(pressure_pa: f64) -> f64 {
    let ratio = math::powf(
        pressure_pa.max(1.0) / ISA_P0_PA,
        ISA_R * ISA_LAPSE_K_PER_M / ISA_G0,
    );
    (ISA_T0_K / ISA_LAPSE_K_PER_M) * (1.0 - ratio)
}

/// WGS84 normal gravity at geodetic latitude `lat_deg` and height `h_m` (Somigliana formula at
/// the ellipsoid plus the second-order Taylor series in height, as Simulink's "WGS84 Gravity
/// Model, Taylor series"). Returns (γ at h, dγ/dh, d²γ/dh²) so the step loop can evaluate
/// gravity at any altitude with a multiply-add.
fn normal_gravity_series(lat_deg: f64) -> (f64, f64, f64) {
    let s2 = math::sin(lat_deg.to_radians()).powi(2);
    let gamma0 = WGS84_GAMMA_E * (1.0 + WGS84_K * s2) / (1.0 - WGS84_E2 * s2).sqrt();
    let c1 = -2.0 / WGS84_A_M * (1.0 + WGS84_F + WGS84_M - 2.0 * WGS84_F * s2);
    let c2 = 3.0 / (WGS84_A_M * WGS84_A_M);
    (gamma0, gamma0 * c1, gamma0 * c2)
}

/// Geomagnetic field model: IGRF-13 main field, epoch 2020.0, truncated at degree 3
/// (coefficients in nT). Truncation and the missing secular variation make declination and
/// inclination good to a few degrees and intensity to ~5 % at mid latitudes; that is what a
/// magnetometer fault test needs (a plausible, fixed field), not navigation-grade accuracy.
/// At the reference site it gives D −5.4°, I 58.6°, F 0.515 G (full models: about −7°, 59°,
/// 0.54 G).
/// Spherical Earth of radius 6371.2 km, geodetic latitude taken as geocentric (≤ 0.2° error).
const IGRF_G: [[f64; 4]; 4] = [
    [0.0, 0.0, 0.0, 0.0],
    [-29404.8, -1450.9, 0.0, 0.0],
    [-2499.6, 2982.0, 1677.0, 0.0],
    [1363.2, -2381.2, 1236.2, 525.7],
];
const IGRF_H: [[f64; 4]; 4] = [
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 4652.5, 0.0, 0.0],
    [0.0, -2991.6, -734.6, 0.0],
    [0.0, -82.1, 241.9, -543.4],
];
const IGRF_REF_RADIUS_M: f64 = 6_371_200.0;

/// Schmidt semi-normalised associated Legendre functions P_n^m(cos θ), n ≤ 3.
fn schmidt_p(theta: f64) -> [[f64; 4]; 4] {
    let (s, c) = math::sin_cos(theta);
    let mut p = [[0.0; 4]; 4];
    p[0][0] = 1.0;
    p[1][0] = c;
    p[1][1] = s;
    p[2][0] = 1.5 * c * c - 0.5;
    p[2][1] = 3f64.sqrt() * c * s;
    p[2][2] = 0.5 * 3f64.sqrt() * s * s;
    p[3][0] = 0.5 * (5.0 * c * c * c - 3.0 * c);
    p[3][1] = (3.0f64 / 8.0).sqrt() * s * (5.0 * c * c - 1.0);
    p[3][2] = 0.5 * 15f64.sqrt() * c * s * s;
    p[3][3] = (5.0f64 / 8.0).sqrt() * s * s * s;
    p
}

/// Geomagnetic field (north, east, down) in gauss at a site, from the truncated IGRF model.
pub fn geomagnetic_field_ned_gauss(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Vector3<f64> {
    let theta = (90.0 - lat_deg.clamp(-89.999, 89.999)).to_radians();
    let phi = lon_deg.to_radians();
    let r = IGRF_REF_RADIUS_M + alt_m;
    let ratio = IGRF_REF_RADIUS_M / r;
    let p = schmidt_p(theta);
    // dP/dθ by a central difference: evaluated once per site, error ~1e-10.
    let h = 1e-6;
    let (pp, pm) = (schmidt_p(theta + h), schmidt_p(theta - h));
    let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
    for n in 1..4 {
        let rn = ratio.powi(n as i32 + 2);
        for m in 0..=n {
            let (sm, cm) = math::sin_cos(m as f64 * phi);
            let g = IGRF_G[n][m];
            let hh = IGRF_H[n][m];
            let dp = (pp[n][m] - pm[n][m]) / (2.0 * h);
            x += rn * (g * cm + hh * sm) * dp;
            y += rn * m as f64 * (g * sm - hh * cm) * p[n][m] / math::sin(theta);
            z -= rn * (n as f64 + 1.0) * (g * cm + hh * sm) * p[n][m];
        }
    }
    Vector3::new(x, y, z) * 1e-5
}

/// What the simulator needs of the site, precomputed.
#[derive(Debug, Clone)]
pub struct SiteEnv {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Take-off point above mean sea level, m.
    pub alt0_m: f64,
    /// Gravity series: g(h) = g0 + g1·h + g2·h² with h above mean sea level.
    g0: f64,
    g1: f64,
    g2: f64,
    /// Fixed gravity from the site file (overrides the series).
    g_override: Option<f64>,
    /// Geomagnetic field at the site, NED, gauss.
    pub mag_ned_gauss: Vector3<f64>,
    /// Metres per radian of latitude / longitude at the site (WGS84 radii of curvature).
    m_per_rad_lat: f64,
    m_per_rad_lon: f64,
}

impl SiteEnv {
    pub fn new(site: &Site) -> SiteEnv {
        let (g0, g1, g2) = normal_gravity_series(site.lat_deg);
        let s2 = math::sin(site.lat_deg.to_radians()).powi(2);
        let w = (1.0 - WGS84_E2 * s2).sqrt();
        let r_n = WGS84_A_M / w;
        let r_m = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w);
        SiteEnv {
            lat_deg: site.lat_deg,
            lon_deg: site.lon_deg,
            alt0_m: site.alt_m,
            g0,
            g1,
            g2,
            g_override: site.gravity_mps2,
            mag_ned_gauss: geomagnetic_field_ned_gauss(site.lat_deg, site.lon_deg, site.alt_m),
            m_per_rad_lat: r_m + site.alt_m,
            m_per_rad_lon: (r_n + site.alt_m) * math::cos(site.lat_deg.to_radians()),
        }
    }

    /// Gravity (m/s², positive down) at height `alt_m` above the take-off point.
    pub fn gravity_mps2(&self, alt_m: f64) -> f64 {
        if let Some(g) = self.g_override {
            return g;
        }
        let h = self.alt0_m + alt_m;
        self.g0 + h * (self.g1 + h * self.g2)
    }

    /// Geodetic position of a NED offset from the take-off point (flat-Earth tangent plane;
    /// error below 1 mm over 1 km).
    pub fn geodetic(&self, pos_ned_m: &Vector3<f64>) -> (f64, f64, f64) {
        let lat = self.lat_deg + (pos_ned_m.x / self.m_per_rad_lat).to_degrees();
        let lon = self.lon_deg + (pos_ned_m.y / self.m_per_rad_lon).to_degrees();
        (lat, lon, self.alt0_m - pos_ned_m.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_at_the_reference_site_matches_rflysim() {
        let env = SiteEnv::new(&Site::default());
        // RflySim evaluates the series at h = 50 m + altitude; its hover point is at 20 m.
        assert!((env.gravity_mps2(20.0) - 9.80162).abs() < 5e-6);
        assert!((env.gravity_mps2(15.0) - 9.80163).abs() < 5e-6);
        assert!(env.gravity_mps2(1000.0) < env.gravity_mps2(0.0));
    }

    #[test]
    fn gravity_override_wins() {
        let site = Site {
            gravity_mps2: Some(9.81),
            ..Site::default()
        };
        assert_eq!(SiteEnv::new(&site).gravity_mps2(123.0), 9.81);
    }

    #[test]
    fn isa_sea_level_and_pressure_altitude_round_trip() {
        let a = isa(0.0);
        assert!((a.pressure_pa - 101_325.0).abs() < 1e-6);
        assert!((a.density_kgpm3 - 1.225).abs() < 1e-3);
        for h in [-100.0, 0.0, 50.0, 1234.0, 5000.0] {
            assert!((isa_pressure_altitude_m(isa(h).pressure_pa) - h).abs() < 1e-6);
        }
        assert!((isa(1000.0).temperature_k - 281.65).abs() < 1e-9);
    }

    #[test]
    fn geomagnetic_field_at_the_reference_site_is_plausible() {
        // Beijing, 2020: declination about −7°, inclination about 59°, intensity ~0.54 G.
        let b = geomagnetic_field_ned_gauss(40.154, 116.259, 50.0);
        let h = (b.x * b.x + b.y * b.y).sqrt();
        let decl = math::atan2(b.y, b.x).to_degrees();
        let incl = math::atan2(b.z, h).to_degrees();
        let total = b.norm();
        println!("field at the reference site: D {decl:.2}°, I {incl:.2}°, F {total:.4} G");
        assert!((-12.0..-2.0).contains(&decl), "declination {decl}");
        assert!((54.0..64.0).contains(&incl), "inclination {incl}");
        assert!((0.48..0.60).contains(&total), "intensity {total}");
    }

    #[test]
    fn geodetic_offsets_move_latitude_and_longitude_the_right_way() {
        let env = SiteEnv::new(&Site::default());
        let (lat, lon, alt) = env.geodetic(&Vector3::new(111.0, 0.0, -10.0));
        assert!((lat - env.lat_deg - 0.001).abs() < 2e-5);
        assert_eq!(lon, env.lon_deg);
        assert_eq!(alt, 60.0);
        let (_, lon, _) = env.geodetic(&Vector3::new(0.0, 100.0, 0.0));
        assert!(lon > env.lon_deg);
    }
}
