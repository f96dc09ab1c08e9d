//! Cross-crate and end-to-end tests of QuadLab live in `it/`; browser
//! end-to-end tests live in `e2e/` and are driven by `cargo xtask test`.
