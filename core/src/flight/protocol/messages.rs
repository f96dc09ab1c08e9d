//! The messages, one enum per direction: [`Command`] (ground → vehicle)
//! and [`Report`] (vehicle → ground).
//!
//! **Message ids.** A message's id is its variant index in its enum, which
//! postcard writes first as a varint. Ids are append-only: a new message
//! gets the next index, and no message is ever removed or reordered.
//! Adding a message, or changing any existing message's fields (order,
//! type, meaning, unit), bumps [`super::PROTOCOL_VERSION`]. The handshake
//! messages ([`Command::Hello`] and [`Report::Version`], id 0 in each
//! direction) are frozen for ever, so two sides of different versions can
//! always tell each other their versions.
//!
//! Every command but [`Command::Heartbeat`] carries a sequence number `seq`
//! chosen by the ground; the vehicle answers it with a [`Report::Ack`] or
//! [`Report::Nack`] of the same `seq` (a [`Command::Hello`] with
//! [`Report::Version`], a [`Command::GetParams`] with [`Report::Params`]).
//! All floats are `f32`, SI units.

use serde::{Deserialize, Serialize};

pub use super::nack::NackReason;
use super::params::ParamValues;
use super::text::BoundedStr;

/// Capacity of the firmware version text in [`Report::Version`] \[bytes\].
pub const FIRMWARE_VERSION_CAPACITY: usize = 32;

/// Capacity of a [`Report::Text`] log line \[bytes\].
pub const TEXT_CAPACITY: usize = 160;

/// The firmware or build version text.
pub type FirmwareVersion = BoundedStr<FIRMWARE_VERSION_CAPACITY>;

/// A log line.
pub type LogText = BoundedStr<TEXT_CAPACITY>;

/// Ground → vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// Id 0: Handshake: the ground's protocol version. Answered by
    /// [`Report::Version`] (and a [`NackReason::VersionMismatch`] Nack if the
    /// versions differ). Frozen layout.
    Hello {
        /// Sequence number.
        seq: u16,
        /// The ground's [`super::PROTOCOL_VERSION`].
        protocol_version: u16,
    },
    /// Id 1: Connection check (the paper's, sent after every 5 telemetry frames
    /// and at least every 100 ms). Echoed by [`Report::Heartbeat`]; no Ack.
    Heartbeat {
        /// Heartbeat counter, echoed back (for the round-trip latency).
        seq: u16,
    },
    /// Id 2: Selects the control mode (in effect while armed).
    SetMode {
        /// Sequence number.
        seq: u16,
        /// The mode.
        mode: ControlMode,
    },
    /// Id 3: The paper's "Update" in manual mode: four motor commands \[%\],
    /// each 0–100, applied on receipt and held until the next one.
    ManualMotors {
        /// Sequence number.
        seq: u16,
        /// Motor commands \[%\], motors 1–4.
        pct: [u8; 4],
    },
    /// Id 4: The roll reference \[rad\]: held by the PID in single-axis mode, the
    /// centre of the square wave in square-wave mode.
    SetReference {
        /// Sequence number.
        seq: u16,
        /// Roll reference φ \[rad\], |φ| ≤ [`MAX_REFERENCE_RAD`].
        roll_rad: f32,
    },
    /// Id 5: Sets one parameter (see [`super::params::ParamId`]).
    SetParam {
        /// Sequence number.
        seq: u16,
        /// Parameter id ([`super::params::ParamId`] index).
        id: u8,
        /// New value, in the parameter's unit.
        value: f32,
    },
    /// Id 6: Sets every parameter at once: all are validated first, and none
    /// is applied unless all are valid.
    SetParams {
        /// Sequence number.
        seq: u16,
        /// The values.
        values: ParamValues,
    },
    /// Id 7: Asks for every parameter: answered by [`Report::Params`].
    GetParams {
        /// Sequence number.
        seq: u16,
    },
    /// Id 8: Reverts every parameter to the vehicle's defaults: answered by
    /// [`Report::Params`].
    RevertParams {
        /// Sequence number.
        seq: u16,
    },
    /// Id 9: Arms (needs manual mode with all four commands 0, a live link and
    /// fresh sensors, and no latched stop or failsafe).
    Arm {
        /// Sequence number.
        seq: u16,
    },
    /// Id 10: Disarms; also acknowledges a failsafe.
    Disarm {
        /// Sequence number.
        seq: u16,
    },
    /// Id 11: Emergency stop: motors 0 at once, latched through disarm.
    EmergencyStop {
        /// Sequence number.
        seq: u16,
    },
    /// Id 12: Clears a latched emergency stop (the vehicle stays disarmed).
    ResetEmergencyStop {
        /// Sequence number.
        seq: u16,
    },
}

/// Number of [`Command`] ids (0 to this − 1).
pub const N_COMMAND_IDS: u32 = 13;

/// Largest |roll reference| accepted \[rad\] (π/4).
pub const MAX_REFERENCE_RAD: f32 = core::f32::consts::FRAC_PI_4;

impl Command {
    /// The sequence number (a heartbeat's counter for [`Command::Heartbeat`]).
    pub fn seq(&self) -> u16 {
        match *self {
            Command::Hello { seq, .. }
            | Command::Heartbeat { seq }
            | Command::SetMode { seq, .. }
            | Command::ManualMotors { seq, .. }
            | Command::SetReference { seq, .. }
            | Command::SetParam { seq, .. }
            | Command::SetParams { seq, .. }
            | Command::GetParams { seq }
            | Command::RevertParams { seq }
            | Command::Arm { seq }
            | Command::Disarm { seq }
            | Command::EmergencyStop { seq }
            | Command::ResetEmergencyStop { seq } => seq,
        }
    }

    /// The same command with sequence number `seq`.
    pub fn with_seq(mut self, new_seq: u16) -> Command {
        match &mut self {
            Command::Hello { seq, .. }
            | Command::Heartbeat { seq }
            | Command::SetMode { seq, .. }
            | Command::ManualMotors { seq, .. }
            | Command::SetReference { seq, .. }
            | Command::SetParam { seq, .. }
            | Command::SetParams { seq, .. }
            | Command::GetParams { seq }
            | Command::RevertParams { seq }
            | Command::Arm { seq }
            | Command::Disarm { seq }
            | Command::EmergencyStop { seq }
            | Command::ResetEmergencyStop { seq } => *seq = new_seq,
        }
        self
    }

    /// The message id (variant index).
    pub fn id(&self) -> u32 {
        match self {
            Command::Hello { .. } => 0,
            Command::Heartbeat { .. } => 1,
            Command::SetMode { .. } => 2,
            Command::ManualMotors { .. } => 3,
            Command::SetReference { .. } => 4,
            Command::SetParam { .. } => 5,
            Command::SetParams { .. } => 6,
            Command::GetParams { .. } => 7,
            Command::RevertParams { .. } => 8,
            Command::Arm { .. } => 9,
            Command::Disarm { .. } => 10,
            Command::EmergencyStop { .. } => 11,
            Command::ResetEmergencyStop { .. } => 12,
        }
    }

    /// Whether the vehicle answers it (all but [`Command::Heartbeat`],
    /// whose echo is not an answer and is never retried).
    pub fn expects_answer(&self) -> bool {
        !matches!(self, Command::Heartbeat { .. })
    }
}

/// Vehicle → ground.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Report {
    /// Id 0: Handshake answer. Frozen layout.
    Version {
        /// The `seq` of the [`Command::Hello`] answered.
        seq: u16,
        /// The vehicle's [`super::PROTOCOL_VERSION`].
        protocol_version: u16,
        /// Firmware or build version text.
        firmware: FirmwareVersion,
        /// Board or virtual.
        kind: VehicleKind,
        /// [`super::params::PARAM_SCHEMA_VERSION`].
        param_schema: u16,
        /// [`super::params::N_PARAMS`].
        n_params: u8,
    },
    /// Id 1: Echo of a [`Command::Heartbeat`].
    Heartbeat {
        /// The heartbeat's counter.
        seq: u16,
    },
    /// Id 2: Telemetry, at the telemetry rate.
    Telemetry(Telemetry),
    /// Id 3: The command `seq` was applied.
    Ack {
        /// Sequence number of the command.
        seq: u16,
    },
    /// Id 4: The command `seq` was refused and not applied.
    Nack {
        /// Sequence number of the command.
        seq: u16,
        /// Why.
        reason: NackReason,
    },
    /// Id 5: Every parameter (answer to [`Command::GetParams`],
    /// [`Command::RevertParams`]).
    Params {
        /// Sequence number of the command answered.
        seq: u16,
        /// The values in effect.
        values: ParamValues,
    },
    /// Id 6: A log line.
    Text {
        /// Severity.
        level: TextLevel,
        /// The line (UTF-8, show it as text, never as markup).
        text: LogText,
    },
}

/// Number of [`Report`] ids (0 to this − 1).
pub const N_REPORT_IDS: u32 = 7;

impl Report {
    /// The message id (variant index).
    pub fn id(&self) -> u32 {
        match self {
            Report::Version { .. } => 0,
            Report::Heartbeat { .. } => 1,
            Report::Telemetry(_) => 2,
            Report::Ack { .. } => 3,
            Report::Nack { .. } => 4,
            Report::Params { .. } => 5,
            Report::Text { .. } => 6,
        }
    }
}

/// What the vehicle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VehicleKind {
    /// Id 0: The real board (STM32F3Discovery firmware).
    Board,
    /// Id 1: A virtual quadcopter (browser or native SITL).
    Virtual,
}

/// The control mode a [`Command::SetMode`] selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControlMode {
    /// Id 0: Four motor commands 0–100 from [`Command::ManualMotors`].
    Manual,
    /// Id 1: Roll reference held by the PID ("single axis control").
    SingleAxis,
    /// Id 2: Square wave on the roll reference: ± the square amplitude around
    /// the reference, with the square period (default 1 s), from the moment
    /// the mode is selected.
    SquareWave,
}

/// What the vehicle is doing, in telemetry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VehicleMode {
    /// Id 0: Motors off.
    Disarmed,
    /// Id 1: Armed, manual.
    Manual,
    /// Id 2: Armed, single-axis control.
    SingleAxis,
    /// Id 3: Armed, square wave.
    SquareWave,
    /// Id 4: Emergency stop latched (motors off).
    EmergencyStop,
    /// Id 5: Failsafe latched (motors off) until a disarm: see
    /// [`Telemetry::failsafe`].
    Failsafe,
}

/// Why the failsafe tripped, in telemetry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FailsafeCode {
    /// Id 0: No failsafe.
    None,
    /// Id 1: No heartbeat within the link timeout.
    LinkLost,
    /// Id 2: No fresh sensor data within the sensor timeout.
    SensorTimeout,
}

/// The vehicle's view of the link, in telemetry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VehicleLink {
    /// Id 0: No heartbeat yet since boot.
    Waiting,
    /// Id 1: A heartbeat within the link timeout.
    Alive,
    /// Id 2: The last heartbeat is older than the link timeout.
    Lost,
}

/// Log severity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TextLevel {
    /// Id 0: Information.
    Info,
    /// Id 1: Something went wrong but the vehicle carries on.
    Warning,
    /// Id 2: A failure (failsafe, emergency stop).
    Error,
}

/// Reference value of [`NackReason::NotFinite::param`] for the roll reference.
pub const REFERENCE_PARAM: u8 = 255;

/// Error counters of the vehicle's decoder and command handling, since boot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ErrorCounters {
    /// Frames with a bad CRC.
    pub crc: u32,
    /// Frames that are not valid COBS, or too short to hold a CRC.
    pub framing: u32,
    /// Frames longer than [`super::MAX_FRAME_LEN`].
    pub oversized: u32,
    /// Frames with a good CRC but an unknown message id, a malformed
    /// message or trailing bytes.
    pub malformed: u32,
    /// Commands refused with a Nack.
    pub nacks: u32,
    /// Reports dropped because the outbox was full.
    pub dropped_reports: u32,
}

/// One telemetry sample ("data set").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// Telemetry counter, +1 per frame sent (gaps on the ground are losses).
    pub seq: u32,
    /// Vehicle time \[ms\] since boot.
    pub time_ms: u32,
    /// Filtered ZYX Euler angles (φ, θ, ψ) \[rad\].
    pub euler_rad: [f32; 3],
    /// Body rates (p, q, r) from the estimator [rad/s].
    pub body_rates_rad_s: [f32; 3],
    /// Raw gyro (p, q, r) [rad/s], body frame.
    pub gyro_rad_s: [f32; 3],
    /// Raw accelerometer specific force [m/s²], body frame.
    pub accel_m_s2: [f32; 3],
    /// Estimated height \[m\].
    pub height_m: f32,
    /// Roll reference in effect \[rad\] (the square wave included).
    pub reference_roll_rad: f32,
    /// The four motor commands in effect \[%\].
    pub motors_pct: [f32; 4],
    /// What the vehicle is doing.
    pub mode: VehicleMode,
    /// The selected control mode (in effect when armed).
    pub control_mode: ControlMode,
    /// Whether the motors may run.
    pub armed: bool,
    /// The latched failsafe, if any.
    pub failsafe: FailsafeCode,
    /// The vehicle's view of the link.
    pub link: VehicleLink,
    /// Error counters.
    pub errors: ErrorCounters,
}
