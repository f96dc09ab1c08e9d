//! The Device page (`#/device`): a thin shell over core's `Ground` and a
//! [`transport::Transport`]. It builds its controls with DOM calls into
//! `#device-app`, polls the transport on a 20 ms timer, and shows what
//! `devview` formats. Text from the device is only ever set as text. The
//! live telemetry display (plots and 3D view, one frame loop) is `live`.

mod live;
mod manual;
mod serial;
mod transport;
mod twin;

use super::dom;
use crate::devview::{
    self, BAUDS, ConnectionKind, Controls, DEFAULT_BAUD, RateMeter, Recorder, StatusInput,
};
use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent, LinkState};
use quadlab_core::flight::protocol::{
    Command, ControlMode, PROTOCOL_VERSION, ParamId, ParamValues, Report, Telemetry, VehicleKind,
};
use std::cell::RefCell;
use std::rc::Rc;
use transport::{Loopback, Transport, TransportEvent};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{
    Document, Element, HtmlButtonElement, HtmlInputElement, HtmlSelectElement, KeyboardEvent,
};

const KIND_KEY: &str = "quadlab.device.kind";
const BAUD_KEY: &str = "quadlab.device.baud";
const PARAMS_KEY: &str = "quadlab.device.params";

/// The poll period of the link [ms].
const POLL_MS: i32 = 20;
/// The status text is rewritten at most this often [ms].
const TEXT_EVERY_MS: f64 = 100.0;
/// Text lines from the device kept on the page.
const MAX_LOG_LINES: u32 = 50;

/// What a command's answer is shown beside.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    Control,
    Param(ParamId),
    ReadBack,
}

struct Els {
    kind: HtmlSelectElement,
    baud: HtmlSelectElement,
    show_all: HtmlInputElement,
    connect: HtmlButtonElement,
    disconnect: HtmlButtonElement,
    status: Element,
    version: Element,
    message: Element,
    blocked: Element,
    arm: HtmlButtonElement,
    disarm: HtmlButtonElement,
    stop: HtmlButtonElement,
    reset_stop: HtmlButtonElement,
    control_answer: Element,
    mode: HtmlSelectElement,
    mode_buttons: Vec<HtmlButtonElement>,
    sliders: Vec<HtmlInputElement>,
    numbers: Vec<HtmlInputElement>,
    reference: HtmlInputElement,
    sq_amp: HtmlInputElement,
    sq_period: HtmlInputElement,
    params: Vec<(ParamId, HtmlInputElement, HtmlButtonElement, Element)>,
    param_buttons: Vec<HtmlButtonElement>,
    record: HtmlButtonElement,
    download: HtmlButtonElement,
    record_info: Element,
    log: Element,
}

struct Page {
    doc: Document,
    els: Els,
    ground: Ground,
    transport: Option<Transport>,
    kind_connected: Option<ConnectionKind>,
    serial: serial::KeptPort,
    twin: twin::Mirror,
    live_manual: manual::Live,
    connecting: bool,
    rx: Vec<u8>,
    meter: RateMeter,
    last: Option<Telemetry>,
    recording: bool,
    recorder: Recorder,
    pending: Vec<(u16, Target)>,
    manual_sent: [u8; 4],
    last_text_ms: f64,
    read_back: Option<ParamValues>,
    live: live::Live,
}

thread_local! {
    static PAGE: RefCell<Option<Rc<RefCell<Page>>>> = const { RefCell::new(None) };
}

fn now_ms() -> f64 {
    dom::window()
        .and_then(|w| w.performance())
        .map(|p| p.now())
        .unwrap_or(0.0)
}

fn storage_get(key: &str) -> Option<String> {
    dom::window()?.local_storage().ok()??.get_item(key).ok()?
}

fn storage_set(key: &str, value: &str) {
    if let Some(Ok(Some(s))) = dom::window().map(|w| w.local_storage()) {
        let _ = s.set_item(key, value);
    }
}

fn append(parent: &Element, child: &Element) {
    let _ = parent.append_child(child);
}

fn cast<T: JsCast>(e: Element) -> Option<T> {
    e.dyn_into::<T>().ok()
}

fn button(doc: &Document, parent: &Element, id: &str, text: &str) -> Option<HtmlButtonElement> {
    let b = cast::<HtmlButtonElement>(dom::el(doc, "button", "", text)?)?;
    b.set_id(id);
    b.set_type("button");
    append(parent, &b);
    Some(b)
}

/// A labelled input with its unit after it.
fn input(
    doc: &Document,
    parent: &Element,
    id: &str,
    label: &str,
    kind: &str,
    unit: &str,
    value: &str,
) -> Option<HtmlInputElement> {
    let l = dom::el(doc, "label", "device-field", "")?;
    let _ = l.set_attribute("for", id);
    append(&l, &dom::el(doc, "span", "", label)?);
    let i = cast::<HtmlInputElement>(doc.create_element("input").ok()?)?;
    i.set_id(id);
    i.set_type(kind);
    i.set_value(value);
    append(parent, &l);
    append(parent, &i);
    if !unit.is_empty() {
        append(parent, &dom::el(doc, "span", "device-unit", unit)?);
    }
    Some(i)
}

fn select(
    doc: &Document,
    parent: &Element,
    id: &str,
    label: &str,
    options: &[(String, String)],
    chosen: &str,
) -> Option<HtmlSelectElement> {
    let l = dom::el(doc, "label", "device-field", label)?;
    let _ = l.set_attribute("for", id);
    append(parent, &l);
    let s = cast::<HtmlSelectElement>(doc.create_element("select").ok()?)?;
    s.set_id(id);
    for (value, text) in options {
        let o = dom::el(doc, "option", "", text)?;
        let _ = o.set_attribute("value", value);
        append(&s, &o);
    }
    s.set_value(chosen);
    append(parent, &s);
    Some(s)
}

fn group(doc: &Document, parent: &Element, title: &str) -> Option<Element> {
    let f = dom::el(doc, "fieldset", "panel device-group", "")?;
    append(&f, &dom::el(doc, "legend", "", title)?);
    append(parent, &f);
    Some(f)
}

fn row(doc: &Document, parent: &Element) -> Option<Element> {
    let r = dom::el(doc, "div", "device-row", "")?;
    append(parent, &r);
    Some(r)
}

fn build(doc: &Document, root: &Element) -> Option<Els> {
    let kind_stored = storage_get(KIND_KEY)
        .and_then(|k| ConnectionKind::from_key(&k))
        .unwrap_or(ConnectionKind::Virtual);
    let baud_stored = storage_get(BAUD_KEY)
        .and_then(|b| devview::baud_from_str(&b))
        .unwrap_or(DEFAULT_BAUD);

    let conn = group(doc, root, "Connection")?;
    let r = row(doc, &conn)?;
    let kind = select(
        doc,
        &r,
        "device-kind",
        "Connect to",
        &[
            ("serial".into(), "USB serial (WebSerial)".into()),
            ("virtual".into(), "Virtual quadcopter".into()),
        ],
        kind_stored.key(),
    )?;
    let bauds: Vec<(String, String)> = BAUDS
        .iter()
        .map(|b| (b.to_string(), format!("{b} bit/s")))
        .collect();
    let baud = select(
        doc,
        &r,
        "device-baud",
        "Baud",
        &bauds,
        &baud_stored.to_string(),
    )?;
    let show_all = input(
        doc,
        &r,
        "device-show-all",
        "Show all serial devices",
        "checkbox",
        "",
        "",
    )?;
    let connect = button(doc, &r, "device-connect", "Connect")?;
    let disconnect = button(doc, &r, "device-disconnect", "Disconnect")?;
    let version = dom::el(doc, "p", "device-version", "Not connected.")?;
    version.set_id("device-version");
    append(&conn, &version);
    let message = dom::el(doc, "p", "device-message", "")?;
    message.set_id("device-message");
    let _ = message.set_attribute("role", "alert");
    append(&conn, &message);

    let status = dom::el(doc, "p", "device-status", "Link: disconnected")?;
    status.set_id("device-status");
    let _ = status.set_attribute("role", "status");
    append(root, &status);

    let safety = group(doc, root, "Arming and emergency stop")?;
    let r = row(doc, &safety)?;
    let arm = button(doc, &r, "device-arm", "Arm")?;
    let disarm = button(doc, &r, "device-disarm", "Disarm")?;
    let stop = button(doc, &r, "device-stop", "EMERGENCY STOP (Esc)")?;
    stop.set_class_name("device-stop");
    let reset_stop = button(doc, &r, "device-reset-stop", "Reset emergency stop")?;
    let control_answer = dom::el(doc, "span", "device-answer", "")?;
    control_answer.set_id("device-control-answer");
    append(&r, &control_answer);
    let blocked = dom::el(doc, "p", "device-blocked", "")?;
    blocked.set_id("device-blocked");
    append(&safety, &blocked);

    let modes = group(doc, root, "Modes")?;
    let r = row(doc, &modes)?;
    let mode = select(
        doc,
        &r,
        "device-mode",
        "Mode",
        &[
            ("manual".into(), "Manual".into()),
            ("single".into(), "Single axis".into()),
            ("square".into(), "Square wave".into()),
        ],
        "manual",
    )?;
    let mut mode_buttons = vec![button(doc, &r, "device-set-mode", "Set mode")?];
    let r = row(doc, &modes)?;
    let mut sliders = Vec::new();
    let mut numbers = Vec::new();
    for k in 1..=4 {
        let s = input(
            doc,
            &r,
            &format!("device-m{k}"),
            &format!("Motor {k}"),
            "range",
            "",
            "0",
        )?;
        s.set_min("0");
        s.set_max("100");
        s.set_step("1");
        let n = input(
            doc,
            &r,
            &format!("device-m{k}-value"),
            &format!("Motor {k} value"),
            "number",
            "%",
            "0",
        )?;
        n.set_min("0");
        n.set_max("100");
        n.set_step("1");
        sliders.push(s);
        numbers.push(n);
    }
    mode_buttons.push(button(doc, &r, "device-update", "Update")?);
    let r = row(doc, &modes)?;
    let reference = input(
        doc,
        &r,
        "device-reference",
        "Roll reference",
        "number",
        "°",
        "0",
    )?;
    mode_buttons.push(button(doc, &r, "device-set-reference", "Set reference")?);
    let r = row(doc, &modes)?;
    let sq_amp = input(doc, &r, "device-sq-amp", "Amplitude", "number", "°", "5")?;
    let sq_period = input(doc, &r, "device-sq-period", "Period", "number", "s", "1")?;
    mode_buttons.push(button(doc, &r, "device-square", "Start square wave")?);

    let pgroup = group(doc, root, "Parameters")?;
    let r = row(doc, &pgroup)?;
    let param_buttons = vec![
        button(doc, &r, "device-params-read", "Read back")?,
        button(doc, &r, "device-params-revert", "Revert to defaults")?,
    ];
    let stored: Vec<(ParamId, f32)> = storage_get(PARAMS_KEY)
        .map(|t| devview::params_from_str(&t))
        .unwrap_or_default();
    let defaults = ParamValues::default();
    let mut params = Vec::new();
    for id in ParamId::ALL {
        let spec = id.spec();
        let r = row(doc, &pgroup)?;
        let value = stored
            .iter()
            .find(|(s, _)| *s == id)
            .map_or(defaults.get(id), |(_, v)| *v);
        let i = input(
            doc,
            &r,
            &format!("device-param-{}", spec.name),
            spec.name,
            "number",
            spec.unit,
            &value.to_string(),
        )?;
        i.set_step("any");
        let b = button(doc, &r, &format!("device-param-{}-set", spec.name), "Set")?;
        let _ = b.set_attribute("aria-label", &format!("Set {}", spec.name));
        let a = dom::el(doc, "span", "device-answer", "")?;
        a.set_id(&format!("device-param-{}-answer", spec.name));
        let _ = a.set_attribute("aria-live", "polite");
        append(&r, &a);
        params.push((id, i, b, a));
    }

    let rec = group(doc, root, "Recording")?;
    let r = row(doc, &rec)?;
    let record = button(doc, &r, "device-record", "Record telemetry")?;
    let download = button(doc, &r, "device-download", "Download CSV")?;
    let record_info = dom::el(doc, "span", "", "Nothing recorded.")?;
    record_info.set_id("device-record-info");
    append(&r, &record_info);

    let lg = group(doc, root, "Messages from the vehicle")?;
    let log = dom::el(doc, "ul", "device-log", "")?;
    log.set_id("device-log");
    append(&lg, &log);

    Some(Els {
        kind,
        baud,
        show_all,
        connect,
        disconnect,
        status,
        version,
        message,
        blocked,
        arm,
        disarm,
        stop,
        reset_stop,
        control_answer,
        mode,
        mode_buttons,
        sliders,
        numbers,
        reference,
        sq_amp,
        sq_period,
        params,
        param_buttons,
        record,
        download,
        record_info,
        log,
    })
}

/// Start the Device page, if the document has it.
pub fn start(document: &Document) {
    let Some(root) = document.get_element_by_id("device-app") else {
        return;
    };
    let Some(els) = build(document, &root) else {
        dom::warn("QuadLab: the Device page could not be built");
        return;
    };
    let page = Rc::new(RefCell::new(Page {
        doc: document.clone(),
        els,
        ground: Ground::new(GroundConfig::default()),
        transport: None,
        kind_connected: None,
        serial: serial::KeptPort::default(),
        twin: twin::Mirror::build(document),
        live_manual: manual::Live::build(document),
        connecting: false,
        rx: Vec::new(),
        meter: RateMeter::default(),
        last: None,
        recording: false,
        recorder: Recorder::default(),
        pending: Vec::new(),
        manual_sent: [0; 4],
        last_text_ms: f64::NEG_INFINITY,
        read_back: None,
        live: live::Live::build(document, &root),
    }));
    PAGE.with(|p| *p.borrow_mut() = Some(page.clone()));
    if serial::serial().is_none() {
        page.borrow().say(serial::NO_WEBSERIAL);
    }
    install(&page);
    live::start(&page);
    page.borrow_mut().render(true);
    let Some(window) = dom::window() else {
        return;
    };
    let p = page.clone();
    let tick = Closure::<dyn FnMut()>::new(move || {
        if let Ok(mut p) = p.try_borrow_mut() {
            p.poll();
        }
    });
    let _ = window.set_interval_with_callback_and_timeout_and_arguments_0(
        tick.as_ref().unchecked_ref(),
        POLL_MS,
    );
    tick.forget();
}

fn on_click(
    page: &Rc<RefCell<Page>>,
    target: &HtmlButtonElement,
    mut f: impl FnMut(&mut Page) + 'static,
) {
    let p = page.clone();
    dom::listen(target, "click", move |_: web_sys::Event| {
        if let Ok(mut p) = p.try_borrow_mut() {
            f(&mut p);
        }
    });
}

fn install(page: &Rc<RefCell<Page>>) {
    let els = {
        let p = page.borrow();
        (
            p.els.connect.clone(),
            p.els.disconnect.clone(),
            p.els.arm.clone(),
            p.els.disarm.clone(),
            p.els.stop.clone(),
            p.els.reset_stop.clone(),
            p.els.mode_buttons.clone(),
            p.els.param_buttons.clone(),
            p.els.record.clone(),
            p.els.download.clone(),
            p.els.kind.clone(),
            p.els.baud.clone(),
        )
    };
    let (
        connect,
        disconnect,
        arm,
        disarm,
        stop,
        reset,
        modes,
        pbuttons,
        record,
        download,
        kind,
        baud,
    ) = els;
    let pc = page.clone();
    dom::listen(&connect, "click", move |_: web_sys::Event| {
        connect_clicked(&pc);
    });
    on_click(page, &disconnect, |p| p.close("Disconnected."));
    on_click(page, &arm, |p| {
        p.send(Target::Control, |seq| Command::Arm { seq })
    });
    on_click(page, &disarm, |p| {
        p.send(Target::Control, |seq| Command::Disarm { seq })
    });
    on_click(page, &stop, Page::emergency_stop);
    on_click(page, &reset, |p| {
        p.send(Target::Control, |seq| Command::ResetEmergencyStop { seq })
    });
    if let [set_mode, update, set_ref, square] = modes.as_slice() {
        on_click(page, set_mode, |p| {
            let Some(mode) = devview::control_mode_from_key(&p.els.mode.value()) else {
                return;
            };
            p.send(Target::Control, |seq| Command::SetMode { seq, mode });
        });
        on_click(page, update, Page::update_manual);
        on_click(page, set_ref, |p| {
            match devview::parse_reference_deg(&p.els.reference.value()) {
                Ok(roll_rad) => p.send(Target::Control, |seq| Command::SetReference {
                    seq,
                    roll_rad,
                }),
                Err(e) => p.answer(Target::Control, &format!("✗ reference: {e}")),
            }
        });
        on_click(page, square, Page::start_square);
    }
    if let [read, revert] = pbuttons.as_slice() {
        on_click(page, read, |p| {
            p.send(Target::ReadBack, |seq| Command::GetParams { seq })
        });
        on_click(page, revert, |p| {
            p.send(Target::ReadBack, |seq| Command::RevertParams { seq })
        });
    }
    let params: Vec<(ParamId, HtmlButtonElement)> = page
        .borrow()
        .els
        .params
        .iter()
        .map(|(id, _, b, _)| (*id, b.clone()))
        .collect();
    for (id, b) in params {
        on_click(page, &b, move |p| p.set_param(id));
    }
    on_click(page, &record, |p| {
        p.recording = !p.recording;
        if p.recording {
            p.recorder = Recorder::default();
        }
        p.render(true);
    });
    on_click(page, &download, |p| {
        if p.recorder.is_empty() {
            p.say("Nothing recorded yet: press Record telemetry first.");
            return;
        }
        if let Err(e) =
            dom::download_text(&p.doc, "quadlab-device.csv", "text/csv", &p.recorder.csv())
        {
            p.say(&e);
        }
    });
    let k = kind.clone();
    dom::listen(&kind, "change", move |_: web_sys::Event| {
        storage_set(KIND_KEY, &k.value());
    });
    let b = baud.clone();
    dom::listen(&baud, "change", move |_: web_sys::Event| {
        if let Some(v) = devview::baud_from_str(&b.value()) {
            storage_set(BAUD_KEY, &v.to_string());
        }
    });
    // Sliders and number fields mirror each other.
    let pairs: Vec<(HtmlInputElement, HtmlInputElement)> = {
        let p = page.borrow();
        p.els
            .sliders
            .iter()
            .cloned()
            .zip(p.els.numbers.iter().cloned())
            .collect()
    };
    for (s, n) in pairs {
        let (s2, n2) = (s.clone(), n.clone());
        dom::listen(&s, "input", move |_: web_sys::Event| {
            n2.set_value(&s2.value())
        });
        let (s3, n3) = (s.clone(), n.clone());
        dom::listen(&n, "input", move |_: web_sys::Event| {
            s3.set_value(&n3.value())
        });
    }
    // Esc: emergency stop whenever the page has focus.
    if let Some(window) = dom::window() {
        let p = page.clone();
        dom::listen(&window, "keydown", move |e: KeyboardEvent| {
            if e.key() == "Escape"
                && let Ok(mut p) = p.try_borrow_mut()
            {
                p.emergency_stop();
            }
        });
    }
    serial::listen(page);
    twin::install(page);
    manual::install(page);
}

fn connect_clicked(page: &Rc<RefCell<Page>>) {
    let (baud, show_all) = {
        let Ok(mut p) = page.try_borrow_mut() else {
            return;
        };
        if p.transport.is_some() || p.connecting {
            return;
        }
        let kind = ConnectionKind::from_key(&p.els.kind.value()).unwrap_or(ConnectionKind::Virtual);
        storage_set(KIND_KEY, kind.key());
        if kind == ConnectionKind::Virtual {
            let now = now_ms() / 1000.0;
            match transport::VirtualLink::new(now) {
                Ok(v) => p.attach(Transport::Virtual(Box::new(v)), kind),
                Err(e) => p.say(&format!("The virtual quadcopter could not be built: {e}")),
            }
            return;
        }
        let baud = devview::baud_from_str(&p.els.baud.value()).unwrap_or(DEFAULT_BAUD);
        (baud, p.els.show_all.checked())
    };
    serial::connect(page, baud, show_all);
}

impl Page {
    fn say(&self, text: &str) {
        self.els.message.set_text_content(Some(text));
    }

    fn attach(&mut self, transport: Transport, kind: ConnectionKind) {
        let now = now_ms() / 1000.0;
        self.transport = Some(transport);
        self.kind_connected = Some(kind);
        self.last = None;
        self.meter.clear();
        self.pending.clear();
        self.ground = Ground::new(GroundConfig::default());
        self.ground.connect(now);
        twin::attach(self, now, kind);
        self.live_manual.clear();
        self.say("");
        self.els.version.set_text_content(Some("Handshaking…"));
        self.flush(now);
        self.render(true);
    }

    fn close(&mut self, why: &str) {
        if let Some(mut t) = self.transport.take() {
            t.close();
        }
        self.kind_connected = None;
        self.twin.stop();
        self.ground.disconnect();
        self.last = None;
        self.meter.clear();
        self.pending.clear();
        self.say(why);
        self.els.version.set_text_content(Some("Not connected."));
        self.render(true);
    }

    fn flush(&mut self, now_s: f64) {
        let outbox = self.ground.outbox_mut();
        let n = outbox.pending().len();
        if n == 0 {
            return;
        }
        let bytes = outbox.pending().to_vec();
        outbox.consume(n);
        if let Some(t) = &mut self.transport {
            t.write(now_s, &bytes);
        }
        self.twin.mirror(now_s, &bytes);
    }

    fn send(&mut self, target: Target, make: impl FnOnce(u16) -> Command) {
        let now = now_ms() / 1000.0;
        match self.ground.send(now, make(0)) {
            Ok(seq) => {
                self.pending.push((seq, target));
                if self.pending.len() > 64 {
                    self.pending.remove(0);
                }
                self.answer(target, "… sent");
            }
            Err(e) => self.answer(target, &format!("✗ {e}")),
        }
        self.flush(now);
    }

    fn answer(&self, target: Target, text: &str) {
        match target {
            Target::Control | Target::ReadBack => {
                self.els.control_answer.set_text_content(Some(text))
            }
            Target::Param(id) => {
                if let Some((_, _, _, a)) = self.els.params.iter().find(|(p, ..)| *p == id) {
                    a.set_text_content(Some(text));
                }
            }
        }
    }

    fn emergency_stop(&mut self) {
        if self.ground.state() == LinkState::Connected {
            self.send(Target::Control, |seq| Command::EmergencyStop { seq });
        }
    }

    fn update_manual(&mut self) {
        let mut pct = [0u8; 4];
        for (k, n) in self.els.numbers.iter().enumerate() {
            match devview::parse_motor_pct(&n.value()) {
                Ok(v) => {
                    if let Some(slot) = pct.get_mut(k) {
                        *slot = v;
                    }
                }
                Err(e) => {
                    self.answer(Target::Control, &format!("✗ motor {}: {e}", k + 1));
                    return;
                }
            }
        }
        self.manual_sent = pct;
        self.send(Target::Control, |seq| Command::ManualMotors { seq, pct });
    }

    fn start_square(&mut self) {
        let amp = devview::parse_reference_deg(&self.els.sq_amp.value())
            .and_then(|a| devview::parse_param(ParamId::SquareAmplitude, &a.abs().to_string()));
        let period = devview::parse_param(ParamId::SquarePeriod, &self.els.sq_period.value());
        let (amp, period) = match (amp, period) {
            (Ok(a), Ok(p)) => (a, p),
            (Err(e), _) => return self.answer(Target::Control, &format!("✗ amplitude: {e}")),
            (_, Err(e)) => return self.answer(Target::Control, &format!("✗ period: {e}")),
        };
        let id_a = ParamId::SquareAmplitude.index();
        let id_p = ParamId::SquarePeriod.index();
        self.send(Target::Param(ParamId::SquareAmplitude), |seq| {
            Command::SetParam {
                seq,
                id: id_a,
                value: amp,
            }
        });
        self.send(Target::Param(ParamId::SquarePeriod), |seq| {
            Command::SetParam {
                seq,
                id: id_p,
                value: period,
            }
        });
        self.send(Target::Control, |seq| Command::SetMode {
            seq,
            mode: ControlMode::SquareWave,
        });
    }

    fn set_param(&mut self, id: ParamId) {
        let Some((_, input, ..)) = self.els.params.iter().find(|(p, ..)| *p == id) else {
            return;
        };
        match devview::parse_param(id, &input.value()) {
            Ok(value) => {
                let index = id.index();
                self.send(Target::Param(id), |seq| Command::SetParam {
                    seq,
                    id: index,
                    value,
                });
            }
            Err(e) => self.answer(Target::Param(id), &format!("✗ not sent: {e}")),
        }
    }

    fn show_params(&mut self, values: &ParamValues) {
        let mut shown = Vec::new();
        for (id, input, _, _) in &self.els.params {
            let v = values.get(*id);
            input.set_value(&v.to_string());
            shown.push((*id, v));
        }
        storage_set(PARAMS_KEY, &devview::params_to_string(&shown));
        self.read_back = Some(*values);
    }

    fn poll(&mut self) {
        let now_ms = now_ms();
        let now = now_ms / 1000.0;
        if let Some(t) = &mut self.transport {
            match t.poll(now, &mut self.rx) {
                Some(TransportEvent::Lost(why)) => {
                    self.close(&format!(
                        "Device disconnected: {why}. Press Connect to try again."
                    ));
                    return;
                }
                Some(TransportEvent::Recoverable(why)) => {
                    self.say(&format!("Recovered from a {why}; the link carries on."));
                }
                None => {}
            }
        } else {
            return;
        }
        let mut events = Vec::new();
        let rx = std::mem::take(&mut self.rx);
        self.ground.on_bytes(now, &rx, |e| events.push(e));
        self.rx = rx;
        self.rx.clear();
        self.ground.tick(now, |e| events.push(e));
        self.flush(now);
        for e in events {
            self.handle(now, e);
        }
        manual::poll(self, now);
        self.flush(now);
        self.twin.poll(now);
        live::feed_twin(self);
        if now_ms - self.last_text_ms >= TEXT_EVERY_MS {
            self.last_text_ms = now_ms;
            self.render(false);
        }
    }

    fn take_target(&mut self, seq: u16) -> Option<Target> {
        let idx = self.pending.iter().position(|(s, _)| *s == seq)?;
        Some(self.pending.remove(idx).1)
    }

    fn handle(&mut self, now: f64, event: GroundEvent) {
        match event {
            GroundEvent::Connected(info) => {
                let kind = match info.kind {
                    VehicleKind::Board => "board",
                    VehicleKind::Virtual => "virtual quadcopter",
                };
                self.els.version.set_text_content(Some(&format!(
                    "Connected to {kind}: firmware “{}” · protocol v{} (this page v{PROTOCOL_VERSION}) · parameter schema v{}",
                    info.firmware.as_str(),
                    info.protocol_version,
                    info.param_schema
                )));
                self.say("");
                self.send(Target::ReadBack, |seq| Command::GetParams { seq });
            }
            GroundEvent::Incompatible(info) => {
                self.say(&devview::version_advice(info.protocol_version));
            }
            GroundEvent::Lost => {
                self.say(
                    "Link lost: no report within the link timeout (0.5 s); handshaking again.",
                );
                self.pending.clear();
            }
            GroundEvent::Telemetry(t) => {
                self.meter.tick(now);
                if self.recording {
                    self.recorder.push(&t);
                }
                self.live.push(now, &t);
                self.last = Some(t);
            }
            GroundEvent::Acked { seq } => {
                if let Some(target) = self.take_target(seq) {
                    self.answer(target, "✓ applied");
                    if let Target::Param(_) = target {
                        self.send(Target::ReadBack, |seq| Command::GetParams { seq });
                    }
                }
            }
            GroundEvent::Nacked { seq, reason } => {
                if let Some(target) = self.take_target(seq) {
                    self.answer(
                        target,
                        &format!("✗ refused: {}", devview::nack_label(reason)),
                    );
                }
            }
            GroundEvent::GaveUp { seq } => {
                if let Some(target) = self.take_target(seq) {
                    self.answer(target, "✗ no answer from the vehicle");
                }
            }
            GroundEvent::Params { seq, values } => {
                let target = self.take_target(seq);
                self.show_params(&values);
                if target == Some(Target::ReadBack) {
                    self.answer(Target::ReadBack, "✓ parameters read back");
                }
            }
            GroundEvent::Text(Report::Text { level, text }) => {
                let line = format!("{level:?}: {}", text.as_str());
                if let Some(li) = dom::el(&self.doc, "li", "", "") {
                    li.set_text_content(Some(&line));
                    let _ = self.els.log.append_child(&li);
                }
                while self.els.log.child_element_count() > MAX_LOG_LINES {
                    if let Some(first) = self.els.log.first_element_child() {
                        first.remove();
                    }
                }
            }
            GroundEvent::Text(_) => {}
        }
    }

    fn render(&mut self, _force: bool) {
        let now = now_ms() / 1000.0;
        let hz = self.meter.rate_hz(now);
        let stats = *self.ground.stats();
        let line = devview::status_line(&StatusInput {
            state: self.ground.state(),
            stats: &stats,
            crc_errors: u64::from(self.ground.decoder_stats().crc),
            telemetry_hz: hz,
            last: self.last.as_ref(),
        });
        self.els.status.set_text_content(Some(&line));
        let _ = self
            .els
            .status
            .set_attribute("data-state", devview::link_label(self.ground.state()));
        let c: Controls =
            devview::controls(self.ground.state(), self.last.as_ref(), self.manual_sent);
        let connected = self.transport.is_some() || self.connecting;
        self.els.connect.set_disabled(connected);
        self.els.disconnect.set_disabled(!connected);
        let set = |b: &HtmlButtonElement, why: &Option<String>| {
            b.set_disabled(why.is_some());
            b.set_title(why.as_deref().unwrap_or(""));
        };
        set(&self.els.arm, &c.arm);
        set(&self.els.disarm, &c.disarm);
        set(&self.els.stop, &c.stop);
        set(&self.els.reset_stop, &c.reset_stop);
        for b in &self.els.mode_buttons {
            set(b, &c.modes);
        }
        for b in &self.els.param_buttons {
            set(b, &c.params);
        }
        for (_, _, b, _) in &self.els.params {
            set(b, &c.params);
        }
        let mut blocked = Vec::new();
        for (name, why) in [
            ("Arm", &c.arm),
            ("Disarm", &c.disarm),
            ("Reset", &c.reset_stop),
            ("Modes", &c.modes),
            ("Parameters", &c.params),
        ] {
            if let Some(w) = why {
                blocked.push(format!("{name}: {w}"));
            }
        }
        self.els
            .blocked
            .set_text_content(Some(&if blocked.is_empty() {
                "Every control is available.".to_owned()
            } else {
                format!("Unavailable — {}.", blocked.join("; "))
            }));
        self.els.record.set_text_content(Some(if self.recording {
            "Stop recording"
        } else {
            "Record telemetry"
        }));
        let _ = self.els.record.set_attribute(
            "aria-pressed",
            if self.recording { "true" } else { "false" },
        );
        let info = if self.recorder.is_empty() {
            "Nothing recorded.".to_owned()
        } else {
            format!(
                "{} rows recorded ({:.1} s at the telemetry rate){}",
                self.recorder.len(),
                self.recorder.len() as f64 / 100.0,
                if self.recording { ", recording…" } else { "" }
            )
        };
        self.els.record_info.set_text_content(Some(&info));
        manual::render(self);
        self.twin.render();
    }
}

fn page() -> Result<Rc<RefCell<Page>>, JsValue> {
    PAGE.with(|p| p.borrow().clone())
        .ok_or_else(|| JsValue::from_str("the Device page is not running"))
}

/// A test hook's look at the page: `f` on the page, or why it cannot.
fn with_page<R>(f: impl FnOnce(&Page) -> Result<R, JsValue>) -> Result<R, JsValue> {
    let page = page()?;
    let p = page
        .try_borrow()
        .map_err(|_| JsValue::from_str("the Device page is busy"))?;
    f(&p)
}

/// A test hook's answer, built field by field.
struct HookObject(js_sys::Object);

impl HookObject {
    fn new() -> HookObject {
        HookObject(js_sys::Object::new())
    }

    fn set(&self, key: &str, value: impl Into<JsValue>) {
        let _ = js_sys::Reflect::set(&self.0, &key.into(), &value.into());
    }

    /// What a telemetry frame says of the vehicle: armed, mode, control
    /// mode, motors [%], roll reference [rad].
    fn telemetry(&self, t: &Telemetry) {
        self.set("armed", t.armed);
        self.set("mode", devview::mode_label(t.mode));
        self.set("control_mode", devview::control_mode_label(t.control_mode));
        self.set(
            "motors",
            js_sys::Array::from_iter(t.motors_pct.iter().map(|m| JsValue::from(*m))),
        );
        self.set("roll_ref_rad", t.reference_roll_rad);
    }
}

impl From<HookObject> for js_sys::Object {
    fn from(o: HookObject) -> js_sys::Object {
        o.0
    }
}

/// Test hook: the link and vehicle state as the page sees it, with the
/// link's counters as the status line shows them (`telemetry` frames,
/// sequence `gaps`, `crc` errors, `rate_hz` frames/s over the last second).
#[wasm_bindgen]
pub fn device_status() -> Result<js_sys::Object, JsValue> {
    with_page(|p| {
        let o = HookObject::new();
        o.set("state", devview::link_label(p.ground.state()));
        o.set("telemetry", p.ground.stats().telemetry as f64);
        o.set("gaps", p.ground.stats().sequence_gaps as f64);
        o.set("crc", f64::from(p.ground.decoder_stats().crc));
        o.set("rate_hz", p.meter.rate_at(now_ms() / 1000.0));
        o.set("rows", p.recorder.len() as f64);
        if let Some(t) = &p.last {
            o.telemetry(t);
        }
        if let Some(v) = &p.read_back {
            let params = HookObject::new();
            for id in ParamId::ALL {
                params.set(id.spec().name, v.get(id));
            }
            o.set("params", js_sys::Object::from(params));
        }
        Ok(o.into())
    })
}

/// Test hook: the recorded telemetry as CSV (what Download CSV saves).
#[wasm_bindgen]
pub fn device_csv() -> Result<String, JsValue> {
    with_page(|p| Ok(p.recorder.csv()))
}

/// Test hook: connect through the test transport (the core vehicle on a
/// level, motionless rig, no plant).
#[wasm_bindgen]
pub fn device_connect_test() -> Result<(), JsValue> {
    let page = page()?;
    let mut p = page
        .try_borrow_mut()
        .map_err(|_| JsValue::from_str("the Device page is busy"))?;
    if p.transport.is_some() {
        return Err(JsValue::from_str("already connected"));
    }
    let l = Loopback::test(now_ms() / 1000.0)
        .ok_or_else(|| JsValue::from_str("the test vehicle could not be built"))?;
    p.attach(Transport::Loopback(Box::new(l)), ConnectionKind::Virtual);
    Ok(())
}
