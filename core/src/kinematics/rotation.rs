//! The rotation of paper eq. (1): ZYX Euler angles (φ, θ, ψ) → the matrix
//! `world_from_body` that takes body-frame vectors into the earth frame.
//!
//! This is the one place attitude becomes a rotation: the models, the
//! closed loop, the estimator and [`crate::model::state::State::world_from_body`]
//! (the renderer's) all call [`world_from_body_eq1`], directly or through
//! [`world_from_body`]. The paper's printed matrix is kept beside it
//! ([`world_from_body_eq1_printed`]) so lessons can show what is wrong with it.
//!
//! The sines and cosines come from two sources, which can differ in the last
//! bit: the models use libm's ([`EulerTrig::new`], bit-identical on every
//! platform), while [`world_from_body`] (the rotation of `State`, the
//! renderer and the closed loop's disturbance force) takes nalgebra's, i.e.
//! std's with `std`, as `Rotation3::from_euler_angles` did before this module
//! existed, so that every simulated trajectory stays bit for bit what it was.
//! Moving `world_from_body` to libm too changes the last digits of the
//! perturbed-flight CSV (`fig9-roll-step-perturbed.toml`, by ≤ 4e-13).

use nalgebra::{Matrix3, Rotation3, SimdComplexField, Vector3};

use crate::math;

/// Sines and cosines of the three Euler angles, computed once per evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerTrig {
    /// sin φ.
    pub s_phi: f64,
    /// cos φ.
    pub c_phi: f64,
    /// sin θ.
    pub s_theta: f64,
    /// cos θ.
    pub c_theta: f64,
    /// sin ψ.
    pub s_psi: f64,
    /// cos ψ.
    pub c_psi: f64,
}

impl EulerTrig {
    /// Trig of ZYX Euler angles `euler = (φ, θ, ψ)` \[rad\].
    #[inline]
    pub fn new(euler: &Vector3<f64>) -> EulerTrig {
        let [(s_phi, c_phi), (s_theta, c_theta), (s_psi, c_psi)] =
            math::sin_cos3([euler.x, euler.y, euler.z]);
        EulerTrig {
            s_phi,
            c_phi,
            s_theta,
            c_theta,
            s_psi,
            c_psi,
        }
    }

    /// Trig of `euler` from nalgebra's `simd_sin_cos` (std's with `std`,
    /// libm's without), as `Rotation3::from_euler_angles` computes it; for
    /// [`world_from_body`] only (see the module doc).
    #[inline]
    fn with_nalgebra_sin_cos(euler: &Vector3<f64>) -> EulerTrig {
        let (s_phi, c_phi) = euler.x.simd_sin_cos();
        let (s_theta, c_theta) = euler.y.simd_sin_cos();
        let (s_psi, c_psi) = euler.z.simd_sin_cos();
        EulerTrig {
            s_phi,
            c_phi,
            s_theta,
            c_theta,
            s_psi,
            c_psi,
        }
    }
}

/// Rotation matrix of eq. (1) **as printed**. Entry (1,3) reads `CψSθCφ − SψCφ` and
/// (2,2) `SψSθSφ − CψCφ`; the result is not orthogonal (see tests).
pub fn world_from_body_eq1_printed(t: &EulerTrig) -> Matrix3<f64> {
    let EulerTrig {
        s_phi: sf,
        c_phi: cf,
        s_theta: st,
        c_theta: ct,
        s_psi: ss,
        c_psi: cs,
    } = *t;
    #[rustfmt::skip]
    let r = Matrix3::new(
        cs * ct, cs * st * sf - ss * cf, cs * st * cf - ss * cf,
        ss * ct, ss * st * sf - cs * cf, ss * st * cf - cs * sf,
        -st,     ct * sf,                ct * cf,
    );
    r
}

/// Rotation matrix of eq. (1), corrected: `world_from_body = Rz(ψ) Ry(θ) Rx(φ)`.
/// Corrections: (1,3) = CψSθCφ **+ SψSφ**, (2,2) = SψSθSφ **+ CψCφ**.
#[inline]
pub fn world_from_body_eq1(t: &EulerTrig) -> Matrix3<f64> {
    let EulerTrig {
        s_phi: sf,
        c_phi: cf,
        s_theta: st,
        c_theta: ct,
        s_psi: ss,
        c_psi: cs,
    } = *t;
    #[rustfmt::skip]
    let r = Matrix3::new(
        cs * ct, cs * st * sf - ss * cf, cs * st * cf + ss * sf,
        ss * ct, ss * st * sf + cs * cf, ss * st * cf - cs * sf,
        -st,     ct * sf,                ct * cf,
    );
    r
}

/// The rotation of eq. (1), corrected, as a [`Rotation3`]: `world_from_body`
/// for ZYX Euler angles `euler` = (φ, θ, ψ) \[rad\]. The same code path as
/// [`world_from_body_eq1`], whose matrix it wraps, with nalgebra's sin and
/// cos (see the module doc).
#[inline]
pub fn world_from_body(euler: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(world_from_body_eq1(&EulerTrig::with_nalgebra_sin_cos(
        euler,
    )))
}

/// The ZYX Euler angles (φ, θ, ψ) \[rad\] of a rotation matrix
/// `world_from_body` (the inverse of [`world_from_body_eq1`]) in the
/// standard range: θ = −asin r₃₁ in [−90°, 90°], φ = atan2(r₃₂, r₃₃) and
/// ψ = atan2(r₂₁, r₁₁) in (−180°, 180°].
///
/// Every matrix with |θ| < 90° has exactly one such triple; the same matrix
/// is also reached by (φ + 180°, 180° − θ, ψ + 180°), with θ outside the
/// range. At |θ| = 90° only φ − ψ (or φ + ψ) is determined and this returns
/// ψ = 0 there (the gimbal lock).
pub fn zyx_from_world_from_body(r: &Matrix3<f64>) -> Vector3<f64> {
    let s_theta = crate::math::clamp(-r[(2, 0)], -1.0, 1.0);
    let theta = libm::asin(s_theta);
    if libm::fabs(s_theta) > 1.0 - 1e-12 {
        // Gimbal lock: R = Rz(ψ) Ry(±90°) Rx(φ) depends on φ ∓ ψ only.
        let phi = libm::atan2(r[(0, 1)] * s_theta, r[(1, 1)]);
        return Vector3::new(phi, theta, 0.0);
    }
    Vector3::new(
        libm::atan2(r[(2, 1)], r[(2, 2)]),
        theta,
        libm::atan2(r[(1, 0)], r[(0, 0)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::Rng;

    #[test]
    fn zyx_extraction_inverts_eq1_in_the_standard_range() {
        let mut rng = Rng::new(7);
        for _ in 0..200 {
            let e = random_euler(&mut rng);
            let r = world_from_body_eq1(&EulerTrig::new(&e));
            let back = zyx_from_world_from_body(&r);
            assert!((back - e).amax() < 1e-9, "{e} {back}");
            // The other angle set gives the same matrix.
            let pi = core::f64::consts::PI;
            let other = Vector3::new(e.x + pi, pi - e.y, e.z + pi);
            let r2 = world_from_body_eq1(&EulerTrig::new(&other));
            assert!((r2 - r).amax() < 1e-12);
            assert!((zyx_from_world_from_body(&r2) - e).amax() < 1e-9);
        }
        // Gimbal lock: the matrix is reproduced.
        let e = Vector3::new(0.4, core::f64::consts::FRAC_PI_2, 0.0);
        let r = world_from_body_eq1(&EulerTrig::new(&e));
        let back = zyx_from_world_from_body(&r);
        assert!((world_from_body_eq1(&EulerTrig::new(&back)) - r).amax() < 1e-9);
    }

    fn random_euler(rng: &mut Rng) -> Vector3<f64> {
        // |θ| < 80°, away from the singularity.
        Vector3::new(
            rng.range(-3.0, 3.0),
            rng.range(-1.4, 1.4),
            rng.range(-3.0, 3.0),
        )
    }

    #[test]
    fn eq1_corrected_is_orthogonal_and_zyx_printed_is_not() {
        let mut rng = Rng::new(1);
        let mut worst_printed = 0.0_f64;
        for _ in 0..200 {
            let e = random_euler(&mut rng);
            let t = EulerTrig::new(&e);
            let r = world_from_body_eq1(&t);
            let expected = Rotation3::from_euler_angles(e.x, e.y, e.z);
            // Same products of sines and cosines: rounding, a few ulp.
            assert!((r - expected.matrix()).norm() < 1e-14);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((r.determinant() - 1.0).abs() < 1e-14);
            let rp = world_from_body_eq1_printed(&t);
            worst_printed = worst_printed.max((rp.transpose() * rp - Matrix3::identity()).norm());
        }
        // The printed matrix is far from orthogonal (errors of order 1, not rounding).
        assert!(worst_printed > 0.5, "worst = {worst_printed}");
        // Even at φ = θ = ψ = 0 the printed (2,2) entry is −1: a reflection, det = −1.
        let rp0 = world_from_body_eq1_printed(&EulerTrig::new(&Vector3::zeros()));
        assert_eq!(rp0[(1, 1)], -1.0);
        assert!((rp0.determinant() + 1.0).abs() < 1e-15);
    }

    #[test]
    fn world_from_body_is_the_corrected_eq1() {
        let mut rng = Rng::new(5);
        for _ in 0..50 {
            let e = random_euler(&mut rng);
            let r = world_from_body(&e);
            // The same code path: bit-identical to eq. (1) of the same trig,
            assert_eq!(
                *r.matrix(),
                world_from_body_eq1(&EulerTrig::with_nalgebra_sin_cos(&e))
            );
            // and to nalgebra's ZYX rotation, which it replaces.
            assert_eq!(r, Rotation3::from_euler_angles(e.x, e.y, e.z));
            // libm's and std's sin/cos differ by at most an ulp: entries ≤ 1,
            // products of three factors, a few ulp.
            let libm = world_from_body_eq1(&EulerTrig::new(&e));
            assert!((r.matrix() - libm).amax() < 1e-15);
        }
    }
}
