//! The single-axis test rig of the paper's physical experiment (§IV: "control
//! for a single axes was attempted"): the frame on a pivot along body X, so
//! only roll φ is free.
//!
//! `I_rig φ̈ = τx − c φ̇ − τ_c tanh(φ̇ / ω_c) − m g d sin φ`
//!
//! with the rig's inertia about the pivot I_rig, viscous pivot friction c,
//! Coulomb friction τ_c (smoothed over ω_c = 0.01 rad/s), and an optional
//! offset d of the centre of mass below the pivot (d > 0: the rig hangs like
//! a pendulum and is stable open loop; d < 0: above, unstable).
//! The other state variables stay at their initial values; the accelerometer
//! reads gravity only (the pivot holds the frame).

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
    /// Inertia about the pivot I_rig [kg m²] (default: the vehicle's Ixx).
    pub inertia_kg_m2: f64,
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
    /// friction, no offset.
    pub fn for_vehicle(vehicle: &VehicleParams) -> RigParams {
        RigParams {
            inertia_kg_m2: vehicle.inertia_kg_m2().x,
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
            "inertia",
            self.inertia_kg_m2 > 0.0,
            "> 0",
            self.inertia_kg_m2,
        )?;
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
        let p_dot = (wrench.torque_in_body.x - friction - gravity) / r.inertia_kg_m2;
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
        let k = rig.gravity_stiffness_n_m();
        let wn = (k / rig.inertia_kg_m2).sqrt();
        let zeta = rig.viscous_friction_n_m_s / (2.0 * (k * rig.inertia_kg_m2).sqrt());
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
                inertia_kg_m2: -1.0,
                ..rig
            }
            .validate()
            .is_err()
        );
    }
}
