//! The least-squares rigid fit of one point set onto another (Kabsch 1976; Umeyama 1991
//! without the scale): the touch-up's zone frame in the robot's base from the points the
//! camera saw in the zone frame and the tool's nominal places on them.
//!
//! Its uncertainty is the Gauss-Newton covariance at the optimum: the residuals' variance
//! s^2 = SSR / (3n - 6) times (J^T J)^-1, J the residuals' derivatives by the pose's six
//! parameters (a small turn about each base axis, then the translation). That is the
//! covariance of independent, equal-variance errors; errors common to every point (an
//! arm's systematic error in the zone) are not in the residuals and not in it.

use super::hand_eye::{HandEyeError, RigidPose};
use nalgebra::{DMatrix, Matrix3, Matrix6, SymmetricEigen, Vector3};

/// The least spread of a fit's points across their principal line, mm, for the turn about
/// it to be observed: a tenth of a millimetre is under the touch's own scatter; the
/// cell's marks spread by about 100 mm. Plausible from 0.01 to 10.
pub const MIN_POINT_SPREAD_MM: f64 = 1.0;

/// A rigid fit with its uncertainty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidFit {
    /// The pose mapping the first set onto the second: `to ~ pose * from`.
    pub pose: RigidPose,
    /// The covariance of (small turn about x, y, z in rad; translation x, y, z in mm).
    pub covariance: Matrix6<f64>,
    /// The root-mean-square residual length, mm.
    pub rms_residual_mm: f64,
    /// The largest residual length, mm.
    pub max_residual_mm: f64,
    /// How many point pairs were fitted.
    pub points: usize,
}

impl RigidFit {
    /// The standard deviation of the translation along x, y, z, mm.
    pub fn translation_sd_mm(&self) -> [f64; 3] {
        [3, 4, 5].map(|k| self.covariance[(k, k)].max(0.0).sqrt())
    }

    /// The standard deviation of the turn about x, y, z, degrees.
    pub fn rotation_sd_deg(&self) -> [f64; 3] {
        [0, 1, 2].map(|k| self.covariance[(k, k)].max(0.0).sqrt().to_degrees())
    }
}

/// The rigid pose that best maps `from[k]` onto `to[k]` in least squares, with its
/// covariance; refuses fewer than 3 pairs, non-finite points, and points on one line.
pub fn fit_rigid(from: &[[f64; 3]], to: &[[f64; 3]]) -> Result<RigidFit, HandEyeError> {
    if from.len() != to.len() {
        return Err(HandEyeError::Mismatch {
            what: "points seen against points touched",
            left: from.len(),
            right: to.len(),
        });
    }
    let n = from.len();
    if n < 3 {
        return Err(HandEyeError::TooFew {
            what: "points",
            got: n,
            need: 3,
        });
    }
    if from.iter().chain(to).flatten().any(|v| !v.is_finite()) {
        return Err(HandEyeError::NotFinite(
            "a point of the fit is NaN or infinite".into(),
        ));
    }
    let p: Vec<Vector3<f64>> = from.iter().map(|v| Vector3::from(*v)).collect();
    let q: Vec<Vector3<f64>> = to.iter().map(|v| Vector3::from(*v)).collect();
    let pc = p.iter().sum::<Vector3<f64>>() / n as f64;
    let qc = q.iter().sum::<Vector3<f64>>() / n as f64;
    for (set, c) in [(&p, pc), (&q, qc)] {
        let mut s = Matrix3::zeros();
        for v in set.iter() {
            s += (v - c) * (v - c).transpose();
        }
        let mut e = SymmetricEigen::new(s / n as f64).eigenvalues;
        e.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
        let spread = e[1].max(0.0).sqrt();
        if spread < MIN_POINT_SPREAD_MM {
            return Err(HandEyeError::CollinearPoints {
                spread_mm: spread,
                need_mm: MIN_POINT_SPREAD_MM,
            });
        }
    }
    let mut h = Matrix3::zeros();
    for (a, b) in p.iter().zip(&q) {
        h += (a - pc) * (b - qc).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Err(HandEyeError::NotFinite(
            "the fit's SVD did not converge".into(),
        ));
    };
    let v = vt.transpose();
    // A reflection is no rigid motion: the least singular direction turns the other way.
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let t = qc - r * pc;
    let mut ssr = 0.0;
    let mut max = 0.0f64;
    let mut j = DMatrix::zeros(3 * n, 6);
    for (k, (a, b)) in p.iter().zip(&q).enumerate() {
        let ra = r * a;
        let res = ra + t - b;
        ssr += res.norm_squared();
        max = max.max(res.norm());
        // d(rot(w) R a)/dw = -skew(R a); d/dt = I.
        let s = Matrix3::new(0.0, -ra[2], ra[1], ra[2], 0.0, -ra[0], -ra[1], ra[0], 0.0);
        j.view_mut((3 * k, 0), (3, 3)).copy_from(&(-s));
        j.view_mut((3 * k, 3), (3, 3))
            .copy_from(&Matrix3::identity());
    }
    let dof = (3 * n).saturating_sub(6).max(1) as f64;
    let jtj: Matrix6<f64> = (j.transpose() * &j).fixed_view::<6, 6>(0, 0).into_owned();
    let covariance = jtj
        .try_inverse()
        .map(|m| m * (ssr / dof))
        .ok_or_else(|| HandEyeError::NotFinite("the fit's normal matrix is singular".into()))?;
    Ok(RigidFit {
        pose: RigidPose {
            rotation: r,
            translation_mm: t,
        },
        covariance,
        rms_residual_mm: (ssr / n as f64).sqrt(),
        max_residual_mm: max,
        points: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<[f64; 3]> {
        vec![
            [0.0, 0.0, 0.0],
            [50.0, 0.0, 0.0],
            [0.0, 80.0, 0.0],
            [90.0, 60.0, 0.0],
            [-40.0, 30.0, 0.0],
        ]
    }

    #[test]
    fn an_exact_motion_is_recovered_with_zero_residual() {
        let pose = RigidPose::from_rotvec([0.01, -0.02, 0.7], [100.0, -50.0, 12.0]);
        let from = square();
        let to: Vec<[f64; 3]> = from
            .iter()
            .map(|a| {
                let v = pose.rotation * Vector3::from(*a) + pose.translation_mm;
                [v[0], v[1], v[2]]
            })
            .collect();
        let fit = fit_rigid(&from, &to).unwrap();
        assert!(
            fit.pose.angle_to_deg(&pose) < 1e-5,
            "{}",
            fit.pose.angle_to_deg(&pose)
        );
        assert!((fit.pose.translation_mm - pose.translation_mm).norm() < 1e-9);
        assert!(fit.rms_residual_mm < 1e-9);
    }

    #[test]
    fn the_covariance_matches_the_scatter_of_repeated_fits() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let from = square();
        let (mut xs, mut sds) = (Vec::new(), Vec::new());
        for _ in 0..400 {
            let to: Vec<[f64; 3]> = from
                .iter()
                .map(|a| a.map(|v| v + rng.random_range(-0.1..0.1)))
                .collect();
            let fit = fit_rigid(&from, &to).unwrap();
            xs.push(fit.pose.translation_mm[0]);
            sds.push(fit.translation_sd_mm()[0]);
        }
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd =
            (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt();
        let predicted = sds.iter().sum::<f64>() / sds.len() as f64;
        assert!(
            (sd / predicted - 1.0).abs() < 0.25,
            "scatter {sd}, predicted {predicted}"
        );
    }

    #[test]
    fn collinear_points_are_refused_by_cause() {
        let from: Vec<[f64; 3]> = (0..5).map(|k| [10.0 * k as f64, 0.0, 0.0]).collect();
        let err = fit_rigid(&from, &from).unwrap_err();
        assert!(matches!(err, HandEyeError::CollinearPoints { .. }), "{err}");
        assert!(err.to_string().contains("one line"));
        assert!(matches!(
            fit_rigid(&square()[..2], &square()[..2]),
            Err(HandEyeError::TooFew { .. })
        ));
        let mut bad = square();
        bad[2][1] = f64::INFINITY;
        assert!(matches!(
            fit_rigid(&bad, &square()),
            Err(HandEyeError::NotFinite(_))
        ));
    }
}
