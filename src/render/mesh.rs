//! Triangle meshes of the cell in world coordinates (mm), rebuilt for every frame from
//! the scene (static parts) and a snapshot (pegs and blocks).

use crate::scene::Scene;
use crate::scene::parts::{Fit, P2, block_parts_of, outline_polygon};
use crate::scene::snapshot::{BodyKind, BodyPose, Snapshot};
use crate::scene::target::{PLATE_THICKNESS_MM, Target, TargetPattern};
use glam::{Quat, Vec3};

/// Material slots of the lit shader (indices into its material table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Material {
    /// The table top.
    Table = 0,
    /// The moving belt.
    Belt = 1,
    /// The fixed side rails of the conveyor.
    Rail = 2,
    /// The top and sides of a female block.
    Block = 3,
    /// The inside of a hole (walls, chamfer and floor).
    Hole = 4,
    /// Brushed aluminium pegs.
    Peg = 5,
    /// Calibration LEDs (emissive).
    Led = 6,
    /// A calibration target's light print (its plate).
    TargetLight = 7,
    /// A calibration target's dark print (squares or dots), drawn as polygons: a second
    /// target in one frame (the first is [`Material::TargetPrint`]).
    TargetDark = 8,
    /// The printed face of a frame's first calibration target: the lit shader reads its
    /// print from the frame's uniforms, each pixel's dark share exact over its square.
    TargetPrint = 9,
}

/// Number of material slots.
pub const MATERIAL_COUNT: usize = 10;

/// One vertex as the shaders read it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// World position, mm.
    pub position: [f32; 3],
    /// Unit normal (any side: meshes are drawn double-sided).
    pub normal: [f32; 3],
    /// Brushing direction of an anisotropic surface, in its plane.
    pub tangent: [f32; 3],
    /// Material slot.
    pub material: u32,
    /// The surface's velocity along world +x (the belt's direction) during the exposure,
    /// mm/s: what the motion pass smears it by.
    pub velocity_x_mm_s: f32,
}

/// Edges per full turn of round pegs and LEDs in the render mesh.
const RENDER_SECTORS: u32 = 96;

/// A growing triangle list.
#[derive(Default)]
pub struct Mesh {
    /// The triangles, three vertices each.
    pub vertices: Vec<Vertex>,
    /// The first vertex that casts shadows: the flat tops of the table, belt and rails
    /// before it only receive them, and leaving them out of the shadow pass saves
    /// rasterising the whole shadow map (the dominant cost on a CPU rasteriser).
    pub shadow_start: usize,
    /// The vertices of the printed target's face (`Material::TargetPrint`), which the lit
    /// pass draws with their own pipeline.
    pub print: Option<std::ops::Range<usize>>,
    /// The pegs' vertices (the one brushed material), which the lit pass draws with the
    /// pipeline that holds the anisotropic lobe; empty where the frame shows no peg.
    pub pegs: std::ops::Range<usize>,
    /// The casters one by one (each side of the scenery's boxes, each body), whose
    /// bounding boxes bound where their shadows fall (`render::gpu::shadowed`).
    pub caster_groups: Vec<std::ops::Range<usize>>,
    /// Where the surfaces before `shadow_start` can be seen, face by face.
    pub receiving_faces: Vec<ReceivingFace>,
}

/// A rectangle of a horizontal top that only receives shadows (the table's, the
/// conveyor's), where nothing of the scenery stands on it: what the camera can see of it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReceivingFace {
    /// The corner of least x and y, mm.
    pub lo_mm: [f32; 2],
    /// The corner of greatest x and y, mm.
    pub hi_mm: [f32; 2],
    /// Its height, mm.
    pub z_mm: f32,
}

impl Mesh {
    /// Gives the vertices from `start` on the velocity along +x `velocity_x_mm_s`.
    fn set_velocity(&mut self, start: usize, velocity_x_mm_s: f32) {
        for v in &mut self.vertices[start..] {
            v.velocity_x_mm_s = velocity_x_mm_s;
        }
    }

    fn tri_brushed(&mut self, p: [Vec3; 3], n: Vec3, t: Vec3, m: Material) {
        for q in p {
            self.vertices.push(Vertex {
                position: q.to_array(),
                normal: n.to_array(),
                tangent: t.to_array(),
                material: m as u32,
                velocity_x_mm_s: 0.0,
            });
        }
    }

    fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, n: Vec3, m: Material) {
        self.tri_brushed([a, b, c], n, n.any_orthonormal_vector(), m);
    }

    fn quad_brushed(&mut self, q: [Vec3; 4], t: Vec3, m: Material) {
        let [a, b, c, d] = q;
        let n = (b - a).cross(d - a).normalize_or_zero();
        self.tri_brushed([a, b, c], n, t, m);
        self.tri_brushed([a, c, d], n, t, m);
    }

    fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, m: Material) {
        let n = (b - a).cross(d - a).normalize_or_zero();
        self.tri(a, b, c, n, m);
        self.tri(a, c, d, n, m);
    }

    /// A convex polygon, fanned from its first vertex, brushed along `t`.
    fn fan_brushed(&mut self, pts: &[Vec3], n: Vec3, t: Vec3, m: Material) {
        for i in 1..pts.len().saturating_sub(1) {
            self.tri_brushed([pts[0], pts[i], pts[i + 1]], n, t, m);
        }
    }

    /// A convex polygon, fanned from its first vertex.
    fn fan(&mut self, pts: &[Vec3], n: Vec3, m: Material) {
        self.fan_brushed(pts, n, n.any_orthonormal_vector(), m);
    }

    /// An axis-aligned box (min and max corners), without its bottom face.
    /// The top face of an axis-aligned box (min and max corners).
    fn cuboid_top(&mut self, lo: Vec3, hi: Vec3, top: Material) {
        let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let (a, b) = (lo, hi);
        self.fan(
            &[
                c(a.x, a.y, b.z),
                c(b.x, a.y, b.z),
                c(b.x, b.y, b.z),
                c(a.x, b.y, b.z),
            ],
            Vec3::Z,
            top,
        );
    }

    /// The four side faces of an axis-aligned box.
    fn cuboid_sides(&mut self, lo: Vec3, hi: Vec3, sides: Material) {
        let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let (a, b) = (lo, hi);
        self.quad(
            c(a.x, a.y, a.z),
            c(b.x, a.y, a.z),
            c(b.x, a.y, b.z),
            c(a.x, a.y, b.z),
            sides,
        );
        self.quad(
            c(b.x, b.y, a.z),
            c(a.x, b.y, a.z),
            c(a.x, b.y, b.z),
            c(b.x, b.y, b.z),
            sides,
        );
        self.quad(
            c(a.x, b.y, a.z),
            c(a.x, a.y, a.z),
            c(a.x, a.y, b.z),
            c(a.x, b.y, b.z),
            sides,
        );
        self.quad(
            c(b.x, a.y, a.z),
            c(b.x, b.y, a.z),
            c(b.x, b.y, b.z),
            c(b.x, a.y, b.z),
            sides,
        );
    }
}

fn lift(p: P2, z: f64) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, z as f32)
}

/// The static scenery: table, conveyor and the LEDs of every zone.
pub fn static_mesh(scene: &Scene, mesh: &mut Mesh) {
    let t = &scene.table;
    let (hx, hy) = ((t.size_mm[0].0 / 2.0) as f32, (t.size_mm[1].0 / 2.0) as f32);
    let c = &scene.conveyor;
    let (cx, cy) = (c.centre_mm[0].0 as f32, c.centre_mm[1].0 as f32);
    let (hl, hw, rw, z) = (
        (c.length_mm.0 / 2.0) as f32,
        (c.belt_width_mm.0 / 2.0) as f32,
        c.rail_width_mm.0 as f32,
        c.height_mm.0 as f32,
    );
    let boxes = [
        (
            Vec3::new(-hx, -hy, -(t.thickness_mm.0 as f32)),
            Vec3::new(hx, hy, 0.0),
            Material::Table,
            Material::Table,
        ),
        (
            Vec3::new(cx - hl, cy - hw, 0.0),
            Vec3::new(cx + hl, cy + hw, z),
            Material::Belt,
            Material::Rail,
        ),
        (
            Vec3::new(cx - hl, cy - hw - rw, 0.0),
            Vec3::new(cx + hl, cy - hw, z),
            Material::Rail,
            Material::Rail,
        ),
        (
            Vec3::new(cx - hl, cy + hw, 0.0),
            Vec3::new(cx + hl, cy + hw + rw, z),
            Material::Rail,
            Material::Rail,
        ),
    ];
    // The table, lowest, last: drawn after the belt it is mostly hidden by.
    for (lo, hi, top, _) in boxes.iter().rev() {
        mesh.cuboid_top(*lo, *hi, *top);
    }
    // The conveyor's top (belt and rails), and the table's round it: inside the
    // conveyor's footprint the table is inside the conveyor's box, hidden by its top and
    // sides.
    let (table, conveyor) = (boxes[0], [boxes[2].0, boxes[3].1]);
    let face = |lo: Vec3, hi: Vec3| ReceivingFace {
        lo_mm: [lo.x, lo.y],
        hi_mm: [hi.x, hi.y],
        z_mm: hi.z,
    };
    mesh.receiving_faces.push(face(conveyor[0], conveyor[1]));
    let (t0, t1) = (table.0, table.1);
    let (c0, c1) = (conveyor[0].max(t0), conveyor[1].min(t1));
    let top = t1.z;
    for (lo, hi) in [
        (Vec3::new(t0.x, t0.y, top), Vec3::new(t1.x, c0.y, top)),
        (Vec3::new(t0.x, c1.y, top), Vec3::new(t1.x, t1.y, top)),
        (Vec3::new(t0.x, c0.y, top), Vec3::new(c0.x, c1.y, top)),
        (Vec3::new(c1.x, c0.y, top), Vec3::new(t1.x, c1.y, top)),
    ] {
        if lo.x < hi.x && lo.y < hi.y {
            mesh.receiving_faces.push(face(lo, hi));
        }
    }
    let r = scene.leds.diameter_mm.0 / 2.0;
    for zone in &scene.zones {
        for centre in scene.led_centres_mm(zone) {
            // A hair above the surface so that depth testing keeps the disc on top.
            let z = centre[2] + 0.05;
            let n = 48;
            let pts: Vec<Vec3> = (0..n)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / n as f64;
                    lift([centre[0] + r * a.cos(), centre[1] + r * a.sin()], z)
                })
                .collect();
            mesh.fan(&pts, Vec3::Z, Material::Led);
            let (lo, hi) = (
                lift([centre[0] - r, centre[1] - r], z),
                lift([centre[0] + r, centre[1] + r], z),
            );
            mesh.receiving_faces.push(face(lo, hi));
        }
    }
    mesh.shadow_start = mesh.vertices.len();
    for (lo, hi, _, sides) in boxes {
        let start = mesh.vertices.len();
        mesh.cuboid_sides(lo, hi, sides);
        // Side by side: a box's own top is above its sides' shadows, and one group
        // of the whole box would hold it.
        let quads = (start..mesh.vertices.len()).step_by(6);
        mesh.caster_groups.extend(quads.map(|q| q..q + 6));
    }
}

fn transform(pose: &BodyPose, p: Vec3) -> Vec3 {
    pose.position_mm + pose.rotation * p
}

/// A peg: a prism of its outline, in its body frame (origin at the centroid, mid-height).
fn peg_mesh(pose: &BodyPose, shape: &crate::shape::Shape, length_mm: f64, mesh: &mut Mesh) {
    let g = shape.centroid_mm();
    let outline = outline_polygon(shape, RENDER_SECTORS, Fit::Inscribed);
    let h = length_mm / 2.0;
    let local: Vec<(Vec3, Vec3)> = outline
        .iter()
        .map(|p| {
            let q = [p[0] - g[0], p[1] - g[1]];
            (lift(q, -h), lift(q, h))
        })
        .collect();
    let rot: Quat = pose.rotation;
    let top: Vec<Vec3> = local.iter().map(|(_, t)| transform(pose, *t)).collect();
    // End faces are brushed along the body x axis, the sides along the axis.
    mesh.fan_brushed(&top, rot * Vec3::Z, rot * Vec3::X, Material::Peg);
    let n = local.len();
    for i in 0..n {
        let (b0, t0) = local[i];
        let (b1, t1) = local[(i + 1) % n];
        mesh.quad_brushed(
            [
                transform(pose, b0),
                transform(pose, b1),
                transform(pose, t1),
                transform(pose, t0),
            ],
            rot * Vec3::Z,
            Material::Peg,
        );
    }
}

/// A female block with its hole, in its body frame (origin at the bottom-face centre).
fn block_mesh(
    scene: &Scene,
    pose: &BodyPose,
    hole: &crate::shape::Shape,
    chamfer: bool,
    mesh: &mut Mesh,
) {
    let parts = block_parts_of(&scene.block_geometry, hole, chamfer);
    let rot = pose.rotation;
    let w = |p: Vec3| transform(pose, p);
    for face in &parts.top_faces {
        let pts: Vec<Vec3> = face.iter().map(|p| w(lift(*p, parts.top_z_mm))).collect();
        mesh.fan(&pts, rot * Vec3::Z, Material::Block);
    }
    let s = parts.half_side_mm;
    let corners = [[-s, -s], [s, -s], [s, s], [-s, s]];
    for i in 0..4 {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        mesh.quad(
            w(lift(a, 0.0)),
            w(lift(b, 0.0)),
            w(lift(b, parts.top_z_mm)),
            w(lift(a, parts.top_z_mm)),
            Material::Block,
        );
    }
    let n = parts.hole.len();
    for i in 0..n {
        let j = (i + 1) % n;
        let (a, b) = (parts.hole[i], parts.hole[j]);
        mesh.quad(
            w(lift(a, parts.floor_z_mm)),
            w(lift(b, parts.floor_z_mm)),
            w(lift(b, parts.chamfer_z_mm)),
            w(lift(a, parts.chamfer_z_mm)),
            Material::Hole,
        );
        if chamfer {
            let (ma, mb) = (parts.mouth[i], parts.mouth[j]);
            mesh.quad(
                w(lift(a, parts.chamfer_z_mm)),
                w(lift(b, parts.chamfer_z_mm)),
                w(lift(mb, parts.top_z_mm)),
                w(lift(ma, parts.top_z_mm)),
                Material::Hole,
            );
        }
    }
    let floor: Vec<Vec3> = parts
        .hole
        .iter()
        .map(|p| w(lift(*p, parts.floor_z_mm)))
        .collect();
    mesh.fan(&floor, rot * Vec3::Z, Material::Hole);
}

/// Edges of a target's dot: a regular polygon whose area centroid is the dot's centre
/// exactly, and whose outline is within 0.05 % of the circle's radius.
const DOT_SECTORS: u32 = 96;

/// The calibration target whose print the lit shader computes (the frame's uniforms hold
/// one): the snapshot's first.
pub fn printed_target(snapshot: &Snapshot) -> Option<(&Target, &BodyPose)> {
    snapshot.bodies.iter().find_map(|b| match &b.kind {
        BodyKind::Target { target } => Some((target, b)),
        _ => None,
    })
}

/// A calibration target: its printed face in the target frame's plane z = 0 (its points'
/// plane) and its edges. The printed target's face is one quad whose print the lit shader
/// computes (`printed`); another's is the plate (light) a hair behind the dark print's
/// polygons, whose edges only the frame's MSAA samples smooth.
fn target_mesh(pose: &BodyPose, target: &Target, printed: bool, mesh: &mut Mesh) {
    let w = |x: f64, y: f64, z: f64| transform(pose, Vec3::new(x as f32, y as f32, z as f32));
    let face = pose.rotation * Vec3::NEG_Z;
    // A hair behind the print, so that depth testing keeps the print in front (as the
    // LEDs lie a hair above their surface).
    const HAIR_MM: f64 = 0.05;
    let [x0, y0, x1, y1] = target.plate_mm();
    let (face_z, face_material) = if printed {
        (0.0, Material::TargetPrint)
    } else {
        (HAIR_MM, Material::TargetLight)
    };
    let face_start = mesh.vertices.len();
    mesh.fan(
        &[
            w(x0, y0, face_z),
            w(x1, y0, face_z),
            w(x1, y1, face_z),
            w(x0, y1, face_z),
        ],
        face,
        face_material,
    );
    if printed {
        mesh.print = Some(face_start..mesh.vertices.len());
    }
    let t = PLATE_THICKNESS_MM;
    let corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    for i in 0..4 {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        mesh.quad(
            w(a[0], a[1], face_z),
            w(b[0], b[1], face_z),
            w(b[0], b[1], t),
            w(a[0], a[1], t),
            Material::TargetLight,
        );
    }
    if printed {
        return;
    }
    match target.pattern {
        TargetPattern::Checker => {
            for [sx0, sy0, sx1, sy1] in target.dark_squares_mm() {
                mesh.fan(
                    &[
                        w(sx0, sy0, 0.0),
                        w(sx1, sy0, 0.0),
                        w(sx1, sy1, 0.0),
                        w(sx0, sy1, 0.0),
                    ],
                    face,
                    Material::TargetDark,
                );
            }
        }
        TargetPattern::Circles => {
            let r = target.dot_diameter() / 2.0;
            for p in target.points_mm() {
                let pts: Vec<Vec3> = (0..DOT_SECTORS)
                    .map(|k| {
                        let a = k as f64 * std::f64::consts::TAU / DOT_SECTORS as f64;
                        w(p[0] + r * a.cos(), p[1] + r * a.sin(), 0.0)
                    })
                    .collect();
                mesh.fan(&pts, face, Material::TargetDark);
            }
        }
    }
}

/// The whole frame's geometry: the static scenery plus the snapshot's bodies.
///
/// Bodies farther than `keep_within_mm` (per axis, in x and y) from `centre_xy_mm` are
/// left out: the zone's view plus the reach of shadows into it.
pub fn frame_mesh(
    scene: &Scene,
    snapshot: &Snapshot,
    centre_xy_mm: [f64; 2],
    keep_within_mm: [f64; 2],
) -> Mesh {
    let mut mesh = Mesh::default();
    static_mesh(scene, &mut mesh);
    // The belt's top moves with the belt. It is uniform, so what its motion smears is the
    // shadows of the pegs riding it, which move with it.
    let belt = snapshot.belt_speed_mm_s as f32;
    for v in &mut mesh.vertices {
        if v.material == Material::Belt as u32 {
            v.velocity_x_mm_s = belt;
        }
    }
    let printed = snapshot
        .bodies
        .iter()
        .position(|b| matches!(b.kind, BodyKind::Target { .. }));
    // The pegs first, so that their vertices are one range for their own pipeline.
    let pegs_first = snapshot
        .bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| matches!(b.kind, BodyKind::Peg { .. }))
        .chain(
            snapshot
                .bodies
                .iter()
                .enumerate()
                .filter(|(_, b)| !matches!(b.kind, BodyKind::Peg { .. })),
        );
    mesh.pegs = mesh.vertices.len()..mesh.vertices.len();
    for (index, body) in pegs_first {
        let reach = match &body.kind {
            BodyKind::Peg { shape, length_mm } => shape.bounding_radius_mm() + length_mm,
            BodyKind::Block { .. } => {
                scene.block_geometry.side_mm.0 * std::f64::consts::FRAC_1_SQRT_2
            }
            BodyKind::Target { target } => {
                let [x0, y0, x1, y1] = target.plate_mm();
                (x1 - x0).hypot(y1 - y0)
            }
        };
        let p = body.position_mm;
        if (p.x as f64 - centre_xy_mm[0]).abs() > keep_within_mm[0] + reach
            || (p.y as f64 - centre_xy_mm[1]).abs() > keep_within_mm[1] + reach
        {
            continue;
        }
        let start = mesh.vertices.len();
        match &body.kind {
            BodyKind::Peg { shape, length_mm } => peg_mesh(body, shape, *length_mm, &mut mesh),
            BodyKind::Block { hole, chamfer } => block_mesh(scene, body, hole, *chamfer, &mut mesh),
            BodyKind::Target { target } => {
                target_mesh(body, target, printed == Some(index), &mut mesh)
            }
        }
        mesh.caster_groups.push(start..mesh.vertices.len());
        // Motion across the belt (a settling peg's few mm/s) is left out: the motion pass
        // smears along the belt only.
        mesh.set_velocity(start, body.velocity_mm_s.x);
        if matches!(body.kind, BodyKind::Peg { .. }) {
            mesh.pegs.end = mesh.vertices.len();
        }
    }
    mesh
}
