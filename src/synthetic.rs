//! Analytic camera frames: the cell's parts, LEDs and shadows rasterised with sub-pixel
//! coverage, with exact ground truth.
//!
//! This is the renderer-free source of frames that the vision tests, the examples in
//! `assets/` and the training sets are drawn with. Geometry is exact (from [`crate::shape`]);
//! the light model is simple on purpose: a belt and aluminium tops lit by one gain with a
//! linear gradient, shadows that darken the belt, emissive LEDs that saturate, Gaussian
//! sensor noise and 8-bit quantisation. Every random term comes from [`FrameSpec::seed`].

use crate::shape::{Class, Shape};
use image::GrayImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// One part to draw: a shape at a pose in the zone frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartSpec {
    /// The part's cross-section.
    pub shape: Shape,
    /// The area centroid in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// The rotation of the shape frame in the zone frame, degrees from +X towards +Y.
    pub orientation_deg: f64,
}

/// A female block seen from above (zone 2): a bright square top with the hole of one
/// shape through it, dark inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockSpec {
    /// The hole: its shape, and its pose (area centroid, orientation) in the zone frame.
    pub hole: PartSpec,
    /// The side of the block's square top, mm; the block shares the hole's orientation
    /// and is centred on the hole's bounding square.
    pub side_mm: f64,
}

/// A bright disc that is not an LED (a specular highlight, a stray reflection), or an extra
/// LED, in zone millimetres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// Centre in the zone frame, mm.
    pub centre_mm: [f64; 2],
    /// Diameter, mm.
    pub diameter_mm: f64,
}

/// Everything that decides one drawn frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSpec {
    /// Frame width in pixels.
    pub width_px: u32,
    /// Frame height in pixels.
    pub height_px: u32,
    /// Image scale on the surface plane, px/mm.
    pub scale_px_per_mm: f64,
    /// Image position of LED A's centre (the zone origin), px.
    pub led_a_px: [f64; 2],
    /// Direction of the zone's +X axis (LED A to LED B) in the image, degrees.
    pub led_line_deg: f64,
    /// LED centre spacing, mm (the cell's LEDs are 50 mm apart).
    pub led_spacing_mm: f64,
    /// LED diameter, mm.
    pub led_diameter_mm: f64,
    /// Grey level of the free belt at gain 1.
    pub belt_grey: f64,
    /// Grey level of an aluminium top at gain 1.
    pub part_grey: f64,
    /// Fraction of the belt's brightness left inside a shadow.
    pub shadow_factor: f64,
    /// Offset of each part's shadow from the part, zone mm.
    pub shadow_offset_mm: [f64; 2],
    /// Overall light gain (the chapter's variable illumination).
    pub light_gain: f64,
    /// Relative gain change across the frame: gain * (1 + gx (x/W - 1/2) + gy (y/H - 1/2)).
    pub gradient: [f64; 2],
    /// Standard deviation of the Gaussian sensor noise, grey levels.
    pub noise_sigma: f64,
    /// The parts (pegs, bright tops).
    pub parts: Vec<PartSpec>,
    /// The female blocks (bright tops with dark holes).
    pub blocks: Vec<BlockSpec>,
    /// Grey level of a block's top at gain 1.
    pub block_grey: f64,
    /// Grey level inside a hole at gain 1.
    pub hole_grey: f64,
    /// Bright spots that are drawn like LEDs but are not the zone's two LEDs.
    pub spots: Vec<Spot>,
    /// Whether to draw the zone's two LEDs.
    pub draw_leds: bool,
    /// Seed of every random term of the frame.
    pub seed: u64,
}

impl Default for FrameSpec {
    /// The nominal cell: 640x480 at 3.2 px/mm, LEDs along image-right near the top-left.
    fn default() -> Self {
        FrameSpec {
            width_px: 640,
            height_px: 480,
            scale_px_per_mm: 3.2,
            led_a_px: [60.0, 40.0],
            led_line_deg: 0.0,
            led_spacing_mm: 50.0,
            led_diameter_mm: 3.0,
            belt_grey: 60.0,
            part_grey: 165.0,
            shadow_factor: 0.45,
            shadow_offset_mm: [2.0, 1.5],
            light_gain: 1.0,
            gradient: [0.0, 0.0],
            noise_sigma: 0.0,
            parts: Vec::new(),
            blocks: Vec::new(),
            block_grey: 170.0,
            hole_grey: 20.0,
            spots: Vec::new(),
            draw_leds: true,
            seed: 0,
        }
    }
}

/// The exact truth of one drawn part.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthPart {
    /// What the part is.
    pub class: Class,
    /// Its size (diameter or side), mm.
    pub size_mm: f64,
    /// The area centroid in the zone frame, mm.
    pub centroid_mm: [f64; 2],
    /// The area centroid in the image, px.
    pub centroid_px: [f64; 2],
    /// The orientation reduced on the class's symmetry (spec), degrees; `None` for circles.
    pub orientation_deg: Option<f64>,
    /// Bounding box of the pixels at least half covered, `[x0, y0, x1, y1)` in px.
    pub bbox_px: [u32; 4],
    /// The exact silhouette area in px².
    pub area_px: f64,
    /// Whether the silhouette touches the frame border (the recognizer leaves it out).
    pub touches_border: bool,
}

/// The exact truth of one drawn frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTruth {
    /// LED A and LED B centres, px (`None` when the LEDs were not drawn).
    pub leds_px: Option<[[f64; 2]; 2]>,
    /// The scale on the surface plane, px/mm.
    pub scale_px_per_mm: f64,
    /// The parts, in the recognizer's scan order (top to bottom, then left to right).
    pub parts: Vec<TruthPart>,
    /// The blocks' holes, in scan order, with the class of the hole's shape.
    pub holes: Vec<TruthPart>,
}

impl FrameSpec {
    fn axes(&self) -> ([f64; 2], [f64; 2]) {
        let a = self.led_line_deg.to_radians();
        let u = [a.cos(), a.sin()];
        ([u[0], u[1]], [-u[1], u[0]])
    }

    /// Maps a zone-frame point (mm) to the image (px).
    pub fn zone_to_px(&self, p_mm: [f64; 2]) -> [f64; 2] {
        let (u, v) = self.axes();
        let s = self.scale_px_per_mm;
        [
            self.led_a_px[0] + s * (p_mm[0] * u[0] + p_mm[1] * v[0]),
            self.led_a_px[1] + s * (p_mm[0] * u[1] + p_mm[1] * v[1]),
        ]
    }

    /// Maps an image point (px) to the zone frame (mm).
    pub fn px_to_zone(&self, p_px: [f64; 2]) -> [f64; 2] {
        let (u, v) = self.axes();
        let d = [
            (p_px[0] - self.led_a_px[0]) / self.scale_px_per_mm,
            (p_px[1] - self.led_a_px[1]) / self.scale_px_per_mm,
        ];
        [d[0] * u[0] + d[1] * u[1], d[0] * v[0] + d[1] * v[1]]
    }

    fn gain_at(&self, x: f64, y: f64) -> f64 {
        let w = self.width_px as f64;
        let h = self.height_px as f64;
        self.light_gain
            * (1.0 + self.gradient[0] * (x / w - 0.5) + self.gradient[1] * (y / h - 0.5))
    }
}

/// Per-pixel coverage of one region, over its pixel bounding box.
struct Coverage {
    x0: u32,
    y0: u32,
    width: u32,
    values: Vec<f32>,
}

impl Coverage {
    fn at(&self, x: u32, y: u32) -> f32 {
        if x < self.x0 || y < self.y0 || x >= self.x0 + self.width {
            return 0.0;
        }
        let i = ((y - self.y0) * self.width + (x - self.x0)) as usize;
        self.values.get(i).copied().unwrap_or(0.0)
    }
}

/// Rasterises a region given by a signed distance in zone mm (negative inside), centred
/// near `centre_px` within `radius_px`. Pixels near the outline are supersampled 8x8.
fn rasterise(
    spec: &FrameSpec,
    centre_px: [f64; 2],
    radius_px: f64,
    sdf_mm: impl Fn([f64; 2]) -> f64,
) -> Coverage {
    const SUB: usize = 8;
    let w = spec.width_px as i64;
    let h = spec.height_px as i64;
    let x0 = ((centre_px[0] - radius_px - 2.0).floor() as i64).clamp(0, w);
    let x1 = ((centre_px[0] + radius_px + 2.0).ceil() as i64).clamp(0, w);
    let y0 = ((centre_px[1] - radius_px - 2.0).floor() as i64).clamp(0, h);
    let y1 = ((centre_px[1] + radius_px + 2.0).ceil() as i64).clamp(0, h);
    let width = (x1 - x0).max(0) as u32;
    let height = (y1 - y0).max(0) as u32;
    let px_mm = 1.0 / spec.scale_px_per_mm;
    let mut values = vec![0f32; (width * height) as usize];
    for j in 0..height {
        for i in 0..width {
            let (px, py) = ((x0 + i as i64) as f64, (y0 + j as i64) as f64);
            let d = sdf_mm(spec.px_to_zone([px + 0.5, py + 0.5]));
            // A pixel's farthest point is 0.71 px from its centre.
            let c = if d < -0.75 * px_mm {
                1.0
            } else if d > 0.75 * px_mm {
                0.0
            } else {
                let mut inside = 0;
                for sj in 0..SUB {
                    for si in 0..SUB {
                        let q = [
                            px + (si as f64 + 0.5) / SUB as f64,
                            py + (sj as f64 + 0.5) / SUB as f64,
                        ];
                        if sdf_mm(spec.px_to_zone(q)) < 0.0 {
                            inside += 1;
                        }
                    }
                }
                inside as f32 / (SUB * SUB) as f32
            };
            values[(j * width + i) as usize] = c;
        }
    }
    Coverage {
        x0: x0 as u32,
        y0: y0 as u32,
        width,
        values,
    }
}

/// The signed distance (zone mm) of a part at its pose.
fn part_sdf(part: &PartSpec, offset_mm: [f64; 2]) -> impl Fn([f64; 2]) -> f64 + '_ {
    let (s, c) = part.orientation_deg.to_radians().sin_cos();
    let g = part.shape.centroid_mm();
    move |p: [f64; 2]| {
        let d = [
            p[0] - part.centroid_mm[0] - offset_mm[0],
            p[1] - part.centroid_mm[1] - offset_mm[1],
        ];
        // Into the shape frame: rotate by -phi, then from centroid to the frame origin.
        let q = [c * d[0] + s * d[1] + g[0], -s * d[0] + c * d[1] + g[1]];
        part.shape.signed_distance_mm(q)
    }
}

fn disc_sdf(centre_mm: [f64; 2], diameter_mm: f64) -> impl Fn([f64; 2]) -> f64 {
    move |p: [f64; 2]| {
        ((p[0] - centre_mm[0]).powi(2) + (p[1] - centre_mm[1]).powi(2)).sqrt() - diameter_mm / 2.0
    }
}

/// A standard normal deviate by the Box-Muller transform.
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    use rand::RngExt;
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// Draws the frame that `spec` describes and returns it with its exact truth.
pub fn draw(spec: &FrameSpec) -> (GrayImage, FrameTruth) {
    let s = spec.scale_px_per_mm;
    let parts: Vec<Coverage> = spec
        .parts
        .iter()
        .map(|p| {
            let r = p.shape.bounding_radius_mm() * s;
            rasterise(
                spec,
                spec.zone_to_px(p.centroid_mm),
                r,
                part_sdf(p, [0.0, 0.0]),
            )
        })
        .collect();
    let shadows: Vec<Coverage> = spec
        .parts
        .iter()
        .map(|p| {
            let r = p.shape.bounding_radius_mm() * s;
            let c = [
                p.centroid_mm[0] + spec.shadow_offset_mm[0],
                p.centroid_mm[1] + spec.shadow_offset_mm[1],
            ];
            rasterise(
                spec,
                spec.zone_to_px(c),
                r,
                part_sdf(p, spec.shadow_offset_mm),
            )
        })
        .collect();
    let block_of = |b: &BlockSpec| {
        // The block's square is centred on the hole's bounding square (the shape frame
        // origin), not on the hole's centroid.
        let g = b.hole.shape.centroid_mm();
        let (s, c) = b.hole.orientation_deg.to_radians().sin_cos();
        let origin = [
            b.hole.centroid_mm[0] - (c * g[0] - s * g[1]),
            b.hole.centroid_mm[1] - (s * g[0] + c * g[1]),
        ];
        PartSpec {
            shape: Shape::new(Class::Square, b.side_mm),
            centroid_mm: origin,
            orientation_deg: b.hole.orientation_deg,
        }
    };
    let blocks: Vec<PartSpec> = spec.blocks.iter().map(block_of).collect();
    let cover = |p: &PartSpec, offset: [f64; 2]| {
        let r = p.shape.bounding_radius_mm() * s;
        let c = [p.centroid_mm[0] + offset[0], p.centroid_mm[1] + offset[1]];
        rasterise(spec, spec.zone_to_px(c), r, part_sdf(p, offset))
    };
    let block_tops: Vec<Coverage> = blocks.iter().map(|b| cover(b, [0.0, 0.0])).collect();
    let block_shadows: Vec<Coverage> = blocks
        .iter()
        .map(|b| cover(b, spec.shadow_offset_mm))
        .collect();
    let holes: Vec<Coverage> = spec
        .blocks
        .iter()
        .map(|b| cover(&b.hole, [0.0, 0.0]))
        .collect();
    let led_centres_mm = [[0.0, 0.0], [spec.led_spacing_mm, 0.0]];
    let mut emitters: Vec<Spot> = Vec::new();
    if spec.draw_leds {
        emitters.extend(led_centres_mm.iter().map(|&c| Spot {
            centre_mm: c,
            diameter_mm: spec.led_diameter_mm,
        }));
    }
    emitters.extend(spec.spots.iter().copied());
    let lights: Vec<Coverage> = emitters
        .iter()
        .map(|e| {
            rasterise(
                spec,
                spec.zone_to_px(e.centre_mm),
                e.diameter_mm * s / 2.0,
                disc_sdf(e.centre_mm, e.diameter_mm),
            )
        })
        .collect();

    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut img = GrayImage::new(spec.width_px, spec.height_px);
    for y in 0..spec.height_px {
        for x in 0..spec.width_px {
            let gain = spec.gain_at(x as f64 + 0.5, y as f64 + 0.5);
            let part: f32 = parts.iter().map(|c| c.at(x, y)).sum::<f32>().min(1.0);
            let shadow: f32 = shadows
                .iter()
                .chain(&block_shadows)
                .map(|c| c.at(x, y))
                .sum::<f32>()
                .min(1.0);
            let light: f32 = lights.iter().map(|c| c.at(x, y)).sum::<f32>().min(1.0);
            let top: f32 = block_tops.iter().map(|c| c.at(x, y)).sum::<f32>().min(1.0);
            let hole: f32 = holes.iter().map(|c| c.at(x, y)).sum::<f32>().min(top);
            let belt = spec.belt_grey * gain * (1.0 - (1.0 - spec.shadow_factor) * shadow as f64);
            let block =
                spec.block_grey * gain * (1.0 - hole as f64) + spec.hole_grey * gain * hole as f64;
            let floor = belt * (1.0 - top as f64) + block * top as f64;
            let lit = floor * (1.0 - part as f64) + spec.part_grey * gain * part as f64;
            let mut v = lit * (1.0 - light as f64) + 255.0 * light as f64;
            if spec.noise_sigma > 0.0 {
                v += spec.noise_sigma * gaussian(&mut rng);
            }
            img.put_pixel(x, y, image::Luma([v.round().clamp(0.0, 255.0) as u8]));
        }
    }

    let mut truth_parts: Vec<(u32, u32, TruthPart)> = spec
        .parts
        .iter()
        .zip(&parts)
        .map(|(p, cov)| truth_of(spec, p, cov))
        .collect();
    truth_parts.sort_by_key(|(y, x, _)| (*y, *x));
    let mut truth_holes: Vec<(u32, u32, TruthPart)> = spec
        .blocks
        .iter()
        .zip(&holes)
        .map(|(b, cov)| truth_of(spec, &b.hole, cov))
        .collect();
    truth_holes.sort_by_key(|(y, x, _)| (*y, *x));
    let leds_px = spec.draw_leds.then(|| {
        let a = spec.zone_to_px(led_centres_mm[0]);
        let b = spec.zone_to_px(led_centres_mm[1]);
        if a[0] <= b[0] { [a, b] } else { [b, a] }
    });
    let truth = FrameTruth {
        leds_px,
        scale_px_per_mm: s,
        parts: truth_parts.into_iter().map(|(_, _, t)| t).collect(),
        holes: truth_holes.into_iter().map(|(_, _, t)| t).collect(),
    };
    (img, truth)
}

/// The truth of one part, with the raster position of its first pixel for scan order.
fn truth_of(spec: &FrameSpec, part: &PartSpec, cov: &Coverage) -> (u32, u32, TruthPart) {
    let height = cov.values.len() as u32 / cov.width.max(1);
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    let mut first = (u32::MAX, u32::MAX);
    let mut touches_border = false;
    for j in 0..height {
        for i in 0..cov.width {
            let c = cov.values[(j * cov.width + i) as usize];
            let (x, y) = (cov.x0 + i, cov.y0 + j);
            if c > 0.0 && (x == 0 || y == 0 || x + 1 == spec.width_px || y + 1 == spec.height_px) {
                touches_border = true;
            }
            if c >= 0.5 {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x + 1);
                y1 = y1.max(y + 1);
                if (y, x) < (first.1, first.0) {
                    first = (x, y);
                }
            }
        }
    }
    let class = part.shape.class;
    let truth = TruthPart {
        class,
        size_mm: part.shape.size_mm,
        centroid_mm: part.centroid_mm,
        centroid_px: spec.zone_to_px(part.centroid_mm),
        orientation_deg: class.reduce_orientation_deg(part.orientation_deg),
        bbox_px: [x0, y0, x1, y1],
        area_px: part.shape.area_mm2() * spec.scale_px_per_mm.powi(2),
        touches_border,
    };
    (first.1, first.0, truth)
}

/// One example frame of `assets/`.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    /// File name without extension.
    pub name: &'static str,
    /// The vision zone it shows: 1 (pegs on the conveyor) or 2 (female blocks).
    pub zone: u8,
    /// What to draw.
    pub spec: FrameSpec,
}

/// The example frames of `assets/`: the README's and `make run`'s frames, checked
/// against the committed files by the test suite.
pub fn examples() -> Vec<Example> {
    let part = |class, size_mm, centroid_mm, orientation_deg| PartSpec {
        shape: Shape::new(class, size_mm),
        centroid_mm,
        orientation_deg,
    };
    let zone1 = |name, spec| Example {
        name,
        zone: 1,
        spec,
    };
    let hole = |class, centroid_mm, orientation_deg| BlockSpec {
        hole: part(class, 25.1, centroid_mm, orientation_deg),
        side_mm: 40.0,
    };
    vec![
        zone1(
            "zone1_nominal",
            FrameSpec {
                gradient: [0.2, -0.1],
                noise_sigma: 4.0,
                parts: vec![
                    part(Class::Square, 25.0, [40.0, 45.0], 12.0),
                    part(Class::RadiusedSquare, 25.0, [100.0, 50.0], 215.0),
                    part(Class::Circle, 25.0, [70.0, 100.0], 0.0),
                ],
                seed: 1,
                ..FrameSpec::default()
            },
        ),
        zone1(
            "zone1_dim_turned",
            FrameSpec {
                scale_px_per_mm: 3.0,
                led_line_deg: 7.0,
                light_gain: 0.4,
                gradient: [0.3, 0.2],
                noise_sigma: 4.0,
                parts: vec![
                    part(Class::Circle, 20.0, [30.0, 40.0], 0.0),
                    part(Class::RadiusedSquare, 30.0, [95.0, 45.0], 301.0),
                    part(Class::Square, 20.0, [60.0, 95.0], 71.0),
                ],
                seed: 2,
                ..FrameSpec::default()
            },
        ),
        zone1(
            "zone1_bright_cut",
            FrameSpec {
                scale_px_per_mm: 3.4,
                led_line_deg: -4.0,
                light_gain: 1.4,
                gradient: [-0.2, 0.1],
                noise_sigma: 4.0,
                parts: vec![
                    part(Class::Square, 30.0, [45.0, 50.0], 33.0),
                    part(Class::RadiusedSquare, 20.0, [110.0, 45.0], 128.0),
                    // Cut by the right border: the recognizer leaves it out.
                    part(Class::Circle, 25.0, [170.0, 90.0], 0.0),
                ],
                // A specular highlight on the square, as bright as an LED.
                spots: vec![Spot {
                    centre_mm: [48.0, 47.0],
                    diameter_mm: 3.0,
                }],
                seed: 3,
                ..FrameSpec::default()
            },
        ),
        Example {
            name: "zone2_blocks",
            zone: 2,
            spec: FrameSpec {
                gradient: [0.1, 0.2],
                noise_sigma: 4.0,
                blocks: vec![
                    hole(Class::Circle, [40.0, 45.0], 0.0),
                    hole(Class::Square, [105.0, 45.0], 8.0),
                    hole(Class::RadiusedSquare, [70.0, 100.0], 96.0),
                ],
                seed: 4,
                ..FrameSpec::default()
            },
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zone_and_image_maps_are_inverse() {
        let spec = FrameSpec {
            led_line_deg: 7.0,
            scale_px_per_mm: 3.1,
            ..FrameSpec::default()
        };
        let p = [123.4, -56.7];
        let q = spec.px_to_zone(spec.zone_to_px(p));
        assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9);
    }

    #[test]
    fn drawn_coverage_sums_to_the_exact_area() {
        let spec = FrameSpec {
            parts: vec![PartSpec {
                shape: Shape::new(Class::RadiusedSquare, 25.0),
                centroid_mm: [80.0, 60.0],
                orientation_deg: 33.0,
            }],
            draw_leds: false,
            ..FrameSpec::default()
        };
        let (img, truth) = draw(&spec);
        // Undo the grey mixing: coverage = (v - belt) / (part - belt), ignoring the shadow.
        let sum: f64 = img
            .pixels()
            .map(|p| ((p.0[0] as f64 - 60.0) / 105.0).clamp(0.0, 1.0))
            .sum();
        let area = truth.parts[0].area_px;
        assert!((sum - area).abs() / area < 0.01, "{sum} vs {area}");
    }

    #[test]
    fn same_seed_same_frame() {
        let spec = FrameSpec {
            noise_sigma: 4.0,
            seed: 9,
            ..FrameSpec::default()
        };
        assert_eq!(draw(&spec).0, draw(&spec).0);
        let other = FrameSpec {
            seed: 10,
            ..spec.clone()
        };
        assert_ne!(draw(&spec).0, draw(&other).0);
    }
}
