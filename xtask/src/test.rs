//! `cargo xtask test`: every check CI runs, in one order, with a summary.

use crate::setup::{self, human};
use anyhow::{Context, Result, bail};
use std::process::{Command, ExitCode};
use std::time::Instant;

/// A test stage: its name (for `--only`), what it checks, and how to run it.
struct Stage {
    name: &'static str,
    /// The `--only` group it belongs to (`wasm` covers both wasm runs).
    group: &'static str,
    what: &'static str,
    run: fn() -> Result<()>,
}

const STAGES: &[Stage] = &[
    Stage {
        name: "fmt",
        group: "fmt",
        what: "cargo fmt --check (workspace and firmware)",
        run: fmt,
    },
    Stage {
        name: "clippy",
        group: "clippy",
        what: "clippy -D warnings, native and wasm32",
        run: clippy,
    },
    Stage {
        name: "native",
        group: "native",
        what: "native tests of the whole workspace (incl. lavapipe rendering)",
        run: native,
    },
    Stage {
        name: "mavlink",
        group: "mavlink",
        what: "MAVLink bridge: pymavlink drives quadlab sitl --mavlink and quadlab bridge",
        run: mavlink,
    },
    Stage {
        name: "lessons",
        group: "lessons",
        what: "quadlab lessons check lessons",
        run: lessons,
    },
    Stage {
        name: "core-thumbv7em",
        group: "core-thumbv7em",
        what: "quadlab-core, no_std, for thumbv7em-none-eabihf",
        run: core_thumb,
    },
    Stage {
        name: "wasm-webgl2",
        group: "wasm",
        what: "wasm tests in headless Chromium on WebGL2",
        run: wasm_webgl2,
    },
    Stage {
        name: "wasm-webgpu",
        group: "wasm",
        what: "wasm tests in headless Chromium on WebGPU",
        run: wasm_webgpu,
    },
    Stage {
        name: "firmware",
        group: "firmware",
        what: "firmware: chip build (0 warnings), sizes, host tests, QEMU test",
        run: firmware,
    },
    Stage {
        name: "e2e",
        group: "e2e",
        what: "release build end to end in headless Chromium",
        run: e2e,
    },
    Stage {
        name: "dist",
        group: "dist",
        what: "cargo xtask dist: a fixture course under /course/ on a static server, offline, updates",
        run: dist,
    },
    Stage {
        name: "serve-watch",
        group: "serve-watch",
        what: "cargo xtask serve's build: Simulator at ×1, rebuild on a lesson change",
        run: crate::serve::check_rebuild_on_lesson_change,
    },
];

/// Entry point of `cargo xtask test [--only STAGE] [--list]`.
pub fn main(args: &[String]) -> ExitCode {
    if args.iter().any(|a| a == "--list") {
        for s in STAGES {
            println!("{:<16} {}", s.name, s.what);
        }
        return ExitCode::SUCCESS;
    }
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .cloned();
    if let Some(only) = &only
        && !STAGES.iter().any(|s| s.name == only || s.group == only)
    {
        eprintln!("xtask: unknown stage '{only}'; `cargo xtask test --list` lists them");
        return ExitCode::FAILURE;
    }
    let started = Instant::now();
    if let Err(err) = setup::ensure(setup::Needs::Test) {
        eprintln!("xtask: set-up failed: {err:#}");
        println!("0 passed, 1 failed");
        return ExitCode::FAILURE;
    }
    let mut results = Vec::new();
    for stage in STAGES {
        if let Some(only) = &only
            && stage.name != only
            && stage.group != only
        {
            continue;
        }
        println!("\n==> xtask test: {} ({})", stage.name, stage.what);
        let t = Instant::now();
        let outcome = (stage.run)();
        let secs = t.elapsed().as_secs_f64();
        if let Err(err) = &outcome {
            eprintln!(
                "xtask: stage '{}' FAILED: {err:#}\n       reproduce it alone with: cargo xtask test --only {}",
                stage.name, stage.name
            );
        }
        results.push((stage.name, outcome.map_err(|e| format!("{e:#}")), secs));
    }
    println!("\nxtask test summary:");
    for (name, outcome, secs) in &results {
        let verdict = match outcome {
            Ok(()) => "pass".to_owned(),
            Err(e) => format!("FAIL  ({})", e.lines().next().unwrap_or("")),
        };
        println!("  {name:<16} {:>10}  {verdict}", human(*secs));
    }
    println!(
        "  total            {:>10}",
        human(started.elapsed().as_secs_f64())
    );
    let failed = results.iter().filter(|r| r.1.is_err()).count();
    let passed = results.len() - failed;
    println!("{passed} passed, {failed} failed");
    if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// Run a command in the workspace root; fail with the command line.
pub fn run(cmd: &mut Command) -> Result<()> {
    if cmd.get_current_dir().is_none() {
        cmd.current_dir(crate::root());
    }
    let line = format!(
        "{} {}",
        cmd.get_program().to_string_lossy(),
        cmd.get_args()
            .map(|a| a.to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(" ")
    );
    let status = cmd
        .status()
        .with_context(|| format!("could not start `{line}`"))?;
    if !status.success() {
        bail!("`{line}` failed ({status})");
    }
    Ok(())
}

fn cargo(args: &[&str]) -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(args);
    cmd
}

fn fmt() -> Result<()> {
    run(&mut cargo(&["fmt", "--all", "--check"]))?;
    // The firmware is its own workspace.
    run(&mut cargo(&[
        "fmt",
        "--all",
        "--check",
        "--manifest-path",
        "firmware/Cargo.toml",
    ]))
}

fn clippy() -> Result<()> {
    run(&mut cargo(&[
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]))?;
    run(&mut cargo(&[
        "clippy",
        "-p",
        "quadlab-core",
        "-p",
        "quadlab-web",
        "-p",
        "quadlab-lessons",
        "-p",
        "quadlab-preview",
        "-p",
        "quadlab-dom",
        "--target",
        "wasm32-unknown-unknown",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]))
}

fn native() -> Result<()> {
    // The Vulkan loader probes Wayland and complains without a runtime dir;
    // give the lavapipe tests a private one.
    let xdg = std::env::temp_dir().join("quadlab-xdg-runtime");
    std::fs::create_dir_all(&xdg)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&xdg, std::fs::Permissions::from_mode(0o700))?;
    }
    // The pymavlink tests are the `mavlink` stage's.
    run(cargo(&["test", "--workspace", "--", "--skip", "pymavlink::"]).env("XDG_RUNTIME_DIR", &xdg))
}

/// The MAVLink bridge's acceptance tests: pymavlink (in the set-up's
/// `target/pyvenv`) as the ground station of `quadlab sitl --mavlink` and
/// of `quadlab bridge` in front of `quadlab sitl --pty`.
fn mavlink() -> Result<()> {
    run(&mut cargo(&[
        "test",
        "-p",
        "quadlab-cli",
        "--test",
        "bin",
        "pymavlink::",
    ]))
}

fn lessons() -> Result<()> {
    run(&mut cargo(&[
        "run",
        "-q",
        "-p",
        "quadlab-cli",
        "--",
        "lessons",
        "check",
        "lessons",
    ]))
}

fn core_thumb() -> Result<()> {
    run(&mut cargo(&[
        "build",
        "-p",
        "quadlab-core",
        "--no-default-features",
        "--features",
        "libm",
        "--target",
        "thumbv7em-none-eabihf",
    ]))
}

/// The wasm tests of `quadlab-web` in headless Chromium, with the Chrome
/// arguments of `tests/webdriver/<backend>.json`. The tests read
/// `QUADLAB_EXPECT_BACKEND` at compile time and fail if the renderer did not
/// start on that backend, so a silent fallback cannot pass as WebGPU.
fn wasm(backend: &str) -> Result<()> {
    let root = crate::root();
    let json = root.join(format!("tests/webdriver/{backend}.json"));
    run(cargo(&[
        "test",
        "-p",
        "quadlab-web",
        "-p",
        "quadlab-lessons",
        "--target",
        "wasm32-unknown-unknown",
    ])
    .env("QUADLAB_EXPECT_BACKEND", backend)
    .env(
        "CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER",
        "wasm-bindgen-test-runner",
    )
    .env("CHROMEDRIVER", "/usr/bin/chromedriver")
    .env("WASM_BINDGEN_TEST_WEBDRIVER_JSON", &json)
    // Software rendering (SwiftShader) is slow to start: allow 2 minutes.
    .env("WASM_BINDGEN_TEST_TIMEOUT", "120"))
}

fn wasm_webgl2() -> Result<()> {
    wasm("webgl2")
}

fn wasm_webgpu() -> Result<()> {
    wasm("webgpu")
}

fn firmware() -> Result<()> {
    // Build for the chip with zero warnings, print flash/RAM against the
    // budgets, run the library's host tests and the QEMU test.
    crate::firmware::test()
}

/// The scripts of `tests/e2e/` that other stages run (or that are shared).
const NOT_E2E: [&str; 3] = ["lib.mjs", "dist.mjs", "realtime.mjs"];

/// The end-to-end scripts: every `tests/e2e/*.mjs` except the shared
/// `lib*.mjs` (`lib.mjs`, `lib_serial.mjs`), the benchmarks (`bench*.mjs`)
/// and the scripts of the `dist` and `serve-watch` stages ([`NOT_E2E`]),
/// in name order.
fn e2e_scripts(dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>> {
    let mut scripts = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.ends_with(".mjs")
            && !NOT_E2E.contains(&name)
            && !name.starts_with("bench")
            && !name.starts_with("lib")
        {
            scripts.push(path);
        }
    }
    scripts.sort();
    Ok(scripts)
}

fn e2e() -> Result<()> {
    crate::serve::build_release()?;
    let root = crate::root();
    // The device tests run `quadlab identify`, and `device_serial.mjs`
    // bridges the page's fake WebSerial port to `quadlab sitl --stdio`:
    // the dev-profile CLI the `native` stage built (its physics crates are
    // optimised; a release build of the CLI alone took 1½ min in CI).
    run(&mut cargo(&["build", "-q", "-p", "quadlab-cli"]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| root.join("target"), std::path::PathBuf::from);
    let quadlab = target.join("debug").join("quadlab");
    let base = crate::serve::spawn_static(root.join("dist"))?;
    let mut failed = Vec::new();
    for script in e2e_scripts(&root.join("tests/e2e"))? {
        println!("xtask: e2e {}", script.display());
        if let Err(e) = run(Command::new("node")
            .arg(&script)
            .arg(&base)
            .env("NODE_PATH", root.join("tests/e2e/node_modules"))
            .env("QUADLAB_BIN", &quadlab))
        {
            failed.push(format!("{}: {e}", script.display()));
        }
    }
    if !failed.is_empty() {
        bail!("end-to-end scripts failed:\n{}", failed.join("\n"));
    }
    Ok(())
}

/// `node tests/e2e/SCRIPT ARGS…` with the test driver's modules.
pub fn node_e2e(script: &str, args: &[&std::ffi::OsStr]) -> Result<()> {
    let root = crate::root();
    run(Command::new("node")
        .arg(root.join("tests/e2e").join(script))
        .args(args)
        .env("NODE_PATH", root.join("tests/e2e/node_modules")))
}

/// `cargo xtask dist` as an instructor runs it: a broken course stops with
/// `file:line:col` and writes nothing; the two-lesson fixture course, and a
/// second build of it with a changed lesson, both for `/course/`; then
/// `tests/e2e/dist.mjs` serves them with a plain static server (online,
/// offline, the update).
fn dist() -> Result<()> {
    use crate::dist::{Options, build};
    let root = crate::root();
    let work = std::env::temp_dir().join(format!("quadlab-dist-stage-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let options = |lessons: std::path::PathBuf, out: &str| Options {
        lessons,
        out: work.join(out),
        base_path: "/course/".to_owned(),
    };
    let result = (|| {
        let t = Instant::now();
        let broken = build(&options(
            root.join("tests/fixtures/course-broken"),
            "broken",
        ));
        let err = match broken {
            Ok(_) => bail!("cargo xtask dist accepted tests/fixtures/course-broken"),
            Err(e) => format!("{e:#}"),
        };
        let located = err.lines().any(|l| {
            l.contains("02-tilt-and-thrust.md:")
                && l.split(':').filter(|p| p.parse::<u32>().is_ok()).count() >= 2
        });
        if !located {
            bail!("the broken course's error has no file:line:col:\n{err}");
        }
        if work.join("broken").exists() {
            bail!(
                "cargo xtask dist wrote {} for a broken course",
                work.join("broken").display()
            );
        }
        println!(
            "xtask: the broken course stopped the build ({:.0} s):\n{err}",
            t.elapsed().as_secs_f64()
        );

        let t = Instant::now();
        let a = build(&options(root.join("tests/fixtures/course"), "site-a"))?;
        println!(
            "xtask: first site built in {}",
            human(t.elapsed().as_secs_f64())
        );
        // The second build: the same course, one lesson changed.
        let course_b = work.join("course-b");
        std::fs::create_dir_all(&course_b)?;
        for entry in std::fs::read_dir(root.join("tests/fixtures/course"))? {
            let entry = entry?;
            std::fs::copy(entry.path(), course_b.join(entry.file_name()))?;
        }
        let changed = course_b.join("01-hover-by-hand.md");
        let text = std::fs::read_to_string(&changed)?;
        std::fs::write(
            &changed,
            format!(
                "{}\n\nSecond build of the fixture course: this paragraph is new.\n",
                text.trim_end()
            ),
        )?;
        let t = Instant::now();
        let b = build(&options(course_b, "site-b"))?;
        println!(
            "xtask: second site built in {}",
            human(t.elapsed().as_secs_f64())
        );
        node_e2e("dist.mjs", &[a.as_os_str(), b.as_os_str()])
    })();
    let _ = std::fs::remove_dir_all(&work);
    result
}
