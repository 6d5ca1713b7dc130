//! Why a training set, or one of its frames, could not be made.

use crate::scene::SceneError;

/// Why a training set, or one of its frames, could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A drawn frame did not give one piece per drawn part, each within 5 px of its
    /// part's true centroid (a pipeline failure).
    #[error(
        "frame {frame} (seed {seed}): {found} pieces recognised do not match the 3 drawn parts"
    )]
    Recognition {
        /// Index of the frame in the set.
        frame: usize,
        /// The frame's seed.
        seed: u64,
        /// How many pieces the pipeline found.
        found: usize,
    },
    /// The set's description is not valid.
    #[error("{0}")]
    Spec(String),
    /// The scene cannot hold the parts (too small a belt or view).
    #[error("frame {frame}: {message}")]
    Placement {
        /// Index of the frame in the set.
        frame: usize,
        /// What did not fit.
        message: String,
    },
    /// The scene has no such zone.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The renderer failed (no adapter, a device error).
    #[error("rendering: {0}")]
    Render(#[from] crate::render::RenderError),
}
