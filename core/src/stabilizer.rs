//! The stabilizer: one `step()` in the stage order of crazyflie's
//! `stabilizer.c` and of `STYLE.md`:
//!
//! sensors → estimator → commander (setpoint) → supervisor → controller →
//! mixer → motors,
//!
//! and the motors run only if the supervisor allows it. The browser
//! simulator, the virtual device and the firmware all call
//! [`Stabilizer::step`] once per control period (the paper's 10 ms Task 2).
//! It does not allocate.

use nalgebra::Vector3;

use crate::actuator::{MAX_COMMAND_PCT, ThrustCurve, clamp_command};
use crate::commander::{Commander, Reference};
use crate::controller::{Controller, ControllerConfig};
use crate::estimator::Estimator;
use crate::mixer::{Mixer, MixerError};
use crate::params::VehicleParams;
use crate::state::N_MOTORS;
use crate::supervisor::{LinkEvents, Supervisor, SupervisorConfig, SupervisorState};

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
    /// Ground truth, only in simulation (for [`Estimator::Ideal`]).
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

/// Stabilizer settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilizerConfig {
    /// Control period \[s\] (default 0.01 s, Task 2).
    pub control_period_s: f64,
    /// Controller.
    pub controller: ControllerConfig,
    /// Supervisor.
    pub supervisor: SupervisorConfig,
}

/// Counters over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StabilizerStats {
    /// Ticks run.
    pub n_ticks: u64,
    /// Motor commands clamped into 0–100, summed over ticks and motors.
    pub n_clamped_commands: u64,
    /// Ticks on which the mixer saturated.
    pub n_saturated_ticks: u64,
}

/// The flight stack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stabilizer {
    /// Estimator stage.
    pub estimator: Estimator,
    /// Commander stage.
    pub commander: Commander,
    supervisor: Supervisor,
    controller: Controller,
    mixer: Mixer,
    control_period_s: f64,
    was_running: bool,
    estimate: StateEstimate,
    setpoint: Setpoint,
    control: Control,
    commands: MotorCommands,
    stats: StabilizerStats,
}

/// A controller configuration with zero gains sized for `params` and `curve`:
/// hover thrust m g, thrust limit 4 T_max, torque limits from one motor at
/// full thrust on the arm (x, y) and a tenth of that about z.
pub fn default_controller_config(params: &VehicleParams, curve: &ThrustCurve) -> ControllerConfig {
    let t_max = curve.max_thrust_n();
    let arm = params.arm_length_m();
    let yaw = t_max * params.torque_coefficient() / params.thrust_coefficient();
    ControllerConfig {
        mode: crate::controller::AttitudeMode::Angle,
        angle: [Default::default(); 3],
        angle_to_rate_kp: [0.0; 3],
        rate: [Default::default(); 3],
        max_rate_rad_s: 4.0,
        altitude: Default::default(),
        altitude_enabled: true,
        max_torque_n_m: [t_max * arm, t_max * arm, 2.0 * yaw],
        hover_thrust_n: params.mass_kg() * params.gravity_m_s2(),
        max_thrust_n: 4.0 * t_max,
    }
}

impl Stabilizer {
    /// A stabilizer for `params` with Throttle2AV `curve`.
    pub fn new(
        params: &VehicleParams,
        curve: ThrustCurve,
        config: StabilizerConfig,
        estimator: Estimator,
        reference: Reference,
    ) -> Result<Stabilizer, MixerError> {
        Ok(Stabilizer {
            estimator,
            commander: Commander { reference },
            supervisor: Supervisor::new(config.supervisor),
            controller: Controller::new(config.controller),
            mixer: Mixer::new(params, curve)?,
            control_period_s: config.control_period_s,
            was_running: false,
            estimate: StateEstimate::default(),
            setpoint: reference.initial,
            control: Control::default(),
            commands: MotorCommands::default(),
            stats: StabilizerStats::default(),
        })
    }

    /// One control period at time `now_s` \[s\]: sensors → estimator →
    /// commander → supervisor → controller → mixer → motor commands.
    pub fn step(&mut self, now_s: f64, sensors: &SensorData, link: &LinkEvents) -> MotorCommands {
        let dt = self.control_period_s;
        // 1–2. Sensors → estimator.
        self.estimate = self.estimator.update(sensors, dt);
        // 3. Commander.
        self.setpoint = self.commander.setpoint(now_s);
        // 4. Supervisor: may override everything below.
        let allowed = self.supervisor.update(now_s, link, sensors.fresh);
        let mut commands = MotorCommands::default();
        if !allowed {
            self.controller.reset();
            self.control = Control::default();
            self.was_running = false;
        } else {
            match self.setpoint.mode {
                FlightMode::Manual(raw) => {
                    for (c, r) in commands.commands_pct.iter_mut().zip(raw) {
                        if !(0.0..=MAX_COMMAND_PCT).contains(&r) {
                            commands.n_clamped += 1;
                        }
                        *c = clamp_command(r);
                    }
                    self.control = Control::default();
                    self.was_running = false;
                }
                FlightMode::Stabilize => {
                    if !self.was_running {
                        self.controller
                            .reset_bumpless(&self.setpoint, &self.estimate);
                        self.was_running = true;
                    }
                    // 5. Controller. 6. Mixer.
                    self.control = self.controller.update(&self.setpoint, &self.estimate, dt);
                    commands = self.mixer.mix(&self.control);
                }
            }
        }
        self.stats.n_ticks += 1;
        self.stats.n_clamped_commands += u64::from(commands.n_clamped);
        self.stats.n_saturated_ticks += u64::from(commands.saturated);
        // 7. Motors: the caller applies these (zero unless allowed).
        self.commands = commands;
        commands
    }

    /// The last estimate.
    pub fn estimate(&self) -> &StateEstimate {
        &self.estimate
    }
    /// The last setpoint.
    pub fn setpoint(&self) -> &Setpoint {
        &self.setpoint
    }
    /// The last control.
    pub fn control(&self) -> &Control {
        &self.control
    }
    /// The last motor commands.
    pub fn commands(&self) -> &MotorCommands {
        &self.commands
    }
    /// Counters.
    pub fn stats(&self) -> &StabilizerStats {
        &self.stats
    }
    /// The supervisor's state.
    pub fn supervisor_state(&self) -> SupervisorState {
        self.supervisor.state()
    }
    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }
    /// The supervisor, for a caller that applies link commands (arm,
    /// disarm, heartbeat, emergency stop) as they arrive.
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.supervisor
    }
    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
    /// Replaces the controller settings (gains), with a bumpless restart.
    pub fn set_controller_config(&mut self, config: ControllerConfig) {
        self.controller = Controller::new(config);
        self.was_running = false;
    }
    /// The mixer.
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }
    /// Control period \[s\].
    pub fn control_period_s(&self) -> f64 {
        self.control_period_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::commander::{SquareTarget, SquareWave};
    use crate::supervisor::SupervisorState;

    fn stabilizer(reference: Reference) -> Stabilizer {
        let params = VehicleParams::default();
        let curve = ThrustCurve::example();
        let config = StabilizerConfig {
            control_period_s: 0.01,
            controller: default_controller_config(&params, &curve),
            supervisor: SupervisorConfig::default(),
        };
        match Stabilizer::new(&params, curve, config, Estimator::Ideal, reference) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        }
    }

    const LIVE: LinkEvents = LinkEvents {
        heartbeat: true,
        arm: true,
        disarm: false,
    };

    #[test]
    fn motors_run_only_when_the_supervisor_allows() {
        let mut reference = Reference::hold(Setpoint::default());
        // Manual mode with out-of-range commands: clamped and counted.
        reference.square_wave = Some(SquareWave {
            target: SquareTarget::MotorPair {
                plus: 2,
                minus: 0,
                base_pct: 50.0,
            },
            amplitude: 70.0,
            period_s: 1.0,
            start_s: 0.0,
        });
        let mut s = stabilizer(reference);
        let fresh = SensorData {
            fresh: true,
            ..SensorData::default()
        };
        // No heartbeat yet: not armed, motors 0 whatever the setpoint.
        let no_link = LinkEvents {
            heartbeat: false,
            arm: true,
            disarm: false,
        };
        assert_eq!(s.step(0.0, &fresh, &no_link).commands_pct, [0.0; 4]);
        assert_eq!(s.supervisor_state(), SupervisorState::Idle);
        let c = s.step(0.01, &fresh, &LIVE);
        assert_eq!(c.commands_pct, [0.0, 50.0, 100.0, 50.0]);
        assert_eq!(c.n_clamped, 2);
        assert_eq!(s.stats().n_clamped_commands, 2);
        // Disarm: zeros again.
        let off = LinkEvents {
            heartbeat: true,
            arm: false,
            disarm: true,
        };
        assert_eq!(s.step(0.02, &fresh, &off).commands_pct, [0.0; 4]);
    }

    #[test]
    fn stabilize_mode_hovers_with_zero_gains() {
        let mut s = stabilizer(Reference::hold(Setpoint::default()));
        let truth = StateEstimate::default();
        let sensors = SensorData {
            fresh: true,
            truth: Some(truth),
            ..SensorData::default()
        };
        let c = s.step(0.0, &sensors, &LIVE);
        // Zero gains: hover thrust m g split evenly, no torque.
        let params = VehicleParams::default();
        let t = ThrustCurve::example().thrust_n(c.commands_pct[0]);
        // Newton inverse of the curve: rounding only.
        assert!((4.0 * t - params.mass_kg() * params.gravity_m_s2()).abs() < 1e-9);
        assert!(
            c.commands_pct
                .iter()
                .all(|u| (*u - c.commands_pct[0]).abs() < 1e-9)
        );
        assert_eq!(s.control().torque_in_body_n_m, Vector3::zeros());
    }
}
