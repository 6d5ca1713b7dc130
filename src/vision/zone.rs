//! Step 6.3.2: the region of interest from the two calibration LEDs, which define the zone
//! frame and the millimetre scale (`docs/frames-and-poses.md`).
//!
//! An LED is a blob brighter than GL 245 whose perimeter, measured as 2 sqrt(pi A), lies
//! in 24-37.5 px (the chapter's 25-35 px, widened so that 3 mm LEDs pass at any scale
//! from 2.6 to 3.8 px/mm with a margin for the measurement), on a surround darker all
//! round. A real LED blooms: a halo raises the pixels round its saturated core, so its
//! size is the spec's, the area of the pixels above GL 245, and its surround is read
//! past the halo. A sharp-edged LED (no optics, as `synthetic` draws it) loses its partly
//! covered rim under that rule, so its coverage area is kept as a second measure. Before
//! the scale is known the LED's equivalent diameter stands for its 3 mm; a pair passes
//! when its centres are 50 +/- 3 mm apart by either measure. A specular highlight on a
//! part may pass the first two criteria; the spacing rule is what rejects it.

use super::Calibration;
use super::search::Blob;
use image::GrayImage;
use std::f64::consts::PI;

/// The zone frame: origin at LED A, +X towards LED B, +Y = +X turned +90 degrees in the
/// image, and the scale from the LED spacing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZoneFrame {
    /// Centre of LED A (the smaller image x), px.
    pub led_a_px: [f64; 2],
    /// Centre of LED B, px.
    pub led_b_px: [f64; 2],
    /// Scale on the LED plane, px/mm: |B - A| / spacing.
    pub scale_px_per_mm: f64,
}

impl ZoneFrame {
    /// The frame that two LED centres define (A is the one with the smaller x).
    pub fn from_leds(p: [f64; 2], q: [f64; 2], spacing_mm: f64) -> Self {
        let (a, b) = if p[0] <= q[0] { (p, q) } else { (q, p) };
        let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        ZoneFrame {
            led_a_px: a,
            led_b_px: b,
            scale_px_per_mm: d / spacing_mm,
        }
    }

    fn unit_x(&self) -> [f64; 2] {
        let d = [
            self.led_b_px[0] - self.led_a_px[0],
            self.led_b_px[1] - self.led_a_px[1],
        ];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        [d[0] / n, d[1] / n]
    }

    /// The direction of zone +X in the image, degrees from image +x towards image +y.
    pub fn x_axis_deg(&self) -> f64 {
        let u = self.unit_x();
        u[1].atan2(u[0]).to_degrees()
    }

    /// Maps an image point (px) to the zone frame (mm).
    pub fn to_zone_mm(&self, p_px: [f64; 2]) -> [f64; 2] {
        let u = self.unit_x();
        let d = [p_px[0] - self.led_a_px[0], p_px[1] - self.led_a_px[1]];
        let s = self.scale_px_per_mm;
        // +Y is (-u.y, u.x).
        [
            (d[0] * u[0] + d[1] * u[1]) / s,
            (-d[0] * u[1] + d[1] * u[0]) / s,
        ]
    }

    /// Maps a zone-frame point (mm) to the image (px).
    pub fn to_image_px(&self, p_mm: [f64; 2]) -> [f64; 2] {
        let u = self.unit_x();
        let s = self.scale_px_per_mm;
        [
            self.led_a_px[0] + s * (p_mm[0] * u[0] - p_mm[1] * u[1]),
            self.led_a_px[1] + s * (p_mm[0] * u[1] + p_mm[1] * u[0]),
        ]
    }
}

/// A bright blob that meets the LED's grey-level and perimeter criteria.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Led {
    /// Centre, px: the centroid of the LED's light above the level halfway between its
    /// saturated core and its far surround (a halo is symmetric, so it does not move it);
    /// under [`super::Method::Chapter`] eq. (1) over the saturated core.
    pub centre_px: [f64; 2],
    /// The spec's size: the area of the pixels above the LED grey level (GL 245), px².
    pub area_px: f64,
    /// The size by coverage: the core, plus each pixel touching it by its share of the
    /// way from the far surround to the core's level, px². Right for a sharp-edged LED,
    /// whose rim pixels the spec's rule loses; too big under a halo.
    pub coverage_area_px: f64,
    /// Perimeter of the disc of equal area, 2 sqrt(pi A), px (from `area_px`).
    pub perimeter_px: f64,
    /// Bounding box of the saturated core, `[x0, y0, x1, y1)`, px.
    pub core_bbox_px: [u32; 4],
}

impl Led {
    /// The diameter of the disc of the spec's area, px.
    pub fn equivalent_diameter_px(&self) -> f64 {
        2.0 * (self.area_px / PI).sqrt()
    }

    /// The diameter of the disc of the coverage area, px.
    pub fn coverage_diameter_px(&self) -> f64 {
        2.0 * (self.coverage_area_px / PI).sqrt()
    }

    /// Whether a blob of the piece search is this LED (with its halo) rather than a part.
    pub fn is_blob(&self, blob: &Blob) -> bool {
        let [x0, y0, x1, y1] = blob.bbox_px;
        let [cx, cy] = self.centre_px;
        // A halo several pixels wide can triple the blob the piece threshold sees.
        (blob.area_px as f64) < 8.0 * self.coverage_area_px.max(self.area_px)
            && cx >= x0 as f64
            && cx <= x1 as f64
            && cy >= y0 as f64
            && cy <= y1 as f64
    }
}

/// How the LED pairing ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LedSearch {
    /// Exactly one pair met the spacing rule.
    Found(ZoneFrame),
    /// No pair met it; `candidates` blobs met the grey-level and perimeter criteria.
    NoPair {
        /// How many LED-like blobs there were.
        candidates: usize,
    },
    /// More than one pair met it, so the zone frame is ambiguous.
    Ambiguous {
        /// How many pairs met the spacing rule.
        pairs: usize,
    },
}

impl LedSearch {
    /// The zone frame, when the search found exactly one pair.
    pub fn frame(&self) -> Option<ZoneFrame> {
        match self {
            LedSearch::Found(z) => Some(*z),
            _ => None,
        }
    }
}

/// Finds the blobs brighter than `led_grey_min` whose perimeter lies in the LED range
/// (by the spec's area, or by coverage for a sharp-edged LED).
pub fn find_leds(frame: &GrayImage, calibration: &Calibration) -> Vec<Led> {
    find_leds_in(
        frame,
        &super::illumination::half_resolution(frame),
        calibration,
    )
}

/// How far round a candidate's half-resolution box its core is searched for at full
/// resolution, px: past the widest LED core the perimeter range admits.
fn core_margin_px(calibration: &Calibration) -> u32 {
    (calibration.led_perimeter_px[1] / PI).ceil() as u32 + 2
}

/// [`find_leds`] given the frame's half resolution
/// ([`super::illumination::half_resolution`]). The saturated cores are looked for there
/// first, a quarter of the pixels: any core of an LED in the perimeter range holds a
/// whole 2x2 block above the level, whose middle mean is then above it too. Each is then
/// found again at full resolution in a window round it, and measured there.
pub fn find_leds_in(frame: &GrayImage, half: &GrayImage, calibration: &Calibration) -> Vec<Led> {
    let gl = calibration.led_grey_min;
    let [pmin, pmax] = calibration.led_perimeter_px;
    let in_band = |p: f64| p >= pmin && p <= pmax;
    // A core bigger than the largest LED disc cannot be an LED: skip its refinement.
    let max_core_px = (pmax * pmax / (4.0 * PI)).ceil() as u64;
    let min_core_px = (0.5 * pmin * pmin / (4.0 * PI)).floor() as u64;
    let (w, h) = frame.dimensions();
    let m = core_margin_px(calibration);
    let mut cores: Vec<Blob> = Vec::new();
    for candidate in super::search::find_blobs(half, gl) {
        // Each block above the level holds at least two core pixels.
        if candidate.area_px * 2 > max_core_px {
            continue;
        }
        let [hx0, hy0, hx1, hy1] = candidate.bbox_px;
        let (x0, y0) = ((2 * hx0).saturating_sub(m), (2 * hy0).saturating_sub(m));
        let (x1, y1) = ((2 * hx1 + m).min(w), (2 * hy1 + m).min(h));
        let window = image::imageops::crop_imm(frame, x0, y0, x1 - x0, y1 - y0).to_image();
        for blob in super::search::find_blobs(&window, gl) {
            // Cut by the window: bigger than any LED core, or found whole from its own
            // candidate.
            let blob = blob.shifted(x0, y0);
            let [bx0, by0, bx1, by1] = blob.bbox_px;
            let cut = (bx0 == x0 && x0 > 0)
                || (by0 == y0 && y0 > 0)
                || (bx1 == x1 && x1 < w)
                || (by1 == y1 && y1 < h);
            if cut {
                continue;
            }
            if !cores.iter().any(|c| c.boundary[0] == blob.boundary[0]) {
                cores.push(blob);
            }
        }
    }
    // Scan order of the frame, as a search of the whole frame would give them.
    cores.sort_by_key(|b| (b.boundary[0][1], b.boundary[0][0]));
    cores
        .into_iter()
        .filter(|b| b.area_px <= max_core_px && b.area_px >= min_core_px)
        .filter_map(|b| refine_led(frame, &b, gl, calibration.method))
        .filter(|led| {
            in_band(led.perimeter_px) || in_band(2.0 * (PI * led.coverage_area_px).sqrt())
        })
        .collect()
}

/// How far (grey levels) an LED's core must stand above its far surround.
const MIN_LED_CONTRAST: f64 = 64.0;

/// The least share of its bounding box that an LED's saturated core fills.
const MIN_CORE_FILL: f64 = 0.55;

/// How far out (px, from the core's box) the far surround is read: beyond a halo.
const FAR_RING_PX: u32 = 5;

/// Measures an LED-like core: the spec's area (its pixels above `gl`), the coverage
/// area, and the centre. The surround is read on a ring `FAR_RING_PX` outside the core's
/// box, past the halo that a real LED throws round its core. The centre is `method`'s.
fn refine_led(frame: &GrayImage, core: &Blob, gl: u8, method: super::Method) -> Option<Led> {
    let (w, h) = frame.dimensions();
    let [cx0, cy0, cx1, cy1] = core.bbox_px;
    let x0 = cx0.saturating_sub(FAR_RING_PX);
    let y0 = cy0.saturating_sub(FAR_RING_PX);
    let x1 = (cx1 + FAR_RING_PX).min(w);
    let y1 = (cy1 + FAR_RING_PX).min(h);
    let at = |x: u32, y: u32| frame.get_pixel(x, y).0[0];
    let mut ring = Vec::new();
    for y in y0..y1 {
        for x in x0..x1 {
            if x == x0 || y == y0 || x + 1 == x1 || y + 1 == y1 {
                ring.push(at(x, y));
            }
        }
    }
    ring.sort_unstable();
    let bg = *ring.get(ring.len() / 2)? as f64;
    let upper = *ring.get(ring.len() * 3 / 4)? as f64;
    // The core's saturation level (250-255 on real sensors).
    let mut top = gl;
    for y in cy0..cy1 {
        for x in cx0..cx1 {
            top = top.max(at(x, y));
        }
    }
    let top = top as f64;
    // An LED is a bright disc on a darker surround all round; a cluster of saturated
    // pixels on a bright part, or at its edge, has bright pixels around it.
    if top - upper < MIN_LED_CONTRAST {
        return None;
    }
    // The saturated core of a disc fills about pi/4 of its box; noise clusters do not.
    let box_px = ((cx1 - cx0) * (cy1 - cy0)) as f64;
    if (core.area_px as f64) < MIN_CORE_FILL * box_px {
        return None;
    }
    let is_core = |x: u32, y: u32| x >= cx0 && y >= cy0 && x < cx1 && y < cy1 && at(x, y) > gl;
    let span = (top - bg).max(1.0);
    let mid = 0.5 * (top + bg);
    let (mut cover, mut sw, mut sx, mut sy) = (core.area_px as f64, 0.0, 0.0, 0.0);
    let (gx0, gy0) = (cx0.saturating_sub(3), cy0.saturating_sub(3));
    let (gx1, gy1) = ((cx1 + 3).min(w), (cy1 + 3).min(h));
    for y in gy0..gy1 {
        for x in gx0..gx1 {
            let v = at(x, y) as f64;
            let wgt = ((v - mid) / (top - mid).max(1.0)).clamp(0.0, 1.0);
            sw += wgt;
            sx += wgt * (x as f64 + 0.5);
            sy += wgt * (y as f64 + 0.5);
            if is_core(x, y) {
                continue;
            }
            let touches = (y.saturating_sub(1)..=(y + 1).min(h - 1))
                .any(|ny| (x.saturating_sub(1)..=(x + 1).min(w - 1)).any(|nx| is_core(nx, ny)));
            if touches {
                cover += ((v - bg) / span).clamp(0.0, 1.0);
            }
        }
    }
    if sw <= 0.0 {
        return None;
    }
    let area = core.area_px as f64;
    Some(Led {
        centre_px: method.led_centre_px([sx / sw, sy / sw], core),
        area_px: area,
        coverage_area_px: cover,
        perimeter_px: 2.0 * (PI * area).sqrt(),
        core_bbox_px: core.bbox_px,
    })
}

/// Pairs the LED candidates by the spacing rule and builds the zone frame.
pub fn pair_leds(leds: &[Led], calibration: &Calibration) -> LedSearch {
    let mut passing = Vec::new();
    for (i, a) in leds.iter().enumerate() {
        for b in &leds[i + 1..] {
            let d_px = ((a.centre_px[0] - b.centre_px[0]).powi(2)
                + (a.centre_px[1] - b.centre_px[1]).powi(2))
            .sqrt();
            // Before the scale is known, the LEDs' own size stands for their diameter:
            // the spec's size (above GL 245), or for sharp-edged LEDs their coverage.
            let fits = |da: f64, db: f64| {
                let est_scale = 0.5 * (da + db) / calibration.led_diameter_mm;
                let d_mm = d_px / est_scale;
                (d_mm - calibration.led_spacing_mm).abs() <= calibration.led_spacing_tolerance_mm
            };
            if fits(a.equivalent_diameter_px(), b.equivalent_diameter_px())
                || fits(a.coverage_diameter_px(), b.coverage_diameter_px())
            {
                passing.push((a.centre_px, b.centre_px));
            }
        }
    }
    match passing.as_slice() {
        [] => LedSearch::NoPair {
            candidates: leds.len(),
        },
        [(a, b)] => {
            let (a, b) = match &calibration.lens {
                Some(l) => (l.undistort_px(*a), l.undistort_px(*b)),
                None => (*a, *b),
            };
            LedSearch::Found(ZoneFrame::from_leds(a, b, calibration.led_spacing_mm))
        }
        many => LedSearch::Ambiguous { pairs: many.len() },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zone_maps_are_inverse_and_follow_the_spec_axes() {
        let z = ZoneFrame::from_leds([260.0, 40.0], [100.0, 40.0], 50.0);
        assert_eq!(z.led_a_px, [100.0, 40.0]);
        assert!((z.scale_px_per_mm - 3.2).abs() < 1e-12);
        // LEDs along image-right: +Y is image-down.
        let p = z.to_zone_mm([100.0, 72.0]);
        assert!(p[0].abs() < 1e-12 && (p[1] - 10.0).abs() < 1e-12);
        let q = z.to_image_px(z.to_zone_mm([321.0, 123.0]));
        assert!((q[0] - 321.0).abs() < 1e-9 && (q[1] - 123.0).abs() < 1e-9);
    }
}
