//! The `quadlab` binary as a user runs it: exit status and one-line errors.

use std::process::{Command, Output};

#[path = "bin/pymavlink.rs"]
mod pymavlink;
#[path = "bin/sitl.rs"]
mod sitl;

fn quadlab(args: &[&str]) -> std::io::Result<Output> {
    Command::new(env!("CARGO_BIN_EXE_quadlab"))
        .args(args)
        .output()
}

#[test]
fn version_exits_zero() {
    let o = quadlab(&["--version"]).expect("run quadlab");
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        format!("quadlab {}\n", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn bad_input_is_one_line_and_exit_2_never_a_panic() {
    let dir = std::env::temp_dir().join(format!("quadlab-bin-test-{}", std::process::id()));
    assert!(std::fs::create_dir_all(&dir).is_ok());
    let bad = dir.join("bad.toml");
    let text = "dt = 0.001\nduration = 1.0\n\n[vehicle]\npreset = \"paper-eq9\"\n\nmass = -1\n\n[[inputs]]\nt = 0.0\nrotor_speeds = [1.0, 1.0, 1.0, 1.0]\n";
    assert!(std::fs::write(&bad, text).is_ok());
    let bad = bad.to_string_lossy().to_string();
    let missing = dir.join("missing.toml").to_string_lossy().to_string();
    let sing = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/pitch-to-singularity.toml"
    );
    let cases: [(&[&str], &str); 5] = [
        (
            &["simulate", &bad],
            "vehicle.mass: must be > 0, got -1 (line 7)",
        ),
        (&["simulate", &missing], "cannot read"),
        (
            &["simulate", sing, "--out", "/dev/null"],
            "Euler-angle singularity at t = ",
        ),
        (&["dh", "1", "x", "3"], "invalid value 'x'"),
        (&["frob"], "unrecognized subcommand"),
    ];
    for (args, expected) in cases {
        let o = quadlab(args).expect("run quadlab");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("quadlab: ") && err.contains(expected),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn negative_joint_values_are_plain_arguments() {
    let o = quadlab(&["dh", "-0.3", "-0.2", "-0.1"]).expect("run quadlab");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("{\"rotation\":"));
}

#[test]
fn lessons_check_prints_file_line_col_and_fails_on_the_broken_fixture() {
    let broken = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../lab/tests/fixtures/lessons-broken"
    );
    let o = quadlab(&["lessons", "check", broken]).expect("run quadlab");
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        out.contains("01-widgets.md:10:11: unknown widget `spinning-top`"),
        "{out}"
    );
    let lessons = concat!(env!("CARGO_MANIFEST_DIR"), "/../lessons");
    let o = quadlab(&["lessons", "check", lessons]).expect("run quadlab");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
}

/// Issue 14, item 4: a path that names a device (`/dev/zero` grew to 9.3 GB
/// in 20 s) or a huge file is refused at once, with the limit in the error.
#[test]
fn issue_14_4_devices_and_huge_files_are_refused_before_reading() {
    let dir = std::env::temp_dir().join(format!("quadlab-bin-bounds-{}", std::process::id()));
    assert!(std::fs::create_dir_all(&dir).is_ok());
    let huge = dir.join("blank-lines.toml");
    assert!(std::fs::write(&huge, "\n".repeat(2 << 20)).is_ok());
    let huge = huge.to_string_lossy().to_string();
    let closed = dir.join("thrust-from-dev-zero.toml");
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/fig8-roll-step.toml"
    ))
    .unwrap_or_default();
    assert!(example.contains("[controller]"));
    let text = format!("{example}\n[actuator]\nthrust_csv = \"/dev/zero\"\n");
    assert!(std::fs::write(&closed, text).is_ok());
    let closed = closed.to_string_lossy().to_string();
    let cases: [(&[&str], &str); 7] = [
        (&["identify", "/dev/zero"], "not a regular file"),
        (
            &[
                "lagrange",
                "--vehicle",
                "/dev/zero",
                "--eta",
                "0,0,0",
                "--eta-dot",
                "0,0,0",
            ],
            "not a regular file",
        ),
        (&["identify", "/dev/urandom"], "not a regular file"),
        (
            &["dh", "0", "0", "0", "0", "--table", "/dev/zero"],
            "not a regular file",
        ),
        (&["simulate", "/dev/zero"], "not a regular file"),
        (&["simulate", &closed], "not a regular file"),
        (&["simulate", &huge], "above the limit of 1048576 bytes"),
    ];
    for (args, expected) in cases {
        let o = quadlab(args).expect("run quadlab");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    }
}

/// Issue 14, item 5: arrays must have exactly their length; extra elements
/// were ignored whatever their type, and the run exited 0.
#[test]
fn issue_14_5_arrays_of_the_wrong_length_are_errors() {
    let dir = std::env::temp_dir().join(format!("quadlab-bin-arrays-{}", std::process::id()));
    assert!(std::fs::create_dir_all(&dir).is_ok());
    let hover = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/hover-open-loop.toml"
    ))
    .unwrap_or_default();
    let line = "rotor_speeds = [620.6107, 620.6107, 620.6107, 620.6107]";
    assert!(hover.contains(line));
    let cases = [
        (
            hover.replace(
                line,
                "rotor_speeds = [620.6107, 620.6107, 620.6107, 620.6107, nan]",
            ),
            "inputs.rotor_speeds: invalid length 5, expected an array of length 4",
        ),
        (
            "dt = 0.001\nduration = 0.01\n[initial]\neuler = [0, 0, 0, \"junk\"]\n".to_owned(),
            "initial.euler: invalid length 4, expected an array of length 3 (line 4)",
        ),
        (
            "dt = 0.001\nduration = 0.01\n[vehicle]\ninertia = [1, 2, 3, 4]\n".to_owned(),
            "vehicle.inertia: invalid length 4, expected an array of length 3 (line 4)",
        ),
        (
            "dt = 0.001\nduration = 0.01\n[initial]\neuler = [0, 0]\n".to_owned(),
            "initial.euler: invalid length 2, expected an array of length 3 (line 4)",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.toml"));
        assert!(std::fs::write(&path, text).is_ok());
        let o = quadlab(&["simulate", &path.to_string_lossy()]).expect("run quadlab");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(expected), "case {i}: {err}");
    }
}

/// Issue 14, item 3: values that made `simulate` and `tune` run for minutes
/// (a crossover of 1e-9 rad/s, a billion steps) fail at once with the reason.
#[test]
fn issue_14_3_values_that_would_hang_are_refused_with_their_range() {
    let dir = std::env::temp_dir().join(format!("quadlab-bin-hangs-{}", std::process::id()));
    assert!(std::fs::create_dir_all(&dir).is_ok());
    let fig8 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/fig8-roll-step.toml"
    ))
    .unwrap_or_default();
    assert!(fig8.contains("[controller]\n"));
    let with_controller =
        |line: &str| fig8.replace("[controller]\n", &format!("[controller]\n{line}\n"));
    let hover = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/hover-open-loop.toml"
    ))
    .unwrap_or_default();
    let dt_line = hover
        .lines()
        .find(|l| l.starts_with("dt"))
        .unwrap_or("dt = 0.001")
        .to_owned();
    let duration_line = hover
        .lines()
        .find(|l| l.starts_with("duration"))
        .unwrap_or("duration = 1")
        .to_owned();
    let cases = [
        (
            fig8.replace("roll_crossover = 6.0", "roll_crossover = 1e-9"),
            "controller.roll_crossover: must be >= 0.01 rad/s",
        ),
        (
            with_controller("pitch_crossover = 1e-3"),
            "controller.pitch_crossover: must be >= 0.01 rad/s",
        ),
        (
            with_controller("altitude_crossover = 400.0"),
            "controller.altitude_crossover: must be below the Nyquist limit π/period = 314.2 rad/s",
        ),
        (
            fig8.replace("period = 0.01", "period = 5.0"),
            "controller.period: must be in (0, 0.5] s",
        ),
        (
            hover.replace(&duration_line, "duration = 1e6"),
            "duration: must be >= 0 and at most 100000000 steps",
        ),
        (
            hover
                .replace(&dt_line, "dt = 1e-9")
                .replace(&duration_line, "duration = 1"),
            "at most 100000000 steps",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.toml"));
        assert!(std::fs::write(&path, text).is_ok());
        for cmd in ["simulate", "tune"] {
            if cmd == "tune" && i >= 4 {
                continue; // open-loop scenarios have nothing to tune
            }
            let o = quadlab(&[cmd, &path.to_string_lossy()]).expect("run quadlab");
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd} case {i}: {err}");
            assert!(err.contains(expected), "{cmd} case {i}: {err}");
        }
    }
}
