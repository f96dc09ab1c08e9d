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
//! glam (graphics) in one place only: [`Renderer::update`] (and the small
//! converters beside it, [`world_point`]).
//!
//! # The API a simulator page uses, once per animation frame
//!
//! ```text
//! let mut scene = SceneInput::new(state);           // today's picture
//! scene.layout = RotorLayout::from(params.layout());
//! scene.thrust_n = Some(thrust_per_rotor_n);        // magenta arrows, body +z
//! scene.thrust_arrow_m_per_n =                       // hover thrust = one arm
//!     thrust_arrow_scale_m_per_n(arm_length_m, mass_kg * g / 4.0);
//! scene.reference_euler_rad = Some([roll, pitch, yaw]); // translucent ghost
//! scene.frames = vec![(world_from_link, origin_m)]; // extra axis triads
//! renderer.push_trail(&state.position);             // per physics step or frame
//! camera.track(world_point(&state.position));       // no-op unless follow()
//! renderer.update(&queue, &scene, &camera, dt_secs);
//! // renderer.rejected() says what was ignored as non-finite.
//! ```
//!
//! * Thrust arrows: one per rotor from its hub along body +z, length
//!   `thrust · thrust_arrow_m_per_n` (default scale
//!   [`SceneInput::DEFAULT_THRUST_ARROW_M_PER_N`]: the default vehicle's
//!   hover thrust 1.148 N is one arm, 0.225 m), at most
//!   [`SceneInput::MAX_THRUST_ARROW_M`].
//! * Trail: [`Renderer::push_trail`] / [`Renderer::clear_trail`]; a ring of
//!   [`TRAIL_CAPACITY`] segments in one fixed GPU buffer (no allocation per
//!   frame), points closer than [`TRAIL_MIN_SPACING_M`] are dropped, and a
//!   segment's opacity falls linearly with its age.
//! * Ghost: the body and arms at the vehicle's position with the reference
//!   attitude, [`GHOST_ALPHA`] opaque, alpha-blended after the opaque
//!   scene with depth writes off.
//! * Frames: at most [`MAX_FRAMES`] triads (x red, y green, z blue),
//!   [`SceneInput::frame_axis_length_m`] long.
//! * Follow camera: [`OrbitCamera::set_follow`], [`OrbitCamera::follow`],
//!   [`OrbitCamera::toggle_follow`] (also [`CameraStep::ToggleFollow`]);
//!   [`OrbitCamera::track`] puts the target exactly on the vehicle each
//!   frame in follow mode, and does nothing otherwise.
//!
//! Four pipelines, one per material: lit (opaque triangles), lines, ghost
//! (lit, translucent, back faces culled) and trail (translucent lines).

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
pub use gpu_web::{FrameOutcome, GpuContext, Presentation, init_for_canvas, init_for_canvas_with};
pub use mesh::Vertex;
#[cfg(test)]
pub(crate) use mesh::{ROTOR_HEIGHT_M, ROTOR_RADIUS_M};
pub use offscreen::{RenderError, render_to_rgba};
pub use renderer::{
    BACKGROUND_LINEAR, BODY_COLOUR_LINEAR, GHOST_ALPHA, GHOST_COLOUR_LINEAR, MAX_FRAMES,
    MAX_VISUAL_ROTOR_RATE, Rejected, Renderer, THRUST_COLOUR_LINEAR, TRAIL_ALPHA, TRAIL_CAPACITY,
    TRAIL_COLOUR_LINEAR, TRAIL_MIN_SPACING_M, visual_rotor_rate, world_point,
};
pub use scene::{RotorGeom, RotorLayout, SceneInput, Spin, thrust_arrow_scale_m_per_n};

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

/// The canvas format to present in, from the surface's supported
/// `formats` (best first, as wgpu lists them): the first 8-bit format
/// that is *not* sRGB, else the first format.
///
/// The renderer encodes sRGB in its shader for such targets, so the picture
/// is the same; but on WebGL2 an sRGB surface makes wgpu convert every
/// frame with a full-screen shader pass at present, where a plain format
/// is one blit. On software rendering (SwiftShader) that pass is a large
/// part of the frame (see README "Measured").
pub fn preferred_surface_format(formats: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    use wgpu::TextureFormat as F;
    formats
        .iter()
        .copied()
        .find(|f| matches!(f, F::Rgba8Unorm | F::Bgra8Unorm))
        .or_else(|| formats.first().copied())
}

#[cfg(test)]
mod format_tests {
    use super::*;
    use wgpu::TextureFormat as F;

    #[test]
    fn prefers_a_plain_8_bit_format_over_srgb() {
        // WebGL2's list, and WebGPU's (Chrome offers bgra8unorm first).
        assert_eq!(
            preferred_surface_format(&[F::Rgba8UnormSrgb, F::Rgba8Unorm]),
            Some(F::Rgba8Unorm)
        );
        assert_eq!(
            preferred_surface_format(&[F::Bgra8Unorm, F::Rgba8Unorm, F::Rgba16Float]),
            Some(F::Bgra8Unorm)
        );
        // Only sRGB or exotic formats: the surface's own first choice.
        assert_eq!(
            preferred_surface_format(&[F::Bgra8UnormSrgb, F::Rgba16Float]),
            Some(F::Bgra8UnormSrgb)
        );
        assert_eq!(preferred_surface_format(&[]), None);
    }
}
