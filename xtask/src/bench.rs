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
    core_benches()?;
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
    print!("{}", String::from_utf8_lossy(&out.stdout));
    Ok(())
}

fn figure(name: &str, value: impl Into<Value>, unit: &str) {
    println!(
        "{}",
        json!({"name": name, "value": value.into(), "unit": unit})
    );
}

/// The bytes a first visit transfers for code and style, gzip-compressed as
/// a server would send them: every `.wasm`, `.js` and `.css` in `dist/`.
fn transfer_size(dist: &Path) -> Result<()> {
    let mut total_raw = 0u64;
    let mut total_gz = 0u64;
    for entry in std::fs::read_dir(dist).with_context(|| format!("reading {}", dist.display()))? {
        let path = entry?.path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "wasm" | "js" | "css") {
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

/// The core's own benchmarks, from `quadlab bench` (release build), once the
/// CLI has them: `{"name": .., "steps_per_second": N}` lines.
fn core_benches() -> Result<()> {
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
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: Value = serde_json::from_str(line)
            .with_context(|| format!("`quadlab bench` printed a line that is not JSON: {line}"))?;
        let name = v["name"].as_str().unwrap_or("unnamed");
        if let Some(sps) = v.get("steps_per_second") {
            figure(name, sps.clone(), "steps/s");
        } else if let (Some(value), Some(unit)) = (v.get("value"), v["unit"].as_str()) {
            figure(name, value.clone(), unit);
        }
    }
    Ok(())
}
