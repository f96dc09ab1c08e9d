//! The simulator's live-loop clock: physics runs at a fixed dt, decoupled
//! from the frame rate, through an accumulator with a cap on the catch-up
//! steps per frame. Pure and tested natively; the browser loop in
//! `app::sim` asks it how many physics steps each animation frame runs.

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
}
