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

/// The lens as a calibration measured it (OpenCV's camera matrix and Brown-Conrady
/// distortion, pixel centres at integers): what moves each measured point to where a
/// distortion-free camera of the same matrix would have seen it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lens {
    /// Focal length along x, px.
    pub fx_px: f64,
    /// Focal length along y, px.
    pub fy_px: f64,
    /// Principal point x (OpenCV's pixel centres at integers), px.
    pub cx_px: f64,
    /// Principal point y, px.
    pub cy_px: f64,
    /// `[k1, k2, p1, p2, k3]`.
    pub distortion: [f64; 5],
    /// The camera's tilt from the zones' plane, degrees: about its x axis, then about its
    /// (new) y axis, as `camera.tilt_deg` turns it; measured by a view of the target lying
    /// flat on the table. With it each point is also levelled: moved to where a camera of
    /// the same matrix at the same place, looking straight down, would see it, so that
    /// the plane maps by a similarity and its principal point lies over the nadir. `None`:
    /// taken as straight down.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_deg: Option<[f64; 2]>,
}

/// The rotation of a camera turned by `about_x_deg` about its x axis, then by
/// `about_y_deg` about its (new) y axis: camera coordinates from those of the camera
/// looking straight down (rows), the scene's `camera.tilt_deg` convention.
pub fn tilt_rotation(about_x_deg: f64, about_y_deg: f64) -> [[f64; 3]; 3] {
    let (sx, cx) = about_x_deg.to_radians().sin_cos();
    let (sy, cy) = about_y_deg.to_radians().sin_cos();
    [
        [cy, sy * sx, sy * cx],
        [0.0, cx, -sx],
        [-sy, cy * sx, cy * cx],
    ]
}

/// The normalised point `(x, y)` of a camera tilted by `tilt_deg` as the camera at the
/// same place looking straight down sees the same ray (the ray turned back by the tilt),
/// or `None` for a ray parallel to the straight-down camera's image plane.
pub fn level_normalised(tilt_deg: [f64; 2], x: f64, y: f64) -> Option<[f64; 2]> {
    let r = tilt_rotation(tilt_deg[0], tilt_deg[1]);
    // q_tilted = R q_level, so q_level = R^T q_tilted.
    let q = [0, 1, 2].map(|j| r[0][j] * x + r[1][j] * y + r[2][j]);
    (q[2] > 1e-9).then(|| [q[0] / q[2], q[1] / q[2]])
}

/// Fixed-point steps of the undistortion: OpenCV's `undistortPoints` takes 5 by default;
/// 20 bring a point of a lens in the scene's range to 1e-12 of a pixel over the frame.
const UNDISTORT_STEPS: usize = 20;

impl Lens {
    /// The point where the distortion-free camera sees what the lens shows at `p_px`
    /// (the vision system's pixel coordinates, pixel centres at half pixels, in and out),
    /// levelled by the tilt when it is known ([`Lens::tilt_deg`]).
    pub fn undistort_px(&self, p_px: [f64; 2]) -> [f64; 2] {
        let k = &self.distortion;
        let xd = (p_px[0] - 0.5 - self.cx_px) / self.fx_px;
        let yd = (p_px[1] - 0.5 - self.cy_px) / self.fy_px;
        let (mut x, mut y) = (xd, yd);
        for _ in 0..UNDISTORT_STEPS {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
            let dx = 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x);
            let dy = k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y;
            if !(radial.is_finite() && radial.abs() > 1e-9) {
                return p_px;
            }
            x = (xd - dx) / radial;
            y = (yd - dy) / radial;
        }
        if let Some(t) = self.tilt_deg {
            match level_normalised(t, x, y) {
                Some([lx, ly]) => (x, y) = (lx, ly),
                None => return p_px,
            }
        }
        let out = [
            self.cx_px + self.fx_px * x + 0.5,
            self.cy_px + self.fy_px * y + 0.5,
        ];
        if out.iter().all(|v| v.is_finite()) {
            out
        } else {
            p_px
        }
    }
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
    fn undistortion_inverts_opencv_distortion() {
        let lens = Lens {
            fx_px: 1600.0,
            fy_px: 1590.0,
            cx_px: 319.5,
            cy_px: 239.5,
            distortion: [-0.08, 0.05, 0.0003, -0.0002, 0.01],
            tilt_deg: None,
        };
        for (x, y) in [(0.0, 0.0), (0.2, 0.15), (-0.2, 0.15), (0.1, -0.05)] {
            let k = lens.distortion;
            let r2: f64 = x * x + y * y;
            let radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
            let xd = x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x);
            let yd = y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y;
            let seen = [1600.0 * xd + 320.0, 1590.0 * yd + 240.0];
            let u = lens.undistort_px(seen);
            assert!((u[0] - (1600.0 * x + 320.0)).abs() < 1e-9, "{u:?}");
            assert!((u[1] - (1590.0 * y + 240.0)).abs() < 1e-9, "{u:?}");
        }
    }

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
