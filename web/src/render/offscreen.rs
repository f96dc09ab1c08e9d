//! Offscreen rendering and pixel read-back, shared by the native tests, the
//! browser tests and anything else that needs the picture as bytes.

use core::fmt;
use std::sync::{Arc, Mutex};

use super::renderer::Renderer;

/// Why an offscreen frame could not be read back.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RenderError {
    /// The renderer was set up for another size; call
    /// [`Renderer::resize`] and [`Renderer::update`] first.
    SizeMismatch {
        /// The renderer's size, (width, height) \[px\].
        renderer: (u32, u32),
        /// The requested size, (width, height) \[px\].
        requested: (u32, u32),
    },
    /// Read-back supports 8-bit RGBA and BGRA formats only.
    UnsupportedFormat(wgpu::TextureFormat),
    /// Waiting for the GPU failed (e.g. the device was lost).
    Poll(String),
    /// Mapping the read-back buffer failed.
    Map(String),
    /// The GPU did not finish within the time limit.
    Timeout,
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::SizeMismatch {
                renderer,
                requested,
            } => write!(
                f,
                "renderer is {}x{} px but {}x{} px were requested; resize and update it first",
                renderer.0, renderer.1, requested.0, requested.1
            ),
            Self::UnsupportedFormat(format) => {
                write!(f, "cannot read back pixels of format {format:?}")
            }
            Self::Poll(e) => write!(f, "waiting for the GPU failed: {e}"),
            Self::Map(e) => write!(f, "mapping the read-back buffer failed: {e}"),
            Self::Timeout => write!(f, "the GPU did not finish the frame in time"),
        }
    }
}

impl core::error::Error for RenderError {}

type MapSlot = Arc<Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>;

fn take(slot: &MapSlot) -> Option<Result<(), wgpu::BufferAsyncError>> {
    match slot.lock() {
        Ok(mut guard) => guard.take(),
        Err(poisoned) => poisoned.into_inner().take(),
    }
}

/// Whether read-back bytes of `format` are BGRA (to swizzle) rather than
/// RGBA; other formats cannot be read back.
pub(crate) fn is_bgra(format: wgpu::TextureFormat) -> Result<bool, RenderError> {
    match format {
        wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => Ok(false),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => Ok(true),
        other => Err(RenderError::UnsupportedFormat(other)),
    }
}

/// A colour target of `format` and `size` (width, height) \[px\] that
/// can be drawn into and copied out of, and its view.
pub(crate) fn read_back_target(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    (width, height): (u32, u32),
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("quadlab offscreen"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    (texture, view)
}

/// A frame on its way back from the GPU: the copy of a target into a new
/// buffer, submitted, and the buffer's map requested.
pub(crate) struct PendingRead {
    buffer: wgpu::Buffer,
    /// The frame's (width, height) \[px\].
    pub(crate) size: (u32, u32),
    padded_bytes_per_row: u32,
    mapped: MapSlot,
}

impl PendingRead {
    /// Record the copy of `texture` (of `size`) at the end of `encoder`,
    /// submit it, and start mapping the copy.
    pub(crate) fn submit(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut encoder: wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        size: (u32, u32),
    ) -> Self {
        let (width, height) = size;
        let padded_bytes_per_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadlab read-back"),
            size: u64::from(padded_bytes_per_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_bytes_per_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let mapped: MapSlot = Arc::new(Mutex::new(None));
        let sender = Arc::clone(&mapped);
        buffer.map_async(wgpu::MapMode::Read, .., move |result| {
            let mut guard = match sender.lock() {
                Ok(guard) => guard,
                Err(poisoned) => poisoned.into_inner(),
            };
            *guard = Some(result);
        });
        Self {
            buffer,
            size,
            padded_bytes_per_row,
            mapped,
        }
    }

    /// The map's outcome once it has one (each outcome is reported once);
    /// `None` while the GPU is still on it. Does not poll the device.
    pub(crate) fn take_result(&self) -> Option<Result<(), wgpu::BufferAsyncError>> {
        take(&self.mapped)
    }

    /// Once mapped: the pixels into `out` (cleared first), `width × height`
    /// RGBA8 bytes, rows top to bottom, BGRA swizzled when `bgra`.
    pub(crate) fn rows_into(&self, bgra: bool, out: &mut Vec<u8>) -> Result<(), RenderError> {
        let (width, height) = self.size;
        let row = (width * 4) as usize;
        out.clear();
        out.reserve(row * height as usize);
        let mapped = self
            .buffer
            .slice(..)
            .get_mapped_range()
            .map_err(|e| RenderError::Map(e.to_string()))?;
        for line in mapped
            .chunks(self.padded_bytes_per_row as usize)
            .take(height as usize)
        {
            let Some(pixels) = line.get(..row) else {
                return Err(RenderError::Map("short row in read-back buffer".into()));
            };
            if bgra {
                for px in pixels.chunks_exact(4) {
                    out.extend_from_slice(&[px[2], px[1], px[0], px[3]]);
                }
            } else {
                out.extend_from_slice(pixels);
            }
        }
        if out.len() != row * height as usize {
            return Err(RenderError::Map("short read-back buffer".into()));
        }
        Ok(())
    }
}

impl Drop for PendingRead {
    fn drop(&mut self) {
        // A new buffer per frame: free its memory now rather than at GC.
        self.buffer.destroy();
    }
}

/// Render one frame offscreen with `renderer` (as last updated) and return
/// its pixels: `width × height` RGBA8 bytes, rows top to bottom, colours in
/// sRGB encoding (whatever the renderer's format; BGRA is swizzled).
///
/// The renderer must already be sized `width × height`. On native targets
/// this blocks in `Device::poll`; in a browser it yields to the event loop
/// until the buffer is mapped (at most about 10 s).
pub async fn render_to_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    renderer: &Renderer,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RenderError> {
    if renderer.size() != (width, height) {
        return Err(RenderError::SizeMismatch {
            renderer: renderer.size(),
            requested: (width, height),
        });
    }
    let bgra = is_bgra(renderer.color_format())?;
    let (texture, view) = read_back_target(device, renderer.color_format(), (width, height));
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("quadlab offscreen"),
    });
    renderer.render_into(&mut encoder, &view);
    let pending = PendingRead::submit(device, queue, encoder, &texture, (width, height));
    wait_for_map(device, &pending).await?;
    let mut rgba = Vec::new();
    pending.rows_into(bgra, &mut rgba)?;
    Ok(rgba)
}

#[cfg(not(target_arch = "wasm32"))]
async fn wait_for_map(device: &wgpu::Device, pending: &PendingRead) -> Result<(), RenderError> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Poll(e.to_string()))?;
    match pending.take_result() {
        Some(Ok(())) => Ok(()),
        Some(Err(e)) => Err(RenderError::Map(e.to_string())),
        None => Err(RenderError::Timeout),
    }
}

#[cfg(target_arch = "wasm32")]
async fn wait_for_map(device: &wgpu::Device, pending: &PendingRead) -> Result<(), RenderError> {
    // WebGPU calls back from the browser's event loop; the WebGL2 backend
    // (wgpu-core) needs `poll`. Either way: poll, then yield, until mapped.
    const MAX_WAITS: u32 = 2_000; // × ≥ 5 ms ≈ 10 s
    for _ in 0..MAX_WAITS {
        // A failed poll without a lost device is retried; a lost device
        // shows up as a map error below.
        let _ = device.poll(wgpu::PollType::Poll);
        match pending.take_result() {
            Some(Ok(())) => return Ok(()),
            Some(Err(e)) => return Err(RenderError::Map(e.to_string())),
            None => quadlab_dom::sleep_ms(5).await,
        }
    }
    Err(RenderError::Timeout)
}
