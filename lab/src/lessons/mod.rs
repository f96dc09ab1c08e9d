//! Lessons: parsing and checking `lessons/NN-slug.md` (format in
//! `lessons/README.md`).
//!
//! [`check_dir`] reads every lesson in a folder and returns one
//! [`Diagnostic`] per problem, each pointing (1-based line and column, the
//! column counted in characters) at the offending text. The registries of
//! widgets, core functions and exercise functions live in [`registry`].

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use math_core::{LatexToMathML, MathCoreConfig, MathDisplay};
use pulldown_cmark::{CodeBlockKind, Event, Options, Parser, Tag, TagEnd};
use serde::Deserialize;
use toml::Spanned;

pub mod error;
pub mod html;
pub mod mathml;
pub mod registry;
pub mod render;
pub mod view;

pub use error::{ComputeError, LessonsError};

/// The paper's equations are numbered 1 to 24.
pub const EQUATIONS: std::ops::RangeInclusive<i64> = 1..=24;

/// The callout kinds a `> [!kind]` block quote may name.
pub const CALLOUTS: &[&str] = &["erratum", "note"];

/// One problem in one lesson file.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Diagnostic {
    /// The file, as found in the checked folder.
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub col: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.file.display(),
            self.line,
            self.col,
            self.message
        )
    }
}

/// The front matter of a lesson, every key optional so that a missing one is
/// reported rather than failing the whole parse.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrontMatter {
    title: Option<Spanned<String>>,
    summary: Option<Spanned<String>>,
    order: Option<Spanned<u32>>,
    prerequisites: Option<Vec<Spanned<String>>>,
    equations: Option<Vec<Spanned<i64>>>,
    code: Option<Vec<Spanned<String>>>,
}

/// An exercise block's body (TOML).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExerciseBlock {
    pub(crate) function: Spanned<String>,
    pub(crate) inputs: BTreeMap<Spanned<String>, Spanned<f64>>,
    pub(crate) answer: Spanned<String>,
    pub(crate) tolerance: Spanned<f64>,
    pub(crate) prompt: Option<String>,
    pub(crate) hint: Option<String>,
}

/// Pieces of a fenced block's text, each with its offset in the body.
type TextParts = Vec<(String, usize)>;

/// A lesson file in the checked folder.
struct LessonFile {
    path: PathBuf,
    text: String,
}

/// Collects the diagnostics of one file; turns byte offsets into line:col.
struct Report<'a> {
    path: &'a Path,
    text: &'a str,
    out: Vec<Diagnostic>,
}

impl Report<'_> {
    fn at(&mut self, offset: usize, message: impl Into<String>) {
        let offset = offset.min(self.text.len());
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
        self.out.push(Diagnostic {
            file: self.path.to_path_buf(),
            line,
            col,
            message: message.into(),
        });
    }
}

/// The slug of `NN-slug.md`, or `None` if the name has another shape.
pub fn slug_of(file_name: &str) -> Option<&str> {
    let stem = file_name.strip_suffix(".md")?;
    let (number, slug) = stem.split_once('-')?;
    let slug_ok = !slug.is_empty()
        && slug
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
    (number.len() == 2 && number.chars().all(|c| c.is_ascii_digit()) && slug_ok).then_some(slug)
}

/// Checks every `*.md` lesson in `dir` (not `README.md`) and returns the
/// problems, sorted by file, line and column. `Err` only if the folder or a
/// file cannot be read.
pub fn check_dir(dir: &Path) -> Result<Vec<Diagnostic>, LessonsError> {
    let mut files = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|source| read_error(dir, source))?;
    for entry in entries {
        let path = entry.map_err(|source| read_error(dir, source))?.path();
        let is_md = path.extension().is_some_and(|e| e == "md");
        let is_readme = path.file_name().is_some_and(|n| n == "README.md");
        if is_md && !is_readme {
            let text = crate::read_limited(&path, crate::MAX_TEXT_FILE_BYTES)
                .map_err(|source| read_error(&path, source))?;
            files.push(LessonFile { path, text });
        }
    }
    files.sort_by(|a, b| a.path.cmp(&b.path));
    let slugs: BTreeSet<String> = files
        .iter()
        .filter_map(|f| f.path.file_name()?.to_str())
        .filter_map(slug_of)
        .map(str::to_owned)
        .collect();
    let converter = LatexToMathML::new(MathCoreConfig::default())
        .map_err(|(e, _, _)| LessonsError::MathCore(e.to_string()))?;
    let mut out = Vec::new();
    // The first file (in name order) to use each slug and each `order`.
    let mut slug_owner: BTreeMap<String, String> = BTreeMap::new();
    let mut order_owner: BTreeMap<u32, String> = BTreeMap::new();
    for file in &files {
        let mut report = Report {
            path: &file.path,
            text: &file.text,
            out: Vec::new(),
        };
        let name = file
            .path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_owned();
        if let Some(slug) = slug_of(&name) {
            match slug_owner.get(slug) {
                Some(first) => report.at(0, format!("slug `{slug}` is also the slug of {first}")),
                None => {
                    slug_owner.insert(slug.to_owned(), name.clone());
                }
            }
        }
        if let Some((order, at)) = check_lesson(&mut report, &slugs, &converter) {
            match order_owner.get(&order) {
                Some(first) => report.at(at, format!("order {order} is also the order of {first}")),
                None => {
                    order_owner.insert(order, name);
                }
            }
        }
        out.append(&mut report.out);
    }
    out.sort();
    Ok(out)
}

/// Checks one lesson text on its own, as [`check_dir`] checks each file
/// (without the folder-wide duplicate slug and `order` checks): `file_name`
/// is its name (`NN-slug.md`), `slugs` the lessons its links and
/// prerequisites may name. The lesson preview shows exactly these.
pub fn check_text(file_name: &str, text: &str, slugs: &BTreeSet<String>) -> Vec<Diagnostic> {
    let path = PathBuf::from(file_name);
    let mut report = Report {
        path: &path,
        text,
        out: Vec::new(),
    };
    match LatexToMathML::new(MathCoreConfig::default()) {
        Ok(converter) => {
            check_lesson(&mut report, slugs, &converter);
        }
        Err((e, _, _)) => report.at(0, format!("math-core: {e}")),
    }
    let mut out = report.out;
    out.sort();
    out
}

/// A lesson's front matter, with what is missing or malformed left empty
/// (the checker reports it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LessonMeta {
    /// The slug from the file name (`NN-slug.md`), or the file name's stem.
    pub slug: String,
    /// `title`.
    pub title: String,
    /// `summary`.
    pub summary: String,
    /// `order`.
    pub order: u32,
    /// `prerequisites`: slugs.
    pub prerequisites: Vec<String>,
    /// `equations`: the paper's equation numbers.
    pub equations: Vec<i64>,
    /// `code`: core function paths.
    pub code: Vec<String>,
}

/// Splits a lesson into its front matter text and the byte offset where the
/// body starts; `None` without a well-formed `+++` front matter.
pub fn split_front_matter(text: &str) -> Option<(&str, usize)> {
    let rest = text.strip_prefix("+++\n")?;
    let fm_len = rest.match_indices("+++").map(|(i, _)| i).find(|&i| {
        (i == 0 || rest.as_bytes().get(i - 1) == Some(&b'\n')) && line_is_fence(rest, i)
    })?;
    let fm_text = rest.get(..fm_len)?;
    Some((fm_text, 4 + fm_len + rest.get(fm_len..).map_or(0, line_len)))
}

/// The front matter of a lesson named `file_name`, as far as it parses.
pub fn lesson_meta(file_name: &str, text: &str) -> LessonMeta {
    let slug = slug_of(file_name)
        .unwrap_or_else(|| file_name.strip_suffix(".md").unwrap_or(file_name))
        .to_owned();
    let mut meta = LessonMeta {
        slug,
        ..LessonMeta::default()
    };
    let Some(parsed) =
        split_front_matter(text).and_then(|(fm, _)| toml::from_str::<FrontMatter>(fm).ok())
    else {
        return meta;
    };
    meta.title = parsed.title.map(Spanned::into_inner).unwrap_or_default();
    meta.summary = parsed.summary.map(Spanned::into_inner).unwrap_or_default();
    meta.order = parsed.order.map_or(0, Spanned::into_inner);
    let plain = |v: Option<Vec<Spanned<String>>>| {
        v.unwrap_or_default()
            .into_iter()
            .map(Spanned::into_inner)
            .collect()
    };
    meta.prerequisites = plain(parsed.prerequisites);
    meta.code = plain(parsed.code);
    meta.equations = parsed
        .equations
        .unwrap_or_default()
        .into_iter()
        .map(Spanned::into_inner)
        .collect();
    meta
}

/// Checks one lesson; returns its `order` and the offset of that value.
fn check_lesson(
    report: &mut Report<'_>,
    slugs: &BTreeSet<String>,
    converter: &LatexToMathML,
) -> Option<(u32, usize)> {
    let name = report
        .path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("");
    if slug_of(name).is_none() {
        report.at(0, "file name must be NN-slug.md (slug: a-z, 0-9, -)");
    }
    let text = report.text;
    let Some(rest) = text.strip_prefix("+++\n") else {
        report.at(
            0,
            "missing front matter: the file must start with a `+++` line",
        );
        return None;
    };
    let fm_start = 4;
    let Some(fm_len) = rest.match_indices("+++").map(|(i, _)| i).find(|&i| {
        (i == 0 || rest.as_bytes().get(i - 1) == Some(&b'\n')) && line_is_fence(rest, i)
    }) else {
        report.at(0, "front matter is not closed by a `+++` line");
        return None;
    };
    let fm_text = rest.get(..fm_len).unwrap_or("");
    let body_start = fm_start + fm_len + rest.get(fm_len..).map_or(0, line_len);
    let order = check_front_matter(report, fm_text, fm_start, slugs);
    let body = text.get(body_start..).unwrap_or("");
    check_body(report, body, body_start, slugs, converter);
    order
}

/// Whether the line starting at `i` in `s` is exactly `+++`.
fn line_is_fence(s: &str, i: usize) -> bool {
    s.get(i..)
        .and_then(|l| l.split('\n').next())
        .is_some_and(|l| l.trim_end() == "+++")
}

/// Length of the first line of `s`, with its newline.
fn line_len(s: &str) -> usize {
    s.find('\n').map_or(s.len(), |i| i + 1)
}

/// Checks the front matter; returns its `order` and the offset of that value.
fn check_front_matter(
    report: &mut Report<'_>,
    fm: &str,
    base: usize,
    slugs: &BTreeSet<String>,
) -> Option<(u32, usize)> {
    let parsed: FrontMatter = match toml::from_str(fm) {
        Ok(f) => f,
        Err(e) => {
            let at = e.span().map_or(0, |s| s.start);
            report.at(base + at, format!("front matter: {}", e.message().trim()));
            return None;
        }
    };
    let opening = 0;
    let missing = [
        ("title", parsed.title.is_none()),
        ("summary", parsed.summary.is_none()),
        ("order", parsed.order.is_none()),
        ("prerequisites", parsed.prerequisites.is_none()),
        ("equations", parsed.equations.is_none()),
        ("code", parsed.code.is_none()),
    ];
    for (key, is_missing) in missing {
        if is_missing {
            report.at(opening, format!("missing front-matter key `{key}`"));
        }
    }
    for title in [&parsed.title, &parsed.summary].into_iter().flatten() {
        if title.get_ref().trim().is_empty() {
            report.at(base + title.span().start, "must not be empty");
        }
    }
    for prerequisite in parsed.prerequisites.iter().flatten() {
        if !slugs.contains(prerequisite.get_ref()) {
            report.at(
                base + prerequisite.span().start,
                format!("unknown prerequisite lesson `{}`", prerequisite.get_ref()),
            );
        }
    }
    for eq in parsed.equations.iter().flatten() {
        if !EQUATIONS.contains(eq.get_ref()) {
            report.at(
                base + eq.span().start,
                format!("equation {} is outside 1–24", eq.get_ref()),
            );
        }
    }
    for path in parsed.code.iter().flatten() {
        if !registry::CORE_FUNCTIONS.contains(&path.get_ref().as_str()) {
            report.at(
                base + path.span().start,
                format!("unknown core function `{}`", path.get_ref()),
            );
        }
    }
    parsed
        .order
        .map(|order| (*order.get_ref(), base + order.span().start))
}

/// Where `inner` (a piece of an event's text) sits in the source: at
/// `range.start + i` if the source slice contains it verbatim, else at the
/// start of the range.
fn locate(body: &str, range: &Range<usize>, inner: &str) -> usize {
    body.get(range.clone())
        .and_then(|src| src.find(inner))
        .map_or(range.start, |i| range.start + i)
}

fn check_body(
    report: &mut Report<'_>,
    body: &str,
    base: usize,
    slugs: &BTreeSet<String>,
    converter: &LatexToMathML,
) {
    let parser = Parser::new_ext(body, Options::ENABLE_MATH | Options::ENABLE_TABLES);
    // An open fenced block: its info string, where that starts, and its text.
    let mut block: Option<(String, usize, TextParts)> = None;
    for (event, range) in parser.into_offset_iter() {
        match event {
            Event::InlineMath(latex) | Event::DisplayMath(latex) => {
                let display = if body.get(range.clone()).is_some_and(|s| s.starts_with("$$")) {
                    MathDisplay::Block
                } else {
                    MathDisplay::Inline
                };
                if let Err(e) = mathml::to_mathml(converter, &latex, display) {
                    let start = locate(body, &range, &latex);
                    let exact = body.get(start..start + latex.len()) == Some(&*latex);
                    let at = if exact { start + e.offset() } else { start };
                    report.at(base + at, e.to_string());
                }
            }
            Event::Start(Tag::Link { dest_url, .. }) => {
                let at = base + locate(body, &range, &dest_url);
                check_link(report, at, &dest_url, slugs);
            }
            Event::Start(Tag::BlockQuote(_)) => {
                check_callout(report, body, base, &range);
            }
            Event::Start(Tag::CodeBlock(CodeBlockKind::Fenced(info))) => {
                let info_at = locate(body, &range, &info);
                block = Some((info.to_string(), info_at, Vec::new()));
            }
            Event::Text(text) => {
                if let Some((_, _, parts)) = block.as_mut() {
                    parts.push((text.to_string(), locate(body, &range, &text)));
                }
            }
            Event::End(TagEnd::CodeBlock) => {
                if let Some((info, start, parts)) = block.take() {
                    check_block(report, base, &info, start, &parts);
                }
            }
            _ => {}
        }
    }
}

fn check_link(report: &mut Report<'_>, at: usize, dest: &str, slugs: &BTreeSet<String>) {
    if let Some(slug) = dest.strip_prefix("lesson:") {
        let slug = slug.split('#').next().unwrap_or(slug);
        if !slugs.contains(slug) {
            report.at(at, format!("broken link: no lesson `{slug}`"));
        }
    } else if let Some(number) = dest.strip_prefix("eq:") {
        match number.parse::<i64>() {
            Ok(n) if EQUATIONS.contains(&n) => {}
            _ => report.at(
                at,
                format!("broken link: `eq:{number}` is not an equation 1–24"),
            ),
        }
    } else if let Some(query) = dest.strip_prefix("#/sim?") {
        if let Err(why) = check_sim_link(query) {
            report.at(at, format!("broken simulator link: {why}"));
        }
    } else if dest.starts_with("#/sim") {
        report.at(
            at,
            "broken simulator link: write `#/sim?v=1&scenario=NAME` (a built-in scenario)",
        );
    }
}

/// Checks a lesson's `#/sim?…` link with the Simulator page's own
/// permalink reader (`setup::Setup::from_query`): it must name a built-in
/// scenario (one of `examples/scenarios/`) and every field must be
/// accepted. Returns the scenario's name.
pub fn check_sim_link(query: &str) -> Result<String, SimLinkError> {
    let (setup, rejected) = crate::setup::Setup::from_query(query);
    if let Some(first) = rejected.first() {
        return Err(SimLinkError::Rejected(first.clone()));
    }
    let named = query
        .split('&')
        .any(|p| p.strip_prefix("scenario=").is_some_and(|n| !n.is_empty()));
    let name = setup.scenario();
    if !named
        || !crate::setup::BUILTIN_SCENARIOS
            .iter()
            .any(|(n, _)| *n == name)
    {
        return Err(SimLinkError::NotBuiltin);
    }
    Ok(name.to_string())
}

/// Why a lesson's `#/sim?…` link is broken.
#[derive(Debug, thiserror::Error)]
pub enum SimLinkError {
    /// The Simulator's permalink reader rejected a field (its message).
    #[error("{0}")]
    Rejected(String),
    /// The link names no built-in scenario.
    #[error(
        "name a built-in scenario with scenario=NAME (one of {})",
        crate::setup::BUILTIN_SCENARIOS
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    )]
    NotBuiltin,
}

fn check_callout(report: &mut Report<'_>, body: &str, base: usize, range: &Range<usize>) {
    let Some(first_line) = body.get(range.clone()).and_then(|s| s.lines().next()) else {
        return;
    };
    let after_marker = first_line.trim_start().trim_start_matches('>').trim_start();
    let Some(kind) = after_marker
        .strip_prefix("[!")
        .and_then(|s| s.split_once(']'))
        .map(|(kind, _)| kind)
    else {
        return;
    };
    if !CALLOUTS.contains(&kind) {
        let at = range.start + first_line.find("[!").unwrap_or(0) + 2;
        report.at(
            base + at,
            format!("unknown callout `[!{kind}]` (known: erratum, note)"),
        );
    }
}

/// Joins a fenced block's text parts into `(line, offset in body)` pairs.
fn block_lines(parts: &[(String, usize)]) -> Vec<(String, usize)> {
    let mut lines = Vec::new();
    for (text, offset) in parts {
        let mut at = *offset;
        for line in text.split_inclusive('\n') {
            lines.push((line.trim_end_matches(['\n', '\r']).to_owned(), at));
            at += line.len();
        }
    }
    lines
}

fn check_block(
    report: &mut Report<'_>,
    base: usize,
    info: &str,
    start: usize,
    parts: &[(String, usize)],
) {
    let mut words = info.split_whitespace();
    match words.next() {
        Some("widget") => {
            let Some(name) = words.next() else {
                report.at(base + start, "widget block without a widget name");
                return;
            };
            let Some(widget) = registry::widget(name) else {
                let known: Vec<&str> = registry::WIDGETS.iter().map(|w| w.name).collect();
                let at = start + info.find(name).unwrap_or(0);
                report.at(
                    base + at,
                    format!("unknown widget `{name}` (known: {})", known.join(", ")),
                );
                return;
            };
            check_widget_params(report, base, widget, parts);
        }
        Some("exercise") => check_exercise(report, base, start, parts),
        _ => {}
    }
}

fn check_widget_params(
    report: &mut Report<'_>,
    base: usize,
    widget: &registry::Widget,
    parts: &[(String, usize)],
) {
    // Each `key = value` line with where its key and its value start.
    let mut pairs: Vec<(String, String, usize, usize)> = Vec::new();
    let mut any_error = false;
    for (line, offset) in block_lines(parts) {
        let content = line.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        let at = base + offset + indent;
        let Some((key, value)) = content.split_once('=') else {
            report.at(at, "expected `key = value`");
            any_error = true;
            continue;
        };
        let (key, value) = (key.trim(), value.trim());
        let value_at = at + content.find('=').map_or(0, |i| i + 1) + {
            let after = content.split_once('=').map_or("", |(_, v)| v);
            after.len() - after.trim_start().len()
        };
        // The same parse as the page's form: one pair at a time, so that
        // every bad line is reported.
        if let Err((_, message)) = widget.inputs(&[(key, value)]) {
            any_error = true;
            let pos = if widget.param(key).is_some() {
                value_at
            } else {
                at
            };
            report.at(pos, message.to_string());
            continue;
        }
        pairs.push((key.to_owned(), value.to_owned(), at, value_at));
    }
    if any_error {
        return;
    }
    let given: Vec<(&str, &str)> = pairs
        .iter()
        .map(|(k, v, _, _)| (k.as_str(), v.as_str()))
        .collect();
    let block_at = pairs
        .first()
        .map(|(_, _, at, _)| *at)
        .or_else(|| parts.first().map(|(_, o)| base + o))
        .unwrap_or(base);
    match widget.inputs(&given) {
        Ok(inputs) => {
            if let Err(e) = (widget.compute)(&inputs) {
                report.at(block_at, format!("widget `{}` failed: {e}", widget.name));
            }
        }
        Err((idx, message)) => {
            let at = pairs.get(idx).map_or(block_at, |(_, _, _, v)| *v);
            report.at(at, message.to_string());
        }
    }
}

fn check_exercise(report: &mut Report<'_>, base: usize, start: usize, parts: &[(String, usize)]) {
    // The block's text is contiguous in the source unless the block sits in
    // a container (list, quote); then positions fall back to the fence.
    let text: String = parts.iter().map(|(t, _)| t.as_str()).collect();
    let text_at = parts.first().map_or(start, |(_, o)| *o);
    let contiguous = parts.len() <= 1;
    let pos = |span: Range<usize>| {
        if contiguous {
            text_at + span.start
        } else {
            start
        }
    };
    let ex: ExerciseBlock = match toml::from_str(&text) {
        Ok(ex) => ex,
        Err(e) => {
            let at = e.span().map_or(start, &pos);
            report.at(base + at, format!("exercise: {}", e.message().trim()));
            return;
        }
    };
    for (key, text) in [("prompt", &ex.prompt), ("hint", &ex.hint)] {
        if text.as_ref().is_some_and(|t| t.trim().is_empty()) {
            report.at(base + start, format!("exercise `{key}` must not be empty"));
        }
    }
    let Some(function) = registry::exercise_fn(ex.function.get_ref()) else {
        let known: Vec<&str> = registry::EXERCISE_FUNCTIONS
            .iter()
            .map(|f| f.name)
            .collect();
        report.at(
            base + pos(ex.function.span()),
            format!(
                "unknown exercise function `{}` (known: {})",
                ex.function.get_ref(),
                known.join(", ")
            ),
        );
        return;
    };
    let mut ok = true;
    for key in ex.inputs.keys() {
        if !function.inputs.iter().any(|i| i.name == key.get_ref()) {
            ok = false;
            report.at(
                base + pos(key.span()),
                format!("`{}` takes no input `{}`", function.name, key.get_ref()),
            );
        }
    }
    let mut args = Vec::new();
    for input in function.inputs {
        match ex.inputs.iter().find(|(k, _)| k.get_ref() == input.name) {
            Some((_, v)) => args.push(*v.get_ref()),
            None => {
                ok = false;
                report.at(
                    base + start,
                    format!(
                        "exercise is missing input `{}` [{}]",
                        input.name, input.unit
                    ),
                );
            }
        }
    }
    let answer_idx = function
        .outputs
        .iter()
        .position(|o| o.name == ex.answer.get_ref());
    if answer_idx.is_none() {
        ok = false;
        let known: Vec<&str> = function.outputs.iter().map(|o| o.name).collect();
        report.at(
            base + pos(ex.answer.span()),
            format!(
                "`{}` has no output `{}` (known: {})",
                function.name,
                ex.answer.get_ref(),
                known.join(", ")
            ),
        );
    }
    let tolerance = *ex.tolerance.get_ref();
    if !(tolerance.is_finite() && tolerance > 0.0) {
        ok = false;
        report.at(
            base + pos(ex.tolerance.span()),
            "tolerance must be a finite number > 0",
        );
    }
    if let (true, Some(idx)) = (ok, answer_idx) {
        match (function.eval)(&args) {
            Ok(values) if values.get(idx).is_some_and(|v| v.is_finite()) => {}
            Ok(_) => report.at(base + start, "the core function gave no finite answer"),
            Err(e) => report.at(base + start, format!("the core function failed: {e}")),
        }
    }
}

/// `quadlab lessons check DIR`: prints each problem as `file:line:col:
/// message` and fails if there is any; prints one summary line otherwise.
pub fn check_command(dir: &Path, out: &mut dyn std::io::Write) -> Result<(), LessonsError> {
    let diagnostics = check_dir(dir)?;
    for d in &diagnostics {
        writeln!(out, "{d}")?;
    }
    if diagnostics.is_empty() {
        Ok(())
    } else {
        Err(LessonsError::Problems {
            count: diagnostics.len(),
            dir: dir.to_path_buf(),
        })
    }
}

/// The error for `path` that cannot be read.
pub(crate) fn read_error(path: &Path, source: std::io::Error) -> LessonsError {
    LessonsError::Read {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod control_tests;
#[cfg(test)]
mod hostile_tests;
#[cfg(test)]
mod issue16_tests;
#[cfg(test)]
mod teach_tests;
#[cfg(test)]
mod test_support;
#[cfg(test)]
mod tests;
