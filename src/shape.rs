//! The canonical shapes of the Primitive Knowledge Base (chapter 6.2), as exact geometry.
//!
//! Every stage that needs to know what a circle, a square or a radiused square *is* asks
//! this module: the frame generator rasterises them, the vision stage derives its prototype
//! boundary object functions from them, the scene builds pegs and holes from them.
//!
//! A shape lives in its own frame, in millimetres: the centre of its bounding square at the
//! origin, edges along the axes, and (for the radiused square) the rounded corner at the
//! (+x, +y) corner. That is the pose `orientation_deg = 0` of
//! `docs/frames-and-poses.md`. Poses refer to the *area centroid*, which for the
//! radiused square lies off the origin (see [`Shape::centroid_mm`]).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// The three part classes of the cell, named as the spec names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// A round peg: no orientation.
    Circle,
    /// A square peg: orientation modulo 90 degrees.
    Square,
    /// A square peg with one corner rounded to half the side: orientation over 360 degrees.
    RadiusedSquare,
}

impl Class {
    /// All classes, in ID order.
    pub const ALL: [Class; 3] = [Class::Circle, Class::Square, Class::RadiusedSquare];

    /// The spec's name of the class (`circle`, `square`, `radiused_square`).
    pub fn name(self) -> &'static str {
        match self {
            Class::Circle => "circle",
            Class::Square => "square",
            Class::RadiusedSquare => "radiused_square",
        }
    }

    /// Table 1's letter for the class, also the vision protocol's TYPE: `S` square, `R`
    /// radiused square, `C` circle.
    pub fn letter(self) -> char {
        match self {
            Class::Square => 'S',
            Class::RadiusedSquare => 'R',
            Class::Circle => 'C',
        }
    }

    /// The class a Table 1 letter (or protocol TYPE) names: `S`, `R`, `C`.
    pub fn from_letter(letter: &str) -> Option<Class> {
        match letter {
            "S" => Some(Class::Square),
            "R" => Some(Class::RadiusedSquare),
            "C" => Some(Class::Circle),
            _ => None,
        }
    }

    /// The ID code of the CFD&POSE vector (chapter 6.3.8): 1, 2, 3.
    pub fn id(self) -> u8 {
        match self {
            Class::Circle => 1,
            Class::Square => 2,
            Class::RadiusedSquare => 3,
        }
    }

    /// The period of the class's orientation in degrees, `None` for the circle.
    pub fn symmetry_deg(self) -> Option<f64> {
        match self {
            Class::Circle => None,
            Class::Square => Some(90.0),
            Class::RadiusedSquare => Some(360.0),
        }
    }

    /// Reduces an angle to the class's orientation range: [0, 90) for a square,
    /// [0, 360) for a radiused square, `None` for a circle.
    pub fn reduce_orientation_deg(self, angle_deg: f64) -> Option<f64> {
        self.symmetry_deg().map(|period| {
            let a = angle_deg.rem_euclid(period);
            // rem_euclid can return `period` itself for tiny negative inputs.
            if a >= period { 0.0 } else { a }
        })
    }

    /// The signed angular error `measured - truth` on the class's symmetry, in (-P/2, P/2];
    /// `None` for a circle.
    pub fn orientation_error_deg(self, measured_deg: f64, truth_deg: f64) -> Option<f64> {
        self.symmetry_deg().map(|period| {
            let d = (measured_deg - truth_deg).rem_euclid(period);
            if d > period / 2.0 { d - period } else { d }
        })
    }
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Class {
    type Err = String;

    /// Parses the spec's names; `radiused-square` (the CLI's spelling) is accepted too.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "circle" => Ok(Class::Circle),
            "square" => Ok(Class::Square),
            "radiused_square" | "radiused-square" => Ok(Class::RadiusedSquare),
            other => Err(format!(
                "unknown class `{other}` (expected circle, square or radiused_square)"
            )),
        }
    }
}

/// One canonical shape at one size: the cross-section of a peg, or of its hole.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// What the shape is.
    pub class: Class,
    /// The diameter of a circle, the side of a (radiused) square, in mm.
    pub size_mm: f64,
}

impl Shape {
    /// A shape of the given class and size (diameter or side, mm).
    pub fn new(class: Class, size_mm: f64) -> Self {
        Shape { class, size_mm }
    }

    /// The radius of the rounded corner in mm: half the side for the radiused square
    /// (chapter 6: 12.5 mm on a 25 mm peg), zero for the square.
    pub fn corner_radius_mm(&self) -> f64 {
        match self.class {
            Class::RadiusedSquare => self.size_mm / 2.0,
            _ => 0.0,
        }
    }

    /// Signed distance from `p` (shape frame, mm) to the outline: negative inside.
    pub fn signed_distance_mm(&self, p: [f64; 2]) -> f64 {
        let h = self.size_mm / 2.0;
        match self.class {
            Class::Circle => (p[0] * p[0] + p[1] * p[1]).sqrt() - h,
            Class::Square | Class::RadiusedSquare => {
                // A box whose (+x, +y) quadrant has a rounded corner: the rounded-box
                // distance with a per-quadrant radius.
                let r = if p[0] > 0.0 && p[1] > 0.0 {
                    self.corner_radius_mm()
                } else {
                    0.0
                };
                let dx = p[0].abs() - (h - r);
                let dy = p[1].abs() - (h - r);
                let outside = (dx.max(0.0).powi(2) + dy.max(0.0).powi(2)).sqrt();
                outside + dx.max(dy).min(0.0) - r
            }
        }
    }

    /// Whether `p` (shape frame, mm) lies inside the shape.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.signed_distance_mm(p) < 0.0
    }

    /// The area of the cross-section in mm².
    pub fn area_mm2(&self) -> f64 {
        let s = self.size_mm;
        match self.class {
            Class::Circle => PI * s * s / 4.0,
            Class::Square => s * s,
            Class::RadiusedSquare => {
                let r = self.corner_radius_mm();
                s * s - r * r + PI * r * r / 4.0
            }
        }
    }

    /// The area centroid in the shape frame, mm. The origin for the circle and the square;
    /// for the radiused square it moves away from the rounded corner along the diagonal.
    pub fn centroid_mm(&self) -> [f64; 2] {
        match self.class {
            Class::Circle | Class::Square => [0.0, 0.0],
            Class::RadiusedSquare => {
                let h = self.size_mm / 2.0;
                let r = self.corner_radius_mm();
                // Full square, less the r x r corner square, plus the quarter disc.
                let corner_square = -r * r * (h - r / 2.0);
                let quarter_disc = PI * r * r / 4.0 * (h - r + 4.0 * r / (3.0 * PI));
                let c = (corner_square + quarter_disc) / self.area_mm2();
                [c, c]
            }
        }
    }

    /// The radius of a disc that contains the whole shape about its centroid, mm.
    pub fn bounding_radius_mm(&self) -> f64 {
        let g = self.centroid_mm();
        let h = self.size_mm / 2.0;
        ((h + g[0].abs()).powi(2) + (h + g[1].abs()).powi(2)).sqrt()
    }

    /// Distance in mm from the area centroid to the outline along the direction
    /// `angle_rad` (shape frame, from +x towards +y): the exact boundary object function
    /// of chapter 6.3.7 for this shape.
    pub fn radius_at_mm(&self, angle_rad: f64) -> f64 {
        let g = self.centroid_mm();
        let (s, c) = angle_rad.sin_cos();
        // The shapes are convex, so the ray from the centroid crosses the outline once.
        let (mut inside, mut outside) = (0.0, self.bounding_radius_mm() * 1.01);
        for _ in 0..60 {
            let mid = 0.5 * (inside + outside);
            if self.contains([g[0] + mid * c, g[1] + mid * s]) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        0.5 * (inside + outside)
    }

    /// The outline as a polygon in the shape frame, counter-clockwise: the exact corners
    /// of the squares, and `arc_points` segments on each quarter of the circle or of the
    /// rounded corner (the vertices lie on the curve, so the polygon is slightly inside).
    pub fn outline_mm(&self, arc_points: usize) -> Vec<[f64; 2]> {
        let h = self.size_mm / 2.0;
        let n = arc_points.max(1);
        let arc = |centre: [f64; 2], r: f64, from_rad: f64, quarters: usize| {
            (0..=quarters * n).map(move |k| {
                let a = from_rad + k as f64 * (PI / 2.0) / n as f64;
                [centre[0] + r * a.cos(), centre[1] + r * a.sin()]
            })
        };
        match self.class {
            Class::Circle => {
                let mut pts: Vec<[f64; 2]> = arc([0.0, 0.0], h, 0.0, 4).collect();
                pts.pop(); // the full turn ends where it began
                pts
            }
            Class::Square => vec![[h, -h], [h, h], [-h, h], [-h, -h]],
            Class::RadiusedSquare => {
                let r = self.corner_radius_mm();
                let mut pts = vec![[h, -h]];
                pts.extend(arc([h - r, h - r], r, 0.0, 1));
                pts.extend([[-h, h], [-h, -h]]);
                pts.dedup();
                pts
            }
        }
    }

    /// The direction (shape frame, radians) from the centroid towards the corner that
    /// the vision stage starts its boundary object function at: the rounded corner of
    /// the radiused square, the (+x, +y) corner of a square, +45 degrees for a circle.
    pub fn canonical_start_rad(&self) -> f64 {
        PI / 4.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outline_polygon_has_the_area_and_centroid_of_the_shape() {
        for class in Class::ALL {
            let shape = Shape::new(class, 25.0);
            let pts = shape.outline_mm(32);
            // Shoelace area and centroid of the polygon.
            let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
            for i in 0..pts.len() {
                let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
                let cross = p[0] * q[1] - q[0] * p[1];
                a += cross / 2.0;
                cx += (p[0] + q[0]) * cross / 6.0;
                cy += (p[1] + q[1]) * cross / 6.0;
            }
            assert!(a > 0.0, "{class:?}: counter-clockwise");
            assert!(
                (a - shape.area_mm2()).abs() / shape.area_mm2() < 1e-3,
                "{class:?} {a}"
            );
            let g = shape.centroid_mm();
            assert!(
                (cx / a - g[0]).abs() < 0.02 && (cy / a - g[1]).abs() < 0.02,
                "{class:?}"
            );
            for p in &pts {
                assert!(shape.signed_distance_mm(*p).abs() < 1e-9, "{class:?} {p:?}");
            }
        }
    }

    fn numeric_area_and_centroid(shape: &Shape) -> (f64, [f64; 2]) {
        let n = 1000;
        let h = shape.size_mm / 2.0;
        let step = 2.0 * h / n as f64;
        let (mut a, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let p = [-h + (i as f64 + 0.5) * step, -h + (j as f64 + 0.5) * step];
                if shape.contains(p) {
                    a += 1.0;
                    sx += p[0];
                    sy += p[1];
                }
            }
        }
        (a * step * step, [sx / a, sy / a])
    }

    #[test]
    fn analytic_area_and_centroid_match_numeric_integration() {
        for class in Class::ALL {
            let shape = Shape::new(class, 25.0);
            let (area, centroid) = numeric_area_and_centroid(&shape);
            assert!(
                (area - shape.area_mm2()).abs() / area < 1e-3,
                "{class} area"
            );
            let g = shape.centroid_mm();
            assert!(
                (centroid[0] - g[0]).abs() < 0.01,
                "{class} cx {centroid:?} {g:?}"
            );
            assert!((centroid[1] - g[1]).abs() < 0.01, "{class} cy");
        }
    }

    #[test]
    fn radiused_square_centroid_moves_away_from_the_rounded_corner() {
        let g = Shape::new(Class::RadiusedSquare, 25.0).centroid_mm();
        assert!(g[0] < -0.5 && g[0] > -0.6, "{g:?}");
        assert_eq!(g[0], g[1]);
    }

    #[test]
    fn radius_at_matches_known_distances() {
        let circle = Shape::new(Class::Circle, 25.0);
        assert!((circle.radius_at_mm(1.234) - 12.5).abs() < 1e-9);
        let square = Shape::new(Class::Square, 25.0);
        assert!((square.radius_at_mm(0.0) - 12.5).abs() < 1e-9);
        assert!((square.radius_at_mm(PI / 4.0) - 12.5 * 2f64.sqrt()).abs() < 1e-9);
        // The rounded corner is nearer the centroid than any sharp corner.
        let rs = Shape::new(Class::RadiusedSquare, 25.0);
        let rounded = rs.radius_at_mm(PI / 4.0);
        for k in 1..4 {
            assert!(rs.radius_at_mm(PI / 4.0 + k as f64 * PI / 2.0) > rounded + 3.0);
        }
    }

    #[test]
    fn orientation_reduction_and_error_follow_the_class_symmetry() {
        assert_eq!(Class::Square.reduce_orientation_deg(95.0), Some(5.0));
        assert_eq!(Class::Square.reduce_orientation_deg(-1.0), Some(89.0));
        assert_eq!(
            Class::RadiusedSquare.reduce_orientation_deg(-10.0),
            Some(350.0)
        );
        assert_eq!(Class::Circle.reduce_orientation_deg(10.0), None);
        assert_eq!(Class::Square.orientation_error_deg(89.5, 0.5), Some(-1.0));
        assert_eq!(
            Class::RadiusedSquare.orientation_error_deg(1.0, 359.0),
            Some(2.0)
        );
        assert_eq!(
            Class::RadiusedSquare.orientation_error_deg(90.0, 0.0),
            Some(90.0)
        );
    }

    #[test]
    fn class_names_round_trip() {
        for class in Class::ALL {
            assert_eq!(class.name().parse::<Class>(), Ok(class));
        }
        assert!("hexagon".parse::<Class>().is_err());
    }
}
