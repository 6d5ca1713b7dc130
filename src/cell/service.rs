//! The vision service of the cell: a request line in, a reply line out. It owns the frame
//! source (the camera) and the recognizer's settings per zone, and remembers the last
//! reply of each zone for `RESEND`. No sockets here: [`super::server`] puts it on TCP,
//! and the controller may call it in-process through [`super::client::InProcess`].

use super::FrameSource;
use super::eye::{BuiltInEye, Recognizer};
use super::protocol::{self, ErrorCode, PartInfo, Reply, RequestKind};
use crate::vision::{self, Calibration, Classifier, Recognition};
use image::GrayImage;
use std::panic::AssertUnwindSafe;
use std::sync::Arc;

/// The vision system of chapter 6.1 as a service: answers `SENDINF` and `RESEND`; its
/// eye is the built-in pipeline unless it is given another.
pub struct VisionService<S: FrameSource, R: Recognizer = BuiltInEye> {
    source: S,
    calibrations: [Calibration; 2],
    eye: R,
    /// The last reply line sent for each zone (to any client), for `RESEND`.
    last_reply: [Option<Vec<u8>>; 2],
    /// What the last `SENDINF` of each zone recognised, when it got a frame.
    last_recognition: [Option<Recognition>; 2],
}

impl<S: FrameSource> VisionService<S> {
    /// A service over `source` that recognises zone `z` with `calibrations[z - 1]` and
    /// names the parts with `classifier`.
    pub fn new(
        source: S,
        calibrations: [Calibration; 2],
        classifier: Arc<dyn Classifier + Send + Sync>,
    ) -> Self {
        VisionService::with_eye(source, calibrations, BuiltInEye(classifier))
    }
}

impl<S: FrameSource, R: Recognizer> VisionService<S, R> {
    /// A service over `source` that recognises zone `z` with `calibrations[z - 1]` by
    /// `eye`.
    pub fn with_eye(source: S, calibrations: [Calibration; 2], eye: R) -> Self {
        VisionService {
            source,
            calibrations,
            eye,
            last_reply: [None, None],
            last_recognition: [None, None],
        }
    }

    /// Answers one request line (its `\r\n` or `\n` included or not) with one full reply
    /// line ending in `\r\n`. Any bytes get an answer: a bad line gets an `ERR` reply.
    pub fn handle_line(&mut self, line: &[u8]) -> Vec<u8> {
        let request = match protocol::parse_request(line) {
            Ok(r) => r,
            Err(e) => return e.to_reply().to_line().into_bytes(),
        };
        let i = usize::from(request.zone - 1);
        match request.command {
            RequestKind::Resend => match &self.last_reply[i] {
                Some(reply) => reply.clone(),
                None => Reply::error(
                    Some(request.zone),
                    ErrorCode::NoData,
                    "no SENDINF of this zone answered yet",
                )
                .to_line()
                .into_bytes(),
            },
            RequestKind::SendInf => {
                let reply = self.send_inf(request.zone).to_line().into_bytes();
                self.last_reply[i] = Some(reply.clone());
                reply
            }
        }
    }

    /// Acquires and recognises a frame of `zone` (1 or 2) and builds the reply.
    fn send_inf(&mut self, zone: u8) -> Reply {
        let i = usize::from(zone - 1);
        self.last_recognition[i] = None;
        let vision_error = |text: &str| Reply::error(Some(zone), ErrorCode::Vision, text);
        // A camera or recognizer that panics must not take the service (and the lock
        // around it) down: the request fails, the next one is served.
        let source = &mut self.source;
        let calibration = &self.calibrations[i];
        let eye = &mut self.eye;
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
            source
                .acquire(zone)
                .map(|frame: GrayImage| eye.recognize(zone, &frame, calibration))
        }));
        let rec = match outcome {
            Ok(Ok(Ok(rec))) => rec,
            Ok(Ok(Err(why))) => return vision_error(&why),
            Ok(Err(e)) => return vision_error(&format!("cannot acquire a frame: {e:#}")),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown".into());
                return vision_error(&format!("internal error while acquiring: {what}"));
            }
        };
        let reply = inf_of(zone, &rec, calibration);
        self.last_recognition[i] = Some(rec);
        reply.unwrap_or_else(|text| vision_error(&text))
    }

    /// What the last `SENDINF` of `zone` recognised; `None` before one, for a zone other
    /// than 1 or 2, or when the last one got no frame.
    pub fn last_recognition(&self, zone: u8) -> Option<&Recognition> {
        let i = usize::from(zone.checked_sub(1)?);
        self.last_recognition.get(i)?.as_ref()
    }

    /// The frame source.
    pub fn source(&self) -> &S {
        &self.source
    }

    /// The frame source, for the cell to move or change it between requests.
    pub fn source_mut(&mut self) -> &mut S {
        &mut self.source
    }
}

/// The `INF` reply of a recognition, or the text of the `VISION` error it deserves.
fn inf_of(zone: u8, rec: &Recognition, calibration: &Calibration) -> Result<Reply, String> {
    use vision::zone::LedSearch;
    match rec.led_search {
        LedSearch::Found(_) => {}
        LedSearch::NoPair { candidates } => {
            return Err(format!(
                "no zone frame: no two LEDs {} +/- {} mm apart ({candidates} LED-like blobs)",
                calibration.led_spacing_mm, calibration.led_spacing_tolerance_mm
            ));
        }
        LedSearch::Ambiguous { pairs } => {
            return Err(format!(
                "no zone frame: {pairs} LED pairs meet the criteria"
            ));
        }
    }
    if let Some(why) = rec.why_no_piece() {
        return Err(format!("no part found in the zone: {why}"));
    }
    let parts = rec
        .pieces
        .iter()
        .map(|p| {
            let [x_mm, y_mm] = p.centroid_mm.ok_or("a part has no position in mm")?;
            // Rounded to the wire's two decimals within the class's range: a square at
            // 89.996 degrees is sent as 0.00, not as 90.00.
            let phi_deg = p
                .orientation_deg
                .map(|a| (a * 100.0).round() / 100.0)
                .and_then(|a| p.class.reduce_orientation_deg(a).or(Some(a)));
            let finite = x_mm.is_finite() && y_mm.is_finite() && phi_deg.is_none_or(f64::is_finite);
            if !finite {
                return Err("a part's pose is not a finite number");
            }
            Ok(PartInfo {
                class: p.class,
                x_mm,
                y_mm,
                phi_deg,
                z_mm: calibration.part_height_mm,
                id: p.descriptor.id,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Reply::Inf { zone, parts })
}
