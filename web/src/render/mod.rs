//! The wgpu 3D view of the quadcopter, shaped like the wgpu examples'
//! `framework.rs`: a [`Renderer`] with `init / resize / update / render`, a
//! sibling `scene.wgsl`, and limits no higher than
//! `wgpu::Limits::downlevel_webgl2_defaults()` so that it runs on WebGL2 as
//! well as WebGPU.
//!
//! The same renderer draws into a browser canvas (see `gpu_web`, wasm only)
//! and offscreen for the native and browser tests ([`render_to_rgba`]).
//!
//! Frames: the world is the earth frame of `quadlab-core`, z up, metres.
//! The body frame is x forward, y left, z up. nalgebra (dynamics) becomes
//! glam (graphics) in one place only: [`Renderer::update`].

mod camera;
#[cfg(not(target_arch = "wasm32"))]
mod gpu_native;
#[cfg(target_arch = "wasm32")]
mod gpu_web;
mod mesh;
mod offscreen;
pub mod probe;
mod renderer;
mod scene;

pub use camera::{CameraStep, OrbitCamera};
#[cfg(not(target_arch = "wasm32"))]
pub use gpu_native::{HeadlessGpu, init_headless};
#[cfg(target_arch = "wasm32")]
pub use gpu_web::{FrameOutcome, GpuContext, init_for_canvas};
pub use mesh::Vertex;
pub use offscreen::{RenderError, render_to_rgba};
pub use renderer::{
    BACKGROUND_LINEAR, BODY_COLOUR_LINEAR, MAX_VISUAL_ROTOR_RATE, Renderer, visual_rotor_rate,
};
pub use scene::{RotorGeom, RotorLayout, SceneInput, Spin};

use core::fmt;

/// The glam the renderer speaks (so callers use the same version).
pub use glam;
/// The wgpu the renderer speaks (so callers use the same version).
pub use wgpu;

/// Why a GPU device could not be set up.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GpuError {
    /// The browser (or machine) offers neither a WebGPU nor a WebGL2 adapter.
    NoAdapter(String),
    /// A surface could not be created from the canvas; in a browser this
    /// usually means WebGL2 is unavailable.
    Surface(String),
    /// The adapter refused to create a device with the limits the view needs.
    RequestDevice(String),
    /// The surface cannot be presented to by the adapter that was found.
    SurfaceUnsupported,
}

impl fmt::Display for GpuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoAdapter(e) => write!(
                f,
                "no graphics adapter: neither WebGPU nor WebGL2 is available \
                 (natively: neither Vulkan nor GL) ({e})"
            ),
            Self::Surface(e) => write!(
                f,
                "could not create a drawing surface on the canvas; WebGL2 may be disabled ({e})"
            ),
            Self::RequestDevice(e) => write!(f, "the graphics adapter refused a device: {e}"),
            Self::SurfaceUnsupported => {
                write!(f, "the graphics adapter cannot present to this canvas")
            }
        }
    }
}

impl core::error::Error for GpuError {}

/// A readable name of a wgpu backend for the status line: "WebGPU",
/// "WebGL2", "Vulkan", …
pub fn backend_label(backend: wgpu::Backend) -> &'static str {
    match backend {
        wgpu::Backend::BrowserWebGpu => "WebGPU",
        // In a browser the GL backend is WebGL2; natively it is GL/GLES.
        wgpu::Backend::Gl if cfg!(target_arch = "wasm32") => "WebGL2",
        wgpu::Backend::Gl => "GL",
        wgpu::Backend::Vulkan => "Vulkan",
        wgpu::Backend::Metal => "Metal",
        wgpu::Backend::Dx12 => "DX12",
        wgpu::Backend::Noop => "none",
    }
}

/// The limits the view asks for: WebGL2's downlevel defaults, with the
/// texture sizes of the adapter that was found.
pub fn required_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
    wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits())
}
