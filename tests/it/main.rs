//! One integration-test binary for the whole workspace (see ARCHITECTURE.md).

mod models;
mod render;
