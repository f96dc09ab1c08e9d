//! The flight stack (paper §III.B and §IV), `no_std` and allocation-free:
//! one [`stabilizer::Stabilizer::step`] in the stage order sensors →
//! estimator → commander → supervisor → controller → mixer → motors.
//!
//! The stage [`types`] (`SensorData`, `StateEstimate`, `FlightMode`,
//! `Setpoint`, `Control`, `MotorCommands`) are shared by every stage; each
//! stage has its own module: [`estimator`] (complementary filter),
//! [`commander`] (reference steps and the 1 s square wave), [`supervisor`]
//! (arming, heartbeat, failsafe), [`controller`] (PID, angle or cascaded) and
//! [`mixer`] (Fig. 6). The stages depend on the types, the stabilizer on the
//! stages, never the other way round.

pub mod commander;
pub mod controller;
pub mod estimator;
pub mod mixer;
pub mod stabilizer;
pub mod supervisor;
pub mod types;
