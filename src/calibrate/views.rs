//! Rendered views of the target for calibration: the target alone on a zone's surface
//! (leant on a stand, tilted), through the scene's camera with its lens, each with its
//! exact truth (the pose, the projected points, the camera the renderer used).

use super::error::CalibrationError;
use super::target::{Target, TargetPose};
use crate::render::camera::CameraModel;
use crate::render::{Lighting, Renderer};
use crate::scene::Scene;
use crate::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use crate::scene::target::PLATE_THICKNESS_MM;
use glam::{DMat3, DQuat, Vec3};
use image::GrayImage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The smallest tilt of the target from facing the camera, degrees: Zhang's method needs
/// views whose planes differ; 10 degrees apart is the least OpenCV's guide asks for.
const MIN_TILT_DEG: f64 = 10.0;
/// The largest tilt, degrees: OpenCV's guide keeps views under 45 degrees, beyond which a
/// checker's far squares shrink and foreshortened dots lose their shape.
const MAX_TILT_DEG: f64 = 45.0;
/// How far in from the frame's edge every target point stays, px: the detector's ring
/// (5 px) and refining window (5 px) with room to spare.
const EDGE_MARGIN_PX: f64 = 14.0;
/// How high above the zone's surface the target's centre stands, mm: 20 to 120 mm, the
/// plate on a stand (a 3D-printed wedge or a small tripod), so that it can tilt.
const STAND_MM: [f64; 2] = [20.0, 120.0];
/// The most poses drawn for one view before the target is declared not to fit.
const MAX_DRAWS: usize = 2000;

/// The camera the renderer used, in OpenCV's terms (pixel centres at integers).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewCamera {
    /// Image size, px.
    pub image_size_px: [u32; 2],
    /// Focal length along x, px.
    pub fx_px: f64,
    /// Focal length along y, px.
    pub fy_px: f64,
    /// Principal point x, px.
    pub cx_px: f64,
    /// Principal point y, px.
    pub cy_px: f64,
    /// Distortion `[k1, k2, p1, p2, k3]`.
    pub k: [f64; 5],
}

impl ViewCamera {
    /// The renderer's camera in OpenCV's terms: its pixel (i, j) spans [j, j + 1), so its
    /// principal point is half a pixel further than OpenCV's.
    pub fn of(cam: &CameraModel) -> ViewCamera {
        let d = cam.distortion;
        ViewCamera {
            image_size_px: [cam.width_px, cam.height_px],
            fx_px: cam.focal_px,
            fy_px: cam.focal_px,
            cx_px: cam.principal_point_px[0] - 0.5,
            cy_px: cam.principal_point_px[1] - 0.5,
            k: [d[0], d[1], d[2], d[3], 0.0],
        }
    }

    /// fx, fy, cx, cy, k1, k2, p1, p2, k3 (the order of `zhang::INTRINSIC_NAMES`).
    pub fn intrinsics(&self) -> [f64; 9] {
        let k = self.k;
        [
            self.fx_px, self.fy_px, self.cx_px, self.cy_px, k[0], k[1], k[2], k[3], k[4],
        ]
    }
}

/// The exact truth of one rendered view.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewTruth {
    /// The view's number (0-based).
    pub view: usize,
    /// The frame's seed (its lights and sensor noise).
    pub seed: u64,
    /// The zone (1-based) whose camera took it.
    pub zone: usize,
    /// The target.
    pub target: Target,
    /// The target's pose in the camera frame (OpenCV's rvec, tvec).
    pub pose: TargetPose,
    /// The target frame's origin in the world, mm.
    pub world_position_mm: [f64; 3],
    /// The target frame's rotation in the world, as a quaternion (x, y, z, w).
    pub world_rotation_xyzw: [f64; 4],
    /// Each target point's exact image (OpenCV pixel coordinates), in the target's order.
    pub points_px: Vec<[f64; 2]>,
    /// The camera the renderer used.
    pub camera: ViewCamera,
}

/// One rendered view of the target and its truth.
#[derive(Clone, Debug)]
pub struct TargetView {
    /// The frame.
    pub image: GrayImage,
    /// What it shows, exactly.
    pub truth: ViewTruth,
}

/// The scene as the renderer draws `target` in it: its `[target]` section set, so that the
/// target's print is lit as the scene says.
pub fn scene_with_target(scene: &Scene, target: &Target) -> Scene {
    let mut s = scene.clone();
    s.target = Some(*target);
    // The renderer draws the print as each pixel's exact share (shaders/lit.wgsl); four
    // samples a pixel smooth the rest, the plate's outline against the surface.
    s.camera.msaa = 4;
    // The exposure locked so that the light print reads under full scale (a clipped
    // white spreads into the bloom's halo), as docs/calibration.md tells a user to.
    s.sensor.exposure.0 *= VIEW_EXPOSURE;
    s
}

/// The views' exposure, of the scene's: the white print (0.8) then reads about 200 of 255
/// under the brightest key light.
const VIEW_EXPOSURE: f64 = 0.75;

/// The target the scene holds for `pattern`, or the pattern's default.
pub fn scene_target(scene: &Scene, pattern: super::target::TargetPattern) -> Target {
    scene
        .target
        .filter(|t| t.pattern == pattern)
        .unwrap_or_else(|| Target::default_for(pattern))
}

/// `scene` with `target` in it (checked), the camera of its zone `zone` (1-based) and
/// that zone's surface height, mm.
fn target_in_zone(
    scene: &Scene,
    zone: usize,
    target: &Target,
) -> Result<(Scene, CameraModel, f64), CalibrationError> {
    target.check().map_err(CalibrationError::BadTarget)?;
    let z = scene
        .zone(zone)
        .map_err(|e| CalibrationError::Render(e.to_string()))?;
    let with = scene_with_target(scene, target);
    let cam = CameraModel::at_zone(&with, z);
    let surface_mm = with.surface_z_mm(z);
    Ok((with, cam, surface_mm))
}

/// Renders `n` views of `target` in zone `zone` (1-based) of `scene`, its poses and
/// lights drawn from `seed`.
pub fn render_views(
    renderer: &mut Renderer,
    scene: &Scene,
    zone: usize,
    target: &Target,
    n: usize,
    seed: u64,
) -> Result<Vec<TargetView>, CalibrationError> {
    let (scene, cam, surface_mm) = target_in_zone(scene, zone, target)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7461_7267_6574_0001);
    let mut out = Vec::with_capacity(n);
    for view in 0..n {
        let (pose, world) = draw_pose(&mut rng, &cam, target, surface_mm).ok_or_else(|| {
            CalibrationError::Render(format!(
                "a {} x {} target of pitch {} mm does not fit the view at tilts of \
                 {MIN_TILT_DEG}-{MAX_TILT_DEG} degrees",
                target.rows, target.cols, target.pitch_mm
            ))
        })?;
        out.push(render_at(
            renderer, &scene, zone, &cam, target, world, pose, view, seed,
        )?);
    }
    Ok(out)
}

/// The dot grid laid flat for the camera's tilt: OpenCV's asymmetric grid of 11 rows of
/// 7 dots at 11 mm pitch, 143 x 110 mm of points (a plate of 187 x 154 mm, most of the
/// view at the table). A tilt shows as the keystone across the grid, which grows with the
/// square of its extent: over the 4 x 11 default's 60 x 85 mm a 0.3 degree tilt moves the
/// dots by under 0.3 px, a few times the detection's bias. Any grid that fills half the
/// view or more does (printed to A4 or A3).
pub fn flat_target() -> Target {
    Target {
        cols: 7,
        pitch_mm: 11.0,
        ..Target::default_for(super::target::TargetPattern::Circles)
    }
}

/// Frame seeds of the flat view, apart from the tilted views'.
const FLAT_VIEW_DOMAIN: u64 = 0x666c_6174_0000_0001;

/// One view of `target` lying flat on the surface of zone `zone` (1-based) of `scene`, its
/// print up, centred under the camera and squared to the world's axes: the view whose
/// pose gives the camera's tilt from the zones' plane (`zhang::flat_view_tilt_deg`), as an
/// integrator lays the calibrated camera's target on the table once.
pub fn flat_view(
    renderer: &mut Renderer,
    scene: &Scene,
    zone: usize,
    target: &Target,
    seed: u64,
) -> Result<TargetView, CalibrationError> {
    let (scene, cam, surface_mm) = target_in_zone(scene, zone, target)?;
    // The target's axes those of the camera looking straight down (x along the world's
    // x, y along its -y, z down): the plate's back, its thickness below the print, on the
    // surface.
    let r_wt = DMat3::from_cols(glam::DVec3::X, -glam::DVec3::Y, -glam::DVec3::Z);
    let [ex, ey] = target.extent_mm();
    let centre_t = glam::DVec3::new(ex / 2.0, ey / 2.0, 0.0);
    let centre_w = glam::DVec3::new(
        cam.position_mm[0],
        cam.position_mm[1],
        surface_mm + PLATE_THICKNESS_MM,
    );
    let pos_w = centre_w - r_wt * centre_t;
    let rot = DQuat::from_mat3(&r_wt).normalize();
    let pose = camera_pose(&cam, pos_w.to_array(), rot)
        .ok_or_else(|| CalibrationError::Render("the flat target has no pose".into()))?;
    render_at(
        renderer,
        &scene,
        zone,
        &cam,
        target,
        (pos_w.to_array(), rot),
        pose,
        0,
        seed ^ FLAT_VIEW_DOMAIN,
    )
}

/// Renders `target` at its world pose `world` (position, rotation) through `cam` in zone
/// `zone` of `scene` (the target's scene, [`scene_with_target`]), with its truth; `pose`
/// stands for the camera pose should the renderer's f32 pose give none.
#[allow(clippy::too_many_arguments)]
fn render_at(
    renderer: &mut Renderer,
    scene: &Scene,
    zone: usize,
    cam: &CameraModel,
    target: &Target,
    world: ([f64; 3], DQuat),
    pose: TargetPose,
    view: usize,
    seed: u64,
) -> Result<TargetView, CalibrationError> {
    let frame_seed = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(view as u64);
    let snapshot = Snapshot {
        time_s: 0.0,
        belt_speed_mm_s: 0.0,
        bodies: vec![BodyPose {
            kind: BodyKind::Target { target: *target },
            position_mm: Vec3::new(world.0[0] as f32, world.0[1] as f32, world.0[2] as f32),
            rotation: world.1.as_quat(),
            velocity_mm_s: Vec3::ZERO,
        }],
    };
    let lighting = Lighting::draw(scene, frame_seed, 1.0);
    let image = renderer
        .render_from(scene, zone, cam, &snapshot, &lighting, frame_seed)
        .map_err(|e| CalibrationError::Render(e.to_string()))?;
    // The renderer's f32 pose, so that the truth is what it drew.
    let body = &snapshot.bodies[0];
    let pos = body.position_mm.as_dvec3();
    let rot = body.rotation.as_dquat();
    let points_px = target
        .points_mm()
        .iter()
        .map(|p| {
            let w = pos + rot * glam::DVec3::from_array(*p);
            cam.project(w.to_array())
                .map(|q| [q[0] - 0.5, q[1] - 0.5])
                .unwrap_or([f64::NAN; 2])
        })
        .collect();
    let pose = camera_pose(cam, pos.to_array(), rot).unwrap_or(pose);
    Ok(TargetView {
        image,
        truth: ViewTruth {
            view,
            seed: frame_seed,
            zone,
            target: *target,
            pose,
            world_position_mm: pos.to_array(),
            world_rotation_xyzw: rot.to_array(),
            points_px,
            camera: ViewCamera::of(cam),
        },
    })
}

/// The camera's rotation (rows) and translation: camera coordinates from world ones.
fn world_to_camera(cam: &CameraModel) -> (DMat3, glam::DVec3) {
    let m = cam.world_to_camera();
    let r = DMat3::from_cols_array_2d(&[
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]);
    (r, glam::DVec3::new(m[0][3], m[1][3], m[2][3]))
}

/// The target's pose in the camera frame from its world pose.
fn camera_pose(cam: &CameraModel, position_mm: [f64; 3], rotation: DQuat) -> Option<TargetPose> {
    let (r, t) = world_to_camera(cam);
    let rc = r * DMat3::from_quat(rotation);
    let tc = r * glam::DVec3::from_array(position_mm) + t;
    let rows = [0, 1, 2].map(|i| rc.row(i).to_array());
    Some(TargetPose::from_matrix(rows, tc.to_array()))
}

/// Draws a pose of the target in view: tilted from facing the camera by 10-45 degrees
/// about an axis of any direction, turned by any angle about its normal, its centre on a
/// stand 20-120 mm above the surface; every point 14 px inside the frame, the plate above
/// the surface. The camera pose and the world pose (position, rotation).
fn draw_pose(
    rng: &mut ChaCha8Rng,
    cam: &CameraModel,
    target: &Target,
    surface_mm: f64,
) -> Option<(TargetPose, ([f64; 3], DQuat))> {
    let (r_wc, t_wc) = world_to_camera(cam);
    let r_cw = r_wc.transpose();
    let [ex, ey] = target.extent_mm();
    let centre_t = glam::DVec3::new(ex / 2.0, ey / 2.0, 0.0);
    let pts = target.points_mm();
    let [x0, y0, x1, y1] = target.plate_mm();
    let corners: Vec<glam::DVec3> = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
        .iter()
        .flat_map(|c| [0.0, PLATE_THICKNESS_MM].map(|z| glam::DVec3::new(c[0], c[1], z)))
        .collect();
    let (w, h) = (cam.width_px as f64, cam.height_px as f64);
    for _ in 0..MAX_DRAWS {
        let spin = rng.random_range(0.0..std::f64::consts::TAU);
        let axis_dir = rng.random_range(0.0..std::f64::consts::TAU);
        let tilt = rng.random_range(MIN_TILT_DEG..MAX_TILT_DEG).to_radians();
        let axis = glam::DVec3::new(axis_dir.cos(), axis_dir.sin(), 0.0);
        // Facing the camera: the target's axes are the camera's; then spun and tilted.
        let r_ct = DMat3::from_axis_angle(axis, tilt) * DMat3::from_rotation_z(spin);
        let height = rng.random_range(STAND_MM[0]..STAND_MM[1]);
        let u = rng.random_range(0.15..0.85) * w;
        let v = rng.random_range(0.15..0.85) * h;
        // The centre on the ray through (u, v) (undistorted: the check below is exact),
        // at the stand's height above the surface.
        let ray_c = glam::DVec3::new(
            (u - cam.principal_point_px[0]) / cam.focal_px,
            (v - cam.principal_point_px[1]) / cam.focal_px,
            1.0,
        );
        let origin_w = r_cw * (-t_wc);
        let ray_w = r_cw * ray_c;
        if ray_w.z.abs() < 1e-9 {
            continue;
        }
        let s = (surface_mm + height - origin_w.z) / ray_w.z;
        let centre_w = origin_w + s * ray_w;
        let r_wt = r_cw * r_ct;
        let pos_w = centre_w - r_wt * centre_t;
        let inside = pts.iter().all(|p| {
            cam.project((pos_w + r_wt * glam::DVec3::from_array(*p)).to_array())
                .is_some_and(|q| {
                    q[0] > EDGE_MARGIN_PX
                        && q[1] > EDGE_MARGIN_PX
                        && q[0] < w - EDGE_MARGIN_PX
                        && q[1] < h - EDGE_MARGIN_PX
                })
        });
        let above = corners
            .iter()
            .all(|c| (pos_w + r_wt * *c).z > surface_mm + 0.5);
        if inside && above {
            let rot = DQuat::from_mat3(&r_wt).normalize();
            let pose = camera_pose(cam, pos_w.to_array(), rot)?;
            return Some((pose, (pos_w.to_array(), rot)));
        }
    }
    None
}
