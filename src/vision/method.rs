//! Which centroid and orientation the pipeline uses: the twin's refined estimates, or
//! the chapter's own (6.3.5-6), so that the chapter's cell can be run as it was. This is
//! the one place that decides; every step before (threshold, search) and after (BOF,
//! descriptor, classification) is the same for both.
//!
//! The chapter's cell took the centroid of eq. (1), the mean of the binarised piece's
//! pixel indices (6.3.5), for the parts and for the two LEDs that make the zone frame,
//! and the orientation from the longest line between two boundary pixels that passes
//! through that centroid (6.3.6, eqs. 2-3). The twin refines all three: sub-pixel edges
//! and their area centroid ([`super::edges`]), the LED's light above the level halfway
//! to its surround ([`super::zone`]), and the phase of the profile's fourth harmonic
//! ([`super::orientation`]).

use super::bof::RadialProfile;
use super::edges;
use super::orientation;
use super::search::Blob;
use image::GrayImage;

/// The estimates of centroid and orientation that the pipeline uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The twin's: sub-pixel boundaries and their area centroid, weighted LED centres,
    /// the orientation from the whole boundary.
    #[default]
    Refined,
    /// The chapter's: eq. (1)'s pixel-count centroid for parts and LEDs, and the longest
    /// chord between boundary pixels through it (eqs. 2-3), unrefined.
    Chapter,
}

/// A piece's orientation in the image frame, as the pipeline reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Orientation {
    /// The canonical corner (where the BOF starts), radians in [0, 2 pi).
    pub(crate) corner_rad: f64,
    /// The longest chord through the centroid, degrees in [0, 180).
    pub(crate) chord_deg: f64,
}

impl Method {
    /// Whether this is the default, the twin's own (a calibration leaves it out of its
    /// JSON then, so that a default request is what it was before methods existed).
    pub fn is_refined(&self) -> bool {
        *self == Method::Refined
    }

    /// Whether zone 1's cut at full resolution must count the piece's pixels for the
    /// sums of eq. (1); the refined centroid needs only the boundary.
    pub(crate) fn counts_pixels(self) -> bool {
        self == Method::Chapter
    }

    /// A zone-1 piece's centroid (px) and area (px) from its cut at full resolution:
    /// the area centroid of its sub-pixel boundary (eq. (1) when that finds no edge), or
    /// eq. (1) itself.
    pub(crate) fn piece_centroid(self, frame: &GrayImage, piece: &Blob) -> ([f64; 2], u64) {
        let counted = (piece.centroid_px(), piece.area_px);
        match self {
            Method::Chapter => counted,
            Method::Refined => match edges::subpixel_centroid(frame, &piece.boundary) {
                Some((c, a)) => (c, a.round().max(1.0) as u64),
                None => counted,
            },
        }
    }

    /// An LED's centre, px: the weighted centre of its light (`weighted_px`), or eq. (1)
    /// over its saturated core.
    pub(crate) fn led_centre_px(self, weighted_px: [f64; 2], core: &Blob) -> [f64; 2] {
        match self {
            Method::Refined => weighted_px,
            Method::Chapter => core.centroid_px(),
        }
    }

    /// A piece's orientation from its boundary and radial profile about `centroid_px`.
    pub(crate) fn orientation(
        self,
        boundary: &[[u32; 2]],
        centroid_px: [f64; 2],
        profile: &RadialProfile,
    ) -> Orientation {
        let profile_chord_deg = || orientation::longest_chord_deg(profile);
        match self {
            Method::Refined => Orientation {
                corner_rad: orientation::canonical_direction_rad(profile),
                chord_deg: profile_chord_deg(),
            },
            Method::Chapter => {
                // A square's longest chord runs corner to corner; a piece too small for
                // any pair falls back on the profile's chord.
                let chord_deg = orientation::pixel_chord_deg(boundary, centroid_px)
                    .unwrap_or_else(profile_chord_deg);
                Orientation {
                    corner_rad: orientation::nearest_corner_rad(profile, chord_deg.to_radians()),
                    chord_deg,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::Calibration;

    #[test]
    fn the_default_is_refined_and_left_out_of_the_json() {
        let cal = Calibration::default();
        assert_eq!(cal.method, Method::Refined);
        let json = serde_json::to_string(&cal).unwrap();
        assert!(!json.contains("method"), "{json}");
        let chapter = Calibration {
            method: Method::Chapter,
            ..cal
        };
        let json = serde_json::to_string(&chapter).unwrap();
        assert!(json.ends_with(r#","method":"chapter"}"#), "{json}");
        assert_eq!(serde_json::from_str::<Calibration>(&json).unwrap(), chapter);
    }

    #[test]
    fn a_rectangles_chord_is_its_diagonal() {
        // Pixels [10, 71) x [10, 31): eq. (1) puts the centroid at the centre of pixel
        // (40, 20), on both diagonals between corner pixels, which tie; the smaller angle
        // wins.
        let img = GrayImage::from_fn(80, 40, |x, y| {
            image::Luma([if (10..71).contains(&x) && (10..31).contains(&y) {
                200
            } else {
                10
            }])
        });
        let blob = &crate::vision::search::find_blobs(&img, 100)[0];
        assert_eq!(blob.centroid_px(), [40.5, 20.5]);
        let chord = orientation::pixel_chord_deg(&blob.boundary, blob.centroid_px()).unwrap();
        let diagonal = 20f64.atan2(60.0).to_degrees();
        assert!((chord - diagonal).abs() < 1e-12, "{chord} {diagonal}");
        let profile = RadialProfile::of(&blob.boundary, blob.centroid_px(), 360);
        let read = Method::Chapter.orientation(&blob.boundary, blob.centroid_px(), &profile);
        assert_eq!(read.chord_deg, chord);
        let off = (read.corner_rad.to_degrees() - chord).rem_euclid(90.0);
        assert!(off.min(90.0 - off) < 1e-9, "{off}");
    }
}
