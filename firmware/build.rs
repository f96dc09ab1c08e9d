//! Linker arguments for the chip binary (embassy's `examples/stm32f3/build.rs`):
//! `link.x` from cortex-m-rt (with the `memory.x` embassy-stm32 generates
//! for the STM32F303VC, `memory-x` feature) and `defmt.x`. Nothing for the host.

fn main() {
    let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if target_os == "none" {
        println!("cargo:rustc-link-arg-bins=--nmagic");
        println!("cargo:rustc-link-arg-bins=-Tlink.x");
        println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
        // Identical code folding: generic copies that compile to the same
        // machine code are kept once (flash budget).
        println!("cargo:rustc-link-arg-bins=--icf=all");
    }
}
