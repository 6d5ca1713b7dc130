//! An exact round hole: a female block with a cylindrical hole (and its 45-degree chamfer)
//! as one custom parry shape, and the contacts of a cylindrical peg against it computed
//! from the exact surfaces.
//!
//! Built from convex pieces, a round hole is a polygon: with 32 sectors its clearance
//! varies from 0.05 to 0.11 mm around the peg, and a peg inside it lies within contact
//! range of all 64 pieces at once, each a GJK query and a manifold per step; most of an
//! insertion's time went there. Here the block's surfaces are surfaces of revolution, so
//! the distance of any point to them is a distance in the meridian plane, to the
//! profile's segments (floor, wall, chamfer, top).
//!
//! Contacts come from two families of points, which between them cover every pair of
//! features that can touch:
//! - the peg's two rims, sampled, against the block's faces: the deepest point of a
//!   convex peg against a face is on a rim (the wall and the chamfer are concave seen
//!   from the hole, so along a line of the peg's side the depth is largest at its ends);
//! - the block's convex edges (wall to chamfer, chamfer to top, or wall to top without a
//!   chamfer), sampled, against the peg's exact surface: the rim on the edge, the side of
//!   a tilted peg against the mouth, a face resting on the edge.
//!
//! A rim point whose nearest block feature is one of those edges is left to the second
//! family, so a contact is not counted twice. Of each run of neighbouring samples in
//! contact range, the deepest and every [`SPREAD`]-th one from it become contacts, each
//! with its own exact normal.
//!
//! The block's outer side faces are no contact feature (a peg never reaches them from
//! the hole); points beyond the block square are free space.

use glam::{Vec2, Vec3};
use rapier3d::parry::bounding_volume::{Aabb, BoundingSphere};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::parry::math::{Pose, Real};
use rapier3d::parry::query::details::{NormalConstraints, ShapeCastOptions};
use rapier3d::parry::query::{
    ClosestPoints, Contact, ContactManifold, ContactManifoldsWorkspace, NonlinearRigidMotion,
    PersistentQueryDispatcher, PointProjection, PointQuery, QueryDispatcher, Ray, RayCast,
    RayIntersection, ShapeCastHit, ShapeDistance, ShapeIntersection, TrackedContact, Unsupported,
};
use rapier3d::parry::shape::{Cylinder, FeatureId, PackedFeatureId, Shape, ShapeType, TypedShape};
use std::any::Any;

/// The feature id of the block's outer faces (its profile's faces are 0 to 3).
const OUTER_FACE: u32 = 100;

/// Samples around a rim or an edge.
pub const SAMPLES: usize = 64;
/// Of a run of samples in contact range, every this many from the deepest is a contact.
pub const SPREAD: usize = 8;

/// A female block with a round hole, in its own frame: the hole's axis is the z axis,
/// the block's bottom face is at z = 0, and the block is the square
/// `|x|, |y| <= half_side_mm`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundHole {
    /// Radius of the hole below the chamfer (peg radius plus half the clearance), mm.
    pub radius_mm: f32,
    /// Height of the hole's floor, mm.
    pub floor_z_mm: f32,
    /// Height where the chamfer meets the wall (the top without a chamfer), mm.
    pub chamfer_z_mm: f32,
    /// Height of the block top, mm.
    pub top_z_mm: f32,
    /// Radius of the chamfer's mouth at the top (the hole's radius without one), mm.
    pub mouth_radius_mm: f32,
    /// Half the side of the block square, mm.
    pub half_side_mm: f32,
}

/// The profile feature nearest a point of the meridian plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Feature {
    /// The inside of segment i (floor, wall, chamfer, top).
    Face(usize),
    /// Profile vertex i (between segments i - 1 and i).
    Vertex(usize),
}

/// A point's place relative to the block, in the meridian plane.
#[derive(Clone, Copy, Debug)]
struct ProfilePoint {
    /// Signed distance to the block's surface: positive in free space, mm.
    dist_mm: f32,
    /// The nearest surface point (radius, height), mm.
    nearest: Vec2,
    /// The unit normal there, out of the block (radius, height).
    normal: Vec2,
    feature: Feature,
}

impl RoundHole {
    /// The profile in the meridian plane (radius, height): vertices from the axis on the
    /// floor out to the start of the top face, which runs on to infinity.
    fn profile(&self) -> ([Vec2; 4], usize) {
        let (r, zf, zc, zt) = (
            self.radius_mm,
            self.floor_z_mm,
            self.chamfer_z_mm,
            self.top_z_mm,
        );
        let mut v = [
            Vec2::new(0.0, zf),
            Vec2::new(r, zf),
            Vec2::new(r, zc),
            Vec2::ZERO,
        ];
        if zt > zc {
            v[3] = Vec2::new(self.mouth_radius_mm, zt);
            (v, 4)
        } else {
            (v, 3)
        }
    }

    /// Whether profile vertex i is a convex edge of the block (a feature of its own).
    fn is_convex_vertex(&self, i: usize) -> bool {
        i >= 2
    }

    /// The unit normals (out of the block) of the faces on either side of convex vertex i.
    fn vertex_cone(&self, i: usize) -> (Vec2, Vec2) {
        let (v, n) = self.profile();
        let normal_of = |s: usize| segment_normal(&v, n, s);
        (normal_of(i - 1), normal_of(i))
    }

    /// Whether a point of the meridian plane lies inside the block.
    fn inside(&self, q: Vec2) -> bool {
        let (rho, z) = (q.x, q.y);
        if z > self.top_z_mm || z < 0.0 {
            return false;
        }
        if z <= self.floor_z_mm {
            return true;
        }
        let wall = if z <= self.chamfer_z_mm {
            self.radius_mm
        } else {
            let rise = (z - self.chamfer_z_mm) / (self.top_z_mm - self.chamfer_z_mm);
            self.radius_mm + rise * (self.mouth_radius_mm - self.radius_mm)
        };
        rho >= wall
    }

    /// Signed distance and nearest feature of a meridian-plane point (radius, height).
    fn locate(&self, q: Vec2) -> ProfilePoint {
        let (v, n) = self.profile();
        let mut best = (f32::INFINITY, Vec2::ZERO, Feature::Face(0));
        for s in 0..n {
            let a = v[s];
            let (p, t, last) = if s + 1 < n {
                let ab = v[s + 1] - a;
                let t = ((q - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                (a + t * ab, t, false)
            } else {
                let t = (q.x - a.x).max(0.0);
                (Vec2::new(a.x + t, a.y), t, true)
            };
            let d = (q - p).length_squared();
            if d < best.0 {
                let feature = if t <= 0.0 && s > 0 {
                    Feature::Vertex(s)
                } else if t >= 1.0 && !last {
                    Feature::Vertex(s + 1)
                } else {
                    Feature::Face(s)
                };
                best = (d, p, feature);
            }
        }
        let (d2, nearest, feature) = best;
        let inside = self.inside(q);
        let d = d2.sqrt();
        let away = q - nearest;
        let normal = if d > 1e-6 {
            if inside { -away / d } else { away / d }
        } else {
            match feature {
                Feature::Face(s) => segment_normal(&v, n, s),
                Feature::Vertex(i) => {
                    (segment_normal(&v, n, i - 1) + segment_normal(&v, n, i)).normalize()
                }
            }
        };
        ProfilePoint {
            dist_mm: if inside { -d } else { d },
            nearest,
            normal,
            feature,
        }
    }

    /// Whether a point lies over the block square.
    fn over_block(&self, p: Vec3) -> bool {
        p.x.abs() <= self.half_side_mm && p.y.abs() <= self.half_side_mm
    }

    /// The nearest point of the block's surface to `p` and whether `p` is inside it.
    fn project(&self, p: Vec3) -> (Vec3, bool, FeatureId) {
        let h = self.half_side_mm;
        if !self.over_block(p) || p.z < 0.0 {
            let c = Vec3::new(
                p.x.clamp(-h, h),
                p.y.clamp(-h, h),
                p.z.clamp(0.0, self.top_z_mm),
            );
            return (c, false, FeatureId::Face(OUTER_FACE));
        }
        let (rho, radial) = meridian(p);
        let at = self.locate(Vec2::new(rho, p.z));
        let on_profile = radial * at.nearest.x + Vec3::Z * at.nearest.y;
        let fid = match at.feature {
            Feature::Face(s) => FeatureId::Face(s as u32),
            Feature::Vertex(i) => FeatureId::Edge(i as u32),
        };
        if at.dist_mm >= 0.0 {
            return (on_profile, false, fid);
        }
        // Inside: the outer faces may be nearer than the hole's surfaces.
        let outer = [
            (h - p.x, Vec3::new(h, p.y, p.z)),
            (h + p.x, Vec3::new(-h, p.y, p.z)),
            (h - p.y, Vec3::new(p.x, h, p.z)),
            (h + p.y, Vec3::new(p.x, -h, p.z)),
            (p.z, Vec3::new(p.x, p.y, 0.0)),
        ];
        let (_, q) =
            outer.into_iter().fold(
                (-at.dist_mm, on_profile),
                |b, o| if o.0 < b.0 { o } else { b },
            );
        let fid = if q == on_profile {
            fid
        } else {
            FeatureId::Face(OUTER_FACE)
        };
        (q, true, fid)
    }

    /// The block's volume, mm^3.
    fn volume_mm3(&self) -> f32 {
        let side = 2.0 * self.half_side_mm;
        let (r, m) = (self.radius_mm, self.mouth_radius_mm);
        let wall = std::f32::consts::PI * r * r * (self.chamfer_z_mm - self.floor_z_mm);
        let c = self.top_z_mm - self.chamfer_z_mm;
        let cone = std::f32::consts::PI * c / 3.0 * (r * r + r * m + m * m);
        side * side * self.top_z_mm - wall - cone
    }
}

/// The unit normal (out of the block) of profile segment s.
fn segment_normal(v: &[Vec2; 4], n: usize, s: usize) -> Vec2 {
    if s + 1 >= n {
        return Vec2::Y;
    }
    let d = (v[s + 1] - v[s]).normalize();
    // The profile runs with the block on its right: free space is on the left.
    Vec2::new(-d.y, d.x)
}

/// A point's distance from the z axis and the unit radial direction through it.
fn meridian(p: Vec3) -> (f32, Vec3) {
    let rho = p.x.hypot(p.y);
    let radial = if rho > 1e-9 {
        Vec3::new(p.x / rho, p.y / rho, 0.0)
    } else {
        Vec3::X
    };
    (rho, radial)
}

/// The nearest point of a parry cylinder (axis y) to `p` (its frame), the signed
/// distance, the outward normal there, and the feature (0 side, 1 top, 2 bottom).
fn cylinder_nearest(c: &Cylinder, p: Vec3) -> (Vec3, f32, Vec3, u32) {
    let (r, hh) = (c.radius, c.half_height);
    let rho = p.x.hypot(p.z);
    let radial = if rho > 1e-9 {
        Vec3::new(p.x / rho, 0.0, p.z / rho)
    } else {
        Vec3::X
    };
    let sy = if p.y >= 0.0 { 1.0 } else { -1.0 };
    let cap = if p.y >= 0.0 { 1 } else { 2 };
    let (dr, dy) = (rho - r, p.y.abs() - hh);
    if dr > 0.0 && dy > 0.0 {
        let rim = radial * r + Vec3::Y * (sy * hh);
        let d = (p - rim).length();
        (rim, d, (p - rim) / d.max(1e-12), cap)
    } else if dr > dy {
        (radial * r + Vec3::Y * p.y, dr, radial, 0)
    } else {
        (Vec3::new(p.x, sy * hh, p.z), dy, Vec3::Y * sy, cap)
    }
}

/// One contact in the hole's frame (points in each shape's own frame).
#[derive(Clone, Copy, Debug)]
struct HoleContact {
    on_hole: Vec3,
    on_peg: Vec3,
    /// Unit normal out of the block, in the hole's frame.
    normal: Vec3,
    dist_mm: f32,
    hole_feature: PackedFeatureId,
    peg_feature: PackedFeatureId,
}

/// The contacts of `peg` (at `peg_pose` in the hole's frame) with `hole` within
/// `prediction` mm, in order.
fn hole_contacts(
    hole: &RoundHole,
    peg: &Cylinder,
    peg_pose: &Pose,
    prediction: f32,
) -> Vec<HoleContact> {
    let mut out = Vec::new();
    let ring = |k: usize| {
        let a = std::f32::consts::TAU * k as f32 / SAMPLES as f32;
        (a.cos(), a.sin())
    };
    // The peg's rims against the block's faces.
    for (cap, y) in [(0u32, -peg.half_height), (1u32, peg.half_height)] {
        let mut run: [Option<HoleContact>; SAMPLES] = [None; SAMPLES];
        let mut face_of = [usize::MAX; SAMPLES];
        for (k, slot) in run.iter_mut().enumerate() {
            let (c, s) = ring(k);
            let local = Vec3::new(peg.radius * c, y, peg.radius * s);
            let p = peg_pose.transform_point(local);
            if !hole.over_block(p) || p.z < 0.0 {
                continue;
            }
            let (rho, radial) = meridian(p);
            let at = hole.locate(Vec2::new(rho, p.z));
            // A point in free space nearest a convex edge is the edge family's.
            let face = match at.feature {
                Feature::Face(s) => s,
                // The floor's corner counts as a face of its own (ids past the faces').
                Feature::Vertex(i) if at.dist_mm < 0.0 || !hole.is_convex_vertex(i) => 10 + i,
                Feature::Vertex(_) => continue,
            };
            if at.dist_mm >= prediction {
                continue;
            }
            face_of[k] = face;
            *slot = Some(HoleContact {
                on_hole: radial * at.nearest.x + Vec3::Z * at.nearest.y,
                on_peg: local,
                normal: radial * at.normal.x + Vec3::Z * at.normal.y,
                dist_mm: at.dist_mm,
                hole_feature: PackedFeatureId::face(face as u32),
                peg_feature: PackedFeatureId::vertex(cap * SAMPLES as u32 + k as u32),
            });
        }
        pick_runs(&run, &face_of, &mut out);
    }
    // The block's convex edges against the peg.
    let (v, n) = hole.profile();
    let to_peg = peg_pose.inverse();
    for vertex in (0..n).filter(|&i| hole.is_convex_vertex(i)) {
        let (na, nb) = hole.vertex_cone(vertex);
        let edge = v[vertex];
        let mut run: [Option<HoleContact>; SAMPLES] = [None; SAMPLES];
        let same = [0usize; SAMPLES];
        for (k, slot) in run.iter_mut().enumerate() {
            let (c, s) = ring(k);
            let radial = Vec3::new(c, s, 0.0);
            let e = radial * edge.x + Vec3::Z * edge.y;
            let (nearest, d, peg_normal, feature) =
                cylinder_nearest(peg, to_peg.transform_point(e));
            if d >= prediction {
                continue;
            }
            let normal = -(peg_pose.rotation * peg_normal);
            // Only where the edge itself is the block's nearest feature: the normal lies in
            // the edge's cone of normals, between those of its two faces.
            let tangential = normal.dot(Vec3::new(-s, c, 0.0));
            let m = Vec2::new(normal.dot(radial), normal.z);
            let turn = na.perp_dot(nb).signum();
            let in_cone = tangential.abs() < 0.3
                && turn * na.perp_dot(m) >= -0.05
                && turn * m.perp_dot(nb) >= -0.05
                && m.dot(na + nb) > 0.0;
            if !in_cone {
                continue;
            }
            *slot = Some(HoleContact {
                on_hole: e,
                on_peg: nearest,
                normal,
                dist_mm: d,
                hole_feature: PackedFeatureId::edge((vertex * SAMPLES + k) as u32),
                peg_feature: PackedFeatureId::face(feature),
            });
        }
        pick_runs(&run, &same, &mut out);
    }
    out
}

/// Of each run of neighbouring samples (round the ring) in contact range on the same
/// face, keeps the deepest and every [`SPREAD`]-th one from it.
fn pick_runs(
    run: &[Option<HoleContact>; SAMPLES],
    face: &[usize; SAMPLES],
    out: &mut Vec<HoleContact>,
) {
    let linked = |a: usize, b: usize| run[a].is_some() && run[b].is_some() && face[a] == face[b];
    // Start where a run begins (or anywhere if the whole ring is one run).
    let start = (0..SAMPLES)
        .find(|&k| run[k].is_some() && !linked((k + SAMPLES - 1) % SAMPLES, k))
        .unwrap_or(0);
    let mut k = 0;
    while k < SAMPLES {
        let first = (start + k) % SAMPLES;
        if run[first].is_none() {
            k += 1;
            continue;
        }
        let mut len = 1;
        while len < SAMPLES && linked((first + len - 1) % SAMPLES, (first + len) % SAMPLES) {
            len += 1;
        }
        let idx = |j: usize| (first + j) % SAMPLES;
        let deepest = (0..len)
            .min_by(|&a, &b| {
                let (da, db) = (run[idx(a)].unwrap().dist_mm, run[idx(b)].unwrap().dist_mm);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        for j in 0..len {
            if (j + SAMPLES - deepest).is_multiple_of(SPREAD) {
                out.extend(run[idx(j)]);
            }
        }
        k += len;
    }
}

impl PointQuery for RoundHole {
    fn project_local_point(&self, pt: Vec3, solid: bool) -> PointProjection {
        let (q, inside, _) = self.project(pt);
        if inside && solid {
            PointProjection::new(true, pt)
        } else {
            PointProjection::new(inside, q)
        }
    }

    fn project_local_point_and_get_feature(&self, pt: Vec3) -> (PointProjection, FeatureId) {
        let (q, inside, fid) = self.project(pt);
        (PointProjection::new(inside, q), fid)
    }
}

impl RayCast for RoundHole {
    /// Sphere tracing on the exact distance to the block.
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        solid: bool,
    ) -> Option<RayIntersection> {
        let dir_len = ray.dir.length();
        if dir_len <= 0.0 {
            return None;
        }
        let mut t = 0.0f32;
        let (_, inside0, _) = self.project(ray.origin);
        if inside0 && solid {
            return Some(RayIntersection::new(0.0, Vec3::ZERO, FeatureId::Unknown));
        }
        for _ in 0..256 {
            let p = ray.origin + ray.dir * t;
            let (q, inside, fid) = self.project(p);
            let d = (q - p).length();
            if d < 1e-4 || inside != inside0 {
                let n = if inside0 { p - q } else { q - p };
                let normal = if n.length() > 1e-9 {
                    -n.normalize()
                } else {
                    -ray.dir / dir_len
                };
                return (t <= max_time_of_impact).then(|| RayIntersection::new(t, normal, fid));
            }
            t += d.max(1e-4) / dir_len;
            if t > max_time_of_impact {
                return None;
            }
        }
        None
    }
}

impl Shape for RoundHole {
    fn compute_local_aabb(&self) -> Aabb {
        let h = self.half_side_mm;
        Aabb::new(Vec3::new(-h, -h, 0.0), Vec3::new(h, h, self.top_z_mm))
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        let aabb = self.compute_local_aabb();
        BoundingSphere::new(aabb.center(), aabb.half_extents().length())
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(*self)
    }

    fn scale_dyn(&self, _scale: Vec3, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        None
    }

    /// The block's mass at its centre, with the inertia of a solid box of that mass (a
    /// round-hole block is only ever fixed).
    fn mass_properties(&self, density: Real) -> MassProperties {
        let mass = density * self.volume_mm3();
        let (s, t) = (2.0 * self.half_side_mm, self.top_z_mm);
        let ixx = mass * (s * s + t * t) / 12.0;
        MassProperties::new(
            Vec3::new(0.0, 0.0, t / 2.0),
            mass,
            Vec3::new(ixx, ixx, mass * s * s / 6.0),
        )
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.half_side_mm - self.mouth_radius_mm
    }

    fn ccd_angular_thickness(&self) -> Real {
        std::f32::consts::FRAC_PI_2
    }
}

/// The narrow-phase dispatcher for round holes: cylinder-against-[`RoundHole`] contact
/// manifolds; everything else is left to the next dispatcher of the chain.
#[derive(Clone, Copy, Debug, Default)]
pub struct RoundHoleDispatcher;

impl RoundHoleDispatcher {
    /// The hole and the peg of a pair, and whether the hole is the second shape.
    fn pair<'a>(
        g1: &'a dyn Shape,
        g2: &'a dyn Shape,
    ) -> Option<(&'a RoundHole, &'a Cylinder, bool)> {
        let hole = |g: &'a dyn Shape| (g as &dyn Any).downcast_ref::<RoundHole>();
        if let (Some(h), Some(c)) = (hole(g1), g2.as_cylinder()) {
            Some((h, c, false))
        } else if let (Some(h), Some(c)) = (hole(g2), g1.as_cylinder()) {
            Some((h, c, true))
        } else {
            None
        }
    }
}

impl QueryDispatcher for RoundHoleDispatcher {
    fn intersection_test(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
    ) -> Result<ShapeIntersection, Unsupported> {
        Err(Unsupported)
    }

    fn distance(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
    ) -> Result<ShapeDistance, Unsupported> {
        Err(Unsupported)
    }

    /// The deepest contact of a cylinder and a round hole.
    fn contact(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
    ) -> Result<Option<Contact>, Unsupported> {
        let (hole, peg, flipped) = Self::pair(g1, g2).ok_or(Unsupported)?;
        let peg_pose = if flipped { pos12.inverse() } else { *pos12 };
        let deepest = hole_contacts(hole, peg, &peg_pose, prediction)
            .into_iter()
            .min_by(|a, b| a.dist_mm.total_cmp(&b.dist_mm));
        Ok(deepest.map(|c| {
            let n_peg = peg_pose.rotation.inverse() * -c.normal;
            if flipped {
                Contact::new(c.on_peg, c.on_hole, n_peg, c.normal, c.dist_mm)
            } else {
                Contact::new(c.on_hole, c.on_peg, c.normal, n_peg, c.dist_mm)
            }
        }))
    }

    fn closest_points(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Real,
    ) -> Result<ClosestPoints, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes(
        &self,
        _: &Pose,
        _: Vec3,
        _: &dyn Shape,
        _: &dyn Shape,
        _: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes_nonlinear(
        &self,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: Real,
        _: Real,
        _: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }
}

impl<ManifoldData, ContactData> PersistentQueryDispatcher<ManifoldData, ContactData>
    for RoundHoleDispatcher
where
    ManifoldData: Default + Clone,
    ContactData: Default + Copy,
{
    /// One single-point manifold per contact, each with its exact normal; the solver's
    /// warm start carries over through the contacts' feature ids.
    fn contact_manifolds(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold<ManifoldData, ContactData>>,
        _workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        let (hole, peg, flipped) = Self::pair(g1, g2).ok_or(Unsupported)?;
        let peg_pose = if flipped { pos12.inverse() } else { *pos12 };
        let contacts = hole_contacts(hole, peg, &peg_pose, prediction);
        let old: Vec<TrackedContact<ContactData>> = manifolds
            .iter()
            .flat_map(|m| m.points.iter().copied())
            .collect();
        manifolds.truncate(contacts.len());
        while manifolds.len() < contacts.len() {
            manifolds.push(ContactManifold::with_data(0, 0, ManifoldData::default()));
        }
        for (m, c) in manifolds.iter_mut().zip(&contacts) {
            let n_peg = peg_pose.rotation.inverse() * -c.normal;
            let point = TrackedContact::flipped(
                c.on_hole,
                c.on_peg,
                c.hole_feature,
                c.peg_feature,
                c.dist_mm,
                flipped,
            );
            m.points.clear();
            m.points.push(point);
            (m.local_n1, m.local_n2) = if flipped {
                (n_peg, c.normal)
            } else {
                (c.normal, n_peg)
            };
            m.subshape1 = 0;
            m.subshape2 = 0;
            m.subshape_poses = None;
            m.match_contacts(&old);
        }
        Ok(())
    }

    fn contact_manifold_convex_convex(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Option<&dyn NormalConstraints>,
        _: Option<&dyn NormalConstraints>,
        _: Real,
        _: &mut ContactManifold<ManifoldData, ContactData>,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }
}

/// A rapier narrow phase that knows round holes besides every shape rapier knows.
pub fn narrow_phase() -> rapier3d::geometry::NarrowPhase {
    rapier3d::geometry::NarrowPhase::with_query_dispatcher(QueryDispatcher::chain(
        RoundHoleDispatcher,
        rapier3d::parry::query::DefaultQueryDispatcher,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use rapier3d::parry::query::DefaultQueryDispatcher;

    fn hole() -> RoundHole {
        RoundHole {
            radius_mm: 12.55,
            floor_z_mm: 10.0,
            chamfer_z_mm: 45.0,
            top_z_mm: 50.0,
            mouth_radius_mm: 17.55,
            half_side_mm: 40.0,
        }
    }

    #[test]
    fn signed_distance_of_profile_points() {
        let h = hole();
        // On the axis above the floor: 5 mm of free space down to the floor... and 12.55
        // to the wall: the floor is nearer.
        let at = h.locate(Vec2::new(0.0, 15.0));
        assert!((at.dist_mm - 5.0).abs() < 1e-5, "{at:?}");
        // Inside the wall by 0.1 mm.
        let at = h.locate(Vec2::new(12.65, 30.0));
        assert!(
            (at.dist_mm + 0.1).abs() < 1e-4 && at.feature == Feature::Face(1),
            "{at:?}"
        );
        // Over the chamfer, on its normal.
        let on = Vec2::new(12.55 + 2.0, 47.0);
        let n = Vec2::new(-1.0, 1.0).normalize();
        let at = h.locate(on + 0.3 * n);
        assert!(
            (at.dist_mm - 0.3).abs() < 1e-4 && at.feature == Feature::Face(2),
            "{at:?}"
        );
        // Above the top face.
        let at = h.locate(Vec2::new(30.0, 50.7));
        assert!(
            (at.dist_mm - 0.7).abs() < 1e-4 && at.feature == Feature::Face(3),
            "{at:?}"
        );
        // Beyond the mouth edge, up and out of the cone of normals: the edge is nearest.
        let at = h.locate(Vec2::new(17.55 - 0.1, 50.5));
        assert_eq!(at.feature, Feature::Vertex(3), "{at:?}");
    }

    fn upright_peg_at(x: f32, y: f32, bottom_z: f32) -> (Cylinder, Pose) {
        let peg = Cylinder::new(20.0, 12.5);
        let pose = Pose::from_parts(
            Vec3::new(x, y, bottom_z + 20.0),
            Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
        );
        (peg, pose)
    }

    #[test]
    fn centred_peg_is_out_of_a_small_contact_range_and_touches_at_its_clearance() {
        let h = hole();
        let (peg, pose) = upright_peg_at(0.0, 0.0, 20.0);
        assert!(hole_contacts(&h, &peg, &pose, 0.02).is_empty());
        let c = hole_contacts(&h, &peg, &pose, 0.06);
        assert!(!c.is_empty());
        for c in &c {
            assert!((c.dist_mm - 0.05).abs() < 1e-3, "{c:?}");
            assert!(c.normal.z.abs() < 1e-4, "a wall contact: {c:?}");
        }
    }

    #[test]
    fn peg_pushed_into_the_wall_reports_the_depth_along_the_push() {
        let h = hole();
        let (peg, pose) = upright_peg_at(0.08, 0.0, 20.0);
        let c = hole_contacts(&h, &peg, &pose, 0.02);
        let deepest = c
            .iter()
            .min_by(|a, b| a.dist_mm.total_cmp(&b.dist_mm))
            .unwrap();
        assert!((deepest.dist_mm + 0.03).abs() < 1e-3, "{deepest:?}");
        assert!(
            (deepest.normal - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-3,
            "{deepest:?}"
        );
    }

    #[test]
    fn peg_on_the_floor_stands_on_spread_rim_contacts() {
        let h = hole();
        let (peg, pose) = upright_peg_at(0.0, 0.0, 10.0 - 0.01);
        let c = hole_contacts(&h, &peg, &pose, 0.02);
        let floor: Vec<_> = c.iter().filter(|c| c.normal.z > 0.99).collect();
        assert_eq!(floor.len(), SAMPLES / SPREAD, "{c:?}");
        for c in floor {
            assert!((c.dist_mm + 0.01).abs() < 1e-4);
        }
    }

    #[test]
    fn peg_face_on_the_mouth_edge_of_a_chamferless_hole() {
        let mut h = hole();
        h.chamfer_z_mm = h.top_z_mm;
        h.mouth_radius_mm = h.radius_mm;
        // Offset by 3 mm, resting 0.005 mm into the top face.
        let (peg, pose) = upright_peg_at(3.0, 0.0, 50.0 - 0.005);
        let c = hole_contacts(&h, &peg, &pose, 0.02);
        assert!(!c.is_empty());
        // All are upward contacts on the top face or the edge under the peg's face.
        for c in &c {
            assert!(c.normal.z > 0.99, "{c:?}");
            assert!((c.dist_mm + 0.005).abs() < 1e-4, "{c:?}");
        }
        let on_edge = c
            .iter()
            .filter(|c| c.hole_feature != PackedFeatureId::face(2));
        assert!(
            on_edge.count() > 0,
            "the edge under the face takes part: {c:?}"
        );
        assert!(
            c.iter().any(|c| c.hole_feature == PackedFeatureId::face(2)),
            "so does the top face under the rim: {c:?}"
        );
    }

    #[test]
    fn contact_agrees_with_parry_against_a_polygonal_stand_in() {
        // The block surfaces as parry cuboids: a peg above the top face, far from the mouth.
        let h = hole();
        let (peg, pose) = upright_peg_at(25.0, 0.0, 50.3);
        let ours = hole_contacts(&h, &peg, &pose, 1.0);
        let deepest = ours
            .iter()
            .min_by(|a, b| a.dist_mm.total_cmp(&b.dist_mm))
            .unwrap();
        let top = rapier3d::parry::shape::Cuboid::new(Vec3::new(40.0, 40.0, 25.0));
        let top_pose = Pose::from_translation(Vec3::new(0.0, 0.0, 25.0));
        let d = DefaultQueryDispatcher
            .distance(&top_pose.inv_mul(&pose), &top, &peg)
            .unwrap()
            .distance;
        assert!(
            (deepest.dist_mm - d).abs() < 1e-4,
            "{} vs parry {d}",
            deepest.dist_mm
        );
    }
}
