//! The lesson preview's renderer, run as a dedicated web worker (trunk
//! `data-type="worker"`), so that the Markdown parser and math-core are
//! downloaded only when a student previews a lesson file, never with the
//! simulator's first load.
//!
//! Once loaded it posts `{ ready: true }` (messages sent before that are
//! lost, so the app waits for it). Message in: `{ name, text, index }` (`index`: [`LessonIndex::to_wire`] of
//! the built-in lessons). Message out: `{ html, diagnostics }`, where `html`
//! is `lessons::render`'s escaped HTML and `diagnostics` the checker's
//! `file:line:col: message` lines.

#[cfg(target_arch = "wasm32")]
mod worker {
    use js_sys::{Array, Object, Reflect};
    use quadlab_lab::lessons::render::{LessonIndex, LinkStyle, render_lesson};
    use wasm_bindgen::JsCast;
    use wasm_bindgen::prelude::*;
    use web_sys::{DedicatedWorkerGlobalScope, MessageEvent};

    /// Runs when the worker loads the module: answer every message.
    #[wasm_bindgen(start)]
    pub fn start() {
        let Ok(scope) = js_sys::global().dyn_into::<DedicatedWorkerGlobalScope>() else {
            return; // not a worker (e.g. a test harness)
        };
        let reply_to = scope.clone();
        let handler = Closure::<dyn FnMut(MessageEvent)>::new(move |e: MessageEvent| {
            let data = e.data();
            let get = |k: &str| {
                Reflect::get(&data, &JsValue::from_str(k))
                    .ok()
                    .and_then(|v| v.as_string())
                    .unwrap_or_default()
            };
            let index = LessonIndex::from_wire(&get("index"), LinkStyle::App);
            let rendered = render_lesson(&get("name"), &get("text"), &index);
            let diagnostics = Array::new();
            for d in &rendered.diagnostics {
                diagnostics.push(&JsValue::from_str(&d.to_string()));
            }
            let out = Object::new();
            let _ = Reflect::set(&out, &"html".into(), &JsValue::from_str(&rendered.html));
            let _ = Reflect::set(&out, &"diagnostics".into(), &diagnostics);
            let _ = reply_to.post_message(&out);
        });
        scope.set_onmessage(Some(handler.as_ref().unchecked_ref()));
        handler.forget();
        let ready = Object::new();
        let _ = Reflect::set(&ready, &"ready".into(), &JsValue::TRUE);
        let _ = scope.post_message(&ready);
    }
}
