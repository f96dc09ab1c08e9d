//! One integration-test binary for the whole workspace (see ARCHITECTURE.md).

mod closed_loop;
mod models;
mod render;
mod tidy;
