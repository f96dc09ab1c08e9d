//! Simulated IMU at 100 Hz (the paper's 10 ms Task 2).
//!
//! - gyro = body rates + bias + white noise; the bias does a random walk;
//! - accelerometer = specific force (acceleration − gravity) in the body
//!   frame + white noise;
//! - both quantized to the sensor's LSB and clipped to its range.
//!
//! Defaults (data-sheet values, noise **estimated** from them for a 50 Hz
//! bandwidth): L3GD20 at ±250 °/s, 8.75 m°/s per digit, noise density
//! 0.03 °/s/√Hz → σ ≈ 0.21 °/s = 3.7e-3 rad/s; residual bias after the
//! start-up calibration the paper performs (§III.B) 0.002 rad/s per axis,
//! random walk 1e-4 rad/s/√s (estimated). LSM303DLHC at ±2 g, 1 mg per digit,
//! σ ≈ 0.02 m/s² (estimated).

use nalgebra::Vector3;

use crate::sim::rng::Rng;
use crate::sim::sensors::quantize;

/// IMU settings. SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuConfig {
    /// Gyro white noise σ per sample [rad/s] (default 3.7e-3).
    pub gyro_noise_rad_s: f64,
    /// Initial gyro bias [rad/s] (default 0.002 on each axis).
    pub gyro_bias_rad_s: Vector3<f64>,
    /// Gyro bias random walk [rad/s/√s] (default 1e-4).
    pub gyro_bias_walk_rad_s_sqrt_s: f64,
    /// Gyro LSB [rad/s] (default 8.75e-3 °/s = 1.527e-4 rad/s).
    pub gyro_lsb_rad_s: f64,
    /// Gyro range [rad/s] (default 250 °/s = 4.363 rad/s).
    pub gyro_range_rad_s: f64,
    /// Accelerometer white noise σ [m/s²] (default 0.02).
    pub accel_noise_m_s2: f64,
    /// Accelerometer LSB [m/s²] (default 1 mg = 9.81e-3).
    pub accel_lsb_m_s2: f64,
    /// Accelerometer range [m/s²] (default 2 g = 19.62).
    pub accel_range_m_s2: f64,
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig {
            gyro_noise_rad_s: 3.7e-3,
            gyro_bias_rad_s: Vector3::new(0.002, 0.002, 0.002),
            gyro_bias_walk_rad_s_sqrt_s: 1e-4,
            gyro_lsb_rad_s: 8.75e-3_f64.to_radians(),
            gyro_range_rad_s: 250.0_f64.to_radians(),
            accel_noise_m_s2: 0.02,
            accel_lsb_m_s2: 9.81e-3,
            accel_range_m_s2: 2.0 * 9.81,
        }
    }
}

impl ImuConfig {
    /// A perfect IMU: no noise, bias or quantization.
    pub fn perfect() -> ImuConfig {
        ImuConfig {
            gyro_noise_rad_s: 0.0,
            gyro_bias_rad_s: Vector3::zeros(),
            gyro_bias_walk_rad_s_sqrt_s: 0.0,
            gyro_lsb_rad_s: 0.0,
            gyro_range_rad_s: 0.0,
            accel_noise_m_s2: 0.0,
            accel_lsb_m_s2: 0.0,
            accel_range_m_s2: 0.0,
        }
    }
}

/// The simulated IMU with its bias state and random stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imu {
    /// Settings.
    pub config: ImuConfig,
    bias_rad_s: Vector3<f64>,
    rng: Rng,
}

/// One IMU sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Gyro [rad/s], body frame.
    pub gyro_rad_s: Vector3<f64>,
    /// Specific force [m/s²], body frame.
    pub accel_m_s2: Vector3<f64>,
}

impl Imu {
    /// An IMU with `config` and random seed `seed`.
    pub fn new(config: ImuConfig, seed: u64) -> Imu {
        Imu {
            config,
            bias_rad_s: config.gyro_bias_rad_s,
            rng: Rng::new(seed),
        }
    }

    /// The current gyro bias [rad/s].
    pub fn gyro_bias_rad_s(&self) -> Vector3<f64> {
        self.bias_rad_s
    }

    /// Samples the true `body_rates` [rad/s] and `specific_force_in_body`
    /// [m/s²], `dt_s` \[s\] after the previous sample.
    pub fn sample(
        &mut self,
        body_rates: &Vector3<f64>,
        specific_force_in_body: &Vector3<f64>,
        dt_s: f64,
    ) -> ImuSample {
        let c = self.config;
        let walk = c.gyro_bias_walk_rad_s_sqrt_s * libm::sqrt(dt_s.max(0.0));
        let mut gyro = Vector3::zeros();
        let mut accel = Vector3::zeros();
        for i in 0..3 {
            self.bias_rad_s[i] += walk * self.rng.normal();
            let g = body_rates[i] + self.bias_rad_s[i] + c.gyro_noise_rad_s * self.rng.normal();
            gyro[i] = quantize(g, c.gyro_lsb_rad_s, c.gyro_range_rad_s);
            let a = specific_force_in_body[i] + c.accel_noise_m_s2 * self.rng.normal();
            accel[i] = quantize(a, c.accel_lsb_m_s2, c.accel_range_m_s2);
        }
        ImuSample {
            gyro_rad_s: gyro,
            accel_m_s2: accel,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_bias_and_quantization() {
        let mut imu = Imu::new(ImuConfig::default(), 3);
        let rates = Vector3::new(0.1, 0.0, -0.2);
        let f = Vector3::new(0.0, 0.0, 9.81);
        let n = 20_000;
        let mut mean = Vector3::zeros();
        for _ in 0..n {
            let s = imu.sample(&rates, &f, 0.01);
            mean += s.gyro_rad_s / n as f64;
            // Quantized: a whole number of LSBs (to rounding of the division).
            let k = s.gyro_rad_s.x / imu.config.gyro_lsb_rad_s;
            assert!((k - k.round()).abs() < 1e-6);
        }
        // Mean = rate + bias (0.002, with a random walk of 1e-4·√200 s = 1.4e-3
        // at the end, ~0.8e-3 on average) ± σ/√n = 2.6e-5. Allow 3e-3.
        assert!(
            (mean - rates - Vector3::repeat(0.002)).amax() < 3e-3,
            "{mean}"
        );
        // Same seed, same samples; another seed, others.
        let mut a = Imu::new(ImuConfig::default(), 9);
        let mut b = Imu::new(ImuConfig::default(), 9);
        let mut c = Imu::new(ImuConfig::default(), 10);
        let (sa, sb, sc) = (
            a.sample(&rates, &f, 0.01),
            b.sample(&rates, &f, 0.01),
            c.sample(&rates, &f, 0.01),
        );
        assert_eq!(sa, sb);
        assert_ne!(sa, sc);
        // Range: 2 g clips.
        let s = a.sample(&rates, &Vector3::new(0.0, 0.0, 100.0), 0.01);
        assert_eq!(s.accel_m_s2.z, 2.0 * 9.81);
        // A perfect IMU reads the truth.
        let mut p = Imu::new(ImuConfig::perfect(), 1);
        let s = p.sample(&rates, &f, 0.01);
        assert_eq!((s.gyro_rad_s, s.accel_m_s2), (rates, f));
    }
}
