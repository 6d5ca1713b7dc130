//! The blur kernels of the lens and the bloom halo, and the WGSL that holds them as
//! constants (a loop over a weight array costs lavapipe several times more).

/// The bloom passes' block side, px (`shaders/bloom.wgsl`).
pub(super) const HALO_BLOCK_PX: u32 = 4;
/// The widest kernel the generated shaders hold, taps each side of the centre.
const MAX_KERNEL_RADIUS: usize = 16;

/// The lens blurs, px, for which the distortion pass applies the lens's Gaussian itself
/// at each point it reads (`shaders/distort.wgsl`): from 0.5 px, where a sampled
/// Gaussian's moments stop depending on the fraction of a pixel it is centred at (to
/// 7e-3), up to the cubic B-spline's own spread, from which on the B-spline reads.
const GAUSSIAN_FROM_PX: f64 = 0.5;

/// The variance of the cubic B-spline, px^2: four 1 px boxes of 1/12 each (a pixel's own
/// aperture is one such box).
const BSPLINE_VARIANCE_PX2: f64 = 1.0 / 3.0;

/// How the distortion pass reads the radiance where each pixel's light came from, for
/// the scene's lens blur, and what the sensor pass blurs after it.
///
/// A read whose spread or skew changed with the fraction of a pixel it reads at would
/// move edges alike over a ring of the frame (the lens's shift is coherent), which
/// biases a calibration. The cubic B-spline's weights have the same mean offset (none),
/// variance (1/3 px^2) and third moment (none) at every fraction, and it reads in four
/// bilinear taps; the Gaussian at the exact point keeps its moments to
/// exp(-2 pi^2 sigma^2) and reads in nine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Resampling {
    /// The cubic B-spline, for blurs of its own spread (0.577 px) or more; the sensor
    /// pass blurs by the Gaussian of the variance left.
    BSpline,
    /// The lens's Gaussian of this sigma (px) centred at the exact point, for blurs from
    /// 0.5 px to the B-spline's; the sensor pass blurs no further.
    Gaussian(f64),
    /// Cubic Lagrange interpolation over the 4 x 4 nearest pixels (no spread, but a
    /// fraction-dependent response), for sharper lenses; the sensor pass blurs.
    Cubic,
}

impl Resampling {
    /// The resampling for a lens blur of `sigma_px`.
    pub(super) fn for_blur(sigma_px: f64) -> Resampling {
        if sigma_px * sigma_px >= BSPLINE_VARIANCE_PX2 {
            Resampling::BSpline
        } else if sigma_px >= GAUSSIAN_FROM_PX {
            Resampling::Gaussian(sigma_px)
        } else {
            Resampling::Cubic
        }
    }

    /// The blur the sensor pass applies after this resampling for a lens blur of
    /// `sigma_px`: the variance the resampling's own spread leaves.
    pub(super) fn sensor_blur_px(self, sigma_px: f64) -> f64 {
        match self {
            Resampling::BSpline => (sigma_px * sigma_px - BSPLINE_VARIANCE_PX2).max(0.0).sqrt(),
            Resampling::Gaussian(_) => 0.0,
            Resampling::Cubic => sigma_px,
        }
    }

    /// The Gaussian's sigma the pass applies, px (0 for the others).
    pub(super) fn gaussian_sigma_px(self) -> f64 {
        match self {
            Resampling::Gaussian(sigma) => sigma,
            _ => 0.0,
        }
    }

    /// The taps either side of its point that the pass reads.
    pub(super) fn reach_px(self) -> u32 {
        match self {
            Resampling::Gaussian(sigma) => ((2.5 * sigma + 0.5).ceil() as u32).max(2),
            Resampling::BSpline | Resampling::Cubic => 2,
        }
    }
}

/// The variance of the 1D kernel `w` (weights at offsets 0..=R), px^2.
fn kernel_variance(w: &[f64]) -> f64 {
    let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
    2.0 * w
        .iter()
        .enumerate()
        .map(|(i, v)| (i * i) as f64 * v)
        .sum::<f64>()
        / total
}

/// A normalised 1D kernel (weights at offsets 0..=R) sampling a Gaussian, with the
/// variance `sigma_px`^2 exactly: for sigma up to 0.75 px the three taps (a, 1 - 2a, a),
/// a = sigma^2 / 2; wider, a Gaussian sampled out to R = ceil(2 sigma - 0.5) (at most
/// [`MAX_KERNEL_RADIUS`]) whose width is set so that the cut kernel keeps the variance.
/// `[1]` for no blur, or one under 0.1 px (a variance under 0.01 px^2).
pub(crate) fn gaussian_kernel(sigma_px: f64) -> Vec<f64> {
    if sigma_px.is_nan() || sigma_px < 0.1 {
        return vec![1.0];
    }
    let radius = ((2.0 * sigma_px - 0.5).ceil().max(1.0) as usize).min(MAX_KERNEL_RADIUS);
    if radius == 1 {
        let a = (0.5 * sigma_px * sigma_px).min(1.0 / 3.0);
        return vec![1.0 - 2.0 * a, a];
    }
    let sampled = |s: f64| -> Vec<f64> {
        let w: Vec<f64> = (0..=radius)
            .map(|i| (-0.5 * (i as f64 / s).powi(2)).exp())
            .collect();
        let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
        w.iter().map(|v| v / total).collect()
    };
    // The cut kernel's variance grows with the width: bisect for sigma^2.
    let target = sigma_px * sigma_px;
    let (mut lo, mut hi) = (0.5 * sigma_px, 4.0 * sigma_px);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if kernel_variance(&sampled(mid)) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    sampled(0.5 * (lo + hi))
}

/// The quarter-resolution sigma whose blur, with the block average and the bilinear read
/// back, spreads the halo by `radius_px` at full resolution (0 when those two alone do).
pub(super) fn halo_quarter_sigma(radius_px: f64) -> f64 {
    let b = f64::from(HALO_BLOCK_PX);
    let box_var = (b * b - 1.0) / 12.0;
    let tent_var = b * b / 6.0;
    ((radius_px * radius_px - box_var - tent_var).max(0.0) / (b * b)).sqrt()
}

/// The side of the sensor pass's tiles, px: the halo's block, so that the halo's
/// bilinear read back has the same fractions in every tile (`shaders/sensor.wgsl`).
pub(super) const TILE_PX: u32 = HALO_BLOCK_PX;

/// WGSL for one tile of the sensor pass (`// TILE` in `shaders/sensor.wgsl`): the tile's
/// radiance and its margin read once, blurred along x and then y by the lens's 1D
/// kernel `w` (weights at offsets 0..=R), the halo's nine texels round the tile's block
/// read back bilinearly at each pixel, each pixel's response, and the rows stored.
pub(super) fn sensor_tile_wgsl(w: &[f64]) -> String {
    let r = w.len().max(1) as i64 - 1;
    let t = TILE_PX as i64;
    let n = t + 2 * r;
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str("    ");
        out.push_str(&s);
        out.push('\n');
    };
    // The sum of `name(k)` over the kernel's offsets k, weighted.
    let weighted = |name: &dyn Fn(i64) -> String| -> String {
        let mut terms = vec![format!("{:e} * {}", w[0], name(0))];
        for k in 1..=r {
            terms.push(format!(
                "{:e} * ({} + {})",
                w[k as usize],
                name(-k),
                name(k)
            ));
        }
        terms.join(" + ")
    };
    for j in 0..n {
        for i in 0..n {
            line(format!(
                "let t{j}_{i} = rad(o + vec2<i32>({}, {}));",
                i - r,
                j - r
            ));
        }
    }
    for j in 0..n {
        for c in 0..t {
            let sum = weighted(&|k| format!("t{j}_{}", c + r + k));
            line(format!("let h{j}_{c} = {sum};"));
        }
    }
    for y in 0..t {
        for c in 0..t {
            let sum = weighted(&|k| format!("h{}_{c}", y + r + k));
            line(format!("let e{y}_{c} = {sum};"));
        }
    }
    // Pixel c of a tile at block X lies at X + (c + 0.5) / 4 - 0.5 in halo texels: between
    // texels X - 1 + i0 and X + i0 at the fraction f.
    let at = |c: i64| {
        let u = (c as f64 + 0.5) / t as f64 - 0.5 + 1.0;
        (u.floor() as i64, u - u.floor())
    };
    for j in 0..3 {
        for i in 0..3 {
            line(format!(
                "let g{j}_{i} = halo_texel(ho + vec2<i32>({}, {}));",
                i - 1,
                j - 1
            ));
        }
    }
    for j in 0..3 {
        for c in 0..t {
            let (i0, f) = at(c);
            line(format!(
                "let gx{j}_{c} = mix(g{j}_{i0}, g{j}_{}, {f:e});",
                i0 + 1
            ));
        }
    }
    for y in 0..t {
        let (j0, f) = at(y);
        let mut word = Vec::new();
        for c in 0..t {
            line(format!(
                "let s{y}_{c} = mix(gx{j0}_{c}, gx{}_{c}, {f:e});",
                j0 + 1
            ));
            line(format!(
                "let q{y}_{c} = respond(o + vec2<i32>({c}, {y}), e{y}_{c}, s{y}_{c}, whole);"
            ));
            word.push(format!("(q{y}_{c} << {}u)", 8 * c));
        }
        line(format!("store_row(o, {y}, {});", word.join(" | ")));
    }
    out
}

/// WGSL for the halo's 2D taps (`// BLOOM TAPS` in `shaders/bloom.wgsl`).
pub(super) fn bloom_taps_wgsl(w: &[f64]) -> String {
    let r = w.len() as i64 - 1;
    let mut out = String::new();
    for j in -r..=r {
        for i in -r..=r {
            let wij = w[i.unsigned_abs() as usize] * w[j.unsigned_abs() as usize];
            out.push_str(&format!(
                "    sum += {wij:e} * tap(p, vec2<i32>({i}, {j}));\n"
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_sum_to_one_and_have_the_variance_of_their_sigma() {
        for sigma in [0.3, 0.7, 0.75, 0.8, 1.5, 3.0, 5.0] {
            let w = gaussian_kernel(sigma);
            let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
            assert!((total - 1.0).abs() < 1e-12, "{sigma}: {total}");
            let v = kernel_variance(&w);
            assert!((v - sigma * sigma).abs() < 1e-9, "{sigma}: {v}");
            assert!(w.windows(2).all(|p| p[0] >= p[1]), "{sigma}: {w:?}");
        }
        assert_eq!(gaussian_kernel(0.0), vec![1.0]);
    }

    /// The cubic B-spline's weights (`bspline` in shaders/distort.wgsl) keep their
    /// moments at every fraction, and a distorting lens's frame spreads by the scene's
    /// blur: the resampling's own variance and the sensor's kernel after it add up to
    /// lens_blur_px^2.
    #[test]
    fn a_distorting_lens_spreads_by_the_scenes_blur() {
        let bspline = |t: f64| {
            let s = 1.0 - t;
            let (w0, w3) = (s * s * s / 6.0, t * t * t / 6.0);
            let w1 = (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0;
            [w0, w1, 1.0 - w0 - w1 - w3, w3]
        };
        for k in 0..=32 {
            let t = f64::from(k) / 32.0;
            let moment = |n: i32| -> f64 {
                let w = bspline(t);
                (0..4).map(|i| w[i] * (i as f64 - 1.0 - t).powi(n)).sum()
            };
            assert!(bspline(t).iter().all(|w| *w >= 0.0), "{t}");
            assert!(moment(1).abs() < 1e-12, "{t}: mean {}", moment(1));
            assert!((moment(2) - BSPLINE_VARIANCE_PX2).abs() < 1e-12, "{t}");
            assert!(moment(3).abs() < 1e-12, "{t}: third moment {}", moment(3));
        }
        use Resampling::*;
        for (sigma, want) in [
            (0.0, Cubic),
            (0.3, Cubic),
            (0.5, Gaussian(0.5)),
            (0.55, Gaussian(0.55)),
            (0.6, BSpline),
            (0.7, BSpline),
            (3.0, BSpline),
        ] {
            let r = Resampling::for_blur(sigma);
            assert_eq!(r, want, "{sigma}");
            let own = match r {
                BSpline => BSPLINE_VARIANCE_PX2,
                Gaussian(s) => s * s,
                Cubic => 0.0,
            };
            let sensor = kernel_variance(&gaussian_kernel(r.sensor_blur_px(sigma)));
            assert!(
                (own + sensor - sigma * sigma).abs() < 1e-9,
                "{sigma}: {r:?}"
            );
        }
    }

    #[test]
    fn the_halo_chain_spreads_by_the_bloom_radius() {
        // At 2 px the block average and the bilinear read alone are (almost) the blur.
        assert!(halo_quarter_sigma(2.0) < 0.1);
        // Wider: box + tent + (4 sigma_q)^2 = radius^2.
        let q = halo_quarter_sigma(4.0);
        let total = 15.0 / 12.0 + 16.0 / 6.0 + 16.0 * q * q;
        assert!((total - 16.0).abs() < 1e-9, "{total}");
    }
}
