//! Raw sensor counts → SI units, and the board's axes → the body frame.
//!
//! Body frame (quadlab-core, `ARCHITECTURE.md`): x forward, y left, z up;
//! rates in rad/s; the accelerometer gives the specific force in m/s²
//! (+9.81 m/s² on z when level and still). The F3Discovery is assumed
//! mounted flat, component side up, with its silk-screen x axis forward;
//! [`Mounting`] says how the sensor axes map onto the body axes (identity
//! by default — not yet checked on a board, see `firmware/README.md`).

/// Standard gravity \[m/s²\].
pub const STANDARD_GRAVITY_M_S2: f32 = 9.806_65;

/// Degrees → radians.
const RAD_PER_DEG: f32 = core::f32::consts::PI / 180.0;

/// The gyro's full scale (both L3GD20 and I3G4250D, CTRL_REG4 FS bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroRange {
    /// ±250 °/s (I3G4250D: ±245 °/s), 8.75 m°/s per count.
    Dps250,
    /// ±500 °/s, 17.5 m°/s per count (the firmware's choice).
    Dps500,
    /// ±2000 °/s, 70 m°/s per count.
    Dps2000,
}

impl GyroRange {
    /// Sensitivity \[m°/s per count\] (datasheet, typical).
    pub const fn mdps_per_count(self) -> f32 {
        match self {
            GyroRange::Dps250 => 8.75,
            GyroRange::Dps500 => 17.5,
            GyroRange::Dps2000 => 70.0,
        }
    }

    /// The CTRL_REG4 FS bits (bits 5:4).
    pub const fn ctrl_reg4_fs_bits(self) -> u8 {
        match self {
            GyroRange::Dps250 => 0x00,
            GyroRange::Dps500 => 0x10,
            GyroRange::Dps2000 => 0x20,
        }
    }
}

/// Gyro counts (signed 16 bit) → rate \[rad/s\].
pub fn gyro_rad_s(raw: [i16; 3], range: GyroRange) -> [f32; 3] {
    let k = range.mdps_per_count() * 1e-3 * RAD_PER_DEG;
    raw.map(|c| f32::from(c) * k)
}

/// Accelerometer sensitivity at ±4 g in high-resolution (12-bit) mode
/// \[mg per 12-bit count\]: LSM303DLHC 2 mg, LSM303AGR 1.95 mg (datasheets,
/// typical).
pub const fn accel_mg_per_count(agr: bool) -> f32 {
    if agr { 1.95 } else { 2.0 }
}

/// Accelerometer output registers (12-bit, left-justified in 16 bits) at
/// ±4 g high resolution → specific force \[m/s²\]. `agr` selects the
/// LSM303AGR's sensitivity, else the LSM303DLHC's.
pub fn accel_m_s2(raw: [i16; 3], agr: bool) -> [f32; 3] {
    let k = accel_mg_per_count(agr) * 1e-3 * STANDARD_GRAVITY_M_S2;
    raw.map(|c| f32::from(c >> 4) * k)
}

/// How a sensor's axes map onto the body axes: body axis `i` is
/// `sign[i] ×` sensor axis `axis[i]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mounting {
    /// For each body axis (x, y, z), the sensor axis (0, 1, 2) it reads.
    pub axis: [usize; 3],
    /// For each body axis, +1 or −1.
    pub sign: [i8; 3],
}

impl Mounting {
    /// Sensor axes = body axes.
    pub const IDENTITY: Mounting = Mounting {
        axis: [0, 1, 2],
        sign: [1, 1, 1],
    };

    /// `v` (sensor axes) in body axes. An axis index beyond 2 reads 0.
    pub fn to_body(&self, v: [f32; 3]) -> [f32; 3] {
        let pick = |i: usize| {
            let value = v.get(self.axis[i]).copied().unwrap_or(0.0);
            if self.sign[i] < 0 { -value } else { value }
        };
        [pick(0), pick(1), pick(2)]
    }
}

/// HC-SR04 echo time \[µs\] → range \[m\]: the sound goes there and back,
/// at `speed_of_sound_m_s` \[m/s\] (343 m/s at 20 °C).
pub fn echo_range_m(echo_us: u32, speed_of_sound_m_s: f32) -> f32 {
    echo_us as f32 * 1e-6 * speed_of_sound_m_s / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    // Tolerance: f32 products of a few terms, relative error ~1e-7.
    #[track_caller]
    fn close(got: [f32; 3], want: [f32; 3]) {
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 1e-5 * w.abs().max(1.0),
                "{got:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn gyro_counts_become_radians_per_second() {
        // 1000 counts at ±500 °/s = 17.5 °/s.
        close(
            gyro_rad_s([1000, -1000, 0], GyroRange::Dps500),
            [0.305_432_6, -0.305_432_6, 0.0],
        );
        close(
            gyro_rad_s([i16::MAX, 0, 0], GyroRange::Dps2000),
            [32767.0 * 0.07 * RAD_PER_DEG, 0.0, 0.0],
        );
        close(
            gyro_rad_s([8, 0, 0], GyroRange::Dps250),
            [0.07 * RAD_PER_DEG, 0.0, 0.0],
        );
    }

    #[test]
    fn one_g_on_z_reads_9_81_metres_per_second_squared() {
        // 1 g at ±4 g, 2 mg per count: 500 counts, left-justified (× 16).
        close(accel_m_s2([0, 0, 500 * 16], false), [0.0, 0.0, 9.806_65]);
        // Negative values keep their sign through the arithmetic shift.
        close(accel_m_s2([-500 * 16, 0, 0], false), [-9.806_65, 0.0, 0.0]);
        // LSM303AGR: 1.95 mg per count → 1 g ≈ 513 counts.
        close(
            accel_m_s2([0, 0, 513 * 16], true),
            [0.0, 0.0, 513.0 * 1.95e-3 * 9.806_65],
        );
    }

    #[test]
    fn the_mounting_permutes_and_flips_axes() {
        let m = Mounting {
            axis: [1, 0, 2],
            sign: [1, -1, -1],
        };
        assert_eq!(m.to_body([1.0, 2.0, 3.0]), [2.0, -1.0, -3.0]);
        assert_eq!(Mounting::IDENTITY.to_body([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
        let broken = Mounting {
            axis: [7, 0, 0],
            sign: [1, 1, 1],
        };
        assert_eq!(broken.to_body([1.0, 2.0, 3.0]), [0.0, 1.0, 1.0]);
    }

    #[test]
    fn echo_time_gives_half_the_sound_path() {
        // 5831 µs at 343 m/s: 1.000 m.
        assert!((echo_range_m(5831, 343.0) - 1.0).abs() < 1e-3);
        assert_eq!(echo_range_m(0, 343.0), 0.0);
    }
}
