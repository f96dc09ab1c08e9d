//! Small, panic-free DOM helpers, shared by the app (`quadlab-web`) and the
//! Lessons page module (`quadlab-lessons`), which must not link each other.
//! Browser only: on other targets the crate is empty.

#![cfg(target_arch = "wasm32")]

use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Element, Window};

/// The window, if this is a window context.
pub fn window() -> Option<Window> {
    web_sys::window()
}

/// The document, if there is one.
pub fn document() -> Option<Document> {
    window()?.document()
}

/// Set the text of the element with `id`, if it exists. Text, never HTML.
pub fn set_text(document: &Document, id: &str, text: &str) {
    if let Some(el) = document.get_element_by_id(id) {
        el.set_text_content(Some(text));
    }
}

/// The element with `id`, cast to `T`.
pub fn by_id<T: JsCast>(document: &Document, id: &str) -> Option<T> {
    document.get_element_by_id(id)?.dyn_into::<T>().ok()
}

/// Every element matching `selector`.
pub fn query_all(document: &Document, selector: &str) -> Vec<Element> {
    let Ok(list) = document.query_selector_all(selector) else {
        return Vec::new();
    };
    (0..list.length())
        .filter_map(|i| list.item(i))
        .filter_map(|n| n.dyn_into::<Element>().ok())
        .collect()
}

/// Add an event listener that lives as long as the page.
pub fn listen<E: wasm_bindgen::convert::FromWasmAbi + 'static>(
    target: &web_sys::EventTarget,
    event: &str,
    handler: impl FnMut(E) + 'static,
) {
    let closure = Closure::<dyn FnMut(E)>::new(handler);
    // Listener registration only fails for invalid targets; nothing to recover.
    let _ = target.add_event_listener_with_callback(event, closure.as_ref().unchecked_ref());
    closure.forget();
}

/// A new element with a class and text content (never HTML); an empty
/// `class` or `text` is left unset.
pub fn el(document: &Document, tag: &str, class: &str, text: &str) -> Option<Element> {
    let e = document.create_element(tag).ok()?;
    if !class.is_empty() {
        e.set_class_name(class);
    }
    if !text.is_empty() {
        e.set_text_content(Some(text));
    }
    Some(e)
}

/// The SVG namespace.
pub const SVG_NS: &str = "http://www.w3.org/2000/svg";

/// A new SVG element with these attributes (values set as attribute text).
pub fn svg(document: &Document, tag: &str, attrs: &[(&str, String)]) -> Option<Element> {
    let e = document.create_element_ns(Some(SVG_NS), tag).ok()?;
    for (k, v) in attrs {
        let _ = e.set_attribute(k, v);
    }
    Some(e)
}

/// Wait `ms` milliseconds on the browser's event loop (so callbacks, GPU
/// ones included, can run); returns at once outside a window.
pub async fn sleep_ms(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _reject| {
        let scheduled = window().is_some_and(|window| {
            window
                .set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms)
                .is_ok()
        });
        if !scheduled {
            let _ = resolve.call0(&JsValue::UNDEFINED);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}

/// How long a download's object URL is kept before it is revoked [ms]:
/// revoking at once can cancel the download in some browsers.
const DOWNLOAD_URL_LIFETIME_MS: i32 = 10_000;

/// Offer `text` as a file download named `name`, of type `mime`.
pub fn download_text(
    document: &Document,
    name: &str,
    mime: &str,
    text: &str,
) -> Result<(), String> {
    let parts = js_sys::Array::of1(&JsValue::from_str(text));
    let bag = web_sys::BlobPropertyBag::new();
    bag.set_type(mime);
    let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &bag)
        .map_err(|_| "the browser refused to create the file".to_owned())?;
    download_blob(document, name, &blob)
}

/// Offer `blob` as a file download named `name`; the object URL is revoked
/// after [`DOWNLOAD_URL_LIFETIME_MS`].
pub fn download_blob(document: &Document, name: &str, blob: &web_sys::Blob) -> Result<(), String> {
    let url = web_sys::Url::create_object_url_with_blob(blob)
        .map_err(|_| "the browser refused a download address".to_owned())?;
    let a = document
        .create_element("a")
        .ok()
        .and_then(|a| a.dyn_into::<web_sys::HtmlAnchorElement>().ok())
        .ok_or_else(|| "the browser refused a download link".to_owned())?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    match window() {
        Some(window) => {
            let revoke = Closure::once_into_js(move || {
                let _ = web_sys::Url::revoke_object_url(&url);
            });
            let _ = window.set_timeout_with_callback_and_timeout_and_arguments_0(
                revoke.unchecked_ref(),
                DOWNLOAD_URL_LIFETIME_MS,
            );
        }
        None => {
            let _ = web_sys::Url::revoke_object_url(&url);
        }
    }
    Ok(())
}

/// Log a warning to the console.
pub fn warn(message: &str) {
    web_sys::console::warn_1(&JsValue::from_str(message));
}

/// A `performance.mark(name)` (the benchmarks read the page's start-up
/// steps from them); nothing when the page has no `performance`.
pub fn mark(name: &str) {
    if let Some(perf) = window().and_then(|w| w.performance()) {
        let _ = perf.mark(name);
    }
}

/// `performance.now()` [ms since navigation], 0 without a clock.
pub fn now_ms() -> f64 {
    window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}
