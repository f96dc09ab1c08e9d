//! Analysis of models and runs: [`autotune`] (PID design on the linearised
//! plant, margins, bandwidth, predicted step metrics), [`metrics`] of any
//! step response, and system identification in [`sysid`]. The least-squares
//! solver they and the Throttle2AV fit share is [`crate::lsq`].

pub mod autotune;
pub mod metrics;
pub mod sysid;
