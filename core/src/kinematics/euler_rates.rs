//! The Euler-angle rate maps of paper eqs. (14) and (24): body rates
//! ω = W(φ, θ) η̇ and back, η̇ = W⁻¹ ω, for ZYX Euler angles η = (φ, θ, ψ).
//! The printed versions are kept (suffix `_printed`) beside the corrected ones.

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::rotation::EulerTrig;
use crate::math;

/// Below this |cos θ| the Euler-angle rates are undefined (θ = ±90°, gimbal
/// lock) and every model refuses to evaluate.
pub const COS_THETA_MIN: f64 = 1e-6;

/// |θ| is at 90°, where ZYX Euler angles are singular and W of eq. (14)
/// cannot be inverted.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("Euler-angle singularity: theta = {theta_rad} rad")]
pub struct EulerSingularity {
    /// The pitch angle θ \[rad\].
    pub theta_rad: f64,
}

/// W of eq. (14) **as printed** (with +Sθ in row 1).
pub fn body_rates_from_euler_rates_matrix_eq14_printed(t: &EulerTrig) -> Matrix3<f64> {
    #[rustfmt::skip]
    let w = Matrix3::new(
        1.0, 0.0,      t.s_theta,
        0.0, t.c_phi,  t.c_theta * t.s_phi,
        0.0, -t.s_phi, t.c_theta * t.c_phi,
    );
    w
}

/// W of eq. (14), corrected: body rates ω = W(φ, θ) η̇ for ZYX angles, with
/// **−Sθ** in row 1 (as eq. 24 prints it). The paper's left side ω̇ should be ω.
#[inline]
pub fn body_rates_from_euler_rates_matrix(t: &EulerTrig) -> Matrix3<f64> {
    #[rustfmt::skip]
    let w = Matrix3::new(
        1.0, 0.0,      -t.s_theta,
        0.0, t.c_phi,  t.c_theta * t.s_phi,
        0.0, -t.s_phi, t.c_theta * t.c_phi,
    );
    w
}

/// Eq. (14) **as printed**: ω = W₁₄ η̇ with +Sθ [rad/s].
pub fn body_rates_from_euler_rates_eq14_printed(
    euler: &Vector3<f64>,
    euler_rates: &Vector3<f64>,
) -> Vector3<f64> {
    body_rates_from_euler_rates_matrix_eq14_printed(&EulerTrig::new(euler)) * euler_rates
}

/// Eq. (14) corrected: ω = W η̇ [rad/s].
pub fn body_rates_from_euler_rates(
    euler: &Vector3<f64>,
    euler_rates: &Vector3<f64>,
) -> Vector3<f64> {
    body_rates_from_euler_rates_matrix(&EulerTrig::new(euler)) * euler_rates
}

/// The attitude line of eq. (24) **as printed**: η̇ = W ω, the *forward*
/// map applied to body rates (wrong direction) [rad/s].
pub fn euler_rates_eq24_printed(t: &EulerTrig, body_rates: &Vector3<f64>) -> Vector3<f64> {
    body_rates_from_euler_rates_matrix(t) * body_rates
}

/// The attitude line of eq. (24), corrected: η̇ = W⁻¹ ω [rad/s], with
/// `W⁻¹ = [[1, Sφ Tθ, Cφ Tθ], [0, Cφ, −Sφ], [0, Sφ/Cθ, Cφ/Cθ]]`.
/// Fails at the singularity |cos θ| < [`COS_THETA_MIN`].
#[inline]
pub fn euler_rates_from_body_rates(
    t: &EulerTrig,
    body_rates: &Vector3<f64>,
) -> Result<Vector3<f64>, EulerSingularity> {
    if math::abs(t.c_theta) < COS_THETA_MIN {
        return Err(EulerSingularity {
            theta_rad: libm::atan2(t.s_theta, t.c_theta),
        });
    }
    let (p, q, r) = (body_rates.x, body_rates.y, body_rates.z);
    let sec = 1.0 / t.c_theta;
    let a = q * t.s_phi + r * t.c_phi;
    Ok(Vector3::new(
        p + a * t.s_theta * sec,
        q * t.c_phi - r * t.s_phi,
        a * sec,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rotation::world_from_body_eq1;
    use crate::testutil::Rng;

    fn random_euler(rng: &mut Rng) -> Vector3<f64> {
        // |θ| < 80°, away from the singularity.
        Vector3::new(
            rng.range(-3.0, 3.0),
            rng.range(-1.4, 1.4),
            rng.range(-3.0, 3.0),
        )
    }

    /// Body rates from a finite-difference of R: [ω]× = Rᵀ Ṙ.
    fn body_rates_by_differencing(e: &Vector3<f64>, e_dot: &Vector3<f64>) -> Vector3<f64> {
        let h = 1e-6;
        let r = |s: f64| world_from_body_eq1(&EulerTrig::new(&(e + e_dot * s)));
        let r_dot = (r(h) - r(-h)) / (2.0 * h);
        let w = r(0.0).transpose() * r_dot;
        Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)])
    }

    #[test]
    fn eq14_sign_of_s_theta_minus_is_right_plus_is_wrong() {
        let mut rng = Rng::new(2);
        for _ in 0..100 {
            let e = random_euler(&mut rng);
            let e_dot = Vector3::new(
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
            );
            let truth = body_rates_by_differencing(&e, &e_dot);
            // Central difference with h = 1e-6: O(h²) ≈ 1e-12 truncation, ~1e-10 rounding.
            let err = (body_rates_from_euler_rates(&e, &e_dot) - truth).norm();
            assert!(err < 1e-8, "corrected err = {err}");
            // The printed +Sθ is off by 2 Sθ ψ̇ in p.
            let printed = body_rates_from_euler_rates_eq14_printed(&e, &e_dot);
            let expected_gap = (2.0 * e.y.sin() * e_dot.z).abs();
            assert!(((printed - truth).norm() - expected_gap).abs() < 1e-8);
        }
    }

    #[test]
    fn eq24_must_apply_the_inverse_map() {
        let mut rng = Rng::new(3);
        let mut worst_printed = 0.0_f64;
        for _ in 0..100 {
            let e = random_euler(&mut rng);
            let w = Vector3::new(
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
            );
            let t = EulerTrig::new(&e);
            // Round trip: W · (W⁻¹ ω) = ω.
            let Ok(e_dot) = euler_rates_from_body_rates(&t, &w) else {
                panic!("singular")
            };
            let back = body_rates_from_euler_rates_matrix(&t) * e_dot;
            // |θ| < 80°: cond(W) < 1/cos 80° ≈ 6, so rounding stays < 1e-14.
            assert!((back - w).norm() < 1e-13);
            // And it is the kinematics of R: Rᵀ Ṙ = [ω]×.
            assert!((body_rates_by_differencing(&e, &e_dot) - w).norm() < 1e-8);
            let printed = euler_rates_eq24_printed(&t, &w);
            worst_printed =
                worst_printed.max((body_rates_by_differencing(&e, &printed) - w).norm());
        }
        assert!(worst_printed > 0.5, "worst = {worst_printed}");
    }

    #[test]
    fn eq24_inverse_fails_cleanly_at_the_singularity() {
        let t = EulerTrig::new(&Vector3::new(0.0, core::f64::consts::FRAC_PI_2, 0.0));
        assert!(matches!(
            euler_rates_from_body_rates(&t, &Vector3::new(0.0, 0.0, 1.0)),
            Err(EulerSingularity { .. })
        ));
    }
}
