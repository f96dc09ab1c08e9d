//! Pure glue between the board's tasks and `quadlab-core`: no control
//! math lives here or in a task — that is all in the core vehicle program
//! ([`Vehicle`]). This module builds the board's vehicle, turns a sensor
//! sample into the core's [`SensorData`], plans USB packets, carries link
//! bytes between tasks, and picks the LED state.

use quadlab_core::VehicleParams;
use quadlab_core::flight::commander::Reference;
use quadlab_core::flight::controller::pid::PidGains;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::ComplementaryFilter;
use quadlab_core::flight::protocol::messages::{FirmwareVersion, LogText};
use quadlab_core::flight::protocol::{ParamValues, Report, TextLevel, VehicleKind, VehicleMode};
use quadlab_core::flight::stabilizer::{Stabilizer, StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::types::{SensorData, Setpoint};
use quadlab_core::flight::vehicle::{Vehicle, VehicleConfig};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::nalgebra::Vector3;

use crate::led::LedState;

/// The control period \[s\] (the paper's 10 ms Task 2).
pub const CONTROL_PERIOD_S: f64 = 0.01;
/// The control period \[ms\].
pub const CONTROL_PERIOD_MS: u64 = 10;
/// The board's telemetry rate \[Hz\] (core's default is 50 Hz).
pub const TELEMETRY_RATE_HZ: f32 = 100.0;
/// The longest the link task waits before it looks at the link again \[ms\]
/// (the paper's Task 1 period, 0.5 s).
pub const LINK_CHECK_PERIOD_MS: u64 = 500;
/// The complementary filter's α (default 0.98, core's default).
pub const FILTER_ALPHA: f64 = 0.98;
/// Gravity used by the filter \[m/s²\].
pub const GRAVITY_M_S2: f64 = 9.81;
/// The firmware's version text, sent in the handshake.
pub const FIRMWARE_VERSION: &str = concat!("quadlab-firmware ", env!("CARGO_PKG_VERSION"));

/// Why the board's vehicle could not be built (a bug in the constants
/// above, not something the board can cause).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetupError {
    /// The mixer rejected the vehicle parameters.
    Mixer,
    /// The vehicle rejected its parameters.
    Vehicle,
}

/// The board's thrust curve T(u) = Σ cᵢ (u/100)ⁱ \[N\]: the model core's
/// example thrust data were generated from (0.4 x + 3.6 x², 4 N at full
/// command). Given as coefficients, not fitted at boot, so that the chip
/// carries no CSV parser and least-squares fit (≈ 20 KiB of flash); a host
/// test checks it against `ThrustCurve::example()`.
pub const THRUST_COEFFICIENTS_N: [f64; 3] = [0.0, 0.4, 3.6];

/// The roll gains of the single-axis mode (the rig's angle PID; the
/// Device page changes them as parameters).
pub fn roll_gains() -> PidGains {
    PidGains {
        kp: 0.2,
        ki: 0.05,
        kd: 0.02,
        ..PidGains::default()
    }
}

/// The board's vehicle program: core's default vehicle parameters, the
/// thrust curve [`THRUST_COEFFICIENTS_N`], the complementary filter, the roll PID, altitude
/// control off (the rig is on a stand), the supervisor's defaults (0.5 s
/// heartbeat, 0.1 s sensor timeout), 10 ms control period, telemetry at
/// [`TELEMETRY_RATE_HZ`]. Disarmed, manual mode, commands 0.
pub fn board_vehicle() -> Result<Vehicle, SetupError> {
    let params = VehicleParams::default();
    let curve = ThrustCurve::new(&THRUST_COEFFICIENTS_N).map_err(|_| SetupError::Mixer)?;
    let mut controller = default_controller_config(&params, &curve);
    controller.angle[0] = roll_gains();
    controller.altitude_enabled = false;
    let config = StabilizerConfig {
        control_period_s: CONTROL_PERIOD_S,
        controller,
        supervisor: SupervisorConfig::default(),
    };
    let estimator = Estimator::Complementary(ComplementaryFilter::new(FILTER_ALPHA, GRAVITY_M_S2));
    let stabilizer = Stabilizer::new(
        &params,
        curve,
        config,
        estimator,
        Reference::hold(Setpoint::default()),
    )
    .map_err(|_| SetupError::Mixer)?;
    let mut vehicle = Vehicle::new(
        stabilizer,
        VehicleConfig {
            kind: VehicleKind::Board,
            firmware: FirmwareVersion::truncated(FIRMWARE_VERSION),
        },
    )
    .map_err(|_| SetupError::Vehicle)?;
    let defaults = ParamValues {
        telemetry_rate_hz: TELEMETRY_RATE_HZ,
        ..*vehicle.defaults()
    };
    vehicle
        .set_defaults(defaults)
        .map_err(|_| SetupError::Vehicle)?;
    Ok(vehicle)
}

/// One sensor sample from the sensor task, in body axes, offsets removed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorSample {
    /// Whether gyro and accelerometer were both read this period.
    pub fresh: bool,
    /// Body rates (p, q, r), gyro offsets subtracted \[rad/s\].
    pub gyro_rad_s: [f32; 3],
    /// Specific force \[m/s²\] (+9.81 on z when level).
    pub accel_m_s2: [f32; 3],
    /// A new HC-SR04 range \[m\], if one arrived since the last sample.
    pub range_m: Option<f32>,
}

fn vector(v: [f32; 3]) -> Vector3<f64> {
    Vector3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
}

/// The core's stage-1 type for `sample`; `None` (no sample this period)
/// is a stale one, which the supervisor's sensor timeout counts.
pub fn sensor_data(sample: Option<&SensorSample>) -> SensorData {
    match sample {
        Some(s) => SensorData {
            fresh: s.fresh,
            gyro_rad_s: vector(s.gyro_rad_s),
            accel_m_s2: vector(s.accel_m_s2),
            range_m: s.range_m.map(f64::from),
            truth: None,
        },
        None => SensorData::default(),
    }
}

/// The CDC-ACM bulk endpoint's packet size \[bytes\] (USB full speed).
pub const USB_PACKET_LEN: usize = 64;

/// How many of `pending` bytes the next packet carries.
pub fn next_packet_len(pending: usize) -> usize {
    pending.min(USB_PACKET_LEN)
}

/// Whether a zero-length packet must follow a packet of `sent` bytes: a
/// full 64-byte packet with nothing behind it would leave the host waiting
/// for the rest of the transfer.
pub fn needs_zlp(sent: usize, more_pending: bool) -> bool {
    sent == USB_PACKET_LEN && !more_pending
}

/// Up to one USB packet of received bytes, passed from the link task to
/// the control task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RxChunk {
    len: u8,
    bytes: [u8; USB_PACKET_LEN],
}

impl RxChunk {
    /// The first (at most 64) bytes of `data`.
    pub fn new(data: &[u8]) -> RxChunk {
        let mut bytes = [0u8; USB_PACKET_LEN];
        let n = data.len().min(USB_PACKET_LEN);
        bytes[..n].copy_from_slice(&data[..n]);
        // n ≤ 64, so it fits in a u8.
        RxChunk {
            len: n as u8,
            bytes,
        }
    }

    /// The bytes.
    pub fn as_slice(&self) -> &[u8] {
        &self.bytes[..usize::from(self.len).min(USB_PACKET_LEN)]
    }
}

/// A fault that keeps the motors at minimum until reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The gyro's WHO_AM_I was unexpected (0x00/0xFF: not answering).
    GyroUnknown {
        /// The value read.
        who_am_i: u8,
    },
    /// An SPI transfer to the gyro failed.
    GyroBus,
    /// Nothing acknowledged at the accelerometer's address.
    AccelNotAnswering,
    /// Something else answered at the accelerometer's address.
    AccelUnknown {
        /// What WHO_AM_I_A read.
        who_am_i: u8,
    },
    /// The board kept moving during every calibration window.
    CalibrationFailed,
    /// The sensors stopped answering after start-up.
    SensorLost,
}

/// Two upper-case hex digits of `byte`.
fn hex_byte(byte: u8) -> [u8; 2] {
    const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
    [
        DIGITS[usize::from(byte >> 4)],
        DIGITS[usize::from(byte & 0x0F)],
    ]
}

/// `head`, the hex digits of `byte`, then `tail` (no `core::fmt`: it would
/// cost some 2 KiB of flash for one message).
fn with_hex(head: &str, byte: u8, tail: &str) -> LogText {
    let mut buf = [0u8; 64];
    let mut len = 0;
    let hex = hex_byte(byte);
    for &b in head.as_bytes().iter().chain(&hex).chain(tail.as_bytes()) {
        if let Some(slot) = buf.get_mut(len) {
            *slot = b;
            len += 1;
        }
    }
    LogText::truncated(core::str::from_utf8(buf.get(..len).unwrap_or(&[])).unwrap_or("fault"))
}

/// The text report of `fault` (sent over the link, repeated by the
/// control task, since telemetry has no fault field: the motors are held
/// at minimum and the sensor timeout shows there).
pub fn fault_report(fault: Fault) -> Report {
    let text = match fault {
        Fault::GyroUnknown { who_am_i } => {
            with_hex("fault: gyro WHO_AM_I 0x", who_am_i, " (want 0xD4 or 0xD3)")
        }
        Fault::GyroBus => LogText::truncated("fault: gyro SPI transfer failed"),
        Fault::AccelNotAnswering => LogText::truncated("fault: no accelerometer at I2C 0x19"),
        Fault::AccelUnknown { who_am_i } => {
            with_hex("fault: unknown accelerometer, WHO_AM_I 0x", who_am_i, "")
        }
        Fault::CalibrationFailed => {
            LogText::truncated("fault: board moved during gyro calibration")
        }
        Fault::SensorLost => LogText::truncated("fault: sensors stopped answering"),
    };
    Report::Text {
        level: TextLevel::Error,
        text,
    }
}

/// What the LEDs show: a fault first, then calibration, then the vehicle's mode.
pub fn led_state(mode: VehicleMode, calibrating: bool, fault: Option<Fault>) -> LedState {
    if fault.is_some() {
        return LedState::Fault;
    }
    if calibrating {
        return LedState::Calibrating;
    }
    match mode {
        VehicleMode::Disarmed => LedState::Disarmed,
        VehicleMode::Manual | VehicleMode::SingleAxis | VehicleMode::SquareWave => LedState::Armed,
        VehicleMode::EmergencyStop | VehicleMode::Failsafe => LedState::Failsafe,
    }
}

/// The vehicle's clock \[s\] from the board's microsecond ticks.
pub fn now_s(ticks_us: u64) -> f64 {
    ticks_us as f64 * 1e-6
}

#[cfg(test)]
mod tests {
    use quadlab_core::flight::protocol::vectors::check_document;
    use quadlab_core::flight::protocol::{
        Command, ControlMode, FailsafeCode, FrameDecoder, MAX_WIRE_LEN, PROTOCOL_VERSION,
        encode_frame,
    };

    use super::*;
    use crate::pulse::{MIN_PULSE_US, motor_pulses_us};

    fn frame(command: &Command) -> Vec<u8> {
        let mut out = [0u8; MAX_WIRE_LEN];
        let n = encode_frame(command, &mut out).unwrap();
        out[..n].to_vec()
    }

    /// Every report in the outbox (emptied).
    fn reports(vehicle: &mut Vehicle) -> Vec<Report> {
        let mut decoder = FrameDecoder::new();
        let bytes = vehicle.outbox_mut().pending().to_vec();
        vehicle.outbox_mut().clear();
        bytes
            .iter()
            .filter_map(|&b| decoder.push_byte::<Report>(b))
            .map(|r| r.unwrap())
            .collect()
    }

    fn level() -> SensorSample {
        SensorSample {
            fresh: true,
            gyro_rad_s: [0.0; 3],
            accel_m_s2: [0.0, 0.0, 9.81],
            range_m: Some(0.5),
        }
    }

    /// Sends `command` as USB chunks of at most 64 bytes, like the link task.
    fn send(vehicle: &mut Vehicle, now_s: f64, command: &Command) {
        for chunk in frame(command).chunks(USB_PACKET_LEN) {
            vehicle.on_bytes(now_s, RxChunk::new(chunk).as_slice());
        }
    }

    /// A handshaken, armed board vehicle at t = 0.1 s.
    fn armed() -> Vehicle {
        let mut v = board_vehicle().unwrap();
        send(
            &mut v,
            0.0,
            &Command::Hello {
                seq: 1,
                protocol_version: PROTOCOL_VERSION,
            },
        );
        send(&mut v, 0.0, &Command::Heartbeat { seq: 2 });
        for i in 0..10 {
            v.tick(
                f64::from(i) * CONTROL_PERIOD_S,
                &sensor_data(Some(&level())),
            );
        }
        send(&mut v, 0.1, &Command::Arm { seq: 3 });
        assert!(v.armed(), "{:?}", reports(&mut v));
        v
    }

    #[test]
    fn the_protocol_golden_vectors_of_docs_protocol_md_pass_in_the_firmware_build() {
        let n = check_document(include_str!("../../docs/protocol.md")).unwrap();
        assert!(n >= 20, "only {n} vectors");
    }

    #[test]
    fn the_board_vehicle_is_a_board_disarmed_with_telemetry_at_100_hz() {
        let mut v = board_vehicle().unwrap();
        assert!(!v.armed());
        assert_eq!(v.params().telemetry_rate_hz, 100.0);
        assert_eq!(v.defaults().telemetry_rate_hz, 100.0);
        send(
            &mut v,
            0.0,
            &Command::Hello {
                seq: 1,
                protocol_version: PROTOCOL_VERSION,
            },
        );
        let Report::Version { kind, firmware, .. } = reports(&mut v)[0] else {
            panic!("no version");
        };
        assert_eq!(kind, VehicleKind::Board);
        assert!(firmware.as_str().starts_with("quadlab-firmware "));
        // 100 Hz on a 10 ms tick: a telemetry frame every tick.
        for i in 0..10 {
            v.tick(
                f64::from(i) * CONTROL_PERIOD_S,
                &sensor_data(Some(&level())),
            );
        }
        let n = reports(&mut v)
            .iter()
            .filter(|r| matches!(r, Report::Telemetry(_)))
            .count();
        assert_eq!(n, 10);
    }

    #[test]
    fn manual_commands_reach_the_esc_pulses_only_when_armed() {
        let mut v = board_vehicle().unwrap();
        let commands = v.tick(0.0, &sensor_data(Some(&level())));
        assert_eq!(
            motor_pulses_us(v.armed(), &commands.commands_pct),
            [MIN_PULSE_US; 4]
        );
        let mut v = armed();
        send(
            &mut v,
            0.1,
            &Command::ManualMotors {
                seq: 4,
                pct: [10, 20, 30, 40],
            },
        );
        send(&mut v, 0.1, &Command::Heartbeat { seq: 5 });
        let commands = v.tick(0.11, &sensor_data(Some(&level())));
        assert_eq!(
            motor_pulses_us(v.armed(), &commands.commands_pct),
            [1100, 1200, 1300, 1400]
        );
    }

    #[test]
    fn losing_the_heartbeat_for_half_a_second_forces_minimum_pulses_and_reports_the_failsafe() {
        let mut v = armed();
        send(
            &mut v,
            0.1,
            &Command::ManualMotors {
                seq: 4,
                pct: [50; 4],
            },
        );
        send(&mut v, 0.1, &Command::Heartbeat { seq: 5 });
        let mut t = 0.11;
        let mut pulses = [0u16; 4];
        let mut seen = Vec::new();
        // The cable is pulled: no more heartbeats; ticks go on every 10 ms,
        // and the outbox is drained every tick as the telemetry task does.
        while t < 0.7 {
            let c = v.tick(t, &sensor_data(Some(&level())));
            pulses = motor_pulses_us(v.armed(), &c.commands_pct);
            seen.extend(reports(&mut v));
            t += CONTROL_PERIOD_S;
        }
        assert_eq!(pulses, [MIN_PULSE_US; 4]);
        assert_eq!(v.mode(), VehicleMode::Failsafe);
        assert_eq!(led_state(v.mode(), false, None), LedState::Failsafe);
        let telemetry = seen
            .into_iter()
            .filter_map(|r| match r {
                Report::Telemetry(t) => Some(t),
                _ => None,
            })
            .last()
            .unwrap();
        assert_eq!(telemetry.failsafe, FailsafeCode::LinkLost);
        assert!(!telemetry.armed);
    }

    #[test]
    fn sensors_that_stop_answering_disarm_through_the_core_sensor_timeout() {
        let mut v = armed();
        send(&mut v, 0.1, &Command::Heartbeat { seq: 4 });
        for i in 0..15 {
            send(
                &mut v,
                0.1 + f64::from(i) * 0.01,
                &Command::Heartbeat { seq: 5 + i as u16 },
            );
            v.tick(0.1 + f64::from(i) * 0.01, &sensor_data(None));
        }
        assert!(!v.armed());
        assert_eq!(v.mode(), VehicleMode::Failsafe);
    }

    #[test]
    fn modes_switch_and_show_on_the_leds() {
        let mut v = armed();
        assert_eq!(led_state(v.mode(), false, None), LedState::Armed);
        send(
            &mut v,
            0.1,
            &Command::SetMode {
                seq: 4,
                mode: ControlMode::SingleAxis,
            },
        );
        assert_eq!(v.control_mode(), ControlMode::SingleAxis);
        assert_eq!(v.mode(), VehicleMode::SingleAxis);
        send(
            &mut v,
            0.1,
            &Command::SetMode {
                seq: 5,
                mode: ControlMode::SquareWave,
            },
        );
        assert_eq!(v.mode(), VehicleMode::SquareWave);
        send(&mut v, 0.1, &Command::Disarm { seq: 6 });
        assert_eq!(led_state(v.mode(), false, None), LedState::Disarmed);
        assert_eq!(led_state(v.mode(), true, None), LedState::Calibrating);
        assert_eq!(
            led_state(v.mode(), true, Some(Fault::GyroBus)),
            LedState::Fault
        );
        send(&mut v, 0.1, &Command::EmergencyStop { seq: 7 });
        assert_eq!(led_state(v.mode(), false, None), LedState::Failsafe);
    }

    #[test]
    fn a_sample_becomes_core_sensor_data_and_no_sample_is_stale() {
        let d = sensor_data(Some(&SensorSample {
            fresh: true,
            gyro_rad_s: [0.5, -0.25, 0.125],
            accel_m_s2: [0.0, 1.0, 9.5],
            range_m: Some(0.75),
        }));
        assert!(d.fresh);
        assert_eq!(d.gyro_rad_s, Vector3::new(0.5, -0.25, 0.125));
        assert_eq!(d.accel_m_s2, Vector3::new(0.0, 1.0, 9.5));
        assert_eq!(d.range_m, Some(0.75));
        assert!(!sensor_data(None).fresh);
    }

    #[test]
    fn usb_packets_are_64_bytes_and_a_full_last_packet_gets_a_zlp() {
        assert_eq!(next_packet_len(150), 64);
        assert_eq!(next_packet_len(22), 22);
        assert!(needs_zlp(64, false));
        assert!(!needs_zlp(64, true));
        assert!(!needs_zlp(63, false));
        assert!(!needs_zlp(0, false));
    }

    #[test]
    fn a_chunk_keeps_at_most_one_packet() {
        let data: Vec<u8> = (0..100).collect();
        assert_eq!(RxChunk::new(&data).as_slice(), &data[..64]);
        assert_eq!(RxChunk::new(&data[..3]).as_slice(), &[0, 1, 2]);
        assert!(RxChunk::new(&[]).as_slice().is_empty());
    }

    #[test]
    fn faults_are_reported_as_error_texts() {
        let Report::Text { level, text } = fault_report(Fault::GyroUnknown { who_am_i: 0xFF })
        else {
            panic!("not a text");
        };
        assert_eq!(level, TextLevel::Error);
        assert_eq!(
            text.as_str(),
            "fault: gyro WHO_AM_I 0xFF (want 0xD4 or 0xD3)"
        );
        for f in [
            Fault::GyroBus,
            Fault::AccelNotAnswering,
            Fault::AccelUnknown { who_am_i: 1 },
            Fault::CalibrationFailed,
            Fault::SensorLost,
        ] {
            let Report::Text { text, .. } = fault_report(f) else {
                panic!()
            };
            assert!(text.as_str().starts_with("fault: "), "{f:?}");
        }
    }

    #[test]
    fn the_board_thrust_curve_matches_core_s_example_fit() {
        let board = ThrustCurve::new(&THRUST_COEFFICIENTS_N).unwrap();
        let example = ThrustCurve::example();
        for u in [0.0, 10.0, 25.0, 50.0, 75.0, 100.0] {
            // Tolerance: the example data carry measurement noise; 2 % of
            // full thrust is well inside what the PID tolerates.
            let (b, e) = (board.thrust_n(u), example.thrust_n(u));
            assert!(
                (b - e).abs() < 0.02 * example.max_thrust_n(),
                "{u} %: {b} vs {e}"
            );
        }
    }

    #[test]
    fn the_clock_is_in_seconds() {
        assert_eq!(now_s(1_500_000), 1.5);
    }
}
