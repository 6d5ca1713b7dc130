//! Step 7.1, first form: classification behind one trait, so that any classifier of
//! CFD&POSE vectors slots in. The built-in one is a nearest-prototype classifier against
//! the canonical shapes of the Primitive Knowledge Base (6.2), whose prototype BOFs come
//! from the shapes' exact geometry.

use super::bof::{BOF_LEN, normalise};
use super::descriptor::CfdPose;
use crate::shape::{Class, Shape};
use std::sync::LazyLock;

/// The class chosen for a descriptor and how sure the classifier is of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classification {
    /// The chosen class.
    pub class: Class,
    /// Confidence in [0, 1]; what it means is the classifier's (documented on each).
    pub confidence: f64,
}

/// Anything that names the class of a CFD&POSE vector.
pub trait Classifier: Sync {
    /// Classifies one descriptor (its ID is 0 and its phi the class-free orientation).
    fn classify(&self, descriptor: &CfdPose) -> Classification;
}

/// The nearest-prototype classifier of the Primitive Knowledge Base: the class whose
/// canonical BOF is nearest in largest absolute difference. That metric, not the mean,
/// because a square and a radiused square differ only near the rounded corner: there by
/// 0.2 or more, while poses of one shape stay within about 0.04 everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct PrototypeClassifier {
    prototypes: Vec<(Class, [f64; BOF_LEN])>,
}

static SHARED: LazyLock<PrototypeClassifier> = LazyLock::new(PrototypeClassifier::new);

impl Default for PrototypeClassifier {
    fn default() -> Self {
        Self::new()
    }
}

impl PrototypeClassifier {
    /// The classifier with one prototype per class, computed from the shapes.
    pub fn new() -> Self {
        PrototypeClassifier {
            prototypes: Class::ALL.iter().map(|&c| (c, prototype_bof(c))).collect(),
        }
    }

    /// One process-wide instance (the prototypes are computed once).
    pub fn shared() -> &'static Self {
        &SHARED
    }

    /// The distance of a descriptor's BOF to each class's prototype, in class order.
    pub fn distances(&self, descriptor: &CfdPose) -> Vec<(Class, f64)> {
        self.prototypes
            .iter()
            .map(|(c, p)| (*c, bof_max_difference(&descriptor.bof, p)))
            .collect()
    }
}

impl Classifier for PrototypeClassifier {
    /// Confidence is 1 - d1 / d2, d1 and d2 the distances to the nearest and the second
    /// nearest prototype: 0 when the two are equally near, 1 on an exact match.
    fn classify(&self, descriptor: &CfdPose) -> Classification {
        let mut d = self.distances(descriptor);
        d.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (class, d1) = d[0];
        let d2 = d.get(1).map_or(f64::INFINITY, |x| x.1);
        let confidence = if d2 > 0.0 && d2.is_finite() {
            1.0 - d1 / d2
        } else {
            1.0
        };
        Classification { class, confidence }
    }
}

/// The canonical BOF of a class: its exact centroid-to-outline distance, sampled every
/// 2 degrees from the canonical corner, divided by the maximum.
pub fn prototype_bof(class: Class) -> [f64; BOF_LEN] {
    let shape = Shape::new(class, 25.0);
    let start = shape.canonical_start_rad();
    let step = std::f64::consts::TAU / BOF_LEN as f64;
    let r: Vec<f64> = (0..BOF_LEN)
        .map(|m| shape.radius_at_mm(start + m as f64 * step))
        .collect();
    normalise(&r)
}

/// Mean absolute difference between two BOFs.
pub fn bof_distance(a: &[f64; BOF_LEN], b: &[f64; BOF_LEN]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / BOF_LEN as f64
}

/// Largest absolute difference between two BOFs.
pub fn bof_max_difference(a: &[f64; BOF_LEN], b: &[f64; BOF_LEN]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
