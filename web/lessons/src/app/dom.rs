//! Small, panic-free DOM helpers (the `quadlab-dom` crate, shared with the
//! main app, which this module must not link).

pub use quadlab_dom::*;
