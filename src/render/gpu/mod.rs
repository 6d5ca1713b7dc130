//! The wgpu device and pipelines, created once and reused for every frame.
//!
//! `device` opens the adapter; `shaders` assembles the WGSL; `kernels` computes the lens
//! and halo blurs the shaders hold as constants; `uniforms` fills what the shaders read;
//! `pipelines` and `targets` make what is kept between frames; `passes` records a frame
//! and `readback` brings it to the host.

mod device;
mod kernels;
mod passes;
mod pipelines;
mod readback;
mod shaders;
mod shadowed;
mod targets;
mod uniforms;
mod windows;

pub use device::{LAVAPIPE_THREADS_VAR, NO_ADAPTER_HINT, lavapipe_threads};
pub use windows::FrameWindow;

use super::Lighting;
use super::camera::CameraModel;
use super::error::RenderError;
use super::mesh::{Vertex, frame_mesh, printed_target};
use crate::scene::Scene;
use crate::scene::snapshot::Snapshot;
use image::GrayImage;
use kernels::{Resampling, gaussian_kernel, halo_quarter_sigma};
use pipelines::{Distortion, Kernels, Pipelines};
use targets::{LitPipelines, Targets, TargetsKey};
use uniforms::{BloomUniform, Globals, SensorUniform, UniformBuffers};
use windows::{PassReach, WindowScissors};

/// The renderer's results.
type Result<T> = std::result::Result<T, RenderError>;

/// Linear radiance between the lit and the later passes (and, when something moves, each
/// pixel's smear along x in a second target of the same format): 32-bit floats, which
/// lavapipe writes and reads faster than 16-bit ones (no conversion).
const RADIANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The radiance with MSAA: 16-bit floats, which every adapter can resolve.
const RADIANCE_MSAA_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;
/// The radiance after the motion pass.
const MOVED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The bloom halo at a quarter of the resolution: 16-bit floats.
const HALO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;
/// The distortion's map: where each pixel's radiance came from, px (x, y).
const DISTORTION_MAP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;
/// The shortest smear the motion pass draws, px: one a hundredth of a pixel long changes no
/// pixel by more than a hundredth of an edge's step (a peg at rest on the stopped belt
/// still creeps by a few micrometres per second in the physics).
const MIN_SMEAR_PX: f64 = 0.01;

/// The radiance format for `samples` per pixel.
fn radiance_format(samples: u32) -> wgpu::TextureFormat {
    if samples > 1 {
        RADIANCE_MSAA_FORMAT
    } else {
        RADIANCE_FORMAT
    }
}
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A headless renderer: one wgpu device, its pipelines and targets, reused per frame.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    msaa_ok: bool,
    /// Whether 32-bit float textures filter (the distortion's bilinear pairs of taps).
    filterable: bool,
    uniforms: UniformBuffers,
    vertices: Option<(wgpu::Buffer, u64)>,
    pipelines: Pipelines,
    kernels: Option<Kernels>,
    distortion: Option<Distortion>,
    targets: Option<Targets>,
    /// The lens and the targets whose distortion map the targets hold, once drawn.
    map_drawn_for: Option<([f64; 8], TargetsKey)>,
}

impl Renderer {
    /// Creates the device: Vulkan (lavapipe) first, GL as a fallback.
    /// `TWIN_WGPU_BACKEND=gl` (or `vulkan`) forces one backend.
    pub fn new() -> Result<Renderer> {
        let device::Opened {
            device,
            queue,
            info,
            msaa_ok,
        } = device::open()?;
        let filterable = device
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE);
        let uniforms = UniformBuffers::new(&device);
        let pipelines = Pipelines::new(&device, &uniforms, filterable);
        Ok(Renderer {
            device,
            queue,
            info,
            msaa_ok,
            filterable,
            uniforms,
            vertices: None,
            pipelines,
            kernels: None,
            distortion: None,
            targets: None,
            map_drawn_for: None,
        })
    }

    /// The adapter in use (name and backend), for reports.
    pub fn adapter_description(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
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
        self.render_windows_from(scene, zone, cam, snapshot, lighting, seed, None)
    }

    /// Renders only `windows` of the frame [`Renderer::render_from`] would give: inside
    /// each window the same pixels, black elsewhere (for the servo, which looks only at
    /// the LEDs, at a fraction of a frame's cost); `None` for the whole frame.
    #[allow(clippy::too_many_arguments)]
    pub fn render_windows_from(
        &mut self,
        scene: &Scene,
        zone: usize,
        cam: &CameraModel,
        snapshot: &Snapshot,
        lighting: &Lighting,
        seed: u64,
        windows: Option<&[FrameWindow]>,
    ) -> Result<GrayImage> {
        let z = scene.zone(zone)?;
        let (w, h) = (cam.width_px, cam.height_px);
        let samples = if self.msaa_ok { scene.camera.msaa } else { 1 };
        let shadow_px = scene.lights.key.shadow_map_px;
        let s = &scene.sensor;
        let blooms = s.bloom_strength.0 > 0.0;
        // A distorting lens's blur is spread by the distortion pass's resampling
        // (`kernels::Resampling`) and the sensor's kernel after it, which adds the variance
        // the resampling leaves: either way the frame's point spread has the variance of
        // the scene's lens_blur_px.
        let resampling = cam
            .distorts()
            .then(|| Resampling::for_blur(s.lens_blur_px.0));
        let lens_sigma =
            resampling.map_or(s.lens_blur_px.0, |r| r.sensor_blur_px(s.lens_blur_px.0));
        let lens_kernel = gaussian_kernel(lens_sigma);
        let halo_kernel = gaussian_kernel(halo_quarter_sigma(s.bloom_radius_px.0));

        // The view at the table (the widest), plus room for shadows cast into it.
        let view_mm = |px: u32| px as f64 / 2.0 / cam.px_per_mm_at(0.0) + 100.0;
        let mesh = frame_mesh(
            scene,
            snapshot,
            [cam.position_mm[0], cam.position_mm[1]],
            [view_mm(w), view_mm(h)],
        );
        let vertices = self.upload_vertices(&mesh.vertices)?;
        let count = mesh.vertices.len() as u32;
        let smear_px = longest_smear_px(&mesh.vertices, cam, s.exposure_time_s.0);
        let moves = smear_px >= MIN_SMEAR_PX;
        let reach = PassReach {
            lens_radius_px: lens_kernel.len().saturating_sub(1) as u32,
            distortion_reach_px: resampling.map_or(0, Resampling::reach_px),
            halo_radius_q: halo_kernel.len().saturating_sub(1) as u32,
            halo_block_px: kernels::HALO_BLOCK_PX,
            smear_px: if moves { smear_px } else { 0.0 },
        };
        let scissors: Option<Vec<WindowScissors>> = windows.map(|ws| {
            ws.iter()
                .map(|win| reach.scissors(win, cam, (w, h)))
                .collect()
        });

        let rects = windows::sensor_rects(scissors.as_deref(), (w, h));
        if rects.len() > uniforms::MAX_WINDOWS {
            return Err(RenderError::device(
                "the frame's windows",
                format!(
                    "{} asked for, at most {}",
                    rects.len(),
                    uniforms::MAX_WINDOWS
                ),
            ));
        }
        self.ensure_kernels(lens_kernel, halo_kernel);
        self.ensure_targets((w, h, samples, shadow_px));
        let row_words = self.targets.as_ref().map_or(0, |t| t.readback.row_words());
        let globals = Globals::new(scene, z, cam, lighting, printed_target(snapshot));
        self.uniforms.write(
            &self.queue,
            &globals,
            &SensorUniform::new(scene, cam, seed).for_output(row_words, rects.len() as u32, h),
            &BloomUniform::new(scene, cam),
            &rects,
        );
        self.ensure_lit_pipelines(samples, moves, mesh.print.is_some());
        let distorts = cam.distorts();
        let mut draw_map = false;
        if distorts {
            let k = cam.distortion;
            let [cx, cy] = cam.principal_point_px;
            let lens = [
                k[0],
                k[1],
                k[2],
                k[3],
                cam.focal_px,
                cx,
                cy,
                s.lens_blur_px.0,
            ];
            self.ensure_distortion(lens);
            let drawn_for = Some((lens, (w, h, samples, shadow_px)));
            draw_map = self.map_drawn_for != drawn_for;
            self.map_drawn_for = drawn_for;
        }
        let shadowed = shadowed::shadow_rects(
            &mesh,
            cam.view_proj(),
            (w, h),
            globals.toward_light(),
            globals.shadow_texel_mm(shadow_px),
        );
        let frame = passes::PassInputs {
            pipelines: &self.pipelines,
            kernels: self
                .kernels
                .as_ref()
                .ok_or_else(|| RenderError::device("the kernels", "not made"))?,
            targets: self
                .targets
                .as_ref()
                .ok_or_else(|| RenderError::device("the render targets", "not made"))?,
            vertices: &vertices,
            casters: (mesh.shadow_start as u32).min(count)..count,
            pegs: (mesh.pegs.start as u32).min(count)..(mesh.pegs.end as u32).min(count),
            shadowed: &shadowed,
            whole: windows::Rect {
                x: 0,
                y: 0,
                x1: w,
                y1: h,
            },
            lit: self
                .targets
                .as_ref()
                .and_then(|t| t.lit[usize::from(moves)].as_ref())
                .ok_or_else(|| RenderError::device("the lit pipelines", "not made"))?,
            print: mesh
                .print
                .as_ref()
                .map(|face| (face.start as u32).min(count)..(face.end as u32).min(count)),
            moves,
            blooms,
            distortion: self.distortion.as_ref().filter(|_| distorts).map(|d| {
                passes::DistortionPasses {
                    pass: &d.pipeline,
                    map: draw_map.then_some(&d.map_pipeline),
                }
            }),
            windows: scissors.as_deref(),
            sensor_rects: &rects,
        };
        let mut enc = self.device.create_command_encoder(&Default::default());
        passes::encode(&mut enc, &frame);
        self.queue.submit([enc.finish()]);
        frame.targets.readback.read(&self.device, w, h)
    }

    /// Writes `vertices` to the vertex buffer, grown (to a power of two) when too small.
    fn upload_vertices(&mut self, vertices: &[Vertex]) -> Result<wgpu::Buffer> {
        let bytes: &[u8] = bytemuck::cast_slice(vertices);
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
        Ok(vbuf)
    }

    /// Makes the pipelines holding `lens` and `halo` (1D kernels, weights at offsets
    /// 0..=R) unless those of the last frame hold them already.
    fn ensure_kernels(&mut self, lens: Vec<f64>, halo: Vec<f64>) {
        let same = self
            .kernels
            .as_ref()
            .is_some_and(|k| k.lens == lens && k.halo == halo);
        if !same {
            let kernels = Kernels::new(&self.device, &self.pipelines, lens, halo);
            self.kernels = Some(kernels);
        }
    }

    /// Makes the distortion pass of `lens` unless that of the last distorting frame holds
    /// it already.
    fn ensure_distortion(&mut self, lens: [f64; 8]) {
        if self.distortion.as_ref().is_none_or(|d| d.lens != lens) {
            let d = Distortion::new(&self.device, &self.pipelines, lens, self.filterable);
            self.distortion = Some(d);
        }
    }

    /// Makes the lit pipelines of a still or a `moving` frame for `samples` per pixel,
    /// and the printed target's face's if `print`, unless the targets hold them already.
    fn ensure_lit_pipelines(&mut self, samples: u32, moving: bool, print: bool) {
        let (device, pipelines) = (&self.device, &self.pipelines);
        if let Some(t) = self.targets.as_mut() {
            let set = t.lit[usize::from(moving)]
                .get_or_insert_with(|| LitPipelines::new(device, pipelines, samples, moving));
            if print {
                set.ensure_print(device, pipelines, samples, moving);
            }
        }
    }

    /// Makes the targets for `key` unless those of the last frame fit it already.
    fn ensure_targets(&mut self, key: TargetsKey) {
        if self.targets.as_ref().is_none_or(|t| t.key != key) {
            let targets = Targets::new(&self.device, &self.uniforms, &self.pipelines, key);
            self.targets = Some(targets);
            // New targets hold no distortion map yet.
            self.map_drawn_for = None;
        }
    }
}

/// The longest smear of any surface in the frame during an exposure of `exposure_s`, px.
fn longest_smear_px(vertices: &[Vertex], cam: &CameraModel, exposure_s: f64) -> f64 {
    vertices
        .iter()
        .map(|v| {
            let depth_mm = (cam.position_mm[2] - f64::from(v.position[2])).max(1e-3);
            f64::from(v.velocity_x_mm_s).abs() * exposure_s * cam.focal_px / depth_mm
        })
        .fold(0.0, f64::max)
}
