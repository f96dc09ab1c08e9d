//! The stage types of the flight stack (crazyflie's `stabilizer_types.h`):
//! one named type per boundary of [`crate::flight::stabilizer::Stabilizer::step`],
//! sensors → estimator → commander → supervisor → controller → mixer → motors.
//! Within `flight`, the stages import these, and only the stabilizer imports
//! the stages.

use nalgebra::Vector3;

use crate::model::state::N_MOTORS;

/// Stage 1 → 2: one sensor sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorData {
    /// Whether this is a fresh sample (for the supervisor's sensor timeout).
    pub fresh: bool,
    /// Gyro: body rates (p, q, r) [rad/s], body frame.
    pub gyro_rad_s: Vector3<f64>,
    /// Accelerometer: specific force (acceleration minus gravity) [m/s²], body frame.
    pub accel_m_s2: Vector3<f64>,
    /// HC-SR04 range \[m\] along body −z, if a new echo arrived this tick.
    pub range_m: Option<f64>,
    /// Ground truth, only in simulation (for
    /// [`crate::flight::estimator::Estimator::Ideal`]).
    pub truth: Option<StateEstimate>,
}

/// Stage 2 → 3: the estimated state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateEstimate {
    /// ZYX Euler angles (φ, θ, ψ) \[rad\].
    pub euler_rad: Vector3<f64>,
    /// Body rates (p, q, r) [rad/s].
    pub body_rates_rad_s: Vector3<f64>,
    /// Height above ground \[m\] (earth z).
    pub altitude_m: f64,
    /// Vertical velocity [m/s] (earth z).
    pub vertical_velocity_m_s: f64,
}

/// How the setpoint is to be flown (the paper's functioning modes, §III.B).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlightMode {
    /// Angles and altitude are controlled ("single axis control" on the rig).
    Stabilize,
    /// Manual: the user's 0–100 command for each motor, passed to the motors.
    Manual([f64; N_MOTORS]),
}

/// Stage 3 → 4: the setpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint {
    /// Reference ZYX Euler angles (φ, θ, ψ) \[rad\].
    pub euler_rad: Vector3<f64>,
    /// Reference altitude \[m\].
    pub altitude_m: f64,
    /// Mode.
    pub mode: FlightMode,
}

impl Default for Setpoint {
    /// Level, at 0 m, stabilized.
    fn default() -> Self {
        Setpoint {
            euler_rad: Vector3::zeros(),
            altitude_m: 0.0,
            mode: FlightMode::Stabilize,
        }
    }
}

/// Stage 5 → 6: what the controller asks of the vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Control {
    /// Total thrust along body +z \[N\].
    pub thrust_n: f64,
    /// Body torque (τx, τy, τz) [N m].
    pub torque_in_body_n_m: Vector3<f64>,
}

/// Stage 6 → 7: motor commands.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorCommands {
    /// Commands \[%\], each in 0–100.
    pub commands_pct: [f64; N_MOTORS],
    /// How many commands had to be clamped into 0–100 this tick.
    pub n_clamped: u8,
    /// Whether the mixer's saturation policy had to cut torque or thrust.
    pub saturated: bool,
}
