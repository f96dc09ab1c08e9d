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
//! From any state, [`Supervisor::emergency_stop`] →
//! [`SupervisorState::EmergencyStop`] (motors 0), which a disarm does not
//! clear: only the deliberate [`Supervisor::reset_emergency_stop`] does.
//!
//! A vehicle program that handles commands one at a time (the link protocol,
//! `flight::vehicle`) calls [`Supervisor::heartbeat`], [`Supervisor::arm`],
//! [`Supervisor::disarm`] and [`Supervisor::emergency_stop`] as the commands
//! arrive, so that an arm request is answered at once, with the reason if it
//! is refused; [`Supervisor::update`] with [`LinkEvents`] does the same for a
//! caller that batches events per tick. The timeouts are checked on every
//! update (every 10 ms control period), more often than the paper's 0.5 s
//! Task 1.

/// What the supervisor is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupervisorState {
    /// Motors off; may be armed.
    Idle,
    /// Motors allowed.
    Armed,
    /// Motors forced to 0 until a disarm acknowledges the failure.
    Failsafe(FailsafeReason),
    /// Emergency stop: motors forced to 0, latched until
    /// [`Supervisor::reset_emergency_stop`] (a disarm does not clear it).
    EmergencyStop,
}

/// Why an arm request was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmRefusal {
    /// The emergency stop is latched.
    EmergencyStop,
    /// A failsafe is latched; a disarm acknowledges it first.
    Failsafe(FailsafeReason),
    /// No heartbeat within the timeout.
    NoLink,
    /// No fresh sensor sample within the timeout.
    SensorTimeout,
    /// Some motor command is not 0.
    MotorsNotZero,
}

/// Why the failsafe tripped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailsafeReason {
    /// No heartbeat within the timeout (lost link).
    LinkLost,
    /// No fresh sensor data within the timeout.
    SensorTimeout,
}

/// The most updates [`link_loss_cut_time_s`] runs (bounded work).
pub const MAX_CUT_TIME_UPDATES: u64 = 10_000_000;

/// The time \[s\] a supervisor with `config`, updated every
/// `update_period_s` on an integer tick count (t_k = k · period), armed at
/// t = 0 with fresh sensor samples at every update and heartbeats at every
/// update with t_k < `link_loss_s`, forces the motors to 0; `None` if the
/// inputs are not finite and positive (`link_loss_s` ≥ 0) or it does not
/// trip within [`MAX_CUT_TIME_UPDATES`] updates.
///
/// This is the supervisor's answer to "the link drops at t; when do the
/// motors stop?": the first update more than the heartbeat timeout after
/// the last heartbeat. With the paper's Task 1 checking every 0.5 s, pass
/// `update_period_s` = 0.5.
///
/// The supervisor is run on the tick count itself (its clock in ticks, its
/// timeouts divided by the period), so no seconds are subtracted: on a
/// seconds clock 2.99 s − 1.99 s rounds to 1.0000000000000002 s, and a
/// 1 s timeout trips one tick early.
pub fn link_loss_cut_time_s(
    config: SupervisorConfig,
    link_loss_s: f64,
    update_period_s: f64,
) -> Option<f64> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !(ok(config.heartbeat_timeout_s)
        && ok(config.sensor_timeout_s)
        && ok(update_period_s)
        && link_loss_s.is_finite()
        && link_loss_s >= 0.0)
    {
        return None;
    }
    let horizon = (link_loss_s + config.heartbeat_timeout_s) / update_period_s + 2.0;
    if horizon > MAX_CUT_TIME_UPDATES as f64 {
        return None;
    }
    // Timeouts in ticks, rounded to 1e-9 of a tick so that 1 s / 10 ms is
    // 100 ticks exactly.
    let in_ticks = |s: f64| libm::round(s / update_period_s * 1e9) / 1e9;
    let mut s = Supervisor::new(SupervisorConfig {
        heartbeat_timeout_s: in_ticks(config.heartbeat_timeout_s),
        sensor_timeout_s: in_ticks(config.sensor_timeout_s),
    });
    for k in 0..=(horizon as u64) {
        let t = k as f64 * update_period_s;
        let events = LinkEvents {
            heartbeat: t < link_loss_s,
            arm: k == 0,
            disarm: false,
        };
        s.update(k as f64, &events, true);
        if matches!(s.state(), SupervisorState::Failsafe(_)) {
            return Some(t);
        }
    }
    None
}

/// Supervisor settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisorConfig {
    /// Longest gap between heartbeats \[s\] (default 0.5 s: the period of
    /// the paper's Task 1, which checks the connection-check message; the
    /// paper does not state the timeout itself).
    pub heartbeat_timeout_s: f64,
    /// Longest gap between sensor samples \[s\] (default 0.1 s: ten 10 ms
    /// Task-2 periods).
    pub sensor_timeout_s: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            heartbeat_timeout_s: 0.5,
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

    /// The settings.
    pub fn config(&self) -> &SupervisorConfig {
        &self.config
    }

    /// Replaces the heartbeat timeout \[s\]; the caller validates it (finite, > 0).
    pub fn set_heartbeat_timeout_s(&mut self, timeout_s: f64) {
        self.config.heartbeat_timeout_s = timeout_s;
    }

    /// A connection-check message arrived at `now_s` \[s\].
    pub fn heartbeat(&mut self, now_s: f64) {
        self.last_heartbeat_s = Some(now_s);
    }

    /// Whether a heartbeat arrived within the timeout before `now_s` \[s\].
    pub fn link_alive(&self, now_s: f64) -> bool {
        self.last_heartbeat_s
            .is_some_and(|t| now_s - t <= self.config.heartbeat_timeout_s)
    }

    /// Arms at `now_s` \[s\] if the link and the sensors are alive, no stop
    /// or failsafe is latched and `motors_at_zero` (every motor command is 0);
    /// otherwise says why not. Arming an armed supervisor is `Ok`.
    pub fn arm(&mut self, now_s: f64, motors_at_zero: bool) -> Result<(), ArmRefusal> {
        match self.state {
            SupervisorState::Armed => return Ok(()),
            SupervisorState::EmergencyStop => return Err(ArmRefusal::EmergencyStop),
            SupervisorState::Failsafe(reason) => return Err(ArmRefusal::Failsafe(reason)),
            SupervisorState::Idle => {}
        }
        if !self.link_alive(now_s) {
            Err(ArmRefusal::NoLink)
        } else if !self.sensors_alive(now_s) {
            Err(ArmRefusal::SensorTimeout)
        } else if !motors_at_zero {
            Err(ArmRefusal::MotorsNotZero)
        } else {
            self.state = SupervisorState::Armed;
            Ok(())
        }
    }

    /// Disarms; also acknowledges a failsafe. An emergency stop stays latched.
    pub fn disarm(&mut self) {
        if self.state != SupervisorState::EmergencyStop {
            self.state = SupervisorState::Idle;
        }
    }

    /// Emergency stop: motors 0 from now on, latched.
    pub fn emergency_stop(&mut self) {
        self.state = SupervisorState::EmergencyStop;
    }

    /// Clears a latched emergency stop (to [`SupervisorState::Idle`]);
    /// `false` if none was latched.
    pub fn reset_emergency_stop(&mut self) -> bool {
        if self.state == SupervisorState::EmergencyStop {
            self.state = SupervisorState::Idle;
            true
        } else {
            false
        }
    }

    fn sensors_alive(&self, now_s: f64) -> bool {
        self.last_sensor_s
            .is_some_and(|t| now_s - t <= self.config.sensor_timeout_s)
    }

    /// One update at time `now_s` \[s\] with the link `events` and whether a
    /// fresh sensor sample arrived; returns whether the motors may run.
    pub fn update(&mut self, now_s: f64, events: &LinkEvents, sensor_sample: bool) -> bool {
        if events.heartbeat {
            self.heartbeat(now_s);
        }
        if sensor_sample {
            self.last_sensor_s = Some(now_s);
        }
        if events.disarm {
            self.disarm();
        } else if events.arm && self.state == SupervisorState::Idle {
            // A refusal leaves the state as it was; batched callers read it.
            let _refused = self.arm(now_s, true);
        }
        self.state = match self.state {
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
        // Link lost: still armed for the timeout (0.5 s) after the last
        // heartbeat, then off.
        let timeout = c.sup.config().heartbeat_timeout_s;
        assert_eq!(timeout, 0.5);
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
            t - last_hb > timeout && t - last_hb <= timeout + 0.011,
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

    /// The lesson's question: link lost at 2 s, 1 s timeout, 10 ms updates.
    /// The last heartbeat is at 1.99 s, so the cut is at the first update
    /// more than 1 s later, 3.00 s (not 2.99 s, where 2.99 − 1.99 rounds
    /// to just above 1 s).
    #[test]
    fn cut_time_counts_whole_ticks() {
        let c = |timeout, loss, period| {
            link_loss_cut_time_s(
                SupervisorConfig {
                    heartbeat_timeout_s: timeout,
                    ..SupervisorConfig::default()
                },
                loss,
                period,
            )
        };
        let Some(t) = c(1.0, 2.0, 0.01) else { panic!() };
        assert!((t - 3.0).abs() < 1e-9, "{t}");
        // The default 0.5 s timeout: 1.99 + 0.5 → first tick past it 2.50.
        let Some(t) = c(0.5, 2.0, 0.01) else { panic!() };
        assert!((t - 2.5).abs() < 1e-9, "{t}");
        // The paper's Task 1, checking every 0.5 s: last heartbeat 1.5 s,
        // cut at the first check more than 0.5 s later, 2.5 s.
        let Some(t) = c(0.5, 2.0, 0.5) else { panic!() };
        assert!((t - 2.5).abs() < 1e-9, "{t}");
        // Every loss time on the 10 ms grid gives a cut of exactly
        // timeout + 1 tick after the last heartbeat.
        for k in 1..400 {
            let loss = k as f64 * 0.01;
            let Some(t) = c(1.0, loss, 0.01) else {
                panic!()
            };
            assert!((t - (loss - 0.01) - 1.01).abs() < 1e-9, "loss {loss}: {t}");
        }
        assert_eq!(c(0.0, 2.0, 0.01), None);
        assert_eq!(c(1.0, f64::NAN, 0.01), None);
        assert_eq!(c(1.0, 1e300, 0.01), None);
    }

    #[test]
    fn emergency_stop_latches_through_disarm_until_reset() {
        let mut c = clock();
        assert!(c.tick(&ARM, true));
        c.sup.emergency_stop();
        assert!(!c.tick(&HB, true));
        assert!(!c.tick(&DISARM, true));
        assert!(!c.tick(&ARM, true));
        assert_eq!(c.sup.state(), SupervisorState::EmergencyStop);
        assert_eq!(c.sup.arm(c.t, true), Err(ArmRefusal::EmergencyStop));
        assert!(c.sup.reset_emergency_stop());
        assert!(!c.sup.reset_emergency_stop());
        assert_eq!(c.sup.state(), SupervisorState::Idle);
        assert!(c.tick(&ARM, true));
    }

    #[test]
    fn arm_says_why_it_refuses() {
        let mut c = clock();
        assert!(!c.tick(&NONE, true));
        assert_eq!(c.sup.arm(c.t, true), Err(ArmRefusal::NoLink));
        c.sup.heartbeat(c.t);
        assert_eq!(c.sup.arm(c.t, false), Err(ArmRefusal::MotorsNotZero));
        assert_eq!(c.sup.state(), SupervisorState::Idle);
        assert_eq!(c.sup.arm(c.t + 0.2, true), Err(ArmRefusal::SensorTimeout));
        assert_eq!(c.sup.arm(c.t, true), Ok(()));
        assert!(c.sup.motors_allowed());
        c.sup.disarm();
        assert_eq!(c.sup.state(), SupervisorState::Idle);
    }
}
