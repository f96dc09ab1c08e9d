//! The Lessons area (`#/lessons`, `#/lessons/<slug>`): the list with
//! progress, one lesson with its live widgets and exercises, progress
//! export/import, and the preview of a local lesson file.
//!
//! Lesson HTML comes only from `quadlab_lab::lessons::render` (built in at
//! compile time, or rendered here for a preview), which escapes every text;
//! everything else is put in the page as text, never as HTML.

use super::{dom, widget};
use crate::lessons_data::{self, BuiltLesson, LESSONS};
use crate::page::LessonsPage;
use crate::progress::{PROGRESS_KEY, Progress};
use crate::widget_format::{parse_number, with_unit};
pub(super) use dom::el;
use quadlab_lab::lessons::render::{self, equations_text, parse_pairs};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, DragEvent, Element, Event, HtmlElement, HtmlInputElement};

/// The area's state.
struct Lessons {
    document: Document,
    progress: Progress,
}

type Shared = Rc<RefCell<Lessons>>;

thread_local! {
    static STATE: RefCell<Option<Shared>> = const { RefCell::new(None) };
}

/// Set up the Lessons area, if the page has one (and it is not set up yet).
/// Returns whether the page has it.
pub fn install(document: &Document) -> bool {
    if document.get_element_by_id("lessons-app").is_none() {
        return false;
    }
    if STATE.with(|s| s.borrow().is_some()) {
        return true;
    }
    let state = Rc::new(RefCell::new(Lessons {
        document: document.clone(),
        progress: load_progress(),
    }));
    STATE.with(|s| *s.borrow_mut() = Some(state.clone()));
    install_tools(&state);
    show(&state);
    if let Some(window) = dom::window() {
        let st = state.clone();
        dom::listen(&window, "hashchange", move |_: Event| show(&st));
    }
    true
}

/// The core's answer to exercise `index` (0-based) of built-in lesson
/// `slug`, through the same registry function the page's Check uses. A test
/// hook for the end-to-end tests.
#[wasm_bindgen]
pub fn lessons_exercise_answer(slug: &str, index: usize) -> Result<f64, JsValue> {
    lessons_data::exercise_answer(slug, index).map_err(|e| JsValue::from_str(&e))
}

fn load_progress() -> Progress {
    storage()
        .and_then(|s| s.get_item(PROGRESS_KEY).ok().flatten())
        .and_then(|text| match Progress::from_json(&text) {
            Ok(p) => Some(p),
            Err(e) => {
                dom::warn(&format!("QuadLab: ignoring stored lesson progress: {e}"));
                None
            }
        })
        .unwrap_or_default()
}

fn save_progress(progress: &Progress) {
    if let Some(storage) = storage() {
        let _ = storage.set_item(PROGRESS_KEY, &progress.to_json());
    }
}

fn storage() -> Option<web_sys::Storage> {
    dom::window()?.local_storage().ok()?
}

pub(super) fn append(parent: &Element, child: &Option<Element>) {
    if let Some(c) = child {
        let _ = parent.append_child(c);
    }
}

fn set_hidden(document: &Document, id: &str, hidden: bool) {
    if let Some(e) = dom::by_id::<HtmlElement>(document, id) {
        e.set_hidden(hidden);
    }
}

fn message(document: &Document, text: &str, error: bool) {
    if let Some(m) = document.get_element_by_id("lessons-message") {
        m.set_text_content(Some(text));
        m.set_class_name(if error {
            "lessons-message error"
        } else {
            "lessons-message"
        });
    }
}

/// Show what the hash addresses (when it is a lessons page).
fn show(state: &Shared) {
    let hash = dom::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    let Some(page) = LessonsPage::from_hash(&hash) else {
        return;
    };
    let document = state.borrow().document.clone();
    close_preview(&document);
    match page {
        LessonsPage::List => {
            set_hidden(&document, "lesson-missing", true);
            set_hidden(&document, "lesson-view", true);
            render_list(state);
            set_hidden(&document, "lesson-list", false);
        }
        LessonsPage::Lesson { slug, anchor } => match lessons_data::lesson(&slug) {
            Some(lesson) => {
                set_hidden(&document, "lesson-missing", true);
                set_hidden(&document, "lesson-list", true);
                show_lesson(state, lesson, anchor.as_deref());
            }
            None => {
                if let Some(m) = document.get_element_by_id("lesson-missing") {
                    let shown: String = slug.chars().take(60).collect();
                    m.set_text_content(Some(&format!(
                        "There is no lesson “{shown}”. Pick one from the list below."
                    )));
                }
                set_hidden(&document, "lesson-missing", false);
                set_hidden(&document, "lesson-view", true);
                render_list(state);
                set_hidden(&document, "lesson-list", false);
            }
        },
    }
}

fn render_list(state: &Shared) {
    let st = state.borrow();
    let document = &st.document;
    let Some(list) = document.get_element_by_id("lesson-list-items") else {
        return;
    };
    list.set_text_content(None);
    for lesson in LESSONS {
        let Some(item) = el(document, "li", "lesson-item", "") else {
            continue;
        };
        let _ = item.set_attribute("data-slug", lesson.slug);
        let heading = el(document, "p", "lesson-item-title", "");
        if let Some(h) = &heading {
            append(
                h,
                &el(
                    document,
                    "span",
                    "lesson-order",
                    &format!("{}. ", lesson.order),
                ),
            );
            if let Some(a) = el(document, "a", "", lesson.title) {
                let _ = a.set_attribute("href", &format!("#/lessons/{}", lesson.slug));
                append(h, &Some(a));
            }
            let eqs = equations_text(lesson.equations);
            if !eqs.is_empty() {
                append(h, &el(document, "span", "lesson-eqs", &format!(" — {eqs}")));
            }
        }
        append(&item, &heading);
        append(&item, &el(document, "p", "lesson-summary", lesson.summary));
        if !lesson.prerequisites.is_empty()
            && let Some(p) = el(document, "p", "lesson-prereqs", "Read first: ")
        {
            {
                for (i, slug) in lesson.prerequisites.iter().enumerate() {
                    if i > 0 {
                        append(&p, &el(document, "span", "", ", "));
                    }
                    let title = lessons_data::lesson(slug).map_or(*slug, |l| l.title);
                    if let Some(a) = el(document, "a", "", title) {
                        let _ = a.set_attribute("href", &format!("#/lessons/{slug}"));
                        append(&p, &Some(a));
                    }
                }
                append(&item, &Some(p));
            }
        }
        append(
            &item,
            &el(
                document,
                "p",
                "lesson-progress",
                &progress_text(&st.progress, lesson),
            ),
        );
        let _ = list.append_child(&item);
    }
}

fn progress_text(progress: &Progress, lesson: &BuiltLesson) -> String {
    let read = if progress.is_read(lesson.slug) {
        "✓ read"
    } else {
        "not read yet"
    };
    let total = lesson.exercises.len();
    if total == 0 {
        return read.to_owned();
    }
    let solved = progress.solved_count(lesson.slug, total);
    format!("{read} · exercises solved {solved}/{total}")
}

fn show_lesson(state: &Shared, lesson: &'static BuiltLesson, anchor: Option<&str>) {
    let document = state.borrow().document.clone();
    let Some(view) = document.get_element_by_id("lesson-view") else {
        return;
    };
    // Trusted: rendered at build time by lessons::render, which escapes all text.
    view.set_inner_html(lesson.html);
    if let Some(first) = view.query_selector("h1").ok().flatten() {
        let _ = first.set_attribute("tabindex", "-1");
    }
    set_hidden(&document, "lesson-view", false);
    document.set_title(&format!("{} — Lessons — QuadLab", lesson.title));
    mount(&document, &view, Some(lesson.slug));
    {
        let mut st = state.borrow_mut();
        if st.progress.mark_read(lesson.slug) {
            save_progress(&st.progress);
        }
    }
    if let Some(target) = anchor.and_then(|a| document.get_element_by_id(a)) {
        target.scroll_into_view();
    }
}

/// Mount the widgets and exercises inside `root`; `slug` is `None` for a
/// preview (whose solved exercises do not count as progress).
fn mount(document: &Document, root: &Element, slug: Option<&'static str>) {
    for holder in query(root, ".widget[data-widget]") {
        widget::mount(document, &holder);
    }
    for form in query(root, "form.exercise") {
        mount_exercise(&form, slug);
    }
}

pub(super) fn query(root: &Element, selector: &str) -> Vec<Element> {
    let Ok(list) = root.query_selector_all(selector) else {
        return Vec::new();
    };
    (0..list.length())
        .filter_map(|i| list.item(i))
        .filter_map(|n| n.dyn_into::<Element>().ok())
        .collect()
}

fn mount_exercise(form: &Element, slug: Option<&'static str>) {
    let f = form.clone();
    dom::listen(form, "submit", move |e: Event| {
        e.prevent_default();
        check_exercise(&f, slug);
    });
}

fn check_exercise(form: &Element, slug: Option<&'static str>) {
    let attr = |k: &str| form.get_attribute(k).unwrap_or_default();
    let result = query(form, ".exercise-result").into_iter().next();
    let hint = query(form, ".exercise-hint")
        .into_iter()
        .next()
        .and_then(|h| h.dyn_into::<HtmlElement>().ok());
    let given = query(form, "input[name=answer]")
        .into_iter()
        .next()
        .and_then(|i| i.dyn_into::<HtmlInputElement>().ok())
        .map(|i| i.value())
        .unwrap_or_default();
    let say = |text: &str, class: &str| {
        if let Some(r) = &result {
            r.set_text_content(Some(text));
            r.set_class_name(&format!("exercise-result {class}"));
        }
    };
    let unit = query(form, ".exercise-answer .unit")
        .into_iter()
        .next()
        .and_then(|u| u.text_content())
        .unwrap_or_else(|| "1".to_owned());
    let Some(given) = parse_number(&given) else {
        say("Enter a number, e.g. 0.25 or 1.2e-3.", "invalid");
        return;
    };
    let inputs: Vec<(String, f64)> = parse_pairs(&attr("data-inputs"))
        .into_iter()
        .filter_map(|(k, v)| Some((k, parse_number(&v)?)))
        .collect();
    let tolerance = parse_number(&attr("data-tolerance")).unwrap_or(0.0);
    let right = match render::exercise_answer(&attr("data-function"), &inputs, &attr("data-answer"))
    {
        Ok(v) => v,
        Err(e) => {
            say(&format!("This exercise cannot be checked: {e}"), "invalid");
            return;
        }
    };
    if render::answer_accepted(given, right, tolerance) {
        say(
            &format!(
                "✓ Right: {} is within ±{} of the core's {}.",
                with_unit(given, &unit),
                with_unit(tolerance, &unit),
                with_unit(right, &unit)
            ),
            "right",
        );
        if let Some(h) = &hint {
            h.set_hidden(true);
        }
        let index = attr("data-index").parse::<u32>().ok();
        if let (Some(slug), Some(index)) = (slug, index) {
            with_state(|st| {
                if st.progress.mark_solved(slug, index) {
                    save_progress(&st.progress);
                }
            });
        }
    } else {
        say(
            &format!(
                "✗ Not quite: {} is off by more than ±{}. Try again.",
                with_unit(given, &unit),
                with_unit(tolerance, &unit)
            ),
            "wrong",
        );
        if let Some(h) = &hint {
            h.set_hidden(false);
        }
    }
}

fn with_state(f: impl FnOnce(&mut Lessons)) {
    if let Some(state) = STATE.with(|s| s.borrow().clone())
        && let Ok(mut st) = state.try_borrow_mut()
    {
        f(&mut st);
    }
}

fn install_tools(state: &Shared) {
    let document = state.borrow().document.clone();
    if let Some(button) = document.get_element_by_id("progress-export") {
        let st = state.clone();
        dom::listen(&button, "click", move |_: Event| {
            let text = st.borrow().progress.to_json();
            let doc = st.borrow().document.clone();
            match dom::download_text(&doc, "quadlab-progress.json", "application/json", &text) {
                Ok(()) => message(&doc, "Progress exported to quadlab-progress.json.", false),
                Err(e) => message(&doc, &format!("Export failed: {e}"), true),
            }
        });
    }
    if let Some(input) = dom::by_id::<HtmlInputElement>(&document, "progress-import") {
        let st = state.clone();
        let inp = input.clone();
        dom::listen(&input, "change", move |_: Event| {
            let Some(file) = inp.files().and_then(|f| f.get(0)) else {
                return;
            };
            inp.set_value("");
            let st = st.clone();
            read_file(file, move |_name, text| import_progress(&st, &text));
        });
    }
    if let Some(input) = dom::by_id::<HtmlInputElement>(&document, "lesson-file") {
        let inp = input.clone();
        let doc = document.clone();
        dom::listen(&input, "change", move |_: Event| {
            let Some(file) = inp.files().and_then(|f| f.get(0)) else {
                return;
            };
            inp.set_value("");
            let doc = doc.clone();
            read_file(file, move |name, text| preview(&doc, &name, &text));
        });
    }
    if let Some(zone) = document.get_element_by_id("lesson-drop") {
        for kind in ["dragenter", "dragover"] {
            let z = zone.clone();
            dom::listen(&zone, kind, move |e: DragEvent| {
                e.prevent_default();
                let _ = z.class_list().add_1("dragging");
            });
        }
        let z = zone.clone();
        dom::listen(&zone, "dragleave", move |_: DragEvent| {
            let _ = z.class_list().remove_1("dragging");
        });
        let z = zone.clone();
        let doc = document.clone();
        dom::listen(&zone, "drop", move |e: DragEvent| {
            e.prevent_default();
            let _ = z.class_list().remove_1("dragging");
            let Some(file) = e
                .data_transfer()
                .and_then(|d| d.files())
                .and_then(|f| f.get(0))
            else {
                message(&doc, "Drop a lesson file (.md) here.", true);
                return;
            };
            let doc = doc.clone();
            read_file(file, move |name, text| preview(&doc, &name, &text));
        });
    }
    if let Some(button) = document.get_element_by_id("lesson-preview-close") {
        let st = state.clone();
        dom::listen(&button, "click", move |_: Event| show_after_preview(&st));
    }
}

/// The largest lesson file the preview reads [bytes].
const MAX_LESSON_BYTES: f64 = 1024.0 * 1024.0;

fn read_file(file: web_sys::File, then: impl FnOnce(String, String) + 'static) {
    let name = file.name();
    let Some(document) = dom::document() else {
        return;
    };
    if file.size() > MAX_LESSON_BYTES {
        message(
            &document,
            &format!("{name} is larger than 1 MiB; not read."),
            true,
        );
        return;
    }
    wasm_bindgen_futures::spawn_local(async move {
        match wasm_bindgen_futures::JsFuture::from(file.text()).await {
            Ok(text) => then(name, text.as_string().unwrap_or_default()),
            Err(_) => message(&document, &format!("Could not read {name}."), true),
        }
    });
}

fn import_progress(state: &Shared, text: &str) {
    let document = state.borrow().document.clone();
    match Progress::from_json(text) {
        Ok(progress) => {
            save_progress(&progress);
            state.borrow_mut().progress = progress;
            render_list(state);
            message(&document, "Progress imported.", false);
        }
        Err(e) => message(
            &document,
            &format!("Import failed, nothing changed: {e}"),
            true,
        ),
    }
}

/// The preview worker's script (trunk `data-type="worker"` with a loader shim).
const PREVIEW_WORKER: &str = "./quadlab-preview_loader.js";

thread_local! {
    /// The preview worker, started at the first preview.
    static WORKER: RefCell<Option<web_sys::Worker>> = const { RefCell::new(None) };
    /// The name of the file being previewed.
    static PREVIEW_NAME: RefCell<String> = const { RefCell::new(String::new()) };
    /// Whether the worker has said it is ready; until then the latest
    /// request waits here.
    static WORKER_READY: RefCell<bool> = const { RefCell::new(false) };
    static PENDING: RefCell<Option<js_sys::Object>> = const { RefCell::new(None) };
}

/// Preview a local lesson file: the preview worker renders it (so the parser
/// and math-core load only now), then its problems are listed above it.
fn preview(document: &Document, name: &str, text: &str) {
    let name: String = name.chars().take(120).collect();
    let worker = WORKER.with(|w| {
        let mut w = w.borrow_mut();
        if w.is_none() {
            *w = start_worker(document);
        }
        w.clone()
    });
    let Some(worker) = worker else {
        message(
            document,
            "The preview could not start (no web worker).",
            true,
        );
        return;
    };
    PREVIEW_NAME.with(|n| *n.borrow_mut() = name.clone());
    let request = js_sys::Object::new();
    let set = |k: &str, v: &str| {
        let _ = js_sys::Reflect::set(&request, &JsValue::from_str(k), &JsValue::from_str(v));
    };
    set("name", &name);
    set("text", text);
    set("index", &lessons_data::index().to_wire());
    message(document, &format!("Rendering {name}…"), false);
    if WORKER_READY.with(|r| *r.borrow()) {
        if worker.post_message(&request).is_err() {
            message(document, "The preview could not start.", true);
        }
    } else {
        PENDING.with(|p| *p.borrow_mut() = Some(request));
    }
}

fn start_worker(document: &Document) -> Option<web_sys::Worker> {
    let worker = web_sys::Worker::new(PREVIEW_WORKER).ok()?;
    let doc = document.clone();
    let on_message =
        Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |e: web_sys::MessageEvent| {
            let data = e.data();
            let field = |k: &str| js_sys::Reflect::get(&data, &JsValue::from_str(k)).ok();
            if field("ready").and_then(|v| v.as_bool()) == Some(true) {
                WORKER_READY.with(|r| *r.borrow_mut() = true);
                let pending = PENDING.with(|p| p.borrow_mut().take());
                let worker = WORKER.with(|w| w.borrow().clone());
                if let (Some(request), Some(worker)) = (pending, worker)
                    && worker.post_message(&request).is_err()
                {
                    message(&doc, "The preview could not start.", true);
                }
                return;
            }
            let html = field("html")
                .and_then(|v| v.as_string())
                .unwrap_or_default();
            let diagnostics: Vec<String> = field("diagnostics")
                .filter(js_sys::Array::is_array)
                .map(|v| {
                    js_sys::Array::from(&v)
                        .iter()
                        .filter_map(|d| d.as_string())
                        .collect()
                })
                .unwrap_or_default();
            let name = PREVIEW_NAME.with(|n| n.borrow().clone());
            show_preview(&doc, &name, &html, &diagnostics);
        });
    worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
    on_message.forget();
    let doc = document.clone();
    let on_error = Closure::<dyn FnMut(Event)>::new(move |_: Event| {
        message(&doc, "The preview failed to load its renderer.", true);
    });
    worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
    on_error.forget();
    Some(worker)
}

fn show_preview(document: &Document, name: &str, html: &str, diagnostics: &[String]) {
    let Some(holder) = document.get_element_by_id("lesson-preview-body") else {
        return;
    };
    if let Some(title) = document.get_element_by_id("lesson-preview-title") {
        title.set_text_content(Some(&format!("Preview of {name}")));
    }
    if let Some(list) = document.get_element_by_id("lesson-preview-problems") {
        list.set_text_content(None);
        for d in diagnostics {
            append(&list, &el(document, "li", "", d));
        }
        if let Ok(list) = list.dyn_into::<HtmlElement>() {
            list.set_hidden(diagnostics.is_empty());
        }
    }
    let summary = match diagnostics.len() {
        0 => "No problems: this lesson passes `quadlab lessons check`.".to_owned(),
        1 => "1 problem (the same as `quadlab lessons check` reports):".to_owned(),
        n => format!("{n} problems (the same as `quadlab lessons check` reports):"),
    };
    if let Some(s) = document.get_element_by_id("lesson-preview-summary") {
        s.set_text_content(Some(&summary));
        s.set_class_name(if diagnostics.is_empty() {
            "ok"
        } else {
            "error"
        });
    }
    // Safe: the worker's lessons::render escapes every text of the (untrusted) file.
    holder.set_inner_html(html);
    mount(document, &holder, None);
    set_hidden(document, "lesson-view", true);
    set_hidden(document, "lesson-list", true);
    set_hidden(document, "lesson-missing", true);
    set_hidden(document, "lesson-preview", false);
    message(document, &format!("Previewing {name}."), false);
    if let Some(h) = dom::by_id::<HtmlElement>(document, "lesson-preview-title") {
        let _ = h.focus();
    }
}

fn close_preview(document: &Document) {
    set_hidden(document, "lesson-preview", true);
    if let Some(holder) = document.get_element_by_id("lesson-preview-body") {
        holder.set_text_content(None);
    }
}

fn show_after_preview(state: &Shared) {
    let document = state.borrow().document.clone();
    close_preview(&document);
    message(&document, "", false);
    show(state);
}
