//! Beyond the chapter: flattening the illumination before the 6.3.3 threshold.
//!
//! One frame can hold parts that differ in brightness by 2x under a light gradient whose
//! bright side is 3x the dark side, with vignetting of 40% in the corners: no single grey
//! level separates every part from the belt there. So the background (the belt's level
//! under the light) is estimated first, as a smooth surface, and the chapter's histogram
//! threshold is taken on the frame less that surface, where the belt is one narrow peak.
//!
//! The work is done on a half-resolution frame whose pixels are the mean of the middle
//! two of each 2x2 block: that halves the sensor noise and drops single impulse
//! (salt-and-pepper) pixels, at a quarter of the pixels to scan. The background is a
//! cubic surface in x and y fitted to the medians of 16 x 16 cells of that frame, with
//! the cells that parts, shadows or seams pull off it dropped in two rounds of refitting.

use image::GrayImage;

/// The half-resolution frame: each pixel the mean of the middle two grey levels of the
/// 2x2 block it stands for (a frame of odd size loses its last row or column).
pub fn half_resolution(frame: &GrayImage) -> GrayImage {
    let (w, h) = (frame.width() as usize / 2, frame.height() as usize / 2);
    let fw = frame.width() as usize;
    let px = frame.as_raw();
    let mut out = vec![0u8; w * h];
    for y in 0..h {
        let r0 = &px[2 * y * fw..2 * y * fw + 2 * w];
        let r1 = &px[(2 * y + 1) * fw..(2 * y + 1) * fw + 2 * w];
        let o = &mut out[y * w..(y + 1) * w];
        // Sixteen blocks at a time: each horizontal pair read as one 16-bit lane, split
        // into its left (low byte) and right pixel, so that the min, max and rounded mean
        // below run in signed 16-bit vector lanes (every level fits).
        let full = w / HALF_LANES * HALF_LANES;
        for x in (0..full).step_by(HALF_LANES) {
            let u: [u16; HALF_LANES] =
                bytemuck::pod_read_unaligned(&r0[2 * x..2 * x + 2 * HALF_LANES]);
            let v: [u16; HALF_LANES] =
                bytemuck::pod_read_unaligned(&r1[2 * x..2 * x + 2 * HALF_LANES]);
            let mut m = [0u8; HALF_LANES];
            for k in 0..HALF_LANES {
                let (u, v) = (u16::from_le(u[k]), u16::from_le(v[k]));
                let (a, b) = ((u & 0xff) as i16, (u >> 8) as i16);
                let (c, d) = ((v & 0xff) as i16, (v >> 8) as i16);
                let second = a.min(b).max(c.min(d));
                let third = a.max(b).min(c.max(d));
                m[k] = ((second + third + 1) >> 1) as u8;
            }
            o[x..x + HALF_LANES].copy_from_slice(&m);
        }
        for x in full..w {
            o[x] = middle_mean(r0[2 * x], r0[2 * x + 1], r1[2 * x], r1[2 * x + 1]);
        }
    }
    GrayImage::from_raw(w as u32, h as u32, out).unwrap_or_default()
}

/// The blocks that [`half_resolution`] reduces at once.
const HALF_LANES: usize = 16;

/// The mean of the middle two of four grey levels, rounded half up. Of two pairs, the
/// middle two of the four are the larger of the pairs' minima and the smaller of their
/// maxima, whichever pair each of the four came from.
#[inline(always)]
fn middle_mean(a: u8, b: u8, c: u8, d: u8) -> u8 {
    let second = a.min(b).max(c.min(d));
    let third = a.max(b).min(c.max(d));
    ((second as u16 + third as u16 + 1) >> 1) as u8
}

/// The cell size of the background fit, half-resolution px.
const CELL: usize = 16;

/// The belt's level under the light, a cubic surface over the half-resolution frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Background {
    /// The coefficients of the ten monomials x^i y^j (i + j <= 3), in normalised
    /// coordinates u = 2x/w - 1, v = 2y/h - 1.
    coef: [f64; 10],
    width: f64,
    height: f64,
    /// How far the cells that fit scatter about the surface, grey levels (robust sigma).
    pub scatter_gl: f64,
}

fn monomials(u: f64, v: f64) -> [f64; 10] {
    [
        1.0,
        u,
        v,
        u * u,
        u * v,
        v * v,
        u * u * u,
        u * u * v,
        u * v * v,
        v * v * v,
    ]
}

impl Background {
    /// Fits the background to a half-resolution frame; `None` when it is too small to
    /// hold enough cells.
    pub fn fit(half: &GrayImage) -> Option<Self> {
        let (w, h) = (half.width() as usize, half.height() as usize);
        let (nx, ny) = (w / CELL, h / CELL);
        if nx * ny < 20 {
            return None;
        }
        let px = half.as_raw();
        let mut cells: Vec<([f64; 10], f64)> = Vec::with_capacity(nx * ny);
        // Every 4th pixel of every 4th row of a cell: 16 samples, enough for a median.
        // The medians of a row of cells are taken together: sample k of every cell in one
        // array, sorted by a fixed network of min/max steps that run across the cells in
        // vector lanes.
        let mut lanes = [[0u8; MEDIAN_LANES]; 16];
        for cy in 0..ny {
            for cx0 in (0..nx).step_by(MEDIAN_LANES) {
                let span = (nx - cx0).min(MEDIAN_LANES);
                for (k, lane) in lanes.iter_mut().enumerate() {
                    let y = cy * CELL + 1 + 4 * (k / 4);
                    let x = 1 + 4 * (k % 4);
                    for (c, v) in lane.iter_mut().take(span).enumerate() {
                        *v = px[y * w + (cx0 + c) * CELL + x];
                    }
                }
                for &(i, j) in SORT16.iter() {
                    let (lo, hi) = min_max(&lanes[i], &lanes[j]);
                    (lanes[i], lanes[j]) = (lo, hi);
                }
                for (c, &median) in lanes[8].iter().take(span).enumerate() {
                    let cx = cx0 + c;
                    let u = 2.0 * ((cx as f64 + 0.5) * CELL as f64) / w as f64 - 1.0;
                    let v = 2.0 * ((cy as f64 + 0.5) * CELL as f64) / h as f64 - 1.0;
                    cells.push((monomials(u, v), median as f64));
                }
            }
        }
        let mut keep = vec![true; cells.len()];
        let mut coef = [0.0; 10];
        let mut scatter = 0.0;
        // Start from the darker half of the cells' levels: the belt is most of the frame
        // and never brighter than the parts.
        let mut levels: Vec<f64> = cells.iter().map(|c| c.1).collect();
        let mid = levels.len() / 2;
        let median_level = *levels.select_nth_unstable_by(mid, f64::total_cmp).1;
        for (k, c) in cells.iter().enumerate() {
            keep[k] = c.1 <= median_level + 8.0;
        }
        for round in 0..3 {
            coef = least_squares(&cells, &keep)?;
            let mut res: Vec<f64> = cells
                .iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(c, _)| (c.1 - dot(&coef, &c.0)).abs())
                .collect();
            if res.len() < 12 {
                return None;
            }
            let mid = res.len() / 2;
            scatter = 1.4826 * *res.select_nth_unstable_by(mid, f64::total_cmp).1;
            if round == 2 {
                break;
            }
            let limit = 3.0 * scatter.max(1.0);
            for (k, c) in cells.iter().enumerate() {
                keep[k] = (c.1 - dot(&coef, &c.0)).abs() <= limit;
            }
        }
        Some(Background {
            coef,
            width: w as f64,
            height: h as f64,
            scatter_gl: scatter,
        })
    }

    /// The background level at a half-resolution point.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let u = 2.0 * x / self.width - 1.0;
        let v = 2.0 * y / self.height - 1.0;
        dot(&self.coef, &monomials(u, v))
    }
}

/// The cells whose medians are taken together (one vector register of bytes, twice).
const MEDIAN_LANES: usize = 32;

/// The lane-wise minimum and maximum of two arrays of samples.
#[inline(always)]
fn min_max(
    a: &[u8; MEDIAN_LANES],
    b: &[u8; MEDIAN_LANES],
) -> ([u8; MEDIAN_LANES], [u8; MEDIAN_LANES]) {
    let (mut lo, mut hi) = ([0u8; MEDIAN_LANES], [0u8; MEDIAN_LANES]);
    for k in 0..MEDIAN_LANES {
        lo[k] = a[k].min(b[k]);
        hi[k] = a[k].max(b[k]);
    }
    (lo, hi)
}

/// Batcher's odd-even merge sort of 16 elements: 63 compare-exchanges (i < j) that sort
/// any input, whatever its order.
static SORT16: std::sync::LazyLock<Vec<(usize, usize)>> = std::sync::LazyLock::new(|| {
    let n = 16;
    let mut pairs = Vec::new();
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            for j in (k % p..n - k).step_by(2 * k) {
                for i in 0..k.min(n - j - k) {
                    if (i + j) / (2 * p) == (i + j + k) / (2 * p) {
                        pairs.push((i + j, i + j + k));
                    }
                }
            }
            k /= 2;
        }
        p *= 2;
    }
    pairs
});

fn dot(a: &[f64; 10], b: &[f64; 10]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The least-squares coefficients over the kept cells (normal equations, Gaussian
/// elimination with partial pivoting); `None` when they are singular.
// Row and column indices of a matrix read clearer than iterator chains here.
#[allow(clippy::needless_range_loop)]
fn least_squares(cells: &[([f64; 10], f64)], keep: &[bool]) -> Option<[f64; 10]> {
    // Every product of two monomials is a monomial u^a v^b of degree <= 6: the 55 sums of
    // the normal matrix are read from 28 moments summed once per cell.
    const EXP: [(usize, usize); 10] = [
        (0, 0),
        (1, 0),
        (0, 1),
        (2, 0),
        (1, 1),
        (0, 2),
        (3, 0),
        (2, 1),
        (1, 2),
        (0, 3),
    ];
    let mut moment = [[0.0f64; 7]; 7];
    let mut rhs = [0.0f64; 10];
    for ((m, z), _) in cells.iter().zip(keep).filter(|(_, k)| **k) {
        let (u, v) = (m[1], m[2]);
        let mut up = [1.0f64; 7];
        let mut vp = [1.0f64; 7];
        for e in 1..7 {
            up[e] = up[e - 1] * u;
            vp[e] = vp[e - 1] * v;
        }
        for a in 0..7 {
            for b in 0..7 - a {
                moment[a][b] += up[a] * vp[b];
            }
        }
        for i in 0..10 {
            rhs[i] += m[i] * z;
        }
    }
    let mut a = [[0.0f64; 11]; 10];
    for i in 0..10 {
        for j in 0..10 {
            a[i][j] = moment[EXP[i].0 + EXP[j].0][EXP[i].1 + EXP[j].1];
        }
        a[i][10] = rhs[i];
    }
    for col in 0..10 {
        let pivot = (col..10).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        if a[pivot][col].abs() < 1e-9 {
            return None;
        }
        a.swap(col, pivot);
        for row in 0..10 {
            if row != col {
                let f = a[row][col] / a[col][col];
                for k in col..11 {
                    a[row][k] -= f * a[col][k];
                }
            }
        }
    }
    let mut out = [0.0; 10];
    for i in 0..10 {
        out[i] = a[i][10] / a[i][i];
    }
    Some(out)
}

/// Rows of the half-resolution frame that share one row of the level table.
pub const TABLE_ROWS: usize = 4;
/// Columns that share one entry of the level table.
pub const TABLE_COLS: usize = 16;

/// The background sampled on a coarse table (one value per 16 columns and 4 rows of the
/// half-resolution frame): across one entry the light changes by well under a grey
/// level, and the scan compares whole runs against one value.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelTable {
    /// Entries per row.
    pub cols: usize,
    /// The background per entry, row-major.
    pub level: Vec<f32>,
}

impl LevelTable {
    /// Samples `bg` over a half-resolution frame of `w` x `h`.
    pub fn of(bg: &Background, w: usize, h: usize) -> Self {
        let cols = w.div_ceil(TABLE_COLS);
        let rows = h.div_ceil(TABLE_ROWS);
        let mut level = Vec::with_capacity(cols * rows);
        let k = &bg.coef;
        for r in 0..rows {
            let y = (r * TABLE_ROWS) as f64 + TABLE_ROWS as f64 / 2.0;
            let v = 2.0 * y / bg.height - 1.0;
            // Along a row the surface is a cubic in u alone: its four coefficients once
            // per row, then Horner's rule per entry.
            let a0 = k[0] + v * (k[2] + v * (k[5] + v * k[9]));
            let a1 = k[1] + v * (k[4] + v * k[8]);
            let a2 = k[3] + v * k[7];
            let a3 = k[6];
            for c in 0..cols {
                let x = (c * TABLE_COLS) as f64 + TABLE_COLS as f64 / 2.0;
                let u = 2.0 * x / bg.width - 1.0;
                level.push((a0 + u * (a1 + u * (a2 + u * a3))) as f32);
            }
        }
        LevelTable { cols, level }
    }

    /// The background at half-resolution pixel (x, y).
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.level[(y / TABLE_ROWS) * self.cols + x / TABLE_COLS]
    }
}

/// The flattened level every background pixel is moved to.
pub const FLAT_BELT: f32 = 64.0;

/// The histogram of the flattened half-resolution frame (the belt at [`FLAT_BELT`]),
/// every `stride`-th pixel of every `stride`-th row.
pub fn flattened_histogram(
    half: &GrayImage,
    table: &LevelTable,
    stride: usize,
) -> super::histogram::Histogram {
    let stride = stride.max(1);
    let w = half.width() as usize;
    // Offset by 256 so that every shifted level indexes in range; folded back below.
    let mut wide = [[0u32; 768]; 4];
    // The shift of every pixel of a row, spelled out once per row of the table.
    let mut shift = vec![0u16; w];
    let mut table_row = usize::MAX;
    for (y, row) in half
        .as_raw()
        .chunks_exact(w.max(1))
        .enumerate()
        .step_by(stride)
    {
        if y / TABLE_ROWS != table_row {
            table_row = y / TABLE_ROWS;
            for (c, seg) in shift.chunks_mut(TABLE_COLS).enumerate() {
                // Rounded half up by truncation of a positive number (no call to roundf).
                let s = FLAT_BELT - table.at(c * TABLE_COLS, y);
                seg.fill(((s.clamp(-256.0, 256.0) + 512.5) as i32 - 256) as u16);
            }
        }
        // Four histograms filled in turn: the belt is one narrow peak, and increments of
        // one bin in a row would each wait for the last.
        let bin = |x: usize| (row[x] as u16 + shift[x]) as usize;
        let mut x = 0;
        while x + 3 * stride < w {
            wide[0][bin(x)] += 1;
            wide[1][bin(x + stride)] += 1;
            wide[2][bin(x + 2 * stride)] += 1;
            wide[3][bin(x + 3 * stride)] += 1;
            x += 4 * stride;
        }
        while x < w {
            wide[0][bin(x)] += 1;
            x += stride;
        }
    }
    let mut counts = [0u32; 256];
    for g in 0..768usize {
        counts[g.saturating_sub(256).min(255)] += wide.iter().map(|h| h[g]).sum::<u32>();
    }
    super::histogram::Histogram { counts }
}

/// The binary frame of the pixels above the background by more than `above_gl`
/// (255 foreground, 0 background).
pub fn binarise(half: &GrayImage, table: &LevelTable, above_gl: f32) -> GrayImage {
    let w = half.width() as usize;
    let mut out = vec![0u8; half.as_raw().len()];
    // The level of every pixel of a row, spelled out once per row of the table, so that
    // the comparison runs over whole rows in vector lanes.
    let mut level = vec![0u8; w];
    for (y, (row, o)) in half
        .as_raw()
        .chunks_exact(w.max(1))
        .zip(out.chunks_exact_mut(w.max(1)))
        .enumerate()
    {
        if y % TABLE_ROWS == 0 {
            for (c, seg) in level.chunks_mut(TABLE_COLS).enumerate() {
                seg.fill((table.at(c * TABLE_COLS, y) + above_gl).clamp(0.0, 255.0) as u8);
            }
        }
        for ((q, &p), &t) in o.iter_mut().zip(row).zip(&level) {
            *q = if p > t { 255 } else { 0 };
        }
    }
    GrayImage::from_raw(half.width(), half.height(), out).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gradient_and_vignetting_are_fitted_under_bright_parts() {
        let (w, h) = (320u32, 240u32);
        let light = |x: f64, y: f64| {
            let g = 0.5 + x / w as f64;
            let r2 = ((x - 160.0).powi(2) + (y - 120.0).powi(2)) / (200.0f64 * 200.0);
            60.0 * g * (1.0 - 0.4 * r2)
        };
        let img = GrayImage::from_fn(w, h, |x, y| {
            let (fx, fy) = (x as f64, y as f64);
            let part = (fx - 100.0).hypot(fy - 100.0) < 30.0 || (fx - 230.0).abs() < 25.0;
            image::Luma([(light(fx, fy) * if part { 2.5 } else { 1.0 }).round() as u8])
        });
        let bg = Background::fit(&img).unwrap();
        for (x, y) in [(10.0, 10.0), (160.0, 120.0), (300.0, 230.0), (100.0, 100.0)] {
            assert!(
                (bg.at(x, y) - light(x, y)).abs() < 2.5,
                "at {x},{y}: {} vs {}",
                bg.at(x, y),
                light(x, y)
            );
        }
    }

    #[test]
    fn the_middle_mean_of_two_pairs_is_that_of_the_sorted_four() {
        for a in (0..=255u8).step_by(17) {
            for b in (0..=255u8).step_by(13) {
                for c in (0..=255u8).step_by(11) {
                    for d in (0..=255u8).step_by(7) {
                        let mut v = [a, b, c, d];
                        v.sort_unstable();
                        let want = (v[1] as u16 + v[2] as u16).div_ceil(2) as u8;
                        assert_eq!(middle_mean(a, b, c, d), want, "{a} {b} {c} {d}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_sorting_network_sorts_every_order() {
        // The 0-1 principle: a network that sorts every sequence of 0s and 1s sorts all.
        assert_eq!(SORT16.len(), 63);
        for bits in 0u32..1 << 16 {
            let mut v: Vec<u8> = (0..16).map(|k| (bits >> k & 1) as u8).collect();
            for &(i, j) in SORT16.iter() {
                if v[i] > v[j] {
                    v.swap(i, j);
                }
            }
            assert!(v.windows(2).all(|p| p[0] <= p[1]), "{bits:016b}");
        }
    }

    #[test]
    fn the_level_table_is_the_surface_at_its_entries() {
        let bg = Background {
            coef: [60.0, 8.0, -5.0, 3.0, 2.0, -1.5, 0.7, -0.4, 0.3, 0.9],
            width: 320.0,
            height: 240.0,
            scatter_gl: 1.0,
        };
        let t = LevelTable::of(&bg, 320, 240);
        for (x, y) in [(0, 0), (100, 37), (319, 239), (160, 120)] {
            let (cx, cy) = ((x / TABLE_COLS) * TABLE_COLS, (y / TABLE_ROWS) * TABLE_ROWS);
            let want = bg.at(cx as f64 + 8.0, cy as f64 + 2.0);
            assert!((t.at(x, y) as f64 - want).abs() < 1e-4, "{x},{y}");
        }
    }

    #[test]
    fn half_resolution_drops_single_impulses() {
        let mut img = GrayImage::from_pixel(8, 8, image::Luma([60]));
        img.put_pixel(3, 3, image::Luma([255]));
        img.put_pixel(4, 4, image::Luma([0]));
        let half = half_resolution(&img);
        assert!(half.pixels().all(|p| p.0[0] == 60));
    }
}
