//! LaTeX → MathML that is safe to put into the lab's page.
//!
//! A lesson file is untrusted (students open downloaded ones in the app's
//! preview), and math-core copies some text through unescaped: for example
//! `\operatorname{<script>…</script>}` comes back as
//! `<mo><script>…</script></mo>`. So nothing math-core returns is trusted
//! either. [`to_mathml`] is the one way a formula becomes markup, for the
//! checker, the built-in lessons, the static pages and the preview worker
//! alike:
//!
//! 1. [`check_shape`] bounds the formula before math-core sees it: its
//!    length, its group nesting and its runs of commands, well below what
//!    overflows the smallest stack a formula is converted on (the preview's
//!    wasm worker, 1 MiB; see the tests);
//! 2. math-core converts it;
//! 3. [`sanitize`] re-parses the MathML and writes it anew from an
//!    allow-list of MathML elements and attributes: an element, an attribute
//!    or a tag shape outside it rejects the whole formula, text and attribute
//!    values are escaped again, and tags must nest.
//!
//! A rejected formula is an error the checker reports at its `file:line:col`
//! and the page shows as escaped source, never as markup.

use math_core::{LatexToMathML, MathDisplay};
use std::fmt;

use super::html::escape_into;

/// The longest formula accepted [bytes]: three times the longest in the
/// shipped lessons (319 bytes).
pub const MAX_FORMULA_BYTES: usize = 1000;

/// The deepest nesting accepted: open groups (`{…}`, `[…]`,
/// `\left…\right`, `\begin…\end`) plus the commands that take them or the
/// next token as an argument (`\hat\hat x` nests without braces). The
/// shipped lessons reach 8; math-core overflowed a 1 MiB stack in a debug
/// build at about 40 (measured), so 24 leaves room on every build.
pub const MAX_NESTING: usize = 24;

/// Why a formula was not turned into MathML.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MathError {
    /// The formula is longer than [`MAX_FORMULA_BYTES`].
    TooLong {
        /// Its length [bytes].
        bytes: usize,
    },
    /// The formula nests deeper than [`MAX_NESTING`]; `at` is the byte
    /// offset in the formula where the limit is passed.
    TooDeep {
        /// Byte offset in the formula.
        at: usize,
    },
    /// math-core could not parse it; `at` is the byte offset it names.
    Latex {
        /// Byte offset in the formula.
        at: usize,
        /// math-core's message.
        message: String,
    },
    /// The MathML math-core returned has markup outside the allow-list.
    Unsafe {
        /// What was found, cut short.
        found: String,
    },
}

impl MathError {
    /// The byte offset in the formula the error points at.
    pub fn offset(&self) -> usize {
        match self {
            MathError::TooLong { .. } | MathError::Unsafe { .. } => 0,
            MathError::TooDeep { at } => *at,
            MathError::Latex { at, .. } => *at,
        }
    }
}

impl fmt::Display for MathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MathError::TooLong { bytes } => write!(
                f,
                "formula too long: {bytes} bytes (limit {MAX_FORMULA_BYTES} bytes); split it"
            ),
            MathError::TooDeep { .. } => write!(
                f,
                "formula nested too deep: more than {MAX_NESTING} levels of groups and \
                 commands inside each other"
            ),
            MathError::Latex { message, .. } => write!(f, "bad LaTeX: {message}"),
            MathError::Unsafe { found } => write!(
                f,
                "formula makes markup outside the MathML allow-list ({found}): \
                 commands such as \\operatorname take plain letters only"
            ),
        }
    }
}

/// Converts one formula to sanitised MathML, `<math alttext="LaTeX" …>…</math>`.
pub fn to_mathml(
    converter: &LatexToMathML,
    latex: &str,
    display: MathDisplay,
) -> Result<String, MathError> {
    check_shape(latex)?;
    let converted = converter
        .convert_with_local_state(latex, display)
        .map_err(|e| MathError::Latex {
            at: e.0.start,
            message: e.error_message(),
        })?;
    sanitize(&converted.mathml, latex.trim())
}

/// Bounds a formula's size and nesting before it is parsed (see the module
/// doc and [`MAX_NESTING`]).
pub fn check_shape(latex: &str) -> Result<(), MathError> {
    if latex.len() > MAX_FORMULA_BYTES {
        return Err(MathError::TooLong { bytes: latex.len() });
    }
    let bytes = latex.as_bytes();
    // Per open group, the nesting level outside it and the run of commands
    // before it (restored when it closes: `\frac{a}{b}` nests `b` in `\frac`
    // as deep as `a`); `run` counts the commands since the last ordinary
    // token.
    let mut groups: Vec<(usize, usize)> = Vec::new();
    let mut outside = 0usize;
    let mut run = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        let mut open = false;
        let mut close = false;
        let mut next = i + 1;
        match bytes[i] {
            b'\\' => {
                let start = i + 1;
                let mut end = start;
                while end < bytes.len() && bytes[end].is_ascii_alphabetic() {
                    end += 1;
                }
                if end == start {
                    // `\{`, `\\`, `\,`: one escaped character, not a command.
                    next = (start + 1).min(bytes.len());
                    run = 0;
                } else {
                    match &latex[start..end] {
                        "left" | "begin" => open = true,
                        "right" | "end" => close = true,
                        _ => run += 1,
                    }
                    next = end;
                }
            }
            b'{' | b'[' => open = true,
            b'}' | b']' => close = true,
            b' ' | b'\t' | b'\n' | b'\r' | b'^' | b'_' => {}
            _ => run = 0,
        }
        if open {
            groups.push((outside, run));
            outside += run + 1;
            run = 0;
        } else if close {
            (outside, run) = groups.pop().unwrap_or((0, 0));
        }
        if outside + run > MAX_NESTING {
            return Err(MathError::TooDeep { at: i });
        }
        i = next;
    }
    Ok(())
}

/// The MathML elements a formula may contain: MathML Core's, plus the three
/// HTML phrasing elements math-core puts inside `<mtext>` for `\textbf`,
/// `\textit` and `\texttt`.
pub(crate) const ELEMENTS: &[&str] = &[
    "math",
    "semantics",
    "annotation",
    "mrow",
    "mi",
    "mn",
    "mo",
    "ms",
    "mtext",
    "mspace",
    "mfrac",
    "msqrt",
    "mroot",
    "mstyle",
    "merror",
    "mpadded",
    "mphantom",
    "msub",
    "msup",
    "msubsup",
    "munder",
    "mover",
    "munderover",
    "mmultiscripts",
    "mprescripts",
    "none",
    "mtable",
    "mtr",
    "mtd",
    "menclose",
    "b",
    "i",
    "code",
];

/// The HTML elements of [`ELEMENTS`], allowed only inside `<mtext>`.
const TEXT_ELEMENTS: &[&str] = &["b", "i", "code"];

/// The attributes an element may carry (none is a URL or an event handler).
const ATTRIBUTES: &[&str] = &[
    "display",
    "displaystyle",
    "scriptlevel",
    "mathvariant",
    "mathsize",
    "mathcolor",
    "mathbackground",
    "dir",
    "lspace",
    "rspace",
    "stretchy",
    "symmetric",
    "largeop",
    "movablelimits",
    "fence",
    "separator",
    "form",
    "minsize",
    "maxsize",
    "accent",
    "accentunder",
    "width",
    "height",
    "depth",
    "voffset",
    "linethickness",
    "columnalign",
    "rowalign",
    "columnspan",
    "rowspan",
    "columnlines",
    "rowlines",
    "frame",
    "framespacing",
    "notation",
    "style",
];

/// The deepest element nesting the sanitiser writes (math-core's output for
/// a formula within [`check_shape`]'s limits stays far below).
const MAX_ELEMENT_DEPTH: usize = 256;

fn unsafe_found(what: &str) -> MathError {
    let mut found: String = what.chars().take(40).collect();
    if what.chars().count() > 40 {
        found.push('…');
    }
    MathError::Unsafe { found }
}

/// Re-writes math-core's MathML from the allow-list, with `alttext` set to
/// the formula's source. Rejects the whole formula on anything else.
pub fn sanitize(mathml: &str, alttext: &str) -> Result<String, MathError> {
    let mut out = String::with_capacity(mathml.len() + alttext.len() + 16);
    let mut stack: Vec<&str> = Vec::new();
    let mut rest = mathml;
    let mut seen_root = false;
    while !rest.is_empty() {
        let Some(lt) = rest.find('<') else {
            if stack.is_empty() {
                return Err(unsafe_found(rest));
            }
            push_text(&mut out, rest);
            break;
        };
        let (text, tail) = rest.split_at(lt);
        if !text.is_empty() {
            if stack.is_empty() {
                return Err(unsafe_found(text));
            }
            push_text(&mut out, text);
        }
        let Some(gt) = tail.find('>') else {
            return Err(unsafe_found(tail));
        };
        let tag = &tail[1..gt];
        rest = &tail[gt + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            if stack.pop() != Some(name) {
                return Err(unsafe_found(&format!("</{name}>")));
            }
            out.push_str("</");
            out.push_str(name);
            out.push('>');
            continue;
        }
        let (body, self_closing) = match tag.strip_suffix('/') {
            Some(b) => (b, true),
            None => (tag, false),
        };
        let (name, attrs) = match body.find(|c: char| c.is_ascii_whitespace()) {
            Some(i) => (&body[..i], &body[i..]),
            None => (body, ""),
        };
        if !ELEMENTS.contains(&name) {
            return Err(unsafe_found(&format!("<{name}>")));
        }
        if (name == "math") != stack.is_empty() || (name == "math" && seen_root) {
            return Err(unsafe_found(&format!("<{name}>")));
        }
        if TEXT_ELEMENTS.contains(&name)
            && !stack
                .iter()
                .any(|e| *e == "mtext" || TEXT_ELEMENTS.contains(e))
        {
            return Err(unsafe_found(&format!("<{name}> outside <mtext>")));
        }
        if stack.last().is_some_and(|e| TEXT_ELEMENTS.contains(e)) && !TEXT_ELEMENTS.contains(&name)
        {
            return Err(unsafe_found(&format!("<{name}> inside text")));
        }
        out.push('<');
        out.push_str(name);
        if name == "math" {
            seen_root = true;
            out.push_str(" alttext=\"");
            escape_into(&mut out, alttext);
            out.push('"');
        }
        write_attributes(&mut out, attrs)?;
        if self_closing {
            out.push_str("/>");
        } else {
            if stack.len() >= MAX_ELEMENT_DEPTH {
                return Err(unsafe_found("elements nested too deep"));
            }
            stack.push(name);
            out.push('>');
        }
    }
    if !stack.is_empty() || !seen_root {
        return Err(unsafe_found("unclosed <math>"));
    }
    Ok(out)
}

/// Parses `name="value"` pairs (math-core quotes every value with `"`) and
/// writes the allowed ones, escaped.
fn write_attributes(out: &mut String, attrs: &str) -> Result<(), MathError> {
    let mut rest = attrs.trim_start();
    while !rest.is_empty() {
        let Some(eq) = rest.find('=') else {
            return Err(unsafe_found(rest));
        };
        let name = &rest[..eq];
        if !ATTRIBUTES.contains(&name) {
            return Err(unsafe_found(&format!("attribute {name}")));
        }
        let Some(value_and_rest) = rest[eq + 1..].strip_prefix('"') else {
            return Err(unsafe_found(rest));
        };
        let Some(close) = value_and_rest.find('"') else {
            return Err(unsafe_found(rest));
        };
        let value = decode_entities(&value_and_rest[..close]);
        if name == "style" && !safe_style(&value) {
            return Err(unsafe_found(&format!("style {value}")));
        }
        out.push(' ');
        out.push_str(name);
        out.push_str("=\"");
        escape_into(out, &value);
        out.push('"');
        rest = value_and_rest[close + 1..].trim_start();
    }
    Ok(())
}

/// A `style` value of plain declarations: letters, digits, spaces and
/// `:;.-%#`, so no `url(…)`, no escapes, no quotes.
fn safe_style(value: &str) -> bool {
    value
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || " :;.-%#".contains(c))
}

/// Writes character data: its entities decoded, then escaped again.
fn push_text(out: &mut String, text: &str) {
    escape_into(out, &decode_entities(text));
}

/// Decodes the XML entities math-core writes (`&lt;`, `&gt;`, `&amp;`,
/// `&quot;`, `&apos;` and numeric ones). A bare `&` is kept as text.
fn decode_entities(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let after = &rest[amp + 1..];
        let entity = after.find(';').filter(|&semi| semi <= 10).and_then(|semi| {
            let name = &after[..semi];
            let c = match name {
                "lt" => Some('<'),
                "gt" => Some('>'),
                "amp" => Some('&'),
                "quot" => Some('"'),
                "apos" => Some('\''),
                _ => name
                    .strip_prefix("#x")
                    .or_else(|| name.strip_prefix("#X"))
                    .and_then(|h| u32::from_str_radix(h, 16).ok())
                    .or_else(|| name.strip_prefix('#').and_then(|d| d.parse().ok()))
                    .and_then(char::from_u32),
            };
            c.map(|c| (c, semi))
        });
        match entity {
            Some((c, semi)) => {
                out.push(c);
                rest = &after[semi + 1..];
            }
            None => {
                out.push('&');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}
