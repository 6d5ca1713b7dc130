//! The twin's cell calibrated hand-eye: each zone frame's pose in the robot's frame,
//! measured with the real arm (`robot::real_arm`, the scene's arm errors) and the camera.
//!
//! - Touch-up point fit ([`ZoneMethod::Points`]): a pointer tool (the TCP) is jogged onto
//!   each LED and each of the zone's marks (`Scene::zone_marks_mm`), at `poses` approach
//!   orientations (the tool turned about the vertical by -90 to +90 degrees, from two
//!   start configurations, so that each joint's backlash and the tool's offset lie
//!   differently pose to pose). The jog is camera-guided: it stops when the camera sees
//!   the tip on the mark, i.e. the real arm's attained TCP on it to the arm's own
//!   repeatability (the last of four corrections). The controller records its nominal TCP
//!   at each touch; the camera gives each point in the zone frame (its projected centre
//!   through the scene's camera, lens and tilt, read in the frame of the two LEDs'
//!   projections as the recognizer reads it; undistorted first when the lens is known).
//!   The 3D rigid fit of the seen points onto the touched ones is the zone frame.
//! - Eye-to-hand AX = XB ([`ZoneMethod::AxXb`]): the camera stands over the zone and the
//!   robot carries a target plate through `poses` poses tilted by up to 15 degrees; the
//!   target's pose in the camera is a PnP ([`super::pnp`]) of its points' projections
//!   through the scene's camera (lens and tilt), undistorted with the lens as known (the
//!   scene's own, or a calibration's estimate). Tsai-Lenz or Park-Martin
//!   give the camera's pose in the robot's base; the LEDs' pixels back-projected through
//!   it onto the zone's surface plane give the LEDs in the robot's frame.
//!
//! The truth a calibration is judged against is [`truth_in_robot_frame`]: the zone frame
//! as the controller must hold it for the real arm, sent tool-down with no turn, to land
//! on the LEDs (the LEDs' true places less the arm's mean error there). With an ideal
//! arm that is `ZoneMap::exact`'s frame.

use super::hand_eye::{HandEyeError, HandEyeMethod, RigidPose, calibrate_hand_eye};
use super::pnp::planar_pose;
use super::point_fit::{RigidFit, fit_rigid};
use crate::render::camera::{CameraModel, undistort};
use crate::robot::accuracy::RealArm;
use crate::robot::arm::{self, Joints, Transform};
use crate::robot::{self, RobotError};
use crate::scene::hand_eye_file::{CalibratedZoneFrame, HandEyeCalibration};
use crate::scene::target::{Target, TargetPattern};
use crate::scene::{Scene, SceneError};
use crate::vision::perspective::level_normalised;
use crate::vision::zone::ZoneFrame;
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The target plate's place on the tool: 120 mm below the TCP, off its axis by 10 mm (a
/// plate held in the gripper's jaws). Any fixed pose works; AX = XB estimates it too.
const TARGET_IN_TOOL_MM: [f64; 3] = [10.0, 0.0, 120.0];

/// Jog corrections before a touch counts as on its mark.
const JOG_STEPS: usize = 4;

/// The seeded stream of the calibration, apart from the cycles'.
const CALIBRATION_DOMAIN: u64 = 0x6861_6e64_6579_6500;

/// How the zone frames are measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ZoneMethod {
    /// The touch-up point fit.
    Points,
    /// Eye-to-hand AX = XB with a carried target.
    AxXb(HandEyeMethod),
}

impl ZoneMethod {
    /// The method's name in the calibration file and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ZoneMethod::Points => "points",
            ZoneMethod::AxXb(m) => m.name(),
        }
    }
}

/// The camera as a calibration knows it: pinhole intrinsics and Brown-Conrady distortion
/// (OpenCV's k1, k2, p1, p2), with which the seen points are undistorted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnownLens {
    /// Focal lengths along x and y, px.
    pub focal_px: [f64; 2],
    /// Principal point, px.
    pub principal_px: [f64; 2],
    /// `[k1, k2, p1, p2]`.
    pub distortion: [f64; 4],
    /// The camera's tilt from the zones' plane as measured (`vision::perspective::Lens`'s
    /// `tilt_deg`): the seen points are levelled as the recognizer levels them. `None`:
    /// taken as straight down.
    pub tilt_deg: Option<[f64; 2]>,
}

impl KnownLens {
    /// The scene's own camera, known exactly.
    pub fn of_scene(scene: &Scene) -> KnownLens {
        let c = &scene.camera;
        KnownLens {
            focal_px: [c.focal_px.0; 2],
            principal_px: [c.width_px as f64 / 2.0, c.height_px as f64 / 2.0],
            distortion: c.distortion.map(|k| k.0),
            tilt_deg: None,
        }
    }

    /// The lens with the camera's tilt as measured (a view of the flat target).
    pub fn with_tilt(self, tilt_deg: Option<[f64; 2]>) -> KnownLens {
        KnownLens { tilt_deg, ..self }
    }

    /// The undistorted normalised coordinates of a pixel.
    fn normalised(&self, p_px: [f64; 2]) -> [f64; 2] {
        let x = (p_px[0] - self.principal_px[0]) / self.focal_px[0];
        let y = (p_px[1] - self.principal_px[1]) / self.focal_px[1];
        undistort(&self.distortion, x, y)
    }

    /// The pixel an undistorting pinhole of these intrinsics would have seen, levelled by
    /// the tilt when it is known (as the recognizer levels what it measures).
    fn undistorted_px(&self, p_px: [f64; 2]) -> [f64; 2] {
        let [x, y] = self.normalised(p_px);
        let [x, y] = match self.tilt_deg {
            Some(t) => level_normalised(t, x, y).unwrap_or([f64::NAN; 2]),
            None => [x, y],
        };
        [
            self.principal_px[0] + self.focal_px[0] * x,
            self.principal_px[1] + self.focal_px[1] * y,
        ]
    }

    /// A camera calibration's estimate (`twin calibrate camera`), whose pixel centres lie
    /// at integers (OpenCV's), in the twin's pixels (centres at half-integers). Its k3 is
    /// left out: the estimate fixes it at 0 unless told.
    pub fn of_estimate(e: &super::CameraEstimate) -> KnownLens {
        KnownLens {
            focal_px: [e.fx_px, e.fy_px],
            principal_px: [e.cx_px + 0.5, e.cy_px + 0.5],
            distortion: [e.k[0], e.k[1], e.k[2], e.k[3]],
            tilt_deg: None,
        }
    }
}

/// What a hand-eye calibration run is told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandEyeOptions {
    /// Poses (approach orientations, or target views) per zone.
    pub poses: usize,
    /// The method.
    pub method: ZoneMethod,
    /// The seed of the arm's deadband draws.
    pub seed: u64,
    /// The camera as calibrated, when it is: the seen points are undistorted with it.
    /// Without it the touch-up reads the points as the two-LED recognizer does.
    pub lens: Option<KnownLens>,
}

/// Why the cell could not be calibrated.
#[derive(Debug, thiserror::Error)]
pub enum ZoneCalibrationError {
    /// The scene has no such zone, or an implausible arm.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The arm could not reach a pose.
    #[error("the arm: {0}")]
    Robot(#[from] RobotError),
    /// The solver refused the poses or points.
    #[error(transparent)]
    Solver(#[from] HandEyeError),
    /// A point of the zone is outside the camera's view.
    #[error("zone {zone}: {what} is outside the camera's view (at {px:?} px)")]
    OutOfView {
        /// The zone, 1-based.
        zone: usize,
        /// The point.
        what: String,
        /// Where it projects, px.
        px: [f64; 2],
    },
}

/// One zone's calibration, with what it fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct ZoneCalibration {
    /// The frame as the controller is to hold it.
    pub frame: CalibratedZoneFrame,
    /// The point fit's result (the touch-up only).
    pub fit: Option<RigidFit>,
    /// The tool's offset from the controller's TCP (flange frame, z 0) that the touch-up
    /// fitted with the frame, mm.
    pub tool_offset_mm: Option<[f64; 3]>,
}

/// The calibration file's content of every zone's calibration: the frames, and the mean
/// of the zones' tool offsets (one tool touched them all).
pub fn calibration_of(zones: &[ZoneCalibration]) -> HandEyeCalibration {
    let tools: Vec<[f64; 3]> = zones.iter().filter_map(|z| z.tool_offset_mm).collect();
    let tool_offset_mm = (!tools.is_empty()).then(|| {
        let n = tools.len() as f64;
        [0, 1, 2].map(|k| tools.iter().map(|t| t[k]).sum::<f64>() / n)
    });
    HandEyeCalibration {
        zones: zones.iter().map(|z| z.frame.clone()).collect(),
        tool_offset_mm,
    }
}

/// Fit iterations between the frame and the tool's offset: each one takes the tool's
/// part out of the frame's residuals; with approaches spread over 180 degrees the two
/// separate by a factor of about 2.5 an iteration.
const TOOL_ITERATIONS: usize = 40;

fn pose_of(t: &Transform) -> RigidPose {
    RigidPose {
        rotation: Matrix3::from_fn(|i, j| t.r[i][j]),
        translation_mm: Vector3::from(t.p),
    }
}

fn transform_of(p: &RigidPose) -> Transform {
    Transform {
        r: [0, 1, 2].map(|i| [0, 1, 2].map(|j| p.rotation[(i, j)])),
        p: [
            p.translation_mm[0],
            p.translation_mm[1],
            p.translation_mm[2],
        ],
    }
}

/// The camera's pose in the world (camera x right, y down in the image, z along the view).
fn camera_pose(cam: &CameraModel) -> RigidPose {
    let m = cam.world_to_camera();
    let world_to_cam = RigidPose {
        rotation: Matrix3::from_fn(|i, j| m[i][j]),
        translation_mm: Vector3::new(m[0][3], m[1][3], m[2][3]),
    };
    world_to_cam.inverse()
}

/// The pixels the two-LED recognizer reads: undistorted when the lens is known.
fn seen_px(cam: &CameraModel, lens: Option<&KnownLens>, p: [f64; 3]) -> Option<[f64; 2]> {
    let px = cam.project(p)?;
    Some(match lens {
        Some(l) => l.undistorted_px(px),
        None => px,
    })
}

/// The zone frame the controller must hold for the real arm to land on the zone's
/// points, over the approaches a touch-up of `poses` poses makes: for each LED and mark
/// and each approach, the command that puts the real arm's tip exactly on it (its
/// deadbands at the middle of their bands; `tool_offset_mm` taken into the controller's
/// tool when a calibration found one), and the rigid fit of the points' true places in
/// the zone frame onto those commands. The arm's error depends on the tool's turn (its
/// wrist's zero offsets turn with it), so the frame does too: with `poses` 1 it is the
/// frame for the tool turned by 0, the cycle's circles' approach.
pub fn truth_in_robot_frame(
    scene: &Scene,
    n: usize,
    tool_offset_mm: Option<[f64; 3]>,
    poses: usize,
) -> Result<CalibratedZoneFrame, ZoneCalibrationError> {
    let zone = scene.zone(n)?;
    let arm = robot::real_arm(scene)?;
    let mut errors = *arm.errors();
    errors.deadband_deg = [0.0; 6];
    for (k, t) in tool_offset_mm.unwrap_or_default().iter().enumerate() {
        errors.tool_error_mm[k] -= t;
    }
    let arm = RealArm::new(errors)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let exact = exact_frame(scene, n)?;
    let (s, c) = exact.x_axis_deg.to_radians().sin_cos();
    let leds = scene.led_centres_mm(zone);
    let mut points = leds.to_vec();
    points.extend(scene.zone_marks_mm(zone));
    let (mut from, mut to) = (Vec::new(), Vec::new());
    for i in 0..poses.max(1) {
        let (yaw, start) = approach(i, poses.max(1));
        for p in &points {
            // The point in the (right-handed) zone frame, as the touch-up fits it.
            let d = [p[0] - exact.origin_mm[0], p[1] - exact.origin_mm[1]];
            from.push([d[0] * c + d[1] * s, d[0] * s - d[1] * c, 0.0]);
            let mut cmd = *p;
            for _ in 0..8 {
                let r = arm.reach(&Transform::tool_down(cmd, yaw), &start, &mut rng)?;
                let a = r.attained.p;
                cmd = [0, 1, 2].map(|k| cmd[k] + p[k] - a[k]);
            }
            to.push(cmd);
        }
    }
    let fit = fit_rigid(&from, &to)?;
    let r = fit.pose.rotation;
    let t = fit.pose.translation_mm;
    Ok(CalibratedZoneFrame {
        zone: n,
        origin_mm: [t[0], t[1]],
        x_axis_deg: r[(1, 0)].atan2(r[(0, 0)]).to_degrees(),
        origin_sd_mm: [0.0; 2],
        x_axis_sd_deg: 0.0,
        rms_residual_mm: fit.rms_residual_mm,
        observations: fit.points,
    })
}

/// The zone frame of the LEDs' true places (`ZoneMap::exact`'s).
pub fn exact_frame(scene: &Scene, n: usize) -> Result<CalibratedZoneFrame, SceneError> {
    let zone = scene.zone(n)?;
    let [a, b] = scene.led_centres_mm(zone);
    Ok(CalibratedZoneFrame {
        zone: n,
        origin_mm: [a[0], a[1]],
        x_axis_deg: (b[1] - a[1]).atan2(b[0] - a[0]).to_degrees(),
        origin_sd_mm: [0.0; 2],
        x_axis_sd_deg: 0.0,
        rms_residual_mm: 0.0,
        observations: 0,
    })
}

/// How far frame `a` lies from `b`: origin distance (mm), and the turn (degrees).
pub fn frame_distance(a: &CalibratedZoneFrame, b: &CalibratedZoneFrame) -> (f64, f64) {
    let d = (a.origin_mm[0] - b.origin_mm[0]).hypot(a.origin_mm[1] - b.origin_mm[1]);
    let turn = (a.x_axis_deg - b.x_axis_deg + 180.0).rem_euclid(360.0) - 180.0;
    (d, turn)
}

/// The approach of the i-th of `n` poses: the tool's turn about the vertical (-90 to 90
/// degrees) and the configuration the move starts from (every other pose from a start
/// with the wrist turned the other way, so that the backlash lies on the other side).
fn approach(i: usize, n: usize) -> (f64, Joints) {
    let yaw_deg = if n < 2 {
        0.0
    } else {
        -90.0 + 180.0 * i as f64 / (n - 1) as f64
    };
    let mut start = arm::home();
    if i % 2 == 1 {
        start[0] += 0.2;
        start[3] -= 0.3;
        start[5] += 0.5;
    }
    (yaw_deg.to_radians(), start)
}

/// Calibrates every zone of `scene`.
pub fn calibrate_zones(
    scene: &Scene,
    options: &HandEyeOptions,
) -> Result<Vec<ZoneCalibration>, ZoneCalibrationError> {
    (1..=scene.zones.len())
        .map(|n| calibrate_zone(scene, n, options))
        .collect()
}

/// Calibrates zone `n` (1-based).
pub fn calibrate_zone(
    scene: &Scene,
    n: usize,
    options: &HandEyeOptions,
) -> Result<ZoneCalibration, ZoneCalibrationError> {
    if options.poses == 0 {
        return Err(HandEyeError::TooFew {
            what: "poses",
            got: 0,
            need: 1,
        }
        .into());
    }
    match options.method {
        ZoneMethod::Points => touch_up(scene, n, options),
        ZoneMethod::AxXb(m) => eye_to_hand(scene, n, options, m),
    }
}

fn in_view(cam: &CameraModel, px: [f64; 2]) -> bool {
    (0.0..cam.width_px as f64).contains(&px[0]) && (0.0..cam.height_px as f64).contains(&px[1])
}

fn touch_up(
    scene: &Scene,
    n: usize,
    options: &HandEyeOptions,
) -> Result<ZoneCalibration, ZoneCalibrationError> {
    let zone = scene.zone(n)?;
    let arm = robot::real_arm(scene)?;
    let cam = CameraModel::at_zone(scene, zone);
    let leds = scene.led_centres_mm(zone);
    let mut points: Vec<(String, [f64; 3])> = vec![
        ("LED A".to_string(), leds[0]),
        ("LED B".to_string(), leds[1]),
    ];
    for (k, m) in scene.zone_marks_mm(zone).into_iter().enumerate() {
        points.push((format!("mark {}", k + 1), m));
    }
    // What the camera sees: each point in the frame of the LEDs' images.
    let mut px = Vec::with_capacity(points.len());
    for (what, p) in &points {
        let raw = cam.project(*p).filter(|q| in_view(&cam, *q));
        let seen = raw.and_then(|_| seen_px(&cam, options.lens.as_ref(), *p));
        match seen {
            Some(q) => px.push(q),
            None => {
                return Err(ZoneCalibrationError::OutOfView {
                    zone: n,
                    what: what.clone(),
                    px: raw.unwrap_or([f64::NAN; 2]),
                });
            }
        }
    }
    let frame = ZoneFrame::from_leds(px[0], px[1], scene.leds.spacing_mm.0);
    // The zone frame is left-handed in the world (its +Y is the image's down, the world's
    // -y): its y is negated for a proper rotation.
    let seen: Vec<[f64; 3]> = px
        .iter()
        .map(|q| {
            let z = frame.to_zone_mm(*q);
            [z[0], -z[1], 0.0]
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed ^ CALIBRATION_DOMAIN ^ n as u64);
    let (mut from, mut to, mut tools) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..options.poses {
        let (yaw, start) = approach(i, options.poses);
        for (k, (_, p)) in points.iter().enumerate() {
            let mut c = *p;
            let mut reached = arm.reach(&Transform::tool_down(c, yaw), &start, &mut rng)?;
            for _ in 0..JOG_STEPS {
                let a = reached.attained.p;
                c = [c[0] + p[0] - a[0], c[1] + p[1] - a[1], c[2] + p[2] - a[2]];
                reached = arm.reach_after(&Transform::tool_down(c, yaw), &reached, &mut rng)?;
            }
            from.push(seen[k]);
            to.push(c);
            tools.push(Transform::tool_down(c, yaw).r);
        }
    }
    // The tool's offset turns with the approach, the zone frame does not: fit both, in
    // turn. Nominal TCP = true tip - R_tool d, so the frame is fitted to TCP + R_tool d
    // and d to the frame's residuals. Tool-down touches see d's x and y only.
    let mut d = [0.0f64; 3];
    let mut fit = fit_rigid(&from, &to)?;
    let varied = options.poses > 1;
    for _ in 0..if varied { TOOL_ITERATIONS } else { 0 } {
        let mut sum = [0.0f64; 2];
        for ((z, c), r) in from.iter().zip(&to).zip(&tools) {
            let p = fit.pose.rotation * Vector3::from(*z) + fit.pose.translation_mm;
            let shifted: [f64; 3] =
                [0, 1, 2].map(|i| c[i] + (0..3).map(|j| r[i][j] * d[j]).sum::<f64>());
            let res = [0, 1, 2].map(|i| p[i] - shifted[i]);
            // R^T res, the residual in the tool's frame.
            for (a, s) in sum.iter_mut().enumerate() {
                *s += (0..3).map(|i| r[i][a] * res[i]).sum::<f64>();
            }
        }
        let m = from.len() as f64;
        d[0] += sum[0] / m;
        d[1] += sum[1] / m;
        let moved: Vec<[f64; 3]> = to
            .iter()
            .zip(&tools)
            .map(|(c, r)| [0, 1, 2].map(|i| c[i] + (0..3).map(|j| r[i][j] * d[j]).sum::<f64>()))
            .collect();
        fit = fit_rigid(&from, &moved)?;
    }
    let r = fit.pose.rotation;
    let t = fit.pose.translation_mm;
    let sd_t = fit.translation_sd_mm();
    Ok(ZoneCalibration {
        frame: CalibratedZoneFrame {
            zone: n,
            origin_mm: [t[0], t[1]],
            x_axis_deg: r[(1, 0)].atan2(r[(0, 0)]).to_degrees(),
            origin_sd_mm: [sd_t[0], sd_t[1]],
            x_axis_sd_deg: fit.rotation_sd_deg()[2],
            rms_residual_mm: fit.rms_residual_mm,
            observations: fit.points,
        },
        fit: Some(fit),
        tool_offset_mm: varied.then_some(d),
    })
}

/// The i-th of `n` poses of the carried target over the zone: the tool tilted by up to
/// 15 degrees about two axes and turned about the vertical, 150 mm above the surface.
fn target_pose(centre: [f64; 3], i: usize, n: usize) -> Transform {
    let u = if n < 2 {
        0.0
    } else {
        i as f64 / (n - 1) as f64
    };
    let a = 2.0 * std::f64::consts::PI * u;
    let tilt = RigidPose::from_rotvec(
        [
            15f64.to_radians() * a.cos(),
            15f64.to_radians() * (2.0 * a).sin(),
            0.0,
        ],
        [0.0; 3],
    );
    let down = Transform::tool_down(
        [
            centre[0] + 20.0 * a.sin(),
            centre[1] + 20.0 * a.cos(),
            centre[2] + 150.0 + TARGET_IN_TOOL_MM[2],
        ],
        (-60.0 + 120.0 * u).to_radians(),
    );
    let d = pose_of(&down);
    transform_of(&RigidPose {
        rotation: tilt.rotation * d.rotation,
        translation_mm: d.translation_mm,
    })
}

/// The carried target's observations: (gripper2base as the controller has it,
/// target2cam as the camera's PnP gives it), and the camera's true pose.
fn target_views(
    scene: &Scene,
    n: usize,
    options: &HandEyeOptions,
) -> Result<(Vec<RigidPose>, Vec<RigidPose>, RigidPose), ZoneCalibrationError> {
    let zone = scene.zone(n)?;
    let arm = robot::real_arm(scene)?;
    let model = CameraModel::at_zone(scene, zone);
    let cam = camera_pose(&model);
    let lens = options.lens.unwrap_or_else(|| KnownLens::of_scene(scene));
    let target = scene
        .target
        .unwrap_or_else(|| Target::default_for(TargetPattern::Checker));
    // The plate held by its centre: its points about their centroid.
    let points = target.points_mm();
    let m = points.len().max(1) as f64;
    let mid = [0, 1].map(|k| points.iter().map(|p| p[k]).sum::<f64>() / m);
    let object: Vec<[f64; 3]> = points
        .iter()
        .map(|p| [p[0] - mid[0], p[1] - mid[1], 0.0])
        .collect();
    let centre = [
        zone.camera_xy_mm[0].0,
        zone.camera_xy_mm[1].0,
        scene.surface_z_mm(zone),
    ];
    let in_tool = RigidPose::from_rotvec([0.0; 3], TARGET_IN_TOOL_MM);
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed ^ CALIBRATION_DOMAIN ^ (n as u64) << 8);
    let (mut g, mut c) = (Vec::new(), Vec::new());
    let mut from = arm::home();
    for i in 0..options.poses {
        let commanded = target_pose(centre, i, options.poses);
        let reached = arm.reach(&commanded, &from, &mut rng)?;
        from = reached.joints_commanded;
        let plate = pose_of(&reached.attained).mul(&in_tool);
        let (mut seen_obj, mut seen) = (Vec::new(), Vec::new());
        for p in &object {
            let w = plate.rotation * Vector3::from(*p) + plate.translation_mm;
            if let Some(px) = model
                .project([w[0], w[1], w[2]])
                .filter(|q| in_view(&model, *q))
            {
                seen_obj.push(*p);
                seen.push(lens.normalised(px));
            }
        }
        let target2cam =
            planar_pose(&seen_obj, &seen).ok_or_else(|| ZoneCalibrationError::OutOfView {
                zone: n,
                what: format!(
                    "the carried target at pose {i} ({} points seen)",
                    seen.len()
                ),
                px: [f64::NAN; 2],
            })?;
        g.push(pose_of(&commanded));
        c.push(target2cam);
    }
    Ok((g, c, cam))
}

/// The pose pairs of zone `n`'s eye-to-hand run as `calibrateHandEye` takes them (the
/// base's pose in the gripper, the target's in the camera), with the camera's true pose in
/// the world: for checks against another solver.
pub fn eye_to_hand_pairs(
    scene: &Scene,
    n: usize,
    options: &HandEyeOptions,
) -> Result<(Vec<RigidPose>, Vec<RigidPose>, RigidPose), ZoneCalibrationError> {
    let (g, c, cam) = target_views(scene, n, options)?;
    Ok((g.iter().map(RigidPose::inverse).collect(), c, cam))
}

fn eye_to_hand(
    scene: &Scene,
    n: usize,
    options: &HandEyeOptions,
    method: HandEyeMethod,
) -> Result<ZoneCalibration, ZoneCalibrationError> {
    let zone = scene.zone(n)?;
    let (base2gripper, target2cam, _) = eye_to_hand_pairs(scene, n, options)?;
    let cam2base = calibrate_hand_eye(&base2gripper, &target2cam, method)?;
    // The LEDs' pixels back to rays through the camera as calibrated (its lens known:
    // the target's PnP needs it), onto the surface plane.
    let cam = CameraModel::at_zone(scene, zone);
    let lens = options.lens.unwrap_or_else(|| KnownLens::of_scene(scene));
    let z = scene.surface_z_mm(zone);
    let mut leds = [[0.0; 2]; 2];
    for (k, led) in scene.led_centres_mm(zone).iter().enumerate() {
        let px = cam
            .project(*led)
            .filter(|q| in_view(&cam, *q))
            .ok_or_else(|| ZoneCalibrationError::OutOfView {
                zone: n,
                what: format!("LED {}", if k == 0 { "A" } else { "B" }),
                px: [f64::NAN; 2],
            })?;
        let [x, y] = lens.normalised(px);
        let ray = cam2base.rotation * Vector3::new(x, y, 1.0);
        let o = cam2base.translation_mm;
        if ray[2].abs() < 1e-9 {
            return Err(HandEyeError::NotFinite("a ray parallel to the surface".into()).into());
        }
        let s = (z - o[2]) / ray[2];
        leds[k] = [o[0] + s * ray[0], o[1] + s * ray[1]];
    }
    let d = [leds[1][0] - leds[0][0], leds[1][1] - leds[0][1]];
    Ok(ZoneCalibration {
        frame: CalibratedZoneFrame {
            zone: n,
            origin_mm: leds[0],
            x_axis_deg: d[1].atan2(d[0]).to_degrees(),
            origin_sd_mm: [0.0; 2],
            x_axis_sd_deg: 0.0,
            rms_residual_mm: 0.0,
            observations: options.poses,
        },
        fit: None,
        tool_offset_mm: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chapter() -> Scene {
        Scene::from_toml_str(crate::scene::CHAPTER_CELL_TOML, "chapter-cell.toml").unwrap()
    }

    fn options(method: ZoneMethod, lens: Option<KnownLens>) -> HandEyeOptions {
        HandEyeOptions {
            poses: 15,
            method,
            seed: 1,
            lens,
        }
    }

    #[test]
    fn an_ideal_cell_calibrates_to_its_exact_frames() {
        let s = Scene::default();
        for n in 1..=2 {
            let ex = exact_frame(&s, n).unwrap();
            let c = calibrate_zone(&s, n, &options(ZoneMethod::Points, None)).unwrap();
            let (d, a) = frame_distance(&c.frame, &ex);
            assert!(d < 1e-6 && a.abs() < 1e-6, "zone {n}: {d} mm, {a} deg");
            let c = calibrate_zone(&s, n, &options(ZoneMethod::AxXb(HandEyeMethod::Park), None))
                .unwrap();
            let (d, a) = frame_distance(&c.frame, &ex);
            // The PnP of exact projections through the exact lens: exact.
            assert!(d < 1e-6 && a.abs() < 1e-6, "zone {n}: {d} mm, {a} deg");
        }
    }

    #[test]
    fn the_chapter_cells_touch_up_finds_its_frames_and_its_tool() {
        let s = chapter();
        for n in 1..=2 {
            let c = calibrate_zone(&s, n, &options(ZoneMethod::Points, None)).unwrap();
            let truth = truth_in_robot_frame(&s, n, c.tool_offset_mm, 15).unwrap();
            let (d, a) = frame_distance(&c.frame, &truth);
            // Measured 0.20 and 0.15 mm, 0.03 and 0.01 degrees (docs/calibration.md).
            assert!(d < 0.3 && a.abs() < 0.05, "zone {n}: {d} mm, {a} deg");
            // The LEDs' true places are 1.3-1.6 mm away: the arm's own error there.
            let (e, _) = frame_distance(&c.frame, &exact_frame(&s, n).unwrap());
            assert!(e > 1.0, "zone {n}: {e}");
            // The tool's error is (-0.4, -0.3) mm in the flange frame.
            let t = c.tool_offset_mm.unwrap();
            assert!(
                (t[0] + 0.4).abs() < 0.1 && (t[1] + 0.3).abs() < 0.1,
                "{t:?}"
            );
            assert!(c.frame.origin_sd_mm[0] > 0.0 && c.frame.origin_sd_mm[0] < 0.1);
        }
    }

    #[test]
    fn points_out_of_view_and_no_poses_are_refused() {
        let mut s = Scene::default();
        s.zones[1].marks_xy_mm = Some(vec![[
            crate::scene::Finite(0.0),
            crate::scene::Finite(340.0),
        ]]);
        let e = calibrate_zone(&s, 2, &options(ZoneMethod::Points, None)).unwrap_err();
        assert!(
            e.to_string()
                .contains("mark 1 is outside the camera's view"),
            "{e}"
        );
        let mut o = options(ZoneMethod::Points, None);
        o.poses = 0;
        assert!(calibrate_zone(&Scene::default(), 1, &o).is_err());
    }

    /// The chapter cell's camera over zone 2 (tilted, distorting), its lens as the
    /// vision system knows it when calibrated exactly, with or without the tilt.
    fn zone2_exact(tilt: bool) -> (Scene, CameraModel, crate::vision::perspective::Lens) {
        let s = chapter();
        let cam = CameraModel::at_zone(&s, s.zone(2).unwrap());
        let d = cam.distortion;
        let lens = crate::vision::perspective::Lens {
            fx_px: cam.focal_px,
            fy_px: cam.focal_px,
            cx_px: cam.principal_point_px[0] - 0.5,
            cy_px: cam.principal_point_px[1] - 0.5,
            distortion: [d[0], d[1], d[2], d[3], 0.0],
            tilt_deg: tilt.then(|| s.camera.tilt_deg.map(|t| t.0)),
        };
        (s, cam, lens)
    }

    /// Where the recognizer puts a point seen at height `z_mm` above zone 2's table (its
    /// exact projection through the tilted, distorting camera), in the zone frame: the
    /// LEDs' exact projections make the frame, `lens` undistorts (and levels), the
    /// pinhole corrects for the height.
    fn recognized_mm(
        s: &Scene,
        cam: &CameraModel,
        lens: &crate::vision::perspective::Lens,
        p: [f64; 3],
    ) -> [f64; 2] {
        let [a, b] = s.led_centres_mm(s.zone(2).unwrap());
        let seen = |q: [f64; 3]| lens.undistort_px(cam.project(q).unwrap());
        let frame = ZoneFrame::from_leds(seen(a), seen(b), s.leds.spacing_mm.0);
        let pinhole = crate::vision::perspective::Pinhole {
            focal_px: cam.focal_px,
            principal_px: cam.principal_point_px,
        };
        pinhole.to_plane_mm(&frame, frame.to_zone_mm(seen(p)), p[2])
    }

    #[test]
    fn a_levelled_point_at_the_block_top_is_where_its_ray_meets_that_plane() {
        // The chapter cell's circle hole centre, on the block top 40 mm above the table.
        let p = [-60.0, 192.0, 40.0];
        let (s, cam, tilted) = zone2_exact(true);
        let [a, _] = s.led_centres_mm(s.zone(2).unwrap());
        // The LEDs lie along world +x, so the zone frame is (x - ax, -(y - ay)): the
        // point the pixel's ray meets the plane at 40 mm in, by construction.
        let truth = [p[0] - a[0], -(p[1] - a[1])];
        let fixed = recognized_mm(&s, &cam, &tilted, p);
        let fixed_err = (fixed[0] - truth[0]).hypot(fixed[1] - truth[1]);
        assert!(fixed_err < 0.05, "levelled: {fixed:?} for {truth:?}");
        // The lens known but not the tilt: the height correction about the principal
        // point rather than the nadir, and the plane read by a similarity.
        let (_, _, untilted) = zone2_exact(false);
        let old = recognized_mm(&s, &cam, &untilted, p);
        let old_err = [old[0] - truth[0], old[1] - truth[1]];
        // The old error is two mechanisms. The height corrected about the point c under
        // the principal point (where the optical axis meets the table) rather than the
        // nadir N (under the optical centre): (c - N) Z / H in the world, H 560 mm, Z
        // 40 mm, from the camera's pose alone. And the tilted plane read by the LEDs'
        // similarity: the error of the same pixel's ray at the table, scaled by (H - Z) / H.
        let r = cam.rotation;
        // The optical axis in the world: the camera's z, R^T's third column, in the
        // straight-down camera's axes (x, -y, -z of the world).
        let axis = [r[2][0], -r[2][1], -r[2][2]];
        let h = cam.position_mm[2];
        let c = [
            cam.position_mm[0] + axis[0] * h / -axis[2],
            cam.position_mm[1] + axis[1] * h / -axis[2],
        ];
        let nadir = [
            (c[0] - cam.position_mm[0]) * p[2] / h,
            -(c[1] - cam.position_mm[1]) * p[2] / h,
        ];
        // Where the ray through the point meets the table: from the optical centre O,
        // O + (P - O) H / (H - Z).
        let o = cam.position_mm;
        let k = h / (h - p[2]);
        let q = [o[0] + (p[0] - o[0]) * k, o[1] + (p[1] - o[1]) * k, 0.0];
        let at_table = recognized_mm(&s, &cam, &untilted, q);
        let keystone = [
            (at_table[0] - (q[0] - a[0])) / k,
            (at_table[1] + (q[1] - a[1])) / k,
        ];
        let old_len = old_err[0].hypot(old_err[1]);
        assert!(old_len > 0.1, "without the tilt: {old_err:?}");
        let parts = [nadir[0] + keystone[0], nadir[1] + keystone[1]];
        assert!(
            (old_err[0] - parts[0]).hypot(old_err[1] - parts[1]) < 0.01,
            "without the tilt {old_err:?}: nadir {nadir:?} + keystone {keystone:?}"
        );
        assert!(nadir[0].hypot(nadir[1]) > 0.2, "{nadir:?}");
        eprintln!(
            "levelled {fixed_err:.4} mm; straight-down {old_err:?}: nadir {nadir:?}, \
             keystone {keystone:?}"
        );
    }

    #[test]
    fn the_flat_views_pose_gives_the_cameras_tilt() {
        use crate::calibrate::target::{Target, TargetPattern};
        let s = chapter();
        let cam = CameraModel::at_zone(&s, s.zone(2).unwrap());
        let target = Target::default_for(TargetPattern::Circles);
        // The target lying flat under the camera, turned by 20 degrees, its points'
        // exact images (OpenCV's pixels).
        let (sn, cs) = 20f64.to_radians().sin_cos();
        let points: Vec<[f64; 2]> = target
            .points_mm()
            .iter()
            .map(|q| {
                let w = [
                    cam.position_mm[0] - 30.0 + cs * q[0] - sn * q[1],
                    cam.position_mm[1] + 40.0 - (sn * q[0] + cs * q[1]),
                    1.0,
                ];
                let px = cam.project(w).unwrap();
                [px[0] - 0.5, px[1] - 0.5]
            })
            .collect();
        let d = cam.distortion;
        let estimate = crate::calibrate::CameraEstimate {
            image_size_px: [cam.width_px, cam.height_px],
            fx_px: cam.focal_px,
            fy_px: cam.focal_px,
            cx_px: cam.principal_point_px[0] - 0.5,
            cy_px: cam.principal_point_px[1] - 0.5,
            k: [d[0], d[1], d[2], d[3], 0.0],
            std_errors: [0.0; 9],
            rms_px: 0.0,
            view_rms_px: vec![],
            poses: vec![],
            iterations: 0,
        };
        let t = crate::calibrate::zhang::flat_view_tilt_deg(&points, &target, &estimate).unwrap();
        assert!(
            (t[0] - 0.3).abs() < 1e-6 && (t[1] + 0.2).abs() < 1e-6,
            "{t:?}"
        );
        assert!(
            crate::calibrate::zhang::flat_view_tilt_deg(&points[..3], &target, &estimate).is_none()
        );
    }

    #[test]
    #[ignore = "prints the arm's error by height at zone 2 (docs/calibration.md)"]
    fn report_arm_error_by_height() {
        let s = chapter();
        let mut e = *robot::real_arm(&s).unwrap().errors();
        e.deadband_deg = [0.0; 6];
        e.tool_error_mm[0] += 0.413;
        e.tool_error_mm[1] += 0.364;
        let arm = RealArm::new(e).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let p = s.led_centres_mm(s.zone(2).unwrap())[0];
        for z in [0.0, robot::handover_tcp_z_mm(&s)] {
            for yaw in [0.0f64, 45.0] {
                let (er, _) = arm
                    .tool_down_error(
                        [p[0], p[1] + 40.0, z],
                        yaw.to_radians(),
                        &arm::home(),
                        &mut rng,
                    )
                    .unwrap();
                eprintln!("z {z} yaw {yaw}: dx {:.3} dy {:.3}", er.dx_mm, er.dy_mm);
            }
        }
    }

    #[test]
    #[ignore = "prints the figures of docs/calibration.md"]
    fn report_arm_and_fit_figures() {
        let s = chapter();
        for n in 1..=2 {
            let ex = exact_frame(&s, n).unwrap();
            let tr0 = truth_in_robot_frame(&s, n, None, 1).unwrap();
            eprintln!(
                "zone {n}: truth-in-robot vs exact {:?}",
                frame_distance(&tr0, &ex)
            );
            for method in [
                ZoneMethod::Points,
                ZoneMethod::AxXb(HandEyeMethod::Park),
                ZoneMethod::AxXb(HandEyeMethod::Tsai),
            ] {
                for lens in [None, Some(KnownLens::of_scene(&s))] {
                    let c = calibrate_zone(
                        &s,
                        n,
                        &HandEyeOptions {
                            poses: 15,
                            method,
                            seed: 1,
                            lens,
                        },
                    )
                    .unwrap();
                    let tr = truth_in_robot_frame(&s, n, c.tool_offset_mm, 15).unwrap();
                    let t1 = truth_in_robot_frame(&s, n, c.tool_offset_mm, 1).unwrap();
                    eprintln!(
                        "    tool {:?} vs yaw-0 truth {:?} truth rms {}",
                        c.tool_offset_mm,
                        frame_distance(&c.frame, &t1),
                        tr.rms_residual_mm
                    );
                    eprintln!(
                        "  {method:?} lens {}: vs exact {:?} vs truth {:?} sd {:?} {} rms {}",
                        lens.is_some(),
                        frame_distance(&c.frame, &ex),
                        frame_distance(&c.frame, &tr),
                        c.frame.origin_sd_mm,
                        c.frame.x_axis_sd_deg,
                        c.frame.rms_residual_mm
                    );
                }
            }
        }
    }
}
