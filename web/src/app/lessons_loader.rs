//! Loads the Lessons page (crate `quadlab-lessons`, its own wasm module) on
//! the first `#/lessons…` route, so the simulator's first load carries none
//! of it. While it loads the section says "Loading lessons…"; if it fails,
//! the section says why and offers a retry, never a blank page. Once loaded,
//! the module's exports are `window.quadlabLessons` and the module follows
//! hash changes itself.

use super::{dom, router};
use crate::route::Route;
use std::cell::Cell;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Event, HtmlElement};

/// The Lessons module's script and binary (trunk `data-type="worker"`
/// outputs, not hashed), relative to the page.
pub const LESSONS_SCRIPT: &str = "./quadlab-lessons.js";
/// See [`LESSONS_SCRIPT`].
pub const LESSONS_WASM: &str = "./quadlab-lessons_bg.wasm";

#[wasm_bindgen(module = "/src/app/lessons_loader.js")]
extern "C" {
    #[wasm_bindgen(catch)]
    fn quadlab_load_lessons(script_url: &str, wasm_url: &str) -> Result<js_sys::Promise, JsValue>;
}

/// Where the Lessons module is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    NotLoaded,
    Loading,
    Loaded,
}

thread_local! {
    static STATE: Cell<State> = const { Cell::new(State::NotLoaded) };
}

/// Load the Lessons module now if the page opens on `#/lessons…`, or at the
/// first hash change to it; wire the retry button.
pub fn install(document: &Document) {
    if document.get_element_by_id("lessons-app").is_none() {
        return;
    }
    if let Some(button) = document.get_element_by_id("lessons-retry") {
        let doc = document.clone();
        dom::listen(&button, "click", move |_: Event| load(&doc));
    }
    load_if_lessons(document);
    let Some(window) = dom::window() else {
        return;
    };
    let doc = document.clone();
    dom::listen(&window, "hashchange", move |_: Event| load_if_lessons(&doc));
}

fn load_if_lessons(document: &Document) {
    if router::current() == Route::Lessons && STATE.with(Cell::get) == State::NotLoaded {
        load(document);
    }
}

fn load(document: &Document) {
    if STATE.with(Cell::get) != State::NotLoaded {
        return;
    }
    STATE.with(|s| s.set(State::Loading));
    status(document, "Loading lessons…", false);
    let promise = match quadlab_load_lessons(LESSONS_SCRIPT, LESSONS_WASM) {
        Ok(p) => p,
        Err(e) => {
            failed(document, &e);
            return;
        }
    };
    let doc = document.clone();
    wasm_bindgen_futures::spawn_local(async move {
        match wasm_bindgen_futures::JsFuture::from(promise).await {
            Ok(exports) => match mount(&exports) {
                Ok(()) => {
                    STATE.with(|s| s.set(State::Loaded));
                    status(&doc, "", false);
                    show_app(&doc, true);
                }
                Err(e) => failed(&doc, &e),
            },
            Err(e) => failed(&doc, &e),
        }
    });
}

/// Publish the module's exports as `window.quadlabLessons` and call its
/// `lessons_mount`.
fn mount(exports: &JsValue) -> Result<(), JsValue> {
    if let Some(window) = dom::window() {
        js_sys::Reflect::set(&window, &"quadlabLessons".into(), exports)?;
    }
    let mount = js_sys::Reflect::get(exports, &"lessons_mount".into())?
        .dyn_into::<js_sys::Function>()
        .map_err(|_| JsValue::from_str("the lessons module has no lessons_mount"))?;
    match mount.call0(exports)?.as_bool() {
        Some(true) => Ok(()),
        _ => Err(JsValue::from_str(
            "the lessons module found no page to mount",
        )),
    }
}

fn failed(document: &Document, error: &JsValue) {
    STATE.with(|s| s.set(State::NotLoaded));
    let reason = error
        .dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .or_else(|| error.as_string())
        .unwrap_or_else(|| "unknown error".to_owned());
    dom::warn(&format!("QuadLab: the lessons did not load: {reason}"));
    // As text, never HTML.
    status(
        document,
        &format!("The lessons could not load ({reason}). Check the connection and retry."),
        true,
    );
    show_app(document, false);
}

/// The section's loading line and its retry button.
fn status(document: &Document, text: &str, error: bool) {
    if let Some(line) = dom::by_id::<HtmlElement>(document, "lessons-loading") {
        line.set_text_content(Some(text));
        line.set_hidden(text.is_empty());
        line.set_class_name(if error {
            "lessons-loading error"
        } else {
            "lessons-loading"
        });
    }
    if let Some(retry) = dom::by_id::<HtmlElement>(document, "lessons-retry") {
        retry.set_hidden(!error);
    }
}

fn show_app(document: &Document, shown: bool) {
    if let Some(app) = dom::by_id::<HtmlElement>(document, "lessons-app") {
        app.set_hidden(!shown);
    }
}
