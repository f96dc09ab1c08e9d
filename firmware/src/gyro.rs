//! L3GD20 (older F3Discovery boards) and I3G4250D (newer ones) gyro on an
//! embedded-hal 1.0 [`SpiDevice`] (SPI1, CS on PE3, mode 3, ≤ 10 MHz).
//! The two share their register map; WHO_AM_I tells them apart. A chip that
//! does not answer reads as 0x00 or 0xFF and is reported as
//! [`GyroError::UnknownDevice`], like any unexpected WHO_AM_I.

use embedded_hal::spi::{Operation, SpiDevice};

use crate::units::{GyroRange, gyro_rad_s};

/// WHO_AM_I register address.
pub const REG_WHO_AM_I: u8 = 0x0F;
/// CTRL_REG1: output data rate, bandwidth, power, axes.
pub const REG_CTRL1: u8 = 0x20;
/// CTRL_REG4: block data update, full scale.
pub const REG_CTRL4: u8 = 0x23;
/// OUT_X_L, first of the six output registers (x, y, z; low byte first).
pub const REG_OUT_X_L: u8 = 0x28;
/// WHO_AM_I of the L3GD20.
pub const L3GD20_WHO_AM_I: u8 = 0xD4;
/// WHO_AM_I of the I3G4250D.
pub const I3G4250D_WHO_AM_I: u8 = 0xD3;
/// CTRL_REG1 value: data rate 190 Hz (I3G4250D: 200 Hz), 12.5 Hz cut-off,
/// normal mode, x, y, z on.
pub const CTRL1_190HZ_XYZ: u8 = 0x4F;
/// CTRL_REG4 block-data-update bit (the six bytes belong to one sample).
pub const CTRL4_BDU: u8 = 0x80;

/// SPI address byte: read.
const READ: u8 = 0x80;
/// SPI address byte: auto-increment the address (multi-byte read).
const AUTO_INCREMENT: u8 = 0x40;

/// Which gyro the board has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroKind {
    /// ST L3GD20 (boards up to rev. C).
    L3gd20,
    /// ST I3G4250D (rev. D and later).
    I3g4250d,
}

impl GyroKind {
    /// The kind with WHO_AM_I `who_am_i`, if known.
    pub fn from_who_am_i(who_am_i: u8) -> Option<GyroKind> {
        match who_am_i {
            L3GD20_WHO_AM_I => Some(GyroKind::L3gd20),
            I3G4250D_WHO_AM_I => Some(GyroKind::I3g4250d),
            _ => None,
        }
    }
}

/// A gyro error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroError<E> {
    /// The SPI transfer failed.
    Spi(E),
    /// WHO_AM_I was neither the L3GD20's nor the I3G4250D's (0x00 or 0xFF:
    /// no chip answering).
    UnknownDevice {
        /// The value read.
        who_am_i: u8,
    },
}

/// The gyro driver.
#[derive(Debug)]
pub struct Gyro<SPI> {
    spi: SPI,
    kind: GyroKind,
    range: GyroRange,
}

fn read_register<SPI: SpiDevice>(spi: &mut SPI, register: u8) -> Result<u8, SPI::Error> {
    let mut value = [0u8; 1];
    spi.transaction(&mut [
        Operation::Write(&[READ | register]),
        Operation::Read(&mut value),
    ])?;
    Ok(value[0])
}

fn write_register<SPI: SpiDevice>(
    spi: &mut SPI,
    register: u8,
    value: u8,
) -> Result<(), SPI::Error> {
    spi.write(&[register, value])
}

impl<SPI: SpiDevice> Gyro<SPI> {
    /// Reads WHO_AM_I, then (for a known chip) sets 190 Hz, x/y/z on,
    /// block data update and `range`.
    pub fn new(mut spi: SPI, range: GyroRange) -> Result<Gyro<SPI>, GyroError<SPI::Error>> {
        let who_am_i = read_register(&mut spi, REG_WHO_AM_I).map_err(GyroError::Spi)?;
        let kind =
            GyroKind::from_who_am_i(who_am_i).ok_or(GyroError::UnknownDevice { who_am_i })?;
        write_register(&mut spi, REG_CTRL1, CTRL1_190HZ_XYZ).map_err(GyroError::Spi)?;
        write_register(&mut spi, REG_CTRL4, CTRL4_BDU | range.ctrl_reg4_fs_bits())
            .map_err(GyroError::Spi)?;
        Ok(Gyro { spi, kind, range })
    }

    /// The detected chip.
    pub fn kind(&self) -> GyroKind {
        self.kind
    }

    /// The full scale in use.
    pub fn range(&self) -> GyroRange {
        self.range
    }

    /// The raw output (x, y, z) \[counts\].
    pub fn read_raw(&mut self) -> Result<[i16; 3], SPI::Error> {
        let mut bytes = [0u8; 6];
        self.spi.transaction(&mut [
            Operation::Write(&[READ | AUTO_INCREMENT | REG_OUT_X_L]),
            Operation::Read(&mut bytes),
        ])?;
        Ok([
            i16::from_le_bytes([bytes[0], bytes[1]]),
            i16::from_le_bytes([bytes[2], bytes[3]]),
            i16::from_le_bytes([bytes[4], bytes[5]]),
        ])
    }

    /// The rates (x, y, z) in the sensor's axes \[rad/s\].
    pub fn read_rad_s(&mut self) -> Result<[f32; 3], SPI::Error> {
        Ok(gyro_rad_s(self.read_raw()?, self.range))
    }

    /// Gives the SPI device back.
    pub fn release(self) -> SPI {
        self.spi
    }
}

#[cfg(test)]
mod tests {
    use embedded_hal_mock::eh1::spi::{Mock, Transaction};

    use super::*;

    fn read(register: u8, response: Vec<u8>) -> Vec<Transaction<u8>> {
        vec![
            Transaction::transaction_start(),
            Transaction::write_vec(vec![register]),
            Transaction::read_vec(response),
            Transaction::transaction_end(),
        ]
    }

    fn write(register: u8, value: u8) -> Vec<Transaction<u8>> {
        vec![
            Transaction::transaction_start(),
            Transaction::write_vec(vec![register, value]),
            Transaction::transaction_end(),
        ]
    }

    fn init(who_am_i: u8) -> Vec<Transaction<u8>> {
        let mut t = read(0x8F, vec![who_am_i]);
        t.extend(write(0x20, 0x4F));
        t.extend(write(0x23, 0x90));
        t
    }

    #[test]
    fn an_l3gd20_is_detected_configured_and_read() {
        let mut expectations = init(0xD4);
        // x = 1000, y = -1000, z = 0 counts, low byte first; address 0x28 | read | auto-increment.
        expectations.extend(read(0xE8, vec![0xE8, 0x03, 0x18, 0xFC, 0x00, 0x00]));
        let mut spi = Mock::new(&expectations);
        let mut gyro = Gyro::new(&mut spi, GyroRange::Dps500).unwrap();
        assert_eq!(gyro.kind(), GyroKind::L3gd20);
        let rate = gyro.read_rad_s().unwrap();
        // 17.5 °/s; tolerance: one f32 product.
        assert!((rate[0] - 17.5_f32.to_radians()).abs() < 1e-6, "{rate:?}");
        assert!((rate[1] + 17.5_f32.to_radians()).abs() < 1e-6, "{rate:?}");
        assert_eq!(rate[2], 0.0);
        drop(gyro);
        spi.done();
    }

    #[test]
    fn an_i3g4250d_is_detected_by_its_who_am_i() {
        let mut spi = Mock::new(&init(0xD3));
        let gyro = Gyro::new(&mut spi, GyroRange::Dps500).unwrap();
        assert_eq!(gyro.kind(), GyroKind::I3g4250d);
        drop(gyro);
        spi.done();
    }

    #[test]
    fn a_silent_bus_or_another_chip_is_an_unknown_device_and_nothing_is_written() {
        for who_am_i in [0x00, 0xFF, 0xD7] {
            let mut spi = Mock::new(&read(0x8F, vec![who_am_i]));
            let error = Gyro::new(&mut spi, GyroRange::Dps500).unwrap_err();
            assert_eq!(error, GyroError::UnknownDevice { who_am_i });
            spi.done();
        }
    }
}

/// A chip-select wrapper that makes an exclusive [`SpiBus`] and its CS pin
/// an [`SpiDevice`] (like embedded-hal-bus's `ExclusiveDevice`, without
/// delays, and a few hundred bytes smaller): CS low, the operations, flush,
/// CS high — also when an operation fails.
///
/// [`SpiBus`]: embedded_hal::spi::SpiBus
#[derive(Debug)]
pub struct CsDevice<BUS, CS> {
    bus: BUS,
    cs: CS,
}

impl<BUS, CS> CsDevice<BUS, CS> {
    /// `bus` with chip select `cs` (which must already be high).
    pub fn new(bus: BUS, cs: CS) -> Self {
        CsDevice { bus, cs }
    }
}

/// An error of a [`CsDevice`]: the bus or the pin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsDeviceError<B, P> {
    /// The bus failed.
    Bus(B),
    /// The chip-select pin failed.
    Pin(P),
}

impl<B: embedded_hal::spi::Error, P: core::fmt::Debug> embedded_hal::spi::Error
    for CsDeviceError<B, P>
{
    fn kind(&self) -> embedded_hal::spi::ErrorKind {
        match self {
            CsDeviceError::Bus(b) => b.kind(),
            CsDeviceError::Pin(_) => embedded_hal::spi::ErrorKind::ChipSelectFault,
        }
    }
}

impl<BUS: embedded_hal::spi::ErrorType, CS: embedded_hal::digital::OutputPin>
    embedded_hal::spi::ErrorType for CsDevice<BUS, CS>
{
    type Error = CsDeviceError<BUS::Error, CS::Error>;
}

impl<BUS: embedded_hal::spi::SpiBus, CS: embedded_hal::digital::OutputPin> SpiDevice
    for CsDevice<BUS, CS>
{
    fn transaction(&mut self, operations: &mut [Operation<'_, u8>]) -> Result<(), Self::Error> {
        self.cs.set_low().map_err(CsDeviceError::Pin)?;
        let mut result = Ok(());
        for op in operations.iter_mut() {
            result = match op {
                Operation::Read(buf) => self.bus.read(buf),
                Operation::Write(buf) => self.bus.write(buf),
                Operation::Transfer(read, write) => self.bus.transfer(read, write),
                Operation::TransferInPlace(buf) => self.bus.transfer_in_place(buf),
                // No delay source: a delay operation is skipped (the gyro
                // driver issues none).
                Operation::DelayNs(_) => Ok(()),
            };
            if result.is_err() {
                break;
            }
        }
        let flushed = self.bus.flush();
        let released = self.cs.set_high();
        result.map_err(CsDeviceError::Bus)?;
        flushed.map_err(CsDeviceError::Bus)?;
        released.map_err(CsDeviceError::Pin)
    }
}

#[cfg(test)]
mod cs_device_tests {
    use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as PinTransaction};
    use embedded_hal_mock::eh1::spi::{Mock as BusMock, Transaction};

    use super::*;

    #[test]
    fn a_transaction_is_framed_by_chip_select_low_and_high() {
        let mut bus = BusMock::new(&[
            Transaction::write_vec(vec![0x8F]),
            Transaction::read_vec(vec![0xD4]),
            Transaction::flush(),
        ]);
        let mut cs = PinMock::new(&[
            PinTransaction::set(State::Low),
            PinTransaction::set(State::High),
        ]);
        let mut device = CsDevice::new(&mut bus, &mut cs);
        let mut who = [0u8];
        device
            .transaction(&mut [Operation::Write(&[0x8F]), Operation::Read(&mut who)])
            .unwrap();
        assert_eq!(who, [0xD4]);
        drop(device);
        bus.done();
        cs.done();
    }
}
