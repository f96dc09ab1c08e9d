//! One integration-test binary for the whole workspace (see ARCHITECTURE.md).

mod boundaries;
mod models;
mod render;
