//! A student's lesson progress (lessons read, exercises solved), kept in
//! `localStorage` and exported/imported as a JSON file. Pure, tested
//! natively; anything read back (storage, an imported file) is validated and
//! rejected as a whole.

use std::collections::{BTreeMap, BTreeSet};

use quadlab_lab::error::one_line;
use serde::{Deserialize, Serialize};

/// The storage key; the `v1` is the format version.
pub const PROGRESS_KEY: &str = "quadlab.lessons.progress.v1";

/// The `format` field of the file.
pub const FORMAT: &str = "quadlab-lessons-progress";

/// The format version written and accepted.
pub const VERSION: u32 = 1;

/// Largest accepted file [bytes].
pub const MAX_BYTES: usize = 256 * 1024;

/// Most lessons, and exercises per lesson, a file may list.
pub const MAX_ENTRIES: usize = 1000;

/// What the student has done.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    /// Slugs of the lessons opened.
    pub read: BTreeSet<String>,
    /// Per lesson slug, the indices of the exercises answered right.
    pub solved: BTreeMap<String, BTreeSet<u32>>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    version: u32,
    read: BTreeSet<String>,
    solved: BTreeMap<String, BTreeSet<u32>>,
}

impl Progress {
    /// Marks lesson `slug` read; `true` if that is news.
    pub fn mark_read(&mut self, slug: &str) -> bool {
        self.read.insert(slug.to_owned())
    }

    /// Marks exercise `index` of `slug` solved; `true` if that is news.
    pub fn mark_solved(&mut self, slug: &str, index: u32) -> bool {
        self.solved
            .entry(slug.to_owned())
            .or_default()
            .insert(index)
    }

    /// How many of the first `count` exercises of `slug` are solved.
    pub fn solved_count(&self, slug: &str, count: usize) -> usize {
        self.solved
            .get(slug)
            .map_or(0, |s| s.iter().filter(|&&i| (i as usize) < count).count())
    }

    /// Whether lesson `slug` has been read.
    pub fn is_read(&self, slug: &str) -> bool {
        self.read.contains(slug)
    }

    /// The JSON file/storage text.
    pub fn to_json(&self) -> String {
        let file = File {
            format: FORMAT.to_owned(),
            version: VERSION,
            read: self.read.clone(),
            solved: self.solved.clone(),
        };
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// Parses [`Progress::to_json`]'s format, or says what is wrong.
    pub fn from_json(text: &str) -> Result<Progress, String> {
        if text.len() > MAX_BYTES {
            return Err(format!("the file is larger than {} KiB", MAX_BYTES / 1024));
        }
        // serde_json's message echoes what it read (a field name of any
        // length): cut to one short line.
        let file: File = serde_json::from_str(text)
            .map_err(|e| format!("not a QuadLab progress file: {}", one_line(&e.to_string())))?;
        if file.format != FORMAT {
            return Err(format!(
                "not a QuadLab progress file: `format` is `{}`, expected `{FORMAT}`",
                one_line(&file.format)
            ));
        }
        if file.version != VERSION {
            return Err(format!(
                "progress file version {} is not supported (expected {VERSION})",
                file.version
            ));
        }
        if file.read.len() > MAX_ENTRIES || file.solved.len() > MAX_ENTRIES {
            return Err(format!("more than {MAX_ENTRIES} lessons listed"));
        }
        for slug in file.read.iter().chain(file.solved.keys()) {
            if !valid_slug(slug) {
                return Err(format!(
                    "`{}` is not a lesson slug (a-z, 0-9, -)",
                    slug.chars().take(40).collect::<String>()
                ));
            }
        }
        for (slug, solved) in &file.solved {
            if solved.iter().any(|&i| i as usize >= MAX_ENTRIES) {
                return Err(format!(
                    "lesson `{slug}` lists an exercise number ≥ {MAX_ENTRIES}"
                ));
            }
        }
        Ok(Progress {
            read: file.read,
            solved: file.solved,
        })
    }
}

/// A lesson slug: 1–64 of `a-z`, `0-9`, `-`.
pub fn valid_slug(slug: &str) -> bool {
    (1..=64).contains(&slug.len())
        && slug
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let mut p = Progress::default();
        assert!(p.mark_read("frames-and-rotation"));
        assert!(!p.mark_read("frames-and-rotation"));
        assert!(p.mark_solved("frames-and-rotation", 1));
        assert!(p.mark_solved("thrust-and-drag", 0));
        let text = p.to_json();
        assert!(text.contains(FORMAT));
        assert_eq!(Progress::from_json(&text), Ok(p.clone()));
        assert_eq!(p.solved_count("frames-and-rotation", 2), 1);
        assert_eq!(p.solved_count("frames-and-rotation", 1), 0);
        assert!(p.is_read("frames-and-rotation"));
    }

    #[test]
    fn rejects_malformed_files() {
        let good =
            r#"{"format":"quadlab-lessons-progress","version":1,"read":["a"],"solved":{"a":[0]}}"#;
        assert!(Progress::from_json(good).is_ok());
        for bad in [
            "",
            "not json",
            "[]",
            r#"{"format":"other","version":1,"read":[],"solved":{}}"#,
            r#"{"format":"quadlab-lessons-progress","version":2,"read":[],"solved":{}}"#,
            r#"{"format":"quadlab-lessons-progress","version":1,"read":["<img src=x>"],"solved":{}}"#,
            r#"{"format":"quadlab-lessons-progress","version":1,"read":[],"solved":{"a":[-1]}}"#,
            r#"{"format":"quadlab-lessons-progress","version":1,"read":[],"solved":{"a":[5000]}}"#,
            r#"{"format":"quadlab-lessons-progress","version":1,"read":[],"solved":{},"extra":1}"#,
            r#"{"format":"quadlab-lessons-progress","version":1,"read":[]}"#,
        ] {
            assert!(Progress::from_json(bad).is_err(), "{bad}");
        }
        let huge = format!("{{\"x\":\"{}\"}}", "a".repeat(MAX_BYTES));
        assert!(Progress::from_json(&huge).unwrap_err().contains("larger"));
    }
}
