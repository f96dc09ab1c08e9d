//! The single-axis test rig of the paper's physical experiment (§IV: "control
//! for a single axes was attempted"): the frame on a pivot along body X, so
//! only roll φ is free.
//!
//! `I_rig φ̈ = τx − c φ̇ − τ_c tanh(φ̇ / ω_c) − m g d sin φ`
//!
//! with the rig's inertia about the pivot I_rig, viscous pivot friction c,
//! Coulomb friction τ_c (smoothed over ω_c = 0.01 rad/s), and an optional
//! offset d of the centre of mass below the pivot (d > 0: the rig hangs like
//! a pendulum and is stable open loop; d < 0: above, an inverted pendulum,
//! unstable open loop).
//!
//! I_rig follows the parallel-axis theorem, I_rig = Ixx + m d² (Ixx about the
//! centre of mass), unless an explicit inertia about the pivot is given
//! ([`RigParams::pivot_inertia_override_kg_m2`], for a measured rig).
//!
//! The paper never describes a pivot: it says only that "control for a single
//! axes was attempted" on a "highly unstable" system. The pivot, its friction
//! and the offset d are QuadLab's assumptions.
//! The other state variables stay at their initial values. The simulated
//! accelerometer sits at the centre of mass and reads gravity only, which is
//! exact only for d = 0 (on the pivot axis); with d ≠ 0 the real sensor would
//! also feel the swing's tangential (d φ̈) and centripetal (d φ̇²) accelerations.

use nalgebra::Vector3;

use crate::math;
use crate::model::newton_euler::{
    Dynamics, ModelError, StateVector, Wrench, join, state_from_parts,
};
use crate::model::params::VehicleParams;
use crate::model::state::{N_MOTORS, State};

/// Rig parameters, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigParams {
    /// The swinging body's inertia about its own centre of mass, about the
    /// axis parallel to the pivot, Ixx [kg m²] (default: the vehicle's Ixx).
    pub com_inertia_kg_m2: f64,
    /// An explicit inertia about the pivot [kg m²] that replaces the
    /// parallel-axis value Ixx + m d² (None, the default: use Ixx + m d²).
    pub pivot_inertia_override_kg_m2: Option<f64>,
    /// Viscous pivot friction c [N m s/rad] (default 2e-3).
    pub viscous_friction_n_m_s: f64,
    /// Coulomb pivot friction τ_c [N m] (default 0).
    pub coulomb_friction_n_m: f64,
    /// Centre-of-mass offset d below the pivot \[m\] (default 0).
    pub com_offset_m: f64,
    /// Swinging mass m \[kg\] (default: the vehicle's).
    pub mass_kg: f64,
    /// Gravity g [m/s²].
    pub gravity_m_s2: f64,
}

/// Why rig parameters were rejected.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum RigError {
    /// A value is out of range.
    #[error("rig.{field}: must be finite and {rule}, got {value}")]
    Invalid {
        /// Scenario key.
        field: &'static str,
        /// The rule.
        rule: &'static str,
        /// The value.
        value: f64,
    },
}

impl RigParams {
    /// Defaults for `vehicle`: its Ixx and mass, c = 2e-3 N m s, no Coulomb
    /// friction, no offset, the inertia about the pivot from the
    /// parallel-axis theorem.
    pub fn for_vehicle(vehicle: &VehicleParams) -> RigParams {
        RigParams {
            com_inertia_kg_m2: vehicle.inertia_kg_m2().x,
            pivot_inertia_override_kg_m2: None,
            viscous_friction_n_m_s: 2e-3,
            coulomb_friction_n_m: 0.0,
            com_offset_m: 0.0,
            mass_kg: vehicle.mass_kg(),
            gravity_m_s2: vehicle.gravity_m_s2(),
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), RigError> {
        let check = |field, ok: bool, rule, value: f64| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(RigError::Invalid { field, rule, value })
            }
        };
        check(
            "com_inertia",
            self.com_inertia_kg_m2 > 0.0,
            "> 0",
            self.com_inertia_kg_m2,
        )?;
        if let Some(i) = self.pivot_inertia_override_kg_m2 {
            check("inertia", i > 0.0, "> 0", i)?;
        }
        check(
            "viscous_friction",
            self.viscous_friction_n_m_s >= 0.0,
            ">= 0",
            self.viscous_friction_n_m_s,
        )?;
        check(
            "coulomb_friction",
            self.coulomb_friction_n_m >= 0.0,
            ">= 0",
            self.coulomb_friction_n_m,
        )?;
        check("com_offset", true, "finite", self.com_offset_m)?;
        check("mass", self.mass_kg > 0.0, "> 0", self.mass_kg)?;
        Ok(())
    }

    /// Gravity stiffness m g d [N m/rad] (the small-angle restoring torque per radian).
    pub fn gravity_stiffness_n_m(&self) -> f64 {
        self.mass_kg * self.gravity_m_s2 * self.com_offset_m
    }

    /// The inertia about the pivot I_rig [kg m²]: the explicit override if
    /// one is set, else the parallel-axis value
    /// [`parallel_axis_inertia_kg_m2`]`(Ixx, m, d)` = Ixx + m d².
    pub fn inertia_about_pivot_kg_m2(&self) -> f64 {
        self.pivot_inertia_override_kg_m2.unwrap_or_else(|| {
            parallel_axis_inertia_kg_m2(self.com_inertia_kg_m2, self.mass_kg, self.com_offset_m)
        })
    }

    /// The rig's small-angle linear model about φ = 0 for a torque input of
    /// `torque_per_input_n_m` [N m per unit of input] (for the square wave,
    /// per % of u3 − u1: L T′(50 %)):
    /// `I φ̈ + c φ̇ + m g d φ = G u`. See [`RigLinearModel`].
    pub fn small_angle_model(&self, torque_per_input_n_m: f64) -> RigLinearModel {
        let i = self.inertia_about_pivot_kg_m2();
        let k = self.gravity_stiffness_n_m();
        let c = self.viscous_friction_n_m_s;
        RigLinearModel {
            inertia_about_pivot_kg_m2: i,
            stiffness_n_m: k,
            natural_frequency_rad_s: libm::sqrt(libm::fabs(k) / i),
            damping_ratio: c / (2.0 * libm::sqrt(libm::fabs(k) * i)),
            gain_rad_per_input: torque_per_input_n_m / k,
            time_constant_s: i / c,
            rate_gain_rad_s_per_input: torque_per_input_n_m / c,
        }
    }
}

/// The parallel-axis (Huygens–Steiner) theorem: the inertia [kg m²] about an
/// axis a distance `offset_m` from a parallel axis through the centre of
/// mass, I = I_cm + m d².
pub fn parallel_axis_inertia_kg_m2(com_inertia_kg_m2: f64, mass_kg: f64, offset_m: f64) -> f64 {
    com_inertia_kg_m2 + mass_kg * offset_m * offset_m
}

/// The rig's small-angle linear model `I φ̈ + c φ̇ + m g d φ = G u`
/// (from [`RigParams::small_angle_model`]).
///
/// For d > 0 (a hanging pendulum): φ(s)/u(s) = K ωn² / (s² + 2ζωn s + ωn²)
/// with ωn = √(m g d / I), ζ = c / (2√(m g d I)) and K = G / (m g d).
/// For d < 0 (inverted) the same magnitudes hold, but the pole pair is
/// real, one of them unstable at +√(m g |d| / I) (for small c), and K < 0.
/// For d = 0 the roll is a pure integral of the rate, which is first order:
/// p(s)/u(s) = (G/c) / (T s + 1) with T = I/c; then ωn = 0 and K is infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigLinearModel {
    /// I about the pivot [kg m²].
    pub inertia_about_pivot_kg_m2: f64,
    /// m g d [N m/rad].
    pub stiffness_n_m: f64,
    /// ωn = √(|m g d| / I) [rad/s].
    pub natural_frequency_rad_s: f64,
    /// ζ = c / (2√(|m g d| I)) [1].
    pub damping_ratio: f64,
    /// K = G / (m g d) [rad per unit of input].
    pub gain_rad_per_input: f64,
    /// The rate's time constant T = I / c [s] (the d = 0 rig).
    pub time_constant_s: f64,
    /// The rate's gain G / c [rad/s per unit of input] (the d = 0 rig).
    pub rate_gain_rad_s_per_input: f64,
}

/// The rig as a [`Dynamics`] model over the Newton–Euler state vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigModel {
    /// The vehicle on the rig (its motor layout makes the torque).
    pub vehicle: VehicleParams,
    /// The rig.
    pub rig: RigParams,
}

impl Dynamics for RigModel {
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError> {
        let r = &self.rig;
        let (phi, p) = (x[6], x[9]);
        let friction = r.viscous_friction_n_m_s * p + r.coulomb_friction_n_m * libm::tanh(p / 0.01);
        let gravity = r.gravity_stiffness_n_m() * math::sin_cos(phi).0;
        let p_dot = (wrench.torque_in_body.x - friction - gravity) / r.inertia_about_pivot_kg_m2();
        let mut d = StateVector::zeros();
        d[6] = p;
        d[9] = p_dot;
        Ok(d)
    }

    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        Wrench::from_rotor_speeds(&self.vehicle, rotor_speeds)
    }

    fn vector_from_state(&self, s: &State) -> Result<StateVector, ModelError> {
        let mut euler = Vector3::zeros();
        euler.x = s.euler.x;
        let mut rates = Vector3::zeros();
        rates.x = s.body_rates.x;
        Ok(join(&s.position, &Vector3::zeros(), &euler, &rates))
    }

    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
        state_from_parts(x, rotor_speeds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::integrate::Integrator;

    #[test]
    fn pendulum_frequency_and_friction_decay() {
        let vehicle = VehicleParams::default();
        let rig = RigParams {
            com_offset_m: 0.02,
            ..RigParams::for_vehicle(&vehicle)
        };
        let m = RigModel { vehicle, rig };
        let w = m.wrench(&[0.0; 4]);
        let mut x = StateVector::zeros();
        x[6] = 0.01;
        // Small-angle: ωn = √(m g d / I), ζ = c / (2 √(m g d I)).
        // I about the pivot: Ixx + m d² (parallel-axis theorem).
        let k = rig.gravity_stiffness_n_m();
        let i = rig.com_inertia_kg_m2 + rig.mass_kg * 0.02 * 0.02;
        let wn = (k / i).sqrt();
        let zeta = rig.viscous_friction_n_m_s / (2.0 * (k * i).sqrt());
        let lin = rig.small_angle_model(1.0);
        assert!((lin.natural_frequency_rad_s / wn - 1.0).abs() < 1e-12);
        assert!((lin.damping_ratio / zeta - 1.0).abs() < 1e-12);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        // Zero crossings of φ downwards: half-period spacing π/ωd.
        let dt = 1e-4;
        let mut crossings = [0.0; 3];
        let mut n = 0;
        let mut t = 0.0;
        while n < 3 {
            let Ok(next) = Integrator::Rk4.step(&m, &x, &w, dt) else {
                panic!()
            };
            t += dt;
            if (x[6] > 0.0) != (next[6] > 0.0) {
                crossings[n] = t;
                n += 1;
            }
            x = next;
        }
        let half = (crossings[2] - crossings[0]) / 2.0;
        // Crossing times to one step of 1e-4 s over a half period of ~0.3 s, and
        // sin φ ≈ φ at 0.01 rad (relative 2e-5): 0.1 % covers both.
        assert!(
            (half - core::f64::consts::PI / wd).abs() < 1e-3 * half,
            "{half}"
        );
        assert!(rig.validate().is_ok());
        assert!(
            RigParams {
                pivot_inertia_override_kg_m2: Some(-1.0),
                ..rig
            }
            .validate()
            .is_err()
        );
    }

    /// Time [s] between the first and the third downward zero crossing of a
    /// frictionless rig released from `phi0` [rad]: one full period.
    fn free_swing_period_s(rig: RigParams, phi0: f64) -> f64 {
        let vehicle = VehicleParams::default();
        let m = RigModel { vehicle, rig };
        let w = m.wrench(&[0.0; 4]);
        let mut x = StateVector::zeros();
        x[6] = phi0;
        let dt = 1e-4;
        let mut crossings = [0.0; 3];
        let mut n = 0;
        let mut k = 0u64;
        while n < 3 && k < 10_000_000 {
            let Ok(next) = Integrator::Rk4.step(&m, &x, &w, dt) else {
                panic!()
            };
            k += 1;
            if (x[6] > 0.0) != (next[6] > 0.0) {
                // Linear interpolation inside the step.
                let frac = x[6] / (x[6] - next[6]);
                crossings[n] = (k as f64 - 1.0 + frac) * dt;
                n += 1;
            }
            x = next;
        }
        crossings[2] - crossings[0]
    }

    /// The parallel-axis theorem against a simulated free swing: a rigid
    /// body of inertia Ixx about its centre of mass, hung a distance d below
    /// the pivot, is a compound pendulum of period 2π √((Ixx + m d²)/(m g d)).
    /// With Ixx alone (the old default) the lesson's rig at d = 0.1 m would
    /// swing 41 % faster.
    #[test]
    fn free_swing_period_follows_the_parallel_axis_theorem() {
        let vehicle = VehicleParams::default();
        let ixx = vehicle.inertia_kg_m2().x;
        let (m, g) = (vehicle.mass_kg(), vehicle.gravity_m_s2());
        for d in [0.02, 0.1, 0.3] {
            let rig = RigParams {
                com_offset_m: d,
                viscous_friction_n_m_s: 0.0,
                ..RigParams::for_vehicle(&vehicle)
            };
            let i_pivot = ixx + m * d * d;
            assert_eq!(rig.inertia_about_pivot_kg_m2(), i_pivot);
            let expected = 2.0 * core::f64::consts::PI * (i_pivot / (m * g * d)).sqrt();
            // 1e-3 rad: sin φ ≈ φ to 2e-7, the period to 1e-7 relative.
            let period = free_swing_period_s(rig, 1e-3);
            assert!(
                (period / expected - 1.0).abs() < 1e-5,
                "d = {d}: simulated {period} s, compound pendulum {expected} s"
            );
            let lin = rig.small_angle_model(1.0);
            assert!(
                (2.0 * core::f64::consts::PI / lin.natural_frequency_rad_s / period - 1.0).abs()
                    < 1e-5
            );
        }
        // The lesson's rig: m d² ≈ 4.7e-3 kg m², about Ixx again.
        let rig = RigParams {
            com_offset_m: 0.1,
            ..RigParams::for_vehicle(&vehicle)
        };
        let lin = rig.small_angle_model(1.0);
        assert!((lin.natural_frequency_rad_s - 6.94).abs() < 0.01, "{lin:?}");
        // An explicit override is the inertia about the pivot, as given.
        let measured = RigParams {
            pivot_inertia_override_kg_m2: Some(0.02),
            ..rig
        };
        assert_eq!(measured.inertia_about_pivot_kg_m2(), 0.02);
    }

    /// d < 0: the inverted rig falls away from φ = 0 (unstable open loop).
    #[test]
    fn inverted_rig_is_unstable() {
        let vehicle = VehicleParams::default();
        let rig = RigParams {
            com_offset_m: -0.05,
            ..RigParams::for_vehicle(&vehicle)
        };
        let m = RigModel { vehicle, rig };
        let w = m.wrench(&[0.0; 4]);
        let mut x = StateVector::zeros();
        x[6] = 1e-3;
        for _ in 0..5000 {
            let Ok(next) = Integrator::Rk4.step(&m, &x, &w, 1e-4) else {
                panic!()
            };
            x = next;
        }
        assert!(x[6] > 0.01, "{}", x[6]);
        assert!(rig.small_angle_model(1.0).gain_rad_per_input < 0.0);
    }
}
