//! QuadLab's lab layer: what the `quadlab` command and the browser app share
//! above `quadlab-core`.
//!
//! One scenario pipeline, each stage depending only on those before it:
//!
//! - [`scenario`]: scenario files (`docs/scenarios.md`): the text with spans
//!   and its TOML tables ([`scenario::parse`]), validated into a
//!   [`scenario::Scenario`] with its closed-loop settings;
//! - [`run`]: one stepping [`run::Run`] of a scenario, open or closed loop,
//!   with its diagnostics;
//! - [`csv`]: the run's CSV, one header per kind of run and one row writer
//!   (the browser's export is byte-for-byte `quadlab simulate`);
//! - [`setup`]: the simulator page's whole set-up, its permalink and the
//!   scenario file it runs;
//! - [`session`]: one live run of a set-up, stepped by the caller, with its
//!   CSV, a compared model in lockstep, pushes and reference nudges;
//! - [`plot`]: the live plots' ring buffer and min/max decimation;
//! - [`lessons`]: the lesson format (`lessons/README.md`): parse, check,
//!   render to HTML with MathML;
//! - [`virtual_quad`]: the virtual quadcopter, the core vehicle program on a
//!   simulated rig or free vehicle, bytes in and out (the Device page, `quadlab sitl`);
//! - [`error`]: the error types ([`error::ScenarioError`] names key and line).
//!
//! Everything here is `std` but platform-free: no file system except
//! [`read`], a scenario's `actuator.thrust_csv` and [`lessons::check_dir`],
//! which the browser never calls. Nothing here prints: diagnostics are
//! values ([`run::Diagnostics`]) the CLI prints.

use std::path::Path;

pub mod csv;
pub mod error;
pub mod lessons;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod session;
pub mod setup;
pub mod virtual_quad;

/// Reads a text file, naming it in the error.
pub fn read(path: &Path) -> Result<String, error::ReadError> {
    std::fs::read_to_string(path).map_err(|source| error::ReadError {
        path: path.display().to_string(),
        source,
    })
}
