//! Scenario files (`docs/scenarios.md`), in one pipeline: [`parse`] reads
//! the text and its TOML tables with the span of every value, [`validate`]
//! checks them into a [`Scenario`] (open loop) with an optional
//! [`ClosedSpec`] (closed loop), and [`crate::run::Run`] steps it. Errors are
//! [`ScenarioError`](crate::error::ScenarioError)s naming key and line.

use nalgebra::Vector3;
use quadlab_core::analysis::autotune::{AxisTune, TuneSetup, TuneSpec, tune_axis};
use quadlab_core::flight::commander::{Axis, Reference, SquareTarget, SquareWave};
use quadlab_core::flight::controller::ControllerConfig;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::stabilizer::StabilizerConfig;
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::model::actuator::ThrustFit;
use quadlab_core::model::newton_euler::Dynamics;
use quadlab_core::model::params::{LayoutPreset, VehicleParams};
use quadlab_core::model::rig::{RigModel, RigParams};
use quadlab_core::model::state::{N_MOTORS, State};
use quadlab_core::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, Plant, SensorMode};
use quadlab_core::sim::disturbance::Disturbances;
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{ModelKind, Simulator};

use crate::error::RunError;

pub mod parse;
pub mod validate;
mod validate_closed;

pub use parse::{Source, VehicleFile};

/// The `model` name of the single-axis rig.
pub const RIG_MODEL: &str = "rig-single-axis";

/// The closed-loop axes, in the order of [`ClosedSpec::given`].
const AXES: [Axis; 4] = [Axis::Roll, Axis::Pitch, Axis::Yaw, Axis::Altitude];

/// A parsed, validated scenario.
#[derive(Debug)]
pub struct Scenario {
    /// The model.
    pub model: ModelKind,
    /// The integrator.
    pub integrator: Integrator,
    /// Step [s].
    pub dt_s: f64,
    /// Number of steps: round(duration / dt).
    pub n_steps: u64,
    /// The vehicle.
    pub params: VehicleParams,
    /// Initial state (rotor speeds from the first input).
    pub initial: State,
    /// `(step index, rotor speeds)`: the speeds hold from that step on
    /// (open loop; empty in closed loop).
    pub inputs: Vec<(u64, [f64; N_MOTORS])>,
    /// The closed-loop settings, if the scenario has a `[controller]` table.
    pub closed: Option<ClosedSpec>,
    /// `model = "rig-single-axis"`: the single-axis rig (closed loop only).
    pub rig: bool,
}

/// Validated closed-loop settings.
#[derive(Debug)]
pub struct ClosedSpec {
    /// Controller with the gains given in the file (others zero).
    pub base: ControllerConfig,
    /// Which axes (roll, pitch, yaw, altitude) have gains in the file.
    pub given: [bool; 4],
    /// Tuning targets per axis.
    pub specs: [TuneSpec; 4],
    /// Control period [s].
    pub period_s: f64,
    /// Plant steps per control tick.
    pub steps_per_tick: u32,
    /// Reference schedule.
    pub reference: Reference,
    /// Sensors.
    pub sensors: SensorMode,
    /// Estimator.
    pub estimator: Estimator,
    /// Disturbances.
    pub disturbances: Disturbances,
    /// Rig parameters (used with `model = "rig-single-axis"`).
    pub rig: RigParams,
    /// The Throttle2AV fit.
    pub fit: ThrustFit,
    /// Motor lag [s].
    pub motor_lag_s: Option<f64>,
    /// Link loss time [s].
    pub link_loss_at_s: Option<f64>,
}

impl Scenario {
    /// The simulator at t = 0.
    pub fn simulator(&self) -> Result<Simulator, RunError> {
        Ok(Simulator::new(
            self.model.build(self.params),
            self.integrator,
            self.dt_s,
            &self.initial,
        )?)
    }

    /// t = n·dt [s], computed as n / (1/dt) when 1/dt is a whole number (as
    /// for dt = 0.001), so that the CSV shows 0.009 rather than 0.009000000000000001.
    pub fn time_of_step(&self, n: u64) -> f64 {
        let rate = 1.0 / self.dt_s;
        if (rate - rate.round()).abs() < 1e-9 * rate {
            n as f64 / rate.round()
        } else {
            n as f64 * self.dt_s
        }
    }
}

impl ClosedSpec {
    /// The plant: the scenario's model, or the rig.
    pub fn plant(&self, scn: &Scenario) -> Plant {
        if scn.rig {
            Plant::Rig(RigModel {
                vehicle: scn.params,
                rig: self.rig,
            })
        } else {
            Plant::Free(scn.model.build(scn.params))
        }
    }

    /// The tuner's setup about the scenario's initial state (its position,
    /// yaw and hover).
    /// Coulomb pivot friction is left out: its slope at rest (τ_c / ω_c of
    /// the smoothed sign) is not a small-signal gain, and would make the
    /// tuner think the rig heavily damped.
    pub fn tune_setup(&self, scn: &Scenario) -> Result<TuneSetup, RunError> {
        let plant = match self.plant(scn) {
            Plant::Rig(mut r) => {
                r.rig.coulomb_friction_n_m = 0.0;
                Plant::Rig(r)
            }
            p => p,
        };
        let mut x0 = scn.initial;
        x0.velocity = Vector3::zeros();
        x0.body_rates = Vector3::zeros();
        x0.euler.x = 0.0;
        x0.euler.y = 0.0;
        let xv = plant.vector_from_state(&x0)?;
        Ok(TuneSetup::hover(
            &plant,
            &scn.params,
            self.fit.curve,
            &xv,
            self.period_s,
            self.motor_lag_s,
            self.base,
        )?)
    }

    /// Tunes the axes whose gains the file does not give (`all`: every axis);
    /// on the rig only roll. Returns the controller and the tuning reports.
    pub fn tuned(
        &self,
        scn: &Scenario,
        all: bool,
    ) -> Result<(ControllerConfig, Vec<AxisTune>), RunError> {
        // An open-loop (manual) square wave needs no controller.
        let manual = matches!(
            self.reference.square_wave,
            Some(SquareWave {
                target: SquareTarget::MotorPair { .. },
                ..
            })
        );
        if manual && !all {
            return Ok((self.base, Vec::new()));
        }
        let mut setup = self.tune_setup(scn)?;
        let mut reports = Vec::new();
        for (i, axis) in AXES.iter().enumerate() {
            if (self.given[i] && !all) || (scn.rig && *axis != Axis::Roll) {
                continue;
            }
            let (report, cfg) = tune_axis(&setup, *axis, &self.specs[i])?;
            setup.base = cfg;
            reports.push(report);
        }
        Ok((setup.base, reports))
    }

    /// The closed-loop simulator with controller `controller`.
    pub fn simulator(
        &self,
        scn: &Scenario,
        controller: ControllerConfig,
    ) -> Result<ClosedLoop, RunError> {
        let config = ClosedLoopConfig {
            dt_s: scn.dt_s,
            integrator: scn.integrator,
            control_period_steps: self.steps_per_tick,
            motor_lag_s: self.motor_lag_s,
            sensors: self.sensors,
            disturbances: self.disturbances,
            link_loss_at_s: self.link_loss_at_s,
            ..ClosedLoopConfig::default()
        };
        let stab = StabilizerConfig {
            control_period_s: self.period_s,
            controller,
            supervisor: SupervisorConfig::default(),
        };
        Ok(ClosedLoop::new(
            self.plant(scn),
            scn.params,
            self.fit.curve,
            stab,
            self.estimator,
            self.reference,
            config,
            &scn.initial,
        )?)
    }
}

/// Layout names, for help texts.
pub fn layout_names() -> String {
    LayoutPreset::ALL
        .iter()
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}
