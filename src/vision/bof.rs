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
            let mut ta = pts[pts.len() - 1][1].atan2(pts[pts.len() - 1][0]);
            let mut a = pts[pts.len() - 1];
            for &b in &pts {
                let tb = b[1].atan2(b[0]);
                cast_edge(a, b, ta, tb, &dirs, &mut radius);
                (a, ta) = (b, tb);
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

/// Intersects the rays at the sample angles that the edge a-b (at angles ta, tb) spans
/// with that edge, and keeps the outermost crossing per sample.
fn cast_edge(a: [f64; 2], b: [f64; 2], ta: f64, tb: f64, dirs: &[[f64; 2]], radius: &mut [f64]) {
    let mut span = tb - ta;
    if span > std::f64::consts::PI {
        span -= TAU;
    } else if span < -std::f64::consts::PI {
        span += TAU;
    }
    let n = radius.len();
    let step = TAU / n as f64;
    let e = [b[0] - a[0], b[1] - a[1]];
    let num = a[0] * e[1] - a[1] * e[0];
    // The angles come from atan2, in [-pi, pi]: one turn added is their Euclidean
    // remainder.
    let s0 = if ta < 0.0 { ta + TAU } else { ta } / step;
    let s1 = s0 + span / step;
    let (lo, hi) = if s0 <= s1 { (s0, s1) } else { (s1, s0) };
    // The exact ceiling by truncation, with no call to ceil on targets that lack a
    // rounding instruction.
    let t = lo as i64;
    let mut m = if (t as f64) < lo { t + 1 } else { t };
    let mut k = m.rem_euclid(n as i64) as usize;
    while (m as f64) <= hi {
        let [c, s] = dirs[k];
        let den = c * e[1] - s * e[0];
        if den.abs() > 1e-12 {
            let r = num / den;
            let slot = &mut radius[k];
            if r > 0.0 && (slot.is_nan() || r > *slot) {
                *slot = r;
            }
        }
        m += 1;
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
