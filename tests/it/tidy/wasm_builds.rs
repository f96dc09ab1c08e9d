//! The three wasm modules share one compile of the lab and the core.
//!
//! trunk builds each module of `index.html` with its own `cargo build -p`
//! (the app, `quadlab-web`; the Lessons module, `quadlab-lessons`; the
//! preview worker, `quadlab-preview`), and cargo resolves features per
//! build. If a crate in the lab's dependency tree gets other features in
//! one build (e.g. `bytemuck`'s `derive` through wgpu in the app only), that
//! crate and everything above it (`wide`, `simba`, `nalgebra`, the core and
//! the lab) is compiled again for that module: measured on 2026-12-23, the
//! core and the lab were compiled three times in one release build. So the
//! Lessons and preview crates name the app's features of those crates, and
//! the app and the preview name the host feature that the Lessons module's
//! build script turns on (`phf_shared`'s `std`, under a proc-macro below the
//! lab): their `Cargo.toml`, "One compile". This check keeps it so, host
//! side included.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

/// The crates that trunk builds, one wasm module each (`index.html`).
const MODULES: [&str; 3] = ["quadlab-web", "quadlab-lessons", "quadlab-preview"];

/// `cargo tree` of `package` for the wasm target and its normal
/// dependencies, proc-macros (built for the host) included: their features
/// on the host change the crates that use them too. One line per crate and
/// side (a crate can be both a target and a host dependency).
fn wasm_tree(package: &str, format: &str) -> Result<Vec<String>, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .current_dir(&root)
        .args([
            "tree",
            "--quiet",
            "--locked",
            "--target",
            "wasm32-unknown-unknown",
            "--edges",
            "normal",
            "--prefix",
            "none",
            "--format",
            format,
            "--package",
            package,
        ])
        .output()
        .map_err(|e| format!("cargo tree could not start: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo tree -p {package} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            l.trim_end_matches(" (*)")
                .replace(" (proc-macro)", "")
                .to_owned()
        })
        .filter(|l| !l.is_empty())
        .collect())
}

/// `name version` → its feature sets (one for the target side, one for
/// the host side, if it is on both), in `module`'s build.
fn features_in(module: &str) -> Result<BTreeMap<String, BTreeSet<String>>, String> {
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in wasm_tree(module, "{p}|{f}")? {
        if let Some((crate_id, features)) = line.split_once('|') {
            map.entry(crate_key(crate_id))
                .or_default()
                .insert(features.to_owned());
        }
    }
    Ok(map)
}

/// `name version` of a `cargo tree` package id (`name vX.Y.Z (path)`).
fn crate_key(id: &str) -> String {
    id.split(" (").next().unwrap_or(id).trim().to_owned()
}

#[test]
fn the_lab_and_everything_below_it_get_the_same_features_in_every_wasm_module() -> Result<(), String>
{
    let lab: BTreeSet<String> = wasm_tree("quadlab-lab", "{p}")?
        .iter()
        .map(|id| crate_key(id))
        .collect();
    assert!(
        lab.iter().any(|c| c.starts_with("nalgebra "))
            && lab.iter().any(|c| c.starts_with("quadlab-core ")),
        "the lab's tree has no nalgebra or core: {lab:?}"
    );
    let mut builds: Vec<(&str, BTreeMap<String, BTreeSet<String>>)> = Vec::new();
    for module in MODULES {
        builds.push((module, features_in(module)?));
    }
    let mut differ = Vec::new();
    for krate in &lab {
        let seen: BTreeSet<&BTreeSet<String>> =
            builds.iter().filter_map(|(_, f)| f.get(krate)).collect();
        if seen.len() > 1 {
            let per: Vec<String> = builds
                .iter()
                .map(|(m, f)| {
                    let sets = f.get(krate).map_or_else(
                        || "absent".to_owned(),
                        |s| {
                            s.iter()
                                .map(|f| format!("[{f}]"))
                                .collect::<Vec<_>>()
                                .join(" ")
                        },
                    );
                    format!("{m}: {sets}")
                })
                .collect();
            differ.push(format!("{krate}: {}", per.join("; ")));
        }
        for (module, features) in &builds {
            assert!(
                features.contains_key(krate),
                "{krate} of the lab's tree is missing from {module}'s build"
            );
        }
    }
    assert!(
        differ.is_empty(),
        "these crates would be compiled once per wasm module (name the app's features in \
         web/lessons/Cargo.toml and web/preview/Cargo.toml):\n{}",
        differ.join("\n")
    );
    Ok(())
}
