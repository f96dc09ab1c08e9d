//! ARCHITECTURE.md stays short and true: at most 130 lines, and every path it
//! names exists.

use std::path::Path;

/// The backticked words of `text` that look like repository paths: they
/// contain a `/` and no spaces (`core/src/flight/`, `docs/protocol.md`).
fn named_paths(text: &str) -> Vec<&str> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| w.contains('/') && !w.contains(' ') && !w.starts_with("#/"))
        .filter(|w| !w.contains("://"))
        .collect()
}

#[test]
fn architecture_md_is_short() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap_or_default();
    let lines = text.lines().count();
    assert!(
        (40..=130).contains(&lines),
        "ARCHITECTURE.md has {lines} lines"
    );
}

#[test]
fn every_path_architecture_md_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap_or_default();
    let paths = named_paths(&text);
    assert!(
        paths.len() > 15,
        "only {} paths found: {paths:?}",
        paths.len()
    );
    let missing: Vec<&&str> = paths.iter().filter(|p| !root.join(p).exists()).collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names missing paths: {missing:?}"
    );
}

#[test]
fn the_path_check_catches_a_missing_path() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let paths = named_paths("see `core/src/no_such_folder/` and `docs/protocol.md`");
    assert_eq!(paths, ["core/src/no_such_folder/", "docs/protocol.md"]);
    assert!(!root.join(paths[0]).exists());
}
