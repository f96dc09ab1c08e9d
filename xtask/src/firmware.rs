//! `cargo xtask firmware build | size | flash | test`: the STM32F3Discovery
//! firmware in `firmware/` (its own workspace, built for
//! `thumbv7em-none-eabihf` by its `.cargo/config.toml`).
//!
//! - `build`: release build for the chip; fails on any compiler warning;
//! - `size`: flash (.vector_table + .text + .rodata + .data) and static RAM
//!   (.data + .bss) read from the ELF, against the budgets (96 KiB, 16 KiB);
//! - `flash`: `cargo run --release` (probe-rs, the board on USB);
//! - `test`: the host tests of the hardware-free library, then the QEMU
//!   test (`firmware/qemu/`: golden digest and instructions per step).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use object::{Object, ObjectSection};

/// Flash budget \[bytes\] (issue 13: ≤ 96 KiB).
pub const FLASH_BUDGET: u64 = 96 * 1024;
/// Static RAM budget \[bytes\] (issue 13: .data + .bss ≤ 16 KiB).
pub const RAM_BUDGET: u64 = 16 * 1024;
/// The host target the library's tests run on.
const HOST_TARGET: &str = "x86_64-unknown-linux-gnu";

fn dir() -> PathBuf {
    crate::root().join("firmware")
}

fn elf() -> PathBuf {
    dir().join("target/thumbv7em-none-eabihf/release/quadlab-firmware")
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// Runs `cmd`; its output is printed; fails if it fails or (with
/// `deny_warnings`) if the compiler printed a warning.
fn run_checked(cmd: &mut Command, deny_warnings: bool) -> Result<String> {
    let line = format!("{cmd:?}");
    let out = cmd
        .output()
        .with_context(|| format!("could not start {line}"))?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    eprint!("{stderr}");
    print!("{stdout}");
    if !out.status.success() {
        bail!("{line} failed ({})", out.status);
    }
    if deny_warnings {
        let warnings: Vec<&str> = stderr
            .lines()
            .filter(|l| l.starts_with("warning"))
            .collect();
        if !warnings.is_empty() {
            bail!(
                "{line}: {} warning line(s), the firmware must build without warnings",
                warnings.len()
            );
        }
    }
    Ok(stdout)
}

/// Release build for the chip, zero warnings. The build is forced to
/// recompile the firmware crate itself (touching `src/main.rs`), so that
/// its warnings show even when nothing changed.
pub fn build() -> Result<()> {
    let main = dir().join("src/main.rs");
    let text = std::fs::read(&main).with_context(|| format!("reading {}", main.display()))?;
    std::fs::write(&main, text).with_context(|| format!("touching {}", main.display()))?;
    run_checked(
        cargo().args(["build", "--release"]).current_dir(dir()),
        true,
    )?;
    Ok(())
}

/// Flash and static RAM of the firmware ELF \[bytes\].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// .vector_table + .text + .rodata + .data (its load image).
    pub flash: u64,
    /// .data + .bss.
    pub ram: u64,
}

/// Reads the section sizes of `path`.
pub fn sizes(path: &Path) -> Result<Sizes> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("reading {} (build it first)", path.display()))?;
    let file = object::File::parse(&*bytes).context("parsing the firmware ELF")?;
    let size_of = |name: &str| file.section_by_name(name).map_or(0, |s| s.size());
    let data = size_of(".data");
    Ok(Sizes {
        flash: size_of(".vector_table") + size_of(".text") + size_of(".rodata") + data,
        ram: data + size_of(".bss"),
    })
}

/// Prints the sizes; fails if a budget is exceeded.
pub fn size() -> Result<Sizes> {
    let s = sizes(&elf())?;
    println!(
        "firmware: flash {} B ({:.1} KiB of {} KiB), static RAM {} B ({:.1} KiB of {} KiB)",
        s.flash,
        s.flash as f64 / 1024.0,
        FLASH_BUDGET / 1024,
        s.ram,
        s.ram as f64 / 1024.0,
        RAM_BUDGET / 1024
    );
    if s.flash > FLASH_BUDGET || s.ram > RAM_BUDGET {
        bail!("the firmware exceeds its budget");
    }
    Ok(s)
}

/// Host tests of the library (the chip binary is not built for the host).
pub fn host_tests() -> Result<()> {
    run_checked(
        cargo()
            .args(["test", "--target", HOST_TARGET, "--lib"])
            .current_dir(dir()),
        false,
    )?;
    Ok(())
}

/// The QEMU test; prints its report.
pub fn qemu_test() -> Result<()> {
    if which("qemu-system-arm").is_none() {
        bail!(
            "qemu-system-arm is missing: run `cargo xtask setup --browser` (Debian package qemu-system-arm)"
        );
    }
    let out = run_checked(
        cargo()
            .args(["run", "--release"])
            .current_dir(dir().join("qemu")),
        true,
    )?;
    if !out.contains("qemu: PASS") {
        bail!("the QEMU test did not pass");
    }
    Ok(())
}

fn which(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

/// Everything the `firmware` test stage runs.
pub fn test() -> Result<()> {
    build()?;
    size()?;
    host_tests()?;
    qemu_test()
}

/// Entry point of `cargo xtask firmware <VERB>`.
pub fn main(args: &[String]) -> Result<()> {
    match args.first().map(String::as_str) {
        Some("build") => build(),
        Some("size") => size().map(|_| ()),
        Some("flash") => crate::test::run(cargo().args(["run", "--release"]).current_dir(dir())),
        Some("test") => test(),
        _ => bail!("usage: cargo xtask firmware build | size | flash | test"),
    }
}
