//! GPU set-up on a browser canvas: WebGPU when the browser has an adapter,
//! otherwise WebGL2 (wasm only).

use std::sync::{Arc, Mutex};

use wasm_bindgen::JsCast;
use wasm_bindgen::closure::Closure;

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
    /// error while acquiring); try again next animation frame.
    Skipped,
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
    let width = canvas.width().max(1);
    let height = canvas.height().max(1);
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    let instance = wgpu::util::new_instance_with_webgpu_detection(desc).await;
    // The surface first: a WebGL2 adapter exists only for a surface.
    // Chrome sometimes refuses a WebGL2 context for a moment right after a
    // WebGPU device went away (seen in headless Chromium 156: null on the
    // first try, fine 100 ms later), so a failure is retried twice.
    let mut attempt = 0;
    let surface = loop {
        attempt += 1;
        match instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone())) {
            Ok(surface) => break surface,
            Err(_) if attempt < SURFACE_ATTEMPTS => sleep_ms(SURFACE_RETRY_MS).await,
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
    surface.configure(&device, &config);

    let lost = Arc::new(Mutex::new(LostState::default()));
    let lost_in_callback = Arc::clone(&lost);
    device.set_device_lost_callback(move |reason, message| {
        record_lost(
            &lost_in_callback,
            format!("the graphics device was lost ({reason:?}): {message}"),
        );
    });
    let context_lost_listener = if adapter.get_info().backend == wgpu::Backend::Gl {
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
            self.surface.configure(&self.device, &self.config);
        }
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
    pub fn acquire(&mut self) -> Option<wgpu::SurfaceTexture> {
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
    pub fn present(&mut self, renderer: &Renderer) -> FrameOutcome {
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

/// Wait `ms` milliseconds on the browser's event loop (so GPU callbacks
/// can run); returns at once outside a window.
pub(crate) async fn sleep_ms(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _reject| {
        let scheduled = web_sys::window().is_some_and(|window| {
            window
                .set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms)
                .is_ok()
        });
        if !scheduled {
            let _ = resolve.call0(&wasm_bindgen::JsValue::UNDEFINED);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}
