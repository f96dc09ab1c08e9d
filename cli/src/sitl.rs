//! `quadlab sitl`: the virtual quadcopter ([`VirtualQuad`]) in real time on
//! a pseudo-terminal (`--pty`) or on stdin/stdout (`--stdio`), exchanging
//! exactly the bytes the board would, and/or seen by MAVLink ground
//! stations through the bridge (`--mavlink`, [`crate::mavlink`]), which
//! speaks to it in the same lab-protocol bytes. Logs go to stderr.
//!
//! Pacing: each loop iteration steps the simulation to the wall-clock time
//! and sleeps about 1 ms; after a stall of more than [`MAX_CATCH_UP_S`] the
//! simulation skips ahead instead of racing to catch up.

use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use quadlab_lab::virtual_quad::{VirtualPlant, VirtualQuad, VirtualQuadConfig};

use crate::mavlink::{Endpoint, MavlinkAddr, WholeFrames};

/// The longest stretch of wall time the simulation catches up in one go \[s\].
pub const MAX_CATCH_UP_S: f64 = 0.1;

/// Sleep between loop iterations.
const LOOP_SLEEP: Duration = Duration::from_millis(1);

/// Output bytes held while the reader is slow; beyond this they are dropped
/// (as a serial line with nobody listening drops them) \[bytes\].
const MAX_PENDING_OUTPUT: usize = 16 * 1024;

/// Where the protocol runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Link {
    /// A new pseudo-terminal; its slave path is the first stdout line.
    Pty,
    /// stdin (commands) and stdout (reports).
    Stdio,
}

/// Stops the loop on SIGINT or SIGTERM (Unix).
fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("sitl: cannot handle SIGINT/SIGTERM")?;
    }
    Ok(stop)
}

/// The real-time clock of a run: wall time since start, minus the stalls
/// skipped.
struct Pacer {
    start: Instant,
    skipped_s: f64,
}

impl Pacer {
    fn new() -> Pacer {
        Pacer {
            start: Instant::now(),
            skipped_s: 0.0,
        }
    }

    /// Steps `quad` to now.
    fn advance(&mut self, quad: &mut VirtualQuad) {
        let now_s = self.start.elapsed().as_secs_f64() - self.skipped_s;
        let behind_s = now_s - quad.time_s();
        if behind_s > MAX_CATCH_UP_S {
            eprintln!("quadlab sitl: stalled {behind_s:.3} s; skipping ahead");
            self.skipped_s += behind_s - MAX_CATCH_UP_S;
        }
        quad.advance_to(self.start.elapsed().as_secs_f64() - self.skipped_s);
    }
}

/// The vehicle, its clock, and the MAVLink bridge in front of it if any:
/// the serial client's bytes and the bridge's reach the vehicle a whole
/// frame at a time, and the vehicle's output goes to both.
struct Hub {
    quad: VirtualQuad,
    pacer: Pacer,
    mavlink: Option<Endpoint>,
    client: WholeFrames,
    fresh: Vec<u8>,
    to_vehicle: Vec<u8>,
}

impl Hub {
    fn push_bytes(&mut self, bytes: &[u8]) {
        let whole = self.client.push(bytes);
        self.quad.push_bytes(&whole);
    }

    /// Steps to now; appends the vehicle's output for the serial client to `out`.
    fn step(&mut self, out: &mut Vec<u8>) {
        self.pacer.advance(&mut self.quad);
        self.fresh.clear();
        self.quad.drain_output(&mut self.fresh);
        if let Some(mav) = &mut self.mavlink {
            self.to_vehicle.clear();
            mav.exchange(self.quad.time_s(), &self.fresh, &mut self.to_vehicle);
            self.quad.push_bytes(&self.to_vehicle);
        }
        out.extend_from_slice(&self.fresh);
    }

    fn stopping(&self) {
        if let Some(mav) = &self.mavlink {
            eprintln!("quadlab sitl: mavlink: {}", mav.summary());
        }
    }
}

/// How `quadlab sitl` runs: the serial link (if any), the MAVLink address
/// (if any) and its ground-station timeout \[s\], the plant and the seed.
#[derive(Clone, Copy, Debug)]
pub struct SitlOptions {
    /// `--pty` or `--stdio`.
    pub link: Option<Link>,
    /// `--mavlink ADDR`.
    pub mavlink: Option<MavlinkAddr>,
    /// `--gcs-timeout` \[s\].
    pub gcs_timeout_s: f64,
    /// Rig or free flight.
    pub plant: VirtualPlant,
    /// Noise seed.
    pub seed: u64,
    /// `--telemetry-hz` \[Hz\] (see [`VirtualQuadConfig::telemetry_rate_hz`]).
    pub telemetry_rate_hz: Option<u32>,
}

/// Runs the SITL until interrupted (or, on stdio, until stdin ends). `out`
/// is stdout.
pub fn run(options: SitlOptions, out: &mut dyn Write) -> Result<()> {
    let SitlOptions {
        plant,
        seed,
        telemetry_rate_hz,
        ..
    } = options;
    let quad = VirtualQuad::new(VirtualQuadConfig {
        plant,
        seed,
        telemetry_rate_hz,
    })?;
    eprintln!(
        "quadlab sitl: telemetry {} Hz, control period {:.1} ms",
        quad.vehicle().params().telemetry_rate_hz,
        quad.vehicle().stabilizer().control_period_s() * 1e3
    );
    let stop = stop_flag()?;
    let what = match plant {
        VirtualPlant::Rig => "single-axis rig",
        VirtualPlant::FreeFlight => "free flight",
    };
    let mavlink = match options.mavlink {
        Some(addr) => {
            let mav = Endpoint::open(addr, options.gcs_timeout_s)?;
            eprintln!(
                "quadlab sitl: MAVLink on {addr} (local {}), system 1, GCS timeout {} s",
                mav.local_addr().map_or("?".into(), |a| a.to_string()),
                options.gcs_timeout_s
            );
            Some(mav)
        }
        None => None,
    };
    let mut hub = Hub {
        quad,
        pacer: Pacer::new(),
        mavlink,
        client: WholeFrames::default(),
        fresh: Vec::new(),
        to_vehicle: Vec::new(),
    };
    let result = match options.link {
        Some(Link::Stdio) => {
            eprintln!("quadlab sitl: virtual quadcopter ({what}, seed {seed}) on stdin/stdout");
            run_stdio(&mut hub, &stop, out)
        }
        Some(Link::Pty) => run_pty(&mut hub, &stop, out, what, seed),
        None => {
            eprintln!("quadlab sitl: virtual quadcopter ({what}, seed {seed}), MAVLink only");
            let mut sink = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                sink.clear();
                hub.step(&mut sink);
                std::thread::sleep(LOOP_SLEEP);
            }
            eprintln!("quadlab sitl: interrupted; stopping");
            Ok(())
        }
    };
    hub.stopping();
    result
}

fn run_stdio(hub: &mut Hub, stop: &AtomicBool, out: &mut dyn Write) -> Result<()> {
    let (tx, rx) = mpsc::channel::<Vec<u8>>();
    // A blocking reader on its own thread; its end (EOF or error) closes the
    // channel, which ends the run.
    std::thread::spawn(move || {
        let mut stdin = std::io::stdin().lock();
        let mut buf = [0u8; 1024];
        loop {
            match stdin.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => {
                    if tx.send(buf[..n].to_vec()).is_err() {
                        break;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
    });
    let mut output = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        loop {
            match rx.try_recv() {
                Ok(bytes) => hub.push_bytes(&bytes),
                Err(mpsc::TryRecvError::Empty) => break,
                Err(mpsc::TryRecvError::Disconnected) => {
                    eprintln!("quadlab sitl: stdin closed; stopping");
                    return Ok(());
                }
            }
        }
        output.clear();
        hub.step(&mut output);
        if !output.is_empty() {
            out.write_all(&output).context("sitl: writing stdout")?;
            out.flush().context("sitl: writing stdout")?;
        }
        std::thread::sleep(LOOP_SLEEP);
    }
    eprintln!("quadlab sitl: interrupted; stopping");
    Ok(())
}

#[cfg(not(unix))]
fn run_pty(
    _hub: &mut Hub,
    _stop: &AtomicBool,
    _out: &mut dyn Write,
    _what: &str,
    _seed: u64,
) -> Result<()> {
    anyhow::bail!("sitl: --pty needs a Unix pseudo-terminal; use --stdio here")
}

#[cfg(unix)]
fn run_pty(
    hub: &mut Hub,
    stop: &AtomicBool,
    out: &mut dyn Write,
    what: &str,
    seed: u64,
) -> Result<()> {
    use rustix::fs::{Mode, OFlags};
    use rustix::pty::OpenptFlags;
    use rustix::termios::{OptionalActions, tcgetattr, tcsetattr};

    let master = rustix::pty::openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY)
        .context("sitl: cannot open a pseudo-terminal")?;
    rustix::pty::grantpt(&master).context("sitl: grantpt")?;
    rustix::pty::unlockpt(&master).context("sitl: unlockpt")?;
    let path = rustix::pty::ptsname(&master, Vec::new()).context("sitl: ptsname")?;
    let path = path.to_string_lossy().into_owned();
    // Holding the slave open keeps the line up between clients (no EIO on
    // the master when a client closes), and sets the line's raw mode: no
    // echo, no line editing, no CR/LF translation, 8-bit clean.
    let slave = rustix::fs::open(
        path.as_str(),
        OFlags::RDWR | OFlags::NOCTTY | OFlags::CLOEXEC,
        Mode::empty(),
    )
    .with_context(|| format!("sitl: cannot open {path}"))?;
    let mut termios = tcgetattr(&slave).context("sitl: tcgetattr")?;
    termios.make_raw();
    tcsetattr(&slave, OptionalActions::Now, &termios).context("sitl: tcsetattr")?;
    let flags = rustix::fs::fcntl_getfl(&master).context("sitl: fcntl")?;
    rustix::fs::fcntl_setfl(&master, flags | OFlags::NONBLOCK).context("sitl: fcntl")?;
    let mut master = std::fs::File::from(master);

    writeln!(out, "{path}").context("sitl: writing stdout")?;
    out.flush().context("sitl: writing stdout")?;
    eprintln!("quadlab sitl: virtual quadcopter ({what}, seed {seed}) on {path}");

    let mut pending = Vec::new();
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        loop {
            match master.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => hub.push_bytes(&buf[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                Err(e) => return Err(e).context("sitl: reading the pty"),
            }
        }
        hub.step(&mut pending);
        while !pending.is_empty() {
            match master.write(&pending) {
                Ok(0) => break,
                Ok(n) => {
                    pending.drain(..n);
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                Err(e) => return Err(e).context("sitl: writing the pty"),
            }
        }
        if pending.len() > MAX_PENDING_OUTPUT {
            // Nobody reads: drop what waits, as an unread serial line does.
            pending.clear();
        }
        std::thread::sleep(LOOP_SLEEP);
    }
    drop(slave);
    eprintln!("quadlab sitl: interrupted; stopping");
    Ok(())
}
