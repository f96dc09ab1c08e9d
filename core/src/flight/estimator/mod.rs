//! State estimators: the second stage of [`crate::flight::stabilizer::Stabilizer::step`].
//! Each variant has its own file.

pub mod complementary;

use crate::flight::types::{SensorData, StateEstimate};
use complementary::ComplementaryFilter;

/// Which estimator the stabilizer runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator {
    /// Passes the simulator's ground truth through ([`SensorData::truth`]);
    /// for the paper's Simulink runs (Figs. 8, 9), which had no sensors.
    /// Falls back to zeros if no truth is given (on a real board).
    Ideal,
    /// The paper's complementary filter (Task 2).
    Complementary(ComplementaryFilter),
}

impl Estimator {
    /// One update with `sensors` after `dt_s` \[s\].
    pub fn update(&mut self, sensors: &SensorData, dt_s: f64) -> StateEstimate {
        match self {
            Estimator::Ideal => sensors.truth.unwrap_or_default(),
            Estimator::Complementary(f) => f.update(sensors, dt_s),
        }
    }
}
