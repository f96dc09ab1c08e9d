//! The Device page's byte pipes: bytes in, bytes out, and a closed/error
//! event. Three implementations behind one enum: WebSerial, the in-browser
//! virtual quadcopter, and the test transport (the core `Vehicle` on a
//! level, motionless rig: no plant, for tests of the link alone).
//!
//! The protocol and the link logic are not here: they are core's `Ground`
//! and `Vehicle`; a transport only moves bytes.

use crate::devview::USB_FILTERS;
use js_sys::{Array, Object, Reflect, Uint8Array};
use quadlab_core::flight::commander::Reference;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::ComplementaryFilter;
use quadlab_core::flight::protocol::VehicleKind;
use quadlab_core::flight::protocol::messages::FirmwareVersion;
use quadlab_core::flight::stabilizer::{Stabilizer, StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::types::{SensorData, Setpoint};
use quadlab_core::flight::vehicle::{Vehicle, VehicleConfig};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::{VehicleParams, nalgebra::Vector3};
use quadlab_lab::virtual_quad::{VirtualQuad, VirtualQuadConfig};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

/// Something that happened to the pipe.
#[derive(Clone, Debug, PartialEq)]
pub enum TransportEvent {
    /// The device is gone (the readable closed, or it was unplugged).
    Lost(String),
    /// A recoverable read error (parity, framing, buffer overrun).
    Recoverable(String),
}

/// One byte pipe.
pub enum Transport {
    /// A WebSerial port.
    Serial(SerialLink),
    /// The virtual quadcopter (`quadlab_lab::virtual_quad`: the core
    /// vehicle on the paper's rig), stepped in real time in the page.
    Virtual(Box<VirtualLink>),
    /// The test transport: the core vehicle stepped in the page, no plant.
    Loopback(Box<Loopback>),
}

/// The virtual quadcopter and its clock origin.
pub struct VirtualLink {
    quad: VirtualQuad,
    /// Page time of the quadcopter's t = 0 [s].
    origin_s: f64,
}

/// Longest real-time catch-up of the virtual quadcopter per poll [s] (a
/// hidden tab's backlog beyond this is skipped, not simulated).
const MAX_CATCH_UP_S: f64 = 0.25;

impl VirtualLink {
    /// A virtual quadcopter on the rig, starting now.
    pub fn new(now_s: f64) -> Result<VirtualLink, String> {
        let quad = VirtualQuad::new(VirtualQuadConfig::default()).map_err(|e| e.to_string())?;
        Ok(VirtualLink {
            quad,
            origin_s: now_s,
        })
    }

    fn step_to(&mut self, now_s: f64, out: &mut Vec<u8>) {
        let behind_s = now_s - self.origin_s - self.quad.time_s();
        if behind_s > MAX_CATCH_UP_S {
            self.origin_s += behind_s - MAX_CATCH_UP_S;
        }
        self.quad.advance_to(now_s - self.origin_s);
        self.quad.drain_output(out);
    }
}

impl Transport {
    /// Send `bytes` (dropped if the pipe is closed).
    pub fn write(&mut self, now_s: f64, bytes: &[u8]) {
        match self {
            Transport::Serial(s) => s.write(bytes),
            Transport::Virtual(v) => v.quad.push_bytes(bytes),
            Transport::Loopback(l) => l.vehicle.on_bytes(now_s, bytes),
        }
    }

    /// Move the bytes received up to `now_s` [s] into `out`; an event if the
    /// pipe closed or erred since the last poll.
    pub fn poll(&mut self, now_s: f64, out: &mut Vec<u8>) -> Option<TransportEvent> {
        match self {
            Transport::Serial(s) => {
                let mut shared = s.shared.borrow_mut();
                out.append(&mut shared.rx);
                shared.events.pop()
            }
            Transport::Virtual(v) => {
                v.step_to(now_s, out);
                None
            }
            Transport::Loopback(l) => {
                l.step_to(now_s, out);
                None
            }
        }
    }

    /// Close the pipe (releases the serial port; the port is kept for the
    /// next Connect).
    pub fn close(&mut self) {
        if let Transport::Serial(s) = self {
            s.close();
        }
    }
}

/// The in-page vehicle.
pub struct Loopback {
    vehicle: Vehicle,
    /// The vehicle's clock [s] (stepped at its control period).
    now_s: f64,
}

/// The control period of the in-page vehicle [s] (the paper's 10 ms Task 2).
const CONTROL_PERIOD_S: f64 = 0.01;

/// Most control periods stepped per poll (a hidden tab catches up no
/// further than this, 1 s).
const MAX_STEPS_PER_POLL: u32 = 100;

impl Loopback {
    /// The test transport: the core vehicle on a level rig (no plant).
    pub fn test(now_s: f64) -> Option<Loopback> {
        let params = VehicleParams::default();
        let curve = ThrustCurve::example();
        let mut controller = default_controller_config(&params, &curve);
        controller.altitude_enabled = false;
        let config = StabilizerConfig {
            control_period_s: CONTROL_PERIOD_S,
            controller,
            supervisor: SupervisorConfig::default(),
        };
        let estimator = Estimator::Complementary(ComplementaryFilter::new(0.98, 9.81));
        let stabilizer = Stabilizer::new(
            &params,
            curve,
            config,
            estimator,
            Reference::hold(Setpoint::default()),
        )
        .ok()?;
        let vehicle = Vehicle::new(
            stabilizer,
            VehicleConfig {
                kind: VehicleKind::Virtual,
                firmware: FirmwareVersion::truncated(&format!(
                    "quadlab-web {} (test rig)",
                    quadlab_core::VERSION
                )),
            },
        )
        .ok()?;
        Some(Loopback { vehicle, now_s })
    }

    fn step_to(&mut self, now_s: f64, out: &mut Vec<u8>) {
        let level = SensorData {
            fresh: true,
            gyro_rad_s: Vector3::zeros(),
            accel_m_s2: Vector3::new(0.0, 0.0, 9.81),
            range_m: Some(0.5),
            truth: None,
        };
        let mut steps = 0;
        while self.now_s + CONTROL_PERIOD_S <= now_s && steps < MAX_STEPS_PER_POLL {
            self.now_s += CONTROL_PERIOD_S;
            let _ = self.vehicle.tick(self.now_s, &level);
            steps += 1;
        }
        if steps == MAX_STEPS_PER_POLL {
            self.now_s = now_s;
        }
        let outbox = self.vehicle.outbox_mut();
        out.extend_from_slice(outbox.pending());
        let n = outbox.pending().len();
        outbox.consume(n);
    }
}

#[derive(Default)]
struct SerialShared {
    rx: Vec<u8>,
    events: Vec<TransportEvent>,
    closed: bool,
}

/// An open WebSerial port: one reader loop, one writer.
pub struct SerialLink {
    port: JsValue,
    writer: JsValue,
    reader: Rc<RefCell<Option<JsValue>>>,
    shared: Rc<RefCell<SerialShared>>,
}

/// Why a port could not be opened, in words for the page.
pub fn open_error_text(error: &JsValue) -> String {
    let name = Reflect::get(error, &"name".into())
        .ok()
        .and_then(|n| n.as_string())
        .unwrap_or_default();
    let message = Reflect::get(error, &"message".into())
        .ok()
        .and_then(|n| n.as_string())
        .unwrap_or_default();
    match name.as_str() {
        "NotFoundError" => "No port was chosen (or permission was denied).".to_owned(),
        "SecurityError" | "NotAllowedError" => {
            "Permission denied: the browser refused access to serial ports.".to_owned()
        }
        "InvalidStateError" => "The port is already open in this page.".to_owned(),
        "NetworkError" => "The port is busy: another program (a terminal, ModemManager, another tab) holds it. Close it and try again.".to_owned(),
        _ => format!("The port could not be opened ({name}: {message})."),
    }
}

/// `navigator.serial`, if this browser has WebSerial.
pub fn serial() -> Option<JsValue> {
    let navigator: JsValue = web_sys::window()?.navigator().into();
    let serial = Reflect::get(&navigator, &"serial".into()).ok()?;
    (!serial.is_undefined() && !serial.is_null()).then_some(serial)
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
    JsFuture::from(js_sys::Promise::resolve(&v)).await
}

/// Ask the user for a port (needs a user gesture): the known adapters, or
/// every serial device with `show_all`.
pub async fn request_port(show_all: bool) -> Result<JsValue, JsValue> {
    let serial = serial().ok_or_else(|| JsValue::from_str("no WebSerial"))?;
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

/// Open `port` at `baud` and start reading.
pub async fn open(port: JsValue, baud: u32) -> Result<SerialLink, JsValue> {
    let options = Object::new();
    Reflect::set(&options, &"baudRate".into(), &baud.into())?;
    await_value(call1(&port, "open", &options)?).await?;
    let writable = Reflect::get(&port, &"writable".into())?;
    let writer = call0(&writable, "getWriter")?;
    let link = SerialLink {
        port,
        writer,
        reader: Rc::new(RefCell::new(None)),
        shared: Rc::new(RefCell::new(SerialShared::default())),
    };
    let port = link.port.clone();
    let reader_slot = link.reader.clone();
    let shared = link.shared.clone();
    wasm_bindgen_futures::spawn_local(async move {
        read_loop(port, reader_slot, shared).await;
    });
    Ok(link)
}

/// Read until the port's readable closes: a recoverable error (parity,
/// framing, overrun) makes a new readable; a closed one is a lost device.
async fn read_loop(
    port: JsValue,
    reader_slot: Rc<RefCell<Option<JsValue>>>,
    shared: Rc<RefCell<SerialShared>>,
) {
    loop {
        if shared.borrow().closed {
            return;
        }
        let readable = Reflect::get(&port, &"readable".into()).unwrap_or(JsValue::NULL);
        if readable.is_null() || readable.is_undefined() {
            lost(&shared, "the port's stream closed");
            return;
        }
        let Ok(reader) = call0(&readable, "getReader") else {
            lost(&shared, "the port could not be read");
            return;
        };
        *reader_slot.borrow_mut() = Some(reader.clone());
        loop {
            let Ok(promise) = call0(&reader, "read") else {
                break;
            };
            match await_value(promise).await {
                Ok(chunk) => {
                    let done = Reflect::get(&chunk, &"done".into())
                        .ok()
                        .is_some_and(|d| d.is_truthy());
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
                    let name = Reflect::get(&e, &"name".into())
                        .ok()
                        .and_then(|n| n.as_string())
                        .unwrap_or_default();
                    let _ = call0(&reader, "releaseLock");
                    if shared.borrow().closed {
                        return;
                    }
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
                    lost(&shared, "the device is gone (read failed)");
                    return;
                }
            }
        }
    }
}

fn lost(shared: &Rc<RefCell<SerialShared>>, why: &str) {
    let mut s = shared.borrow_mut();
    if !s.closed {
        s.closed = true;
        s.events.push(TransportEvent::Lost(why.to_owned()));
    }
}

impl SerialLink {
    fn write(&mut self, bytes: &[u8]) {
        if self.shared.borrow().closed || bytes.is_empty() {
            return;
        }
        let chunk = Uint8Array::from(bytes);
        if let Ok(promise) = call1(&self.writer, "write", &chunk) {
            let shared = self.shared.clone();
            wasm_bindgen_futures::spawn_local(async move {
                if await_value(promise).await.is_err() {
                    lost(&shared, "writing to the device failed");
                }
            });
        }
    }

    /// The port, kept for the next Connect.
    pub fn port(&self) -> JsValue {
        self.port.clone()
    }

    fn close(&mut self) {
        self.shared.borrow_mut().closed = true;
        let reader = self.reader.borrow_mut().take();
        let writer = self.writer.clone();
        let port = self.port.clone();
        wasm_bindgen_futures::spawn_local(async move {
            if let Some(reader) = reader
                && let Ok(p) = call0(&reader, "cancel")
            {
                let _ = await_value(p).await;
            }
            let _ = call0(&writer, "releaseLock");
            if let Ok(p) = call0(&port, "close") {
                let _ = await_value(p).await;
            }
        });
    }
}
