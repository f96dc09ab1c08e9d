//! The properties a mass matrix M(η) and a Coriolis matrix C(η, η̇) of the
//! Euler–Lagrange model must have (lesson 9), for the derived matrices and
//! for eqs. (22)–(23) as printed: M symmetric and positive definite, and
//! Ṁ − 2C skew-symmetric. Ṁ = Σᵢ ∂M/∂ηᵢ η̇ᵢ along the motion.
//!
//! And the steps from eq. (18) to eq. (19) (lesson 24), each as a number:
//! [`euler_lagrange_steps`] evaluates ∂L/∂η̇, its time derivative, ∂L/∂η
//! and M η̈ + C η̇ for any M and C, against the left side of eq. (18)
//! differentiated numerically from the Lagrangian alone.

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

/// The step \[rad, rad/s\] of the central differences of
/// [`euler_lagrange_steps`]: nested once (d/dt of ∂L/∂η̇), so the rounding
/// error is about ε K / h² ≈ 1e-8 of the torques and the truncation h².
pub const EULER_LAGRANGE_STEP: f64 = 1e-4;

/// The steps from eq. (18) to eq. (19) at one point (η, η̇, η̈) of a
/// trajectory, for the Lagrangian L = K − P of eq. (16) with
/// K = ½ η̇ᵀ M(η) η̇ (eq. 21) and P = 0 (G = 0, as the paper finds for the
/// rotation). Torques are generalized torques on the Euler angles \[N m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerLagrangeSteps {
    /// Step 1: ∂L/∂η̇ = M η̇ (M symmetric) \[kg m²/s = N m s\].
    pub momentum: Vector3<f64>,
    /// Step 2: d/dt ∂L/∂η̇ = M η̈ + Ṁ η̇ \[N m\].
    pub momentum_rate: Vector3<f64>,
    /// Step 3: ∂L/∂ηₖ = ½ η̇ᵀ (∂M/∂ηₖ) η̇ \[N m\].
    pub lagrangian_gradient: Vector3<f64>,
    /// Step 4: eq. (18)'s left side from steps 2 and 3,
    /// M η̈ + Ṁ η̇ − ½ η̇ᵀ (∂M/∂η) η̇ \[N m\].
    pub eq18_lhs: Vector3<f64>,
    /// Eq. (19)'s left side with the given C: M η̈ + C η̇ \[N m\] (the
    /// torque τ the trajectory needs).
    pub eq19_lhs: Vector3<f64>,
    /// Eq. (18)'s left side d/dt(∂L/∂η̇) − ∂L/∂η differentiated
    /// numerically from L alone, with no M, Ṁ or C algebra \[N m\].
    pub eq18_lhs_from_lagrangian: Vector3<f64>,
}

impl EulerLagrangeSteps {
    /// max |eq. (19) − eq. (18)| \[N m\]: zero (to the differences' error)
    /// when C is the one the steps give, the Christoffel C.
    pub fn residual_n_m(&self) -> f64 {
        (self.eq19_lhs - self.eq18_lhs_from_lagrangian).amax()
    }
}

/// A mass matrix as a function of the angles: η \[rad\] → M \[kg m²\].
pub type MassMatrixFn<'a> = dyn Fn(&Vector3<f64>) -> Matrix3<f64> + 'a;

/// A Coriolis matrix as a function of the angles and rates: (η \[rad\],
/// η̇ \[rad/s\]) → C \[kg m²/s\].
pub type CoriolisMatrixFn<'a> = dyn Fn(&Vector3<f64>, &Vector3<f64>) -> Matrix3<f64> + 'a;

/// The steps from eq. (18) to eq. (19) at (η, η̇, η̈) \[rad, rad/s,
/// rad/s²\] for the mass matrix `mass` (η → M \[kg m²\]) and Coriolis
/// matrix `coriolis` ((η, η̇) → C \[kg m²/s\]); with the derived
/// [`mass_matrix`](crate::model::lagrange::mass_matrix) and
/// [`coriolis_matrix`](crate::model::lagrange::coriolis_matrix) the residual
/// is ≈ 0, with eqs. (22)–(23) as printed it is not. Every derivative of M
/// and L is a central difference of step [`EULER_LAGRANGE_STEP`], so any
/// M can be checked, printed or derived.
pub fn euler_lagrange_steps(
    mass: &MassMatrixFn<'_>,
    coriolis: &CoriolisMatrixFn<'_>,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
    eta_ddot: &Vector3<f64>,
) -> EulerLagrangeSteps {
    let h = EULER_LAGRANGE_STEP;
    let m = mass(eta);
    let unit = |k: usize| {
        let mut e = Vector3::zeros();
        e[k] = 1.0;
        e
    };
    let dm = |k: usize| (mass(&(eta + unit(k) * h)) - mass(&(eta - unit(k) * h))) / (2.0 * h);
    let dm = [dm(0), dm(1), dm(2)];
    let m_dot = dm[0] * eta_dot.x + dm[1] * eta_dot.y + dm[2] * eta_dot.z;
    let momentum = m * eta_dot;
    let momentum_rate = m * eta_ddot + m_dot * eta_dot;
    let lagrangian_gradient = Vector3::from_fn(|k, _| 0.5 * eta_dot.dot(&(dm[k] * eta_dot)));
    let eq18_lhs = momentum_rate - lagrangian_gradient;
    let eq19_lhs = m * eta_ddot + coriolis(eta, eta_dot) * eta_dot;
    // From L alone: L(η, η̇) = ½ η̇ᵀ M(η) η̇.
    let lagrangian = |q: &Vector3<f64>, q_dot: &Vector3<f64>| 0.5 * q_dot.dot(&(mass(q) * q_dot));
    let dl_dq_dot = |q: &Vector3<f64>, q_dot: &Vector3<f64>| {
        Vector3::from_fn(|k, _| {
            (lagrangian(q, &(q_dot + unit(k) * h)) - lagrangian(q, &(q_dot - unit(k) * h)))
                / (2.0 * h)
        })
    };
    let d_dt = (dl_dq_dot(&(eta + eta_dot * h), &(eta_dot + eta_ddot * h))
        - dl_dq_dot(&(eta - eta_dot * h), &(eta_dot - eta_ddot * h)))
        / (2.0 * h);
    let dl_dq = Vector3::from_fn(|k, _| {
        (lagrangian(&(eta + unit(k) * h), eta_dot) - lagrangian(&(eta - unit(k) * h), eta_dot))
            / (2.0 * h)
    });
    EulerLagrangeSteps {
        momentum,
        momentum_rate,
        lagrangian_gradient,
        eq18_lhs,
        eq19_lhs,
        eq18_lhs_from_lagrangian: d_dt - dl_dq,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lagrange::{coriolis_matrix, coriolis_matrix_eq23_printed, mass_matrix};

    /// A steady coning motion: pitch held at 30°, yawing at 2 rad/s, no
    /// acceleration. Newton–Euler says the body rates ω = W η̇ =
    /// (−ψ̇ Sθ, 0, ψ̇ Cθ) are constant in the body, so τ_body = ω × Iω =
    /// (0, p r (Ixx − Izz), 0), and the generalized torque Wᵀ τ_body has
    /// τ_θ = p r (Ixx − Izz) = 6.833e-3 N m: the steps must give the same.
    #[test]
    fn the_steps_of_18_to_19_give_newton_euler_for_the_derived_m_and_c() {
        let i = Vector3::new(4.856e-3, 4.856e-3, 8.801e-3);
        let eta = Vector3::new(0.0, 30f64.to_radians(), 0.4);
        let eta_dot = Vector3::new(0.0, 0.0, 2.0);
        let s = euler_lagrange_steps(
            &|q| mass_matrix(&i, q),
            &|q, qd| coriolis_matrix(&i, q, qd),
            &eta,
            &eta_dot,
            &Vector3::zeros(),
        );
        let (p, r) = (-2.0 * 0.5, 2.0 * 3f64.sqrt() / 2.0);
        let tau_theta = p * r * (i.x - i.z);
        // 1e-9 N m: central differences of step 1e-4 on smooth terms of
        // size 1e-2 (h² · 1e-2 = 1e-10), plus rounding ε K / h² ≈ 1e-12.
        for v in [s.eq19_lhs, s.eq18_lhs, s.eq18_lhs_from_lagrangian] {
            assert!((v.y - tau_theta).abs() < 1e-9, "{v} vs {tau_theta}");
            assert!(v.x.abs() < 1e-9 && v.z.abs() < 1e-9, "{v}");
        }
        assert!(s.residual_n_m() < 1e-9, "{}", s.residual_n_m());
        // Step 1: ∂L/∂η̇ = M η̇; ψ̇ alone: the third column of M times ψ̇.
        assert!((s.momentum - mass_matrix(&i, &eta).column(2) * 2.0).amax() < 1e-15);
    }

    /// With eqs. (22)–(23) as printed, the steps do not give the printed C:
    /// eq. (19) does not follow from eq. (18) for the printed matrices.
    #[test]
    fn the_printed_c_is_not_what_the_steps_give() {
        let (mm, l) = (0.117, 0.225);
        let eta = Vector3::new(0.35, 0.52, 0.7);
        let eta_dot = Vector3::new(0.5, -0.35, 0.2);
        let s = euler_lagrange_steps(
            &|q| crate::model::lagrange::mass_matrix_eq22_printed(mm, l, q),
            &|q, qd| coriolis_matrix_eq23_printed(mm, l, q, qd),
            &eta,
            &eta_dot,
            &Vector3::zeros(),
        );
        assert!(s.residual_n_m() > 1e-3, "{}", s.residual_n_m());
        // The steps themselves still agree with L (step 4 against L):
        // the printed M is not symmetric, so ∂L/∂η̇ = ½ (M + Mᵀ) η̇ ≠ M η̇,
        // and only the L route is right for it.
        assert!((s.eq18_lhs - s.eq18_lhs_from_lagrangian).amax() > 1e-4);
    }

    /// Any trajectory point, derived M and C: eq. (19) equals eq. (18)
    /// computed from L alone.
    #[test]
    fn derived_c_satisfies_the_euler_lagrange_equation_anywhere() {
        let i = Vector3::new(4.856e-3, 5.2e-3, 8.801e-3);
        for (eta, eta_dot, eta_ddot) in [
            (
                Vector3::new(0.35, 0.52, 0.7),
                Vector3::new(0.5, -0.35, 0.2),
                Vector3::new(1.0, 2.0, -3.0),
            ),
            (
                Vector3::new(-1.0, -0.9, 2.0),
                Vector3::new(3.0, 1.0, -2.0),
                Vector3::zeros(),
            ),
        ] {
            let s = euler_lagrange_steps(
                &|q| mass_matrix(&i, q),
                &|q, qd| coriolis_matrix(&i, q, qd),
                &eta,
                &eta_dot,
                &eta_ddot,
            );
            // 1e-8 N m: as above, with rates up to 3 rad/s.
            assert!(s.residual_n_m() < 1e-8, "{}", s.residual_n_m());
            assert!((s.eq18_lhs - s.eq19_lhs).amax() < 1e-8);
        }
    }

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
