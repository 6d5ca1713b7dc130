//! The wgpu device and pipelines, created once and reused for every frame.

use super::Lighting;
use super::camera::CameraModel;
use super::error::RenderError;
use super::mesh::{MATERIAL_COUNT, Material, Vertex, frame_mesh};
use crate::scene::Scene;
use crate::scene::snapshot::Snapshot;

/// The renderer's results.
type Result<T> = std::result::Result<T, RenderError>;
use glam::Vec3;
use image::GrayImage;

const SHADOW_WGSL: &str = include_str!("../../shaders/shadow.wgsl");
const LIT_WGSL: &str = include_str!("../../shaders/lit.wgsl");
const SENSOR_WGSL: &str = include_str!("../../shaders/sensor.wgsl");
const LENS_WGSL: &str = include_str!("../../shaders/lens.wgsl");
const MOTION_WGSL: &str = include_str!("../../shaders/motion.wgsl");
const BLOOM_WGSL: &str = include_str!("../../shaders/bloom.wgsl");

/// Linear radiance between the lit and the later passes (and, when something moves, each
/// pixel's smear along x in a second target of the same format): 32-bit floats, which
/// lavapipe writes and reads faster than 16-bit ones (no conversion).
const RADIANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The radiance with MSAA: 16-bit floats, which every adapter can resolve.
const RADIANCE_MSAA_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;
/// The radiance after the motion pass.
const MOVED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The bloom halo at a quarter of the resolution: 16-bit floats, which every adapter
/// filters (the sensor pass reads it bilinearly).
const HALO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;
/// The bloom passes' block side, px (`shaders/bloom.wgsl`).
const HALO_BLOCK_PX: u32 = 4;
/// The shortest smear the motion pass draws, px: one a hundredth of a pixel long changes no
/// pixel by more than a hundredth of an edge's step (a peg at rest on the stopped belt
/// still creeps by a few micrometres per second in the physics).
const MIN_SMEAR_PX: f64 = 0.01;
/// The widest kernel the generated shaders hold, taps each side of the centre.
const MAX_KERNEL_RADIUS: usize = 16;

/// The radiance format for `samples` per pixel.
fn radiance_format(samples: u32) -> wgpu::TextureFormat {
    if samples > 1 {
        RADIANCE_MSAA_FORMAT
    } else {
        RADIANCE_FORMAT
    }
}
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// The hint printed when no adapter exists.
pub const NO_ADAPTER_HINT: &str = "no Vulkan or GL adapter found; install the software \
    driver with `apt-get install mesa-vulkan-drivers` (see scripts/install-vulkan.sh)";

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    light_dir: [f32; 4],
    camera_pos: [f32; 4],
    lights: [f32; 4],
    materials: [[f32; 4]; MATERIAL_COUNT],
    anisotropy: [[f32; 4]; MATERIAL_COUNT],
    motion: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SensorUniform {
    a: [f32; 4],
    b: [f32; 4],
    seed: [u32; 4],
    c: [f32; 4],
}

/// What `shaders/bloom.wgsl` reads.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct BloomUniform {
    p: [f32; 4],
    q: [f32; 4],
}

/// The variance of the 1D kernel `w` (weights at offsets 0..=R), px^2.
fn kernel_variance(w: &[f64]) -> f64 {
    let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
    2.0 * w
        .iter()
        .enumerate()
        .map(|(i, v)| (i * i) as f64 * v)
        .sum::<f64>()
        / total
}

/// A normalised 1D kernel (weights at offsets 0..=R) sampling a Gaussian, with the
/// variance `sigma_px`^2 exactly: for sigma up to 0.75 px the three taps (a, 1 - 2a, a),
/// a = sigma^2 / 2; wider, a Gaussian sampled out to R = ceil(2 sigma - 0.5) (at most
/// [`MAX_KERNEL_RADIUS`]) whose width is set so that the cut kernel keeps the variance.
/// `[1]` for no blur, or one under 0.1 px (a variance under 0.01 px^2).
pub(crate) fn gaussian_kernel(sigma_px: f64) -> Vec<f64> {
    if sigma_px.is_nan() || sigma_px < 0.1 {
        return vec![1.0];
    }
    let radius = ((2.0 * sigma_px - 0.5).ceil().max(1.0) as usize).min(MAX_KERNEL_RADIUS);
    if radius == 1 {
        let a = (0.5 * sigma_px * sigma_px).min(1.0 / 3.0);
        return vec![1.0 - 2.0 * a, a];
    }
    let sampled = |s: f64| -> Vec<f64> {
        let w: Vec<f64> = (0..=radius)
            .map(|i| (-0.5 * (i as f64 / s).powi(2)).exp())
            .collect();
        let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
        w.iter().map(|v| v / total).collect()
    };
    // The cut kernel's variance grows with the width: bisect for sigma^2.
    let target = sigma_px * sigma_px;
    let (mut lo, mut hi) = (0.5 * sigma_px, 4.0 * sigma_px);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if kernel_variance(&sampled(mid)) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    sampled(0.5 * (lo + hi))
}

/// The quarter-resolution sigma whose blur, with the block average and the bilinear read
/// back, spreads the halo by `radius_px` at full resolution (0 when those two alone do).
fn halo_quarter_sigma(radius_px: f64) -> f64 {
    let b = f64::from(HALO_BLOCK_PX);
    let box_var = (b * b - 1.0) / 12.0;
    let tent_var = b * b / 6.0;
    ((radius_px * radius_px - box_var - tent_var).max(0.0) / (b * b)).sqrt()
}

/// WGSL for the lens's 2D taps (`// LENS TAPS` in `shaders/lens.wgsl`): bilinear reads
/// for a three-tap kernel when the radiance is `filterable`, else one read per offset.
fn lens_taps_wgsl(w: &[f64], filterable: bool) -> String {
    let r = w.len() as i64 - 1;
    if r == 1 && filterable {
        let t = 2.0 * w[1];
        return [(-t, -t), (t, -t), (-t, t), (t, t)]
            .iter()
            .map(|(dx, dy)| {
                format!(
                    "    sum += 0.25 * lens_bilinear((vec2<f32>(p) + vec2<f32>({:e}, {:e})) * inv);\n",
                    0.5 + dx,
                    0.5 + dy
                )
            })
            .collect();
    }
    let mut out = String::new();
    for j in -r..=r {
        let mut row = Vec::new();
        for i in -r..=r {
            let wi = w[i.unsigned_abs() as usize];
            row.push(format!("{wi:e} * lens_tap(p, last, {i}, {j})"));
        }
        let wj = w[j.unsigned_abs() as usize];
        out.push_str(&format!("    sum += {wj:e} * ({});\n", row.join(" + ")));
    }
    out
}

/// WGSL for the halo's 2D taps (`// BLOOM TAPS` in `shaders/bloom.wgsl`).
fn bloom_taps_wgsl(w: &[f64]) -> String {
    let r = w.len() as i64 - 1;
    let mut out = String::new();
    for j in -r..=r {
        for i in -r..=r {
            let wij = w[i.unsigned_abs() as usize] * w[j.unsigned_abs() as usize];
            out.push_str(&format!(
                "    sum += {wij:e} * tap(p, vec2<i32>({i}, {j}));\n"
            ));
        }
    }
    out
}

/// The pipelines whose shaders hold the scene's kernels as constants, and the kernels.
struct Kernels {
    lens: Vec<f64>,
    halo: Vec<f64>,
    sensor: wgpu::RenderPipeline,
    blur: wgpu::RenderPipeline,
}

/// The PCG hash of `shaders/sensor.wgsl`.
fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// The frame's share of every pixel's noise hash: the same for all pixels, so hashed
/// once here rather than per pixel in the sensor pass.
fn seed_hash(seed: u64) -> u32 {
    pcg(seed as u32 ^ pcg((seed >> 32) as u32))
}

/// Size-dependent targets, rebuilt only when the frame size or MSAA changes.
struct Targets {
    key: (u32, u32, u32, u32),
    shadow_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    msaa_smear_view: Option<wgpu::TextureView>,
    /// Each pixel's smear along image x, px (written only when something moves).
    smear_view: wgpu::TextureView,
    radiance_view: wgpu::TextureView,
    moved_view: wgpu::TextureView,
    /// The halo at a quarter of the resolution: blurred (read by the sensor), block means.
    halo_views: [wgpu::TextureView; 2],
    depth_view: wgpu::TextureView,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    lit_bind: wgpu::BindGroup,
    motion_bind: wgpu::BindGroup,
    /// The bloom's first pass, reading the lit radiance or the motion pass's output.
    down_binds: [wgpu::BindGroup; 2],
    blur_bind: wgpu::BindGroup,
    /// The sensor pass, reading the lit radiance or the motion pass's output, and the
    /// blurred halo or the block means.
    sensor_binds: [[wgpu::BindGroup; 2]; 2],
    /// The lit pipeline, without and with the smear target.
    lit_pipelines: [wgpu::RenderPipeline; 2],
}

/// A headless renderer: one wgpu device, its pipelines and targets, reused per frame.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    msaa_ok: bool,
    /// Whether 32-bit float textures filter (the lens's bilinear taps).
    filterable: bool,
    globals: wgpu::Buffer,
    sensor: wgpu::Buffer,
    bloom: wgpu::Buffer,
    vertices: Option<(wgpu::Buffer, u64)>,
    shadow_pipeline: wgpu::RenderPipeline,
    shadow_bind: wgpu::BindGroup,
    lit_layout: wgpu::BindGroupLayout,
    lit_pipeline_layout: wgpu::PipelineLayout,
    lit_module: wgpu::ShaderModule,
    sensor_layout: wgpu::BindGroupLayout,
    sensor_pipeline_layout: wgpu::PipelineLayout,
    post_layout: wgpu::BindGroupLayout,
    post_pipeline_layout: wgpu::PipelineLayout,
    motion_pipeline: wgpu::RenderPipeline,
    down_pipeline: wgpu::RenderPipeline,
    kernels: Option<Kernels>,
    compare_sampler: wgpu::Sampler,
    linear_sampler: wgpu::Sampler,
    nearest_sampler: wgpu::Sampler,
    targets: Option<Targets>,
}

fn vertex_attributes() -> [wgpu::VertexAttribute; 5] {
    wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Uint32, 4 => Float32
    ]
}

/// A pipeline drawing one full-screen triangle with `module`'s `vs_main` and `entry`.
fn full_screen_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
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

impl Renderer {
    /// Creates the device: Vulkan (lavapipe) first, GL as a fallback.
    /// `TWIN_WGPU_BACKEND=gl` (or `vulkan`) forces one backend.
    pub fn new() -> Result<Renderer> {
        let forced = std::env::var("TWIN_WGPU_BACKEND")
            .unwrap_or_default()
            .to_lowercase();
        let order: Vec<wgpu::Backends> = match forced.as_str() {
            "gl" => vec![wgpu::Backends::GL],
            "vulkan" => vec![wgpu::Backends::VULKAN],
            _ => vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
        };
        let mut errors = Vec::new();
        let mut found = None;
        for b in order {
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
        Ok(Self::build(device, queue, adapter.get_info(), msaa_ok))
    }

    /// The adapter in use (name and backend), for reports.
    pub fn adapter_description(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    fn build(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: wgpu::AdapterInfo,
        msaa_ok: bool,
    ) -> Renderer {
        let filterable = device
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE);
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sensor = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sensor"),
            size: std::mem::size_of::<SensorUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bloom = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bloom"),
            size: std::mem::size_of::<BloomUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_entry = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[uniform_entry(0, vf)],
        });
        let lit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit"),
            entries: &[
                uniform_entry(0, vf),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let texture_entry = |binding, filterable| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let sensor_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sensor"),
            entries: &[
                texture_entry(0, filterable),
                uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
                texture_entry(2, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        // The motion and bloom passes: the texture they read, the bloom's uniform and a
        // nearest sampler (which the motion pass does not use) and the smear (which only
        // it reads).
        let post_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("post"),
            entries: &[
                texture_entry(0, false),
                uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
                texture_entry(2, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    count: None,
                },
            ],
        });
        let shadow_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let module = |label, src: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let shadow_module = module("shadow.wgsl", SHADOW_WGSL);
        let lit_module = module("lit.wgsl", LIT_WGSL);
        let motion_module = module("motion.wgsl", MOTION_WGSL);
        let bloom_module = module("bloom.wgsl", &BLOOM_WGSL.replace("// BLOOM TAPS", ""));
        let layout = |label, bgl: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(bgl)],
                immediate_size: 0,
            })
        };
        let shadow_attr = [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x3,
            offset: 0,
            shader_location: 0,
        }];
        let shadow_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&layout("shadow", &shadow_layout)),
            vertex: wgpu::VertexState {
                module: &shadow_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &shadow_attr,
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 2.0,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let sensor_pipeline_layout = layout("sensor", &sensor_layout);
        let post_pipeline_layout = layout("post", &post_layout);
        let motion_pipeline = full_screen_pipeline(
            &device,
            "motion",
            &post_pipeline_layout,
            &motion_module,
            "fs_main",
            MOVED_FORMAT,
        );
        let down_pipeline = full_screen_pipeline(
            &device,
            "bloom down",
            &post_pipeline_layout,
            &bloom_module,
            "fs_down",
            HALO_FORMAT,
        );
        let compare_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let linear_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("halo"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let nearest_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("nearest"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            ..Default::default()
        });
        let lit_pipeline_layout = layout("lit", &lit_layout);
        Renderer {
            device,
            queue,
            info,
            msaa_ok,
            filterable,
            globals,
            sensor,
            bloom,
            vertices: None,
            shadow_pipeline,
            shadow_bind,
            lit_layout,
            lit_pipeline_layout,
            lit_module,
            sensor_layout,
            sensor_pipeline_layout,
            post_layout,
            post_pipeline_layout,
            motion_pipeline,
            down_pipeline,
            kernels: None,
            compare_sampler,
            linear_sampler,
            nearest_sampler,
            targets: None,
        }
    }

    /// The lit pipeline; `moving` adds the smear target.
    fn lit_pipeline(&self, samples: u32, moving: bool) -> wgpu::RenderPipeline {
        let attrs = vertex_attributes();
        let format = Some(radiance_format(samples).into());
        let formats = [format.clone(), format];
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("lit"),
                layout: Some(&self.lit_pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &self.lit_module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.lit_module,
                    entry_point: Some(if moving { "fs_moving" } else { "fs_main" }),
                    compilation_options: Default::default(),
                    targets: &formats[..1 + usize::from(moving)],
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    /// The pipelines holding `lens` and `halo` (1D kernels, weights at offsets 0..=R),
    /// rebuilt only when the scene's kernels change.
    fn kernels(&mut self, lens: Vec<f64>, halo: Vec<f64>) -> &Kernels {
        let same = self
            .kernels
            .as_ref()
            .is_some_and(|k| k.lens == lens && k.halo == halo);
        if !same {
            let d = &self.device;
            let sensor_src = format!(
                "{SENSOR_WGSL}\n{}",
                LENS_WGSL.replace(
                    "    // LENS TAPS\n",
                    &lens_taps_wgsl(&lens, self.filterable)
                )
            );
            let sensor_module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("sensor.wgsl + lens.wgsl"),
                source: wgpu::ShaderSource::Wgsl(sensor_src.into()),
            });
            let bloom_src = BLOOM_WGSL.replace("    // BLOOM TAPS\n", &bloom_taps_wgsl(&halo));
            let bloom_module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("bloom.wgsl"),
                source: wgpu::ShaderSource::Wgsl(bloom_src.into()),
            });
            let post = &self.post_pipeline_layout;
            self.kernels = Some(Kernels {
                sensor: full_screen_pipeline(
                    d,
                    "sensor",
                    &self.sensor_pipeline_layout,
                    &sensor_module,
                    "fs_main",
                    OUTPUT_FORMAT,
                ),
                blur: full_screen_pipeline(
                    d,
                    "bloom blur",
                    post,
                    &bloom_module,
                    "fs_blur",
                    HALO_FORMAT,
                ),
                lens,
                halo,
            });
        }
        self.kernels.as_ref().unwrap_or_else(|| unreachable!())
    }

    fn targets(&mut self, w: u32, h: u32, samples: u32, shadow_px: u32) -> &Targets {
        let key = (w, h, samples, shadow_px);
        if self.targets.as_ref().is_some_and(|t| t.key == key) {
            return self.targets.as_ref().unwrap_or_else(|| unreachable!());
        }
        let d = &self.device;
        let tex = |label, w, h, format, samples, usage| {
            d.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        use wgpu::TextureUsages as U;
        let shadow = tex(
            "shadow map",
            shadow_px,
            shadow_px,
            DEPTH_FORMAT,
            1,
            U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
        );
        let msaa = |label| {
            (samples > 1).then(|| {
                tex(
                    label,
                    w,
                    h,
                    RADIANCE_MSAA_FORMAT,
                    samples,
                    U::RENDER_ATTACHMENT,
                )
            })
        };
        let (msaa, msaa_smear) = (msaa("msaa"), msaa("msaa smear"));
        let smear = tex(
            "smear",
            w,
            h,
            radiance_format(samples),
            1,
            U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
        );
        let radiance = tex(
            "radiance",
            w,
            h,
            radiance_format(samples),
            1,
            U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
        );
        let moved = tex(
            "moved",
            w,
            h,
            MOVED_FORMAT,
            1,
            U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
        );
        let halo_px = (w.div_ceil(HALO_BLOCK_PX), h.div_ceil(HALO_BLOCK_PX));
        let halo = |label| {
            tex(
                label,
                halo_px.0,
                halo_px.1,
                HALO_FORMAT,
                1,
                U::RENDER_ATTACHMENT | U::TEXTURE_BINDING,
            )
        };
        let halos = [halo("halo"), halo("halo (x)")];
        let depth = tex("depth", w, h, DEPTH_FORMAT, samples, U::RENDER_ATTACHMENT);
        let output = tex(
            "output",
            w,
            h,
            OUTPUT_FORMAT,
            1,
            U::RENDER_ATTACHMENT | U::COPY_SRC,
        );
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let padded_row =
            w.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(h),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let shadow_view = view(&shadow);
        let radiance_view = view(&radiance);
        let lit_bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lit"),
            layout: &self.lit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.globals.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&self.compare_sampler),
                },
            ],
        });
        let moved_view = view(&moved);
        let smear_view = view(&smear);
        let halo_views = [view(&halos[0]), view(&halos[1])];
        let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        let tv = wgpu::BindingResource::TextureView;
        let post_bind = |label, source| {
            d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &self.post_layout,
                entries: &[
                    entry(0, tv(source)),
                    entry(1, self.bloom.as_entire_binding()),
                    entry(2, tv(&smear_view)),
                    entry(3, wgpu::BindingResource::Sampler(&self.nearest_sampler)),
                ],
            })
        };
        let sensor_bind = |label, source, halo| {
            d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &self.sensor_layout,
                entries: &[
                    entry(0, tv(source)),
                    entry(1, self.sensor.as_entire_binding()),
                    entry(2, tv(halo)),
                    entry(3, wgpu::BindingResource::Sampler(&self.linear_sampler)),
                ],
            })
        };
        let motion_bind = post_bind("motion", &radiance_view);
        let down_binds = [
            post_bind("bloom down", &radiance_view),
            post_bind("bloom down (moved)", &moved_view),
        ];
        let blur_bind = post_bind("bloom blur", &halo_views[1]);
        let sensor_binds = [&radiance_view, &moved_view].map(|source| {
            [&halo_views[0], &halo_views[1]].map(|halo| sensor_bind("sensor", source, halo))
        });
        let lit_pipelines = [
            self.lit_pipeline(samples, false),
            self.lit_pipeline(samples, true),
        ];
        self.targets = Some(Targets {
            key,
            shadow_view,
            msaa_view: msaa.as_ref().map(view),
            msaa_smear_view: msaa_smear.as_ref().map(view),
            smear_view,
            radiance_view,
            moved_view,
            halo_views,
            depth_view: view(&depth),
            output_view: view(&output),
            output,
            readback,
            padded_row,
            lit_bind,
            motion_bind,
            down_binds,
            blur_bind,
            sensor_binds,
            lit_pipelines,
        });
        self.targets.as_ref().unwrap_or_else(|| unreachable!())
    }

    /// Renders one frame of `zone` (1-based) showing `snapshot` under `lighting`, the
    /// camera where the positioning system places it nominally; `seed` drives the sensor
    /// noise.
    pub fn render(
        &mut self,
        scene: &Scene,
        zone: usize,
        snapshot: &Snapshot,
        lighting: &Lighting,
        seed: u64,
    ) -> Result<GrayImage> {
        let cam = CameraModel::at_zone(scene, scene.zone(zone)?);
        self.render_from(scene, zone, &cam, snapshot, lighting, seed)
    }

    /// Renders one frame of `zone` (1-based) as seen by `cam` (e.g. a camera that the
    /// positioning system left off its nominal place).
    pub fn render_from(
        &mut self,
        scene: &Scene,
        zone: usize,
        cam: &CameraModel,
        snapshot: &Snapshot,
        lighting: &Lighting,
        seed: u64,
    ) -> Result<GrayImage> {
        let z = scene.zone(zone)?;
        let cam = *cam;
        let (w, h) = (cam.width_px, cam.height_px);
        let samples = if self.msaa_ok { scene.camera.msaa } else { 1 };
        let shadow_px = scene.lights.key.shadow_map_px;

        // The key light's orthographic view covers the camera's view of the surface.
        let surface_z = scene.surface_z_mm(z);
        // Half the view's diagonal on the surface, plus the reach of shadows cast into it.
        let reach = (w as f64).hypot(h as f64) / 2.0 / cam.px_per_mm_at(surface_z) + 35.0;
        let target = Vec3::new(
            cam.position_mm[0] as f32,
            cam.position_mm[1] as f32,
            surface_z as f32,
        );
        let l = lighting.key_direction.normalize();
        let up = if l.z.abs() > 0.99 { Vec3::Y } else { Vec3::Z };
        let light_view = glam::camera::rh::view::look_at_mat4(target + l * 600.0, target, up);
        let half = reach as f32;
        let light_proj =
            glam::camera::rh::proj::directx::orthographic(-half, half, -half, half, 1.0, 1200.0);

        let mut materials = [[0.0f32; 4]; MATERIAL_COUNT];
        let mat = |m: &mut [[f32; 4]; MATERIAL_COUNT], slot: Material, v: [f64; 4]| {
            m[slot as usize] = v.map(|x| x as f32);
        };
        let p = &scene.pegs;
        let g = &scene.block_geometry;
        let c = &scene.conveyor;
        mat(
            &mut materials,
            Material::Table,
            [scene.table.albedo.0, 0.04, 8.0, 0.0],
        );
        mat(
            &mut materials,
            Material::Belt,
            [c.belt_albedo.0, 0.02, 4.0, 0.0],
        );
        mat(
            &mut materials,
            Material::Rail,
            [c.rail_albedo.0, 0.10, 16.0, 0.0],
        );
        mat(
            &mut materials,
            Material::Block,
            [g.albedo.0, 0.20, 24.0, 0.0],
        );
        mat(
            &mut materials,
            Material::Hole,
            [g.hole_albedo.0, 0.0, 1.0, 0.0],
        );
        mat(
            &mut materials,
            Material::Peg,
            [p.albedo.0, p.specular.0, p.shininess.0, 0.0],
        );
        mat(
            &mut materials,
            Material::Led,
            [0.0, 0.0, 1.0, scene.leds.radiance.0],
        );
        let mut anisotropy = [[0.0f32; 4]; MATERIAL_COUNT];
        anisotropy[Material::Peg as usize][0] = p.brushed_anisotropy.0 as f32;
        let globals = Globals {
            view_proj: cam.view_proj().to_cols_array_2d(),
            light_view_proj: (light_proj * light_view).to_cols_array_2d(),
            light_dir: l.extend(0.0).to_array(),
            camera_pos: [
                cam.position_mm[0] as f32,
                cam.position_mm[1] as f32,
                cam.position_mm[2] as f32,
                1.0,
            ],
            lights: [
                lighting.key_intensity,
                lighting.ambient_intensity,
                1.0 / shadow_px as f32,
                0.0,
            ],
            materials,
            anisotropy,
            motion: [
                scene.sensor.exposure_time_s.0 as f32,
                cam.focal_px as f32,
                0.0,
                0.0,
            ],
        };
        let s = &scene.sensor;
        let pp = cam.principal_point_px;
        let corner = pp[0]
            .max(w as f64 - pp[0])
            .hypot(pp[1].max(h as f64 - pp[1]));
        let sensor = SensorUniform {
            a: [
                (s.exposure.0 * s.gain.0) as f32,
                s.gamma.0 as f32,
                s.vignetting.0 as f32,
                s.read_noise.0 as f32,
            ],
            b: [
                s.shot_noise.0 as f32,
                pp[0] as f32,
                pp[1] as f32,
                corner as f32,
            ],
            seed: [seed_hash(seed), 0, 0, 0],
            c: [s.bloom_strength.0 as f32, 0.0, 0.0, 0.0],
        };
        let bloom = BloomUniform {
            p: [
                (s.exposure.0 * s.gain.0) as f32,
                s.vignetting.0 as f32,
                corner as f32,
                0.0,
            ],
            q: [pp[0] as f32, pp[1] as f32, 0.0, 0.0],
        };
        let blooms = s.bloom_strength.0 > 0.0;
        let lens_kernel = gaussian_kernel(s.lens_blur_px.0);
        let halo_kernel = gaussian_kernel(halo_quarter_sigma(s.bloom_radius_px.0));
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        self.queue
            .write_buffer(&self.sensor, 0, bytemuck::bytes_of(&sensor));
        self.queue
            .write_buffer(&self.bloom, 0, bytemuck::bytes_of(&bloom));

        // The view at the table (the widest), plus room for shadows cast into it.
        let view_mm = |px: u32| px as f64 / 2.0 / cam.px_per_mm_at(0.0) + 100.0;
        let mesh = frame_mesh(
            scene,
            snapshot,
            [cam.position_mm[0], cam.position_mm[1]],
            [view_mm(w), view_mm(h)],
        );
        let bytes: &[u8] = bytemuck::cast_slice(&mesh.vertices);
        let need = (bytes.len() as u64).max(16);
        if self.vertices.as_ref().is_none_or(|(_, cap)| *cap < need) {
            let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("vertices"),
                size: need.next_power_of_two(),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.vertices = Some((buffer, need.next_power_of_two()));
        }
        let vbuf = self
            .vertices
            .as_ref()
            .map(|(b, _)| b.clone())
            .ok_or_else(|| RenderError::device("the vertex buffer", "not made"))?;
        self.queue.write_buffer(&vbuf, 0, bytes);
        let count = mesh.vertices.len() as u32;
        // The longest smear of any surface in the frame, px.
        let smear_px = mesh
            .vertices
            .iter()
            .map(|v| {
                let depth_mm = (cam.position_mm[2] - f64::from(v.position[2])).max(1e-3);
                f64::from(v.velocity_x_mm_s).abs() * scene.sensor.exposure_time_s.0 * cam.focal_px
                    / depth_mm
            })
            .fold(0.0, f64::max);
        let moves = smear_px >= MIN_SMEAR_PX;
        let casters = (mesh.shadow_start as u32).min(count)..count;

        self.kernels(lens_kernel, halo_kernel);
        self.targets(w, h, samples, shadow_px);
        let t = self
            .targets
            .as_ref()
            .ok_or_else(|| RenderError::device("the render targets", "not made"))?;
        let k = self
            .kernels
            .as_ref()
            .ok_or_else(|| RenderError::device("the kernels", "not made"))?;
        let mut enc = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.shadow_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, &self.shadow_bind, &[]);
            pass.set_vertex_buffer(0, vbuf.slice(..));
            pass.draw(casters.clone(), 0..1);
        }
        {
            fn attachment<'a>(
                msaa: &'a Option<wgpu::TextureView>,
                single: &'a wgpu::TextureView,
            ) -> Option<wgpu::RenderPassColorAttachment<'a>> {
                let (view, resolve_target) = match msaa {
                    Some(m) => (m, Some(single)),
                    None => (single, None),
                };
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })
            }
            let targets = [
                attachment(&t.msaa_view, &t.radiance_view),
                attachment(&t.msaa_smear_view, &t.smear_view),
            ];
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("lit"),
                color_attachments: &targets[..1 + usize::from(moves)],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&t.lit_pipelines[usize::from(moves)]);
            pass.set_bind_group(0, &t.lit_bind, &[]);
            pass.set_vertex_buffer(0, vbuf.slice(..));
            // Nearest first (bodies, then the scenery), so that early depth tests spare
            // the shading of hidden surfaces.
            pass.draw(casters.clone(), 0..1);
            pass.draw(0..casters.start, 0..1);
        }
        // After the lit pass: [motion,] [the bloom's three quarter-resolution passes,] the
        // sensor (the lens blur, then the sensor's response).
        let src = usize::from(moves);
        // The halo the sensor reads: blurred, or the block means themselves.
        let halo_read = usize::from(k.halo.len() == 1);
        let mut post: Vec<(
            &str,
            &wgpu::TextureView,
            &wgpu::RenderPipeline,
            &wgpu::BindGroup,
        )> = Vec::with_capacity(5);
        if moves {
            post.push((
                "motion",
                &t.moved_view,
                &self.motion_pipeline,
                &t.motion_bind,
            ));
        }
        if blooms {
            post.push((
                "bloom down",
                &t.halo_views[1],
                &self.down_pipeline,
                &t.down_binds[src],
            ));
            // At the least radius the block average and the bilinear read are the blur.
            if k.halo.len() > 1 {
                post.push(("bloom blur", &t.halo_views[0], &k.blur, &t.blur_bind));
            }
        }
        post.push((
            "sensor",
            &t.output_view,
            &k.sensor,
            &t.sensor_binds[src][halo_read],
        ));
        for (label, target, pipeline, bind) in post {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(label),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.draw(0..3, 0..1);
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &t.output,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &t.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(t.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([enc.finish()]);
        let slice = t.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::device("waiting for the GPU", e))?;
        rx.recv()
            .map_err(|e| RenderError::device("the readback", e))?
            .map_err(|e| RenderError::device("mapping the readback buffer", e))?;
        let mut pixels = Vec::with_capacity((w * h) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::device("reading back", e))?;
            for row in data.chunks(t.padded_row as usize).take(h as usize) {
                pixels.extend_from_slice(&row[..w as usize]);
            }
        }
        t.readback.unmap();
        GrayImage::from_raw(w, h, pixels)
            .ok_or_else(|| RenderError::device("the readback", "its size does not match the frame"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_sum_to_one_and_have_the_variance_of_their_sigma() {
        for sigma in [0.3, 0.7, 0.75, 0.8, 1.5, 3.0, 5.0] {
            let w = gaussian_kernel(sigma);
            let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
            assert!((total - 1.0).abs() < 1e-12, "{sigma}: {total}");
            let v = kernel_variance(&w);
            assert!((v - sigma * sigma).abs() < 1e-9, "{sigma}: {v}");
            assert!(w.windows(2).all(|p| p[0] >= p[1]), "{sigma}: {w:?}");
        }
        assert_eq!(gaussian_kernel(0.0), vec![1.0]);
    }

    #[test]
    fn the_halo_chain_spreads_by_the_bloom_radius() {
        // At 2 px the block average and the bilinear read alone are (almost) the blur.
        assert!(halo_quarter_sigma(2.0) < 0.1);
        // Wider: box + tent + (4 sigma_q)^2 = radius^2.
        let q = halo_quarter_sigma(4.0);
        let total = 15.0 / 12.0 + 16.0 / 6.0 + 16.0 * q * q;
        assert!((total - 16.0).abs() < 1e-9, "{total}");
    }
}
