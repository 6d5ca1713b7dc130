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
    /// The rule that chose the level.
    pub rule: ThresholdRule,
}

/// How a [`Threshold`] was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThresholdRule {
    /// The chapter's: the middle of the valley between two peaks of the histogram.
    Valley,
    /// Otsu's two-class threshold, where the histogram has no clear valley.
    Otsu,
    /// Otsu's three-class thresholds, the upper one (zone 2's fallback).
    OtsuThreeClass,
}

impl ThresholdRule {
    /// The name that outputs use.
    pub fn name(self) -> &'static str {
        match self {
            ThresholdRule::Valley => "valley",
            ThresholdRule::Otsu => "otsu",
            ThresholdRule::OtsuThreeClass => "otsu-3-class",
        }
    }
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
        rule: ThresholdRule::Valley,
    })
}

/// The threshold below the brightest mode: the valley between the brightest peak that
/// holds at least 1% of the pixels and the main peak below it, the one that holds the
/// most pixels. In zone 2 that separates the female blocks' tops from everything else
/// (table, shadows, holes), so that the holes are what the tops enclose, however the
/// table and the shadows fall.
///
/// Why the main peak and not the nearest: the block sides, the penumbrae of the blocks'
/// shadows and the lit inner walls of the holes make small local maxima between the
/// table and the tops, a percent of a sparsely sampled histogram each. Taken as the
/// other mode, such a bump either failed the valley test (no threshold at all: one
/// zone-2 frame in fifteen lost its holes) or put the level on the walls' own grey,
/// where a hole's outline wandered by a pixel.
pub fn brightest_mode_threshold(hist: &Histogram) -> Option<Threshold> {
    let (h, peaks) = modes(hist)?;
    let (&(hi, _), rest) = peaks.split_last()?;
    let &(lo, _) = rest.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    valley_between(&h, lo, hi)
}

/// Otsu's method for three classes (Liao, Chen and Chung's multilevel form): the two
/// levels `t1 < t2` that maximise the between-class variance of the histogram split into
/// `g <= t1`, `t1 < g <= t2` and `g > t2`. Returned as the upper split, the one that
/// parts the brightest class from the middle one, with the two classes' mean levels as
/// its peaks. Zone 2's fallback when the valley rule finds no block tops: holes and
/// shadows, table, tops are three classes however the light falls. `None` for a
/// histogram of fewer than three levels.
pub fn otsu_three_class_threshold(hist: &Histogram) -> Option<Threshold> {
    // Prefix sums of counts and of level x count: each class's weight and mean in O(1).
    let mut w = [0.0f64; 257];
    let mut s = [0.0f64; 257];
    for g in 0..256 {
        let c = hist.counts[g] as f64;
        w[g + 1] = w[g] + c;
        s[g + 1] = s[g] + g as f64 * c;
    }
    // The class of levels a..b (exclusive) contributes sum^2 / weight; the total's square
    // over the total weight is constant, so maximising the sum of these maximises the
    // between-class variance.
    let class = |a: usize, b: usize| -> Option<(f64, f64)> {
        let wt = w[b] - w[a];
        (wt > 0.0).then(|| {
            let st = s[b] - s[a];
            (st * st / wt, st / wt)
        })
    };
    let mut best: Option<(f64, usize, usize)> = None;
    for t1 in 0..254 {
        let Some((c0, _)) = class(0, t1 + 1) else {
            continue;
        };
        for t2 in t1 + 1..255 {
            let (Some((c1, _)), Some((c2, _))) = (class(t1 + 1, t2 + 1), class(t2 + 1, 256)) else {
                continue;
            };
            let v = c0 + c1 + c2;
            if best.is_none_or(|b| v > b.0) {
                best = Some((v, t1, t2));
            }
        }
    }
    let (_, t1, t2) = best?;
    let (_, middle) = class(t1 + 1, t2 + 1)?;
    let (_, top) = class(t2 + 1, 256)?;
    Some(Threshold {
        level: t2 as u8,
        background: middle.round() as u8,
        foreground: top.round() as u8,
        rule: ThresholdRule::OtsuThreeClass,
    })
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
        rule: ThresholdRule::Otsu,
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

    /// A histogram of Gaussian modes (level, share of 4800 samples, sigma), as the
    /// every-8th-pixel histogram of a 640x480 frame is.
    fn modes_of(modes: &[(f64, f64, f64)]) -> Histogram {
        let mut counts = [0u32; 256];
        for (g, c) in counts.iter_mut().enumerate() {
            let d: f64 = modes
                .iter()
                .map(|&(m, share, s)| {
                    4800.0 * share * (-0.5 * ((g as f64 - m) / s).powi(2)).exp()
                        / (s * (2.0 * std::f64::consts::PI).sqrt())
                })
                .sum();
            *c = d.round() as u32;
        }
        Histogram { counts }
    }

    #[test]
    fn regression_a_bump_below_the_block_tops_is_not_their_lower_mode() {
        // Cause: zone 2's rule took the nearest peak below the tops as the other mode. The
        // block sides make a bump of a percent of the samples between the table (57) and
        // the tops (102), as in `twin render --zone 2 --seed 44 --light-gain 0.5`; no
        // valley parts it from the tops, so the rule gave no threshold and the frame
        // lost all six holes.
        // The histogram itself (every 8th pixel of every 8th row), as (level, count).
        let mut hist = Histogram { counts: [0; 256] };
        for (g, n) in [
            (0, 6),
            (1, 21),
            (2, 81),
            (3, 108),
            (4, 69),
            (5, 42),
            (6, 41),
            (7, 49),
            (8, 43),
            (9, 37),
            (10, 63),
            (11, 83),
            (12, 80),
            (13, 128),
            (14, 241),
            (15, 208),
            (16, 122),
            (17, 35),
            (18, 4),
            (19, 8),
            (20, 2),
            (21, 4),
            (22, 13),
            (23, 18),
            (24, 17),
            (25, 15),
            (26, 2),
            (29, 2),
            (31, 3),
            (32, 2),
            (33, 1),
            (34, 2),
            (35, 3),
            (36, 7),
            (37, 6),
            (38, 13),
            (39, 14),
            (40, 18),
            (41, 10),
            (42, 9),
            (43, 6),
            (44, 5),
            (45, 5),
            (46, 2),
            (47, 5),
            (48, 2),
            (49, 8),
            (50, 6),
            (51, 8),
            (52, 23),
            (53, 76),
            (54, 174),
            (55, 237),
            (56, 321),
            (57, 376),
            (58, 336),
            (59, 253),
            (60, 142),
            (61, 42),
            (62, 7),
            (63, 7),
            (64, 2),
            (65, 1),
            (66, 1),
            (67, 6),
            (68, 10),
            (69, 10),
            (70, 6),
            (71, 10),
            (72, 7),
            (73, 1),
            (74, 2),
            (75, 1),
            (76, 7),
            (77, 2),
            (78, 2),
            (79, 2),
            (80, 2),
            (81, 3),
            (82, 10),
            (83, 11),
            (84, 7),
            (85, 2),
            (87, 1),
            (88, 1),
            (89, 3),
            (90, 9),
            (91, 5),
            (92, 14),
            (93, 30),
            (94, 48),
            (95, 37),
            (96, 39),
            (97, 45),
            (98, 57),
            (99, 70),
            (100, 104),
            (101, 114),
            (102, 112),
            (103, 100),
            (104, 122),
            (105, 65),
            (106, 24),
            (107, 14),
            (108, 6),
            (167, 1),
            (169, 1),
            (255, 2),
        ] {
            hist.counts[g] = n;
        }
        assert_eq!(hist.total(), 4800);
        let (h, peaks) = modes(&hist).unwrap();
        let levels: Vec<usize> = peaks.iter().map(|p| p.0).collect();
        let bump = *levels
            .iter()
            .find(|&&g| g > 62 && g < 97)
            .expect("a bump peak");
        let tops = *levels.last().unwrap();
        assert_eq!(valley_between(&h, bump, tops), None, "no valley parts it");
        let t = brightest_mode_threshold(&hist).expect("a threshold");
        assert_eq!(
            (t.background as usize, t.foreground as usize),
            (57, tops),
            "{t:?}"
        );
        assert!(t.level > 62 && t.level < 97, "{t:?}");
    }

    #[test]
    fn three_class_otsu_parts_the_brightest_class() {
        let hist = modes_of(&[(20.0, 0.3, 4.0), (60.0, 0.5, 4.0), (110.0, 0.2, 4.0)]);
        let t = otsu_three_class_threshold(&hist).unwrap();
        assert!(t.level > 70 && t.level < 100, "{t:?}");
        assert!(
            t.background.abs_diff(60) <= 2 && t.foreground.abs_diff(110) <= 2,
            "{t:?}"
        );
        assert_eq!(t.rule, ThresholdRule::OtsuThreeClass);
        // Two levels cannot make three classes.
        let mut two = Histogram { counts: [0; 256] };
        (two.counts[10], two.counts[200]) = (50, 50);
        assert_eq!(otsu_three_class_threshold(&two), None);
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
