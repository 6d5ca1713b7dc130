//! What one assembly cycle leaves behind: the row of Table 1 and what a simulator's user
//! wants beside it. Plain data, written out by [`super::table`] and [`super::report`].
//!
//! Every figure here is simulated or exact, never a wall-clock time, so that the same seed
//! gives the same bytes: wall times live apart, in [`StageTimes`].

pub use crate::cell::stage::StageVisit;
use crate::shape::Class;
use serde::{Deserialize, Serialize};

/// A pose in one zone as the vision system reported it, the exact pose, and the error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZonePose {
    /// Reported centroid in the zone frame (from the `$INF` reply, 2 decimals), mm.
    pub reported_mm: [f64; 2],
    /// Reported orientation, degrees (`None` for a circle).
    pub reported_deg: Option<f64>,
    /// Exact centroid in the zone frame (ground truth of the rendered frame), mm.
    pub truth_mm: [f64; 2],
    /// Exact orientation, degrees (`None` for a circle).
    pub truth_deg: Option<f64>,
    /// Reported less exact centroid, mm.
    pub error_mm: [f64; 2],
    /// Reported less exact orientation on the class's symmetry, degrees (`None` for a
    /// circle).
    pub error_deg: Option<f64>,
}

/// One assembly cycle: a peg from the belt into its hole.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleRecord {
    /// Cycle number, from 1.
    pub cycle: usize,
    /// The piece the protocol put on the belt.
    pub piece: Class,
    /// Whether it goes into the chamfered hole.
    pub chamfer: bool,
    /// Which of the defined zone-1 locations it was brought to (from 1).
    pub location: usize,
    /// The turn it was put on the belt with (world frame, about +z), degrees.
    pub placed_deg: f64,
    /// The illumination level of the cycle (a gain on the scene's lights).
    pub light_gain: f64,
    /// The key light's intensity drawn for the zone-1 frame.
    pub key_intensity: f64,
    /// Whether the insertion succeeded (IN).
    pub inserted: bool,
    /// Why the cycle failed, when it did.
    pub failure: Option<String>,
    /// Assembly cycle time TC, simulated s (`None` when the cycle stopped early).
    pub tc_s: Option<f64>,
    /// Insertion time TA, simulated s (`None` without an insertion).
    pub ta_s: Option<f64>,
    /// The peg in zone 1 (`None` when vision gave no pose).
    pub zone1: Option<ZonePose>,
    /// The hole in zone 2 the peg was taken to (`None` when vision gave no pose).
    pub zone2: Option<ZonePose>,
    /// The class the Fuzzy ARTMAP network gave the peg (`None` when nothing was found).
    pub network_class: Option<Class>,
    /// Whether the network's class is the piece's (NC).
    pub nc: bool,
    /// The peg's centroid relative to the fingers after the grasp, gripper frame, mm.
    pub grasp_offset_mm: Option<[f64; 2]>,
    /// The peg's turn relative to the gripper after the grasp, degrees.
    pub grasp_angle_deg: Option<f64>,
    /// The lateral error the insertion started with (hole frame), mm.
    pub insert_offset_mm: Option<[f64; 2]>,
    /// The angular error the insertion started with, degrees.
    pub insert_angle_deg: Option<f64>,
    /// Largest sensed contact force magnitude per axis during the insertion, N.
    pub peak_force_n: Option<[f64; 3]>,
    /// Whether the insertion had to search (spiral) for the hole.
    pub searched: Option<bool>,
    /// Motion steps in -Z of the insertion.
    pub insert_steps: Option<usize>,
    /// The camera's visit to zone 1.
    pub stage1: Option<StageVisit>,
    /// The camera's visit to zone 2.
    pub stage2: Option<StageVisit>,
    /// Requests the controller had to send again (bad checksum or timeout).
    pub resends: usize,
    /// The peg's size the protocol asked for (side or diameter), mm; `None`: the scene's
    /// own peg.
    pub size_mm: Option<f64>,
    /// The lateral vision error injected on purpose (zone-2 frame, x and y), mm.
    pub vision_offset_mm: [f64; 2],
    /// The angle vision error injected on purpose, degrees.
    pub vision_angle_deg: f64,
}

/// Wall-clock milliseconds one cycle spent in each stage (not part of the deterministic
/// outputs).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Building the world and bringing the peg on the belt.
    pub physics_ms: f64,
    /// Rendering frames (every servo frame included).
    pub render_ms: f64,
    /// Recognition and the protocol.
    pub vision_ms: f64,
    /// The pick from the belt.
    pub pick_ms: f64,
    /// The force-guided insertion.
    pub insert_ms: f64,
    /// The whole cycle.
    pub total_ms: f64,
}
