//! A calibration target: a flat plate printed with a checkerboard or an asymmetric grid of
//! dots, in OpenCV's conventions (the object points of `calibrateCamera`, in the order of
//! `findChessboardCorners` and `findCirclesGrid`), so that its points mean the same here,
//! in the renderer and in OpenCV.
//!
//! The target frame is OpenCV's object frame: x along a row of points, y down the rows,
//! z into the plate. The printed face is the plane z = 0 and faces -z; the plate lies
//! behind it (z > 0), so that a camera looking at the face sees x right and y down.

use serde::{Deserialize, Serialize};

/// What is printed on the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetPattern {
    /// An asymmetric grid of dark dots on a light plate (OpenCV's
    /// `CALIB_CB_ASYMMETRIC_GRID`): `cols` dots a row, every other row shifted by a pitch.
    Circles,
    /// A checkerboard; `rows` x `cols` counts its inner corners.
    Checker,
}

impl TargetPattern {
    /// The word the scene file and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            TargetPattern::Circles => "circles",
            TargetPattern::Checker => "checker",
        }
    }
}

/// The `[target]` section of a scene: the target's geometry and print.
///
/// Defaults (`Target::default_for`) are sized for the cell's view, 200 x 150 mm on the
/// belt at 3.2 px/mm, so that a target tilted by 35 degrees stays in the frame.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Checkerboard or dot grid.
    pub pattern: TargetPattern,
    /// Rows of points: inner corners down the board, or rows of dots (OpenCV's pattern
    /// height). Range 3-40 (`scene::ranges`).
    pub rows: u32,
    /// Points a row: inner corners along the board, or dots a row (OpenCV's pattern
    /// width). Range 2-40.
    pub cols: u32,
    /// A square's side, or OpenCV's `squareSize` of a dot grid (half the distance between
    /// two dots of a row, the distance between two rows), mm. Range 1-200 (a printed
    /// sheet to a metre-wide board).
    pub pitch_mm: f64,
    /// A dot's diameter, mm (dot grids only); 0.8 pitch when absent, as OpenCV's
    /// `acircles_pattern.png` prints them. Range 0-200.
    #[serde(default)]
    pub dot_diameter_mm: Option<f64>,
    /// The light border round the points, from the outermost point to the plate's edge,
    /// mm; two pitches when absent (a checker's outer squares and one more). Range 0-500.
    #[serde(default)]
    pub margin_mm: Option<f64>,
    /// The light print's reflectance: 0.8 for a laser print on white paper (ISO 2470
    /// brightness papers reflect 0.8-0.9). Range 0-1.
    #[serde(default = "light_albedo")]
    pub light_albedo: f64,
    /// The dark print's reflectance: 0.05 for toner black. Range 0-1.
    #[serde(default = "dark_albedo")]
    pub dark_albedo: f64,
}

fn light_albedo() -> f64 {
    0.8
}

fn dark_albedo() -> f64 {
    0.05
}

/// A printed plate's thickness behind its face, mm (a print on 3 mm aluminium
/// composite, as calibration boards are sold).
pub const PLATE_THICKNESS_MM: f64 = 3.0;

impl Target {
    /// The default target of `pattern`: a 9 x 6 checker (OpenCV's sample board) of 12 mm
    /// squares, or a 4 x 11 dot grid (OpenCV's `acircles_pattern`) of pitch 8.5 mm: about
    /// half the view at the belt, so that tilted views reach the frame's corners.
    pub fn default_for(pattern: TargetPattern) -> Target {
        let (rows, cols, pitch_mm) = match pattern {
            TargetPattern::Checker => (6, 9, 12.0),
            TargetPattern::Circles => (11, 4, 8.5),
        };
        Target {
            pattern,
            rows,
            cols,
            pitch_mm,
            dot_diameter_mm: None,
            margin_mm: None,
            light_albedo: light_albedo(),
            dark_albedo: dark_albedo(),
        }
    }

    /// The number of points.
    pub fn point_count(&self) -> usize {
        self.rows as usize * self.cols as usize
    }

    /// Each point's lattice coordinates `(a, b)` in pitches, in OpenCV's order: row by row,
    /// `(j, i)` on a checker, `(2j + i mod 2, i)` on a dot grid.
    pub fn lattice(&self) -> Vec<[i64; 2]> {
        let mut out = Vec::with_capacity(self.point_count());
        for i in 0..self.rows as i64 {
            for j in 0..self.cols as i64 {
                out.push(match self.pattern {
                    TargetPattern::Checker => [j, i],
                    TargetPattern::Circles => [2 * j + i % 2, i],
                });
            }
        }
        out
    }

    /// The points in the target frame (z = 0), mm, in OpenCV's order: the object points
    /// `calibrateCamera` takes.
    pub fn points_mm(&self) -> Vec<[f64; 3]> {
        self.lattice()
            .into_iter()
            .map(|[a, b]| [a as f64 * self.pitch_mm, b as f64 * self.pitch_mm, 0.0])
            .collect()
    }

    /// The dot diameter, mm.
    pub fn dot_diameter(&self) -> f64 {
        self.dot_diameter_mm.unwrap_or(0.8 * self.pitch_mm)
    }

    /// The border from the outermost points to the plate's edge, mm.
    pub fn margin(&self) -> f64 {
        self.margin_mm.unwrap_or(2.0 * self.pitch_mm)
    }

    /// The points' extent in the target frame: `[x_max, y_max]`, mm (the minimum is 0).
    pub fn extent_mm(&self) -> [f64; 2] {
        let w = match self.pattern {
            TargetPattern::Checker => self.cols.saturating_sub(1) as f64,
            TargetPattern::Circles => (2 * self.cols.saturating_sub(1) + 1) as f64,
        };
        [
            w * self.pitch_mm,
            self.rows.saturating_sub(1) as f64 * self.pitch_mm,
        ]
    }

    /// The plate's corners in the target frame's plane, `[x_min, y_min, x_max, y_max]`, mm.
    pub fn plate_mm(&self) -> [f64; 4] {
        let m = self.margin();
        let [w, h] = self.extent_mm();
        [-m, -m, w + m, h + m]
    }

    /// The dark squares of a checker, each `[x0, y0, x1, y1]` in mm: the square before
    /// inner corner 0 (diagonally) is dark, and so every square whose two indices sum
    /// to an even number. Empty for a dot grid.
    pub fn dark_squares_mm(&self) -> Vec<[f64; 4]> {
        if self.pattern != TargetPattern::Checker {
            return Vec::new();
        }
        let p = self.pitch_mm;
        let mut out = Vec::new();
        for b in 0..=self.rows as i64 {
            for a in 0..=self.cols as i64 {
                if (a + b) % 2 == 0 {
                    let (x0, y0) = ((a - 1) as f64 * p, (b - 1) as f64 * p);
                    out.push([x0, y0, x0 + p, y0 + p]);
                }
            }
        }
        out
    }

    /// The checks the scene loader and the command line make: a grid of at least 2 x 3
    /// points whose dots do not touch, or a message saying what is wrong.
    pub fn check(&self) -> Result<(), String> {
        if !(2..=40).contains(&self.rows)
            || !(2..=40).contains(&self.cols)
            || self.point_count() < 6
        {
            return Err(format!(
                "a {} x {} grid: expected 2 to 40 points a side and at least 6 points",
                self.rows, self.cols
            ));
        }
        if !(self.pitch_mm.is_finite() && self.pitch_mm > 0.0) {
            return Err(format!("pitch_mm {}: expected > 0", self.pitch_mm));
        }
        // Neighbouring dots lie sqrt(2) pitches apart.
        let d = self.dot_diameter();
        if self.pattern == TargetPattern::Circles
            && !(d > 0.0 && d < std::f64::consts::SQRT_2 * self.pitch_mm)
        {
            return Err(format!(
                "dot_diameter_mm {d}: the dots must be > 0 and not touch (< {:.3} mm)",
                std::f64::consts::SQRT_2 * self.pitch_mm
            ));
        }
        if !(self.margin().is_finite() && self.margin() >= 0.0) {
            return Err(format!("margin_mm {}: expected >= 0", self.margin()));
        }
        for a in [self.light_albedo, self.dark_albedo] {
            if !(0.0..=1.0).contains(&a) {
                return Err(format!("albedo {a}: expected 0 to 1"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_follow_opencv_object_point_order() {
        let t = Target::default_for(TargetPattern::Circles);
        let p = t.points_mm();
        assert_eq!(p.len(), 44);
        // OpenCV's samples: ((2j + i % 2) s, i s, 0).
        assert_eq!(p[1], [17.0, 0.0, 0.0]);
        assert_eq!(p[4], [8.5, 8.5, 0.0]);
        let c = Target::default_for(TargetPattern::Checker);
        let q = c.points_mm();
        assert_eq!(q.len(), 54);
        assert_eq!(q[9], [0.0, 12.0, 0.0]);
        assert_eq!(c.dark_squares_mm().len(), 35);
    }
}
