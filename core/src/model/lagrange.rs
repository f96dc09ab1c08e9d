//! Euler–Lagrange model, paper eqs. (16)–(23).
//!
//! Generalized coordinates: the ZYX Euler angles η = (φ, θ, ψ). The
//! rotational kinetic energy is K = ½ ωᵀ I ω with ω = W(η) η̇ (eq. 14
//! corrected), so the mass matrix is **M(η) = Wᵀ I W**, the Coriolis matrix
//! follows from the Christoffel symbols of the first kind, G = 0 (the body
//! is symmetric), and the generalized torque is Wᵀ τ_body:
//!
//! M(η) η̈ + C(η, η̇) η̇ = Wᵀ τ_body      (eq. 19 with G = 0).
//!
//! The paper's printed M (22) and C (23) are kept (`_printed`) so lessons
//! can show what is wrong with them.

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::euler_rates::{
    COS_THETA_MIN, body_rates_from_euler_rates_matrix, euler_rates_from_body_rates,
};
use crate::kinematics::rotation::{EulerTrig, world_from_body_eq1};
use crate::math;
use crate::model::newton_euler::{self, Dynamics, ModelError, StateVector, Wrench, join, split};
use crate::model::params::VehicleParams;
use crate::model::state::{N_MOTORS, State};

/// Mass matrix, eq. (22) **as printed**, for point motors of mass
/// `motor_mass_kg` \[kg\] at arm length `arm_length_m` \[m\], q = (φ, θ, ψ) \[rad\].
/// It is not symmetric (m13 = 4ml² but m31 = 2ml² Sφ Sψ) and not always
/// positive definite (see tests).
pub fn mass_matrix_eq22_printed(
    motor_mass_kg: f64,
    arm_length_m: f64,
    eta: &Vector3<f64>,
) -> Matrix3<f64> {
    let c = 2.0 * motor_mass_kg * arm_length_m * arm_length_m;
    let (sx, sy, sz) = (libm::sin(eta.x), libm::sin(eta.y), libm::sin(eta.z));
    let cz = libm::cos(eta.z);
    #[rustfmt::skip]
    let m = Matrix3::new(
        c,           0.0,         2.0 * c,
        0.0,         c,           c * sy * cz,
        c * sx * sz, c * sy * sz, 2.0 * c,
    );
    m
}

/// Coriolis matrix, eq. (23) **as printed**. The printed entries multiply by
/// a bare q (e.g. `c11 = 2ml² q_z S(q_z) C(q_x)`); C η̇ has units of torque
/// only if that factor is a rate, so it is read as q̇ here.
pub fn coriolis_matrix_eq23_printed(
    motor_mass_kg: f64,
    arm_length_m: f64,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    let c = 2.0 * motor_mass_kg * arm_length_m * arm_length_m;
    let (sx, sy, sz) = (libm::sin(eta.x), libm::sin(eta.y), libm::sin(eta.z));
    let (cx, cy, cz) = (libm::cos(eta.x), libm::cos(eta.y), libm::cos(eta.z));
    let (dx, dy, dz) = (eta_dot.x, eta_dot.y, eta_dot.z);
    #[rustfmt::skip]
    let m = Matrix3::new(
        c * dz * sz * cx, 0.0,                           c * (dz * sx * cz + dx * cx * sz),
        0.0,              c * dz * sz * cy,              c * (dy * sz * cy + dz * cz * sy),
        c * (dz * sx * cz + dx * cx * sz), c * (dz * sy * cz + dy * cy * sz), c * (dy * sy * cz + dx * cz * sx),
    );
    m
}

/// Mass matrix, eq. (22) corrected: M(η) = Wᵀ I W [kg m²], `inertia` = (Ixx, Iyy, Izz).
/// The rotational kinetic energy ½ ωᵀ I ω (eq. (20) sums it over point masses)
/// written as the quadratic form ½ η̇ᵀ M η̇ of eq. (21), with ω = W η̇ (eq. 14).
pub fn mass_matrix(inertia_kg_m2: &Vector3<f64>, eta: &Vector3<f64>) -> Matrix3<f64> {
    mass_matrix_with_trig(inertia_kg_m2, &EulerTrig::new(eta))
}

/// [`mass_matrix`] from the angles' sines and cosines `t`, computed once
/// per evaluation by [`Lagrange`]'s derivative.
#[inline]
fn mass_matrix_with_trig(inertia_kg_m2: &Vector3<f64>, t: &EulerTrig) -> Matrix3<f64> {
    let w = body_rates_from_euler_rates_matrix(t);
    w.transpose() * Matrix3::from_diagonal(inertia_kg_m2) * w
}

/// ∂M/∂φ, ∂M/∂θ, ∂M/∂ψ of the corrected mass matrix (∂M/∂ψ = 0).
pub fn mass_matrix_partials(inertia_kg_m2: &Vector3<f64>, eta: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    mass_matrix_partials_with_trig(inertia_kg_m2, &EulerTrig::new(eta))
}

/// [`mass_matrix_partials`] from the sines and cosines `t`.
#[inline]
fn mass_matrix_partials_with_trig(
    inertia_kg_m2: &Vector3<f64>,
    t: &EulerTrig,
) -> [Matrix3<f64>; 3] {
    let w = body_rates_from_euler_rates_matrix(t);
    let i = Matrix3::from_diagonal(inertia_kg_m2);
    #[rustfmt::skip]
    let dw_dphi = Matrix3::new(
        0.0, 0.0,      0.0,
        0.0, -t.s_phi, t.c_phi * t.c_theta,
        0.0, -t.c_phi, -t.s_phi * t.c_theta,
    );
    #[rustfmt::skip]
    let dw_dtheta = Matrix3::new(
        0.0, 0.0, -t.c_theta,
        0.0, 0.0, -t.s_phi * t.s_theta,
        0.0, 0.0, -t.c_phi * t.s_theta,
    );
    let d = |dw: &Matrix3<f64>| {
        let a = dw.transpose() * i * w;
        a + a.transpose()
    };
    [d(&dw_dphi), d(&dw_dtheta), Matrix3::zeros()]
}

/// Coriolis matrix, eq. (23) corrected, from the Christoffel symbols of the first kind:
/// C_kj = Σᵢ ½(∂M_kj/∂qᵢ + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇ᵢ. Working out the
/// Euler–Lagrange equations, eq. (17) without and eq. (18) with generalized
/// torques, for the Lagrangian of eq. (16) gives eq. (19), M η̈ + C η̇ = τ, with
/// this C. With it, Ṁ − 2C is skew-symmetric and kinetic energy is conserved
/// under zero torque.
pub fn coriolis_matrix(
    inertia_kg_m2: &Vector3<f64>,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    coriolis_matrix_with_trig(inertia_kg_m2, &EulerTrig::new(eta), eta_dot)
}

/// [`coriolis_matrix`] from the sines and cosines `t`.
#[inline]
fn coriolis_matrix_with_trig(
    inertia_kg_m2: &Vector3<f64>,
    t: &EulerTrig,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    let dm = mass_matrix_partials_with_trig(inertia_kg_m2, t);
    let mut c = Matrix3::zeros();
    for k in 0..3 {
        for j in 0..3 {
            let mut sum = 0.0;
            for i in 0..3 {
                sum += 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * eta_dot[i];
            }
            c[(k, j)] = sum;
        }
    }
    c
}

/// Generalized torque on η, the τ of eqs. (18) and (19): Wᵀ τ_body [N m]
/// (virtual work ωᵀτ = η̇ᵀ Wᵀ τ).
pub fn generalized_torque(eta: &Vector3<f64>, torque_in_body: &Vector3<f64>) -> Vector3<f64> {
    generalized_torque_with_trig(&EulerTrig::new(eta), torque_in_body)
}

/// [`generalized_torque`] from the sines and cosines `t`.
#[inline]
fn generalized_torque_with_trig(t: &EulerTrig, torque_in_body: &Vector3<f64>) -> Vector3<f64> {
    body_rates_from_euler_rates_matrix(t).transpose() * torque_in_body
}

/// Rotational kinetic energy, eq. (21): K = ½ η̇ᵀ M η̇ \[J\] for any mass matrix
/// `m`; the K of the Lagrangian L = K − P of eq. (16).
pub fn kinetic_energy(m: &Matrix3<f64>, eta_dot: &Vector3<f64>) -> f64 {
    0.5 * eta_dot.dot(&(m * eta_dot))
}

/// The corrected Euler–Lagrange model. State vector
/// `[x, y, z, vx, vy, vz, φ, θ, ψ, φ̇, θ̇, ψ̇]`; translation as in eq. (10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lagrange {
    /// Vehicle parameters.
    pub params: VehicleParams,
}

/// The Euler–Lagrange model with the paper's printed M (22) and C (23), for
/// point motors of mass m/4 (an estimate: the model of eq. 22, where m11 =
/// 2ml² is the inertia of two point masses). Torque τ_body enters directly,
/// as eq. (19) is written. Translation as in eq. (10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagrangePrinted {
    /// Vehicle parameters.
    pub params: VehicleParams,
}

fn translational(
    params: &VehicleParams,
    t: &EulerTrig,
    velocity: &Vector3<f64>,
    wrench: &Wrench,
) -> Vector3<f64> {
    let drag = newton_euler::linear_drag_in_world_eq4(params.linear_drag(), velocity);
    newton_euler::acceleration_in_world_eq10(
        params.mass_kg(),
        params.gravity_m_s2(),
        &world_from_body_eq1(t),
        &wrench.force_in_body,
        &drag,
    )
}

fn euler_state_to_vector(s: &State) -> Result<StateVector, ModelError> {
    let t = EulerTrig::new(&s.euler);
    let eta_dot = euler_rates_from_body_rates(&t, &s.body_rates)?;
    Ok(join(&s.position, &s.velocity, &s.euler, &eta_dot))
}

fn euler_vector_to_state(x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
    let [position, velocity, euler, eta_dot] = split(x);
    let body_rates = body_rates_from_euler_rates_matrix(&EulerTrig::new(&euler)) * eta_dot;
    State {
        position,
        velocity,
        euler,
        body_rates,
        rotor_speeds: *rotor_speeds,
    }
}

fn solve(
    m: &Matrix3<f64>,
    rhs: &Vector3<f64>,
    eta: &Vector3<f64>,
) -> Result<Vector3<f64>, ModelError> {
    let singular = ModelError::SingularMassMatrix {
        eta: [eta.x, eta.y, eta.z],
    };
    let inv = m.try_inverse().ok_or(singular)?;
    let out = inv * rhs;
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(singular)
    }
}

impl Dynamics for Lagrange {
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError> {
        let [_, velocity, eta, eta_dot] = split(x);
        let t = EulerTrig::new(&eta);
        if math::abs(t.c_theta) < COS_THETA_MIN {
            return Err(ModelError::EulerSingularity { theta_rad: eta.y });
        }
        // One set of sines and cosines for M, C, Wᵀτ and R (each used to
        // compute its own: twelve sincos calls per evaluation instead of three).
        let inertia = self.params.inertia_kg_m2();
        let m = mass_matrix_with_trig(&inertia, &t);
        let c = coriolis_matrix_with_trig(&inertia, &t, &eta_dot);
        let rhs = generalized_torque_with_trig(&t, &wrench.torque_in_body) - c * eta_dot;
        let eta_ddot = solve(&m, &rhs, &eta)?;
        let acceleration = translational(&self.params, &t, &velocity, wrench);
        Ok(join(&velocity, &acceleration, &eta_dot, &eta_ddot))
    }

    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        Wrench::from_rotor_speeds(&self.params, rotor_speeds)
    }

    fn vector_from_state(&self, s: &State) -> Result<StateVector, ModelError> {
        euler_state_to_vector(s)
    }

    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
        euler_vector_to_state(x, rotor_speeds)
    }
}

impl LagrangePrinted {
    /// Motor mass used in eqs. (22)–(23): m/4 \[kg\] (estimated).
    pub fn motor_mass_kg(&self) -> f64 {
        self.params.mass_kg() / 4.0
    }
}

impl Dynamics for LagrangePrinted {
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError> {
        let [_, velocity, eta, eta_dot] = split(x);
        let t = EulerTrig::new(&eta);
        let (mm, l) = (self.motor_mass_kg(), self.params.arm_length_m());
        let m = mass_matrix_eq22_printed(mm, l, &eta);
        let c = coriolis_matrix_eq23_printed(mm, l, &eta, &eta_dot);
        let rhs = wrench.torque_in_body - c * eta_dot;
        let eta_ddot = solve(&m, &rhs, &eta)?;
        let acceleration = translational(&self.params, &t, &velocity, wrench);
        Ok(join(&velocity, &acceleration, &eta_dot, &eta_ddot))
    }

    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        Wrench::from_rotor_speeds(&self.params, rotor_speeds)
    }

    fn vector_from_state(&self, s: &State) -> Result<StateVector, ModelError> {
        euler_state_to_vector(s)
    }

    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
        euler_vector_to_state(x, rotor_speeds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::newton_euler::NewtonEuler;
    use crate::sim::integrate::Integrator;
    use crate::sim::{Model, Simulator};
    use crate::testutil::Rng;

    fn inertia() -> Vector3<f64> {
        VehicleParams::default().inertia_kg_m2()
    }

    fn random_eta(rng: &mut Rng) -> Vector3<f64> {
        Vector3::new(
            rng.range(-3.0, 3.0),
            rng.range(-1.3, 1.3),
            rng.range(-3.0, 3.0),
        )
    }

    /// Ṁ along η̇, by a central difference of `m`.
    fn m_dot(
        m: impl Fn(&Vector3<f64>) -> Matrix3<f64>,
        eta: &Vector3<f64>,
        eta_dot: &Vector3<f64>,
    ) -> Matrix3<f64> {
        let h = 1e-6;
        (m(&(eta + eta_dot * h)) - m(&(eta - eta_dot * h))) / (2.0 * h)
    }

    #[test]
    fn corrected_m_is_symmetric_positive_definite_and_matches_omega_energy() {
        let mut rng = Rng::new(20);
        let i = inertia();
        for _ in 0..100 {
            let eta = random_eta(&mut rng);
            let m = mass_matrix(&i, &eta);
            // Entries ~1e-2 kg m²: the two products differ by rounding only.
            assert!((m - m.transpose()).norm() < 1e-16);
            assert!(m.cholesky().is_some());
            let eta_dot = Vector3::new(
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
            );
            let w = crate::kinematics::euler_rates::body_rates_from_euler_rates(&eta, &eta_dot);
            let k_body = 0.5 * w.dot(&i.component_mul(&w));
            // Same quadratic form, two groupings: rounding at 1e-16 relative.
            assert!((kinetic_energy(&m, &eta_dot) - k_body).abs() < 1e-15);
        }
    }

    #[test]
    fn corrected_partials_match_finite_differences_and_c_is_skew_consistent() {
        let mut rng = Rng::new(21);
        let i = inertia();
        for _ in 0..100 {
            let eta = random_eta(&mut rng);
            let eta_dot = Vector3::new(
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
            );
            let md = m_dot(|e| mass_matrix(&i, e), &eta, &eta_dot);
            let dm = mass_matrix_partials(&i, &eta);
            let md_analytic = dm[0] * eta_dot.x + dm[1] * eta_dot.y + dm[2] * eta_dot.z;
            // M ~ 1e-2, h = 1e-6: truncation ~1e-14, rounding ~1e-12 / h·1e-16 ≈ 1e-12.
            assert!((md - md_analytic).norm() < 1e-9);
            let n = md - coriolis_matrix(&i, &eta, &eta_dot) * 2.0;
            assert!((n + n.transpose()).norm() < 1e-9, "Ṁ − 2C not skew: {n}");
        }
    }

    #[test]
    fn printed_m_is_not_symmetric_nor_always_positive_definite() {
        let (m_motor, l) = (0.468 / 4.0, 0.225);
        let m0 = mass_matrix_eq22_printed(m_motor, l, &Vector3::zeros());
        // m13 = 4 m l² but m31 = 0 at η = 0.
        assert!((m0[(0, 2)] - m0[(2, 0)]).abs() > 1e-3);
        // At φ = ψ = 90° the symmetric part has the 1–3 minor 2·4 − 3² < 0.
        let half_pi = core::f64::consts::FRAC_PI_2;
        let m = mass_matrix_eq22_printed(m_motor, l, &Vector3::new(half_pi, 0.3, half_pi));
        let sym = (m + m.transpose()) * 0.5;
        assert!(sym.cholesky().is_none());
        let ml2 = m_motor * l * l;
        let minor = sym[(0, 0)] * sym[(2, 2)] - sym[(0, 2)] * sym[(2, 0)];
        assert!((minor - (8.0 - 9.0) * ml2 * ml2).abs() < 1e-15);
    }

    #[test]
    fn printed_m_dot_minus_2c_is_not_skew() {
        let mut rng = Rng::new(22);
        let (m_motor, l) = (0.468 / 4.0, 0.225);
        let mut worst = 0.0_f64;
        for _ in 0..50 {
            let eta = random_eta(&mut rng);
            let eta_dot = Vector3::new(
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
            );
            let md = m_dot(|e| mass_matrix_eq22_printed(m_motor, l, e), &eta, &eta_dot);
            let n = md - coriolis_matrix_eq23_printed(m_motor, l, &eta, &eta_dot) * 2.0;
            worst = worst.max((n + n.transpose()).norm() / (m_motor * l * l));
        }
        // Order-1 violation relative to m l² (not finite-difference noise, ~1e-8).
        assert!(worst > 0.1, "worst = {worst}");
    }

    fn free_spin_state() -> State {
        let mut s = State::at_rest(Vector3::zeros(), 0.0);
        s.euler = Vector3::new(0.1, -0.2, 0.3);
        s.body_rates = Vector3::new(0.3, -0.2, 1.0);
        s
    }

    fn run_energy(model: Model, seconds: f64, energy: impl Fn(&StateVector) -> f64) -> (f64, f64) {
        let Ok(mut sim) = Simulator::new(model, Integrator::Rk4, 1e-3, &free_spin_state()) else {
            panic!("start")
        };
        let e0 = energy(sim.state_vector());
        let mut worst = 0.0_f64;
        for _ in 0..(seconds * 1e3).round() as usize {
            if sim.step().is_err() {
                return (e0, f64::INFINITY);
            }
            worst = worst.max((energy(sim.state_vector()) - e0).abs() / e0);
        }
        (e0, worst)
    }

    #[test]
    fn corrected_lagrange_conserves_kinetic_energy_over_10_s() {
        let p = VehicleParams::default();
        let i = p.inertia_kg_m2();
        let energy = |x: &StateVector| {
            let [_, _, eta, eta_dot] = split(x);
            kinetic_energy(&mass_matrix(&i, &eta), &eta_dot)
        };
        let (_, drift) = run_energy(Model::Lagrange(Lagrange { params: p }), 10.0, energy);
        eprintln!("corrected Lagrange energy drift over 10 s: {drift:e}");
        // Issue 3: ≤ 1e-9 relative over 10 s at dt = 1 ms (zero torque).
        assert!(drift < 1e-9, "drift = {drift}");
    }

    #[test]
    fn printed_lagrange_does_not_conserve_its_energy() {
        let p = VehicleParams::default();
        let model = LagrangePrinted { params: p };
        let (mm, l) = (model.motor_mass_kg(), p.arm_length_m());
        let energy = |x: &StateVector| {
            let [_, _, eta, eta_dot] = split(x);
            kinetic_energy(&mass_matrix_eq22_printed(mm, l, &eta), &eta_dot)
        };
        let (_, drift) = run_energy(Model::LagrangePrinted(model), 2.0, energy);
        eprintln!("printed Lagrange energy drift over 2 s: {drift:e}");
        // Percent-level drift (or a blow-up), against ≤ 1e-9 for the corrected model.
        assert!(drift > 1e-2, "drift = {drift}");
    }

    #[test]
    fn lagrange_agrees_with_newton_euler_over_2_s_random_inputs() {
        let p = VehicleParams::default();
        let mut rng = Rng::new(23);
        let s0 = crate::sim::hover_state(&p, Vector3::zeros());
        let mk = |m| Simulator::new(m, Integrator::Rk4, 1e-3, &s0).ok();
        let (Some(mut ne), Some(mut el)) = (
            mk(Model::NewtonEuler(NewtonEuler::new(p))),
            mk(Model::Lagrange(Lagrange { params: p })),
        ) else {
            panic!("start")
        };
        let hover = p.hover_rotor_speed_rad_s();
        let mut worst = 0.0_f64;
        for step in 0..2000 {
            if step % 100 == 0 {
                let w = [0; 4].map(|_| hover * rng.range(0.98, 1.02));
                assert!(ne.set_rotor_speeds(w).is_ok() && el.set_rotor_speeds(w).is_ok());
            }
            assert!(ne.step().is_ok() && el.step().is_ok());
            worst = worst.max((ne.state().euler - el.state().euler).amax());
        }
        eprintln!("Lagrange vs Newton-Euler, max angle difference over 2 s: {worst:e} rad");
        // Issue 3: ≤ 1e-8 rad over 2 s, same integrator and dt.
        assert!(worst < 1e-8, "worst = {worst}");
        assert!(
            ne.state().euler.amax() > 0.05,
            "inputs too weak to test anything"
        );
    }
}
