//! The transcendental functions every result goes through, the same bits on every x86-64 CPU.
//!
//! `f64::sin`, `atan2`, `exp`, `powf` … call the C library, and glibc picks its builds of them
//! by CPU feature when the program loads (FMA/AVX2 builds on newer CPUs, SSE2 builds on older
//! ones) which differ in the last bit on some arguments: a fall time or a score in results.json
//! could then depend on the machine. These wrappers call the pure-Rust `libm` crate instead (a
//! port of musl's libm: plain IEEE arithmetic, no run-time dispatch; Rust never contracts
//! `a * b + c` into an FMA), so a binary gives the same bits on any x86-64 machine. clippy.toml
//! forbids the std methods and the nalgebra helpers that call them (`from_euler_angles`,
//! `euler_angles`, `from_scaled_axis`, the matrix exponential), whose replacements are below.
//!
//! Exact operations stay on std: `sqrt`, `abs`, `floor`, `round`, `mul`/`add` are correctly
//! rounded by IEEE 754 on every CPU; `powi` lowers to multiplications in the binary.

use nalgebra::{Matrix2, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// sin(x), x in radians.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos(x), x in radians.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin(x), cos(x)), the same bits as [`sin`] and [`cos`] taken one by one.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// tan(x), x in radians.
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// asin(x) in [−π/2, π/2]; NaN outside [−1, 1].
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// acos(x) in [0, π]; NaN outside [−1, 1].
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// atan(x) in (−π/2, π/2).
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// The angle of the point (x, y) in (−π, π] (note the argument order: y first, as `f64::atan2`).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// The natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// The base-10 logarithm.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// x^y for a real exponent (C's `pow`).
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// sqrt(x² + y²) without undue overflow or underflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// The rotation of roll, then pitch, then yaw (rad; about body x, y, z; ZYX Tait-Bryan), as
/// `UnitQuaternion::from_euler_angles` builds it, with this module's sin and cos.
pub fn quat_from_euler(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    let (sr, cr) = sin_cos(roll * 0.5);
    let (sp, cp) = sin_cos(pitch * 0.5);
    let (sy, cy) = sin_cos(yaw * 0.5);
    UnitQuaternion::new_unchecked(Quaternion::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ))
}

/// Roll, pitch and yaw (rad) of an attitude, the inverse of [`quat_from_euler`], read off its
/// rotation matrix as `UnitQuaternion::euler_angles` does: pitch from the (2,0) entry, roll and
/// yaw from atan2 of entries divided by cos(pitch); at ±90° pitch (gimbal lock) the yaw is 0
/// and the roll carries the remaining rotation.
pub fn euler_angles(q: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    rotation_euler_angles(&q.to_rotation_matrix())
}

/// [`euler_angles`] of a rotation matrix.
pub fn rotation_euler_angles(r: &Rotation3<f64>) -> (f64, f64, f64) {
    let m = r.matrix();
    if m[(2, 0)].abs() < 1.0 {
        let pitch = -asin(m[(2, 0)]);
        let c = cos(pitch);
        let roll = atan2(m[(2, 1)] / c, m[(2, 2)] / c);
        let yaw = atan2(m[(1, 0)] / c, m[(0, 0)] / c);
        (roll, pitch, yaw)
    } else if m[(2, 0)] <= -1.0 {
        (
            atan2(m[(0, 1)], m[(0, 2)]),
            std::f64::consts::FRAC_PI_2,
            0.0,
        )
    } else {
        (
            -atan2(m[(0, 1)], -m[(0, 2)]),
            -std::f64::consts::FRAC_PI_2,
            0.0,
        )
    }
}

/// The rotation by |v| rad about v's direction (the exponential map), as
/// `UnitQuaternion::from_scaled_axis` builds it: the identity when |v|/2 is within machine
/// epsilon of 0.
pub fn quat_from_scaled_axis(v: Vector3<f64>) -> UnitQuaternion<f64> {
    let half = v * 0.5;
    let nn = half.norm_squared();
    if nn <= f64::EPSILON * f64::EPSILON {
        return UnitQuaternion::identity();
    }
    let n = nn.sqrt();
    let (s, c) = sin_cos(n);
    UnitQuaternion::new_unchecked(Quaternion::from_parts(c, half * (s / n)))
}

/// e^M of a 2×2 matrix, in closed form (nalgebra's `Matrix::exp` picks its Padé degree with
/// std's `powf` and `log2`). With s = tr(M)/2 and N = M − sI, N is traceless, so N² = δI with
/// δ = −det N, and e^M = e^s (c I + k N) with c = cosh √δ, k = sinh √δ / √δ for δ > 0,
/// c = cos √−δ, k = sin √−δ / √−δ for δ < 0, and c = k = 1 for δ = 0.
pub fn exp_matrix2(m: Matrix2<f64>) -> Matrix2<f64> {
    let s = 0.5 * (m[(0, 0)] + m[(1, 1)]);
    let n = m - Matrix2::identity() * s;
    let delta = -(n[(0, 0)] * n[(1, 1)] - n[(0, 1)] * n[(1, 0)]);
    let (c, k) = if delta > 0.0 {
        let r = delta.sqrt();
        (libm::cosh(r), libm::sinh(r) / r)
    } else if delta < 0.0 {
        let r = (-delta).sqrt();
        let (sr, cr) = sin_cos(r);
        (cr, sr / r)
    } else {
        (1.0, 1.0)
    };
    (Matrix2::identity() * c + n * k) * exp(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a over the bits of every value: one number that pins thousands of results.
    fn fingerprint(values: impl Iterator<Item = f64>) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for x in values {
            for b in x.to_bits().to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        }
        h
    }

    /// Arguments spread over [lo, hi), from a fixed xorshift sequence.
    fn args(n: usize, lo: f64, hi: f64, seed: u64) -> impl Iterator<Item = f64> {
        let mut s = seed;
        (0..n).map(move |_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
    }

    /// The bits of every function on 20,000 arguments each, pinned: they were computed once
    /// and must come out the same on any x86-64 CPU, any build, any `target-cpu`. A change of
    /// the libm crate that moves a bit shows here (and then in every shipped campaign's
    /// results.json: re-record those with benches/results-identity.sh, say so in the commit).
    #[test]
    fn every_function_gives_pinned_bits() {
        let n = 20_000;
        let got = [
            ("sin", fingerprint(args(n, -10.0, 10.0, 1).map(sin))),
            ("cos", fingerprint(args(n, -10.0, 10.0, 2).map(cos))),
            (
                "sin_cos",
                fingerprint(args(n, -10.0, 10.0, 1).flat_map(|x| {
                    let (s, c) = sin_cos(x);
                    [s, c]
                })),
            ),
            ("tan", fingerprint(args(n, -1.5, 1.5, 3).map(tan))),
            ("asin", fingerprint(args(n, -1.0, 1.0, 4).map(asin))),
            ("acos", fingerprint(args(n, -1.0, 1.0, 5).map(acos))),
            ("atan", fingerprint(args(n, -50.0, 50.0, 6).map(atan))),
            (
                "atan2",
                fingerprint(
                    args(n, -5.0, 5.0, 7)
                        .zip(args(n, -5.0, 5.0, 8))
                        .map(|(y, x)| atan2(y, x)),
                ),
            ),
            ("exp", fingerprint(args(n, -20.0, 20.0, 9).map(exp))),
            ("ln", fingerprint(args(n, 1e-6, 1e3, 10).map(ln))),
            ("log10", fingerprint(args(n, 1e-6, 1e3, 11).map(log10))),
            (
                "powf",
                fingerprint(
                    args(n, 0.0, 30.0, 12)
                        .zip(args(n, -3.0, 6.0, 13))
                        .map(|(x, y)| powf(x, y)),
                ),
            ),
            (
                "hypot",
                fingerprint(
                    args(n, -50.0, 50.0, 14)
                        .zip(args(n, -50.0, 50.0, 15))
                        .map(|(x, y)| hypot(x, y)),
                ),
            ),
        ];
        let pinned: [(&str, u64); 13] = [
            ("sin", 0xa8d8_8f7f_2acf_dd7c),
            ("cos", 0x8e9a_a0a8_ad70_6bee),
            ("sin_cos", 0xddde_1a4b_f857_0055),
            ("tan", 0xdf27_0bfd_5eef_7173),
            ("asin", 0x0413_db03_17b1_6009),
            ("acos", 0xefc1_283d_3f95_f4ad),
            ("atan", 0x114f_66b2_931c_058b),
            ("atan2", 0x2832_194d_55d3_6d61),
            ("exp", 0xf540_1d3a_2dd2_7311),
            ("ln", 0x1a5b_475c_54b4_df22),
            ("log10", 0xfc13_5e69_cf13_1afa),
            ("powf", 0x8cc1_2d9a_90e5_cf54),
            ("hypot", 0x6db5_d756_be92_e964),
        ];
        let moved: Vec<String> = got
            .iter()
            .zip(pinned)
            .filter(|((name, h), (pname, p))| {
                assert_eq!(name, pname);
                h != p
            })
            .map(|((name, h), _)| format!("(\"{name}\", 0x{h:016x})"))
            .collect();
        assert!(moved.is_empty(), "bits moved: {}", moved.join(", "));
    }

    /// The closed form against nalgebra's Padé approximation: an underdamped, a critically
    /// damped and an overdamped second-order system, and a rotation generator.
    #[test]
    #[allow(clippy::disallowed_methods)] // nalgebra's exponential is the reference here
    fn the_2x2_exponential_agrees_with_nalgebra() {
        let w: f64 = 190.0;
        for (zeta, dt) in [
            (0.707, 0.001),
            (0.707, 0.004),
            (1.0, 0.001),
            (2.5, 0.002),
            (0.0, 0.01),
        ] {
            let a = Matrix2::new(0.0, 1.0, -w * w, -2.0 * zeta * w) * dt;
            let ours = exp_matrix2(a);
            let theirs = a.exp();
            assert!(
                (ours - theirs).amax() < 1e-13 * theirs.amax(),
                "ζ {zeta}: {ours} vs {theirs}"
            );
        }
        let r = exp_matrix2(Matrix2::new(0.0, -0.5, 0.5, 0.0));
        assert!((r - Matrix2::new(cos(0.5), -sin(0.5), sin(0.5), cos(0.5))).amax() < 1e-16);
        assert_eq!(exp_matrix2(Matrix2::zeros()), Matrix2::identity());
    }

    #[test]
    fn sin_cos_is_sin_and_cos_bit_for_bit() {
        for x in args(20_000, -1e4, 1e4, 21) {
            let (s, c) = sin_cos(x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (sin(x).to_bits(), cos(x).to_bits()),
                "{x}"
            );
        }
    }

    /// The rotation helpers build what nalgebra's do (same formulas, our trig): equal within a
    /// few ulps (nalgebra's use the C library's sin/cos/atan2, which may round differently).
    #[test]
    #[allow(clippy::disallowed_methods)] // nalgebra's helpers are the reference here
    fn rotation_helpers_agree_with_nalgebra() {
        let mut a = args(3 * 2000, -3.1, 3.1, 31);
        for _ in 0..2000 {
            let (r, p, y) = (
                a.next().unwrap(),
                a.next().unwrap() / 2.0,
                a.next().unwrap(),
            );
            let ours = quat_from_euler(r, p, y);
            let theirs = UnitQuaternion::from_euler_angles(r, p, y);
            assert!((ours.coords - theirs.coords).amax() < 1e-15, "{r} {p} {y}");
            let (er, ep, ey) = euler_angles(&ours);
            let (nr, np, ny) = ours.euler_angles();
            assert!((er - nr).abs() < 1e-14 && (ep - np).abs() < 1e-14 && (ey - ny).abs() < 1e-14);
            assert!((er - r).abs() < 1e-9 && (ep - p).abs() < 1e-9 && (ey - y).abs() < 1e-9);
            let v = Vector3::new(r, p, y) * 0.3;
            let q = quat_from_scaled_axis(v);
            assert!((q.coords - UnitQuaternion::from_scaled_axis(v).coords).amax() < 1e-15);
        }
        // Gimbal lock: pitch exactly ±90° (R[2,0] = ∓1), the yaw folded into the roll.
        for sign in [1.0, -1.0] {
            let m = nalgebra::Matrix3::new(0.0, 0.0, sign, 0.0, 1.0, 0.0, -sign, 0.0, 0.0);
            let r = Rotation3::from_matrix_unchecked(m);
            let (er, ep, ey) = rotation_euler_angles(&r);
            assert_eq!((er, ep, ey), r.euler_angles());
            assert_eq!(ep, sign * std::f64::consts::FRAC_PI_2);
        }
        assert_eq!(
            quat_from_scaled_axis(Vector3::zeros()),
            UnitQuaternion::identity()
        );
        assert_eq!(
            quat_from_scaled_axis(Vector3::new(1e-17, 0.0, 0.0)),
            UnitQuaternion::identity()
        );
    }
}
