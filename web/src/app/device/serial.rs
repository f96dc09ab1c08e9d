//! The WebSerial transport: choosing a port (`navigator.serial.requestPort`
//! with the adapters' USB filters, or the port chosen before if it is still
//! plugged in), opening it at the chosen baud, one reader loop and one
//! writer per connection, and what unplugging does.
//!
//! - A closed readable (the stream ends, or `port.readable` is gone) is a
//!   lost device; so is a read error other than the recoverable ones
//!   (parity, framing, break, buffer overrun), after which the port gives a
//!   fresh readable and the loop carries on.
//! - After the loss nothing more is written (the link's `closed` flag);
//!   closing cancels the reader, releases both locks and closes the port,
//!   and the next open waits for that close to finish.
//! - `navigator.serial`'s `disconnect` event for this port closes the link
//!   at once; `connect` says a device was plugged in.

use super::transport::{Transport, TransportEvent};
use super::{ConnectionKind, Page};
use crate::devview::USB_FILTERS;
use js_sys::{Array, Object, Promise, Reflect, Uint8Array};
use std::cell::{Cell, RefCell};
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

/// Writes still unanswered beyond which more bytes are dropped (a device
/// that stopped reading must not grow the page's memory without bound).
const MAX_WRITES_IN_FLIGHT: u32 = 64;

/// The message when the browser has no WebSerial.
pub const NO_WEBSERIAL: &str = "This browser has no WebSerial (Firefox and Safari lack it, and it needs a secure origin: https or localhost). \
     Use Chrome, Edge or Opera 89+ on the desktop for the board; the virtual quadcopter works here too.";

thread_local! {
    /// The close of the last port, while it is under way.
    static CLOSING: RefCell<Option<Promise>> = const { RefCell::new(None) };
}

/// The port chosen last, kept for the next Connect.
#[derive(Default)]
pub struct KeptPort {
    port: Option<JsValue>,
    /// Its USB vendor and product id, to find the same adapter replugged.
    usb_ids: Option<(u16, u16)>,
}

#[derive(Default)]
struct Shared {
    rx: Vec<u8>,
    events: Vec<TransportEvent>,
    closed: bool,
}

/// An open WebSerial port: one reader loop, one writer.
pub struct SerialLink {
    port: JsValue,
    writer: JsValue,
    reader: Rc<RefCell<Option<JsValue>>>,
    shared: Rc<RefCell<Shared>>,
    in_flight: Rc<Cell<u32>>,
}

/// `navigator.serial`, if this browser has WebSerial.
pub fn serial() -> Option<JsValue> {
    let navigator: JsValue = web_sys::window()?.navigator().into();
    let serial = Reflect::get(&navigator, &"serial".into()).ok()?;
    (!serial.is_undefined() && !serial.is_null()).then_some(serial)
}

fn error_name(error: &JsValue) -> String {
    Reflect::get(error, &"name".into())
        .ok()
        .and_then(|n| n.as_string())
        .unwrap_or_default()
}

/// Why a port could not be chosen or opened, in words for the page.
pub fn open_error_text(error: &JsValue) -> String {
    let name = error_name(error);
    let message = Reflect::get(error, &"message".into())
        .ok()
        .and_then(|n| n.as_string())
        .or_else(|| error.as_string())
        .unwrap_or_default();
    match name.as_str() {
        "NotFoundError" => "No port was chosen: the chooser was closed, no matching device is plugged in, or permission was denied. \
            Tick “Show all serial devices” if your adapter is not listed.".to_owned(),
        "SecurityError" | "NotAllowedError" => {
            "Permission denied: the browser refused access to serial ports (a policy, an iframe, or a non-secure origin).".to_owned()
        }
        "InvalidStateError" => "The port is already open in this page.".to_owned(),
        "NetworkError" => "The port is busy: another program (a terminal, ModemManager, another tab) holds it. Close it and try again.".to_owned(),
        _ => format!("The port could not be opened ({name}: {message})."),
    }
}

fn call0(target: &JsValue, name: &str) -> Result<JsValue, JsValue> {
    let f: js_sys::Function = Reflect::get(target, &name.into())?.dyn_into()?;
    f.call0(target)
}

fn call1(target: &JsValue, name: &str, arg: &JsValue) -> Result<JsValue, JsValue> {
    let f: js_sys::Function = Reflect::get(target, &name.into())?.dyn_into()?;
    f.call1(target, arg)
}

async fn await_value(v: JsValue) -> Result<JsValue, JsValue> {
    JsFuture::from(Promise::resolve(&v)).await
}

/// A port's USB vendor and product id, if it is a USB device.
fn usb_ids(port: &JsValue) -> Option<(u16, u16)> {
    let info = call0(port, "getInfo").ok()?;
    let id = |k: &str| {
        Reflect::get(&info, &k.into())
            .ok()?
            .as_f64()
            .and_then(|v| u16::try_from(v as i64).ok())
    };
    Some((id("usbVendorId")?, id("usbProductId")?))
}

/// The port to open: with `show_all` the chooser (every serial device);
/// otherwise the kept port, or the same adapter replugged, if the browser
/// still lists it (`getPorts`), else the chooser with the adapters' USB
/// filters. The chooser needs the click's user activation.
async fn choose_port(
    kept: Option<JsValue>,
    ids: Option<(u16, u16)>,
    show_all: bool,
) -> Result<JsValue, JsValue> {
    let serial = serial().ok_or_else(|| JsValue::from_str(NO_WEBSERIAL))?;
    if !show_all && (kept.is_some() || ids.is_some()) {
        let ports = await_value(call0(&serial, "getPorts")?).await?;
        let ports: Array = ports.dyn_into().unwrap_or_default();
        if let Some(k) = &kept
            && ports.iter().any(|p| Object::is(&p, k))
        {
            return Ok(k.clone());
        }
        if let Some(ids) = ids
            && let Some(p) = ports.iter().find(|p| usb_ids(p) == Some(ids))
        {
            return Ok(p);
        }
    }
    let options = Object::new();
    if !show_all {
        let filters = Array::new();
        for (vid, pid) in USB_FILTERS {
            let f = Object::new();
            Reflect::set(&f, &"usbVendorId".into(), &vid.into())?;
            Reflect::set(&f, &"usbProductId".into(), &pid.into())?;
            filters.push(&f);
        }
        Reflect::set(&options, &"filters".into(), &filters)?;
    }
    await_value(call1(&serial, "requestPort", &options)?).await
}

/// Open `port` at `baud` [bit/s] (after the last close finished) and start
/// reading.
async fn open(port: JsValue, baud: u32) -> Result<SerialLink, JsValue> {
    if let Some(closing) = CLOSING.with(|c| c.borrow_mut().take()) {
        let _ = JsFuture::from(closing).await;
    }
    let options = Object::new();
    Reflect::set(&options, &"baudRate".into(), &baud.into())?;
    await_value(call1(&port, "open", &options)?).await?;
    let writer = Reflect::get(&port, &"writable".into()).and_then(|w| call0(&w, "getWriter"));
    let writer = match writer {
        Ok(w) => w,
        Err(e) => {
            if let Ok(p) = call0(&port, "close") {
                let _ = await_value(p).await;
            }
            return Err(e);
        }
    };
    let link = SerialLink {
        port,
        writer,
        reader: Rc::new(RefCell::new(None)),
        shared: Rc::new(RefCell::new(Shared::default())),
        in_flight: Rc::new(Cell::new(0)),
    };
    let (port, reader_slot, shared) = (link.port.clone(), link.reader.clone(), link.shared.clone());
    wasm_bindgen_futures::spawn_local(async move {
        read_loop(port, reader_slot, shared).await;
    });
    Ok(link)
}

/// Read until the port's readable closes: a recoverable error (parity,
/// framing, break, overrun) makes a new readable; anything else, or a
/// closed stream, is a lost device.
async fn read_loop(
    port: JsValue,
    reader_slot: Rc<RefCell<Option<JsValue>>>,
    shared: Rc<RefCell<Shared>>,
) {
    loop {
        if shared.borrow().closed {
            return;
        }
        let readable = Reflect::get(&port, &"readable".into()).unwrap_or(JsValue::NULL);
        if readable.is_null() || readable.is_undefined() {
            lost(&shared, "the port's stream is gone");
            return;
        }
        let Ok(reader) = call0(&readable, "getReader") else {
            lost(&shared, "the port could not be read");
            return;
        };
        *reader_slot.borrow_mut() = Some(reader.clone());
        loop {
            let Ok(promise) = call0(&reader, "read") else {
                lost(&shared, "the port could not be read");
                return;
            };
            match await_value(promise).await {
                Ok(chunk) => {
                    if shared.borrow().closed {
                        return;
                    }
                    let done = Reflect::get(&chunk, &"done".into()).is_ok_and(|d| d.is_truthy());
                    if done {
                        let _ = call0(&reader, "releaseLock");
                        lost(&shared, "the device closed the stream (unplugged?)");
                        return;
                    }
                    if let Ok(value) = Reflect::get(&chunk, &"value".into())
                        && let Ok(bytes) = value.dyn_into::<Uint8Array>()
                    {
                        shared.borrow_mut().rx.extend(bytes.to_vec());
                    }
                }
                Err(e) => {
                    let _ = call0(&reader, "releaseLock");
                    if shared.borrow().closed {
                        return;
                    }
                    let name = error_name(&e);
                    if matches!(
                        name.as_str(),
                        "ParityError" | "FramingError" | "BufferOverrunError" | "BreakError"
                    ) {
                        shared
                            .borrow_mut()
                            .events
                            .push(TransportEvent::Recoverable(format!("serial {name}")));
                        break; // a fresh readable
                    }
                    lost(
                        &shared,
                        &format!("the device is gone (read failed: {name})"),
                    );
                    return;
                }
            }
        }
    }
}

fn lost(shared: &Rc<RefCell<Shared>>, why: &str) {
    let mut s = shared.borrow_mut();
    if !s.closed {
        s.closed = true;
        s.events.push(TransportEvent::Lost(why.to_owned()));
    }
}

impl SerialLink {
    /// Send `bytes` (dropped once the device is lost, or while it takes no
    /// data).
    pub fn write(&mut self, bytes: &[u8]) {
        if self.shared.borrow().closed
            || bytes.is_empty()
            || self.in_flight.get() >= MAX_WRITES_IN_FLIGHT
        {
            return;
        }
        let chunk = Uint8Array::from(bytes);
        if let Ok(promise) = call1(&self.writer, "write", &chunk) {
            let (shared, in_flight) = (self.shared.clone(), self.in_flight.clone());
            in_flight.set(in_flight.get() + 1);
            wasm_bindgen_futures::spawn_local(async move {
                let result = await_value(promise).await;
                in_flight.set(in_flight.get().saturating_sub(1));
                if result.is_err() {
                    lost(&shared, "writing to the device failed");
                }
            });
        }
    }

    /// The bytes received since the last poll; the loss of the device
    /// before a recoverable error.
    pub fn poll(&mut self, out: &mut Vec<u8>) -> Option<TransportEvent> {
        let mut shared = self.shared.borrow_mut();
        out.append(&mut shared.rx);
        let lost = shared
            .events
            .iter()
            .position(|e| matches!(e, TransportEvent::Lost(_)));
        match lost {
            Some(k) => Some(shared.events.remove(k)),
            None if shared.events.is_empty() => None,
            None => Some(shared.events.remove(0)),
        }
    }

    /// Whether `port` is this link's.
    pub fn is_port(&self, port: &JsValue) -> bool {
        Object::is(&self.port, port)
    }

    /// Close: nothing more is written; the reader is cancelled, both locks
    /// released and the port closed (the next open waits for it).
    pub fn close(&mut self) {
        self.shared.borrow_mut().closed = true;
        let reader = self.reader.borrow_mut().take();
        let (writer, port) = (self.writer.clone(), self.port.clone());
        let closing = wasm_bindgen_futures::future_to_promise(async move {
            if let Some(reader) = reader {
                if let Ok(p) = call0(&reader, "cancel") {
                    let _ = await_value(p).await;
                }
                let _ = call0(&reader, "releaseLock");
            }
            let _ = call0(&writer, "releaseLock");
            if let Ok(p) = call0(&port, "close") {
                let _ = await_value(p).await;
            }
            Ok(JsValue::UNDEFINED)
        });
        CLOSING.with(|c| *c.borrow_mut() = Some(closing));
    }
}

/// Connect over WebSerial (from the Connect click): choose the port, open
/// it at `baud`, attach it to the page.
pub fn connect(page: &Rc<RefCell<Page>>, baud: u32, show_all: bool) {
    let (kept, ids) = {
        let Ok(mut p) = page.try_borrow_mut() else {
            return;
        };
        if serial().is_none() {
            p.say(NO_WEBSERIAL);
            return;
        }
        p.connecting = true;
        p.say("Choose the port…");
        p.render(true);
        (p.serial.port.clone(), p.serial.usb_ids)
    };
    let page = page.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let result = match choose_port(kept, ids, show_all).await {
            Ok(port) => {
                let ids = usb_ids(&port);
                open(port.clone(), baud).await.map(|l| (l, port, ids))
            }
            Err(e) => Err(e),
        };
        let Ok(mut p) = page.try_borrow_mut() else {
            // The page is always free between its own callbacks; a link
            // that cannot be attached is closed rather than leaked.
            if let Ok((mut link, ..)) = result {
                link.close();
            }
            return;
        };
        p.connecting = false;
        match result {
            Ok((link, port, ids)) => {
                p.serial = KeptPort {
                    port: Some(port),
                    usb_ids: ids.or(p.serial.usb_ids),
                };
                p.attach(Transport::Serial(link), ConnectionKind::Serial);
            }
            Err(e) => {
                p.say(&open_error_text(&e));
                p.render(true);
            }
        }
    });
}

/// `navigator.serial`'s connect and disconnect events.
pub fn listen(page: &Rc<RefCell<Page>>) {
    let Some(target) = serial().and_then(|s| s.dyn_into::<web_sys::EventTarget>().ok()) else {
        return;
    };
    let p = page.clone();
    super::dom::listen(&target, "disconnect", move |e: web_sys::Event| {
        let Ok(mut p) = p.try_borrow_mut() else {
            return;
        };
        // The port the event bubbled from (read as a plain property).
        let port = Reflect::get(&e, &"target".into()).unwrap_or(JsValue::NULL);
        let ours = matches!(&p.transport, Some(Transport::Serial(link)) if link.is_port(&port));
        if ours {
            p.close("Device disconnected (unplugged). Plug it in and press Connect.");
        }
    });
    let p = page.clone();
    super::dom::listen(&target, "connect", move |_: web_sys::Event| {
        if let Ok(p) = p.try_borrow()
            && p.transport.is_none()
            && !p.connecting
        {
            p.say("A serial device was plugged in: press Connect.");
        }
    });
}
