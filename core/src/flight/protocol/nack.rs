//! Why the vehicle refused a command: the reason a `Nack` report carries,
//! and the one a parameter check returns (its own module, so that the
//! messages and the parameter table both depend on it and not on each
//! other).

use serde::{Deserialize, Serialize};

/// Why a command was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NackReason {
    /// Id 0: Hello from another protocol version.
    VersionMismatch {
        /// The vehicle's version.
        vehicle_version: u16,
    },
    /// Id 1: Commands need a successful handshake first.
    HandshakeRequired,
    /// Id 2: A motor command above 100 %.
    MotorOutOfRange {
        /// Zero-based index of the first offending motor.
        motor_idx: u8,
    },
    /// Id 3: |roll reference| above [`super::messages::MAX_REFERENCE_RAD`].
    ReferenceOutOfRange,
    /// Id 4: A NaN or infinite value (`param`: the parameter id; 255 for the
    /// reference).
    NotFinite {
        /// Parameter id, or 255 for the reference.
        param: u8,
    },
    /// Id 5: A parameter outside its range.
    ParamOutOfRange {
        /// Parameter id.
        param: u8,
    },
    /// Id 6: No parameter has this id.
    UnknownParam {
        /// The id given.
        param: u8,
    },
    /// Id 7: Not possible in the current mode (e.g. manual motors outside
    /// manual mode).
    WrongMode,
    /// Id 8: Arming needs manual mode with all four commands at 0.
    MotorsNotZero,
    /// Id 9: Arming needs a live link (a heartbeat within the timeout).
    NoLink,
    /// Id 10: Arming needs fresh sensor data.
    SensorTimeout,
    /// Id 11: A failsafe is latched: disarm first.
    FailsafeLatched,
    /// Id 12: The emergency stop is latched: reset it first.
    EmergencyStopLatched,
    /// Id 13: Nothing to reset: no emergency stop is latched.
    NotLatched,
}
