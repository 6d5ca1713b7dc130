//! Guards the example frames in `assets/`: they must be exactly what the drawing code
//! draws (so the README and `make run` show what the tests test), and the pipeline must
//! recognise them as their ground truth says. `TWIN_BLESS=1 cargo test --test
//! tests vision::examples_in_assets` rewrites them after a deliberate change to the drawing code.

use std::path::Path;
use twin::frame_json::FrameReport;
use twin::synthetic::{draw, examples};
use twin::vision::{Calibration, Polarity, recognize};

#[test]
fn assets_match_the_drawing_code_and_their_truth() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let bless = std::env::var_os("TWIN_BLESS").is_some();
    for example in examples() {
        let name = example.name;
        let (img, truth) = draw(&example.spec);
        let (parts, polarity) = match example.zone {
            2 => (&truth.holes, Polarity::DarkHoles),
            _ => (&truth.parts, Polarity::BrightPieces),
        };
        let report = FrameReport::of_truth(&truth, parts, img.width(), img.height(), 0.0);
        let png = dir.join(format!("{name}.png"));
        let json = dir.join(format!("{name}.truth.json"));
        let truth_text = serde_json::to_string_pretty(&report).unwrap() + "\n";
        if bless {
            twin::io::output::write_png_atomic(&png, &img).unwrap();
            twin::io::output::write_atomic(&json, truth_text.as_bytes()).unwrap();
        }
        let committed =
            twin::io::frame::load(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert!(
            committed == img,
            "{} differs from the drawing code: bless it",
            png.display()
        );
        let committed_truth = std::fs::read_to_string(&json).unwrap();
        assert_eq!(
            committed_truth,
            truth_text,
            "{} is stale: bless it",
            json.display()
        );

        let rec = recognize(
            &img,
            &Calibration {
                polarity,
                ..Calibration::default()
            },
        );
        assert!(rec.zone.is_some(), "{name}: no zone frame");
        assert_eq!(rec.pieces.len(), report.pieces.len(), "{name}");
        for (p, t) in rec.pieces.iter().zip(&report.pieces) {
            assert_eq!(p.class.name(), t.class, "{name}");
            let (m, tm) = (p.centroid_mm.unwrap(), t.centroid_mm.unwrap());
            assert!(
                (m[0] - tm[0]).hypot(m[1] - tm[1]) < 0.15,
                "{name}: {m:?} vs {tm:?}"
            );
        }
        assert_eq!(
            rec.rejected.len(),
            report.rejected.len(),
            "{name}: {:?}",
            rec.rejected
        );
    }
}
