//! Small, panic-free DOM helpers (the `quadlab-dom` crate, shared with the
//! Lessons module).

pub use quadlab_dom::*;
