//! The two lines of the recognizer plug-in's contract (`docs/recognizer-plugin.md`): the
//! request the cell writes for each frame, and the reply read back into a
//! [`Recognition`], checked against the request it answers. Pure: no process, no file.

use crate::shape::Class;
use crate::vision::bof::BOF_LEN;
use crate::vision::zone::LedSearch;
use crate::vision::{Calibration, CfdPose, Piece, Recognition, ZoneFrame};
use serde::{Deserialize, Serialize};

/// The longest reply line read, bytes: a frame of fifty parts with their 185-value
/// descriptors written at full precision takes about 200 KiB.
pub const MAX_PLUGIN_REPLY_BYTES: usize = 4 << 20;

/// What the cell asks of the plug-in for one frame: one JSON object on one line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PluginRequest {
    /// The vision zone (1: pegs on the belt, 2: the holes of the blocks).
    pub zone: u8,
    /// The absolute path of the frame, an 8-bit grey PNG, there until the reply is read.
    pub frame: String,
    /// The frame's width, px.
    pub width: u32,
    /// The frame's height, px.
    pub height: u32,
    /// All the built-in eye knows of the zone: the LED rule and spacing, the camera
    /// model when the scene gives one, the parts' height and polarity.
    pub calibration: Calibration,
}

impl PluginRequest {
    /// The request as its line, without the newline.
    pub fn to_line(&self) -> String {
        // A struct of numbers, strings and options always serialises.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a request line (what `twin recognize --plugin` does).
    pub fn parse(line: &str) -> Result<PluginRequest, serde_json::Error> {
        serde_json::from_str(line.trim_end_matches(['\r', '\n']))
    }
}

/// Why a reply is not an answer to its request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PluginReplyError {
    /// Longer than [`MAX_PLUGIN_REPLY_BYTES`].
    #[error("is longer than {MAX_PLUGIN_REPLY_BYTES} bytes")]
    TooLong,
    /// Not JSON at all.
    #[error("is not JSON: {0}")]
    NotJson(String),
    /// The plug-in's own word that it cannot recognise the frame (`{"error": "..."}`).
    #[error("says: {0}")]
    Refused(String),
    /// JSON, but not the frames-and-poses object.
    #[error("breaks the schema: {0}")]
    Schema(String),
    /// An answer to another frame. Only the file's name is kept: the frames' folder
    /// lies in `--out`, and a reason in Table 1 must not depend on where that is.
    #[error("answers another frame ({0})")]
    WrongFrame(String),
    /// The reply's image size is not the frame's.
    #[error("gives the image as {got_w} x {got_h} px; the frame is {w} x {h}")]
    WrongSize {
        /// The reply's width.
        got_w: u32,
        /// The reply's height.
        got_h: u32,
        /// The frame's width.
        w: u32,
        /// The frame's height.
        h: u32,
    },
}

/// A reply as the contract has it: the frames-and-poses object with the frame it answers.
/// Keys that the cell does not use (`rejected`, `timing_us`, any other) are allowed.
#[derive(Deserialize)]
struct PluginReply {
    frame: String,
    image: Size,
    leds_px: Option<[[f64; 2]; 2]>,
    scale_px_per_mm: Option<f64>,
    pieces: Vec<PluginPiece>,
}

#[derive(Deserialize)]
struct Size {
    width: u32,
    height: u32,
}

#[derive(Deserialize)]
struct PluginPiece {
    class: String,
    #[serde(default)]
    confidence: Option<f64>,
    centroid_px: [f64; 2],
    centroid_mm: Option<[f64; 2]>,
    orientation_deg: Option<f64>,
    #[serde(default)]
    bbox_px: Option<[u32; 4]>,
    #[serde(default)]
    area_px: Option<u64>,
}

/// Reads the reply line to `request` into the recognition it reports: the zone frame
/// from its LEDs and scale, and per piece its class, centroid (px and mm) and
/// orientation (reduced on the class's symmetry, none for a circle). What a plug-in need
/// not give (contours, descriptors, threshold) is left empty. Any bytes are refused or
/// read, never a panic.
pub fn read_reply(line: &[u8], request: &PluginRequest) -> Result<Recognition, PluginReplyError> {
    if line.len() > MAX_PLUGIN_REPLY_BYTES {
        return Err(PluginReplyError::TooLong);
    }
    let text = std::str::from_utf8(line)
        .map_err(|e| PluginReplyError::NotJson(format!("not UTF-8 ({e})")))?
        .trim_end_matches(['\r', '\n']);
    // A good reply is read in one pass; only one that is not is looked at again, to
    // tell garbage, a refusal and a schema break apart.
    let reply: PluginReply = match serde_json::from_str(text) {
        Ok(reply) => reply,
        Err(schema) => {
            let value: serde_json::Value =
                serde_json::from_str(text).map_err(|e| PluginReplyError::NotJson(e.to_string()))?;
            if let Some(why) = value.get("error").and_then(|e| e.as_str()) {
                return Err(PluginReplyError::Refused(why.chars().take(500).collect()));
            }
            return Err(PluginReplyError::Schema(schema.to_string()));
        }
    };
    if reply.frame != request.frame {
        let name = std::path::Path::new(&reply.frame)
            .file_name()
            .map_or_else(|| reply.frame.clone(), |n| n.to_string_lossy().into_owned());
        return Err(PluginReplyError::WrongFrame(
            name.chars().take(100).collect(),
        ));
    }
    if (reply.image.width, reply.image.height) != (request.width, request.height) {
        return Err(PluginReplyError::WrongSize {
            got_w: reply.image.width,
            got_h: reply.image.height,
            w: request.width,
            h: request.height,
        });
    }
    let schema = |what: String| PluginReplyError::Schema(what);
    let zone = match (reply.leds_px, reply.scale_px_per_mm) {
        (Some([a, b]), Some(scale)) => {
            if !(a.iter().chain(&b).all(|v| v.is_finite()) && scale.is_finite() && scale > 0.0) {
                return Err(schema(
                    "leds_px and scale_px_per_mm must be finite, the scale positive".into(),
                ));
            }
            Some(ZoneFrame {
                led_a_px: a,
                led_b_px: b,
                scale_px_per_mm: scale,
            })
        }
        (None, None) => None,
        _ => {
            return Err(schema(
                "leds_px and scale_px_per_mm are both given or both null".into(),
            ));
        }
    };
    let pieces = reply
        .pieces
        .into_iter()
        .enumerate()
        .map(|(i, p)| {
            piece(p, zone.is_some(), request.calibration.part_height_mm)
                .map_err(|e| schema(format!("pieces[{i}]: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Recognition {
        width_px: request.width,
        height_px: request.height,
        led_search: match zone {
            Some(z) => LedSearch::Found(z),
            None => LedSearch::NoPair { candidates: 0 },
        },
        zone,
        threshold: None,
        pieces,
        rejected: Vec::new(),
    })
}

fn piece(p: PluginPiece, zone_frame: bool, part_height_mm: f64) -> Result<Piece, String> {
    let class: Class = p.class.parse()?;
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(&p.centroid_px) {
        return Err("centroid_px is not finite".into());
    }
    let centroid_mm = match (p.centroid_mm, zone_frame) {
        (Some(c), true) if finite(&c) => Some(c),
        (Some(_), true) => return Err("centroid_mm is not finite".into()),
        (None, true) => return Err("centroid_mm is null, but the frame has its LEDs".into()),
        (Some(_), false) => return Err("centroid_mm is given without LEDs".into()),
        (None, false) => None,
    };
    let orientation_deg = match (class.symmetry_deg(), p.orientation_deg) {
        (None, _) => None,
        (Some(_), Some(a)) if a.is_finite() => class.reduce_orientation_deg(a),
        (Some(_), Some(_)) => return Err("orientation_deg is not finite".into()),
        (Some(_), None) => return Err(format!("orientation_deg is null for a {class}")),
    };
    let confidence = p.confidence.unwrap_or(1.0);
    if !(0.0..=1.0).contains(&confidence) {
        return Err(format!("confidence {confidence} is outside [0, 1]"));
    }
    let [xc_mm, yc_mm] = centroid_mm.map_or([None, None], |c| [Some(c[0]), Some(c[1])]);
    Ok(Piece {
        class,
        confidence,
        centroid_px: p.centroid_px,
        centroid_mm,
        orientation_deg,
        chord_deg: 0.0,
        raw_orientation_deg: orientation_deg.unwrap_or(0.0),
        bbox_px: p.bbox_px.unwrap_or_default(),
        area_px: p.area_px.unwrap_or(0),
        boundary_px: Vec::new(),
        descriptor: CfdPose {
            bof: [0.0; BOF_LEN],
            xc_mm,
            yc_mm,
            phi_deg: orientation_deg.unwrap_or(0.0),
            z_mm: part_height_mm,
            id: class.id(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> PluginRequest {
        PluginRequest {
            zone: 1,
            frame: "/tmp/f.png".into(),
            width: 640,
            height: 480,
            calibration: Calibration::default(),
        }
    }

    const GOOD: &str = r#"{"frame":"/tmp/f.png","image":{"width":640,"height":480},"leds_px":[[60.0,40.0],[220.0,40.0]],"scale_px_per_mm":3.2,"pieces":[{"class":"square","centroid_px":[188.0,184.0],"centroid_mm":[40.0,45.0],"orientation_deg":102.5}],"rejected":[],"timing_us":null}"#;

    #[test]
    fn a_good_reply_reads_into_its_recognition() {
        let rec = read_reply(GOOD.as_bytes(), &request()).unwrap();
        assert_eq!(rec.zone.unwrap().scale_px_per_mm, 3.2);
        let p = &rec.pieces[0];
        assert_eq!(p.class, Class::Square);
        assert_eq!(p.centroid_mm, Some([40.0, 45.0]));
        // Reduced on the square's 90 degrees.
        assert!((p.orientation_deg.unwrap() - 12.5).abs() < 1e-12);
        assert_eq!(p.descriptor.id, Class::Square.id());
    }

    #[test]
    fn each_fault_of_a_reply_has_its_own_reason() {
        let r = request();
        assert!(matches!(
            read_reply(b"hello", &r),
            Err(PluginReplyError::NotJson(_))
        ));
        assert!(matches!(
            read_reply(b"{\"image\":5}", &r),
            Err(PluginReplyError::Schema(_))
        ));
        let other = GOOD.replace("/tmp/f.png", "/tmp/g.png");
        assert!(matches!(
            read_reply(other.as_bytes(), &r),
            Err(PluginReplyError::WrongFrame(_))
        ));
        let small = GOOD.replace("\"width\":640", "\"width\":320");
        assert!(matches!(
            read_reply(small.as_bytes(), &r),
            Err(PluginReplyError::WrongSize { .. })
        ));
        let bad_class = GOOD.replace("\"square\"", "\"hexagon\"");
        let e = read_reply(bad_class.as_bytes(), &r)
            .unwrap_err()
            .to_string();
        assert!(e.contains("pieces[0]") && e.contains("hexagon"), "{e}");
        let no_mm = GOOD.replace("[40.0,45.0]", "null");
        assert!(matches!(
            read_reply(no_mm.as_bytes(), &r),
            Err(PluginReplyError::Schema(_))
        ));
        assert!(matches!(
            read_reply(&[0xff, 0xfe], &r),
            Err(PluginReplyError::NotJson(_))
        ));
        let refused = br#"{"frame":"/tmp/f.png","error":"cannot read it"}"#;
        assert_eq!(
            read_reply(refused, &r),
            Err(PluginReplyError::Refused("cannot read it".into()))
        );
    }

    #[test]
    fn a_request_round_trips_through_its_line() {
        let r = request();
        assert_eq!(PluginRequest::parse(&r.to_line()).unwrap(), r);
        assert!(!r.to_line().contains('\n'));
    }
}
