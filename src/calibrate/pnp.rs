//! A planar target's pose in the camera from where its points are seen (a
//! perspective-n-point solution for a plane): the pose of the homography onto the points'
//! undistorted normalised coordinates (Zhang's section 3.1, as the calibration starts
//! its views), then Gauss-Newton on the reprojection error over the six pose parameters,
//! what OpenCV's `solvePnP` (`SOLVEPNP_ITERATIVE`) does.
//!
//! The hand-eye calibration's AX = XB takes the carried target's pose from it: the
//! camera's error is then that of the lens it is given (the scene's own, or a calibration's
//! estimate), not a noise drawn on the answer.

use super::hand_eye::RigidPose;
use super::zhang::{homography, pose_from};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Gauss-Newton iterations: the homography's pose starts within a fraction of a degree,
/// and each iteration squares the error.
const ITERATIONS: usize = 12;

/// The pose of the target in the camera (the target frame's pose in the camera's) whose
/// points `object_mm` (z = 0 in the target frame) are seen at the undistorted normalised
/// image coordinates `seen` (x / z, y / z in the camera); `None` for fewer than 4 points,
/// points on one line, or a non-finite result.
pub fn planar_pose(object_mm: &[[f64; 3]], seen: &[[f64; 2]]) -> Option<RigidPose> {
    if object_mm.len() != seen.len() || object_mm.iter().any(|p| p[2] != 0.0) {
        return None;
    }
    if !spans_the_plane(object_mm) {
        return None;
    }
    let h = homography(object_mm, seen)?;
    let start = pose_from(&h, &Matrix3::identity());
    let r = start.rotation();
    let mut pose = RigidPose {
        rotation: Matrix3::from_fn(|i, j| r[i][j]),
        translation_mm: Vector3::from(start.tvec_mm),
    };
    for _ in 0..ITERATIONS {
        let (jtj, jtr) = normal_equations(&pose, object_mm, seen)?;
        let step = jtj.try_inverse()? * jtr;
        let delta = RigidPose::from_rotvec([step[0], step[1], step[2]], [0.0; 3]);
        pose = RigidPose {
            rotation: delta.rotation * pose.rotation,
            translation_mm: pose.translation_mm + Vector3::new(step[3], step[4], step[5]),
        };
        if step.norm() < 1e-13 {
            break;
        }
    }
    let finite = pose
        .rotation
        .iter()
        .chain(pose.translation_mm.iter())
        .all(|v| v.is_finite());
    finite.then_some(pose)
}

/// Whether the points span the target's plane: the smaller principal spread of their
/// (x, y) is at least a millionth of the larger (points on a line do not fix a pose).
fn spans_the_plane(object_mm: &[[f64; 3]]) -> bool {
    let n = object_mm.len() as f64;
    if n < 4.0 {
        return false;
    }
    let (mx, my) = (
        object_mm.iter().map(|p| p[0]).sum::<f64>() / n,
        object_mm.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in object_mm {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let half_trace = (sxx + syy) / 2.0;
    let root = (((sxx - syy) / 2.0).powi(2) + sxy * sxy).sqrt();
    let (small, large) = (half_trace - root, half_trace + root);
    large > 0.0 && small >= 1e-6 * large
}

/// JᵀJ and Jᵀ(seen - projected) of the reprojection residuals, over a turn δ applied on
/// the left of the rotation and a shift of the translation.
fn normal_equations(
    pose: &RigidPose,
    object_mm: &[[f64; 3]],
    seen: &[[f64; 2]],
) -> Option<(Matrix6<f64>, Vector6<f64>)> {
    let mut jtj = Matrix6::zeros();
    let mut jtr = Vector6::zeros();
    for (p, s) in object_mm.iter().zip(seen) {
        let rp = pose.rotation * Vector3::from(*p);
        let q = rp + pose.translation_mm;
        if q[2] <= 1e-9 {
            return None;
        }
        let (x, y, z) = (q[0], q[1], q[2]);
        // d(x/z, y/z)/dq, then dq/dδ = -[rp]x and dq/dt = I.
        let dproj =
            nalgebra::Matrix2x3::new(1.0 / z, 0.0, -x / (z * z), 0.0, 1.0 / z, -y / (z * z));
        let skew = Matrix3::new(0.0, -rp[2], rp[1], rp[2], 0.0, -rp[0], -rp[1], rp[0], 0.0);
        let jr = dproj * (-skew);
        let jt = dproj;
        let mut j = nalgebra::Matrix2x6::zeros();
        j.fixed_view_mut::<2, 3>(0, 0).copy_from(&jr);
        j.fixed_view_mut::<2, 3>(0, 3).copy_from(&jt);
        let r = nalgebra::Vector2::new(s[0] - x / z, s[1] - y / z);
        jtj += j.transpose() * j;
        jtr += j.transpose() * r;
    }
    Some((jtj, jtr))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Vec<[f64; 3]> {
        (0..6)
            .flat_map(|i| (0..9).map(move |j| [j as f64 * 12.0, i as f64 * 12.0, 0.0]))
            .collect()
    }

    fn seen_from(pose: &RigidPose, object: &[[f64; 3]]) -> Vec<[f64; 2]> {
        object
            .iter()
            .map(|p| {
                let q = pose.rotation * Vector3::from(*p) + pose.translation_mm;
                [q[0] / q[2], q[1] / q[2]]
            })
            .collect()
    }

    #[test]
    fn a_tilted_target_s_pose_is_recovered_from_its_exact_projections() {
        let truth = RigidPose::from_rotvec([0.25, -0.2, 0.6], [-40.0, -25.0, 380.0]);
        let object = grid();
        let got = planar_pose(&object, &seen_from(&truth, &object)).expect("a pose");
        assert!((got.translation_mm - truth.translation_mm).norm() < 1e-6);
        assert!(got.angle_to_deg(&truth) < 1e-7);
    }

    #[test]
    fn too_few_or_collinear_points_give_no_pose() {
        let truth = RigidPose::from_rotvec([0.1, 0.0, 0.0], [0.0, 0.0, 400.0]);
        let line: Vec<[f64; 3]> = (0..6).map(|i| [i as f64 * 10.0, 0.0, 0.0]).collect();
        assert!(planar_pose(&line, &seen_from(&truth, &line)).is_none());
        let three = &grid()[..3];
        assert!(planar_pose(three, &seen_from(&truth, three)).is_none());
    }
}
