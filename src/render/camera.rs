//! The pinhole camera looking straight down from the positioning system, and its
//! projections (CPU, f64) that the ground truth uses; the GPU gets the same matrix.

use crate::scene::{Scene, Zone};
use glam::{Mat4, Vec4};

/// Intrinsics and placement of the camera at one zone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraModel {
    /// Image width, px.
    pub width_px: u32,
    /// Image height, px.
    pub height_px: u32,
    /// Focal length, px.
    pub focal_px: f64,
    /// Principal point (pixel coordinates, origin at the top-left corner), px.
    pub principal_point_px: [f64; 2],
    /// Optical centre in the world frame, mm.
    pub position_mm: [f64; 3],
    /// Near clipping distance, mm.
    pub near_mm: f64,
    /// Far clipping distance, mm.
    pub far_mm: f64,
}

impl CameraModel {
    /// The camera as the positioning system places it over `zone`.
    pub fn at_zone(scene: &Scene, zone: &Zone) -> CameraModel {
        let c = &scene.camera;
        CameraModel {
            width_px: c.width_px,
            height_px: c.height_px,
            focal_px: c.focal_px.0,
            principal_point_px: [c.width_px as f64 / 2.0, c.height_px as f64 / 2.0],
            position_mm: [
                zone.camera_xy_mm[0].0,
                zone.camera_xy_mm[1].0,
                c.mount_height_mm.0,
            ],
            near_mm: c.near_mm.0,
            far_mm: c.far_mm.0,
        }
    }

    /// Camera coordinates (x right, y down in the image, z along the view) of a world point.
    fn camera_coords(&self, p: [f64; 3]) -> [f64; 3] {
        let c = self.position_mm;
        [p[0] - c[0], -(p[1] - c[1]), c[2] - p[2]]
    }

    /// The pixel coordinates of a world point (mm), or `None` behind the camera.
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        let q = self.camera_coords(p);
        (q[2] > 1e-9).then(|| {
            [
                self.principal_point_px[0] + self.focal_px * q[0] / q[2],
                self.principal_point_px[1] + self.focal_px * q[1] / q[2],
            ]
        })
    }

    /// The scale at which the plane at height `z_mm` is seen, px/mm.
    pub fn px_per_mm_at(&self, z_mm: f64) -> f64 {
        self.focal_px / (self.position_mm[2] - z_mm)
    }

    /// World to clip space for wgpu (depth in [0, 1]), exactly matching [`Self::project`].
    pub fn view_proj(&self) -> Mat4 {
        let (w, h) = (self.width_px as f64, self.height_px as f64);
        let [cx, cy, cz] = self.position_mm;
        let a = 2.0 * self.focal_px / w;
        let b = 2.0 * self.principal_point_px[0] / w - 1.0;
        let c = 2.0 * self.focal_px / h;
        let d = 1.0 - 2.0 * self.principal_point_px[1] / h;
        let (n, f) = (self.near_mm, self.far_mm);
        let e = f / (f - n);
        let f0 = -f * n / (f - n);
        // Rows of the matrix acting on (X, Y, Z, 1), derived from `camera_coords`.
        let rows = [
            [a, 0.0, -b, -a * cx + b * cz],
            [0.0, c, -d, -c * cy + d * cz],
            [0.0, 0.0, -e, e * cz + f0],
            [0.0, 0.0, -1.0, cz],
        ];
        let col = |j: usize| {
            Vec4::new(
                rows[0][j] as f32,
                rows[1][j] as f32,
                rows[2][j] as f32,
                rows[3][j] as f32,
            )
        };
        Mat4::from_cols(col(0), col(1), col(2), col(3))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn gpu_matrix_agrees_with_cpu_projection() {
        let scene = Scene::default();
        let cam = CameraModel::at_zone(&scene, &scene.zones[0]);
        let m = cam.view_proj();
        for p in [
            [10.0, -190.0, 60.0],
            [-80.0, -250.0, 100.0],
            [0.0, -200.0, 0.0],
        ] {
            let uv = cam.project(p).unwrap();
            let clip = m * Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32).extend(1.0);
            let ndc = clip / clip.w;
            let u = (ndc.x as f64 + 1.0) / 2.0 * 640.0;
            let v = (1.0 - ndc.y as f64) / 2.0 * 480.0;
            assert!(
                (u - uv[0]).abs() < 1e-3 && (v - uv[1]).abs() < 1e-3,
                "{u} {v} {uv:?}"
            );
            assert!(ndc.z > 0.0 && ndc.z < 1.0);
        }
    }
}
