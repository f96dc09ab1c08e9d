//! The Simulator's 3D view: GPU start-up with a clear message when it cannot
//! start, a continuous render loop, canvas sizing (CSS size × device-pixel
//! ratio), and camera input from mouse, touch and keyboard.
//!
//! The view draws the scene the simulator page last handed to [`show`]
//! (the live session's state and motor layout); until then, a hover. The
//! simulation runs in its own frame loop (`sim`), so it also runs when no
//! graphics backend starts.

use super::{dom, router};
use crate::persist;
use crate::render::{
    self, CameraStep, FrameOutcome, GpuContext, OrbitCamera, Renderer, SceneInput,
};
use crate::route::Route;
use nalgebra::Vector3;
use quadlab_core::State;
use quadlab_core::model::params::{LayoutPreset, VehicleParams, VehicleSpec};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Element, HtmlCanvasElement, KeyboardEvent, PointerEvent, WheelEvent};

/// How often a lost GPU device is recreated before the view gives up.
const MAX_DEVICE_RESTARTS: u32 = 3;

/// Start the 3D view on `#view3d-canvas`, if the page has one.
pub fn start(document: &Document) {
    let Some(canvas) = dom::by_id::<HtmlCanvasElement>(document, "view3d-canvas") else {
        return;
    };
    let Some(figure) = document.get_element_by_id("view3d") else {
        return;
    };
    let camera = Rc::new(RefCell::new(stored_camera().unwrap_or_else(default_camera)));
    install_input(&canvas, &camera);
    if let Some(follow) = dom::by_id::<web_sys::HtmlInputElement>(document, "view3d-follow") {
        if let Some(stored) = stored_follow() {
            follow.set_checked(stored);
        }
        FOLLOW.with(|f| f.set(follow.checked()));
        let f2 = follow.clone();
        dom::listen(&follow, "change", move |_: web_sys::Event| {
            set_follow(f2.checked());
        });
    }
    let document = document.clone();
    wasm_bindgen_futures::spawn_local(async move {
        run(document, canvas, figure, camera, 0).await;
    });
}

/// Height of the shown hover [m].
const HOVER_HEIGHT_M: f64 = 1.0;

/// The camera looks at the hovering vehicle.
fn default_camera() -> OrbitCamera {
    let mut camera = OrbitCamera::default();
    camera.set_target(glam::Vec3::new(0.0, 0.0, HOVER_HEIGHT_M as f32));
    camera
}

/// The camera saved by an earlier visit, if storage holds a valid one.
fn stored_camera() -> Option<OrbitCamera> {
    let storage = dom::window()?.local_storage().ok()??;
    let text = storage.get_item(persist::CAMERA_KEY).ok()??;
    persist::camera_from_str(&text)
}

/// Save the camera so that a reload shows the same view (storage may be
/// unavailable or full: the view works without it).
/// The follow mode kept in `localStorage`, if valid.
fn stored_follow() -> Option<bool> {
    let storage = dom::window()?.local_storage().ok()??;
    persist::follow_from_str(&storage.get_item(persist::FOLLOW_KEY).ok()??)
}

/// Follow the vehicle or not, from now on and after a reload.
fn set_follow(follow: bool) {
    FOLLOW.with(|f| f.set(follow));
    if let Some(Ok(Some(storage))) = dom::window().map(|w| w.local_storage()) {
        let _ = storage.set_item(persist::FOLLOW_KEY, persist::follow_to_string(follow));
    }
}

fn store_camera(camera: &OrbitCamera) {
    if let Some(Ok(Some(storage))) = dom::window().map(|w| w.local_storage()) {
        let _ = storage.set_item(persist::CAMERA_KEY, &persist::camera_to_string(camera));
    }
}

/// The state the view shows until the simulator drives it: the default
/// vehicle hovering 1 m above the ground, its rotors at the hover speed.
fn shown_state() -> State {
    let speed = VehicleParams::new(VehicleSpec::with_default_values(LayoutPreset::X))
        .map(|p| p.hover_rotor_speed_rad_s())
        .unwrap_or(0.0);
    State::at_rest(Vector3::new(0.0, 0.0, HOVER_HEIGHT_M), speed)
}

thread_local! {
    /// The running view, for [`view3d_read_back`].
    static CURRENT: RefCell<Option<Rc<RefCell<View>>>> = const { RefCell::new(None) };
    /// The scene the simulator wants drawn next (see [`show`]).
    static LIVE_SCENE: RefCell<Option<SceneInput>> = const { RefCell::new(None) };
    /// Whether the camera follows the vehicle (the "Follow" checkbox).
    static FOLLOW: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
    /// The trail is to be forgotten at the next frame (see [`clear_trail`]).
    static TRAIL_CLEAR: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Forget the vehicle's trail at the next frame (a new run starts).
pub fn clear_trail() {
    TRAIL_CLEAR.with(|c| c.set(true));
}

/// The camera actually used for a frame: the user's camera, its target
/// moved along with the vehicle while following (so the user's pan stays an
/// offset from the vehicle). The stored camera is the user's, unmoved.
fn shown_camera(camera: &OrbitCamera, vehicle_position_m: glam::Vec3) -> OrbitCamera {
    let mut shown = *camera;
    if FOLLOW.with(std::cell::Cell::get) {
        let hover = glam::Vec3::new(0.0, 0.0, HOVER_HEIGHT_M as f32);
        shown.set_target(camera.target() + (vehicle_position_m - hover));
    }
    shown
}

/// Draw `scene` from the next frame on (the simulator calls this once per
/// animation frame with the live state; each frame adds the vehicle's
/// position to the fading trail). A view that starts later or restarts
/// after a lost device starts from the last scene handed over.
pub fn show(scene: SceneInput) {
    LIVE_SCENE.with(|c| *c.borrow_mut() = Some(scene));
}

/// Render the 3D view's current scene once more, offscreen on the same
/// device and renderer, and read it back: `{backend, frames, width, height,
/// rgba}` (`rgba`: a `Uint8Array`, rows top to bottom, sRGB).
///
/// A diagnostic hook: headless Chromium does not composite WebGPU canvases
/// into screenshots, so the end-to-end tests check WebGPU frames through it.
#[wasm_bindgen]
// The borrow is held across the read-back on purpose: the frame loop uses
// `try_borrow_mut` and skips frames meanwhile, so nothing can conflict.
#[allow(clippy::await_holding_refcell_ref)]
pub async fn view3d_read_back() -> Result<js_sys::Object, JsValue> {
    let view = CURRENT
        .with(|c| c.borrow().clone())
        .ok_or_else(|| JsValue::from_str("the 3D view is not running"))?;
    let view = view
        .try_borrow()
        .map_err(|_| JsValue::from_str("the 3D view is busy"))?;
    let (width, height) = view.renderer.size();
    let rgba = render::render_to_rgba(
        &view.gpu.device,
        &view.gpu.queue,
        &view.renderer,
        width,
        height,
    )
    .await
    .map_err(|e| JsValue::from_str(&e.to_string()))?;
    let out = js_sys::Object::new();
    let set = |k: &str, v: JsValue| js_sys::Reflect::set(&out, &JsValue::from_str(k), &v);
    set("backend", JsValue::from_str(view.gpu.backend_name()))?;
    let presentation = match view.gpu.presentation() {
        render::Presentation::ReadBack => "read-back",
        _ => "surface",
    };
    set("presentation", JsValue::from_str(presentation))?;
    set("frames", JsValue::from_f64(view.frames as f64))?;
    set("width", JsValue::from(width))?;
    set("height", JsValue::from(height))?;
    set("rgba", js_sys::Uint8Array::from(rgba.as_slice()).into())?;
    Ok(out)
}

/// The 3D view's GPU, as other offscreen renderers on the page see it.
pub enum SharedGpu {
    /// The view runs: its device, its queue and its backend's name.
    Ready(wgpu::Device, wgpu::Queue, &'static str),
    /// The view is starting, or restarting after a lost device.
    Starting,
    /// No view on this page, or it has given up.
    Unavailable,
}

/// The running view's device, for the lesson widgets' offscreen renderer
/// (`scene_widget`), which draws on the same device rather than opening
/// another. A lost device is not handed out: the view is then restarting.
pub fn shared_gpu() -> SharedGpu {
    let lost = match CURRENT.with(|c| c.borrow().clone()) {
        Some(view) => match view.try_borrow() {
            Ok(view) if view.gpu.device_lost().is_none() => {
                let gpu = &view.gpu;
                return SharedGpu::Ready(gpu.device.clone(), gpu.queue.clone(), gpu.backend_name());
            }
            _ => true,
        },
        None => false,
    };
    let Some(document) = dom::document() else {
        return SharedGpu::Unavailable;
    };
    let (Some(figure), Some(_)) = (
        document.get_element_by_id("view3d"),
        document.get_element_by_id("view3d-canvas"),
    ) else {
        return SharedGpu::Unavailable;
    };
    let classes = figure.class_list();
    // A lost device is noticed (and "running" removed) at the next frame.
    if classes.contains("failed") || (classes.contains("running") && !lost) {
        SharedGpu::Unavailable
    } else {
        SharedGpu::Starting
    }
}

/// The animation-frame callback, kept alive while the loop runs.
type FrameCallback = Closure<dyn FnMut(f64)>;

struct View {
    gpu: GpuContext,
    renderer: Renderer,
    scene: SceneInput,
    last_time_ms: Option<f64>,
    frames: u64,
    /// The camera as last saved to storage.
    saved_camera: Option<OrbitCamera>,
}

async fn run(
    document: Document,
    canvas: HtmlCanvasElement,
    figure: Element,
    camera: Rc<RefCell<OrbitCamera>>,
    restarts: u32,
) {
    let backends = wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL;
    let mut gpu = match render::init_for_canvas(canvas.clone(), backends).await {
        Ok(gpu) => gpu,
        Err(err) => {
            show_failure(&document, &figure, &explain(&err.to_string()));
            return;
        }
    };
    let (width, height) = canvas_size(&canvas, gpu.max_texture_dimension());
    gpu.resize(width, height);
    let renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), width, height);
    dom::set_text(
        &document,
        "status-backend",
        &format!(
            "Graphics: {}{}",
            gpu.backend_name(),
            match gpu.presentation() {
                render::Presentation::ReadBack => " (software renderer: frames by read-back)",
                _ => "",
            }
        ),
    );
    let _ = figure.class_list().remove_1("failed");
    let _ = figure.class_list().add_1("running");
    let view = Rc::new(RefCell::new(View {
        gpu,
        renderer,
        scene: LIVE_SCENE
            .with(|c| c.borrow().clone())
            .unwrap_or_else(|| SceneInput::new(shown_state())),
        last_time_ms: None,
        frames: 0,
        saved_camera: None,
    }));
    CURRENT.with(|c| *c.borrow_mut() = Some(view.clone()));
    animate(document, canvas, figure, camera, view, restarts);
}

/// The render loop: one frame per animation frame while the simulator is
/// shown; a lost device restarts the view.
fn animate(
    document: Document,
    canvas: HtmlCanvasElement,
    figure: Element,
    camera: Rc<RefCell<OrbitCamera>>,
    view: Rc<RefCell<View>>,
    restarts: u32,
) {
    let slot: Rc<RefCell<Option<FrameCallback>>> = Rc::new(RefCell::new(None));
    let slot2 = slot.clone();
    *slot.borrow_mut() = Some(Closure::new(move |time_ms: f64| {
        // A read-back (`view3d_read_back`) may hold the view across an
        // await: skip the frame rather than fight over it.
        let Ok(mut current) = view.try_borrow_mut() else {
            if let (Some(window), Some(cb)) = (dom::window(), slot2.borrow().as_ref()) {
                let _ = window.request_animation_frame(cb.as_ref().unchecked_ref());
            }
            return;
        };
        let lost = current.gpu.device_lost();
        if let Some(why) = lost {
            slot2.borrow_mut().take();
            let _ = figure.class_list().remove_1("running");
            if restarts < MAX_DEVICE_RESTARTS {
                dom::warn(&format!("QuadLab: {why}; recreating the 3D view"));
                dom::set_text(
                    &document,
                    "view3d-message",
                    "The graphics device was lost; restarting the 3D view…",
                );
                let (d, c, f, cam) = (
                    document.clone(),
                    canvas.clone(),
                    figure.clone(),
                    camera.clone(),
                );
                // A lost context cannot be reused, and a canvas that had a
                // WebGPU context cannot give a WebGL2 one: restart on a
                // fresh canvas element in the same place.
                let c = fresh_canvas(&c).unwrap_or(c);
                install_input(&c, &cam);
                wasm_bindgen_futures::spawn_local(async move {
                    run(d, c, f, cam, restarts + 1).await;
                });
            } else {
                show_failure(
                    &document,
                    &figure,
                    "The graphics device was lost several times, so the 3D view has stopped. Reload the page to try again.",
                );
            }
            return;
        }
        if router::current() == Route::Sim {
            frame(&document, &canvas, &camera, &mut current, time_ms);
        } else {
            current.last_time_ms = None;
        }
        if let (Some(window), Some(cb)) = (dom::window(), slot2.borrow().as_ref()) {
            let _ = window.request_animation_frame(cb.as_ref().unchecked_ref());
        }
    }));
    if let (Some(window), Some(cb)) = (dom::window(), slot.borrow().as_ref()) {
        let _ = window.request_animation_frame(cb.as_ref().unchecked_ref());
    }
}

fn frame(
    document: &Document,
    canvas: &HtmlCanvasElement,
    camera: &RefCell<OrbitCamera>,
    view: &mut View,
    time_ms: f64,
) {
    let dt_secs = view
        .last_time_ms
        .map(|last| ((time_ms - last) / 1000.0).clamp(0.0, 0.1))
        .unwrap_or(0.0);
    view.last_time_ms = Some(time_ms);
    let (width, height) = canvas_size(canvas, view.gpu.max_texture_dimension());
    if (width, height) != view.gpu.size() {
        view.gpu.resize(width, height);
        view.renderer.resize(&view.gpu.device, width, height);
    }
    if let Some(scene) = LIVE_SCENE.with(|c| c.borrow_mut().take()) {
        view.scene = scene;
    }
    if TRAIL_CLEAR.with(|c| c.replace(false)) {
        view.renderer.clear_trail();
    }
    // The renderer skips points nearer than its spacing, so a paused
    // vehicle adds nothing.
    view.renderer.push_trail(&view.scene.state.position);
    let cam = *camera.borrow();
    if view.saved_camera != Some(cam) {
        store_camera(&cam);
        view.saved_camera = Some(cam);
    }
    let p = view.scene.state.position;
    let shown = shown_camera(&cam, glam::Vec3::new(p.x as f32, p.y as f32, p.z as f32));
    view.renderer
        .update(&view.gpu.queue, &view.scene, &shown, dt_secs as f32);
    match view.gpu.present(&view.renderer) {
        FrameOutcome::Presented => {}
        // Outdated or timed-out surface: try again next frame. Queued: a
        // read-back frame is on its way, nothing new on the canvas yet.
        FrameOutcome::Skipped | FrameOutcome::Queued => return,
    }
    view.frames += 1;
    if view.frames == 1 {
        if let Some(perf) = dom::window().and_then(|w| w.performance()) {
            let _ = perf.mark("quadlab-first-frame");
        }
        if let Some(body) = document.body() {
            let _ = body.set_attribute("data-first-frame", &format!("{time_ms:.0}"));
        }
    }
}

/// Replace `old` in the document by a shallow copy (same attributes, no
/// context, no listeners) and return the copy.
fn fresh_canvas(old: &HtmlCanvasElement) -> Option<HtmlCanvasElement> {
    let copy = old
        .clone_node()
        .ok()?
        .dyn_into::<HtmlCanvasElement>()
        .ok()?;
    old.replace_with_with_node_1(&copy).ok()?;
    Some(copy)
}

/// The canvas's CSS size in device pixels, at least 1×1 and at most the
/// adapter's texture limit.
fn canvas_size(canvas: &HtmlCanvasElement, max_dim: u32) -> (u32, u32) {
    let dpr = dom::window().map(|w| w.device_pixel_ratio()).unwrap_or(1.0);
    let w = (f64::from(canvas.client_width()) * dpr).round();
    let h = (f64::from(canvas.client_height()) * dpr).round();
    let clamp = |v: f64| (v.max(1.0) as u32).min(max_dim.max(1));
    (clamp(w), clamp(h))
}

fn explain(error: &str) -> String {
    format!(
        "The 3D view cannot start: this browser offers neither WebGPU nor WebGL2, or has them turned off. \
         Everything else on the page still works; a current Chrome, Edge, Firefox or Safari with \
         hardware acceleration enabled shows the view.\n\nTechnical detail: {error}"
    )
}

fn show_failure(document: &Document, figure: &Element, message: &str) {
    dom::warn(&format!("QuadLab: {message}"));
    dom::set_text(document, "view3d-message", message);
    dom::set_text(document, "status-backend", "Graphics: unavailable");
    let _ = figure.class_list().remove_1("running");
    let _ = figure.class_list().add_1("failed");
}

/// Mouse, touch (one finger orbits, two pinch-zoom and pan) and keyboard
/// camera control on the canvas.
fn install_input(canvas: &HtmlCanvasElement, camera: &Rc<RefCell<OrbitCamera>>) {
    #[derive(Default)]
    struct Pointers {
        /// Active pointers: id → last position [CSS px].
        active: Vec<(i32, f32, f32)>,
        /// Distance between two touches at the last move [CSS px].
        pinch: Option<f32>,
    }
    let pointers = Rc::new(RefCell::new(Pointers::default()));

    {
        let (p, c) = (pointers.clone(), canvas.clone());
        dom::listen(canvas, "pointerdown", move |e: PointerEvent| {
            let _ = c.set_pointer_capture(e.pointer_id());
            let _ = c.focus();
            let mut p = p.borrow_mut();
            p.active.retain(|(id, _, _)| *id != e.pointer_id());
            p.active
                .push((e.pointer_id(), e.client_x() as f32, e.client_y() as f32));
            p.pinch = None;
        });
    }
    {
        let (p, cam) = (pointers.clone(), camera.clone());
        dom::listen(canvas, "pointermove", move |e: PointerEvent| {
            let mut p = p.borrow_mut();
            let (x, y) = (e.client_x() as f32, e.client_y() as f32);
            let Some(idx) = p.active.iter().position(|(id, _, _)| *id == e.pointer_id()) else {
                return;
            };
            let (_, lx, ly) = p.active[idx];
            p.active[idx] = (e.pointer_id(), x, y);
            let (dx, dy) = (x - lx, y - ly);
            let mut cam = cam.borrow_mut();
            if p.active.len() >= 2 {
                let (_, ax, ay) = p.active[0];
                let (_, bx, by) = p.active[1];
                let dist = ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt();
                if let Some(last) = p.pinch.filter(|l| *l > 1.0 && dist > 1.0) {
                    cam.zoom(last / dist);
                }
                p.pinch = Some(dist);
                cam.pan(dx * 0.5, dy * 0.5);
            } else if e.shift_key() || e.buttons() & 2 != 0 || e.buttons() & 4 != 0 {
                cam.pan(dx, dy);
            } else {
                cam.orbit(dx, dy);
            }
            e.prevent_default();
        });
    }
    for ev in ["pointerup", "pointercancel"] {
        let p = pointers.clone();
        dom::listen(canvas, ev, move |e: PointerEvent| {
            let mut p = p.borrow_mut();
            p.active.retain(|(id, _, _)| *id != e.pointer_id());
            p.pinch = None;
        });
    }
    dom::listen(canvas, "contextmenu", move |e: web_sys::Event| {
        e.prevent_default()
    });
    {
        let cam = camera.clone();
        dom::listen(canvas, "wheel", move |e: WheelEvent| {
            e.prevent_default();
            // One wheel notch (~100 px) zooms by about 10 %.
            let factor = (e.delta_y() as f32 * 0.001).exp();
            cam.borrow_mut().zoom(factor);
        });
    }
    {
        let cam = camera.clone();
        dom::listen(canvas, "keydown", move |e: KeyboardEvent| {
            let step = match (e.key().as_str(), e.shift_key()) {
                ("ArrowLeft", false) => CameraStep::OrbitLeft,
                ("ArrowRight", false) => CameraStep::OrbitRight,
                ("ArrowUp", false) => CameraStep::OrbitUp,
                ("ArrowDown", false) => CameraStep::OrbitDown,
                ("ArrowLeft", true) => CameraStep::PanLeft,
                ("ArrowRight", true) => CameraStep::PanRight,
                ("ArrowUp", true) => CameraStep::PanUp,
                ("ArrowDown", true) => CameraStep::PanDown,
                ("+", _) | ("=", _) => CameraStep::ZoomIn,
                ("-", _) | ("_", _) => CameraStep::ZoomOut,
                ("f", _) | ("F", _) => {
                    let follow = !FOLLOW.with(std::cell::Cell::get);
                    set_follow(follow);
                    if let Some(doc) = dom::document()
                        && let Some(b) =
                            dom::by_id::<web_sys::HtmlInputElement>(&doc, "view3d-follow")
                    {
                        b.set_checked(follow);
                    }
                    e.prevent_default();
                    return;
                }
                ("Home", _) => {
                    *cam.borrow_mut() = default_camera();
                    e.prevent_default();
                    return;
                }
                _ => return,
            };
            e.prevent_default();
            cam.borrow_mut().step(step);
        });
    }
}
