//! The flight stack (paper §III.B and §IV), `no_std` and allocation-free:
//! one [`stabilizer::Stabilizer::step`] in the stage order sensors →
//! estimator → commander → supervisor → controller → mixer → motors, and
//! around it the vehicle program and its link.
//!
//! The stage [`types`] (`SensorData`, `StateEstimate`, `FlightMode`,
//! `Setpoint`, `Control`, `MotorCommands`) are shared by every stage; each
//! stage has its own module: [`estimator`] (complementary filter),
//! [`commander`] (reference steps and the 1 s square wave), [`supervisor`]
//! (arming, heartbeat, failsafe), [`controller`] (PID, angle or cascaded) and
//! [`mixer`] (Fig. 6). The stages depend on the types, the stabilizer on the
//! stages, never the other way round.
//!
//! The link to the real (or a virtual) quadcopter, on top of the stabilizer:
//! - [`protocol`]: the typed messages, their framing (postcard + CRC-32 +
//!   COBS), the parameter table and the test vectors of `docs/protocol.md`;
//! - [`vehicle`]: the vehicle program, the firmware's brain: commands in,
//!   [`stabilizer::Stabilizer::step`] in the current mode, telemetry out;
//! - [`ground`]: the ground station's link state machine (handshake,
//!   heartbeats, retries, link-quality counters).
//!
//! Before the stabilizer runs, [`calibration`] averages the gyro's offsets
//! while the board is still (the firmware's boot calibration).
//!
//! Paper §III.B: manual mode (a 0–100 value per motor, sent with
//! "Update"), single-axis control (a roll reference held by the PID), a 1 s
//! square wave for identification, the complementary-filter parameters set
//! from the GUI, and a connection-check message after every 5 data sets,
//! without which the motors are forced to 0.

pub mod calibration;
pub mod commander;
pub mod controller;
pub mod estimator;
pub mod ground;
pub mod mixer;
pub mod protocol;
pub mod stabilizer;
pub mod supervisor;
pub mod types;
pub mod vehicle;
