//! The textures the passes draw into and read, and the bind groups over them: they
//! depend on the frame's size, MSAA and shadow-map size, so they are rebuilt only when
//! one of those changes.

use super::kernels::HALO_BLOCK_PX;
use super::pipelines::{LitVariant, Pipelines};
use super::radiance_format;
use super::readback::Readback;
use super::uniforms::UniformBuffers;
use super::{DEPTH_FORMAT, DISTORTION_MAP_FORMAT, HALO_FORMAT, MOVED_FORMAT, RADIANCE_MSAA_FORMAT};
use wgpu::TextureUsages as U;

/// A target only drawn into (or resolved from): no pass samples it.
const DRAWN: U = U::RENDER_ATTACHMENT;
/// A target drawn into by one pass and read by a later one.
const READ: U = U::RENDER_ATTACHMENT.union(U::TEXTURE_BINDING);

/// What the size-dependent targets are made for: the frame's width and height (px),
/// its samples per pixel and the shadow map's side (px).
pub(super) type TargetsKey = (u32, u32, u32, u32);

/// Size-dependent targets, rebuilt only when the frame size or MSAA changes.
pub(super) struct Targets {
    pub key: TargetsKey,
    pub shadow_view: wgpu::TextureView,
    pub msaa_view: Option<wgpu::TextureView>,
    pub msaa_smear_view: Option<wgpu::TextureView>,
    /// Each pixel's smear along image x, px (written only when something moves).
    pub smear_view: wgpu::TextureView,
    pub radiance_view: wgpu::TextureView,
    pub moved_view: wgpu::TextureView,
    /// The radiance after the lens's distortion.
    pub distorted_view: wgpu::TextureView,
    /// Where the distortion takes each pixel's radiance from, px (drawn once per lens).
    pub distortion_map_view: wgpu::TextureView,
    /// The halo at a quarter of the resolution: blurred (read by the sensor), block means.
    pub halo_views: [wgpu::TextureView; 2],
    pub depth_view: wgpu::TextureView,
    /// The sensor's output and its copy for the host.
    pub readback: Readback,
    pub lit_bind: wgpu::BindGroup,
    pub motion_bind: wgpu::BindGroup,
    /// The distortion pass, reading the lit radiance or the motion pass's output.
    pub distort_binds: [wgpu::BindGroup; 2],
    /// The map's pass, which reads neither the map nor the radiance.
    pub distortion_map_bind: wgpu::BindGroup,
    /// The bloom's first pass, reading the lit radiance, the motion pass's output or the
    /// distortion's.
    pub down_binds: [wgpu::BindGroup; 3],
    pub blur_bind: wgpu::BindGroup,
    /// The sensor pass, reading the lit radiance, the motion pass's output or the
    /// distortion's, and the blurred halo or the block means, into the readback's
    /// output.
    pub sensor_binds: [[wgpu::BindGroup; 2]; 3],
    /// The lit pipelines of a still frame and of one where something moves (with the
    /// smear target), each made for the first frame that needs it: a pipeline's compile
    /// costs lavapipe about as much as a frame, and most batches never move.
    pub lit: [Option<LitPipelines>; 2],
}

/// The lit pass's pipelines for one kind of frame (still, or moving).
pub struct LitPipelines {
    /// Every surface but the pegs, the print and the surfaces that only receive shadows
    /// where none can fall.
    pub plain: wgpu::RenderPipeline,
    /// The pegs, with their brushed lobe.
    pub brushed: wgpu::RenderPipeline,
    /// The surfaces that only receive shadows, where no caster's shadow reaches: no
    /// lookup, and a depth test of less, so that it leaves the pixels drawn before it
    /// with the lookup (`super::shadowed`).
    pub unshadowed: wgpu::RenderPipeline,
    /// The printed target's face's, made for the first frame that shows one.
    pub print: Option<wgpu::RenderPipeline>,
}

impl LitPipelines {
    /// The pipelines of a still frame or a `moving` one for `samples` per pixel, the
    /// print's left for [`LitPipelines::ensure_print`].
    pub(super) fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        samples: u32,
        moving: bool,
    ) -> LitPipelines {
        let lit = |brushed, shadowed| {
            let variant = LitVariant {
                moving,
                brushed,
                shadowed,
                depth_less: !shadowed,
                ..LitVariant::default()
            };
            pipelines.lit(device, samples, variant)
        };
        LitPipelines {
            plain: lit(false, true),
            brushed: lit(true, true),
            unshadowed: lit(false, false),
            print: None,
        }
    }

    /// Makes the printed target's face's pipeline unless it is made.
    pub(super) fn ensure_print(
        &mut self,
        device: &wgpu::Device,
        pipelines: &Pipelines,
        samples: u32,
        moving: bool,
    ) {
        if self.print.is_none() {
            let variant = LitVariant {
                moving,
                print: true,
                shadowed: true,
                ..LitVariant::default()
            };
            self.print = Some(pipelines.lit(device, samples, variant));
        }
    }
}

fn texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

fn view(t: &wgpu::Texture) -> wgpu::TextureView {
    t.create_view(&Default::default())
}

/// A single-sampled texture that one pass draws and a later one reads.
fn intermediate(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> wgpu::TextureView {
    view(&texture(device, label, size, format, 1, READ))
}

/// A texture of `samples` per pixel that a pass only draws into (or resolves from).
fn drawn(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
) -> wgpu::TextureView {
    view(&texture(device, label, size, format, samples, DRAWN))
}

/// The bind group of a full-screen pass over `layout`: the texture it reads, its
/// uniform, a second texture and its sampler (bindings 0 to 3).
fn full_screen_bind(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    uniform: &wgpu::Buffer,
    textures: [&wgpu::TextureView; 2],
    sampler: &wgpu::Sampler,
) -> wgpu::BindGroup {
    let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
    let tv = wgpu::BindingResource::TextureView;
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[
            entry(0, tv(textures[0])),
            entry(1, uniform.as_entire_binding()),
            entry(2, tv(textures[1])),
            entry(3, wgpu::BindingResource::Sampler(sampler)),
        ],
    })
}

/// The sensor pass's bind group: the radiance and the halo it reads, its uniform, the
/// windows and the output `grey`.
fn sensor_bind(
    device: &wgpu::Device,
    uniforms: &UniformBuffers,
    pipelines: &Pipelines,
    [radiance, halo]: [&wgpu::TextureView; 2],
    grey: &wgpu::Buffer,
) -> wgpu::BindGroup {
    let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
    let tv = wgpu::BindingResource::TextureView;
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sensor"),
        layout: &pipelines.sensor_layout,
        entries: &[
            entry(0, tv(radiance)),
            entry(1, uniforms.sensor.as_entire_binding()),
            entry(2, tv(halo)),
            entry(3, uniforms.windows.as_entire_binding()),
            entry(4, grey.as_entire_binding()),
        ],
    })
}

/// The lit pass's bind group: the uniforms and the shadow map it compares against.
fn lit_bind(
    device: &wgpu::Device,
    uniforms: &UniformBuffers,
    pipelines: &Pipelines,
    shadow_view: &wgpu::TextureView,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lit"),
        layout: &pipelines.lit_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.globals.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(shadow_view),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Sampler(&pipelines.samplers.compare),
            },
        ],
    })
}

impl Targets {
    /// The targets and bind groups for `key`.
    pub(super) fn new(
        device: &wgpu::Device,
        uniforms: &UniformBuffers,
        pipelines: &Pipelines,
        key: TargetsKey,
    ) -> Targets {
        let (w, h, samples, shadow_px) = key;
        let size = (w, h);
        let shadow_view = intermediate(device, "shadow map", (shadow_px, shadow_px), DEPTH_FORMAT);
        let msaa = |label| {
            (samples > 1).then(|| drawn(device, label, size, RADIANCE_MSAA_FORMAT, samples))
        };
        let (msaa_view, msaa_smear_view) = (msaa("msaa"), msaa("msaa smear"));
        let smear_view = intermediate(device, "smear", size, radiance_format(samples));
        let radiance_view = intermediate(device, "radiance", size, radiance_format(samples));
        let moved_view = intermediate(device, "moved", size, MOVED_FORMAT);
        let distorted_view = intermediate(device, "distorted", size, MOVED_FORMAT);
        let halo_px = (w.div_ceil(HALO_BLOCK_PX), h.div_ceil(HALO_BLOCK_PX));
        let halo_views =
            ["halo", "halo (x)"].map(|l| intermediate(device, l, halo_px, HALO_FORMAT));
        let depth_view = drawn(device, "depth", size, DEPTH_FORMAT, samples);
        let readback = Readback::new(device, w, h);
        let lit_bind = lit_bind(device, uniforms, pipelines, &shadow_view);
        let post_bind = |label, source| {
            let (layout, sampler) = (&pipelines.post_layout, &pipelines.samplers.nearest);
            let textures = [source, &smear_view];
            full_screen_bind(device, label, layout, &uniforms.bloom, textures, sampler)
        };
        let motion_bind = post_bind("motion", &radiance_view);
        // The distortion reads the radiance bilinearly and the map of where each pixel
        // came from; the map's own pass reads nothing (the smear stands in for the map).
        let distortion_map_view =
            intermediate(device, "distortion map", size, DISTORTION_MAP_FORMAT);
        let distort_bind = |label, textures| {
            let (layout, sampler) = (&pipelines.distort_layout, &pipelines.samplers.linear);
            full_screen_bind(device, label, layout, &uniforms.sensor, textures, sampler)
        };
        let distort_binds = [
            distort_bind("distort", [&radiance_view, &distortion_map_view]),
            distort_bind("distort (moved)", [&moved_view, &distortion_map_view]),
        ];
        let distortion_map_bind = distort_bind("distortion map", [&radiance_view, &smear_view]);
        let down_binds = [
            post_bind("bloom down", &radiance_view),
            post_bind("bloom down (moved)", &moved_view),
            post_bind("bloom down (distorted)", &distorted_view),
        ];
        let blur_bind = post_bind("bloom blur", &halo_views[1]);
        let sensor_binds = [&radiance_view, &moved_view, &distorted_view].map(|source| {
            [&halo_views[0], &halo_views[1]].map(|halo| {
                sensor_bind(device, uniforms, pipelines, [source, halo], &readback.grey)
            })
        });
        Targets {
            key,
            shadow_view,
            msaa_view,
            msaa_smear_view,
            smear_view,
            radiance_view,
            moved_view,
            distorted_view,
            distortion_map_view,
            halo_views,
            depth_view,
            readback,
            lit_bind,
            motion_bind,
            distort_binds,
            distortion_map_bind,
            down_binds,
            blur_bind,
            sensor_binds,
            lit: [None, None],
        }
    }
}
