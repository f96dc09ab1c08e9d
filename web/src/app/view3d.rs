//! The wgpu 3D view as a component a page's frame loop drives: GPU
//! start-up with a clear message when it cannot start, canvas sizing (CSS
//! size × device-pixel ratio), camera input from mouse, touch and keyboard,
//! and lost-device recovery.
//!
//! A page makes one [`View3d`] per canvas and calls [`View3d::frame`] from
//! its one frame loop (`frame_loop`) with the scene of that frame; the view
//! hands it to `Renderer::update` (where nalgebra becomes glam) and
//! presents. Until the GPU is up, frames are skipped; the page's own work
//! (physics, plots, text) runs regardless, so it also runs when no graphics
//! backend starts.

use super::dom;
use crate::persist;
use crate::render::{
    self, CameraStep, FrameOutcome, GpuContext, OrbitCamera, Renderer, SceneInput,
};
use nalgebra::Vector3;
use quadlab_core::State;
use quadlab_core::model::params::{LayoutPreset, VehicleParams, VehicleSpec};
use std::cell::{Cell, RefCell};
use std::rc::{Rc, Weak};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Element, HtmlCanvasElement, KeyboardEvent, PointerEvent, WheelEvent};

/// How often a lost GPU device is recreated before the view gives up.
const MAX_DEVICE_RESTARTS: u32 = 3;

/// Height of the shown hover [m].
const HOVER_HEIGHT_M: f64 = 1.0;

/// The Simulator's view: the figure id [`view3d_read_back`] and
/// [`shared_gpu`] mean by default.
pub const SIM_VIEW: &str = "view3d";

/// Where a view lives in the document and what it keeps.
#[derive(Clone, Copy, Debug)]
pub struct ViewConfig {
    /// The `<figure>` (gets the classes `running` / `failed`).
    pub figure_id: &'static str,
    /// The `<canvas>` inside it.
    pub canvas_id: &'static str,
    /// The start-up and failure message.
    pub message_id: &'static str,
    /// The "Camera follows the vehicle" checkbox, if the view has one.
    pub follow_id: Option<&'static str>,
    /// Keep the camera and the follow mode over a reload.
    pub persist: bool,
    /// The page's main view: it reports the backend in the status line and
    /// marks the first frame (`data-first-frame`, `quadlab-first-frame`).
    pub primary: bool,
}

impl ViewConfig {
    /// The Simulator page's view (`#view3d` in `index.html`).
    pub const SIM: ViewConfig = ViewConfig {
        figure_id: SIM_VIEW,
        canvas_id: "view3d-canvas",
        message_id: "view3d-message",
        follow_id: Some("view3d-follow"),
        persist: true,
        primary: true,
    };
}

/// The GPU side of a running view.
struct Gpu {
    gpu: GpuContext,
    renderer: Renderer,
    frames: u64,
}

enum Phase {
    /// Not started yet (see [`View3d::frame`]).
    Idle,
    /// Waiting for the adapter and device.
    Starting,
    Running(Rc<RefCell<Gpu>>),
    /// Gave up; the message says why.
    Failed,
}

struct Inner {
    doc: Document,
    config: ViewConfig,
    figure: Element,
    canvas: RefCell<HtmlCanvasElement>,
    camera: Rc<RefCell<OrbitCamera>>,
    follow: Cell<bool>,
    phase: RefCell<Phase>,
    restarts: Cell<u32>,
    /// The trail is to be forgotten at the next frame.
    trail_clear: Cell<bool>,
    last_time_ms: Cell<Option<f64>>,
    /// The camera as last saved to storage.
    saved_camera: Cell<Option<OrbitCamera>>,
}

/// One 3D view on one canvas, driven by its page's frame loop.
#[derive(Clone)]
pub struct View3d {
    inner: Rc<Inner>,
}

thread_local! {
    /// The views of the page by figure id, for the test hook
    /// [`view3d_read_back`] and for [`shared_gpu`].
    static VIEWS: RefCell<Vec<(&'static str, Weak<Inner>)>> = const { RefCell::new(Vec::new()) };
}

impl View3d {
    /// The view on `config`'s canvas, if the document has it. The GPU
    /// starts at the first [`View3d::frame`], or at once with
    /// [`View3d::start`].
    pub fn new(document: &Document, config: ViewConfig) -> Option<View3d> {
        let canvas = dom::by_id::<HtmlCanvasElement>(document, config.canvas_id)?;
        let figure = document.get_element_by_id(config.figure_id)?;
        let stored = if config.persist {
            stored_camera()
        } else {
            None
        };
        let camera = Rc::new(RefCell::new(stored.unwrap_or_else(default_camera)));
        let inner = Rc::new(Inner {
            doc: document.clone(),
            config,
            figure,
            canvas: RefCell::new(canvas.clone()),
            camera,
            follow: Cell::new(true),
            phase: RefCell::new(Phase::Idle),
            restarts: Cell::new(0),
            trail_clear: Cell::new(false),
            last_time_ms: Cell::new(None),
            saved_camera: Cell::new(None),
        });
        let view = View3d { inner };
        view.install_input(&canvas);
        if let Some(follow) = config
            .follow_id
            .and_then(|id| dom::by_id::<web_sys::HtmlInputElement>(document, id))
        {
            if config.persist
                && let Some(stored) = stored_follow()
            {
                follow.set_checked(stored);
            }
            view.inner.follow.set(follow.checked());
            let (f2, weak) = (follow.clone(), Rc::downgrade(&view.inner));
            dom::listen(&follow, "change", move |_: web_sys::Event| {
                if let Some(inner) = weak.upgrade() {
                    View3d { inner }.set_follow(f2.checked());
                }
            });
        }
        VIEWS.with(|v| {
            v.borrow_mut()
                .push((config.figure_id, Rc::downgrade(&view.inner)))
        });
        Some(view)
    }

    /// Whether the view has shown a frame or given up (a page may wait
    /// for this before work that would delay the first frame).
    pub fn settled(&self) -> bool {
        match &*self.inner.phase.borrow() {
            Phase::Failed => true,
            Phase::Running(gpu) => gpu.try_borrow().is_ok_and(|g| g.frames > 0),
            Phase::Idle | Phase::Starting => false,
        }
    }

    /// Start the GPU now rather than at the first frame.
    pub fn start(&self) {
        if matches!(*self.inner.phase.borrow(), Phase::Idle) {
            self.spawn_start();
        }
    }

    fn spawn_start(&self) {
        *self.inner.phase.borrow_mut() = Phase::Starting;
        let inner = self.inner.clone();
        wasm_bindgen_futures::spawn_local(async move {
            View3d { inner }.init().await;
        });
    }

    /// Forget the vehicle's trail at the next frame (a new run starts).
    pub fn clear_trail(&self) {
        self.inner.trail_clear.set(true);
    }

    /// The page is not shown: the next frame does not count the time away
    /// in the rotor animation.
    pub fn away(&self) {
        self.inner.last_time_ms.set(None);
    }

    /// Follow the vehicle or not, from now on (and after a reload, if the
    /// view persists).
    fn set_follow(&self, follow: bool) {
        self.inner.follow.set(follow);
        if self.inner.config.persist
            && let Some(Ok(Some(storage))) = dom::window().map(|w| w.local_storage())
        {
            let _ = storage.set_item(persist::FOLLOW_KEY, persist::follow_to_string(follow));
        }
    }

    /// Draw `scene` for the animation frame at `time_ms` [ms] (each frame
    /// adds the vehicle's position to the fading trail). Starts the GPU at
    /// the first call; skips the frame while it starts, while a read-back
    /// holds the view, or after it failed; restarts it after a lost device.
    pub fn frame(&self, scene: &SceneInput, time_ms: f64) {
        let running = match &*self.inner.phase.borrow() {
            Phase::Running(gpu) => Some(gpu.clone()),
            Phase::Idle => None,
            Phase::Starting | Phase::Failed => return,
        };
        let Some(gpu) = running else {
            self.spawn_start();
            return;
        };
        // A read-back (`view3d_read_back`) may hold the view across an
        // await: skip the frame rather than fight over it.
        let Ok(mut current) = gpu.try_borrow_mut() else {
            return;
        };
        if let Some(why) = current.gpu.device_lost() {
            drop(current);
            self.lost(&why);
            return;
        }
        self.draw(&mut current, scene, time_ms);
    }

    fn lost(&self, why: &str) {
        let inner = &self.inner;
        let _ = inner.figure.class_list().remove_1("running");
        let restarts = inner.restarts.get();
        if restarts >= MAX_DEVICE_RESTARTS {
            *inner.phase.borrow_mut() = Phase::Failed;
            self.show_failure(
                "The graphics device was lost several times, so the 3D view has stopped. Reload the page to try again.",
            );
            return;
        }
        inner.restarts.set(restarts + 1);
        dom::warn(&format!("QuadLab: {why}; recreating the 3D view"));
        dom::set_text(
            &inner.doc,
            inner.config.message_id,
            "The graphics device was lost; restarting the 3D view…",
        );
        // A lost context cannot be reused, and a canvas that had a WebGPU
        // context cannot give a WebGL2 one: restart on a fresh canvas
        // element in the same place.
        let old = inner.canvas.borrow().clone();
        let canvas = fresh_canvas(&old).unwrap_or(old);
        self.install_input(&canvas);
        *inner.canvas.borrow_mut() = canvas;
        self.spawn_start();
    }

    async fn init(self) {
        let inner = &self.inner;
        let canvas = inner.canvas.borrow().clone();
        let backends = wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL;
        let mut gpu = match render::init_for_canvas(canvas.clone(), backends).await {
            Ok(gpu) => gpu,
            Err(err) => {
                *inner.phase.borrow_mut() = Phase::Failed;
                self.show_failure(&explain(&err.to_string()));
                return;
            }
        };
        if inner.config.primary {
            dom::mark("quadlab-gpu-device");
        }
        let (width, height) = canvas_size(&canvas, gpu.max_texture_dimension());
        gpu.resize(width, height);
        let renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), width, height);
        if inner.config.primary {
            dom::mark("quadlab-renderer-ready");
            dom::set_text(
                &inner.doc,
                "status-backend",
                &format!(
                    "Graphics: {}{}",
                    gpu.backend_name(),
                    match gpu.presentation() {
                        render::Presentation::ReadBack =>
                            " (software renderer: frames by read-back)",
                        _ => "",
                    }
                ),
            );
        }
        let _ = inner.figure.class_list().remove_1("failed");
        let _ = inner.figure.class_list().add_1("running");
        inner.last_time_ms.set(None);
        *inner.phase.borrow_mut() = Phase::Running(Rc::new(RefCell::new(Gpu {
            gpu,
            renderer,
            frames: 0,
        })));
    }

    fn draw(&self, view: &mut Gpu, scene: &SceneInput, time_ms: f64) {
        let inner = &self.inner;
        let dt_secs = inner
            .last_time_ms
            .get()
            .map(|last| ((time_ms - last) / 1000.0).clamp(0.0, 0.1))
            .unwrap_or(0.0);
        inner.last_time_ms.set(Some(time_ms));
        let canvas = inner.canvas.borrow().clone();
        let (width, height) = canvas_size(&canvas, view.gpu.max_texture_dimension());
        if (width, height) != view.gpu.size() {
            view.gpu.resize(width, height);
            view.renderer.resize(&view.gpu.device, width, height);
        }
        if inner.trail_clear.replace(false) {
            view.renderer.clear_trail();
        }
        // The renderer skips points nearer than its spacing, so a paused
        // vehicle adds nothing.
        view.renderer.push_trail(&scene.state.position);
        let cam = *inner.camera.borrow();
        if inner.config.persist && inner.saved_camera.get() != Some(cam) {
            store_camera(&cam);
            inner.saved_camera.set(Some(cam));
        }
        let shown = shown_camera(
            &cam,
            render::world_point(&scene.state.position),
            inner.follow.get(),
        );
        view.renderer
            .update(&view.gpu.queue, scene, &shown, dt_secs as f32);
        match view.gpu.present(&view.renderer) {
            FrameOutcome::Presented => {}
            // Outdated or timed-out surface: try again next frame. Queued: a
            // read-back frame is on its way, nothing new on the canvas yet.
            FrameOutcome::Skipped | FrameOutcome::Queued => return,
        }
        view.frames += 1;
        if view.frames == 1 && inner.config.primary {
            dom::mark("quadlab-first-frame");
            if let Some(body) = inner.doc.body() {
                let _ = body.set_attribute("data-first-frame", &format!("{time_ms:.0}"));
            }
        }
    }

    fn show_failure(&self, message: &str) {
        let inner = &self.inner;
        dom::warn(&format!("QuadLab: {message}"));
        dom::set_text(&inner.doc, inner.config.message_id, message);
        if inner.config.primary {
            dom::set_text(&inner.doc, "status-backend", "Graphics: unavailable");
        }
        let _ = inner.figure.class_list().remove_1("running");
        let _ = inner.figure.class_list().add_1("failed");
    }
}

/// The hover point in graphics coordinates.
fn hover_point() -> glam::Vec3 {
    render::world_point(&Vector3::new(0.0, 0.0, HOVER_HEIGHT_M))
}

/// The camera looks at the hovering vehicle.
fn default_camera() -> OrbitCamera {
    let mut camera = OrbitCamera::default();
    camera.set_target(hover_point());
    camera
}

/// The camera saved by an earlier visit, if storage holds a valid one.
fn stored_camera() -> Option<OrbitCamera> {
    let storage = dom::window()?.local_storage().ok()??;
    let text = storage.get_item(persist::CAMERA_KEY).ok()??;
    persist::camera_from_str(&text)
}

/// The follow mode kept in `localStorage`, if valid.
fn stored_follow() -> Option<bool> {
    let storage = dom::window()?.local_storage().ok()??;
    persist::follow_from_str(&storage.get_item(persist::FOLLOW_KEY).ok()??)
}

/// Save the camera so that a reload shows the same view (storage may be
/// unavailable or full: the view works without it).
fn store_camera(camera: &OrbitCamera) {
    if let Some(Ok(Some(storage))) = dom::window().map(|w| w.local_storage()) {
        let _ = storage.set_item(persist::CAMERA_KEY, &persist::camera_to_string(camera));
    }
}

/// What a view shows when its page has nothing to show yet: the default
/// vehicle hovering 1 m above the ground, its rotors at the hover speed.
pub fn hover_scene() -> SceneInput {
    let speed = VehicleParams::new(VehicleSpec::with_default_values(LayoutPreset::X))
        .map(|p| p.hover_rotor_speed_rad_s())
        .unwrap_or(0.0);
    SceneInput::new(State::at_rest(
        Vector3::new(0.0, 0.0, HOVER_HEIGHT_M),
        speed,
    ))
}

/// The camera actually used for a frame: the user's camera, its target
/// moved along with the vehicle while following (so the user's pan stays an
/// offset from the vehicle). The stored camera is the user's, unmoved.
fn shown_camera(camera: &OrbitCamera, vehicle_position_m: glam::Vec3, follow: bool) -> OrbitCamera {
    let mut shown = *camera;
    if follow {
        shown.set_target(camera.target() + (vehicle_position_m - hover_point()));
    }
    shown
}

/// The running view of figure `id`, if any.
fn find(id: &str) -> Option<Rc<Inner>> {
    VIEWS.with(|v| {
        v.borrow()
            .iter()
            .find(|(fid, _)| *fid == id)
            .and_then(|(_, w)| w.upgrade())
    })
}

/// Render a 3D view's current scene once more, offscreen on the same
/// device and renderer, and read it back: `{backend, frames, width, height,
/// rgba}` (`rgba`: a `Uint8Array`, rows top to bottom, sRGB). `figure_id`
/// picks the view (default: the Simulator's, `view3d`; the Device page's
/// is `device-view3d`).
///
/// A diagnostic hook: headless Chromium does not composite WebGPU canvases
/// into screenshots, so the end-to-end tests check WebGPU frames through it.
#[wasm_bindgen]
// The borrow is held across the read-back on purpose: the frame loop uses
// `try_borrow_mut` and skips frames meanwhile, so nothing can conflict.
#[allow(clippy::await_holding_refcell_ref)]
pub async fn view3d_read_back(figure_id: Option<String>) -> Result<js_sys::Object, JsValue> {
    let id = figure_id.unwrap_or_else(|| SIM_VIEW.to_owned());
    let not_running = || JsValue::from_str(&format!("the 3D view '{id}' is not running"));
    let inner = find(&id).ok_or_else(not_running)?;
    let gpu = match &*inner.phase.borrow() {
        Phase::Running(gpu) => gpu.clone(),
        _ => return Err(not_running()),
    };
    let view = gpu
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

/// The Simulator view's device, for the lesson widgets' offscreen renderer
/// (`scene_widget`), which draws on the same device rather than opening
/// another. A lost device is not handed out: the view is then restarting.
pub fn shared_gpu() -> SharedGpu {
    let Some(inner) = find(SIM_VIEW) else {
        return SharedGpu::Unavailable;
    };
    match &*inner.phase.borrow() {
        Phase::Running(gpu) => match gpu.try_borrow() {
            Ok(view) if view.gpu.device_lost().is_none() => {
                let g = &view.gpu;
                SharedGpu::Ready(g.device.clone(), g.queue.clone(), g.backend_name())
            }
            _ => SharedGpu::Starting,
        },
        Phase::Idle | Phase::Starting => SharedGpu::Starting,
        Phase::Failed => SharedGpu::Unavailable,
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

/// Mouse, touch (one finger orbits, two pinch-zoom and pan) and keyboard
/// camera control on the canvas.
impl View3d {
    fn install_input(&self, canvas: &HtmlCanvasElement) {
        let camera = &self.inner.camera;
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
            let weak = Rc::downgrade(&self.inner);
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
                        if let Some(inner) = weak.upgrade() {
                            let follow = !inner.follow.get();
                            if let Some(b) = inner.config.follow_id.and_then(|id| {
                                dom::by_id::<web_sys::HtmlInputElement>(&inner.doc, id)
                            }) {
                                b.set_checked(follow);
                            }
                            View3d { inner }.set_follow(follow);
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
}
