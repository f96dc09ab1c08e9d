//! QuadLab in the browser: the app shell (router, status line, 3D view) and
//! the wgpu renderer, which also runs natively offscreen for tests.
//!
//! The app is a thin shell around `quadlab-core`: no model is implemented
//! here. Browser-only code lives in the `app` module (wasm32 only); the
//! renderer and the pure parts of the shell compile everywhere so that they
//! are tested natively too.

pub mod devmanual;
pub mod devtwin;
pub mod devview;
pub mod live;
pub mod persist;
pub mod plotview;
pub mod render;
pub mod route;
pub mod simview;
pub mod widget_scene;

#[cfg(target_arch = "wasm32")]
mod app;
