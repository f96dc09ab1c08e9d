//! The lesson widgets' 3D scenes, drawn by the Simulator's renderer.
//!
//! The Lessons module (its own wasm, which does not link the renderer)
//! calls [`scene_widget_render`] through `window.wasmBindings` with its 2D
//! canvas, the vehicle's attitude and its frames. The scene is drawn
//! offscreen by one [`Renderer`] kept for every widget of the page, on the
//! 3D view's own device when the view runs (waiting for it while it
//! starts), otherwise on a device opened once for the widgets; the pixels
//! are put into the canvas's 2D context. Renders run one at a time, and a
//! request that a newer one for the same canvas overtook while it waited is
//! skipped, so a widget whose slider moves fast ends on its last value.
//! What is drawn (validation, framing) is `widget_scene`, tested natively.

use super::dom;
use super::view3d::{self, SharedGpu};
use crate::render::{self, GpuContext, Renderer};
use crate::widget_scene::{WidgetScene, render_size};
use std::cell::{Cell, RefCell};
use wasm_bindgen::prelude::*;
use wasm_bindgen::{Clamped, JsCast};
use wasm_bindgen_futures::JsFuture;
use web_sys::{CanvasRenderingContext2d, HtmlCanvasElement, ImageData};

/// The pictures' colour format: 8-bit RGBA in sRGB, the bytes
/// `putImageData` takes, with no swizzle.
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Longest wait for a starting 3D view's device before the widgets open
/// their own \[ms\] (default: 10 000).
const VIEW_START_WAIT_MS: i32 = 10_000;
/// Pause between two looks at a starting view \[ms\] (default: 50).
const VIEW_POLL_MS: i32 = 50;

/// Whose device the widgets draw on.
enum Source {
    /// The 3D view's.
    View,
    /// The widgets' own, opened on a canvas that is never shown (kept here
    /// so that the device lives).
    Own(Box<GpuContext>),
}

/// The one renderer of every widget on the page, and its device.
struct Shared {
    source: Source,
    device: wgpu::Device,
    queue: wgpu::Queue,
    backend: &'static str,
    renderer: Renderer,
}

impl Shared {
    /// Can it still draw? The view's device counts while the view still
    /// hands out this same device (it restarts on a new one when it loses
    /// it); the own device while it is not lost.
    fn alive(&self) -> bool {
        match &self.source {
            Source::View => matches!(
                view3d::shared_gpu(),
                SharedGpu::Ready(device, _, _) if device == self.device
            ),
            Source::Own(gpu) => gpu.device_lost().is_none(),
        }
    }

    fn source_name(&self) -> &'static str {
        match self.source {
            Source::View => "view",
            Source::Own(_) => "own",
        }
    }
}

thread_local! {
    /// The renderer, between renders (a render holds it meanwhile).
    static SHARED: RefCell<Option<Shared>> = const { RefCell::new(None) };
    /// Why no device could be opened, once that failed: not tried again.
    static NO_DEVICE: RefCell<Option<String>> = const { RefCell::new(None) };
    /// Resolves when the last queued render is done (see [`Turn`]).
    static TAIL: RefCell<Option<js_sys::Promise>> = const { RefCell::new(None) };
    /// The newest request of each canvas with one queued or running.
    static LATEST: RefCell<Vec<(HtmlCanvasElement, u64)>> = const { RefCell::new(Vec::new()) };
    static NEXT_TICKET: Cell<u64> = const { Cell::new(0) };
}

/// Draw a lesson widget's 3D scene into `canvas` (an `HTMLCanvasElement`
/// with no context or a "2d" one), at the canvas's size (each side clamped
/// to 1…2048 px and the device's limit; the canvas is resized if clamped).
///
/// `euler_rad`: the vehicle's roll, pitch and yaw \[rad\] (3 numbers).
/// `frames`: 12 numbers per extra frame, `world_from_frame` row-major then
/// its origin \[m\]; at most 32 frames. Arrays or `Float64Array`s.
///
/// Resolves to `{rendered: true, backend, width, height, device}`
/// (`backend` "WebGPU" or "WebGL2", `device` "view" or "own"), or to
/// `{rendered: false, reason}` when a newer request for the same canvas
/// overtook this one, or the canvas left the document, before its turn.
/// Rejects with an `Error` saying why on bad input or without a GPU.
#[wasm_bindgen]
pub async fn scene_widget_render(
    canvas: JsValue,
    euler_rad: JsValue,
    frames: JsValue,
) -> Result<JsValue, JsValue> {
    let canvas: HtmlCanvasElement = canvas
        .dyn_into()
        .map_err(|_| error("scene_widget_render: canvas must be an HTMLCanvasElement"))?;
    let euler_rad = numbers(&euler_rad, "euler_rad")?;
    let frames = numbers(&frames, "frames")?;
    let scene = WidgetScene::parse(&euler_rad, &frames)
        .map_err(|e| error(&format!("scene_widget_render: {e}")))?;
    let ticket = claim(&canvas);
    let turn = Turn::wait().await;
    let outcome = if !is_latest(&canvas, ticket) {
        skipped("a newer request for this canvas replaced it")
    } else if !canvas.is_connected() {
        skipped("the canvas is no longer in the document")
    } else {
        draw(&canvas, &scene).await
    };
    release(&canvas, ticket);
    drop(turn);
    outcome
}

/// Numbers from a JS array or `Float64Array`.
fn numbers(value: &JsValue, name: &str) -> Result<Vec<f64>, JsValue> {
    if let Some(array) = value.dyn_ref::<js_sys::Float64Array>() {
        return Ok(array.to_vec());
    }
    if !js_sys::Array::is_array(value) {
        return Err(error(&format!(
            "scene_widget_render: {name} must be an array of numbers"
        )));
    }
    js_sys::Array::from(value)
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.as_f64()
                .ok_or_else(|| error(&format!("scene_widget_render: {name}[{i}] is not a number")))
        })
        .collect()
}

fn error(message: &str) -> JsValue {
    js_sys::Error::new(message).into()
}

fn object(entries: &[(&str, JsValue)]) -> Result<JsValue, JsValue> {
    let out = js_sys::Object::new();
    for (key, value) in entries {
        js_sys::Reflect::set(&out, &JsValue::from_str(key), value)?;
    }
    Ok(out.into())
}

fn skipped(reason: &str) -> Result<JsValue, JsValue> {
    object(&[
        ("rendered", JsValue::FALSE),
        ("reason", JsValue::from_str(reason)),
    ])
}

/// Record a new request for `canvas`; it is the canvas's newest.
fn claim(canvas: &HtmlCanvasElement) -> u64 {
    let ticket = NEXT_TICKET.with(|n| {
        let t = n.get().wrapping_add(1);
        n.set(t);
        t
    });
    LATEST.with(|l| {
        let mut latest = l.borrow_mut();
        match latest.iter_mut().find(|(c, _)| c == canvas) {
            Some(entry) => entry.1 = ticket,
            None => latest.push((canvas.clone(), ticket)),
        }
    });
    ticket
}

fn is_latest(canvas: &HtmlCanvasElement, ticket: u64) -> bool {
    LATEST.with(|l| l.borrow().iter().any(|(c, t)| c == canvas && *t == ticket))
}

/// Forget `canvas` once its newest request is done.
fn release(canvas: &HtmlCanvasElement, ticket: u64) {
    LATEST.with(|l| {
        l.borrow_mut()
            .retain(|(c, t)| !(c == canvas && *t == ticket))
    });
}

/// One render's turn: a chain of promises, each resolved when the render
/// before it is done (also if it failed), so renders run one at a time in
/// the order they were asked for.
struct Turn(Option<js_sys::Function>);

impl Turn {
    async fn wait() -> Self {
        let mut release = None;
        let mine = js_sys::Promise::new(&mut |resolve, _reject| release = Some(resolve));
        let before = TAIL.with(|t| t.borrow_mut().replace(mine));
        if let Some(before) = before {
            // It only ever resolves.
            let _ = JsFuture::from(before).await;
        }
        Turn(release)
    }
}

impl Drop for Turn {
    fn drop(&mut self) {
        if let Some(release) = self.0.take() {
            let _ = release.call0(&JsValue::UNDEFINED);
        }
    }
}

/// The renderer, set up on first use (and again after a lost device).
async fn shared() -> Result<Shared, String> {
    if let Some(shared) = SHARED.with(|s| s.borrow_mut().take())
        && shared.alive()
    {
        return Ok(shared);
    }
    if let Some(why) = NO_DEVICE.with(|n| n.borrow().clone()) {
        return Err(why);
    }
    let (source, device, queue, backend) = match view_gpu().await {
        Some((device, queue, backend)) => (Source::View, device, queue, backend),
        None => match own_gpu().await {
            Ok(gpu) => {
                let (device, queue, backend) =
                    (gpu.device.clone(), gpu.queue.clone(), gpu.backend_name());
                (Source::Own(Box::new(gpu)), device, queue, backend)
            }
            Err(why) => {
                NO_DEVICE.with(|n| *n.borrow_mut() = Some(why.clone()));
                return Err(why);
            }
        },
    };
    // Compiling the pipelines is the slow part (seconds on a software
    // GPU): once per device.
    let renderer = Renderer::init(&device, &queue, FORMAT, 1, 1);
    Ok(Shared {
        source,
        device,
        queue,
        backend,
        renderer,
    })
}

/// The 3D view's device, waiting up to [`VIEW_START_WAIT_MS`] while the
/// view starts.
async fn view_gpu() -> Option<(wgpu::Device, wgpu::Queue, &'static str)> {
    let mut waited_ms = 0;
    loop {
        match view3d::shared_gpu() {
            SharedGpu::Ready(device, queue, backend) => return Some((device, queue, backend)),
            SharedGpu::Starting if waited_ms < VIEW_START_WAIT_MS => {
                dom::sleep_ms(VIEW_POLL_MS).await;
                waited_ms += VIEW_POLL_MS;
            }
            SharedGpu::Starting | SharedGpu::Unavailable => return None,
        }
    }
}

/// A device of the widgets' own (WebGPU if the browser has an adapter,
/// else WebGL2), on a canvas that is never shown.
async fn own_gpu() -> Result<GpuContext, String> {
    let canvas = dom::document()
        .and_then(|d| d.create_element("canvas").ok())
        .and_then(|c| c.dyn_into::<HtmlCanvasElement>().ok())
        .ok_or_else(|| "no document to create a canvas in".to_owned())?;
    canvas.set_width(1);
    canvas.set_height(1);
    render::init_for_canvas(canvas, wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL)
        .await
        .map_err(|e| e.to_string())
}

/// Render `scene` at `canvas`'s size and put it into the canvas.
async fn draw(canvas: &HtmlCanvasElement, scene: &WidgetScene) -> Result<JsValue, JsValue> {
    let mut shared = shared().await.map_err(|e| error(&e))?;
    let max_side = shared.device.limits().max_texture_dimension_2d;
    let (width, height) = render_size(canvas.width(), canvas.height(), max_side);
    if (width, height) != (canvas.width(), canvas.height()) {
        canvas.set_width(width);
        canvas.set_height(height);
    }
    shared.renderer.resize(&shared.device, width, height);
    let camera = scene.camera(width as f32 / height as f32);
    shared
        .renderer
        .update(&shared.queue, &scene.scene_input(), &camera, 0.0);
    let rgba = render::render_to_rgba(
        &shared.device,
        &shared.queue,
        &shared.renderer,
        width,
        height,
    )
    .await;
    let (backend, device) = (shared.backend, shared.source_name());
    SHARED.with(|s| *s.borrow_mut() = Some(shared));
    let rgba = rgba.map_err(|e| error(&format!("the 3D scene could not be drawn: {e}")))?;
    let context = canvas
        .get_context("2d")
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into::<CanvasRenderingContext2d>().ok())
        .ok_or_else(|| error("the canvas has no 2D context (it already has another kind)"))?;
    let image = ImageData::new_with_u8_clamped_array_and_sh(Clamped(&rgba), width, height)?;
    context.put_image_data(&image, 0, 0)?;
    object(&[
        ("rendered", JsValue::TRUE),
        ("backend", JsValue::from_str(backend)),
        ("width", JsValue::from(width)),
        ("height", JsValue::from(height)),
        ("device", JsValue::from_str(device)),
    ])
}
