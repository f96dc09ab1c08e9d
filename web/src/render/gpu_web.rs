//! GPU set-up on a browser canvas: WebGPU when the browser has an adapter,
//! otherwise WebGL2 (wasm only).

use std::sync::{Arc, Mutex};

use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;

use super::offscreen::{self, PendingRead};
use super::renderer::Renderer;
use super::{GpuError, backend_label, required_limits};

/// Tries at creating the canvas surface, and the pause between them \[ms\].
const SURFACE_ATTEMPTS: u32 = 3;
const SURFACE_RETRY_MS: i32 = 100;

type LostHook = Box<dyn Fn(&str) + Send + 'static>;

#[derive(Default)]
struct LostState {
    message: Option<String>,
    hook: Option<LostHook>,
}

/// Record the first loss message (later ones add nothing), log it, and
/// call the hook.
fn record_lost(lost: &Mutex<LostState>, text: String) {
    let mut state = lock(lost);
    if state.message.is_some() {
        return;
    }
    web_sys::console::error_1(&text.as_str().into());
    if let Some(hook) = &state.hook {
        hook(&text);
    }
    state.message = Some(text);
}

/// The canvas's `webglcontextlost` listener, removed on drop. wgpu's WebGL2
/// backend does not report a lost context as a lost device, so the view
/// listens for it itself.
struct ContextLostListener {
    canvas: web_sys::HtmlCanvasElement,
    closure: Closure<dyn FnMut(web_sys::Event)>,
}

impl Drop for ContextLostListener {
    fn drop(&mut self) {
        let _ = self.canvas.remove_event_listener_with_callback(
            "webglcontextlost",
            self.closure.as_ref().unchecked_ref(),
        );
    }
}

/// What happened to one frame in [`GpuContext::present`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameOutcome {
    /// The frame was drawn and presented.
    Presented,
    /// No frame this time (timeout, occluded, outdated or a validation
    /// error while acquiring; with read-back, the previous frame still in
    /// flight); try again next animation frame.
    Skipped,
    /// The frame was drawn and will reach the canvas at a later animation
    /// frame ([`Presentation::ReadBack`] keeps one frame in flight);
    /// nothing new is on the canvas yet.
    Queued,
}

/// How frames reach the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Presentation {
    /// [`Presentation::ReadBack`] when the browser offers only WebGL2 and
    /// that adapter renders on the CPU (SwiftShader, llvmpipe), else
    /// [`Presentation::Surface`].
    Auto,
    /// wgpu's canvas surface (its swap chain). On WebGL2, wgpu draws into
    /// its own framebuffer and copies that into the canvas at present.
    Surface,
    /// WebGL2 only (WebGPU always uses the surface): the frame is drawn
    /// offscreen, copied into a mapped buffer, and put into the canvas's
    /// 2D context at the next animation frame (or later, if the GPU is
    /// still busy).
    ///
    /// On a CPU renderer this is far cheaper than the surface: there the
    /// surface's present copy costs about 19 ns per pixel (7 ms for an
    /// 838 × 444 view, measured in headless Chromium 156 on SwiftShader),
    /// and the compositor then reads the WebGL2 canvas back once more. The
    /// read-back reads the pixels once, after the GPU has finished them
    /// (the map is polled, never waited for).
    ReadBack,
}

/// A device, its queue and a configured surface on one canvas.
///
/// Fields drop in order: surface, device and queue before the adapter and
/// the instance (dropping the instance first makes Dawn report the device
/// as lost).
pub struct GpuContext {
    /// The canvas surface.
    pub surface: wgpu::Surface<'static>,
    /// The surface configuration in use (format, size in device pixels).
    pub config: wgpu::SurfaceConfiguration,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The wgpu instance (needed to recreate the surface).
    pub instance: wgpu::Instance,
    lost: Arc<Mutex<LostState>>,
    last_error: Arc<Mutex<Option<String>>>,
    reconfigure: bool,
    /// The canvas holding the WebGL2 context (the shown canvas with the
    /// surface, a detached one with read-back); `None` on WebGPU.
    gl_canvas: Option<web_sys::HtmlCanvasElement>,
    /// Set with [`Presentation::ReadBack`].
    read_back: Option<ReadBack>,
    _context_lost_listener: Option<ContextLostListener>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    match m.lock() {
        Ok(guard) => guard,
        Err(poisoned) => poisoned.into_inner(),
    }
}

/// Set up the GPU for `canvas`, whose `width`/`height` attributes (device
/// pixels; 0 counts as 1) size the surface.
///
/// `backends` is normally `Backends::BROWSER_WEBGPU | Backends::GL`: WebGPU
/// is used when the browser really has an adapter (detected with
/// `new_instance_with_webgpu_detection`; Chrome on Linux exposes
/// `navigator.gpu` without one), otherwise WebGL2. Pass `Backends::GL` to
/// force WebGL2. The device gets `downlevel_webgl2_defaults()` limits with
/// the adapter's texture sizes.
pub async fn init_for_canvas(
    canvas: web_sys::HtmlCanvasElement,
    backends: wgpu::Backends,
) -> Result<GpuContext, GpuError> {
    init_for_canvas_with(canvas, backends, Presentation::Auto).await
}

/// [`init_for_canvas`], choosing how frames reach the canvas (see
/// [`Presentation`]; [`GpuContext::presentation`] says what was chosen).
pub async fn init_for_canvas_with(
    canvas: web_sys::HtmlCanvasElement,
    backends: wgpu::Backends,
    presentation: Presentation,
) -> Result<GpuContext, GpuError> {
    let width = canvas.width().max(1);
    let height = canvas.height().max(1);
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    // As `wgpu::util::new_instance_with_webgpu_detection`, keeping the answer.
    let webgpu = backends.contains(wgpu::Backends::BROWSER_WEBGPU)
        && wgpu::util::is_browser_webgpu_supported().await;
    if !webgpu {
        desc.backends.remove(wgpu::Backends::BROWSER_WEBGPU);
    }
    let instance = wgpu::Instance::new(desc);
    if !webgpu && presentation != Presentation::Surface && backends.contains(wgpu::Backends::GL) {
        // The WebGL2 adapter on a detached canvas first: if it renders on
        // the CPU, the shown canvas becomes a 2D canvas fed by read-back.
        // Otherwise (a real GPU) it is dropped and the canvas gets the
        // surface, as without this step.
        if let Some(detached) = detached_canvas(&canvas)
            && let Ok((surface, adapter)) = surface_and_adapter(&instance, &detached).await
        {
            let cpu = adapter.get_info().device_type == wgpu::DeviceType::Cpu;
            if (presentation == Presentation::ReadBack || cpu)
                && let Some(context) = context_2d(&canvas)
            {
                let target = ReadBack::new(canvas, context);
                return finish(
                    instance,
                    surface,
                    adapter,
                    Some(detached),
                    Some(target),
                    width,
                    height,
                )
                .await;
            }
        }
    }
    let (surface, adapter) = surface_and_adapter(&instance, &canvas).await?;
    let gl_canvas = (adapter.get_info().backend == wgpu::Backend::Gl).then_some(canvas);
    finish(instance, surface, adapter, gl_canvas, None, width, height).await
}

/// A canvas outside the document, for a WebGL2 context that is never shown.
fn detached_canvas(like: &web_sys::HtmlCanvasElement) -> Option<web_sys::HtmlCanvasElement> {
    let canvas = like
        .owner_document()?
        .create_element("canvas")
        .ok()?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .ok()?;
    canvas.set_width(1);
    canvas.set_height(1);
    Some(canvas)
}

/// The canvas's opaque 2D context, or `None` if it already has another.
fn context_2d(canvas: &web_sys::HtmlCanvasElement) -> Option<web_sys::CanvasRenderingContext2d> {
    let options = js_sys::Object::new();
    js_sys::Reflect::set(&options, &"alpha".into(), &false.into()).ok()?;
    canvas
        .get_context_with_context_options("2d", &options)
        .ok()
        .flatten()?
        .dyn_into::<web_sys::CanvasRenderingContext2d>()
        .ok()
}

/// A surface on `canvas` and an adapter that can present to it.
async fn surface_and_adapter(
    instance: &wgpu::Instance,
    canvas: &web_sys::HtmlCanvasElement,
) -> Result<(wgpu::Surface<'static>, wgpu::Adapter), GpuError> {
    // The surface first: a WebGL2 adapter exists only for a surface.
    // Chrome sometimes refuses a WebGL2 context for a moment right after a
    // WebGPU device went away (seen in headless Chromium 156: null on the
    // first try, fine 100 ms later), so a failure is retried twice.
    let mut attempt = 0;
    let surface = loop {
        attempt += 1;
        match instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone())) {
            Ok(surface) => break surface,
            Err(_) if attempt < SURFACE_ATTEMPTS => quadlab_dom::sleep_ms(SURFACE_RETRY_MS).await,
            Err(e) => return Err(GpuError::Surface(e.to_string())),
        }
    };
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::default(),
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        })
        .await
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
    Ok((surface, adapter))
}

/// The device, the surface configuration and the loss and error hooks.
async fn finish(
    instance: wgpu::Instance,
    surface: wgpu::Surface<'static>,
    adapter: wgpu::Adapter,
    gl_canvas: Option<web_sys::HtmlCanvasElement>,
    read_back: Option<ReadBack>,
    width: u32,
    height: u32,
) -> Result<GpuContext, GpuError> {
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("quadlab"),
            required_limits: required_limits(&adapter),
            ..Default::default()
        })
        .await
        .map_err(|e| GpuError::RequestDevice(e.to_string()))?;
    let mut config = surface
        .get_default_config(&adapter, width, height)
        .ok_or(GpuError::SurfaceUnsupported)?;
    config.alpha_mode = wgpu::CompositeAlphaMode::Auto;
    if let Some(format) =
        super::preferred_surface_format(&surface.get_capabilities(&adapter).formats)
    {
        config.format = format;
    }
    match &read_back {
        // The detached canvas's surface is never drawn to; the shown canvas
        // takes the size wgpu would have given it.
        Some(target) => {
            target.canvas.set_width(width);
            target.canvas.set_height(height);
        }
        None => surface.configure(&device, &config),
    }

    let lost = Arc::new(Mutex::new(LostState::default()));
    let lost_in_callback = Arc::clone(&lost);
    device.set_device_lost_callback(move |reason, message| {
        record_lost(
            &lost_in_callback,
            format!("the graphics device was lost ({reason:?}): {message}"),
        );
    });
    let context_lost_listener = if let Some(canvas) = gl_canvas.clone() {
        let lost_in_listener = Arc::clone(&lost);
        let closure = Closure::<dyn FnMut(web_sys::Event)>::new(move |_event: web_sys::Event| {
            record_lost(
                &lost_in_listener,
                "the graphics device was lost: the WebGL2 context was lost".to_owned(),
            );
        });
        canvas
            .add_event_listener_with_callback("webglcontextlost", closure.as_ref().unchecked_ref())
            .ok()
            .map(|()| ContextLostListener { canvas, closure })
    } else {
        None
    };
    // The default handler panics; a browser app logs and carries on.
    let last_error = Arc::new(Mutex::new(None));
    let last_error_in_handler = Arc::clone(&last_error);
    device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
        let text = format!("wgpu error: {error}");
        web_sys::console::error_1(&text.as_str().into());
        *lock(&last_error_in_handler) = Some(text);
    }));

    Ok(GpuContext {
        surface,
        config,
        device,
        queue,
        adapter,
        instance,
        lost,
        last_error,
        reconfigure: false,
        gl_canvas,
        read_back,
        _context_lost_listener: context_lost_listener,
    })
}

impl GpuContext {
    /// The backend in use.
    pub fn backend(&self) -> wgpu::Backend {
        self.adapter.get_info().backend
    }

    /// "WebGPU" or "WebGL2", for the status line.
    pub fn backend_name(&self) -> &'static str {
        backend_label(self.backend())
    }

    /// The adapter's name as the browser reports it (may be empty).
    pub fn adapter_name(&self) -> String {
        self.adapter.get_info().name
    }

    /// The surface's colour format; give it to [`Renderer::init`].
    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    /// Reconfigure the surface for a canvas of `width` × `height` device
    /// pixels (0 counts as 1). Resize the renderer too.
    pub fn resize(&mut self, width: u32, height: u32) {
        let (width, height) = (width.max(1), height.max(1));
        if (width, height) != (self.config.width, self.config.height) {
            self.config.width = width;
            self.config.height = height;
            match &self.read_back {
                Some(target) => {
                    target.canvas.set_width(width);
                    target.canvas.set_height(height);
                }
                None => self.surface.configure(&self.device, &self.config),
            }
        }
    }

    /// How frames reach the canvas: [`Presentation::Surface`] or
    /// [`Presentation::ReadBack`] (never `Auto`: this is what it chose).
    pub fn presentation(&self) -> Presentation {
        if self.read_back.is_some() {
            Presentation::ReadBack
        } else {
            Presentation::Surface
        }
    }

    /// The canvas that holds the WebGL2 context: the shown canvas with the
    /// surface, a detached canvas with read-back; `None` on WebGPU.
    pub fn gl_canvas(&self) -> Option<&web_sys::HtmlCanvasElement> {
        self.gl_canvas.as_ref()
    }

    /// The device-lost message, once the device is lost (a WebGPU device
    /// lost or destroyed, or the WebGL2 context lost). Check it every
    /// frame: when it is `Some`, drop this context and call
    /// [`init_for_canvas`] again on a fresh canvas, or show the message.
    pub fn device_lost(&self) -> Option<String> {
        lock(&self.lost).message.clone()
    }

    /// Also call `hook` with the message when the device is lost (it runs
    /// inside wgpu's callback: keep it short, e.g. set a flag).
    pub fn on_device_lost(&self, hook: impl Fn(&str) + Send + 'static) {
        lock(&self.lost).hook = Some(Box::new(hook));
    }

    /// The last uncaptured wgpu error (also logged to the console), if any.
    pub fn take_last_error(&self) -> Option<String> {
        lock(&self.last_error).take()
    }

    /// The surface size in device pixels, (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// The largest canvas side the device can draw \[px\]
    /// (`max_texture_dimension_2d`).
    pub fn max_texture_dimension(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// The next surface texture to draw into, or `None` when this frame
    /// should be skipped (timeout, occluded, outdated, lost surface or a
    /// validation error); an outdated or suboptimal surface is
    /// reconfigured. Draw into it, then `queue.present(frame)`.
    /// With [`Presentation::ReadBack`] there is no surface texture: `None`.
    pub fn acquire(&mut self) -> Option<wgpu::SurfaceTexture> {
        if self.read_back.is_some() {
            return None;
        }
        if self.reconfigure {
            self.surface.configure(&self.device, &self.config);
            self.reconfigure = false;
        }
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame) => Some(frame),
            wgpu::CurrentSurfaceTexture::Suboptimal(frame) => {
                // Reconfiguring while `frame` lives would panic: do it next time.
                self.reconfigure = true;
                Some(frame)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.reconfigure = true;
                None
            }
            wgpu::CurrentSurfaceTexture::Timeout
            | wgpu::CurrentSurfaceTexture::Occluded
            | wgpu::CurrentSurfaceTexture::Validation => None,
        }
    }

    /// Draw one frame with `renderer` (as last updated) and present it.
    /// With [`Presentation::ReadBack`] this first shows the newest frame
    /// that has finished, then starts this one: the canvas lags by one or
    /// two animation frames, and the first call returns
    /// [`FrameOutcome::Queued`].
    pub fn present(&mut self, renderer: &Renderer) -> FrameOutcome {
        if let Some(target) = &mut self.read_back {
            return target.present(&self.device, &self.queue, renderer);
        }
        let Some(frame) = self.acquire() else {
            return FrameOutcome::Skipped;
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        renderer.render(&self.device, &self.queue, &view);
        self.queue.present(frame);
        FrameOutcome::Presented
    }
}

/// [`Presentation::ReadBack`]: an offscreen target, the frame in flight,
/// and the shown canvas's 2D context.
///
/// One frame is in flight at a time, each in a new buffer: Chrome 156
/// logs a "READ-usage buffer was written, then fenced, but written again
/// before being read back" performance warning every frame when read-back
/// buffers are reused or two are in flight (a known false positive of its
/// shadow-copy tracker; reproduced from plain JavaScript), and none this
/// way.
struct ReadBack {
    canvas: web_sys::HtmlCanvasElement,
    context: web_sys::CanvasRenderingContext2d,
    /// The offscreen colour target and its size.
    target: Option<(wgpu::Texture, wgpu::TextureView, (u32, u32))>,
    in_flight: Option<PendingRead>,
    /// The last frame's pixels, RGBA rows without padding.
    pixels: Vec<u8>,
    /// The image put into the canvas, reused while the size holds.
    image: Option<(js_sys::Uint8ClampedArray, web_sys::ImageData)>,
}

impl ReadBack {
    fn new(canvas: web_sys::HtmlCanvasElement, context: web_sys::CanvasRenderingContext2d) -> Self {
        Self {
            canvas,
            context,
            target: None,
            in_flight: None,
            pixels: Vec::new(),
            image: None,
        }
    }

    fn present(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &Renderer,
    ) -> FrameOutcome {
        let mut shown = false;
        if let Some(frame) = self.in_flight.take() {
            // Never waits: a map whose submission has finished calls back now.
            let _ = device.poll(wgpu::PollType::Poll);
            match frame.take_result() {
                None => {
                    // The GPU is still on it: draw nothing new this time.
                    self.in_flight = Some(frame);
                    return FrameOutcome::Skipped;
                }
                Some(Ok(())) => shown = self.put(&frame, renderer.color_format()),
                // A failed map (e.g. a lost device): nothing to show.
                Some(Err(_)) => {}
            }
        }
        self.start(device, queue, renderer);
        if shown {
            FrameOutcome::Presented
        } else {
            FrameOutcome::Queued
        }
    }

    /// Copy the mapped pixels of `frame` into the canvas; `false` if the
    /// canvas has been resized since (the next frame has the new size).
    fn put(&mut self, frame: &PendingRead, format: wgpu::TextureFormat) -> bool {
        let (width, height) = frame.size;
        if (self.canvas.width(), self.canvas.height()) != (width, height) {
            return false;
        }
        let Ok(bgra) = offscreen::is_bgra(format) else {
            return false;
        };
        if frame.rows_into(bgra, &mut self.pixels).is_err() {
            return false;
        }
        let reuse = self
            .image
            .as_ref()
            .is_some_and(|(_, image)| (image.width(), image.height()) == (width, height));
        if !reuse {
            let data = js_sys::Uint8ClampedArray::new_with_length(width * height * 4);
            let Ok(image) =
                web_sys::ImageData::new_with_js_u8_clamped_array_and_sh(&data, width, height)
            else {
                return false;
            };
            self.image = Some((data, image));
        }
        let Some((data, image)) = &self.image else {
            return false;
        };
        data.copy_from(&self.pixels);
        self.context.put_image_data(image, 0, 0).is_ok()
    }

    /// Render the frame offscreen, copy it into a new buffer and start
    /// mapping that.
    fn start(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, renderer: &Renderer) {
        let size = renderer.size();
        if self.target.as_ref().is_none_or(|(_, _, s)| *s != size) {
            let (texture, view) =
                offscreen::read_back_target(device, renderer.color_format(), size);
            self.target = Some((texture, view, size));
        }
        let Some((texture, view, _)) = &self.target else {
            return;
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("quadlab read-back frame"),
        });
        renderer.render_into(&mut encoder, view);
        self.in_flight = Some(PendingRead::submit(device, queue, encoder, texture, size));
    }
}
