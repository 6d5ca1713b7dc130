//! The pipelines: the shadow pass, the lit pass, the full-screen post passes (motion,
//! distortion, bloom) and the sensor's compute pass, with their bind group layouts and
//! samplers. Those that hold the
//! scene's kernels ([`Kernels`]) or depend on the frame's MSAA (the lit pass) are made
//! when a frame first needs them; the rest once, with the device.

use super::super::mesh::Vertex;
use super::shaders;
use super::uniforms::UniformBuffers;
use super::{DEPTH_FORMAT, DISTORTION_MAP_FORMAT, HALO_FORMAT, MOVED_FORMAT, radiance_format};

/// The pipelines and layouts made once, and what the per-size bind groups are made from.
pub(super) struct Pipelines {
    pub shadow: wgpu::RenderPipeline,
    pub shadow_bind: wgpu::BindGroup,
    pub lit_layout: wgpu::BindGroupLayout,
    lit_pipeline_layout: wgpu::PipelineLayout,
    lit_module: wgpu::ShaderModule,
    /// The sensor pass's: the radiance, its uniform, the halo, the windows and the
    /// output buffer.
    pub sensor_layout: wgpu::BindGroupLayout,
    sensor_pipeline_layout: wgpu::PipelineLayout,
    /// The distortion pass's: the radiance, the sensor's uniform, the map of where each
    /// pixel came from (an unfilterable texture) and the bilinear sampler.
    pub distort_layout: wgpu::BindGroupLayout,
    distort_pipeline_layout: wgpu::PipelineLayout,
    pub post_layout: wgpu::BindGroupLayout,
    post_pipeline_layout: wgpu::PipelineLayout,
    pub motion: wgpu::RenderPipeline,
    /// The bloom's first pass (the block means), which holds no kernel.
    pub down: wgpu::RenderPipeline,
    pub samplers: Samplers,
}

/// The samplers, all clamped to the edge.
pub(super) struct Samplers {
    /// The shadow map's 2x2 percentage-closer comparison.
    pub compare: wgpu::Sampler,
    /// Bilinear: the distortion's taps where the radiance filters.
    pub linear: wgpu::Sampler,
    /// The bloom's gathers.
    pub nearest: wgpu::Sampler,
}

/// The pipelines whose shaders hold the scene's kernels as constants, and the kernels.
pub(super) struct Kernels {
    pub lens: Vec<f64>,
    pub halo: Vec<f64>,
    /// The sensor pass, for a whole frame and for one drawn in windows.
    pub sensor: [wgpu::ComputePipeline; 2],
    pub blur: wgpu::RenderPipeline,
}

/// What differs between the renderer's pipelines; [`render_pipeline`] writes the rest of
/// the descriptor once.
struct PipelineSpec<'a> {
    label: &'a str,
    layout: &'a wgpu::PipelineLayout,
    /// Holds both stages, the vertex one as `vs_main`.
    module: &'a wgpu::ShaderModule,
    /// What the vertex stage reads of a [`Vertex`]; none for a full-screen pass, which
    /// reads no vertex buffer.
    attributes: &'a [wgpu::VertexAttribute],
    /// For the passes that test depth.
    depth_bias: Option<wgpu::DepthBiasState>,
    /// Whether a fragment must be nearer than what is drawn (else no farther).
    depth_less: bool,
    samples: u32,
    /// The fragment entry point and its targets, for the passes that write colour.
    fragment: Option<(&'a str, &'a [Option<wgpu::ColorTargetState>])>,
    /// The fragment stage's override constants.
    constants: &'a [(&'a str, f64)],
}

/// The pipeline `spec` describes.
fn render_pipeline(device: &wgpu::Device, spec: &PipelineSpec) -> wgpu::RenderPipeline {
    let vertices = [Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: spec.attributes,
    })];
    let buffers: &[_] = if spec.attributes.is_empty() {
        &[]
    } else {
        &vertices
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(spec.layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers,
        },
        // Meshes are drawn double-sided (the shaders face normals towards the viewer).
        primitive: wgpu::PrimitiveState {
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: spec.depth_bias.map(|bias| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(if spec.depth_less {
                wgpu::CompareFunction::Less
            } else {
                wgpu::CompareFunction::LessEqual
            }),
            stencil: Default::default(),
            bias,
        }),
        multisample: wgpu::MultisampleState {
            count: spec.samples,
            ..Default::default()
        },
        fragment: spec.fragment.map(|(entry, targets)| wgpu::FragmentState {
            module: spec.module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: spec.constants,
                ..Default::default()
            },
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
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
    render_pipeline(
        device,
        &PipelineSpec {
            label,
            layout,
            module,
            attributes: &[],
            depth_bias: None,
            depth_less: false,
            samples: 1,
            fragment: Some((entry, &[Some(format.into())])),
            constants: &[],
        },
    )
}

/// The shadow map's depth pass, which reads only the position.
fn shadow_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
) -> wgpu::RenderPipeline {
    render_pipeline(
        device,
        &PipelineSpec {
            label: "shadow",
            layout,
            module,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3],
            // With the lit pass's normal offset, keeps surfaces from shadowing themselves.
            depth_bias: Some(wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            }),
            depth_less: false,
            samples: 1,
            fragment: None,
            constants: &[],
        },
    )
}

fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn fragment_entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty,
        count: None,
    }
}

fn texture_type(sample_type: wgpu::TextureSampleType) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type,
        view_dimension: wgpu::TextureViewDimension::D2,
        multisampled: false,
    }
}

/// The layout of a full-screen pass: the texture it reads (0), its uniform (1), a second
/// texture (2) and a sampler (3); `filterable` for the two textures.
fn full_screen_layout(
    device: &wgpu::Device,
    label: &str,
    filterable: [bool; 2],
    sampler: wgpu::SamplerBindingType,
) -> wgpu::BindGroupLayout {
    let float = |filterable| texture_type(wgpu::TextureSampleType::Float { filterable });
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            fragment_entry(0, float(filterable[0])),
            uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
            fragment_entry(2, float(filterable[1])),
            fragment_entry(3, wgpu::BindingType::Sampler(sampler)),
        ],
    })
}

/// The sensor pass's layout: the radiance and the halo (read texel by texel), the
/// sensor's uniform, the windows and the output.
fn sensor_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    };
    let texture = texture_type(wgpu::TextureSampleType::Float { filterable: false });
    let buffer = |ty| wgpu::BindingType::Buffer {
        ty,
        has_dynamic_offset: false,
        min_binding_size: None,
    };
    use wgpu::BufferBindingType::{Storage, Uniform};
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("sensor"),
        entries: &[
            entry(0, texture),
            entry(1, buffer(Uniform)),
            entry(2, texture),
            entry(3, buffer(Storage { read_only: true })),
            entry(4, buffer(Storage { read_only: false })),
        ],
    })
}

fn pipeline_layout(
    device: &wgpu::Device,
    label: &str,
    bind: &wgpu::BindGroupLayout,
) -> wgpu::PipelineLayout {
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(bind)],
        immediate_size: 0,
    })
}

fn sampler(
    device: &wgpu::Device,
    label: &str,
    filter: wgpu::FilterMode,
    compare: Option<wgpu::CompareFunction>,
) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: filter,
        min_filter: filter,
        compare,
        ..Default::default()
    })
}

impl Samplers {
    fn new(device: &wgpu::Device) -> Samplers {
        use wgpu::FilterMode::{Linear, Nearest};
        let less_equal = Some(wgpu::CompareFunction::LessEqual);
        Samplers {
            compare: sampler(device, "shadow", Linear, less_equal),
            linear: sampler(device, "halo", Linear, None),
            nearest: sampler(device, "nearest", Nearest, None),
        }
    }
}

impl Pipelines {
    /// The fixed pipelines; `filterable` says whether the distortion pass may read the
    /// 32-bit radiance bilinearly.
    pub(super) fn new(
        device: &wgpu::Device,
        uniforms: &UniformBuffers,
        filterable: bool,
    ) -> Pipelines {
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[uniform_entry(0, vf)],
        });
        let lit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit"),
            entries: &[
                uniform_entry(0, vf),
                fragment_entry(1, texture_type(wgpu::TextureSampleType::Depth)),
                fragment_entry(
                    2,
                    wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                ),
            ],
        });
        use wgpu::SamplerBindingType::{Filtering, NonFiltering};
        let sensor_layout = sensor_layout(device);
        let distort_layout = full_screen_layout(device, "distort", [filterable, false], Filtering);
        // The motion and bloom passes: the texture they read, the bloom's uniform and a
        // nearest sampler (which the motion pass does not use) and the smear (which only
        // it reads).
        let post_layout = full_screen_layout(device, "post", [false, false], NonFiltering);
        let shadow_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.globals.as_entire_binding(),
            }],
        });
        let shadow_module = shaders::module(device, "shadow.wgsl", shaders::SHADOW);
        let motion_module = shaders::module(device, "motion.wgsl", shaders::MOTION);
        let bloom_module = shaders::module(device, "bloom.wgsl", &shaders::bloom_without_taps());
        let post_pipeline_layout = pipeline_layout(device, "post", &post_layout);
        let post = |label, module, entry, format| {
            full_screen_pipeline(device, label, &post_pipeline_layout, module, entry, format)
        };
        Pipelines {
            shadow: shadow_pipeline(
                device,
                &pipeline_layout(device, "shadow", &shadow_layout),
                &shadow_module,
            ),
            shadow_bind,
            lit_pipeline_layout: pipeline_layout(device, "lit", &lit_layout),
            lit_layout,
            lit_module: shaders::module(device, "lit.wgsl", shaders::LIT),
            sensor_pipeline_layout: pipeline_layout(device, "sensor", &sensor_layout),
            sensor_layout,
            distort_pipeline_layout: pipeline_layout(device, "distort", &distort_layout),
            distort_layout,
            motion: post("motion", &motion_module, "fs_main", MOVED_FORMAT),
            down: post("bloom down", &bloom_module, "fs_down", HALO_FORMAT),
            post_pipeline_layout,
            post_layout,
            samplers: Samplers::new(device),
        }
    }

    /// The lit pipeline of `variant` for `samples` per pixel.
    pub(super) fn lit(
        &self,
        device: &wgpu::Device,
        samples: u32,
        variant: LitVariant,
    ) -> wgpu::RenderPipeline {
        let LitVariant {
            moving,
            print,
            brushed,
            shadowed,
            ..
        } = variant;
        let format = Some(radiance_format(samples).into());
        let formats = [format.clone(), format];
        render_pipeline(
            device,
            &PipelineSpec {
                label: "lit",
                layout: &self.lit_pipeline_layout,
                module: &self.lit_module,
                attributes: &wgpu::vertex_attr_array![
                    0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Uint32, 4 => Float32
                ],
                depth_bias: Some(Default::default()),
                depth_less: variant.depth_less,
                samples,
                fragment: Some((
                    match (moving, print) {
                        (false, false) => "fs_main",
                        (true, false) => "fs_moving",
                        (false, true) => "fs_print",
                        (true, true) => "fs_print_moving",
                    },
                    &formats[..1 + usize::from(moving)],
                )),
                constants: &[
                    ("BRUSHED", f64::from(u8::from(brushed))),
                    ("SHADOWED", f64::from(u8::from(shadowed))),
                ],
            },
        )
    }
}

/// Which lit pipeline: what its fragment stage draws and holds.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LitVariant {
    /// The smear target besides the radiance (a frame where something moves).
    pub moving: bool,
    /// The printed target's face (`fs_print`).
    pub print: bool,
    /// The pegs' anisotropic lobe (`BRUSHED`).
    pub brushed: bool,
    /// The key light's shadow lookup (`SHADOWED`).
    pub shadowed: bool,
    /// Drawn only where nothing as near is drawn yet (a depth test of less, not less or
    /// equal): the surfaces that only receive shadows, after they were drawn with the
    /// lookup where shadows can fall.
    pub depth_less: bool,
}

/// The distortion pass holding its lens as constants, and the lens.
pub(super) struct Distortion {
    /// `[k1, k2, p1, p2, focal_px, cx_px, cy_px, blur_sigma_px]`.
    pub lens: [f64; 8],
    pub pipeline: wgpu::RenderPipeline,
    /// Draws where each pixel's radiance came from (`fs_map`), once per lens and size.
    pub map_pipeline: wgpu::RenderPipeline,
}

impl Distortion {
    /// The distortion pass of `lens` (`[k1, k2, p1, p2, focal_px, cx_px, cy_px,
    /// lens_blur_px]`).
    /// It binds the radiance, the map of where each pixel came from, and a bilinear
    /// sampler for its pairs of taps where the radiance is `filterable`.
    pub(super) fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        lens: [f64; 8],
        filterable: bool,
    ) -> Distortion {
        let src = shaders::distort_with(&lens, filterable);
        let module = shaders::module(device, "distort.wgsl", &src);
        let layout = &pipelines.distort_pipeline_layout;
        Distortion {
            lens,
            pipeline: full_screen_pipeline(
                device,
                "distort",
                layout,
                &module,
                "fs_main",
                MOVED_FORMAT,
            ),
            map_pipeline: full_screen_pipeline(
                device,
                "distortion map",
                layout,
                &module,
                "fs_map",
                DISTORTION_MAP_FORMAT,
            ),
        }
    }
}

impl Kernels {
    /// The sensor and the bloom blur holding `lens` and `halo` (1D kernels, weights at
    /// offsets 0..=R).
    pub(super) fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        lens: Vec<f64>,
        halo: Vec<f64>,
    ) -> Kernels {
        let sensor_module =
            shaders::module(device, "sensor.wgsl", &shaders::sensor_with_lens(&lens));
        let bloom_module = shaders::module(device, "bloom.wgsl", &shaders::bloom_with_taps(&halo));
        let sensor = |windowed: bool| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("sensor"),
                layout: Some(&pipelines.sensor_pipeline_layout),
                module: &sensor_module,
                entry_point: Some("cs_main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("WINDOWED", f64::from(u8::from(windowed)))],
                    ..Default::default()
                },
                cache: None,
            })
        };
        Kernels {
            sensor: [sensor(false), sensor(true)],
            blur: full_screen_pipeline(
                device,
                "bloom blur",
                &pipelines.post_pipeline_layout,
                &bloom_module,
                "fs_blur",
                HALO_FORMAT,
            ),
            lens,
            halo,
        }
    }
}
