//! Fuzzy ARTMAP: the network, its model files, `twin train` and `twin classify`.

mod cfd_pose_vectors;
mod circle_in_square;
mod determinism;
mod learn_cli;
mod model_io;
mod properties;
mod stability;
mod validation;
