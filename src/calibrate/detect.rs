//! The target's points found to sub-pixel in a frame of any camera (8-bit grey, or RGB
//! taken to grey), in the order of [`Target::points_mm`]:
//!
//! - a checker's inner corners: saddle points of the smoothed image's Hessian, kept where
//!   a ring round them reads dark-light-dark-light, refined by the gradient condition of
//!   OpenCV's `cornerSubPix` (every gradient in a window orthogonal to the vector from
//!   the corner), on the pixel grid rather than on a resampled window;
//! - a dot grid's centres: dark blobs below Otsu's threshold, as round as a tilted disc
//!   and enclosed by the light plate, each at the centroid of its grey-weighted area
//!   (the light level less the grey, over the blob and a 2 px rim).
//!
//! The points are then ordered by growing a lattice from one point to its neighbours
//! (each step predicted from the last, which follows perspective and distortion), matched
//! to the target's lattice by one of the square's eight symmetries, the mirror images
//! refused (the printed face is seen from the front). A checker whose rows plus columns
//! are odd is oriented by the colour of its first square; other targets (and every dot
//! grid, which is symmetric under a half turn) start at the end nearer the image's top
//! left, as OpenCV's detectors do.
//!
//! Pixel coordinates are OpenCV's: the centre of pixel (i, j) is at (j, i).

use super::error::CalibrationError;
use super::target::{Target, TargetPattern};
use image::GrayImage;
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// The smallest frame side the detector looks at, px.
const MIN_SIDE_PX: u32 = 16;
/// The most candidate points kept, per target point: the strongest of them.
const CANDIDATES_PER_POINT: usize = 6;
/// How far (in lattice steps) a predicted neighbour may lie from the point it snaps to.
const SNAP_FRACTION: f64 = 0.3;
/// The most seeds a lattice is grown from before the frame is given up.
const MAX_SEEDS: usize = 40;

/// A frame's pixels as f32 grey levels.
struct Grey {
    w: usize,
    h: usize,
    px: Vec<f32>,
}

impl Grey {
    fn of(image: &GrayImage) -> Grey {
        Grey {
            w: image.width() as usize,
            h: image.height() as usize,
            px: image.as_raw().iter().map(|&g| g as f32).collect(),
        }
    }

    fn at(&self, x: usize, y: usize) -> f32 {
        self.px[y * self.w + x]
    }

    /// Bilinear read at OpenCV coordinates, the border repeated.
    fn sample(&self, x: f64, y: f64) -> f64 {
        let cx = x.clamp(0.0, (self.w - 1) as f64);
        let cy = y.clamp(0.0, (self.h - 1) as f64);
        let (x0, y0) = (cx.floor() as usize, cy.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.w - 1), (y0 + 1).min(self.h - 1));
        let (fx, fy) = (cx - x0 as f64, cy - y0 as f64);
        let g = |x: usize, y: usize| self.at(x, y) as f64;
        let top = g(x0, y0) * (1.0 - fx) + g(x1, y0) * fx;
        let bottom = g(x0, y1) * (1.0 - fx) + g(x1, y1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// The image smoothed by a Gaussian of `sigma` px (separable, border repeated).
    fn blurred(&self, sigma: f64) -> Grey {
        let r = (3.0 * sigma).ceil() as isize;
        let k: Vec<f32> = (-r..=r)
            .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
            .collect();
        let s: f32 = k.iter().sum();
        let k: Vec<f32> = k.iter().map(|v| v / s).collect();
        let (w, h) = (self.w as isize, self.h as isize);
        let mut tmp = vec![0f32; self.px.len()];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0f32;
                for (i, kv) in k.iter().enumerate() {
                    let xx = (x + i as isize - r).clamp(0, w - 1);
                    acc += kv * self.px[(y * w + xx) as usize];
                }
                tmp[(y * w + x) as usize] = acc;
            }
        }
        let mut out = vec![0f32; self.px.len()];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0f32;
                for (i, kv) in k.iter().enumerate() {
                    let yy = (y + i as isize - r).clamp(0, h - 1);
                    acc += kv * tmp[(yy * w + x) as usize];
                }
                out[(y * w + x) as usize] = acc;
            }
        }
        Grey {
            w: self.w,
            h: self.h,
            px: out,
        }
    }
}

/// Reads a frame file (PNG or PGM; 8-bit grey, or RGB taken to grey by Rec. 601 luma as
/// OpenCV's `cvtColor` does).
pub fn read_frame(path: &Path) -> Result<GrayImage, CalibrationError> {
    let bad = |why: String| CalibrationError::BadFrame {
        path: path.to_path_buf(),
        why,
    };
    let reader = image::ImageReader::open(path)
        .map_err(|e| bad(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| bad(e.to_string()))?;
    let img = reader.decode().map_err(|e| bad(e.to_string()))?;
    Ok(img.to_luma8())
}

/// Finds the target's points in `image` (OpenCV pixel coordinates, in the order of
/// [`Target::points_mm`]).
pub fn detect(image: &GrayImage, target: &Target) -> Result<Vec<[f64; 2]>, CalibrationError> {
    detect_named(image, target, "the frame")
}

/// [`detect`] on a frame file, the error naming it.
pub fn detect_in_file(path: &Path, target: &Target) -> Result<Vec<[f64; 2]>, CalibrationError> {
    let image = read_frame(path)?;
    detect_named(&image, target, &path.display().to_string())
}

/// [`detect`], the error naming the frame `frame`.
pub fn detect_named(
    image: &GrayImage,
    target: &Target,
    frame: &str,
) -> Result<Vec<[f64; 2]>, CalibrationError> {
    target.check().map_err(CalibrationError::BadTarget)?;
    let none = |why: String| CalibrationError::NoTarget {
        frame: frame.to_string(),
        pattern: target.pattern.name(),
        rows: target.rows,
        cols: target.cols,
        why,
    };
    if image.width() < MIN_SIDE_PX || image.height() < MIN_SIDE_PX {
        return Err(none(format!(
            "the frame is {} x {} px, smaller than {MIN_SIDE_PX} px a side",
            image.width(),
            image.height()
        )));
    }
    let grey = Grey::of(image);
    let (lo, hi) = grey
        .px
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    if hi - lo < 20.0 {
        return Err(none(format!(
            "the frame has no contrast (grey levels {lo} to {hi})"
        )));
    }
    let (candidates, strength): (Vec<[f64; 2]>, &str) = match target.pattern {
        TargetPattern::Checker => (checker_candidates(&grey), "saddle points"),
        TargetPattern::Circles => (dot_candidates(&grey), "round dark blobs"),
    };
    let expected = target.point_count();
    if candidates.len() < expected {
        return Err(none(format!(
            "{} {strength} found, the target has {expected}",
            candidates.len()
        )));
    }
    let ordered = order(&candidates, target, &grey).ok_or_else(|| {
        none(format!(
            "{} {strength} found, but none of their lattices is the target's {} x {}",
            candidates.len(),
            target.rows,
            target.cols
        ))
    })?;
    Ok(match target.pattern {
        TargetPattern::Checker => refine_corners(&grey, &ordered, target),
        TargetPattern::Circles => ordered,
    })
}

/// Candidate inner corners: the strongest saddle points of the image smoothed by 1.5 px,
/// each a local maximum over 7 x 7 px, kept when a ring of 5 px round it reads
/// dark-light-dark-light and is symmetric under a half turn.
fn checker_candidates(grey: &Grey) -> Vec<[f64; 2]> {
    let s = grey.blurred(1.5);
    let (w, h) = (s.w, s.h);
    let mut resp = vec![0f32; w * h];
    for y in 2..h - 2 {
        for x in 2..w - 2 {
            let g =
                |dx: isize, dy: isize| s.at((x as isize + dx) as usize, (y as isize + dy) as usize);
            let ixx = g(1, 0) - 2.0 * g(0, 0) + g(-1, 0);
            let iyy = g(0, 1) - 2.0 * g(0, 0) + g(0, -1);
            let ixy = (g(1, 1) - g(1, -1) - g(-1, 1) + g(-1, -1)) / 4.0;
            resp[y * w + x] = (ixy * ixy - ixx * iyy).max(0.0);
        }
    }
    let max = resp.iter().cloned().fold(0f32, f32::max);
    if max <= 0.0 {
        return Vec::new();
    }
    let floor = 0.01 * max;
    let mut peaks = Vec::new();
    let r = 3usize;
    for y in r..h.saturating_sub(r) {
        for x in r..w.saturating_sub(r) {
            let v = resp[y * w + x];
            if v <= floor {
                continue;
            }
            let mut is_max = true;
            'n: for yy in y - r..=y + r {
                for xx in x - r..=x + r {
                    let u = resp[yy * w + xx];
                    // Ties go to the first in scan order.
                    if u > v || (u == v && (yy, xx) < (y, x)) {
                        is_max = false;
                        break 'n;
                    }
                }
            }
            if is_max {
                peaks.push((v, x, y));
            }
        }
    }
    peaks.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.2, a.1).cmp(&(b.2, b.1))));
    let mut out = Vec::new();
    for (_, x, y) in peaks.into_iter().take(4000) {
        if is_saddle_ring(&s, x as f64, y as f64) {
            out.push([x as f64, y as f64]);
        }
    }
    out
}

/// Whether the ring of 5 px round (x, y) alternates dark, light, dark, light with enough
/// contrast, and reads the same half a turn on (an X junction; an L corner or an edge
/// changes twice).
fn is_saddle_ring(s: &Grey, x: f64, y: f64) -> bool {
    const N: usize = 32;
    let ring: Vec<f64> = (0..N)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / N as f64;
            s.sample(x + 5.0 * a.cos(), y + 5.0 * a.sin())
        })
        .collect();
    let (lo, hi) = ring
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let contrast = hi - lo;
    if contrast < 15.0 {
        return false;
    }
    let mid = (lo + hi) / 2.0;
    let asym = (0..N / 2)
        .map(|i| (ring[i] - ring[i + N / 2]).abs())
        .sum::<f64>()
        / (N / 2) as f64;
    if asym > 0.25 * contrast {
        return false;
    }
    // Sign changes round the ring (the wrap included), with hysteresis of a tenth of
    // the contrast.
    let band = 0.1 * contrast;
    let states: Vec<bool> = ring
        .iter()
        .filter_map(|v| {
            if *v > mid + band {
                Some(true)
            } else if *v < mid - band {
                Some(false)
            } else {
                None
            }
        })
        .collect();
    let changes = (0..states.len())
        .filter(|&i| states[i] != states[(i + 1) % states.len()])
        .count();
    changes == 4
}

/// Candidate dot centres: the round dark blobs below Otsu's threshold, at the centroid of
/// their grey-weighted area.
fn dot_candidates(grey: &Grey) -> Vec<[f64; 2]> {
    let t = otsu(&grey.px);
    let (w, h) = (grey.w, grey.h);
    let dark: Vec<bool> = grey.px.iter().map(|&v| v < t).collect();
    let mut label = vec![u32::MAX; w * h];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    let max_area = w * h / 20;
    for start in 0..w * h {
        if !dark[start] || label[start] != u32::MAX {
            continue;
        }
        let id = out.len() as u32 + 1;
        let mut pixels = Vec::new();
        stack.push(start);
        label[start] = id;
        let mut touches = false;
        while let Some(i) = stack.pop() {
            pixels.push(i);
            let (x, y) = (i % w, i / w);
            if x == 0 || y == 0 || x == w - 1 || y == h - 1 {
                touches = true;
            }
            let mut push = |j: usize| {
                if dark[j] && label[j] == u32::MAX {
                    label[j] = id;
                    stack.push(j);
                }
            };
            if x > 0 {
                push(i - 1);
            }
            if x + 1 < w {
                push(i + 1);
            }
            if y > 0 {
                push(i - w);
            }
            if y + 1 < h {
                push(i + w);
            }
            // A background component the size of the frame is not walked to its end.
            if pixels.len() > max_area {
                touches = true;
            }
        }
        let accepted = !touches && pixels.len() >= 12 && round_enough(&pixels, w);
        out.push(if accepted {
            weighted_centre(grey, &pixels, &label, id, t)
        } else {
            None
        });
    }
    out.into_iter().flatten().collect()
}

/// Whether a blob's area is that of the ellipse of its second moments (a disc seen at a
/// tilt), within 20 %, and it is no more than 4 times longer than wide.
fn round_enough(pixels: &[usize], w: usize) -> bool {
    let n = pixels.len() as f64;
    let (mut sx, mut sy) = (0.0, 0.0);
    for &i in pixels {
        sx += (i % w) as f64;
        sy += (i / w) as f64;
    }
    let (mx, my) = (sx / n, sy / n);
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for &i in pixels {
        let (dx, dy) = ((i % w) as f64 - mx, (i / w) as f64 - my);
        cxx += dx * dx;
        cyy += dy * dy;
        cxy += dx * dy;
    }
    // A pixel's own extent adds 1/12 px^2 to each axis.
    let (cxx, cyy, cxy) = (cxx / n + 1.0 / 12.0, cyy / n + 1.0 / 12.0, cxy / n);
    let det = cxx * cyy - cxy * cxy;
    if det <= 0.0 {
        return false;
    }
    let ratio = n / (4.0 * std::f64::consts::PI * det.sqrt());
    let tr = cxx + cyy;
    let disc = ((cxx - cyy).powi(2) + 4.0 * cxy * cxy).sqrt();
    let (l1, l2) = ((tr + disc) / 2.0, (tr - disc) / 2.0);
    (0.8..=1.2).contains(&ratio) && l2 > 0.0 && l1 / l2 <= 16.0
}

/// The centroid of a blob's grey-weighted area: over the blob grown by 2 px, each pixel
/// weighted by how much darker than the light level round it it is; `None` if the blob
/// is not enclosed by pixels above the threshold.
fn weighted_centre(
    grey: &Grey,
    pixels: &[usize],
    label: &[u32],
    id: u32,
    threshold: f32,
) -> Option<[f64; 2]> {
    let w = grey.w;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for &i in pixels {
        let (x, y) = (i % w, i / w);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    const GROW: usize = 2;
    let bx0 = x0.saturating_sub(GROW + 2);
    let by0 = y0.saturating_sub(GROW + 2);
    let bx1 = (x1 + GROW + 2).min(grey.w - 1);
    let by1 = (y1 + GROW + 2).min(grey.h - 1);
    let (bw, bh) = (bx1 - bx0 + 1, by1 - by0 + 1);
    // Distance (chessboard) to the blob within the box, by two passes.
    let mut d = vec![u32::MAX / 2; bw * bh];
    for y in 0..bh {
        for x in 0..bw {
            if label[(by0 + y) * w + bx0 + x] == id {
                d[y * bw + x] = 0;
            }
        }
    }
    for y in 0..bh {
        for x in 0..bw {
            let mut v = d[y * bw + x];
            if x > 0 {
                v = v.min(d[y * bw + x - 1] + 1);
            }
            if y > 0 {
                v = v.min(d[(y - 1) * bw + x] + 1);
                if x > 0 {
                    v = v.min(d[(y - 1) * bw + x - 1] + 1);
                }
                if x + 1 < bw {
                    v = v.min(d[(y - 1) * bw + x + 1] + 1);
                }
            }
            d[y * bw + x] = v;
        }
    }
    for y in (0..bh).rev() {
        for x in (0..bw).rev() {
            let mut v = d[y * bw + x];
            if x + 1 < bw {
                v = v.min(d[y * bw + x + 1] + 1);
            }
            if y + 1 < bh {
                v = v.min(d[(y + 1) * bw + x] + 1);
                if x + 1 < bw {
                    v = v.min(d[(y + 1) * bw + x + 1] + 1);
                }
                if x > 0 {
                    v = v.min(d[(y + 1) * bw + x - 1] + 1);
                }
            }
            d[y * bw + x] = v;
        }
    }
    // The light level: the median of the ring just outside the grown blob, which must
    // be light (the plate round a dot).
    let mut ring = Vec::new();
    for y in 0..bh {
        for x in 0..bw {
            let dv = d[y * bw + x] as usize;
            if dv > GROW && dv <= GROW + 2 {
                ring.push(grey.at(bx0 + x, by0 + y));
            }
        }
    }
    if ring.is_empty() {
        return None;
    }
    ring.sort_by(f32::total_cmp);
    let light = ring[ring.len() / 2] as f64;
    let dark_ring = ring.iter().filter(|&&v| v < threshold).count();
    if light <= threshold as f64 || dark_ring * 4 > ring.len() {
        return None;
    }
    let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for y in 0..bh {
        for x in 0..bw {
            if d[y * bw + x] as usize <= GROW {
                let g = grey.at(bx0 + x, by0 + y) as f64;
                let wgt = (light - g).max(0.0);
                sw += wgt;
                sx += wgt * (bx0 + x) as f64;
                sy += wgt * (by0 + y) as f64;
            }
        }
    }
    (sw > 0.0).then(|| [sx / sw, sy / sw])
}

/// Otsu's threshold of the grey levels (between-class variance at its maximum).
fn otsu(px: &[f32]) -> f32 {
    let mut hist = [0u64; 256];
    for &v in px {
        hist[v.clamp(0.0, 255.0) as usize] += 1;
    }
    let total = px.len() as f64;
    let sum: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum();
    let (mut wb, mut sb, mut best, mut at) = (0.0, 0.0, -1.0, 128usize);
    for (t, &c) in hist.iter().enumerate() {
        wb += c as f64;
        if wb == 0.0 {
            continue;
        }
        let wf = total - wb;
        if wf == 0.0 {
            break;
        }
        sb += t as f64 * c as f64;
        let (mb, mf) = (sb / wb, (sum - sb) / wf);
        let between = wb * wf * (mb - mf).powi(2);
        if between > best {
            best = between;
            at = t;
        }
    }
    at as f32 + 0.5
}

/// The target's lattice in the coordinates the detector grows: a checker's (column,
/// row); a dot grid's diagonal steps ((a + b) / 2, (a - b) / 2), in which its nearest
/// neighbours are one step apart.
fn target_lattice(target: &Target) -> Vec<[i64; 2]> {
    target
        .lattice()
        .into_iter()
        .map(|[a, b]| match target.pattern {
            TargetPattern::Checker => [a, b],
            TargetPattern::Circles => [(a + b) / 2, (a - b) / 2],
        })
        .collect()
}

/// The candidates ordered as the target's points, or `None` if no lattice grown from any
/// seed is the target's.
fn order(pts: &[[f64; 2]], target: &Target, grey: &Grey) -> Option<Vec<[f64; 2]>> {
    let expected = target_lattice(target);
    let keep = (CANDIDATES_PER_POINT * expected.len()).min(pts.len());
    let pts = &pts[..keep];
    // Seeds from the middle of the candidates outwards: the target fills the middle.
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = pts.iter().map(|p| p[1]).sum::<f64>() / n;
    let mut seeds: Vec<usize> = (0..pts.len()).collect();
    seeds.sort_by(|&a, &b| {
        let da = (pts[a][0] - mx).hypot(pts[a][1] - my);
        let db = (pts[b][0] - mx).hypot(pts[b][1] - my);
        da.total_cmp(&db).then(a.cmp(&b))
    });
    for &seed in seeds.iter().take(MAX_SEEDS) {
        let Some(grid) = grow(pts, seed) else {
            continue;
        };
        if grid.len() != expected.len() {
            continue;
        }
        if let Some(ordered) = match_lattice(&grid, pts, &expected, target, grey) {
            return Some(ordered);
        }
    }
    None
}

/// The lattice grown from `seed`: lattice coordinates to candidate index.
fn grow(pts: &[[f64; 2]], seed: usize) -> Option<HashMap<[i64; 2], usize>> {
    let near = |p: [f64; 2], skip: &dyn Fn(usize) -> bool| -> Option<(usize, f64)> {
        pts.iter()
            .enumerate()
            .filter(|(i, _)| !skip(*i))
            .map(|(i, q)| (i, (q[0] - p[0]).hypot(q[1] - p[1])))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    };
    let s = pts[seed];
    let (n1, d1) = near(s, &|i| i == seed)?;
    let u = [pts[n1][0] - s[0], pts[n1][1] - s[1]];
    // The second axis: the nearest neighbour more than 35 degrees off the first.
    let mut by_dist: Vec<(usize, f64)> = pts
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != seed && *i != n1)
        .map(|(i, q)| (i, (q[0] - s[0]).hypot(q[1] - s[1])))
        .collect();
    by_dist.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (n2, _) = by_dist.iter().take(8).copied().find(|&(i, d)| {
        let v = [pts[i][0] - s[0], pts[i][1] - s[1]];
        let cos = (u[0] * v[0] + u[1] * v[1]) / (d1 * d);
        cos.abs() < 35f64.to_radians().cos() && d < 1.8 * d1
    })?;
    let v = [pts[n2][0] - s[0], pts[n2][1] - s[1]];
    let mut at: HashMap<[i64; 2], usize> = HashMap::new();
    let mut used: HashSet<usize> = HashSet::new();
    // Each node's local steps along the two axes.
    let mut steps: HashMap<[i64; 2], [[f64; 2]; 2]> = HashMap::new();
    let mut queue = std::collections::VecDeque::new();
    for (c, i) in [([0, 0], seed), ([1, 0], n1), ([0, 1], n2)] {
        at.insert(c, i);
        used.insert(i);
        steps.insert(c, [u, v]);
        queue.push_back(c);
    }
    while let Some(c) = queue.pop_front() {
        let x = pts[at[&c]];
        let local = steps[&c];
        for (axis, sign) in [(0usize, 1i64), (0, -1), (1, 1), (1, -1)] {
            let mut nc = c;
            nc[axis] += sign;
            if at.contains_key(&nc) {
                continue;
            }
            // Continue the line through the node when its other side is known.
            let mut back = c;
            back[axis] -= sign;
            let step = match at.get(&back) {
                Some(&b) => [x[0] - pts[b][0], x[1] - pts[b][1]],
                None => local[axis].map(|q| q * sign as f64),
            };
            let len = step[0].hypot(step[1]);
            let pred = [x[0] + step[0], x[1] + step[1]];
            let Some((j, d)) = near(pred, &|i| used.contains(&i)) else {
                continue;
            };
            if d > SNAP_FRACTION * len {
                continue;
            }
            at.insert(nc, j);
            used.insert(j);
            let mut ns = local;
            let q = pts[j];
            ns[axis] = [(q[0] - x[0]) * sign as f64, (q[1] - x[1]) * sign as f64];
            steps.insert(nc, ns);
            queue.push_back(nc);
            if at.len() > pts.len() {
                return None;
            }
        }
    }
    Some(at)
}

/// The eight symmetries of the square lattice.
const SYMMETRIES: [[i64; 4]; 8] = [
    [1, 0, 0, 1],
    [0, -1, 1, 0],
    [-1, 0, 0, -1],
    [0, 1, -1, 0],
    [-1, 0, 0, 1],
    [1, 0, 0, -1],
    [0, 1, 1, 0],
    [0, -1, -1, 0],
];

/// The grown lattice matched to the target's: the orderings by a symmetry and a shift
/// that are not mirror images, the one the pattern's orientation picks.
fn match_lattice(
    grid: &HashMap<[i64; 2], usize>,
    pts: &[[f64; 2]],
    expected: &[[i64; 2]],
    target: &Target,
    grey: &Grey,
) -> Option<Vec<[f64; 2]>> {
    let min_of = |it: &mut dyn Iterator<Item = [i64; 2]>| {
        it.fold([i64::MAX, i64::MAX], |m, c| {
            [m[0].min(c[0]), m[1].min(c[1])]
        })
    };
    let emin = min_of(&mut expected.iter().copied());
    let mut orderings: Vec<Vec<[f64; 2]>> = Vec::new();
    let object = target.points_mm();
    for s in SYMMETRIES {
        let map = |c: [i64; 2]| [s[0] * c[0] + s[1] * c[1], s[2] * c[0] + s[3] * c[1]];
        let gmin = min_of(&mut grid.keys().map(|&c| map(c)));
        let moved: HashMap<[i64; 2], usize> = grid
            .iter()
            .map(|(&c, &i)| {
                let m = map(c);
                ([m[0] - gmin[0] + emin[0], m[1] - gmin[1] + emin[1]], i)
            })
            .collect();
        let Some(ordered) = expected
            .iter()
            .map(|e| moved.get(e).map(|&i| pts[i]))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        if affine_determinant(&object, &ordered) > 0.0 {
            orderings.push(ordered);
        }
    }
    if orderings.is_empty() {
        return None;
    }
    if target.pattern == TargetPattern::Checker && (target.rows + target.cols) % 2 == 1 {
        let c = target.cols as usize;
        if let Some(o) = orderings.iter().find(|o| first_square_is_dark(grey, o, c)) {
            return Some(o.clone());
        }
    }
    orderings
        .into_iter()
        .min_by(|a, b| (a[0][0] + a[0][1]).total_cmp(&(b[0][0] + b[0][1])))
}

/// The determinant of the least-squares affine map from the target's plane to the image:
/// positive when the printed face is seen from the front (both frames have y down).
fn affine_determinant(object: &[[f64; 3]], image: &[[f64; 2]]) -> f64 {
    let n = object.len() as f64;
    let (mx, my) = (
        object.iter().map(|p| p[0]).sum::<f64>() / n,
        object.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    let (mu, mv) = (
        image.iter().map(|p| p[0]).sum::<f64>() / n,
        image.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    let (mut sux, mut suy, mut svx, mut svy) = (0.0, 0.0, 0.0, 0.0);
    for (p, q) in object.iter().zip(image) {
        let (x, y, u, v) = (p[0] - mx, p[1] - my, q[0] - mu, q[1] - mv);
        sxx += x * x;
        syy += y * y;
        sxy += x * y;
        sux += u * x;
        suy += u * y;
        svx += v * x;
        svy += v * y;
    }
    let det_s = sxx * syy - sxy * sxy;
    if det_s.abs() < 1e-12 {
        return 0.0;
    }
    // A = [[sux, suy], [svx, svy]] S^-1; its determinant has the sign of the numerator.
    (sux * svy - suy * svx) / det_s
}

/// Whether the square before corner 0 (diagonally) is darker than its neighbour along the
/// first row, as the target's first square is.
fn first_square_is_dark(grey: &Grey, o: &[[f64; 2]], cols: usize) -> bool {
    let (p0, p1, pr) = (o[0], o[1], o[cols]);
    let a = [p1[0] - p0[0], p1[1] - p0[1]];
    let b = [pr[0] - p0[0], pr[1] - p0[1]];
    let first = [p0[0] - (a[0] + b[0]) / 2.0, p0[1] - (a[1] + b[1]) / 2.0];
    let next = [p0[0] + (a[0] - b[0]) / 2.0, p0[1] + (a[1] - b[1]) / 2.0];
    grey.sample(first[0], first[1]) < grey.sample(next[0], next[1])
}

/// OpenCV's `cornerSubPix` for each corner: the point q where every gradient g of the
/// window is orthogonal to (p - q), by Gaussian-weighted least squares iterated to a
/// ten-thousandth of a pixel. The window's half side is 5 px (OpenCV's usual (5, 5)), less
/// where the corners stand closer than 16 px.
fn refine_corners(grey: &Grey, pts: &[[f64; 2]], target: &Target) -> Vec<[f64; 2]> {
    let c = target.cols as usize;
    let mut min_d = f64::MAX;
    for (i, p) in pts.iter().enumerate() {
        for j in [i + 1, i + c] {
            if j < pts.len() && (j != i + 1 || (i + 1) % c != 0) {
                min_d = min_d.min((pts[j][0] - p[0]).hypot(pts[j][1] - p[1]));
            }
        }
    }
    let half = ((0.32 * min_d).floor() as i64).clamp(2, 5);
    pts.iter().map(|&p| corner_sub_pix(grey, p, half)).collect()
}

/// One corner's `cornerSubPix` with a Gaussian window of `half` px (OpenCV's weight
/// exp(-d^2 / half^2)), on the pixel grid: the pixels round q, their gradients by central
/// differences, each weighed by its distance from q. OpenCV reads a window centred on q
/// by bilinear interpolation instead; that read is a two-tap filter whose skew changes
/// with q's fraction of a pixel, and it pulls the corner by up to 0.025 px as a sine of
/// that fraction (measured on rendered checkers). On the grid nothing is resampled; the
/// weight, cut where it falls to exp(-4) and lowered by that much so that it is
/// continuous, moves smoothly with q.
fn corner_sub_pix(grey: &Grey, start: [f64; 2], half: i64) -> [f64; 2] {
    let mut q = start;
    let hf = half as f64;
    let reach = 2 * half;
    let cut = (-4.0f64).exp();
    for _ in 0..40 {
        let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (cx, cy) = (q[0].round() as i64, q[1].round() as i64);
        for y in (cy - reach).max(1)..=(cy + reach).min(grey.h as i64 - 2) {
            for x in (cx - reach).max(1)..=(cx + reach).min(grey.w as i64 - 2) {
                let (dx, dy) = (x as f64 - q[0], y as f64 - q[1]);
                let wgt = (-(dx * dx + dy * dy) / (hf * hf)).exp() - cut;
                if wgt <= 0.0 {
                    continue;
                }
                let (xu, yu) = (x as usize, y as usize);
                let gx = f64::from(grey.at(xu + 1, yu) - grey.at(xu - 1, yu)) / 2.0;
                let gy = f64::from(grey.at(xu, yu + 1) - grey.at(xu, yu - 1)) / 2.0;
                let (gxx, gxy, gyy) = (gx * gx * wgt, gx * gy * wgt, gy * gy * wgt);
                let (x, y) = (x as f64, y as f64);
                a11 += gxx;
                a12 += gxy;
                a22 += gyy;
                b1 += gxx * x + gxy * y;
                b2 += gxy * x + gyy * y;
            }
        }
        let det = a11 * a22 - a12 * a12;
        if det.abs() < 1e-9 {
            break;
        }
        let n = [(a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det];
        // A corner that runs off its window is left where it was found.
        if (n[0] - start[0]).hypot(n[1] - start[1]) > hf || !n[0].is_finite() {
            return start;
        }
        let moved = (n[0] - q[0]).hypot(n[1] - q[1]);
        q = n;
        if moved < 1e-4 {
            break;
        }
    }
    q
}
