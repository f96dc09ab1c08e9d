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
    let format = renderer.color_format();
    let bgra = match format {
        wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => false,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => true,
        other => return Err(RenderError::UnsupportedFormat(other)),
    };
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("quadlab offscreen"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());

    let unpadded_bytes_per_row = width * 4;
    let padded_bytes_per_row = unpadded_bytes_per_row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
        * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("quadlab read-back"),
        size: u64::from(padded_bytes_per_row) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });

    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("quadlab offscreen"),
    });
    renderer.render_into(&mut encoder, &view);
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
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
        size,
    );
    queue.submit([encoder.finish()]);

    let slot: MapSlot = Arc::new(Mutex::new(None));
    let sender = Arc::clone(&slot);
    buffer.map_async(wgpu::MapMode::Read, .., move |result| {
        let mut guard = match sender.lock() {
            Ok(guard) => guard,
            Err(poisoned) => poisoned.into_inner(),
        };
        *guard = Some(result);
    });
    wait_for_map(device, &slot).await?;

    let mut rgba = Vec::with_capacity((unpadded_bytes_per_row * height) as usize);
    {
        let mapped = buffer
            .slice(..)
            .get_mapped_range()
            .map_err(|e| RenderError::Map(e.to_string()))?;
        for row in mapped.chunks(padded_bytes_per_row as usize) {
            let Some(pixels) = row.get(..unpadded_bytes_per_row as usize) else {
                return Err(RenderError::Map("short row in read-back buffer".into()));
            };
            if bgra {
                for px in pixels.chunks_exact(4) {
                    rgba.extend_from_slice(&[px[2], px[1], px[0], px[3]]);
                }
            } else {
                rgba.extend_from_slice(pixels);
            }
        }
    }
    buffer.unmap();
    Ok(rgba)
}

#[cfg(not(target_arch = "wasm32"))]
async fn wait_for_map(device: &wgpu::Device, slot: &MapSlot) -> Result<(), RenderError> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Poll(e.to_string()))?;
    match take(slot) {
        Some(Ok(())) => Ok(()),
        Some(Err(e)) => Err(RenderError::Map(e.to_string())),
        None => Err(RenderError::Timeout),
    }
}

#[cfg(target_arch = "wasm32")]
async fn wait_for_map(device: &wgpu::Device, slot: &MapSlot) -> Result<(), RenderError> {
    // WebGPU calls back from the browser's event loop; the WebGL2 backend
    // (wgpu-core) needs `poll`. Either way: poll, then yield, until mapped.
    const MAX_WAITS: u32 = 2_000; // × ≥ 5 ms ≈ 10 s
    for _ in 0..MAX_WAITS {
        // A failed poll without a lost device is retried; a lost device
        // shows up as a map error below.
        let _ = device.poll(wgpu::PollType::Poll);
        match take(slot) {
            Some(Ok(())) => return Ok(()),
            Some(Err(e)) => return Err(RenderError::Map(e.to_string())),
            None => super::gpu_web::sleep_ms(5).await,
        }
    }
    Err(RenderError::Timeout)
}
