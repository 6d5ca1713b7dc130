//! Zhang's camera calibration (Zhang 2000, "A flexible new technique for camera
//! calibration"): a homography per view of the planar target, the closed form of the
//! intrinsics from the image of the absolute conic that the homographies constrain, each
//! view's pose from its homography, then Levenberg-Marquardt over every parameter (fx, fy,
//! cx, cy, k1, k2, p1, p2, [k3] and each view's six) on the reprojection error, with each
//! parameter's standard error from (J^T J)^-1 scaled by the residual variance, as
//! OpenCV's `calibrateCamera` reports `stdDeviationsIntrinsics`.
//!
//! Pixel coordinates are OpenCV's: the centre of pixel (i, j) is at (j, i).

use super::error::CalibrationError;
use super::target::{Target, TargetPose, project_camera_point, rodrigues};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// How to calibrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationOptions {
    /// Whether k3 (the r^6 term) is estimated; fixed at 0 otherwise, as OpenCV's
    /// `CALIB_FIX_K3` (a lens of a normal field needs no k3).
    pub k3: bool,
    /// The most Levenberg-Marquardt iterations (OpenCV's default is 30; 200 leaves room
    /// for poorly started sets).
    pub max_iterations: usize,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            k3: false,
            max_iterations: 200,
        }
    }
}

/// The names of the intrinsic parameters, in the order of [`CameraEstimate::std_errors`].
pub const INTRINSIC_NAMES: [&str; 9] = ["fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"];

/// A calibrated camera: OpenCV's camera matrix and distortion, with their uncertainties and
/// the views' poses.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraEstimate {
    /// The image size the camera was calibrated at, px.
    pub image_size_px: [u32; 2],
    /// Focal length along x, px.
    pub fx_px: f64,
    /// Focal length along y, px.
    pub fy_px: f64,
    /// Principal point x (pixel centres at integers), px.
    pub cx_px: f64,
    /// Principal point y, px.
    pub cy_px: f64,
    /// Distortion `[k1, k2, p1, p2, k3]` (OpenCV's order).
    pub k: [f64; 5],
    /// The standard error of fx, fy, cx, cy, k1, k2, p1, p2, k3 (0 for a fixed k3).
    pub std_errors: [f64; 9],
    /// RMS reprojection error over all points, px.
    pub rms_px: f64,
    /// RMS reprojection error per view, px.
    pub view_rms_px: Vec<f64>,
    /// Each view's target pose in the camera frame (the views' PnP).
    pub poses: Vec<TargetPose>,
    /// Levenberg-Marquardt iterations made.
    pub iterations: usize,
}

impl CameraEstimate {
    /// fx, fy, cx, cy, k1, k2, p1, p2, k3 in the order of [`INTRINSIC_NAMES`].
    pub fn intrinsics(&self) -> [f64; 9] {
        let k = self.k;
        [
            self.fx_px, self.fy_px, self.cx_px, self.cy_px, k[0], k[1], k[2], k[3], k[4],
        ]
    }

    /// The pixel where a point of the target frame (mm) appears in view `view`.
    pub fn project(&self, view: usize, p: [f64; 3]) -> Option<[f64; 2]> {
        let pose = self.poses.get(view)?;
        project_camera_point(
            [self.fx_px, self.fy_px, self.cx_px, self.cy_px],
            &self.k,
            pose.to_camera(p),
        )
    }
}

/// The smallest ratio of the fourth to the first singular value of Zhang's constraint
/// matrix (on image coordinates scaled to about 1) that the views may give: views whose
/// planes are parallel give 0 up to the points' noise (their constraints are those of
/// one view), 20 views tilted by 10-35 degrees give 1e-2 to 1e-1.
const MIN_CONSTRAINT_RATIO: f64 = 1e-4;

/// Calibrates a camera from the target's points (OpenCV pixel coordinates) seen in each of
/// `views`, ordered as [`Target::points_mm`].
pub fn calibrate(
    views: &[Vec<[f64; 2]>],
    target: &Target,
    image_size_px: [u32; 2],
    options: CalibrationOptions,
) -> Result<CameraEstimate, CalibrationError> {
    target.check().map_err(CalibrationError::BadTarget)?;
    if views.len() < 3 {
        return Err(CalibrationError::TooFewViews { views: views.len() });
    }
    let object = target.points_mm();
    for (i, v) in views.iter().enumerate() {
        if v.len() != object.len() {
            return Err(CalibrationError::PointCount {
                view: i,
                found: v.len(),
                expected: object.len(),
            });
        }
        if v.iter().flatten().any(|c| !c.is_finite()) {
            return Err(CalibrationError::Degenerate {
                why: format!("view {i} has a point that is not a number"),
            });
        }
    }
    let homographies: Vec<Matrix3<f64>> = views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            homography(&object, v).ok_or_else(|| CalibrationError::Degenerate {
                why: format!("view {i}: its points give no homography (collinear or repeated)"),
            })
        })
        .collect::<Result<_, _>>()?;
    let k = closed_form(&homographies, image_size_px)?;
    let poses: Vec<TargetPose> = homographies.iter().map(|h| pose_from(h, &k)).collect();
    let start = ZhangParams {
        intrinsics: [k[(0, 0)], k[(1, 1)], k[(0, 2)], k[(1, 2)]],
        k: [0.0; 5],
        poses,
    };
    refine(start, &object, views, image_size_px, options)
}

/// The camera's tilt from the plane of a target lying flat in a view, degrees (about the
/// camera's x axis, then its y axis: the scene's `camera.tilt_deg` convention), from the
/// view's detected points (OpenCV's pixels) through `estimate`: the points undistorted,
/// the plane's homography, the target's pose from it (Zhang's section 3.1) and so its
/// normal in the camera. `None` when the points give no pose.
pub fn flat_view_tilt_deg(
    points_px: &[[f64; 2]],
    target: &Target,
    estimate: &CameraEstimate,
) -> Option<[f64; 2]> {
    let object = target.points_mm();
    if points_px.len() != object.len() {
        return None;
    }
    let (fx, fy, cx, cy) = (
        estimate.fx_px,
        estimate.fy_px,
        estimate.cx_px,
        estimate.cy_px,
    );
    let k = &estimate.k;
    let undistorted: Vec<[f64; 2]> = points_px
        .iter()
        .map(|p| {
            let (xd, yd) = ((p[0] - cx) / fx, (p[1] - cy) / fy);
            let (mut x, mut y) = (xd, yd);
            // The fixed point of OpenCV's `undistortPoints`; 20 steps reach 1e-12 px at
            // the scene's lenses.
            for _ in 0..20 {
                let d = super::target::distort5(k, x, y);
                x += xd - d[0];
                y += yd - d[1];
            }
            [cx + fx * x, cy + fy * y]
        })
        .collect();
    let h = homography(&object, &undistorted)?;
    let km = Matrix3::new(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0);
    let r = pose_from(&h, &km).rotation();
    // The target's normal in the camera, pointing away from it: the straight-down
    // camera's z axis, which in the tilted camera is (sin ay cos ax, -sin ax, cos ay cos ax).
    let mut n = [r[0][2], r[1][2], r[2][2]];
    if n[2] < 0.0 {
        n = n.map(|v| -v);
    }
    let about_x_deg = (-n[1]).clamp(-1.0, 1.0).asin().to_degrees();
    let about_y_deg = n[0].atan2(n[2]).to_degrees();
    (about_x_deg.is_finite() && about_y_deg.is_finite()).then_some([about_x_deg, about_y_deg])
}

/// The homography taking target points (x, y) to image points, by the normalised DLT
/// (Hartley's conditioning), scaled to `h33 = 1` when possible.
pub(super) fn homography(object: &[[f64; 3]], image: &[[f64; 2]]) -> Option<Matrix3<f64>> {
    let n = object.len();
    if n < 4 {
        return None;
    }
    let norm = |pts: &[[f64; 2]]| -> Option<Matrix3<f64>> {
        let m = n as f64;
        let (mx, my) = (
            pts.iter().map(|p| p[0]).sum::<f64>() / m,
            pts.iter().map(|p| p[1]).sum::<f64>() / m,
        );
        let d = pts
            .iter()
            .map(|p| (p[0] - mx).hypot(p[1] - my))
            .sum::<f64>()
            / m;
        (d > 1e-12).then(|| {
            let s = std::f64::consts::SQRT_2 / d;
            Matrix3::new(s, 0.0, -s * mx, 0.0, s, -s * my, 0.0, 0.0, 1.0)
        })
    };
    let obj2: Vec<[f64; 2]> = object.iter().map(|p| [p[0], p[1]]).collect();
    let (ta, tb) = (norm(&obj2)?, norm(image)?);
    let apply = |t: &Matrix3<f64>, p: [f64; 2]| {
        let v = t * Vector3::new(p[0], p[1], 1.0);
        [v[0] / v[2], v[1] / v[2]]
    };
    let mut a = DMatrix::<f64>::zeros(2 * n, 9);
    for i in 0..n {
        let [x, y] = apply(&ta, obj2[i]);
        let [u, v] = apply(&tb, image[i]);
        let rows = [
            [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u],
            [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v],
        ];
        for (r, row) in rows.iter().enumerate() {
            for (c, val) in row.iter().enumerate() {
                a[(2 * i + r, c)] = *val;
            }
        }
    }
    let h = smallest_right_singular(&a)?;
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let h = tb.try_inverse()? * hn * ta;
    let s = h[(2, 2)];
    let h = if s.abs() > 1e-12 { h / s } else { h / h.norm() };
    h.iter().all(|v| v.is_finite()).then_some(h)
}

/// The unit vector x minimising |A x| (the right singular vector of the smallest singular
/// value), with the singular values in descending order.
fn smallest_right_singular(a: &DMatrix<f64>) -> Option<DVector<f64>> {
    let (_, v) = singular(a)?;
    Some(v.column(v.ncols() - 1).into_owned())
}

/// The singular values (descending) and right singular vectors (columns, in that order)
/// of `a`, from the symmetric eigen-decomposition of A^T A (A has few columns).
fn singular(a: &DMatrix<f64>) -> Option<(Vec<f64>, DMatrix<f64>)> {
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let svd = a.clone().svd(false, true);
    let vt = svd.v_t?;
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let n = a.ncols();
    // A wide matrix has fewer singular values than columns: its null space is the rest.
    if order.len() < n {
        let full = (a.transpose() * a).symmetric_eigen();
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&i, &j| full.eigenvalues[j].total_cmp(&full.eigenvalues[i]));
        let values = idx
            .iter()
            .map(|&i| full.eigenvalues[i].max(0.0).sqrt())
            .collect();
        let v = DMatrix::from_fn(n, n, |r, c| full.eigenvectors[(r, idx[c])]);
        return Some((values, v));
    }
    let values = order.iter().map(|&i| svd.singular_values[i]).collect();
    let v = DMatrix::from_fn(n, n, |r, c| vt[(order[c], r)]);
    Some((values, v))
}

/// Zhang's closed form with zero skew: the camera matrix from the homographies, on image
/// coordinates scaled to about 1 (so that the constraints are conditioned and the check
/// of their rank means the same at any image size).
fn closed_form(
    homographies: &[Matrix3<f64>],
    image_size_px: [u32; 2],
) -> Result<Matrix3<f64>, CalibrationError> {
    let (w, h) = (image_size_px[0] as f64, image_size_px[1] as f64);
    let s = (w + h) / 2.0;
    let t = Matrix3::new(
        1.0 / s,
        0.0,
        -w / 2.0 / s,
        0.0,
        1.0 / s,
        -h / 2.0 / s,
        0.0,
        0.0,
        1.0,
    );
    // Zero skew: b12 is left out, and b = (B11, B22, B13, B23, B33).
    let row = |h: &Matrix3<f64>, i: usize, j: usize| -> [f64; 5] {
        let (hi, hj) = (h.column(i), h.column(j));
        [
            hi[0] * hj[0],
            hi[1] * hj[1],
            hi[2] * hj[0] + hi[0] * hj[2],
            hi[2] * hj[1] + hi[1] * hj[2],
            hi[2] * hj[2],
        ]
    };
    let mut v = DMatrix::<f64>::zeros(2 * homographies.len(), 5);
    for (k, h) in homographies.iter().enumerate() {
        let hn = t * h;
        let hn = hn / hn.norm();
        let a = row(&hn, 0, 1);
        let b11 = row(&hn, 0, 0);
        let b22 = row(&hn, 1, 1);
        for c in 0..5 {
            v[(2 * k, c)] = a[c];
            v[(2 * k + 1, c)] = b11[c] - b22[c];
        }
    }
    let (sv, vecs) = singular(&v).ok_or_else(|| CalibrationError::Degenerate {
        why: "the homographies are not finite".into(),
    })?;
    let ratio = sv[3] / sv[0].max(1e-300);
    // A ratio that is not a number is degenerate too.
    if ratio.is_nan() || ratio < MIN_CONSTRAINT_RATIO {
        return Err(CalibrationError::Degenerate {
            why: format!(
                "the target's planes in the {} views are parallel (or nearly): the \
                 homographies constrain the intrinsics no more than one view does \
                 (constraint ratio {ratio:.1e} < {MIN_CONSTRAINT_RATIO:.0e})",
                homographies.len()
            ),
        });
    }
    let b = vecs.column(4);
    let sign = if b[0] < 0.0 { -1.0 } else { 1.0 };
    let [b11, b22, b13, b23, b33] = [0, 1, 2, 3, 4].map(|i| sign * b[i]);
    let not_conic = || CalibrationError::Degenerate {
        why: "the views give no positive-definite image of the absolute conic (too few \
              or too similar tilts)"
            .into(),
    };
    if b11 <= 0.0 || b22 <= 0.0 {
        return Err(not_conic());
    }
    let v0 = -b23 / b22;
    let lambda = b33 - (b13 * b13 + v0 * (-b11 * b23)) / b11;
    if lambda <= 0.0 {
        return Err(not_conic());
    }
    let alpha = (lambda / b11).sqrt();
    let beta = (lambda / b22).sqrt();
    let u0 = -b13 * alpha * alpha / lambda;
    let kn = Matrix3::new(alpha, 0.0, u0, 0.0, beta, v0, 0.0, 0.0, 1.0);
    let k = t.try_inverse().ok_or_else(not_conic)? * kn;
    if k.iter().all(|x| x.is_finite()) && k[(0, 0)] > 0.0 && k[(1, 1)] > 0.0 {
        Ok(k)
    } else {
        Err(not_conic())
    }
}

/// A view's pose from its homography and the camera matrix (Zhang's section 3.1), the
/// rotation made orthonormal by SVD, the target in front of the camera.
pub(super) fn pose_from(h: &Matrix3<f64>, k: &Matrix3<f64>) -> TargetPose {
    let ki = k.try_inverse().unwrap_or_else(Matrix3::identity);
    let (h1, h2, h3) = (ki * h.column(0), ki * h.column(1), ki * h.column(2));
    let mut lambda = 1.0 / h1.norm().max(1e-300);
    if (lambda * h3)[2] < 0.0 {
        lambda = -lambda;
    }
    let r1 = lambda * h1;
    let r2 = lambda * h2;
    let r3 = r1.cross(&r2);
    let t = lambda * h3;
    let q = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = q.svd(true, true);
    let r = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => u * vt,
        _ => Matrix3::identity(),
    };
    let rows = [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]);
    TargetPose::from_matrix(rows, [t[0], t[1], t[2]])
}

/// Every parameter of the calibration.
#[derive(Clone, Debug)]
struct ZhangParams {
    intrinsics: [f64; 4],
    k: [f64; 5],
    poses: Vec<TargetPose>,
}

/// The free intrinsic parameters: fx, fy, cx, cy, k1, k2, p1, p2 and k3 by option.
fn intrinsic_count(options: &CalibrationOptions) -> usize {
    if options.k3 { 9 } else { 8 }
}

impl ZhangParams {
    fn to_vector(&self, n_int: usize) -> Vec<f64> {
        let mut x = Vec::with_capacity(n_int + 6 * self.poses.len());
        x.extend_from_slice(&self.intrinsics);
        x.extend_from_slice(&self.k[..n_int - 4]);
        for p in &self.poses {
            x.extend_from_slice(&p.rvec);
            x.extend_from_slice(&p.tvec_mm);
        }
        x
    }

    fn from_vector(x: &[f64], n_int: usize, views: usize) -> ZhangParams {
        let mut k = [0.0; 5];
        k[..n_int - 4].copy_from_slice(&x[4..n_int]);
        let poses = (0..views)
            .map(|v| {
                let o = n_int + 6 * v;
                TargetPose {
                    rvec: [x[o], x[o + 1], x[o + 2]],
                    tvec_mm: [x[o + 3], x[o + 4], x[o + 5]],
                }
            })
            .collect();
        ZhangParams {
            intrinsics: [x[0], x[1], x[2], x[3]],
            k,
            poses,
        }
    }
}

/// The residuals (projected minus observed, x then y) of one view.
fn view_residuals(
    intrinsics: [f64; 4],
    k: &[f64; 5],
    pose: &TargetPose,
    object: &[[f64; 3]],
    image: &[[f64; 2]],
    out: &mut [f64],
) {
    let r = rodrigues(pose.rvec);
    let t = pose.tvec_mm;
    for (i, (p, m)) in object.iter().zip(image).enumerate() {
        let q = [0, 1, 2].map(|a| r[a][0] * p[0] + r[a][1] * p[1] + r[a][2] * p[2] + t[a]);
        // A point behind the camera costs as much as one far off the frame.
        let uv = project_camera_point(intrinsics, k, q).unwrap_or([1e6, 1e6]);
        out[2 * i] = uv[0] - m[0];
        out[2 * i + 1] = uv[1] - m[1];
    }
}

/// All residuals.
fn residuals(p: &ZhangParams, object: &[[f64; 3]], views: &[Vec<[f64; 2]>]) -> Vec<f64> {
    let m = 2 * object.len();
    let mut r = vec![0.0; m * views.len()];
    for (v, image) in views.iter().enumerate() {
        view_residuals(
            p.intrinsics,
            &p.k,
            &p.poses[v],
            object,
            image,
            &mut r[v * m..(v + 1) * m],
        );
    }
    r
}

/// The step of a central difference for parameter `x`: a millionth of its size, with a
/// floor at the size of the smallest parameter that matters (a distortion coefficient of
/// 1e-4 moves a corner point by a hundredth of a pixel).
fn step(x: f64) -> f64 {
    1e-6 * x.abs().max(1e-2)
}

/// The Jacobian of the residuals by central differences: the intrinsics move every view,
/// a view's pose only its own rows.
fn jacobian(x: &[f64], n_int: usize, object: &[[f64; 3]], views: &[Vec<[f64; 2]>]) -> DMatrix<f64> {
    let m = 2 * object.len();
    let n = x.len();
    let mut j = DMatrix::<f64>::zeros(m * views.len(), n);
    let mut xp = x.to_vec();
    for c in 0..n_int {
        let h = step(x[c]);
        xp[c] = x[c] + h;
        let rp = residuals(
            &ZhangParams::from_vector(&xp, n_int, views.len()),
            object,
            views,
        );
        xp[c] = x[c] - h;
        let rm = residuals(
            &ZhangParams::from_vector(&xp, n_int, views.len()),
            object,
            views,
        );
        xp[c] = x[c];
        for r in 0..rp.len() {
            j[(r, c)] = (rp[r] - rm[r]) / (2.0 * h);
        }
    }
    let p = ZhangParams::from_vector(x, n_int, views.len());
    let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
    for (v, image) in views.iter().enumerate() {
        for a in 0..6 {
            let c = n_int + 6 * v + a;
            let h = step(x[c]);
            let mut pose = p.poses[v];
            let set = |pose: &mut TargetPose, val: f64| {
                if a < 3 {
                    pose.rvec[a] = val;
                } else {
                    pose.tvec_mm[a - 3] = val;
                }
            };
            set(&mut pose, x[c] + h);
            view_residuals(p.intrinsics, &p.k, &pose, object, image, &mut rp);
            set(&mut pose, x[c] - h);
            view_residuals(p.intrinsics, &p.k, &pose, object, image, &mut rm);
            for r in 0..m {
                j[(v * m + r, c)] = (rp[r] - rm[r]) / (2.0 * h);
            }
        }
    }
    j
}

fn sum_sq(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// Levenberg-Marquardt (Marquardt's scaling of the damping by the diagonal of J^T J) from
/// `start`, then the standard errors at the minimum.
fn refine(
    start: ZhangParams,
    object: &[[f64; 3]],
    views: &[Vec<[f64; 2]>],
    image_size_px: [u32; 2],
    options: CalibrationOptions,
) -> Result<CameraEstimate, CalibrationError> {
    let n_int = intrinsic_count(&options);
    let nv = views.len();
    let mut x = start.to_vector(n_int);
    let mut r = residuals(&start, object, views);
    let mut cost = sum_sq(&r);
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        let j = jacobian(&x, n_int, object, views);
        let jt = j.transpose();
        let jtj = &jt * &j;
        let g = &jt * DVector::from_column_slice(&r);
        let mut accepted = false;
        // Raise the damping until a step lowers the cost (or no step can).
        while lambda < 1e16 {
            let mut a = jtj.clone();
            for d in 0..a.nrows() {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(delta) = a.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let xn: Vec<f64> = x.iter().zip(delta.iter()).map(|(a, b)| a + b).collect();
            let pn = ZhangParams::from_vector(&xn, n_int, nv);
            let rn = residuals(&pn, object, views);
            let cn = sum_sq(&rn);
            if cn.is_finite() && cn <= cost {
                let small_step = delta
                    .iter()
                    .zip(&x)
                    .all(|(d, v)| d.abs() <= 1e-12 * v.abs().max(1e-2));
                let small_gain = cost - cn <= 1e-14 * cost.max(1e-300);
                (x, r, cost) = (xn, rn, cn);
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                converged = small_step || small_gain;
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            // No step lowers the cost: a minimum to the precision of the residuals.
            converged =
                g.amax() <= 1e-6 * (cost.sqrt() + 1e-9) * (jtj.diagonal().amax().sqrt() + 1e-9);
            break;
        }
        if converged {
            break;
        }
    }
    let m = r.len();
    let rms_px = (cost / (m as f64 / 2.0)).sqrt();
    if !converged || !rms_px.is_finite() {
        return Err(CalibrationError::NotConverged { iterations, rms_px });
    }
    let p = ZhangParams::from_vector(&x, n_int, nv);
    let j = jacobian(&x, n_int, object, views);
    let jtj = j.transpose() * &j;
    let dof = m.saturating_sub(x.len()).max(1) as f64;
    let sigma2 = cost / dof;
    let cov = jtj.try_inverse();
    let mut std_errors = [0.0; 9];
    if let Some(cov) = cov {
        for (i, s) in std_errors.iter_mut().enumerate().take(n_int) {
            *s = (sigma2 * cov[(i, i)]).max(0.0).sqrt();
        }
    }
    let per = 2 * object.len();
    let view_rms_px = (0..nv)
        .map(|v| (sum_sq(&r[v * per..(v + 1) * per]) / object.len() as f64).sqrt())
        .collect();
    Ok(CameraEstimate {
        image_size_px,
        fx_px: p.intrinsics[0],
        fy_px: p.intrinsics[1],
        cx_px: p.intrinsics[2],
        cy_px: p.intrinsics[3],
        k: p.k,
        std_errors,
        rms_px,
        view_rms_px,
        poses: p.poses,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::target::TargetPattern;

    /// Synthetic views of the checker through a known camera, exact to rounding.
    fn synthetic(tilts: &[[f64; 3]], k: [f64; 5]) -> (Target, Vec<Vec<[f64; 2]>>) {
        let t = Target::default_for(TargetPattern::Checker);
        let obj = t.points_mm();
        let views = tilts
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let pose = TargetPose {
                    rvec: *r,
                    tvec_mm: [-50.0 + 3.0 * i as f64, -30.0, 480.0 + 5.0 * i as f64],
                };
                obj.iter()
                    .map(|p| {
                        project_camera_point([1600.0, 1602.0, 319.5, 239.5], &k, pose.to_camera(*p))
                            .unwrap()
                    })
                    .collect()
            })
            .collect();
        (t, views)
    }

    #[test]
    fn recovers_an_exact_camera() {
        let k = [-0.08, 0.05, 0.0003, -0.0002, 0.0];
        let tilts = [
            [0.3, 0.0, 0.1],
            [0.0, 0.35, -0.2],
            [-0.25, 0.2, 0.0],
            [0.1, -0.3, 1.5],
        ];
        let (t, views) = synthetic(&tilts, k);
        let e = calibrate(&views, &t, [640, 480], CalibrationOptions::default()).unwrap();
        assert!(e.rms_px < 1e-6, "{e:?}");
        assert!((e.fx_px - 1600.0).abs() < 1e-3 && (e.fy_px - 1602.0).abs() < 1e-3);
        assert!((e.cx_px - 319.5).abs() < 1e-3 && (e.cy_px - 239.5).abs() < 1e-3);
        for (got, want) in e.k.iter().zip(&k) {
            assert!((got - want).abs() < 1e-6, "{:?}", e.k);
        }
    }

    #[test]
    fn parallel_views_are_degenerate() {
        let tilts = [
            [0.3, 0.0, 0.0],
            [0.3, 0.0, 0.0],
            [0.3, 0.0, 0.0],
            [0.3, 0.0, 0.0],
        ];
        let (t, views) = synthetic(&tilts, [0.0; 5]);
        let e = calibrate(&views, &t, [640, 480], CalibrationOptions::default());
        assert!(
            matches!(e, Err(CalibrationError::Degenerate { .. })),
            "{e:?}"
        );
        let two = &views[..2];
        let e = calibrate(two, &t, [640, 480], CalibrationOptions::default());
        assert!(matches!(e, Err(CalibrationError::TooFewViews { views: 2 })));
    }
}
