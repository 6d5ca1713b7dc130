//! The perspective correction of the spec: with the camera's intrinsics and the part's
//! height known, a pose measured in the LED plane is moved to the part's true position
//! on that plane.
//!
//! The camera looks straight down, so the LED plane maps to the image by a similarity
//! (the zone frame). A point at height Z above the plane is seen as if it lay on the
//! plane, pushed away from the point under the principal point by H / (H - Z), H the
//! camera's height above the plane; H follows from the focal length and the LED scale as
//! f / s. So the true position is c + (p - c) (H - Z) / H, c the zone-frame point under
//! the principal point. Orientation is unchanged: the push is a uniform scaling.

use super::zone::ZoneFrame;

/// The pinhole camera model the correction needs.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pinhole {
    /// Focal length, px.
    pub focal_px: f64,
    /// Principal point, px.
    pub principal_px: [f64; 2],
}

impl Pinhole {
    /// The camera's height above the LED plane, mm: f / s.
    pub fn height_mm(&self, zone: &ZoneFrame) -> f64 {
        self.focal_px / zone.scale_px_per_mm
    }

    /// Moves a point seen at height `z_mm` (its apparent position `seen_mm` in the zone
    /// frame) to the point of the plane under it.
    pub fn to_plane_mm(&self, zone: &ZoneFrame, seen_mm: [f64; 2], z_mm: f64) -> [f64; 2] {
        let c = zone.to_zone_mm(self.principal_px);
        let h = self.height_mm(zone);
        let k = (h - z_mm) / h;
        [
            c[0] + (seen_mm[0] - c[0]) * k,
            c[1] + (seen_mm[1] - c[1]) * k,
        ]
    }

    /// Where a point of the plane at height `z_mm` above it appears in the zone frame
    /// (the inverse of [`Self::to_plane_mm`]).
    pub fn seen_mm(&self, zone: &ZoneFrame, plane_mm: [f64; 2], z_mm: f64) -> [f64; 2] {
        let c = zone.to_zone_mm(self.principal_px);
        let h = self.height_mm(zone);
        let k = h / (h - z_mm);
        [
            c[0] + (plane_mm[0] - c[0]) * k,
            c[1] + (plane_mm[1] - c[1]) * k,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_point_is_seen_pushed_from_the_principal_point() {
        let zone = ZoneFrame::from_leds([60.0, 40.0], [220.0, 40.0], 50.0);
        // 3.2 px/mm and f = 1600 px: the camera is 500 mm above the plane.
        let cam = Pinhole {
            focal_px: 1600.0,
            principal_px: [320.0, 240.0],
        };
        assert!((cam.height_mm(&zone) - 500.0).abs() < 1e-9);
        let c = zone.to_zone_mm([320.0, 240.0]);
        // Under the principal point nothing moves.
        let p = cam.to_plane_mm(&zone, c, 50.0);
        assert!((p[0] - c[0]).abs() < 1e-12 && (p[1] - c[1]).abs() < 1e-12);
        // A top 50 mm up, 90 mm off axis, is seen 10 mm farther out.
        let plane = [c[0] + 90.0, c[1]];
        let seen = cam.seen_mm(&zone, plane, 50.0);
        assert!((seen[0] - (c[0] + 100.0)).abs() < 1e-9, "{seen:?}");
        let back = cam.to_plane_mm(&zone, seen, 50.0);
        assert!((back[0] - plane[0]).abs() < 1e-9 && (back[1] - plane[1]).abs() < 1e-9);
    }
}
