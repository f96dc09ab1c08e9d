//! Architecture boundaries, enforced (ARCHITECTURE.md, "Invariants"):
//! `quadlab-core` must stay platform-free and do no IO, so nothing it
//! depends on, even transitively, may be a browser, GPU or microcontroller
//! crate or a file format.

use std::collections::{BTreeMap, BTreeSet};

/// Crates the core must never reach: platform crates (it is a shell's job
/// to talk to a browser, a GPU or a board) and file formats (it does no IO).
const FORBIDDEN: [&str; 8] = [
    "web-sys",
    "js-sys",
    "wasm-bindgen",
    "wgpu",
    "embassy-executor",
    "embassy-stm32",
    "cortex-m",
    "toml",
];

/// `name → dependency names` from Cargo.lock (versions stripped).
fn lock_graph() -> BTreeMap<String, Vec<String>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.lock");
    // An unreadable lockfile gives an empty graph, which the tests reject.
    let lock = std::fs::read_to_string(path).unwrap_or_default();
    let mut graph = BTreeMap::new();
    for block in lock.split("[[package]]").skip(1) {
        let mut name = None;
        let mut deps = Vec::new();
        let mut in_deps = false;
        for line in block.lines() {
            let line = line.trim();
            if let Some(n) = line.strip_prefix("name = ") {
                name = Some(n.trim_matches('"').to_owned());
            } else if line.starts_with("dependencies = [") {
                in_deps = true;
            } else if in_deps && line == "]" {
                in_deps = false;
            } else if in_deps {
                let dep = line.trim_matches(|c| c == '"' || c == ',');
                deps.push(dep.split(' ').next().unwrap_or(dep).to_owned());
            }
        }
        if let Some(name) = name {
            graph.entry(name).or_insert_with(Vec::new).extend(deps);
        }
    }
    graph
}

#[test]
fn core_depends_on_no_platform_crate() {
    let graph = lock_graph();
    // Cargo.lock lists every optional dependency too, so this is stricter
    // than the feature-resolved tree.
    let mut seen = BTreeSet::new();
    let mut todo = vec!["quadlab-core".to_owned()];
    while let Some(name) = todo.pop() {
        if seen.insert(name.clone()) {
            todo.extend(graph.get(&name).into_iter().flatten().cloned());
        }
    }
    assert!(
        seen.contains("nalgebra"),
        "the walk found the core's graph: {seen:?}"
    );
    let bad: Vec<&str> = FORBIDDEN
        .into_iter()
        .filter(|f| seen.contains(*f))
        .collect();
    assert!(bad.is_empty(), "quadlab-core reaches {bad:?}");
}

#[test]
fn the_web_crate_does_reach_wgpu() {
    // The walk itself works: the same check on the web crate finds wgpu.
    let graph = lock_graph();
    let deps = graph.get("quadlab-web").cloned().unwrap_or_default();
    assert!(deps.iter().any(|d| d == "wgpu"), "{deps:?}");
}

#[test]
fn core_manifest_names_no_forbidden_dependency() {
    let manifest = include_str!("../../../core/Cargo.toml");
    let deps = manifest.split("[dependencies]").nth(1).unwrap_or("");
    let deps = deps.split("\n[").next().unwrap_or("");
    assert!(deps.contains("nalgebra"), "found the dependencies: {deps}");
    // `embassy` covers every embassy crate, not only the two in FORBIDDEN.
    for forbidden in FORBIDDEN.into_iter().chain(["embassy"]) {
        assert!(
            !deps.contains(forbidden),
            "quadlab-core depends on {forbidden}"
        );
    }
}
