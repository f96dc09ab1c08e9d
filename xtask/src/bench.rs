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
    let native = core_benches()?;
    let base = crate::serve::spawn_static(dist)?;
    let out = Command::new("node")
        .arg(root.join("tests/e2e/bench.mjs"))
        .arg(&base)
        .env("NODE_PATH", root.join("tests/e2e/node_modules"))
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

fn figure(name: &str, value: impl Into<Value>, unit: &str) {
    println!(
        "{}",
        json!({"name": name, "value": value.into(), "unit": unit})
    );
}

/// The bytes a first visit transfers for code and style, gzip-compressed as
/// a server would send them: every `.wasm`, `.js` and `.css` in `dist/` that
/// `index.html` names (not the lesson preview's worker, fetched only when a
/// lesson file is previewed).
fn transfer_size(dist: &Path) -> Result<()> {
    let mut total_raw = 0u64;
    let mut total_gz = 0u64;
    let index = std::fs::read_to_string(dist.join("index.html"))
        .with_context(|| format!("reading {}/index.html", dist.display()))?;
    for entry in std::fs::read_dir(dist).with_context(|| format!("reading {}", dist.display()))? {
        let path = entry?.path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !matches!(ext, "wasm" | "js" | "css") || !index.contains(name) {
            continue;
        }
        let bytes = std::fs::read(&path)?;
        let mut gz = GzEncoder::new(Vec::new(), Compression::best());
        gz.write_all(&bytes)?;
        let gz = gz.finish()?;
        total_raw += bytes.len() as u64;
        total_gz += gz.len() as u64;
    }
    if total_raw == 0 {
        bail!("dist/ has no .wasm, .js or .css: did trunk build?");
    }
    figure("first-load-transfer-raw", total_raw, "bytes");
    figure("first-load-transfer-gzip", total_gz, "bytes");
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
