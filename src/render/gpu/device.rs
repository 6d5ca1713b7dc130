//! The adapter and its device: Vulkan (lavapipe) first, GL as a fallback.

use super::super::error::RenderError;
use super::{RADIANCE_MSAA_FORMAT, Result};

/// The hint printed when no adapter exists.
pub const NO_ADAPTER_HINT: &str = "no Vulkan or GL adapter found; install the software \
    driver with `apt-get install mesa-vulkan-drivers` (see scripts/install-vulkan.sh)";

/// A device and what the renderer needs to know of its adapter.
pub(super) struct Opened {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// Whether the MSAA radiance can be drawn with 4 samples and resolved.
    pub msaa_ok: bool,
}

/// The first backend that gives a device, in the order `TWIN_WGPU_BACKEND` asks for.
pub(super) fn open() -> Result<Opened> {
    let mut errors = Vec::new();
    let mut found = None;
    for b in backend_order() {
        match request(b) {
            Ok(x) => {
                found = Some(x);
                break;
            }
            Err(e) => errors.push(format!("{b:?}: {e}")),
        }
    }
    let Some((adapter, device, queue)) = found else {
        return Err(RenderError::NoAdapter {
            hint: NO_ADAPTER_HINT,
            tried: errors.join("; "),
        });
    };
    let flags = adapter
        .get_texture_format_features(RADIANCE_MSAA_FORMAT)
        .flags;
    let msaa_ok = flags.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_X4)
        && flags.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE);
    Ok(Opened {
        device,
        queue,
        info: adapter.get_info(),
        msaa_ok,
    })
}

/// `TWIN_WGPU_BACKEND=gl` (or `vulkan`) forces one backend; otherwise Vulkan, then GL.
fn backend_order() -> Vec<wgpu::Backends> {
    let forced = std::env::var("TWIN_WGPU_BACKEND")
        .unwrap_or_default()
        .to_lowercase();
    match forced.as_str() {
        "gl" => vec![wgpu::Backends::GL],
        "vulkan" => vec![wgpu::Backends::VULKAN],
        _ => vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
    }
}

fn request(backends: wgpu::Backends) -> Result<(wgpu::Adapter, wgpu::Device, wgpu::Queue)> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
    .map_err(|e| RenderError::device("requesting an adapter", e))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("twin"),
        // Bilinear reads of the 32-bit radiance save the lens blur half its taps.
        required_features: adapter.features() & wgpu::Features::FLOAT32_FILTERABLE,
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| RenderError::device("requesting a device", e))?;
    Ok((adapter, device, queue))
}
