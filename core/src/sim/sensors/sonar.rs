//! HC-SR04 ultrasonic range finder, used by the paper "for height
//! approximation" (§III.A).
//!
//! Data-sheet values: range 2 cm to 4 m, resolution about 3 mm, and a
//! measurement cycle of at least 60 ms (so at most one echo every six 10 ms
//! ticks). Noise σ = 3 mm (estimated). It points along body −z, so it reads
//! the slant range z / (cos φ cos θ) over flat ground at z = 0; out of range
//! it reports nothing.

use crate::math;
use crate::sim::rng::Rng;
use crate::sim::sensors::quantize;

/// HC-SR04 settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarConfig {
    /// Shortest range \[m\] (default 0.02).
    pub min_range_m: f64,
    /// Longest range \[m\] (default 4.0).
    pub max_range_m: f64,
    /// Noise σ \[m\] (default 0.003).
    pub noise_m: f64,
    /// Resolution \[m\] (default 0.003).
    pub resolution_m: f64,
    /// Minimum cycle time \[s\] (default 0.06).
    pub cycle_s: f64,
}

impl Default for SonarConfig {
    fn default() -> Self {
        SonarConfig {
            min_range_m: 0.02,
            max_range_m: 4.0,
            noise_m: 0.003,
            resolution_m: 0.003,
            cycle_s: 0.06,
        }
    }
}

/// The simulated HC-SR04.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sonar {
    /// Settings.
    pub config: SonarConfig,
    last_ping_s: Option<f64>,
    rng: Rng,
}

impl Sonar {
    /// A sonar with `config` and random seed `seed`.
    pub fn new(config: SonarConfig, seed: u64) -> Sonar {
        Sonar {
            config,
            last_ping_s: None,
            rng: Rng::new(seed),
        }
    }

    /// A reading at time `t_s` \[s\] for height `altitude_m` \[m\] and tilt
    /// cosines, or `None` if the cycle time has not passed or the range is
    /// out of limits.
    pub fn sample(
        &mut self,
        t_s: f64,
        altitude_m: f64,
        cos_phi: f64,
        cos_theta: f64,
    ) -> Option<f64> {
        if let Some(last) = self.last_ping_s
            && t_s - last < self.config.cycle_s - 1e-9
        {
            return None;
        }
        self.last_ping_s = Some(t_s);
        let tilt = cos_phi * cos_theta;
        if tilt <= 0.0 {
            return None;
        }
        let range = altitude_m / tilt + self.config.noise_m * self.rng.normal();
        if !(self.config.min_range_m..=self.config.max_range_m).contains(&range) {
            return None;
        }
        Some(quantize(math::abs(range), self.config.resolution_m, 0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_time_range_and_tilt() {
        let mut s = Sonar::new(SonarConfig::default(), 1);
        let mut n = 0;
        for i in 0..100 {
            if s.sample(i as f64 * 0.01, 1.0, 1.0, 1.0).is_some() {
                n += 1;
            }
        }
        // 1 s at one echo per 60 ms: ticks 0, 6, 12, …, 96 → 17 echoes.
        assert_eq!(n, 17);
        let mut s = Sonar::new(SonarConfig::default(), 1);
        assert_eq!(s.sample(0.0, 5.0, 1.0, 1.0), None);
        let mut s = Sonar::new(
            SonarConfig {
                noise_m: 0.0,
                ..SonarConfig::default()
            },
            1,
        );
        let r = s.sample(0.0, 1.0, 0.5, 1.0).unwrap_or(0.0);
        // Slant range 2 m, quantized to 3 mm: within half an LSB.
        assert!((r - 2.0).abs() <= 0.0015 + 1e-12, "{r}");
    }
}
