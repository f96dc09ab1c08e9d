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

/// Request an adapter from `Backends::VULKAN | Backends::GL` (honouring
/// `WGPU_BACKEND` etc. from the environment) with no surface, and a device
/// with [`required_limits`]. Software adapters such as lavapipe qualify.
pub async fn init_headless() -> Result<HeadlessGpu, GpuError> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
    let instance = wgpu::Instance::new(desc.with_env());
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::LowPower,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        })
        .await
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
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
