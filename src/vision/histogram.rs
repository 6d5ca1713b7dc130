//! Step 6.3.3: the grey-level histogram of the region of interest and the dynamic threshold
//! taken from its two peaks, the background (belt) and the pieces.
//!
//! The threshold is the deepest valley of the smoothed histogram between the two peaks, so
//! it moves with the light: under dim light both peaks slide down together, under a light
//! gradient they widen but the valley between them stays. The 2D histogram (grey level
//! against the mean of the 4-neighbours) is the chapter's second view of the same data:
//! pixels near its diagonal are uniform regions, those off it are edges and noise.

use image::GrayImage;

/// A 256-bin grey-level histogram.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// Pixel count per grey level.
    pub counts: [u32; 256],
}

/// The binarisation threshold and the two peaks it lies between.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Threshold {
    /// Foreground is every pixel brighter than this grey level.
    pub level: u8,
    /// The darker peak (the belt in zone 1; table and holes in zone 2), grey level.
    pub background: u8,
    /// The brighter peak (the pegs in zone 1; the block tops in zone 2), grey level.
    pub foreground: u8,
}

impl Histogram {
    /// The histogram of every `stride`-th pixel of every `stride`-th row (the threshold
    /// needs the shape of the histogram, not every pixel; stride 1 counts them all).
    pub fn of(frame: &GrayImage, stride: usize) -> Self {
        let stride = stride.max(1);
        let w = frame.width() as usize;
        // Four interleaved tables so that runs of equal pixels do not serialise on one
        // counter.
        let mut sub = [[0u32; 256]; 4];
        for row in frame.as_raw().chunks_exact(w.max(1)).step_by(stride) {
            for (k, &p) in row.iter().step_by(stride).enumerate() {
                sub[k & 3][p as usize] += 1;
            }
        }
        let mut counts = [0u32; 256];
        for (g, c) in counts.iter_mut().enumerate() {
            *c = sub[0][g] + sub[1][g] + sub[2][g] + sub[3][g];
        }
        Histogram { counts }
    }

    /// The number of pixels counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().map(|&c| c as u64).sum()
    }

    /// The smoothed histogram and its total, `None` when it is empty.
    fn smoothed_with_total(&self) -> Option<([f64; 256], f64)> {
        let h = self.smoothed();
        let total: f64 = h.iter().sum();
        (total > 0.0).then_some((h, total))
    }

    fn smoothed(&self) -> [f64; 256] {
        const R: i32 = 3;
        let mut out = [0.0; 256];
        for (g, o) in out.iter_mut().enumerate() {
            let mut s = 0.0;
            // Bins past either end count as empty, so the end bins are not counted twice.
            for d in -R..=R {
                let k = g as i32 + d;
                if (0..256).contains(&k) {
                    s += self.counts[k as usize] as f64;
                }
            }
            *o = s / (2 * R + 1) as f64;
        }
        out
    }
}

/// The threshold between the histogram's two peaks: the highest peak, then the peak that
/// maximises count x distance² from it (a small but distant mode beats a shoulder of the
/// first), then the lowest point of the smoothed histogram between them. A second peak
/// must hold more than a trace of the pixels, so that the few saturated pixels of the
/// LEDs or a highlight do not count as the pieces' mode. `None` when the histogram has no
/// second mode (a blank frame), since then nothing can be separated.
pub fn two_peak_threshold(hist: &Histogram) -> Option<Threshold> {
    let (h, total) = hist.smoothed_with_total()?;
    let mass_near = |g: usize| -> f64 { h[near(g)].iter().sum() };
    let p1 = argmax(h.iter().copied())?;
    let p2 = argmax(h.iter().enumerate().map(|(g, &c)| {
        if mass_near(g) < 1e-3 * total {
            0.0
        } else {
            c * (g as f64 - p1 as f64).powi(2)
        }
    }))?;
    let (lo, hi) = (p1.min(p2), p1.max(p2));
    if hi - lo < NEAR {
        return None;
    }
    valley_between(&h, lo, hi)
}

/// The threshold in the valley between the peaks at `lo` and `hi` of a smoothed
/// histogram; `None` when the valley is too shallow for two modes.
fn valley_between(h: &[f64; 256], lo: usize, hi: usize) -> Option<Threshold> {
    let deepest = (lo..=hi).map(|g| h[g]).fold(f64::INFINITY, f64::min);
    let lower_peak = h[lo].min(h[hi]);
    // A second mode must be a mode: the valley clearly below the lower of the two peaks.
    if deepest > 0.5 * lower_peak {
        return None;
    }
    // Between well separated modes the valley is a flat stretch: take its middle, which
    // stays put as the light changes, rather than whichever end noise makes lowest.
    let floor = deepest + 0.02 * (lower_peak - deepest);
    let first = (lo..=hi).find(|&g| h[g] <= floor)?;
    let last = (lo..=hi).rev().find(|&g| h[g] <= floor)?;
    Some(Threshold {
        level: ((first + last) / 2) as u8,
        background: lo as u8,
        foreground: hi as u8,
    })
}

/// The threshold below the brightest mode: the valley between the brightest peak that
/// holds at least 1% of the pixels and the next such peak below it. In zone 2 that
/// separates the female blocks' tops from everything else (table, shadows, holes), so
/// that the holes are what the tops enclose, however the table and the shadows fall.
pub fn brightest_mode_threshold(hist: &Histogram) -> Option<Threshold> {
    let (h, peaks) = modes(hist)?;
    let (&(hi, _), rest) = peaks.split_last()?;
    let &(lo, _) = rest.last()?;
    valley_between(&h, lo, hi)
}

/// The threshold above the main mode: the valley between the peak that holds the most
/// pixels and the next peak above it that holds at least 1% of them. A blob of a bright
/// surround (a side rail of the belt) with pieces on it has the surround as its main
/// mode, and every piece brighter than the surround above that valley, however the
/// pieces differ among themselves.
pub fn valley_above_main_mode(hist: &Histogram) -> Option<Threshold> {
    let (h, peaks) = modes(hist)?;
    let &(lo, _) = peaks.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let &(hi, _) = peaks.iter().find(|&&(g, _)| g > lo)?;
    valley_between(&h, lo, hi)
}

/// A histogram's peaks: (grey level, pixels within [`NEAR`] levels), darkest first.
type Peaks = Vec<(usize, f64)>;

/// The smoothed histogram and its peaks that hold at least 1% of the pixels within
/// [`NEAR`] levels; `None` when it is empty.
fn modes(hist: &Histogram) -> Option<([f64; 256], Peaks)> {
    let (h, total) = hist.smoothed_with_total()?;
    let mass_near = |g: usize| -> f64 { h[near(g)].iter().sum() };
    let is_peak = |g: usize| h[g] > 0.0 && near(g).all(|k| h[k] < h[g] || (h[k] == h[g] && k >= g));
    let peaks = (0..256)
        .filter(|&g| is_peak(g))
        .map(|g| (g, mass_near(g)))
        .filter(|&(_, m)| m >= 0.01 * total)
        .collect();
    Some((h, peaks))
}

/// Otsu's threshold: the level that maximises the between-class variance of the
/// histogram split into darker and brighter pixels. The fallback when the histogram has
/// no clear second mode (a part or two of a frame's pixels, a low contrast), where the
/// valley rule finds nothing; `None` for an empty or one-level histogram.
pub fn otsu_threshold(hist: &Histogram) -> Option<Threshold> {
    let total: f64 = hist.counts.iter().map(|&c| c as f64).sum();
    if total <= 0.0 {
        return None;
    }
    let sum_all: f64 = hist
        .counts
        .iter()
        .enumerate()
        .map(|(g, &c)| g as f64 * c as f64)
        .sum();
    let (mut w0, mut s0) = (0.0, 0.0);
    let mut best: Option<(usize, f64, f64, f64)> = None;
    for g in 0..255 {
        w0 += hist.counts[g] as f64;
        s0 += g as f64 * hist.counts[g] as f64;
        let w1 = total - w0;
        if w0 <= 0.0 || w1 <= 0.0 {
            continue;
        }
        let (m0, m1) = (s0 / w0, (sum_all - s0) / w1);
        let between = w0 * w1 * (m0 - m1).powi(2);
        if best.is_none_or(|b| between > b.1) {
            best = Some((g, between, m0, m1));
        }
    }
    let (g, _, m0, m1) = best?;
    Some(Threshold {
        level: g as u8,
        background: m0.round() as u8,
        foreground: m1.round() as u8,
    })
}

/// The noise of the histogram's mode at `peak`: the narrower of its two half-widths at
/// exp(-1/2) of its height, which is one sigma for a Gaussian mode (the other side may
/// be widened by shadows or by the pieces).
pub fn mode_sigma(hist: &Histogram, peak: u8) -> f64 {
    let h = &hist.counts;
    let p = (peak as usize).saturating_sub(2)..=(peak as usize + 2).min(255);
    let top = p.clone().map(|g| h[g]).max().unwrap_or(0) as f64;
    let at = p.clone().max_by_key(|&g| h[g]).unwrap_or(peak as usize);
    let cut = top * (-0.5f64).exp();
    let left = (0..=at)
        .rev()
        .find(|&g| (h[g] as f64) < cut)
        .map_or(at, |g| at - g);
    let right = (at..256)
        .find(|&g| (h[g] as f64) < cut)
        .map_or(255 - at, |g| g - at);
    left.min(right).max(1) as f64
}

/// How far either side of a grey level its neighbourhood reaches, in levels.
const NEAR: usize = 8;

/// The grey levels within [`NEAR`] of `g`.
fn near(g: usize) -> std::ops::RangeInclusive<usize> {
    g.saturating_sub(NEAR)..=(g + NEAR).min(255)
}

fn argmax(values: impl Iterator<Item = f64>) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, v) in values.enumerate() {
        if best.is_none_or(|(_, b)| v > b) {
            best = Some((i, v));
        }
    }
    best.filter(|&(_, v)| v > 0.0).map(|(i, _)| i)
}

/// The 2D histogram of 6.3.3 over `bins` x `bins` cells: grey level against the mean of
/// the pixel's four neighbours (row-major, grey level along rows). Border pixels are
/// left out.
pub fn histogram_2d(frame: &GrayImage, bins: usize) -> Vec<u32> {
    let bins = bins.clamp(1, 256);
    let mut out = vec![0u32; bins * bins];
    let (w, h) = (frame.width() as usize, frame.height() as usize);
    let px = frame.as_raw();
    let bin = |g: usize| g * bins / 256;
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let i = y * w + x;
            let mean =
                (px[i - 1] as usize + px[i + 1] as usize + px[i - w] as usize + px[i + w] as usize)
                    / 4;
            out[bin(px[i] as usize) * bins + bin(mean)] += 1;
        }
    }
    out
}

/// The share of pixels near the 2D histogram's diagonal (|grey - neighbour mean| within
/// one bin): how much of the frame is uniform regions rather than edges and noise.
pub fn diagonal_share(hist2d: &[u32], bins: usize) -> f64 {
    let total: u64 = hist2d.iter().map(|&c| c as u64).sum();
    if total == 0 {
        return 0.0;
    }
    let mut near = 0u64;
    for g in 0..bins {
        for m in g.saturating_sub(1)..(g + 2).min(bins) {
            near += hist2d[g * bins + m] as u64;
        }
    }
    near as f64 / total as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_level(w: u32, h: u32, bg: u8, fg: u8) -> GrayImage {
        GrayImage::from_fn(w, h, |x, y| {
            let inside = (40..90).contains(&x) && (30..80).contains(&y);
            image::Luma([if inside { fg } else { bg }])
        })
    }

    #[test]
    fn threshold_lies_between_the_two_levels() {
        let img = two_level(160, 120, 50, 180);
        let t = two_peak_threshold(&Histogram::of(&img, 1)).unwrap();
        assert!(t.level > 50 && t.level < 180, "{t:?}");
        assert!(
            t.background.abs_diff(50) <= 3 && t.foreground.abs_diff(180) <= 3,
            "{t:?}"
        );
    }

    #[test]
    fn a_blank_frame_has_no_threshold() {
        let img = GrayImage::from_pixel(100, 100, image::Luma([0]));
        assert_eq!(two_peak_threshold(&Histogram::of(&img, 1)), None);
        let img = GrayImage::from_pixel(100, 100, image::Luma([255]));
        assert_eq!(two_peak_threshold(&Histogram::of(&img, 1)), None);
    }

    #[test]
    fn strided_histogram_counts_the_sampled_pixels() {
        let img = two_level(160, 120, 50, 180);
        assert_eq!(Histogram::of(&img, 2).total(), 80 * 60);
        assert_eq!(Histogram::of(&img, 1).total(), 160 * 120);
    }

    #[test]
    fn uniform_regions_lie_on_the_2d_diagonal() {
        let img = two_level(160, 120, 50, 180);
        let h2 = histogram_2d(&img, 32);
        assert_eq!(h2.iter().map(|&c| c as u64).sum::<u64>(), 158 * 118);
        let share = diagonal_share(&h2, 32);
        assert!(share > 0.95 && share < 1.0, "{share}");
    }
}
