//! `quadlab-core`: the platform-free heart of QuadLab.
//!
//! It does no IO and knows no browser and no microcontroller: the web app,
//! the CLI and the firmware are thin shells around it.
//!
//! Conventions used everywhere (see `ARCHITECTURE.md`):
//! - the earth (world) frame has z up; the body frame has x forward, y left, z up;
//! - attitude is ZYX Euler angles (φ roll about x, θ pitch about y, ψ yaw about z) in radians;
//! - all quantities are SI: metres, seconds, kilograms, radians, rad/s.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod state;

pub use state::State;

/// The crate version, shown in the app's status line.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
