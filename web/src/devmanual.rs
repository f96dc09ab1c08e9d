//! The Device page's live manual mode, pure and natively tested: with
//! "Live" ticked, the four motor sliders send as they move, without
//! "Update", but at most one `ManualMotors` command per
//! [`LIVE_MIN_INTERVAL_S`] (the last value always goes out, late rather
//! than never), and only while the vehicle reports itself armed in manual
//! mode. A slider moved while that is not so is never sent later: the
//! vehicle only gets what the user set while it could act on it. The
//! browser glue is `app::device::manual`.

use quadlab_core::flight::protocol::{Telemetry, VehicleMode};

/// Shortest time between two live commands [s] (at most 20 commands/s;
/// the telemetry runs at 50 Hz, so every command shows up in it).
pub const LIVE_MIN_INTERVAL_S: f64 = 0.05;

/// Why live sending is off for this telemetry (`None`: it is on).
pub fn live_blocked(last: Option<&Telemetry>) -> Option<&'static str> {
    match last {
        None => Some("live sends only while armed in manual mode (no telemetry yet)"),
        Some(t) if !t.armed => Some("live sends only while armed (arm first)"),
        Some(t) if t.mode != VehicleMode::Manual => {
            Some("live sends only in manual mode (set mode Manual)")
        }
        Some(_) => None,
    }
}

/// The rate limiter of live manual commands.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LiveManual {
    /// A value set by the sliders and not yet sent.
    pending: Option<[u8; 4]>,
    /// When the last command went out [s], and its value.
    last_sent: Option<(f64, [u8; 4])>,
}

impl LiveManual {
    /// The sliders now show `pct` [%].
    pub fn offer(&mut self, pct: [u8; 4]) {
        self.pending = Some(pct);
    }

    /// The value to send at `now_s` [s], if one is due; `allowed` is
    /// whether live sending is on (see [`live_blocked`]). While it is off,
    /// offered values are dropped.
    pub fn due(&mut self, now_s: f64, allowed: bool) -> Option<[u8; 4]> {
        if !allowed {
            self.pending = None;
            return None;
        }
        let pct = self.pending?;
        if let Some((sent_s, sent)) = self.last_sent {
            if sent == pct {
                self.pending = None;
                return None;
            }
            if now_s - sent_s < LIVE_MIN_INTERVAL_S {
                return None;
            }
        }
        self.pending = None;
        self.last_sent = Some((now_s, pct));
        Some(pct)
    }

    /// Sending `pct` failed (the link had too many commands in flight): it
    /// is due again, unless the sliders moved on meanwhile.
    pub fn retry(&mut self, pct: [u8; 4]) {
        self.pending.get_or_insert(pct);
        self.last_sent = None;
    }

    /// Forget everything (a new connection).
    pub fn clear(&mut self) {
        *self = LiveManual::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_core::flight::protocol::{ControlMode, ErrorCounters, FailsafeCode, VehicleLink};

    fn telemetry(armed: bool, mode: VehicleMode) -> Telemetry {
        Telemetry {
            seq: 0,
            time_ms: 0,
            euler_rad: [0.0; 3],
            body_rates_rad_s: [0.0; 3],
            gyro_rad_s: [0.0; 3],
            accel_m_s2: [0.0; 3],
            height_m: 0.0,
            reference_roll_rad: 0.0,
            motors_pct: [0.0; 4],
            mode,
            control_mode: ControlMode::Manual,
            armed,
            failsafe: FailsafeCode::None,
            link: VehicleLink::Alive,
            errors: ErrorCounters::default(),
        }
    }

    #[test]
    fn live_sends_only_while_armed_in_manual() {
        assert!(live_blocked(None).is_some());
        assert!(live_blocked(Some(&telemetry(false, VehicleMode::Disarmed))).is_some());
        assert!(live_blocked(Some(&telemetry(true, VehicleMode::SingleAxis))).is_some());
        assert!(live_blocked(Some(&telemetry(false, VehicleMode::EmergencyStop))).is_some());
        assert_eq!(
            live_blocked(Some(&telemetry(true, VehicleMode::Manual))),
            None
        );
    }

    #[test]
    fn a_burst_of_slider_moves_is_rate_limited_and_ends_on_the_last_value() {
        let mut live = LiveManual::default();
        let mut sent = Vec::new();
        // 100 slider events 5 ms apart (0.5 s), polled every 20 ms after.
        for k in 0..100u8 {
            let now = f64::from(k) * 0.005;
            live.offer([k, 0, 0, 0]);
            if let Some(p) = live.due(now, true) {
                sent.push((now, p));
            }
        }
        for k in 0..10 {
            let now = 0.5 + f64::from(k) * 0.02;
            if let Some(p) = live.due(now, true) {
                sent.push((now, p));
            }
        }
        assert_eq!(sent.first().map(|s| s.1), Some([0, 0, 0, 0]));
        assert_eq!(sent.last().map(|s| s.1), Some([99, 0, 0, 0]));
        assert!(
            sent.windows(2)
                .all(|w| w[1].0 - w[0].0 >= LIVE_MIN_INTERVAL_S - 1e-9),
            "{sent:?}"
        );
        // 0.5 s of moves at one command per 50 ms: 10 or 11, not 100.
        assert!((10..=12).contains(&sent.len()), "{}", sent.len());
        // Nothing more once the last value went out.
        assert_eq!(live.due(2.0, true), None);
    }

    #[test]
    fn moves_while_not_allowed_are_never_sent_later() {
        let mut live = LiveManual::default();
        live.offer([30, 30, 30, 30]);
        assert_eq!(live.due(0.0, false), None);
        assert_eq!(live.due(1.0, true), None);
        live.offer([10, 0, 0, 0]);
        assert_eq!(live.due(1.1, true), Some([10, 0, 0, 0]));
    }

    #[test]
    fn a_failed_send_is_due_again_unless_the_slider_moved_on() {
        let mut live = LiveManual::default();
        live.offer([5, 5, 5, 5]);
        assert_eq!(live.due(0.0, true), Some([5, 5, 5, 5]));
        live.retry([5, 5, 5, 5]);
        assert_eq!(live.due(0.02, true), Some([5, 5, 5, 5]));
        live.offer([6, 6, 6, 6]);
        live.retry([5, 5, 5, 5]);
        assert_eq!(live.due(0.2, true), Some([6, 6, 6, 6]));
        live.clear();
        assert_eq!(live, LiveManual::default());
    }
}
