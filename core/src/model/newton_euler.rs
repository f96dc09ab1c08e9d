//! Newton–Euler model, paper eqs. (2)–(13) and (24), assembled with the
//! rotation of eq. (1) and the Euler-rate maps of eqs. (14) and (24) from
//! [`crate::kinematics`].
//!
//! Each equation is one function whose doc cites its number. Where the paper
//! prints something wrong, the printed version is kept (suffix `_printed`)
//! beside the corrected one, and `tests` prove which is right.
//!
//! State vector (see [`StateVector`]): `[x, y, z, vx, vy, vz, φ, θ, ψ, p, q, r]`,
//! position and velocity in the earth frame (z up), ZYX Euler angles, body rates.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::kinematics::euler_rates::{
    EulerSingularity, euler_rates_eq24_printed, euler_rates_from_body_rates,
};
use crate::kinematics::rotation::{EulerTrig, world_from_body_eq1, world_from_body_eq1_printed};
use crate::model::params::VehicleParams;
use crate::model::state::{N_MOTORS, State};

/// The 12 integrated variables of a model. For Newton–Euler:
/// `[x, y, z, vx, vy, vz, φ, θ, ψ, p, q, r]`; for the Lagrange models the last
/// three are the Euler-angle rates `[φ̇, θ̇, ψ̇]`.
pub type StateVector = SVector<f64, 12>;

/// Why a model could not evaluate its right-hand side.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// |θ| is at 90°, where ZYX Euler angles are singular.
    #[error("Euler-angle singularity: theta = {theta_rad} rad")]
    EulerSingularity {
        /// The pitch angle θ \[rad\].
        theta_rad: f64,
    },
    /// The mass matrix of a Lagrange model cannot be inverted.
    #[error("singular mass matrix at phi = {}, theta = {}, psi = {} rad", eta[0], eta[1], eta[2])]
    SingularMassMatrix {
        /// Euler angles (φ, θ, ψ) \[rad\].
        eta: [f64; 3],
    },
}

impl From<EulerSingularity> for ModelError {
    fn from(e: EulerSingularity) -> ModelError {
        ModelError::EulerSingularity {
            theta_rad: e.theta_rad,
        }
    }
}

/// Thrust of one rotor, eq. (2): T = k ω² \[N\], `k` [N s²], `rotor_speed` [rad/s].
#[inline]
pub fn rotor_thrust_eq2(k: f64, rotor_speed_rad_s: f64) -> f64 {
    k * rotor_speed_rad_s * rotor_speed_rad_s
}

/// Total thrust in the body frame, eq. (3): `[0, 0, k Σ ωᵢ²]` \[N\], along body **+z**.
#[inline]
pub fn thrust_in_body_eq3(k: f64, rotor_speeds: &[f64; N_MOTORS]) -> Vector3<f64> {
    let total: f64 = rotor_speeds.iter().map(|w| rotor_thrust_eq2(k, *w)).sum();
    Vector3::new(0.0, 0.0, total)
}

/// Thrust as the DH section's text states it (§II.B, "always has the
/// direction of negative Z axis of the body frame") **as printed**: `[0, 0, −k Σ ωᵢ²]`.
/// With eq. (10)'s gravity `[0, 0, −mg]` this can never hover (see tests).
pub fn thrust_in_body_dh_text_printed(k: f64, rotor_speeds: &[f64; N_MOTORS]) -> Vector3<f64> {
    -thrust_in_body_eq3(k, rotor_speeds)
}

/// Linear drag in the earth frame, eq. (4): F_D = −k_d v \[N\], `k_d` [kg/s], `velocity` [m/s].
#[inline]
pub fn linear_drag_in_world_eq4(k_d: f64, velocity: &Vector3<f64>) -> Vector3<f64> {
    -k_d * velocity
}

/// Yaw torque, eq. (5) **as printed**: Σ (−1)^{i+1} b ωᵢ² [N m] with i = 1…4,
/// i.e. `b(+ω1² − ω2² + ω3² − ω4²)`: the opposite sign of eq. (6).
pub fn yaw_torque_eq5_printed(b: f64, rotor_speeds: &[f64; N_MOTORS]) -> f64 {
    let [w1, w2, w3, w4] = rotor_speeds.map(|w| w * w);
    b * (w1 - w2 + w3 - w4)
}

/// Yaw torque, eq. (6): `b(−ω1² + ω2² − ω3² + ω4²)` [N m]. Right for motors
/// 1, 3 ccw and 2, 4 cw (every preset layout).
pub fn yaw_torque_eq6(b: f64, rotor_speeds: &[f64; N_MOTORS]) -> f64 {
    let [w1, w2, w3, w4] = rotor_speeds.map(|w| w * w);
    b * (-w1 + w2 - w3 + w4)
}

/// Pitch torque about body y, eq. (7): `L k (−ω1² + ω3²)` [N m]; right for
/// motor 1 at (+L, 0) and motor 3 at (−L, 0), as the text says.
pub fn pitch_torque_eq7(l: f64, k: f64, rotor_speeds: &[f64; N_MOTORS]) -> f64 {
    let [w1, _, w3, _] = rotor_speeds.map(|w| w * w);
    l * k * (-w1 + w3)
}

/// Torque from motors 2 and 4 on the Y axis, eq. (8) **as printed**:
/// `L k (−ω2² + ω4²)` [N m]. The paper labels it τ_θ; motors on Y make a
/// torque about **x** (roll, τ_φ), and with motor 2 at (0, +L) its sign is flipped.
pub fn roll_torque_eq8_printed(l: f64, k: f64, rotor_speeds: &[f64; N_MOTORS]) -> f64 {
    let [_, w2, _, w4] = rotor_speeds.map(|w| w * w);
    l * k * (-w2 + w4)
}

/// Body torque, eq. (9) **as printed**:
/// `[L k(−ω1² + ω3²), L k(−ω2² + ω4²), b(−ω1² + ω2² − ω3² + ω4²)]` [N m].
/// It equals Σ r × F only for [`crate::model::params::LayoutPreset::PaperEq9`], not
/// for the layout of the text ([`crate::model::params::LayoutPreset::Plus`]).
pub fn torque_in_body_eq9_printed(
    l: f64,
    k: f64,
    b: f64,
    rotor_speeds: &[f64; N_MOTORS],
) -> Vector3<f64> {
    let [w1, w2, w3, w4] = rotor_speeds.map(|w| w * w);
    Vector3::new(
        l * k * (-w1 + w3),
        l * k * (-w2 + w4),
        b * (-w1 + w2 - w3 + w4),
    )
}

/// Body torque, eqs. (5)–(9) corrected: Σ rᵢ × (k ωᵢ² ẑ) + Σ sᵢ b ωᵢ² ẑ [N m],
/// from the vehicle's motor layout (see [`VehicleParams::mixer`]).
pub fn torque_in_body(params: &VehicleParams, rotor_speeds: &[f64; N_MOTORS]) -> Vector3<f64> {
    Wrench::from_rotor_speeds(params, rotor_speeds).torque_in_body
}

/// Translational dynamics, eq. (10): ẍ = ([0, 0, −mg] + R T_B + F_D) / m [m/s²].
/// `force_in_body` is T_B, the thrust of eq. (3), plus any external force
/// in the body frame \[N\]; `drag_in_world` is F_D of eq. (4) \[N\].
#[inline]
pub fn acceleration_in_world_eq10(
    mass_kg: f64,
    gravity_m_s2: f64,
    world_from_body: &Matrix3<f64>,
    force_in_body: &Vector3<f64>,
    drag_in_world: &Vector3<f64>,
) -> Vector3<f64> {
    let force_in_world = world_from_body * force_in_body;
    (force_in_world + drag_in_world) / mass_kg - Vector3::new(0.0, 0.0, gravity_m_s2)
}

/// Euler's rotational equation: eq. (11), I ω̇ + ω × Iω = τ, with the
/// diagonal inertia of eq. (12), solved for the rates' derivative as eq. (13):
/// ω̇ = I⁻¹(τ − ω × Iω) [rad/s²]; `inertia` = (Ixx, Iyy, Izz) [kg m²].
#[inline]
pub fn body_rates_derivative_eq13(
    inertia_kg_m2: &Vector3<f64>,
    body_rates: &Vector3<f64>,
    torque_in_body: &Vector3<f64>,
) -> Vector3<f64> {
    let angular_momentum = inertia_kg_m2.component_mul(body_rates);
    (torque_in_body - body_rates.cross(&angular_momentum)).component_div(inertia_kg_m2)
}

/// Force and torque in the body frame, held constant over an integration
/// step (the rotor speeds are held).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench {
    /// Total force in the body frame \[N\]: the rotor thrust of eq. (3)
    /// along body +z, plus any external force a closed loop adds.
    pub force_in_body: Vector3<f64>,
    /// Total torque in the body frame [N m].
    pub torque_in_body: Vector3<f64>,
}

impl Wrench {
    /// The corrected wrench: eq. (3) thrust and layout-derived torques.
    pub fn from_rotor_speeds(params: &VehicleParams, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        let w2 = nalgebra::Vector4::from(rotor_speeds.map(|w| w * w));
        let f = params.mixer() * w2;
        Wrench {
            force_in_body: Vector3::new(0.0, 0.0, f[0]),
            torque_in_body: Vector3::new(f[1], f[2], f[3]),
        }
    }

    /// The wrench as printed: eq. (3) thrust and eq. (9) torque.
    pub fn from_rotor_speeds_printed(
        params: &VehicleParams,
        rotor_speeds: &[f64; N_MOTORS],
    ) -> Wrench {
        Wrench {
            force_in_body: thrust_in_body_eq3(params.thrust_coefficient(), rotor_speeds),
            torque_in_body: torque_in_body_eq9_printed(
                params.arm_length_m(),
                params.thrust_coefficient(),
                params.torque_coefficient(),
                rotor_speeds,
            ),
        }
    }
}

/// A model `ẋ = f(x, wrench)` of the 12 state variables.
pub trait Dynamics {
    /// The time derivative of `x` under the constant `wrench`.
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError>;

    /// The wrench the rotor speeds produce in this model.
    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench;

    /// Packs a [`State`] into this model's state vector.
    fn vector_from_state(&self, state: &State) -> Result<StateVector, ModelError>;

    /// Unpacks this model's state vector into a [`State`] with these `rotor_speeds`.
    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State;
}

/// Splits a state vector into four 3-vectors.
#[inline]
pub fn split(x: &StateVector) -> [Vector3<f64>; 4] {
    [
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
        Vector3::new(x[6], x[7], x[8]),
        Vector3::new(x[9], x[10], x[11]),
    ]
}

/// The [`State`] whose position, velocity, Euler angles and body rates are
/// the four 3-vectors of `x` (the Newton–Euler layout), with `rotor_speeds`.
pub fn state_from_parts(x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
    let [position, velocity, euler, body_rates] = split(x);
    State {
        position,
        velocity,
        euler,
        body_rates,
        rotor_speeds: *rotor_speeds,
    }
}

/// Joins four 3-vectors into a state vector.
#[inline]
pub fn join(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> StateVector {
    StateVector::from_column_slice(&[a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z, d.x, d.y, d.z])
}

/// Which version of the paper's equations a model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Equations {
    /// The corrected equations.
    Corrected,
    /// Eq. (24) exactly as printed: printed R (1), η̇ = W ω, torque (9).
    Printed,
}

/// The Newton–Euler model of eq. (24): eqs. (1)–(14) assembled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonEuler {
    /// Vehicle parameters.
    pub params: VehicleParams,
    /// Corrected or printed equations.
    pub equations: Equations,
}

impl NewtonEuler {
    /// The corrected model.
    pub fn new(params: VehicleParams) -> NewtonEuler {
        NewtonEuler {
            params,
            equations: Equations::Corrected,
        }
    }
}

impl Dynamics for NewtonEuler {
    // Always inlined into the integrator's stages: with a plain `#[inline]`
    // LLVM kept it out of line (four calls per RK4 step, each result a
    // 12-vector through memory), and the core's step ran at 0.83× the flat
    // RK4 of `crate::bench::flat`; inlined, 0.98× (`quadlab bench --only
    // newton-euler-rk4-flat`). Inlining does not change the arithmetic.
    #[inline(always)]
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError> {
        let [_, velocity, euler, body_rates] = split(x);
        let trig = EulerTrig::new(&euler);
        let p = &self.params;
        let drag_in_world = linear_drag_in_world_eq4(p.linear_drag(), &velocity);
        let (world_from_body, euler_rates) = match self.equations {
            Equations::Corrected => (
                world_from_body_eq1(&trig),
                euler_rates_from_body_rates(&trig, &body_rates)?,
            ),
            Equations::Printed => (
                world_from_body_eq1_printed(&trig),
                euler_rates_eq24_printed(&trig, &body_rates),
            ),
        };
        let acceleration = acceleration_in_world_eq10(
            p.mass_kg(),
            p.gravity_m_s2(),
            &world_from_body,
            &wrench.force_in_body,
            &drag_in_world,
        );
        let angular_acceleration =
            body_rates_derivative_eq13(&p.inertia_kg_m2(), &body_rates, &wrench.torque_in_body);
        Ok(join(
            &velocity,
            &acceleration,
            &euler_rates,
            &angular_acceleration,
        ))
    }

    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        match self.equations {
            Equations::Corrected => Wrench::from_rotor_speeds(&self.params, rotor_speeds),
            Equations::Printed => Wrench::from_rotor_speeds_printed(&self.params, rotor_speeds),
        }
    }

    fn vector_from_state(&self, s: &State) -> Result<StateVector, ModelError> {
        Ok(join(&s.position, &s.velocity, &s.euler, &s.body_rates))
    }

    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
        state_from_parts(x, rotor_speeds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::{LayoutPreset, MotorLayout, VehicleSpec};
    use crate::testutil::Rng;

    fn spec_with(layout: LayoutPreset) -> VehicleParams {
        let s = VehicleSpec::with_default_values(layout);
        let Ok(p) = VehicleParams::new(s) else {
            panic!("invalid")
        };
        p
    }

    /// Σ rᵢ × Fᵢ + reactions, computed here independently of the mixer.
    fn torque_by_cross_products(
        layout: &MotorLayout,
        k: f64,
        b: f64,
        w: &[f64; 4],
    ) -> Vector3<f64> {
        let mut tau = Vector3::zeros();
        for (m, wi) in layout.motors.iter().zip(w) {
            let r = Vector3::new(m.position_m[0], m.position_m[1], 0.0);
            let f = Vector3::new(0.0, 0.0, k * wi * wi);
            tau += r.cross(&f) + Vector3::new(0.0, 0.0, m.spin.reaction_sign() * b * wi * wi);
        }
        tau
    }

    #[test]
    fn eq9_is_r_cross_f_only_for_the_paper_eq9_layout() {
        let mut rng = Rng::new(4);
        for _ in 0..50 {
            let w = [
                rng.range(300.0, 900.0),
                rng.range(300.0, 900.0),
                rng.range(300.0, 900.0),
                rng.range(300.0, 900.0),
            ];
            let eq9 = spec_with(LayoutPreset::PaperEq9);
            let (l, k, b) = (
                eq9.arm_length_m(),
                eq9.thrust_coefficient(),
                eq9.torque_coefficient(),
            );
            let printed = torque_in_body_eq9_printed(l, k, b, &w);
            let truth = torque_by_cross_products(eq9.layout(), k, b, &w);
            // Torques ~0.5 N m; rounding of sums of 4 terms.
            assert!((printed - truth).norm() < 1e-14);
            assert!((torque_in_body(&eq9, &w) - truth).norm() < 1e-14);
            // The text's layout (1, 3 on X; 2, 4 on Y) disagrees with (9) in rows 1 and 2.
            let plus = spec_with(LayoutPreset::Plus);
            let truth_plus = torque_by_cross_products(plus.layout(), k, b, &w);
            assert!((torque_in_body(&plus, &w) - truth_plus).norm() < 1e-14);
            assert!(
                (printed.x - truth_plus.x).abs() > 1e-6 || (printed.y - truth_plus.y).abs() > 1e-6
            );
            // Eq (7) is right for the plus layout, and is row 2 of the plus torque.
            assert!((pitch_torque_eq7(l, k, &w) - truth_plus.y).abs() < 1e-14);
            // Eq (8) is the roll torque with the sign flipped (motor 2 at +y).
            assert!((roll_torque_eq8_printed(l, k, &w) + truth_plus.x).abs() < 1e-14);
            // Eq (6) is the reaction torque; eq (5) as printed is its negative.
            assert!((yaw_torque_eq6(b, &w) - truth.z).abs() < 1e-16);
            assert!((yaw_torque_eq5_printed(b, &w) + truth.z).abs() < 1e-16);
        }
        // The paper-eq9 rows swap with plus: a roll torque needs motors on Y.
        let w = [700.0, 600.0, 600.0, 600.0];
        let plus = spec_with(LayoutPreset::Plus);
        let t_plus = torque_in_body(&plus, &w);
        // Motor 1 at +x pushing harder: r × F = (+L x̂) × (T ẑ) = −L T ŷ, no roll.
        assert!(t_plus.x.abs() < 1e-15 && t_plus.y < 0.0);
    }

    #[test]
    fn thrust_along_minus_z_cannot_hover_plus_z_does() {
        let p = VehicleParams::default();
        let w = [p.hover_rotor_speed_rad_s(); 4];
        let r = world_from_body_eq1(&EulerTrig::new(&Vector3::zeros()));
        let up = thrust_in_body_eq3(p.thrust_coefficient(), &w);
        let a =
            acceleration_in_world_eq10(p.mass_kg(), p.gravity_m_s2(), &r, &up, &Vector3::zeros());
        // k ω_h² · 4 = m g up to rounding of the square root (relative 1e-16).
        assert!(a.norm() < 1e-14, "a = {a}");
        let down = thrust_in_body_dh_text_printed(p.thrust_coefficient(), &w);
        let a =
            acceleration_in_world_eq10(p.mass_kg(), p.gravity_m_s2(), &r, &down, &Vector3::zeros());
        // The text's −Z thrust doubles gravity instead of cancelling it.
        assert!((a.z + 2.0 * p.gravity_m_s2()).abs() < 1e-13, "a = {a}");
    }

    /// A level vehicle hovering while it yaws must stay in place. With eq.
    /// (24) as printed (printed R, η̇ = W ω) it slides sideways.
    #[test]
    fn yawing_hover_stays_put_only_with_corrected_equations() {
        use crate::sim::integrate::Integrator;
        let p = VehicleParams::default();
        let mut s0 = crate::sim::hover_state(&p, Vector3::zeros());
        s0.body_rates = Vector3::new(0.0, 0.0, 1.0);
        let drift = |equations| {
            let model = NewtonEuler {
                params: p,
                equations,
            };
            let Ok(mut x) = model.vector_from_state(&s0) else {
                panic!("vector")
            };
            let w = model.wrench(&s0.rotor_speeds);
            for _ in 0..2000 {
                let Ok(next) = Integrator::Rk4.step(&model, &x, &w, 1e-3) else {
                    panic!("step")
                };
                x = next;
            }
            x[0].abs().max(x[1].abs())
        };
        // Corrected: R's third column stays (0, 0, 1) while ψ turns; rounding only.
        assert!(drift(Equations::Corrected) < 1e-12);
        // Printed: r13 = CψSθCφ − SψCφ = −sin ψ at φ = θ = 0, a sideways thrust.
        assert!(
            drift(Equations::Printed) > 0.1,
            "{}",
            drift(Equations::Printed)
        );
    }

    /// Torque-free: kinetic energy ½ωᵀIω and the angular momentum in the
    /// earth frame, R·I·ω, are conserved: an independent check of (1), (13)
    /// and (24) together.
    #[test]
    fn torque_free_rotation_conserves_energy_and_world_angular_momentum() {
        use crate::sim::integrate::Integrator;
        let p = VehicleParams::default();
        let model = NewtonEuler::new(p);
        let mut s0 = State::at_rest(Vector3::zeros(), 0.0);
        s0.euler = Vector3::new(0.1, -0.2, 0.3);
        s0.body_rates = Vector3::new(0.3, -0.2, 1.0);
        let Ok(mut x) = model.vector_from_state(&s0) else {
            panic!("vector")
        };
        let i = p.inertia_kg_m2();
        let invariants = |x: &StateVector| {
            let [_, _, e, w] = split(x);
            let l_world = world_from_body_eq1(&EulerTrig::new(&e)) * i.component_mul(&w);
            (0.5 * w.dot(&i.component_mul(&w)), l_world)
        };
        let (k0, l0) = invariants(&x);
        let no_torque = Wrench {
            force_in_body: Vector3::zeros(),
            torque_in_body: Vector3::zeros(),
        };
        for _ in 0..10_000 {
            let Ok(next) = Integrator::Rk4.step(&model, &x, &no_torque, 1e-3) else {
                panic!("step")
            };
            x = next;
        }
        let (k, l) = invariants(&x);
        // RK4 at 1 ms on rates ~1 rad/s: local error ~1e-15 per step; 1e-10 relative over 10 s is generous.
        assert!(
            (k - k0).abs() / k0 < 1e-10,
            "energy drift {}",
            (k - k0).abs() / k0
        );
        assert!(
            (l - l0).norm() / l0.norm() < 1e-10,
            "momentum drift {}",
            (l - l0).norm() / l0.norm()
        );
    }

    #[test]
    fn eq13_matches_eulers_equations() {
        // ω × Iω term: for ω along a principal axis it vanishes.
        let i = Vector3::new(1.0, 2.0, 3.0);
        let d = body_rates_derivative_eq13(&i, &Vector3::new(0.0, 0.0, 5.0), &Vector3::zeros());
        assert_eq!(d, Vector3::zeros());
        // Euler's equations: I1 ω̇1 = τ1 + (I2 − I3) ω2 ω3.
        let w = Vector3::new(0.3, -0.7, 1.1);
        let d = body_rates_derivative_eq13(&i, &w, &Vector3::new(0.5, 0.0, 0.0));
        assert!((d.x - (0.5 + (2.0 - 3.0) * w.y * w.z) / 1.0).abs() < 1e-15);
    }
}
