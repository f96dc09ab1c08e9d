//! Live manual mode: a "Live" checkbox beside "Update"; ticked, the motor
//! sliders and fields send as they change, rate-limited, and only while
//! the vehicle is armed in manual mode (the rules are `devmanual`'s).

use super::{Page, Target, dom, now_ms};
use crate::devmanual::{LiveManual, live_blocked};
use crate::devview;
use quadlab_core::flight::ground::LinkState;
use quadlab_core::flight::protocol::Command;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Element, HtmlInputElement};

/// The checkbox and the rate limiter.
#[derive(Default)]
pub struct Live {
    checkbox: Option<HtmlInputElement>,
    info: Option<Element>,
    limiter: LiveManual,
    /// Live commands sent since the page opened.
    sent: u64,
}

impl Live {
    /// The checkbox, after the Update button.
    pub fn build(doc: &Document) -> Live {
        let mut live = Live::default();
        let Some(update) = doc.get_element_by_id("device-update") else {
            return live;
        };
        let (Some(label), Some(info)) = (
            dom::el(doc, "label", "device-field", ""),
            dom::el(doc, "span", "device-answer", ""),
        ) else {
            return live;
        };
        let Some(Ok(cb)) = doc
            .create_element("input")
            .ok()
            .map(|e| e.dyn_into::<HtmlInputElement>())
        else {
            return live;
        };
        cb.set_type("checkbox");
        cb.set_id("device-live");
        let _ = label.append_child(&cb);
        if let Some(text) = dom::el(doc, "span", "", "Live (send as the sliders move)") {
            let _ = label.append_child(&text);
        }
        info.set_id("device-live-info");
        let _ = update.after_with_node_2(&label, &info);
        live.checkbox = Some(cb);
        live.info = Some(info);
        live
    }

    fn ticked(&self) -> bool {
        self.checkbox.as_ref().is_some_and(|c| c.checked())
    }

    /// Forget what was offered (a new connection).
    pub fn clear(&mut self) {
        self.limiter.clear();
    }
}

/// The four motor fields [%], if every one is valid.
fn motor_fields(p: &Page) -> Option<[u8; 4]> {
    let mut pct = [0u8; 4];
    for (slot, n) in pct.iter_mut().zip(&p.els.numbers) {
        *slot = devview::parse_motor_pct(&n.value()).ok()?;
    }
    Some(pct)
}

fn allowed(p: &Page) -> bool {
    p.live_manual.ticked()
        && p.ground.state() == LinkState::Connected
        && live_blocked(p.last.as_ref()).is_none()
}

/// Send the live value if one is due at `now_s` [s].
pub fn poll(p: &mut Page, now_s: f64) {
    let ok = allowed(p);
    let Some(pct) = p.live_manual.limiter.due(now_s, ok) else {
        return;
    };
    match p.ground.send(now_s, Command::ManualMotors { seq: 0, pct }) {
        Ok(seq) => {
            p.pending.push((seq, Target::Control));
            if p.pending.len() > 64 {
                p.pending.remove(0);
            }
            p.manual_sent = pct;
            p.live_manual.sent += 1;
        }
        Err(_) => p.live_manual.limiter.retry(pct),
    }
}

/// Slider and field changes offer their value (sent at once if due).
pub fn install(page: &Rc<RefCell<Page>>) {
    let inputs: Vec<HtmlInputElement> = {
        let p = page.borrow();
        p.els
            .sliders
            .iter()
            .chain(&p.els.numbers)
            .cloned()
            .collect()
    };
    for input in inputs {
        let p = page.clone();
        dom::listen(&input, "input", move |_: web_sys::Event| {
            let Ok(mut p) = p.try_borrow_mut() else {
                return;
            };
            if !p.live_manual.ticked() {
                return;
            }
            if let Some(pct) = motor_fields(&p) {
                p.live_manual.limiter.offer(pct);
                let now_s = now_ms() / 1000.0;
                poll(&mut p, now_s);
                p.flush(now_s);
            }
        });
    }
}

/// The line beside the checkbox: why live sending is off, or how many
/// commands it sent.
pub fn render(p: &Page) {
    let Some(info) = &p.live_manual.info else {
        return;
    };
    let text = if !p.live_manual.ticked() {
        String::new()
    } else if p.ground.state() != LinkState::Connected {
        "live: not connected".to_owned()
    } else if let Some(why) = live_blocked(p.last.as_ref()) {
        why.to_owned()
    } else {
        format!("live: {} commands sent", p.live_manual.sent)
    };
    info.set_text_content(Some(&text));
}

/// Test hook: the live manual mode's state.
#[wasm_bindgen]
pub fn device_live() -> Result<js_sys::Object, JsValue> {
    let page = super::page()?;
    let p = page
        .try_borrow()
        .map_err(|_| JsValue::from_str("the Device page is busy"))?;
    let o = js_sys::Object::new();
    let _ = js_sys::Reflect::set(&o, &"sent".into(), &(p.live_manual.sent as f64).into());
    let _ = js_sys::Reflect::set(&o, &"allowed".into(), &allowed(&p).into());
    Ok(o)
}
