//! Calibrating the cell: the hand-eye transform between each zone frame and the robot's
//! base, by a touch-up point fit or by AX = XB, as an integrator does before production.
//!
//! | piece | module |
//! |---|---|
//! | AX = XB by Tsai-Lenz and Park-Martin, the rigid pose and the solvers' errors | [`hand_eye`] |
//! | the least-squares rigid fit of two point sets, with its covariance | [`point_fit`] |
//! | the twin's zone frames calibrated with its real arm and camera | [`zone_frames`] |

pub mod hand_eye;
pub mod point_fit;
pub mod zone_frames;
