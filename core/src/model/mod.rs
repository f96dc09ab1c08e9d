//! The vehicle and its equations of motion (paper §II): the simulated
//! [`state`], the vehicle [`params`] (eqs. 2, 4, 5, 12) and motor layouts,
//! the [`newton_euler`] model (eqs. 2–13, 24) and the Euler–Lagrange model in
//! [`lagrange`] (eqs. 16–23), both printed and corrected, the single-axis
//! [`rig`], and the [`actuator`]s (Throttle2AV curve, eq. 2, motor lag).
//!
//! The kinematics the models share (the rotation of eq. 1, the Euler-rate
//! maps of eqs. 14 and 24) live in [`crate::kinematics`].

pub mod actuator;
pub mod lagrange;
pub mod newton_euler;
pub mod params;
pub mod rig;
pub mod state;
