//! The force-guided insertion controller.
//!
//! The controller runs at the cycle of the robot's sensor interface ([`CONTROL_PERIOD_S`],
//! 12 ms, KUKA RSI's interpolation cycle) over the physics at 2 ms
//! ([`super::cell::ASSEMBLY_DT_S`]). It knows what the
//! vision system told it (the hole pose, which carries the request's lateral error), the
//! hole's nominal depth and chamfer, and what its sensors read: the wrist wrench and the
//! wrist's deflection (hence the peg tip position). Each cycle it:
//!
//! - yields laterally to the sensed contact force and turns to the sensed contact torque
//!   about the compliance centre (admittance on top of the passive wrist springs), which
//!   walks the peg down a chamfer and straightens a tilted peg;
//! - moves one motion step in -Z while the axial force is below the press force. The step
//!   is 3/4 of the peg length over 140 (the chapter's 140 motion steps), 0.214 mm for the
//!   40 mm pegs;
//! - detects a stall (no depth gained for 0.3 s while pressing) and classifies it by
//!   depth. Above the straight hole (on the top face of a chamferless block, or with the
//!   peg's face resting on the edge where the chamfer meets the wall, where no lateral
//!   force is left to follow) it searches. On a chamferless hole's top face it first
//!   wobbles: it tilts the peg about its tip by 1.7 degrees (`WOBBLE_TILT_RAD`) and turns
//!   the tilt's direction round, 2 N press (an upright round peg rests on a half ring
//!   whose chord passes near its axis, and dips only within about 0.2 mm of the hole's).
//!   Where the peg's lowest point (from the wrist's deflection and the peg's outline)
//!   drops 0.1 mm it is over the hole, and the middle of the arc of directions over which
//!   it stays down is the way to the hole: the peg moves that way leaning into it until
//!   its whole face is below the block top, then comes upright. A square's wobble tells
//!   only the quadrant, so it moves along the diagonal, and along one axis alone once a
//!   wall of the hole stops the other. If that leads past the hole it goes back over
//!   where it began, upright, and spirals (0.3 mm pitch, 3 N press) out to
//!   [`CAPTURE_RADIUS_MM`], as it does at a chamfer's lower edge; when the peg dips into
//!   the hole's edge (its tip 0.1 mm down: a square peg caught across one of the hole's
//!   axes tilts in by about a degree) it moves towards the side that dropped, lightly,
//!   until the peg drops in upright. If
//!   [`MAX_SEARCHES`] searches do not get the peg past the mouth it gives up: "no hole
//!   found" on the top face, "refused" at the mouth (a radiused square turned by 90
//!   degrees stops there).
//!   Deeper in the hole a stall is a jam: it backs off 1 mm while turning the peg
//!   upright (from the wrist's measured deflection) and retries, at most [`MAX_JAMS`]
//!   times;
//! - never pushes harder than [`MAX_FORCE_N`]: above it, it backs off.
//!
//! It stops when 3/4 of the peg is inside the hole (success), when it gives up (with the
//! reason), or at [`TIME_CAP_S`] of simulated time. Success is then checked against the
//! ground truth: the peg's tip must be on the hole axis, not merely deep enough, and the
//! controller itself only counts a peg as in when it feels the floor (a peg beside the
//! block reaches the depth in free air).
//!
//! Capture range, as tested (`tests/robot/insert.rs`, and seeds 1, 2, 3, 11 by hand):
//! chamfered holes from the corners of a +-2 mm square of lateral error (2.8 mm radial),
//! upright or tilted by 1 degree; chamferless holes from 1 mm along an axis with 1 degree
//! of tilt and from (1, 1) mm upright; squares in chamferless holes also from (1, -1.6)
//! and (1.5, 1) mm, where the spiral crosses one of the hole's axes first. Not covered: a
//! turn (yaw) error of 1 degree or more in a chamferless hole (a 25 mm square turned by 1
//! degree is 25.4 mm wide, more than the 25.1 mm hole, and the controller does not turn
//! it before it has entered), and yaw plus tilt plus 2 mm together on the chamfered
//! radiused square (refused).

mod episode;
mod phases;

pub use episode::{
    Action, ActionBounds, DEFAULT_MAX_STEPS, DEFAULT_PACE, Episode, EpisodeSpec,
    FORCE_PENALTY_PER_N, Observation, StartDistribution, StartError, Step,
};

use super::arm::{self, Joints, Transform};
use super::cell::{ASSEMBLY_DT_S, AssemblyCell, HoleFrame};
use super::error::{During, Result, RobotError};
use super::sensor::{ForceSensor, Wrench};
use super::{InsertReport, InsertRequest, TraceRow};
use crate::scene::Scene;
use crate::shape::Class;
use glam::{Quat, Vec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::Pose;

/// The control cycle, s.
pub const CONTROL_PERIOD_S: f64 = 0.012;
/// Physics steps per control cycle.
const SUBSTEPS: usize = (CONTROL_PERIOD_S / ASSEMBLY_DT_S + 0.5) as usize;
/// The motion steps the chapter needed to insert 3/4 of the peg.
pub const NOMINAL_STEPS: usize = 140;
/// Axial force that counts as touching, N.
pub const CONTACT_FORCE_N: f64 = 1.0;
/// Axial press force while inserting, N.
pub const PRESS_FORCE_N: f64 = 5.0;
/// Axial press force while searching, N (lighter than the 5-8 N of the trials: an edge
/// resting on the rim under 6 N sinks 0.05 mm into the soft contact).
pub const SEARCH_FORCE_N: f64 = 3.0;
/// The controller backs off above this axial force, N.
pub const MAX_FORCE_N: f64 = 15.0;
/// Radius of the spiral search, mm: the capture range of a chamferless hole.
pub const CAPTURE_RADIUS_MM: f64 = 2.0;
/// Radius of the search at the bottom of a chamfer, mm.
pub const MOUTH_SEARCH_RADIUS_MM: f64 = 2.0;
/// Pitch of the search spiral, mm per turn.
pub const SPIRAL_PITCH_MM: f64 = 0.3;
/// Speed along the search spiral, mm/s.
pub const SPIRAL_SPEED_MM_S: f64 = 4.0;
/// Spiral searches before the controller gives up on a peg stalled above the mouth.
pub const MAX_SEARCHES: usize = 2;
/// Jams the controller recovers from before it gives up.
pub const MAX_JAMS: usize = 3;
/// Simulated time after which the controller gives up, s.
pub const TIME_CAP_S: f64 = 20.0;
/// Height of the peg tip above the block top when the controller takes over, mm.
pub const HANDOVER_HEIGHT_MM: f64 = 2.0;
/// Lateral step per cycle while centring a dipped peg, mm.
const CENTRE_STEP_MM: f64 = 0.02;
/// How far the centring may command the peg before it gives up, mm: a peg caught at the
/// hole's edge lies within the capture radius of the believed centre, and so may the hole,
/// so the hole can be up to twice that away; the wrist lets the command lead the peg by
/// the edge's friction over its lateral stiffness (about 1 mm measured), inside that.
const CENTRE_TRAVEL_MM: f64 = 2.0 * CAPTURE_RADIUS_MM;
/// Drop of the peg tip, below the face it searches on, that stops the search and starts
/// the centring, mm. A square peg caught across one axis of a chamferless hole (within
/// the half-clearance of it, resting on the one strip of the face beyond) tilts into the
/// hole by the search press's moment over the wrist's bending stiffness: about 1 degree,
/// its tip 0.14-0.17 mm down (measured); sliding on the face the tip stays within
/// 0.001 mm.
const DIP_MM: f64 = 0.1;
/// Tilt of the peg while it wobbles on a chamferless hole's face, rad (1.7 degrees).
/// Chosen by measurement (`twin insert`, the three shapes from 1-2.5 mm, upright and
/// tilted by 1 degree in the grasp; not fitted to Table 1): on the face the wrist yields
/// some 0.7 degree of it to the search press, and the rest lowers a round peg's far side
/// 0.2-0.3 mm once it is over the hole, well past the 0.1 mm dip; at 2 degrees a peg
/// dropping in struck the edge 0.07 mm deep for a step, past the 0.05 mm the contacts
/// are held to.
const WOBBLE_TILT_RAD: f64 = 0.030;
/// Turn of the wobble's tilt direction per control cycle, rad (10 degrees: a turn in 36
/// cycles, 3.7 s of the chapter cell's TA).
const WOBBLE_TURN_RAD: f64 = 0.1745;
/// Depth below the block top of the highest point of the peg's bottom face past which a
/// wobbled peg counts as in the hole, mm (the face sinks under 0.01 mm into the top face).
const INSIDE_MM: f64 = 0.1;
/// Lateral force against the centring's move along one of the hole's axes that says a
/// wall of the hole stops it there, N (the centring's drag on the face stays under 0.7 N).
const WALL_FORCE_N: f64 = 1.0;
/// Lateral step per cycle while going back to where a wobble began, mm.
const RETURN_STEP_MM: f32 = 0.1;
/// Revolutions of the wobble before the controller falls back on the spiral.
const WOBBLE_TURNS: f64 = 2.0;
/// Axial press while centring, N: light, so that the wrist springs keep the peg upright.
const CENTRE_FORCE_N: f64 = 2.0;
/// Depth past which a centred peg counts as entered, mm.
const CENTRED_DEPTH_MM: f64 = 1.0;
/// Tilt below which a centred peg counts as upright, rad (1 degree).
const CENTRED_TILT_RAD: f64 = 0.0175;
/// Largest turn per cycle while backing off from a jam, rad.
const RETRACT_TURN_RAD: f32 = 0.003;
/// Lateral admittance, mm per N per cycle.
const LATERAL_GAIN_MM_N: f64 = 0.03;
/// Largest lateral correction per cycle, mm.
const LATERAL_MAX_MM: f64 = 0.12;
/// Force below which no lateral correction is made (above the sensor noise), N.
const LATERAL_DEADBAND_N: f64 = 0.1;
/// Angular admittance, rad per N mm per cycle.
const ANGULAR_GAIN_RAD_NMM: f64 = 2.5e-5;
/// Largest angular correction per cycle, rad.
const ANGULAR_MAX_RAD: f64 = 0.002;
/// Torque below which no angular correction is made, N mm.
const ANGULAR_DEADBAND_NMM: f64 = 2.0;
/// Cycles without depth gained that make a stall (0.3 s).
const STALL_CYCLES: usize = 25;
/// The grasp: the fingers' centre lies this far below the peg top, mm.
const GRASP_BELOW_TOP_MM: f64 = 10.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Waiting in free air for the wrist to settle, then taring the sensor.
    Tare { cycles: usize },
    /// Compliant descent (guarded before the first contact).
    Insert,
    /// Spiral search about `centre`, `theta` rad along, started at `base_depth_mm`.
    Search {
        centre: [f64; 2],
        theta: f64,
        base_depth_mm: f64,
    },
    /// Wobble on a chamferless hole's top face: the peg tilted by `tilt_rad` towards
    /// `phi_rad` (hole frame) about its tip, the direction turning, from the orientation
    /// `upright`; started at `base_depth_mm`. Past [`WOBBLE_TURNS`] it comes upright again
    /// and spirals.
    Wobble {
        upright: Quat,
        phi_rad: f64,
        tilt_rad: f64,
        base_depth_mm: f64,
        entered_rad: Option<f64>,
        was_dipped: bool,
    },
    /// The peg dipped into the hole's edge during the search, tilted towards the hole:
    /// move along `dir` (hole frame) with a light press until it drops in, then (from a
    /// wobble) turn it back to `upright`, until it is in and upright.
    Centre {
        dir: [f64; 2],
        moved_mm: f64,
        upright: Option<Quat>,
    },
    /// Backing off by `left_mm` more, then inserting again.
    Retract { left_mm: f64 },
    /// After a wobble whose direction led past the hole: back off by `left_mm` more,
    /// turn back to `upright` and go back over where the wobble began, then insert (and
    /// spiral) again.
    Return { upright: Quat, left_mm: f64 },
}

fn quat_to_transform(q: Quat, p: Vec3) -> Transform {
    let m = glam::Mat3::from_quat(q);
    let c = [m.x_axis, m.y_axis, m.z_axis];
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = f64::from(c[j][i]);
        }
    }
    Transform {
        r,
        p: [f64::from(p.x), f64::from(p.y), f64::from(p.z)],
    }
}

/// The tool frame (z down into the peg) of the gripper at compliance-centre pose `g`.
fn tool_frame(g: &Pose, peg_length_mm: f64) -> Transform {
    let tcp = g.transform_point(Vec3::new(
        0.0,
        0.0,
        (peg_length_mm - GRASP_BELOW_TOP_MM) as f32,
    ));
    quat_to_transform(
        g.rotation * Quat::from_rotation_x(std::f32::consts::PI),
        tcp,
    )
}

/// Simulated cycles of the tare: the first half lets the wrist settle, the second is
/// averaged.
const TARE_CYCLES: usize = 8;

/// What the controller tracks over an insertion, for the report.
struct Stats {
    peak_force_n: [f64; 3],
    peak_torque_nmm: [f64; 3],
    peak_penetration_mm: f64,
    max_body_speed_mm_s: f64,
    peak_joint_speed_ratio: f64,
}

/// What the sensors give in one control cycle, forces and torques in the hole frame.
struct Reading {
    depth: f64,
    raw: Wrench,
    t_h: Vec3,
    fz: f64,
    f_lat: [f64; 2],
    tared: bool,
}

/// The controller's state between control cycles.
struct Controller {
    cell: AssemblyCell,
    hole: HoleFrame,
    hole_rot: Quat,
    /// The commanded compliance-centre pose.
    cmd: Pose,
    q: Joints,
    length: f64,
    step_mm: f64,
    target_depth: f64,
    mouth_depth: f64,
    sensor: ForceSensor,
    tare: Wrench,
    tare_sum: Wrench,
    phase: Phase,
    stats: Stats,
    trace: Vec<TraceRow>,
    steps: usize,
    depth_log: Vec<f64>,
    jams: usize,
    searches: usize,
    /// Whether it may wobble the peg (the episode's agent and its baseline cannot tilt).
    wobbles: bool,
    /// Where the wobble began (world x, y, mm), once it has.
    wobbled_from: Option<[f64; 2]>,
    /// Whether the peg has corners (a square or a radiused square), not round.
    peg_cornered: bool,
    /// The peg's bottom outline in its own frame (x, y), mm.
    outline_mm: Vec<[f64; 2]>,
    t_s: f64,
    /// Control cycles run; each waits [`Self::wait_s`] beyond its motion.
    cycles: usize,
    /// What each control cycle waits for, beyond its motion, with the arm at rest: the
    /// sensor, the decision, the serial line and the robot controller (the scene's
    /// `timing`), s.
    wait_s: f64,
    v_prev: Vec3,
    accel: Vec3,
    dt: f64,
}

/// Runs one insertion (see the module documentation).
pub fn run(scene: &Scene, req: &InsertRequest) -> Result<InsertReport> {
    check_request(req)?;
    let mut c = Controller::new(scene, req)?;
    let outcome = loop {
        let r = c.sense();
        if let Some(end) = c.finished(&r) {
            break end;
        }
        let mut next = c.cmd;
        let down = match c.decide(&r, &mut next) {
            Ok(down) => down,
            Err(reason) => break Err(reason),
        };
        if down > 0.0 {
            c.steps += 1;
        }
        next.translation.z -= down as f32;
        c.follow(&next)?;
        c.act(next);
    };
    Ok(c.report(outcome))
}

/// Refuses a request the gripper or the cell cannot carry out at all.
fn check_request(req: &InsertRequest) -> Result<()> {
    for (name, v) in [
        ("offset_mm[0]", req.offset_mm[0]),
        ("offset_mm[1]", req.offset_mm[1]),
        ("angle_deg", req.angle_deg),
        ("tilt_deg", req.tilt_deg),
    ] {
        if !v.is_finite() {
            return Err(RobotError::Request(format!(
                "insert request: {name} is not finite ({v})"
            )));
        }
    }
    if req.tilt_deg.abs() > 10.0 {
        return Err(RobotError::Request(format!(
            "insert request: a tilt of {} deg is beyond what the gripper's fingers allow (10)",
            req.tilt_deg
        )));
    }
    if req.offset_mm[0].hypot(req.offset_mm[1]) > 100.0 {
        return Err(RobotError::Request(
            "insert request: an offset over 100 mm does not reach the block at all".to_string(),
        ));
    }
    Ok(())
}

impl Controller {
    /// The cell with the peg held above where the controller believes the hole is, and
    /// the controller ready to tare.
    fn new(scene: &Scene, req: &InsertRequest) -> Result<Controller> {
        let block = scene
            .blocks
            .iter()
            .find(|b| b.class == req.shape && b.chamfer == req.chamfer)
            .ok_or_else(|| {
                RobotError::Scene(format!(
                    "the scene has no {} block {} a chamfer",
                    req.shape,
                    if req.chamfer { "with" } else { "without" }
                ))
            })?;
        let peg_shape = scene
            .pegs
            .items
            .iter()
            .find(|p| p.class == req.shape)
            .map(|p| p.shape())
            .ok_or_else(|| RobotError::Scene(format!("the scene has no {} peg", req.shape)))?;

        // Where the controller believes the hole is: the true hole shifted by the error.
        let yaw = block.yaw_deg.0.to_radians() as f32;
        let hole_rot = Quat::from_rotation_z(yaw);
        let probe = AssemblyCell::new(scene, block, peg_shape, Pose::IDENTITY, Quat::IDENTITY)?;
        let hole = probe.hole;
        drop(probe);
        let offset = Vec3::new(req.offset_mm[0] as f32, req.offset_mm[1] as f32, 0.0);
        let believed = hole.origin_mm + hole_rot * offset;
        let start = believed + Vec3::new(0.0, 0.0, HANDOVER_HEIGHT_MM as f32);
        let grasp_error = Quat::from_rotation_z(req.angle_deg.to_radians() as f32)
            * Quat::from_rotation_x(req.tilt_deg.to_radians() as f32);
        let cmd = Pose::from_parts(start, hole_rot);
        let cell = AssemblyCell::new(scene, block, peg_shape, cmd, grasp_error)?;
        let length = cell.peg_length_mm;
        let q: Joints = arm::inverse(&tool_frame(&cmd, length), &arm::home())
            .during("the handover pose above the hole is outside the arm's workspace")?;
        let v_prev = cell.peg_velocity().0;
        let dt = f64::from(cell.world.integration_parameters.dt);
        Ok(Controller {
            cell,
            hole,
            hole_rot,
            cmd,
            q,
            length,
            step_mm: 0.75 * length / NOMINAL_STEPS as f64,
            target_depth: 0.75 * length - scene.block_geometry.clearance_mm.0,
            mouth_depth: hole.chamfer_depth_mm + 1.0,
            sensor: ForceSensor::new(ChaCha8Rng::seed_from_u64(req.seed), 1.0),
            tare: Wrench::default(),
            tare_sum: Wrench::default(),
            phase: Phase::Tare { cycles: 0 },
            stats: Stats {
                peak_force_n: [0.0; 3],
                peak_torque_nmm: [0.0; 3],
                peak_penetration_mm: 0.0,
                max_body_speed_mm_s: 0.0,
                peak_joint_speed_ratio: 0.0,
            },
            trace: Vec::new(),
            steps: 0,
            depth_log: Vec::new(),
            jams: 0,
            searches: 0,
            wobbles: true,
            wobbled_from: None,
            outline_mm: peg_shape.outline_mm(8),
            peg_cornered: peg_shape.class != Class::Circle,
            t_s: 0.0,
            cycles: 0,
            wait_s: scene.timing.step_wait_s(),
            v_prev,
            accel: Vec3::ZERO,
            dt,
        })
    }

    /// Reads the sensors, turns the wrench into the hole frame, and records the peaks
    /// (once tared) and the trace row.
    fn sense(&mut self) -> Reading {
        let local_tip = self.hole.to_local(self.cell.peg_tip_mm());
        let depth = -f64::from(local_tip.z);
        let raw = self.sensor.read(
            &self.cell.world,
            self.cell.peg,
            self.cmd.translation,
            self.accel,
        );
        let env = raw.minus(&self.tare);
        let inv = self.hole_rot.inverse();
        let f_w = Vec3::new(
            env.force_n[0] as f32,
            env.force_n[1] as f32,
            env.force_n[2] as f32,
        );
        let t_w = Vec3::new(
            env.torque_nmm[0] as f32,
            env.torque_nmm[1] as f32,
            env.torque_nmm[2] as f32,
        );
        let (f_h, t_h) = (inv * f_w, inv * t_w);
        let tared = !matches!(self.phase, Phase::Tare { .. });
        if tared {
            let s = &mut self.stats;
            for i in 0..3 {
                s.peak_force_n[i] = s.peak_force_n[i].max(f64::from(f_h[i]).abs());
                s.peak_torque_nmm[i] = s.peak_torque_nmm[i].max(f64::from(t_h[i]).abs());
            }
        }
        self.trace.push(TraceRow {
            t_s: self.clock_s(),
            pos_mm: [
                f64::from(local_tip.x),
                f64::from(local_tip.y),
                f64::from(local_tip.z),
            ],
            force_n: [f64::from(f_h.x), f64::from(f_h.y), f64::from(f_h.z)],
            torque_nmm: [f64::from(t_h.x), f64::from(t_h.y), f64::from(t_h.z)],
        });
        Reading {
            depth,
            raw,
            t_h,
            fz: f64::from(f_h.z),
            f_lat: [f64::from(f_h.x), f64::from(f_h.y)],
            tared,
        }
    }

    /// The end of the insertion, whatever the phase: the time cap, success, or a peg
    /// that went deeper than the hole.
    fn finished(&self, r: &Reading) -> Option<std::result::Result<(), String>> {
        let depth = r.depth;
        if self.t_s > TIME_CAP_S {
            return Some(Err(format!(
                "time cap: {TIME_CAP_S} s passed at depth {depth:.2} mm without inserting"
            )));
        }
        // Done when 3/4 of the peg is in and it bottoms out on the floor (a peg that
        // reaches the depth without feeling the floor has missed the block).
        if r.tared && depth >= self.target_depth && r.fz >= CONTACT_FORCE_N {
            return Some(Ok(()));
        }
        if depth > self.hole.depth_mm + 1.0 {
            return Some(Err(format!(
                "the peg went {depth:.1} mm below the block top, deeper than the hole: it \
                 missed the block"
            )));
        }
        None
    }

    /// The phase's move: adjusts `next` laterally and in orientation and gives the step
    /// down (negative: up), mm, or why the controller gives up.
    fn decide(&mut self, r: &Reading, next: &mut Pose) -> std::result::Result<f64, String> {
        match self.phase {
            Phase::Tare { cycles } => {
                self.tare_step(cycles, &r.raw);
                Ok(0.0)
            }
            Phase::Insert => self.insert_step(r, next),
            Phase::Search {
                centre,
                theta,
                base_depth_mm,
            } => self.search_step(r, next, centre, theta, base_depth_mm),
            Phase::Wobble {
                upright,
                phi_rad,
                tilt_rad,
                base_depth_mm,
                entered_rad,
                was_dipped,
            } => self.wobble_step(
                r,
                next,
                upright,
                [phi_rad, tilt_rad],
                base_depth_mm,
                (entered_rad, was_dipped),
            ),
            Phase::Centre {
                dir,
                moved_mm,
                upright,
            } => self.centre_step(r, next, dir, moved_mm, upright),
            Phase::Retract { left_mm } => Ok(self.retract_step(next, left_mm)),
            Phase::Return { upright, left_mm } => Ok(self.return_step(next, upright, left_mm)),
        }
    }

    /// The arm must follow the command: its joints for `next`, and the peak joint speed.
    fn follow(&mut self, next: &Pose) -> Result<()> {
        let tool = tool_frame(next, self.length);
        let q_next =
            arm::inverse(&tool, &self.q).during("the arm cannot follow the insertion motion")?;
        for ((a, b), speed_deg_s) in q_next.iter().zip(&self.q).zip(arm::SPEED_DEG_S) {
            let rate = (a - b).abs() / CONTROL_PERIOD_S;
            self.stats.peak_joint_speed_ratio = self
                .stats
                .peak_joint_speed_ratio
                .max(rate / speed_deg_s.to_radians());
        }
        self.q = q_next;
        Ok(())
    }

    /// Interpolates the command to `next` over the physics steps of one control cycle.
    fn act(&mut self, next: Pose) {
        for k in 1..=SUBSTEPS {
            let s = k as f32 / SUBSTEPS as f32;
            let pose = Pose::from_parts(
                self.cmd.translation.lerp(next.translation, s),
                self.cmd.rotation.slerp(next.rotation, s),
            );
            self.cell.step(pose);
            let v = self.cell.peg_velocity().0;
            self.accel = (v - self.v_prev) / self.dt as f32;
            self.v_prev = v;
            let s = &mut self.stats;
            s.max_body_speed_mm_s = s.max_body_speed_mm_s.max(f64::from(v.length()));
            s.peak_penetration_mm = s.peak_penetration_mm.max(self.cell.max_penetration_mm());
        }
        self.cmd = next;
        self.t_s += CONTROL_PERIOD_S;
        self.cycles += 1;
    }

    /// The controller's clock since it took over: the cycles' motion and their waits, s.
    /// The physics runs only the motion: while the arm waits at rest for its next
    /// command the wrist's springs hold the peg still, so no step is left out that
    /// would change it.
    fn clock_s(&self) -> f64 {
        if self.wait_s == 0.0 {
            return self.t_s;
        }
        self.t_s + self.cycles as f64 * self.wait_s
    }

    /// The report, success checked against the ground truth: the tip on the hole axis.
    fn report(self, outcome: std::result::Result<(), String>) -> InsertReport {
        let tip = self.hole.to_local(self.cell.peg_tip_mm());
        let depth = -f64::from(tip.z);
        let lateral = f64::from(tip.x).hypot(f64::from(tip.y));
        let (success, reason) = match outcome {
            Ok(()) if lateral < 0.5 => (true, None),
            Ok(()) => (
                false,
                Some(format!(
                    "reached depth {depth:.2} mm but {lateral:.2} mm off the hole axis"
                )),
            ),
            Err(r) => (false, Some(r)),
        };
        InsertReport {
            success,
            reason,
            ta_s: self.clock_s(),
            steps: self.steps,
            peak_force_n: self.stats.peak_force_n,
            peak_torque_nmm: self.stats.peak_torque_nmm,
            peak_penetration_mm: self.stats.peak_penetration_mm,
            max_body_speed_mm_s: self.stats.max_body_speed_mm_s,
            final_depth_mm: depth,
            final_lateral_error_mm: lateral,
            jams: self.jams,
            searched: self.searches > 0 || self.wobbled_from.is_some(),
            peak_joint_speed_ratio: self.stats.peak_joint_speed_ratio,
            trace: self.trace,
        }
    }
}
