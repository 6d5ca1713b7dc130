//! The adapter and its device: Vulkan (lavapipe) first, GL as a fallback.

use super::super::error::RenderError;
use super::{RADIANCE_MSAA_FORMAT, Result};

/// The hint printed when no adapter exists.
pub const NO_ADAPTER_HINT: &str = "no Vulkan or GL adapter found; install the software \
    driver with `apt-get install mesa-vulkan-drivers` (see scripts/install-vulkan.sh)";

/// lavapipe's rasteriser threads (`LP_NUM_THREADS`), read once per device.
pub const LAVAPIPE_THREADS_VAR: &str = "LP_NUM_THREADS";

/// The rasteriser threads each of `jobs` renderers sharing `cores` cores should start on
/// lavapipe: `None` for one job (lavapipe's default, a thread a core, while the job's own
/// thread waits on them); else the cores a job has, or none (`0`: the job's own thread
/// rasterises) where a job has a core or less. A renderer with a thread a core under
/// several jobs puts two or three runnable threads on each core, and its handing of
/// tiles between them cost a tenth of the CPU of `twin run --protocol random:300 --jobs
/// 2` on two cores (29.7 against 26.8 CPU-s, medians of six alternated pairs; the same
/// table).
pub fn lavapipe_threads(jobs: usize, cores: usize) -> Option<usize> {
    if jobs <= 1 {
        return None;
    }
    let each = cores / jobs;
    Some(if each >= 2 { each } else { 0 })
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_sharing_the_cores_split_lavapipes_threads() {
        assert_eq!(lavapipe_threads(1, 2), None);
        assert_eq!(lavapipe_threads(2, 2), Some(0));
        assert_eq!(lavapipe_threads(3, 2), Some(0));
        assert_eq!(lavapipe_threads(2, 3), Some(0));
        assert_eq!(lavapipe_threads(2, 8), Some(4));
        assert_eq!(lavapipe_threads(3, 16), Some(5));
    }
}
