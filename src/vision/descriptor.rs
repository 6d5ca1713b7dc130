//! Steps 6.3.8-9: the CFD&POSE descriptor vector, 185 values: the 180 normalised BOF
//! samples, then Xc, Yc, phi, Z and ID.

use super::bof::BOF_LEN;
use crate::shape::Class;

/// The CFD&POSE vector of one piece.
#[derive(Clone, Debug, PartialEq)]
pub struct CfdPose {
    /// D1..D180: the normalised boundary object function, from the orientation on.
    pub bof: [f64; BOF_LEN],
    /// Xc: centroid x in the zone frame, mm (`None` without a zone frame).
    pub xc_mm: Option<f64>,
    /// Yc: centroid y in the zone frame, mm (`None` without a zone frame).
    pub yc_mm: Option<f64>,
    /// phi: the orientation reduced on the class's symmetry, degrees (0 for a circle,
    /// which has none: the vector needs a number).
    pub phi_deg: f64,
    /// Z: the part's height, mm.
    pub z_mm: f64,
    /// ID: the class code (1 circle, 2 square, 3 radiused square), 0 before classification.
    pub id: u8,
}

impl CfdPose {
    /// The length of the vector (6.3.9).
    pub const LEN: usize = BOF_LEN + 5;

    /// Assembles the vector; `class` is `None` before classification.
    pub fn new(
        bof: [f64; BOF_LEN],
        centroid_mm: Option<[f64; 2]>,
        phi_deg: f64,
        z_mm: f64,
        class: Option<Class>,
    ) -> Self {
        CfdPose {
            bof,
            xc_mm: centroid_mm.map(|c| c[0]),
            yc_mm: centroid_mm.map(|c| c[1]),
            phi_deg,
            z_mm,
            id: class.map_or(0, Class::id),
        }
    }

    /// The 185 values in the chapter's order; Xc and Yc are `None` without a zone frame.
    pub fn values(&self) -> Vec<Option<f64>> {
        let mut v: Vec<Option<f64>> = self.bof.iter().map(|&d| Some(d)).collect();
        v.extend([
            self.xc_mm,
            self.yc_mm,
            Some(self.phi_deg),
            Some(self.z_mm),
            Some(self.id as f64),
        ]);
        v
    }
}
