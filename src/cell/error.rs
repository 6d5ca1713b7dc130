//! What can go wrong while the cell's camera takes a frame, as values a caller can tell
//! apart.

use crate::io::frame::FrameError;
use crate::physics::PhysicsError;
use crate::render::RenderError;
use crate::scene::SceneError;
use std::path::PathBuf;

/// A frame that the camera could not take.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// A zone other than the cell's two.
    #[error("no zone {0}: the zones are 1 and 2")]
    NoZone(u8),
    /// The scene lacks what the camera needs (a zone, LED A in view).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A light gain that is not a positive number: the lights cannot take it.
    #[error("the light gain must be a positive number, not {0}")]
    LightGain(f64),
    /// The bodies of the frame could not be simulated.
    #[error("{step}: {source}")]
    Physics {
        /// What the camera was doing.
        step: &'static str,
        /// Why it failed.
        #[source]
        source: PhysicsError,
    },
    /// The frame could not be rendered.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The positioning system could not bring the camera over its zone.
    #[error("positioning: {0}")]
    Positioning(String),
    /// A folder of frames that cannot be read or holds no frame of a zone.
    #[error("{}: {what}", dir.display())]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// What is wrong with it.
        what: String,
    },
    /// The camera itself failed: a frame grabber's error or a lost connection of a frame
    /// source outside the twin, or the shared renderer left poisoned by a panic.
    #[error("{0}")]
    Device(String),
    /// A frame file that cannot be read.
    #[error("{}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Why it cannot be read.
        #[source]
        source: FrameError,
    },
}
