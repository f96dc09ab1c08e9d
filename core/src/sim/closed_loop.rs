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
use crate::flight::stabilizer::{Stabilizer, StabilizerConfig};
use crate::flight::supervisor::LinkEvents;
use crate::model::actuator::{Motors, ThrustCurve};
use crate::model::params::VehicleParams;
use crate::model::state::State;
use crate::sim::disturbance::Disturbances;
pub use crate::sim::plant_sim::{ClosedLoopConfig, ClosedLoopError, Plant, PlantSim, SensorMode};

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
