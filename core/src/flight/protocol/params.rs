//! The vehicle's tunable parameters: ids, units, ranges and the one place
//! where a value is validated ([`ParamSpec::check`], used by
//! [`ParamValues::set`] and [`ParamValues::validate`]).
//!
//! The schema is the table [`PARAM_SPECS`]; its version is
//! [`PARAM_SCHEMA_VERSION`], sent in the handshake with [`N_PARAMS`]. Ids
//! are append-only, like message ids.

use serde::{Deserialize, Serialize};

use super::nack::NackReason;

/// Version of the parameter table [`PARAM_SPECS`] (bumped when an id's
/// meaning, unit or range changes, or one is added).
pub const PARAM_SCHEMA_VERSION: u16 = 1;

/// Number of parameters.
pub const N_PARAMS: usize = 15;

/// A parameter's id: its index in [`PARAM_SPECS`] and its position in
/// [`ParamValues`] on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamId {
    /// Complementary-filter blend factor α \[1\] per 10 ms sample.
    FilterAlpha = 0,
    /// Roll angle PID Kp [N m/rad].
    RollKp = 1,
    /// Roll angle PID Ki [N m/(rad s)].
    RollKi = 2,
    /// Roll angle PID Kd [N m s/rad].
    RollKd = 3,
    /// Pitch angle PID Kp [N m/rad].
    PitchKp = 4,
    /// Pitch angle PID Ki [N m/(rad s)].
    PitchKi = 5,
    /// Pitch angle PID Kd [N m s/rad].
    PitchKd = 6,
    /// Yaw angle PID Kp [N m/rad].
    YawKp = 7,
    /// Yaw angle PID Ki [N m/(rad s)].
    YawKi = 8,
    /// Yaw angle PID Kd [N m s/rad].
    YawKd = 9,
    /// Square-wave amplitude (half the peak-to-peak swing) \[rad\].
    SquareAmplitude = 10,
    /// Square-wave period \[s\].
    SquarePeriod = 11,
    /// Link (heartbeat) timeout \[s\].
    LinkTimeout = 12,
    /// Telemetry rate \[Hz\] (at most one frame per control period).
    TelemetryRate = 13,
    /// Base motor command of the closed-loop modes on the rig \[%\]: the
    /// collective thrust is this command on every motor.
    BaseThrottle = 14,
}

impl ParamId {
    /// Every id, in order.
    pub const ALL: [ParamId; N_PARAMS] = [
        ParamId::FilterAlpha,
        ParamId::RollKp,
        ParamId::RollKi,
        ParamId::RollKd,
        ParamId::PitchKp,
        ParamId::PitchKi,
        ParamId::PitchKd,
        ParamId::YawKp,
        ParamId::YawKi,
        ParamId::YawKd,
        ParamId::SquareAmplitude,
        ParamId::SquarePeriod,
        ParamId::LinkTimeout,
        ParamId::TelemetryRate,
        ParamId::BaseThrottle,
    ];

    /// The id with wire index `index`, if any.
    pub fn from_index(index: u8) -> Option<ParamId> {
        Self::ALL.get(usize::from(index)).copied()
    }

    /// The wire index.
    pub fn index(self) -> u8 {
        self as u8
    }

    /// The table entry.
    pub fn spec(self) -> &'static ParamSpec {
        &PARAM_SPECS[self as usize]
    }
}

/// One row of the parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// The id.
    pub id: ParamId,
    /// snake_case name, as in [`ParamValues`].
    pub name: &'static str,
    /// Unit, SI.
    pub unit: &'static str,
    /// Smallest accepted value (inclusive).
    pub min: f32,
    /// Largest accepted value (inclusive).
    pub max: f32,
}

impl ParamSpec {
    /// The one validation of a parameter value: finite and in `[min, max]`.
    pub fn check(&self, value: f32) -> Result<f32, NackReason> {
        let id = self.id.index();
        if !value.is_finite() {
            Err(NackReason::NotFinite { param: id })
        } else if !(self.min..=self.max).contains(&value) {
            Err(NackReason::ParamOutOfRange { param: id })
        } else {
            Ok(value)
        }
    }
}

const fn spec(
    id: ParamId,
    name: &'static str,
    unit: &'static str,
    min: f32,
    max: f32,
) -> ParamSpec {
    ParamSpec {
        id,
        name,
        unit,
        min,
        max,
    }
}

/// Largest PID gain accepted (in the gain's unit).
pub const MAX_GAIN: f32 = 100.0;

/// The parameter table, indexed by [`ParamId`].
pub const PARAM_SPECS: [ParamSpec; N_PARAMS] = [
    spec(ParamId::FilterAlpha, "filter_alpha", "1", 0.0, 0.9999),
    spec(ParamId::RollKp, "roll_kp", "N m/rad", 0.0, MAX_GAIN),
    spec(ParamId::RollKi, "roll_ki", "N m/(rad s)", 0.0, MAX_GAIN),
    spec(ParamId::RollKd, "roll_kd", "N m s/rad", 0.0, MAX_GAIN),
    spec(ParamId::PitchKp, "pitch_kp", "N m/rad", 0.0, MAX_GAIN),
    spec(ParamId::PitchKi, "pitch_ki", "N m/(rad s)", 0.0, MAX_GAIN),
    spec(ParamId::PitchKd, "pitch_kd", "N m s/rad", 0.0, MAX_GAIN),
    spec(ParamId::YawKp, "yaw_kp", "N m/rad", 0.0, MAX_GAIN),
    spec(ParamId::YawKi, "yaw_ki", "N m/(rad s)", 0.0, MAX_GAIN),
    spec(ParamId::YawKd, "yaw_kd", "N m s/rad", 0.0, MAX_GAIN),
    spec(
        ParamId::SquareAmplitude,
        "square_amplitude",
        "rad",
        0.0,
        0.5,
    ),
    spec(ParamId::SquarePeriod, "square_period", "s", 0.05, 60.0),
    spec(ParamId::LinkTimeout, "link_timeout", "s", 0.05, 5.0),
    spec(ParamId::TelemetryRate, "telemetry_rate", "Hz", 1.0, 1000.0),
    spec(ParamId::BaseThrottle, "base_throttle", "%", 0.0, 100.0),
];

/// Every parameter's value, in [`ParamId`] order (the wire layout: 15
/// `f32`s). Fields are public for reading; [`ParamValues::set`] and
/// [`ParamValues::validate`] are the checks a vehicle applies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamValues {
    /// Complementary-filter α \[1\] (default 0.98: τ = 0.49 s at 10 ms).
    pub filter_alpha: f32,
    /// Roll Kp [N m/rad].
    pub roll_kp: f32,
    /// Roll Ki [N m/(rad s)].
    pub roll_ki: f32,
    /// Roll Kd [N m s/rad].
    pub roll_kd: f32,
    /// Pitch Kp [N m/rad].
    pub pitch_kp: f32,
    /// Pitch Ki [N m/(rad s)].
    pub pitch_ki: f32,
    /// Pitch Kd [N m s/rad].
    pub pitch_kd: f32,
    /// Yaw Kp [N m/rad].
    pub yaw_kp: f32,
    /// Yaw Ki [N m/(rad s)].
    pub yaw_ki: f32,
    /// Yaw Kd [N m s/rad].
    pub yaw_kd: f32,
    /// Square-wave amplitude \[rad\] (default 0.0873 = 5°).
    pub square_amplitude_rad: f32,
    /// Square-wave period \[s\] (default 1 s, the paper's).
    pub square_period_s: f32,
    /// Link timeout \[s\] (default 0.5 s, the paper's Task 1 period).
    pub link_timeout_s: f32,
    /// Telemetry rate \[Hz\] (default 50 Hz).
    pub telemetry_rate_hz: f32,
    /// Base throttle of the closed-loop modes \[%\] (default 50 %).
    pub base_throttle_pct: f32,
}

impl Default for ParamValues {
    /// α 0.98, gains 0 (a vehicle fills in its tuned gains), square wave 5°
    /// every 1 s, link timeout 0.5 s, telemetry 50 Hz, base throttle 50 %.
    fn default() -> Self {
        ParamValues {
            filter_alpha: 0.98,
            roll_kp: 0.0,
            roll_ki: 0.0,
            roll_kd: 0.0,
            pitch_kp: 0.0,
            pitch_ki: 0.0,
            pitch_kd: 0.0,
            yaw_kp: 0.0,
            yaw_ki: 0.0,
            yaw_kd: 0.0,
            square_amplitude_rad: 0.087_266_46,
            square_period_s: 1.0,
            link_timeout_s: 0.5,
            telemetry_rate_hz: 50.0,
            base_throttle_pct: 50.0,
        }
    }
}

impl ParamValues {
    fn slot(&mut self, id: ParamId) -> &mut f32 {
        match id {
            ParamId::FilterAlpha => &mut self.filter_alpha,
            ParamId::RollKp => &mut self.roll_kp,
            ParamId::RollKi => &mut self.roll_ki,
            ParamId::RollKd => &mut self.roll_kd,
            ParamId::PitchKp => &mut self.pitch_kp,
            ParamId::PitchKi => &mut self.pitch_ki,
            ParamId::PitchKd => &mut self.pitch_kd,
            ParamId::YawKp => &mut self.yaw_kp,
            ParamId::YawKi => &mut self.yaw_ki,
            ParamId::YawKd => &mut self.yaw_kd,
            ParamId::SquareAmplitude => &mut self.square_amplitude_rad,
            ParamId::SquarePeriod => &mut self.square_period_s,
            ParamId::LinkTimeout => &mut self.link_timeout_s,
            ParamId::TelemetryRate => &mut self.telemetry_rate_hz,
            ParamId::BaseThrottle => &mut self.base_throttle_pct,
        }
    }

    /// The value of `id`.
    pub fn get(&self, id: ParamId) -> f32 {
        let mut copy = *self;
        *copy.slot(id)
    }

    /// Sets `id` to `value` if [`ParamSpec::check`] accepts it; otherwise
    /// leaves everything unchanged and says why.
    pub fn set(&mut self, id: ParamId, value: f32) -> Result<(), NackReason> {
        let value = id.spec().check(value)?;
        *self.slot(id) = value;
        Ok(())
    }

    /// Checks every value; the first refusal in id order.
    pub fn validate(&self) -> Result<(), NackReason> {
        for id in ParamId::ALL {
            id.spec().check(self.get(id))?;
        }
        Ok(())
    }

    /// Values as an array in id order.
    pub fn to_array(&self) -> [f32; N_PARAMS] {
        ParamId::ALL.map(|id| self.get(id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_id_order_and_the_defaults_are_valid() {
        for (i, s) in PARAM_SPECS.iter().enumerate() {
            assert_eq!(usize::from(s.id.index()), i, "{}", s.name);
            assert_eq!(ParamId::from_index(s.id.index()), Some(s.id));
            assert!(s.min <= s.max);
        }
        assert_eq!(ParamId::from_index(N_PARAMS as u8), None);
        assert_eq!(ParamValues::default().validate(), Ok(()));
    }

    #[test]
    fn a_refused_value_is_never_stored() {
        let mut p = ParamValues::default();
        assert_eq!(
            p.set(ParamId::LinkTimeout, -1.0),
            Err(NackReason::ParamOutOfRange { param: 12 })
        );
        assert_eq!(
            p.set(ParamId::RollKp, f32::NAN),
            Err(NackReason::NotFinite { param: 1 })
        );
        assert_eq!(p, ParamValues::default());
        assert_eq!(p.set(ParamId::RollKp, 0.25), Ok(()));
        assert_eq!(p.get(ParamId::RollKp), 0.25);
    }
}
