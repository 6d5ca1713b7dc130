//! The figures of a set of frames from the independent camera generator ([`super::camera`]):
//! parts found, missed and spurious, classes, centroid and angle errors, cut parts
//! rejected. Shared by the bound tests (`vision::camera_frames`) and the tuning reports of
//! `examples/camera_frames.rs`.

use super::camera::{self, Look, Truth};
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

/// The mean of `v`, 0 when empty.
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The largest of `v`, 0 when empty.
pub fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

impl Figures {
    /// Adds one frame's recognition against its truth.
    pub fn add(&mut self, rec: &Recognition, truth: &Truth) {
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
