//! The browser app: a thin shell that wires the DOM of `index.html` to the
//! router, the status line, the Simulator and the Device page (each driving
//! its plots and 3D view from its one frame loop, `frame_loop`). Nothing here may panic on input:
//! missing elements and failed APIs degrade to a message.

mod bench;
mod device;
mod dom;
mod frame_loop;
mod lessons_loader;
mod plots;
mod router;
mod scene_widget;
mod sim;
mod view3d;

use wasm_bindgen::prelude::*;

/// Entry point, run when the wasm module is instantiated.
///
/// It also runs inside the wasm test harness, where the page has none of the
/// app's elements: every step then finds nothing to do and returns.
#[wasm_bindgen(start)]
pub fn start() {
    install_panic_hook();
    dom::mark("quadlab-wasm-start");
    let Some(document) = dom::document() else {
        return;
    };
    if document.get_element_by_id("main").is_none() {
        return; // not the app page (e.g. the wasm test harness)
    }
    dom::set_text(
        &document,
        "status-version",
        &format!("QuadLab v{}", quadlab_core::VERSION),
    );
    router::install(&document);
    lessons_loader::install(&document);
    sim::start(&document);
    dom::mark("quadlab-sim-started");
    device::start(&document);
    dom::mark("quadlab-app-started");
}

/// Report a panic in the console and in the status line instead of dying
/// silently. (A panic is a bug: the app is written not to panic on input.)
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = format!("QuadLab internal error: {info}");
        web_sys::console::error_1(&message.clone().into());
        if let Some(document) = dom::document() {
            dom::set_text(&document, "status-backend", &message);
        }
    }));
}
