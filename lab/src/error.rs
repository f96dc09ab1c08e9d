//! The lab's error types: what a scenario file, a run or a file read can
//! get wrong, as values the callers print (the CLI) or show (the browser).

use quadlab_core::analysis::autotune::TuneError;
use quadlab_core::model::newton_euler::ModelError;
use quadlab_core::sim::SimError;
use quadlab_core::sim::closed_loop::ClosedLoopError;

/// A scenario file that does not parse or validate: the file, the dotted key
/// (`vehicle.mass`), the 1-based line and what is wrong.
///
/// Shown as `FILE: KEY: MESSAGE (line N)`; the key and the line are left
/// out when unknown. A file the scenario names but that cannot be read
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
            Some(key) => format!("{key}: {}", self.message),
            None => self.message.clone(),
        }
    }

    fn explain_with_line(&self) -> String {
        match self.line {
            Some(line) => format!("{} (line {line})", self.explain()),
            None => self.explain(),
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
