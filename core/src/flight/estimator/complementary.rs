//! The complementary filter of the paper's Task 2 (§III.B, ref. \[12\]):
//! attitude from gyro integration, blended with the accelerometer's tilt.
//!
//! Per 10 ms sample, with η = (φ, θ, ψ):
//! `η ← α (η + W⁻¹(η) ω_gyro Δt) + (1 − α) η_acc` for roll and pitch, where
//! `φ_acc = atan2(f_y, f_z)`, `θ_acc = atan2(−f_x, √(f_y² + f_z²))` from the
//! specific force f in the body frame, and W⁻¹ is eq. (24)'s corrected map.
//! Yaw is gyro-only (no magnetometer is used), so it drifts with the bias.
//!
//! **α or a time constant.** For sample period Δt the filter is a low-pass of
//! time constant `τ = α Δt / (1 − α)` on the accelerometer and the matching
//! high-pass on the gyro; equivalently `α = τ / (τ + Δt)`. The default
//! α = 0.98 at Δt = 10 ms is τ = 0.49 s. A larger α trusts the gyro longer:
//! less accelerometer noise and less error while the vehicle accelerates,
//! but a larger steady error from an uncorrected gyro bias b, which is
//! `b τ` (a bias of 0.01 rad/s gives 0.0049 rad at the default).
//!
//! Altitude: the HC-SR04 range times cos φ cos θ, blended with the vertical
//! acceleration (a second-order complementary filter with the same idea).

use nalgebra::Vector3;

use crate::flight::types::{SensorData, StateEstimate};
use crate::kinematics::euler_rates::euler_rates_from_body_rates;
use crate::kinematics::rotation::{EulerTrig, world_from_body_eq1};
use crate::math;

/// Default blend factor α at 100 Hz.
pub const DEFAULT_ALPHA: f64 = 0.98;

/// The blend factor α for time constant `tau_s` \[s\] at sample period `dt_s` \[s\].
pub fn alpha_from_time_constant(tau_s: f64, dt_s: f64) -> f64 {
    tau_s / (tau_s + dt_s)
}

/// The time constant τ \[s\] of blend factor `alpha` at sample period `dt_s` \[s\].
pub fn time_constant_from_alpha(alpha: f64, dt_s: f64) -> f64 {
    alpha * dt_s / (1.0 - alpha)
}

/// Complementary filter state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComplementaryFilter {
    /// Blend factor α in [0, 1): the weight of the gyro path per sample.
    pub alpha: f64,
    /// Gain of the range correction on altitude per sonar sample (default 0.3).
    pub altitude_gain: f64,
    /// Gain of the range correction on vertical velocity \[1/s\], applied per
    /// sonar sample (default 1.0).
    pub vertical_velocity_gain: f64,
    gravity_m_s2: f64,
    euler: Vector3<f64>,
    altitude_m: f64,
    vertical_velocity_m_s: f64,
    initialized: bool,
}

impl ComplementaryFilter {
    /// A filter with blend factor `alpha` (clamped to [0, 0.9999]) for gravity
    /// `gravity_m_s2` [m/s²].
    pub fn new(alpha: f64, gravity_m_s2: f64) -> ComplementaryFilter {
        ComplementaryFilter {
            alpha: if alpha.is_finite() {
                crate::math::clamp(alpha, 0.0, 0.9999)
            } else {
                DEFAULT_ALPHA
            },
            altitude_gain: 0.3,
            vertical_velocity_gain: 1.0,
            gravity_m_s2,
            euler: Vector3::zeros(),
            altitude_m: 0.0,
            vertical_velocity_m_s: 0.0,
            initialized: false,
        }
    }

    /// Starts the estimate at `euler` \[rad\] and `altitude_m` \[m\].
    pub fn initialize(&mut self, euler: Vector3<f64>, altitude_m: f64) {
        self.euler = euler;
        self.altitude_m = altitude_m;
        self.vertical_velocity_m_s = 0.0;
        self.initialized = true;
    }

    /// Roll and pitch \[rad\] from the specific force `accel` [m/s²] in the body frame.
    pub fn tilt_from_accel(accel: &Vector3<f64>) -> (f64, f64) {
        let phi = libm::atan2(accel.y, accel.z);
        let theta = libm::atan2(-accel.x, math::sqrt(accel.y * accel.y + accel.z * accel.z));
        (phi, theta)
    }

    /// One sample of `dt_s` \[s\].
    pub fn update(&mut self, sensors: &SensorData, dt_s: f64) -> StateEstimate {
        let (phi_acc, theta_acc) = Self::tilt_from_accel(&sensors.accel_m_s2);
        if !self.initialized {
            let z = sensors.range_m.unwrap_or(0.0);
            self.initialize(Vector3::new(phi_acc, theta_acc, 0.0), z);
        }
        let trig = EulerTrig::new(&self.euler);
        // Near the singularity keep the last rates rather than fail.
        let rates =
            euler_rates_from_body_rates(&trig, &sensors.gyro_rad_s).unwrap_or(sensors.gyro_rad_s);
        let predicted = self.euler + rates * dt_s;
        let a = self.alpha;
        self.euler = Vector3::new(
            a * predicted.x + (1.0 - a) * phi_acc,
            a * predicted.y + (1.0 - a) * theta_acc,
            predicted.z,
        );
        // Vertical: world-frame acceleration from the specific force.
        let trig = EulerTrig::new(&self.euler);
        let world_from_body = world_from_body_eq1(&trig);
        let accel_up = (world_from_body * sensors.accel_m_s2).z - self.gravity_m_s2;
        self.altitude_m += self.vertical_velocity_m_s * dt_s + 0.5 * accel_up * dt_s * dt_s;
        self.vertical_velocity_m_s += accel_up * dt_s;
        if let Some(range) = sensors.range_m {
            let measured = range * trig.c_phi * trig.c_theta;
            let innovation = measured - self.altitude_m;
            self.altitude_m += self.altitude_gain * innovation;
            self.vertical_velocity_m_s += self.vertical_velocity_gain * innovation;
        }
        StateEstimate {
            euler_rad: self.euler,
            body_rates_rad_s: sensors.gyro_rad_s,
            altitude_m: self.altitude_m,
            vertical_velocity_m_s: self.vertical_velocity_m_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::sensors::imu::{Imu, ImuConfig};

    /// A static tilt seen through a biased gyro: the filter converges to the
    /// true tilt, off by the predicted b τ.
    #[test]
    fn converges_to_the_true_tilt_despite_gyro_bias() {
        let dt = 0.01;
        let (phi, theta) = (0.2_f64, -0.1_f64);
        let g = 9.81;
        let f = Vector3::new(
            -theta.sin(),
            theta.cos() * phi.sin(),
            theta.cos() * phi.cos(),
        ) * g;
        let bias = 0.01;
        let mut imu = Imu::new(
            ImuConfig {
                gyro_bias_rad_s: Vector3::new(bias, bias, 0.0),
                gyro_bias_walk_rad_s_sqrt_s: 0.0,
                ..ImuConfig::default()
            },
            7,
        );
        for alpha in [0.95, 0.98, 0.99] {
            let mut cf = ComplementaryFilter::new(alpha, g);
            cf.initialize(Vector3::zeros(), 0.0);
            let tau = time_constant_from_alpha(alpha, dt);
            assert!((alpha_from_time_constant(tau, dt) - alpha).abs() < 1e-12);
            let mut est = StateEstimate::default();
            let (mut sum, mut n) = (Vector3::zeros(), 0.0);
            for k in 0..3000 {
                let s = imu.sample(&Vector3::zeros(), &f, dt);
                let data = SensorData {
                    fresh: true,
                    gyro_rad_s: s.gyro_rad_s,
                    accel_m_s2: s.accel_m_s2,
                    range_m: None,
                    truth: None,
                };
                est = cf.update(&data, dt);
                if k >= 2000 {
                    sum += est.euler_rad;
                    n += 1.0;
                }
            }
            let mean = sum / n;
            // Steady error of a first-order blend with a constant rate error
            // e: e τ. Through W⁻¹ the gyro bias (b, b, 0) is the Euler-rate
            // error (b (1 + sin φ tan θ), b cos φ). Noise averages out over the
            // last 10 s to ~1e-4 rad; allow 5 % + 3e-4 rad.
            let ex = bias * (1.0 + phi.sin() * theta.tan()) * tau;
            let ey = bias * phi.cos() * tau;
            assert!(
                (mean.x - phi - ex).abs() < 0.05 * ex + 3e-4,
                "alpha {alpha}: {} vs {ex}",
                mean.x - phi
            );
            assert!(
                (mean.y - theta - ey).abs() < 0.05 * ey + 3e-4,
                "alpha {alpha}: {} vs {ey}",
                mean.y - theta
            );
            assert!(est.euler_rad.x.is_finite());
        }
    }
}
