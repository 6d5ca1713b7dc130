//! CFD&POSE training sets: frames of the cell's shapes, recognised by the vision pipeline,
//! each descriptor labelled from the frame's ground truth (never from a classifier).
//!
//! Two sources of frames:
//! - [`Source::Render`]: pegs placed on the belt of a scene (zone 1), or female blocks on
//!   its table (zone 2), at random poses, sizes, positions and light, drawn by the renderer
//!   and labelled from its exact ground truth;
//! - [`Source::Drawn`]: the analytic frames of [`crate::synthetic`] (random scale, LED line
//!   turned up to 10 degrees, light gradient, noise sigma 4): the conditions of the vision
//!   tests.
//!
//! Frame `i` of a set depends only on the set's [`DatasetSpec`] and `i` (its own seed is
//! drawn from both), so frames can be made in any order on any number of threads, and an
//! interrupted set can be finished later with the same bytes ([`store`]). Each frame also
//! yields its ground-truth objects (outline polygons, poses) for the COCO file ([`coco`]).
//! The chapter trained on 2808 patterns.

pub mod coco;
pub mod store;

use crate::frame_json::FrameReport;
use crate::render::truth::{GroundTruth, ground_truth};
use crate::render::{CameraModel, Lighting, Renderer};
use crate::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use crate::scene::{Scene, SceneError, Surface};
use crate::shape::{Class, Shape};
use crate::synthetic::{BlockSpec, FrameSpec, PartSpec, draw};
use crate::vision::{Calibration, CfdPose, recognize};
use glam::{Quat, Vec3};
use image::GrayImage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// One labelled pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The descriptor the pipeline computed, as a classifier sees it (no ID, class-free
    /// orientation: see [`crate::vision::Piece::classifier_input`]).
    pub descriptor: CfdPose,
    /// The class of the part that was drawn.
    pub class: Class,
}

impl Sample {
    /// The labelled network inputs of `samples`, scaled by `scale`.
    pub fn artmap_dataset(
        samples: &[Sample],
        scale: &crate::network::FeatureScale,
    ) -> Result<crate::artmap::Dataset, crate::network::NetworkError> {
        scale.dataset(samples.iter().map(|s| (&s.descriptor, s.class)))
    }
}

/// Where the frames of a training set come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Rendered frames of the scene (wgpu), labelled from the renderer's ground truth.
    Render,
    /// Analytic frames drawn by [`crate::synthetic`], labelled from their exact truth.
    Drawn,
}

/// Everything that decides the bytes of a training set (the scene aside).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetSpec {
    /// Where the frames come from.
    pub source: Source,
    /// How many labelled patterns the set holds.
    pub patterns: usize,
    /// The seed every random choice of every frame comes from.
    pub seed: u64,
    /// The vision zone: 1, pegs (bright tops on the belt), or 2, the holes of female blocks.
    pub zone: usize,
    /// The classes in each frame, one part of each (the classes stay balanced).
    pub shapes: Vec<Class>,
    /// Sizes (diameter or side) drawn uniformly in `[min, max]`, mm.
    pub sizes_mm: [f64; 2],
    /// The light level (1 = the scene's lights, or the drawn frames' nominal gain), drawn
    /// uniformly in `[min, max]`.
    pub light_gain: [f64; 2],
    /// The orientations to cycle through, frame by frame (every part of frame `i` turned
    /// by entry `i mod len`), degrees; empty: uniform in [0, 360).
    pub orientations_deg: Vec<f64>,
}

impl DatasetSpec {
    /// The default set of a source: 2808 patterns of the three classes, 20-30 mm, light
    /// 0.5-1.4 rendered (the range the renderer's recognition tests cover) or 0.4-1.4
    /// drawn (the vision tests' range).
    pub fn new(source: Source) -> DatasetSpec {
        DatasetSpec {
            source,
            patterns: 2808,
            seed: 1,
            zone: 1,
            shapes: Class::ALL.to_vec(),
            sizes_mm: [20.0, 30.0],
            light_gain: match source {
                Source::Render => [0.5, 1.4],
                Source::Drawn => [0.4, 1.4],
            },
            orientations_deg: Vec::new(),
        }
    }

    /// Checks the values, naming the first that is wrong.
    pub fn validate(&self) -> Result<(), DatasetError> {
        let bad = |what: &str, why: String| Err(DatasetError::Spec(format!("{what}: {why}")));
        if self.patterns == 0 {
            return bad("patterns", "must be at least 1".into());
        }
        if !(1..=2).contains(&self.zone) {
            return bad("zone", format!("must be 1 or 2, not {}", self.zone));
        }
        if self.shapes.is_empty() {
            return bad("shapes", "name at least one class".into());
        }
        let mut sorted = self.shapes.clone();
        sorted.sort();
        sorted.dedup();
        if sorted.len() != self.shapes.len() {
            return bad("shapes", "a class is named twice".into());
        }
        let [lo, hi] = self.sizes_mm;
        if !(lo.is_finite() && hi.is_finite() && 12.0 <= lo && lo <= hi && hi <= 32.0) {
            return bad(
                "sizes",
                format!(
                    "{lo}..{hi} mm: expected MIN..MAX within 12..32 mm (below 12 mm a part is \
                     under the 100 mm^2 noise limit; above 32 mm it leaves the belt or its block)"
                ),
            );
        }
        let [lo, hi] = self.light_gain;
        if !(lo.is_finite() && hi.is_finite() && 0.05 <= lo && lo <= hi && hi <= 3.0) {
            return bad(
                "light",
                format!("{lo}..{hi}: expected MIN..MAX within 0.05..3"),
            );
        }
        if self.orientations_deg.iter().any(|a| !a.is_finite()) {
            return bad("orientations", "must be finite numbers".into());
        }
        Ok(())
    }

    /// The seed of frame `index`: from the set's seed and the index alone, so any frame
    /// can be made alone, in any order.
    pub fn frame_seed(&self, index: usize) -> u64 {
        self.seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(index as u64)
            .rotate_left(17)
    }

    /// The parts of one frame: the classes in a shuffled order, each with its size and
    /// orientation, and the frame's light level.
    fn draw_parts(&self, index: usize, rng: &mut ChaCha8Rng) -> (Vec<(Shape, f64)>, f64) {
        let mut classes = self.shapes.clone();
        // Fisher-Yates by hand, so the order depends only on this generator.
        for i in (1..classes.len()).rev() {
            let j = rng.random_range(0..=i);
            classes.swap(i, j);
        }
        let parts = classes
            .iter()
            .map(|&class| {
                let size = rng.random_range(self.sizes_mm[0]..=self.sizes_mm[1]);
                let turn = if self.orientations_deg.is_empty() {
                    rng.random_range(0.0..360.0)
                } else {
                    self.orientations_deg[index % self.orientations_deg.len()]
                };
                (Shape::new(class, size), turn)
            })
            .collect();
        let gain = rng.random_range(self.light_gain[0]..=self.light_gain[1]);
        (parts, gain)
    }
}

/// Why a training set, or one of its frames, could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A drawn frame did not give one piece per drawn part, each within 5 px of its
    /// part's true centroid (a pipeline failure).
    #[error(
        "frame {frame} (seed {seed}): {found} pieces recognised do not match the 3 drawn parts"
    )]
    Recognition {
        /// Index of the frame in the set.
        frame: usize,
        /// The frame's seed.
        seed: u64,
        /// How many pieces the pipeline found.
        found: usize,
    },
    /// The set's description is not valid.
    #[error("{0}")]
    Spec(String),
    /// The scene cannot hold the parts (too small a belt or view).
    #[error("frame {frame}: {message}")]
    Placement {
        /// Index of the frame in the set.
        frame: usize,
        /// What did not fit.
        message: String,
    },
    /// The scene has no such zone.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The renderer failed (no adapter, a device error).
    #[error("rendering: {0}")]
    Render(#[from] crate::render::RenderError),
}

/// A part of a frame as ground truth knows it: what the COCO file annotates.
#[derive(Clone, Debug, PartialEq)]
pub struct TrueObject {
    /// The class (of the peg, or of the hole's shape).
    pub class: Class,
    /// Diameter or side of the silhouette, mm (a hole's mouth, chamfer included).
    pub size_mm: f64,
    /// The top silhouette's outline in the image, px (pixel edges: pixel `i` spans
    /// `[i, i + 1)`), counter-clockwise in the zone frame.
    pub polygon_px: Vec<[f64; 2]>,
    /// The area centroid in the image, px.
    pub centroid_px: [f64; 2],
    /// The area centroid in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// Orientation reduced on the class's symmetry, degrees; `None` for circles.
    pub orientation_deg: Option<f64>,
    /// Height of the silhouette above the zone's surface, mm.
    pub top_height_mm: f64,
}

/// One frame of a set, made and recognised.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Index of the frame in the set.
    pub index: usize,
    /// The frame's own seed.
    pub seed: u64,
    /// The light level it was made under.
    pub light_gain: f64,
    /// The image.
    pub image: GrayImage,
    /// Its ground truth in the schema of `twin recognize --json`.
    pub truth: FrameReport,
    /// The parts in view, for the COCO annotations.
    pub objects: Vec<TrueObject>,
    /// The recognised pieces, labelled from ground truth, in scan order.
    pub samples: Vec<Sample>,
    /// Pieces the pipeline found that match no part (left out of the samples).
    pub unmatched_pieces: usize,
    /// Parts fully in view that no piece matched.
    pub missed_parts: usize,
}

/// Makes the frames of one set; one per thread (it holds that thread's renderer).
pub struct FrameMaker<'a> {
    spec: &'a DatasetSpec,
    scene: &'a Scene,
    calibration: Calibration,
    renderer: Option<Renderer>,
}

impl<'a> FrameMaker<'a> {
    /// A maker for `spec` over `scene` (whose zone `spec.zone` must exist); the renderer
    /// is created on the first rendered frame.
    pub fn new(spec: &'a DatasetSpec, scene: &'a Scene) -> Result<Self, DatasetError> {
        spec.validate()?;
        let calibration = match spec.source {
            Source::Render => crate::cell::calibration::zone_calibration(scene, spec.zone)?,
            // Drawn frames are orthographic views of the LED plane.
            Source::Drawn => crate::cell::calibration::unknown_cell_calibration(spec.zone as u8),
        };
        Ok(FrameMaker {
            spec,
            scene,
            calibration,
            renderer: None,
        })
    }

    /// Makes, recognises and labels frame `index`.
    pub fn make(&mut self, index: usize) -> Result<Frame, DatasetError> {
        let seed = self.spec.frame_seed(index);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (image, truth, objects, light_gain) = match self.spec.source {
            Source::Render => {
                let (parts, light_gain) = self.spec.draw_parts(index, &mut rng);
                let (image, truth, objects) =
                    self.rendered(index, seed, &parts, light_gain, &mut rng)?;
                (image, truth, objects, light_gain)
            }
            Source::Drawn => drawn(self.spec, self.scene, index, seed, &mut rng),
        };
        let rec = recognize(&image, &self.calibration);
        // Label each piece with the part nearest its centroid (within 5 px, each part
        // once): scan order alone can swap two parts whose top rows are a pixel apart.
        let in_view: Vec<&crate::frame_json::PieceReport> = truth.pieces.iter().collect();
        let mut taken = vec![false; in_view.len()];
        let mut samples = Vec::new();
        let mut unmatched_pieces = 0;
        for p in &rec.pieces {
            let nearest = in_view
                .iter()
                .enumerate()
                .filter(|(k, _)| !taken[*k])
                .map(|(k, t)| (k, distance(t.centroid_px, p.centroid_px)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|(_, d)| *d < 5.0);
            match nearest {
                Some((k, _)) => {
                    taken[k] = true;
                    let class = in_view[k]
                        .class
                        .parse::<Class>()
                        .unwrap_or_else(|_| unreachable!("truth classes are part classes"));
                    samples.push(Sample {
                        descriptor: p.classifier_input(),
                        class,
                    });
                }
                None => unmatched_pieces += 1,
            }
        }
        Ok(Frame {
            index,
            seed,
            light_gain,
            image,
            truth,
            objects,
            samples,
            unmatched_pieces,
            missed_parts: taken.iter().filter(|t| !**t).count(),
        })
    }

    fn rendered(
        &mut self,
        index: usize,
        seed: u64,
        parts: &[(Shape, f64)],
        light_gain: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<(GrayImage, FrameReport, Vec<TrueObject>), DatasetError> {
        let scene = self.scene;
        let zone = self.spec.zone;
        let z = scene.zone(zone)?;
        let snapshot =
            place_bodies(scene, zone, parts, rng).map_err(|message| DatasetError::Placement {
                frame: index,
                message,
            })?;
        let lighting = Lighting::draw(scene, seed, light_gain);
        if self.renderer.is_none() {
            self.renderer = Some(Renderer::new().map_err(DatasetError::Render)?);
        }
        let renderer = self
            .renderer
            .as_mut()
            .unwrap_or_else(|| unreachable!("created above"));
        let image = renderer
            .render(scene, zone, &snapshot, &lighting, seed)
            .map_err(DatasetError::Render)?;
        let truth = ground_truth(scene, zone, z, &snapshot);
        let objects = rendered_objects(scene, zone, &snapshot, &truth);
        Ok((image, FrameReport::of_render_truth(&truth), objects))
    }
}

/// Places the parts of a rendered frame: pegs standing on the belt (zone 1) or female
/// blocks on the table (zone 2), apart, fully in the camera's view and clear of the LEDs.
fn place_bodies(
    scene: &Scene,
    zone: usize,
    parts: &[(Shape, f64)],
    rng: &mut ChaCha8Rng,
) -> Result<Snapshot, String> {
    let z = scene.zone(zone).map_err(|e| e.to_string())?;
    let cam = CameraModel::at_zone(scene, z);
    let surface = scene.surface_z_mm(z);
    let g = &scene.block_geometry;
    let length = scene.pegs.length_mm.0;
    let top = surface
        + match z.surface {
            Surface::Conveyor => length,
            Surface::Table => g.height_mm.0,
        };
    // The view at the plane of the tops (the narrowest), less a margin for the sides
    // that perspective shows beyond the top.
    let dist = cam.position_mm[2] - top;
    let half_view = [
        cam.width_px as f64 / 2.0 / cam.focal_px * dist - 4.0,
        cam.height_px as f64 / 2.0 / cam.focal_px * dist - 4.0,
    ];
    let centre = [cam.position_mm[0], cam.position_mm[1]];
    let leds = scene.led_centres_mm(z);
    let led_r = scene.leds.diameter_mm.0 / 2.0;
    // The region a part's centre may take, by its radius.
    let region = |r: f64| -> [[f64; 2]; 2] {
        let mut x = [centre[0] - half_view[0] + r, centre[0] + half_view[0] - r];
        let mut y = [centre[1] - half_view[1] + r, centre[1] + half_view[1] - r];
        if z.surface == Surface::Conveyor {
            let c = &scene.conveyor;
            let belt = [
                c.centre_mm[1].0 - c.belt_width_mm.0 / 2.0 + r + 2.0,
                c.centre_mm[1].0 + c.belt_width_mm.0 / 2.0 - r - 2.0,
            ];
            y = [y[0].max(belt[0]), y[1].min(belt[1])];
            let along = [
                c.centre_mm[0].0 - c.length_mm.0 / 2.0 + r,
                c.centre_mm[0].0 + c.length_mm.0 / 2.0 - r,
            ];
            x = [x[0].max(along[0]), x[1].min(along[1])];
        }
        [x, y]
    };
    // The parts' footprints: a peg's bounding disc, a block's square turned by its yaw.
    let footprints: Vec<Footprint> = parts
        .iter()
        .map(|&(shape, turn_deg)| match z.surface {
            Surface::Conveyor => Footprint::Disc {
                radius_mm: shape.bounding_radius_mm(),
            },
            Surface::Table => Footprint::Square {
                half_mm: g.side_mm.0 / 2.0,
                yaw_rad: turn_deg.to_radians(),
            },
        })
        .collect();
    // Whole layouts are drawn again when a part finds no room beside the ones before it.
    let mut placed: Vec<[f64; 2]> = Vec::new();
    'layout: for _ in 0..200 {
        placed.clear();
        for (k, f) in footprints.iter().enumerate() {
            let e = f.half_extent_mm();
            let [xr, yr] = region(e);
            if xr[0] >= xr[1] || yr[0] >= yr[1] {
                return Err(format!(
                    "a {} mm {} does not fit the view of zone {zone}",
                    parts[k].0.size_mm,
                    parts[k].0.class.name()
                ));
            }
            let spot = (0..2000).find_map(|_| {
                let p = [
                    rng.random_range(xr[0]..xr[1]),
                    rng.random_range(yr[0]..yr[1]),
                ];
                let apart = placed
                    .iter()
                    .zip(&footprints)
                    .all(|(q, fq)| f.apart(p, fq, *q, 4.0));
                let clear_of_leds = leds
                    .iter()
                    .all(|l| f.distance_mm(p, [l[0], l[1]]) > led_r + 4.0);
                (apart && clear_of_leds).then_some(p)
            });
            match spot {
                Some(p) => placed.push(p),
                None => continue 'layout,
            }
        }
        break;
    }
    if placed.len() < parts.len() {
        return Err(format!(
            "cannot place {} parts apart in the view of zone {zone}",
            parts.len()
        ));
    }
    let mut bodies = Vec::new();
    for (&(shape, turn_deg), xy) in parts.iter().zip(&placed) {
        let rotation = Quat::from_rotation_z(turn_deg.to_radians() as f32);
        let body = match z.surface {
            // A peg's frame is at the cross-section's area centroid, half-way up.
            Surface::Conveyor => BodyPose {
                kind: BodyKind::Peg {
                    shape,
                    length_mm: length,
                },
                position_mm: Vec3::new(xy[0] as f32, xy[1] as f32, (surface + length / 2.0) as f32),
                rotation,
                velocity_mm_s: Vec3::ZERO,
            },
            // A block's frame is at its bottom face, under its centre.
            Surface::Table => BodyPose {
                kind: BodyKind::Block {
                    hole: Shape::new(shape.class, shape.size_mm + g.clearance_mm.0),
                    chamfer: rng.random_bool(0.5),
                },
                position_mm: Vec3::new(xy[0] as f32, xy[1] as f32, surface as f32),
                rotation,
                velocity_mm_s: Vec3::ZERO,
            },
        };
        bodies.push(body);
    }
    // Parts placed at rest on a stopped belt, as the cell grabs its frames.
    Ok(Snapshot {
        time_s: 0.0,
        belt_speed_mm_s: 0.0,
        bodies,
    })
}

/// The ground a part covers, seen from above, about its centre.
#[derive(Clone, Copy, Debug)]
enum Footprint {
    /// A disc (a peg's bounding circle).
    Disc {
        /// Radius, mm.
        radius_mm: f64,
    },
    /// A square turned by `yaw_rad` (a female block).
    Square {
        /// Half the side, mm.
        half_mm: f64,
        /// Turn about +z, radians.
        yaw_rad: f64,
    },
}

impl Footprint {
    /// Half the extent along x and along y (the same for these shapes), mm.
    fn half_extent_mm(&self) -> f64 {
        match *self {
            Footprint::Disc { radius_mm } => radius_mm,
            Footprint::Square { half_mm, yaw_rad } => {
                half_mm * (yaw_rad.cos().abs() + yaw_rad.sin().abs())
            }
        }
    }

    /// Distance from the footprint at `centre` to the point `p` (0 inside), mm.
    fn distance_mm(&self, centre: [f64; 2], p: [f64; 2]) -> f64 {
        let d = [p[0] - centre[0], p[1] - centre[1]];
        match *self {
            Footprint::Disc { radius_mm } => (d[0].hypot(d[1]) - radius_mm).max(0.0),
            Footprint::Square { half_mm, yaw_rad } => {
                let (s, c) = yaw_rad.sin_cos();
                let local = [c * d[0] + s * d[1], -s * d[0] + c * d[1]];
                let out = [
                    (local[0].abs() - half_mm).max(0.0),
                    (local[1].abs() - half_mm).max(0.0),
                ];
                out[0].hypot(out[1])
            }
        }
    }

    /// Whether this footprint at `a` and `other` at `b` are at least `gap_mm` apart:
    /// discs by their centres, squares by a separating axis (the sides' normals).
    fn apart(&self, a: [f64; 2], other: &Footprint, b: [f64; 2], gap_mm: f64) -> bool {
        match (*self, *other) {
            (
                Footprint::Square {
                    half_mm: ha,
                    yaw_rad: ya,
                },
                Footprint::Square {
                    half_mm: hb,
                    yaw_rad: yb,
                },
            ) => {
                let d = [b[0] - a[0], b[1] - a[1]];
                let axes = [ya, ya + FRAC_PI_2, yb, yb + FRAC_PI_2];
                axes.iter().any(|&t| {
                    let n = [t.cos(), t.sin()];
                    // A square's half-width along the unit axis n.
                    let reach =
                        |h: f64, yaw: f64| h * ((t - yaw).cos().abs() + (t - yaw).sin().abs());
                    (d[0] * n[0] + d[1] * n[1]).abs() > reach(ha, ya) + reach(hb, yb) + gap_mm
                })
            }
            _ => {
                let r = |f: &Footprint| match *f {
                    Footprint::Disc { radius_mm } => radius_mm,
                    Footprint::Square { half_mm, .. } => half_mm * std::f64::consts::SQRT_2,
                };
                distance(a, b) > r(self) + r(other) + gap_mm
            }
        }
    }
}

/// Points per quarter turn of a curved outline in the COCO polygons (0.3% of the area
/// short of the true circle).
const ARC_POINTS: usize = 8;

/// The outlines and poses of a rendered frame's parts, from its ground truth.
fn rendered_objects(
    scene: &Scene,
    zone: usize,
    snapshot: &Snapshot,
    truth: &GroundTruth,
) -> Vec<TrueObject> {
    let Ok(z) = scene.zone(zone) else {
        return Vec::new();
    };
    let cam = CameraModel::at_zone(scene, z);
    let g = &scene.block_geometry;
    let mut objects = Vec::new();
    // The truth lists the parts in view in snapshot order, so each is matched to its body
    // by class and centroid.
    for body in &snapshot.bodies {
        let (shape, origin_local, offset): (Shape, Vec3, [f64; 2]) = match body.kind {
            BodyKind::Peg { shape, length_mm } => {
                let gc = shape.centroid_mm();
                // Shape-frame points are taken from the area centroid (the body origin).
                (shape, Vec3::new(0.0, 0.0, length_mm as f32 / 2.0), gc)
            }
            BodyKind::Block { hole, chamfer } => {
                let mouth = g.mouth_mm(hole.size_mm, chamfer);
                // The block frame is under the hole's bounding-square centre.
                (
                    Shape::new(hole.class, mouth),
                    Vec3::new(0.0, 0.0, g.height_mm.0 as f32),
                    [0.0, 0.0],
                )
            }
        };
        let polygon_px: Vec<[f64; 2]> = shape
            .outline_mm(ARC_POINTS)
            .iter()
            .filter_map(|q| {
                let local = origin_local
                    + Vec3::new((q[0] - offset[0]) as f32, (q[1] - offset[1]) as f32, 0.0);
                let w = body.position_mm + body.rotation * local;
                cam.project([w.x as f64, w.y as f64, w.z as f64])
            })
            .collect();
        let Some(part) = truth.parts.iter().find(|p| {
            p.class == shape.class && {
                let c = polygon_centroid(&polygon_px);
                distance(c, p.centroid_px) < 1.0
            }
        }) else {
            continue;
        };
        objects.push(TrueObject {
            class: shape.class,
            size_mm: shape.size_mm,
            polygon_px,
            centroid_px: part.centroid_px,
            centroid_mm: part.centroid_mm,
            orientation_deg: part.orientation_deg,
            top_height_mm: part.top_height_mm,
        });
    }
    objects
}

/// A drawn frame: one part of each class in three slots of the nominal frame with some
/// jitter, at a random scale and LED line, with a light gradient and noise sigma 4. The
/// random draws come in the order of the generator before rendered sets existed (classes,
/// then each part's size, place and turn, then scale, LED line, light and gradient), so
/// that a drawn set of its arguments keeps its bytes (and `make model` its network).
fn drawn(
    spec: &DatasetSpec,
    scene: &Scene,
    index: usize,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> (GrayImage, FrameReport, Vec<TrueObject>, f64) {
    let zone2 = spec.zone == 2;
    let mut classes = spec.shapes.clone();
    for i in (1..classes.len()).rev() {
        let j = rng.random_range(0..=i);
        classes.swap(i, j);
    }
    // Zone 2's blocks are larger than the pegs: wider slots, less jitter and a narrower
    // range of scales and LED lines keep them in the frame.
    let slots = if zone2 {
        [[40.0, 45.0], [105.0, 45.0], [70.0, 100.0]]
    } else {
        [[35.0, 40.0], [92.0, 42.0], [62.0, 86.0]]
    };
    let jitter = if zone2 { 2.0 } else { 4.0 };
    let specs: Vec<PartSpec> = classes
        .iter()
        .zip(slots.iter().cycle())
        .map(|(&class, slot)| {
            let size = rng.random_range(spec.sizes_mm[0]..=spec.sizes_mm[1]);
            let centroid_mm = [
                slot[0] + rng.random_range(-jitter..=jitter),
                slot[1] + rng.random_range(-jitter..=jitter),
            ];
            let turn = rng.random_range(0.0..360.0);
            PartSpec {
                shape: Shape::new(class, size),
                centroid_mm,
                orientation_deg: if spec.orientations_deg.is_empty() {
                    turn
                } else {
                    spec.orientations_deg[index % spec.orientations_deg.len()]
                },
            }
        })
        .collect();
    let (scale, line) = if zone2 {
        (rng.random_range(2.9..=3.2), rng.random_range(-4.0..=4.0))
    } else {
        (rng.random_range(2.9..=3.5), rng.random_range(-10.0..=10.0))
    };
    let light_gain = rng.random_range(spec.light_gain[0]..=spec.light_gain[1]);
    let gradient = [rng.random_range(-0.3..=0.3), rng.random_range(-0.3..=0.3)];
    let clearance = scene.block_geometry.clearance_mm.0;
    let frame = FrameSpec {
        scale_px_per_mm: scale,
        led_line_deg: line,
        light_gain,
        gradient,
        noise_sigma: 4.0,
        parts: if zone2 { Vec::new() } else { specs.clone() },
        blocks: if zone2 {
            specs
                .iter()
                .map(|p| BlockSpec {
                    hole: PartSpec {
                        shape: Shape::new(p.shape.class, p.shape.size_mm + clearance),
                        ..*p
                    },
                    side_mm: 40.0,
                })
                .collect()
        } else {
            Vec::new()
        },
        seed,
        ..FrameSpec::default()
    };
    let (image, truth) = draw(&frame);
    let listed = if zone2 { &truth.holes } else { &truth.parts };
    let report = FrameReport::of_truth(&truth, listed, frame.width_px, frame.height_px, 0.0);
    let objects = frame
        .parts
        .iter()
        .chain(frame.blocks.iter().map(|b| &b.hole))
        .filter_map(|p| {
            let (s, c) = p.orientation_deg.to_radians().sin_cos();
            let g = p.shape.centroid_mm();
            let polygon_px: Vec<[f64; 2]> = p
                .shape
                .outline_mm(ARC_POINTS)
                .iter()
                .map(|q| {
                    let d = [q[0] - g[0], q[1] - g[1]];
                    frame.zone_to_px([
                        p.centroid_mm[0] + c * d[0] - s * d[1],
                        p.centroid_mm[1] + s * d[0] + c * d[1],
                    ])
                })
                .collect();
            let t = listed.iter().find(|t| {
                t.class == p.shape.class && distance(t.centroid_mm, p.centroid_mm) < 1e-6
            })?;
            Some(TrueObject {
                class: p.shape.class,
                size_mm: p.shape.size_mm,
                polygon_px,
                centroid_px: t.centroid_px,
                centroid_mm: t.centroid_mm,
                orientation_deg: t.orientation_deg,
                top_height_mm: 0.0,
            })
        })
        .collect();
    (image, report, objects, light_gain)
}

/// The area centroid of a simple polygon (its vertex mean if degenerate).
fn polygon_centroid(pts: &[[f64; 2]]) -> [f64; 2] {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..pts.len() {
        let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
        let cross = p[0] * q[1] - q[0] * p[1];
        a += cross;
        cx += (p[0] + q[0]) * cross;
        cy += (p[1] + q[1]) * cross;
    }
    if a.abs() < 1e-12 {
        let n = pts.len().max(1) as f64;
        return [
            pts.iter().map(|p| p[0]).sum::<f64>() / n,
            pts.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
    }
    [cx / (3.0 * a), cy / (3.0 * a)]
}

/// Generates `count` labelled patterns from drawn frames (rounded up to whole frames of
/// three) from `seed`, on `threads` threads; the result does not depend on the number of
/// threads. Strict: a frame whose pieces do not match its three parts is an error.
pub fn generate(count: usize, seed: u64, threads: usize) -> Result<Vec<Sample>, DatasetError> {
    let spec = DatasetSpec {
        patterns: count.max(1),
        seed,
        ..DatasetSpec::new(Source::Drawn)
    };
    let scene = Scene::default();
    let frames = count.div_ceil(3);
    let threads = threads.clamp(1, 64).min(frames.max(1));
    let mut per_frame: Vec<Option<Result<Vec<Sample>, DatasetError>>> =
        (0..frames).map(|_| None).collect();
    std::thread::scope(|scope| {
        let chunk = frames.div_ceil(threads).max(1);
        for (t, slot) in per_frame.chunks_mut(chunk).enumerate() {
            let (spec, scene) = (&spec, &scene);
            scope.spawn(move || {
                let mut maker = match FrameMaker::new(spec, scene) {
                    Ok(m) => m,
                    Err(e) => {
                        slot[0] = Some(Err(e));
                        return;
                    }
                };
                for (k, out) in slot.iter_mut().enumerate() {
                    let index = t * chunk + k;
                    *out = Some(maker.make(index).and_then(|f| {
                        if f.samples.len() == 3 && f.unmatched_pieces == 0 {
                            Ok(f.samples)
                        } else {
                            Err(DatasetError::Recognition {
                                frame: index,
                                seed: f.seed,
                                found: f.samples.len() + f.unmatched_pieces,
                            })
                        }
                    }));
                }
            });
        }
    });
    let mut samples = Vec::with_capacity(frames * 3);
    for r in per_frame.into_iter().flatten() {
        samples.extend(r?);
    }
    samples.truncate(count);
    Ok(samples)
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_frames_label_every_part() {
        let spec = DatasetSpec {
            patterns: 9,
            seed: 4,
            ..DatasetSpec::new(Source::Drawn)
        };
        let scene = Scene::default();
        let mut maker = FrameMaker::new(&spec, &scene).unwrap();
        for i in 0..3 {
            let f = maker.make(i).unwrap();
            assert_eq!(f.samples.len(), 3, "frame {i}");
            assert_eq!((f.unmatched_pieces, f.missed_parts), (0, 0));
            assert_eq!(f.objects.len(), 3);
            let mut classes: Vec<Class> = f.samples.iter().map(|s| s.class).collect();
            classes.sort();
            assert_eq!(classes, Class::ALL);
        }
    }

    #[test]
    fn drawn_zone2_frames_label_every_hole() {
        let spec = DatasetSpec {
            patterns: 9,
            zone: 2,
            ..DatasetSpec::new(Source::Drawn)
        };
        let scene = Scene::default();
        let mut maker = FrameMaker::new(&spec, &scene).unwrap();
        for i in 0..4 {
            let f = maker.make(i).unwrap();
            assert_eq!(f.samples.len(), 3, "frame {i}: {:?}", f.truth.rejected);
            assert_eq!(f.objects.len(), 3);
        }
    }

    #[test]
    fn object_polygons_surround_the_true_centroid() {
        let spec = DatasetSpec::new(Source::Drawn);
        let scene = Scene::default();
        let f = FrameMaker::new(&spec, &scene).unwrap().make(0).unwrap();
        for o in &f.objects {
            // The arcs' chords move a radiused square's centroid by about 0.05 px.
            let c = polygon_centroid(&o.polygon_px);
            assert!(
                distance(c, o.centroid_px) < 0.2,
                "{c:?} {:?}",
                o.centroid_px
            );
        }
    }

    #[test]
    fn bad_specs_are_refused() {
        for spec in [
            DatasetSpec {
                patterns: 0,
                ..DatasetSpec::new(Source::Drawn)
            },
            DatasetSpec {
                sizes_mm: [30.0, 20.0],
                ..DatasetSpec::new(Source::Drawn)
            },
            DatasetSpec {
                light_gain: [0.0, 1.0],
                ..DatasetSpec::new(Source::Render)
            },
            DatasetSpec {
                shapes: vec![],
                ..DatasetSpec::new(Source::Render)
            },
            DatasetSpec {
                zone: 3,
                ..DatasetSpec::new(Source::Render)
            },
        ] {
            assert!(spec.validate().is_err(), "{spec:?}");
        }
    }
}
