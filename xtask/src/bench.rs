//! `cargo xtask bench`: one JSON line per measured figure,
//! `{"name": ..., "value": ..., "unit": ...}`.
//!
//! Figures are measured in one run on a shared, noisy machine: compare
//! ratios taken in the same run, not absolute numbers across runs.

use anyhow::{Context, Result, bail};
use flate2::Compression;
use flate2::write::GzEncoder;
use serde_json::{Value, json};
use std::io::Write;
use std::path::Path;
use std::process::Command;

/// Entry point of `cargo xtask bench`.
pub fn main() -> Result<()> {
    crate::setup::ensure(crate::setup::Needs::Test)?;
    crate::serve::build_release()?;
    let root = crate::root();
    let dist = root.join("dist");
    transfer_size(&dist)?;
    firmware_size()?;
    let native = core_benches()?;
    sweep_times(SWEEP_RUNS)?;
    // Cross-origin isolated: 5 µs frame times instead of 100 µs.
    let base = crate::serve::spawn_static_with(dist, crate::serve::Isolation::CrossOrigin)?;
    // The Device part feeds the page from `quadlab sitl --stdio`: the
    // release CLI that `core_benches` ran.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| root.join("target"), std::path::PathBuf::from);
    let out = Command::new("node")
        .arg(root.join("tests/e2e/bench.mjs"))
        .arg(&base)
        .env("NODE_PATH", root.join("tests/e2e/node_modules"))
        .env("QUADLAB_BIN", target.join("release").join("quadlab"))
        .output()
        .context("could not start node for the browser benchmarks")?;
    std::io::stderr().write_all(&out.stderr)?;
    if !out.status.success() {
        bail!("the browser benchmarks failed ({})", out.status);
    }
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        println!("{line}");
        // The wasm build against the native one, measured in this same run.
        let Ok(v) = serde_json::from_str::<Value>(line) else {
            continue;
        };
        let (Some(name), Some(wasm)) = (v["name"].as_str(), v["value"].as_f64()) else {
            continue;
        };
        if let Some(base) = name.strip_suffix("-wasm")
            && let Some((_, native)) = native.iter().find(|(n, _)| n == base)
            && *native > 0.0
        {
            figure(
                &format!("{base}-wasm-to-native"),
                (wasm / native * 1000.0).round() / 1000.0,
                "ratio",
            );
        }
    }
    Ok(())
}

/// The firmware's flash and static RAM (issue 13 budgets: 96 KiB, 16 KiB),
/// from a fresh chip build.
fn firmware_size() -> Result<()> {
    crate::firmware::build()?;
    let s = crate::firmware::size()?;
    figure("firmware-flash", s.flash, "bytes");
    figure("firmware-static-ram", s.ram, "bytes");
    Ok(())
}

fn figure(name: &str, value: impl Into<Value>, unit: &str) {
    println!(
        "{}",
        json!({"name": name, "value": value.into(), "unit": unit})
    );
}

/// The bytes a first visit transfers for code and style, gzip-compressed as
/// a server would send them: every `.wasm`, `.js` and `.css` in `dist/` that
/// `index.html` names, and the wasm-bindgen JS snippets the main module
/// imports (`dist/snippets/`). Not the Lessons module nor the lesson
/// preview's worker, fetched only on `#/lessons` and for a preview; the
/// Lessons module's own size is reported beside it.
fn transfer_size(dist: &Path) -> Result<()> {
    let index = std::fs::read_to_string(dist.join("index.html"))
        .with_context(|| format!("reading {}/index.html", dist.display()))?;
    let mut first = Sizes::default();
    for entry in std::fs::read_dir(dist).with_context(|| format!("reading {}", dist.display()))? {
        let path = entry?.path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !matches!(ext, "wasm" | "js" | "css") || !index.contains(name) {
            continue;
        }
        first.add(&path)?;
    }
    if first.raw == 0 {
        bail!("dist/ has no .wasm, .js or .css: did trunk build?");
    }
    let mut snippets = vec![dist.join("snippets")];
    while let Some(dir) = snippets.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries {
            let path = entry?.path();
            if path.is_dir() {
                snippets.push(path);
            } else if path.extension().and_then(|e| e.to_str()) == Some("js") {
                first.add(&path)?;
            }
        }
    }
    figure("first-load-transfer-raw", first.raw, "bytes");
    figure("first-load-transfer-gzip", first.gzip, "bytes");
    let mut lessons = Sizes::default();
    for name in ["quadlab-lessons.js", "quadlab-lessons_bg.wasm"] {
        lessons.add(&dist.join(name))?;
    }
    figure("lessons-module-transfer-gzip", lessons.gzip, "bytes");
    Ok(())
}

/// Raw and `gzip -9` byte counts of some files.
#[derive(Default)]
struct Sizes {
    raw: u64,
    gzip: u64,
}

impl Sizes {
    fn add(&mut self, path: &Path) -> Result<()> {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let mut gz = GzEncoder::new(Vec::new(), Compression::best());
        gz.write_all(&bytes)?;
        let gz = gz.finish()?;
        self.raw += bytes.len() as u64;
        self.gzip += gz.len() as u64;
        Ok(())
    }
}

/// Runs of the sweep figure: the 10,000 closed-loop 5 s roll steps.
const SWEEP_RUNS: u32 = 10_000;

/// Times the sweep is timed on one core and on all (the best of each).
const SWEEP_REPEATS: usize = 2;

/// `quadlab sweep` of `runs` fig8 roll steps (5 s at dt = 1 ms, the gains
/// tuned once and written into the file, the vehicle mass drawn per run),
/// on one core and on all: the wall time of each (the best of
/// [`SWEEP_REPEATS`]), their ratio, and whether all the CSVs are the same
/// bytes (they must be).
fn sweep_times(runs: u32) -> Result<()> {
    let root = crate::root();
    let dir = std::env::temp_dir().join(format!("quadlab-bench-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let scenario = dir.join("fig8-tuned.toml");
    std::fs::copy(
        root.join("examples/scenarios/fig8-roll-step.toml"),
        &scenario,
    )
    .context("copying the fig8 scenario")?;
    let quadlab = |args: &[&str]| -> Result<(f64, Vec<u8>)> {
        let start = std::time::Instant::now();
        let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .current_dir(&root)
            .args(["run", "--quiet", "--release", "-p", "quadlab-cli", "--"])
            .args(args)
            .output()
            .context("could not run `quadlab`")?;
        if !out.status.success() {
            bail!(
                "`quadlab {}` failed: {}",
                args.join(" "),
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        Ok((start.elapsed().as_secs_f64(), out.stdout))
    };
    let path = scenario.to_string_lossy().to_string();
    quadlab(&["tune", &path, "--write"])?;
    let runs = runs.to_string();
    let sweep = |jobs: &str| {
        quadlab(&[
            "sweep",
            &path,
            "--random",
            "vehicle.mass=normal(0.468,0.02)",
            "--runs",
            &runs,
            "--seed",
            "1",
            "--jobs",
            jobs,
        ])
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // The best of SWEEP_REPEATS runs each, alternating: one slow minute of
    // the shared host must not decide the ratio (measured 2026-12-24: 1.75×
    // in one run, 1.93–1.95× in the runs before and after). Every run must
    // write the same bytes.
    let (mut one_s, mut all_s) = (f64::INFINITY, f64::INFINITY);
    let mut csvs = Vec::new();
    for _ in 0..SWEEP_REPEATS {
        let (s, csv) = sweep("1")?;
        one_s = one_s.min(s);
        csvs.push(csv);
        let (s, csv) = sweep(&cores.to_string())?;
        all_s = all_s.min(s);
        csvs.push(csv);
    }
    let one = csvs.first().cloned().unwrap_or_default();
    let same = csvs.iter().all(|c| *c == one);
    let _ = std::fs::remove_dir_all(&dir);
    let rows = one
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        .saturating_sub(1);
    figure(
        &format!("sweep-{runs}-roll-steps-5s-1-core"),
        (one_s * 100.0).round() / 100.0,
        "s",
    );
    figure(
        &format!("sweep-{runs}-roll-steps-5s-{cores}-cores"),
        (all_s * 100.0).round() / 100.0,
        "s",
    );
    figure(
        "sweep-all-cores-speed-up",
        (one_s / all_s * 100.0).round() / 100.0,
        "ratio",
    );
    figure("sweep-rows", rows as u64, "rows");
    if !same {
        bail!("`quadlab sweep` runs (`--jobs 1` and `--jobs {cores}`) wrote different CSVs");
    }
    figure("sweep-1-core-equals-all-cores", true, "bool");
    Ok(())
}

/// The core's own benchmarks, from `quadlab bench` (release build):
/// `{"name": .., "steps_per_second": N}` lines. Returns (name, steps/s).
fn core_benches() -> Result<Vec<(String, f64)>> {
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(crate::root())
        .args([
            "run",
            "--quiet",
            "--release",
            "-p",
            "quadlab-cli",
            "--",
            "bench",
        ])
        .output()
        .context("could not run `quadlab bench`")?;
    if !out.status.success() {
        eprintln!(
            "xtask: `quadlab bench` failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        bail!("`quadlab bench` failed ({})", out.status);
    }
    let mut found = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: Value = serde_json::from_str(line)
            .with_context(|| format!("`quadlab bench` printed a line that is not JSON: {line}"))?;
        let name = v["name"].as_str().unwrap_or("unnamed");
        if let Some(sps) = v.get("steps_per_second") {
            figure(name, sps.clone(), "steps/s");
            found.push((name.to_owned(), sps.as_f64().unwrap_or(0.0)));
        } else if let (Some(value), Some(unit)) = (v.get("value"), v["unit"].as_str()) {
            figure(name, value.clone(), unit);
        }
    }
    Ok(found)
}
