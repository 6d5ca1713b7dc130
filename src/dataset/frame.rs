//! One frame of a set: made (rendered or drawn), recognised by the vision pipeline, and
//! each recognised piece labelled from the frame's ground truth.

use super::drawn::drawn;
use super::objects::{TrueObject, rendered_objects};
use super::place::place_bodies;
use super::{DatasetError, DatasetSpec, Source, distance};
use crate::frame_json::FrameReport;
use crate::render::truth::ground_truth;
use crate::render::{Lighting, Renderer};
use crate::scene::Scene;
use crate::shape::{Class, Shape};
use crate::vision::{Calibration, CfdPose, recognize};
use image::GrayImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One labelled pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The descriptor the pipeline computed, as a classifier sees it (no ID, class-free
    /// orientation: see [`crate::vision::Piece::classifier_input`]).
    pub descriptor: CfdPose,
    /// The class of the part that was drawn.
    pub class: Class,
}

impl Sample {
    /// The labelled network inputs of `samples`, scaled by `scale`.
    pub fn artmap_dataset(
        samples: &[Sample],
        scale: &crate::network::FeatureScale,
    ) -> Result<crate::artmap::Dataset, crate::network::NetworkError> {
        scale.dataset(samples.iter().map(|s| (&s.descriptor, s.class)))
    }
}

/// One frame of a set, made and recognised.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Index of the frame in the set.
    pub index: usize,
    /// The frame's own seed.
    pub seed: u64,
    /// The light level it was made under.
    pub light_gain: f64,
    /// The image.
    pub image: GrayImage,
    /// Its ground truth in the schema of `twin recognize --json`.
    pub truth: FrameReport,
    /// The parts in view, for the COCO annotations.
    pub objects: Vec<TrueObject>,
    /// The recognised pieces, labelled from ground truth, in scan order.
    pub samples: Vec<Sample>,
    /// Pieces the pipeline found that match no part (left out of the samples).
    pub unmatched_pieces: usize,
    /// Parts fully in view that no piece matched.
    pub missed_parts: usize,
}

/// Makes the frames of one set; one per thread (it holds that thread's renderer).
pub struct FrameMaker<'a> {
    spec: &'a DatasetSpec,
    scene: &'a Scene,
    calibration: Calibration,
    renderer: Option<Renderer>,
}

impl<'a> FrameMaker<'a> {
    /// A maker for `spec` over `scene` (whose zone `spec.zone` must exist); the renderer
    /// is created on the first rendered frame.
    pub fn new(spec: &'a DatasetSpec, scene: &'a Scene) -> Result<Self, DatasetError> {
        spec.validate()?;
        let calibration = match spec.source {
            Source::Render => crate::cell::calibration::zone_calibration(scene, spec.zone)?,
            // Drawn frames are orthographic views of the LED plane.
            Source::Drawn => crate::cell::calibration::unknown_cell_calibration(spec.zone as u8),
        };
        Ok(FrameMaker {
            spec,
            scene,
            calibration,
            renderer: None,
        })
    }

    /// Makes, recognises and labels frame `index`.
    pub fn make(&mut self, index: usize) -> Result<Frame, DatasetError> {
        let seed = self.spec.frame_seed(index);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (image, truth, objects, light_gain) = match self.spec.source {
            Source::Render => {
                let (parts, light_gain) = self.spec.draw_parts(index, &mut rng);
                let (image, truth, objects) =
                    self.rendered(index, seed, &parts, light_gain, &mut rng)?;
                (image, truth, objects, light_gain)
            }
            Source::Drawn => drawn(self.spec, self.scene, index, seed, &mut rng),
        };
        let rec = recognize(&image, &self.calibration);
        // Label each piece with the part nearest its centroid (within 5 px, each part
        // once): scan order alone can swap two parts whose top rows are a pixel apart.
        let in_view: Vec<&crate::frame_json::PieceReport> = truth.pieces.iter().collect();
        let mut taken = vec![false; in_view.len()];
        let mut samples = Vec::new();
        let mut unmatched_pieces = 0;
        for p in &rec.pieces {
            let nearest = in_view
                .iter()
                .enumerate()
                .filter(|(k, _)| !taken[*k])
                .map(|(k, t)| (k, distance(t.centroid_px, p.centroid_px)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|(_, d)| *d < 5.0);
            match nearest {
                Some((k, _)) => {
                    taken[k] = true;
                    let class = in_view[k]
                        .class
                        .parse::<Class>()
                        .unwrap_or_else(|_| unreachable!("truth classes are part classes"));
                    samples.push(Sample {
                        descriptor: p.classifier_input(),
                        class,
                    });
                }
                None => unmatched_pieces += 1,
            }
        }
        Ok(Frame {
            index,
            seed,
            light_gain,
            image,
            truth,
            objects,
            samples,
            unmatched_pieces,
            missed_parts: taken.iter().filter(|t| !**t).count(),
        })
    }

    fn rendered(
        &mut self,
        index: usize,
        seed: u64,
        parts: &[(Shape, f64)],
        light_gain: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<(GrayImage, FrameReport, Vec<TrueObject>), DatasetError> {
        let scene = self.scene;
        let zone = self.spec.zone;
        let z = scene.zone(zone)?;
        let snapshot =
            place_bodies(scene, zone, parts, rng).map_err(|message| DatasetError::Placement {
                frame: index,
                message,
            })?;
        let lighting = Lighting::draw(scene, seed, light_gain);
        if self.renderer.is_none() {
            self.renderer = Some(Renderer::new().map_err(DatasetError::Render)?);
        }
        let renderer = self
            .renderer
            .as_mut()
            .unwrap_or_else(|| unreachable!("created above"));
        let image = renderer
            .render(scene, zone, &snapshot, &lighting, seed)
            .map_err(DatasetError::Render)?;
        let truth = ground_truth(scene, zone, z, &snapshot);
        let objects = rendered_objects(scene, zone, &snapshot, &truth);
        Ok((image, FrameReport::of_render_truth(&truth), objects))
    }
}

#[cfg(test)]
mod tests {
    use super::super::objects::outline_centroid;
    use super::*;

    #[test]
    fn drawn_frames_label_every_part() {
        let spec = DatasetSpec {
            patterns: 9,
            seed: 4,
            ..DatasetSpec::new(Source::Drawn)
        };
        let scene = Scene::default();
        let mut maker = FrameMaker::new(&spec, &scene).unwrap();
        for i in 0..3 {
            let f = maker.make(i).unwrap();
            assert_eq!(f.samples.len(), 3, "frame {i}");
            assert_eq!((f.unmatched_pieces, f.missed_parts), (0, 0));
            assert_eq!(f.objects.len(), 3);
            let mut classes: Vec<Class> = f.samples.iter().map(|s| s.class).collect();
            classes.sort();
            assert_eq!(classes, Class::ALL);
        }
    }

    #[test]
    fn drawn_zone2_frames_label_every_hole() {
        let spec = DatasetSpec {
            patterns: 9,
            zone: 2,
            ..DatasetSpec::new(Source::Drawn)
        };
        let scene = Scene::default();
        let mut maker = FrameMaker::new(&spec, &scene).unwrap();
        for i in 0..4 {
            let f = maker.make(i).unwrap();
            assert_eq!(f.samples.len(), 3, "frame {i}: {:?}", f.truth.rejected);
            assert_eq!(f.objects.len(), 3);
        }
    }

    #[test]
    fn object_polygons_surround_the_true_centroid() {
        let spec = DatasetSpec::new(Source::Drawn);
        let scene = Scene::default();
        let f = FrameMaker::new(&spec, &scene).unwrap().make(0).unwrap();
        for o in &f.objects {
            // The arcs' chords move a radiused square's centroid by about 0.05 px.
            let c = outline_centroid(&o.polygon_px);
            assert!(
                distance(c, o.centroid_px) < 0.2,
                "{c:?} {:?}",
                o.centroid_px
            );
        }
    }
}
