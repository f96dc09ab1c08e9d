//! Test vectors: one example of every message, and the reader that checks
//! the vectors printed in `docs/protocol.md` against the code, so that the
//! specification cannot drift. The host test (`core/tests/it`) and the wasm
//! test (`web/tests/protocol_web.rs`) both call [`check_document`] on
//! `include_str!("…/docs/protocol.md")`.
//!
//! A vector in the document is a fenced block with the info string `vector`:
//!
//! ````text
//! ```vector
//! name: command.arm
//! value: Command::Arm { seq: 11 }
//! payload: 09 0b
//! frame: 07 09 0b 3e 70 c9 07 00
//! ```
//! ````
//!
//! `value` is the message's Rust `Debug` text, `payload` its postcard bytes
//! and `frame` the whole frame on the wire (delimiter included), in hex.
//! [`check_document`] requires, for every block: the example called `name`
//! exists, its `Debug` text is `value`, encoding it gives `payload` and
//! `frame`, and decoding `frame` gives it back; and every example has
//! exactly one block.

use core::fmt::{self, Write};

use super::frame::{MAX_WIRE_LEN, decode_frame, encode_frame, encode_payload};
use super::messages::{
    Command, ControlMode, ErrorCounters, FailsafeCode, FirmwareVersion, LogText, NackReason,
    Report, Telemetry, TextLevel, VehicleKind, VehicleLink, VehicleMode,
};
use super::params::{N_PARAMS, PARAM_SCHEMA_VERSION, ParamValues};
use super::{MAX_MESSAGE_LEN, PROTOCOL_VERSION};

/// An example message of either direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Example {
    /// Ground → vehicle.
    Command(Command),
    /// Vehicle → ground.
    Report(Report),
}

impl Example {
    fn encode_payload(&self, out: &mut [u8]) -> Option<usize> {
        match self {
            Example::Command(c) => encode_payload(c, out).ok(),
            Example::Report(r) => encode_payload(r, out).ok(),
        }
    }

    fn encode_frame(&self, out: &mut [u8]) -> Option<usize> {
        match self {
            Example::Command(c) => encode_frame(c, out).ok(),
            Example::Report(r) => encode_frame(r, out).ok(),
        }
    }

    /// Decodes `frame` (delimiter excluded) in the example's direction.
    fn decode_same_direction(&self, frame: &mut [u8]) -> Option<Example> {
        match self {
            Example::Command(_) => decode_frame::<Command>(frame).ok().map(Example::Command),
            Example::Report(_) => decode_frame::<Report>(frame).ok().map(Example::Report),
        }
    }

    fn write_value(&self, out: &mut impl Write) -> fmt::Result {
        match self {
            Example::Command(c) => write!(out, "Command::{c:?}"),
            Example::Report(r) => write!(out, "Report::{r:?}"),
        }
    }
}

/// Number of examples.
pub const N_EXAMPLES: usize = 28;

fn telemetry() -> Telemetry {
    Telemetry {
        seq: 1234,
        time_ms: 61_000,
        euler_rad: [0.125, -0.0625, 1.5],
        body_rates_rad_s: [0.5, -0.25, 0.0],
        gyro_rad_s: [0.5, -0.25, 0.0],
        accel_m_s2: [0.0, 1.25, 9.75],
        height_m: 0.75,
        reference_roll_rad: 0.175,
        motors_pct: [50.0, 45.5, 50.0, 54.5],
        mode: VehicleMode::SquareWave,
        control_mode: ControlMode::SquareWave,
        armed: true,
        failsafe: FailsafeCode::None,
        link: VehicleLink::Alive,
        errors: ErrorCounters {
            crc: 2,
            framing: 1,
            oversized: 0,
            malformed: 3,
            nacks: 130,
            dropped_reports: 0,
        },
    }
}

fn params() -> ParamValues {
    ParamValues {
        roll_kp: 0.25,
        roll_ki: 0.125,
        roll_kd: 0.03125,
        ..ParamValues::default()
    }
}

/// Every example, named `command.…` or `report.…`; every message id of both
/// directions has at least one.
pub fn examples() -> [(&'static str, Example); N_EXAMPLES] {
    use Example::{Command as C, Report as R};
    [
        (
            "command.hello",
            C(Command::Hello {
                seq: 1,
                protocol_version: PROTOCOL_VERSION,
            }),
        ),
        ("command.heartbeat", C(Command::Heartbeat { seq: 300 })),
        (
            "command.set_mode.manual",
            C(Command::SetMode {
                seq: 2,
                mode: ControlMode::Manual,
            }),
        ),
        (
            "command.set_mode.single_axis",
            C(Command::SetMode {
                seq: 3,
                mode: ControlMode::SingleAxis,
            }),
        ),
        (
            "command.set_mode.square_wave",
            C(Command::SetMode {
                seq: 4,
                mode: ControlMode::SquareWave,
            }),
        ),
        (
            "command.manual_motors",
            C(Command::ManualMotors {
                seq: 5,
                pct: [0, 25, 50, 100],
            }),
        ),
        (
            "command.set_reference",
            C(Command::SetReference {
                seq: 6,
                roll_rad: -0.175,
            }),
        ),
        (
            "command.set_param",
            C(Command::SetParam {
                seq: 7,
                id: 1,
                value: 0.25,
            }),
        ),
        (
            "command.set_params",
            C(Command::SetParams {
                seq: 8,
                values: params(),
            }),
        ),
        ("command.get_params", C(Command::GetParams { seq: 9 })),
        (
            "command.revert_params",
            C(Command::RevertParams { seq: 10 }),
        ),
        ("command.arm", C(Command::Arm { seq: 11 })),
        ("command.disarm", C(Command::Disarm { seq: 12 })),
        (
            "command.emergency_stop",
            C(Command::EmergencyStop { seq: 65535 }),
        ),
        (
            "command.reset_emergency_stop",
            C(Command::ResetEmergencyStop { seq: 128 }),
        ),
        (
            "report.version",
            R(Report::Version {
                seq: 1,
                protocol_version: PROTOCOL_VERSION,
                firmware: FirmwareVersion::truncated("quadlab 0.1.0"),
                kind: VehicleKind::Virtual,
                param_schema: PARAM_SCHEMA_VERSION,
                n_params: N_PARAMS as u8,
            }),
        ),
        ("report.heartbeat", R(Report::Heartbeat { seq: 300 })),
        ("report.telemetry", R(Report::Telemetry(telemetry()))),
        (
            "report.telemetry.failsafe",
            R(Report::Telemetry(Telemetry {
                seq: 0,
                time_ms: 0,
                euler_rad: [0.0; 3],
                body_rates_rad_s: [0.0; 3],
                gyro_rad_s: [0.0; 3],
                accel_m_s2: [0.0, 0.0, 9.75],
                height_m: 0.0,
                reference_roll_rad: 0.0,
                motors_pct: [0.0; 4],
                mode: VehicleMode::Failsafe,
                control_mode: ControlMode::Manual,
                armed: false,
                failsafe: FailsafeCode::LinkLost,
                link: VehicleLink::Lost,
                errors: ErrorCounters::default(),
            })),
        ),
        ("report.ack", R(Report::Ack { seq: 11 })),
        (
            "report.nack.motor_out_of_range",
            R(Report::Nack {
                seq: 5,
                reason: NackReason::MotorOutOfRange { motor_idx: 3 },
            }),
        ),
        (
            "report.nack.not_finite",
            R(Report::Nack {
                seq: 7,
                reason: NackReason::NotFinite { param: 1 },
            }),
        ),
        (
            "report.nack.motors_not_zero",
            R(Report::Nack {
                seq: 11,
                reason: NackReason::MotorsNotZero,
            }),
        ),
        (
            "report.nack.version_mismatch",
            R(Report::Nack {
                seq: 1,
                reason: NackReason::VersionMismatch {
                    vehicle_version: PROTOCOL_VERSION,
                },
            }),
        ),
        (
            "report.nack.emergency_stop_latched",
            R(Report::Nack {
                seq: 11,
                reason: NackReason::EmergencyStopLatched,
            }),
        ),
        (
            "report.params",
            R(Report::Params {
                seq: 9,
                values: params(),
            }),
        ),
        (
            "report.text",
            R(Report::Text {
                level: TextLevel::Warning,
                text: LogText::truncated("link lost: motors 0, disarmed"),
            }),
        ),
        (
            "report.text.error",
            R(Report::Text {
                level: TextLevel::Error,
                text: LogText::truncated("emergency stop"),
            }),
        ),
    ]
}

/// Why the document's vectors do not match the code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorError<'a> {
    /// A block lacks a line, or has a line that is not `key: value`.
    Syntax {
        /// The block's name, or `""` if it has none.
        name: &'a str,
    },
    /// No example has this name, or two blocks have it.
    UnknownOrDuplicate {
        /// The name.
        name: &'a str,
    },
    /// A hex field does not parse.
    Hex {
        /// The block.
        name: &'a str,
    },
    /// The `value` line is not the example's `Debug` text.
    Value {
        /// The block.
        name: &'a str,
    },
    /// Encoding the example does not give `payload`.
    Payload {
        /// The block.
        name: &'a str,
    },
    /// Encoding the example does not give `frame`.
    Frame {
        /// The block.
        name: &'a str,
    },
    /// Decoding `frame` does not give the example.
    Decode {
        /// The block.
        name: &'a str,
    },
    /// An example has no block.
    Missing {
        /// The example's name.
        name: &'static str,
    },
}

impl fmt::Display for VectorError<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VectorError::Syntax { name } => write!(
                f,
                "vector {name:?}: needs name, value, payload, frame lines"
            ),
            VectorError::UnknownOrDuplicate { name } => {
                write!(f, "vector {name:?}: no such example, or given twice")
            }
            VectorError::Hex { name } => write!(f, "vector {name:?}: bad hex"),
            VectorError::Value { name } => write!(
                f,
                "vector {name:?}: value differs from the example's Debug text"
            ),
            VectorError::Payload { name } => write!(
                f,
                "vector {name:?}: payload differs from postcard's encoding"
            ),
            VectorError::Frame { name } => {
                write!(f, "vector {name:?}: frame differs from the encoder's")
            }
            VectorError::Decode { name } => write!(
                f,
                "vector {name:?}: the frame does not decode to the example"
            ),
            VectorError::Missing { name } => {
                write!(f, "vector {name:?}: missing from the document")
            }
        }
    }
}

/// A fixed buffer for `Debug` text (no allocation).
struct FixedText {
    buf: [u8; 2048],
    len: usize,
}

impl FixedText {
    fn new() -> Self {
        FixedText {
            buf: [0; 2048],
            len: 0,
        }
    }

    fn as_str(&self) -> &str {
        core::str::from_utf8(self.buf.get(..self.len).unwrap_or(&[])).unwrap_or("")
    }
}

impl Write for FixedText {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        self.buf
            .get_mut(self.len..end)
            .ok_or(fmt::Error)?
            .copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// Parses space-separated hex bytes into `out`; the count, or `None`.
pub fn parse_hex(text: &str, out: &mut [u8]) -> Option<usize> {
    let mut n = 0;
    for word in text.split_whitespace() {
        if word.len() != 2 {
            return None;
        }
        *out.get_mut(n)? = u8::from_str_radix(word, 16).ok()?;
        n += 1;
    }
    Some(n)
}

/// One `vector` block of the document.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VectorBlock<'a> {
    /// `name:`.
    pub name: &'a str,
    /// `value:` (the `Debug` text).
    pub value: &'a str,
    /// `payload:` (hex).
    pub payload: &'a str,
    /// `frame:` (hex).
    pub frame: &'a str,
}

/// Calls `on_block` with every ```` ```vector ```` block of `doc`, in order.
pub fn for_each_block<'a, E>(
    doc: &'a str,
    mut on_block: impl FnMut(Result<VectorBlock<'a>, VectorError<'a>>) -> Result<(), E>,
) -> Result<(), E> {
    let mut inside = false;
    let mut block = VectorBlock::default();
    let mut bad = false;
    for line in doc.lines() {
        let trimmed = line.trim();
        if !inside {
            if trimmed == "```vector" {
                inside = true;
                block = VectorBlock::default();
                bad = false;
            }
            continue;
        }
        if trimmed == "```" {
            inside = false;
            let complete = !block.name.is_empty()
                && !block.value.is_empty()
                && !block.payload.is_empty()
                && !block.frame.is_empty();
            on_block(if complete && !bad {
                Ok(block)
            } else {
                Err(VectorError::Syntax { name: block.name })
            })?;
            continue;
        }
        match trimmed.split_once(": ") {
            Some(("name", v)) => block.name = v.trim(),
            Some(("value", v)) => block.value = v.trim(),
            Some(("payload", v)) => block.payload = v.trim(),
            Some(("frame", v)) => block.frame = v.trim(),
            _ if trimmed.is_empty() => {}
            _ => bad = true,
        }
    }
    Ok(())
}

fn check_block<'a>(
    block: &VectorBlock<'a>,
    seen: &mut [bool; N_EXAMPLES],
) -> Result<(), VectorError<'a>> {
    let name = block.name;
    let examples = examples();
    let idx = examples
        .iter()
        .position(|(n, _)| *n == name)
        .ok_or(VectorError::UnknownOrDuplicate { name })?;
    let (seen_slot, example) = match (seen.get_mut(idx), examples.get(idx)) {
        (Some(s), Some((_, e))) if !*s => (s, e),
        _ => return Err(VectorError::UnknownOrDuplicate { name }),
    };
    *seen_slot = true;
    let mut text = FixedText::new();
    example
        .write_value(&mut text)
        .map_err(|_| VectorError::Value { name })?;
    if text.as_str() != block.value {
        return Err(VectorError::Value { name });
    }
    let mut doc_payload = [0u8; MAX_MESSAGE_LEN + 1];
    let mut doc_frame = [0u8; MAX_WIRE_LEN + 1];
    let n_payload = parse_hex(block.payload, &mut doc_payload).ok_or(VectorError::Hex { name })?;
    let n_frame = parse_hex(block.frame, &mut doc_frame).ok_or(VectorError::Hex { name })?;
    let mut payload = [0u8; MAX_MESSAGE_LEN];
    let n = example
        .encode_payload(&mut payload)
        .ok_or(VectorError::Payload { name })?;
    if payload.get(..n) != doc_payload.get(..n_payload) {
        return Err(VectorError::Payload { name });
    }
    let mut frame = [0u8; MAX_WIRE_LEN];
    let n = example
        .encode_frame(&mut frame)
        .ok_or(VectorError::Frame { name })?;
    if frame.get(..n) != doc_frame.get(..n_frame) {
        return Err(VectorError::Frame { name });
    }
    // Decode the document's bytes (not the encoder's), without the delimiter.
    let body = doc_frame
        .get_mut(..n_frame.saturating_sub(1))
        .ok_or(VectorError::Decode { name })?;
    match example.decode_same_direction(body) {
        Some(decoded) if decoded == *example => Ok(()),
        _ => Err(VectorError::Decode { name }),
    }
}

/// Checks every vector block of `doc` (the text of `docs/protocol.md`)
/// against the code; the number of vectors checked.
pub fn check_document(doc: &str) -> Result<usize, VectorError<'_>> {
    let mut seen = [false; N_EXAMPLES];
    let mut n = 0;
    for_each_block(doc, |block| {
        check_block(&block?, &mut seen)?;
        n += 1;
        Ok(())
    })?;
    for ((name, _), seen) in examples().iter().zip(seen) {
        if !seen {
            return Err(VectorError::Missing { name });
        }
    }
    Ok(n)
}

fn write_hex(out: &mut impl Write, bytes: &[u8]) -> fmt::Result {
    for (i, b) in bytes.iter().enumerate() {
        if i > 0 {
            out.write_char(' ')?;
        }
        write!(out, "{b:02x}")?;
    }
    Ok(())
}

/// Writes the vector block of every example, as `docs/protocol.md` carries
/// them (to regenerate the document's vectors section).
pub fn write_blocks(out: &mut impl Write) -> fmt::Result {
    for (name, example) in examples() {
        let mut payload = [0u8; MAX_MESSAGE_LEN];
        let mut frame = [0u8; MAX_WIRE_LEN];
        let n_payload = example.encode_payload(&mut payload).ok_or(fmt::Error)?;
        let n_frame = example.encode_frame(&mut frame).ok_or(fmt::Error)?;
        writeln!(out, "```vector")?;
        writeln!(out, "name: {name}")?;
        out.write_str("value: ")?;
        example.write_value(out)?;
        out.write_str("\npayload: ")?;
        write_hex(out, payload.get(..n_payload).ok_or(fmt::Error)?)?;
        out.write_str("\nframe: ")?;
        write_hex(out, frame.get(..n_frame).ok_or(fmt::Error)?)?;
        writeln!(out, "\n```")?;
        writeln!(out)?;
    }
    Ok(())
}

/// The ids of the examples' messages cover every id of both directions.
pub fn examples_cover_every_id() -> bool {
    let mut commands = [false; super::messages::N_COMMAND_IDS as usize];
    let mut reports = [false; super::messages::N_REPORT_IDS as usize];
    for (_, e) in examples() {
        let slot = match e {
            Example::Command(c) => commands.get_mut(c.id() as usize),
            Example::Report(r) => reports.get_mut(r.id() as usize),
        };
        if let Some(s) = slot {
            *s = true;
        }
    }
    commands.iter().chain(reports.iter()).all(|s| *s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_examples_cover_every_message_id() {
        assert!(examples_cover_every_id());
        let names = examples().map(|(n, _)| n);
        for (i, a) in names.iter().enumerate() {
            assert!(!names[..i].contains(a), "{a} twice");
        }
    }
}
