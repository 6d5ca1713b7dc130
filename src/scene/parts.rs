//! Plain geometry of the parts, shared by physics (colliders) and render (meshes).
//!
//! A hole is cut into a block as a set of convex pieces: for each edge of the hole's
//! outline polygon, the region of the block square inside the wedge from the hole centre
//! through the edge's ends and outside the edge, with the chamfer above it where there is
//! one. Every such region is an intersection of half-spaces, hence convex, which is what
//! the physics engine needs: trimesh rims gave false penetrations at 0.1 mm clearance
//! (see `docs/engine-facts.md`).

use super::{Block, BlockGeometry, Scene};
use crate::shape::{Class, Shape};
use std::f64::consts::PI;

/// A 2D point, mm.
pub type P2 = [f64; 2];
/// A 3D point, mm.
pub type P3 = [f64; 3];

/// Whether an outline polygon lies inside or around the true outline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    /// Vertices on the outline, edges inside it (a peg never grows).
    Inscribed,
    /// Edges tangent to the outline, vertices outside (a hole never shrinks).
    Circumscribed,
}

/// The outline of `shape` as a convex counter-clockwise polygon in the shape frame, with
/// `sectors` edges per full turn of a round part.
pub fn outline_polygon(shape: &Shape, sectors: u32, fit: Fit) -> Vec<P2> {
    let h = shape.size_mm / 2.0;
    let n = sectors.max(8) as usize;
    let arc = |centre: P2, r: f64, a0: f64, a1: f64, m: usize, out: &mut Vec<P2>| {
        let step = (a1 - a0) / m as f64;
        let at = |a: f64, rr: f64| [centre[0] + rr * a.cos(), centre[1] + rr * a.sin()];
        match fit {
            Fit::Inscribed => (0..=m).for_each(|k| out.push(at(a0 + k as f64 * step, r))),
            Fit::Circumscribed => {
                let rr = r / (step / 2.0).cos();
                (0..m).for_each(|k| out.push(at(a0 + (k as f64 + 0.5) * step, rr)));
            }
        }
    };
    let mut out = Vec::new();
    match shape.class {
        Class::Circle => {
            let step = 2.0 * PI / n as f64;
            match fit {
                Fit::Inscribed => arc([0.0, 0.0], h, 0.0, 2.0 * PI - step, n - 1, &mut out),
                Fit::Circumscribed => arc([0.0, 0.0], h, 0.0, 2.0 * PI, n, &mut out),
            }
        }
        Class::Square => out.extend([[-h, -h], [h, -h], [h, h], [-h, h]]),
        Class::RadiusedSquare => {
            let r = shape.corner_radius_mm();
            let c = h - r;
            out.push([-h, -h]);
            out.push([h, -h]);
            if fit == Fit::Circumscribed {
                out.push([h, c]);
            }
            arc([c, c], r, 0.0, PI / 2.0, (n / 4).max(2), &mut out);
            if fit == Fit::Circumscribed {
                out.push([c, h]);
            }
            out.push([-h, h]);
        }
    }
    dedup(out)
}

fn dedup(mut pts: Vec<P2>) -> Vec<P2> {
    pts.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9);
    while pts.len() > 1 {
        let (f, l) = (pts[0], pts[pts.len() - 1]);
        if (f[0] - l[0]).hypot(f[1] - l[1]) < 1e-9 {
            pts.pop();
        } else {
            break;
        }
    }
    pts
}

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// Grows a convex counter-clockwise polygon by `d` mm along each edge's outward normal.
pub fn offset_polygon(poly: &[P2], d: f64) -> Vec<P2> {
    let n = poly.len();
    let normal = |i: usize| {
        let e = sub(poly[(i + 1) % n], poly[i]);
        let l = e[0].hypot(e[1]).max(1e-12);
        [e[1] / l, -e[0] / l]
    };
    (0..n)
        .map(|i| {
            let (a, b) = (normal((i + n - 1) % n), normal(i));
            // Vertex of the two offset lines: p + d (a + b) / (1 + a.b).
            let k = 1.0 + a[0] * b[0] + a[1] * b[1];
            let p = poly[i];
            if k < 1e-6 {
                [p[0] + d * b[0], p[1] + d * b[1]]
            } else {
                [p[0] + d * (a[0] + b[0]) / k, p[1] + d * (a[1] + b[1]) / k]
            }
        })
        .collect()
}

/// Clips a convex polygon to the half-plane `n . p <= c`.
fn clip(poly: &[P2], n: P2, c: f64) -> Vec<P2> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    let side = |p: P2| n[0] * p[0] + n[1] * p[1] - c;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let (sp, sq) = (side(p), side(q));
        if sp <= 0.0 {
            out.push(p);
        }
        if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
            let t = sp / (sp - sq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
    dedup(out)
}

/// The part of the block square (half-side `half`) in the wedge from the origin through
/// `a` and `b` (counter-clockwise) and outside the edge `a -> b`.
fn wedge_piece(half: f64, a: P2, b: P2) -> Vec<P2> {
    let square = vec![[-half, -half], [half, -half], [half, half], [-half, half]];
    // cross(a, q) >= 0  <=>  (a.y, -a.x) . q <= 0
    let p = clip(&square, [a[1], -a[0]], 0.0);
    // cross(q, b) >= 0  <=>  (-b.y, b.x) . q <= 0
    let p = clip(&p, [-b[1], b[0]], 0.0);
    // Outside the edge: cross(b - a, q - a) <= 0.
    let e = sub(b, a);
    clip(&p, [-e[1], e[0]], -e[1] * a[0] + e[0] * a[1])
}

/// A female block as plain geometry, in the block frame (origin at the centre of the
/// bottom face, z up, x and y along the sides and the hole shape's axes).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockParts {
    /// Convex pieces, each as the points of its convex hull, mm.
    pub pieces: Vec<Vec<P3>>,
    /// The hole outline below the chamfer (counter-clockwise), mm.
    pub hole: Vec<P2>,
    /// The hole outline at the block top (the chamfer mouth, or `hole`), mm.
    pub mouth: Vec<P2>,
    /// Height of the hole floor, mm.
    pub floor_z_mm: f64,
    /// Height where the chamfer starts (the block top without one), mm.
    pub chamfer_z_mm: f64,
    /// Height of the block top, mm.
    pub top_z_mm: f64,
    /// Half the block side, mm.
    pub half_side_mm: f64,
    /// Top-face polygons around the mouth (convex, counter-clockwise), mm.
    pub top_faces: Vec<Vec<P2>>,
}

/// The convex decomposition and outlines of `block` in `scene`.
pub fn block_parts(scene: &Scene, block: &Block) -> BlockParts {
    block_parts_of(
        &scene.block_geometry,
        &scene.hole_shape(block),
        block.chamfer,
    )
}

/// The convex decomposition and outlines of a block of geometry `g` with a hole of
/// `hole_shape` (clearance included), chamfered or not.
pub fn block_parts_of(g: &BlockGeometry, hole_shape: &Shape, chamfer: bool) -> BlockParts {
    let hole = outline_polygon(hole_shape, g.round_sectors, Fit::Circumscribed);
    let top = g.height_mm.0;
    let floor = top - g.hole_depth_mm.0;
    let (chamfer_z, mouth) = if chamfer {
        (
            top - g.chamfer_depth_mm(),
            offset_polygon(&hole, g.chamfer_width_mm.0),
        )
    } else {
        (top, hole.clone())
    };
    let half = g.side_mm.0 / 2.0;
    let mut pieces = vec![
        [[-half, -half], [half, -half], [half, half], [-half, half]]
            .iter()
            .flat_map(|p| [[p[0], p[1], 0.0], [p[0], p[1], floor]])
            .collect::<Vec<_>>(),
    ];
    let mut top_faces = Vec::new();
    let n = hole.len();
    for i in 0..n {
        let (a, b) = (hole[i], hole[(i + 1) % n]);
        let wall = wedge_piece(half, a, b);
        let lift = |poly: &[P2], z: f64| poly.iter().map(|p| [p[0], p[1], z]).collect::<Vec<_>>();
        if chamfer {
            let (ma, mb) = (mouth[i], mouth[(i + 1) % n]);
            let upper = wedge_piece(half, ma, mb);
            // The wall and the chamfer above it in one piece: the material outside both
            // the wall's plane and the chamfer's is convex. As two pieces, the wall's top
            // face at the chamfer's foot lay inside the material, and a peg sliding off
            // the chamfer caught on that ledge (a radiused square stalled there and
            // searched; a square's corner rode on two pieces' contacts down the hole).
            let mut piece = lift(&wall, floor);
            piece.extend(lift(&wall, chamfer_z));
            piece.extend(lift(&upper, top));
            pieces.push(piece);
            top_faces.push(upper);
        } else {
            let mut wall_piece = lift(&wall, floor);
            wall_piece.extend(lift(&wall, top));
            pieces.push(wall_piece);
            top_faces.push(wall);
        }
    }
    pieces.retain(|p| p.len() >= 4);
    top_faces.retain(|p| p.len() >= 3);
    BlockParts {
        pieces,
        hole,
        mouth,
        floor_z_mm: floor,
        chamfer_z_mm: chamfer_z,
        top_z_mm: top,
        half_side_mm: half,
        top_faces,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::polygon_centroid;

    fn cross(a: P2, b: P2) -> f64 {
        a[0] * b[1] - a[1] * b[0]
    }

    fn area(poly: &[P2]) -> f64 {
        (0..poly.len())
            .map(|i| cross(poly[i], poly[(i + 1) % poly.len()]))
            .sum::<f64>()
            / 2.0
    }

    #[test]
    fn circumscribed_outline_contains_the_shape_and_inscribed_lies_inside() {
        for class in Class::ALL {
            let s = Shape::new(class, 25.1);
            let outer = outline_polygon(&s, 32, Fit::Circumscribed);
            let inner = outline_polygon(&s, 32, Fit::Inscribed);
            assert!(area(&outer) >= s.area_mm2() - 1e-6, "{class}");
            assert!(area(&inner) <= s.area_mm2() + 1e-6, "{class}");
            assert!(area(&outer) - s.area_mm2() < 0.01 * s.area_mm2(), "{class}");
            for p in &inner {
                assert!(s.signed_distance_mm(*p) < 1e-9, "{class} {p:?}");
            }
        }
    }

    #[test]
    fn block_pieces_cover_the_block_top_minus_the_mouth() {
        let scene = Scene::default();
        for block in &scene.blocks {
            let parts = block_parts(&scene, block);
            let faces: f64 = parts.top_faces.iter().map(|f| area(f)).sum();
            let side = scene.block_geometry.side_mm.0;
            let expect = side * side - area(&parts.mouth);
            assert!((faces - expect).abs() < 1e-6, "{faces} vs {expect}");
        }
    }

    #[test]
    fn polygon_centroid_matches_the_shape_centroid() {
        let s = Shape::new(Class::RadiusedSquare, 25.0);
        let (c, _) = polygon_centroid(&outline_polygon(&s, 256, Fit::Inscribed), 1.0).unwrap();
        let g = s.centroid_mm();
        assert!(
            (c[0] - g[0]).abs() < 0.01 && (c[1] - g[1]).abs() < 0.01,
            "{c:?} {g:?}"
        );
    }
}
