//! Simulated sensors: the first stage of the stabilizer. The paper's board
//! (STM32F3 Discovery, §III.A) carries an L3GD20 gyro and an LSM303DLHC
//! accelerometer, sampled every 10 ms by Task 2, and an external HC-SR04
//! ultrasonic range finder for height. Every random draw comes from an
//! explicitly seeded [`crate::sim::rng::Rng`].

pub mod imu;
pub mod sonar;

/// Rounds `value` to a multiple of `lsb` (no rounding if `lsb` ≤ 0), then
/// saturates at ±`range` (no limit if `range` ≤ 0): an ADC's quantization.
pub fn quantize(value: f64, lsb: f64, range: f64) -> f64 {
    let q = if lsb > 0.0 {
        libm::round(value / lsb) * lsb
    } else {
        value
    };
    if range > 0.0 {
        crate::math::clamp(q, -range, range)
    } else {
        q
    }
}
