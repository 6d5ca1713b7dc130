//! The robot: kinematics, the pick, the wrist sensor, the insertion.

mod accuracy;
mod episode;
mod grip;
mod insert;
mod insert_cli;
mod kinematics;
mod pick;
mod refuse;
mod sensor;
