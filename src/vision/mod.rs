//! The CFD&POSE recognition pipeline of chapter 6.3, one module per step, each a pure
//! function over a greyscale frame or over what the step before it returned.
//!
//! | step (chapter)                  | module          |
//! |---------------------------------|-----------------|
//! | 6.3.2 region of interest (LEDs) | [`zone`]        |
//! | 6.3.3 histogram, threshold      | [`histogram`], on the frame flattened by [`illumination`] |
//! | 6.3.4 search for pieces         | [`search`]      |
//! | 6.3.5 centroid                  | [`search`] (accumulated while filling, eq. 1), [`edges`] (sub-pixel, zone 1) |
//! | 6.3.6 orientation               | [`orientation`] |
//! | the chapter's or refined estimates | [`method`]   |
//! | 6.3.7 boundary object function  | [`bof`]         |
//! | 6.3.8-9 CFD&POSE vector         | [`descriptor`]  |
//! | perspective (spec)              | [`perspective`] |
//! | 7.1 classification              | [`classify`]    |
//!
//! [`recognize`] composes them. Nothing here does I/O or imports another stage of the cell.

pub mod bof;
pub mod classify;
pub mod descriptor;
pub mod edges;
pub mod histogram;
pub mod illumination;
pub mod method;
pub mod orientation;
pub mod perspective;
pub mod search;
pub mod zone;

pub use classify::{Classification, Classifier, PrototypeClassifier};
pub use descriptor::CfdPose;
pub use method::Method;
pub use zone::ZoneFrame;

use crate::shape::Class;
use image::GrayImage;

/// What the recognizer knows of the cell before it looks: the LED criteria of 6.3.2, the
/// size below which a blob is noise, and the height that goes into the descriptor.
///
/// Serialised whole into each request to a recognizer plug-in, so that an eye outside the
/// process knows all that the built-in one does.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// An LED pixel is brighter than this grey level (the chapter's GL > 245).
    pub led_grey_min: u8,
    /// The LED perimeter range in px, measured as 2 sqrt(pi A): the chapter's 25-35 px
    /// widened to 24-37.5 px, so that 3 mm LEDs pass from 2.55 to 3.98 px/mm.
    pub led_perimeter_px: [f64; 2],
    /// The LED diameter, mm: before the scale is known it turns an LED's size into a scale.
    pub led_diameter_mm: f64,
    /// The distance between the two LED centres, mm.
    pub led_spacing_mm: f64,
    /// How far the LED spacing may be off, mm.
    pub led_spacing_tolerance_mm: f64,
    /// Blobs smaller than this (mm², when the zone frame gives the scale) are noise.
    pub min_piece_area_mm2: f64,
    /// Blobs smaller than this (px, when there is no zone frame) are noise.
    pub min_piece_area_px: u64,
    /// The parts' height Z that the CFD&POSE vector carries, mm.
    pub part_height_mm: f64,
    /// The histogram samples every n-th pixel of every n-th row (1 = every pixel).
    pub histogram_stride_px: usize,
    /// What the pieces are: bright tops on a dark belt (zone 1) or dark holes in bright
    /// female blocks (zone 2).
    pub polarity: Polarity,
    /// The camera, when known (simulation): centroids in mm are then corrected for
    /// perspective to the plane under the part's top at `part_height_mm`; without it the
    /// image is taken as an orthographic view of the LED plane.
    pub camera: Option<perspective::Pinhole>,
    /// The lens, when calibrated: the LED centres and the pieces' centroids are then
    /// undistorted before the zone frame reads them (the frame itself is not resampled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lens: Option<perspective::Lens>,
    /// Whose centroid and orientation estimates the pipeline uses: the twin's refined
    /// ones (the default, left out of the JSON) or the chapter's own (eqs. 1-3).
    #[serde(default, skip_serializing_if = "Method::is_refined")]
    pub method: Method,
}

impl Calibration {
    /// The smallest blob that is a part, px: the area in mm² at the zone frame's scale,
    /// or the size in px without a zone frame.
    pub fn min_area_px(&self, zone: Option<&ZoneFrame>) -> u64 {
        match zone {
            Some(z) => (self.min_piece_area_mm2 * z.scale_px_per_mm.powi(2)).ceil() as u64,
            None => self.min_piece_area_px,
        }
    }
}

/// What the pieces look like against their surround.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Polarity {
    /// Pieces are brighter than the background: pegs on the conveyor (zone 1).
    #[default]
    BrightPieces,
    /// Pieces are darker than their surround: the holes of the female blocks (zone 2).
    DarkHoles,
}

impl Default for Calibration {
    /// The chapter's cell: LEDs of 3 mm, 50 +/- 3 mm apart, brighter than 245.
    fn default() -> Self {
        Calibration {
            led_grey_min: 245,
            led_perimeter_px: [24.0, 37.5],
            led_diameter_mm: 3.0,
            led_spacing_mm: 50.0,
            led_spacing_tolerance_mm: 3.0,
            min_piece_area_mm2: 100.0,
            min_piece_area_px: 300,
            part_height_mm: 0.0,
            histogram_stride_px: 8,
            polarity: Polarity::BrightPieces,
            camera: None,
            lens: None,
            method: Method::Refined,
        }
    }
}

/// One recognised part.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// The class the classifier chose.
    pub class: Class,
    /// The classifier's confidence in [0, 1].
    pub confidence: f64,
    /// Area centroid, px: of the sub-pixel boundary in zone 1, eq. (1) at pixel centres in
    /// zone 2 and everywhere under [`Method::Chapter`].
    pub centroid_px: [f64; 2],
    /// Area centroid in the zone frame, mm; `None` without a zone frame.
    pub centroid_mm: Option<[f64; 2]>,
    /// Orientation reduced on the class's symmetry, degrees from zone +X towards +Y
    /// (image +x without a zone frame); `None` for circles.
    pub orientation_deg: Option<f64>,
    /// The chapter's own estimate (6.3.6, eqs. 2-3): the direction of the longest chord
    /// through the centroid, in the same frame, degrees in [0, 180); read on the radial
    /// profile, or between the boundary pixels under [`Method::Chapter`], where it is
    /// also the orientation.
    pub chord_deg: f64,
    /// The orientation before classification, degrees in [0, 360): the canonical corner
    /// (where the BOF starts) less 45 degrees, as if the piece were a radiused square.
    pub raw_orientation_deg: f64,
    /// Bounding box `[x0, y0, x1, y1)`, px (pixel edges: x1, y1 exclusive).
    pub bbox_px: [u32; 4],
    /// Number of pixels of the binarised part.
    pub area_px: u64,
    /// The traced boundary pixels in clockwise order (6.3.4), for drawing the contour.
    pub boundary_px: Vec<[u32; 2]>,
    /// The CFD&POSE vector.
    pub descriptor: CfdPose,
}

impl Piece {
    /// The descriptor as a classifier sees it: the class-free orientation as phi and no
    /// ID, so that a classifier learns nothing from another classifier's decision.
    pub fn classifier_input(&self) -> CfdPose {
        CfdPose {
            phi_deg: self.raw_orientation_deg,
            id: 0,
            ..self.descriptor.clone()
        }
    }
}

/// Why a blob was left out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RejectReason {
    /// The blob touches the frame border, so the part may be cut.
    TouchesBorder,
    /// The blob is too small to be a part.
    Noise,
}

impl RejectReason {
    /// The name the JSON output uses.
    pub fn name(self) -> &'static str {
        match self {
            RejectReason::TouchesBorder => "touches_border",
            RejectReason::Noise => "noise",
        }
    }
}

/// A blob that is not reported as a piece.
#[derive(Clone, Debug, PartialEq)]
pub struct Rejected {
    /// Why it was left out.
    pub reason: RejectReason,
    /// Bounding box `[x0, y0, x1, y1)`, px.
    pub bbox_px: [u32; 4],
    /// Number of pixels.
    pub area_px: u64,
}

/// Everything the pipeline found in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Recognition {
    /// Frame width, px.
    pub width_px: u32,
    /// Frame height, px.
    pub height_px: u32,
    /// The zone frame from the two LEDs, when exactly one pair meets the criteria.
    pub zone: Option<ZoneFrame>,
    /// How the LED search ended (for diagnostics when `zone` is `None`).
    pub led_search: zone::LedSearch,
    /// The chapter's threshold (6.3.3), `None` when the histogram gives none. In zone 1
    /// its levels are those of the flattened frame, where the belt lies at
    /// [`illumination::FLAT_BELT`] (64); in zone 2 they are the frame's grey levels.
    pub threshold: Option<histogram::Threshold>,
    /// The recognised parts, in scan order.
    pub pieces: Vec<Piece>,
    /// Blobs left out, in scan order.
    pub rejected: Vec<Rejected>,
}

impl Recognition {
    /// Why no piece was reported, in a line of ASCII for a log or an error reply: which
    /// step came out empty. `None` when there are pieces.
    pub fn why_no_piece(&self) -> Option<String> {
        if !self.pieces.is_empty() {
            return None;
        }
        let Some(t) = self.threshold else {
            return Some("no threshold: the histogram has no two modes to part".into());
        };
        let count = |r: RejectReason| self.rejected.iter().filter(|x| x.reason == r).count();
        Some(format!(
            "none at threshold {} ({}; peaks {} and {}): {} blobs at the border, {} too small",
            t.level,
            t.rule.name(),
            t.background,
            t.foreground,
            count(RejectReason::TouchesBorder),
            count(RejectReason::Noise)
        ))
    }
}

/// Recognises the parts in a frame with the prototype classifier of the Primitive
/// Knowledge Base.
pub fn recognize(frame: &GrayImage, calibration: &Calibration) -> Recognition {
    recognize_with(frame, calibration, PrototypeClassifier::shared())
}

/// Recognises the parts in a frame, classifying each descriptor with `classifier`.
pub fn recognize_with(
    frame: &GrayImage,
    calibration: &Calibration,
    classifier: &dyn Classifier,
) -> Recognition {
    // Both zones work on the half-resolution frame first; the LEDs are found on it too.
    let half = illumination::half_resolution(frame);
    let leds = zone::find_leds_in(frame, &half, calibration);
    let led_search = zone::pair_leds(&leds, calibration);
    if calibration.polarity == Polarity::BrightPieces {
        return recognize_bright(frame, &half, calibration, classifier, &leds, led_search);
    }
    recognize_holes(frame, &half, calibration, classifier, &leds, led_search)
}

/// Zone 2: the holes of the female blocks, dark pieces in bright block tops. The frame's
/// threshold is the valley between its brightest mode (the tops) and the main mode below
/// it (the table, [`histogram::brightest_mode_threshold`]); the tops are found on
/// the half-resolution frame, and the holes are searched at full resolution only inside
/// each top's box, so that the dark surround of the blocks (most of the frame) is never
/// traced or filled.
///
/// A frame whose LEDs are found but whose valley rule gives no level, or a level at which
/// the tops enclose no hole, is looked at again at Otsu's three-class level (holes and
/// shadows, table, tops): the zone is known to hold blocks, so finding none is a reason
/// to look again, never a silent answer.
fn recognize_holes(
    frame: &GrayImage,
    half: &GrayImage,
    calibration: &Calibration,
    classifier: &dyn Classifier,
    leds: &[zone::Led],
    led_search: zone::LedSearch,
) -> Recognition {
    let zone = led_search.frame();
    let hist = histogram::Histogram::of(frame, calibration.histogram_stride_px);
    let min_area_px = calibration.min_area_px(zone.as_ref());
    let holes = Holes {
        frame,
        half,
        leds,
        min_area_px,
    };
    let mut threshold = histogram::brightest_mode_threshold(&hist);
    let mut found = threshold.map(|t| holes.at(t.level)).unwrap_or_default();
    let fallback = (found.0.is_empty() && zone.is_some())
        .then(|| histogram::otsu_three_class_threshold(&hist))
        .flatten();
    if let Some(fallback) = fallback {
        let again = holes.at(fallback.level);
        if !again.0.is_empty() || threshold.is_none() {
            (threshold, found) = (Some(fallback), again);
        }
    }
    let (mut pieces, mut rejected) = found;
    // Scan order of the frame: each piece's first boundary pixel, top to bottom, then left
    // to right.
    pieces.sort_by_key(|(y, x, _)| (*y, *x));
    rejected.sort_by_key(|(y, x, _)| (*y, *x));
    Recognition {
        width_px: frame.width(),
        height_px: frame.height(),
        zone,
        led_search,
        threshold,
        pieces: pieces
            .into_iter()
            .map(|(_, _, b)| describe(&b, b.centroid_px(), zone.as_ref(), calibration, classifier))
            .collect(),
        rejected: rejected.into_iter().map(|(_, _, r)| r).collect(),
    }
}

/// What zone 2 looks at to find the holes at one level.
struct Holes<'a> {
    frame: &'a GrayImage,
    half: &'a GrayImage,
    leds: &'a [zone::Led],
    min_area_px: u64,
}

/// Blobs found at one place of the frame, keyed by their first boundary pixel (y, x) for
/// the scan order.
type AtPixel<T> = Vec<(u32, u32, T)>;

impl Holes<'_> {
    /// The holes that the block tops brighter than `level` enclose (with their area and
    /// sums filled at full resolution), and the dark blobs left out.
    fn at(&self, level: u8) -> (AtPixel<search::Blob>, AtPixel<Rejected>) {
        let (frame, half, min_area_px) = (self.frame, self.half, self.min_area_px);
        // The level itself is background on both sides: pieces are strictly darker.
        let foreground = search::Foreground::Darker(level.saturating_add(1));
        let (w, h) = frame.dimensions();
        let mut found = Vec::new();
        let mut left_out = Vec::new();
        for top in search::find_blobs(half, level) {
            // A block top is bigger than any hole it holds.
            if top.area_px * 4 < min_area_px {
                continue;
            }
            let enclosed = search::fill(half, &top, search::Foreground::Brighter(level));
            let [tx0, ty0, tx1, ty1] = top.bbox_px;
            let (cx0, cy0) = ((2 * tx0).saturating_sub(3), (2 * ty0).saturating_sub(3));
            let (cx1, cy1) = ((2 * tx1 + 3).min(w), (2 * ty1 + 3).min(h));
            let crop = image::imageops::crop_imm(frame, cx0, cy0, cx1 - cx0, cy1 - cy0).to_image();
            let (crw, crh) = crop.dimensions();
            let crop_px = crw as u64 * crh as u64;
            let mut holes: Vec<search::Filled> = Vec::new();
            for blob in search::find_blobs_of(&crop, foreground) {
                let [fx, fy] = blob.boundary[0];
                let (gx, gy) = (fx + cx0, fy + cy0);
                // Each hole belongs to the top that encloses it (crops of close blocks
                // overlap).
                if !enclosed.contains(gx / 2, gy / 2) {
                    continue;
                }
                // A dark piece inside a hole already found is part of that hole.
                if holes.iter().any(|f| f.contains(fx, fy)) {
                    continue;
                }
                let moved = blob.shifted(cx0, cy0);
                if self.leds.iter().any(|led| led.is_blob(&moved)) {
                    continue;
                }
                let at_frame_edge = moved.touches_border(w, h);
                if blob.touches_border(crw, crh) && (!at_frame_edge || blob.area_px * 4 >= crop_px)
                {
                    // The dark surround of the block, seen in the corners of its box.
                    continue;
                }
                let reason = if at_frame_edge {
                    Some(RejectReason::TouchesBorder)
                } else if blob.area_px < min_area_px {
                    Some(RejectReason::Noise)
                } else {
                    None
                };
                if let Some(reason) = reason {
                    left_out.push((
                        gy,
                        gx,
                        Rejected {
                            reason,
                            bbox_px: moved.bbox_px,
                            area_px: moved.area_px,
                        },
                    ));
                    continue;
                }
                let filled = search::fill(&crop, &blob, foreground);
                let piece = search::Blob {
                    area_px: filled.area_px,
                    sum_x: filled.sum_x + cx0 as u64 * filled.area_px,
                    sum_y: filled.sum_y + cy0 as u64 * filled.area_px,
                    ..moved
                };
                holes.push(filled);
                found.push((gy, gx, piece));
            }
        }
        (found, left_out)
    }
}

/// Zone 1: bright pieces on the belt. The frame is halved (the mean of the middle two of
/// each 2x2 block) and flattened by its background ([`illumination`]); the chapter's
/// two-peak threshold (6.3.3) on the flattened histogram, or Otsu's when it has no clear
/// valley, bounds the level at which pieces are found, just above the belt's noise; each
/// piece is then cut again at full resolution at its own halfway level
/// ([`search::refine_at_levels`]).
fn recognize_bright(
    frame: &GrayImage,
    half: &GrayImage,
    calibration: &Calibration,
    classifier: &dyn Classifier,
    leds: &[zone::Led],
    led_search: zone::LedSearch,
) -> Recognition {
    let zone = led_search.frame();
    let mut rec = Recognition {
        width_px: frame.width(),
        height_px: frame.height(),
        zone,
        led_search,
        threshold: None,
        pieces: Vec::new(),
        rejected: Vec::new(),
    };
    let Some(bg) = illumination::Background::fit(half) else {
        return rec;
    };
    let (hw, hh) = (half.width() as usize, half.height() as usize);
    let table = illumination::LevelTable::of(&bg, hw, hh);
    let stride = (calibration.histogram_stride_px / 2).max(1);
    let hist = illumination::flattened_histogram(half, &table, stride);
    let Some(threshold) =
        histogram::two_peak_threshold(&hist).or_else(|| histogram::otsu_threshold(&hist))
    else {
        return rec;
    };
    rec.threshold = Some(threshold);
    let belt_sigma = histogram::mode_sigma(&hist, threshold.background) as f32;
    let valley = threshold.level as f32 - illumination::FLAT_BELT;
    // Just above the belt's noise, so that a dim piece is found whole; never above the
    // chapter's valley.
    let above = (4.5 * belt_sigma).max(6.0).min(valley.max(6.0));
    let mask = illumination::binarise(half, &table, above);
    let min_area_px = calibration.min_area_px(zone.as_ref());
    let sees_walls = calibration.camera.is_some() && calibration.part_height_mm > 0.0;
    let bright = Bright {
        frame,
        half,
        mask: &mask,
        bg: &bg,
        table: &table,
        leds,
        min_area_px,
        share: if sees_walls { 0.75 } else { 0.5 },
        method: calibration.method,
    };
    let described = |piece: Cut| {
        describe(
            &piece.blob,
            piece.centroid_px,
            zone.as_ref(),
            calibration,
            classifier,
        )
    };
    for blob in search::find_blobs(&mask, 127) {
        match bright.piece_of(&blob, None) {
            Found::Piece(piece) => rec.pieces.push(described(piece)),
            Found::Left(rejected) => {
                let touches = rejected.reason == RejectReason::TouchesBorder;
                rec.rejected.push(rejected);
                if !touches {
                    continue;
                }
                // A piece on a bright surround that reaches the border (a side rail of
                // the belt) is one blob with it: cut that blob again at the valley
                // above its own main mode, the surround's.
                for (part, levels) in bright.split_from_surround(&blob) {
                    if let Found::Piece(piece) = bright.piece_of(&part, Some(levels)) {
                        rec.pieces.push(described(piece));
                    }
                }
            }
            Found::Nothing => {}
        }
    }
    rec
}

/// What zone 1 looks at for each blob of its half-resolution mask.
struct Bright<'a> {
    frame: &'a GrayImage,
    half: &'a GrayImage,
    mask: &'a GrayImage,
    bg: &'a illumination::Background,
    table: &'a illumination::LevelTable,
    leds: &'a [zone::Led],
    min_area_px: u64,
    /// How far from the surround's level to the top's each piece is cut again.
    share: f64,
    /// Whose centroid the piece gets.
    method: Method,
}

/// A piece cut at full resolution, with its sub-pixel centroid.
struct Cut {
    blob: search::Blob,
    centroid_px: [f64; 2],
}

/// What a blob of the half-resolution mask turned out to be.
enum Found {
    /// A piece to describe.
    Piece(Cut),
    /// A blob to report as left out.
    Left(Rejected),
    /// An LED, a speck of noise, or nothing once cut again.
    Nothing,
}

impl Bright<'_> {
    /// Cuts one half-resolution blob again at full resolution, halfway between its top
    /// level and its surround's: `levels` (surround, top, grey levels) when known, else
    /// the belt's fitted level and the median of the blob's pixels.
    fn piece_of(&self, blob: &search::Blob, levels: Option<(f64, f64)>) -> Found {
        let (w, h) = self.frame.dimensions();
        let (hw, hh) = (self.half.width() as usize, self.half.height() as usize);
        let [bx0, by0, bx1, by1] = blob.bbox_px;
        let bbox_px = [2 * bx0, 2 * by0, (2 * bx1).min(w), (2 * by1).min(h)];
        let is_led = self.leds.iter().any(|led| {
            let [cx, cy] = led.centre_px;
            (blob.area_px as f64 * 4.0) < 8.0 * led.coverage_area_px.max(led.area_px)
                && cx >= bbox_px[0] as f64
                && cx <= bbox_px[2] as f64
                && cy >= bbox_px[1] as f64
                && cy <= bbox_px[3] as f64
        });
        // Specks of a few sensor pixels are noise of the camera, not blobs to report.
        if is_led || blob.area_px * 64 < self.min_area_px {
            return Found::Nothing;
        }
        let touches = bx0 == 0 || by0 == 0 || bx1 as usize >= hw || by1 as usize >= hh;
        let reason = if touches {
            Some(RejectReason::TouchesBorder)
        } else if blob.area_px * 4 < self.min_area_px {
            Some(RejectReason::Noise)
        } else {
            None
        };
        if let Some(reason) = reason {
            return Found::Left(Rejected {
                reason,
                bbox_px,
                area_px: blob.area_px * 4,
            });
        }
        let (belt, top) = match levels {
            Some((surround, top)) => (surround, Some(top)),
            None => (
                self.bg
                    .at(0.5 * (bx0 + bx1) as f64, 0.5 * (by0 + by1) as f64),
                self.median_level(blob),
            ),
        };
        let region = [
            bbox_px[0].saturating_sub(4),
            bbox_px[1].saturating_sub(4),
            bbox_px[2] + 4,
            bbox_px[3] + 4,
        ];
        let counts = self.method.counts_pixels();
        let refined = top.and_then(|t| {
            search::refine_at_levels(self.frame, region, belt, t, self.share, counts)
        });
        let Some(piece) = refined else {
            return Found::Nothing;
        };
        if piece.touches_border(w, h) {
            return Found::Left(Rejected {
                reason: RejectReason::TouchesBorder,
                bbox_px: piece.bbox_px,
                area_px: piece.area_px,
            });
        }
        let (centroid_px, area_px) = self.method.piece_centroid(self.frame, &piece);
        Found::Piece(Cut {
            blob: search::Blob { area_px, ..piece },
            centroid_px,
        })
    }

    /// The piece's top level: the median of its half-resolution pixels in the mask.
    fn median_level(&self, blob: &search::Blob) -> Option<f64> {
        let hw = self.half.width() as usize;
        let (mask, hraw) = (self.mask.as_raw(), self.half.as_raw());
        let [bx0, by0, bx1, by1] = blob.bbox_px.map(|v| v as usize);
        let mut counts = [0u32; 256];
        let mut n = 0u32;
        for y in by0..by1 {
            for x in bx0..bx1 {
                if mask[y * hw + x] != 0 {
                    counts[hraw[y * hw + x] as usize] += 1;
                    n += 1;
                }
            }
        }
        let mut seen = 0;
        (0..256)
            .find(|&g| {
                seen += counts[g];
                2 * seen >= n
            })
            .map(|g| g as f64)
    }

    /// The pieces inside a blob that reaches the border, when its pixels have a mode
    /// above their main one (pieces on a rail): the blobs brighter than the valley above
    /// the main mode that do not reach the border themselves, each with the two modes' grey levels
    /// round its centre as its surround's level and its top's. Nothing when the blob
    /// has one mode.
    fn split_from_surround(&self, blob: &search::Blob) -> Vec<(search::Blob, (f64, f64))> {
        let hw = self.half.width() as usize;
        let (mask, hraw) = (self.mask.as_raw(), self.half.as_raw());
        let [x0, y0, x1, y1] = blob.bbox_px.map(|v| v as usize);
        let flat = |x: usize, y: usize| {
            let shift = illumination::FLAT_BELT - self.table.at(x, y);
            (hraw[y * hw + x] as f32 + shift).clamp(0.0, 255.0) as u8
        };
        let histogram_of = |own: &dyn Fn(usize, usize) -> bool| {
            let mut hist = histogram::Histogram { counts: [0; 256] };
            for y in y0..y1 {
                for x in x0..x1 {
                    if mask[y * hw + x] != 0 && own(x, y) {
                        hist.counts[flat(x, y) as usize] += 1;
                    }
                }
            }
            hist
        };
        // The box first, which is cheap and most often has one mode; then the blob's
        // own pixels, without the other pieces its box holds.
        if histogram::valley_above_main_mode(&histogram_of(&|_, _| true)).is_none() {
            return Vec::new();
        }
        let filled = search::fill(self.mask, blob, search::Foreground::Brighter(127));
        let own = |x: usize, y: usize| filled.contains(x as u32, y as u32);
        let Some(modes) = histogram::valley_above_main_mode(&histogram_of(&own)) else {
            return Vec::new();
        };
        let (cw, ch) = (x1 - x0, y1 - y0);
        let mut cut = vec![0u8; cw * ch];
        for y in y0..y1 {
            for x in x0..x1 {
                if mask[y * hw + x] != 0 && own(x, y) && flat(x, y) > modes.level {
                    cut[(y - y0) * cw + x - x0] = 255;
                }
            }
        }
        let Some(cut) = GrayImage::from_raw(cw as u32, ch as u32, cut) else {
            return Vec::new();
        };
        let (hw32, hh32) = self.half.dimensions();
        search::find_blobs(&cut, 127)
            .into_iter()
            .map(|b| b.shifted(x0 as u32, y0 as u32))
            .filter(|b| !b.touches_border(hw32, hh32))
            .map(|b| {
                let [bx0, by0, bx1, by1] = b.bbox_px;
                let (cx, cy) = ((bx0 + bx1) as usize / 2, (by0 + by1) as usize / 2);
                let unflat = |g: u8| {
                    self.table.at(cx, cy) as f64 + g as f64 - illumination::FLAT_BELT as f64
                };
                (b, (unflat(modes.background), unflat(modes.foreground)))
            })
            .collect()
    }
}

/// Steps 6.3.5-7.1 for one blob: centroid, orientation, BOF, descriptor, class.
fn describe(
    blob: &search::Blob,
    centroid_px: [f64; 2],
    zone: Option<&ZoneFrame>,
    calibration: &Calibration,
    classifier: &dyn Classifier,
) -> Piece {
    let profile = bof::RadialProfile::of(&blob.boundary, centroid_px, bof::PROFILE_SAMPLES);
    let read = calibration
        .method
        .orientation(&blob.boundary, centroid_px, &profile);
    let start_rad = read.corner_rad;
    let bof = bof::from_profile(&profile, start_rad);
    let image_to_zone_deg = zone.map_or(0.0, |z| z.x_axis_deg());
    let centroid_mm = zone.map(|z| {
        let measured = calibration
            .lens
            .map_or(centroid_px, |l| l.undistort_px(centroid_px));
        let seen = z.to_zone_mm(measured);
        match &calibration.camera {
            Some(cam) => cam.to_plane_mm(z, seen, calibration.part_height_mm),
            None => seen,
        }
    });
    let canonical_deg = start_rad.to_degrees() - image_to_zone_deg;
    let chord_deg = (read.chord_deg - image_to_zone_deg).rem_euclid(180.0);
    let raw_orientation_deg = (canonical_deg - 45.0).rem_euclid(360.0);
    let unclassified = CfdPose::new(
        bof,
        centroid_mm,
        raw_orientation_deg,
        calibration.part_height_mm,
        None,
    );
    let Classification { class, confidence } = classifier.classify(&unclassified);
    let orientation_deg = orientation::class_orientation_deg(class, canonical_deg);
    let descriptor = CfdPose::new(
        unclassified.bof,
        centroid_mm,
        orientation_deg.unwrap_or(0.0),
        calibration.part_height_mm,
        Some(class),
    );
    Piece {
        class,
        confidence,
        centroid_px,
        centroid_mm,
        orientation_deg,
        chord_deg,
        raw_orientation_deg,
        bbox_px: blob.bbox_px,
        area_px: blob.area_px,
        boundary_px: blob.boundary.clone(),
        descriptor,
    }
}
