//! The simulator's live-loop clock: physics runs at a fixed dt, decoupled
//! from the frame rate, through an accumulator with a cap on the catch-up
//! steps per frame. Pure and tested natively; the browser loop in
//! `app::sim` asks it how many physics steps each animation frame runs.
//! Beside it, [`SlowMeter`]: whether the run fell behind real time in the
//! recent past (the clock's "slowed" notice).

use std::collections::VecDeque;

/// The speeds the speed selector offers (simulated seconds per wall second).
pub const SPEEDS: [f64; 7] = [0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0];

/// The longest wall-time gap one frame may account for [s] (default 0.1):
/// a tab in the background or a breakpoint does not become a burst of
/// thousands of steps.
pub const MAX_FRAME_GAP_S: f64 = 0.1;

/// The most physics steps one frame runs (default 2000): at ×10 and dt = 1 ms a 60 Hz frame
/// needs about 167, so this only bites when the page cannot keep up.
pub const MAX_STEPS_PER_FRAME: u32 = 2000;

/// How many physics steps a frame runs, and how much simulated time was
/// dropped because the cap was hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSteps {
    /// Physics steps to run this frame.
    pub steps: u32,
    /// Simulated time the cap discarded this frame [s] (0 when keeping up).
    pub dropped_s: f64,
}

/// Fixed-dt accumulator with speed, pause and single step.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveClock {
    speed: f64,
    paused: bool,
    accumulator_s: f64,
    max_steps_per_frame: u32,
    single_steps: u32,
}

impl Default for LiveClock {
    /// Running at ×1 with [`MAX_STEPS_PER_FRAME`].
    fn default() -> Self {
        Self {
            speed: 1.0,
            paused: false,
            accumulator_s: 0.0,
            max_steps_per_frame: MAX_STEPS_PER_FRAME,
            single_steps: 0,
        }
    }
}

impl LiveClock {
    /// A clock with a different cap on the steps per frame (at least 1).
    pub fn with_max_steps_per_frame(max_steps_per_frame: u32) -> Self {
        Self {
            max_steps_per_frame: max_steps_per_frame.max(1),
            ..Self::default()
        }
    }

    /// Simulated seconds per wall second.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Set the speed, clamped to ×0.1–×10; a non-finite value is ignored.
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(SPEEDS[0], SPEEDS[SPEEDS.len() - 1]);
        }
    }

    /// Whether the clock is paused.
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// Pause or resume. Resuming starts from an empty accumulator, so the
    /// pause does not turn into catch-up steps.
    pub fn set_paused(&mut self, paused: bool) {
        self.paused = paused;
        self.accumulator_s = 0.0;
    }

    /// Ask for one physics step at the next frame (pauses the clock).
    pub fn single_step(&mut self) {
        self.set_paused(true);
        self.single_steps = self.single_steps.saturating_add(1);
    }

    /// Forget any accumulated time (after a reset).
    pub fn clear(&mut self) {
        self.accumulator_s = 0.0;
        self.single_steps = 0;
    }

    /// Account for `frame_dt_s` [s] of wall time at physics step `dt_s` [s]:
    /// how many steps to run now.
    pub fn advance(&mut self, frame_dt_s: f64, dt_s: f64) -> FrameSteps {
        if self.paused {
            let steps = self.single_steps.min(self.max_steps_per_frame);
            self.single_steps -= steps;
            return FrameSteps {
                steps,
                dropped_s: 0.0,
            };
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return FrameSteps {
                steps: 0,
                dropped_s: 0.0,
            };
        }
        let wall_s = if frame_dt_s.is_finite() {
            frame_dt_s.clamp(0.0, MAX_FRAME_GAP_S)
        } else {
            0.0
        };
        self.accumulator_s += wall_s * self.speed;
        // A tiny tolerance so that 16.7 ms at dt = 1 ms is not 16 steps and
        // a 0.9999… remainder forever.
        let wanted = ((self.accumulator_s + 1e-9 * dt_s) / dt_s).floor();
        let cap = f64::from(self.max_steps_per_frame);
        let steps = wanted.min(cap);
        self.accumulator_s -= steps * dt_s;
        let mut dropped_s = 0.0;
        if wanted > cap {
            dropped_s = self.accumulator_s;
            self.accumulator_s = 0.0;
        }
        self.accumulator_s = self.accumulator_s.max(0.0);
        FrameSteps {
            steps: steps as u32,
            dropped_s,
        }
    }
}

/// How far back [`SlowMeter`] looks [s] (default 2.0).
pub const SLOW_WINDOW_S: f64 = 2.0;

/// Simulated time dropped within [`SLOW_WINDOW_S`] above which the run
/// may count as slowed [s] (default 0.01: a frame or two of jitter is not).
pub const SLOW_THRESHOLD_S: f64 = 0.01;

/// The share of the window's simulated time that must be dropped before the
/// run counts as slowed (default 0.05: "cannot keep up" means below ×0.95
/// of the chosen speed over the window). On a busy 2-core machine the run
/// went at ×0.98 for seconds, a few late frames in every window, while a
/// user saw it keep up; a 0.5 s hitch drops 20 % of a 2 s window.
pub const SLOW_FRACTION: f64 = 0.05;

/// Frames [`SlowMeter`] keeps at most (default 2048), whatever their rate.
const SLOW_MAX_FRAMES: usize = 2048;

/// One frame as [`SlowMeter`] remembers it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SlowFrame {
    /// Wall time the frame accounts for [s].
    wall_s: f64,
    /// Simulated time the frame should have run [s] (0 when not counted).
    wanted_s: f64,
    /// Simulated time it did not run [s].
    dropped_s: f64,
}

/// Whether the live run fell behind real time within the last
/// [`SLOW_WINDOW_S`] of wall time, and how fast it went meanwhile.
///
/// Fed once per animation frame with the frame's wall time and what the
/// page dropped: time the step budget or the clock's step cap did not run,
/// and the part of a late frame beyond [`MAX_FRAME_GAP_S`], which the clock
/// never runs. A frame that does not count (paused, or the first frame
/// after a hidden tab or another page) only ages the window, so pausing
/// never shows the notice and one hitch shows it for at most the window.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlowMeter {
    frames: VecDeque<SlowFrame>,
}

impl SlowMeter {
    /// Account for one frame of `frame_dt_s` wall time [s] at `speed`
    /// (simulated seconds per wall second), of which `dropped_s` simulated
    /// seconds were not run by the page (budget and step cap). `counts` is
    /// false for a paused run or a frame after the page was not shown.
    pub fn frame(&mut self, frame_dt_s: f64, speed: f64, dropped_s: f64, counts: bool) {
        let wall_s = if frame_dt_s.is_finite() {
            frame_dt_s.max(0.0)
        } else {
            0.0
        };
        let speed = if speed.is_finite() {
            speed.max(0.0)
        } else {
            0.0
        };
        let dropped_s = if dropped_s.is_finite() {
            dropped_s.max(0.0)
        } else {
            0.0
        };
        let frame = if counts {
            let late_s = (wall_s - MAX_FRAME_GAP_S).max(0.0) * speed;
            SlowFrame {
                wall_s,
                wanted_s: wall_s * speed,
                dropped_s: dropped_s + late_s,
            }
        } else {
            SlowFrame {
                wall_s,
                wanted_s: 0.0,
                dropped_s: 0.0,
            }
        };
        self.frames.push_back(frame);
        // Keep the newest frames that cover the window (the oldest kept one
        // may start before it).
        let mut covered_s = 0.0;
        let mut keep = 0;
        for f in self.frames.iter().rev() {
            keep += 1;
            covered_s += f.wall_s;
            if covered_s >= SLOW_WINDOW_S {
                break;
            }
        }
        let keep = keep.min(SLOW_MAX_FRAMES);
        while self.frames.len() > keep {
            self.frames.pop_front();
        }
    }

    /// Forget the past (a new run).
    pub fn clear(&mut self) {
        self.frames.clear();
    }

    /// Simulated time dropped within the window [s].
    pub fn dropped_s(&self) -> f64 {
        self.frames.iter().map(|f| f.dropped_s).sum()
    }

    /// `Some(rate)` while the run is slowed: more than
    /// [`SLOW_THRESHOLD_S`] and more than [`SLOW_FRACTION`] of the wanted
    /// simulated time dropped within the window; `rate` is the
    /// simulated seconds run per wall second over the counted frames of the
    /// window (×1 is real time). `None` when it keeps up.
    pub fn slowed(&self) -> Option<f64> {
        let dropped_s = self.dropped_s();
        if dropped_s <= SLOW_THRESHOLD_S {
            return None;
        }
        let (wall_s, wanted_s) = self
            .frames
            .iter()
            .filter(|f| f.wanted_s > 0.0)
            .fold((0.0, 0.0), |(w, s), f| (w + f.wall_s, s + f.wanted_s));
        if wall_s <= 0.0 || dropped_s <= SLOW_FRACTION * wanted_s {
            return None;
        }
        Some(((wanted_s - dropped_s).max(0.0) / wall_s).max(0.0))
    }
}

/// The clock's notice while `rate` (from [`SlowMeter::slowed`]) is below
/// the chosen speed: how fast the run goes against real time.
pub fn slowed_notice(rate: f64) -> String {
    format!(
        " (slowed: this computer cannot keep up at this speed; the run goes at ×{rate:.2} of real time)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_time_at_speed_one_runs_one_step_per_millisecond() {
        let mut clock = LiveClock::default();
        let mut total = 0;
        // 60 frames of 1/60 s at dt = 1 ms: exactly 1000 steps over 1 s.
        for _ in 0..60 {
            total += clock.advance(1.0 / 60.0, 0.001).steps;
        }
        assert_eq!(total, 1000);
    }

    #[test]
    fn speed_scales_the_steps_and_is_clamped() {
        let mut clock = LiveClock::default();
        clock.set_speed(10.0);
        assert_eq!(clock.advance(0.02, 0.001).steps, 200);
        clock.set_speed(0.1);
        let steps: u32 = (0..10).map(|_| clock.advance(0.01, 0.001).steps).sum();
        assert_eq!(steps, 10);
        clock.set_speed(1000.0);
        assert_eq!(clock.speed(), 10.0);
        clock.set_speed(f64::NAN);
        assert_eq!(clock.speed(), 10.0);
        clock.set_speed(0.0);
        assert_eq!(clock.speed(), 0.1);
    }

    #[test]
    fn the_cap_drops_time_instead_of_spiralling() {
        let mut clock = LiveClock::with_max_steps_per_frame(50);
        let f = clock.advance(0.1, 0.001);
        assert_eq!(f.steps, 50);
        assert!((f.dropped_s - 0.05).abs() < 1e-9, "{f:?}");
        // The next frame starts fresh: no backlog.
        assert_eq!(clock.advance(0.01, 0.001).steps, 10);
    }

    #[test]
    fn long_gaps_are_clamped() {
        let mut clock = LiveClock::default();
        assert_eq!(clock.advance(5.0, 0.001).steps, 100);
        assert_eq!(clock.advance(f64::INFINITY, 0.001).steps, 0);
        assert_eq!(clock.advance(-1.0, 0.001).steps, 0);
    }

    #[test]
    fn pause_and_single_step() {
        let mut clock = LiveClock::default();
        clock.set_paused(true);
        assert_eq!(clock.advance(0.5, 0.001).steps, 0);
        clock.single_step();
        clock.single_step();
        assert!(clock.paused());
        assert_eq!(clock.advance(0.016, 0.001).steps, 2);
        assert_eq!(clock.advance(0.016, 0.001).steps, 0);
        clock.set_paused(false);
        assert_eq!(clock.advance(0.005, 0.001).steps, 5);
    }

    #[test]
    fn a_bad_dt_runs_nothing() {
        let mut clock = LiveClock::default();
        assert_eq!(clock.advance(0.016, 0.0).steps, 0);
        assert_eq!(clock.advance(0.016, f64::NAN).steps, 0);
    }

    /// Frames of 1/60 s at ×1 and dt = 1 ms, as the Simulator runs them:
    /// the clock's steps and the meter, for `seconds` of wall time.
    fn run_frames(clock: &mut LiveClock, meter: &mut SlowMeter, seconds: f64) {
        let frame_dt_s = 1.0 / 60.0;
        for _ in 0..(seconds * 60.0).round() as u32 {
            let f = clock.advance(frame_dt_s, 0.001);
            meter.frame(frame_dt_s, clock.speed(), f.dropped_s, !clock.paused());
        }
    }

    #[test]
    fn issue_19_a_late_frame_shows_slowed_then_it_clears() {
        let mut clock = LiveClock::default();
        let mut meter = SlowMeter::default();
        run_frames(&mut clock, &mut meter, 1.0);
        assert_eq!(meter.slowed(), None, "normal frames are not slowed");
        // One frame 0.5 s late: the clock runs 0.1 s of it, 0.4 s is lost.
        let f = clock.advance(0.5, 0.001);
        meter.frame(0.5, clock.speed(), f.dropped_s, true);
        let rate = meter.slowed().expect("the hitch shows the notice");
        // The window holds 1.5 s of wall time, 0.4 s of it not run: ×0.73.
        assert!((rate - 1.1 / 1.5).abs() < 1e-9, "rate {rate}");
        assert!(
            slowed_notice(rate).contains("×0.73 of real time"),
            "{}",
            slowed_notice(rate)
        );
        run_frames(&mut clock, &mut meter, 1.0);
        assert!(meter.slowed().is_some(), "still within the window");
        run_frames(&mut clock, &mut meter, 2.0);
        assert_eq!(meter.slowed(), None, "clears once the run keeps up");
    }

    #[test]
    fn issue_19_pausing_never_shows_slowed() {
        let mut clock = LiveClock::default();
        let mut meter = SlowMeter::default();
        run_frames(&mut clock, &mut meter, 0.5);
        clock.set_paused(true);
        // Paused frames, one of them long (a breakpoint, a hidden tab).
        run_frames(&mut clock, &mut meter, 1.0);
        let f = clock.advance(3.0, 0.001);
        meter.frame(3.0, clock.speed(), f.dropped_s, !clock.paused());
        assert_eq!(meter.slowed(), None);
        clock.set_paused(false);
        // The first frame after the pause does not count either.
        meter.frame(5.0, clock.speed(), 0.0, false);
        run_frames(&mut clock, &mut meter, 3.0);
        assert_eq!(meter.slowed(), None);
    }

    /// A loaded machine: one frame in 60 comes 2/60 s later than the
    /// clock's 0.1 s gap, so about 3 % of the simulated time is dropped
    /// (×0.97): that is keeping up; one frame in five 0.3 s long (about
    /// ×0.45) is not.
    #[test]
    fn issue_19_a_few_late_frames_are_not_slowed() {
        let mut clock = LiveClock::default();
        let mut meter = SlowMeter::default();
        let mut frame = |meter: &mut SlowMeter, dt: f64| {
            let f = clock.advance(dt, 0.001);
            meter.frame(dt, 1.0, f.dropped_s, true);
        };
        for i in 0..600 {
            // 1/60 s, and every 60th frame 0.1 s + 2/60 s (the clock runs
            // 0.1 s of it; the rest is dropped).
            frame(
                &mut meter,
                if i % 60 == 59 {
                    0.1 + 2.0 / 60.0
                } else {
                    1.0 / 60.0
                },
            );
        }
        let dropped = meter.dropped_s();
        assert!(
            dropped > SLOW_THRESHOLD_S,
            "the window did drop {dropped} s"
        );
        assert_eq!(meter.slowed(), None);
        for i in 0..60 {
            frame(&mut meter, if i % 5 == 4 { 0.3 } else { 1.0 / 60.0 });
        }
        assert!(
            meter.slowed().is_some_and(|r| r < 0.95),
            "{:?}",
            meter.slowed()
        );
    }

    #[test]
    fn a_page_that_keeps_dropping_stays_slowed_with_its_rate() {
        let mut clock = LiveClock::with_max_steps_per_frame(8);
        let mut meter = SlowMeter::default();
        // ×1, 60 Hz, dt = 1 ms, at most 8 steps a frame: about half real time.
        run_frames(&mut clock, &mut meter, 5.0);
        let rate = meter.slowed().expect("slowed");
        assert!((rate - 0.48).abs() < 0.01, "rate {rate}");
        meter.clear();
        assert_eq!(meter.slowed(), None);
    }
}
