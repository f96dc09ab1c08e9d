//! `quadlab-lab`'s integration tests, one binary.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod virtual_quad;
