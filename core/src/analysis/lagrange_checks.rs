//! The properties a mass matrix M(η) and a Coriolis matrix C(η, η̇) of the
//! Euler–Lagrange model must have (lesson 9), for the derived matrices and
//! for eqs. (22)–(23) as printed: M symmetric and positive definite, and
//! Ṁ − 2C skew-symmetric. Ṁ = Σᵢ ∂M/∂ηᵢ η̇ᵢ along the motion.

use nalgebra::{Matrix3, Vector3};

use crate::model::lagrange::{mass_matrix_eq22_printed, mass_matrix_partials};

/// The step \[rad\] of the central difference in
/// [`mass_matrix_eq22_printed_rate`] (relative error about h², 1e-12).
pub const PRINTED_RATE_STEP: f64 = 1e-6;

/// Ṁ [kg m²/s] of the derived M = Wᵀ I W along `eta_dot` [rad/s], from
/// its exact partial derivatives.
pub fn mass_matrix_rate(
    inertia_kg_m2: &Vector3<f64>,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    let dm = mass_matrix_partials(inertia_kg_m2, eta);
    dm[0] * eta_dot.x + dm[1] * eta_dot.y + dm[2] * eta_dot.z
}

/// Ṁ [kg m²/s] of M of eq. (22) as printed along `eta_dot` [rad/s], by a
/// central difference of step [`PRINTED_RATE_STEP`] along η̇:
/// (M(η + h η̇) − M(η − h η̇)) / 2h. (The printed M has no derivation to
/// differentiate exactly, so the check differentiates what is printed.)
pub fn mass_matrix_eq22_printed_rate(
    motor_mass_kg: f64,
    arm_length_m: f64,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    let h = PRINTED_RATE_STEP;
    (mass_matrix_eq22_printed(motor_mass_kg, arm_length_m, &(eta + eta_dot * h))
        - mass_matrix_eq22_printed(motor_mass_kg, arm_length_m, &(eta - eta_dot * h)))
        / (2.0 * h)
}

/// max |N + Nᵀ| with N = Ṁ − 2C [kg m²/s]: zero when Ṁ − 2C is
/// skew-symmetric, as it must be for a C built from Christoffel symbols.
pub fn skew_symmetry_error(m_dot: &Matrix3<f64>, c: &Matrix3<f64>) -> f64 {
    let n = m_dot - c * 2.0;
    (n + n.transpose()).amax()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lagrange::{coriolis_matrix, coriolis_matrix_eq23_printed, mass_matrix};

    #[test]
    fn derived_passes_and_printed_fails_the_skew_check() {
        let i = Vector3::new(4.856e-3, 4.856e-3, 8.801e-3);
        let eta = Vector3::new(0.35, 0.52, 0.7);
        let eta_dot = Vector3::new(0.5, -0.35, 0.2);
        let m_dot = mass_matrix_rate(&i, &eta, &eta_dot);
        // Against a central difference of the derived M.
        let h = 1e-6;
        let fd = (mass_matrix(&i, &(eta + eta_dot * h)) - mass_matrix(&i, &(eta - eta_dot * h)))
            / (2.0 * h);
        assert!((m_dot - fd).amax() < 1e-9, "{m_dot} {fd}");
        let c = coriolis_matrix(&i, &eta, &eta_dot);
        assert!(skew_symmetry_error(&m_dot, &c) < 1e-12);
        let (mm, l) = (0.117, 0.225);
        let mp_dot = mass_matrix_eq22_printed_rate(mm, l, &eta, &eta_dot);
        let cp = coriolis_matrix_eq23_printed(mm, l, &eta, &eta_dot);
        assert!(skew_symmetry_error(&mp_dot, &cp) > 1e-4);
        // At rest Ṁ is zero.
        assert_eq!(
            mass_matrix_eq22_printed_rate(mm, l, &eta, &Vector3::zeros()),
            Matrix3::zeros()
        );
    }
}
