//! Fuzzy ARTMAP, the incremental classifier of the CFD&POSE descriptors (chapter 4.2, 7.1).
//!
//! After Carpenter, Grossberg, Markuzon, Reynolds & Rosen (1992), "Fuzzy ARTMAP: a neural
//! network architecture for incremental supervised learning of analog multidimensional
//! maps", IEEE Trans. Neural Networks 3(5). The network learns on-line, one pattern at a
//! time, and can take new classes at any time without disturbing what it knows: the
//! stability-plasticity property the chapter chose it for.
//!
//! The module is pure: data in, data out. It reads and writes no file and prints nothing;
//! datasets and models cross its boundary as text ([`Dataset::from_csv_str`],
//! [`Model::from_json_str`]) so the caller owns all I/O.
//!
//! - [`FuzzyArtmap`]: the network ([`FuzzyArtmap::train_one`], [`FuzzyArtmap::predict`],
//!   [`FuzzyArtmap::train_epoch`], [`FuzzyArtmap::seed_with`]).
//! - [`Params`]: alpha, beta, baseline vigilance, match tracking epsilon.
//! - [`Dataset`]: labelled patterns and their CSV form.
//! - [`Model`]: the JSON form of a trained network.
//! - [`synth`]: deterministic synthetic datasets for tests and benchmarks.

mod data;
mod error;
mod kernel;
mod model;
mod network;
mod params;
pub mod synth;

pub use data::{Dataset, LABEL_COLUMN};
pub use error::{ArtmapError, DataError, ModelError, ParamsError, PatternError};
pub use model::{CategoryRecord, FORMAT_TAG, FORMAT_VERSION, Model};
pub use network::{
    Confusion, EpochStats, Evaluation, FuzzyArtmap, Prediction, TrainConfig, TrainOutcome,
    shuffled_order,
};
pub use params::Params;
