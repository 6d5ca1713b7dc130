//! The uniforms the shaders read, computed from the scene once per frame, and their
//! buffers. Each struct mirrors a WGSL one field for field (the unit test below holds the
//! layouts equal): `Globals` is in `shaders/common.wgsl`, `SensorUniform` is `Sensor` in
//! `shaders/sensor.wgsl` and `BloomUniform` is `Bloom` in `shaders/bloom.wgsl`.

use super::super::Lighting;
use super::super::camera::CameraModel;
use super::super::mesh::{MATERIAL_COUNT, Material};
use crate::scene::snapshot::BodyPose;
use crate::scene::target::{Target, TargetPattern};
use crate::scene::{Scene, Zone};
use glam::{Mat4, Vec3};

/// What the shadow and the lit pass read (`shaders/common.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Globals {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    light_dir: [f32; 4],
    camera_pos: [f32; 4],
    lights: [f32; 4],
    materials: [[f32; 4]; MATERIAL_COUNT],
    anisotropy: [[f32; 4]; MATERIAL_COUNT],
    motion: [f32; 4],
    print_h: [[f32; 4]; 3],
    print: [f32; 4],
    print_size: [f32; 4],
}

impl Globals {
    /// The unit direction towards the key light.
    pub(super) fn toward_light(&self) -> Vec3 {
        Vec3::from_slice(&self.light_dir[..3])
    }

    /// The world size of one of the key light's `shadow_px` shadow-map texels, mm.
    pub(super) fn shadow_texel_mm(&self, shadow_px: u32) -> f32 {
        // The orthographic projection maps [-half, half] to [-1, 1]: its x row's scale
        // is 1 / half.
        let m = Mat4::from_cols_array_2d(&self.light_view_proj);
        2.0 / (m.x_axis.x.hypot(m.y_axis.x).hypot(m.z_axis.x) * shadow_px as f32)
    }

    /// The views of `cam` and of the key light over `zone`, the lights, the materials and
    /// the print of the frame's target (`printed`, [`crate::render::mesh::printed_target`]).
    pub(super) fn new(
        scene: &Scene,
        zone: &Zone,
        cam: &CameraModel,
        lighting: &Lighting,
        printed: Option<(&Target, &BodyPose)>,
    ) -> Globals {
        let (print_h, print, print_size) = print_uniforms(cam, printed);
        let l = lighting.key_direction.normalize();
        let shadow_px = scene.lights.key.shadow_map_px;
        let mut anisotropy = [[0.0f32; 4]; MATERIAL_COUNT];
        anisotropy[Material::Peg as usize][0] = scene.pegs.brushed_anisotropy.0 as f32;
        Globals {
            view_proj: cam.view_proj().to_cols_array_2d(),
            light_view_proj: key_light_view_proj(scene, zone, cam, l).to_cols_array_2d(),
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
            materials: materials(scene),
            anisotropy,
            motion: [
                scene.sensor.exposure_time_s.0 as f32,
                cam.focal_px as f32,
                0.0,
                0.0,
            ],
            print_h,
            print,
            print_size,
        }
    }
}

/// The print of the frame's target as the lit shader reads it (`shaders/common.wgsl`):
/// the homography taking the undistorted pinhole image's pixel coordinates (origin at the
/// frame's top-left corner) to the target frame's plane z = 0 (mm), its rows; the pattern
/// (0 none, 1 checker, 2 dot grid), pitch and dot radius; the points a row and rows, and
/// the light and dark albedos. All zero without a target, or if the plane is seen edge-on.
#[allow(clippy::type_complexity)]
fn print_uniforms(
    cam: &CameraModel,
    printed: Option<(&Target, &BodyPose)>,
) -> ([[f32; 4]; 3], [f32; 4], [f32; 4]) {
    let none = ([[0.0; 4]; 3], [0.0; 4], [0.0; 4]);
    let Some((target, body)) = printed else {
        return none;
    };
    // What the mesh is made of: the body's f32 pose, taken exactly to f64.
    let pos = body.position_mm.as_dvec3();
    let rot = glam::DMat3::from_quat(body.rotation.as_dquat());
    let v = cam.world_to_camera();
    let r = glam::DMat3::from_cols_array_2d(&[
        [v[0][0], v[1][0], v[2][0]],
        [v[0][1], v[1][1], v[2][1]],
        [v[0][2], v[1][2], v[2][2]],
    ]);
    let t = glam::DVec3::new(v[0][3], v[1][3], v[2][3]);
    let [cx, cy] = cam.principal_point_px;
    let k = glam::DMat3::from_cols_array_2d(&[
        [cam.focal_px, 0.0, 0.0],
        [0.0, cam.focal_px, 0.0],
        [cx, cy, 1.0],
    ]);
    // Pixels (homogeneous) from the target plane's (x, y, 1).
    let image_from_plane = k * glam::DMat3::from_cols(r * rot.x_axis, r * rot.y_axis, r * pos + t);
    if image_from_plane.determinant().abs() < 1e-12 {
        return none;
    }
    let h = image_from_plane.inverse();
    // Scaled so that the rows' entries are near 1 in f32 whatever the units.
    let scale = h.row(2).length();
    let row = |i: usize| {
        let r = h.row(i) / scale;
        [r.x as f32, r.y as f32, r.z as f32, 0.0]
    };
    let pattern = match target.pattern {
        TargetPattern::Checker => 1.0,
        TargetPattern::Circles => 2.0,
    };
    (
        [row(0), row(1), row(2)],
        [
            pattern,
            target.pitch_mm as f32,
            (target.dot_diameter() / 2.0) as f32,
            0.0,
        ],
        [
            target.cols as f32,
            target.rows as f32,
            target.light_albedo as f32,
            target.dark_albedo as f32,
        ],
    )
}

/// The key light's orthographic view towards `l`, covering the camera's view of the
/// surface of `zone` and the shadows cast into it.
fn key_light_view_proj(scene: &Scene, zone: &Zone, cam: &CameraModel, l: Vec3) -> Mat4 {
    let (w, h) = (cam.width_px, cam.height_px);
    let surface_z = scene.surface_z_mm(zone);
    // Half the view's diagonal on the surface, plus the reach of shadows cast into it.
    let reach = (w as f64).hypot(h as f64) / 2.0 / cam.px_per_mm_at(surface_z) + 35.0;
    let target = Vec3::new(
        cam.position_mm[0] as f32,
        cam.position_mm[1] as f32,
        surface_z as f32,
    );
    let up = if l.z.abs() > 0.99 { Vec3::Y } else { Vec3::Z };
    let light_view = glam::camera::rh::view::look_at_mat4(target + l * 600.0, target, up);
    let half = reach as f32;
    let light_proj =
        glam::camera::rh::proj::directx::orthographic(-half, half, -half, half, 1.0, 1200.0);
    light_proj * light_view
}

/// Per material slot: albedo, specular, shininess, emitted radiance.
fn materials(scene: &Scene) -> [[f32; 4]; MATERIAL_COUNT] {
    let p = &scene.pegs;
    let g = &scene.block_geometry;
    let c = &scene.conveyor;
    let target = scene
        .target
        .unwrap_or_else(|| Target::default_for(TargetPattern::Checker));
    let slots = [
        (Material::Table, [scene.table.albedo.0, 0.04, 8.0, 0.0]),
        (Material::Belt, [c.belt_albedo.0, 0.02, 4.0, 0.0]),
        (Material::Rail, [c.rail_albedo.0, 0.10, 16.0, 0.0]),
        (Material::Block, [g.albedo.0, 0.20, 24.0, 0.0]),
        (Material::Hole, [g.hole_albedo.0, 0.0, 1.0, 0.0]),
        (
            Material::Peg,
            [p.albedo.0, p.specular.0, p.shininess.0, 0.0],
        ),
        (Material::Led, [0.0, 0.0, 1.0, scene.leds.radiance.0]),
        // Matte print (laser toner on paper): no highlight to move the points.
        (Material::TargetLight, [target.light_albedo, 0.0, 1.0, 0.0]),
        (Material::TargetDark, [target.dark_albedo, 0.0, 1.0, 0.0]),
        // The shader mixes its albedo from the print's (`print_uniforms`).
        (Material::TargetPrint, [target.light_albedo, 0.0, 1.0, 0.0]),
    ];
    let mut materials = [[0.0f32; 4]; MATERIAL_COUNT];
    for (slot, v) in slots {
        materials[slot as usize] = v.map(|x| x as f32);
    }
    materials
}

/// The distance from `cam`'s principal point to the farthest corner of its frame, px.
fn corner_px(cam: &CameraModel) -> f64 {
    let pp = cam.principal_point_px;
    pp[0]
        .max(cam.width_px as f64 - pp[0])
        .hypot(pp[1].max(cam.height_px as f64 - pp[1]))
}

/// What `shaders/sensor.wgsl` reads.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct SensorUniform {
    a: [f32; 4],
    b: [f32; 4],
    seed: [u32; 4],
    c: [f32; 4],
}

impl SensorUniform {
    /// The scene's sensor seen through `cam`, its noise drawn from `seed`.
    pub(super) fn new(scene: &Scene, cam: &CameraModel, seed: u64) -> SensorUniform {
        let s = &scene.sensor;
        let pp = cam.principal_point_px;
        SensorUniform {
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
                corner_px(cam) as f32,
            ],
            seed: [seed_hash(seed), 0, 0, 0],
            c: [s.bloom_strength.0 as f32, 0.0, 0.0, 0.0],
        }
    }

    /// The same, writing a frame `height_px` high whose rows are `row_words` words of
    /// the output, in `windows` windows.
    pub(super) fn for_output(self, row_words: u32, windows: u32, height_px: u32) -> SensorUniform {
        SensorUniform {
            seed: [self.seed[0], row_words, windows, height_px],
            ..self
        }
    }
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

/// What `shaders/bloom.wgsl` reads.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct BloomUniform {
    p: [f32; 4],
    q: [f32; 4],
}

impl BloomUniform {
    /// The scale of the light over full scale: the sensor's gain and `cam`'s vignetting.
    pub(super) fn new(scene: &Scene, cam: &CameraModel) -> BloomUniform {
        let s = &scene.sensor;
        let [ppx, ppy] = cam.principal_point_px;
        BloomUniform {
            p: [
                (s.exposure.0 * s.gain.0) as f32,
                s.vignetting.0 as f32,
                corner_px(cam) as f32,
                0.0,
            ],
            q: [ppx as f32, ppy as f32, 0.0, 0.0],
        }
    }
}

/// The most windows a frame draws in.
pub(super) const MAX_WINDOWS: usize = 64;

/// The uniform buffers, made once and rewritten for every frame.
pub(super) struct UniformBuffers {
    pub globals: wgpu::Buffer,
    pub sensor: wgpu::Buffer,
    pub bloom: wgpu::Buffer,
    /// The windows the sensor pass draws (x0, y0, x1, y1, px), up to [`MAX_WINDOWS`]: a
    /// storage buffer, which the sensor pass indexes by its dispatch's z.
    pub windows: wgpu::Buffer,
}

/// A uniform buffer the size of `T`.
fn uniform_buffer<T>(device: &wgpu::Device, label: &str) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: std::mem::size_of::<T>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl UniformBuffers {
    /// The buffers, unwritten.
    pub(super) fn new(device: &wgpu::Device) -> UniformBuffers {
        UniformBuffers {
            globals: uniform_buffer::<Globals>(device, "globals"),
            sensor: uniform_buffer::<SensorUniform>(device, "sensor"),
            bloom: uniform_buffer::<BloomUniform>(device, "bloom"),
            windows: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("windows"),
                size: (MAX_WINDOWS * std::mem::size_of::<[u32; 4]>()) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        }
    }

    /// Queues the frame's uniforms.
    pub(super) fn write(
        &self,
        queue: &wgpu::Queue,
        globals: &Globals,
        sensor: &SensorUniform,
        bloom: &BloomUniform,
        windows: &[[u32; 4]],
    ) {
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(globals));
        queue.write_buffer(&self.sensor, 0, bytemuck::bytes_of(sensor));
        queue.write_buffer(&self.bloom, 0, bytemuck::bytes_of(bloom));
        let n = windows.len().min(MAX_WINDOWS);
        queue.write_buffer(&self.windows, 0, bytemuck::cast_slice(&windows[..n]));
    }
}

#[cfg(test)]
mod tests {
    use super::super::shaders;
    use super::*;
    use std::mem::{offset_of, size_of};
    use wgpu::naga;

    /// The members (name, offset) and the size of the WGSL struct `name` in `src`.
    fn wgsl_layout(src: &str, name: &str) -> (Vec<(String, usize)>, usize) {
        let module = naga::front::wgsl::parse_str(src).expect("the shader parses");
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let members = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        (members, *span as usize)
    }

    /// The members (name, offset) and the size of a Rust struct, as `wgsl_layout` gives.
    macro_rules! rust_layout {
        ($t:ty: $($field:ident),+) => {
            (
                vec![$((stringify!($field).to_string(), offset_of!($t, $field))),+],
                size_of::<$t>(),
            )
        };
    }

    #[test]
    fn the_uniforms_have_the_layout_of_the_wgsl_structs() {
        let globals = rust_layout!(Globals: view_proj, light_view_proj, light_dir, camera_pos,
            lights, materials, anisotropy, motion, print_h, print, print_size);
        assert_eq!(wgsl_layout(shaders::LIT, "Globals"), globals);
        assert_eq!(wgsl_layout(shaders::SHADOW, "Globals"), globals);
        assert_eq!(
            wgsl_layout(&shaders::sensor_with_lens(&[1.0]), "Sensor"),
            rust_layout!(SensorUniform: a, b, seed, c)
        );
        assert_eq!(
            wgsl_layout(&shaders::bloom_with_taps(&[1.0]), "Bloom"),
            rust_layout!(BloomUniform: p, q)
        );
    }

    #[test]
    fn the_key_lights_projection_leaves_w_at_exactly_one() {
        // Cause: shaders/lit.wgsl takes the shadow lookup's clip position as its NDC
        // without dividing by w, which holds only while the projection is orthographic.
        let scene = Scene::default();
        for zone in &scene.zones {
            let cam = CameraModel::at_zone(&scene, zone);
            for l in [
                Vec3::new(-0.3, 0.3, 0.9).normalize(),
                Vec3::new(0.05, -0.02, 0.998).normalize(),
                Vec3::Z,
            ] {
                let m = key_light_view_proj(&scene, zone, &cam, l);
                assert_eq!(m.row(3), glam::Vec4::W, "light {l}");
                let p = m * glam::Vec4::new(123.4, -56.7, 8.9, 1.0);
                assert_eq!(p.w, 1.0);
            }
        }
    }
}
