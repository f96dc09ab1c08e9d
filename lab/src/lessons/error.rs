//! The lessons' error types. Each `Display` is the text the checker prints
//! in its diagnostics and the browser shows, so the wording is part of the
//! behaviour (the broken-fixture and end-to-end tests compare it).

use std::path::PathBuf;

/// Why a widget's view or an exercise's answer cannot be computed: a bad
/// input, or a core function or simulation that refused it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ComputeError {
    /// A number outside its parameter's range (or not a number).
    #[error("`{name}` must be a number in {min}..={max} [{unit}]")]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// Its unit.
        unit: &'static str,
    },
    /// A choice that is not one of the parameter's.
    #[error("`{name}` must be one of: {}", choices.join(", "))]
    NotOneOf {
        /// The parameter.
        name: &'static str,
        /// The accepted choices.
        choices: &'static [&'static str],
    },
    /// A `key = value` whose key the widget does not have.
    #[error("unknown parameter `{key}` of widget `{widget}` (known: {})", known.join(", "))]
    UnknownParam {
        /// The key as written.
        key: String,
        /// The widget.
        widget: &'static str,
        /// Its parameters.
        known: Vec<&'static str>,
    },
    /// A parameter read as a number that holds a choice.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A parameter read as a choice that holds a number.
    #[error("`{0}` is not a choice")]
    NotAChoice(String),
    /// A parameter the inputs lack.
    #[error("missing parameter `{0}`")]
    MissingParam(String),
    /// An exercise function given the wrong number of inputs.
    #[error("expected {expected} inputs, got {got}")]
    Arity {
        /// Inputs it takes.
        expected: usize,
        /// Inputs it was given.
        got: usize,
    },
    /// A layout name no preset has.
    #[error("unknown layout `{0}`")]
    UnknownLayout(String),
    /// A vehicle name no preset has.
    #[error("unknown vehicle `{0}`")]
    UnknownVehicle(String),
    /// An exercise's layout code that is not 1, 2 or 3.
    #[error("layout must be 1 (paper-eq9), 2 (plus) or 3 (x), got {0}")]
    LayoutCode(f64),
    /// Inputs the computation rejects, with the reason.
    #[error("{0}")]
    Invalid(&'static str),
    /// A simulation that stopped before the end ("the run stopped at t = …").
    #[error("{0}")]
    Stopped(String),
    /// A core function that refused its inputs: its error's message.
    #[error("{0}")]
    Core(String),
    /// An exercise naming a function that is not in the registry.
    #[error("unknown exercise function `{0}`")]
    UnknownFunction(String),
    /// An exercise lacking one of its function's inputs.
    #[error("missing input `{name}` [{unit}]")]
    MissingInput {
        /// The input.
        name: &'static str,
        /// Its unit.
        unit: &'static str,
    },
    /// An exercise's `answer` that is not one of its function's outputs.
    #[error("`{function}` has no output `{answer}`")]
    NoOutput {
        /// The exercise function.
        function: String,
        /// The output named.
        answer: String,
    },
    /// An answer that came out missing, infinite or NaN.
    #[error("the core function gave no finite answer")]
    NoFiniteAnswer,
}

impl ComputeError {
    /// A core function's error, kept as its message (core errors are of many
    /// types; the lessons only show them).
    pub fn core(e: impl core::fmt::Display) -> Self {
        Self::Core(e.to_string())
    }
}

/// Why the lessons in a folder cannot be checked or built (the problems in
/// the lessons themselves are diagnostics, not errors).
#[derive(Debug, thiserror::Error)]
pub enum LessonsError {
    /// A folder or file that cannot be read.
    #[error("cannot read {}", path.display())]
    Read {
        /// The folder or file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A folder that cannot be created.
    #[error("cannot create {}", path.display())]
    Create {
        /// The folder.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A page that cannot be written.
    #[error("cannot write {}", path.display())]
    WritePage {
        /// The page.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// math-core, the formula converter, would not start.
    #[error("math-core: {0}")]
    MathCore(String),
    /// Writing the report failed.
    #[error(transparent)]
    Write(#[from] std::io::Error),
    /// `lessons check` found problems (printed before this error).
    #[error("{count} problem(s) in the lessons in {}", dir.display())]
    Problems {
        /// How many.
        count: usize,
        /// The folder checked.
        dir: PathBuf,
    },
    /// `lessons build` found problems (printed before this error), so it
    /// wrote no pages.
    #[error("{count} problem(s) in the lessons in {}; no pages written", dir.display())]
    NoPagesWritten {
        /// How many.
        count: usize,
        /// The folder checked.
        dir: PathBuf,
    },
}
