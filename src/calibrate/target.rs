//! The target as calibration sees it: its geometry (`Target`, defined with the scene, which
//! the renderer draws) and a target pose in the camera's frame, projected through a camera
//! with OpenCV's distortion model.

pub use crate::scene::target::{Target, TargetPattern};

/// A target's pose in the camera's frame, as OpenCV's `rvec`, `tvec`: a point X of the
/// target frame is at `R(rvec) X + tvec_mm` in camera coordinates (x right, y down in the
/// image, z along the view).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetPose {
    /// The rotation as a Rodrigues vector (axis times angle), rad.
    pub rvec: [f64; 3],
    /// The target origin in camera coordinates, mm.
    pub tvec_mm: [f64; 3],
}

impl TargetPose {
    /// The rotation matrix (rows).
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        rodrigues(self.rvec)
    }

    /// A target point in camera coordinates, mm.
    pub fn to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation();
        let t = self.tvec_mm;
        [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i])
    }

    /// The pose of a rotation matrix (rows) and translation.
    pub fn from_matrix(r: [[f64; 3]; 3], tvec_mm: [f64; 3]) -> TargetPose {
        TargetPose {
            rvec: rodrigues_inverse(r),
            tvec_mm,
        }
    }
}

/// The rotation matrix (rows) of a Rodrigues vector.
pub fn rodrigues(v: [f64; 3]) -> [[f64; 3]; 3] {
    let th = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    // Below 1e-12 rad the first-order form is exact to rounding.
    let (s, c1) = if th < 1e-12 {
        (1.0, 0.5)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / (th * th))
    };
    let [x, y, z] = v;
    [
        [
            1.0 - c1 * (y * y + z * z),
            c1 * x * y - s * z,
            c1 * x * z + s * y,
        ],
        [
            c1 * x * y + s * z,
            1.0 - c1 * (x * x + z * z),
            c1 * y * z - s * x,
        ],
        [
            c1 * x * z - s * y,
            c1 * y * z + s * x,
            1.0 - c1 * (x * x + y * y),
        ],
    ]
}

/// The Rodrigues vector of a rotation matrix (rows), by its quaternion (stable near 0 and
/// pi).
pub fn rodrigues_inverse(r: [[f64; 3]; 3]) -> [f64; 3] {
    let q = glam::DQuat::from_mat3(&glam::DMat3::from_cols_array_2d(&r).transpose());
    let q = if q.w < 0.0 { -q } else { q };
    let s = (q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    if s < 1e-15 {
        return [0.0; 3];
    }
    let angle = 2.0 * s.atan2(q.w);
    [q.x / s * angle, q.y / s * angle, q.z / s * angle]
}

/// OpenCV's distortion of a normalised point by `k = [k1, k2, p1, p2, k3]`.
pub fn distort5(k: &[f64; 5], x: f64, y: f64) -> [f64; 2] {
    let r2 = x * x + y * y;
    let radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    [
        x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
        y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y,
    ]
}

/// OpenCV's `projectPoints` of one camera point: pixel coordinates with pixel centres at
/// integers, `None` behind the camera.
pub fn project_camera_point(intrinsics: [f64; 4], k: &[f64; 5], q: [f64; 3]) -> Option<[f64; 2]> {
    let [fx, fy, cx, cy] = intrinsics;
    (q[2] > 1e-9).then(|| {
        let [x, y] = distort5(k, q[0] / q[2], q[1] / q[2]);
        [fx * x + cx, fy * y + cy]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rodrigues_round_trips() {
        for v in [
            [0.1, -0.2, 0.3],
            [3.0, 0.1, 0.0],
            [0.0, 0.0, 1e-9],
            [-1.5, 1.0, 0.5],
        ] {
            let back = rodrigues_inverse(rodrigues(v));
            for i in 0..3 {
                assert!((back[i] - v[i]).abs() < 1e-9, "{v:?} {back:?}");
            }
        }
    }
}
