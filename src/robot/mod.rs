//! The simulated robot: a KUKA KR 15-class 6-axis arm ([`arm`]), a parallel gripper with
//! a compliant wrist and a 6-axis force/torque sensor ([`cell`], [`sensor`]), and the
//! force-guided peg-in-hole controller ([`mod@insert`]); [`pick::pick`] takes a peg off the
//! running belt from a vision pose, with the fingers as [`grip::GripperModel`] says.
//!
//! Units: mm, kg, s; forces in N (mN inside the physics), torques in N mm, angles in
//! degrees at the interface. Everything is deterministic for one seed (the seed drives
//! the sensor noise; the physics is single-threaded).
//!
//! The entry point is [`insert()`]: one insertion into a female block of the scene with a
//! given vision error, timed in simulated seconds. [`cycle_timing`] adds the arm's moves
//! (trapezoidal profiles within the joint speed limits) to give the robot's share of an
//! assembly cycle.

#![warn(missing_docs)]

pub mod accuracy;
pub mod arm;
pub mod cell;
pub mod error;
pub mod grip;
pub mod insert;
pub mod iso9283;
pub mod pick;
pub mod sensor;

use crate::scene::Scene;
use crate::shape::Class;
use error::During;
pub use error::{Result, RobotError};
use std::fmt::Write as _;

/// Physics honesty bound: no body moves faster than this in an insertion, mm/s. The
/// commanded motions stay under 25 mm/s; a peg dropping into a found hole springs down
/// by at most the wrist's axial deflection at the press force (1-2 mm) at its natural
/// frequency (about 45 Hz), a few hundred mm/s at most; faster means the solver
/// "exploded" a contact.
pub const MAX_BODY_SPEED_MM_S: f64 = 500.0;

/// One insertion to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct InsertRequest {
    /// Which peg and hole.
    pub shape: Class,
    /// Whether the hole has the chamfer (the scene's chamfered or chamferless block).
    pub chamfer: bool,
    /// Lateral error of the hole position the robot was given, mm (hole frame x, y).
    pub offset_mm: [f64; 2],
    /// Error of the peg's turn about its axis in the gripper, degrees.
    pub angle_deg: f64,
    /// Tilt of the peg in the gripper about the hole frame's x axis, degrees.
    pub tilt_deg: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

/// One control cycle of the insertion, for plots and the CSV trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    /// Simulated time since the controller took over, s.
    pub t_s: f64,
    /// The peg tip (centroid of its bottom face) in the hole frame, mm: origin on the
    /// hole's centroid in the block-top plane, z up (negative z is inside the hole).
    pub pos_mm: [f64; 3],
    /// Sensed contact force on the peg (wrist reading less the tare), hole frame, N.
    pub force_n: [f64; 3],
    /// Sensed contact torque about the compliance centre, hole frame, N mm.
    pub torque_nmm: [f64; 3],
}

/// The outcome of one insertion.
#[derive(Clone, Debug, PartialEq)]
pub struct InsertReport {
    /// Whether 3/4 of the peg ended inside the hole, on its axis.
    pub success: bool,
    /// Why it failed (`None` on success).
    pub reason: Option<String>,
    /// Insertion time TA: from the handover above the hole to the end, simulated s.
    pub ta_s: f64,
    /// Motion steps in -Z (the chapter needed 140).
    pub steps: usize,
    /// Largest sensed contact force per hole-frame axis, N.
    pub peak_force_n: [f64; 3],
    /// Largest sensed contact torque per hole-frame axis, N mm.
    pub peak_torque_nmm: [f64; 3],
    /// Deepest contact penetration over the whole run, mm.
    pub peak_penetration_mm: f64,
    /// Fastest speed of the peg over the whole run, mm/s.
    pub max_body_speed_mm_s: f64,
    /// Depth of the peg tip below the block top at the end, mm.
    pub final_depth_mm: f64,
    /// Distance of the peg tip from the hole axis at the end, mm.
    pub final_lateral_error_mm: f64,
    /// Jams recovered from.
    pub jams: usize,
    /// Whether a search (the wobble or the spiral) ran.
    pub searched: bool,
    /// Fastest joint speed of the arm during the insertion as a fraction of its limit.
    pub peak_joint_speed_ratio: f64,
    /// One row per control cycle.
    pub trace: Vec<TraceRow>,
}

/// Simulates one force-guided insertion into the matching block of `scene`.
pub fn insert(scene: &Scene, req: &InsertRequest) -> Result<InsertReport> {
    insert::run(scene, req)
}

/// The trace as CSV text: a header line, then one line per row.
pub fn trace_csv(trace: &[TraceRow]) -> String {
    let mut s = String::with_capacity(64 + trace.len() * 96);
    s.push_str("t_s,x_mm,y_mm,z_mm,fx_n,fy_n,fz_n,tx_nmm,ty_nmm,tz_nmm\n");
    for r in trace {
        let _ = write!(s, "{:.3}", r.t_s);
        for v in r.pos_mm {
            let _ = write!(s, ",{v:.4}");
        }
        for v in r.force_n.iter().chain(&r.torque_nmm) {
            let _ = write!(s, ",{v:.3}");
        }
        s.push('\n');
    }
    s
}

/// Durations of the robot's part of one assembly cycle, simulated s.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleTiming {
    /// Named segments in order, with their durations, s.
    pub segments: Vec<(String, f64)>,
    /// The insertion time TA included, s.
    pub insertion_s: f64,
    /// Sum of all segments: the robot's share of the cycle, s.
    pub robot_s: f64,
}

/// Time for the gripper to close or open, s (a pneumatic parallel gripper).
pub const GRIPPER_S: f64 = 0.3;
/// Height of the approach poses above the grasp and the handover, mm.
pub const APPROACH_MM: f64 = 60.0;

/// Height of the tool centre point when the fingers take a peg standing on the belt, mm
/// (the fingers' centre 10 mm below the peg's top).
pub fn grasp_tcp_z_mm(scene: &Scene) -> f64 {
    scene.conveyor.height_mm.0 + scene.pegs.length_mm.0 - 10.0
}

/// Height of the tool centre point at the handover above a hole, where the insertion
/// starts, mm.
pub fn handover_tcp_z_mm(scene: &Scene) -> f64 {
    scene.block_geometry.height_mm.0 + insert::HANDOVER_HEIGHT_MM + scene.pegs.length_mm.0 - 10.0
}

/// The real arm of `scene`: its kinematic errors, refused when implausible.
pub fn real_arm(scene: &Scene) -> Result<accuracy::RealArm> {
    let r = &scene.robot;
    let six = |v: &[crate::scene::Finite; 6]| v.map(|x| x.0);
    accuracy::RealArm::new(accuracy::ArmErrors {
        zero_offset_deg: six(&r.joint_offset_deg),
        a_error_mm: six(&r.link_a_error_mm),
        d_error_mm: six(&r.link_d_error_mm),
        alpha_error_deg: six(&r.link_alpha_error_deg),
        backlash_deg: r.backlash_deg.map(|x| x.0),
        deadband_deg: r.deadband_deg.map(|x| x.0),
        tool_error_mm: r.tool_error_mm.map(|x| x.0),
    })
}

/// The real arm of `scene` as its controller drives it: [`real_arm`], with the tool's
/// offset a hand-eye calibration found taken into the controller's tool (what is left
/// of the tool's error is the calibration's own).
pub fn controlled_arm(scene: &Scene) -> Result<accuracy::RealArm> {
    let arm = real_arm(scene)?;
    let Some(t) = scene
        .registration
        .calibration
        .as_ref()
        .and_then(|c| c.tool_offset_mm)
    else {
        return Ok(arm);
    };
    let mut e = *arm.errors();
    for (v, t) in e.tool_error_mm.iter_mut().zip(t) {
        *v -= t;
    }
    accuracy::RealArm::new(e)
}

/// The robot's share of a cycle: from home, pick the peg lying at `pick_xy_mm` (turned by
/// `pick_deg`) on the belt, carry it to the hole of `block_index`, insert it (taking
/// `insertion_s`, e.g. an [`InsertReport::ta_s`]), release and return home.
pub fn cycle_timing(
    scene: &Scene,
    pick_xy_mm: [f64; 2],
    pick_deg: f64,
    block_index: usize,
    insertion_s: f64,
) -> Result<CycleTiming> {
    if !(insertion_s.is_finite() && insertion_s >= 0.0) {
        return Err(RobotError::Request(format!(
            "insertion time must be finite and >= 0, got {insertion_s}"
        )));
    }
    let block = scene
        .blocks
        .get(block_index)
        .ok_or_else(|| RobotError::Scene(format!("no block {block_index}")))?;
    let grasp_z = grasp_tcp_z_mm(scene);
    let handover_z = handover_tcp_z_mm(scene);
    let pick = arm::Transform::tool_down(
        [pick_xy_mm[0], pick_xy_mm[1], grasp_z],
        pick_deg.to_radians(),
    );
    let lift = arm::Transform::tool_down(
        [pick_xy_mm[0], pick_xy_mm[1], grasp_z + APPROACH_MM],
        pick_deg.to_radians(),
    );
    let b = [block.centre_xy_mm[0].0, block.centre_xy_mm[1].0];
    let yaw = block.yaw_deg.0.to_radians();
    let place = arm::Transform::tool_down([b[0], b[1], handover_z], yaw);
    let above = arm::Transform::tool_down([b[0], b[1], handover_z + APPROACH_MM], yaw);
    let home = arm::home();
    let q_lift = arm::inverse(&lift, &home).during("the pick approach pose")?;
    let q_above = arm::inverse(&above, &q_lift).during("the place approach pose")?;
    // The programmed override scales the profiles in time (speeds by it, accelerations
    // by its square, as KRL's $OV_PRO does); the gripper's valve does not follow it.
    let ov = scene.timing.arm_speed_override.0;
    let mut segments = Vec::new();
    let to_pick = arm::PtpMove::new(&home, &q_lift)?;
    segments.push((
        "home to above the peg (PTP)".to_string(),
        to_pick.duration_s / ov,
    ));
    let down = arm::LinMove::new(&lift, &pick, &q_lift, arm::NEAR_PARTS)?;
    segments.push(("approach the peg (LIN)".into(), down.duration_s / ov));
    segments.push(("close the gripper".into(), GRIPPER_S));
    let up = arm::LinMove::new(&pick, &lift, &down.end_joints, arm::NEAR_PARTS)?;
    segments.push(("lift (LIN)".into(), up.duration_s / ov));
    let carry = arm::PtpMove::new(&up.end_joints, &q_above)?;
    segments.push((
        "carry to above the hole (PTP)".into(),
        carry.duration_s / ov,
    ));
    let lower = arm::LinMove::new(&above, &place, &q_above, arm::NEAR_PARTS)?;
    segments.push(("lower to the handover (LIN)".into(), lower.duration_s / ov));
    segments.push(("force-guided insertion (TA)".into(), insertion_s));
    segments.push(("open the gripper".into(), GRIPPER_S));
    let retract = arm::LinMove::new(&place, &above, &lower.end_joints, arm::NEAR_PARTS)?;
    segments.push(("retract (LIN)".into(), retract.duration_s / ov));
    let back = arm::PtpMove::new(&retract.end_joints, &home)?;
    segments.push(("return home (PTP)".into(), back.duration_s / ov));
    let robot_s = segments.iter().map(|s| s.1).sum();
    Ok(CycleTiming {
        segments,
        insertion_s,
        robot_s,
    })
}
