//! The serial link protocol between a ground station (the browser's Device
//! page, a script) and a vehicle (the board's firmware, a virtual
//! quadcopter). `docs/protocol.md` is its specification, with a test vector
//! for every message, checked against this code by [`vectors::check_document`].
//!
//! - [`messages`]: [`Command`] (ground → vehicle) and [`Report`] (vehicle →
//!   ground), typed with serde and encoded with postcard;
//! - [`frame`]: postcard bytes + CRC-32 (little-endian) → COBS → `0x00`, the
//!   stream [`FrameDecoder`] and the fixed-capacity [`Outbox`];
//! - [`params`]: the tunable parameters, their ids, units and ranges;
//! - [`text`]: bounded UTF-8 text;
//! - [`vectors`]: the example messages and the reader of the document's
//!   vectors, shared by the host and wasm golden tests.

pub mod frame;
pub mod messages;
pub mod nack;
pub mod params;
pub mod text;
pub mod vectors;

pub use frame::{
    DecoderStats, EncodeError, FrameDecoder, FrameError, MAX_FRAME_LEN, MAX_MESSAGE_LEN,
    MAX_WIRE_LEN, Message, Outbox, decode_frame, encode_frame,
};
pub use messages::{
    Command, ControlMode, ErrorCounters, FailsafeCode, NackReason, Report, Telemetry, TextLevel,
    VehicleKind, VehicleLink, VehicleMode,
};
pub use params::{N_PARAMS, PARAM_SCHEMA_VERSION, ParamId, ParamValues};
pub use text::BoundedStr;

/// The protocol version, sent in the handshake. Bumped by any change to a
/// message's layout or meaning, and by any new message (ids are
/// append-only).
pub const PROTOCOL_VERSION: u16 = 1;
