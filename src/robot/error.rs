//! What can go wrong with the robot, as values a caller can tell apart.

use crate::physics::PhysicsError;

/// A robot request that could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A request with values the robot cannot take (not finite, out of range).
    #[error("{0}")]
    Request(String),
    /// A pose out of reach or past a joint's range, a singular system, a motion that
    /// cannot be profiled.
    #[error("{0}")]
    Kinematics(String),
    /// The scene lacks what the request needs (a block, a peg, a valid piece).
    #[error("{0}")]
    Scene(String),
    /// The pick from the belt went wrong (no peg where vision said).
    #[error("{0}")]
    Pick(String),
    /// The physics failed under the robot.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// A step failed, and why.
    #[error("{step}: {source}")]
    During {
        /// The step that failed.
        step: String,
        /// Why.
        #[source]
        source: Box<RobotError>,
    },
}

/// The robot's results.
pub type Result<T> = std::result::Result<T, RobotError>;

/// Names the step a robot error happened in, as `anyhow`'s context does for text.
pub trait During<T> {
    /// The error, if any, wrapped as having happened during `step`.
    fn during(self, step: impl Into<String>) -> Result<T>;
}

impl<T> During<T> for Result<T> {
    fn during(self, step: impl Into<String>) -> Result<T> {
        self.map_err(|e| RobotError::During {
            step: step.into(),
            source: Box::new(e),
        })
    }
}
