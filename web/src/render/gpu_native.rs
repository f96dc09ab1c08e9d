//! A headless GPU device for native offscreen rendering (tests, tools).

use super::{GpuError, required_limits};

/// A native device with no surface.
pub struct HeadlessGpu {
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl HeadlessGpu {
    /// The adapter's name and backend, e.g. "llvmpipe (LLVM 19.1.7, 256 bits) (Vulkan)".
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!(
            "{} ({}, driver {} {})",
            info.name,
            super::backend_label(info.backend),
            info.driver,
            info.driver_info
        )
    }
}

/// Request an adapter with no surface, trying `Backends::VULKAN` first
/// (lavapipe on CI machines) and `Backends::GL` only if that finds none, and
/// a device with [`required_limits`]. Software adapters qualify. `WGPU_BACKEND`
/// and the other wgpu environment variables are honoured.
///
/// On a machine without a session, the Vulkan loader's Wayland probe prints
/// "error: XDG_RUNTIME_DIR is invalid or not set in the environment." to
/// stderr; it is harmless (set `XDG_RUNTIME_DIR` to a private directory to
/// silence it).
pub async fn init_headless() -> Result<HeadlessGpu, GpuError> {
    let mut errors = Vec::new();
    let mut found = None;
    for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc.with_env());
        match instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::LowPower,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
        {
            Ok(adapter) => {
                found = Some(adapter);
                break;
            }
            Err(e) => errors.push(format!("{backends:?}: {e}")),
        }
    }
    let Some(adapter) = found else {
        return Err(GpuError::NoAdapter(errors.join("; ")));
    };
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("quadlab headless"),
            required_limits: required_limits(&adapter),
            ..Default::default()
        })
        .await
        .map_err(|e| GpuError::RequestDevice(e.to_string()))?;
    Ok(HeadlessGpu {
        adapter,
        device,
        queue,
    })
}
