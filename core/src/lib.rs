//! `quadlab-core`: the platform-free heart of QuadLab.
//!
//! It does no IO and knows no browser and no microcontroller: the web app,
//! the CLI and the firmware are thin shells around it.
//!
//! Conventions used everywhere (see `ARCHITECTURE.md`):
//! - the earth (world) frame has z up; the body frame has x forward, y left, z up;
//! - attitude is ZYX Euler angles (φ roll about x, θ pitch about y, ψ yaw about z) in radians;
//! - all quantities are SI: metres, seconds, kilograms, radians, rad/s.
//!
//! Code map of the paper's models:
//! - [`params`]: vehicle parameters (eqs. 2, 4, 5, 12), motor layouts and presets;
//! - [`newton_euler`]: eqs. (1)–(14), (24), printed and corrected;
//! - [`lagrange`]: eqs. (16)–(23), printed and corrected;
//! - [`dh`]: Denavit–Hartenberg engine, Table 1, eq. (15);
//! - [`integrate`]: RK4, explicit Euler, Dormand–Prince 5(4);
//! - [`sim`]: the fixed-step simulator with singularity and divergence checks.
//!
//! For a renderer or a shell, the entry points are:
//! - [`VehicleParams::default`] (documented default set, `paper-eq9` layout)
//!   or [`VehicleParams::new`] with a [`VehicleSpec`] / [`VehiclePreset::spec`];
//! - [`VehicleParams::layout`] → [`MotorLayout`]: per motor its body x–y
//!   position \[m\] and [`Spin`] seen from above; presets via
//!   [`MotorLayout::preset`] and [`LayoutPreset`] (`paper-eq9`, `plus`, `x`);
//! - [`VehicleParams::hover_rotor_speed_rad_s`] / [`VehicleParams::hover_rotor_speeds`];
//! - [`Simulator`] (`new`, `set_rotor_speeds`, `step`, `state`) built from
//!   [`ModelKind::build`], and [`State::world_from_body`] for drawing;
//! - [`dh::DhTable::forward_kinematics`] for the kinematic-chain view.
//!
//! The flight stack (paper §III.B and §IV), one `no_std`, allocation-free
//! [`stabilizer::Stabilizer::step`] in the stage order sensors → estimator →
//! commander → supervisor → controller → mixer → motors:
//! - stage types in [`stabilizer`] (`SensorData`, `StateEstimate`,
//!   `Setpoint`, `Control`, `MotorCommands`); stages in [`sensors`],
//!   [`estimator`] (complementary filter), [`commander`] (reference steps and
//!   the 1 s square wave), [`supervisor`] (arming, heartbeat, failsafe),
//!   [`controller`] (PID, angle or cascaded), [`mixer`] (Fig. 6) and
//!   [`actuator`] (Throttle2AV, eq. 2, motor lag);
//! - [`closed_loop::ClosedLoop`]: the simulator a shell runs — `new(plant,
//!   params, curve, StabilizerConfig, Estimator, Reference, ClosedLoopConfig,
//!   initial)`, then `step()` per 1 ms; `state()`, `stabilizer().estimate()`,
//!   `.setpoint()`, `.commands()`, `.stats()`; `set_reference`,
//!   `set_controller_config` (gains), `disturbances_mut`, `set_sensor_mode`,
//!   `set_estimator`, `set_motor_lag`;
//! - [`autotune`]: `TuneSetup::hover(..)` then `tune_axis` / `tune_axes`
//!   (gains, margins, bandwidth, predicted step metrics); [`metrics`] for any
//!   trace; [`sysid`] for identification; [`disturbance`]; [`rig`].
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod actuator;
pub mod autotune;
pub mod bench;
pub mod closed_loop;
pub mod commander;
pub mod controller;
pub mod dh;
pub mod disturbance;
pub mod estimator;
pub mod flight;
pub mod flight_bench;
pub mod integrate;
pub mod lagrange;
pub mod lsq;
mod math;
pub mod metrics;
pub mod mixer;
pub mod newton_euler;
pub mod params;
pub mod rig;
pub mod rng;
pub mod sensors;
pub mod sim;
pub mod stabilizer;
pub mod state;
pub mod supervisor;
pub mod sysid;
#[cfg(test)]
mod testutil;

/// The nalgebra this crate's types use, so that shells need not pin their own.
pub use nalgebra;
pub use params::{
    LayoutPreset, Motor, MotorLayout, ParamError, Spin, VehicleParams, VehiclePreset, VehicleSpec,
};
pub use sim::{Model, ModelKind, SimError, Simulator};
pub use state::State;

/// The crate version, shown in the app's status line.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
