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
//! Code map, bottom-up (each module uses only those above it, and the
//! private `math` helpers):
//! - [`lsq`]: the allocation-free least-squares solver that the Throttle2AV
//!   fit and the identification share;
//! - [`kinematics`]: the rotation of eq. (1) (the one place attitude becomes
//!   a rotation), the Euler-rate maps of eqs. (14) and (24), the
//!   Denavit–Hartenberg engine of Table 1 and eq. (15);
//! - [`model`]: the [`State`], vehicle parameters (eqs. 2, 4, 5, 12) and motor
//!   layouts, the Newton–Euler (eqs. 2–13, 24) and Euler–Lagrange (eqs.
//!   16–23) models, printed and corrected, the single-axis rig, and the
//!   actuators (Throttle2AV, eq. 2, motor lag);
//! - [`flight`]: the flight stack (paper §III.B and §IV), one `no_std`,
//!   allocation-free [`flight::stabilizer::Stabilizer::step`] in the stage
//!   order sensors → estimator → commander → supervisor → controller → mixer
//!   → motors; the stage types in [`flight::types`];
//! - [`sim`]: the fixed-step [`Simulator`], the integrators, the closed loop
//!   ([`sim::closed_loop::ClosedLoop`]: plant, motors, simulated sensors and
//!   disturbances around the stabilizer), the simulated IMU and HC-SR04, and
//!   seeded random numbers;
//! - [`analysis`]: auto-tuning, step metrics, system identification;
//! - [`bench`]: fixed workloads that the native and wasm benches time;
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
//! - [`kinematics::dh::DhTable::forward_kinematics`] for the kinematic-chain view;
//! - [`sim::closed_loop::ClosedLoop`]: the simulator a shell runs — `new(plant,
//!   params, curve, StabilizerConfig, Estimator, Reference, ClosedLoopConfig,
//!   initial)`, then `step()` per 1 ms; `state()`, `stabilizer().estimate()`,
//!   `.setpoint()`, `.commands()`, `.stats()`; `set_reference`,
//!   `set_controller_config` (gains), `disturbances_mut`, `set_sensor_mode`,
//!   `set_estimator`, `set_motor_lag`;
//! - [`analysis::autotune`]: `TuneSetup::hover(..)` then `tune_axis` /
//!   `tune_axes` (gains, margins, bandwidth, predicted step metrics).
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod analysis;
pub mod bench;
pub mod flight;
pub mod kinematics;
pub mod lsq;
mod math;
pub mod model;
pub mod sim;
#[cfg(test)]
mod testutil;

pub use model::params::{
    LayoutPreset, Motor, MotorLayout, ParamError, Spin, VehicleParams, VehiclePreset, VehicleSpec,
};
pub use model::state::State;
/// The nalgebra this crate's types use, so that shells need not pin their own.
pub use nalgebra;
pub use sim::{Model, ModelKind, SimError, Simulator};

/// The crate version, shown in the app's status line.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
