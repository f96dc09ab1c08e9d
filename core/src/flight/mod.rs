//! The vehicle side and the ground side of the link to the real (or a
//! virtual) quadcopter, platform-free, `no_std` and allocation-free:
//!
//! - [`protocol`]: the typed messages, their framing (postcard + CRC-32 +
//!   COBS), the parameter table and the test vectors of `docs/protocol.md`;
//! - [`vehicle`]: the vehicle program, the firmware's brain: commands in,
//!   [`crate::stabilizer::Stabilizer::step`] in the current mode, telemetry out;
//! - [`ground`]: the ground station's link state machine (handshake,
//!   heartbeats, retries, link-quality counters).
//!
//! Paper §III.B: manual mode (a 0–100 value per motor, sent with
//! "Update"), single-axis control (a roll reference held by the PID), a 1 s
//! square wave for identification, the complementary-filter parameters set
//! from the GUI, and a connection-check message after every 5 data sets,
//! without which the motors are forced to 0.

pub mod ground;
pub mod protocol;
pub mod vehicle;
