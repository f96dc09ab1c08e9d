//! The closed-loop simulator: plant, motors, sensors and disturbances
//! ([`PlantSim`]) around one [`Stabilizer`], as the browser, the CLI and the
//! benches run it.
//!
//! Each call of [`ClosedLoop::step`] advances the plant one integration step
//! `dt`. At t = 0 and then every `control_period_steps` steps (10 × 1 ms =
//! the paper's 10 ms Task 2) it samples the sensors and runs
//! [`Stabilizer::step`]; the motor commands then hold until the next tick
//! (zero-order hold). So after `new` or `step`, the state, estimate,
//! setpoint and commands all belong to the current time, and the commands
//! are those in effect from now on. The
//! motors' optional lag and the disturbances act at every plant step.
//! Nothing allocates.
// The errors are small; `no_std` has no `Box`.
#![allow(clippy::result_large_err)]

use crate::flight::commander::Reference;
use crate::flight::controller::ControllerConfig;
use crate::flight::estimator::Estimator;
use crate::flight::mixer::MixerError;
use crate::flight::stabilizer::{Stabilizer, StabilizerConfig};
use crate::flight::supervisor::LinkEvents;
use crate::model::actuator::{Motors, ThrustCurve};
use crate::model::newton_euler::{Dynamics, ModelError, StateVector, Wrench};
use crate::model::params::VehicleParams;
use crate::model::rig::RigModel;
use crate::model::state::{N_MOTORS, State};
use crate::sim::Model;
use crate::sim::disturbance::Disturbances;
use crate::sim::integrate::Integrator;
pub use crate::sim::plant_sim::PlantSim;
use crate::sim::sensors::imu::ImuConfig;
use crate::sim::sensors::sonar::SonarConfig;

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

/// A closed-loop run: the plant side ([`PlantSim`]) around one [`Stabilizer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoop {
    sim: PlantSim,
    stabilizer: Stabilizer,
}

impl ClosedLoop {
    /// A run of `plant` (vehicle `params`, Throttle2AV `curve`) from
    /// `initial`, whose rotor speeds are the motors' start.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: Plant,
        params: VehicleParams,
        curve: ThrustCurve,
        stabilizer_config: StabilizerConfig,
        estimator: Estimator,
        reference: Reference,
        config: ClosedLoopConfig,
        initial: &State,
    ) -> Result<ClosedLoop, ClosedLoopError> {
        let sim = PlantSim::new(plant, params, curve, config, initial)?;
        let mut stab_config = stabilizer_config;
        stab_config.control_period_s = sim.control_period_s();
        let stabilizer = Stabilizer::new(&params, curve, stab_config, estimator, reference)
            .map_err(ClosedLoopError::Mixer)?;
        let mut run = ClosedLoop { sim, stabilizer };
        run.tick();
        Ok(run)
    }

    /// Time t = n·dt \[s\].
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }
    /// Steps taken.
    pub fn n_steps(&self) -> u64 {
        self.sim.n_steps()
    }
    /// The plant step \[s\].
    pub fn dt_s(&self) -> f64 {
        self.sim.dt_s()
    }
    /// The true state.
    pub fn state(&self) -> State {
        self.sim.state()
    }
    /// The stabilizer (estimate, setpoint, control, commands, stats).
    pub fn stabilizer(&self) -> &Stabilizer {
        &self.stabilizer
    }
    /// The stabilizer, to change the reference or the estimator.
    pub fn stabilizer_mut(&mut self) -> &mut Stabilizer {
        &mut self.stabilizer
    }
    /// Replaces the gains (bumpless restart of the controller).
    pub fn set_controller_config(&mut self, config: ControllerConfig) {
        self.stabilizer.set_controller_config(config);
    }
    /// Replaces the reference schedule.
    pub fn set_reference(&mut self, reference: Reference) {
        self.stabilizer.commander.reference = reference;
    }
    /// Switches the sensor simulation (new noise streams from its seed).
    pub fn set_sensor_mode(&mut self, sensors: SensorMode) {
        self.sim.set_sensor_mode(sensors);
    }
    /// Switches the estimator (the complementary filter restarts from the
    /// next accelerometer reading).
    pub fn set_estimator(&mut self, estimator: Estimator) {
        self.stabilizer.estimator = estimator;
    }
    /// Sets the motor lag τ \[s\] (`None`: off).
    pub fn set_motor_lag(&mut self, lag_s: Option<f64>) {
        self.sim.set_motor_lag(lag_s);
    }
    /// The disturbances, to add or clear some.
    pub fn disturbances_mut(&mut self) -> &mut Disturbances {
        self.sim.disturbances_mut()
    }
    /// The settings.
    pub fn config(&self) -> &ClosedLoopConfig {
        self.sim.config()
    }
    /// The vehicle.
    pub fn params(&self) -> &VehicleParams {
        self.sim.params()
    }
    /// The plant.
    pub fn plant(&self) -> &Plant {
        self.sim.plant()
    }
    /// The motors (rotor speeds).
    pub fn motors(&self) -> &Motors {
        self.sim.motors()
    }
    /// The plant side.
    pub fn plant_sim(&self) -> &PlantSim {
        &self.sim
    }

    /// Advances one plant step; on a control tick first runs the stabilizer.
    /// On error the state stays at the last good step and nothing non-finite
    /// enters it.
    pub fn step(&mut self) -> Result<(), ClosedLoopError> {
        self.sim.step()?;
        if self.sim.at_control_tick() {
            self.tick();
        }
        Ok(())
    }

    /// A control tick at the current time: sensors → [`Stabilizer::step`] →
    /// motor commands, which then hold until the next tick.
    fn tick(&mut self) {
        let t_s = self.sim.time_s();
        let sensors = self.sim.sample_sensors(self.stabilizer.control_period_s());
        let link = LinkEvents {
            heartbeat: self.sim.config().link_loss_at_s.is_none_or(|t| t_s < t),
            arm: self.sim.n_steps() == 0,
            disarm: false,
        };
        let commands = self.stabilizer.step(t_s, &sensors, &link);
        self.sim.set_commands(&commands.commands_pct);
    }
}
