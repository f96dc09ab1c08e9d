//! The 8 user LEDs (LD3–LD10 on PE8–PE15, round the compass rose) show the
//! firmware's state. Bit `i` of a pattern is the LED on PE(8 + i):
//!
//! | bit | pin  | LED  | colour | rose |
//! |-----|------|------|--------|------|
//! | 0   | PE8  | LD4  | blue   | NW   |
//! | 1   | PE9  | LD3  | red    | N    |
//! | 2   | PE10 | LD5  | orange | NE   |
//! | 3   | PE11 | LD7  | green  | E    |
//! | 4   | PE12 | LD9  | blue   | SE   |
//! | 5   | PE13 | LD10 | red    | S    |
//! | 6   | PE14 | LD8  | orange | SW   |
//! | 7   | PE15 | LD6  | green  | W    |
//!
//! Patterns (see [`pattern`]):
//! - booting: all 8 on;
//! - calibrating: one LED running clockwise from N, a step every 100 ms;
//! - disarmed: both greens on;
//! - armed: both greens and both reds on;
//! - failsafe (link or sensor timeout, emergency stop): both oranges
//!   blinking at 2 Hz;
//! - fault (a sensor missing or unknown, calibration failed, a panic): both
//!   reds blinking at 5 Hz.

/// What the LEDs show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LedState {
    /// From reset until the sensors are detected.
    Booting,
    /// Gyro calibration (keep the board still).
    Calibrating,
    /// Ready, motors stopped.
    Disarmed,
    /// Motors allowed.
    Armed,
    /// The core failsafe or emergency stop is latched; motors stopped.
    Failsafe,
    /// A sensor fault; motors stopped until reset.
    Fault,
}

/// All 8 LEDs.
pub const ALL: u8 = 0xFF;
/// LD7 (E) and LD6 (W), green.
pub const GREENS: u8 = (1 << 3) | (1 << 7);
/// LD3 (N) and LD10 (S), red.
pub const REDS: u8 = (1 << 1) | (1 << 5);
/// LD5 (NE) and LD8 (SW), orange.
pub const ORANGES: u8 = (1 << 2) | (1 << 6);

/// Clockwise from N: the bit of each LED round the rose.
const CLOCKWISE_BITS: [u8; 8] = [1, 2, 3, 4, 5, 6, 7, 0];

/// On for the first half of every `period_ms` \[ms\].
fn blink(mask: u8, now_ms: u32, period_ms: u32) -> u8 {
    if now_ms % period_ms < period_ms / 2 {
        mask
    } else {
        0
    }
}

/// The LEDs lit in `state` at `now_ms` \[ms\] since boot (bit `i` = PE(8 + i));
/// a 32-bit clock (it wraps after 49 days: one odd blink).
pub fn pattern(state: LedState, now_ms: u32) -> u8 {
    match state {
        LedState::Booting => ALL,
        LedState::Calibrating => {
            let step = (now_ms / 100) % 8;
            1 << CLOCKWISE_BITS[step as usize]
        }
        LedState::Disarmed => GREENS,
        LedState::Armed => GREENS | REDS,
        LedState::Failsafe => blink(ORANGES, now_ms, 500),
        LedState::Fault => blink(REDS, now_ms, 200),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_states_do_not_change_with_time() {
        for t in [0, 99, 250, 1000, 12_345] {
            assert_eq!(pattern(LedState::Booting, t), 0xFF);
            assert_eq!(pattern(LedState::Disarmed, t), 0b1000_1000);
            assert_eq!(pattern(LedState::Armed, t), 0b1010_1010);
        }
    }

    #[test]
    fn calibration_runs_one_led_clockwise_from_north() {
        let seen: Vec<u8> = (0..9)
            .map(|i| pattern(LedState::Calibrating, i * 100))
            .collect();
        assert_eq!(seen, [0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80, 0x01, 0x02]);
        assert!(seen.iter().all(|p| p.count_ones() == 1));
    }

    #[test]
    fn failsafe_blinks_the_oranges_at_2_hz_and_fault_the_reds_at_5_hz() {
        assert_eq!(pattern(LedState::Failsafe, 0), ORANGES);
        assert_eq!(pattern(LedState::Failsafe, 249), ORANGES);
        assert_eq!(pattern(LedState::Failsafe, 250), 0);
        assert_eq!(pattern(LedState::Failsafe, 500), ORANGES);
        assert_eq!(pattern(LedState::Fault, 0), REDS);
        assert_eq!(pattern(LedState::Fault, 100), 0);
        assert_eq!(pattern(LedState::Fault, 200), REDS);
    }

    #[test]
    fn every_state_has_its_own_pattern() {
        let states = [
            LedState::Booting,
            LedState::Calibrating,
            LedState::Disarmed,
            LedState::Armed,
            LedState::Failsafe,
            LedState::Fault,
        ];
        for (i, a) in states.iter().enumerate() {
            for b in &states[i + 1..] {
                let differs = (0..1000).any(|t| pattern(*a, t) != pattern(*b, t));
                assert!(differs, "{a:?} and {b:?} look the same");
            }
        }
    }
}
