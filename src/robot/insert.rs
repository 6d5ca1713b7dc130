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
//!   force is left to follow) it runs a spiral search (0.3 mm pitch, 3 N press) out to
//!   [`CAPTURE_RADIUS_MM`]; when the peg dips into the hole's edge it moves towards the
//!   side that dropped, lightly, until the peg drops in upright. If [`MAX_SEARCHES`]
//!   searches do not get the peg past the mouth it gives up: "no hole found" on the top
//!   face, "refused" at the mouth (a radiused square turned by 90 degrees stops there).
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
//! of tilt and from (1, 1) mm upright. Not covered: a turn (yaw) error of 1 degree or
//! more in a chamferless hole (a 25 mm square turned by 1 degree is 25.4 mm wide, more
//! than the 25.1 mm hole, and the controller does not turn it before it has entered),
//! and yaw plus tilt plus 2 mm together on the chamfered radiused square (refused).

use super::arm::{self, Frame, Joints};
use super::cell::{ASSEMBLY_DT_S, AssemblyCell};
use super::error::{During, Result, RobotError};
use super::sensor::{ForceSensor, Wrench};
use super::{InsertReport, InsertRequest, TraceRow};
use crate::scene::Scene;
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
    /// The peg dipped into the hole's edge during the search, tilted towards the hole:
    /// move along `dir` (hole frame) with a light press until it drops in upright.
    Centre { dir: [f64; 2], moved_mm: f64 },
    /// Backing off by `left_mm` more, then inserting again.
    Retract { left_mm: f64 },
}

fn quat_to_frame(q: Quat, p: Vec3) -> Frame {
    let m = glam::Mat3::from_quat(q);
    let c = [m.x_axis, m.y_axis, m.z_axis];
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = f64::from(c[j][i]);
        }
    }
    Frame {
        r,
        p: [f64::from(p.x), f64::from(p.y), f64::from(p.z)],
    }
}

/// The tool frame (z down into the peg) of the gripper at compliance-centre pose `g`.
fn tool_frame(g: &Pose, peg_length_mm: f64) -> Frame {
    let tcp = g.transform_point(Vec3::new(
        0.0,
        0.0,
        (peg_length_mm - GRASP_BELOW_TOP_MM) as f32,
    ));
    quat_to_frame(
        g.rotation * Quat::from_rotation_x(std::f32::consts::PI),
        tcp,
    )
}

struct Stats {
    peak_force_n: [f64; 3],
    peak_torque_nmm: [f64; 3],
    peak_penetration_mm: f64,
    max_body_speed_mm_s: f64,
    peak_joint_speed_ratio: f64,
}

/// Runs one insertion (see the module documentation).
pub fn run(scene: &Scene, req: &InsertRequest) -> Result<InsertReport> {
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
    let mut cmd = Pose::from_parts(start, hole_rot);
    let mut cell = AssemblyCell::new(scene, block, peg_shape, cmd, grasp_error)?;
    let length = cell.peg_length_mm;
    let step_mm = 0.75 * length / NOMINAL_STEPS as f64;
    let target_depth = 0.75 * length - scene.block_geometry.clearance_mm.0;
    let mouth_depth = hole.chamfer_depth_mm + 1.0;

    let mut q: Joints = arm::inverse(&tool_frame(&cmd, length), &arm::home())
        .during("the handover pose above the hole is outside the arm's workspace")?;

    let mut sensor = ForceSensor::new(ChaCha8Rng::seed_from_u64(req.seed), 1.0);
    let mut tare = Wrench::default();
    let mut tare_sum = Wrench::default();
    let mut phase = Phase::Tare { cycles: 0 };
    let mut stats = Stats {
        peak_force_n: [0.0; 3],
        peak_torque_nmm: [0.0; 3],
        peak_penetration_mm: 0.0,
        max_body_speed_mm_s: 0.0,
        peak_joint_speed_ratio: 0.0,
    };
    let mut trace = Vec::new();
    let mut steps = 0usize;
    let mut depth_log: Vec<f64> = Vec::new();
    let mut jams = 0usize;
    let mut searches = 0usize;
    let mut t_s = 0.0f64;
    let mut v_prev = cell.peg_velocity().0;
    let mut accel = Vec3::ZERO;
    let dt = f64::from(cell.world.integration_parameters.dt);
    let tare_cycles = 8;

    let outcome: std::result::Result<(), String> = loop {
        // --- sense ---
        let tip = cell.peg_tip_mm();
        let local_tip = hole.to_local(tip);
        let depth = -f64::from(local_tip.z);
        let raw = sensor.read(&cell.world, cell.peg, cmd.translation, accel);
        let env = raw.minus(&tare);
        let inv = hole_rot.inverse();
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
        let tared = !matches!(phase, Phase::Tare { .. });
        if tared {
            for i in 0..3 {
                stats.peak_force_n[i] = stats.peak_force_n[i].max(f64::from(f_h[i]).abs());
                stats.peak_torque_nmm[i] = stats.peak_torque_nmm[i].max(f64::from(t_h[i]).abs());
            }
        }
        trace.push(TraceRow {
            t_s,
            pos_mm: [
                f64::from(local_tip.x),
                f64::from(local_tip.y),
                f64::from(local_tip.z),
            ],
            force_n: [f64::from(f_h.x), f64::from(f_h.y), f64::from(f_h.z)],
            torque_nmm: [f64::from(t_h.x), f64::from(t_h.y), f64::from(t_h.z)],
        });
        let fz = f64::from(f_h.z);
        let f_lat = [f64::from(f_h.x), f64::from(f_h.y)];

        // --- decide ---
        if t_s > TIME_CAP_S {
            break Err(format!(
                "time cap: {TIME_CAP_S} s passed at depth {depth:.2} mm without inserting"
            ));
        }
        // Done when 3/4 of the peg is in and it bottoms out on the floor (a peg that
        // reaches the depth without feeling the floor has missed the block).
        if tared && depth >= target_depth && fz >= CONTACT_FORCE_N {
            break Ok(());
        }
        if depth > hole.depth_mm + 1.0 {
            break Err(format!(
                "the peg went {depth:.1} mm below the block top, deeper than the hole: it \
                 missed the block"
            ));
        }
        let mut next = cmd;
        let mut down = 0.0f64;
        match phase {
            Phase::Tare { cycles } => {
                if cycles >= tare_cycles / 2 {
                    for i in 0..3 {
                        tare_sum.force_n[i] += raw.force_n[i];
                        tare_sum.torque_nmm[i] += raw.torque_nmm[i];
                    }
                }
                phase = if cycles + 1 >= tare_cycles {
                    let n = (tare_cycles - tare_cycles / 2) as f64;
                    for i in 0..3 {
                        tare.force_n[i] = tare_sum.force_n[i] / n;
                        tare.torque_nmm[i] = tare_sum.torque_nmm[i] / n;
                    }
                    Phase::Insert
                } else {
                    Phase::Tare { cycles: cycles + 1 }
                };
            }
            Phase::Insert => {
                // Turning to the sensed torque straightens a peg against the walls, but
                // near the mouth the torque comes from an edge under the peg's face and
                // would tilt it further: hold the orientation there.
                let turn = hole.chamfer_width_mm > 0.0 || depth > mouth_depth + 1.0;
                comply(
                    &mut next,
                    f_lat,
                    if turn { t_h } else { Vec3::ZERO },
                    hole_rot,
                );
                if fz < PRESS_FORCE_N {
                    down = step_mm;
                } else if fz > MAX_FORCE_N {
                    down = -0.05;
                }
                depth_log.push(depth);
                if stalled(&depth_log, fz) {
                    depth_log.clear();
                    if depth < mouth_depth {
                        // On the top face, or with the face resting on the edge where the
                        // chamfer meets the wall (no lateral force left to follow): search.
                        searches += 1;
                        if searches > MAX_SEARCHES {
                            break Err(stall_reason(depth, fz, f_lat));
                        }
                        let p = next.translation;
                        phase = Phase::Search {
                            centre: [f64::from(p.x), f64::from(p.y)],
                            theta: 0.0,
                            base_depth_mm: depth.max(0.0),
                        };
                    } else {
                        jams += 1;
                        if jams > MAX_JAMS {
                            break Err(format!(
                                "jammed at depth {depth:.2} mm ({fz:.1} N) after {MAX_JAMS} \
                                 recoveries"
                            ));
                        }
                        phase = Phase::Retract { left_mm: 1.0 };
                    }
                }
            }
            Phase::Search {
                centre,
                theta,
                base_depth_mm,
            } => {
                if depth > base_depth_mm + 0.3 && base_depth_mm >= 0.3 {
                    // Slipped past the edge at the bottom of the chamfer: the walls guide it.
                    phase = Phase::Insert;
                    depth_log.clear();
                } else if depth > base_depth_mm + 0.3 {
                    // The side that dropped is where the peg's top leans (wrist deflection).
                    let lean = hole_rot.inverse()
                        * (cell.peg_pose().rotation * Vec3::Z - next.rotation * Vec3::Z);
                    let l = f64::from(lean.x).hypot(f64::from(lean.y)).max(1e-9);
                    phase = Phase::Centre {
                        dir: [f64::from(lean.x) / l, f64::from(lean.y) / l],
                        moved_mm: 0.0,
                    };
                    depth_log.clear();
                } else {
                    // At the mouth the chamfer has already brought the peg within a
                    // fraction of a mm; a light press keeps its edge from digging in.
                    let at_mouth = base_depth_mm >= 0.3;
                    let (radius, press) = if at_mouth {
                        (MOUTH_SEARCH_RADIUS_MM, SEARCH_FORCE_N)
                    } else {
                        (CAPTURE_RADIUS_MM, SEARCH_FORCE_N)
                    };
                    let r = SPIRAL_PITCH_MM * theta / std::f64::consts::TAU;
                    if r > radius {
                        break Err(if !at_mouth {
                            format!(
                                "no hole found within the {CAPTURE_RADIUS_MM} mm search \
                                 radius (spiral, {SPIRAL_PITCH_MM} mm pitch)"
                            )
                        } else {
                            stall_reason(depth, fz, f_lat)
                        });
                    }
                    let ds = SPIRAL_SPEED_MM_S * CONTROL_PERIOD_S;
                    let theta = theta + ds / r.max(0.3);
                    let r = SPIRAL_PITCH_MM * theta / std::f64::consts::TAU;
                    next.translation.x = (centre[0] + r * theta.cos()) as f32;
                    next.translation.y = (centre[1] + r * theta.sin()) as f32;
                    if fz < press - 0.3 {
                        down = 0.05;
                    } else if fz > press + 0.7 {
                        down = -0.05;
                    }
                    phase = Phase::Search {
                        centre,
                        theta,
                        base_depth_mm,
                    };
                }
            }
            Phase::Centre { dir, moved_mm } => {
                let axis = cell.peg_pose().rotation * Vec3::Z;
                let tilt = f64::from(axis.z).clamp(-1.0, 1.0).acos();
                if depth > CENTRED_DEPTH_MM && tilt < CENTRED_TILT_RAD {
                    phase = Phase::Insert;
                    depth_log.clear();
                } else if moved_mm > CAPTURE_RADIUS_MM {
                    break Err(format!(
                        "lost the hole: the peg dipped into its edge but did not drop in                          after {moved_mm:.1} mm of centring"
                    ));
                } else {
                    let d = CENTRE_STEP_MM;
                    next.translation +=
                        hole_rot * Vec3::new((dir[0] * d) as f32, (dir[1] * d) as f32, 0.0);
                    if fz < CENTRE_FORCE_N - 0.5 {
                        down = 0.03;
                    } else if fz > CENTRE_FORCE_N + 1.0 {
                        down = -0.03;
                    }
                    phase = Phase::Centre {
                        dir,
                        moved_mm: moved_mm + d,
                    };
                }
            }
            Phase::Retract { left_mm } => {
                // A jam is a peg wedged askew: while backing off, turn the gripper so that
                // the peg's axis (the gripper's plus the wrist's measured deflection)
                // comes upright, a little per cycle.
                let axis = cell.peg_pose().rotation * Vec3::Z;
                let (ax, angle) = Quat::from_rotation_arc(axis, hole_rot * Vec3::Z).to_axis_angle();
                let turn = angle.min(RETRACT_TURN_RAD);
                if turn > 1e-5 {
                    next.rotation = (Quat::from_axis_angle(ax, turn) * next.rotation).normalize();
                }
                let up = 0.1f64.min(left_mm);
                down = -up;
                phase = if left_mm - up <= 1e-9 {
                    Phase::Insert
                } else {
                    Phase::Retract {
                        left_mm: left_mm - up,
                    }
                };
            }
        }
        if down > 0.0 {
            steps += 1;
        }
        next.translation.z -= down as f32;

        // --- the arm must follow ---
        let tool = tool_frame(&next, length);
        let q_next =
            arm::inverse(&tool, &q).during("the arm cannot follow the insertion motion")?;
        for j in 0..arm::JOINTS {
            let rate = (q_next[j] - q[j]).abs() / CONTROL_PERIOD_S;
            stats.peak_joint_speed_ratio = stats
                .peak_joint_speed_ratio
                .max(rate / arm::SPEED_DEG_S[j].to_radians());
        }
        q = q_next;

        // --- act: interpolate the command over the physics steps ---
        for k in 1..=SUBSTEPS {
            let s = k as f32 / SUBSTEPS as f32;
            let pose = Pose::from_parts(
                cmd.translation.lerp(next.translation, s),
                cmd.rotation.slerp(next.rotation, s),
            );
            cell.step(pose);
            let v = cell.peg_velocity().0;
            accel = (v - v_prev) / dt as f32;
            v_prev = v;
            stats.max_body_speed_mm_s = stats.max_body_speed_mm_s.max(f64::from(v.length()));
            stats.peak_penetration_mm = stats.peak_penetration_mm.max(cell.max_penetration_mm());
        }
        cmd = next;
        t_s += CONTROL_PERIOD_S;
    };

    let tip = hole.to_local(cell.peg_tip_mm());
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
    Ok(InsertReport {
        success,
        reason,
        ta_s: t_s,
        steps,
        peak_force_n: stats.peak_force_n,
        peak_torque_nmm: stats.peak_torque_nmm,
        peak_penetration_mm: stats.peak_penetration_mm,
        max_body_speed_mm_s: stats.max_body_speed_mm_s,
        final_depth_mm: depth,
        final_lateral_error_mm: lateral,
        jams,
        searched: searches > 0,
        peak_joint_speed_ratio: stats.peak_joint_speed_ratio,
        trace,
    })
}

/// Admittance: yield to the sensed lateral force and torque (hole frame).
fn comply(next: &mut Pose, f_lat: [f64; 2], torque: Vec3, hole_rot: Quat) {
    let clamp = |v: f64, m: f64| v.clamp(-m, m);
    let mut d = [0.0f64; 2];
    let mag = f_lat[0].hypot(f_lat[1]);
    if mag > LATERAL_DEADBAND_N {
        let scale = (mag - LATERAL_DEADBAND_N) / mag;
        for i in 0..2 {
            d[i] = clamp(LATERAL_GAIN_MM_N * f_lat[i] * scale, LATERAL_MAX_MM);
        }
    }
    next.translation += hole_rot * Vec3::new(d[0] as f32, d[1] as f32, 0.0);
    let t = [
        f64::from(torque.x),
        f64::from(torque.y),
        f64::from(torque.z),
    ];
    let tmag = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    if tmag > ANGULAR_DEADBAND_NMM {
        let scale = (tmag - ANGULAR_DEADBAND_NMM) / tmag;
        let w: Vec<f64> = t
            .iter()
            .map(|v| clamp(ANGULAR_GAIN_RAD_NMM * v * scale, ANGULAR_MAX_RAD))
            .collect();
        let axis = hole_rot * Vec3::new(w[0] as f32, w[1] as f32, w[2] as f32);
        next.rotation = (Quat::from_scaled_axis(axis) * next.rotation).normalize();
    }
}

/// Why the controller gives up on a peg that does not get past the mouth.
fn stall_reason(depth: f64, fz: f64, f_lat: [f64; 2]) -> String {
    if depth < 0.3 {
        format!(
            "no hole found: the peg rests on the block top (depth {depth:.2} mm, {fz:.1} N) \
             after {MAX_SEARCHES} spiral searches"
        )
    } else {
        format!(
            "refused: the peg does not pass the hole mouth (stalled at depth {depth:.2} mm, \
             {fz:.1} N axial, {:.1} N lateral, after a search); its shape or orientation \
             does not match the hole",
            f_lat[0].hypot(f_lat[1])
        )
    }
}

/// Whether the depth has not grown over the last [`STALL_CYCLES`] while pressing.
fn stalled(depths: &[f64], fz: f64) -> bool {
    if depths.len() <= STALL_CYCLES || fz < 0.8 * PRESS_FORCE_N {
        return false;
    }
    let recent = &depths[depths.len() - STALL_CYCLES..];
    let before = depths[depths.len() - STALL_CYCLES - 1];
    let best = recent.iter().cloned().fold(f64::MIN, f64::max);
    best - before < 0.05
}
