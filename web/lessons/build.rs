//! Renders `lessons/*.md` at build time into `$OUT_DIR/lessons.rs`, which the
//! Lessons page includes (`quadlab_lessons::lessons_data`). A lesson with problems fails
//! the build with the checker's `file:line:col: message` list.
//!
//! `QUADLAB_LESSONS_DIR` (absolute, or relative to the workspace root) builds
//! another folder's lessons in instead: `cargo xtask dist --lessons DIR` sets it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use quadlab_lab::lessons::render::{LessonIndex, LinkStyle, render_lesson};

fn main() {
    if let Err(message) = run() {
        eprintln!("{message}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?;
    let root = Path::new(&manifest).join("../..");
    println!("cargo:rerun-if-env-changed=QUADLAB_LESSONS_DIR");
    // `label` is how diagnostics name the folder.
    let (dir, label) = match std::env::var_os("QUADLAB_LESSONS_DIR") {
        Some(custom) if !custom.is_empty() => {
            let custom = PathBuf::from(custom);
            (root.join(&custom), custom)
        }
        _ => (root.join("lessons"), PathBuf::from("lessons")),
    };
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut files: Vec<(String, String)> = Vec::new();
    let entries = std::fs::read_dir(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        let Some(name) = path.file_name().and_then(|n| n.to_str()).map(str::to_owned) else {
            continue;
        };
        if !name.ends_with(".md") || name == "README.md" {
            continue;
        }
        println!("cargo:rerun-if-changed={}", path.display());
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        files.push((name, text));
    }
    // The folder-wide check (duplicate slugs and orders) as well as each file's.
    let mut problems: Vec<String> = quadlab_lab::lessons::check_dir(&dir)
        .map_err(|e| e.to_string())?
        .iter()
        .map(|d| {
            format!(
                "{}:{}:{}: {}",
                label.join(file_name(&d.file)).display(),
                d.line,
                d.col,
                d.message
            )
        })
        .collect();
    let index = LessonIndex::from_texts(&files, LinkStyle::App);
    let mut rendered: Vec<_> = files
        .iter()
        .map(|(name, text)| render_lesson(name, text, &index))
        .collect();
    rendered.sort_by_key(|r| r.meta.order);
    problems.dedup();
    if !problems.is_empty() {
        return Err(format!(
            "the lessons have {} problem(s):\n{}",
            problems.len(),
            problems.join("\n")
        ));
    }
    let mut out = String::from(
        "/// Every built-in lesson, in `order`.\npub static LESSONS: &[BuiltLesson] = &[\n",
    );
    for r in &rendered {
        let m = &r.meta;
        let _ = write!(
            out,
            "BuiltLesson {{ slug: {:?}, title: {:?}, summary: {:?}, order: {}, prerequisites: &{:?}, \
             equations: &{:?}, html: {:?}, exercises: &[",
            m.slug, m.title, m.summary, m.order, m.prerequisites, m.equations, r.html
        );
        for ex in &r.exercises {
            let inputs: Vec<String> = ex
                .inputs
                .iter()
                .map(|(k, v)| format!("({k:?}, {v:?})"))
                .collect();
            let _ = write!(
                out,
                "BuiltExercise {{ function: {:?}, inputs: &[{}], answer: {:?}, tolerance: {:?} }}, ",
                ex.function,
                inputs.join(", "),
                ex.answer,
                ex.tolerance
            );
        }
        out.push_str("] },\n");
    }
    out.push_str("];\n");
    let out_dir = std::env::var("OUT_DIR").map_err(|e| e.to_string())?;
    let target = Path::new(&out_dir).join("lessons.rs");
    std::fs::write(&target, out).map_err(|e| format!("{}: {e}", target.display()))?;
    Ok(())
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("?")
        .to_owned()
}
