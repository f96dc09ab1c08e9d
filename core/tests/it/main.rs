//! quadlab-core's one integration-test binary: the link protocol, the
//! vehicle program and the ground side (`core::flight`), driven from the
//! outside on simulated clocks with seeded random inputs.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod corruption;
mod fuzz;
mod ground;
mod protocol_doc;
mod support;
mod vehicle;
