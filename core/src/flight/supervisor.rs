//! The supervisor: arming, link-loss failsafe and sensor timeout, as a pure
//! state machine (crazyflie `supervisor.c`; tested on a simulated clock).
//!
//! Paper §III.B: the GUI sends a connection-check message every 5 data sets;
//! Task 1 (every 0.5 s) checks that the last one is recent enough, and if
//! not "all motors are shutdown and their command signals are forced to 0".
//! The same happens when "the sensors stop transmitting data".
//!
//! States: [`SupervisorState::Idle`] (motors off) → `arm` with a live link →
//! [`SupervisorState::Armed`] (motors run) → heartbeat or sensor timeout →
//! [`SupervisorState::Failsafe`] (motors 0, latched) → `disarm` → `Idle`.

/// What the supervisor is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupervisorState {
    /// Motors off; may be armed.
    Idle,
    /// Motors allowed.
    Armed,
    /// Motors forced to 0 until a disarm acknowledges the failure.
    Failsafe(FailsafeReason),
}

/// Why the failsafe tripped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailsafeReason {
    /// No heartbeat within the timeout (lost link).
    LinkLost,
    /// No fresh sensor data within the timeout.
    SensorTimeout,
}

/// Supervisor settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisorConfig {
    /// Longest gap between heartbeats \[s\] (default 1.0 s: two Task-1
    /// periods of 0.5 s; the paper does not state its value).
    pub heartbeat_timeout_s: f64,
    /// Longest gap between sensor samples \[s\] (default 0.1 s: ten 10 ms
    /// Task-2 periods).
    pub sensor_timeout_s: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            heartbeat_timeout_s: 1.0,
            sensor_timeout_s: 0.1,
        }
    }
}

/// Events from the link and the sensors since the last update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkEvents {
    /// A connection-check message arrived.
    pub heartbeat: bool,
    /// The user asked to arm.
    pub arm: bool,
    /// The user asked to disarm (also acknowledges a failsafe).
    pub disarm: bool,
}

/// The supervisor state machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervisor {
    config: SupervisorConfig,
    state: SupervisorState,
    last_heartbeat_s: Option<f64>,
    last_sensor_s: Option<f64>,
}

impl Supervisor {
    /// An idle supervisor.
    pub fn new(config: SupervisorConfig) -> Supervisor {
        Supervisor {
            config,
            state: SupervisorState::Idle,
            last_heartbeat_s: None,
            last_sensor_s: None,
        }
    }

    /// The state.
    pub fn state(&self) -> SupervisorState {
        self.state
    }

    /// Whether the motors may run.
    pub fn motors_allowed(&self) -> bool {
        self.state == SupervisorState::Armed
    }

    fn link_alive(&self, now_s: f64) -> bool {
        self.last_heartbeat_s
            .is_some_and(|t| now_s - t <= self.config.heartbeat_timeout_s)
    }

    fn sensors_alive(&self, now_s: f64) -> bool {
        self.last_sensor_s
            .is_some_and(|t| now_s - t <= self.config.sensor_timeout_s)
    }

    /// One update at time `now_s` \[s\] with the link `events` and whether a
    /// fresh sensor sample arrived; returns whether the motors may run.
    pub fn update(&mut self, now_s: f64, events: &LinkEvents, sensor_sample: bool) -> bool {
        if events.heartbeat {
            self.last_heartbeat_s = Some(now_s);
        }
        if sensor_sample {
            self.last_sensor_s = Some(now_s);
        }
        self.state = match self.state {
            _ if events.disarm => SupervisorState::Idle,
            SupervisorState::Idle
                if events.arm && self.link_alive(now_s) && self.sensors_alive(now_s) =>
            {
                SupervisorState::Armed
            }
            SupervisorState::Armed if !self.link_alive(now_s) => {
                SupervisorState::Failsafe(FailsafeReason::LinkLost)
            }
            SupervisorState::Armed if !self.sensors_alive(now_s) => {
                SupervisorState::Failsafe(FailsafeReason::SensorTimeout)
            }
            other => other,
        };
        self.motors_allowed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HB: LinkEvents = LinkEvents {
        heartbeat: true,
        arm: false,
        disarm: false,
    };
    const NONE: LinkEvents = LinkEvents {
        heartbeat: false,
        arm: false,
        disarm: false,
    };
    const ARM: LinkEvents = LinkEvents {
        heartbeat: true,
        arm: true,
        disarm: false,
    };
    const DISARM: LinkEvents = LinkEvents {
        heartbeat: true,
        arm: false,
        disarm: true,
    };

    /// Drives the supervisor on a simulated 10 ms clock.
    struct Clock {
        sup: Supervisor,
        t: f64,
    }

    impl Clock {
        fn tick(&mut self, e: &LinkEvents, sensor: bool) -> bool {
            self.t += 0.01;
            self.sup.update(self.t, e, sensor)
        }
    }

    fn clock() -> Clock {
        Clock {
            sup: Supervisor::new(SupervisorConfig::default()),
            t: 0.0,
        }
    }

    #[test]
    fn arms_only_with_a_live_link_and_sensors() {
        let mut c = clock();
        assert!(!c.tick(
            &LinkEvents {
                heartbeat: false,
                ..ARM
            },
            true
        ));
        assert_eq!(c.sup.state(), SupervisorState::Idle);
        // The sample of 10 ms ago is fresh enough (timeout 0.1 s).
        assert!(c.tick(&ARM, false));
        assert_eq!(c.sup.state(), SupervisorState::Armed);
        // Without any sensor sample it refuses.
        let mut c = clock();
        assert!(!c.tick(&ARM, false));
    }

    #[test]
    fn link_loss_trips_failsafe_after_the_timeout_and_latches() {
        let mut c = clock();
        assert!(c.tick(&ARM, true));
        // Heartbeats every 0.1 s (every 5th of 20 ms data sets) keep it armed.
        for i in 0..300 {
            let e = if i % 10 == 0 { HB } else { NONE };
            assert!(c.tick(&e, true), "dropped at t = {}", c.t);
        }
        // Link lost: still armed for 1.0 s after the last heartbeat, then off.
        let last_hb = c.t - 0.09;
        let mut tripped_at = None;
        for _ in 0..200 {
            if !c.tick(&NONE, true) {
                tripped_at = Some(c.t);
                break;
            }
        }
        let Some(t) = tripped_at else {
            panic!("never tripped")
        };
        // The 10 ms clock: the first tick past the timeout, within one tick.
        assert!(
            t - last_hb > 1.0 && t - last_hb <= 1.0 + 0.011,
            "{}",
            t - last_hb
        );
        assert_eq!(
            c.sup.state(),
            SupervisorState::Failsafe(FailsafeReason::LinkLost)
        );
        // A returning link does not restart the motors by itself.
        assert!(!c.tick(&HB, true));
        assert!(!c.tick(&ARM, true));
        // Disarm acknowledges, then arming works again.
        assert!(!c.tick(&DISARM, true));
        assert_eq!(c.sup.state(), SupervisorState::Idle);
        assert!(c.tick(&ARM, true));
    }

    #[test]
    fn sensor_timeout_trips_failsafe() {
        let mut c = clock();
        assert!(c.tick(&ARM, true));
        let mut n = 0;
        while c.tick(&HB, false) {
            n += 1;
            assert!(n < 100);
        }
        // 0.1 s timeout on a 10 ms clock: the 10th tick sits on the boundary
        // (0.1 s up to rounding of the summed clock), so off on the 10th or 11th.
        assert!(n == 9 || n == 10, "n = {n}");
        assert_eq!(
            c.sup.state(),
            SupervisorState::Failsafe(FailsafeReason::SensorTimeout)
        );
    }
}
