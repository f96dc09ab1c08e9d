//! Idempotent installation of every tool the lab needs.
//!
//! Each step checks first and skips what is already installed at the right
//! version; an install that fails stops with a message naming the tool and
//! the command to run by hand.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// The trunk version known to build with rustc 1.95 (see shared/TOOLCHAIN.md).
pub const TRUNK_VERSION: &str = "0.21.14";
/// Rust targets: the browser and the STM32F3 (Cortex-M4F).
pub const RUST_TARGETS: [&str; 2] = ["wasm32-unknown-unknown", "thumbv7em-none-eabihf"];

/// What the set-up must provide.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Needs {
    /// Serving the lab: Rust targets, trunk, wasm-bindgen-cli, wasm-opt.
    Serve,
    /// Everything for `serve`, plus Chromium, chromedriver, lavapipe, the math
    /// font and the end-to-end test driver.
    Test,
}

/// Install whatever is missing for `needs`.
pub fn ensure(needs: Needs) -> Result<()> {
    let started = Instant::now();
    add_cargo_bin_to_path();
    let tools = cargo_tools()?;
    print_estimates(&tools);
    ensure_rust_targets()?;
    ensure_debian_packages(needs)?;
    for tool in &tools {
        ensure_cargo_tool(tool)?;
    }
    ensure_npm_packages(
        "tools",
        "the release-build optimiser (wasm-opt from npm binaryen)",
    )?;
    // trunk then finds the cache (xtask/src/wasm_opt.rs) before binaryen.
    let cache_bin = crate::wasm_opt::ensure_wrapper()?;
    prepend_to_path(&cache_bin);
    if needs == Needs::Test {
        ensure_npm_packages(
            "tests/e2e",
            "the end-to-end test driver (Playwright, driving Debian's Chromium)",
        )?;
        ensure_pymavlink()?;
    }
    let secs = started.elapsed().as_secs_f64();
    if secs > 5.0 {
        println!("xtask: set-up finished in {}", human(secs));
    }
    Ok(())
}

/// Puts `dir` at the front of `PATH` (once).
fn prepend_to_path(dir: &std::path::Path) {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut parts: Vec<PathBuf> = std::env::split_paths(&path).filter(|p| p != dir).collect();
    parts.insert(0, dir.to_path_buf());
    if let Ok(joined) = std::env::join_paths(parts) {
        set_path(joined);
    }
}

/// Make `~/.cargo/bin` (the tools cargo installs) and `tools/node_modules/.bin`
/// (wasm-opt) reachable, even when the caller's PATH lacks them.
fn add_cargo_bin_to_path() {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut parts: Vec<PathBuf> = std::env::split_paths(&path).collect();
    for bin in [
        cargo_home().join("bin"),
        crate::root().join("tools/node_modules/.bin"),
    ] {
        if !parts.iter().any(|p| p == &bin) {
            parts.insert(0, bin);
        }
    }
    if let Ok(joined) = std::env::join_paths(parts) {
        set_path(joined);
    }
}

#[allow(unsafe_code)]
fn set_path(joined: std::ffi::OsString) {
    // SAFETY: called before xtask starts any thread.
    unsafe { std::env::set_var("PATH", joined) };
}

fn cargo_home() -> PathBuf {
    if let Some(home) = std::env::var_os("CARGO_HOME") {
        return PathBuf::from(home);
    }
    let home = std::env::var_os("HOME").unwrap_or_else(|| "/root".into());
    PathBuf::from(home).join(".cargo")
}

fn ensure_rust_targets() -> Result<()> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .context("could not run `rustup target list --installed`: is rustup installed?")?;
    let installed = String::from_utf8_lossy(&out.stdout);
    let missing: Vec<&str> = RUST_TARGETS
        .iter()
        .copied()
        .filter(|t| !installed.lines().any(|l| l.trim() == *t))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let mut args = vec!["target", "add"];
    args.extend(missing.iter().copied());
    step(
        &format!("adding Rust targets {}", missing.join(", ")),
        "rustup",
        &args,
        "a few seconds",
    )
}

/// Debian packages the stage needs, with the file whose presence proves each.
fn debian_packages(needs: Needs) -> Vec<(&'static str, &'static str)> {
    let mut pkgs = vec![("nodejs", "/usr/bin/node"), ("npm", "/usr/bin/npm")];
    if needs == Needs::Test {
        pkgs.extend([
            ("chromium", "/usr/bin/chromium"),
            ("chromium-driver", "/usr/bin/chromedriver"),
            // The firmware's QEMU test (Cortex-M4F on mps2-an386).
            ("qemu-system-arm", "/usr/bin/qemu-system-arm"),
            (
                "mesa-vulkan-drivers",
                "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json",
            ),
            ("libvulkan1", "/usr/lib/x86_64-linux-gnu/libvulkan.so.1"),
            (
                "fonts-lmodern",
                "/usr/share/texmf/fonts/opentype/public/lm-math/latinmodern-math.otf",
            ),
        ]);
    }
    pkgs
}

fn ensure_debian_packages(needs: Needs) -> Result<()> {
    let missing: Vec<&str> = debian_packages(needs)
        .into_iter()
        .filter(|(name, file)| !Path::new(file).exists() && !dpkg_installed(name))
        .map(|(name, _)| name)
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let sudo = if is_root() { None } else { Some("sudo") };
    let run = |what: &str, args: &[&str]| -> Result<()> {
        match sudo {
            Some(s) => {
                let mut full = vec!["-n", "apt-get"];
                full.extend_from_slice(args);
                step(what, s, &full, "about a minute")
            }
            None => step(what, "apt-get", args, "about a minute"),
        }
    };
    run("updating the Debian package lists", &["update", "-q"])?;
    let mut args = vec!["install", "-y", "-q", "--no-install-recommends"];
    args.extend(missing.iter().copied());
    run(
        &format!("installing Debian packages {}", missing.join(" ")),
        &args,
    )
}

fn dpkg_installed(name: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", name])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("install ok installed"))
        .unwrap_or(false)
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// A tool that `cargo install` builds.
struct CargoTool {
    /// The binary, asked for `--version`.
    bin: &'static str,
    /// The version it must report.
    version: String,
    /// `cargo install …` arguments.
    args: Vec<String>,
    /// Arguments to try if `args` fails (trunk with its default features).
    fallback: Option<Vec<String>>,
    /// What the install costs, from the README's measurement.
    estimate: &'static str,
}

/// trunk and wasm-bindgen-cli, as the set-up installs them.
fn cargo_tools() -> Result<Vec<CargoTool>> {
    let strings = |a: &[&str]| a.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    let trunk = ["install", "trunk", "--version", TRUNK_VERSION, "--locked"];
    let wb = wasm_bindgen_version()?;
    Ok(vec![
        CargoTool {
            bin: "trunk",
            version: TRUNK_VERSION.to_owned(),
            // Without its default features (the update check and rustls:
            // the lab serves plain http on loopback and never updates trunk).
            args: strings(&[&trunk[..], &["--no-default-features"]].concat()),
            fallback: Some(strings(&trunk)),
            estimate: TRUNK_ESTIMATE,
        },
        // Without --locked: with it, wasm-bindgen-cli wants a webpki-roots
        // release that the registry mirror lacks (shared/TOOLCHAIN.md).
        CargoTool {
            bin: "wasm-bindgen",
            version: wb.clone(),
            args: strings(&["install", "wasm-bindgen-cli", "--version", &wb]),
            fallback: None,
            estimate: WASM_BINDGEN_ESTIMATE,
        },
    ])
}

/// Measured install times (README, "What the set-up installs"): on a
/// fresh, quiet machine on 2026-12-23 with [`INSTALL_PROFILE`], trunk took
/// 4 min 50 s and wasm-bindgen-cli 2 min 28 s; a machine shared with other
/// builds takes several times longer.
const TRUNK_ESTIMATE: &str = "about 5 minutes (far longer on a loaded machine)";
/// See [`TRUNK_ESTIMATE`].
const WASM_BINDGEN_ESTIMATE: &str = "about 2½ minutes";

/// The cheaper profile the tools are built with: they need no full release
/// optimisation, and this roughly halves their build (README).
const INSTALL_PROFILE: [(&str, &str); 4] = [
    ("CARGO_PROFILE_RELEASE_LTO", "false"),
    ("CARGO_PROFILE_RELEASE_CODEGEN_UNITS", "16"),
    ("CARGO_PROFILE_RELEASE_OPT_LEVEL", "1"),
    ("CARGO_PROFILE_RELEASE_DEBUG", "0"),
];

/// One target directory for every tool install, so that their common
/// dependencies (tokio, hyper, serde, …) build once.
fn install_target_dir() -> PathBuf {
    std::env::temp_dir().join("quadlab-tool-build")
}

/// Print, before anything is built, one line per tool still to install
/// with what it costs, so that a newcomer knows the wait.
fn print_estimates(tools: &[CargoTool]) {
    for tool in tools {
        if tool_version(tool.bin).as_deref() != Some(tool.version.as_str()) {
            println!(
                "xtask: set-up will build {} {} once: {} on 2 cores",
                tool.bin, tool.version, tool.estimate
            );
        }
    }
}

/// The environment of a tool's `cargo install`: [`INSTALL_PROFILE`] and
/// the shared target directory, each unless the caller set it already.
fn install_env() -> Vec<(String, String)> {
    let mut env: Vec<(String, String)> = INSTALL_PROFILE
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    env.push((
        "CARGO_TARGET_DIR".to_owned(),
        install_target_dir().to_string_lossy().into_owned(),
    ));
    env.retain(|(k, _)| std::env::var_os(k).is_none());
    env
}

/// Install a cargo tool unless `<bin> --version` already reports its version.
fn ensure_cargo_tool(tool: &CargoTool) -> Result<()> {
    let (bin, version) = (tool.bin, tool.version.as_str());
    if tool_version(bin).as_deref() == Some(version) {
        return Ok(());
    }
    let env = install_env();
    let what = format!("installing {bin} {version} (cargo install)");
    let args: Vec<&str> = tool.args.iter().map(String::as_str).collect();
    let first = step_with_env(&what, "cargo", &args, &env, tool.estimate);
    if let Err(err) = first {
        let Some(fallback) = &tool.fallback else {
            return Err(err);
        };
        println!("xtask: {err:#}\nxtask: trying again with {bin}'s default features");
        let args: Vec<&str> = fallback.iter().map(String::as_str).collect();
        step_with_env(&what, "cargo", &args, &env, tool.estimate)?;
    }
    match tool_version(bin) {
        Some(v) if v == version => Ok(()),
        other => bail!(
            "{bin} {version} was installed but `{bin} --version` reports {other:?}; \
             is another {bin} earlier on PATH?"
        ),
    }
}

/// The version a tool reports as the last word of `--version`'s first line.
pub fn tool_version(bin: &str) -> Option<String> {
    let out = Command::new(bin)
        .arg("--version")
        .stderr(Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .next()?
        .split_whitespace()
        .nth(1)
        .map(str::to_owned)
}

/// wasm-bindgen's version as recorded in Cargo.lock: the CLI must match it.
pub fn wasm_bindgen_version() -> Result<String> {
    let lock_path = crate::root().join("Cargo.lock");
    let lock = std::fs::read_to_string(&lock_path)
        .with_context(|| format!("reading {}", lock_path.display()))?;
    let mut lines = lock.lines();
    while let Some(line) = lines.next() {
        if line.trim() == "name = \"wasm-bindgen\""
            && let Some(v) = lines
                .next()
                .and_then(|l| l.trim().strip_prefix("version = "))
        {
            return Ok(v.trim_matches('"').to_owned());
        }
    }
    bail!("Cargo.lock has no wasm-bindgen entry")
}

/// `npm ci` in `dir` (relative to the root) unless its `node_modules` is
/// at least as new as its `package-lock.json`.
fn ensure_npm_packages(dir: &str, what: &str) -> Result<()> {
    let dir = crate::root().join(dir);
    let modified = |p: PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let installed = modified(dir.join("node_modules/.package-lock.json"));
    let locked = modified(dir.join("package-lock.json"));
    if matches!((installed, locked), (Some(i), Some(l)) if i >= l) {
        return Ok(());
    }
    let dir_s = dir.to_string_lossy().into_owned();
    step(
        &format!("installing {what} (npm ci in {dir_s})"),
        "npm",
        &["ci", "--no-audit", "--no-fund", "--prefix", &dir_s],
        "about 10 seconds",
    )
}

/// The pymavlink the MAVLink bridge's acceptance tests drive it with.
pub const PYMAVLINK_VERSION: &str = "2.4.50";

/// The tests' own Python venv, `target/pyvenv`, with pymavlink at
/// [`PYMAVLINK_VERSION`] (the MAVLink stage's ground station); skipped
/// when that version is already there.
fn ensure_pymavlink() -> Result<()> {
    let venv = crate::root().join("target/pyvenv");
    let python = venv.join("bin/python");
    let installed = Command::new(&python)
        .args([
            "-c",
            "import importlib.metadata as m; print(m.version('pymavlink'))",
        ])
        .stderr(Stdio::null())
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned());
    if installed.as_deref() == Some(PYMAVLINK_VERSION) {
        return Ok(());
    }
    let venv_s = venv.to_string_lossy().into_owned();
    if !python.exists() {
        step(
            "creating the MAVLink tests' Python venv",
            "python3",
            &["-m", "venv", &venv_s],
            "under a minute",
        )?;
    }
    let python_s = python.to_string_lossy().into_owned();
    step(
        &format!("installing pymavlink {PYMAVLINK_VERSION} into {venv_s}"),
        &python_s,
        &[
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            &format!("pymavlink=={PYMAVLINK_VERSION}"),
        ],
        "about a minute",
    )
}

/// Run one install step, printing what it does and how long it took.
fn step(what: &str, program: &str, args: &[&str], duration: &str) -> Result<()> {
    step_with_env(what, program, args, &[], duration)
}

/// [`step`] with extra environment variables, which the by-hand command
/// of a failure repeats.
fn step_with_env(
    what: &str,
    program: &str,
    args: &[&str],
    env: &[(String, String)],
    duration: &str,
) -> Result<()> {
    println!("xtask: {what}: {duration}…");
    let started = Instant::now();
    let status = Command::new(program)
        .args(args)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .status();
    let prefix: String = env.iter().map(|(k, v)| format!("{k}={v} ")).collect();
    let by_hand = format!("{prefix}{program} {}", args.join(" "));
    match status {
        Ok(s) if s.success() => {
            println!(
                "xtask: {what}: done in {}",
                human(started.elapsed().as_secs_f64())
            );
            Ok(())
        }
        Ok(s) => bail!("{what} failed ({s}). Run it by hand to see why:\n    {by_hand}"),
        Err(e) => bail!(
            "{what} failed: could not start `{program}` ({e}). Run it by hand:\n    {by_hand}"
        ),
    }
}

/// `12.3 s` or `7 min 16 s`.
pub fn human(secs: f64) -> String {
    if secs < 60.0 {
        format!("{secs:.1} s")
    } else {
        let whole = secs.round() as u64;
        format!("{} min {} s", whole / 60, whole % 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_install_names_the_tool_and_the_command() {
        let err = step(
            "installing trunk 0.21.14",
            "false",
            &["install", "trunk"],
            "a moment",
        )
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
        assert!(err.contains("installing trunk 0.21.14 failed"), "{err}");
        assert!(err.contains("Run it by hand"), "{err}");
        assert!(err.contains("false install trunk"), "{err}");
    }

    #[test]
    fn a_missing_program_is_a_clear_error() {
        let err = step(
            "installing x",
            "quadlab-no-such-program",
            &["a"],
            "a moment",
        )
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
        assert!(
            err.contains("could not start `quadlab-no-such-program`"),
            "{err}"
        );
        assert!(err.contains("quadlab-no-such-program a"), "{err}");
    }

    #[test]
    fn a_failed_install_repeats_its_environment_in_the_command_by_hand() {
        let env = [("CARGO_PROFILE_RELEASE_LTO".to_owned(), "false".to_owned())];
        let err = step_with_env("installing x", "false", &["install", "x"], &env, "a moment")
            .err()
            .map(|e| format!("{e:#}"))
            .unwrap_or_default();
        assert!(
            err.contains("CARGO_PROFILE_RELEASE_LTO=false false install x"),
            "{err}"
        );
    }

    #[test]
    fn tools_build_with_the_cheap_profile_in_one_target_dir() {
        let env = install_env();
        for (key, value) in INSTALL_PROFILE.iter().chain(&[("CARGO_TARGET_DIR", "")]) {
            if std::env::var_os(key).is_some() {
                continue; // the caller's own setting wins
            }
            let found = env.iter().find(|(k, _)| k == key);
            assert!(found.is_some(), "{key} missing from {env:?}");
            if !value.is_empty() {
                assert_eq!(found.map(|(_, v)| v.as_str()), Some(*value));
            }
        }
        let tools = cargo_tools().unwrap_or_default();
        let trunk = tools
            .iter()
            .find(|t| t.bin == "trunk")
            .map(|t| t.args.join(" "));
        let trunk = trunk.unwrap_or_default();
        assert!(
            trunk.contains("--locked") && trunk.contains("--no-default-features"),
            "{trunk}"
        );
        let fallback = tools
            .iter()
            .find_map(|t| t.fallback.clone())
            .unwrap_or_default();
        assert!(
            !fallback.iter().any(|a| a == "--no-default-features"),
            "{fallback:?}"
        );
    }

    #[test]
    fn the_cli_version_follows_the_lockfile() {
        let v = wasm_bindgen_version().unwrap_or_default();
        assert_eq!(v, "0.2.130", "Cargo.lock pins wasm-bindgen =0.2.130");
    }

    #[test]
    fn human_durations() {
        assert_eq!(human(4.44), "4.4 s");
        assert_eq!(human(436.7), "7 min 17 s");
    }
}
