//! The Lessons page in the browser. The main app loads this module on the
//! first `#/lessons…` route and calls [`lessons_mount`]; from then on the
//! page follows hash changes itself. Nothing here may panic on input:
//! missing elements and failed APIs degrade to a message.

mod dom;
mod lessons;
mod widget;

use wasm_bindgen::prelude::*;

/// Mount the Lessons page into `index.html`'s `#lessons-app` and show what
/// the hash addresses. Called once by the main app after it instantiated
/// this module; a second call does nothing. Returns whether the page was
/// found (false: the document has no `#lessons-app`).
#[wasm_bindgen]
pub fn lessons_mount() -> bool {
    install_panic_hook();
    let Some(document) = dom::document() else {
        return false;
    };
    lessons::install(&document)
}

/// Report a panic in the console and in the lessons' message line instead of
/// dying silently. (A panic is a bug: the page is written not to panic.)
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = format!("QuadLab lessons internal error: {info}");
        web_sys::console::error_1(&message.clone().into());
        if let Some(document) = dom::document() {
            dom::set_text(&document, "lessons-message", &message);
        }
    }));
}
