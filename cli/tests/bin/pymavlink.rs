//! Issue 15's acceptance, with pymavlink as the ground station: the script
//! `cli/tests/pymavlink/acceptance.py` (HEARTBEAT, ATTITUDE ≥ 50 Hz, the
//! parameter list, a set and its read-back, arm, custom_mode 2, a 10° roll
//! target held within 2°, then silence and the failsafe in time) against
//! `quadlab sitl --mavlink`, with refused PARAM_SETs and garbage datagrams,
//! and against `quadlab bridge` in front of `quadlab sitl --pty`.
//!
//! pymavlink lives in the venv the set-up makes (`target/pyvenv`, by
//! `cargo xtask setup`); `QUADLAB_PYTHON` names another interpreter. These
//! tests run in the `mavlink` stage (`cargo xtask test --only mavlink`);
//! the `native` stage skips them.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Kills the child on drop, also when a test fails.
struct ChildGuard(Child);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("QUADLAB_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/pyvenv/bin/python");
    assert!(
        venv.exists(),
        "{} is missing: `cargo xtask setup` installs pymavlink there (or set QUADLAB_PYTHON)",
        venv.display()
    );
    venv
}

/// A UDP port free on loopback just now.
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn quadlab(args: &[&str], stdout: Stdio) -> ChildGuard {
    ChildGuard(
        Command::new(env!("CARGO_BIN_EXE_quadlab"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap(),
    )
}

/// Runs the acceptance script as the ground station on `port`; returns
/// its output, failing the test if the script fails or takes over 3 min.
fn acceptance(port: u16, extra: &[&str]) -> String {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/pymavlink/acceptance.py");
    let started = Instant::now();
    let mut child = ChildGuard(
        Command::new(python())
            .arg(&script)
            .arg("--connect")
            .arg(format!("udpin:127.0.0.1:{port}"))
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    while child.0.try_wait().unwrap().is_none() {
        assert!(
            started.elapsed() < Duration::from_secs(180),
            "acceptance.py still running after 3 min"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = std::mem::replace(&mut child.0, Command::new("true").spawn().unwrap())
        .wait_with_output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!(
        "acceptance.py {extra:?} ({:.1} s):\n{text}",
        started.elapsed().as_secs_f64()
    );
    assert!(out.status.success() && text.contains("\nPASS"), "{text}");
    text
}

#[test]
fn pymavlink_drives_the_sitl_refused_params_and_garbage_included() {
    let port = free_port();
    let mut sitl = quadlab(
        &["sitl", "--mavlink", &format!("udpout:127.0.0.1:{port}")],
        Stdio::null(),
    );
    let out = acceptance(port, &["--refused", "--garbage"]);
    assert!(
        out.contains("STATUSTEXT 'ROLL_KP=NaN refused: not a finite number'"),
        "{out}"
    );
    assert!(out.contains("garbage: 300 datagrams sent"), "{out}");
    // Nothing panicked: the SITL is still running.
    assert!(sitl.0.try_wait().unwrap().is_none());
}

#[test]
fn pymavlink_drives_the_bridge_in_front_of_a_sitl_pty() {
    let mut sitl = quadlab(&["sitl", "--pty", "--seed", "3"], Stdio::piped());
    let mut path = String::new();
    BufReader::new(sitl.0.stdout.take().unwrap())
        .read_line(&mut path)
        .unwrap();
    let path = path.trim().to_string();
    assert!(path.starts_with("/dev/"), "{path}");
    let port = free_port();
    let mut bridge = quadlab(
        &[
            "bridge",
            "--serial",
            &path,
            "--mavlink",
            &format!("udpout:127.0.0.1:{port}"),
        ],
        Stdio::null(),
    );
    acceptance(port, &[]);
    assert!(sitl.0.try_wait().unwrap().is_none());
    assert!(bridge.0.try_wait().unwrap().is_none());
}

#[test]
fn bridge_and_sitl_refuse_bad_addresses_and_devices_in_one_line() {
    let cases: [(&[&str], &str); 4] = [
        (
            &["sitl", "--mavlink", "tcp:127.0.0.1:5760"],
            "expected udpout:HOST:PORT or udpin:HOST:PORT",
        ),
        (
            &[
                "sitl",
                "--mavlink",
                "udpin:127.0.0.1:1",
                "--gcs-timeout",
                "0.1",
            ],
            "--gcs-timeout: must be in [1, 60] s, got 0.1",
        ),
        (
            &[
                "bridge",
                "--serial",
                "/no/such/tty",
                "--mavlink",
                "udpout:127.0.0.1:14550",
            ],
            "bridge: cannot open /no/such/tty",
        ),
        (
            &[
                "bridge",
                "--serial",
                env!("CARGO_MANIFEST_DIR"),
                "--mavlink",
                "udpout:127.0.0.1:14550",
            ],
            "is not a serial device (a folder)",
        ),
    ];
    for (args, expected) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_quadlab"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}
