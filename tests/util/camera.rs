//! A second, independent source of camera frames for the recognition tests: written apart
//! from `twin::synthetic` (it shares no code with it, nor with `twin::shape`), with its
//! own geometry, its own rasteriser and its own model of a camera, so that the tests can
//! show the recognizer holds on frames the project did not tune its drawing to.
//!
//! Choices, all of them this generator's own:
//!
//! - **Geometry.** Parts are given by their area centroid and orientation in the zone
//!   frame (the frames-and-poses conventions of `docs/frames-and-poses.md`). The shapes
//!   are defined here from scratch as point sets in a frame centred on the square's
//!   centre: a disc; a square; a radiused square, which is three quadrants of the square
//!   plus the quarter disc of radius side/2 in the (+x, +y) quadrant. The radiused
//!   square's area centroid is derived below ([`centroid_offset_mm`]) and checked against
//!   the rasterised coverage in this module's own test.
//! - **Rasteriser.** Inside tests at the pixel *corners* of a part's box; since every
//!   shape is convex, a pixel whose four corners are inside is inside, and one whose four
//!   corners are outside (and that holds no vertex of the shape) is outside. Every other
//!   pixel is sampled on a 16 x 16 grid (coverage to 1/256).
//! - **Light.** The scene's reflectance (belt with a two-octave value-noise texture,
//!   seams, dirt; part tops of their own reflectance with a brushed grain; shadows that
//!   darken the belt) times an illumination with a linear gradient (bright side up to 3x
//!   the dark side) and a quadratic vignetting (up to 40% in the corners).
//! - **LEDs.** Emissive 3 mm discs whose emission is set so that the blurred disc plus its
//!   halo crosses GL 245 on the LED's rim (within a few grey levels): the spec's rule,
//!   that the pixels above GL 245 stand for the LED, holds on these frames as it would
//!   with a correctly exposed real camera. The halo (bloom) is added after the optics:
//!   an amplitude of 40-160 GL above the surround at the rim, decaying exponentially
//!   over 1-3.5 px, which always stays below GL 245.
//! - **Optics.** A Gaussian lens blur (sigma 0.5-1.5 px) and, on hard frames, a motion
//!   blur along image x (a box of up to 3 px), both symmetric so that no edge moves on
//!   average; the truth is the pose at mid-exposure.
//! - **Sensor.** Shot noise (variance proportional to the signal), Gaussian read noise
//!   (sigma up to 6 GL), column fixed-pattern offsets and row noise, clipping at a
//!   saturation level anywhere in 250-255, rounding to 8 bits, then impulse
//!   (salt-and-pepper) noise on hard frames.
//!
//! Every random term comes from the frame's seed (ChaCha8).

use image::GrayImage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use twin::shape::Class;

/// Frame width, px.
pub const WIDTH: u32 = 640;
/// Frame height, px.
pub const HEIGHT: u32 = 480;

/// The ranges a frame's conditions are drawn from.
#[derive(Clone, Copy, Debug)]
pub struct Look {
    /// Scale, px/mm.
    pub scale: [f64; 2],
    /// LED line angle, degrees.
    pub led_line_deg: [f64; 2],
    /// Light gradient: bright side over dark side across the frame.
    pub gradient_ratio: [f64; 2],
    /// Vignetting: the share of light lost in the frame's corners.
    pub vignetting: [f64; 2],
    /// Brightest over darkest part top in one frame.
    pub part_ratio: [f64; 2],
    /// Least contrast between a part top and the belt around it, GL.
    pub contrast_gl: [f64; 2],
    /// Lens blur sigma, px.
    pub blur_px: [f64; 2],
    /// Motion blur length along image x, px.
    pub motion_px: [f64; 2],
    /// Halo amplitude at an LED's rim, GL above the surround.
    pub halo_gl: [f64; 2],
    /// Halo decay length, px.
    pub halo_px: [f64; 2],
    /// Gaussian read noise sigma, GL.
    pub read_noise_gl: [f64; 2],
    /// Share of pixels hit by impulse noise.
    pub impulse: [f64; 2],
    /// Number of dirt specks on the belt.
    pub dirt: [u32; 2],
    /// Number of belt seams.
    pub seams: [u32; 2],
    /// Least gap between two parts, mm.
    pub gap_mm: f64,
    /// Whether one pair of parts is put at exactly the least gap (+0-1 mm).
    pub tight_pair: bool,
    /// Chance of an extra part cut by the frame border.
    pub cut_part_chance: f64,
}

impl Look {
    /// Frames like a good camera's: slight glow, differing reflectance, a gradient,
    /// vignetting, noise sigma up to 6.
    pub fn normal() -> Self {
        Look {
            scale: [2.9, 3.5],
            led_line_deg: [-15.0, 15.0],
            gradient_ratio: [1.0, 1.6],
            vignetting: [0.0, 0.25],
            part_ratio: [1.0, 1.5],
            contrast_gl: [45.0, 90.0],
            blur_px: [0.5, 1.0],
            motion_px: [0.0, 0.0],
            halo_gl: [40.0, 100.0],
            halo_px: [1.0, 2.0],
            read_noise_gl: [1.0, 6.0],
            impulse: [0.0, 0.0],
            dirt: [0, 3],
            seams: [0, 0],
            gap_mm: 8.0,
            tight_pair: false,
            cut_part_chance: 0.0,
        }
    }

    /// Frames at the edge of what the cell promises: strong gradients, low contrast,
    /// dirt and seams, impulse noise, parts 4 mm apart, parts cut by the border, the
    /// whole scale and LED-angle range.
    pub fn hard() -> Self {
        Look {
            scale: [2.6, 3.8],
            led_line_deg: [-30.0, 30.0],
            gradient_ratio: [1.0, 3.0],
            vignetting: [0.0, 0.4],
            part_ratio: [1.0, 2.0],
            contrast_gl: [25.0, 45.0],
            blur_px: [0.6, 1.5],
            motion_px: [0.0, 3.0],
            halo_gl: [60.0, 160.0],
            halo_px: [1.5, 3.5],
            read_noise_gl: [2.0, 6.0],
            impulse: [0.0005, 0.005],
            dirt: [5, 20],
            seams: [1, 3],
            gap_mm: 4.0,
            tight_pair: true,
            cut_part_chance: 0.5,
        }
    }
}

/// The shapes, defined here from scratch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A disc of diameter `size`.
    Disc,
    /// A square of side `size`.
    Square,
    /// A square of side `size` whose (+x, +y) corner is rounded with radius `size / 2`.
    Radiused,
}

impl Kind {
    /// The class the recognizer should report.
    pub fn class(self) -> Class {
        match self {
            Kind::Disc => Class::Circle,
            Kind::Square => Class::Square,
            Kind::Radiused => Class::RadiusedSquare,
        }
    }
}

/// One part at its pose.
#[derive(Clone, Copy, Debug)]
pub struct Part {
    /// Its shape.
    pub kind: Kind,
    /// Diameter or side, mm.
    pub size_mm: f64,
    /// Area centroid in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// Rotation in the zone frame, degrees from +X towards +Y.
    pub phi_deg: f64,
    /// The top's grey level under unit illumination.
    pub top_gl: f64,
}

/// The offset from the square's centre to the area centroid, shape frame, mm: zero for
/// the disc and the square. For the radiused square of half-side h: three h x h
/// quadrants centred at (+-h/2, +-h/2) less the (+, +) one, plus a quarter disc of
/// radius h whose centroid lies 4h/(3 pi) along each axis; the x sum is -h³/2 + h³/3.
pub fn centroid_offset_mm(kind: Kind, size_mm: f64) -> [f64; 2] {
    match kind {
        Kind::Disc | Kind::Square => [0.0, 0.0],
        Kind::Radiused => {
            let h = size_mm / 2.0;
            let area = 3.0 * h * h + PI * h * h / 4.0;
            let c = (-h * h * h / 6.0) / area;
            [c, c]
        }
    }
}

/// Whether a point of the shape frame (centred on the square's centre, mm) is inside.
fn inside(kind: Kind, size_mm: f64, p: [f64; 2]) -> bool {
    let h = size_mm / 2.0;
    match kind {
        Kind::Disc => p[0] * p[0] + p[1] * p[1] < h * h,
        Kind::Square => p[0].abs() < h && p[1].abs() < h,
        Kind::Radiused => {
            p[0].abs() < h
                && p[1].abs() < h
                && (p[0] <= 0.0 || p[1] <= 0.0 || p[0] * p[0] + p[1] * p[1] < h * h)
        }
    }
}

/// The zone frame as the generator places it.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    /// LED A's centre, px.
    pub led_a_px: [f64; 2],
    /// The LED line's angle, degrees.
    pub led_line_deg: f64,
    /// px/mm.
    pub scale: f64,
    /// sin and cos of the LED line's angle.
    sin_cos: (f64, f64),
}

impl Placement {
    /// The zone frame with LED A at `led_a_px`, the LED line at `led_line_deg`.
    pub fn new(led_a_px: [f64; 2], led_line_deg: f64, scale: f64) -> Self {
        Placement {
            led_a_px,
            led_line_deg,
            scale,
            sin_cos: led_line_deg.to_radians().sin_cos(),
        }
    }

    /// Zone mm to image px.
    pub fn to_px(self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.sin_cos;
        [
            self.led_a_px[0] + self.scale * (c * p[0] - s * p[1]),
            self.led_a_px[1] + self.scale * (s * p[0] + c * p[1]),
        ]
    }

    /// Image px to zone mm.
    pub fn to_mm(self, q: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.sin_cos;
        let d = [
            (q[0] - self.led_a_px[0]) / self.scale,
            (q[1] - self.led_a_px[1]) / self.scale,
        ];
        [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
    }
}

/// A part as the generator drew it, with its exact pose.
#[derive(Clone, Copy, Debug)]
pub struct TruthPart {
    /// The class to report.
    pub class: Class,
    /// Diameter or side, mm.
    pub size_mm: f64,
    /// Area centroid, zone mm.
    pub centroid_mm: [f64; 2],
    /// Area centroid, image px.
    pub centroid_px: [f64; 2],
    /// The spec's orientation (reduced on the class's symmetry), `None` for a disc.
    pub orientation_deg: Option<f64>,
    /// The part top's contrast over the belt around it, GL (before noise).
    pub contrast_gl: f64,
}

/// Everything known about one generated frame.
#[derive(Clone, Debug)]
pub struct Truth {
    /// The zone frame.
    pub placement: Placement,
    /// The LED centres, px (A first).
    pub leds_px: [[f64; 2]; 2],
    /// The parts wholly in view.
    pub parts: Vec<TruthPart>,
    /// Parts cut by the frame border (to be rejected, never reported).
    pub cut: Vec<TruthPart>,
    /// The conditions drawn, for reports.
    pub conditions: Conditions,
}

/// The conditions one frame was drawn under.
#[derive(Clone, Copy, Debug, Default)]
pub struct Conditions {
    /// Bright over dark side of the gradient.
    pub gradient_ratio: f64,
    /// Light lost in the corners.
    pub vignetting: f64,
    /// Brightest over darkest top.
    pub part_ratio: f64,
    /// Lens blur sigma, px.
    pub blur_px: f64,
    /// Motion blur, px.
    pub motion_px: f64,
    /// Halo at the LED rim, GL.
    pub halo_gl: f64,
    /// Read noise sigma, GL.
    pub read_noise_gl: f64,
    /// Impulse noise share.
    pub impulse: f64,
    /// Saturation level, GL.
    pub saturation_gl: f64,
    /// Least part contrast, GL.
    pub least_contrast_gl: f64,
}

fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] <= r[0] {
        r[0]
    } else {
        r[0] + (r[1] - r[0]) * rng.random::<f64>()
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let u: f64 = rng.random::<f64>().max(1e-300);
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
}

/// Per-pixel coverage of one shape over its pixel box.
struct Cover {
    x0: i64,
    y0: i64,
    w: i64,
    h: i64,
    v: Vec<f32>,
}

impl Cover {
    fn at(&self, x: i64, y: i64) -> f32 {
        let (i, j) = (x - self.x0, y - self.y0);
        if i < 0 || j < 0 || i >= self.w || j >= self.h {
            0.0
        } else {
            self.v[(j * self.w + i) as usize]
        }
    }
}

/// Rasterises a convex shape given by an image-plane inside test, its bounding disc
/// (centre, radius px) and its vertices (px, for the corners that could poke into a pixel
/// without covering any pixel corner).
fn rasterise(
    centre: [f64; 2],
    radius: f64,
    vertices: &[[f64; 2]],
    is_in: impl Fn(f64, f64) -> bool,
) -> Cover {
    const SUB: usize = 16;
    let x0 = (centre[0] - radius - 1.0).floor().max(0.0) as i64;
    let y0 = (centre[1] - radius - 1.0).floor().max(0.0) as i64;
    let x1 = ((centre[0] + radius + 1.0).ceil() as i64).min(WIDTH as i64);
    let y1 = ((centre[1] + radius + 1.0).ceil() as i64).min(HEIGHT as i64);
    let (w, h) = ((x1 - x0).max(0), (y1 - y0).max(0));
    let cw = (w + 1) as usize;
    let corners: Vec<bool> = (0..(h + 1) * (w + 1))
        .map(|k| {
            let (i, j) = (k % (w + 1), k / (w + 1));
            is_in((x0 + i) as f64, (y0 + j) as f64)
        })
        .collect();
    let mut v = vec![0f32; (w * h) as usize];
    for j in 0..h as usize {
        for i in 0..w as usize {
            let c = [
                corners[j * cw + i],
                corners[j * cw + i + 1],
                corners[(j + 1) * cw + i],
                corners[(j + 1) * cw + i + 1],
            ];
            let (px, py) = ((x0 + i as i64) as f64, (y0 + j as i64) as f64);
            let holds_vertex = vertices
                .iter()
                .any(|q| q[0] >= px && q[0] < px + 1.0 && q[1] >= py && q[1] < py + 1.0);
            v[j * w as usize + i] = if c.iter().all(|&b| b) {
                1.0
            } else if c.iter().all(|&b| !b) && !holds_vertex {
                0.0
            } else {
                let mut n = 0;
                for sj in 0..SUB {
                    for si in 0..SUB {
                        let qx = px + (si as f64 + 0.5) / SUB as f64;
                        let qy = py + (sj as f64 + 0.5) / SUB as f64;
                        n += is_in(qx, qy) as u32;
                    }
                }
                n as f32 / (SUB * SUB) as f32
            };
        }
    }
    Cover { x0, y0, w, h, v }
}

/// The coverage of a part (shifted by `offset_mm` in the zone frame, for its shadow).
fn cover_part(pl: &Placement, part: &Part, offset_mm: [f64; 2]) -> Cover {
    let g = centroid_offset_mm(part.kind, part.size_mm);
    let (s, c) = part.phi_deg.to_radians().sin_cos();
    // The square's centre in the zone frame.
    let centre_mm = [
        part.centroid_mm[0] + offset_mm[0] - (c * g[0] - s * g[1]),
        part.centroid_mm[1] + offset_mm[1] - (s * g[0] + c * g[1]),
    ];
    let h = part.size_mm / 2.0;
    let vertices: Vec<[f64; 2]> = match part.kind {
        Kind::Disc => Vec::new(),
        _ => [[h, h], [-h, h], [-h, -h], [h, -h]]
            .iter()
            .map(|p| {
                pl.to_px([
                    centre_mm[0] + c * p[0] - s * p[1],
                    centre_mm[1] + s * p[0] + c * p[1],
                ])
            })
            .collect(),
    };
    let kind = part.kind;
    let size = part.size_mm;
    let is_in = |x: f64, y: f64| {
        let z = pl.to_mm([x, y]);
        let d = [z[0] - centre_mm[0], z[1] - centre_mm[1]];
        inside(kind, size, [c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    };
    rasterise(
        pl.to_px(centre_mm),
        h * std::f64::consts::SQRT_2 * pl.scale + 1.0,
        &vertices,
        is_in,
    )
}

/// The bounding disc radius of a part about its centroid, mm.
fn reach_mm(part: &Part) -> f64 {
    let g = centroid_offset_mm(part.kind, part.size_mm);
    part.size_mm / 2.0 * std::f64::consts::SQRT_2 + g[0].abs() * std::f64::consts::SQRT_2
}

/// Points along a part's outline, zone mm (for gap checks).
fn outline_mm(part: &Part) -> Vec<[f64; 2]> {
    let g = centroid_offset_mm(part.kind, part.size_mm);
    let (s, c) = part.phi_deg.to_radians().sin_cos();
    let h = part.size_mm / 2.0;
    let mut pts = Vec::new();
    for k in 0..160 {
        let a = k as f64 * 2.0 * PI / 160.0;
        let dir = [a.cos(), a.sin()];
        // March out from the square's centre to the outline.
        let (mut lo, mut hi) = (0.0, h * 1.5);
        for _ in 0..30 {
            let m = 0.5 * (lo + hi);
            if inside(part.kind, part.size_mm, [m * dir[0], m * dir[1]]) {
                lo = m;
            } else {
                hi = m;
            }
        }
        let p = [lo * dir[0] - g[0], lo * dir[1] - g[1]];
        pts.push([
            part.centroid_mm[0] + c * p[0] - s * p[1],
            part.centroid_mm[1] + s * p[0] + c * p[1],
        ]);
    }
    pts
}

fn gap_mm(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let mut best = f64::INFINITY;
    for p in a {
        for q in b {
            best = best.min((p[0] - q[0]).hypot(p[1] - q[1]));
        }
    }
    best
}

/// A two-octave value-noise texture, in [-1, 1].
struct Texture {
    cell: f64,
    n: usize,
    lattice: Vec<f64>,
}

impl Texture {
    fn new(rng: &mut ChaCha8Rng, cell: f64) -> Self {
        let n = (WIDTH.max(HEIGHT) as f64 / cell) as usize + 3;
        let lattice = (0..n * n)
            .map(|_| 2.0 * rng.random::<f64>() - 1.0)
            .collect();
        Texture { cell, n, lattice }
    }

    fn at(&self, x: f64, y: f64) -> f64 {
        let (u, v) = (x / self.cell, y / self.cell);
        let (i, j) = (u.floor() as usize, v.floor() as usize);
        let (fu, fv) = (u - u.floor(), v - v.floor());
        let (fu, fv) = (fu * fu * (3.0 - 2.0 * fu), fv * fv * (3.0 - 2.0 * fv));
        let l = |a: usize, b: usize| self.lattice[(b.min(self.n - 1)) * self.n + a.min(self.n - 1)];
        let top = l(i, j) * (1.0 - fu) + l(i + 1, j) * fu;
        let bot = l(i, j + 1) * (1.0 - fu) + l(i + 1, j + 1) * fu;
        top * (1.0 - fv) + bot * fv
    }
}

/// Separable Gaussian blur with clamped edges.
fn gaussian_blur(img: &mut [f64], sigma: f64) {
    if sigma <= 0.0 {
        return;
    }
    let r = (3.0 * sigma).ceil() as i64;
    let k: Vec<f64> = (-r..=r)
        .map(|d| (-(d * d) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|v| v / sum).collect();
    convolve(img, &k, r);
}

/// Convolves rows, then columns, with the same kernel of radius `r`.
fn convolve(img: &mut [f64], k: &[f64], r: i64) {
    convolve_rows(img, k, r);
    let (w, h) = (WIDTH as i64, HEIGHT as i64);
    let mut tmp = vec![0.0; img.len()];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (t, kv) in k.iter().enumerate() {
                let yy = (y + t as i64 - r).clamp(0, h - 1);
                s += kv * img[(yy * w + x) as usize];
            }
            tmp[(y * w + x) as usize] = s;
        }
    }
    img.copy_from_slice(&tmp);
}

fn convolve_rows(img: &mut [f64], k: &[f64], r: i64) {
    let (w, h) = (WIDTH as i64, HEIGHT as i64);
    let mut row = vec![0.0; w as usize];
    for y in 0..h {
        let base = (y * w) as usize;
        for x in 0..w {
            let mut s = 0.0;
            for (t, kv) in k.iter().enumerate() {
                let xx = (x + t as i64 - r).clamp(0, w - 1);
                s += kv * img[base + xx as usize];
            }
            row[x as usize] = s;
        }
        img[base..base + w as usize].copy_from_slice(&row);
    }
}

/// A box blur of `len` px (fractional ends) along image x: the belt's motion.
fn motion_blur(img: &mut [f64], len: f64) {
    if len < 0.05 {
        return;
    }
    let r = (len / 2.0).ceil() as i64;
    let k: Vec<f64> = (-r..=r)
        .map(|d| {
            // Overlap of [d - 1/2, d + 1/2] with [-len/2, len/2].
            let lo = (d as f64 - 0.5).max(-len / 2.0);
            let hi = (d as f64 + 0.5).min(len / 2.0);
            (hi - lo).max(0.0)
        })
        .collect();
    let sum: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|v| v / sum).collect();
    convolve_rows(img, &k, r);
}

/// Draws one frame under `look` at `seed`: the image and its exact truth.
pub fn frame(look: &Look, seed: u64) -> (GrayImage, Truth) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_cafe_f00d);
    let scale = uniform(&mut rng, look.scale);
    let led_line_deg = uniform(&mut rng, look.led_line_deg);
    let led_span = 50.0 * scale;
    let (ls, lc) = led_line_deg.to_radians().sin_cos();
    let margin = 22.0;
    // LED A so that both LEDs sit in the top band of the frame.
    let y_lo = margin + (-ls * led_span).max(0.0);
    let y_hi = margin + 40.0 + (-ls * led_span).max(0.0);
    let led_a_px = [
        uniform(&mut rng, [margin, WIDTH as f64 - margin - lc * led_span]),
        uniform(&mut rng, [y_lo, y_hi]),
    ];
    let pl = Placement::new(led_a_px, led_line_deg, scale);
    let leds_px = [pl.to_px([0.0, 0.0]), pl.to_px([50.0, 0.0])];
    let led_r_px = 1.5 * scale;

    // Photometry.
    let belt_gl = uniform(&mut rng, [45.0, 75.0]);
    let gradient_ratio = uniform(&mut rng, look.gradient_ratio);
    let grad_dir = uniform(&mut rng, [0.0, 2.0 * PI]);
    let vignetting = uniform(&mut rng, look.vignetting);
    let part_ratio = uniform(&mut rng, look.part_ratio);
    let least_contrast = uniform(&mut rng, look.contrast_gl);
    let a = (gradient_ratio - 1.0) / (gradient_ratio + 1.0);
    let (gs, gc) = grad_dir.sin_cos();
    let (cx, cy) = (WIDTH as f64 / 2.0, HEIGHT as f64 / 2.0);
    let half_diag = cx.hypot(cy);
    let reach = cx * gc.abs() + cy * gs.abs();
    let gradient = move |x: f64, y: f64| 1.0 + a * ((x - cx) * gc + (y - cy) * gs) / reach;
    let vignette =
        move |x: f64, y: f64| 1.0 - vignetting * ((x - cx).hypot(y - cy) / half_diag).powi(2);
    // The gradient is normalised so that the frame's mean light is 1.
    let light = move |x: f64, y: f64| gradient(x, y) * vignette(x, y);

    // Parts: wholly in view, clear of the LEDs and of each other.
    let n_parts = rng.random_range(1..=4usize);
    let mut parts: Vec<Part> = Vec::new();
    let kinds = [Kind::Disc, Kind::Square, Kind::Radiused];
    let in_view = |p: &Part, pad_px: f64| {
        let q = pl.to_px(p.centroid_mm);
        let r = reach_mm(p) * scale + pad_px;
        q[0] - r >= 0.0 && q[1] - r >= 0.0 && q[0] + r <= WIDTH as f64 && q[1] + r <= HEIGHT as f64
    };
    let clear_of_leds = |p: &Part| {
        let q = pl.to_px(p.centroid_mm);
        leds_px
            .iter()
            .all(|l| (q[0] - l[0]).hypot(q[1] - l[1]) > reach_mm(p) * scale + 6.0 * scale)
    };
    let mut outlines: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut tries = 0;
    while parts.len() < n_parts && tries < 4000 {
        tries += 1;
        let kind = kinds[rng.random_range(0..3usize)];
        let size_mm = uniform(&mut rng, [18.0, 32.0]);
        let phi_deg = uniform(&mut rng, [0.0, 360.0]);
        let centroid_mm = if look.tight_pair && parts.len() == 1 && tries < 2000 {
            // Next to the first part, at the least gap plus up to 1 mm.
            let want = look.gap_mm + rng.random::<f64>();
            let dir = uniform(&mut rng, [0.0, 2.0 * PI]);
            let base = parts[0].centroid_mm;
            let probe = |d: f64| Part {
                kind,
                size_mm,
                centroid_mm: [base[0] + d * dir.cos(), base[1] + d * dir.sin()],
                phi_deg,
                top_gl: 0.0,
            };
            let (mut lo, mut hi) = (0.0, 80.0);
            for _ in 0..30 {
                let m = 0.5 * (lo + hi);
                if gap_mm(&outline_mm(&probe(m)), &outlines[0]) < want {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            probe(hi).centroid_mm
        } else {
            let q = [
                uniform(&mut rng, [0.0, WIDTH as f64]),
                uniform(&mut rng, [0.0, HEIGHT as f64]),
            ];
            pl.to_mm(q)
        };
        let part = Part {
            kind,
            size_mm,
            centroid_mm,
            phi_deg,
            top_gl: 0.0,
        };
        if !in_view(&part, 3.0 + 3.0 * scale) || !clear_of_leds(&part) {
            continue;
        }
        let o = outline_mm(&part);
        if outlines.iter().any(|q| gap_mm(&o, q) < look.gap_mm) {
            continue;
        }
        outlines.push(o);
        parts.push(part);
    }
    // A part cut by the border: its centroid near an edge, partly outside.
    let mut cut: Vec<Part> = Vec::new();
    if rng.random::<f64>() < look.cut_part_chance {
        for _ in 0..200 {
            let kind = kinds[rng.random_range(0..3usize)];
            let size_mm = uniform(&mut rng, [18.0, 32.0]);
            let side = rng.random_range(0..4u32);
            let t = rng.random::<f64>();
            let inset = uniform(&mut rng, [-0.3, 0.3]) * size_mm * scale;
            let q = match side {
                0 => [inset, t * HEIGHT as f64],
                1 => [WIDTH as f64 - inset, t * HEIGHT as f64],
                2 => [t * WIDTH as f64, HEIGHT as f64 - inset],
                _ => [t * WIDTH as f64, inset + 0.0],
            };
            let part = Part {
                kind,
                size_mm,
                centroid_mm: pl.to_mm(q),
                phi_deg: uniform(&mut rng, [0.0, 360.0]),
                top_gl: 0.0,
            };
            if !clear_of_leds(&part) || side == 3 {
                continue;
            }
            let o = outline_mm(&part);
            if outlines.iter().any(|q| gap_mm(&o, q) < look.gap_mm) {
                continue;
            }
            outlines.push(o);
            cut.push(part);
            break;
        }
    }

    // Top levels: differing by up to part_ratio, and the least contrast over the belt
    // (both under the light where each part lies) set to `least_contrast`.
    let rel: Vec<f64> = parts
        .iter()
        .chain(&cut)
        .enumerate()
        .map(|(k, _)| {
            if k == 0 {
                1.0
            } else {
                uniform(&mut rng, [1.0 / part_ratio, 1.0])
            }
        })
        .collect();
    let rel: Vec<f64> = if rel.len() > 1 && part_ratio > 1.0 {
        // Make the spread real: the darkest part at exactly 1 / part_ratio.
        let mut r = rel.clone();
        let darkest = rng.random_range(1..r.len());
        r[darkest] = 1.0 / part_ratio;
        r
    } else {
        rel
    };
    let light_at = |p: &Part| {
        let q = pl.to_px(p.centroid_mm);
        light(q[0], q[1])
    };
    // Contrast of part k: (top_k - belt) * light_k, with top_k = belt + span * rel_k.
    let all: Vec<Part> = parts.iter().chain(&cut).copied().collect();
    // The part that looks dimmest gets exactly the least contrast, the others more.
    let mut span: f64 = 0.0;
    for (p, r) in all.iter().zip(&rel) {
        span = span.max(least_contrast / (r * light_at(p)));
    }
    if !span.is_finite() || span <= 0.0 {
        span = least_contrast;
    }
    let tops: Vec<f64> = rel
        .iter()
        .zip(&all)
        .map(|(r, p)| {
            // A top never saturates: the brightest stays below GL 235.
            let top = belt_gl + span * r;
            top.min(235.0 / light_at(p).max(1e-3) - 1.0)
        })
        .collect();
    let (mut parts, mut cut) = (parts, cut);
    for (k, t) in tops.iter().enumerate() {
        if k < parts.len() {
            parts[k].top_gl = *t;
        } else {
            cut[k - parts.len()].top_gl = *t;
        }
    }

    // Belt: texture, seams, dirt.
    let tex_coarse = Texture::new(&mut rng, 24.0);
    let tex_fine = Texture::new(&mut rng, 4.0);
    let tex_amp = [
        uniform(&mut rng, [0.02, 0.06]),
        uniform(&mut rng, [0.01, 0.04]),
    ];
    let n_seams = rng.random_range(look.seams[0]..=look.seams[1]);
    // A seam is a line across the belt: a dark joint 1-3 px wide, and beside it a strip
    // of belt up to 10% brighter.
    let seams: Vec<([f64; 2], f64, f64, f64, f64)> = (0..n_seams)
        .map(|_| {
            let p = [uniform(&mut rng, [0.0, WIDTH as f64]), cy];
            let ang = uniform(&mut rng, [75.0f64, 105.0]).to_radians();
            let width = uniform(&mut rng, [1.0, 3.0]);
            let depth = uniform(&mut rng, [0.2, 0.4]);
            let strip = uniform(&mut rng, [0.0, 0.1]);
            (p, ang, width, depth, strip)
        })
        .collect();
    let n_dirt = rng.random_range(look.dirt[0]..=look.dirt[1]);
    // Dirt: specks 0.3-3 mm across, darker or brighter than the belt (up to a part's
    // level: metal swarf), never big enough to be a part (< 10 mm²).
    // Specks lie on the free belt, at least 1 mm clear of every part: a speck touching a
    // part is part of its silhouette to any camera.
    let clear = |q: [f64; 2], r_px: f64| {
        let m = pl.to_mm(q);
        let r_mm = r_px / scale + 1.0;
        outlines.iter().all(|o| gap_mm(&[m], o) > r_mm)
            && parts
                .iter()
                .chain(&cut)
                .all(|p| (m[0] - p.centroid_mm[0]).hypot(m[1] - p.centroid_mm[1]) > p.size_mm / 2.0)
    };
    let dirt: Vec<([f64; 2], f64, f64)> = (0..n_dirt)
        .filter_map(|_| {
            let q = [
                uniform(&mut rng, [0.0, WIDTH as f64]),
                uniform(&mut rng, [0.0, HEIGHT as f64]),
            ];
            let r = uniform(&mut rng, [0.15, 1.5]) * scale;
            let f = if rng.random::<bool>() {
                uniform(&mut rng, [0.3, 0.8])
            } else {
                uniform(&mut rng, [1.2, 2.5])
            };
            clear(q, r).then_some((q, r, f))
        })
        .collect();

    // Shadows: every part's outline shifted away from the key light.
    let shadow_mm = {
        let d = uniform(&mut rng, [1.0, 2.5]);
        let a = uniform(&mut rng, [0.0, 2.0 * PI]);
        [d * a.cos(), d * a.sin()]
    };
    let shadow_keep = uniform(&mut rng, [0.4, 0.7]);
    let tops_cov: Vec<Cover> = all_parts(&parts, &cut)
        .map(|p| cover_part(&pl, p, [0.0, 0.0]))
        .collect();
    let shadow_cov: Vec<Cover> = all_parts(&parts, &cut)
        .map(|p| cover_part(&pl, p, shadow_mm))
        .collect();
    let tops_gl: Vec<f64> = all_parts(&parts, &cut).map(|p| p.top_gl).collect();
    let led_cov: Vec<Cover> = leds_px
        .iter()
        .map(|&c| {
            rasterise(c, led_r_px + 1.0, &[], move |x, y| {
                (x - c[0]).powi(2) + (y - c[1]).powi(2) < led_r_px * led_r_px
            })
        })
        .collect();
    let brush_dir = uniform(&mut rng, [0.0, PI]);
    let brush_amp = uniform(&mut rng, [0.0, 0.03]);

    let (w, h) = (WIDTH as usize, HEIGHT as usize);
    let mut radiance = vec![0.0f64; w * h];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            let mut belt = belt_gl
                * (1.0 + tex_amp[0] * tex_coarse.at(fx, fy) + tex_amp[1] * tex_fine.at(fx, fy));
            for (p, ang, width, depth, strip) in &seams {
                // Distance across the seam line.
                let d = (fx - p[0]) * ang.sin() - (fy - p[1]) * ang.cos();
                let joint = (width / 2.0 + 0.5 - d.abs()).clamp(0.0, 1.0);
                belt *= 1.0 - depth * joint;
                if d > width / 2.0 && d < width / 2.0 + 4.0 * scale {
                    belt *= 1.0 + strip;
                }
            }
            for (q, r, f) in &dirt {
                let d = (fx - q[0]).hypot(fy - q[1]);
                let c = (r + 0.5 - d).clamp(0.0, 1.0);
                belt *= 1.0 + (f - 1.0) * c;
            }
            let (xi, yi) = (x as i64, y as i64);
            let mut shade = 1.0;
            for s in &shadow_cov {
                shade *= 1.0 - (1.0 - shadow_keep) * s.at(xi, yi) as f64;
            }
            let mut top_cov = 0.0;
            let mut top_sum = 0.0;
            for (c, t) in tops_cov.iter().zip(&tops_gl) {
                let k = c.at(xi, yi) as f64;
                top_cov += k;
                top_sum += k * t;
            }
            let grain = 1.0
                + brush_amp
                    * tex_fine.at(
                        fx * brush_dir.cos() * 0.2 + fy,
                        fx + fy * brush_dir.sin() * 0.2,
                    );
            let l = light(fx, fy);
            // Bright swarf stays below a part's brightest (no dirt passes for an LED).
            let belt = belt.min(230.0 / l);
            let lit = belt * shade * (1.0 - top_cov.min(1.0)) + top_sum * grain;
            radiance[y * w + x] = lit * l;
        }
    }
    // LED emission: the blurred disc's rim (the share `reach` of the emission that the
    // optics leave there) plus the halo plus the surround lands at GL 245 + delta.
    let halo_gl = uniform(&mut rng, look.halo_gl);
    let halo_px = uniform(&mut rng, look.halo_px);
    let blur_px = uniform(&mut rng, look.blur_px);
    let motion_px = uniform(&mut rng, look.motion_px);
    let mut halos = [0.0; 2];
    // The LEDs' coverage through the same optics, to find what share of the emission
    // reaches the rim (under half: blur rounds a small disc off).
    let mut led_layer = vec![0.0f64; w * h];
    for c in &led_cov {
        for j in 0..c.h {
            for i in 0..c.w {
                led_layer[((c.y0 + j) * w as i64 + c.x0 + i) as usize] +=
                    c.v[(j * c.w + i) as usize] as f64;
            }
        }
    }
    gaussian_blur(&mut led_layer, blur_px);
    motion_blur(&mut led_layer, motion_px);
    let bilinear = |img: &[f64], x: f64, y: f64| {
        let (u, v) = (x - 0.5, y - 0.5);
        let (i, j) = (u.floor() as usize, v.floor() as usize);
        let (fu, fv) = (u - u.floor(), v - v.floor());
        let p = |a: usize, b: usize| img[b.min(h - 1) * w + a.min(w - 1)];
        (p(i, j) * (1.0 - fu) + p(i + 1, j) * fu) * (1.0 - fv)
            + (p(i, j + 1) * (1.0 - fu) + p(i + 1, j + 1) * fu) * fv
    };
    gaussian_blur(&mut radiance, blur_px);
    motion_blur(&mut radiance, motion_px);
    for (k, c) in leds_px.iter().enumerate() {
        let rim = |img: &[f64]| {
            (0..32)
                .map(|m| {
                    let a = m as f64 * PI / 16.0;
                    bilinear(img, c[0] + led_r_px * a.cos(), c[1] + led_r_px * a.sin())
                })
                .sum::<f64>()
                / 32.0
        };
        let surround = rim(&radiance);
        let reach = rim(&led_layer);
        let delta = uniform(&mut rng, [-6.0, 6.0]);
        // The halo is kept low enough that the emission stays >= 160 GL: a well
        // saturated core, as a real LED gives.
        let halo = halo_gl.min(245.0 - surround - 80.0).max(0.0);
        halos[k] = halo;
        let emission = (245.0 + delta - halo - surround) / reach.max(0.05);
        let r = (led_r_px + 4.0 * blur_px + motion_px + 2.0) as i64;
        for y in (c[1] as i64 - r).max(0)..(c[1] as i64 + r).min(h as i64) {
            for x in (c[0] as i64 - r).max(0)..(c[0] as i64 + r).min(w as i64) {
                let i = y as usize * w + x as usize;
                // Only this LED's share of the blurred layer (the LEDs are far apart).
                radiance[i] += emission * led_layer[i];
            }
        }
    }
    // Bloom: the halo around each LED, after the optics.
    for (c, &halo) in leds_px.iter().zip(&halos) {
        let reach = (led_r_px + 8.0 * halo_px) as i64;
        let (cxp, cyp) = (c[0] as i64, c[1] as i64);
        for y in (cyp - reach).max(0)..(cyp + reach).min(h as i64) {
            for x in (cxp - reach).max(0)..(cxp + reach).min(w as i64) {
                let d = (x as f64 + 0.5 - c[0]).hypot(y as f64 + 0.5 - c[1]);
                let v = halo * (-(d - led_r_px).max(0.0) / halo_px).exp();
                radiance[y as usize * w + x as usize] += v;
            }
        }
    }

    // Sensor.
    let saturation = uniform(&mut rng, [250.0, 256.0]).floor().min(255.0);
    let read = uniform(&mut rng, look.read_noise_gl);
    let shot_k = uniform(&mut rng, [0.01, 0.06]);
    let column_sigma = uniform(&mut rng, [0.0, 1.5]);
    let row_sigma = uniform(&mut rng, [0.0, 1.0]);
    let columns: Vec<f64> = (0..w).map(|_| column_sigma * normal(&mut rng)).collect();
    let rows: Vec<f64> = (0..h).map(|_| row_sigma * normal(&mut rng)).collect();
    let impulse = uniform(&mut rng, look.impulse);
    let mut img = GrayImage::new(WIDTH, HEIGHT);
    for y in 0..h {
        for x in 0..w {
            let s = radiance[y * w + x];
            let noise = (read * read + shot_k * s.max(0.0)).sqrt() * normal(&mut rng);
            let mut v = (s + noise + columns[x] + rows[y])
                .clamp(0.0, saturation)
                .round();
            if impulse > 0.0 && rng.random::<f64>() < impulse {
                v = if rng.random::<bool>() {
                    saturation
                } else {
                    0.0
                };
            }
            img.put_pixel(x as u32, y as u32, image::Luma([v as u8]));
        }
    }

    let truth_of = |p: &Part| {
        let q = pl.to_px(p.centroid_mm);
        let class = p.kind.class();
        TruthPart {
            class,
            size_mm: p.size_mm,
            centroid_mm: p.centroid_mm,
            centroid_px: q,
            orientation_deg: class.reduce_orientation_deg(p.phi_deg),
            contrast_gl: (p.top_gl - belt_gl) * light(q[0], q[1]),
        }
    };
    let truth = Truth {
        placement: pl,
        leds_px,
        parts: parts.iter().map(truth_of).collect(),
        cut: cut.iter().map(truth_of).collect(),
        conditions: Conditions {
            gradient_ratio,
            vignetting,
            part_ratio,
            blur_px,
            motion_px,
            halo_gl: halos[0].max(halos[1]),
            read_noise_gl: read,
            impulse,
            saturation_gl: saturation,
            least_contrast_gl: least_contrast,
        },
    };
    (img, truth)
}

fn all_parts<'a>(parts: &'a [Part], cut: &'a [Part]) -> impl Iterator<Item = &'a Part> {
    parts.iter().chain(cut)
}

#[test]
fn rasterised_coverage_has_the_derived_area_and_centroid() {
    let pl = Placement::new([40.0, 30.0], 17.0, 3.3);
    for kind in [Kind::Disc, Kind::Square, Kind::Radiused] {
        let part = Part {
            kind,
            size_mm: 27.0,
            centroid_mm: [60.0, 45.0],
            phi_deg: 123.0,
            top_gl: 1.0,
        };
        let c = cover_part(&pl, &part, [0.0, 0.0]);
        let (mut a, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for j in 0..c.h {
            for i in 0..c.w {
                let v = c.v[(j * c.w + i) as usize] as f64;
                a += v;
                sx += v * ((c.x0 + i) as f64 + 0.5);
                sy += v * ((c.y0 + j) as f64 + 0.5);
            }
        }
        let h = part.size_mm / 2.0;
        let area_mm2 = match kind {
            Kind::Disc => PI * h * h,
            Kind::Square => 4.0 * h * h,
            Kind::Radiused => 3.0 * h * h + PI * h * h / 4.0,
        };
        let want = pl.to_px(part.centroid_mm);
        assert!(
            (a / (pl.scale * pl.scale) / area_mm2 - 1.0).abs() < 1e-3,
            "{kind:?}: area {a}"
        );
        let e = (sx / a - want[0]).hypot(sy / a - want[1]);
        assert!(e < 0.01, "{kind:?}: centroid off by {e} px");
    }
}
