//! Beyond the chapter: the sub-pixel boundary of a piece, and the centroid of the area it
//! encloses.
//!
//! A blurred edge moves with the threshold unless the threshold is halfway between the
//! piece's level and its surround *there*, and the surround differs round one part (its
//! own shadow on one side, bright belt on the other). So each traced boundary pixel is
//! moved to where the edge lies against its local levels, along the row or column
//! nearest the boundary's normal: the grey levels are sampled across the edge, the inner and outer levels are taken a
//! few pixels inside and as the lowest level just outside (the part's own shadow when
//! there is one, however thin), smoothed along the boundary against noise, and the edge
//! sits where the profile crosses halfway between them: the edge of a step under any
//! symmetric blur. The area centroid of the polygon of the moved points replaces eq.
//! (1)'s pixel count.

use crate::geometry::polygon_centroid;
use image::GrayImage;

/// How far across the edge the profile reaches either side, px.
const REACH_PX: i32 = 7;
/// The samples at either end of the profile that give the inner and outer levels.
const LEVEL_SAMPLES: i32 = 3;
/// Boundary points either side whose levels are averaged with a point's own.
const LEVEL_SMOOTHING: usize = 5;
/// Boundary points either side that the tangent is taken between.
const TANGENT_SPAN: usize = 3;
/// The area below which the moved points enclose nothing, px² (no edge to speak of).
const MIN_AREA_PX2: f64 = 0.5e-9;

/// The area centroid (px) and area (px²) of the sub-pixel boundary of a piece whose
/// clockwise boundary pixels are `boundary`; `None` when the boundary is too short or
/// the levels give no edge (no contrast).
pub fn subpixel_centroid(frame: &GrayImage, boundary: &[[u32; 2]]) -> Option<([f64; 2], f64)> {
    let n = boundary.len();
    if n < 4 * TANGENT_SPAN {
        return None;
    }
    let (w, h) = (frame.width() as i64, frame.height() as i64);
    let px = frame.as_raw();
    // Every third boundary pixel: neighbours see nearly the same edge, and a third of
    // the profiles cost a third as much.
    let picks: Vec<usize> = (0..n).step_by(3).collect();
    let n = picks.len();
    let all = boundary.len();
    let len = (2 * REACH_PX + 1) as usize;
    let mut normals = Vec::with_capacity(n);
    let mut profiles = vec![0.0f32; n * len];
    let mut inner = vec![0.0f64; n];
    let mut outer = vec![0.0f64; n];
    for (j, &i) in picks.iter().enumerate() {
        let a = boundary[(i + all - TANGENT_SPAN) % all];
        let b = boundary[(i + TANGENT_SPAN) % all];
        let t = [b[0] as f64 - a[0] as f64, b[1] as f64 - a[1] as f64];
        let tl = (t[0] * t[0] + t[1] * t[1]).sqrt();
        // Clockwise on screen (y down): the outward normal is the tangent turned -90°.
        // The profile runs along the row or the column nearest the normal, through pixel
        // centres: a straight edge crosses its halfway level on any line through it at
        // the edge itself, and whole pixels need no interpolation.
        let (nx, ny) = (t[1], -t[0]);
        let axis: [i64; 2] = if tl == 0.0 {
            [0, 0]
        } else if nx.abs() >= ny.abs() {
            [nx.signum() as i64, 0]
        } else {
            [0, ny.signum() as i64]
        };
        normals.push([axis[0] as f64, axis[1] as f64]);
        let prof = &mut profiles[j * len..(j + 1) * len];
        let (bx, by) = (boundary[i][0] as i64, boundary[i][1] as i64);
        let inside =
            |d: i64| (0..w).contains(&(bx + d * axis[0])) && (0..h).contains(&(by + d * axis[1]));
        if inside(-(REACH_PX as i64)) && inside(REACH_PX as i64) {
            for (k, v) in prof.iter_mut().enumerate() {
                let s = k as i64 - REACH_PX as i64;
                *v = px[((by + s * axis[1]) * w + bx + s * axis[0]) as usize] as f32;
            }
        } else {
            for (k, v) in prof.iter_mut().enumerate() {
                let s = k as i64 - REACH_PX as i64;
                let (x, y) = (
                    (bx + s * axis[0]).clamp(0, w - 1),
                    (by + s * axis[1]).clamp(0, h - 1),
                );
                *v = px[(y * w + x) as usize] as f32;
            }
        }
        let m = LEVEL_SAMPLES as usize;
        inner[j] = prof[..m].iter().sum::<f32>() as f64 / m as f64;
        // The nearest surround: the lowest level just outside (a shadow when there is
        // one, however thin), read on the profile smoothed over three samples.
        let mid = REACH_PX as usize;
        outer[j] = (mid..len - 1)
            .map(|k| (prof[k - 1] + prof[k] + prof[k + 1]) / 3.0)
            .fold(f32::INFINITY, f32::min) as f64;
    }
    let smooth = |v: &[f64]| -> Vec<f64> {
        // A running mean over 2k + 1 points round the closed boundary.
        let m = v.len();
        let k = LEVEL_SMOOTHING.min((m - 1) / 2);
        let mut acc: f64 = (0..=2 * k).map(|d| v[(m + d - k) % m]).sum();
        let mut out = Vec::with_capacity(m);
        for i in 0..m {
            out.push(acc / (2 * k + 1) as f64);
            acc += v[(i + k + 1) % m] - v[(i + m - k) % m];
        }
        out
    };
    let (inner, outer) = (smooth(&inner), smooth(&outer));
    let mut pts = Vec::with_capacity(n);
    for (j, &i) in picks.iter().enumerate() {
        let c = [boundary[i][0] as f64 + 0.5, boundary[i][1] as f64 + 0.5];
        let nrm = normals[j];
        let level = 0.5 * (inner[j] + outer[j]);
        let prof = &profiles[j * len..(j + 1) * len];
        let lv = level as f32;
        // The first crossing of the halfway level outward from well inside the edge.
        let start = (REACH_PX - 4).max(1) as usize;
        let crossing = (start..len).find(|&k| prof[k] < lv && prof[k - 1] >= lv);
        match crossing {
            Some(k) if inner[j] - outer[j] >= 1.0 && nrm != [0.0, 0.0] => {
                let f = ((prof[k - 1] - lv) / (prof[k - 1] - prof[k])) as f64;
                let s0 = (k - 1) as f64 + f - REACH_PX as f64;
                pts.push([c[0] + s0 * nrm[0], c[1] + s0 * nrm[1]]);
            }
            _ => pts.push(c),
        }
    }
    polygon_centroid(&pts, MIN_AREA_PX2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blurred_square_with_a_shadow_on_one_side_keeps_its_centroid() {
        // A 40 px square at [30, 70) x [30, 70), level 160, on a belt of 60 with a dark
        // shadow (25) along its right side, blurred by a 3-px box.
        let sharp = |x: f64, y: f64| {
            if (30.0..70.0).contains(&x) && (30.0..70.0).contains(&y) {
                160.0
            } else if (70.0..76.0).contains(&x) && (34.0..76.0).contains(&y) {
                25.0
            } else {
                60.0
            }
        };
        let img = GrayImage::from_fn(100, 100, |x, y| {
            let mut s = 0.0f64;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    s += sharp(x as f64 + 0.5 + dx as f64, y as f64 + 0.5 + dy as f64);
                }
            }
            image::Luma([(s / 9.0).round() as u8])
        });
        let blob = crate::vision::search::find_blobs(&img, 110)
            .into_iter()
            .max_by_key(|b| b.area_px)
            .unwrap();
        let (c, a) = subpixel_centroid(&img, &blob.boundary).unwrap();
        assert!(
            (c[0] - 50.0).abs() < 0.08 && (c[1] - 50.0).abs() < 0.08,
            "{c:?}"
        );
        assert!((a - 1600.0).abs() < 40.0, "{a}");
    }
}
