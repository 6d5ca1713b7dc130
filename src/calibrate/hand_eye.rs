//! AX = XB: the hand-eye transform from pairs of poses, by Tsai and Lenz (1989) and by
//! Park and Martin (1994), written out as OpenCV's `calibrateHandEye` states them so that
//! the two can be checked against each other on the same poses.
//!
//! The convention is OpenCV's: the i-th pair is the gripper's pose in the robot's base
//! (`gripper2base`, what the controller reports) and the target's pose in the camera
//! (`target2cam`, a PnP of a view of the target); the answer is the camera's pose in the
//! gripper (`cam2gripper`). For every pair i < j, with A = G_j^-1 G_i and B = C_j C_i^-1,
//! A X = X B. Eye-to-hand (the camera fixed, the robot carrying the target): pass the
//! base's pose in the gripper (`G_i^-1`) instead, and the answer is the camera's pose in
//! the base.
//!
//! Both methods solve the rotation first and the translation after it, from the same
//! stacked (R_A - I) t_X = R_X t_B - t_A, by least squares; they differ in the rotation:
//! - Tsai-Lenz: the modified Rodrigues vectors P = 2 sin(theta / 2) axis of A and B give
//!   skew(P_A + P_B) P' = P_B - P_A, linear in P' = P_X / sqrt(4 - |P_X|^2);
//! - Park-Martin: the rotations' logarithms alpha (of A) and beta (of B) give
//!   M = sum beta alpha^T and R_X = (M^T M)^-1/2 M^T, the least-squares rotation
//!   (a Procrustes problem on the Lie algebra).
//!
//! Two motions whose rotation axes are not parallel fix the rotation; the errors below
//! name the cause when the poses do not.

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};

/// A rigid pose: a rotation and a translation, mm (the frame's pose in its parent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidPose {
    /// The rotation, the frame's axes as columns in the parent.
    pub rotation: Matrix3<f64>,
    /// The frame's origin in the parent, mm.
    pub translation_mm: Vector3<f64>,
}

impl RigidPose {
    /// The identity pose.
    pub fn identity() -> RigidPose {
        RigidPose {
            rotation: Matrix3::identity(),
            translation_mm: Vector3::zeros(),
        }
    }

    /// The pose with rotation vector `rotvec_rad` (axis times angle) and translation.
    pub fn from_rotvec(rotvec_rad: [f64; 3], translation_mm: [f64; 3]) -> RigidPose {
        RigidPose {
            rotation: *Rotation3::new(Vector3::from(rotvec_rad)).matrix(),
            translation_mm: Vector3::from(translation_mm),
        }
    }

    /// The composition `self * other` (other's pose expressed in self's parent).
    pub fn mul(&self, other: &RigidPose) -> RigidPose {
        RigidPose {
            rotation: self.rotation * other.rotation,
            translation_mm: self.rotation * other.translation_mm + self.translation_mm,
        }
    }

    /// The inverse pose (the parent in the frame).
    pub fn inverse(&self) -> RigidPose {
        let rt = self.rotation.transpose();
        RigidPose {
            rotation: rt,
            translation_mm: -(rt * self.translation_mm),
        }
    }

    /// The rotation vector of the rotation (axis times angle, rad).
    pub fn rotvec_rad(&self) -> Vector3<f64> {
        log_rotation(&self.rotation)
    }

    /// The angle between this pose's rotation and `other`'s, degrees.
    pub fn angle_to_deg(&self, other: &RigidPose) -> f64 {
        let m = self.rotation.transpose() * other.rotation;
        // atan2 of the sine and cosine: accurate near 0, where acos of the trace is not.
        let cos = ((m.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
        let sin = Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        )
        .norm()
            / 2.0;
        sin.atan2(cos).to_degrees()
    }
}

/// Which AX = XB method solves the rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HandEyeMethod {
    /// Tsai and Lenz (1989): modified Rodrigues vectors, linear least squares.
    Tsai,
    /// Park and Martin (1994): the rotations' logarithms, a Procrustes problem.
    Park,
}

impl HandEyeMethod {
    /// The method's name as the command line takes it.
    pub fn name(self) -> &'static str {
        match self {
            HandEyeMethod::Tsai => "tsai",
            HandEyeMethod::Park => "park",
        }
    }
}

/// Why a hand-eye transform or a point fit could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandEyeError {
    /// Fewer poses or points than the method needs.
    #[error("{what}: {got} given, at least {need} needed")]
    TooFew {
        /// What was counted (`pose pairs`, `points`).
        what: &'static str,
        /// How many were given.
        got: usize,
        /// How many the method needs.
        need: usize,
    },
    /// Two lists that must pair one to one differ in length.
    #[error("{what}: {left} against {right}: they must pair one to one")]
    Mismatch {
        /// What was paired.
        what: &'static str,
        /// The first list's length.
        left: usize,
        /// The second's.
        right: usize,
    },
    /// A value that is NaN or infinite, or a matrix that is not a rotation.
    #[error("{0}")]
    NotFinite(String),
    /// Every pose has the same rotation: the motions turn by nothing, so the rotation of
    /// X is not observed.
    #[error(
        "degenerate pose set: all poses have the same rotation (the largest turn between two \
         poses is {largest_deg:.4} degrees; at least {need_deg} needed): turn the gripper \
         between poses"
    )]
    SameRotation {
        /// The largest angle between two poses' rotations, degrees.
        largest_deg: f64,
        /// The least the method asks for, degrees.
        need_deg: f64,
    },
    /// Every motion turns about one axis: X is free to turn about it.
    #[error(
        "degenerate pose set: every motion turns about the same axis (the second axis's \
         spread is {spread_deg:.4} degrees; at least {need_deg} needed): turn the gripper \
         about two different axes"
    )]
    ParallelAxes {
        /// The root of the second eigenvalue of the motions' rotation vectors' scatter,
        /// degrees.
        spread_deg: f64,
        /// The least the method asks for, degrees.
        need_deg: f64,
    },
    /// The points of a fit all lie on one line, or at one place: the rotation about that
    /// line is not observed.
    #[error(
        "degenerate point set: the points lie on one line (their spread across it is \
         {spread_mm:.4} mm; at least {need_mm} mm needed): add a point off the line"
    )]
    CollinearPoints {
        /// The root of the second eigenvalue of the points' scatter, mm.
        spread_mm: f64,
        /// The least the fit asks for, mm.
        need_mm: f64,
    },
}

/// The least turn between two poses, degrees, for the rotation to count as observed: an
/// order above the rotation noise of a PnP on a 20-view calibrated camera (hundredths of
/// a degree). Plausible from 0.1 to 5.
pub const MIN_TURN_DEG: f64 = 1.0;

/// The least spread of the motions' rotation axes, degrees (the root of the second
/// eigenvalue of their rotation vectors' scatter): as [`MIN_TURN_DEG`], about a second
/// axis. Plausible from 0.1 to 5.
pub const MIN_AXIS_SPREAD_DEG: f64 = 0.5;

/// The skew matrix of `v`: skew(v) w = v x w.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// The rotation vector of a rotation matrix (its logarithm), rad.
fn log_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    Rotation3::from_matrix_unchecked(*r).scaled_axis()
}

/// Whether `r` is a rotation to 1e-6.
fn is_rotation(r: &Matrix3<f64>) -> bool {
    r.iter().all(|v| v.is_finite())
        && (r.transpose() * r - Matrix3::identity()).norm() < 1e-6
        && (r.determinant() - 1.0).abs() < 1e-6
}

fn check_poses(what: &str, poses: &[RigidPose]) -> Result<(), HandEyeError> {
    for (i, p) in poses.iter().enumerate() {
        if !is_rotation(&p.rotation) || !p.translation_mm.iter().all(|v| v.is_finite()) {
            return Err(HandEyeError::NotFinite(format!(
                "{what}[{i}] is not a finite rigid pose"
            )));
        }
    }
    Ok(())
}

/// The motions A_ij = G_j^-1 G_i and B_ij = C_j C_i^-1 of every pair i < j, OpenCV's order.
fn motions(g: &[RigidPose], c: &[RigidPose]) -> Vec<(RigidPose, RigidPose)> {
    let mut out = Vec::with_capacity(g.len() * g.len().saturating_sub(1) / 2);
    for i in 0..g.len() {
        for j in i + 1..g.len() {
            out.push((g[j].inverse().mul(&g[i]), c[j].mul(&c[i].inverse())));
        }
    }
    out
}

/// Refuses a pose set whose motions do not fix a rotation: all the same rotation, or all
/// turning about one axis.
fn check_motions(pairs: &[(RigidPose, RigidPose)]) -> Result<(), HandEyeError> {
    let mut largest = 0.0f64;
    let mut scatter = Matrix3::zeros();
    for (a, _) in pairs {
        let w = a.rotvec_rad();
        largest = largest.max(w.norm().to_degrees());
        // The axis's direction alone: a motion's sign does not matter.
        scatter += w * w.transpose();
    }
    if largest < MIN_TURN_DEG {
        return Err(HandEyeError::SameRotation {
            largest_deg: largest,
            need_deg: MIN_TURN_DEG,
        });
    }
    let mut eig = SymmetricEigen::new(scatter / pairs.len() as f64).eigenvalues;
    eig.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    let spread = eig[1].max(0.0).sqrt().to_degrees();
    if spread < MIN_AXIS_SPREAD_DEG {
        return Err(HandEyeError::ParallelAxes {
            spread_deg: spread,
            need_deg: MIN_AXIS_SPREAD_DEG,
        });
    }
    Ok(())
}

/// The unit quaternion's vector part of `r` (OpenCV's `rot2quatMinimal`: the scalar part
/// taken >= 0).
fn quat_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = nalgebra::UnitQuaternion::from_matrix(r);
    let v = q.imag();
    if q.w < 0.0 { -v } else { v }
}

/// The rotation of the unit quaternion with vector part `v` and scalar part >= 0.
fn quat_from_vector(v: &Vector3<f64>) -> Matrix3<f64> {
    let w = (1.0 - v.norm_squared()).max(0.0).sqrt();
    let q =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, v[0], v[1], v[2]));
    *q.to_rotation_matrix().matrix()
}

/// Least squares of an overdetermined `a x = b` (SVD), or `None` when it has no solution.
fn least_squares(a: nalgebra::DMatrix<f64>, b: nalgebra::DVector<f64>) -> Option<Vector3<f64>> {
    let svd = a.svd(true, true);
    let x = svd.solve(&b, 1e-12).ok()?;
    (x.len() == 3 && x.iter().all(|v| v.is_finite())).then(|| Vector3::new(x[0], x[1], x[2]))
}

fn tsai_rotation(pairs: &[(RigidPose, RigidPose)]) -> Option<Matrix3<f64>> {
    let n = pairs.len();
    let mut a = nalgebra::DMatrix::zeros(3 * n, 3);
    let mut b = nalgebra::DVector::zeros(3 * n);
    for (k, (ga, cb)) in pairs.iter().enumerate() {
        let pg = 2.0 * quat_vector(&ga.rotation);
        let pc = 2.0 * quat_vector(&cb.rotation);
        a.view_mut((3 * k, 0), (3, 3)).copy_from(&skew(&(pg + pc)));
        b.rows_mut(3 * k, 3).copy_from(&(pc - pg));
    }
    let p_prime = least_squares(a, b)?;
    let p = 2.0 * p_prime / (1.0 + p_prime.norm_squared()).sqrt();
    Some(quat_from_vector(&(p / 2.0)))
}

fn park_rotation(pairs: &[(RigidPose, RigidPose)]) -> Option<Matrix3<f64>> {
    let mut m = Matrix3::zeros();
    for (ga, cb) in pairs {
        m += cb.rotvec_rad() * ga.rotvec_rad().transpose();
    }
    // (M^T M)^-1/2 by its eigen-decomposition.
    let e = SymmetricEigen::new(m.transpose() * m);
    if e.eigenvalues.iter().any(|&l| l.is_nan() || l <= 1e-18) {
        return None;
    }
    let d = Matrix3::from_diagonal(&e.eigenvalues.map(|l| 1.0 / l.sqrt()));
    let r = e.eigenvectors * d * e.eigenvectors.transpose() * m.transpose();
    is_rotation(&r).then_some(r)
}

fn translation(pairs: &[(RigidPose, RigidPose)], rx: &Matrix3<f64>) -> Option<Vector3<f64>> {
    let n = pairs.len();
    let mut a = nalgebra::DMatrix::zeros(3 * n, 3);
    let mut b = nalgebra::DVector::zeros(3 * n);
    for (k, (ga, cb)) in pairs.iter().enumerate() {
        a.view_mut((3 * k, 0), (3, 3))
            .copy_from(&(ga.rotation - Matrix3::identity()));
        b.rows_mut(3 * k, 3)
            .copy_from(&(rx * cb.translation_mm - ga.translation_mm));
    }
    least_squares(a, b)
}

/// The camera's pose in the gripper from `gripper2base[i]` and `target2cam[i]` (OpenCV's
/// `calibrateHandEye` with `CALIB_HAND_EYE_TSAI` or `_PARK`); for eye-to-hand pass the
/// base's poses in the gripper and get the camera's pose in the base.
pub fn calibrate_hand_eye(
    gripper2base: &[RigidPose],
    target2cam: &[RigidPose],
    method: HandEyeMethod,
) -> Result<RigidPose, HandEyeError> {
    if gripper2base.len() != target2cam.len() {
        return Err(HandEyeError::Mismatch {
            what: "gripper poses against target poses",
            left: gripper2base.len(),
            right: target2cam.len(),
        });
    }
    if gripper2base.len() < 3 {
        return Err(HandEyeError::TooFew {
            what: "pose pairs",
            got: gripper2base.len(),
            need: 3,
        });
    }
    check_poses("gripper2base", gripper2base)?;
    check_poses("target2cam", target2cam)?;
    let pairs = motions(gripper2base, target2cam);
    check_motions(&pairs)?;
    let rotation = match method {
        HandEyeMethod::Tsai => tsai_rotation(&pairs),
        HandEyeMethod::Park => park_rotation(&pairs),
    }
    .ok_or_else(|| {
        HandEyeError::NotFinite(format!(
            "the {} rotation has no solution on these poses",
            method.name()
        ))
    })?;
    let t = translation(&pairs, &rotation).ok_or_else(|| {
        HandEyeError::NotFinite("the translation has no solution on these poses".into())
    })?;
    Ok(RigidPose {
        rotation,
        translation_mm: t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Eye-in-hand poses of a known X: target fixed in the base, camera on the gripper.
    fn synthetic(n: usize, seed: u64, noise: f64) -> (Vec<RigidPose>, Vec<RigidPose>, RigidPose) {
        let x = RigidPose::from_rotvec([0.1, -0.2, 0.3], [30.0, -10.0, 80.0]);
        let target2base = RigidPose::from_rotvec([0.0, 0.05, 1.0], [600.0, 50.0, 0.0]);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut g = Vec::new();
        let mut c = Vec::new();
        for _ in 0..n {
            let gi = RigidPose::from_rotvec(
                [
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-1.0..1.0),
                ],
                [
                    rng.random_range(400.0..800.0),
                    rng.random_range(-200.0..200.0),
                    rng.random_range(300.0..500.0),
                ],
            );
            // target2cam = (gripper2base * cam2gripper)^-1 * target2base
            let mut ci = gi.mul(&x).inverse().mul(&target2base);
            if noise > 0.0 {
                let d = RigidPose::from_rotvec(
                    [0.0; 3].map(|_: f64| rng.random_range(-noise..noise) * 1e-3),
                    [0.0; 3].map(|_: f64| rng.random_range(-noise..noise)),
                );
                ci = d.mul(&ci);
            }
            g.push(gi);
            c.push(ci);
        }
        (g, c, x)
    }

    #[test]
    fn both_methods_recover_an_exact_x() {
        let (g, c, x) = synthetic(10, 1, 0.0);
        for method in [HandEyeMethod::Tsai, HandEyeMethod::Park] {
            let got = calibrate_hand_eye(&g, &c, method).unwrap();
            assert!(got.angle_to_deg(&x) < 1e-5, "{method:?}");
            assert!((got.translation_mm - x.translation_mm).norm() < 1e-6);
        }
    }

    #[test]
    fn noisy_poses_give_x_within_their_noise() {
        let (g, c, x) = synthetic(15, 2, 0.05);
        for method in [HandEyeMethod::Tsai, HandEyeMethod::Park] {
            let got = calibrate_hand_eye(&g, &c, method).unwrap();
            assert!(got.angle_to_deg(&x) < 0.02, "{method:?}");
            assert!((got.translation_mm - x.translation_mm).norm() < 0.3);
        }
    }

    #[test]
    fn degenerate_pose_sets_are_refused_by_cause() {
        let (g, c, _) = synthetic(6, 3, 0.0);
        // One rotation throughout.
        let same: Vec<RigidPose> = g
            .iter()
            .map(|p| RigidPose {
                rotation: g[0].rotation,
                ..*p
            })
            .collect();
        let err = calibrate_hand_eye(&same, &c, HandEyeMethod::Park).unwrap_err();
        assert!(matches!(err, HandEyeError::SameRotation { .. }), "{err}");
        assert!(err.to_string().contains("same rotation"));
        // Every motion about the vertical.
        let about_z: Vec<RigidPose> = (0..6)
            .map(|k| RigidPose::from_rotvec([0.0, 0.0, 0.3 * k as f64], [500.0, 0.0, 400.0]))
            .collect();
        let err = calibrate_hand_eye(&about_z, &c, HandEyeMethod::Tsai).unwrap_err();
        assert!(matches!(err, HandEyeError::ParallelAxes { .. }), "{err}");
        assert!(matches!(
            calibrate_hand_eye(&g[..2], &c[..2], HandEyeMethod::Tsai),
            Err(HandEyeError::TooFew { .. })
        ));
        assert!(matches!(
            calibrate_hand_eye(&g, &c[..5], HandEyeMethod::Tsai),
            Err(HandEyeError::Mismatch { .. })
        ));
        let mut bad = g.clone();
        bad[1].translation_mm[0] = f64::NAN;
        assert!(matches!(
            calibrate_hand_eye(&bad, &c, HandEyeMethod::Park),
            Err(HandEyeError::NotFinite(_))
        ));
    }
}
