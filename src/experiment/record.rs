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

/// The stage of a cycle that failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CycleStage {
    /// The cell as the cycle asks for it (a peg size, a block, a location) cannot be made.
    Scene,
    /// The physics world of the cell could not be built or set up.
    World,
    /// The belt did not bring the peg to rest at its place.
    Conveyor,
    /// The vision service gave no usable answer for zone 1 or 2.
    Vision(u8),
    /// The rendered frame's truth has no part where vision saw one.
    Truth,
    /// The network named the peg wrongly, so it went to the wrong hole.
    Classification,
    /// The robot could not pick the peg from the belt.
    Pick,
    /// The arm's moves between the zones are out of its reach.
    Moves,
    /// The insertion failed or did not finish.
    Insertion,
    /// Read back from a file that names no stage this version knows.
    Other,
}

impl CycleStage {
    /// Every stage that a failure's text names (all but [`CycleStage::Other`]).
    pub const NAMED: [CycleStage; 10] = [
        CycleStage::Scene,
        CycleStage::World,
        CycleStage::Conveyor,
        CycleStage::Vision(1),
        CycleStage::Vision(2),
        CycleStage::Truth,
        CycleStage::Classification,
        CycleStage::Pick,
        CycleStage::Moves,
        CycleStage::Insertion,
    ];

    /// The words a failure's text opens with for this stage.
    fn prefix(self) -> String {
        match self {
            CycleStage::Scene => "scene: ".into(),
            CycleStage::World => "building the cell's world: ".into(),
            CycleStage::Conveyor => "conveyor: ".into(),
            CycleStage::Vision(zone) => format!("vision, zone {zone}: "),
            CycleStage::Truth => "truth: ".into(),
            CycleStage::Classification => "classification: ".into(),
            CycleStage::Pick => "pick: ".into(),
            CycleStage::Moves => "the robot's moves: ".into(),
            CycleStage::Insertion => "insertion: ".into(),
            CycleStage::Other => String::new(),
        }
    }
}

/// Why a cycle failed: the stage that failed, and what it said. Written to Table 1 as
/// one text, the stage's words first (`vision, zone 2: no part found in the zone`), and
/// read back into the stage from those words.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Failure {
    /// Where the cycle stopped.
    pub stage: CycleStage,
    /// What that stage said.
    pub detail: String,
}

impl Failure {
    /// A failure of `stage` with its `detail`.
    pub fn new(stage: CycleStage, detail: impl std::fmt::Display) -> Self {
        Failure {
            stage,
            detail: detail.to_string(),
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}{}", self.stage.prefix(), self.detail)
    }
}

impl std::str::FromStr for Failure {
    type Err = std::convert::Infallible;

    /// The failure that a text of Table 1 describes; a text no stage opens is `Other`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Ok(CycleStage::NAMED
            .into_iter()
            .find_map(|stage| {
                let detail = text.strip_prefix(&stage.prefix())?;
                Some(Failure::new(stage, detail))
            })
            .unwrap_or_else(|| Failure::new(CycleStage::Other, text)))
    }
}

impl Serialize for Failure {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Failure {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Ok(text
            .parse()
            .unwrap_or_else(|e: std::convert::Infallible| match e {}))
    }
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
    pub failure: Option<Failure>,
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
    /// Whether the insertion had to search (wobble or spiral) for the hole.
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

impl CycleRecord {
    /// The record of `spec` before anything of it has run: what was asked, no outcome.
    pub fn of_spec(spec: &super::CycleSpec) -> CycleRecord {
        CycleRecord {
            cycle: spec.cycle,
            piece: spec.piece,
            chamfer: spec.chamfer,
            location: spec.location,
            placed_deg: spec.placed_deg,
            light_gain: spec.light_gain,
            key_intensity: 0.0,
            inserted: false,
            failure: None,
            tc_s: None,
            ta_s: None,
            zone1: None,
            zone2: None,
            network_class: None,
            nc: false,
            grasp_offset_mm: None,
            grasp_angle_deg: None,
            insert_offset_mm: None,
            insert_angle_deg: None,
            peak_force_n: None,
            searched: None,
            insert_steps: None,
            stage1: None,
            stage2: None,
            resends: 0,
            size_mm: spec.size_mm,
            vision_offset_mm: spec.vision_offset_mm,
            vision_angle_deg: spec.vision_angle_deg,
        }
    }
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

#[cfg(test)]
mod failure_tests {
    use super::*;

    #[test]
    fn a_failure_reads_back_into_its_stage() {
        for stage in CycleStage::NAMED {
            let f = Failure::new(stage, "no part found in the zone: a, b");
            let json = serde_json::to_string(&f).unwrap();
            let back: Failure = serde_json::from_str(&json).unwrap();
            assert_eq!(back, f, "{json}");
        }
        let old: Failure = "something a newer twin wrote".parse().unwrap();
        assert_eq!(old.stage, CycleStage::Other);
        assert_eq!(old.to_string(), "something a newer twin wrote");
    }
}
