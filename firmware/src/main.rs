//! QuadLab firmware for the STM32F3Discovery (STM32F303VCT6, 72 MHz): the
//! paper's three FreeRTOS tasks on embassy, around the core vehicle program.
//!
//! `main` only wires peripherals and spawns tasks; the tasks move bytes,
//! samples and pulses, and talk through embassy `Channel`/`Signal`/`Watch`/
//! `Pipe`; every decision is made by `quadlab-core`'s `Vehicle` or by the
//! host-tested modules of the `quadlab_firmware` library.
//!
//! | task            | paper   | period             | does |
//! |-----------------|---------|--------------------|------|
//! | `link_rx_task`  | Task 1  | ≤ 0.5 s (or a USB packet) | USB CDC packets → [`RX`]; DTR → [`PORT_OPEN`] |
//! | `sensor_task`   | Task 2  | 10 ms              | gyro + accel → calibration offsets → [`SAMPLE`] |
//! | `sonar_task`    | Task 2  | 60 ms              | HC-SR04 trigger, echo by TIM3 input capture → [`RANGE`] |
//! | `control_task`  | Task 3  | each sample (≤ 20 ms) | `Vehicle::on_bytes` + `Vehicle::tick` → ESC pulses; outbox → [`TX`] |
//! | `telemetry_task`| —       | as bytes come (100 Hz) | [`TX`] → USB CDC packets, ZLP after a full last packet |
//! | `led_task`      | —       | 50 ms              | [`LED`] → the 8 user LEDs |
//! | `usb_task`      | —       | —                  | the USB device stack |
#![no_std]
#![no_main]
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use defmt_rtt as _;
use embassy_executor::Spawner;
use embassy_stm32::gpio::{Level, Output, OutputType, Pull, Speed};
use embassy_stm32::i2c::{self, I2c};
use embassy_stm32::mode::Blocking;
use embassy_stm32::peripherals::{TIM3, TIM4, USB};
use embassy_stm32::spi::{self, Spi};
use embassy_stm32::time::{hz, khz, mhz};
use embassy_stm32::timer::Channel as TimerChannel;
use embassy_stm32::timer::input_capture::{CapturePin, InputCapture};
use embassy_stm32::timer::low_level::CountingMode;
use embassy_stm32::timer::simple_pwm::{PwmPin, SimplePwm};
use embassy_stm32::{Config, bind_interrupts, timer, usb};
use embassy_sync::blocking_mutex::raw::ThreadModeRawMutex;
use embassy_sync::channel::Channel;
use embassy_sync::pipe::Pipe;
use embassy_sync::signal::Signal;
use embassy_sync::watch::Watch;
use embassy_time::{Duration, Instant, Ticker, Timer, with_timeout};
use embassy_usb::class::cdc_acm::{CdcAcmClass, ControlChanged, Receiver, Sender, State};
use embassy_usb::driver::EndpointError;
use embassy_usb::{Builder, UsbDevice};
use quadlab_firmware::accel::{Accel, AccelError};
use quadlab_firmware::calibration::{
    CalibrationConfig, CalibrationStatus, GyroCalibrator, apply_offsets,
};
use quadlab_firmware::glue::{
    self, CONTROL_PERIOD_MS, Fault, LINK_CHECK_PERIOD_MS, RxChunk, SensorSample, USB_PACKET_LEN,
};
use quadlab_firmware::gyro::{CsDevice, Gyro, GyroError};
use quadlab_firmware::led::{self, LedState};
use quadlab_firmware::pulse::{self, EscRate, MIN_PULSE_US};
use quadlab_firmware::sonar::{self, Echo, SonarConfig};
use quadlab_firmware::units::{GyroRange, Mounting};
use static_cell::StaticCell;

bind_interrupts!(struct Irqs {
    USB_LP_CAN_RX0 => usb::InterruptHandler<USB>;
    TIM3 => timer::CaptureCompareInterruptHandler<TIM3>;
});

/// USB vendor id: STMicroelectronics (0x0483).
const USB_VID: u16 = 0x0483;
/// USB product id: ST's "STM32 Virtual COM Port" CDC id (0x5740).
const USB_PID: u16 = 0x5740;

/// The ESC frame rate (feature `esc-400hz` selects 400 Hz).
#[cfg(feature = "esc-400hz")]
const ESC_RATE: EscRate = EscRate::Hz400;
/// The ESC frame rate (feature `esc-400hz` selects 400 Hz).
#[cfg(not(feature = "esc-400hz"))]
const ESC_RATE: EscRate = EscRate::Hz50;

/// The gyro's full scale.
const GYRO_RANGE: GyroRange = GyroRange::Dps500;
/// Gyro axes → body axes (see `units::Mounting`; unverified on a board).
const GYRO_MOUNTING: Mounting = Mounting::IDENTITY;
/// Accelerometer axes → body axes (unverified on a board).
const ACCEL_MOUNTING: Mounting = Mounting::IDENTITY;
/// Consecutive failed sensor reads after which the sensors count as lost.
const MAX_READ_FAILURES: u8 = 10;
/// How often a latched fault is repeated as a text report \[µs\].
const FAULT_REPORT_PERIOD_US: u64 = 1_000_000;

type UsbDriver = usb::Driver<'static, USB>;
type GyroSpi = CsDevice<Spi<'static, Blocking, spi::mode::Master>, Output<'static>>;
type AccelI2c = I2c<'static, Blocking, i2c::Master>;

/// Link task → control task: received USB packets.
static RX: Channel<ThreadModeRawMutex, RxChunk, 8> = Channel::new();
/// Sensor task → control task: the latest sample (one per 10 ms).
static SAMPLE: Signal<ThreadModeRawMutex, SensorSample> = Signal::new();
/// Sonar task → sensor task: the latest HC-SR04 range \[m\].
static RANGE: Signal<ThreadModeRawMutex, f32> = Signal::new();
/// Control task → telemetry task: framed reports (telemetry, answers).
static TX: Pipe<ThreadModeRawMutex, 1024> = Pipe::new();
/// Link task → control task: whether the host has the port open (DTR).
static PORT_OPEN: Watch<ThreadModeRawMutex, bool, 1> = Watch::new();
/// Sensor task → control task: calibrating, and any fault.
static SENSOR_STATUS: Watch<ThreadModeRawMutex, SensorStatus, 1> = Watch::new();
/// Control task → LED task: what to show.
static LED: Watch<ThreadModeRawMutex, LedState, 1> = Watch::new();

/// What the sensor task reports besides samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct SensorStatus {
    /// Gyro calibration in progress.
    calibrating: bool,
    /// A latched sensor fault.
    fault: Option<Fault>,
}

/// The board's clocks: HSE 8 MHz in bypass (the ST-LINK's MCO), PLL × 9 =
/// 72 MHz, AHB ÷1, APB1 ÷2 (36 MHz), APB2 ÷1; the USB clock is 72 / 1.5 =
/// 48 MHz (embassy picks the ÷1.5 prescaler).
fn clock_config() -> Config {
    use embassy_stm32::rcc::{
        AHBPrescaler, APBPrescaler, Hse, HseMode, Pll, PllMul, PllPreDiv, PllSource, Sysclk,
    };
    let mut config = Config::default();
    config.rcc.hse = Some(Hse {
        freq: mhz(8),
        mode: HseMode::Bypass,
    });
    config.rcc.pll = Some(Pll {
        src: PllSource::HSE,
        prediv: PllPreDiv::DIV1,
        mul: PllMul::MUL9,
    });
    config.rcc.sys = Sysclk::PLL1_P;
    config.rcc.ahb_pre = AHBPrescaler::DIV1;
    config.rcc.apb1_pre = APBPrescaler::DIV2;
    config.rcc.apb2_pre = APBPrescaler::DIV1;
    config
}

/// Spawns a task; a task that cannot be spawned halts the board.
macro_rules! spawn {
    ($spawner:expr, $task:expr) => {
        match $task {
            Ok(token) => $spawner.spawn(token),
            Err(_) => halt(),
        }
    };
}

/// Wires the peripherals and spawns the tasks.
#[embassy_executor::main]
async fn main(spawner: Spawner) {
    let mut p = embassy_stm32::init(clock_config());
    defmt::info!("{}", glue::FIRMWARE_VERSION);

    // ESC outputs first: TIM4 CH1–CH4 on PD12–PD15. The compare values are
    // the minimum pulse before the channels are enabled.
    let mut esc = SimplePwm::new(
        p.TIM4,
        Some(PwmPin::new(p.PD12, OutputType::PushPull)),
        Some(PwmPin::new(p.PD13, OutputType::PushPull)),
        Some(PwmPin::new(p.PD14, OutputType::PushPull)),
        Some(PwmPin::new(p.PD15, OutputType::PushPull)),
        hz(ESC_RATE.hz()),
        CountingMode::EdgeAlignedUp,
    );
    write_pulses(&mut esc, [MIN_PULSE_US; 4]);
    esc.ch1().enable();
    esc.ch2().enable();
    esc.ch3().enable();
    esc.ch4().enable();

    // LEDs LD3–LD10 on PE8–PE15, all on while booting.
    let leds = [
        Output::new(p.PE8, Level::High, Speed::Low),
        Output::new(p.PE9, Level::High, Speed::Low),
        Output::new(p.PE10, Level::High, Speed::Low),
        Output::new(p.PE11, Level::High, Speed::Low),
        Output::new(p.PE12, Level::High, Speed::Low),
        Output::new(p.PE13, Level::High, Speed::Low),
        Output::new(p.PE14, Level::High, Speed::Low),
        Output::new(p.PE15, Level::High, Speed::Low),
    ];
    LED.sender().send(LedState::Booting);

    // Gyro: SPI1 (PA5 SCK, PA7 MOSI, PA6 MISO), mode 3, 4.5 MHz; CS on PE3.
    let mut spi_config = spi::Config::default();
    spi_config.mode = spi::MODE_3;
    spi_config.frequency = khz(4500);
    let spi_bus = Spi::new_blocking(p.SPI1, p.PA5, p.PA7, p.PA6, spi_config);
    let cs = Output::new(p.PE3, Level::High, Speed::High);
    let gyro_spi = CsDevice::new(spi_bus, cs);

    // Accelerometer: I2C1 (PB6 SCL, PB7 SDA), 400 kHz, the board's pull-ups.
    let mut i2c_config = i2c::Config::default();
    i2c_config.frequency = khz(400);
    let accel_i2c = I2c::new_blocking(p.I2C1, p.PB6, p.PB7, i2c_config);

    // HC-SR04: trigger on PC7, echo on PC6 = TIM3 CH1 (5 V tolerant pin;
    // still use a divider), 1 MHz capture clock.
    let trigger = Output::new(p.PC7, Level::Low, Speed::Low);
    let capture = InputCapture::new(
        p.TIM3,
        Some(CapturePin::new(p.PC6, Pull::Down)),
        None,
        None,
        None,
        Irqs,
        mhz(1),
        CountingMode::EdgeAlignedUp,
    );

    // USB: the Discovery's fixed 1.5 kΩ pull-up on D+ — drive PA12 low for
    // 10 ms so that the host sees a disconnect and enumerates afresh.
    {
        let _dp_low = Output::new(p.PA12.reborrow(), Level::Low, Speed::Low);
        Timer::after_millis(10).await;
    }
    let driver = usb::Driver::new(p.USB, Irqs, p.PA12, p.PA11);
    let mut usb_config = embassy_usb::Config::new(USB_VID, USB_PID);
    usb_config.manufacturer = Some("QuadLab");
    usb_config.product = Some("QuadLab F3Discovery");
    // WebSerial remembers a granted port (Linux, macOS) only with a serial number.
    usb_config.serial_number = Some(embassy_stm32::uid::uid_hex());
    usb_config.max_power = 100;
    usb_config.max_packet_size_0 = 64;

    static CONFIG_DESCRIPTOR: StaticCell<[u8; 256]> = StaticCell::new();
    static BOS_DESCRIPTOR: StaticCell<[u8; 256]> = StaticCell::new();
    static CONTROL_BUF: StaticCell<[u8; 64]> = StaticCell::new();
    static CDC_STATE: StaticCell<State<'static>> = StaticCell::new();
    let mut builder = Builder::new(
        driver,
        usb_config,
        CONFIG_DESCRIPTOR.init([0; 256]),
        BOS_DESCRIPTOR.init([0; 256]),
        &mut [],
        CONTROL_BUF.init([0; 64]),
    );
    let class = CdcAcmClass::new(
        &mut builder,
        CDC_STATE.init(State::new()),
        USB_PACKET_LEN as u16,
    );
    let usb_device = builder.build();
    let (sender, receiver, control) = class.split_with_control();

    spawn!(spawner, usb_task(usb_device));
    spawn!(spawner, led_task(leds));
    spawn!(spawner, link_rx_task(receiver, control));
    spawn!(spawner, telemetry_task(sender));
    spawn!(spawner, sensor_task(gyro_spi, accel_i2c));
    spawn!(spawner, sonar_task(trigger, capture));
    spawn!(spawner, control_task(esc));
}

/// A task could not be spawned (its pool is full: a wiring bug). The ESC
/// pins go low and the core stops.
fn halt() -> ! {
    esc_pins_low();
    loop {
        cortex_m::asm::wfi();
    }
}

/// Sets the four ESC compare values for `pulses_us` \[µs\].
fn write_pulses(esc: &mut SimplePwm<'static, TIM4>, pulses_us: [u16; 4]) {
    let max_duty = esc.max_duty_cycle();
    let duty = pulses_us.map(|us| pulse::duty_for_pulse(us, ESC_RATE, max_duty));
    esc.ch1().set_duty_cycle(duty[0]);
    esc.ch2().set_duty_cycle(duty[1]);
    esc.ch3().set_duty_cycle(duty[2]);
    esc.ch4().set_duty_cycle(duty[3]);
}

/// Runs the USB device stack.
#[embassy_executor::task]
async fn usb_task(mut device: UsbDevice<'static, UsbDriver>) -> ! {
    device.run().await
}

/// Task 1: USB packets → the control task; the port's DTR → [`PORT_OPEN`].
/// Wakes at least every 0.5 s to look at the link again. The heartbeat
/// deadline itself is the core supervisor's, checked on every vehicle tick.
#[embassy_executor::task]
async fn link_rx_task(mut rx: Receiver<'static, UsbDriver>, control: ControlChanged<'static>) -> ! {
    let port = PORT_OPEN.sender();
    let mut buf = [0u8; USB_PACKET_LEN];
    loop {
        port.send(false);
        rx.wait_connection().await;
        loop {
            port.send(control.dtr());
            match with_timeout(
                Duration::from_millis(LINK_CHECK_PERIOD_MS),
                rx.read_packet(&mut buf),
            )
            .await
            {
                Ok(Ok(n)) => RX.send(RxChunk::new(buf.get(..n).unwrap_or(&[]))).await,
                Ok(Err(EndpointError::BufferOverflow)) => {}
                Ok(Err(EndpointError::Disabled)) => break,
                Err(_) => {}
            }
        }
    }
}

/// Telemetry (100 Hz, the vehicle's reports): [`TX`] → 64-byte CDC
/// packets, with a zero-length packet after a full last packet.
#[embassy_executor::task]
async fn telemetry_task(mut tx: Sender<'static, UsbDriver>) -> ! {
    let mut buf = [0u8; USB_PACKET_LEN];
    loop {
        tx.wait_connection().await;
        loop {
            let n = TX.read(&mut buf).await;
            let n = glue::next_packet_len(n);
            if tx.write_packet(buf.get(..n).unwrap_or(&[])).await.is_err() {
                break;
            }
            if glue::needs_zlp(n, !TX.is_empty()) && tx.write_packet(&[]).await.is_err() {
                break;
            }
        }
    }
}

/// Task 2: detects the sensors, calibrates the gyro, then every 10 ms
/// reads gyro and accelerometer, removes the offsets and signals a sample
/// (with the latest HC-SR04 range). The complementary filter is the core
/// stabilizer's estimator stage, run on this sample by `Vehicle::tick`.
#[embassy_executor::task]
async fn sensor_task(gyro_spi: GyroSpi, accel_i2c: AccelI2c) -> ! {
    let status = SENSOR_STATUS.sender();
    let fault = |f: Fault| SensorStatus {
        calibrating: false,
        fault: Some(f),
    };
    let mut gyro = match Gyro::new(gyro_spi, GYRO_RANGE) {
        Ok(g) => g,
        Err(GyroError::UnknownDevice { who_am_i }) => {
            status.send(fault(Fault::GyroUnknown { who_am_i }));
            idle().await
        }
        Err(GyroError::Spi(_)) => {
            status.send(fault(Fault::GyroBus));
            idle().await
        }
    };
    let mut accel = match Accel::new(accel_i2c) {
        Ok(a) => a,
        Err(AccelError::UnknownDevice { who_am_i }) => {
            status.send(fault(Fault::AccelUnknown { who_am_i }));
            idle().await
        }
        Err(AccelError::NotAnswering(_) | AccelError::I2c(_)) => {
            status.send(fault(Fault::AccelNotAnswering));
            idle().await
        }
    };

    let mut ticker = Ticker::every(Duration::from_millis(CONTROL_PERIOD_MS));
    status.send(SensorStatus {
        calibrating: true,
        fault: None,
    });
    let mut calibrator = GyroCalibrator::new(CalibrationConfig::default());
    let offsets_rad_s = loop {
        ticker.next().await;
        let Ok(rate) = gyro.read_rad_s() else {
            continue;
        };
        match calibrator.push(GYRO_MOUNTING.to_body(rate)) {
            CalibrationStatus::Done { offsets_rad_s } => break offsets_rad_s,
            CalibrationStatus::Failed => {
                status.send(fault(Fault::CalibrationFailed));
                idle().await
            }
            CalibrationStatus::Retrying { .. } | CalibrationStatus::Collecting { .. } => {}
        }
    };
    status.send(SensorStatus {
        calibrating: false,
        fault: None,
    });

    let mut failures = 0u8;
    loop {
        ticker.next().await;
        let sample = match (gyro.read_rad_s(), accel.read_m_s2()) {
            (Ok(rate), Ok(accel_m_s2)) => {
                failures = 0;
                SensorSample {
                    fresh: true,
                    gyro_rad_s: apply_offsets(GYRO_MOUNTING.to_body(rate), offsets_rad_s),
                    accel_m_s2: ACCEL_MOUNTING.to_body(accel_m_s2),
                    range_m: RANGE.try_take(),
                }
            }
            _ => {
                failures = failures.saturating_add(1);
                if failures == MAX_READ_FAILURES {
                    status.send(fault(Fault::SensorLost));
                }
                SensorSample::default()
            }
        };
        SAMPLE.signal(sample);
    }
}

/// Waits forever (a task whose hardware is missing).
async fn idle() -> ! {
    loop {
        Timer::after_secs(3600).await;
    }
}

/// HC-SR04: a 10 µs trigger every 60 ms; the echo is timed by TIM3 CH1
/// input capture at 1 MHz, with a timeout. A missed edge can only time
/// out, never give a wrong range.
#[embassy_executor::task]
async fn sonar_task(mut trigger: Output<'static>, mut capture: InputCapture<'static, TIM3>) -> ! {
    let config = SonarConfig::default();
    let mut ticker = Ticker::every(Duration::from_millis(u64::from(config.period_ms)));
    loop {
        ticker.next().await;
        trigger.set_high();
        embassy_time::block_for(Duration::from_micros(u64::from(config.trigger_us)));
        trigger.set_low();
        let width = with_timeout(Duration::from_micros(u64::from(config.timeout_us)), async {
            let rise = capture.wait_for_rising_edge(TimerChannel::Ch1).await;
            let fall = capture.wait_for_falling_edge(TimerChannel::Ch1).await;
            sonar::echo_width_us(rise, fall, 1_000_000)
        })
        .await
        .ok();
        let echo = sonar::classify(&config, width);
        if let Echo::Range(range_m) = echo {
            RANGE.signal(range_m);
        }
    }
}

/// Task 3: once per sensor sample (or after 20 ms without one, as a stale
/// sample): the link's bytes into `Vehicle::on_bytes`, one `Vehicle::tick`,
/// the ESC pulses (minimum unless armed and fault-free), the outbox into
/// [`TX`] while the port is open, and the LED state.
#[embassy_executor::task]
async fn control_task(mut esc: SimplePwm<'static, TIM4>) -> ! {
    let Ok(mut vehicle) = glue::board_vehicle() else {
        // A set-up bug: keep the motors at minimum and show a fault.
        LED.sender().send(LedState::Fault);
        idle().await
    };
    let start = Instant::now();
    let mut last_fault_report_us = 0u64;
    loop {
        let sample = with_timeout(Duration::from_millis(2 * CONTROL_PERIOD_MS), SAMPLE.wait())
            .await
            .ok();
        let now_us = Instant::now().duration_since(start).as_micros();
        let now_s = glue::now_s(now_us);
        while let Ok(chunk) = RX.try_receive() {
            vehicle.on_bytes(now_s, chunk.as_slice());
        }
        let commands = vehicle.tick(now_s, &glue::sensor_data(sample.as_ref()));
        let status = SENSOR_STATUS.try_get().unwrap_or(SensorStatus {
            calibrating: false,
            fault: None,
        });
        let allowed = vehicle.armed() && status.fault.is_none();
        write_pulses(
            &mut esc,
            pulse::motor_pulses_us(allowed, &commands.commands_pct),
        );

        if let Some(f) = status.fault
            && now_us >= last_fault_report_us + FAULT_REPORT_PERIOD_US
        {
            last_fault_report_us = now_us;
            vehicle.outbox_mut().push(&glue::fault_report(f));
        }
        if PORT_OPEN.try_get().unwrap_or(false) {
            let written = TX.try_write(vehicle.outbox_mut().pending()).unwrap_or(0);
            vehicle.outbox_mut().consume(written);
        } else {
            vehicle.outbox_mut().clear();
        }
        LED.sender().send(glue::led_state(
            vehicle.mode(),
            status.calibrating,
            status.fault,
        ));
    }
}

/// Shows [`LED`]'s state on the 8 user LEDs, updated every 50 ms.
#[embassy_executor::task]
async fn led_task(mut leds: [Output<'static>; 8]) -> ! {
    let mut ticker = Ticker::every(Duration::from_millis(50));
    loop {
        ticker.next().await;
        let state = LED.try_get().unwrap_or(LedState::Booting);
        // Microseconds, not `as_millis`: no 64-bit division on the chip.
        let now_ms = (Instant::now().as_micros() as u32) / 1000;
        let bits = led::pattern(state, now_ms);
        for (i, pin) in leds.iter_mut().enumerate() {
            pin.set_level(if bits & (1 << i) != 0 {
                Level::High
            } else {
                Level::Low
            });
        }
    }
}

/// Drives the ESC pins PD12–PD15 low as plain outputs, straight through
/// the registers (safe to call from anywhere: it only writes GPIOD).
fn esc_pins_low() {
    use embassy_stm32::pac;
    let gpiod = pac::GPIOD;
    gpiod.bsrr().write(|w| {
        for pin in 12..16 {
            w.set_br(pin, true);
        }
    });
    gpiod.moder().modify(|w| {
        for pin in 12..16 {
            w.set_moder(pin, pac::gpio::vals::Moder::OUTPUT);
        }
    });
}

/// On a panic the ESC pins go low first (no pulse: the ESCs stop), then the
/// message goes out over defmt, and the core stops.
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    esc_pins_low();
    // Only the location: formatting the message could pull float
    // formatting into the image and could itself fail.
    match info.location() {
        Some(l) => defmt::error!("panic at {}:{}", l.file(), l.line()),
        None => defmt::error!("panic"),
    }
    loop {
        cortex_m::asm::wfi();
    }
}
