//! The commander: the third stage of the stabilizer, which turns the user's
//! reference schedule into a [`Setpoint`] at each tick.
//!
//! A [`Reference`] holds initial values, up to [`MAX_STEPS`] step changes
//! (the paper's Figs. 8 and 9 use one 10° roll step) and an optional square
//! wave: the firmware's "square signal with 1 second period useful for
//! system dynamics identification" (§III.B), either on a closed-loop axis
//! reference or open loop on a motor pair. Fixed-size: no allocation.

use crate::flight::types::{FlightMode, Setpoint};
use crate::model::actuator::clamp_command;
use crate::model::state::N_MOTORS;

/// Most step changes a reference holds.
pub const MAX_STEPS: usize = 8;

/// Default square-wave period \[s\] (the firmware's 1 s).
pub const SQUARE_WAVE_PERIOD_S: f64 = 1.0;

/// A reference axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Roll φ \[rad\].
    Roll,
    /// Pitch θ \[rad\].
    Pitch,
    /// Yaw ψ \[rad\].
    Yaw,
    /// Altitude z \[m\].
    Altitude,
}

impl Axis {
    /// Every axis.
    pub const ALL: [Axis; 4] = [Axis::Roll, Axis::Pitch, Axis::Yaw, Axis::Altitude];

    /// `"roll"`, `"pitch"`, `"yaw"` or `"altitude"`.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Roll => "roll",
            Axis::Pitch => "pitch",
            Axis::Yaw => "yaw",
            Axis::Altitude => "altitude",
        }
    }

    /// Parses a name given by [`Axis::name`].
    pub fn from_name(name: &str) -> Option<Axis> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// From `t_s` on, `axis` takes `value` (rad, or m for altitude).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceStep {
    /// Time \[s\].
    pub t_s: f64,
    /// Axis.
    pub axis: Axis,
    /// New value \[rad\] or \[m\].
    pub value: f64,
}

/// What a square wave drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SquareTarget {
    /// A closed-loop reference: value ± amplitude around the held value.
    Axis(Axis),
    /// Open loop (manual mode): motor `plus` at base + amplitude and motor
    /// `minus` at base − amplitude in the first half period, swapped in the
    /// second; the others at base. Amplitude and base in %.
    MotorPair {
        /// Zero-based index of the motor that starts high.
        plus: usize,
        /// Zero-based index of the motor that starts low.
        minus: usize,
        /// Base command \[%\].
        base_pct: f64,
    },
}

/// A square wave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SquareWave {
    /// What it drives.
    pub target: SquareTarget,
    /// Half the peak-to-peak swing (rad, m or %).
    pub amplitude: f64,
    /// Period \[s\] (default [`SQUARE_WAVE_PERIOD_S`]).
    pub period_s: f64,
    /// Start time \[s\].
    pub start_s: f64,
}

impl SquareWave {
    /// +1 in the first half of each period after the start, −1 in the second, 0 before.
    pub fn sign(&self, t_s: f64) -> f64 {
        if t_s < self.start_s || self.period_s.is_nan() || self.period_s <= 0.0 {
            return 0.0;
        }
        let phase = (t_s - self.start_s) / self.period_s;
        if phase - libm::floor(phase) < 0.5 {
            1.0
        } else {
            -1.0
        }
    }
}

/// A reference schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Values at t = 0.
    pub initial: Setpoint,
    /// Step changes in time order (`None` entries unused).
    pub steps: [Option<ReferenceStep>; MAX_STEPS],
    /// Optional square wave.
    pub square_wave: Option<SquareWave>,
}

impl Reference {
    /// Holds `initial` for ever.
    pub fn hold(initial: Setpoint) -> Reference {
        Reference {
            initial,
            steps: [None; MAX_STEPS],
            square_wave: None,
        }
    }

    /// Adds a step; `false` if all [`MAX_STEPS`] slots are taken.
    pub fn add_step(&mut self, step: ReferenceStep) -> bool {
        match self.steps.iter_mut().find(|s| s.is_none()) {
            Some(slot) => {
                *slot = Some(step);
                true
            }
            None => false,
        }
    }

    /// The setpoint at `t_s` \[s\].
    pub fn setpoint(&self, t_s: f64) -> Setpoint {
        let mut sp = self.initial;
        for step in self.steps.iter().flatten() {
            if t_s >= step.t_s {
                set_axis(&mut sp, step.axis, step.value);
            }
        }
        if let Some(sq) = &self.square_wave {
            let s = sq.sign(t_s);
            match sq.target {
                SquareTarget::Axis(axis) => {
                    let v = axis_value(&sp, axis) + s * sq.amplitude;
                    set_axis(&mut sp, axis, v);
                }
                SquareTarget::MotorPair {
                    plus,
                    minus,
                    base_pct,
                } if s != 0.0 => {
                    let mut c = [clamp_command(base_pct); N_MOTORS];
                    if let Some(p) = c.get_mut(plus) {
                        *p = base_pct + s * sq.amplitude;
                    }
                    if let Some(m) = c.get_mut(minus) {
                        *m = base_pct - s * sq.amplitude;
                    }
                    sp.mode = FlightMode::Manual(c);
                }
                SquareTarget::MotorPair { .. } => {}
            }
        }
        sp
    }
}

/// The value of `axis` in `sp`.
pub fn axis_value(sp: &Setpoint, axis: Axis) -> f64 {
    match axis {
        Axis::Roll => sp.euler_rad.x,
        Axis::Pitch => sp.euler_rad.y,
        Axis::Yaw => sp.euler_rad.z,
        Axis::Altitude => sp.altitude_m,
    }
}

fn set_axis(sp: &mut Setpoint, axis: Axis, v: f64) {
    match axis {
        Axis::Roll => sp.euler_rad.x = v,
        Axis::Pitch => sp.euler_rad.y = v,
        Axis::Yaw => sp.euler_rad.z = v,
        Axis::Altitude => sp.altitude_m = v,
    }
}

/// The commander stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Commander {
    /// The schedule.
    pub reference: Reference,
}

impl Commander {
    /// The setpoint at `t_s` \[s\].
    pub fn setpoint(&self, t_s: f64) -> Setpoint {
        self.reference.setpoint(t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_square_wave() {
        let mut r = Reference::hold(Setpoint::default());
        assert!(r.add_step(ReferenceStep {
            t_s: 0.5,
            axis: Axis::Roll,
            value: 0.2
        }));
        assert_eq!(r.setpoint(0.49).euler_rad.x, 0.0);
        assert_eq!(r.setpoint(0.5).euler_rad.x, 0.2);
        r.square_wave = Some(SquareWave {
            target: SquareTarget::MotorPair {
                plus: 2,
                minus: 0,
                base_pct: 50.0,
            },
            amplitude: 5.0,
            period_s: 1.0,
            start_s: 1.0,
        });
        assert_eq!(r.setpoint(0.9).mode, FlightMode::Stabilize);
        assert_eq!(
            r.setpoint(1.2).mode,
            FlightMode::Manual([45.0, 50.0, 55.0, 50.0])
        );
        assert_eq!(
            r.setpoint(1.7).mode,
            FlightMode::Manual([55.0, 50.0, 45.0, 50.0])
        );
        assert_eq!(
            r.setpoint(2.2).mode,
            FlightMode::Manual([45.0, 50.0, 55.0, 50.0])
        );
    }
}
