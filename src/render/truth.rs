//! Ground truth of a frame: where every visible part truly is, in the zone frame of
//! `docs/frames-and-poses.md` (origin at LED A, +X towards LED B, +Y = +X turned
//! +90 degrees in image coordinates, lengths in mm on the zone's surface plane).

use super::camera::CameraModel;
use crate::scene::snapshot::{BodyKind, Snapshot};
use crate::scene::{Scene, Zone};
use crate::shape::{Class, Shape};
use glam::{Quat, Vec3};

/// What kind of part a truth entry describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PartKind {
    /// A male peg (its top face).
    Peg,
    /// The hole of a female block (its mouth at the block top).
    Hole,
}

/// The true pose of one part in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PartTruth {
    /// Peg or hole.
    pub kind: PartKind,
    /// Shape class.
    pub class: Class,
    /// Size of the silhouette seen from above (peg size; hole mouth size), mm.
    pub silhouette_size_mm: f64,
    /// Area centroid of the top silhouette, projected straight down onto the zone's
    /// surface plane, in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// Orientation from +X towards +Y, reduced to the class's symmetry; `None` for circles.
    pub orientation_deg: Option<f64>,
    /// Where the top silhouette's centroid appears in the image, px.
    pub centroid_px: [f64; 2],
    /// Height of the silhouette's plane above the zone's surface plane, mm.
    pub top_height_mm: f64,
    /// Whether the silhouette lies entirely inside the image (with a 1 px margin).
    pub fully_in_view: bool,
    /// Bounding box of the projected top silhouette, `[x0, y0, x1, y1)` in px, clipped
    /// to the image.
    pub bbox_px: [u32; 4],
    /// Area of the projected top silhouette, px (the top is parallel to the image).
    pub area_px: f64,
}

/// The camera parameters needed to correct a pose for perspective.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraIntrinsics {
    /// Focal length, px.
    pub focal_px: f64,
    /// Principal point, px.
    pub principal_point_px: [f64; 2],
    /// Image size, px.
    pub image_size_px: [u32; 2],
    /// Distance from the optical centre down to the zone's surface plane, mm.
    pub surface_distance_mm: f64,
}

/// Ground truth of one rendered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundTruth {
    /// Zone number (1-based).
    pub zone: usize,
    /// Zone name.
    pub zone_name: String,
    /// Pixel centres of LED A and LED B.
    pub leds_px: [[f64; 2]; 2],
    /// The scale of the surface plane, |B - A| / LED spacing, px/mm.
    pub scale_px_per_mm: f64,
    /// The camera intrinsics and its distance to the surface.
    pub camera: CameraIntrinsics,
    /// Every part at least partly in view.
    pub parts: Vec<PartTruth>,
}

/// The zone frame in the world, from the LEDs' true places: the truth's own, apart from
/// vision's `ZoneFrame` and from the camera (a tilted or distorting one included), so that
/// the truth shares no code with what it judges.
struct TrueZoneFrame {
    a_mm: [f64; 2],
    ex: [f64; 2],
    ey: [f64; 2],
}

impl TrueZoneFrame {
    /// The frame of `leds` (A, B): +X from A towards B, +Y that turned by +90 degrees in
    /// the image, whose y runs along the world's -y.
    fn of(leds: [[f64; 3]; 2]) -> TrueZoneFrame {
        let d = [leds[1][0] - leds[0][0], leds[1][1] - leds[0][1]];
        let len = d[0].hypot(d[1]);
        let ex = [d[0] / len, d[1] / len];
        TrueZoneFrame {
            a_mm: [leds[0][0], leds[0][1]],
            ex,
            ey: [ex[1], -ex[0]],
        }
    }

    fn to_zone_mm(&self, p_mm: [f64; 2]) -> [f64; 2] {
        let d = [p_mm[0] - self.a_mm[0], p_mm[1] - self.a_mm[1]];
        [
            d[0] * self.ex[0] + d[1] * self.ex[1],
            d[0] * self.ey[0] + d[1] * self.ey[1],
        ]
    }

    fn angle_deg(&self, d: [f64; 2]) -> f64 {
        let x = d[0] * self.ex[0] + d[1] * self.ex[1];
        let y = d[0] * self.ey[0] + d[1] * self.ey[1];
        y.atan2(x).to_degrees()
    }
}

fn arr(v: Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

/// Computes the ground truth of `zone` (1-based) for the bodies of `snapshot`, seen by the
/// camera at its nominal place over the zone.
pub fn ground_truth(
    scene: &Scene,
    zone_no: usize,
    zone: &Zone,
    snapshot: &Snapshot,
) -> GroundTruth {
    ground_truth_from(
        scene,
        zone_no,
        zone,
        &CameraModel::at_zone(scene, zone),
        snapshot,
    )
}

/// Points of a shape's outline round its centroid (shape frame, mm) that a part's box is
/// the projection's bounds of.
const OUTLINE_SAMPLES: usize = 256;

/// Shapes whose outline samples a thread keeps.
const OUTLINE_CACHE_LEN: usize = 64;

/// A shape's outline samples, shared by the frames that show it.
type Outline = std::rc::Rc<[[f64; 2]; OUTLINE_SAMPLES]>;

thread_local! {
    /// The outline samples of the shapes seen so far, by class and size: each radius is a
    /// bisection (`Shape::radius_at_mm`), which cost more than the rest of a frame's truth,
    /// and a batch shows the same few shapes in every cycle.
    static OUTLINES: std::cell::RefCell<std::collections::HashMap<(Class, u64), Outline>> =
        std::cell::RefCell::new(std::collections::HashMap::new());
}

/// [`OUTLINE_SAMPLES`] points of `shape`'s outline at even angles round its centroid,
/// from the shape's +x (shape frame, mm).
fn outline_samples(shape: Shape) -> Outline {
    let key = (shape.class, shape.size_mm.to_bits());
    if let Some(found) = OUTLINES.with(|o| o.borrow().get(&key).cloned()) {
        return found;
    }
    let mut points = [[0.0; 2]; OUTLINE_SAMPLES];
    for (k, p) in points.iter_mut().enumerate() {
        let a = k as f64 * std::f64::consts::TAU / OUTLINE_SAMPLES as f64;
        let r = shape.radius_at_mm(a);
        *p = [r * a.cos(), r * a.sin()];
    }
    let points = std::rc::Rc::new(points);
    OUTLINES.with(|o| {
        let mut o = o.borrow_mut();
        // A dataset of many part sizes would otherwise grow it without end.
        if o.len() >= OUTLINE_CACHE_LEN {
            o.clear();
        }
        o.insert(key, points.clone())
    });
    points
}

/// Computes the ground truth of `zone` (1-based) for the bodies of `snapshot` as `cam`
/// sees them.
pub fn ground_truth_from(
    scene: &Scene,
    zone_no: usize,
    zone: &Zone,
    cam: &CameraModel,
    snapshot: &Snapshot,
) -> GroundTruth {
    let cam = *cam;
    let surface_z = scene.surface_z_mm(zone);
    let leds = scene.led_centres_mm(zone);
    let proj = |p: [f64; 3]| cam.project(p).unwrap_or([f64::NAN, f64::NAN]);
    let (mut a, mut b) = (proj(leds[0]), proj(leds[1]));
    if b[0] < a[0] {
        std::mem::swap(&mut a, &mut b);
    }
    let scale = (b[0] - a[0]).hypot(b[1] - a[1]) / scene.leds.spacing_mm.0;
    let frame = TrueZoneFrame::of(leds);
    let (w, h) = (cam.width_px as f64, cam.height_px as f64);
    let mut parts = Vec::new();
    for body in &snapshot.bodies {
        // Top-face centroid and the corner direction (shape frame (1, 1)) in the world.
        let (kind, shape, top, rot): (PartKind, Shape, Vec3, Quat) = match body.kind {
            BodyKind::Peg { shape, length_mm } => {
                let top =
                    body.position_mm + body.rotation * Vec3::new(0.0, 0.0, length_mm as f32 / 2.0);
                (PartKind::Peg, shape, top, body.rotation)
            }
            BodyKind::Block { hole, chamfer } => {
                let g = &scene.block_geometry;
                let mouth = Shape::new(hole.class, g.mouth_mm(hole.size_mm, chamfer));
                let c = mouth.centroid_mm();
                let local = Vec3::new(c[0] as f32, c[1] as f32, g.height_mm.0 as f32);
                (
                    PartKind::Hole,
                    mouth,
                    body.position_mm + body.rotation * local,
                    body.rotation,
                )
            }
            // A calibration target is no part: its truth is its own (`calibrate::views`).
            BodyKind::Target { .. } => continue,
        };
        let top_w = arr(top);
        let centroid_px = proj(top_w);
        let corner = arr(top + rot * Vec3::new(1.0, 1.0, 0.0));
        let dir = [corner[0] - top_w[0], corner[1] - top_w[1]];
        let orientation_deg = shape
            .class
            .reduce_orientation_deg(frame.angle_deg(dir) - 45.0);
        let r_px = shape.bounding_radius_mm() * cam.px_per_mm_at(top_w[2]);
        let (cx, cy) = (centroid_px[0], centroid_px[1]);
        if cx + r_px < 0.0 || cy + r_px < 0.0 || cx - r_px > w || cy - r_px > h {
            continue;
        }
        let fully_in_view =
            cx - r_px > 1.0 && cy - r_px > 1.0 && cx + r_px < w - 1.0 && cy + r_px < h - 1.0;
        // The top outline, sampled round the centroid, projected.
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &[x, y] in outline_samples(shape).iter() {
            let local = Vec3::new(x as f32, y as f32, 0.0);
            let q = proj(arr(top + rot * local));
            for i in 0..2 {
                lo[i] = lo[i].min(q[i]);
                hi[i] = hi[i].max(q[i]);
            }
        }
        let clip = |v: f64, max: f64| v.clamp(0.0, max) as u32;
        let bbox_px = [
            clip(lo[0].floor(), w),
            clip(lo[1].floor(), h),
            clip(hi[0].ceil(), w),
            clip(hi[1].ceil(), h),
        ];
        parts.push(PartTruth {
            kind,
            class: shape.class,
            silhouette_size_mm: shape.size_mm,
            centroid_mm: frame.to_zone_mm([top_w[0], top_w[1]]),
            orientation_deg,
            centroid_px,
            top_height_mm: top_w[2] - surface_z,
            fully_in_view,
            bbox_px,
            area_px: shape.area_mm2() * cam.px_per_mm_at(top_w[2]).powi(2),
        });
    }
    GroundTruth {
        zone: zone_no,
        zone_name: zone.name.clone(),
        leds_px: [a, b],
        scale_px_per_mm: scale,
        camera: CameraIntrinsics {
            focal_px: cam.focal_px,
            principal_point_px: cam.principal_point_px,
            image_size_px: [cam.width_px, cam.height_px],
            surface_distance_mm: cam.position_mm[2] - surface_z,
        },
        parts,
    }
}
