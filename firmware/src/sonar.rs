//! HC-SR04 ultrasonic ranger (the paper's height sensor): a ≥ 10 µs trigger
//! pulse starts a measurement; the echo pin is then high for the sound's
//! round trip (about 58 µs per cm), or for about 38 ms when nothing echoes.
//! The firmware times the echo by input capture on a 1 MHz timer and gives
//! up after [`SonarConfig::timeout_us`]. Our own code: the existing crates
//! are GPL or bound to one HAL.

use crate::units::echo_range_m;

/// HC-SR04 settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarConfig {
    /// Speed of sound \[m/s\] (default 343 m/s, air at 20 °C).
    pub speed_of_sound_m_s: f32,
    /// Shortest range it measures \[m\] (default 0.02 m).
    pub min_range_m: f32,
    /// Longest range it measures \[m\] (default 4.0 m).
    pub max_range_m: f32,
    /// Give up on an echo this long after the trigger \[µs\] (default
    /// 30 000 µs: past 4 m, shorter than the 38 ms "no echo" pulse).
    pub timeout_us: u32,
    /// Time between triggers \[ms\] (default 60 ms, the datasheet's cycle).
    pub period_ms: u32,
    /// Trigger pulse width \[µs\] (default 10 µs).
    pub trigger_us: u32,
}

impl Default for SonarConfig {
    fn default() -> Self {
        SonarConfig {
            speed_of_sound_m_s: 343.0,
            min_range_m: 0.02,
            max_range_m: 4.0,
            timeout_us: 30_000,
            period_ms: 60,
            trigger_us: 10,
        }
    }
}

/// The outcome of one measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Echo {
    /// A valid range \[m\].
    Range(f32),
    /// An echo outside the measurable range (too near, too far, or the
    /// 38 ms "no echo" pulse).
    OutOfRange,
    /// No complete echo within the timeout (sensor missing or unplugged).
    Timeout,
}

/// The echo pulse width \[µs\] between two captures of a free-running
/// 16-bit timer at `tick_hz` \[Hz\] (wrap-around handled: the width must be
/// shorter than one timer period).
pub fn echo_width_us(rise_ticks: u16, fall_ticks: u16, tick_hz: u32) -> u32 {
    let ticks = u64::from(fall_ticks.wrapping_sub(rise_ticks));
    let tick_hz = u64::from(tick_hz.max(1));
    // At most 65 535 × 10⁶, divided by ≥ 1: fits in u32 only for tick_hz ≥ 16.
    u32::try_from(ticks * 1_000_000 / tick_hz).unwrap_or(u32::MAX)
}

/// Classifies one measurement: `echo_us` \[µs\] is the echo width, or
/// `None` when the timeout came first.
pub fn classify(config: &SonarConfig, echo_us: Option<u32>) -> Echo {
    let Some(echo_us) = echo_us else {
        return Echo::Timeout;
    };
    if echo_us > config.timeout_us {
        return Echo::Timeout;
    }
    let range_m = echo_range_m(echo_us, config.speed_of_sound_m_s);
    if (config.min_range_m..=config.max_range_m).contains(&range_m) {
        Echo::Range(range_m)
    } else {
        Echo::OutOfRange
    }
}

/// Consecutive timeouts after which the sensor counts as missing.
pub const MISSING_AFTER_TIMEOUTS: u8 = 5;

/// Tracks whether the HC-SR04 answers (a missing ranger is not a fault —
/// the paper's rig flies on a stand — but it is reported).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SonarHealth {
    consecutive_timeouts: u8,
}

impl SonarHealth {
    /// Notes one outcome.
    pub fn note(&mut self, echo: Echo) {
        self.consecutive_timeouts = match echo {
            Echo::Timeout => self.consecutive_timeouts.saturating_add(1),
            Echo::Range(_) | Echo::OutOfRange => 0,
        };
    }

    /// Whether the last [`MISSING_AFTER_TIMEOUTS`] measurements all timed out.
    pub fn missing(&self) -> bool {
        self.consecutive_timeouts >= MISSING_AFTER_TIMEOUTS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_echo_width_survives_a_timer_wrap() {
        assert_eq!(echo_width_us(100, 5931, 1_000_000), 5831);
        assert_eq!(echo_width_us(65_000, 4_295, 1_000_000), 4_831);
        // 2 MHz ticks: half a µs each.
        assert_eq!(echo_width_us(0, 2000, 2_000_000), 1000);
    }

    #[test]
    fn an_echo_in_range_gives_the_range_in_metres() {
        let c = SonarConfig::default();
        let Echo::Range(r) = classify(&c, Some(5831)) else {
            panic!("not a range");
        };
        // Tolerance: 1 µs of echo is 0.17 mm.
        assert!((r - 1.0).abs() < 1e-3, "{r}");
    }

    #[test]
    fn near_far_no_echo_and_timeout_are_told_apart() {
        let c = SonarConfig::default();
        assert_eq!(classify(&c, Some(50)), Echo::OutOfRange); // 8.6 mm
        assert_eq!(classify(&c, Some(25_000)), Echo::OutOfRange); // 4.29 m
        assert_eq!(classify(&c, Some(38_000)), Echo::Timeout); // the "no echo" pulse
        assert_eq!(classify(&c, None), Echo::Timeout);
    }

    #[test]
    fn five_timeouts_in_a_row_mark_the_sensor_missing_and_one_echo_clears_it() {
        let mut h = SonarHealth::default();
        for _ in 0..4 {
            h.note(Echo::Timeout);
        }
        assert!(!h.missing());
        h.note(Echo::Timeout);
        assert!(h.missing());
        h.note(Echo::OutOfRange);
        assert!(!h.missing());
    }
}
