//! The saved form of a trained network: a JSON document.
//!
//! Layout (version 1):
//!
//! ```json
//! {
//!   "format": "twin-fuzzy-artmap",
//!   "format_version": 1,
//!   "params": {"alpha": 0.001, "beta": 1.0, "rho_bar": 0.0, "epsilon": 0.001},
//!   "dimension": 185,
//!   "labels": ["circle", "square", "radiused_square"],
//!   "categories": [{"label": 0, "weights": [0.5, 0.5]}]
//! }
//! ```
//!
//! `weights` holds the 2M values of w_j = (u_j, v_j): the first M face the input a, the
//! last M face its complement 1 - a. serde_json prints each f32 in its shortest
//! round-trip form and (with its `float_roundtrip` feature) parses it back to the same
//! bits, so load -> save reproduces a model exactly.

use serde::{Deserialize, Serialize};

use super::error::{ArtmapError, ModelError};
use super::network::FuzzyArtmap;
use super::params::Params;

/// The `format` tag of every model file.
pub const FORMAT_TAG: &str = "twin-fuzzy-artmap";

/// The model layout version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// One category: the class it maps to and its weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CategoryRecord {
    /// Index into [`Model::labels`].
    pub label: usize,
    /// w_j = (u_j, v_j), 2 * dimension values in [0, 1].
    pub weights: Vec<f32>,
}

/// A trained network as plain data, ready for JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Always [`FORMAT_TAG`]; tells a model file from any other JSON.
    pub format: String,
    /// Always [`FORMAT_VERSION`] for models this build writes.
    pub format_version: u32,
    /// The learning parameters the network was trained with (and goes on with).
    pub params: Params,
    /// Input dimension M.
    pub dimension: usize,
    /// Class names, indexed by label index.
    pub labels: Vec<String>,
    /// The categories in their network order (which decides ties).
    pub categories: Vec<CategoryRecord>,
}

impl Model {
    /// The model as compact JSON text.
    pub fn to_json_string(&self) -> String {
        // Serialising plain structs of numbers and strings cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Parses and checks a model's JSON text.
    ///
    /// The tag and version are read first, so that a file of another kind or version is
    /// reported as such rather than as a missing field.
    pub fn from_json_str(text: &str) -> Result<Model, ModelError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ModelError::Json(e.to_string()))?;
        let field = |name: &str| {
            value
                .get(name)
                .map_or_else(|| "missing".to_owned(), |v| v.to_string())
        };
        if value.get("format").and_then(|v| v.as_str()) != Some(FORMAT_TAG) {
            return Err(ModelError::BadFormat {
                found: field("format"),
                expected: FORMAT_TAG,
            });
        }
        if value.get("format_version").and_then(|v| v.as_u64()) != Some(FORMAT_VERSION.into()) {
            return Err(ModelError::UnsupportedVersion {
                found: field("format_version"),
                supported: FORMAT_VERSION,
            });
        }
        // Deserialise from the text, not the Value: the Value has held floats as f64.
        let model: Model =
            serde_json::from_str(text).map_err(|e| ModelError::Json(e.to_string()))?;
        model.check()?;
        Ok(model)
    }

    /// Checks that sizes and values agree with each other.
    pub fn check(&self) -> Result<(), ModelError> {
        if self.format != FORMAT_TAG {
            return Err(ModelError::BadFormat {
                found: format!("{:?}", self.format),
                expected: FORMAT_TAG,
            });
        }
        if self.format_version != FORMAT_VERSION {
            return Err(ModelError::UnsupportedVersion {
                found: self.format_version.to_string(),
                supported: FORMAT_VERSION,
            });
        }
        self.params.validate()?;
        let bad = |msg: String| Err(ModelError::Inconsistent(msg));
        if self.dimension == 0 {
            return bad("dimension is 0".into());
        }
        for (i, name) in self.labels.iter().enumerate() {
            if name.is_empty() || name.trim() != name {
                return bad(format!(
                    "label {i} `{name}` is empty or padded with whitespace"
                ));
            }
            if self.labels[..i].contains(name) {
                return bad(format!("label {i} `{name}` is repeated"));
            }
        }
        if let Some(max) = self.params.max_categories
            && self.categories.len() > max
        {
            return bad(format!(
                "{} categories exceed params.max_categories = {max}",
                self.categories.len()
            ));
        }
        for (j, c) in self.categories.iter().enumerate() {
            if c.label >= self.labels.len() {
                return bad(format!(
                    "category {j} maps to label {} but there are {} labels",
                    c.label,
                    self.labels.len()
                ));
            }
            if c.weights.len() != 2 * self.dimension {
                return bad(format!(
                    "category {j} has {} weights, expected 2 x dimension = {}",
                    c.weights.len(),
                    2 * self.dimension
                ));
            }
            if let Some(k) = c.weights.iter().position(|w| !(0.0..=1.0).contains(w)) {
                return bad(format!(
                    "category {j} weight {k} = {} is outside [0, 1]",
                    c.weights[k]
                ));
            }
        }
        Ok(())
    }

    /// Checks that the model classifies data of `dim` features.
    pub fn check_dimension(&self, dim: usize) -> Result<(), ArtmapError> {
        if dim == self.dimension {
            Ok(())
        } else {
            Err(ArtmapError::DimensionMismatch {
                network: self.dimension,
                data: dim,
            })
        }
    }

    /// The network this model describes (after [`Self::check`]).
    pub fn to_network(&self) -> Result<FuzzyArtmap, ModelError> {
        self.check()?;
        FuzzyArtmap::from_parts(
            self.params,
            self.dimension,
            self.labels.clone(),
            self.categories.iter().map(|c| (c.label, c.weights.clone())),
        )
        .map_err(|e| ModelError::Inconsistent(e.to_string()))
    }
}

impl FuzzyArtmap {
    /// The network as a model, for saving.
    pub fn to_model(&self) -> Model {
        let categories = (0..self.categories())
            .filter_map(|j| {
                let (u, v) = self.category_weights(j)?;
                Some(CategoryRecord {
                    label: self.category_label(j)?,
                    weights: [u, v].concat(),
                })
            })
            .collect();
        Model {
            format: FORMAT_TAG.to_owned(),
            format_version: FORMAT_VERSION,
            params: *self.params(),
            dimension: self.dimension(),
            labels: self.labels().to_vec(),
            categories,
        }
    }

    /// The network saved in `model`.
    pub fn from_model(model: &Model) -> Result<FuzzyArtmap, ModelError> {
        model.to_network()
    }

    /// The network's model as JSON text.
    pub fn to_json_string(&self) -> String {
        self.to_model().to_json_string()
    }

    /// A network from a model's JSON text.
    pub fn from_json_str(text: &str) -> Result<FuzzyArtmap, ModelError> {
        Model::from_json_str(text)?.to_network()
    }
}
