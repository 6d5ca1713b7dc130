//! Step 6.3.7: the boundary object function (BOF), the distance from the centroid to the
//! perimeter (eq. 4) as a function of the angle.
//!
//! The traced boundary is taken as a closed polygon through its pixel centres, and the
//! distance is read where the ray from the centroid at each sample angle crosses it, in
//! one pass over the polygon's edges (O(N + samples)). Boundary pixel centres lie half a
//! pixel inside the edge on average, so half a pixel is added back: without it the
//! normalised BOF of a small part would differ from that of a large one.
//!
//! The BOF proper has 180 samples, 2 degrees apart, starting at the piece's orientation
//! (rotation invariance) and normalised by its maximum (scale invariance, 7.1).

use std::f64::consts::TAU;

/// The number of BOF samples of the CFD&POSE vector (6.3.9).
pub const BOF_LEN: usize = 180;

/// Half a pixel: how far inside the edge a boundary pixel's centre lies on average.
const EDGE_OFFSET_PX: f64 = 0.5;

/// Samples of the radial profile that orientation and BOF are read from (every degree:
/// fine enough that reading the 2-degree BOF from it by interpolation loses nothing
/// measurable).
pub const PROFILE_SAMPLES: usize = 360;

/// Centroid-to-boundary distance at evenly spaced angles from image +x (angle 0).
#[derive(Clone, Debug, PartialEq)]
pub struct RadialProfile {
    /// Distance per sample, px; sample k lies at k * 360 / len degrees from image +x
    /// towards image +y.
    pub radius_px: Vec<f64>,
}

/// The unit vectors of the profile's sample directions, computed once.
static DIRECTIONS: std::sync::LazyLock<Vec<[f64; 2]>> =
    std::sync::LazyLock::new(|| directions(PROFILE_SAMPLES));

/// The unit vectors of `n` evenly spaced directions from image +x: the shared table when
/// `n` is [`PROFILE_SAMPLES`], computed otherwise.
pub(crate) fn unit_directions(n: usize) -> std::borrow::Cow<'static, [[f64; 2]]> {
    if n == PROFILE_SAMPLES {
        std::borrow::Cow::Borrowed(&DIRECTIONS[..])
    } else {
        std::borrow::Cow::Owned(directions(n))
    }
}

fn directions(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|m| {
            let (s, c) = (m as f64 * TAU / n as f64).sin_cos();
            [c, s]
        })
        .collect()
}

impl RadialProfile {
    /// Samples the boundary polygon at `samples` angles round the circle.
    pub fn of(boundary: &[[u32; 2]], centroid_px: [f64; 2], samples: usize) -> Self {
        let n = samples.max(1);
        let dirs = unit_directions(n);
        let mut radius = vec![f64::NAN; n];
        let pts: Vec<[f64; 2]> = boundary
            .iter()
            .map(|&[x, y]| {
                [
                    x as f64 + 0.5 - centroid_px[0],
                    y as f64 + 0.5 - centroid_px[1],
                ]
            })
            .collect();
        if pts.len() >= 2 {
            let mut a = pts[pts.len() - 1];
            let mut ka = sector_of(a, n);
            for &b in &pts {
                let (kb, turn) = walk_sector(ka, a, b, &dirs);
                cast_edge(a, b, ka, turn, &dirs, &mut radius);
                (a, ka) = (b, kb);
            }
        }
        fill_gaps(&mut radius, &pts);
        for r in &mut radius {
            *r += EDGE_OFFSET_PX;
        }
        RadialProfile { radius_px: radius }
    }

    /// The angle between samples, radians.
    pub fn step_rad(&self) -> f64 {
        TAU / self.radius_px.len() as f64
    }

    /// The distance at any angle, interpolated linearly between samples.
    pub fn at(&self, angle_rad: f64) -> f64 {
        let n = self.radius_px.len();
        let t = angle_rad.rem_euclid(TAU) / self.step_rad();
        let i = t.floor() as usize % n;
        let f = t - t.floor();
        self.radius_px[i] * (1.0 - f) + self.radius_px[(i + 1) % n] * f
    }
}

/// The sector of a point: the sample k whose ray it lies on or past, short of ray k + 1.
fn sector_of(p: [f64; 2], n: usize) -> usize {
    let t = p[1].atan2(p[0]);
    let t = if t < 0.0 { t + TAU } else { t };
    ((t / (TAU / n as f64)) as usize).min(n - 1)
}

/// z of the cross product d x p: positive when p lies counter-clockwise of d (towards
/// image +y from +x), within half a turn.
#[inline(always)]
fn cross(d: [f64; 2], p: [f64; 2]) -> f64 {
    d[0] * p[1] - d[1] * p[0]
}

/// The sector of `b`, walked to from `a`'s sector `ka` one ray at a time, and the signed
/// number of rays crossed on the way (positive counter-clockwise). Boundary points a
/// pixel apart turn by a ray or two round a piece's centroid, so a few signs of cross
/// products replace an arctangent per point.
fn walk_sector(ka: usize, a: [f64; 2], b: [f64; 2], dirs: &[[f64; 2]]) -> (usize, i64) {
    let n = dirs.len();
    let (mut k, mut turn) = (ka, 0i64);
    if b == [0.0, 0.0] {
        return (k, 0);
    }
    // Close to the centroid (a notch that reaches in) one step can turn by a quarter or
    // more: there the sector is taken from the angle, and the turn the shorter way round.
    if cross(a, b).abs() >= 0.5 * (dot(a, a) * dot(b, b)).sqrt() || dot(a, b) <= 0.0 {
        let kb = sector_of(b, n);
        let mut d = kb as i64 - ka as i64;
        if d > n as i64 / 2 {
            d -= n as i64;
        } else if d < -(n as i64 / 2) {
            d += n as i64;
        }
        return (kb, d);
    }
    if cross(a, b) >= 0.0 {
        // Forward while b lies on or past the next ray.
        let mut next = if k + 1 == n { 0 } else { k + 1 };
        while cross(dirs[next], b) >= 0.0 && dot(dirs[next], b) > 0.0 && turn < n as i64 {
            (k, turn) = (next, turn + 1);
            next = if k + 1 == n { 0 } else { k + 1 };
        }
    } else {
        // Back while b lies short of this sector's ray.
        while !(cross(dirs[k], b) >= 0.0 && dot(dirs[k], b) > 0.0) && -turn < n as i64 {
            (k, turn) = (if k == 0 { n - 1 } else { k - 1 }, turn - 1);
        }
    }
    (k, turn)
}

fn dot(d: [f64; 2], p: [f64; 2]) -> f64 {
    d[0] * p[0] + d[1] * p[1]
}

/// Intersects the rays that the edge a-b spans (from `a`'s sector `ka`, `turn` rays on,
/// both ends included when a point lies on a ray) with that edge, and keeps the
/// outermost crossing per ray.
fn cast_edge(
    a: [f64; 2],
    b: [f64; 2],
    ka: usize,
    turn: i64,
    dirs: &[[f64; 2]],
    radius: &mut [f64],
) {
    let n = dirs.len();
    let on = |k: usize, p: [f64; 2]| cross(dirs[k], p) == 0.0 && dot(dirs[k], p) > 0.0;
    // The rays crossed, as the first one's index and a count.
    let (first, count) = if turn >= 0 {
        let skip = usize::from(!on(ka, a));
        ((ka + skip) % n, turn + 1 - skip as i64)
    } else {
        let kb = (ka + n - ((-turn) as usize % n)) % n;
        let skip = usize::from(!on(kb, b));
        ((kb + skip) % n, -turn + 1 - skip as i64)
    };
    let e = [b[0] - a[0], b[1] - a[1]];
    let num = a[0] * e[1] - a[1] * e[0];
    let mut k = first;
    for _ in 0..count.max(0) {
        let [c, s] = dirs[k];
        let den = c * e[1] - s * e[0];
        if den.abs() > 1e-12 {
            let r = num / den;
            let slot = &mut radius[k];
            if r > 0.0 && (slot.is_nan() || r > *slot) {
                *slot = r;
            }
        }
        k = if k + 1 == n { 0 } else { k + 1 };
    }
}

/// Samples that no edge covered (degenerate blobs): the nearest covered neighbour, or the
/// mean boundary distance when nothing was covered.
fn fill_gaps(radius: &mut [f64], pts: &[[f64; 2]]) {
    if radius.iter().all(|r| r.is_nan()) {
        let mean = if pts.is_empty() {
            0.0
        } else {
            pts.iter().map(|p| p[0].hypot(p[1])).sum::<f64>() / pts.len() as f64
        };
        radius.iter_mut().for_each(|r| *r = mean);
        return;
    }
    let n = radius.len();
    for i in 0..n {
        if radius[i].is_nan() {
            let found = (1..n).find_map(|d| {
                [radius[(i + d) % n], radius[(i + n - d % n) % n]]
                    .into_iter()
                    .find(|r| !r.is_nan())
            });
            radius[i] = found.unwrap_or(0.0);
        }
    }
}

/// The BOF: 180 samples from `start_rad`, 2 degrees apart, divided by their maximum.
pub fn boundary_object_function(
    boundary: &[[u32; 2]],
    centroid_px: [f64; 2],
    start_rad: f64,
) -> [f64; BOF_LEN] {
    from_profile(
        &RadialProfile::of(boundary, centroid_px, PROFILE_SAMPLES),
        start_rad,
    )
}

/// The BOF read from a radial profile: 180 samples from `start_rad`, 2 degrees apart,
/// divided by their maximum.
pub fn from_profile(profile: &RadialProfile, start_rad: f64) -> [f64; BOF_LEN] {
    let step = TAU / BOF_LEN as f64;
    let r: Vec<f64> = (0..BOF_LEN)
        .map(|m| profile.at(start_rad + m as f64 * step))
        .collect();
    normalise(&r)
}

/// Divides a distance curve by its maximum (the chapter's normalisation, 7.1).
pub fn normalise(radius: &[f64]) -> [f64; BOF_LEN] {
    let mut out = [0.0; BOF_LEN];
    let max = radius.iter().copied().fold(0.0, f64::max);
    if max > 0.0 {
        for (o, &r) in out.iter_mut().zip(radius) {
            *o = r / max;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The profile as first written: an arctangent per boundary point, and the rays
    /// between two points' angles.
    fn profile_by_angles(boundary: &[[u32; 2]], c: [f64; 2], n: usize) -> Vec<f64> {
        let dirs = directions(n);
        let mut radius = vec![f64::NAN; n];
        let pts: Vec<[f64; 2]> = boundary
            .iter()
            .map(|&[x, y]| [x as f64 + 0.5 - c[0], y as f64 + 0.5 - c[1]])
            .collect();
        let step = TAU / n as f64;
        let mut a = pts[pts.len() - 1];
        for &b in &pts {
            let (ta, tb) = (a[1].atan2(a[0]), b[1].atan2(b[0]));
            let mut span = tb - ta;
            if span > std::f64::consts::PI {
                span -= TAU;
            } else if span < -std::f64::consts::PI {
                span += TAU;
            }
            let e = [b[0] - a[0], b[1] - a[1]];
            let num = a[0] * e[1] - a[1] * e[0];
            let s0 = ta.rem_euclid(TAU) / step;
            let s1 = s0 + span / step;
            let (lo, hi) = if s0 <= s1 { (s0, s1) } else { (s1, s0) };
            let mut m = lo.ceil() as i64;
            while (m as f64) <= hi {
                let k = m.rem_euclid(n as i64) as usize;
                let den = dirs[k][0] * e[1] - dirs[k][1] * e[0];
                if den.abs() > 1e-12 {
                    let r = num / den;
                    if r > 0.0 && (radius[k].is_nan() || r > radius[k]) {
                        radius[k] = r;
                    }
                }
                m += 1;
            }
            a = b;
        }
        fill_gaps(&mut radius, &pts);
        radius.iter().map(|r| r + EDGE_OFFSET_PX).collect()
    }

    #[test]
    fn sectors_walked_by_cross_products_give_the_profile_of_arctangents() {
        // Traced boundaries of discs, squares and a notched shape at many centres.
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..60 {
            let (cx, cy) = (40.0 + next() * 3.0, 40.0 + next() * 3.0);
            let r = 8.0 + next() * 25.0;
            let turn = next() * 6.3;
            let img = image::GrayImage::from_fn(90, 90, |x, y| {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                let (s, c) = turn.sin_cos();
                let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
                let inside = match case % 3 {
                    0 => dx.hypot(dy) < r,
                    1 => u.abs() < r * 0.8 && v.abs() < r * 0.8,
                    _ => dx.hypot(dy) < r && !(u > 0.0 && v.abs() < r * 0.2),
                };
                image::Luma([if inside { 255 } else { 0 }])
            });
            let blob = crate::vision::search::find_blobs(&img, 127)
                .into_iter()
                .max_by_key(|b| b.area_px)
                .unwrap();
            let c = blob.centroid_px();
            let want = profile_by_angles(&blob.boundary, c, PROFILE_SAMPLES);
            let got = RadialProfile::of(&blob.boundary, c, PROFILE_SAMPLES).radius_px;
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!((g - w).abs() < 1e-9, "case {case} sample {k}: {g} vs {w}");
            }
        }
    }

    #[test]
    fn a_square_boundary_gives_the_square_profile() {
        // The boundary pixels of a 21 x 21 square centred at (10.5, 10.5).
        let mut b = Vec::new();
        for x in 0..21 {
            b.push([x, 0]);
        }
        for y in 1..21 {
            b.push([20, y]);
        }
        for x in (0..20).rev() {
            b.push([x, 20]);
        }
        for y in (1..20).rev() {
            b.push([0, y]);
        }
        let p = RadialProfile::of(&b, [10.5, 10.5], 360);
        assert!((p.at(0.0) - 10.5).abs() < 1e-9, "{}", p.at(0.0));
        let diag = p.at(std::f64::consts::FRAC_PI_4);
        assert!((diag - (10.0 * 2f64.sqrt() + 0.5)).abs() < 1e-9, "{diag}");
        let bof = boundary_object_function(&b, [10.5, 10.5], std::f64::consts::FRAC_PI_4);
        assert!((bof[0] - 1.0).abs() < 1e-12);
        assert!(bof.iter().all(|&v| v > 0.7 && v <= 1.0));
    }
}
