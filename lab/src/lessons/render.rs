//! Lessons to HTML: the same parse as the checker, rendered to safe HTML with
//! MathML, for the app (built in at compile time, or previewed from a local
//! file) and for the standalone static pages.
//!
//! Every text is escaped: raw HTML in a lesson is shown as text, never
//! injected, because a previewed file is untrusted. Math becomes MathML
//! (math-core) keeping the LaTeX as `alttext`; callouts become `<aside>`s;
//! widget blocks become `<div class="widget">` holders with a static fallback
//! the app replaces with live controls; exercise blocks become `<form
//! class="exercise">`s that carry everything needed to check an answer.

use std::collections::BTreeSet;
use std::ops::Range;

use math_core::{LatexToMathML, MathCoreConfig, MathDisplay};
use pulldown_cmark::{Alignment, CodeBlockKind, Event, HeadingLevel, Options, Parser, Tag, TagEnd};

use super::error::{ComputeError, LessonsError};
use super::mathml;
use super::read_error;
use super::registry::{self, ParamKind};
use super::view::ParamValue;
use super::{CALLOUTS, Diagnostic, ExerciseBlock, LessonMeta, check_text, lesson_meta};

/// How cross-lesson links are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkStyle {
    /// Inside the app: `#/lessons/<slug>`.
    App,
    /// Standalone pages side by side: `<slug>.html`.
    Static,
}

/// What a lesson may link to: every lesson's slug and equations.
#[derive(Clone, Debug)]
pub struct LessonIndex {
    /// `(slug, equations)` per lesson.
    pub lessons: Vec<(String, Vec<i64>)>,
    /// How links are written.
    pub links: LinkStyle,
}

impl LessonIndex {
    /// The index of `(file name, text)` lessons.
    pub fn from_texts(files: &[(String, String)], links: LinkStyle) -> LessonIndex {
        let lessons = files
            .iter()
            .map(|(name, text)| {
                let meta = lesson_meta(name, text);
                (meta.slug, meta.equations)
            })
            .collect();
        LessonIndex { lessons, links }
    }

    /// The index as one line of text, `slug:1,2;slug:3`, to hand to the
    /// preview worker.
    pub fn to_wire(&self) -> String {
        self.lessons
            .iter()
            .map(|(slug, eqs)| {
                let eqs: Vec<String> = eqs.iter().map(i64::to_string).collect();
                format!("{slug}:{}", eqs.join(","))
            })
            .collect::<Vec<_>>()
            .join(";")
    }

    /// Parses [`LessonIndex::to_wire`]; malformed entries are skipped.
    pub fn from_wire(text: &str, links: LinkStyle) -> LessonIndex {
        let lessons = text
            .split(';')
            .filter_map(|entry| {
                let (slug, eqs) = entry.split_once(':')?;
                let eqs = eqs.split(',').filter_map(|n| n.parse().ok()).collect();
                (!slug.is_empty()).then(|| (slug.to_owned(), eqs))
            })
            .collect();
        LessonIndex { lessons, links }
    }

    fn slugs(&self) -> BTreeSet<String> {
        self.lessons.iter().map(|(s, _)| s.clone()).collect()
    }

    /// The address of lesson `slug` (with an optional heading anchor).
    pub fn lesson_href(&self, slug: &str, anchor: Option<&str>) -> String {
        let anchor = anchor.map(heading_id);
        match (self.links, anchor) {
            (LinkStyle::App, None) => format!("#/lessons/{slug}"),
            (LinkStyle::App, Some(a)) => format!("#/lessons/{slug}#{a}"),
            (LinkStyle::Static, None) => format!("{slug}.html"),
            (LinkStyle::Static, Some(a)) => format!("{slug}.html#{a}"),
        }
    }

    /// The address of the first lesson covering equation `n`, else the list.
    pub fn equation_href(&self, n: i64) -> String {
        match self.lessons.iter().find(|(_, eqs)| eqs.contains(&n)) {
            Some((slug, _)) => self.lesson_href(slug, None),
            None => match self.links {
                LinkStyle::App => "#/lessons".to_owned(),
                LinkStyle::Static => "index.html".to_owned(),
            },
        }
    }
}

/// An exercise as written in a lesson, in order of appearance.
#[derive(Clone, Debug, PartialEq)]
pub struct ExerciseSpec {
    /// The exercise function (`registry::EXERCISE_FUNCTIONS`).
    pub function: String,
    /// Its inputs, in their units.
    pub inputs: Vec<(String, f64)>,
    /// The output the student gives.
    pub answer: String,
    /// Accepted |given − computed|, in the answer's unit.
    pub tolerance: f64,
    /// The question.
    pub prompt: Option<String>,
    /// Shown after a wrong answer.
    pub hint: Option<String>,
}

/// A lesson rendered to HTML, with its front matter and its problems.
#[derive(Clone, Debug)]
pub struct RenderedLesson {
    /// The front matter (empty where it is missing or malformed).
    pub meta: LessonMeta,
    /// The body as HTML (a fragment, safe to insert).
    pub html: String,
    /// The checker's problems, exactly as `quadlab lessons check` reports them.
    pub diagnostics: Vec<Diagnostic>,
    /// The exercises, in order (`data-index` of their forms).
    pub exercises: Vec<ExerciseSpec>,
}

/// Renders one lesson. `file_name` is its name (`NN-slug.md`); the lesson
/// itself need not be in `index` (a preview), its slug is added for the check.
pub fn render_lesson(file_name: &str, text: &str, index: &LessonIndex) -> RenderedLesson {
    let meta = lesson_meta(file_name, text);
    let mut slugs = index.slugs();
    slugs.insert(meta.slug.clone());
    let diagnostics = check_text(file_name, text, &slugs);
    let body = match super::split_front_matter(text) {
        Some((_, start)) => text.get(start..).unwrap_or(""),
        None => text,
    };
    let mut writer = Writer::new(index, &meta.slug);
    writer.body(body);
    RenderedLesson {
        meta,
        html: writer.out,
        diagnostics,
        exercises: writer.exercises,
    }
}

/// The answer of an exercise as the core computes it.
pub fn exercise_answer(
    function: &str,
    inputs: &[(String, f64)],
    answer: &str,
) -> Result<f64, ComputeError> {
    let f = registry::exercise_fn(function)
        .ok_or_else(|| ComputeError::UnknownFunction(function.to_owned()))?;
    let mut args = Vec::with_capacity(f.inputs.len());
    for input in f.inputs {
        let value = inputs
            .iter()
            .find(|(k, _)| k == input.name)
            .map(|(_, v)| *v)
            .ok_or(ComputeError::MissingInput {
                name: input.name,
                unit: input.unit,
            })?;
        args.push(value);
    }
    let idx = f
        .outputs
        .iter()
        .position(|o| o.name == answer)
        .ok_or_else(|| ComputeError::NoOutput {
            function: function.to_owned(),
            answer: answer.to_owned(),
        })?;
    let values = (f.eval)(&args)?;
    values
        .get(idx)
        .copied()
        .filter(|v| v.is_finite())
        .ok_or(ComputeError::NoFiniteAnswer)
}

/// Whether `given` is within `tolerance` of `right` (both finite).
pub fn answer_accepted(given: f64, right: f64, tolerance: f64) -> bool {
    given.is_finite() && right.is_finite() && (given - right).abs() <= tolerance
}

/// Parses `k=v&k=v` (values percent-decoded) as written in `data-params`
/// and `data-inputs`.
pub fn parse_pairs(text: &str) -> Vec<(String, String)> {
    text.split('&')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').unwrap_or((p, ""));
            (percent_decode(k), percent_decode(v))
        })
        .collect()
}

pub use super::html::escape;
use super::html::escape_into;

/// `%`, `&`, `=` and `#` percent-encoded, so a value survives `k=v&k=v`.
fn percent_encode(text: &str) -> String {
    let mut out = String::new();
    for c in text.chars() {
        match c {
            '%' => out.push_str("%25"),
            '&' => out.push_str("%26"),
            '=' => out.push_str("%3D"),
            '#' => out.push_str("%23"),
            c => out.push(c),
        }
    }
    out
}

fn percent_decode(text: &str) -> String {
    text.replace("%26", "&")
        .replace("%3D", "=")
        .replace("%23", "#")
        .replace("%25", "%")
}

fn pairs(items: &[(String, String)]) -> String {
    items
        .iter()
        .map(|(k, v)| format!("{}={}", percent_encode(k), percent_encode(v)))
        .collect::<Vec<_>>()
        .join("&")
}

/// The `id` of a heading (or link anchor) with this text: `sec-` and the
/// text lowercased, letters and digits kept, other runs turned into `-`.
pub fn heading_id(text: &str) -> String {
    let mut id = String::from("sec-");
    let mut dash = false;
    for c in text.chars().flat_map(char::to_lowercase) {
        if c.is_alphanumeric() {
            if dash && !id.ends_with('-') {
                id.push('-');
            }
            id.push(c);
            dash = false;
        } else {
            dash = true;
        }
    }
    id
}

/// Whether a link or image address may be used as is: relative, fragment,
/// http(s) or mailto; not `javascript:` and other schemes.
fn safe_url(url: &str) -> bool {
    let scheme_end = url.find(':');
    let path_start = url.find(['/', '?', '#']);
    match (scheme_end, path_start) {
        (None, _) => true,
        (Some(c), Some(p)) if p < c => true,
        (Some(c), _) => {
            let scheme = url.get(..c).unwrap_or("").to_ascii_lowercase();
            matches!(scheme.as_str(), "http" | "https" | "mailto")
        }
    }
}

fn level_number(level: HeadingLevel) -> u8 {
    match level {
        HeadingLevel::H1 => 1,
        HeadingLevel::H2 => 2,
        HeadingLevel::H3 => 3,
        HeadingLevel::H4 => 4,
        HeadingLevel::H5 => 5,
        HeadingLevel::H6 => 6,
    }
}

/// The HTML writer: one pass over pulldown-cmark's events.
struct Writer<'a> {
    index: &'a LessonIndex,
    slug: String,
    out: String,
    converter: Option<LatexToMathML>,
    exercises: Vec<ExerciseSpec>,
    widgets: usize,
    /// An open heading: level, where its inner HTML starts, its plain text.
    heading: Option<(u8, usize, String)>,
    ids: BTreeSet<String>,
    /// Per open block quote: whether it is a callout.
    quotes: Vec<bool>,
    /// Bytes of a callout marker `[!kind]` still to drop from the text.
    strip: usize,
    /// Drop the line break right after a stripped marker.
    strip_break: bool,
    /// An open fenced block: info string and text.
    block: Option<(String, String)>,
    /// Inside an image: text goes to `alt`.
    image_depth: usize,
    table_aligns: Vec<Alignment>,
    in_table_head: bool,
    cell: usize,
}

impl<'a> Writer<'a> {
    fn new(index: &'a LessonIndex, slug: &str) -> Self {
        Writer {
            index,
            slug: slug.to_owned(),
            out: String::new(),
            converter: LatexToMathML::new(MathCoreConfig::default()).ok(),
            exercises: Vec::new(),
            widgets: 0,
            heading: None,
            ids: BTreeSet::new(),
            quotes: Vec::new(),
            strip: 0,
            strip_break: false,
            block: None,
            image_depth: 0,
            table_aligns: Vec::new(),
            in_table_head: false,
            cell: 0,
        }
    }

    fn body(&mut self, body: &str) {
        let parser = Parser::new_ext(body, Options::ENABLE_MATH | Options::ENABLE_TABLES);
        for (event, range) in parser.into_offset_iter() {
            self.event(event, body, range);
        }
    }

    fn text(&mut self, text: &str) {
        let mut text = text;
        if self.strip > 0 {
            let n = self.strip.min(text.len());
            text = text.get(n..).unwrap_or("");
            self.strip -= n;
            if self.strip == 0 {
                self.strip_break = true;
                text = text.trim_start();
            }
            if text.is_empty() {
                return;
            }
        }
        self.strip_break = false;
        if let Some((_, _, plain)) = self.heading.as_mut() {
            plain.push_str(text);
        }
        escape_into(&mut self.out, text);
    }

    fn event(&mut self, event: Event<'_>, body: &str, range: Range<usize>) {
        if let Some((_, text)) = self.block.as_mut() {
            match event {
                Event::Text(t) => text.push_str(&t),
                Event::End(TagEnd::CodeBlock) => {
                    if let Some((info, text)) = self.block.take() {
                        self.fenced_block(&info, &text);
                    }
                }
                _ => {}
            }
            return;
        }
        if self.image_depth > 0 {
            match event {
                Event::Text(t) | Event::Code(t) => escape_into(&mut self.out, &t),
                Event::Start(Tag::Image { .. }) => self.image_depth += 1,
                Event::End(TagEnd::Image) => {
                    self.image_depth -= 1;
                    if self.image_depth == 0 {
                        self.out.push_str("\">");
                    }
                }
                _ => {}
            }
            return;
        }
        match event {
            Event::Start(tag) => self.start(tag, body, range),
            Event::End(tag) => self.end(tag),
            Event::Text(t) => self.text(&t),
            Event::Code(t) => {
                if let Some((_, _, plain)) = self.heading.as_mut() {
                    plain.push_str(&t);
                }
                self.out.push_str("<code>");
                escape_into(&mut self.out, &t);
                self.out.push_str("</code>");
            }
            Event::InlineMath(latex) => self.math(&latex, MathDisplay::Inline),
            Event::DisplayMath(latex) => self.math(&latex, MathDisplay::Block),
            Event::Html(raw) | Event::InlineHtml(raw) => {
                // Shown, never injected.
                self.out.push_str("<code class=\"raw-html\">");
                escape_into(&mut self.out, &raw);
                self.out.push_str("</code>");
            }
            Event::SoftBreak | Event::HardBreak if std::mem::take(&mut self.strip_break) => {}
            Event::SoftBreak => self.out.push('\n'),
            Event::HardBreak => self.out.push_str("<br>"),
            Event::Rule => self.out.push_str("<hr>\n"),
            _ => {}
        }
    }

    fn start(&mut self, tag: Tag<'_>, body: &str, range: Range<usize>) {
        match tag {
            Tag::Paragraph => self.out.push_str("<p>"),
            Tag::Heading { level, .. } => {
                let n = level_number(level);
                self.out.push_str(&format!("<h{n}"));
                let at = self.out.len();
                self.heading = Some((n, at, String::new()));
            }
            Tag::BlockQuote(_) => self.block_quote(body, range),
            Tag::CodeBlock(kind) => {
                let info = match kind {
                    CodeBlockKind::Fenced(info) => info.to_string(),
                    CodeBlockKind::Indented => String::new(),
                };
                self.block = Some((info, String::new()));
            }
            Tag::HtmlBlock => self.out.push_str("<p class=\"raw-html\">"),
            Tag::List(Some(1)) => self.out.push_str("<ol>\n"),
            Tag::List(Some(n)) => self.out.push_str(&format!("<ol start=\"{n}\">\n")),
            Tag::List(None) => self.out.push_str("<ul>\n"),
            Tag::Item => self.out.push_str("<li>"),
            Tag::Emphasis => self.out.push_str("<em>"),
            Tag::Strong => self.out.push_str("<strong>"),
            Tag::Strikethrough => self.out.push_str("<del>"),
            Tag::Link {
                dest_url, title, ..
            } => {
                let href = self.href(&dest_url);
                self.out.push_str("<a");
                if let Some(href) = href {
                    self.out.push_str(" href=\"");
                    escape_into(&mut self.out, &href);
                    self.out.push('"');
                }
                if !title.is_empty() {
                    self.out.push_str(" title=\"");
                    escape_into(&mut self.out, &title);
                    self.out.push('"');
                }
                self.out.push('>');
            }
            Tag::Image { dest_url, .. } => {
                self.out.push_str("<img src=\"");
                if safe_url(&dest_url) {
                    escape_into(&mut self.out, &dest_url);
                }
                self.out.push_str("\" alt=\"");
                self.image_depth = 1;
            }
            Tag::Table(aligns) => {
                self.table_aligns = aligns;
                self.out.push_str("<div class=\"table-wrap\"><table>\n");
            }
            Tag::TableHead => {
                self.in_table_head = true;
                self.cell = 0;
                self.out.push_str("<thead><tr>");
            }
            Tag::TableRow => {
                self.cell = 0;
                self.out.push_str("<tr>");
            }
            Tag::TableCell => {
                let cell = if self.in_table_head { "th" } else { "td" };
                let align = match self.table_aligns.get(self.cell) {
                    Some(Alignment::Left) => " style=\"text-align:left\"",
                    Some(Alignment::Center) => " style=\"text-align:center\"",
                    Some(Alignment::Right) => " style=\"text-align:right\"",
                    _ => "",
                };
                self.out.push_str(&format!("<{cell}{align}>"));
            }
            _ => {}
        }
    }

    fn end(&mut self, tag: TagEnd) {
        match tag {
            TagEnd::Paragraph => {
                if self.out.ends_with("<p>") {
                    self.out.truncate(self.out.len() - 3);
                } else {
                    self.out.push_str("</p>\n");
                }
            }
            TagEnd::Heading(_) => {
                if let Some((n, at, plain)) = self.heading.take() {
                    let mut id = heading_id(&plain);
                    let mut k = 2;
                    while self.ids.contains(&id) {
                        id = format!("{}-{k}", heading_id(&plain));
                        k += 1;
                    }
                    self.ids.insert(id.clone());
                    self.out
                        .insert_str(at, &format!(" id=\"{}\">", escape(&id)));
                    self.out.push_str(&format!("</h{n}>\n"));
                }
            }
            TagEnd::BlockQuote(_) => match self.quotes.pop() {
                Some(true) => self.out.push_str("</aside>\n"),
                _ => self.out.push_str("</blockquote>\n"),
            },
            TagEnd::HtmlBlock => self.out.push_str("</p>\n"),
            TagEnd::List(true) => self.out.push_str("</ol>\n"),
            TagEnd::List(false) => self.out.push_str("</ul>\n"),
            TagEnd::Item => self.out.push_str("</li>\n"),
            TagEnd::Emphasis => self.out.push_str("</em>"),
            TagEnd::Strong => self.out.push_str("</strong>"),
            TagEnd::Strikethrough => self.out.push_str("</del>"),
            TagEnd::Link => self.out.push_str("</a>"),
            TagEnd::Table => self.out.push_str("</tbody></table></div>\n"),
            TagEnd::TableHead => {
                self.in_table_head = false;
                self.out.push_str("</tr></thead>\n<tbody>\n");
            }
            TagEnd::TableRow => self.out.push_str("</tr>\n"),
            TagEnd::TableCell => {
                let cell = if self.in_table_head { "th" } else { "td" };
                self.out.push_str(&format!("</{cell}>"));
                self.cell += 1;
            }
            _ => {}
        }
    }

    /// The address a Markdown link points to; `None` drops an unsafe one.
    fn href(&self, dest: &str) -> Option<String> {
        if let Some(rest) = dest.strip_prefix("lesson:") {
            let (slug, anchor) = match rest.split_once('#') {
                Some((s, a)) => (s, Some(a)),
                None => (rest, None),
            };
            return Some(self.index.lesson_href(slug, anchor));
        }
        if let Some(n) = dest.strip_prefix("eq:") {
            return Some(match n.parse::<i64>() {
                Ok(n) => self.index.equation_href(n),
                Err(_) => self.index.equation_href(0),
            });
        }
        // An app route (`#/sim?…`, `#/device`) from a static page, which
        // lives in `lessons/` beside the app: point at the app.
        if dest.starts_with("#/") && self.index.links == LinkStyle::Static {
            return Some(format!("../{dest}"));
        }
        safe_url(dest).then(|| dest.to_owned())
    }

    fn math(&mut self, latex: &str, display: MathDisplay) {
        let converted = self
            .converter
            .as_ref()
            .map(|c| mathml::to_mathml(c, latex, display));
        match converted {
            Some(Ok(mathml)) => self.out.push_str(&mathml),
            _ => {
                // The checker reports the error; the page shows the source.
                self.out
                    .push_str("<code class=\"math-error\" title=\"bad LaTeX\">");
                escape_into(&mut self.out, latex);
                self.out.push_str("</code>");
            }
        }
    }

    fn block_quote(&mut self, body: &str, range: Range<usize>) {
        let first_line = body.get(range).and_then(|s| s.lines().next()).unwrap_or("");
        let after = first_line.trim_start().trim_start_matches('>').trim_start();
        let kind = after
            .strip_prefix("[!")
            .and_then(|s| s.split_once(']'))
            .map(|(k, _)| k)
            .filter(|k| CALLOUTS.contains(k));
        match kind {
            Some(kind) => {
                let heading = if kind == "erratum" {
                    "Printed vs corrected"
                } else {
                    "Note"
                };
                self.out.push_str(&format!(
                    "<aside class=\"callout callout-{kind}\" role=\"note\" aria-label=\"{heading}\">\
                     <p class=\"callout-title\">{heading}</p>\n"
                ));
                self.strip = kind.len() + 3;
                self.quotes.push(true);
            }
            None => {
                self.out.push_str("<blockquote>\n");
                self.quotes.push(false);
            }
        }
    }

    fn fenced_block(&mut self, info: &str, text: &str) {
        let mut words = info.split_whitespace();
        match words.next() {
            Some("widget") => self.widget(words.next().unwrap_or(""), text),
            Some("exercise") => self.exercise(text),
            lang => {
                self.out.push_str("<pre><code");
                if let Some(lang) = lang {
                    self.out.push_str(" class=\"language-");
                    escape_into(&mut self.out, lang);
                    self.out.push('"');
                }
                self.out.push('>');
                escape_into(&mut self.out, text);
                self.out.push_str("</code></pre>\n");
            }
        }
    }

    fn widget(&mut self, name: &str, text: &str) {
        let given: Vec<(String, String)> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .filter_map(|l| l.split_once('='))
            .map(|(k, v)| (k.trim().to_owned(), v.trim().trim_matches('"').to_owned()))
            .collect();
        let Some(widget) = registry::widget(name) else {
            self.out
                .push_str("<div class=\"widget widget-unknown\"><p>Unknown widget <code>");
            escape_into(&mut self.out, name);
            self.out.push_str("</code>.</p></div>\n");
            return;
        };
        let n = self.widgets;
        self.widgets += 1;
        self.out.push_str(&format!(
            "<div class=\"widget\" id=\"widget-{}-{n}\" data-widget=\"{}\" data-params=\"{}\">\n",
            escape(&self.slug),
            escape(name),
            escape(&pairs(&given))
        ));
        self.out.push_str(&format!(
            "<p class=\"widget-title\">Widget: {}</p>\n",
            escape(widget.doc)
        ));
        let refs: Vec<(&str, &str)> = given
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        let values = widget.inputs(&refs).ok();
        self.out.push_str(
            "<div class=\"widget-fallback\"><p>Interactive with JavaScript. Its starting values:</p><ul>\n",
        );
        for param in widget.params {
            let value = values
                .as_ref()
                .and_then(|v| v.values.iter().find(|(n, _)| *n == param.name))
                .map(|(_, v)| v.clone())
                .unwrap_or_else(|| param.default.clone());
            let shown = match (&value, param.kind) {
                (ParamValue::Number(x), ParamKind::Number { unit, .. }) => format!("{x} {unit}"),
                (ParamValue::Number(x), ParamKind::Choice(_)) => format!("{x}"),
                (ParamValue::Choice(c), _) => (*c).to_owned(),
            };
            self.out.push_str(&format!(
                "<li>{} (<code>{}</code>) = {}</li>\n",
                escape(param.doc),
                escape(param.name),
                escape(&shown)
            ));
        }
        self.out.push_str("</ul></div>\n</div>\n");
    }

    fn exercise(&mut self, text: &str) {
        let Ok(ex) = toml::from_str::<ExerciseBlock>(text) else {
            self.out.push_str(
                "<p class=\"exercise-broken\">This exercise could not be read (see the problems listed for this lesson).</p>\n",
            );
            return;
        };
        let spec = ExerciseSpec {
            function: ex.function.into_inner(),
            inputs: ex
                .inputs
                .into_iter()
                .map(|(k, v)| (k.into_inner(), v.into_inner()))
                .collect(),
            answer: ex.answer.into_inner(),
            tolerance: ex.tolerance.into_inner(),
            prompt: ex.prompt,
            hint: ex.hint,
        };
        let n = self.exercises.len();
        let f = registry::exercise_fn(&spec.function);
        let unit_of = |name: &str, list: Option<&[registry::Quantity]>| {
            list.and_then(|l| l.iter().find(|q| q.name == name))
                .map_or("1", |q| q.unit)
        };
        let answer_unit = unit_of(&spec.answer, f.map(|f| f.outputs));
        let inputs: Vec<(String, String)> = spec
            .inputs
            .iter()
            .map(|(k, v)| (k.clone(), format!("{v}")))
            .collect();
        let id = format!("ex-{}-{n}", self.slug);
        self.out.push_str(&format!(
            "<form class=\"exercise\" id=\"{}\" data-index=\"{n}\" data-function=\"{}\" data-inputs=\"{}\" \
             data-answer=\"{}\" data-tolerance=\"{}\" data-hint=\"{}\">\n",
            escape(&id),
            escape(&spec.function),
            escape(&pairs(&inputs)),
            escape(&spec.answer),
            spec.tolerance,
            escape(spec.hint.as_deref().unwrap_or(""))
        ));
        self.out.push_str(&format!(
            "<p class=\"exercise-title\">Exercise {}</p>\n",
            n + 1
        ));
        if let Some(prompt) = &spec.prompt {
            self.out.push_str(&format!(
                "<p class=\"exercise-prompt\">{}</p>\n",
                escape(prompt)
            ));
        }
        let given: Vec<String> = spec
            .inputs
            .iter()
            .map(|(k, v)| {
                let unit = unit_of(k, f.map(|f| f.inputs));
                format!("{} = {v} {unit}", escape(k))
            })
            .collect();
        self.out.push_str(&format!(
            "<p class=\"exercise-given\">Computed by <code>{}</code> from {}; tolerance ±{} {}.</p>\n",
            escape(&spec.function),
            given.join(", "),
            spec.tolerance,
            escape(answer_unit)
        ));
        self.out.push_str(&format!(
            "<p class=\"exercise-answer\"><label for=\"{id}-answer\">Your answer, <code>{}</code> [{}]</label> \
             <input id=\"{id}-answer\" name=\"answer\" type=\"text\" inputmode=\"decimal\" autocomplete=\"off\" required> \
             <span class=\"unit\">{}</span> <button type=\"submit\">Check</button></p>\n\
             <p class=\"exercise-result\" role=\"status\" aria-live=\"polite\"></p>\n",
            escape(&spec.answer),
            escape(answer_unit),
            escape(answer_unit),
            id = escape(&id)
        ));
        if let Some(hint) = &spec.hint {
            self.out.push_str(&format!(
                "<p class=\"exercise-hint\" hidden>Hint: {}</p>\n",
                escape(hint)
            ));
        }
        self.out.push_str("</form>\n");
        self.exercises.push(spec);
    }
}

/// The Content-Security-Policy of the static pages: they need no script at
/// all, so none may run, whatever a lesson smuggled in (a second wall behind
/// the escaping and the MathML allow-list).
pub const STATIC_CSP: &str = "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
     script-src 'none'; style-src 'unsafe-inline'; font-src 'self'; img-src 'self' data: https:; \
     base-uri 'none'; form-action 'none'\">";

/// One standalone HTML page for a lesson (readable and printable without
/// the wasm); `css` is inlined.
pub fn static_page(lesson: &RenderedLesson, css: &str) -> String {
    let meta = &lesson.meta;
    let title = if meta.title.is_empty() {
        &meta.slug
    } else {
        &meta.title
    };
    format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n{STATIC_CSP}\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{} — QuadLab lessons</title>\n<style>\n{}\n</style>\n</head>\n<body class=\"lesson-static\">\n\
         <nav class=\"lesson-static-nav\"><a href=\"index.html\">All lessons</a> · <a href=\"../#/lessons/{}\">Open in the lab</a></nav>\n\
         <main class=\"lesson-body\">\n<p class=\"lesson-eqs\">{}</p>\n{}</main>\n</body>\n</html>\n",
        escape(title),
        css,
        escape(&meta.slug),
        escape(&equations_text(&meta.equations)),
        lesson.html
    )
}

/// The index page of the static lessons.
pub fn static_index(lessons: &[RenderedLesson], css: &str) -> String {
    let mut items = String::new();
    for l in lessons {
        items.push_str(&format!(
            "<li><a href=\"{}.html\">{}</a> <span class=\"lesson-eqs\">{}</span><br>{}</li>\n",
            escape(&l.meta.slug),
            escape(&l.meta.title),
            escape(&equations_text(&l.meta.equations)),
            escape(&l.meta.summary)
        ));
    }
    format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n{STATIC_CSP}\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>QuadLab lessons</title>\n<style>\n{css}\n</style>\n</head>\n<body class=\"lesson-static\">\n\
         <main class=\"lesson-body\">\n<h1>QuadLab lessons</h1>\n<ol class=\"lesson-list\">\n{items}</ol>\n</main>\n</body>\n</html>\n"
    )
}

/// `quadlab lessons build DIR --out OUT`: checks the lessons in `dir` (any
/// problem fails the build, listed as `file:line:col: message` on `out`),
/// then writes `OUT/<slug>.html` per lesson and `OUT/index.html`, with `css`
/// inlined. Returns the files written.
pub fn build_static(
    dir: &std::path::Path,
    out_dir: &std::path::Path,
    css: &str,
    out: &mut dyn std::io::Write,
) -> Result<Vec<std::path::PathBuf>, LessonsError> {
    let diagnostics = super::check_dir(dir)?;
    if !diagnostics.is_empty() {
        for d in &diagnostics {
            writeln!(out, "{d}")?;
        }
        return Err(LessonsError::NoPagesWritten {
            count: diagnostics.len(),
            dir: dir.to_path_buf(),
        });
    }
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|source| read_error(dir, source))? {
        let path = entry.map_err(|source| read_error(dir, source))?.path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_owned();
        if name.ends_with(".md") && name != "README.md" {
            let text = crate::read_limited(&path, crate::MAX_TEXT_FILE_BYTES)
                .map_err(|source| read_error(&path, source))?;
            files.push((name, text));
        }
    }
    files.sort();
    let index = LessonIndex::from_texts(&files, LinkStyle::Static);
    let mut rendered: Vec<RenderedLesson> = files
        .iter()
        .map(|(name, text)| render_lesson(name, text, &index))
        .collect();
    rendered.sort_by_key(|r| r.meta.order);
    std::fs::create_dir_all(out_dir).map_err(|source| LessonsError::Create {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    for lesson in &rendered {
        let path = out_dir.join(format!("{}.html", lesson.meta.slug));
        std::fs::write(&path, static_page(lesson, css)).map_err(|source| {
            LessonsError::WritePage {
                path: path.clone(),
                source,
            }
        })?;
        written.push(path);
    }
    let path = out_dir.join("index.html");
    std::fs::write(&path, static_index(&rendered, css)).map_err(|source| {
        LessonsError::WritePage {
            path: path.clone(),
            source,
        }
    })?;
    written.push(path);
    Ok(written)
}

/// "Eq. (1)" / "Eqs. (2), (3), (4)" / "".
pub fn equations_text(equations: &[i64]) -> String {
    let list: Vec<String> = equations.iter().map(|n| format!("({n})")).collect();
    match list.len() {
        0 => String::new(),
        1 => format!("Eq. {}", list.join("")),
        _ => format!("Eqs. {}", list.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn index() -> LessonIndex {
        LessonIndex {
            lessons: vec![
                ("frames-and-rotation".into(), vec![1]),
                ("thrust-and-drag".into(), vec![2, 3, 4]),
            ],
            links: LinkStyle::App,
        }
    }

    const FRONT: &str = "+++\ntitle = \"T <b>\"\nsummary = \"S\"\norder = 5\nprerequisites = []\nequations = [1]\ncode = []\n+++\n";

    fn render(body: &str) -> RenderedLesson {
        render_lesson("05-test.md", &format!("{FRONT}{body}"), &index())
    }

    #[test]
    fn meta_and_clean_lesson() {
        let r = render("# Hello world\n\nText.\n");
        assert_eq!(r.meta.title, "T <b>");
        assert_eq!(r.meta.order, 5);
        assert_eq!(r.meta.slug, "test");
        assert!(r.diagnostics.is_empty(), "{:?}", r.diagnostics);
        assert!(
            r.html
                .contains("<h1 id=\"sec-hello-world\">Hello world</h1>"),
            "{}",
            r.html
        );
    }

    #[test]
    fn raw_html_is_escaped_never_injected() {
        let r = render(
            "<script>alert(1)</script>\n\nHi <img src=x onerror=alert(1)> there\n\n[x](javascript:alert(1))\n",
        );
        assert!(!r.html.contains("<script"), "{}", r.html);
        assert!(!r.html.contains("<img"), "{}", r.html);
        assert!(r.html.contains("&lt;script&gt;"), "{}", r.html);
        assert!(!r.html.contains("javascript:"), "{}", r.html);
    }

    #[test]
    fn math_becomes_mathml_with_alttext() {
        let r = render("Inline $\\phi^2$ and\n\n$$\nR = \\frac{a}{b}\n$$\n");
        assert!(r.html.contains("<math alttext=\"\\phi^2\">"), "{}", r.html);
        assert!(r.html.contains("display=\"block\""), "{}", r.html);
        assert!(r.html.contains("<mfrac>"), "{}", r.html);
    }

    #[test]
    fn bad_latex_is_a_diagnostic_and_shown_as_source() {
        let r = render("Bad $\\foo$ here.\n");
        assert_eq!(r.diagnostics.len(), 1, "{:?}", r.diagnostics);
        assert_eq!(
            r.diagnostics[0].to_string(),
            "05-test.md:9:6: bad LaTeX: Unknown command \"\\foo\"."
        );
        assert!(r.html.contains("class=\"math-error\""), "{}", r.html);
    }

    #[test]
    fn callouts_become_asides_with_a_heading() {
        let r = render(
            "> [!erratum]\n> The printed sign is wrong.\n\n> [!note]\n> Mind the units.\n\n> plain\n",
        );
        assert!(
            r.html
                .contains("<aside class=\"callout callout-erratum\" role=\"note\""),
            "{}",
            r.html
        );
        assert!(r.html.contains("Printed vs corrected"), "{}", r.html);
        assert!(
            r.html.contains("<aside class=\"callout callout-note\""),
            "{}",
            r.html
        );
        assert!(!r.html.contains("[!"), "{}", r.html);
        assert!(r.html.contains("<blockquote>"), "{}", r.html);
        assert!(r.html.contains("The printed sign is wrong."), "{}", r.html);
    }

    #[test]
    fn links_to_lessons_and_equations() {
        let r = render(
            "[a](lesson:thrust-and-drag) [b](eq:3) [c](lesson:frames-and-rotation#play-first) [d](https://example.org)\n",
        );
        assert!(
            r.html.contains("href=\"#/lessons/thrust-and-drag\""),
            "{}",
            r.html
        );
        assert!(
            r.html.matches("href=\"#/lessons/thrust-and-drag\"").count() == 2,
            "{}",
            r.html
        );
        assert!(
            r.html
                .contains("href=\"#/lessons/frames-and-rotation#sec-play-first\""),
            "{}",
            r.html
        );
        assert!(
            r.html.contains("href=\"https://example.org\""),
            "{}",
            r.html
        );
        let mut static_index = index();
        static_index.links = LinkStyle::Static;
        let s = render_lesson(
            "05-test.md",
            &format!("{FRONT}[b](eq:1) [s](#/sim?v=1&scenario=hover)\n"),
            &static_index,
        );
        assert!(
            s.html.contains("href=\"frames-and-rotation.html\"")
                && s.html.contains("href=\"../#/sim?v=1&amp;scenario=hover\""),
            "{}",
            s.html
        );
    }

    #[test]
    fn widgets_hold_their_params_and_a_fallback() {
        let r = render("```widget rotation-matrix\nphi = 10\nshow = \"both\"\n```\n");
        assert!(
            r.html.contains("data-widget=\"rotation-matrix\""),
            "{}",
            r.html
        );
        assert!(
            r.html.contains("data-params=\"phi=10&amp;show=both\""),
            "{}",
            r.html
        );
        assert!(
            r.html.contains("roll φ (<code>phi</code>) = 10 deg"),
            "{}",
            r.html
        );
        assert!(r.html.contains("Interactive with JavaScript"), "{}", r.html);
        let pairs = parse_pairs("phi=10&show=both&x=a%26b%3Dc");
        assert_eq!(pairs[2], ("x".into(), "a&b=c".into()));
    }

    #[test]
    fn exercises_become_forms_and_answers_come_from_the_core() {
        let r = render(
            "```exercise\nfunction = \"model::newton_euler::rotor_thrust_eq2\"\ninputs = { k = 2e-6, omega = 500 }\n\
             answer = \"thrust\"\ntolerance = 0.01\nprompt = \"Thrust <now>\"\nhint = \"k ω²\"\n```\n",
        );
        assert!(r.diagnostics.is_empty(), "{:?}", r.diagnostics);
        assert!(r.html.contains("<form class=\"exercise\""), "{}", r.html);
        assert!(
            r.html
                .contains("data-function=\"model::newton_euler::rotor_thrust_eq2\""),
            "{}",
            r.html
        );
        assert!(
            r.html.contains("data-inputs=\"k=0.000002&amp;omega=500\""),
            "{}",
            r.html
        );
        assert!(r.html.contains("Thrust &lt;now&gt;"), "{}", r.html);
        assert!(r.html.contains("aria-live=\"polite\""), "{}", r.html);
        assert!(r.html.contains("[N]"), "{}", r.html);
        assert_eq!(r.exercises.len(), 1);
        let ex = &r.exercises[0];
        let right = exercise_answer(&ex.function, &ex.inputs, &ex.answer).unwrap();
        assert!((right - 0.5).abs() < 1e-12, "{right}");
        assert!(answer_accepted(0.505, right, ex.tolerance));
        assert!(!answer_accepted(0.52, right, ex.tolerance));
        assert!(!answer_accepted(f64::NAN, right, ex.tolerance));
    }

    #[test]
    fn the_index_round_trips_through_the_wire_format() {
        let wire = index().to_wire();
        assert_eq!(wire, "frames-and-rotation:1;thrust-and-drag:2,3,4");
        let back = LessonIndex::from_wire(&wire, LinkStyle::App);
        assert_eq!(back.lessons, index().lessons);
        assert!(
            LessonIndex::from_wire("", LinkStyle::App)
                .lessons
                .is_empty()
        );
        assert_eq!(
            LessonIndex::from_wire("a:;:1;b", LinkStyle::App).lessons,
            vec![("a".to_owned(), vec![])]
        );
    }

    #[test]
    fn a_broken_lesson_renders_with_its_diagnostics() {
        let r = render_lesson(
            "oops.md",
            "no front matter\n\n```widget nope\n```\n",
            &index(),
        );
        assert!(!r.diagnostics.is_empty());
        assert!(r.html.contains("Unknown widget"), "{}", r.html);
        assert_eq!(r.meta.slug, "oops");
    }

    #[test]
    fn real_lessons_render_without_problems() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_str().unwrap().to_owned();
            if name.ends_with(".md") && name != "README.md" {
                files.push((name, std::fs::read_to_string(&path).unwrap()));
            }
        }
        let index = LessonIndex::from_texts(&files, LinkStyle::App);
        for (name, text) in &files {
            let r = render_lesson(name, text, &index);
            assert!(r.diagnostics.is_empty(), "{name}: {:?}", r.diagnostics);
            assert!(r.html.contains("<math"), "{name}");
            let page = static_page(&r, "");
            assert!(page.contains("<!doctype html>"));
            assert!(
                page.contains("script-src 'none'"),
                "static page without its policy"
            );
        }
    }
}
