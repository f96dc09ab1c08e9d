//! Gyro calibration at boot, the one implementation the firmware runs
//! (`firmware/src/calibration.rs` re-exports it) and lesson 22 teaches. The
//! paper: "required calibrations are performed (for computing of sensors
//! offsets)" before the scheduler starts (§III.B). The offsets are the mean
//! of a window of samples taken while the board is still; a window in which
//! any axis moves more than the stillness threshold (or whose mean is
//! implausibly large) is thrown away and retried; after too many failed
//! windows the calibration ends in a fault (the motors stay at minimum).
//! In `f32`, as the board computes it.

/// Calibration settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationConfig {
    /// Samples averaged per window (default 100, 1 s at the 10 ms sensor period).
    pub n_samples: u16,
    /// Largest spread (max − min) of any axis within a still window
    /// \[rad/s\] (default 0.1 rad/s ≈ 5.7 °/s; the L3GD20's noise is some
    /// 0.03 rad/s peak to peak at 95 Hz).
    pub max_spread_rad_s: f32,
    /// Largest plausible offset of any axis \[rad/s\] (default 0.5 rad/s;
    /// the L3GD20's zero-rate level is ±15 °/s = ±0.26 rad/s at ±500 °/s).
    pub max_offset_rad_s: f32,
    /// Windows tried before the fault (default 5).
    pub max_attempts: u8,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        CalibrationConfig {
            n_samples: 100,
            max_spread_rad_s: 0.1,
            max_offset_rad_s: 0.5,
            max_attempts: 5,
        }
    }
}

/// Where the calibration is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CalibrationStatus {
    /// Collecting samples in window `attempt` (1-based).
    Collecting {
        /// The window being collected (1-based).
        attempt: u8,
    },
    /// The board moved (or the offset was implausible) in the last window;
    /// window `attempt` (1-based) starts with the next sample.
    Retrying {
        /// The window that starts next (1-based).
        attempt: u8,
    },
    /// Done: subtract these offsets \[rad/s\] from every gyro sample.
    Done {
        /// Mean rate per axis (x, y, z) while still \[rad/s\].
        offsets_rad_s: [f32; 3],
    },
    /// Every window moved: a fault.
    Failed,
}

/// The gyro calibration state machine; feed it one sample per sensor period.
#[derive(Clone, Debug)]
pub struct GyroCalibrator {
    config: CalibrationConfig,
    attempt: u8,
    n: u16,
    sum: [f64; 3],
    min: [f32; 3],
    max: [f32; 3],
    status: CalibrationStatus,
}

impl GyroCalibrator {
    /// A calibration at its first window.
    pub fn new(config: CalibrationConfig) -> GyroCalibrator {
        GyroCalibrator {
            config,
            attempt: 1,
            n: 0,
            sum: [0.0; 3],
            min: [f32::INFINITY; 3],
            max: [f32::NEG_INFINITY; 3],
            status: CalibrationStatus::Collecting { attempt: 1 },
        }
    }

    /// The current status.
    pub fn status(&self) -> CalibrationStatus {
        self.status
    }

    fn restart_window(&mut self) {
        self.n = 0;
        self.sum = [0.0; 3];
        self.min = [f32::INFINITY; 3];
        self.max = [f32::NEG_INFINITY; 3];
    }

    /// Adds one gyro sample \[rad/s\] (already in body axes) and returns the
    /// new status. After `Done` or `Failed` further samples change nothing.
    /// A sample that is not finite spoils its window.
    pub fn push(&mut self, rate_rad_s: [f32; 3]) -> CalibrationStatus {
        if matches!(
            self.status,
            CalibrationStatus::Done { .. } | CalibrationStatus::Failed
        ) {
            return self.status;
        }
        #[allow(clippy::needless_range_loop)] // sum, min and max: one index, three arrays
        for axis in 0..3 {
            let r = if rate_rad_s[axis].is_finite() {
                rate_rad_s[axis]
            } else {
                f32::INFINITY
            };
            self.sum[axis] += f64::from(r);
            self.min[axis] = self.min[axis].min(r);
            self.max[axis] = self.max[axis].max(r);
        }
        self.n += 1;
        if self.n < self.config.n_samples.max(1) {
            self.status = CalibrationStatus::Collecting {
                attempt: self.attempt,
            };
            return self.status;
        }
        let n = f64::from(self.n);
        let offsets_rad_s = self.sum.map(|s| (s / n) as f32);
        let still = (0..3).all(|a| {
            let spread = self.max[a] - self.min[a];
            spread.is_finite()
                && spread <= self.config.max_spread_rad_s
                && offsets_rad_s[a].abs() <= self.config.max_offset_rad_s
        });
        self.status = if still {
            CalibrationStatus::Done { offsets_rad_s }
        } else if self.attempt >= self.config.max_attempts {
            CalibrationStatus::Failed
        } else {
            self.attempt += 1;
            self.restart_window();
            CalibrationStatus::Retrying {
                attempt: self.attempt,
            }
        };
        self.status
    }
}

/// `rate_rad_s` minus `offsets_rad_s`, per axis \[rad/s\].
pub fn apply_offsets(rate_rad_s: [f32; 3], offsets_rad_s: [f32; 3]) -> [f32; 3] {
    [
        rate_rad_s[0] - offsets_rad_s[0],
        rate_rad_s[1] - offsets_rad_s[1],
        rate_rad_s[2] - offsets_rad_s[2],
    ]
}

/// The standard error of an offset found as the mean of `n_samples`
/// samples of white noise of standard deviation `noise_rad_s` \[rad/s\]:
/// σ / √N \[rad/s\] (infinite for N = 0). What one calibration leaves, at
/// best, as a residual offset (a bias drift after boot adds to it).
pub fn offset_standard_error_rad_s(noise_rad_s: f32, n_samples: u16) -> f32 {
    noise_rad_s / libm::sqrtf(f32::from(n_samples))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> CalibrationConfig {
        CalibrationConfig {
            n_samples: 10,
            max_attempts: 3,
            ..CalibrationConfig::default()
        }
    }

    /// A still board with offsets (0.01, -0.02, 0.03) rad/s and ±0.01 rad/s of noise.
    fn still(i: usize) -> [f32; 3] {
        let noise = if i.is_multiple_of(2) { 0.01 } else { -0.01 };
        [0.01 + noise, -0.02 - noise, 0.03 + noise]
    }

    #[test]
    fn a_still_board_gives_the_mean_as_offsets() {
        let mut cal = GyroCalibrator::new(small());
        for i in 0..9 {
            assert_eq!(
                cal.push(still(i)),
                CalibrationStatus::Collecting { attempt: 1 }
            );
        }
        let CalibrationStatus::Done { offsets_rad_s } = cal.push(still(9)) else {
            panic!("not done: {:?}", cal.status());
        };
        // Tolerance: f32 sums of ten values of order 0.01 (rounding ~1e-9).
        for (got, want) in offsets_rad_s.iter().zip([0.01, -0.02, 0.03]) {
            assert!((got - want).abs() < 1e-6, "{offsets_rad_s:?}");
        }
        assert_eq!(
            apply_offsets([0.11, -0.02, 0.03], offsets_rad_s).map(|v| (v * 100.0).round()),
            [10.0, 0.0, 0.0]
        );
    }

    #[test]
    fn the_mean_of_n_noisy_samples_is_off_by_sigma_over_root_n() {
        // f32: 0.01 / 10 rounds to within an ulp of 0.001.
        assert!((offset_standard_error_rad_s(0.01, 100) - 0.001).abs() < 1e-9);
        assert!(offset_standard_error_rad_s(0.01, 0).is_infinite());
        // Measured: 400 calibrations of N = 100 samples of σ = 0.01 rad/s
        // Gaussian noise; the spread of their offsets is σ/√N = 0.001 within
        // the sampling error of a standard deviation from 400 draws (≈ 4 %).
        let mut rng = crate::sim::rng::Rng::new(11);
        let config = CalibrationConfig {
            n_samples: 100,
            ..CalibrationConfig::default()
        };
        let offsets: [f64; 400] = core::array::from_fn(|_| {
            let mut cal = GyroCalibrator::new(config);
            loop {
                let v = (0.01 * rng.normal()) as f32;
                if let CalibrationStatus::Done { offsets_rad_s } = cal.push([v, 0.0, 0.0]) {
                    break f64::from(offsets_rad_s[0]);
                }
            }
        });
        let mean = offsets.iter().sum::<f64>() / 400.0;
        let var = offsets.iter().map(|o| (o - mean) * (o - mean)).sum::<f64>() / 399.0;
        let sd = libm::sqrt(var);
        assert!((sd - 0.001).abs() < 0.00015, "{sd}");
    }

    #[test]
    fn motion_during_calibration_retries_with_a_fresh_window() {
        let mut cal = GyroCalibrator::new(small());
        for i in 0..9 {
            cal.push(still(i));
        }
        // A bump of 0.5 rad/s on y in the first window.
        assert_eq!(
            cal.push([0.0, 0.5, 0.0]),
            CalibrationStatus::Retrying { attempt: 2 }
        );
        for i in 0..9 {
            assert_eq!(
                cal.push(still(i)),
                CalibrationStatus::Collecting { attempt: 2 }
            );
        }
        assert!(matches!(cal.push(still(9)), CalibrationStatus::Done { .. }));
    }

    #[test]
    fn persistent_motion_ends_in_a_fault_that_stays() {
        let mut cal = GyroCalibrator::new(small());
        let mut last = cal.status();
        for i in 0..30_usize {
            let wobble = if i.is_multiple_of(2) { 0.3 } else { -0.3 };
            last = cal.push([wobble, 0.0, 0.0]);
        }
        assert_eq!(last, CalibrationStatus::Failed);
        // Still samples after the fault change nothing.
        for i in 0..20 {
            assert_eq!(cal.push(still(i)), CalibrationStatus::Failed);
        }
    }

    #[test]
    fn an_implausible_offset_or_a_nan_sample_spoils_the_window() {
        let mut cal = GyroCalibrator::new(small());
        for _ in 0..10 {
            cal.push([0.0, 0.0, 1.0]);
        }
        assert_eq!(cal.status(), CalibrationStatus::Retrying { attempt: 2 });
        for i in 0..9 {
            cal.push(if i == 4 {
                [f32::NAN, 0.0, 0.0]
            } else {
                still(i)
            });
        }
        assert_eq!(
            cal.push(still(9)),
            CalibrationStatus::Retrying { attempt: 3 }
        );
    }
}
