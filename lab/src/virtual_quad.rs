//! The virtual quadcopter: the core vehicle program ([`Vehicle`]) flying a
//! simulated plant, exchanging exactly the bytes the board would. The
//! browser's Device page and `quadlab sitl` run it.
//!
//! The plant side is core's [`PlantSim`] (the same plant, motors, IMU,
//! HC-SR04 and disturbance code as the closed-loop simulator); the only
//! stabilizer is the vehicle's own. The set-up comes from the built-in
//! scenarios: `rig-single-axis` (the paper's single-axis rig, the default)
//! or `hover` (free flight), with their vehicle, thrust curve, roll gains
//! (auto-tuned as `quadlab simulate` does), estimator and simulated sensors;
//! the noise seed is the caller's. Free flight adds a floor at z = 0, which
//! the plant does not model: the vehicle rests there level and still.
//!
//! Time is the caller's: [`VirtualQuad::advance_to`] steps the physics at
//! the scenario's dt (1 ms) and the vehicle at its control period (10 ms;
//! shorter for a telemetry rate above 100 Hz, see
//! [`VirtualQuadConfig::telemetry_rate_hz`]), as a zero-order hold. Everything is deterministic for a given seed and
//! sequence of calls.

use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::{
    alpha_from_time_constant, time_constant_from_alpha,
};
use quadlab_core::flight::mixer::MixerError;
use quadlab_core::flight::protocol::ParamId;
use quadlab_core::flight::protocol::VehicleKind;
use quadlab_core::flight::protocol::VehicleMode;
use quadlab_core::flight::protocol::messages::FirmwareVersion;
use quadlab_core::flight::stabilizer::{Stabilizer, StabilizerConfig};
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::vehicle::{Vehicle, VehicleConfig, VehicleError};
use quadlab_core::model::state::{N_MOTORS, State};
use quadlab_core::nalgebra::Vector3;
use quadlab_core::sim::closed_loop::{ClosedLoopConfig, ClosedLoopError, SensorMode};
use quadlab_core::sim::plant_sim::PlantSim;

use crate::error::{RunError, ScenarioError};
use crate::scenario::{ClosedSpec, Scenario, Source};
use crate::setup::BUILTIN_SCENARIOS;

/// Which plant the virtual quadcopter flies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VirtualPlant {
    /// The single-axis rig of the paper's experiment (only roll free), as in
    /// the `rig-single-axis` scenario (default).
    #[default]
    Rig,
    /// The free vehicle of the `hover` scenario, starting at rest on a floor
    /// at z = 0.
    FreeFlight,
}

/// Settings of a virtual quadcopter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VirtualQuadConfig {
    /// The plant (default the rig).
    pub plant: VirtualPlant,
    /// Seed of the IMU and sonar noise (default 11, the rig scenario's).
    pub seed: u64,
    /// The telemetry rate at boot and after "revert to defaults" \[Hz\],
    /// 1–1000 (`None`: the vehicle's default, 50 Hz). The vehicle sends at
    /// most one frame per control period, so above the scenario's 100 Hz
    /// control rate the control period shortens to the longest whole
    /// number of plant steps (1 ms) within one telemetry period, and the
    /// roll gains and the filter's α are derived for that period (the
    /// filter keeps its time constant).
    pub telemetry_rate_hz: Option<u32>,
}

impl Default for VirtualQuadConfig {
    fn default() -> Self {
        VirtualQuadConfig {
            plant: VirtualPlant::Rig,
            seed: 11,
            telemetry_rate_hz: None,
        }
    }
}

/// The telemetry rates a virtual quadcopter takes \[Hz\] (the
/// `telemetry_rate` parameter's range).
pub const TELEMETRY_RATES_HZ: std::ops::RangeInclusive<u32> = 1..=1000;

/// Why a virtual quadcopter could not be built.
#[derive(Debug, thiserror::Error)]
pub enum VirtualQuadError {
    /// The built-in scenario is missing or invalid (a build defect).
    #[error("virtual quadcopter: built-in scenario: {0}")]
    Scenario(Box<ScenarioError>),
    /// The built-in scenario has no closed-loop tables (a build defect).
    #[error("virtual quadcopter: built-in scenario `{0}` is not closed loop")]
    NotClosedLoop(&'static str),
    /// Tuning the roll gains failed.
    #[error("virtual quadcopter: {0}")]
    Run(#[from] RunError),
    /// The layout cannot be mixed.
    #[error("virtual quadcopter: {0}")]
    Mixer(MixerError),
    /// The plant refused its settings or initial state.
    #[error("virtual quadcopter: {0}")]
    Plant(ClosedLoopError),
    /// The vehicle program refused the stabilizer's settings.
    #[error("{0}")]
    Vehicle(#[from] VehicleError),
    /// The telemetry rate is outside [`TELEMETRY_RATES_HZ`].
    #[error("virtual quadcopter: telemetry rate {0} Hz: must be 1–1000 Hz")]
    TelemetryRate(u32),
}

/// What to draw: the true state and what the vehicle does, at
/// [`VirtualQuadState::time_s`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualQuadState {
    /// Time since start \[s\].
    pub time_s: f64,
    /// The plant's true state (SI, radians).
    pub state: State,
    /// The motor commands in effect \[%\], 0–100.
    pub motors_pct: [f64; N_MOTORS],
    /// Whether the motors may run.
    pub armed: bool,
    /// The vehicle's mode.
    pub mode: VehicleMode,
    /// Why the plant stopped, if it did (e.g. the rig went past ±90°); the
    /// vehicle keeps running and the plant stays frozen.
    pub fault: Option<ClosedLoopError>,
}

/// The virtual quadcopter.
#[derive(Clone, Debug)]
pub struct VirtualQuad {
    sim: PlantSim,
    vehicle: Vehicle,
    plant: VirtualPlant,
    /// Steps of the vehicle's clock (the plant's stops on a fault).
    n_steps: u64,
    motors_pct: [f64; N_MOTORS],
    fault: Option<ClosedLoopError>,
    /// The vehicle's frames taken out of its outbox after each tick, so that
    /// a catch-up over many ticks loses none to the outbox's 2 KiB (at most
    /// [`MAX_BACKLOG`] bytes).
    backlog: Vec<u8>,
}

/// The most output bytes held between two [`VirtualQuad::drain_output`]
/// calls; beyond it the vehicle's outbox fills and drops (and counts) its
/// reports, as a board's would \[bytes\].
pub const MAX_BACKLOG: usize = 256 * 1024;

/// Shortens `spec`'s control period, if need be, so that the vehicle can
/// send `rate_hz` frames per second (one per control period at most): to
/// the longest whole number of plant steps `dt_s` \[s\] within one
/// telemetry period, at least one. The complementary filter keeps its time
/// constant (its α is derived again for the new period).
fn shorten_control_period(spec: &mut ClosedSpec, dt_s: f64, rate_hz: u32) {
    let steps = ((1.0 / (f64::from(rate_hz) * dt_s)) + 1e-9)
        .floor()
        .max(1.0) as u32;
    if steps >= spec.steps_per_tick {
        return;
    }
    let period_s = f64::from(steps) * dt_s;
    if let Estimator::Complementary(f) = &mut spec.estimator {
        let tau_s = time_constant_from_alpha(f.alpha, spec.period_s);
        f.alpha = alpha_from_time_constant(tau_s, period_s);
    }
    spec.steps_per_tick = steps;
    spec.period_s = period_s;
}

fn builtin(name: &'static str) -> Result<Scenario, VirtualQuadError> {
    let text = BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("", |(_, t)| *t);
    Scenario::parse(&Source { name, text }).map_err(|e| VirtualQuadError::Scenario(Box::new(e)))
}

impl VirtualQuad {
    /// A virtual quadcopter at t = 0: disarmed, motors 0, waiting for a
    /// handshake.
    pub fn new(config: VirtualQuadConfig) -> Result<VirtualQuad, VirtualQuadError> {
        let name = match config.plant {
            VirtualPlant::Rig => "rig-single-axis",
            VirtualPlant::FreeFlight => "hover",
        };
        let mut scenario = builtin(name)?;
        if let Some(hz) = config.telemetry_rate_hz {
            if !TELEMETRY_RATES_HZ.contains(&hz) {
                return Err(VirtualQuadError::TelemetryRate(hz));
            }
            let dt_s = scenario.dt_s;
            if let Some(spec) = scenario.closed.as_mut() {
                shorten_control_period(spec, dt_s, hz);
            }
        }
        let spec = scenario
            .closed
            .as_ref()
            .ok_or(VirtualQuadError::NotClosedLoop(name))?;
        let (controller, _) = spec.tuned(&scenario, false)?;
        let sensors = match spec.sensors {
            SensorMode::Simulated { imu, sonar, .. } => SensorMode::Simulated {
                imu,
                sonar,
                seed: config.seed,
            },
            SensorMode::Ideal => SensorMode::Ideal,
        };
        let sim_config = ClosedLoopConfig {
            dt_s: scenario.dt_s,
            integrator: scenario.integrator,
            control_period_steps: spec.steps_per_tick,
            motor_lag_s: spec.motor_lag_s,
            sensors,
            disturbances: spec.disturbances,
            link_loss_at_s: None,
            ..ClosedLoopConfig::default()
        };
        let mut initial = scenario.initial;
        initial.rotor_speeds = [0.0; N_MOTORS];
        if config.plant == VirtualPlant::FreeFlight {
            initial.position.z = 0.0;
            initial.velocity = Vector3::zeros();
        }
        let sim = PlantSim::new(
            spec.plant(&scenario),
            scenario.params,
            spec.fit.curve,
            sim_config,
            &initial,
        )
        .map_err(VirtualQuadError::Plant)?;
        let stabilizer = Stabilizer::new(
            &scenario.params,
            spec.fit.curve,
            StabilizerConfig {
                control_period_s: sim.control_period_s(),
                controller,
                supervisor: SupervisorConfig::default(),
            },
            spec.estimator,
            spec.reference,
        )
        .map_err(VirtualQuadError::Mixer)?;
        let mut vehicle = Vehicle::new(
            stabilizer,
            VehicleConfig {
                kind: VehicleKind::Virtual,
                firmware: FirmwareVersion::truncated(concat!(
                    "quadlab-virtual ",
                    env!("CARGO_PKG_VERSION")
                )),
            },
        )?;
        if let Some(hz) = config.telemetry_rate_hz {
            let mut defaults = *vehicle.defaults();
            defaults
                .set(ParamId::TelemetryRate, hz as f32)
                .and_then(|()| vehicle.set_defaults(defaults))
                .map_err(|_| VirtualQuadError::TelemetryRate(hz))?;
        }
        Ok(VirtualQuad {
            sim,
            vehicle,
            plant: config.plant,
            n_steps: 0,
            motors_pct: [0.0; N_MOTORS],
            fault: None,
            backlog: Vec::new(),
        })
    }

    /// Time since start \[s\].
    pub fn time_s(&self) -> f64 {
        self.n_steps as f64 * self.sim.dt_s()
    }

    /// The plant step \[s\] (1 ms).
    pub fn dt_s(&self) -> f64 {
        self.sim.dt_s()
    }

    /// Bytes from the ground, received now; the vehicle handles every
    /// command they complete at once (answers go to the output).
    pub fn push_bytes(&mut self, bytes: &[u8]) {
        let now_s = self.time_s();
        self.vehicle.on_bytes(now_s, bytes);
    }

    /// Steps until the time reaches `now_s` \[s\] (to within one plant
    /// step); an earlier time does nothing. Each step that starts a control
    /// period first runs the vehicle's tick on a fresh sensor sample.
    pub fn advance_to(&mut self, now_s: f64) {
        let dt = self.sim.dt_s();
        // Half a step of slack, so that 0.01 s is 10 steps, not 9.
        while (self.n_steps as f64 + 0.5) * dt <= now_s {
            self.step();
        }
    }

    /// Steps for `dt_s` \[s\] more (see [`VirtualQuad::advance_to`]).
    pub fn advance(&mut self, dt_s: f64) {
        self.advance_to(self.time_s() + dt_s);
    }

    fn step(&mut self) {
        let steps_per_tick = u64::from(self.sim.config().control_period_steps);
        if self.n_steps.is_multiple_of(steps_per_tick) {
            let now_s = self.time_s();
            let period_s = self.sim.control_period_s();
            let sensors = self.sim.sample_sensors(period_s);
            let commands = self.vehicle.tick(now_s, &sensors);
            self.motors_pct = commands.commands_pct;
            self.sim.set_commands(&commands.commands_pct);
            let outbox = self.vehicle.outbox_mut();
            if self.backlog.len() + outbox.pending().len() <= MAX_BACKLOG {
                self.backlog.extend_from_slice(outbox.pending());
                outbox.clear();
            }
        }
        self.n_steps += 1;
        if self.fault.is_some() {
            return;
        }
        if let Err(e) = self.sim.step() {
            self.fault = Some(e);
            return;
        }
        if self.plant == VirtualPlant::FreeFlight {
            self.floor();
        }
    }

    /// The floor at z = 0: below it, the vehicle rests there level and still.
    fn floor(&mut self) {
        let mut s = self.sim.state();
        if s.position.z >= 0.0 {
            return;
        }
        s.position.z = 0.0;
        s.velocity = Vector3::zeros();
        s.euler.x = 0.0;
        s.euler.y = 0.0;
        s.body_rates = Vector3::zeros();
        if let Err(e) = self.sim.set_state(&s) {
            self.fault = Some(e);
        }
    }

    /// Appends the encoded frames waiting for the ground to `out`, oldest
    /// first, and empties the vehicle's outbox.
    pub fn drain_output(&mut self, out: &mut Vec<u8>) {
        out.append(&mut self.backlog);
        let outbox = self.vehicle.outbox_mut();
        out.extend_from_slice(outbox.pending());
        outbox.clear();
    }

    /// What to draw.
    pub fn state(&self) -> VirtualQuadState {
        VirtualQuadState {
            time_s: self.time_s(),
            state: self.sim.state(),
            motors_pct: self.motors_pct,
            armed: self.vehicle.armed(),
            mode: self.vehicle.mode(),
            fault: self.fault,
        }
    }

    /// The vehicle program (parameters, link, counters).
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The plant side (true state, motors, settings).
    pub fn plant_sim(&self) -> &PlantSim {
        &self.sim
    }
}
