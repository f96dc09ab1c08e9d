//! The MAVLink parameter names: the vehicle's parameters (α, the PID gains
//! and the rest of core's `ParamId` table) under stable MAVLink-style names
//! (upper case, at most 16 characters), and the bridge's own ground-station
//! timeout. Also the words for each of the vehicle's refusals.

use quadlab_core::flight::protocol::params::PARAM_SPECS;
use quadlab_core::flight::protocol::{NackReason, ParamId};

/// A parameter the bridge lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MavParam {
    /// One of the vehicle's, validated and stored by the vehicle.
    Vehicle(ParamId),
    /// The bridge's ground-station heartbeat timeout \[s\].
    GcsTimeout,
}

/// The MAVLink name of each of the vehicle's parameters, in `ParamId` order
/// (the MAVLink `param_index` is the position here). These names are
/// stable: scripts use them.
pub const VEHICLE_PARAM_NAMES: [(&str, ParamId); 15] = [
    ("FILT_ALPHA", ParamId::FilterAlpha),
    ("ROLL_KP", ParamId::RollKp),
    ("ROLL_KI", ParamId::RollKi),
    ("ROLL_KD", ParamId::RollKd),
    ("PITCH_KP", ParamId::PitchKp),
    ("PITCH_KI", ParamId::PitchKi),
    ("PITCH_KD", ParamId::PitchKd),
    ("YAW_KP", ParamId::YawKp),
    ("YAW_KI", ParamId::YawKi),
    ("YAW_KD", ParamId::YawKd),
    ("SQW_AMPL", ParamId::SquareAmplitude),
    ("SQW_PERIOD", ParamId::SquarePeriod),
    ("LINK_TIMEOUT", ParamId::LinkTimeout),
    ("TELEM_RATE", ParamId::TelemetryRate),
    ("BASE_THROTTLE", ParamId::BaseThrottle),
];

/// The bridge's own parameter: the ground-station heartbeat timeout \[s\].
pub const GCS_TIMEOUT_NAME: &str = "GCS_TIMEOUT";

/// Index of [`GCS_TIMEOUT_NAME`] (after the vehicle's).
pub const GCS_TIMEOUT_INDEX: u16 = VEHICLE_PARAM_NAMES.len() as u16;

/// Parameters listed in all (MAVLink `param_count`).
pub const N_MAV_PARAMS: u16 = GCS_TIMEOUT_INDEX + 1;

/// Range of the ground-station timeout \[s\] (inclusive).
pub const GCS_TIMEOUT_RANGE_S: (f32, f32) = (1.0, 60.0);

/// Default ground-station timeout \[s\] (3 s: three missed 1 Hz heartbeats).
pub const DEFAULT_GCS_TIMEOUT_S: f64 = 3.0;

/// The parameter at MAVLink index `index`.
pub fn by_index(index: u16) -> Option<MavParam> {
    if index == GCS_TIMEOUT_INDEX {
        return Some(MavParam::GcsTimeout);
    }
    VEHICLE_PARAM_NAMES
        .get(usize::from(index))
        .map(|(_, id)| MavParam::Vehicle(*id))
}

/// The parameter called `name` (exact, upper case) and its index.
pub fn by_name(name: &str) -> Option<(u16, MavParam)> {
    if name == GCS_TIMEOUT_NAME {
        return Some((GCS_TIMEOUT_INDEX, MavParam::GcsTimeout));
    }
    VEHICLE_PARAM_NAMES
        .iter()
        .position(|(n, _)| *n == name)
        .map(|i| (i as u16, MavParam::Vehicle(VEHICLE_PARAM_NAMES[i].1)))
}

/// The MAVLink name of `param`.
pub fn name(param: MavParam) -> &'static str {
    match param {
        MavParam::GcsTimeout => GCS_TIMEOUT_NAME,
        MavParam::Vehicle(id) => VEHICLE_PARAM_NAMES
            .get(usize::from(id.index()))
            .map_or("", |(n, _)| *n),
    }
}

/// The wire id of a refusal (its variant index, as in `docs/protocol.md`)
/// and a few words for a person (a parameter's range where there is one),
/// short enough for a STATUSTEXT after the parameter's name.
pub fn explain(reason: NackReason) -> (i32, String) {
    match reason {
        NackReason::VersionMismatch { vehicle_version } => (
            0,
            format!("the vehicle speaks lab protocol version {vehicle_version}"),
        ),
        NackReason::HandshakeRequired => (1, "no handshake with the vehicle yet".into()),
        NackReason::MotorOutOfRange { motor_idx } => (
            2,
            format!("motor {} command above 100 %", usize::from(motor_idx) + 1),
        ),
        NackReason::ReferenceOutOfRange => (3, "roll reference beyond +-45 deg".into()),
        NackReason::NotFinite { param } => (
            4,
            if param == quadlab_core::flight::protocol::messages::REFERENCE_PARAM {
                "roll reference is not a finite number".into()
            } else {
                "not a finite number".into()
            },
        ),
        NackReason::ParamOutOfRange { param } => (
            5,
            match PARAM_SPECS.get(usize::from(param)) {
                Some(s) => format!("not in [{}, {}] {}", s.min, s.max, s.unit),
                None => "out of range".into(),
            },
        ),
        NackReason::UnknownParam { param } => (6, format!("no parameter with id {param}")),
        NackReason::WrongMode => (7, "not possible in the current mode".into()),
        NackReason::MotorsNotZero => (
            8,
            "arming needs manual mode with all four commands at 0".into(),
        ),
        NackReason::NoLink => (9, "arming needs a live lab link (heartbeats)".into()),
        NackReason::SensorTimeout => (10, "arming needs fresh sensor data".into()),
        NackReason::FailsafeLatched => (11, "a failsafe is latched: disarm first".into()),
        NackReason::EmergencyStopLatched => {
            (12, "the emergency stop is latched: reset it first".into())
        }
        NackReason::NotLatched => (13, "no emergency stop is latched".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_vehicle_parameter_has_one_stable_name() {
        for (i, (n, id)) in VEHICLE_PARAM_NAMES.iter().enumerate() {
            assert_eq!(usize::from(id.index()), i, "{n}");
            assert!(n.len() <= 16 && n.chars().all(|c| c.is_ascii_uppercase() || c == '_'));
            assert_eq!(by_name(n), Some((i as u16, MavParam::Vehicle(*id))));
            assert_eq!(by_index(i as u16), Some(MavParam::Vehicle(*id)));
            assert_eq!(name(MavParam::Vehicle(*id)), *n);
        }
        assert_eq!(
            VEHICLE_PARAM_NAMES.len(),
            quadlab_core::flight::protocol::N_PARAMS
        );
        assert_eq!(by_name(GCS_TIMEOUT_NAME), Some((15, MavParam::GcsTimeout)));
        assert_eq!(by_index(N_MAV_PARAMS), None);
        assert_eq!(by_name("roll_kp"), None);
    }

    #[test]
    fn a_range_refusal_names_the_parameter_and_its_range() {
        assert_eq!(
            explain(NackReason::ParamOutOfRange { param: 1 }),
            (5, "not in [0, 100] N m/rad".to_string())
        );
        assert_eq!(
            explain(NackReason::NotFinite { param: 0 }).1,
            "not a finite number"
        );
    }
}
