//! Where the parts of a rendered frame go: pegs on the belt or blocks on the table, apart,
//! in view and clear of the LEDs.

use super::distance;
use crate::render::CameraModel;
use crate::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use crate::scene::{Scene, Surface};
use crate::shape::Shape;
use glam::{Quat, Vec3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

/// Places the parts of a rendered frame: pegs standing on the belt (zone 1) or female
/// blocks on the table (zone 2), apart, fully in the camera's view and clear of the LEDs.
pub(super) fn place_bodies(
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
