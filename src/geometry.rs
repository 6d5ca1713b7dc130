//! Plane geometry on plain points (`[x, y]`), shared by the stages that measure outlines:
//! the vision stage's sub-pixel boundaries, the dataset's COCO polygons, the scene's
//! outlines. A leaf like [`crate::shape`]: it imports nothing of the crate.

/// The area centroid and the area of a simple polygon, or `None` when its area is below
/// `min_area` (a degenerate polygon has no centroid; each caller knows what to do then).
///
/// The shoelace sums run about the first vertex, not the origin: image and world points
/// lie far from the origin, and the products of large coordinates would lose the bits the
/// small area is made of. Either winding; the area is positive.
pub fn polygon_centroid(pts: &[[f64; 2]], min_area: f64) -> Option<([f64; 2], f64)> {
    let o = *pts.first()?;
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for k in 0..pts.len() {
        let p = [pts[k][0] - o[0], pts[k][1] - o[1]];
        let q = pts[(k + 1) % pts.len()];
        let q = [q[0] - o[0], q[1] - o[1]];
        let cross = p[0] * q[1] - q[0] * p[1];
        a += cross;
        cx += (p[0] + q[0]) * cross;
        cy += (p[1] + q[1]) * cross;
    }
    let area = (a / 2.0).abs();
    if area < min_area {
        return None;
    }
    Some(([o[0] + cx / (3.0 * a), o[1] + cy / (3.0 * a)], area))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
        (a[0] - b[0]).abs() < tol && (a[1] - b[1]).abs() < tol
    }

    #[test]
    fn a_triangles_centroid_is_its_vertex_mean() {
        let t = [[2.0, 1.0], [8.0, 1.0], [2.0, 5.0]];
        let (c, area) = polygon_centroid(&t, 1e-12).unwrap();
        assert!(close(c, [4.0, 7.0 / 3.0], 1e-12), "{c:?}");
        assert!((area - 12.0).abs() < 1e-12, "{area}");
        // The other winding gives the same centroid and a positive area.
        let r = [t[2], t[1], t[0]];
        let (c2, area2) = polygon_centroid(&r, 1e-12).unwrap();
        assert!(close(c2, c, 1e-12) && (area2 - area).abs() < 1e-12);
    }

    #[test]
    fn an_l_shape_far_from_the_origin_keeps_its_centroid() {
        // Two rectangles, 4 x 2 and 2 x 2 on top of its left end: by parts, area 12,
        // centroid the area-weighted mean of (2, 1) and (1, 3).
        let (x0, y0) = (1.0e7, -3.0e7);
        let l = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 4.0],
            [0.0, 4.0],
        ]
        .map(|p| [p[0] + x0, p[1] + y0]);
        let (c, area) = polygon_centroid(&l, 1e-12).unwrap();
        let expect = [
            (8.0 * 2.0 + 4.0 * 1.0) / 12.0,
            (8.0 * 1.0 + 4.0 * 3.0) / 12.0,
        ];
        assert!(close(c, [expect[0] + x0, expect[1] + y0], 1e-8), "{c:?}");
        assert!((area - 12.0).abs() < 1e-6, "{area}");
    }

    #[test]
    fn a_regular_polygon_is_centred_with_its_known_area() {
        let (n, r, centre) = (12, 3.0, [400.5, 250.25]);
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64 + 0.1;
                [centre[0] + r * t.cos(), centre[1] + r * t.sin()]
            })
            .collect();
        let (c, area) = polygon_centroid(&pts, 1e-12).unwrap();
        let expect = 0.5 * n as f64 * r * r * (std::f64::consts::TAU / n as f64).sin();
        assert!(close(c, centre, 1e-10), "{c:?}");
        assert!((area - expect).abs() < 1e-10, "{area} vs {expect}");
    }

    #[test]
    fn degenerate_polygons_have_no_centroid() {
        assert_eq!(polygon_centroid(&[], 1e-12), None);
        assert_eq!(polygon_centroid(&[[1.0, 2.0]], 1e-12), None);
        assert_eq!(
            polygon_centroid(&[[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]], 1e-12),
            None
        );
        // Below the caller's smallest area: none; above it: one.
        let tiny = [[0.0, 0.0], [1e-3, 0.0], [0.0, 1e-3]];
        assert_eq!(polygon_centroid(&tiny, 1e-6), None);
        assert!(polygon_centroid(&tiny, 4e-7).is_some());
    }
}
