//! Tidy checks (rust-analyzer's `xtask/src/tidy.rs`), run by `cargo test`:
//! the architecture boundaries of ARCHITECTURE.md ("Invariants") and the
//! source-text rules of `quadlab-core`:
//! - [`boundaries`]: the core reaches no browser, GPU, microcontroller or
//!   file-format crate, not even transitively;
//! - [`no_alloc`]: the core never names `alloc` or its types;
//! - [`equations`]: every equation (1)–(24) of the paper and its Table 1 is
//!   cited as `eq. (N)` (or `Table 1`) in the doc comment of a public core
//!   function;
//! - [`imports`]: there are no import circles between the modules of the
//!   core or of the lab;
//! - [`docs`]: ARCHITECTURE.md is short and every path it names exists;
//! - [`wasm_builds`]: the three wasm modules' builds share one compile of
//!   the lab, the core and what lies below them.

mod boundaries;
mod docs;
mod equations;
mod imports;
mod no_alloc;
mod wasm_builds;

use std::path::Path;

/// Every `.rs` file under core/src, as (path relative to core/src with `/`,
/// text), sorted by path.
fn core_sources() -> Vec<(String, String)> {
    let sources = crate_sources("core");
    assert!(
        sources
            .iter()
            .any(|(n, _)| n.starts_with("flight/controller/")),
        "the walk missed the subfolders"
    );
    assert!(
        sources.len() >= 30,
        "only {} files in core/src",
        sources.len()
    );
    sources
}

/// Every `.rs` file under `<dir>/src` of the workspace, as (path relative to
/// that `src` with `/`, text), sorted by path.
fn crate_sources(dir: &str) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(dir)
        .join("src");
    assert!(root.is_dir(), "cannot read {}", root.display());
    let mut sources = Vec::new();
    let mut dirs = vec![root.clone()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                let name = path
                    .strip_prefix(&root)
                    .map(|p| {
                        p.components()
                            .map(|c| c.as_os_str().to_string_lossy().into_owned())
                            .collect::<Vec<_>>()
                            .join("/")
                    })
                    .unwrap_or_default();
                sources.push((name, text));
            }
        }
    }
    sources.sort();
    sources
}
