//! QuadLab's lab layer: what the `quadlab` command and the browser app share
//! above `quadlab-core`.
//!
//! - [`scenario`]: scenario files (`docs/scenarios.md`) parsed with line
//!   numbers, and the open-loop CSV;
//! - [`closed`]: the closed-loop tables, the closed-loop run and its CSV
//!   (the browser's export is byte-for-byte `quadlab simulate`);
//! - [`lessons`]: the lesson format (`lessons/README.md`): parse, check,
//!   render to HTML with MathML;
//! - [`setup`]: the simulator page's whole set-up, its permalink and the
//!   scenario file it runs;
//! - [`session`]: one live run of a set-up, stepped by the caller, with its
//!   CSV, a compared model in lockstep, pushes and reference nudges;
//! - [`plot`]: the live plots' ring buffer and min/max decimation.
//!
//! Everything here is `std` but platform-free: no file system except
//! [`read`] and [`lessons::check_dir`], which the browser never calls.

use std::path::Path;

use anyhow::{Context, Result};

pub mod closed;
pub mod lessons;
pub mod plot;
pub mod scenario;
pub mod session;
pub mod setup;

/// Reads a text file, naming it in the error.
pub fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}
