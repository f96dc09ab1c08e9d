//! QuadLab firmware for the STM32F3Discovery: the hardware-free part.
//!
//! Everything here builds for the host too and is unit-tested there
//! (`cargo test --target x86_64-unknown-linux-gnu --lib` from `firmware/`,
//! or `cargo xtask firmware test`); the chip binary (`src/main.rs`) only
//! wires peripherals to these modules and to `quadlab-core`'s vehicle
//! program ([`quadlab_core::flight::vehicle::Vehicle`]), which does all the
//! thinking: commands, modes, link watchdog, parameters, the complementary
//! filter, PID, mixer and telemetry encoding.
//!
//! Module map:
//! - [`pulse`]: ESC pulse widths, 0–100 % → 1000–2000 µs at 50 or 400 Hz,
//!   and timer compare values;
//! - [`led`]: the 8 user LEDs' state patterns (booting, calibrating,
//!   disarmed, armed, failsafe, fault);
//! - [`calibration`]: gyro offsets averaged while still, retry on motion,
//!   fault if the motion persists;
//! - [`units`]: raw sensor counts → SI units and the board's axis mapping;
//! - [`gyro`]: L3GD20 / I3G4250D register driver on an embedded-hal 1.0
//!   `SpiDevice`, detected by WHO_AM_I;
//! - [`accel`]: LSM303DLHC / LSM303AGR accelerometer on an embedded-hal 1.0
//!   `I2c` at 0x19, detected at boot;
//! - [`sonar`]: HC-SR04 echo time → height, timeout, capture-edge logic;
//! - [`golden`]: the golden run shared by the host test and the QEMU test;
//! - [`glue`]: pure task glue: sensor sample → core `SensorData`, USB
//!   packet planning (64-byte packets, zero-length packet), link chunks,
//!   LED state from the vehicle mode, the board's vehicle set-up.
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod accel;
pub mod calibration;
pub mod glue;
pub mod golden;
pub mod gyro;
pub mod led;
pub mod pulse;
pub mod sonar;
pub mod units;

pub use quadlab_core;
