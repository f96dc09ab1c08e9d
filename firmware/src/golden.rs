//! The golden run: the board's vehicle program driven by a fixed script of
//! link frames and synthetic sensor samples, folded into one 64-bit digest
//! (FNV-1a over the bits of every motor command, estimate and outgoing
//! byte). The host test and the QEMU test (`firmware/qemu/`, Cortex-M4F
//! under `qemu-system-arm -machine mps2-an386`) run the same script and
//! must both give [`GOLDEN_DIGEST`]: the control path gives the same
//! outputs on the host and on the chip's instruction set.
//!
//! One [`Golden::step`] is one 10 ms control period of the firmware: the
//! frames of that period decoded by `Vehicle::on_bytes`, one
//! `Vehicle::tick` (complementary filter, commander, supervisor, PID,
//! mixer) and the telemetry frame encoded into the outbox.

use quadlab_core::flight::protocol::{
    Command, ControlMode, MAX_WIRE_LEN, PROTOCOL_VERSION, encode_frame,
};
use quadlab_core::flight::vehicle::Vehicle;

use crate::glue::{CONTROL_PERIOD_S, SensorSample, SetupError, board_vehicle, sensor_data};

/// The digest of [`GOLDEN_STEPS`] steps (host and QEMU must agree).
pub const GOLDEN_DIGEST: u64 = 0x832a_e474_7a8c_29d8;
/// Steps of the golden run (3 s of flight at 10 ms).
pub const GOLDEN_STEPS: u32 = 300;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// The golden run's state.
#[derive(Clone, Debug)]
pub struct Golden {
    vehicle: Vehicle,
    step_idx: u32,
    digest: u64,
}

/// The command the script sends at step `k`, if any.
fn scripted(k: u32) -> Option<Command> {
    let seq = (k % 60_000) as u16;
    match k {
        0 => Some(Command::Hello {
            seq,
            protocol_version: PROTOCOL_VERSION,
        }),
        20 => Some(Command::Arm { seq }),
        25 => Some(Command::ManualMotors {
            seq,
            pct: [20, 30, 40, 50],
        }),
        100 => Some(Command::SetMode {
            seq,
            mode: ControlMode::SingleAxis,
        }),
        110 => Some(Command::SetReference { seq, roll_rad: 0.1 }),
        200 => Some(Command::SetMode {
            seq,
            mode: ControlMode::SquareWave,
        }),
        _ if k % 10 == 1 => Some(Command::Heartbeat { seq }),
        _ => None,
    }
}

/// A synthetic sample at step `k`: a slow roll oscillation seen by the
/// gyro and the accelerometer, and a range every sixth step.
fn sample(k: u32) -> SensorSample {
    let t = k as f32 * 0.01;
    let roll = 0.2 * libm::sinf(2.0 * t);
    SensorSample {
        fresh: true,
        gyro_rad_s: [0.4 * libm::cosf(2.0 * t), 0.01, -0.02],
        accel_m_s2: [0.0, 9.81 * libm::sinf(roll), 9.81 * libm::cosf(roll)],
        range_m: if k % 6 == 0 {
            Some(0.5 + 0.1 * libm::sinf(t))
        } else {
            None
        },
    }
}

impl Golden {
    /// A fresh run on the board's vehicle.
    pub fn new() -> Result<Golden, SetupError> {
        Ok(Golden {
            vehicle: board_vehicle()?,
            step_idx: 0,
            digest: FNV_OFFSET,
        })
    }

    fn fold(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.digest = (self.digest ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
    }

    /// One control step (see the module docs).
    pub fn step(&mut self) {
        let k = self.step_idx;
        let now_s = f64::from(k) * CONTROL_PERIOD_S;
        if let Some(command) = scripted(k) {
            let mut frame = [0u8; MAX_WIRE_LEN];
            if let Ok(n) = encode_frame(&command, &mut frame) {
                self.vehicle.on_bytes(now_s, frame.get(..n).unwrap_or(&[]));
            }
        }
        let commands = self.vehicle.tick(now_s, &sensor_data(Some(&sample(k))));
        for c in commands.commands_pct {
            self.fold(&c.to_bits().to_le_bytes());
        }
        let euler = self.vehicle.stabilizer().estimate().euler_rad;
        for v in [euler.x, euler.y, euler.z] {
            self.fold(&v.to_bits().to_le_bytes());
        }
        let mut out = [0u8; 256];
        loop {
            let n = self.vehicle.outbox_mut().drain_into(&mut out);
            if n == 0 {
                break;
            }
            let bytes = out;
            self.fold(bytes.get(..n).unwrap_or(&[]));
        }
        self.step_idx += 1;
    }

    /// The digest so far.
    pub fn digest(&self) -> u64 {
        self.digest
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }
}

#[cfg(test)]
mod tests {
    use quadlab_core::flight::protocol::VehicleMode;

    use super::*;

    #[test]
    fn the_golden_run_gives_the_golden_digest_on_the_host() {
        let mut g = Golden::new().unwrap();
        for _ in 0..GOLDEN_STEPS {
            g.step();
        }
        println!("golden digest {:#018x}", g.digest());
        assert_eq!(g.vehicle().mode(), VehicleMode::SquareWave);
        assert_eq!(g.digest(), GOLDEN_DIGEST, "digest {:#018x}", g.digest());
    }
}
