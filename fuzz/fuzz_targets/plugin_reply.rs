//! The reader of a recognizer plug-in's reply line, against the request it answers;
//! also the request reader of `twin recognize --plugin`, fed the same bytes.

use twin::cell::plugin::wire::{PluginRequest, read_reply};
use twin::vision::Calibration;

fn main() {
    let request = PluginRequest {
        zone: 1,
        frame: "/tmp/f.png".into(),
        width: 640,
        height: 480,
        calibration: Calibration::default(),
    };
    afl::fuzz!(|data: &[u8]| {
        if let Ok(rec) = read_reply(data, &request) {
            assert_eq!((rec.width_px, rec.height_px), (640, 480));
            for p in &rec.pieces {
                assert!(p.centroid_px.iter().all(|v| v.is_finite()));
                assert!(p.orientation_deg.is_none_or(|a| (0.0..360.0).contains(&a)));
            }
        }
        if let Ok(text) = std::str::from_utf8(data)
            && let Ok(req) = PluginRequest::parse(text)
        {
            assert_eq!(PluginRequest::parse(&req.to_line()).ok(), Some(req), "a request does not survive to_line");
        }
    });
}
