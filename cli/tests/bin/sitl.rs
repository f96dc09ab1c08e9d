//! `quadlab sitl` as a serial client sees it: over a real pseudo-terminal
//! and over stdin/stdout, core's `Ground` handshakes, arms, runs every mode,
//! sets and reads back a parameter and records telemetry; then it stops
//! sending and the vehicle must stop its motors and disarm in time.
//! Deadlines are generous (wall clock, shared machine); the assertions are
//! on what the vehicle reports.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent, LinkState};
use quadlab_core::flight::protocol::{
    Command as Cmd, ControlMode, FailsafeCode, ParamId, Telemetry, VehicleKind, VehicleMode,
};

/// Kills the child on drop, also when a test fails.
struct ChildGuard(Child);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn(args: &[&str]) -> ChildGuard {
    let child = Command::new(env!("CARGO_BIN_EXE_quadlab"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    ChildGuard(child)
}

/// Bytes read on a thread, so that the test never blocks on a read.
fn reader(mut r: impl Read + Send + 'static) -> Receiver<Vec<u8>> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 1024];
        while let Ok(n) = r.read(&mut buf) {
            if n == 0 || tx.send(buf[..n].to_vec()).is_err() {
                break;
            }
        }
    });
    rx
}

struct Client {
    ground: Ground,
    rx: Receiver<Vec<u8>>,
    tx: Box<dyn Write>,
    start: Instant,
    events: Vec<GroundEvent>,
    /// Whether the client's bytes (heartbeats included) are written.
    sending: bool,
}

impl Client {
    fn new(rx: Receiver<Vec<u8>>, tx: Box<dyn Write>) -> Client {
        Client {
            ground: Ground::new(GroundConfig::default()),
            rx,
            tx,
            start: Instant::now(),
            events: Vec::new(),
            sending: true,
        }
    }

    fn t(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// One 5 ms round: read, tick the ground, write.
    fn pump(&mut self) {
        let t = self.t();
        let events = &mut self.events;
        while let Ok(bytes) = self.rx.try_recv() {
            self.ground.on_bytes(t, &bytes, |e| events.push(e));
        }
        self.ground.tick(t, |e| events.push(e));
        let up = self.ground.outbox_mut().pending().to_vec();
        self.ground.outbox_mut().clear();
        if self.sending && !up.is_empty() {
            self.tx.write_all(&up).unwrap();
            self.tx.flush().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    }

    /// Pumps until `done` holds, at most `seconds` of wall time.
    fn until(&mut self, seconds: f64, what: &str, mut done: impl FnMut(&Client) -> bool) {
        let deadline = self.t() + seconds;
        while !done(self) {
            assert!(self.t() < deadline, "timed out waiting for {what}");
            self.pump();
        }
    }

    fn run(&mut self, seconds: f64) {
        self.until(seconds + 1.0, "time", {
            let end = self.t() + seconds;
            move |c| c.t() >= end
        });
    }

    fn telemetry(&self) -> Vec<Telemetry> {
        self.events
            .iter()
            .filter_map(|e| match e {
                GroundEvent::Telemetry(t) => Some(*t),
                _ => None,
            })
            .collect()
    }

    fn last(&self) -> Telemetry {
        *self.telemetry().last().unwrap()
    }

    /// Sends `command`; returns its answer (Ack, Nack or Params).
    fn send(&mut self, command: Cmd) -> GroundEvent {
        let seq = self.ground.send(self.t(), command).unwrap();
        let answer = |c: &Client| {
            c.events.iter().copied().find(|e| {
                matches!(*e,
                    GroundEvent::Acked { seq: s }
                    | GroundEvent::Nacked { seq: s, .. }
                    | GroundEvent::Params { seq: s, .. } if s == seq)
            })
        };
        self.until(5.0, "an answer", |c| answer(c).is_some());
        answer(self).unwrap()
    }

    fn acked(&mut self, command: Cmd) {
        let a = self.send(command);
        assert!(matches!(a, GroundEvent::Acked { .. }), "{command:?}: {a:?}");
    }
}

/// The whole flow of the acceptance test.
fn fly(c: &mut Client) {
    // The child tunes its PIDs at start (seconds in a debug build on a busy
    // machine): the first telemetry says it is up.
    c.rx.recv_timeout(Duration::from_secs(30))
        .expect("no bytes from the SITL within 30 s");
    c.ground.connect(c.t());
    c.until(10.0, "the handshake", |c| {
        c.ground.state() == LinkState::Connected
    });
    assert_eq!(c.ground.vehicle().unwrap().kind, VehicleKind::Virtual);
    c.acked(Cmd::Arm { seq: 0 });
    // Manual, "Update".
    c.acked(Cmd::ManualMotors {
        seq: 0,
        pct: [20, 10, 20, 10],
    });
    c.until(2.0, "manual motors", |c| {
        c.last().motors_pct == [20.0, 10.0, 20.0, 10.0] && c.last().mode == VehicleMode::Manual
    });
    // Single axis: the reference is held.
    c.acked(Cmd::SetMode {
        seq: 0,
        mode: ControlMode::SingleAxis,
    });
    c.acked(Cmd::SetReference {
        seq: 0,
        roll_rad: 0.1,
    });
    c.until(2.0, "single axis", |c| {
        c.last().mode == VehicleMode::SingleAxis && (c.last().reference_roll_rad - 0.1).abs() < 1e-6
    });
    // Square wave: both levels within a period and a bit.
    c.acked(Cmd::SetMode {
        seq: 0,
        mode: ControlMode::SquareWave,
    });
    let n0 = c.telemetry().len();
    c.run(1.3);
    let refs: Vec<f32> = c.telemetry()[n0..]
        .iter()
        .filter(|t| t.mode == VehicleMode::SquareWave)
        .map(|t| t.reference_roll_rad)
        .collect();
    assert!(refs.iter().any(|r| *r > 0.1 + 1e-3), "{refs:?}");
    assert!(refs.iter().any(|r| *r < 0.1 - 1e-3), "{refs:?}");
    // A parameter, set and read back.
    c.acked(Cmd::SetParam {
        seq: 0,
        id: ParamId::FilterAlpha as u8,
        value: 0.95,
    });
    let GroundEvent::Params { values, .. } = c.send(Cmd::GetParams { seq: 0 }) else {
        panic!("no params")
    };
    assert_eq!(values.filter_alpha, 0.95);
    // The recorded telemetry: frames at 50 Hz, in order.
    let tel = c.telemetry();
    assert!(tel.len() > 50, "{}", tel.len());
    assert!(tel.windows(2).all(|w| w[1].time_ms >= w[0].time_ms));
    assert!(c.last().armed);
    // Silence: no heartbeat. Timeout 0.5 s + one 10 ms period on the
    // vehicle; one more second of slack for the wall clock of a busy machine.
    c.sending = false;
    let cut_s = c.t();
    let n_cut = c.telemetry().len();
    c.until(0.51 + 1.0, "the failsafe", |c| {
        c.telemetry()[n_cut..]
            .iter()
            .any(|t| !t.armed && t.motors_pct == [0.0; 4])
    });
    let stopped = *c.telemetry()[n_cut..].iter().find(|t| !t.armed).unwrap();
    assert_eq!(stopped.failsafe, FailsafeCode::LinkLost);
    assert_eq!(stopped.mode, VehicleMode::Failsafe);
    assert!(c.t() - cut_s > 0.3, "stopped too early");
}

#[cfg(unix)]
#[test]
fn sitl_over_a_pty_flies_every_mode_and_fails_safe() {
    use rustix::termios::{OptionalActions, tcgetattr, tcsetattr};

    let mut child = spawn(&["sitl", "--pty", "--seed", "5"]);
    let mut stdout = BufReader::new(child.0.stdout.take().unwrap());
    let mut path = String::new();
    stdout.read_line(&mut path).unwrap();
    let path = path.trim();
    assert!(path.starts_with("/dev/"), "{path:?}");
    let port = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .unwrap();
    let mut termios = tcgetattr(&port).unwrap();
    termios.make_raw();
    tcsetattr(&port, OptionalActions::Now, &termios).unwrap();
    let rx = reader(port.try_clone().unwrap());
    let mut c = Client::new(rx, Box::new(port));
    fly(&mut c);
}

#[test]
fn sitl_over_stdio_flies_every_mode_and_fails_safe() {
    let mut child = spawn(&["sitl", "--stdio", "--free-flight"]);
    let rx = reader(child.0.stdout.take().unwrap());
    let tx = child.0.stdin.take().unwrap();
    let mut c = Client::new(rx, Box::new(tx));
    fly(&mut c);
    // EOF on stdin ends it.
    drop(c);
    let deadline = Instant::now() + Duration::from_secs(5);
    while child.0.try_wait().unwrap().is_none() {
        assert!(
            Instant::now() < deadline,
            "sitl --stdio did not stop on EOF"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn sitl_needs_a_link() {
    let o = Command::new(env!("CARGO_BIN_EXE_quadlab"))
        .args(["sitl"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--pty") && err.contains("--stdio"), "{err}");
}

#[test]
fn sitl_telemetry_hz_sets_the_rate_and_refuses_out_of_range() {
    let mut child = spawn(&["sitl", "--stdio", "--telemetry-hz", "1000"]);
    let rx = reader(child.0.stdout.take().unwrap());
    let tx = child.0.stdin.take().unwrap();
    let mut c = Client::new(rx, Box::new(tx));
    // Tuning for the 1 ms period at start takes seconds in a debug build
    // on a busy machine (as in `fly`): the first telemetry says it is up.
    c.rx.recv_timeout(Duration::from_secs(60))
        .expect("no bytes from the SITL within 60 s");
    c.ground.connect(c.t());
    c.until(10.0, "the handshake", |c| {
        c.ground.state() == LinkState::Connected
    });
    c.until(10.0, "300 telemetry frames", |c| c.telemetry().len() >= 300);
    let tel = c.telemetry();
    // One frame per 1 ms of vehicle time, none lost (the vehicle's clock,
    // not the wall's: a stalled SITL skips time, not frames).
    let tail = &tel[tel.len() - 250..];
    assert!(tail.windows(2).all(|w| w[1].seq == w[0].seq + 1));
    // (time_ms truncates the vehicle time: a step may read 0 or 2 ms.)
    let span_ms = tail[tail.len() - 1].time_ms - tail[0].time_ms;
    assert!(
        (248..=250).contains(&span_ms) && tail.windows(2).all(|w| w[1].time_ms - w[0].time_ms <= 2),
        "{:?}",
        tail.iter().map(|t| t.time_ms).collect::<Vec<_>>()
    );
    assert_eq!(c.ground.stats().sequence_gaps, 0);
    // The read-back says so; "revert to defaults" keeps it.
    match c.send(Cmd::RevertParams { seq: 0 }) {
        GroundEvent::Params { values, .. } => assert_eq!(values.telemetry_rate_hz, 1000.0),
        other => panic!("{other:?}"),
    }
    for bad in ["0", "1001", "50.5", "fast"] {
        let o = Command::new(env!("CARGO_BIN_EXE_quadlab"))
            .args(["sitl", "--stdio", "--telemetry-hz", bad])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "--telemetry-hz {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--telemetry-hz"), "{err}");
    }
}
