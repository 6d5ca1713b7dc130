//! One assembly cycle in the simulated cell, as the assembly controller runs it: the
//! conveyor brings a peg into zone 1; `$SENDINF#1` (the vision system sends its camera
//! there, servos on the LEDs, grabs a frame and recognises it with the Fuzzy ARTMAP
//! network); the robot picks the peg from the pose it was sent; `$SENDINF#2` gives the
//! holes; the robot takes the peg to the hole of its class and inserts it, force-guided.
//!
//! The controller knows what a real one would: the LEDs' places (the zone frames), the
//! blocks' nominal places to tell the chamfered block of a class from the chamferless one
//! (they stand 58 mm apart), and nothing of the true poses, which only the record sees.

use super::plan::CycleSpec;
use super::record::{CycleRecord, CycleStage, Failure, StageTimes, ZonePose};
use crate::cell::CameraError;
use crate::cell::calibration::calibrations_for;
use crate::cell::camera::{Acquisition, RenderedCamera};
use crate::cell::client::{Client, InProcess};
use crate::cell::eye::{CellEye, Eye};
use crate::cell::protocol::PartInfo;
use crate::cell::service::VisionService;
use crate::physics::World;
use crate::render::Renderer;
use crate::render::truth::{GroundTruth, PartKind, PartTruth};
use crate::robot::accuracy::{PoseError, RealArm};
use crate::robot::{self, InsertRequest, pick};
use crate::scene::{GripperKind, HoleAngle, RegistrationMethod, Scene, Zone};
use crate::shape::Class;
use crate::vision::{Classifier, Recognition};
use glam::{Quat, Vec3};
use image::GrayImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use std::time::Instant;

/// How far upstream of its location a peg is put on the belt, mm.
pub const TRANSPORT_MM: f64 = 80.0;
/// Steps before its stop that a peg coasting on the belt is simulated again: the stop
/// then falls on the step it would have fallen on unless a coast's error (micrometres)
/// moves it across a step's travel.
const COAST_MARGIN_STEPS: usize = 20;
/// Simulated time the vision system takes to recognise a frame and answer, s (the
/// chapter's recognition took under 5 ms; the PC's frame grabber and the serial line
/// dominate).
pub const VISION_S: f64 = 0.05;

/// A frame of the cycle with what the vision system made of it, for the report.
#[derive(Clone, Debug)]
pub struct RecognizedFrame {
    /// The frame.
    pub frame: GrayImage,
    /// The recognition the reply was made from.
    pub recognition: Recognition,
}

/// Everything a cycle leaves: its record, its wall times and its two frames.
#[derive(Clone, Debug)]
pub struct CycleOutcome {
    /// The row of Table 1 and its companions.
    pub record: CycleRecord,
    /// Wall-clock time per stage.
    pub times: StageTimes,
    /// The zone-1 frame, when one was taken.
    pub zone1: Option<RecognizedFrame>,
    /// The zone-2 frame, when one was taken.
    pub zone2: Option<RecognizedFrame>,
}

/// The map between a zone's frame (mm, from its LEDs) and the world's x, y: the cell's
/// calibration. The controller's is made from the LEDs' places as it was given them
/// ([`ZoneMap::registered`]); the record's judge knows the true ones ([`ZoneMap::exact`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct ZoneMap {
    origin: [f64; 2],
    ex: [f64; 2],
    ey: [f64; 2],
}

impl ZoneMap {
    /// The map from the LEDs' true places.
    fn exact(scene: &Scene, zone: &Zone) -> ZoneMap {
        ZoneMap::of_leds(scene.led_centres_mm(zone))
    }

    /// The map the controller has: from the LEDs' places as measured in the robot's
    /// frame, by hand or by touching them up with the arm (whose error there the
    /// measurement then takes in: the controller reads its own nominal kinematics).
    /// Calibrated hand-eye (`n` the zone's number), it is the calibration's frame.
    fn registered(scene: &Scene, n: usize, zone: &Zone, arm: &RealArm) -> Result<ZoneMap, Failure> {
        if scene.registration.method == RegistrationMethod::HandEye {
            let f = scene
                .registration
                .calibration
                .iter()
                .flat_map(|c| &c.zones)
                .find(|f| f.zone == n)
                .ok_or_else(|| {
                    Failure::new(
                        CycleStage::Scene,
                        format!("the hand-eye calibration has no frame for zone {n}"),
                    )
                })?;
            let (s, c) = f.x_axis_deg.to_radians().sin_cos();
            return Ok(ZoneMap {
                origin: f.origin_mm,
                ex: [c, s],
                ey: [s, -c],
            });
        }
        let mut leds = scene.led_registered_mm(zone);
        if scene.registration.method == RegistrationMethod::TouchUp && !scene.robot.is_ideal() {
            // Touched up once, when the cell was set up: its own draw of the deadband.
            let mut rng = ChaCha8Rng::seed_from_u64(0x746f_7563_6875_7000);
            let home = robot::arm::home();
            for led in &mut leds {
                // The tool really on the LED is where the nominal kinematics say less the
                // arm's error: commanding the LED's place, it lands off by that error.
                let (e, _) = arm
                    .tool_down_error(*led, 0.0, &home, &mut rng)
                    .at(CycleStage::Moves)?;
                led[0] -= e.dx_mm;
                led[1] -= e.dy_mm;
            }
        }
        Ok(ZoneMap::of_leds(leds))
    }

    fn of_leds([a, b]: [[f64; 3]; 2]) -> ZoneMap {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let ex = [dx / len, dy / len];
        // Zone +Y is +X turned +90 degrees in the image, whose y runs along world -y.
        ZoneMap {
            origin: [a[0], a[1]],
            ex,
            ey: [ex[1], -ex[0]],
        }
    }

    fn world_of(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.origin[0] + p[0] * self.ex[0] + p[1] * self.ey[0],
            self.origin[1] + p[0] * self.ex[1] + p[1] * self.ey[1],
        ]
    }

    fn zone_of(&self, w: [f64; 2]) -> [f64; 2] {
        let d = [w[0] - self.origin[0], w[1] - self.origin[1]];
        [
            d[0] * self.ex[0] + d[1] * self.ex[1],
            d[0] * self.ey[0] + d[1] * self.ey[1],
        ]
    }

    /// The world yaw of a part's shape frame from its orientation in the zone frame: the
    /// canonical corner lies 45 degrees past the orientation.
    fn yaw_deg(&self, phi_deg: f64) -> f64 {
        let a = (phi_deg + 45.0).to_radians();
        let v = [
            a.cos() * self.ex[0] + a.sin() * self.ey[0],
            a.cos() * self.ex[1] + a.sin() * self.ey[1],
        ];
        v[1].atan2(v[0]).to_degrees() - 45.0
    }
}

/// Turns an angle into (-period/2, period/2].
fn wrap_deg(a: f64, period: f64) -> f64 {
    let d = a.rem_euclid(period);
    if d > period / 2.0 { d - period } else { d }
}

fn rotate(v: [f64; 2], deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The cell as `spec` has it: the scene's, with the pegs of its piece (and so their
/// holes, peg size plus clearance) at `spec.size_mm` when it sets one. A size whose hole
/// mouth leaves no wall in the block is refused, as the scene's own check would.
fn spec_scene(scene: &Scene, spec: &CycleSpec) -> Result<Scene, Failure> {
    let mut s = scene.clone();
    let Some(size) = spec.size_mm else {
        return Ok(s);
    };
    if !(size.is_finite() && size > 0.0) {
        return Err(Failure::new(
            CycleStage::Scene,
            format!("peg size: expected a size > 0 mm, got {size}"),
        ));
    }
    for item in s.pegs.items.iter_mut().filter(|i| i.class == spec.piece) {
        item.size_mm = crate::scene::Positive(size);
    }
    let g = &s.block_geometry;
    for b in s.blocks.iter().filter(|b| b.class == spec.piece) {
        let mouth = g.mouth_mm(s.hole_shape(b).size_mm, b.chamfer);
        if mouth + 2.0 >= g.side_mm.0 {
            return Err(Failure::new(
                CycleStage::Scene,
                format!(
                    "peg size {size} mm: the {} hole's mouth ({mouth} mm) leaves no wall in a {} mm block",
                    spec.piece, g.side_mm.0
                ),
            ));
        }
    }
    Ok(s)
}

/// The one peg of `spec` on the belt: the scene with only that peg.
fn cycle_scene(scene: &Scene, piece: Class) -> Result<Scene, Failure> {
    let mut s = scene.clone();
    s.pegs.items.retain(|i| i.class == piece);
    s.pegs.items.truncate(1);
    if s.pegs.items.is_empty() {
        return Err(Failure::new(
            CycleStage::Scene,
            format!("the scene has no {piece} peg"),
        ));
    }
    Ok(s)
}

/// Names the stage of the cycle that an error of a step belongs to.
trait At<T> {
    /// The error, if any, as a failure of `stage` with the error's text.
    fn at(self, stage: CycleStage) -> Result<T, Failure>;
}

impl<T, E: std::fmt::Display> At<T> for std::result::Result<T, E> {
    fn at(self, stage: CycleStage) -> Result<T, Failure> {
        // The alternate form: an error with causes (anyhow's) shows all of them.
        self.map_err(|e| Failure::new(stage, format!("{e:#}")))
    }
}

/// The part of `truth` of `kind` nearest `near_mm` (zone frame).
fn nearest_truth(truth: &GroundTruth, kind: PartKind, near_mm: [f64; 2]) -> Option<&PartTruth> {
    truth
        .parts
        .iter()
        .filter(|p| p.kind == kind && p.fully_in_view)
        .min_by(|a, b| {
            let d = |p: &PartTruth| {
                (p.centroid_mm[0] - near_mm[0]).hypot(p.centroid_mm[1] - near_mm[1])
            };
            d(a).total_cmp(&d(b))
        })
}

impl ZonePose {
    /// Adds the arm's own error where it was sent (`e`, world frame) to the pose's error:
    /// Table 1's error is where the robot reaches against the part's true centroid.
    fn add_arm_error(&mut self, exact: &ZoneMap, e: &PoseError) {
        let d = [e.dx_mm, e.dy_mm];
        self.error_mm[0] += d[0] * exact.ex[0] + d[1] * exact.ex[1];
        self.error_mm[1] += d[0] * exact.ey[0] + d[1] * exact.ey[1];
        // Zone angles run against the world's (its +Y is the world's -y).
        if let Some(a) = &mut self.error_deg {
            *a -= e.dyaw_deg;
        }
    }
}

/// The pose of Table 1: what the vision system reported, the truth, and the error of
/// where the controller sends the robot (the report through the registered map, read in
/// the true zone frame) against the truth; the arm's error there is added once the arm
/// has gone ([`ZonePose::add_arm_error`]).
fn zone_pose(reported: &PartInfo, truth: &PartTruth, maps: [&ZoneMap; 2]) -> ZonePose {
    let rep = [reported.x_mm, reported.y_mm];
    let [registered, exact] = maps;
    let (sent_mm, sent_deg) = if registered == exact {
        (rep, reported.phi_deg)
    } else {
        let w = registered.world_of(rep);
        let turn = registered.ex[1].atan2(registered.ex[0]) - exact.ex[1].atan2(exact.ex[0]);
        // Zone angles run against the world's (its +Y is the world's -y).
        let phi = reported.phi_deg.map(|p| p - turn.to_degrees());
        (exact.zone_of(w), phi)
    };
    let class = truth.class;
    let error_deg = match (sent_deg, truth.orientation_deg) {
        (Some(r), Some(t)) => class.orientation_error_deg(r, t),
        _ => None,
    };
    ZonePose {
        reported_mm: rep,
        reported_deg: reported.phi_deg,
        truth_mm: truth.centroid_mm,
        truth_deg: truth.orientation_deg,
        error_mm: [
            sent_mm[0] - truth.centroid_mm[0],
            sent_mm[1] - truth.centroid_mm[1],
        ],
        error_deg,
    }
}

/// The cell one job thread runs its cycles in: the scene, the network, and a renderer kept
/// from cycle to cycle (making a device costs tens of ms).
pub struct CellRunner {
    scene: Scene,
    eye: CellEye,
    renderer: Option<Renderer>,
}

impl CellRunner {
    /// A cell over `scene` whose vision system is the built-in pipeline classifying with
    /// `classifier`.
    pub fn new(scene: Scene, classifier: Arc<dyn Classifier + Send + Sync>) -> CellRunner {
        CellRunner::with_eye(scene, Eye::BuiltIn(classifier).open())
    }

    /// A cell over `scene` whose vision system recognises with `eye` (a plug-in's
    /// process is kept from cycle to cycle).
    pub fn with_eye(scene: Scene, eye: CellEye) -> CellRunner {
        CellRunner {
            scene,
            eye,
            renderer: None,
        }
    }

    /// Runs one cycle. A failed cycle is a record with its reason, not an error; the
    /// error is for a cell that cannot run at all (no graphics adapter).
    pub fn run(&mut self, spec: &CycleSpec) -> Result<CycleOutcome, CameraError> {
        let t_start = Instant::now();
        let mut record = CycleRecord::of_spec(spec);
        let mut times = StageTimes::default();
        let scene = match spec_scene(&self.scene, spec) {
            Ok(s) => s,
            Err(e) => {
                record.failure = Some(e);
                times.total_ms = t_start.elapsed().as_secs_f64() * 1e3;
                return Ok(CycleOutcome {
                    record,
                    times,
                    zone1: None,
                    zone2: None,
                });
            }
        };
        let renderer = match self.renderer.take() {
            Some(r) => r,
            None => Renderer::new()?,
        };
        let mut camera =
            RenderedCamera::over_world(scene.clone(), renderer, spec.seed, spec.light_gain)?;
        let mut frames = (None, None);
        let result = self.cycle(
            &scene,
            spec,
            &mut camera,
            &mut record,
            &mut times,
            &mut frames,
        );
        times.render_ms = camera.render_time().as_secs_f64() * 1e3;
        times.vision_ms -= times.render_ms.min(times.vision_ms);
        self.renderer = camera.into_renderer();
        if let Err(e) = result {
            record.failure = Some(e);
        }
        times.total_ms = t_start.elapsed().as_secs_f64() * 1e3;
        Ok(CycleOutcome {
            record,
            times,
            zone1: frames.0,
            zone2: frames.1,
        })
    }

    fn cycle(
        &mut self,
        scene: &Scene,
        spec: &CycleSpec,
        camera: &mut RenderedCamera,
        record: &mut CycleRecord,
        times: &mut StageTimes,
        frames: &mut (Option<RecognizedFrame>, Option<RecognizedFrame>),
    ) -> Result<(), Failure> {
        let zone1 = scene.zone(1).at(CycleStage::Scene)?;
        let zone2 = scene.zone(2).at(CycleStage::Scene)?;
        let arm = robot::controlled_arm(scene).at(CycleStage::Moves)?;
        let map1 = ZoneMap::registered(scene, 1, zone1, &arm)?;
        let map2 = ZoneMap::registered(scene, 2, zone2, &arm)?;
        let exact1 = ZoneMap::exact(scene, zone1);
        let exact2 = ZoneMap::exact(scene, zone2);

        // The conveyor brings the peg to its location and stops.
        let t = Instant::now();
        let one = cycle_scene(scene, spec.piece)?;
        let mut world = World::new(&one, spec.seed).at(CycleStage::World)?;
        let loc = super::plan::LOCATIONS_MM
            .get(spec.location.wrapping_sub(1))
            .ok_or_else(|| {
                Failure::new(CycleStage::Scene, format!("no location {}", spec.location))
            })?;
        let cam1 = zone1.camera_xy_mm.map(|v| v.0);
        let stop_x = cam1[0] + loc[0];
        let z0 = scene.conveyor.height_mm.0 + scene.pegs.length_mm.0 / 2.0 + 0.5;
        world
            .place_peg(
                0,
                Vec3::new(
                    (stop_x - TRANSPORT_MM) as f32,
                    (cam1[1] + loc[1]) as f32,
                    z0 as f32,
                ),
                Quat::from_rotation_z(spec.placed_deg.to_radians() as f32),
            )
            .at(CycleStage::World)?;
        let limit_s = 3.0 * TRANSPORT_MM / scene.conveyor.speed_mm_s.0 + 1.0;
        while let Some(x) = world
            .peg_pose(0)
            .map(|(p, _)| f64::from(p.x))
            .filter(|&x| x < stop_x)
        {
            if world.time_s() > limit_s {
                return Err(Failure::new(
                    CycleStage::Conveyor,
                    format!("the peg did not reach its location in {limit_s:.1} s"),
                ));
            }
            // Riding the belt steadily, the peg coasts to a few steps short of its stop;
            // the last steps and the stop are simulated.
            let ahead = world
                .steady_step_mm()
                .and_then(|r| r.first().map(|d| f64::from(d.x)))
                .filter(|&dx| dx > 0.0)
                .map_or(0, |dx| ((stop_x - x) / dx) as usize);
            if ahead > COAST_MARGIN_STEPS {
                world.coast(ahead - COAST_MARGIN_STEPS);
            } else {
                world.step();
            }
        }
        world.set_belt_speed_mm_s(0.0);
        world
            .settle(1.0)
            .map_err(|e| Failure::new(CycleStage::Conveyor, format!("settling the peg: {e}")))?;
        let transport_s = world.time_s();
        times.physics_ms = t.elapsed().as_secs_f64() * 1e3;

        // $SENDINF#1 through the vision service, in process.
        let t = Instant::now();
        camera.set_view(world.snapshot());
        let calibrations = calibrations_for(Some(scene)).at(CycleStage::Scene)?;
        let mut service = VisionService::with_eye(&mut *camera, calibrations, &mut self.eye);
        let parts1 = Client::new(InProcess(&mut service)).send_inf(1);
        let acq1: Option<Acquisition> = service.source().last().cloned();
        if let (Some(a), Some(r)) = (&acq1, service.last_recognition(1)) {
            frames.0 = Some(RecognizedFrame {
                frame: a.frame.clone(),
                recognition: r.clone(),
            });
            record.key_intensity = f64::from(a.lighting.key_intensity);
        }
        record.stage1 = acq1.as_ref().map(|a| a.visit.clone());
        times.vision_ms += t.elapsed().as_secs_f64() * 1e3;
        let parts1 = parts1.at(CycleStage::Vision(1))?;
        let acq1 = acq1.ok_or_else(|| Failure::new(CycleStage::Vision(1), "no frame was taken"))?;
        // One peg on the belt: the reply's part nearest the peg's stop.
        let expect = exact1.zone_of([stop_x, cam1[1] + loc[1]]);
        let peg = parts1
            .iter()
            .min_by(|a, b| {
                let d = |p: &PartInfo| (p.x_mm - expect[0]).hypot(p.y_mm - expect[1]);
                d(a).total_cmp(&d(b))
            })
            .ok_or_else(|| Failure::new(CycleStage::Vision(1), "the reply lists no part"))?
            .clone();
        record.network_class = Some(peg.class);
        record.nc = peg.class == spec.piece;
        let truth1 = nearest_truth(&acq1.truth, PartKind::Peg, [peg.x_mm, peg.y_mm])
            .ok_or_else(|| Failure::new(CycleStage::Truth, "no peg fully in view"))?;
        record.zone1 = Some(zone_pose(&peg, truth1, [&map1, &exact1]));

        // The pick, from the pose the controller was sent.
        let t = Instant::now();
        let peg_w = map1.world_of([peg.x_mm, peg.y_mm]);
        // Of a symmetric peg's equivalent grasps, the one nearest the wrist's zero turn.
        let peg_yaw = match (peg.phi_deg, peg.class.symmetry_deg()) {
            (Some(phi), Some(period)) => wrap_deg(map1.yaw_deg(phi), period),
            _ => 0.0,
        };
        // The real arm: the controller sends it to the grasp over the reported pose and
        // to the handover above the hole; it arrives off each by its kinematic errors
        // (none in the ideal cell, which draws nothing).
        let mut arm_rng = ChaCha8Rng::seed_from_u64(spec.seed ^ 0x6172_6d00_0000_0001);
        let home = robot::arm::home();
        let pick_reach = if scene.robot.is_ideal() {
            None
        } else {
            let grasp_at = [peg_w[0], peg_w[1], robot::grasp_tcp_z_mm(scene)];
            let reached = arm
                .tool_down_error(grasp_at, peg_yaw.to_radians(), &home, &mut arm_rng)
                .at(CycleStage::Moves)?;
            Some(reached)
        };
        let pick_error = pick_reach.map(|(e, _)| e).unwrap_or_default();
        if let (Some(z), true) = (&mut record.zone1, pick_reach.is_some()) {
            z.add_arm_error(&exact1, &pick_error);
        }
        let pose = pick::VisionPose {
            centroid_mm: [peg_w[0] + pick_error.dx_mm, peg_w[1] + pick_error.dy_mm],
            orientation_deg: peg_yaw + pick_error.dyaw_deg,
            class: peg.class,
        };
        let seen_at_s = world.time_s();
        let gripper = match scene.gripper.model {
            GripperKind::Ideal => pick::GripperModel::Ideal,
            GripperKind::Jaws => pick::GripperModel::Jaws(pick::Jaws {
                pad_friction: scene.gripper.pad_friction.0,
                ..pick::Jaws::default()
            }),
        };
        let picked = pick::pick_with(&mut world, &one, &pose, seen_at_s, &gripper);
        times.pick_ms = t.elapsed().as_secs_f64() * 1e3;
        let picked = picked.at(CycleStage::Pick)?;
        let grasp = [picked.grasp_offset_mm[0], picked.grasp_offset_mm[1]];
        record.grasp_offset_mm = Some(grasp);
        record.grasp_angle_deg = Some(picked.grasp_angle_deg);

        // $SENDINF#2: the holes.
        let t = Instant::now();
        service.source_mut().set_view(world.snapshot());
        let parts2 = Client::new(InProcess(&mut service)).send_inf(2);
        let acq2: Option<Acquisition> = service.source().last().cloned();
        if let (Some(a), Some(r)) = (&acq2, service.last_recognition(2)) {
            frames.1 = Some(RecognizedFrame {
                frame: a.frame.clone(),
                recognition: r.clone(),
            });
        }
        record.stage2 = acq2.as_ref().map(|a| a.visit.clone());
        times.vision_ms += t.elapsed().as_secs_f64() * 1e3;
        let parts2 = parts2.at(CycleStage::Vision(2))?;
        let acq2 = acq2.ok_or_else(|| Failure::new(CycleStage::Vision(2), "no frame was taken"))?;

        // The block the controller targets: of the class it believes it holds, with the
        // chamfer the protocol asks for; the reported hole of that class nearest its
        // nominal place.
        let (block_index, block) = scene
            .blocks
            .iter()
            .enumerate()
            .find(|(_, b)| b.class == peg.class && b.chamfer == spec.chamfer)
            .ok_or_else(|| {
                Failure::new(
                    CycleStage::Scene,
                    format!(
                        "the scene has no {} block {} chamfer",
                        peg.class,
                        if spec.chamfer { "with" } else { "without" }
                    ),
                )
            })?;
        let nominal = map2.zone_of([block.centre_xy_mm[0].0, block.centre_xy_mm[1].0]);
        let hole = parts2
            .iter()
            .filter(|p| p.class == peg.class)
            .min_by(|a, b| {
                let d = |p: &PartInfo| (p.x_mm - nominal[0]).hypot(p.y_mm - nominal[1]);
                d(a).total_cmp(&d(b))
            })
            .ok_or_else(|| {
                Failure::new(
                    CycleStage::Vision(2),
                    format!("no {} hole reported", peg.class),
                )
            })?
            .clone();
        let truth2 = nearest_truth(&acq2.truth, PartKind::Hole, [hole.x_mm, hole.y_mm])
            .ok_or_else(|| Failure::new(CycleStage::Truth, "no hole fully in view"))?;
        record.zone2 = Some(zone_pose(&hole, truth2, [&map2, &exact2]));
        if peg.class != spec.piece {
            return Err(Failure::new(
                CycleStage::Classification,
                format!(
                    "the network named the {} a {}: it was taken to the wrong hole",
                    spec.piece, peg.class
                ),
            ));
        }

        // The controller uses the reported hole with the study's injected vision error.
        let hole = PartInfo {
            x_mm: hole.x_mm + spec.vision_offset_mm[0],
            y_mm: hole.y_mm + spec.vision_offset_mm[1],
            phi_deg: hole.phi_deg.map(|phi| phi + spec.vision_angle_deg),
            ..hole
        };

        // Where the peg really arrives over the hole: the hole's place as the controller
        // has it, plus the grasp offset turned with the gripper, against the bore's true
        // centroid.
        let hole_w = map2.world_of([hole.x_mm, hole.y_mm]);
        let yaw_b = block.yaw_deg.0;
        let c = scene.hole_shape(block).centroid_mm();
        let c = rotate(c, yaw_b);
        let bore_w = [
            block.centre_xy_mm[0].0 + c[0],
            block.centre_xy_mm[1].0 + c[1],
        ];
        let hole_yaw = match scene.recognizer.hole_angle {
            HoleAngle::Vision => hole.phi_deg.map_or(0.0, |phi| map2.yaw_deg(phi)),
            // The fixture locates the block with dowel pins (H7/g6, some 0.02 mm over
            // about 40 mm: a few hundredths of a degree), far inside what the hole's
            // 0.1 mm clearance notices, so its yaw is the drawn one; a study's injected
            // angle error still turns the hole the controller is given.
            HoleAngle::Fixture => {
                yaw_b
                    + wrap_deg(
                        map2.yaw_deg(spec.vision_angle_deg) - map2.yaw_deg(0.0),
                        360.0,
                    )
            }
        };
        // The gripper turns the peg from its grasp to the hole by the least turn the
        // class's symmetry allows.
        let place_yaw = match spec.piece.symmetry_deg() {
            Some(period) => peg_yaw + wrap_deg(hole_yaw - peg_yaw, period),
            None => peg_yaw,
        };
        // The gripper really arrives at the handover off it by the arm's error there (the
        // place move follows the pick's, whose backlash sides it keeps), and the grasp it
        // holds turns with the gripper's true yaw.
        let place_error = match &pick_reach {
            None => Default::default(),
            Some((_, before)) => {
                let handover = robot::arm::Transform::tool_down(
                    [hole_w[0], hole_w[1], robot::handover_tcp_z_mm(scene)],
                    place_yaw.to_radians(),
                );
                arm.reach_after(&handover, before, &mut arm_rng)
                    .at(CycleStage::Moves)?
                    .error()
            }
        };
        if let (Some(z), true) = (&mut record.zone2, pick_reach.is_some()) {
            z.add_arm_error(&exact2, &place_error);
        }
        let held = rotate(grasp, place_yaw + place_error.dyaw_deg);
        let off_w = [
            hole_w[0] + place_error.dx_mm + held[0] - bore_w[0],
            hole_w[1] + place_error.dy_mm + held[1] - bore_w[1],
        ];
        let offset = rotate(off_w, -yaw_b);
        // The peg's turn in the real gripper, which stands turned by the arm's error.
        let angle = match spec.piece.symmetry_deg() {
            Some(period) => wrap_deg(
                place_yaw + place_error.dyaw_deg + picked.grasp_angle_deg - yaw_b,
                period,
            ),
            None => 0.0,
        };
        record.insert_offset_mm = Some(offset);
        record.insert_angle_deg = Some(angle);

        // The arm's moves must be reachable before the peg goes down: a pose out of the
        // joints' ranges fails the cycle here, not after an insertion.
        let timing =
            robot::cycle_timing(scene, peg_w, peg_yaw, block_index, 0.0).at(CycleStage::Moves)?;
        let t = Instant::now();
        let report = robot::insert(
            scene,
            &InsertRequest {
                shape: spec.piece,
                chamfer: spec.chamfer,
                offset_mm: offset,
                angle_deg: angle,
                tilt_deg: 0.0,
                seed: spec.seed,
            },
        );
        times.insert_ms = t.elapsed().as_secs_f64() * 1e3;
        let report = report.at(CycleStage::Insertion)?;
        record.ta_s = Some(report.ta_s);
        record.peak_force_n = Some(report.peak_force_n);
        record.searched = Some(report.searched);
        record.insert_steps = Some(report.steps);
        record.inserted = report.success;

        // TC: the belt, both camera visits with their frames and answers, and the robot's
        // moves (the pick, the carry, TA, the release and the return home).
        let camera_s = acq1.visit.time_s + acq2.visit.time_s + 2.0 * VISION_S;
        record.tc_s = Some(transport_s + camera_s + timing.robot_s + report.ta_s);
        if !report.success {
            return Err(Failure::new(
                CycleStage::Insertion,
                report.reason.as_deref().unwrap_or("did not finish"),
            ));
        }
        Ok(())
    }
}
