//! Recognition on frames the project did not draw: the independent camera-frame
//! generator of `util::camera` (its own geometry, rasteriser, optics and sensor), normal
//! and hard sets at fixed seeds, held to the bounds of the robust-recognition work. The seeds of the two
//! bound tests were never looked at while tuning the pipeline; tuning used the seeds of
//! [`tuning_report`] and the per-phenomenon sets of [`phenomena_report`] (both ignored by
//! default: `cargo test --test tests vision::camera_frames -- --ignored --nocapture`).

use crate::util::camera::{self, Look, Truth};
use twin::vision::{Calibration, Recognition, RejectReason, recognize};

/// What one set of frames gave.
#[derive(Clone, Debug, Default)]
pub struct Figures {
    pub frames: usize,
    pub with_leds: usize,
    pub parts: usize,
    pub missed: usize,
    pub spurious: usize,
    pub class_right: usize,
    pub centroid_mm: Vec<f64>,
    pub centroid_px: Vec<f64>,
    pub angle_deg: Vec<f64>,
    pub cut: usize,
    pub cut_rejected: usize,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

impl Figures {
    fn add(&mut self, rec: &Recognition, truth: &Truth) {
        self.frames += 1;
        self.with_leds += rec.zone.is_some() as usize;
        let mut used = vec![false; rec.pieces.len()];
        for t in &truth.parts {
            self.parts += 1;
            let size_px = t.size_mm * truth.placement.scale;
            let best = rec
                .pieces
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, p)| {
                    let d = (p.centroid_px[0] - t.centroid_px[0])
                        .hypot(p.centroid_px[1] - t.centroid_px[1]);
                    (k, p, d)
                })
                .filter(|(_, _, d)| *d < 0.25 * size_px)
                .min_by(|a, b| a.2.total_cmp(&b.2));
            let Some((k, p, d)) = best else {
                self.missed += 1;
                continue;
            };
            used[k] = true;
            self.centroid_px.push(d);
            if p.class == t.class {
                self.class_right += 1;
                if let (Some(a), Some(b)) = (p.orientation_deg, t.orientation_deg) {
                    self.angle_deg
                        .push(t.class.orientation_error_deg(a, b).unwrap().abs());
                }
            }
            if let Some(m) = p.centroid_mm {
                self.centroid_mm
                    .push((m[0] - t.centroid_mm[0]).hypot(m[1] - t.centroid_mm[1]));
            }
        }
        self.spurious += used.iter().filter(|u| !**u).count();
        for c in &truth.cut {
            self.cut += 1;
            let hit = rec.rejected.iter().any(|r| {
                let [x0, y0, x1, y1] = r.bbox_px;
                r.reason == RejectReason::TouchesBorder
                    && c.centroid_px[0] > x0 as f64 - 0.3 * c.size_mm * truth.placement.scale
                    && c.centroid_px[0] < x1 as f64 + 0.3 * c.size_mm * truth.placement.scale
                    && c.centroid_px[1] > y0 as f64 - 0.3 * c.size_mm * truth.placement.scale
                    && c.centroid_px[1] < y1 as f64 + 0.3 * c.size_mm * truth.placement.scale
            });
            self.cut_rejected += hit as usize;
        }
    }

    /// One line of figures.
    pub fn line(&self) -> String {
        format!(
            "{:4} frames: LED pair {:5.1}%  parts {:4}  missed {:3}  spurious {:3}  class {:.3}  \
             centroid mm mean {:.3} max {:.3}  px mean {:.3} max {:.3}  angle deg mean {:.3} max {:.3}  \
             cut {}/{} rejected",
            self.frames,
            100.0 * self.with_leds as f64 / self.frames.max(1) as f64,
            self.parts,
            self.missed,
            self.spurious,
            self.class_right as f64 / (self.parts - self.missed).max(1) as f64,
            mean(&self.centroid_mm),
            max(&self.centroid_mm),
            mean(&self.centroid_px),
            max(&self.centroid_px),
            mean(&self.angle_deg),
            max(&self.angle_deg),
            self.cut_rejected,
            self.cut,
        )
    }
}

/// Recognises the frames of `look` at `seeds` and gathers the figures.
pub fn measure(look: &Look, seeds: std::ops::Range<u64>) -> Figures {
    let cal = Calibration::default();
    let mut f = Figures::default();
    for seed in seeds {
        let (img, truth) = camera::frame(look, seed);
        let rec = recognize(&img, &cal);
        f.add(&rec, &truth);
    }
    f
}

/// The robust-recognition bounds for one set.
struct Bounds {
    class: f64,
    centroid_mean_mm: f64,
    centroid_max_mm: f64,
    angle_mean_deg: f64,
    angle_max_deg: f64,
}

fn check(name: &str, f: &Figures, b: &Bounds) {
    eprintln!("{name}: {}", f.line());
    let found = f.parts - f.missed;
    assert!(
        f.with_leds as f64 >= 0.99 * f.frames as f64,
        "{name}: LED pair in {} of {} frames",
        f.with_leds,
        f.frames
    );
    assert!(
        f.missed as f64 <= 0.01 * f.parts as f64,
        "{name}: {} of {} parts missed",
        f.missed,
        f.parts
    );
    assert_eq!(f.spurious, 0, "{name}: spurious pieces");
    assert!(
        f.class_right as f64 >= b.class * found as f64,
        "{name}: class accuracy {}",
        f.class_right as f64 / found as f64
    );
    assert!(
        mean(&f.centroid_mm) <= b.centroid_mean_mm,
        "{name}: centroid mean"
    );
    assert!(
        max(&f.centroid_mm) <= b.centroid_max_mm,
        "{name}: centroid max"
    );
    assert!(mean(&f.angle_deg) <= b.angle_mean_deg, "{name}: angle mean");
    assert!(max(&f.angle_deg) <= b.angle_max_deg, "{name}: angle max");
}

#[test]
fn normal_camera_frames_meet_the_bounds() {
    let f = measure(&Look::normal(), 1..121);
    check(
        "normal",
        &f,
        &Bounds {
            class: 1.0,
            centroid_mean_mm: 0.05,
            centroid_max_mm: 0.2,
            angle_mean_deg: 0.3,
            angle_max_deg: 1.5,
        },
    );
}

#[test]
fn hard_camera_frames_meet_the_bounds() {
    let f = measure(&Look::hard(), 1001..1121);
    check(
        "hard",
        &f,
        &Bounds {
            class: 0.99,
            centroid_mean_mm: 0.1,
            centroid_max_mm: 1.0,
            angle_mean_deg: 1.0,
            angle_max_deg: 5.0,
        },
    );
    assert_eq!(f.cut_rejected, f.cut, "every cut part is rejected");
}

/// The sets tuned on (seeds the bound tests do not use).
#[test]
#[ignore]
fn tuning_report() {
    eprintln!(
        "tune normal: {}",
        measure(&Look::normal(), 9000..9060).line()
    );
    eprintln!("tune hard:   {}", measure(&Look::hard(), 9500..9560).line());
}

/// Each phenomenon alone at its hard extreme, on normal frames otherwise.
#[test]
#[ignore]
fn phenomena_report() {
    let n = Look::normal();
    let h = Look::hard();
    let sets: Vec<(&str, Look)> = vec![
        (
            "LED line +-30 deg",
            Look {
                led_line_deg: [-30.0, 30.0],
                ..n
            },
        ),
        (
            "scale 2.6-2.8 px/mm",
            Look {
                scale: [2.6, 2.8],
                ..n
            },
        ),
        (
            "scale 3.6-3.8 px/mm",
            Look {
                scale: [3.6, 3.8],
                ..n
            },
        ),
        (
            "LED halo 120-160 GL",
            Look {
                halo_gl: [120.0, 160.0],
                halo_px: [2.5, 3.5],
                ..n
            },
        ),
        (
            "parts differ 2x",
            Look {
                part_ratio: [2.0, 2.0],
                ..n
            },
        ),
        (
            "gradient 3x",
            Look {
                gradient_ratio: [3.0, 3.0],
                ..n
            },
        ),
        (
            "vignetting 40%",
            Look {
                vignetting: [0.4, 0.4],
                ..n
            },
        ),
        (
            "contrast 25 GL",
            Look {
                contrast_gl: [25.0, 27.0],
                ..n
            },
        ),
        (
            "dirt and seams",
            Look {
                dirt: h.dirt,
                seams: h.seams,
                ..n
            },
        ),
        (
            "impulse noise",
            Look {
                impulse: h.impulse,
                ..n
            },
        ),
        (
            "blur 1.5 + motion 3",
            Look {
                blur_px: [1.5, 1.5],
                motion_px: [3.0, 3.0],
                ..n
            },
        ),
        (
            "4 mm apart",
            Look {
                gap_mm: 4.0,
                tight_pair: true,
                ..n
            },
        ),
        (
            "cut by the border",
            Look {
                cut_part_chance: 1.0,
                ..n
            },
        ),
    ];
    for (k, (name, look)) in sets.iter().enumerate() {
        let s = 7000 + 100 * k as u64;
        eprintln!("{name:22} {}", measure(look, s..s + 40).line());
    }
}

/// Writes a few frames of each set as PNG under the test's scratch directory, to look at.
#[test]
#[ignore]
fn dump_frames() {
    let dir = crate::util::scratch("camera_frames");
    for seed in 9000..9004 {
        for (name, look) in [("normal", Look::normal()), ("hard", Look::hard())] {
            let (img, truth) = camera::frame(&look, seed + if name == "hard" { 500 } else { 0 });
            img.save(dir.join(format!("{name}_{seed}.png"))).unwrap();
            eprintln!("{name} {seed}: {:?}", truth.conditions);
        }
    }
    eprintln!("{}", dir.display());
}
