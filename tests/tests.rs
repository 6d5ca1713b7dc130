//! The integration tests: one binary (wgpu and rapier are linked once), one module per area.
//! Run one area with `cargo test --test tests AREA::`.

mod util;

mod artmap_cfd_pose_vectors;
mod artmap_circle_in_square;
mod artmap_determinism;
mod artmap_model_io;
mod artmap_properties;
mod artmap_stability;
mod artmap_validation;
mod determinism;
mod examples_in_assets;
mod golden;
mod ground_truth;
mod insert_cli;
mod learn_cli;
mod light_levels;
mod no_adapter;
mod physics;
mod recognize_bad_input;
mod render_cli;
mod render_frame;
mod render_recognition;
mod robot_insert;
mod robot_kinematics;
mod robot_pick;
mod robot_refuse;
mod robot_sensor;
mod round_hole_against_convex_sectors;
mod scene_errors;
mod scene_fuzz;
mod sensor;
mod shadows;
mod vision_bof_invariance;
mod vision_camera_frames;
mod vision_cross_checks;
mod vision_drawn_frames;
mod vision_never_panics;
mod vision_zone2_holes;
