//! LSM303DLHC (older F3Discovery boards) and LSM303AGR (newer ones)
//! accelerometer on an embedded-hal 1.0 [`I2c`] (I2C1, address 0x19),
//! detected at boot: the AGR answers WHO_AM_I_A (0x0F) with 0x33; the
//! DLHC's accelerometer has no WHO_AM_I, so it is recognised by its
//! magnetometer (0x1E), whose identification registers IRA–IRC read "H43"
//! (its register pointer increments by itself).
//! No acknowledge at 0x19 is [`AccelError::NotAnswering`]; anything else is
//! [`AccelError::UnknownDevice`].
//!
//! Both run at 100 Hz, ±4 g, high resolution (12 bit), block data update;
//! the magnetometer is not used.

use embedded_hal::i2c::I2c;

use crate::units::accel_m_s2;

/// The accelerometer's I2C address (7 bit), both chips.
pub const ACCEL_ADDRESS: u8 = 0x19;
/// The magnetometer's I2C address (7 bit), both chips.
pub const MAG_ADDRESS: u8 = 0x1E;
/// WHO_AM_I_A (LSM303AGR only).
pub const REG_WHO_AM_I_A: u8 = 0x0F;
/// WHO_AM_I_A of the LSM303AGR.
pub const AGR_WHO_AM_I: u8 = 0x33;
/// IRA_REG_M, first of the LSM303DLHC magnetometer's three identification registers.
pub const REG_IRA_M: u8 = 0x0A;
/// What IRA–IRC read on an LSM303DLHC.
pub const DLHC_MAG_ID: [u8; 3] = *b"H43";
/// CTRL_REG1_A.
pub const REG_CTRL1_A: u8 = 0x20;
/// CTRL_REG4_A.
pub const REG_CTRL4_A: u8 = 0x23;
/// OUT_X_L_A, first of the six output registers.
pub const REG_OUT_X_L_A: u8 = 0x28;
/// CTRL_REG1_A value: 100 Hz, normal power, x, y, z on.
pub const CTRL1_100HZ_XYZ: u8 = 0x57;
/// CTRL_REG4_A value: block data update, ±4 g, high resolution.
pub const CTRL4_BDU_4G_HR: u8 = 0x98;
/// Sub-address bit for a multi-byte read (auto-increment).
const AUTO_INCREMENT: u8 = 0x80;

/// Which accelerometer the board has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelKind {
    /// ST LSM303DLHC (boards up to rev. C).
    Lsm303dlhc,
    /// ST LSM303AGR (rev. D and later).
    Lsm303agr,
}

/// An accelerometer error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelError<E> {
    /// Nothing acknowledged at 0x19.
    NotAnswering(E),
    /// A transfer after detection failed.
    I2c(E),
    /// Something answered, but neither as an LSM303AGR nor as an LSM303DLHC.
    UnknownDevice {
        /// What WHO_AM_I_A (0x0F) read.
        who_am_i: u8,
    },
}

/// The accelerometer driver.
#[derive(Debug)]
pub struct Accel<I2C> {
    i2c: I2C,
    kind: AccelKind,
}

impl<I2C: I2c> Accel<I2C> {
    /// Detects the chip and sets 100 Hz, ±4 g, high resolution.
    pub fn new(mut i2c: I2C) -> Result<Accel<I2C>, AccelError<I2C::Error>> {
        let mut who_am_i = [0u8; 1];
        i2c.write_read(ACCEL_ADDRESS, &[REG_WHO_AM_I_A], &mut who_am_i)
            .map_err(AccelError::NotAnswering)?;
        let who_am_i = who_am_i[0];
        let kind = if who_am_i == AGR_WHO_AM_I {
            AccelKind::Lsm303agr
        } else {
            let mut id = [0u8; 3];
            let dlhc =
                i2c.write_read(MAG_ADDRESS, &[REG_IRA_M], &mut id).is_ok() && id == DLHC_MAG_ID;
            if !dlhc {
                return Err(AccelError::UnknownDevice { who_am_i });
            }
            AccelKind::Lsm303dlhc
        };
        i2c.write(ACCEL_ADDRESS, &[REG_CTRL1_A, CTRL1_100HZ_XYZ])
            .map_err(AccelError::I2c)?;
        i2c.write(ACCEL_ADDRESS, &[REG_CTRL4_A, CTRL4_BDU_4G_HR])
            .map_err(AccelError::I2c)?;
        Ok(Accel { i2c, kind })
    }

    /// The detected chip.
    pub fn kind(&self) -> AccelKind {
        self.kind
    }

    /// The raw output registers (x, y, z), 12-bit left-justified \[counts × 16\].
    pub fn read_raw(&mut self) -> Result<[i16; 3], I2C::Error> {
        let mut bytes = [0u8; 6];
        self.i2c
            .write_read(ACCEL_ADDRESS, &[REG_OUT_X_L_A | AUTO_INCREMENT], &mut bytes)?;
        Ok([
            i16::from_le_bytes([bytes[0], bytes[1]]),
            i16::from_le_bytes([bytes[2], bytes[3]]),
            i16::from_le_bytes([bytes[4], bytes[5]]),
        ])
    }

    /// The specific force (x, y, z) in the sensor's axes \[m/s²\].
    pub fn read_m_s2(&mut self) -> Result<[f32; 3], I2C::Error> {
        Ok(accel_m_s2(
            self.read_raw()?,
            self.kind == AccelKind::Lsm303agr,
        ))
    }

    /// Gives the I2C bus back.
    pub fn release(self) -> I2C {
        self.i2c
    }
}

#[cfg(test)]
mod tests {
    use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
    use embedded_hal_mock::eh1::i2c::{Mock, Transaction};

    use super::*;

    fn configure() -> Vec<Transaction> {
        vec![
            Transaction::write(0x19, vec![0x20, 0x57]),
            Transaction::write(0x19, vec![0x23, 0x98]),
        ]
    }

    #[test]
    fn an_lsm303agr_is_detected_by_who_am_i_and_read_in_m_s2() {
        let mut expectations = vec![Transaction::write_read(0x19, vec![0x0F], vec![0x33])];
        expectations.extend(configure());
        // z = 513 counts << 4 = 0x2010 (≈ 1 g at 1.95 mg per count).
        expectations.push(Transaction::write_read(
            0x19,
            vec![0xA8],
            vec![0x00, 0x00, 0x00, 0x00, 0x10, 0x20],
        ));
        let mut i2c = Mock::new(&expectations);
        let mut accel = Accel::new(&mut i2c).unwrap();
        assert_eq!(accel.kind(), AccelKind::Lsm303agr);
        let a = accel.read_m_s2().unwrap();
        // Tolerance: one f32 product.
        assert!((a[2] - 513.0 * 1.95e-3 * 9.806_65).abs() < 1e-5, "{a:?}");
        drop(accel);
        i2c.done();
    }

    #[test]
    fn an_lsm303dlhc_is_recognised_by_its_magnetometer() {
        let mut expectations = vec![
            Transaction::write_read(0x19, vec![0x0F], vec![0x00]),
            Transaction::write_read(0x1E, vec![0x0A], b"H43".to_vec()),
        ];
        expectations.extend(configure());
        let mut i2c = Mock::new(&expectations);
        let accel = Accel::new(&mut i2c).unwrap();
        assert_eq!(accel.kind(), AccelKind::Lsm303dlhc);
        drop(accel);
        i2c.done();
    }

    #[test]
    fn no_acknowledge_at_0x19_is_not_answering() {
        let nack = ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address);
        let mut i2c =
            Mock::new(&[Transaction::write_read(0x19, vec![0x0F], vec![0x00]).with_error(nack)]);
        assert_eq!(
            Accel::new(&mut i2c).unwrap_err(),
            AccelError::NotAnswering(nack)
        );
        i2c.done();
    }

    #[test]
    fn another_chip_at_0x19_is_an_unknown_device() {
        let mut i2c = Mock::new(&[
            Transaction::write_read(0x19, vec![0x0F], vec![0x44]),
            Transaction::write_read(0x1E, vec![0x0A], b"XYZ".to_vec()),
        ]);
        assert_eq!(
            Accel::new(&mut i2c).unwrap_err(),
            AccelError::UnknownDevice { who_am_i: 0x44 }
        );
        i2c.done();
    }
}
