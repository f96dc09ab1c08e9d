//! Hash routing between the three areas of `index.html`.

use super::dom;
use crate::route::Route;
use web_sys::{Document, HashChangeEvent, HtmlElement};

/// Show the route of the current hash, and follow hash changes.
pub fn install(document: &Document) {
    apply(document, false);
    let Some(window) = dom::window() else {
        return;
    };
    let doc = document.clone();
    dom::listen(&window, "hashchange", move |_: HashChangeEvent| {
        apply(&doc, true);
    });
}

/// The route currently shown.
pub fn current() -> Route {
    let hash = dom::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    Route::from_hash(&hash).unwrap_or(Route::Sim)
}

fn apply(document: &Document, move_focus: bool) {
    let hash = dom::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    let route = match Route::from_hash(&hash) {
        Ok(route) => route,
        Err(unknown) => {
            // The text is only logged (never put into the page as HTML).
            dom::warn(&format!(
                "QuadLab: unknown page '{unknown}', showing the simulator"
            ));
            Route::Sim
        }
    };
    for section in dom::query_all(document, "[data-route]") {
        let shown = section.get_attribute("data-route").as_deref() == Some(route.slug());
        if let Ok(section) = wasm_bindgen::JsCast::dyn_into::<HtmlElement>(section) {
            section.set_hidden(!shown);
        }
    }
    for link in dom::query_all(document, "[data-route-link]") {
        let here = link.get_attribute("data-route-link").as_deref() == Some(route.slug());
        let _ = if here {
            link.set_attribute("aria-current", "page")
        } else {
            link.remove_attribute("aria-current")
        };
    }
    document.set_title(&format!("{} — QuadLab", route.title()));
    if move_focus {
        // Screen readers and keyboard users land on the new area's heading.
        let heading = format!("{}-title", route.slug());
        if let Some(h) = dom::by_id::<HtmlElement>(document, &heading) {
            let _ = h.focus();
        }
    }
}
