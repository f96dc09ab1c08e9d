//! The `quadlab` binary as a user runs it: exit status and one-line errors.

use std::process::{Command, Output};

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
