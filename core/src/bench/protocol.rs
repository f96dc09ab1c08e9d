//! The protocol decoder's workload: a fixed telemetry stream, encoded by the
//! real encoder ([`encode_frame`]), that `quadlab bench` decodes over and
//! over with a fresh [`FrameDecoder`] (the issue's "decode ≥ 1M frames/s
//! native"). Timing is the caller's: the core has no clock.
//!
//! The stream is one second of a square-wave run as the board sends it at
//! its 100 Hz telemetry rate: an armed vehicle in square-wave mode whose
//! roll follows a ±5° square wave around 10° with a first-order lag, with
//! sensor noise on the gyro and the accelerometer, motor commands that move
//! with the roll, and counters that grow (so the varints and COBS blocks
//! vary as on the wire).

use crate::flight::protocol::{
    ControlMode, EncodeError, ErrorCounters, FailsafeCode, FrameDecoder, MAX_WIRE_LEN, Report,
    Telemetry, VehicleLink, VehicleMode, encode_frame,
};
use crate::sim::rng::Rng;

/// Telemetry frames in the stream (1 s at 100 Hz).
pub const STREAM_FRAMES: usize = 100;

/// The stream's telemetry period \[ms\].
const PERIOD_MS: u32 = 10;

/// An encoded telemetry stream (no allocation: a fixed buffer).
#[derive(Clone, Debug)]
pub struct TelemetryStream {
    bytes: [u8; STREAM_FRAMES * MAX_WIRE_LEN],
    len: usize,
}

/// What one decode of the stream found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecodeCount {
    /// Telemetry frames decoded.
    pub telemetry: u32,
    /// Frames rejected (any reason) or decoded as another report.
    pub other: u32,
    /// The sum of the decoded sequence numbers (for a black box, and a check).
    pub seq_sum: u64,
}

impl TelemetryStream {
    /// The stream: [`STREAM_FRAMES`] frames from sequence 1000 on.
    pub fn new() -> Result<TelemetryStream, EncodeError> {
        let mut stream = TelemetryStream {
            bytes: [0; STREAM_FRAMES * MAX_WIRE_LEN],
            len: 0,
        };
        let mut rng = Rng::new(12);
        let mut roll_rad = 0.17_f64;
        for k in 0..STREAM_FRAMES as u32 {
            let t_ms = 60_000 + k * PERIOD_MS;
            // ±5° around 10°, 1 s period, followed with a 80 ms lag.
            let high = (t_ms / 500).is_multiple_of(2);
            let reference_rad = (10.0_f64 + if high { 5.0 } else { -5.0 }).to_radians();
            let rate_rad_s = (reference_rad - roll_rad) / 0.08;
            roll_rad += rate_rad_s * f64::from(PERIOD_MS) / 1000.0;
            let noise = |rng: &mut Rng, sd: f64| (rng.normal() * sd) as f32;
            let delta_pct = crate::math::clamp(rate_rad_s * 20.0, -20.0, 20.0) as f32;
            let (sin_roll, cos_roll) = crate::math::sin_cos(roll_rad);
            let telemetry = Telemetry {
                seq: 1000 + k,
                time_ms: t_ms,
                euler_rad: [
                    roll_rad as f32,
                    noise(&mut rng, 1e-3),
                    noise(&mut rng, 1e-3),
                ],
                body_rates_rad_s: [rate_rad_s as f32, noise(&mut rng, 5e-3), 0.0],
                gyro_rad_s: [
                    rate_rad_s as f32 + noise(&mut rng, 0.01),
                    noise(&mut rng, 0.01),
                    noise(&mut rng, 0.01),
                ],
                accel_m_s2: [
                    noise(&mut rng, 0.05),
                    (9.81 * sin_roll) as f32 + noise(&mut rng, 0.05),
                    (9.81 * cos_roll) as f32 + noise(&mut rng, 0.05),
                ],
                height_m: 0.0,
                reference_roll_rad: reference_rad as f32,
                motors_pct: [50.0 + delta_pct, 50.0, 50.0 - delta_pct, 50.0],
                mode: VehicleMode::SquareWave,
                control_mode: ControlMode::SquareWave,
                armed: true,
                failsafe: FailsafeCode::None,
                link: VehicleLink::Alive,
                errors: ErrorCounters {
                    crc: 3,
                    framing: 1,
                    nacks: 2,
                    ..ErrorCounters::default()
                },
            };
            let out = stream.bytes.get_mut(stream.len..).unwrap_or(&mut []);
            stream.len += encode_frame(&Report::Telemetry(telemetry), out)?;
        }
        Ok(stream)
    }

    /// The encoded bytes.
    pub fn bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }

    /// Decodes the whole stream with a fresh decoder, as the ground does.
    pub fn decode(&self) -> DecodeCount {
        let mut decoder = FrameDecoder::new();
        let mut count = DecodeCount::default();
        decoder.push::<Report>(self.bytes(), |r| match r {
            Ok(Report::Telemetry(t)) => {
                count.telemetry += 1;
                count.seq_sum += u64::from(t.seq);
            }
            _ => count.other += 1,
        });
        count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_decodes_to_every_frame_in_order() {
        let stream = TelemetryStream::new().expect("encodes");
        // A telemetry frame is 60–90 bytes on the wire.
        let per_frame = stream.bytes().len() / STREAM_FRAMES;
        assert!((50..=120).contains(&per_frame), "{per_frame} bytes/frame");
        let count = stream.decode();
        assert_eq!(count.telemetry, STREAM_FRAMES as u32);
        assert_eq!(count.other, 0);
        let n = STREAM_FRAMES as u64;
        assert_eq!(count.seq_sum, 1000 * n + n * (n - 1) / 2);
        // Decoding again gives the same (a fresh decoder each time).
        assert_eq!(stream.decode(), count);
    }
}
