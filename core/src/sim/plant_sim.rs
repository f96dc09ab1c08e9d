//! The plant side of a closed loop: plant, motors, sensors and disturbances,
//! stepped with motor commands from outside. [`crate::sim::closed_loop::ClosedLoop`] puts its one
//! [`crate::flight::stabilizer::Stabilizer`] around it; the virtual
//! quadcopter (`quadlab-lab`) puts the vehicle program around it, whose own
//! stabilizer flies. Nothing allocates.
// The errors are small; `no_std` has no `Box`.
#![allow(clippy::result_large_err)]

use crate::flight::mixer::MixerError;
use crate::model::newton_euler::ModelError;
use crate::model::rig::RigModel;
use crate::sim::Model;
use crate::sim::integrate::Integrator;
use nalgebra::Vector3;

use crate::flight::types::{SensorData, StateEstimate};
use crate::kinematics::rotation;
use crate::model::actuator::{Motors, ThrustCurve};
use crate::model::newton_euler::{Dynamics, StateVector, Wrench, linear_drag_in_world_eq4};
use crate::model::params::VehicleParams;
use crate::model::state::{N_MOTORS, State};
use crate::sim::DIVERGENCE_LIMIT;
use crate::sim::MAX_ABS_PITCH_RAD;
use crate::sim::disturbance::Disturbances;
use crate::sim::sensors::imu::{Imu, ImuConfig};
use crate::sim::sensors::sonar::{Sonar, SonarConfig};

const NAMES: [&str; 12] = crate::model::state::VARIABLE_NAMES;

/// Plant, motors, sensors and disturbances at time t = n·dt, the motor
/// commands held (zero-order hold) until the next [`PlantSim::set_commands`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantSim {
    plant: Plant,
    params: VehicleParams,
    config: ClosedLoopConfig,
    n_steps: u64,
    x: StateVector,
    motors: Motors,
    imu: Imu,
    sonar: Sonar,
    /// The plant's wrench for `wrench_speeds`, cached: without motor lag the
    /// rotor speeds change only at control ticks.
    rotor_wrench: Wrench,
    wrench_speeds: [f64; N_MOTORS],
}

fn sensor_models(sensors: SensorMode) -> (Imu, Sonar) {
    let (imu, sonar, seed) = match sensors {
        SensorMode::Ideal => (ImuConfig::perfect(), SonarConfig::default(), 0),
        SensorMode::Simulated { imu, sonar, seed } => (imu, sonar, seed),
    };
    (Imu::new(imu, seed), Sonar::new(sonar, seed.wrapping_add(1)))
}

impl PlantSim {
    /// `plant` (vehicle `params`, Throttle2AV `curve`) at t = 0 in `initial`,
    /// whose rotor speeds are the motors' start; every motor command 0.
    /// `config.link_loss_at_s` is not used here (it is the stabilizer's).
    pub fn new(
        plant: Plant,
        params: VehicleParams,
        curve: ThrustCurve,
        config: ClosedLoopConfig,
        initial: &State,
    ) -> Result<PlantSim, ClosedLoopError> {
        if !(config.dt_s.is_finite() && config.dt_s > 0.0) || config.control_period_steps == 0 {
            return Err(ClosedLoopError::InvalidTimeStep { dt_s: config.dt_s });
        }
        if let Some((variable, value)) = initial.first_non_finite() {
            return Err(ClosedLoopError::InvalidInitialState { variable, value });
        }
        let x = plant
            .vector_from_state(initial)
            .map_err(|source| ClosedLoopError::Model { t_s: 0.0, source })?;
        let mut motors = Motors::new(curve, params.thrust_coefficient(), config.motor_lag_s);
        motors.set_rotor_speeds(initial.rotor_speeds);
        let (imu, sonar) = sensor_models(config.sensors);
        Ok(PlantSim {
            plant,
            params,
            config,
            n_steps: 0,
            x,
            motors,
            imu,
            sonar,
            rotor_wrench: plant.wrench(&initial.rotor_speeds),
            wrench_speeds: initial.rotor_speeds,
        })
    }

    /// Time t = n·dt \[s\].
    pub fn time_s(&self) -> f64 {
        self.n_steps as f64 * self.config.dt_s
    }
    /// Steps taken.
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }
    /// The plant step \[s\].
    pub fn dt_s(&self) -> f64 {
        self.config.dt_s
    }
    /// The control period, `control_period_steps` · dt \[s\].
    pub fn control_period_s(&self) -> f64 {
        self.config.dt_s * f64::from(self.config.control_period_steps)
    }
    /// Whether the current step is a control tick (t = 0, then every
    /// `control_period_steps` steps).
    pub fn at_control_tick(&self) -> bool {
        self.n_steps
            .is_multiple_of(u64::from(self.config.control_period_steps))
    }
    /// The true state.
    pub fn state(&self) -> State {
        self.plant
            .state_from_vector(&self.x, &self.motors.rotor_speeds_rad_s())
    }
    /// The settings.
    pub fn config(&self) -> &ClosedLoopConfig {
        &self.config
    }
    /// The vehicle.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }
    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// The motors (rotor speeds).
    pub fn motors(&self) -> &Motors {
        &self.motors
    }
    /// The disturbances, to add or clear some.
    pub fn disturbances_mut(&mut self) -> &mut Disturbances {
        &mut self.config.disturbances
    }

    /// Switches the sensor simulation (new noise streams from its seed).
    pub fn set_sensor_mode(&mut self, sensors: SensorMode) {
        (self.imu, self.sonar) = sensor_models(sensors);
        self.config.sensors = sensors;
    }

    /// Sets the motor lag τ \[s\] (`None`: off).
    pub fn set_motor_lag(&mut self, lag_s: Option<f64>) {
        let speeds = self.motors.rotor_speeds_rad_s();
        self.motors = Motors::new(
            *self.motors.curve(),
            self.params.thrust_coefficient(),
            lag_s,
        );
        self.motors.set_rotor_speeds(speeds);
        self.config.motor_lag_s = self.motors.lag_time_constant_s();
    }

    /// Replaces the true state (the rotor speeds are kept), e.g. for a
    /// contact the plant does not model. Refused, changing nothing, if a
    /// variable is not finite or the plant cannot take it.
    pub fn set_state(&mut self, state: &State) -> Result<(), ClosedLoopError> {
        if let Some((variable, value)) = state.first_non_finite() {
            return Err(ClosedLoopError::InvalidInitialState { variable, value });
        }
        self.x = self
            .plant
            .vector_from_state(state)
            .map_err(|source| ClosedLoopError::Model {
                t_s: self.time_s(),
                source,
            })?;
        Ok(())
    }

    /// Applies the motor commands \[%\], held from now on.
    pub fn set_commands(&mut self, commands_pct: &[f64; N_MOTORS]) {
        self.motors.set_commands(commands_pct);
    }

    /// The plant's wrench for `rotor_speeds` plus the disturbance
    /// (`force_in_world`, `torque_in_body`) at `state`.
    fn wrench_with(
        &mut self,
        rotor_speeds: &[f64; N_MOTORS],
        force_in_world: &Vector3<f64>,
        torque_in_body: &Vector3<f64>,
        state_euler: &Vector3<f64>,
    ) -> Wrench {
        if *rotor_speeds != self.wrench_speeds {
            self.rotor_wrench = self.plant.wrench(rotor_speeds);
            self.wrench_speeds = *rotor_speeds;
        }
        let mut w = self.rotor_wrench;
        if let Plant::Free(_) = self.plant
            && *force_in_world != Vector3::zeros()
        {
            let body_from_world = rotation::world_from_body(state_euler).inverse();
            let disturbance_in_body = body_from_world * force_in_world;
            w.force_in_body += disturbance_in_body;
        }
        w.torque_in_body += torque_in_body;
        w
    }

    /// Samples the sensors at the current time, over a control period of
    /// `control_period_s` \[s\] (the IMU's averaging window). Advances the
    /// noise streams.
    pub fn sample_sensors(&mut self, control_period_s: f64) -> SensorData {
        let t_s = self.time_s();
        let state = self.state();
        let (force_in_world, torque_in_body) = self.config.disturbances.at(t_s);
        let wrench = self.wrench_with(
            &state.rotor_speeds,
            &force_in_world,
            &torque_in_body,
            &state.euler,
        );
        let body_from_world = state.world_from_body().inverse();
        let gravity_up = Vector3::new(0.0, 0.0, self.params.gravity_m_s2());
        let specific_force_in_body = match self.plant {
            // The pivot holds the frame: the accelerometer reads −gravity.
            Plant::Rig(_) => body_from_world * gravity_up,
            Plant::Free(_) => {
                let drag_in_world =
                    linear_drag_in_world_eq4(self.params.linear_drag(), &state.velocity);
                (wrench.force_in_body + body_from_world * drag_in_world) / self.params.mass_kg()
            }
        };
        let truth = StateEstimate {
            euler_rad: state.euler,
            body_rates_rad_s: state.body_rates,
            altitude_m: state.position.z,
            vertical_velocity_m_s: state.velocity.z,
        };
        match self.config.sensors {
            SensorMode::Ideal => SensorData {
                fresh: true,
                gyro_rad_s: state.body_rates,
                accel_m_s2: specific_force_in_body,
                range_m: Some(state.position.z),
                truth: Some(truth),
            },
            SensorMode::Simulated { .. } => {
                let s =
                    self.imu
                        .sample(&state.body_rates, &specific_force_in_body, control_period_s);
                let (c_phi, c_theta) = (libm::cos(state.euler.x), libm::cos(state.euler.y));
                SensorData {
                    fresh: true,
                    gyro_rad_s: s.gyro_rad_s,
                    accel_m_s2: s.accel_m_s2,
                    range_m: self.sonar.sample(t_s, state.position.z, c_phi, c_theta),
                    truth: Some(truth),
                }
            }
        }
    }

    /// Advances one plant step with the commands held. On error the state
    /// stays at the last good step and nothing non-finite enters it.
    pub fn step(&mut self) -> Result<(), ClosedLoopError> {
        let dt = self.config.dt_s;
        let t_s = self.time_s();
        let euler = nalgebra::Vector3::new(self.x[6], self.x[7], self.x[8]);
        let (force_in_world, torque_in_body) = self.config.disturbances.at(t_s);
        let rotor_speeds = self.motors.advance(dt);
        let wrench = self.wrench_with(&rotor_speeds, &force_in_world, &torque_in_body, &euler);
        let t_next = t_s + dt;
        let next = self
            .config
            .integrator
            .step(&self.plant, &self.x, &wrench, dt)
            .map_err(|source| ClosedLoopError::Model {
                t_s: t_next,
                source,
            })?;
        for (i, v) in next.iter().enumerate() {
            if !v.is_finite() || v.abs() > DIVERGENCE_LIMIT {
                return Err(ClosedLoopError::Diverged {
                    t_s: t_next,
                    variable: NAMES[i],
                    value: if v.is_finite() { *v } else { self.x[i] },
                    limit: DIVERGENCE_LIMIT,
                });
            }
        }
        let limit = self.config.max_tilt_rad.min(MAX_ABS_PITCH_RAD);
        for i in [6, 7] {
            if next[i].abs() > limit {
                return Err(ClosedLoopError::Diverged {
                    t_s: t_next,
                    variable: NAMES[i],
                    value: next[i],
                    limit,
                });
            }
        }
        self.x = next;
        self.n_steps += 1;
        Ok(())
    }
}

/// What is being flown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plant {
    /// The free vehicle (any [`crate::sim::ModelKind`]).
    Free(Model),
    /// The single-axis rig (`model = "rig-single-axis"` in scenario files).
    Rig(RigModel),
}

impl Dynamics for Plant {
    #[inline]
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError> {
        match self {
            Plant::Free(m) => m.derivative(x, wrench),
            Plant::Rig(m) => m.derivative(x, wrench),
        }
    }
    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        match self {
            Plant::Free(m) => m.wrench(rotor_speeds),
            Plant::Rig(m) => m.wrench(rotor_speeds),
        }
    }
    fn vector_from_state(&self, state: &State) -> Result<StateVector, ModelError> {
        match self {
            Plant::Free(m) => m.vector_from_state(state),
            Plant::Rig(m) => m.vector_from_state(state),
        }
    }
    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
        match self {
            Plant::Free(m) => m.state_from_vector(x, rotor_speeds),
            Plant::Rig(m) => m.state_from_vector(x, rotor_speeds),
        }
    }
}

/// Sensor simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SensorMode {
    /// Exact gyro, accelerometer and range (and the truth for [`Estimator::Ideal`]).
    Ideal,
    /// The simulated IMU and HC-SR04, seeded.
    Simulated {
        /// IMU settings.
        imu: ImuConfig,
        /// Sonar settings.
        sonar: SonarConfig,
        /// Seed of the sensor noise (the sonar uses `seed + 1`).
        seed: u64,
    },
}

/// Closed-loop run settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoopConfig {
    /// Plant step \[s\] (default 0.001).
    pub dt_s: f64,
    /// Integrator (default RK4).
    pub integrator: Integrator,
    /// Plant steps per control tick (default 10: 10 ms at dt = 1 ms).
    pub control_period_steps: u32,
    /// Motor lag τ \[s\] (default `None`, as in the paper).
    pub motor_lag_s: Option<f64>,
    /// Sensors (default ideal).
    pub sensors: SensorMode,
    /// Disturbances (default none).
    pub disturbances: Disturbances,
    /// Time at which the link (heartbeat) is lost \[s\], to show the failsafe.
    pub link_loss_at_s: Option<f64>,
    /// A roll or pitch beyond this \[rad\] counts as divergence (default π/2).
    pub max_tilt_rad: f64,
}

impl Default for ClosedLoopConfig {
    fn default() -> Self {
        ClosedLoopConfig {
            dt_s: 1e-3,
            integrator: Integrator::Rk4,
            control_period_steps: 10,
            motor_lag_s: None,
            sensors: SensorMode::Ideal,
            disturbances: Disturbances::none(),
            link_loss_at_s: None,
            max_tilt_rad: core::f64::consts::FRAC_PI_2,
        }
    }
}

/// Why a closed-loop run stopped or could not start.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ClosedLoopError {
    /// `dt` or the control period is not positive.
    #[error("dt: must be finite and > 0 with at least one step per control period, got {dt_s}")]
    InvalidTimeStep {
        /// The step \[s\].
        dt_s: f64,
    },
    /// An initial state variable is not finite.
    #[error("initial state: {variable} must be finite, got {value}")]
    InvalidInitialState {
        /// Variable name.
        variable: &'static str,
        /// Its value.
        value: f64,
    },
    /// The layout cannot be mixed.
    #[error("{0}")]
    Mixer(MixerError),
    /// A variable left its range: the loop is unstable.
    #[error("closed loop diverged at t = {t_s:.3} s: {variable} = {value} (limit {limit})")]
    Diverged {
        /// Time \[s\].
        t_s: f64,
        /// Variable (`"phi"`, `"theta"`, `"x"`, …).
        variable: &'static str,
        /// Its value (finite: the last computed value, or the last good one if that was NaN).
        value: f64,
        /// The limit it crossed.
        limit: f64,
    },
    /// The model failed (e.g. Euler-angle singularity).
    #[error("model failed at t = {t_s:.3} s: {source}")]
    Model {
        /// Time \[s\].
        t_s: f64,
        /// The model's error.
        source: ModelError,
    },
}
