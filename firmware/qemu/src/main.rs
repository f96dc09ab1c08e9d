//! The firmware's control path on the Cortex-M4F instruction set (hardware
//! floats, `thumbv7em-none-eabihf`) under QEMU's `mps2-an386`, with
//! semihosting for output and exit status:
//!
//! 1. runs the golden run of `quadlab_firmware::golden` (the board's
//!    vehicle program: protocol decode, vehicle tick with the complementary
//!    filter, PID and mixer, telemetry encoding) and checks its digest
//!    against the host's ([`GOLDEN_DIGEST`]);
//! 2. counts instructions per control step. QEMU does not model the DWT
//!    cycle counter (the program shows what CYCCNT reads), so it runs with
//!    `-icount shift=0` — the virtual clock advances 1 ns per executed
//!    instruction — and reads SysTick, which counts that clock (25 MHz on
//!    this board: one tick per 40 instructions). A loop of known length
//!    calibrates instructions per tick first.
//!
//! Exit status 0 if the digest matches, 1 otherwise.
#![no_std]
#![no_main]

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{DWT, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use quadlab_firmware::golden::{GOLDEN_DIGEST, GOLDEN_STEPS, Golden};

/// The SysTick counter's range (24 bits).
const SYST_MASK: u32 = 0x00FF_FFFF;
/// Iterations of the calibration loop (2 instructions each).
const CALIBRATION_ITERATIONS: u32 = 1_000_000;
/// The board's clock \[Hz\] for the CPU-load figure.
const CHIP_HZ: f64 = 72e6;
/// The control period \[s\].
const PERIOD_S: f64 = 0.01;

/// SysTick ticks spent in `f` (SysTick counts down; `f` must take fewer
/// than 2²⁴ ticks, some 670 M instructions).
fn ticks<F: FnMut()>(mut f: F) -> u32 {
    let before = SYST::get_current();
    f();
    let after = SYST::get_current();
    before.wrapping_sub(after) & SYST_MASK
}

/// A loop of exactly 2 instructions per iteration (`subs`, `bne`).
#[inline(never)]
fn known_loop(n: u32) {
    let mut left = n;
    // SAFETY: register-only arithmetic and a local branch.
    unsafe {
        core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) left, options(nomem, nostack));
    }
    let _ = left;
}

#[entry]
fn main() -> ! {
    let Some(mut p) = cortex_m::Peripherals::take() else {
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    };
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(SYST_MASK);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    p.DCB.enable_trace();
    p.DWT.enable_cycle_counter();

    let cyc_before = DWT::cycle_count();
    let calib_ticks = ticks(|| known_loop(CALIBRATION_ITERATIONS));
    let cyc_after = DWT::cycle_count();
    let calib_insns = 2.0 * f64::from(CALIBRATION_ITERATIONS);
    let insns_per_tick = if calib_ticks > 0 {
        calib_insns / f64::from(calib_ticks)
    } else {
        0.0
    };
    hprintln!(
        "qemu: DWT CYCCNT over {} instructions: {} (0 = not modelled)",
        calib_insns as u64,
        cyc_after.wrapping_sub(cyc_before)
    );
    hprintln!(
        "qemu: SysTick calibration: {} ticks, {} instructions per tick",
        calib_ticks,
        insns_per_tick
    );

    let Ok(mut golden) = Golden::new() else {
        hprintln!("qemu: FAIL: the board vehicle could not be built");
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    };
    let mut total_ticks = 0u64;
    let mut max_ticks = 0u32;
    for _ in 0..GOLDEN_STEPS {
        let t = ticks(|| golden.step());
        total_ticks += u64::from(t);
        max_ticks = max_ticks.max(t);
    }
    let mean_insns = total_ticks as f64 * insns_per_tick / f64::from(GOLDEN_STEPS);
    let max_insns = f64::from(max_ticks) * insns_per_tick;
    let load_pct = 100.0 * mean_insns / (CHIP_HZ * PERIOD_S);
    let max_load_pct = 100.0 * max_insns / (CHIP_HZ * PERIOD_S);
    hprintln!(
        "qemu: instructions per control step: mean {} max {} over {} steps",
        mean_insns as u64,
        max_insns as u64,
        GOLDEN_STEPS
    );
    hprintln!(
        "qemu: 10 ms loop at 72 MHz, 1 instruction per cycle: {}% mean, {}% max",
        load_pct as f32,
        max_load_pct as f32
    );
    let digest = golden.digest();
    hprintln!(
        "qemu: digest {:#018x}, host {:#018x}",
        digest,
        GOLDEN_DIGEST
    );
    if digest == GOLDEN_DIGEST {
        hprintln!("qemu: PASS: the Cortex-M4F outputs equal the host's");
        debug::exit(debug::EXIT_SUCCESS);
    } else {
        hprintln!("qemu: FAIL: the Cortex-M4F outputs differ from the host's");
        debug::exit(debug::EXIT_FAILURE);
    }
    loop {}
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("qemu: panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
