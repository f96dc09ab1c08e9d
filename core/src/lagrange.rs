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

use crate::math;
use crate::newton_euler::{
    self, Dynamics, EulerTrig, ModelError, StateVector, Wrench, body_rates_from_euler_rates_matrix,
    join, split,
};
use crate::params::VehicleParams;
use crate::state::{N_MOTORS, State};

/// Mass matrix, eq. (22) **as printed**, for point motors of mass
/// `motor_mass_kg` [kg] at arm length `arm_length_m` [m], q = (φ, θ, ψ) [rad].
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

/// Mass matrix, corrected: M(η) = Wᵀ I W [kg m²], `inertia` = (Ixx, Iyy, Izz).
pub fn mass_matrix(inertia_kg_m2: &Vector3<f64>, eta: &Vector3<f64>) -> Matrix3<f64> {
    let w = body_rates_from_euler_rates_matrix(&EulerTrig::new(eta));
    w.transpose() * Matrix3::from_diagonal(inertia_kg_m2) * w
}

/// ∂M/∂φ, ∂M/∂θ, ∂M/∂ψ of the corrected mass matrix (∂M/∂ψ = 0).
pub fn mass_matrix_partials(inertia_kg_m2: &Vector3<f64>, eta: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    let t = EulerTrig::new(eta);
    let w = body_rates_from_euler_rates_matrix(&t);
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

/// Coriolis matrix, corrected, from the Christoffel symbols of the first kind:
/// C_kj = Σᵢ ½(∂M_kj/∂qᵢ + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇ᵢ. With it, Ṁ − 2C is
/// skew-symmetric and kinetic energy is conserved under zero torque.
pub fn coriolis_matrix(
    inertia_kg_m2: &Vector3<f64>,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    let dm = mass_matrix_partials(inertia_kg_m2, eta);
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

/// Generalized torque on η: Wᵀ τ_body [N m] (virtual work ωᵀτ = η̇ᵀ Wᵀ τ).
pub fn generalized_torque(eta: &Vector3<f64>, torque_in_body: &Vector3<f64>) -> Vector3<f64> {
    body_rates_from_euler_rates_matrix(&EulerTrig::new(eta)).transpose() * torque_in_body
}

/// Rotational kinetic energy ½ η̇ᵀ M η̇ [J] for any mass matrix `m`.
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
        &newton_euler::world_from_body_eq1(t),
        &wrench.thrust_in_body,
        &drag,
    )
}

fn euler_state_to_vector(s: &State) -> Result<StateVector, ModelError> {
    let t = EulerTrig::new(&s.euler);
    let eta_dot = newton_euler::euler_rates_from_body_rates(&t, &s.body_rates)?;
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
        if math::abs(t.c_theta) < newton_euler::COS_THETA_MIN {
            return Err(ModelError::EulerSingularity { theta_rad: eta.y });
        }
        let inertia = self.params.inertia_kg_m2();
        let m = mass_matrix(&inertia, &eta);
        let c = coriolis_matrix(&inertia, &eta, &eta_dot);
        let rhs = generalized_torque(&eta, &wrench.torque_in_body) - c * eta_dot;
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
    /// Motor mass used in eqs. (22)–(23): m/4 [kg] (estimated).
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
