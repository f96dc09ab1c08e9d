//! "Mirror to a virtual twin": the checkbox, and the [`Twin`] (pure, in
//! `devtwin`) that hears every byte the page sends to a connected board.
//! The twin's telemetry is in [`Mirror::trace`], stamped with the page
//! clock, for the live plots to overlay on the board's.

use super::{ConnectionKind, Page, dom, now_ms};
use crate::devtwin::{Twin, TwinTrace};
use crate::devview;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Element, HtmlInputElement};

/// The twin of the board and its checkbox.
#[derive(Default)]
pub struct Mirror {
    checkbox: Option<HtmlInputElement>,
    info: Option<Element>,
    /// The twin of this or the last connection (its trace stays readable
    /// after the board is gone, until the next Connect).
    twin: Option<Twin>,
    running: bool,
    error: Option<String>,
    /// +1 per twin started or dropped, so that the plots know their
    /// overlay is of an earlier twin.
    generation: u64,
}

impl Mirror {
    /// The checkbox, after the Connection group's buttons.
    pub fn build(doc: &Document) -> Mirror {
        let mut m = Mirror::default();
        let Some(row) = doc
            .get_element_by_id("device-disconnect")
            .and_then(|b| b.parent_element())
        else {
            return m;
        };
        let (Some(label), Some(info)) = (
            dom::el(doc, "label", "device-field", ""),
            dom::el(doc, "span", "device-answer", ""),
        ) else {
            return m;
        };
        let Some(Ok(cb)) = doc
            .create_element("input")
            .ok()
            .map(|e| e.dyn_into::<HtmlInputElement>())
        else {
            return m;
        };
        cb.set_type("checkbox");
        cb.set_id("device-twin");
        cb.set_title("With a board connected, every command also goes to a virtual quadcopter in this page, whose telemetry the plots overlay.");
        let _ = label.append_child(&cb);
        if let Some(text) = dom::el(doc, "span", "", "Mirror to a virtual twin") {
            let _ = label.append_child(&text);
        }
        info.set_id("device-twin-info");
        let _ = row.append_child(&label);
        let _ = row.append_child(&info);
        m.checkbox = Some(cb);
        m.info = Some(info);
        m
    }

    fn wanted(&self) -> bool {
        self.checkbox.as_ref().is_some_and(|c| c.checked())
    }

    fn start(&mut self, twin: Result<Twin, String>) {
        self.generation += 1;
        match twin {
            Ok(t) => {
                self.twin = Some(t);
                self.running = true;
                self.error = None;
            }
            Err(e) => {
                self.running = false;
                self.error = Some(e);
            }
        }
    }

    /// Bytes the page sent to the board at page time `now_s` [s].
    pub fn mirror(&mut self, now_s: f64, bytes: &[u8]) {
        if self.running
            && let Some(t) = &mut self.twin
        {
            t.push_bytes(now_s, bytes);
        }
    }

    /// Step the twin to page time `now_s` [s].
    pub fn poll(&mut self, now_s: f64) {
        if self.running
            && let Some(t) = &mut self.twin
        {
            t.poll(now_s);
        }
    }

    /// The board is gone: the twin stops (its trace stays).
    pub fn stop(&mut self) {
        self.running = false;
    }

    /// The twin's telemetry (of this connection, or of the last one).
    pub fn trace(&self) -> Option<&TwinTrace> {
        self.twin.as_ref().map(Twin::trace)
    }

    /// Which twin [`Mirror::trace`] is of (it changes with every new twin).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Whether the plots overlay the twin's trace: the box is ticked and
    /// there is a twin (running, or kept from the board just unplugged).
    pub fn overlaid(&self) -> bool {
        self.wanted() && self.twin.is_some()
    }

    /// The line beside the checkbox.
    pub fn render(&self) {
        let Some(info) = &self.info else {
            return;
        };
        let text = match (&self.error, &self.twin) {
            (Some(e), _) => format!("Twin failed: {e}"),
            (None, Some(t)) if self.running => match t.trace().latest() {
                Some(s) => format!(
                    "Twin: {} frames · {} · mode {}",
                    t.trace().total(),
                    if s.telemetry.armed {
                        "ARMED"
                    } else {
                        "not armed"
                    },
                    devview::mode_label(s.telemetry.mode)
                ),
                None => "Twin: starting…".to_owned(),
            },
            _ if self.wanted() => "Twin: runs beside a board on USB serial.".to_owned(),
            _ => String::new(),
        };
        info.set_text_content(Some(&text));
    }
}

/// A new connection: with the box ticked and a board on USB serial, a
/// fresh twin that hears the handshake from the start.
pub fn attach(p: &mut Page, now_s: f64, kind: ConnectionKind) {
    p.twin.running = false;
    if p.twin.twin.take().is_some() {
        p.twin.generation += 1;
    }
    if kind == ConnectionKind::Serial && p.twin.wanted() {
        p.twin.start(Twin::new(now_s).map_err(|e| e.to_string()));
    }
}

/// The checkbox: ticked mid-session, a twin joins (handshaking by itself,
/// with the board's last read-back parameters; it starts disarmed);
/// unticked, it stops.
pub fn install(page: &Rc<RefCell<Page>>) {
    let Some(cb) = page.borrow().twin.checkbox.clone() else {
        return;
    };
    let p = page.clone();
    dom::listen(&cb, "change", move |_: web_sys::Event| {
        let Ok(mut p) = p.try_borrow_mut() else {
            return;
        };
        let board = p.kind_connected == Some(ConnectionKind::Serial);
        if !p.twin.wanted() {
            p.twin.stop();
        } else if board && !p.twin.running {
            let now_s = now_ms() / 1000.0;
            let twin = Twin::joining(now_s, p.read_back.as_ref()).map_err(|e| e.to_string());
            p.twin.start(twin);
        }
        p.twin.render();
        super::live::feed_twin(&mut p);
    });
}

/// Test hook: the twin as the page sees it.
#[wasm_bindgen]
pub fn device_twin() -> Result<js_sys::Object, JsValue> {
    super::with_page(|p| {
        let o = super::HookObject::new();
        o.set("running", p.twin.running);
        if let Some(e) = &p.twin.error {
            o.set("error", e.as_str());
        }
        if let Some(t) = &p.twin.twin {
            o.set("samples", t.trace().total() as f64);
            let a = t.answers();
            o.set("acks", a.acks as f64);
            o.set("nacks", a.nacks as f64);
            o.set("versions", a.versions as f64);
            o.set("roll_rad", t.state().state.euler.x);
            if let Some(s) = t.trace().latest() {
                o.set("received_s", s.received_s);
                o.telemetry(&s.telemetry);
            }
        }
        Ok(o.into())
    })
}

/// Test hook: the twin's telemetry after the first `seen` samples, as
/// `[received_s, phi_rad, phi_ref_rad, u1..u4 %]` rows (what the plots
/// overlay).
#[wasm_bindgen]
pub fn device_twin_trace(seen: f64) -> Result<js_sys::Array, JsValue> {
    super::with_page(|p| twin_rows(p, seen))
}

fn twin_rows(p: &Page, seen: f64) -> Result<js_sys::Array, JsValue> {
    let rows = js_sys::Array::new();
    let seen = if seen.is_finite() && seen > 0.0 {
        seen as u64
    } else {
        0
    };
    if let Some(trace) = p.twin.trace() {
        for s in trace.since(seen) {
            let t = &s.telemetry;
            let row = js_sys::Array::new();
            row.push(&s.received_s.into());
            row.push(&t.euler_rad[0].into());
            row.push(&t.reference_roll_rad.into());
            for m in t.motors_pct {
                row.push(&m.into());
            }
            rows.push(&row);
        }
    }
    Ok(rows)
}
