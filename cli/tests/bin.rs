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

/// Runs `quadlab args` expecting exit 2 and one line on stderr; returns it.
#[track_caller]
fn one_line_error(args: &[&str]) -> String {
    let o = quadlab(args);
    assert!(o.is_ok(), "{args:?}: cannot run quadlab: {o:?}");
    let Ok(o) = o else {
        return String::new();
    };
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err.trim_end().to_string()
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("quadlab-bin-{tag}-{}", std::process::id()));
    assert!(std::fs::create_dir_all(&dir).is_ok());
    dir
}

/// A recorded square-wave run for `identify`, 200 rows at 10 ms, with row
/// `bad_row`'s time replaced by `bad_t`.
fn run_csv(bad_row: Option<(usize, &str)>) -> String {
    let mut rows = String::from("t,u3,u1,phi\n");
    for i in 0..200 {
        let t = format!("{}", i as f64 * 0.01);
        let t = match bad_row {
            Some((row, bad)) if row == i => bad.to_string(),
            _ => t,
        };
        let u = if (i / 50) % 2 == 0 { 60 } else { 40 };
        let phi = (i as f64 * 0.05).sin();
        rows.push_str(&format!("{t},{u},50,{phi}\n"));
    }
    rows
}

/// Issue 14, item 5: `identify` fitted as if nothing happened when the time
/// column stopped increasing (one `t` of 1e308, NaN or inf mid-file); it now
/// names the row.
#[test]
fn issue_14_5_identify_requires_strictly_increasing_finite_times() {
    let dir = temp_dir("identify-times");
    let good = dir.join("good.csv");
    assert!(std::fs::write(&good, run_csv(None)).is_ok());
    let o = quadlab(&["identify", &good.to_string_lossy()]).expect("run quadlab");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Row 100 is on file line 102 (the header is line 1).
    let cases = [
        (
            "1e308",
            "line 103: t = 1.01 does not increase (line 102: t = 1e308)",
        ),
        (
            "nan",
            "line 102: column 1 (t): must be a finite number, got 'nan'",
        ),
        (
            "inf",
            "line 102: column 1 (t): must be a finite number, got 'inf'",
        ),
        (
            "0.5",
            "line 102: t = 0.5 does not increase (line 101: t = 0.99)",
        ),
        (
            "0.99",
            "line 102: t = 0.99 does not increase (line 101: t = 0.99)",
        ),
        (
            "1.009",
            "line 102: t = 1.009 is 0.019 s after the row before",
        ),
    ];
    for (i, (bad, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.csv"));
        assert!(std::fs::write(&path, run_csv(Some((100, bad)))).is_ok());
        let err = one_line_error(&["identify", &path.to_string_lossy()]);
        assert!(err.contains(expected), "t = {bad}: {err}");
    }
    // A stray 1e308 at the very end increases, but is no even sample.
    let path = dir.join("last.csv");
    assert!(std::fs::write(&path, run_csv(Some((199, "1e308")))).is_ok());
    let err = one_line_error(&["identify", &path.to_string_lossy()]);
    assert!(
        err.contains("line 201: t = 1e308 is 1e308 s after"),
        "{err}"
    );
    assert!(err.contains("identify needs evenly spaced rows"), "{err}");
}

/// Issue 14, item 5: a flat thrust CSV (no excitation) passed the
/// Throttle2AV fit and `tune` then reported `kp = NaN`.
#[test]
fn issue_14_5_a_flat_thrust_csv_is_refused_at_the_fit() {
    let dir = temp_dir("flat-thrust");
    let csv = "command_pct,thrust_n\n0,1\n20,1\n40,1\n60,1\n80,1\n100,1\n";
    assert!(std::fs::write(dir.join("flat.csv"), csv).is_ok());
    let fig8 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/fig8-roll-step.toml"
    ))
    .unwrap_or_default();
    assert!(fig8.contains("[controller]\n"));
    let text = fig8.replace(
        "[controller]\n",
        "[actuator]\nthrust_csv = \"flat.csv\"\n\n[controller]\n",
    );
    let path = dir.join("flat.toml");
    assert!(std::fs::write(&path, &text).is_ok());
    for verb in ["tune", "simulate"] {
        let err = one_line_error(&[verb, &path.to_string_lossy()]);
        assert!(!err.contains("NaN"), "{err}");
        assert!(
            err.contains("actuator.thrust_csv: ")
                && err.contains(
                    "thrust fit: no excitation: the fitted thrust is 1 N at 0 % and 1 N at 100 %"
                ),
            "{verb}: {err}"
        );
        assert!(err.ends_with("(line 16)"), "{verb}: {err}");
    }
}

/// Issue 14, item 6: error messages. A comment after a table header leaked
/// into the key path; long values were echoed whole (a 50 MB string put
/// 52 MB on stderr, 1e308 printed 309 digits); a multi-line value broke the
/// one-line message; a missing `kp` did not name its table; defaults were
/// reported at "(line 1)".
#[test]
fn issue_14_6_scenario_errors_name_the_key_and_cut_their_echoes() {
    let dir = temp_dir("messages");
    let huge = "x".repeat(2_000_000);
    let base = "dt = 0.001\nduration = 0.01\n";
    let fig8 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/scenarios/fig8-roll-step.toml"
    ))
    .unwrap_or_default();
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{base}[controller]   # c\nperiod = 0.01\nperiod = 0.02\n"),
            "controller.period: duplicate key (line 5)",
        ),
        (
            format!("{base}[ controller . roll ] # gains\nkp = 1\nkd = 1\nkd = 2\n"),
            "controller.roll.kd: duplicate key (line 6)",
        ),
        (
            format!("{base}model = \"{}\"\n", &huge[..900_000]),
            "model: unknown model 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx…', expected one of",
        ),
        (
            format!("dt = \"{}\"\nduration = 1\n", &huge[..900_000]),
            "dt: invalid type: string \"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx…\", expected f64 (line 1)",
        ),
        (
            format!("{base}[vehicle]\nmass = -1e308\n"),
            "vehicle.mass: must be > 0, got -1e308 (line 4)",
        ),
        (
            format!("{base}model = \"\"\"a\nb\nc\"\"\"\n"),
            "model: unknown model 'a\\nb\\nc', expected one of",
        ),
        (
            format!("{fig8}\n[controller.roll]\nki = 1\n"),
            "controller.roll: missing field `kp`",
        ),
        (
            "dt = 0.003\nduration = 1\n[controller]\n".to_string(),
            "controller.period: must be a whole number of steps dt = 0.003, got 0.01 (default)",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.toml"));
        assert!(std::fs::write(&path, text).is_ok());
        let err = one_line_error(&["simulate", &path.to_string_lossy(), "--out", "/dev/null"]);
        assert!(err.len() < 600, "case {i}: {} bytes", err.len());
        assert!(err.contains(expected), "case {i}: {err}");
        assert!(!err.contains("(line 1)") || i == 3, "case {i}: {err}");
    }
}

/// Issue 14, item 6: invalid UTF-8 is reported with its line and column, in
/// every file the CLI reads.
#[test]
fn issue_14_6_invalid_utf8_gives_line_and_column() {
    let dir = temp_dir("utf8");
    let path = dir.join("bad.toml");
    assert!(std::fs::write(&path, b"dt = 0.001\nduration = \xff1\n").is_ok());
    let csv = dir.join("bad.csv");
    assert!(std::fs::write(&csv, b"t,u3,u1,phi\n0,1,2,\xfe\n").is_ok());
    let p = path.to_string_lossy().to_string();
    let c = csv.to_string_lossy().to_string();
    for (args, expected) in [
        (vec!["simulate", &p], "line 2, column 12"),
        (vec!["tune", &p], "line 2, column 12"),
        (
            vec!["dh", "0", "0", "0", "--table", &p],
            "line 2, column 12",
        ),
        (
            vec![
                "lagrange",
                "--vehicle",
                &p,
                "--eta",
                "0,0,0",
                "--eta-dot",
                "0,0,0",
            ],
            "line 2, column 12",
        ),
        (vec!["identify", &c], "line 2, column 7"),
    ] {
        let err = one_line_error(&args);
        assert!(
            err.contains("not UTF-8") && err.contains(expected),
            "{args:?}: {err}"
        );
    }
}

/// Issue 14, item 6: clap's "required arguments were not provided" named no
/// argument for `quadlab dh` and `quadlab lagrange`.
#[test]
fn issue_14_6_missing_arguments_are_named() {
    let err = one_line_error(&["dh"]);
    assert!(
        err.contains("the following required arguments were not provided: <Q>..."),
        "{err}"
    );
    let err = one_line_error(&["lagrange", "--eta-dot", "0,0,0"]);
    assert!(
        err.contains("the following required arguments were not provided: --eta <ETA>"),
        "{err}"
    );
    let err = one_line_error(&["lagrange"]);
    assert!(err.contains("--eta <ETA> --eta-dot <ETA_DOT>"), "{err}");
}
