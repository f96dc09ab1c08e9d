//! `quadlab-lab`'s integration tests, one binary.

mod virtual_quad;
