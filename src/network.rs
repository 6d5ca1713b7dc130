//! The Fuzzy ARTMAP network as the vision stage's classifier: how a CFD&POSE vector
//! becomes a network input, and the network behind the [`Classifier`] trait.
//!
//! The network takes values in [0, 1], so the descriptor is normalised (7.1):
//! - D1..D180: the BOF, already divided by its maximum;
//! - Xc, Yc: divided by the zone's extent (default 200 x 150 mm, the camera's view at
//!   3.2 px/mm) and clamped; 0.5 when there is no zone frame;
//! - phi: the class-free orientation divided by 360;
//! - Z: divided by the largest part height (default 100 mm) and clamped;
//! - ID: left out by default, since it encodes the answer the network is to give
//!   (a network trained with it would learn to read the prototype classifier's output).
//!
//! This sits downstream of both `vision` and `artmap`, which know nothing of each other.

use crate::artmap::{Dataset, FuzzyArtmap};
use crate::shape::Class;
use crate::vision::{CfdPose, Classification, Classifier};

/// How the pose terms of a descriptor are scaled into [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureScale {
    /// Zone extent along X and Y, mm: Xc and Yc are divided by it.
    pub zone_extent_mm: [f64; 2],
    /// The largest part height, mm: Z is divided by it.
    pub max_height_mm: f64,
    /// Whether the ID goes into the input (divided by 3).
    pub include_id: bool,
}

impl Default for FeatureScale {
    fn default() -> Self {
        FeatureScale {
            zone_extent_mm: [200.0, 150.0],
            max_height_mm: 100.0,
            include_id: false,
        }
    }
}

impl FeatureScale {
    /// The network input's column names: `d1`..`d180`, `xc`, `yc`, `phi`, `z` (and `id`).
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = (1..=crate::vision::bof::BOF_LEN)
            .map(|i| format!("d{i}"))
            .collect();
        c.extend(["xc", "yc", "phi", "z"].map(String::from));
        if self.include_id {
            c.push("id".into());
        }
        c
    }

    /// The network input of a descriptor, every value in [0, 1].
    pub fn features(&self, d: &CfdPose) -> Vec<f32> {
        let unit = |v: f64| v.clamp(0.0, 1.0) as f32;
        let mut f: Vec<f32> = d.bof.iter().map(|&v| unit(v)).collect();
        f.push(d.xc_mm.map_or(0.5, |x| unit(x / self.zone_extent_mm[0])));
        f.push(d.yc_mm.map_or(0.5, |y| unit(y / self.zone_extent_mm[1])));
        f.push(unit(d.phi_deg.rem_euclid(360.0) / 360.0));
        f.push(unit(d.z_mm / self.max_height_mm));
        if self.include_id {
            f.push(unit(d.id as f64 / 3.0));
        }
        f
    }

    /// The labelled network inputs of descriptors and their classes.
    pub fn dataset<'a>(
        &self,
        labelled: impl IntoIterator<Item = (&'a CfdPose, Class)>,
    ) -> Result<Dataset, NetworkError> {
        let mut data = Dataset::with_columns(self.columns())?;
        for (descriptor, class) in labelled {
            data.push(&self.features(descriptor), class.name())?;
        }
        Ok(data)
    }
}

/// Why a network cannot serve as the recognizer's classifier.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    /// The network's input size is not that of the descriptor features.
    #[error("the model takes {model} inputs but CFD&POSE features have {features}")]
    Dimension {
        /// The network's dimension.
        model: usize,
        /// The features' dimension.
        features: usize,
    },
    /// The network knows a label that is not a part class.
    #[error(
        "the model's class `{0}` is not a part class the recognizer reports \
         (circle, square, radiused_square)"
    )]
    Label(String),
    /// The network has learnt nothing.
    #[error("the model has no categories")]
    Empty,
    /// The feature columns do not make a dataset.
    #[error(transparent)]
    Data(#[from] crate::artmap::DataError),
    /// The model text is not a model.
    #[error(transparent)]
    Model(#[from] crate::artmap::ModelError),
    /// A feature vector is not a valid network input.
    #[error(transparent)]
    Input(#[from] crate::artmap::PatternError),
}

/// A trained Fuzzy ARTMAP network classifying descriptors.
#[derive(Clone, Debug)]
pub struct ArtmapClassifier {
    network: FuzzyArtmap,
    scale: FeatureScale,
    classes: Vec<Class>,
}

impl ArtmapClassifier {
    /// Wraps a network trained on features of `scale`; its labels must be part classes.
    pub fn new(network: FuzzyArtmap, scale: FeatureScale) -> Result<Self, NetworkError> {
        let features = scale.columns().len();
        if network.dimension() != features {
            return Err(NetworkError::Dimension {
                model: network.dimension(),
                features,
            });
        }
        if network.categories() == 0 {
            return Err(NetworkError::Empty);
        }
        let classes = network
            .labels()
            .iter()
            .map(|l| {
                l.parse::<Class>()
                    .map_err(|_| NetworkError::Label(l.clone()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ArtmapClassifier {
            network,
            scale,
            classes,
        })
    }

    /// The wrapped network.
    pub fn network(&self) -> &FuzzyArtmap {
        &self.network
    }
}

impl Classifier for ArtmapClassifier {
    /// Confidence is the winning category's match |I ^ w_J| / |I|: 1 when the input lies
    /// inside the category's box.
    fn classify(&self, descriptor: &CfdPose) -> Classification {
        let input = self.scale.features(descriptor);
        match self.network.predict(&input) {
            Some(p) => Classification {
                class: self.classes[p.label],
                confidence: p.match_ratio as f64,
            },
            // Unreachable for a non-empty network on valid features; report no trust.
            None => Classification {
                class: Class::Circle,
                confidence: 0.0,
            },
        }
    }
}

/// The Fuzzy ARTMAP model the cell's vision system uses unless told otherwise, as made by
/// `make model` (2808 CFD&POSE patterns of rendered frames of the cell, seed 1,
/// vigilance 0; see the README): the network names the pegs of `twin run`, so NC is its answer.
pub const CELL_MODEL_JSON: &str = include_str!("../models/cell-artmap.json");

/// The cell's built-in network ([`CELL_MODEL_JSON`]) as the recognizer's classifier.
pub fn cell_classifier() -> Result<ArtmapClassifier, NetworkError> {
    ArtmapClassifier::new(
        FuzzyArtmap::from_json_str(CELL_MODEL_JSON)?,
        FeatureScale::default(),
    )
}
