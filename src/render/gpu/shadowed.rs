//! Where the key light's shadows can fall on the surfaces that only receive them.
//!
//! The table's, belt's and rails' tops and the LEDs (the vertices before
//! [`Mesh::shadow_start`]) cast no shadow, so a pixel of theirs is darkened only where a
//! caster lies between it and the light. The lit pass draws them with the shadow lookup
//! inside the screen rectangles this module gives, then once more without it at a depth
//! test of less, which leaves the pixels drawn first and fills the rest. Outside the
//! rectangles every one of the lookup's four texels holds no caster, the comparison
//! passes for each, and the lookup returns the 1 that the pipeline without it uses: a
//! default zone-1 frame costs lavapipe about 5% fewer instructions (README, Measured).
//!
//! Those surfaces are horizontal faces ([`Mesh::receiving_faces`]: the parts of each top
//! that the camera can see). On a face at height `z` a caster's shadow lies in the
//! caster's bounding box, cut at `z` and swept away from the light down to `z`: a
//! rectangle of the plane, the box's footprint moved between the shifts of its lowest
//! and highest points above `z`. The box is grown first by what the lookup reaches
//! beyond the point it shades: the normal offset it looks up from ([`NORMAL_OFFSET_MM`])
//! and two shadow-map texels (the bilinear comparison's 2x2 texels round the point, and
//! one for the rasterisation of the casters' edges). That rectangle, cut to the face and
//! projected by the camera's pinhole (the lit pass's own projection), bounds the pixels.

use super::super::mesh::Mesh;
use super::windows::Rect;
use glam::{Mat4, Vec3, Vec4};
use std::ops::Range;

/// How far the lit shader moves a point along its normal before it looks the shadow up
/// (`key_visibility` in `shaders/lit.wgsl`), mm.
pub(super) const NORMAL_OFFSET_MM: f32 = 0.3;

/// Extra room on every side of each rectangle, px: the rasteriser's rounding of where the
/// grown box's edges fall.
const EDGE_PX: f32 = 2.0;

/// The rectangles of a `(w, h)` px frame seen through `view_proj` outside which no
/// caster's shadow reaches a receiving face, for the light towards `toward_light` (unit)
/// and a shadow map of `texel_mm` texels. The whole frame when the light is too low for
/// the sweep to be bounded (at or below 1 degree) or a corner lies behind the camera.
pub(super) fn shadow_rects(
    mesh: &Mesh,
    view_proj: Mat4,
    (w, h): (u32, u32),
    toward_light: Vec3,
    texel_mm: f32,
) -> Vec<Rect> {
    let whole = vec![Rect {
        x: 0,
        y: 0,
        x1: w,
        y1: h,
    }];
    if toward_light.z < 1f32.to_radians().sin() {
        return whole;
    }
    let grow = Vec3::splat(NORMAL_OFFSET_MM + 2.0 * texel_mm);
    // Moving a point down by 1 mm away from the light moves it this much across.
    let across = Vec3::new(toward_light.x, toward_light.y, 0.0) / toward_light.z;
    let mut rects = Vec::new();
    for group in &mesh.caster_groups {
        let Some((lo, hi)) = bounds(mesh, group.clone()) else {
            continue;
        };
        let (lo, hi) = (lo - grow, hi + grow);
        for face in &mesh.receiving_faces {
            let z = face.z_mm;
            if hi.z <= z {
                continue;
            }
            // The footprint moved by the shifts of the box's lowest and highest points
            // above the face.
            let (near, far) = (across * (lo.z.max(z) - z), across * (hi.z - z));
            let x0 = (lo.x - near.x).min(lo.x - far.x).max(face.lo_mm[0]);
            let x1 = (hi.x - near.x).max(hi.x - far.x).min(face.hi_mm[0]);
            let y0 = (lo.y - near.y).min(lo.y - far.y).max(face.lo_mm[1]);
            let y1 = (hi.y - near.y).max(hi.y - far.y).min(face.hi_mm[1]);
            if x0 >= x1 || y0 >= y1 {
                continue;
            }
            let mut px_lo = [f32::INFINITY; 2];
            let mut px_hi = [f32::NEG_INFINITY; 2];
            for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
                let clip = view_proj * Vec4::new(x, y, z, 1.0);
                if clip.w <= 1e-3 {
                    return whole;
                }
                let px = [
                    (clip.x / clip.w + 1.0) * 0.5 * w as f32,
                    (1.0 - clip.y / clip.w) * 0.5 * h as f32,
                ];
                px_lo = [px_lo[0].min(px[0]), px_lo[1].min(px[1])];
                px_hi = [px_hi[0].max(px[0]), px_hi[1].max(px[1])];
            }
            let clamp = |v: f32, n: u32| v.clamp(0.0, n as f32) as u32;
            let r = Rect {
                x: clamp((px_lo[0] - EDGE_PX).floor(), w),
                y: clamp((px_lo[1] - EDGE_PX).floor(), h),
                x1: clamp((px_hi[0] + EDGE_PX).ceil(), w),
                y1: clamp((px_hi[1] + EDGE_PX).ceil(), h),
            };
            if r.x < r.x1 && r.y < r.y1 {
                rects.push(r);
            }
        }
    }
    merged(rects)
}

/// The bounding box of the vertices `range` of `mesh`, or `None` when it is empty.
fn bounds(mesh: &Mesh, range: Range<usize>) -> Option<(Vec3, Vec3)> {
    let vs = mesh.vertices.get(range)?;
    let first = Vec3::from(vs.first()?.position);
    Some(vs.iter().fold((first, first), |(lo, hi), v| {
        let p = Vec3::from(v.position);
        (lo.min(p), hi.max(p))
    }))
}

/// `rects` with every pair whose bounding rectangle is no larger than the two together
/// replaced by it, until none is left: fewer draws, and no pixel drawn twice where two
/// overlap much.
fn merged(mut rects: Vec<Rect>) -> Vec<Rect> {
    let area = |r: &Rect| u64::from(r.x1 - r.x) * u64::from(r.y1 - r.y);
    let union = |a: &Rect, b: &Rect| Rect {
        x: a.x.min(b.x),
        y: a.y.min(b.y),
        x1: a.x1.max(b.x1),
        y1: a.y1.max(b.y1),
    };
    'again: loop {
        for i in 0..rects.len() {
            for j in i + 1..rects.len() {
                let u = union(&rects[i], &rects[j]);
                if area(&u) <= area(&rects[i]) + area(&rects[j]) {
                    rects[i] = u;
                    rects.swap_remove(j);
                    continue 'again;
                }
            }
        }
        return rects;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangles_that_overlap_enough_are_merged_and_apart_ones_kept() {
        let r = |x, y, x1, y1| Rect { x, y, x1, y1 };
        // Nested: the outer one.
        assert_eq!(
            merged(vec![r(0, 0, 10, 10), r(2, 2, 5, 5)]),
            vec![r(0, 0, 10, 10)]
        );
        // Side by side: their union is their sum.
        assert_eq!(
            merged(vec![r(0, 0, 10, 10), r(10, 0, 20, 10)]),
            vec![r(0, 0, 20, 10)]
        );
        // Diagonal neighbours: the union would add two empty quarters.
        let apart = vec![r(0, 0, 10, 10), r(10, 10, 20, 20)];
        assert_eq!(merged(apart.clone()), apart);
    }

    /// A 10 mm cube standing on a face at z = 0, a straight-down orthographic view of 1 px
    /// a mm (x right, y up the world, down the image: pixel (50, 50) at the origin).
    fn cube_on(face_z: f32) -> (Mesh, Mat4) {
        let mut mesh = Mesh::default();
        for i in 0..8 {
            let c = |bit| if i & bit == 0 { 0.0 } else { 10.0 };
            mesh.vertices.push(crate::render::mesh::Vertex {
                position: [c(1), c(2), c(4)],
                normal: [0.0, 0.0, 1.0],
                tangent: [1.0, 0.0, 0.0],
                material: 0,
                velocity_x_mm_s: 0.0,
            });
        }
        mesh.caster_groups.push(0..8);
        mesh.receiving_faces
            .push(crate::render::mesh::ReceivingFace {
                lo_mm: [-50.0, -50.0],
                hi_mm: [50.0, 50.0],
                z_mm: face_z,
            });
        let view =
            glam::camera::rh::proj::directx::orthographic(-50.0, 50.0, -50.0, 50.0, -100.0, 100.0);
        (mesh, view)
    }

    #[test]
    fn a_cubes_shadow_falls_in_its_rectangle_away_from_the_light_and_only_there() {
        let grow = NORMAL_OFFSET_MM + 2.0 * 0.5;
        let margin = (grow + EDGE_PX).ceil() as u32 + 1;
        // The light at 45 degrees from -x: the shadow of the cube on z = 0 is
        // x in [0, 20] mm, y in [0, 10] mm: pixels x 50..70, y 40..50.
        let (mesh, view) = cube_on(0.0);
        let l = Vec3::new(-1.0, 0.0, 1.0).normalize();
        let rects = shadow_rects(&mesh, view, (100, 100), l, 0.5);
        assert_eq!(rects.len(), 1, "{rects:?}");
        let r = rects[0];
        assert!(r.x <= 50 && r.x1 >= 70 && r.y <= 40 && r.y1 >= 50, "{r:?}");
        assert!(r.x + margin >= 50 && r.x1 <= 70 + 2 * margin, "{r:?}");
        assert!(r.y + margin >= 40 && r.y1 <= 50 + margin, "{r:?}");
        // From +y the shadow goes towards -y: y in [-10, 10] mm, pixels 40..60.
        let l = Vec3::new(0.0, 1.0, 1.0).normalize();
        let r = shadow_rects(&mesh, view, (100, 100), l, 0.5)[0];
        assert!(r.x <= 50 && r.x1 >= 60 && r.y <= 40 && r.y1 >= 60, "{r:?}");
        assert!(r.y1 <= 60 + 2 * margin && r.x1 <= 60 + margin, "{r:?}");
        // On a face at half the cube's height, only its upper half's shadow: x to 15 mm.
        let (mesh, view) = cube_on(5.0);
        let l = Vec3::new(-1.0, 0.0, 1.0).normalize();
        let r = shadow_rects(&mesh, view, (100, 100), l, 0.5)[0];
        assert!(r.x1 >= 65 && r.x1 <= 65 + 2 * margin, "{r:?}");
        // Nothing on a face above the cube, and the whole frame for a grazing light.
        let (mesh, view) = cube_on(12.0);
        assert!(shadow_rects(&mesh, view, (100, 100), l, 0.5).is_empty());
        let grazing = Vec3::new(-1.0, 0.0, 0.01).normalize();
        assert_eq!(
            shadow_rects(&mesh, view, (100, 100), grazing, 0.5),
            vec![r_whole()]
        );
    }

    fn r_whole() -> Rect {
        Rect {
            x: 0,
            y: 0,
            x1: 100,
            y1: 100,
        }
    }
}
