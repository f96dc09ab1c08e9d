//! Analysis of models and runs: [`autotune`] (PID design on the linearised
//! plant, margins, bandwidth, predicted step metrics), the hover model's
//! structure in [`linear`] (ranks, controllability, trims), the loop
//! transfer function and margins of one axis in [`loops`], [`metrics`] of any
//! step response, and system identification in [`sysid`]; the checks the
//! lessons show: integrator [`accuracy`] on a tumble, [`energy`] bookkeeping
//! along a run, the [`lagrange_checks`] of M and C, and the open-loop
//! [`rig_release`], and the Nyquist frequency and aliases of
//! [`sampling`]. The least-squares
//! solver they and the Throttle2AV fit share is [`crate::lsq`].

pub mod accuracy;
pub mod autotune;
pub mod energy;
pub mod lagrange_checks;
pub mod linear;
pub mod loops;
pub mod metrics;
pub mod rig_release;
pub mod sampling;
pub mod sysid;
