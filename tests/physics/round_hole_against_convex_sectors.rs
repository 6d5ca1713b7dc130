//! Guards the exact round hole (`twin::physics::round_hole`), which replaced the 64
//! convex sectors of the round block in the insertion cell: its deepest contact with a
//! cylindrical peg must agree with parry's exact contact queries against the same block
//! cut into 256 convex sectors (a polygon within 0.001 mm of the circle), for pegs in the
//! hole, against its wall, tilted, on the chamfer, on the top face and over the mouth.

use glam::{Quat, Vec3};
use rapier3d::parry::math::Pose;
use rapier3d::parry::query::{self, QueryDispatcher};
use rapier3d::parry::shape::{ConvexPolyhedron, Cylinder};
use twin::physics::round_hole::{RoundHole, RoundHoleDispatcher};
use twin::scene::Scene;
use twin::scene::parts::block_parts_of;
use twin::shape::{Class, Shape};

const PEG_RADIUS_MM: f32 = 12.5;
const PEG_HALF_LENGTH_MM: f32 = 20.0;
const PREDICTION_MM: f32 = 2.0;

struct Block {
    exact: RoundHole,
    sectors: Vec<ConvexPolyhedron>,
}

fn block(chamfer: bool) -> Block {
    let scene = Scene::default();
    let mut g = scene.block_geometry.clone();
    g.round_sectors = 256;
    let hole = Shape::new(Class::Circle, 2.0 * 12.55);
    let parts = block_parts_of(&g, &hole, chamfer);
    let sectors = parts
        .pieces
        .iter()
        .map(|p| {
            let pts: Vec<Vec3> = p
                .iter()
                .map(|q| Vec3::new(q[0] as f32, q[1] as f32, q[2] as f32))
                .collect();
            ConvexPolyhedron::from_convex_hull(&pts).expect("a convex piece")
        })
        .collect();
    let exact = RoundHole {
        radius_mm: 12.55,
        floor_z_mm: parts.floor_z_mm as f32,
        chamfer_z_mm: parts.chamfer_z_mm as f32,
        top_z_mm: parts.top_z_mm as f32,
        mouth_radius_mm: 12.55
            + if chamfer {
                g.chamfer_width_mm.0 as f32
            } else {
                0.0
            },
        half_side_mm: parts.half_side_mm as f32,
    };
    Block { exact, sectors }
}

/// The upright-or-tilted peg with its bottom face's centre at `tip` (the block frame).
fn peg_pose(tip: Vec3, tilt_deg: f32) -> Pose {
    let tilt = Quat::from_rotation_y(tilt_deg.to_radians());
    let axis = tilt * Vec3::Z;
    // parry cylinders run along y.
    let upright = tilt * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    Pose::from_parts(tip + axis * PEG_HALF_LENGTH_MM, upright)
}

/// The signed distance of the deepest contact, ours and parry's (None: none within range).
fn deepest(b: &Block, pose: &Pose) -> (Option<f32>, Option<f32>) {
    let peg = Cylinder::new(PEG_HALF_LENGTH_MM, PEG_RADIUS_MM);
    let ours = RoundHoleDispatcher
        .contact(pose, &b.exact, &peg, PREDICTION_MM)
        .expect("a cylinder against a round hole is supported")
        .map(|c| c.dist);
    let theirs = b
        .sectors
        .iter()
        .filter_map(|s| {
            query::contact(&Pose::IDENTITY, s, pose, &peg, PREDICTION_MM)
                .expect("convex pairs are supported")
                .map(|c| c.dist)
        })
        .min_by(f32::total_cmp);
    (ours, theirs)
}

fn check(chamfer: bool, lateral_mm: f32, tip_z_mm: f32, tilt_deg: f32, what: &str) -> f32 {
    let b = block(chamfer);
    let pose = peg_pose(Vec3::new(lateral_mm, 0.0, tip_z_mm), tilt_deg);
    let (ours, theirs) = deepest(&b, &pose);
    let (Some(ours), Some(theirs)) = (ours, theirs) else {
        panic!("{what}: ours {ours:?}, parry's {theirs:?}");
    };
    assert!(
        (ours - theirs).abs() < 3e-3,
        "{what}: ours {ours:.4} mm, parry's {theirs:.4} mm"
    );
    ours
}

#[test]
fn deepest_contact_matches_parry_on_a_fine_convex_decomposition() {
    let b = block(true);
    let (top, chamfer_z) = (b.exact.top_z_mm, b.exact.chamfer_z_mm);
    let deep = top - 15.0;
    // Inside the hole: the clearance, touching, and 0.03 mm into the wall.
    let d = check(true, 0.0, deep, 0.0, "centred");
    assert!((d - 0.05).abs() < 3e-3, "centred: {d}");
    check(true, 0.05, deep, 0.0, "touching the wall");
    let d = check(true, 0.08, deep, 0.0, "into the wall");
    assert!((d + 0.03).abs() < 3e-3, "into the wall: {d}");
    // Tilted in the hole (the two-point contact of a jam).
    check(true, 0.0, deep, 0.2, "tilted 0.2 degrees");
    check(true, 0.3, deep, 1.0, "tilted 1 degree, 0.3 mm off");
    // The rim on the chamfer, and above the top face beside the mouth.
    check(true, 3.0, chamfer_z + 1.5, 0.0, "on the chamfer");
    check(true, 3.0, chamfer_z + 1.5, 2.0, "on the chamfer, tilted");
    check(false, 4.0, top + 0.01, 0.0, "above the top face");
    check(false, 4.0, top - 0.005, 1.0, "into the top face, tilted");
    // Over the mouth edge of a chamferless hole: the face on the edge.
    check(false, 0.2, top + 0.01, 0.0, "face over the mouth edge");
    check(false, 0.2, top - 0.3, 0.0, "just inside the mouth");
}

#[test]
fn a_peg_out_of_range_has_no_contact() {
    let b = block(true);
    let pose = peg_pose(Vec3::new(0.0, 0.0, b.exact.top_z_mm + 5.0), 0.0);
    let (ours, theirs) = deepest(&b, &pose);
    assert_eq!((ours, theirs), (None, None));
}
