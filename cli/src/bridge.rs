//! `quadlab bridge --serial PATH --mavlink ADDR`: the MAVLink bridge in
//! front of a lab-protocol serial device (the board's USB or UART port, or
//! a `quadlab sitl --pty` pseudo-terminal). The serial port is set to raw
//! mode, 8N1 at `--baud` (a USB CDC port ignores the rate). Logs go to
//! stderr; SIGINT or SIGTERM ends it with a line of counters.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use crate::mavlink::{Endpoint, MavlinkAddr};

/// Sleep between loop iterations.
const LOOP_SLEEP: Duration = Duration::from_millis(1);

/// Runs the bridge until interrupted or the serial device goes away.
pub fn run(serial: &Path, baud: u32, addr: MavlinkAddr, gcs_timeout_s: f64) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("bridge: cannot handle SIGINT/SIGTERM")?;
    }
    let mut port = open_serial(serial, baud)?;
    let mut mav = Endpoint::open(addr, gcs_timeout_s)?;
    eprintln!(
        "quadlab bridge: {} <-> MAVLink {addr} (local {}), system 1, GCS timeout {gcs_timeout_s} s",
        serial.display(),
        mav.local_addr().map_or("?".into(), |a| a.to_string()),
    );
    let start = Instant::now();
    let mut from_vehicle = Vec::new();
    let mut to_vehicle = Vec::new();
    let mut buf = [0u8; 1024];
    let result = loop {
        if stop.load(Ordering::Relaxed) {
            eprintln!("quadlab bridge: interrupted; stopping");
            break Ok(());
        }
        from_vehicle.clear();
        if let Err(e) = read_available(&mut port, &mut buf, &mut from_vehicle) {
            break Err(e).with_context(|| format!("bridge: reading {}", serial.display()));
        }
        mav.exchange(
            start.elapsed().as_secs_f64(),
            &from_vehicle,
            &mut to_vehicle,
        );
        if let Err(e) = write_some(&mut port, &mut to_vehicle) {
            break Err(e).with_context(|| format!("bridge: writing {}", serial.display()));
        }
        if to_vehicle.len() > 16 * 1024 {
            // The device takes nothing: drop, as an unread line does.
            to_vehicle.clear();
        }
        std::thread::sleep(LOOP_SLEEP);
    };
    eprintln!("quadlab bridge: mavlink: {}", mav.summary());
    result
}

fn read_available(
    port: &mut std::fs::File,
    buf: &mut [u8],
    out: &mut Vec<u8>,
) -> std::io::Result<()> {
    use std::io::Read;
    loop {
        match port.read(buf) {
            Ok(0) => return Ok(()),
            Ok(n) => out.extend_from_slice(buf.get(..n).unwrap_or(&[])),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
}

fn write_some(port: &mut std::fs::File, pending: &mut Vec<u8>) -> std::io::Result<()> {
    use std::io::Write;
    while !pending.is_empty() {
        match port.write(pending) {
            Ok(0) => return Ok(()),
            Ok(n) => {
                pending.drain(..n);
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

#[cfg(not(unix))]
fn open_serial(path: &Path, _baud: u32) -> Result<std::fs::File> {
    anyhow::bail!(
        "bridge: serial ports are opened through Unix termios; {} is not supported here",
        path.display()
    )
}

#[cfg(unix)]
fn open_serial(path: &Path, baud: u32) -> Result<std::fs::File> {
    use rustix::fs::{Mode, OFlags};
    use rustix::termios::{OptionalActions, isatty, tcgetattr, tcsetattr};

    let meta = std::fs::metadata(path)
        .with_context(|| format!("bridge: cannot open {}", path.display()))?;
    if meta.is_dir() || meta.is_file() {
        anyhow::bail!(
            "bridge: {} is not a serial device (a {})",
            path.display(),
            if meta.is_dir() {
                "folder"
            } else {
                "regular file"
            }
        );
    }
    let fd = rustix::fs::open(
        path,
        OFlags::RDWR | OFlags::NOCTTY | OFlags::NONBLOCK | OFlags::CLOEXEC,
        Mode::empty(),
    )
    .with_context(|| format!("bridge: cannot open {}", path.display()))?;
    if isatty(&fd) {
        let mut termios =
            tcgetattr(&fd).with_context(|| format!("bridge: {}: tcgetattr", path.display()))?;
        termios.make_raw();
        termios
            .set_speed(baud)
            .with_context(|| format!("bridge: {}: baud rate {baud}", path.display()))?;
        tcsetattr(&fd, OptionalActions::Now, &termios)
            .with_context(|| format!("bridge: {}: tcsetattr", path.display()))?;
    }
    Ok(std::fs::File::from(fd))
}
