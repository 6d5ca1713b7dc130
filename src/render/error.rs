//! What can go wrong while rendering, as values a caller can tell apart.

use crate::scene::SceneError;

/// A frame that could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No backend gave a device: the driver is missing. The text names the fix.
    #[error("{hint} ({tried})")]
    NoAdapter {
        /// What to install.
        hint: &'static str,
        /// Each backend tried and what it answered.
        tried: String,
    },
    /// The device failed a step (a request, the wait, the readback).
    #[error("{step}: {message}")]
    Device {
        /// The step that failed.
        step: &'static str,
        /// What the driver said.
        message: String,
    },
    /// The frame asked for a zone or a part that the scene does not have.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

impl RenderError {
    /// A failed device step with the driver's own error.
    pub fn device(step: &'static str, e: impl std::fmt::Display) -> Self {
        RenderError::Device {
            step,
            message: e.to_string(),
        }
    }
}
