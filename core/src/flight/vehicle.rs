//! The vehicle program: the firmware's brain, platform-free. The board's
//! firmware, the browser's virtual quadcopter and the native SITL run this
//! same code; they only move bytes and sensor samples in and motor commands
//! out.
//!
//! - [`Vehicle::on_bytes`] decodes the link's bytes and applies each
//!   [`Command`] at once, answering with an Ack, a Nack (with the reason, the
//!   command not applied) or the data asked for;
//! - [`Vehicle::tick`], once per control period (the paper's 10 ms Task 2),
//!   runs the existing [`Stabilizer::step`] in the current mode and queues a
//!   telemetry frame at the telemetry rate;
//! - the answers and the telemetry wait in a fixed-capacity outbox
//!   ([`Vehicle::outbox_mut`]) for the transport to write.
//!
//! **Modes** (paper §III.B): manual — four 0–100 values applied on
//! "Update" ([`Command::ManualMotors`]); single axis — the roll reference held
//! by the PID; square wave — ± the square amplitude around the roll
//! reference, with the square period (1 s by default); and the latched
//! emergency stop.
//!
//! **Safety**, on the existing supervisor ([`crate::flight::supervisor`]): the
//! motors never spin at boot (it starts idle); arming needs an explicit
//! [`Command::Arm`] in manual mode with all four commands at 0, a live link
//! and fresh sensors; no heartbeat within the link timeout (default 0.5 s)
//! forces the motors to 0 and disarms (the failsafe latches until a
//! disarm); leaving the armed state for any reason sets the manual commands
//! back to 0; every value is validated before it is applied, and a refused
//! one is answered by a Nack and never applied. Commands other than the
//! handshake need a successful handshake (same protocol version) first.

use nalgebra::Vector3;

use super::protocol::messages::{FirmwareVersion, LogText, MAX_REFERENCE_RAD, REFERENCE_PARAM};
use super::protocol::{
    Command, ControlMode, DecoderStats, ErrorCounters, FailsafeCode, FrameDecoder, N_PARAMS,
    NackReason, Outbox, PARAM_SCHEMA_VERSION, PROTOCOL_VERSION, ParamId, ParamValues, Report,
    Telemetry, TextLevel, VehicleKind, VehicleLink, VehicleMode,
};
use crate::flight::commander::{Axis, Reference, SquareTarget, SquareWave};
use crate::flight::controller::ControllerConfig;
use crate::flight::estimator::Estimator;
use crate::flight::stabilizer::Stabilizer;
use crate::flight::supervisor::{ArmRefusal, FailsafeReason, SupervisorState};
use crate::flight::types::{FlightMode, MotorCommands, SensorData, Setpoint};
use crate::model::state::N_MOTORS;

/// Capacity of the vehicle's outbox \[bytes\] (some 18 telemetry frames).
pub const VEHICLE_OUTBOX_LEN: usize = 2048;

/// Settings of a vehicle that are not parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleConfig {
    /// Board or virtual (sent in the handshake).
    pub kind: VehicleKind,
    /// Firmware or build version text (sent in the handshake).
    pub firmware: FirmwareVersion,
}

/// Why a vehicle could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum VehicleError {
    /// The stabilizer's settings give a parameter outside its range.
    #[error("vehicle: the stabilizer's settings give an invalid parameter ({0:?})")]
    Params(NackReason),
}

/// The vehicle program.
#[derive(Clone, Debug)]
pub struct Vehicle {
    stabilizer: Stabilizer,
    base_controller: ControllerConfig,
    base_setpoint: Setpoint,
    config: VehicleConfig,
    defaults: ParamValues,
    params: ParamValues,
    decoder: FrameDecoder,
    outbox: Outbox<VEHICLE_OUTBOX_LEN>,
    control_mode: ControlMode,
    manual_pct: [u8; N_MOTORS],
    roll_reference_rad: f32,
    square_start_s: f64,
    handshake_done: bool,
    heartbeat_seen: bool,
    now_s: f64,
    telemetry_seq: u32,
    next_telemetry_s: Option<f64>,
    nacks: u32,
    last_answered: Option<(Command, Report)>,
    last_sensors: SensorData,
}

fn nack_for(refusal: ArmRefusal) -> NackReason {
    match refusal {
        ArmRefusal::EmergencyStop => NackReason::EmergencyStopLatched,
        ArmRefusal::Failsafe(_) => NackReason::FailsafeLatched,
        ArmRefusal::NoLink => NackReason::NoLink,
        ArmRefusal::SensorTimeout => NackReason::SensorTimeout,
        ArmRefusal::MotorsNotZero => NackReason::MotorsNotZero,
    }
}

fn to_f32(v: Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl Vehicle {
    /// A vehicle running `stabilizer`, disarmed, in manual mode with all
    /// commands 0. Its default parameters are those `stabilizer` was built
    /// with (angle gains, the complementary filter's α, the hover thrust as
    /// base throttle, the heartbeat timeout), with the square wave, the
    /// telemetry rate and, for another estimator, α from
    /// [`ParamValues::default`]. The stabilizer's initial setpoint gives the
    /// pitch, yaw and altitude references of the closed-loop modes.
    pub fn new(stabilizer: Stabilizer, config: VehicleConfig) -> Result<Vehicle, VehicleError> {
        let base_controller = *stabilizer.controller().config();
        let angle = base_controller.angle;
        let curve = stabilizer.mixer().curve();
        let per_motor_n = base_controller.hover_thrust_n / N_MOTORS as f64;
        let base_throttle = crate::math::clamp(curve.command_for_thrust(per_motor_n), 0.0, 100.0);
        let builtin = ParamValues::default();
        let defaults = ParamValues {
            filter_alpha: match stabilizer.estimator {
                Estimator::Complementary(f) => f.alpha as f32,
                Estimator::Ideal => builtin.filter_alpha,
            },
            roll_kp: angle[0].kp as f32,
            roll_ki: angle[0].ki as f32,
            roll_kd: angle[0].kd as f32,
            pitch_kp: angle[1].kp as f32,
            pitch_ki: angle[1].ki as f32,
            pitch_kd: angle[1].kd as f32,
            yaw_kp: angle[2].kp as f32,
            yaw_ki: angle[2].ki as f32,
            yaw_kd: angle[2].kd as f32,
            link_timeout_s: stabilizer.supervisor().config().heartbeat_timeout_s as f32,
            base_throttle_pct: base_throttle as f32,
            ..builtin
        };
        defaults.validate().map_err(VehicleError::Params)?;
        let base_setpoint = Setpoint {
            mode: FlightMode::Stabilize,
            ..stabilizer.commander.reference.initial
        };
        let mut vehicle = Vehicle {
            stabilizer,
            base_controller,
            base_setpoint,
            config,
            defaults,
            params: defaults,
            decoder: FrameDecoder::new(),
            outbox: Outbox::new(),
            control_mode: ControlMode::Manual,
            manual_pct: [0; N_MOTORS],
            roll_reference_rad: 0.0,
            square_start_s: 0.0,
            handshake_done: false,
            heartbeat_seen: false,
            now_s: 0.0,
            telemetry_seq: 0,
            next_telemetry_s: None,
            nacks: 0,
            last_answered: None,
            last_sensors: SensorData::default(),
        };
        vehicle.apply_params(defaults);
        Ok(vehicle)
    }

    /// Decodes `bytes` received at `now_s` \[s\] and handles every command
    /// they complete. Bad frames are counted (see [`Vehicle::error_counters`]).
    pub fn on_bytes(&mut self, now_s: f64, bytes: &[u8]) {
        for &b in bytes {
            if let Some(Ok(command)) = self.decoder.push_byte::<Command>(b) {
                self.handle(now_s, &command);
            }
        }
    }

    /// Handles one decoded command at `now_s` \[s\]; its answer goes to the outbox.
    pub fn handle(&mut self, now_s: f64, command: &Command) {
        self.now_s = now_s;
        let answer = match *command {
            Command::Heartbeat { seq } => {
                self.stabilizer.supervisor_mut().heartbeat(now_s);
                self.heartbeat_seen = true;
                self.send(&Report::Heartbeat { seq });
                return;
            }
            Command::Hello {
                seq,
                protocol_version,
            } => {
                self.last_answered = None;
                self.handshake_done = protocol_version == PROTOCOL_VERSION;
                self.send(&Report::Version {
                    seq,
                    protocol_version: PROTOCOL_VERSION,
                    firmware: self.config.firmware,
                    kind: self.config.kind,
                    param_schema: PARAM_SCHEMA_VERSION,
                    n_params: N_PARAMS as u8,
                });
                if self.handshake_done {
                    return;
                }
                self.nack(
                    seq,
                    NackReason::VersionMismatch {
                        vehicle_version: PROTOCOL_VERSION,
                    },
                )
            }
            _ if !self.handshake_done => self.nack(command.seq(), NackReason::HandshakeRequired),
            _ => match self.last_answered {
                // A retry of the command just answered: answer again, apply once.
                Some((last, answer)) if last == *command => answer,
                _ => {
                    let seq = command.seq();
                    match self.apply(now_s, command) {
                        Ok(Some(report)) => report,
                        Ok(None) => Report::Ack { seq },
                        Err(reason) => self.nack(seq, reason),
                    }
                }
            },
        };
        self.last_answered = Some((*command, answer));
        self.send(&answer);
    }

    fn nack(&mut self, seq: u16, reason: NackReason) -> Report {
        self.nacks = self.nacks.saturating_add(1);
        Report::Nack { seq, reason }
    }

    fn send(&mut self, report: &Report) {
        self.outbox.push(report);
    }

    fn log(&mut self, level: TextLevel, text: &str) {
        self.send(&Report::Text {
            level,
            text: LogText::truncated(text),
        });
    }

    /// Applies a handshaken command other than Hello and Heartbeat.
    fn apply(&mut self, now_s: f64, command: &Command) -> Result<Option<Report>, NackReason> {
        match *command {
            Command::Hello { .. } | Command::Heartbeat { .. } => {}
            Command::SetMode { mode, .. } => {
                self.control_mode = mode;
                match mode {
                    ControlMode::Manual => self.manual_pct = [0; N_MOTORS],
                    ControlMode::SquareWave => self.square_start_s = now_s,
                    ControlMode::SingleAxis => {}
                }
                self.update_reference();
            }
            Command::ManualMotors { pct, .. } => {
                if self.control_mode != ControlMode::Manual {
                    return Err(NackReason::WrongMode);
                }
                if let Some(motor_idx) = pct.iter().position(|&p| p > 100) {
                    return Err(NackReason::MotorOutOfRange {
                        motor_idx: motor_idx as u8,
                    });
                }
                self.manual_pct = pct;
                self.update_reference();
            }
            Command::SetReference { roll_rad, .. } => {
                if !roll_rad.is_finite() {
                    return Err(NackReason::NotFinite {
                        param: REFERENCE_PARAM,
                    });
                }
                if roll_rad.abs() > MAX_REFERENCE_RAD {
                    return Err(NackReason::ReferenceOutOfRange);
                }
                self.roll_reference_rad = roll_rad;
                self.update_reference();
            }
            Command::SetParam { id, value, .. } => {
                let id = ParamId::from_index(id).ok_or(NackReason::UnknownParam { param: id })?;
                let mut params = self.params;
                params.set(id, value)?;
                self.apply_params(params);
            }
            Command::SetParams { values, .. } => {
                values.validate()?;
                self.apply_params(values);
            }
            Command::GetParams { seq } => {
                return Ok(Some(Report::Params {
                    seq,
                    values: self.params,
                }));
            }
            Command::RevertParams { seq } => {
                self.apply_params(self.defaults);
                return Ok(Some(Report::Params {
                    seq,
                    values: self.params,
                }));
            }
            Command::Arm { .. } => {
                let at_zero =
                    self.control_mode == ControlMode::Manual && self.manual_pct == [0; N_MOTORS];
                self.stabilizer
                    .supervisor_mut()
                    .arm(now_s, at_zero)
                    .map_err(nack_for)?;
            }
            Command::Disarm { .. } => {
                self.stabilizer.supervisor_mut().disarm();
                self.motors_stopped();
            }
            Command::EmergencyStop { .. } => {
                self.stabilizer.supervisor_mut().emergency_stop();
                self.motors_stopped();
                self.log(TextLevel::Error, "emergency stop: motors 0, latched");
            }
            Command::ResetEmergencyStop { .. } => {
                if !self.stabilizer.supervisor_mut().reset_emergency_stop() {
                    return Err(NackReason::NotLatched);
                }
            }
        }
        Ok(None)
    }

    /// After leaving the armed state: the manual commands go back to 0, so
    /// that nothing spins on the next arm.
    fn motors_stopped(&mut self) {
        self.manual_pct = [0; N_MOTORS];
        self.update_reference();
    }

    /// Applies validated `params` to the stabilizer and the vehicle.
    fn apply_params(&mut self, params: ParamValues) {
        if params.telemetry_rate_hz != self.params.telemetry_rate_hz {
            // The new rate starts at the next tick.
            self.next_telemetry_s = None;
        }
        self.params = params;
        if let Estimator::Complementary(f) = &mut self.stabilizer.estimator {
            f.alpha = f64::from(params.filter_alpha);
        }
        let mut controller = self.base_controller;
        let gains = [
            (params.roll_kp, params.roll_ki, params.roll_kd),
            (params.pitch_kp, params.pitch_ki, params.pitch_kd),
            (params.yaw_kp, params.yaw_ki, params.yaw_kd),
        ];
        for (g, (kp, ki, kd)) in controller.angle.iter_mut().zip(gains) {
            g.kp = f64::from(kp);
            g.ki = f64::from(ki);
            g.kd = f64::from(kd);
        }
        let per_motor_n = self
            .stabilizer
            .mixer()
            .curve()
            .thrust_n(f64::from(params.base_throttle_pct));
        controller.hover_thrust_n = per_motor_n * N_MOTORS as f64;
        if controller != *self.stabilizer.controller().config() {
            self.stabilizer.set_controller_config(controller);
        }
        self.stabilizer
            .supervisor_mut()
            .set_heartbeat_timeout_s(f64::from(params.link_timeout_s));
        self.update_reference();
    }

    /// Rebuilds the commander's reference from the mode, the manual commands,
    /// the roll reference and the square-wave parameters.
    fn update_reference(&mut self) {
        let mut closed_loop = self.base_setpoint;
        closed_loop.euler_rad.x = f64::from(self.roll_reference_rad);
        let reference = match self.control_mode {
            ControlMode::Manual => Reference::hold(Setpoint {
                mode: FlightMode::Manual(self.manual_pct.map(f64::from)),
                ..self.base_setpoint
            }),
            ControlMode::SingleAxis => Reference::hold(closed_loop),
            ControlMode::SquareWave => {
                let mut r = Reference::hold(closed_loop);
                r.square_wave = Some(SquareWave {
                    target: SquareTarget::Axis(Axis::Roll),
                    amplitude: f64::from(self.params.square_amplitude_rad),
                    period_s: f64::from(self.params.square_period_s),
                    start_s: self.square_start_s,
                });
                r
            }
        };
        self.stabilizer.commander.reference = reference;
    }

    /// One control period at `now_s` \[s\]: runs [`Stabilizer::step`] in the
    /// current mode and returns the motor commands to apply (all 0 unless
    /// armed); queues a telemetry frame when one is due.
    pub fn tick(&mut self, now_s: f64, sensors: &SensorData) -> MotorCommands {
        self.now_s = now_s;
        self.last_sensors = *sensors;
        let before = self.stabilizer.supervisor_state();
        let commands = self.stabilizer.step(
            now_s,
            sensors,
            &crate::flight::supervisor::LinkEvents::default(),
        );
        let after = self.stabilizer.supervisor_state();
        if before == SupervisorState::Armed && after != SupervisorState::Armed {
            self.motors_stopped();
            match after {
                SupervisorState::Failsafe(FailsafeReason::LinkLost) => {
                    self.log(TextLevel::Warning, "link lost: motors 0, disarmed");
                }
                SupervisorState::Failsafe(FailsafeReason::SensorTimeout) => {
                    self.log(TextLevel::Warning, "sensor timeout: motors 0, disarmed");
                }
                _ => {}
            }
        }
        self.telemetry_if_due(now_s, &commands);
        commands
    }

    fn telemetry_if_due(&mut self, now_s: f64, commands: &MotorCommands) {
        let period_s = 1.0 / f64::from(self.params.telemetry_rate_hz);
        // A quarter control period of slack, so that a 20 ms rate on a 10 ms
        // clock is not skipped by rounding.
        let slack_s = 0.25 * self.stabilizer.control_period_s();
        let due = self.next_telemetry_s.is_none_or(|t| now_s >= t - slack_s);
        if !due {
            return;
        }
        let next = self.next_telemetry_s.map_or(now_s, |t| t) + period_s;
        self.next_telemetry_s = Some(if next < now_s { now_s + period_s } else { next });
        let telemetry = self.telemetry(now_s, commands);
        self.telemetry_seq = self.telemetry_seq.wrapping_add(1);
        self.send(&Report::Telemetry(telemetry));
    }

    fn telemetry(&self, now_s: f64, commands: &MotorCommands) -> Telemetry {
        let estimate = self.stabilizer.estimate();
        let state = self.stabilizer.supervisor_state();
        Telemetry {
            seq: self.telemetry_seq,
            time_ms: crate::math::clamp(now_s * 1000.0, 0.0, f64::from(u32::MAX)) as u32,
            euler_rad: to_f32(estimate.euler_rad),
            body_rates_rad_s: to_f32(estimate.body_rates_rad_s),
            gyro_rad_s: to_f32(self.last_sensors.gyro_rad_s),
            accel_m_s2: to_f32(self.last_sensors.accel_m_s2),
            height_m: estimate.altitude_m as f32,
            reference_roll_rad: self.stabilizer.setpoint().euler_rad.x as f32,
            motors_pct: commands.commands_pct.map(|c| c as f32),
            mode: self.mode(),
            control_mode: self.control_mode,
            armed: state == SupervisorState::Armed,
            failsafe: match state {
                SupervisorState::Failsafe(FailsafeReason::LinkLost) => FailsafeCode::LinkLost,
                SupervisorState::Failsafe(FailsafeReason::SensorTimeout) => {
                    FailsafeCode::SensorTimeout
                }
                _ => FailsafeCode::None,
            },
            link: self.link(),
            errors: self.error_counters(),
        }
    }

    /// What the vehicle is doing.
    pub fn mode(&self) -> VehicleMode {
        match self.stabilizer.supervisor_state() {
            SupervisorState::Idle => VehicleMode::Disarmed,
            SupervisorState::Failsafe(_) => VehicleMode::Failsafe,
            SupervisorState::EmergencyStop => VehicleMode::EmergencyStop,
            SupervisorState::Armed => match self.control_mode {
                ControlMode::Manual => VehicleMode::Manual,
                ControlMode::SingleAxis => VehicleMode::SingleAxis,
                ControlMode::SquareWave => VehicleMode::SquareWave,
            },
        }
    }

    /// The vehicle's view of the link at the last tick or command.
    pub fn link(&self) -> VehicleLink {
        if !self.heartbeat_seen {
            VehicleLink::Waiting
        } else if self.stabilizer.supervisor().link_alive(self.now_s) {
            VehicleLink::Alive
        } else {
            VehicleLink::Lost
        }
    }

    /// Whether the motors may run.
    pub fn armed(&self) -> bool {
        self.stabilizer.supervisor().motors_allowed()
    }

    /// The selected control mode.
    pub fn control_mode(&self) -> ControlMode {
        self.control_mode
    }

    /// The manual commands \[%\] in effect in manual mode.
    pub fn manual_pct(&self) -> [u8; N_MOTORS] {
        self.manual_pct
    }

    /// The roll reference \[rad\].
    pub fn roll_reference_rad(&self) -> f32 {
        self.roll_reference_rad
    }

    /// The parameters in effect.
    pub fn params(&self) -> &ParamValues {
        &self.params
    }

    /// The defaults ([`Command::RevertParams`] restores them).
    pub fn defaults(&self) -> &ParamValues {
        &self.defaults
    }

    /// Replaces the defaults (and the parameters in effect) with `defaults`,
    /// for a shell whose defaults differ from those its stabilizer gives
    /// (the board firmware sends telemetry at 100 Hz). Refused, changing
    /// nothing, if a value is outside its range.
    pub fn set_defaults(&mut self, defaults: ParamValues) -> Result<(), NackReason> {
        defaults.validate()?;
        self.defaults = defaults;
        self.apply_params(defaults);
        Ok(())
    }

    /// Whether a Hello of this protocol version was received.
    pub fn handshake_done(&self) -> bool {
        self.handshake_done
    }

    /// The stabilizer.
    pub fn stabilizer(&self) -> &Stabilizer {
        &self.stabilizer
    }

    /// The decoder's counters.
    pub fn decoder_stats(&self) -> &DecoderStats {
        self.decoder.stats()
    }

    /// The error counters sent in telemetry.
    pub fn error_counters(&self) -> ErrorCounters {
        let d = self.decoder.stats();
        ErrorCounters {
            crc: d.crc,
            framing: d.framing,
            oversized: d.oversized,
            malformed: d.malformed,
            nacks: self.nacks,
            dropped_reports: self.outbox.dropped(),
        }
    }

    /// Telemetry frames sent so far.
    pub fn telemetry_sent(&self) -> u32 {
        self.telemetry_seq
    }

    /// The outgoing bytes: write [`Outbox::pending`], then
    /// [`Outbox::consume`] what was written (or use [`Outbox::drain_into`]).
    pub fn outbox_mut(&mut self) -> &mut Outbox<VEHICLE_OUTBOX_LEN> {
        &mut self.outbox
    }
}
