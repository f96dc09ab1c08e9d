//! QuadLab's Lessons page, a wasm module of its own: the main app
//! (`quadlab-web`) loads it only when a student first opens `#/lessons…`,
//! so the lessons' HTML, widgets, exercise registry and progress are not
//! part of the simulator's first load.
//!
//! The pure parts (the built-in lessons, progress, number formatting, the
//! hash of a lessons page, the diagrams' label layout) compile everywhere
//! and are tested natively; the DOM side is in `app` (wasm32 only), which
//! exports `lessons_mount` and the test hook `lessons_exercise_answer` to
//! JavaScript.

pub mod diagram_layout;
pub mod lessons_data;
pub mod page;
pub mod progress;
pub mod widget_format;

#[cfg(target_arch = "wasm32")]
mod app;
