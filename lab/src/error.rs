//! The lab's error types: what a scenario file, a run or a file read can
//! get wrong, as values the callers print (the CLI) or show (the browser).

use quadlab_core::analysis::autotune::TuneError;
use quadlab_core::model::newton_euler::ModelError;
use quadlab_core::sim::SimError;
use quadlab_core::sim::closed_loop::ClosedLoopError;

/// A scenario file that does not parse or validate: the file, the dotted key
/// (`vehicle.mass`), the 1-based line and what is wrong.
///
/// Shown as `FILE: KEY: MESSAGE (line N)`, or `(default)` for a value the
/// file does not give; the key and the line are left out when unknown. The
/// message is one line, and values it echoes are cut short ([`one_line`]). A file the scenario names but that cannot be read
/// (`actuator.thrust_csv`) keeps the I/O error as its source.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {}", self.explain_with_line())]
pub struct ScenarioError {
    /// The file name shown in the message.
    pub file: String,
    /// The dotted key of the offending value, if the error has one.
    pub key: Option<String>,
    /// The 1-based line of the offending value, if known.
    pub line: Option<usize>,
    /// The offending value is a default (not in the file); shown as
    /// "(default)" instead of a line.
    pub is_default: bool,
    /// What is wrong, e.g. `must be > 0, got -1`.
    pub message: String,
    /// The I/O error behind it, for a file the scenario names.
    #[source]
    pub source: Option<std::io::Error>,
}

impl ScenarioError {
    /// `KEY: MESSAGE` (or `MESSAGE`): the error without file name and line,
    /// as the simulator page shows it next to a field.
    pub fn explain(&self) -> String {
        match &self.key {
            Some(key) => format!("{}: {}", one_line(key), self.message),
            None => self.message.clone(),
        }
    }

    fn explain_with_line(&self) -> String {
        match (self.line, self.is_default) {
            (Some(line), _) => format!("{} (line {line})", self.explain()),
            (None, true) => format!("{} (default)", self.explain()),
            (None, false) => self.explain(),
        }
    }
}

/// Why a run could not start or stopped early: the core's own errors (they
/// name time, variable and the last good state), boxed to keep `Result`s
/// small.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The open-loop simulator refused to start or a step failed.
    #[error(transparent)]
    Sim(Box<SimError>),
    /// The closed loop refused to start or a step failed.
    #[error(transparent)]
    ClosedLoop(Box<ClosedLoopError>),
    /// The auto-tuner failed on an axis without gains.
    #[error(transparent)]
    Tune(Box<TuneError>),
    /// The initial state does not fit the model (the tuner's operating point).
    #[error(transparent)]
    Model(Box<ModelError>),
}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(Box::new(e))
    }
}

impl From<ClosedLoopError> for RunError {
    fn from(e: ClosedLoopError) -> Self {
        RunError::ClosedLoop(Box::new(e))
    }
}

impl From<TuneError> for RunError {
    fn from(e: TuneError) -> Self {
        RunError::Tune(Box::new(e))
    }
}

impl From<ModelError> for RunError {
    fn from(e: ModelError) -> Self {
        RunError::Model(Box::new(e))
    }
}

/// A file that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("cannot read {path}")]
pub struct ReadError {
    /// The path, as shown.
    pub path: String,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

/// The longest echo of a quoted value in a message \[chars\]: a longer
/// one is cut to this and "…".
pub const MAX_ECHO_CHARS: usize = 40;

/// The longest unquoted word (a path, a number) in a message \[chars\].
pub const MAX_WORD_CHARS: usize = 160;

/// The longest message \[chars\], whatever it echoes.
pub const MAX_MESSAGE_CHARS: usize = 400;

/// `message` made safe to print as one line of an error: line breaks and
/// other control characters are escaped (`\n`), a run of more than 20
/// digits (`1e308` printed in full) is written in exponent form, a quoted
/// value (`"…"`, `` `…` ``, or `'…'` opened after a space) longer than
/// [`MAX_ECHO_CHARS`] and an unquoted word longer than [`MAX_WORD_CHARS`]
/// are cut to that and "…", and the whole to [`MAX_MESSAGE_CHARS`]. A 50 MB
/// value thus puts a short line on stderr, not 50 MB.
pub fn one_line(message: &str) -> String {
    let mut out = String::new();
    let mut rest = message;
    let mut prev = ' ';
    // Quotes found unclosed: not searched again (keeps this linear).
    let mut unclosed = String::new();
    while let Some(c) = rest.chars().next() {
        let room = MAX_MESSAGE_CHARS.saturating_sub(out.chars().count());
        if room == 0 {
            if !out.ends_with('…') {
                out.push('…');
            }
            break;
        }
        let opens = c == '"' || c == '`' || (c == '\'' && (prev.is_whitespace() || prev == '('));
        let close = if opens && !unclosed.contains(c) {
            let close = closing_quote(&rest[1..], c);
            if close.is_none() {
                unclosed.push(c);
            }
            close
        } else {
            None
        };
        if let Some(n) = long_number(rest).filter(|_| !prev.is_alphanumeric()) {
            match rest[..n].parse::<f64>() {
                Ok(x) => out.push_str(&format!("{x:e}")),
                Err(_) => push_cut(&mut out, &rest[..n], MAX_ECHO_CHARS.min(room)),
            }
            rest = &rest[n..];
            prev = '0';
        } else if let Some(end) = close {
            out.push(c);
            push_cut(
                &mut out,
                &rest[1..1 + end],
                MAX_ECHO_CHARS.min(room.saturating_sub(2)),
            );
            out.push(c);
            rest = &rest[1 + end + c.len_utf8()..];
            prev = c;
        } else if c == ' ' {
            out.push(c);
            rest = &rest[1..];
            prev = c;
        } else {
            let n = rest[c.len_utf8()..]
                .find([' ', '"', '`', '\''])
                .map_or(rest.len(), |i| i + c.len_utf8());
            push_cut(&mut out, &rest[..n], MAX_WORD_CHARS.min(room));
            prev = rest[..n].chars().last().unwrap_or(c);
            rest = &rest[n..];
        }
    }
    out
}

/// The byte index in `body` of the quote `q` that closes a quoted value
/// (one after a backslash does not), if any.
fn closing_quote(body: &str, q: char) -> Option<usize> {
    let mut escaped = false;
    for (i, ch) in body.char_indices() {
        if ch == q && !escaped {
            return Some(i);
        }
        escaped = ch == '\\' && !escaped;
    }
    None
}

/// The length of the number at the start of `s` (digits with sign, point
/// and exponent), if it holds more than 20 digits.
fn long_number(s: &str) -> Option<usize> {
    if !s.starts_with(|c: char| c.is_ascii_digit() || c == '-') {
        return None;
    }
    let n = s
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E')))
        .unwrap_or(s.len());
    let digits = s[..n].chars().filter(char::is_ascii_digit).count();
    (digits > 20).then_some(n)
}

/// Appends `s`, control characters escaped (`\n`), cut to `max` chars and
/// "…".
fn push_cut(out: &mut String, s: &str, max: usize) {
    for (i, ch) in s.chars().enumerate() {
        if i == max {
            out.push('…');
            return;
        }
        if ch.is_control() {
            out.extend(ch.escape_debug());
        } else {
            out.push(ch);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_14_6_one_line_escapes_breaks_and_cuts_long_echoes() {
        assert_eq!(
            one_line("unknown model 'a\nb', expected x"),
            "unknown model 'a\\nb', expected x"
        );
        let long = format!(
            "invalid type: string \"{}\", expected f64",
            "x".repeat(1000)
        );
        assert_eq!(
            one_line(&long),
            format!("invalid type: string \"{}…\", expected f64", "x".repeat(40))
        );
        let digits = format!("got 1{}", "0".repeat(308));
        assert_eq!(one_line(&digits), "got 1e308");
        // Prose apostrophes are no quotes; short messages pass unchanged.
        let prose = "the file's header can't have a comment, got 'abc' (line 3)";
        assert_eq!(one_line(prose), prose);
        assert!(one_line(&"ab ".repeat(10_000)).chars().count() <= MAX_MESSAGE_CHARS + 1);
        assert_eq!(one_line("a\u{0}b"), "a\\0b");
    }
}
