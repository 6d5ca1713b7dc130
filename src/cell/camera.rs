//! The vision system's camera in the simulated cell: the positioning stage carries it over a
//! zone, it servos on the LEDs, and the renderer draws what it sees. Settling bodies on the
//! belt before they are drawn is done here too, so that [`crate::render`] only ever draws
//! snapshots.

use super::CameraError;
use super::FrameSource;
use super::stage::{Stage, StageParams, StageVisit, correction_mm};
use crate::physics::World;
use crate::render::camera::CameraModel;
use crate::render::truth::{GroundTruth, ground_truth_from};
use crate::render::{FrameWindow, Lighting, Renderer, placed_blocks};
use crate::scene::snapshot::Snapshot;
use crate::scene::{Scene, Surface};
use crate::vision;
use image::GrayImage;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The camera's results.
type Result<T> = std::result::Result<T, CameraError>;

/// Time to grab one frame, s (a 30 frame/s CCD such as the chapter's Pulnix).
pub const FRAME_S: f64 = 1.0 / 30.0;

/// The bodies of a frame of `zone` for `seed`: pegs dropped and settled by physics for a
/// conveyor zone, the placed blocks for a table zone.
pub fn zone_snapshot(scene: &Scene, zone: usize, seed: u64) -> Result<Snapshot> {
    let z = scene.zone(zone)?;
    match z.surface {
        Surface::Conveyor => {
            let physics = |step| move |source| CameraError::Physics { step, source };
            let mut world =
                World::new(scene, seed).map_err(physics("building the physics world"))?;
            world.settle(1.0).map_err(physics("settling the pegs"))?;
            // The pegs were brought to rest on a stopped belt, and the frame is grabbed
            // before it runs again (as the cell's controller does: no motion blur).
            world.set_belt_speed_mm_s(0.0);
            Ok(world.snapshot())
        }
        Surface::Table => Ok(placed_blocks(scene)),
    }
}

/// Settles zone `zone` (1-based) for `seed` and renders it with the camera at its nominal
/// place at illumination level `light_gain` (1 = the scene's lights): the frame and its
/// ground truth.
pub fn render_zone_with(
    renderer: &mut Renderer,
    scene: &Scene,
    zone: usize,
    seed: u64,
    light_gain: f64,
) -> Result<(GrayImage, GroundTruth)> {
    check_light_gain(light_gain)?;
    let snapshot = zone_snapshot(scene, zone, seed)?;
    let lighting = Lighting::draw(scene, seed, light_gain);
    let image = renderer.render(scene, zone, &snapshot, &lighting, seed)?;
    let z = scene.zone(zone)?;
    let truth = crate::render::truth::ground_truth(scene, zone, z, &snapshot);
    Ok((image, truth))
}

/// The light gain, or the error that a lamp cannot be driven at it (zero, negative, not a
/// number).
pub fn check_light_gain(light_gain: f64) -> Result<f64> {
    if light_gain.is_finite() && light_gain > 0.0 {
        Ok(light_gain)
    } else {
        Err(CameraError::LightGain(light_gain))
    }
}

static SHARED: OnceLock<Mutex<Option<Renderer>>> = OnceLock::new();

/// [`render_zone_with`] on a process-wide [`Renderer`] created on first use (creating a
/// device costs tens of ms, so it is kept).
pub fn render_zone(
    scene: &Scene,
    zone: usize,
    seed: u64,
    light_gain: f64,
) -> Result<(GrayImage, GroundTruth)> {
    let lock = SHARED.get_or_init(|| Mutex::new(None));
    let mut guard = lock
        .lock()
        .map_err(|_| CameraError::Device("the shared renderer was poisoned by a panic".into()))?;
    let renderer = match guard.take() {
        Some(r) => r,
        None => Renderer::new()?,
    };
    let renderer = guard.insert(renderer);
    render_zone_with(renderer, scene, zone, seed, light_gain)
}

/// One frame the camera took for a request: the frame, its exact truth, and how the
/// positioning system got there.
#[derive(Clone, Debug)]
pub struct Acquisition {
    /// The zone (1 or 2).
    pub zone: u8,
    /// The frame the vision system recognises.
    pub frame: GrayImage,
    /// The exact poses of what it shows, seen from where the camera really was.
    pub truth: GroundTruth,
    /// The stage's move and servo.
    pub visit: StageVisit,
    /// The lights of the frame.
    pub lighting: Lighting,
}

/// The rendered camera on its positioning stage.
///
/// It looks at a [`Snapshot`] that the cell sets with [`RenderedCamera::set_view`] (the
/// experiment's world), or, stand-alone (`twin serve`), at a fresh set of pegs brought to
/// rest on the belt for each zone-1 request (seeds `seed`, `seed + 1`, ...).
pub struct RenderedCamera {
    scene: Scene,
    renderer: Option<Renderer>,
    stage: Stage,
    /// Where the stage believes it is: its last target (the slip fools its encoders).
    believed_mm: [f64; 2],
    seed: u64,
    frames: u64,
    light_gain: f64,
    view: Option<Snapshot>,
    last: Option<Acquisition>,
    render_time: Duration,
}

impl RenderedCamera {
    /// A stand-alone camera over `scene`, parked over zone 2, drawing its randomness from
    /// `seed`; its renderer is made on the first frame.
    pub fn standalone(scene: Scene, seed: u64) -> Result<RenderedCamera> {
        Self::build(scene, None, seed, 1.0)
    }

    /// A camera over the world the cell shows it ([`RenderedCamera::set_view`]), drawing
    /// with `renderer` at illumination level `light_gain`, parked over zone 2.
    pub fn over_world(
        scene: Scene,
        renderer: Renderer,
        seed: u64,
        light_gain: f64,
    ) -> Result<RenderedCamera> {
        Self::build(scene, Some(renderer), seed, light_gain)
    }

    fn build(
        scene: Scene,
        renderer: Option<Renderer>,
        seed: u64,
        light_gain: f64,
    ) -> Result<RenderedCamera> {
        scene.zone(1)?;
        let park = scene.zone(2)?.camera_xy_mm.map(|v| v.0);
        check_light_gain(light_gain)?;
        let params = StageParams {
            speed_mm_s: scene.timing.stage_speed_mm_s.0,
            ..StageParams::default()
        };
        Ok(RenderedCamera {
            scene,
            renderer,
            stage: Stage::new(params, park, seed),
            believed_mm: park,
            seed,
            frames: 0,
            light_gain,
            view: None,
            last: None,
            render_time: Duration::ZERO,
        })
    }

    /// What the camera sees from now on: the bodies of the cell's world.
    pub fn set_view(&mut self, snapshot: Snapshot) {
        self.view = Some(snapshot);
    }

    /// The last frame taken, with its truth and the stage's visit.
    pub fn last(&self) -> Option<&Acquisition> {
        self.last.as_ref()
    }

    /// Wall time spent rendering so far (every servo frame included).
    pub fn render_time(&self) -> Duration {
        self.render_time
    }

    /// The renderer back, for the next cycle.
    pub fn into_renderer(self) -> Option<Renderer> {
        self.renderer
    }

    fn next_seed(&mut self) -> u64 {
        self.frames += 1;
        self.seed
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add(self.frames)
    }

    fn take(&mut self, zone: u8) -> Result<Acquisition> {
        let z = self.scene.zone(zone as usize)?.clone();
        let target = z.camera_xy_mm.map(|v| v.0);
        let snapshot = match &self.view {
            Some(s) => s.clone(),
            None => {
                let seed = self.seed.wrapping_add(self.frames);
                zone_snapshot(&self.scene, zone as usize, seed)?
            }
        };
        let light_seed = self.next_seed();
        let lighting = Lighting::draw(&self.scene, light_seed, self.light_gain);
        let before = self.stage.position_mm();
        let mut time_s = self.stage.move_by([
            target[0] - self.believed_mm[0],
            target[1] - self.believed_mm[1],
        ]);
        self.believed_mm = target;
        let after = self.stage.position_mm();
        let slip_mm = (after[0] - target[0]).hypot(after[1] - target[1]);
        let moved = (after[0] - before[0]).hypot(after[1] - before[1]) > 0.0;

        let nominal = CameraModel::at_zone(&self.scene, &z);
        let led_a = self.scene.led_centres_mm(&z)[0];
        let reference = nominal
            .project(led_a)
            .ok_or_else(|| CameraError::Positioning("LED A is behind the camera".into()))?;
        // The servo looks for the scene's own LEDs, by the rules the recognizer uses.
        let criteria = super::calibration::zone_calibration(&self.scene, zone as usize)?;
        let max = self.stage.params().max_iterations;
        let tolerance = self.stage.params().tolerance_px;
        let leds_mm = self.scene.led_centres_mm(&z);
        let half_px = led_window_half_px(&criteria);
        for iteration in 0..=max {
            let mut cam = nominal;
            let p = self.stage.position_mm();
            cam.position_mm[0] = p[0];
            cam.position_mm[1] = p[1];
            let noise_seed = self.next_seed();
            let renderer = match self.renderer.take() {
                Some(r) => r,
                None => Renderer::new()?,
            };
            let renderer = self.renderer.insert(renderer);
            let t0 = Instant::now();
            // The first look after a move only finds how far off the stage stopped: the
            // LEDs' windows are enough, and the same there as in a whole frame. After a
            // correction the frame is likely the one grabbed, and is drawn whole.
            let size = (cam.width_px, cam.height_px);
            let windows: Vec<FrameWindow> = leds_mm
                .iter()
                .filter_map(|&c| cam.project(c))
                .filter_map(|c| FrameWindow::around(c, half_px, size))
                .collect();
            let whole = iteration > 0 || windows.len() < leds_mm.len();
            let (scene, cam_ref) = (&self.scene, &cam);
            let draw = |renderer: &mut Renderer, windows: Option<&[FrameWindow]>| {
                renderer.render_windows_from(
                    scene,
                    zone as usize,
                    cam_ref,
                    &snapshot,
                    &lighting,
                    noise_seed,
                    windows,
                )
            };
            let mut frame = draw(renderer, (!whole).then_some(&windows[..]))?;
            self.render_time += t0.elapsed();
            time_s += FRAME_S;
            let leds = vision::zone::find_leds(&frame, &criteria);
            let Some(found) = vision::zone::pair_leds(&leds, &criteria).frame() else {
                return Err(CameraError::Positioning(format!(
                    "no LED pair in view over zone {zone} (camera {:.1} mm from \
                     its place after {iteration} corrections)",
                    (p[0] - target[0]).hypot(p[1] - target[1])
                )));
            };
            let e = [
                found.led_a_px[0] - reference[0],
                found.led_a_px[1] - reference[1],
            ];
            let residual_px = e[0].hypot(e[1]);
            if residual_px <= tolerance && !whole {
                let t0 = Instant::now();
                frame = draw(renderer, None)?;
                self.render_time += t0.elapsed();
            }
            if residual_px <= tolerance {
                let truth = ground_truth_from(&self.scene, zone as usize, &z, &cam, &snapshot);
                return Ok(Acquisition {
                    zone,
                    frame,
                    truth,
                    visit: StageVisit {
                        slip_mm: if moved { slip_mm } else { 0.0 },
                        iterations: iteration,
                        residual_px,
                        time_s,
                    },
                    lighting,
                });
            }
            if iteration < max {
                let step = correction_mm(found.led_a_px, reference, found.scale_px_per_mm);
                time_s += self.stage.move_by(step);
            }
        }
        Err(CameraError::Positioning(format!(
            "LED A did not come within {tolerance} px of its place over zone {zone} in {max} corrections"
        )))
    }
}

/// The half-width of the window round each LED that the servo's first look draws, px:
/// the widest LED core the recogniser admits (its perimeter range), the margin it searches
/// round a core at full resolution, and the far ring it reads the surround on, twice over.
fn led_window_half_px(criteria: &vision::Calibration) -> u32 {
    let core_px = (criteria.led_perimeter_px[1] / std::f64::consts::PI).ceil();
    (2.0 * core_px) as u32 + 24
}

impl FrameSource for RenderedCamera {
    fn acquire(&mut self, zone: u8) -> Result<GrayImage> {
        let a = self.take(zone)?;
        let frame = a.frame.clone();
        self.last = Some(a);
        Ok(frame)
    }
}
