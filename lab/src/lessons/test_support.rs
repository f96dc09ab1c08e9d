//! Helpers shared by the lesson test modules: the real lessons' texts and
//! a widget's computed view.

use std::path::{Path, PathBuf};

use super::registry::widget;
use super::slug_of;
use super::view::ViewItem;

/// The repository's `lessons/` folder.
pub(super) fn lessons_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons")
}

/// Every real lesson: (file name, text), in name order.
pub(super) fn lessons() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(lessons_dir())
        .unwrap()
        .filter_map(|e| {
            let path = e.ok()?.path();
            let name = path.file_name()?.to_str()?.to_owned();
            slug_of(&name)?;
            Some((name, std::fs::read_to_string(&path).ok()?))
        })
        .collect();
    out.sort();
    out
}

/// The text of the lesson whose file name starts with `prefix`.
pub(super) fn lesson(prefix: &str) -> String {
    lessons()
        .into_iter()
        .find(|(n, _)| n.starts_with(prefix))
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no lesson {prefix}"))
}

/// The view of widget `name` with `given` parameters.
pub(super) fn view(name: &str, given: &[(&str, &str)]) -> Vec<ViewItem> {
    let w = widget(name).unwrap();
    (w.compute)(&w.inputs(given).unwrap()).unwrap().items
}

/// The first value whose label starts with `label_starts`.
pub(super) fn value_of(items: &[ViewItem], label_starts: &str) -> f64 {
    items
        .iter()
        .find_map(|i| match i {
            ViewItem::Value { label, value, .. } if label.starts_with(label_starts) => Some(*value),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no value `{label_starts}` in {items:?}"))
}
