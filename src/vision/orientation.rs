//! Step 6.3.6: the orientation of a piece.
//!
//! The chapter's method is the longest straight line through the centroid (eqs. 2-3):
//! [`longest_chord_deg`] finds it on the radial profile, as the direction whose two
//! opposite distances add up most. For a square that is a diagonal, read to about a degree
//! from pixel corners, which is not enough for the spec. So the orientation that the
//! pipeline reports is refined ([`canonical_direction_rad`]): the phase of the profile's
//! fourth harmonic gives the corner directions of a square to a fraction of a degree from
//! the whole boundary, and of those four the one nearest the centroid is the radiused
//! square's rounded corner (its BOF is not symmetric, so it fixes the angle over 360
//! degrees). This runs before classification and needs no class: a square's four corners
//! are alike, and a circle has none, which is why their reported orientation is reduced
//! (mod 90) or dropped.
//!
//! Under [`super::Method::Chapter`] the chord is read as the chapter read it, between
//! the traced boundary pixels themselves, with eq. (2) taken exactly at the centroid's
//! pixel ([`pixel_chord_deg`]), and the orientation is
//! that chord's, with no refinement: only which of its four corner directions is the
//! rounded one is chosen as above.

use super::bof::RadialProfile;
use crate::shape::Class;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// The direction of the longest chord through the centroid, degrees in [0, 180), image
/// frame (the chapter's eqs. 2-3).
pub fn longest_chord_deg(profile: &RadialProfile) -> f64 {
    let n = profile.radius_px.len();
    let half = n / 2;
    let best = (0..half.max(1))
        .max_by(|&a, &b| {
            let la = profile.radius_px[a] + profile.radius_px[(a + half) % n];
            let lb = profile.radius_px[b] + profile.radius_px[(b + half) % n];
            la.total_cmp(&lb)
        })
        .unwrap_or(0);
    let angle = best as f64 * profile.step_rad();
    angle.to_degrees().rem_euclid(180.0)
}

/// The refined corner direction, radians in the image frame: the maximum of the fourth
/// harmonic of the profile, turned by a multiple of 90 degrees to the corner nearest the
/// centroid.
pub fn canonical_direction_rad(profile: &RadialProfile) -> f64 {
    let (mut s4, mut c4) = (0.0, 0.0);
    let n = profile.radius_px.len();
    // The direction of 4 phi is the sample direction of index 4k (mod n).
    let dirs = super::bof::unit_directions(n);
    for (k, &r) in profile.radius_px.iter().enumerate() {
        let [c, s] = dirs[(4 * k) % n];
        s4 += r * s;
        c4 += r * c;
    }
    nearest_corner_rad(profile, s4.atan2(c4) / 4.0)
}

/// Of the four directions `corner_rad` + k 90 degrees (a square's corners, when
/// `corner_rad` is one of them), the one where the profile is shortest, radians in
/// [0, 2 pi): the radiused square's rounded corner, which fixes its angle over 360
/// degrees.
pub fn nearest_corner_rad(profile: &RadialProfile, corner_rad: f64) -> f64 {
    let nearest = (0..4)
        .map(|k| corner_rad + k as f64 * FRAC_PI_2)
        .min_by(|&a, &b| profile.at(a).total_cmp(&profile.at(b)))
        .unwrap_or(corner_rad);
    nearest.rem_euclid(2.0 * PI)
}

/// The chapter's orientation on the traced pixels themselves (6.3.6, eqs. 2-4): of all
/// pairs of boundary pixels whose line satisfies eq. (2) exactly at the pixel that holds
/// `centroid_px`, with that pixel between them, the most distant pair, and the direction
/// of the line through it (eq. 3's slope), degrees in [0, 180), image frame. `None` when
/// no pair passes.
///
/// Eq. (2), `Yc - y1 = m (Xc - x1)` with eq. (3)'s slope, is an equality: between pixel
/// indices it holds exactly, as `(Yc - y1)(x2 - x1) = (y2 - y1)(Xc - x1)` in integers,
/// only where `(Xc, Yc)` is a pixel too. So the chord is taken through the centroid's
/// pixel, and only lines on which the boundary meets that pixel's lattice row again at
/// a boundary pixel pass: near a square's diagonal those are the few directions of small
/// integer steps, and the chosen one can lie degrees off the corner-to-corner line. That
/// is the size of the chapter's angle errors (up to 7 degrees in Table 1, 9 in section
/// 7.2's text). Read instead as passing within half a pixel of the real-valued centroid,
/// the chord put the chapter's profile's zone-1 |RZ| error at 0.7 degrees mean, 1.2 max
/// (18 cycles, seed 1), against Table 1's 3.1 and 7.
///
/// Ties in length (squared lengths between pixels are integers, and a square's two
/// diagonals are often equal) go to the smaller angle, so that the answer does not depend
/// on where the trace starts or how often it visits a pixel. All pairs are tried, O(N^2)
/// in the perimeter: the chapter's own search, a few hundred thousand products for a
/// 25 mm part.
pub fn pixel_chord_deg(boundary: &[[u32; 2]], centroid_px: [f64; 2]) -> Option<f64> {
    let mut pts = boundary.to_vec();
    pts.sort_unstable();
    pts.dedup();
    // Pixel (i, j) covers [i, i + 1) x [j, j + 1): the centroid's pixel is its floor.
    let c = [centroid_px[0].floor() as i64, centroid_px[1].floor() as i64];
    // (squared length, angle in degrees).
    let mut best: Option<(i64, f64)> = None;
    for (i, p) in pts.iter().enumerate() {
        let (ux, uy) = (c[0] - p[0] as i64, c[1] - p[1] as i64);
        for q in &pts[i + 1..] {
            let (dx, dy) = (q[0] as i64 - p[0] as i64, q[1] as i64 - p[1] as i64);
            let len2 = dx * dx + dy * dy;
            if best.is_some_and(|(b, _)| len2 < b) {
                continue;
            }
            // On the line (eq. 2), and strictly between the two points.
            if dx * uy != dy * ux {
                continue;
            }
            let along = ux * dx + uy * dy;
            if along <= 0 || along >= len2 {
                continue;
            }
            let angle = (dy as f64).atan2(dx as f64).to_degrees().rem_euclid(180.0);
            let angle = if angle >= 180.0 { 0.0 } else { angle };
            let better = match best {
                None => true,
                Some((b, a)) => len2 > b || angle < a,
            };
            if better {
                best = Some((len2, angle));
            }
        }
    }
    best.map(|(_, angle)| angle)
}

/// The spec's orientation of a piece of `class` whose canonical corner points at
/// `corner_deg` (zone frame): edges at the corner direction less 45 degrees, reduced on
/// the class's symmetry; `None` for circles.
pub fn class_orientation_deg(class: Class, corner_deg: f64) -> Option<f64> {
    class.reduce_orientation_deg(corner_deg - FRAC_PI_4.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile_of(f: impl Fn(f64) -> f64) -> RadialProfile {
        let n = crate::vision::bof::PROFILE_SAMPLES;
        let radius_px = (0..n)
            .map(|k| f(k as f64 * std::f64::consts::TAU / n as f64))
            .collect();
        RadialProfile { radius_px }
    }

    #[test]
    fn an_exact_square_profile_gives_its_corner() {
        let square = crate::shape::Shape::new(Class::Square, 25.0);
        let tilt = 0.3;
        let p = profile_of(|a| square.radius_at_mm(a - tilt));
        let c = canonical_direction_rad(&p);
        let err = ((c - tilt - FRAC_PI_4).rem_euclid(FRAC_PI_2) + FRAC_PI_4).rem_euclid(FRAC_PI_2)
            - FRAC_PI_4;
        assert!(err.abs() < 1e-3, "{c} {err}");
        let chord = longest_chord_deg(&p);
        let diag = (tilt + FRAC_PI_4).to_degrees().rem_euclid(90.0);
        assert!(
            (chord.rem_euclid(90.0) - diag).abs() < 1.0,
            "{chord} {diag}"
        );
    }

    #[test]
    fn the_rounded_corner_fixes_the_radiused_square_over_360() {
        let rs = crate::shape::Shape::new(Class::RadiusedSquare, 25.0);
        for tilt_deg in [0.0f64, 100.0, 200.0, 300.0] {
            let tilt = tilt_deg.to_radians();
            let p = profile_of(|a| rs.radius_at_mm(a - tilt));
            let c = canonical_direction_rad(&p).to_degrees();
            let phi = class_orientation_deg(Class::RadiusedSquare, c).unwrap();
            let err = Class::RadiusedSquare
                .orientation_error_deg(phi, tilt_deg)
                .unwrap();
            assert!(err.abs() < 0.1, "tilt {tilt_deg}: phi {phi}");
        }
    }
}
