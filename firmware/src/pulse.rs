//! ESC pulse widths (the paper's SP-BLC-22T ESCs take the usual RC servo
//! pulse): a motor command of 0–100 % maps linearly to 1000–2000 µs, sent
//! at 50 Hz (20 ms frame, any ESC) or 400 Hz (2.5 ms frame, "multirotor"
//! ESCs). Whenever the motors are not allowed to run the pulse is the
//! minimum, 1000 µs, which an ESC reads as "motor stopped".

/// The minimum pulse \[µs\] (0 %, motor stopped; what an ESC arms on).
pub const MIN_PULSE_US: u16 = 1000;
/// The maximum pulse \[µs\] (100 %).
pub const MAX_PULSE_US: u16 = 2000;

/// The ESC update rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EscRate {
    /// 50 Hz, a 20 000 µs frame (every ESC accepts it; the default).
    Hz50,
    /// 400 Hz, a 2500 µs frame (for ESCs that take fast updates).
    Hz400,
}

impl EscRate {
    /// The frame rate \[Hz\].
    pub const fn hz(self) -> u32 {
        match self {
            EscRate::Hz50 => 50,
            EscRate::Hz400 => 400,
        }
    }

    /// The frame period \[µs\].
    pub const fn period_us(self) -> u32 {
        1_000_000 / self.hz()
    }
}

/// The pulse width \[µs\] for a command `pct` \[%\]: 0 % → 1000 µs, 100 % →
/// 2000 µs, linear, rounded to the nearest µs; below 0 % (or not finite) is
/// 1000 µs, above 100 % is 2000 µs.
pub fn pulse_us(pct: f64) -> u16 {
    if !pct.is_finite() || pct <= 0.0 {
        return MIN_PULSE_US;
    }
    if pct >= 100.0 {
        return MAX_PULSE_US;
    }
    let span = f64::from(MAX_PULSE_US - MIN_PULSE_US);
    // In 0..=1000 by the checks above, so the cast cannot wrap.
    let offset_us = libm::round(pct / 100.0 * span) as u16;
    MIN_PULSE_US + offset_us
}

/// The pulse widths \[µs\] of the four motors: `commands_pct` \[%\] when
/// `armed`, else all [`MIN_PULSE_US`].
pub fn motor_pulses_us(armed: bool, commands_pct: &[f64; 4]) -> [u16; 4] {
    if armed {
        commands_pct.map(pulse_us)
    } else {
        [MIN_PULSE_US; 4]
    }
}

/// The timer compare value for a pulse of `pulse_us` \[µs\] on a PWM whose
/// full frame (`rate`'s period) is `max_duty` counts, rounded to the nearest
/// count and at most `max_duty`.
pub fn duty_for_pulse(pulse_us: u16, rate: EscRate, max_duty: u32) -> u32 {
    let period_us = u64::from(rate.period_us());
    let duty = (u64::from(pulse_us) * u64::from(max_duty) + period_us / 2) / period_us;
    // At most max_duty (a u32) after the min, so the cast cannot truncate.
    duty.min(u64::from(max_duty)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[track_caller]
    fn check(pct: f64, expected_us: u16) {
        assert_eq!(pulse_us(pct), expected_us, "pulse for {pct} %");
    }

    #[test]
    fn the_pulse_maps_0_to_100_percent_onto_1000_to_2000_us() {
        check(0.0, 1000);
        check(100.0, 2000);
        check(50.0, 1500);
        check(12.34, 1123);
        check(0.05, 1001);
        check(99.96, 2000);
    }

    #[test]
    fn out_of_range_and_non_finite_commands_are_clamped_to_the_nearest_end() {
        check(-5.0, 1000);
        check(250.0, 2000);
        check(f64::NAN, 1000);
        check(f64::INFINITY, 1000);
        check(f64::NEG_INFINITY, 1000);
    }

    #[test]
    fn the_motors_get_the_minimum_pulse_unless_armed() {
        let commands = [10.0, 20.0, 30.0, 100.0];
        assert_eq!(motor_pulses_us(false, &commands), [1000; 4]);
        assert_eq!(motor_pulses_us(true, &commands), [1100, 1200, 1300, 2000]);
    }

    #[test]
    fn the_rates_have_20_ms_and_2_5_ms_frames() {
        assert_eq!(EscRate::Hz50.period_us(), 20_000);
        assert_eq!(EscRate::Hz400.period_us(), 2_500);
    }

    #[test]
    fn the_compare_value_is_the_pulse_fraction_of_the_frame() {
        // 72 MHz timer, 50 Hz: prescaler 22 → 62 608 counts per 20 ms frame.
        assert_eq!(duty_for_pulse(1000, EscRate::Hz50, 62_608), 3130);
        assert_eq!(duty_for_pulse(2000, EscRate::Hz50, 62_608), 6261);
        // 400 Hz with 1 µs counts: the compare value is the pulse in µs.
        assert_eq!(duty_for_pulse(1500, EscRate::Hz400, 2_500), 1500);
        // Never beyond the frame.
        assert_eq!(duty_for_pulse(u16::MAX, EscRate::Hz400, 2_500), 2_500);
    }
}
