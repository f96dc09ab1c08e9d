//! The simulated state of the vehicle.

use nalgebra::{Rotation3, Vector3};

use crate::kinematics::rotation;

/// Number of rotors of the vehicle.
pub const N_MOTORS: usize = 4;

/// Full rigid-body state of the quadcopter plus its rotor speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Position of the centre of mass in the earth frame, z up \[m\].
    pub position: Vector3<f64>,
    /// Velocity of the centre of mass in the earth frame [m/s].
    pub velocity: Vector3<f64>,
    /// ZYX Euler angles (φ, θ, ψ) = (roll, pitch, yaw) \[rad\].
    pub euler: Vector3<f64>,
    /// Body rates (p, q, r) about the body x, y, z axes [rad/s].
    pub body_rates: Vector3<f64>,
    /// Rotor speeds ω₁…ω₄ in motor order [rad/s], always ≥ 0.
    pub rotor_speeds: [f64; N_MOTORS],
}

/// Names of the rigid-body variables, in CSV column order (`quadlab simulate`).
pub const VARIABLE_NAMES: [&str; 12] = [
    "x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r",
];

impl State {
    /// The first rigid-body variable that is not finite, as (name, value),
    /// in [`VARIABLE_NAMES`] order; `None` when all are finite.
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        let values = [self.position, self.velocity, self.euler, self.body_rates];
        values
            .iter()
            .flat_map(|v| v.iter().copied())
            .zip(VARIABLE_NAMES)
            .find(|(v, _)| !v.is_finite())
            .map(|(v, name)| (name, v))
    }

    /// A vehicle at rest at `position` \[m\], level, with every rotor at
    /// `rotor_speed` [rad/s].
    pub fn at_rest(position: Vector3<f64>, rotor_speed: f64) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            euler: Vector3::zeros(),
            body_rates: Vector3::zeros(),
            rotor_speeds: [rotor_speed; N_MOTORS],
        }
    }

    /// Rotation taking body-frame vectors into the earth frame, from the ZYX
    /// Euler angles: `world_from_body = Rz(ψ) · Ry(θ) · Rx(φ)`, the corrected
    /// eq. (1) of [`rotation::world_from_body_eq1`] (the same code path).
    pub fn world_from_body(&self) -> Rotation3<f64> {
        rotation::world_from_body(&self.euler)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_non_finite_names_the_variable() {
        let mut s = State::at_rest(Vector3::zeros(), 0.0);
        assert_eq!(s.first_non_finite(), None);
        s.body_rates.y = f64::NAN;
        s.velocity.z = f64::INFINITY;
        assert_eq!(s.first_non_finite(), Some(("vz", f64::INFINITY)));
    }

    #[test]
    fn world_from_body_is_zyx() {
        let mut s = State::at_rest(Vector3::zeros(), 0.0);
        s.euler = Vector3::new(0.1, -0.2, 0.3);
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -0.2)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
        let err = (s.world_from_body().matrix() - expected.matrix()).norm();
        // Two products of exact rotations: rounding only, a few ulp.
        assert!(err < 1e-14, "err = {err}");
    }
}
