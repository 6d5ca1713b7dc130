//! `twin recognize`: frames in, poses out.

use crate::cell::plugin::wire::PluginRequest;
use crate::frame_json::FrameReport;
use crate::io::frame;
use crate::network::{ArtmapClassifier, FeatureScale};
use crate::vision::{self, Calibration, Recognition};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `twin recognize`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Frames to recognise (PNG or PGM; greyscale 8/16 bit, RGB or RGBA).
    #[arg(required_unless_present = "plugin", value_name = "FRAME")]
    pub frames: Vec<PathBuf>,
    /// Be a recognizer plug-in (docs/recognizer-plugin.md): read one request line per
    /// frame on stdin, answer each with its JSON line on stdout, until stdin ends. The
    /// zone, calibration and frame come with each request; the classifier is the cell's
    /// network unless --classifier says otherwise. `twin run --recognizer 'twin
    /// recognize --plugin'` is the built-in eye through the plug-in door.
    #[arg(long, conflicts_with_all = ["frames", "json", "zone", "height_mm", "scene"])]
    pub plugin: bool,
    /// Print one JSON object per frame and line (the spec's schema) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Which classifier names the parts: the prototypes of the Primitive Knowledge Base,
    /// a trained Fuzzy ARTMAP network (needs --model), or the cell's own network
    /// (models/cell-artmap.json, as `twin run` has it). Default: prototype, and cell
    /// with --plugin.
    #[arg(long, value_enum)]
    pub classifier: Option<ClassifierKind>,
    /// The trained model for --classifier artmap (JSON, from `twin train`).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The vision zone the frames show: 1, pegs on the conveyor (bright pieces), or 2,
    /// the female blocks, whose holes (dark pieces) are what is found.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub zone: u8,
    /// The parts' height Z (mm) that goes into the CFD&POSE vector (default: from
    /// --scene, else 0).
    #[arg(long, value_name = "MM")]
    pub height_mm: Option<f64>,
    /// The cell the frames come from (TOML): its camera intrinsics and part heights
    /// correct the poses for perspective; without it the view is taken as orthographic.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
}

/// The classifiers `twin recognize` can use.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClassifierKind {
    /// Nearest prototype of the canonical shapes.
    Prototype,
    /// A trained Fuzzy ARTMAP network.
    Artmap,
    /// The cell's built-in network.
    Cell,
}

/// Recognises every frame; returns exit code 2 if any could not be read.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let calibration = match &args.scene {
        None => Calibration {
            part_height_mm: args.height_mm.unwrap_or(0.0),
            ..crate::cell::calibration::unknown_cell_calibration(args.zone)
        },
        Some(path) => {
            let (scene, _) = super::common::load_scene(Some(path))?;
            let mut c = crate::cell::calibration::zone_calibration(&scene, args.zone as usize)
                .map_err(|e| super::InputError(anyhow::anyhow!("{e}")))?;
            if let Some(h) = args.height_mm {
                c.part_height_mm = h;
            }
            c
        }
    };
    let default = if args.plugin {
        ClassifierKind::Cell
    } else {
        ClassifierKind::Prototype
    };
    let classifier: Box<dyn vision::Classifier> =
        match (args.classifier.unwrap_or(default), &args.model) {
            (ClassifierKind::Artmap, Some(path)) => {
                let net = super::common::read_model(path)?;
                Box::new(
                    ArtmapClassifier::new(net, FeatureScale::default()).map_err(|e| {
                        super::InputError(anyhow::anyhow!("{}: {e}", path.display()))
                    })?,
                )
            }
            (ClassifierKind::Artmap, None) => {
                anyhow::bail!("--classifier artmap needs --model FILE")
            }
            (_, Some(_)) => anyhow::bail!("--model needs --classifier artmap"),
            (ClassifierKind::Prototype, None) => Box::new(vision::PrototypeClassifier::new()),
            (ClassifierKind::Cell, None) => Box::new(
                crate::network::cell_classifier()
                    .map_err(|e| anyhow::anyhow!("the built-in model: {e}"))?,
            ),
        };
    let classifier = &*classifier;
    if args.plugin {
        return plugin(classifier);
    }
    let mut out = super::Stdout;
    let mut code = 0;
    for path in &args.frames {
        // Nobody reads the results any more (`| head`): they are all this command makes.
        if super::stdout_gone() {
            break;
        }
        let img = match frame::load(path) {
            Ok(img) => img,
            Err(e) => {
                eprintln!("twin: {}: {e}", path.display());
                code = super::EXIT_BAD_INPUT;
                continue;
            }
        };
        let started = Instant::now();
        let rec = vision::recognize_with(&img, &calibration, classifier);
        let total_us = started.elapsed().as_micros() as u64;
        warn_about_zone(path, &rec);
        if args.json {
            let report = FrameReport::of_recognition(&rec, total_us);
            writeln!(out, "{}", serde_json::to_string(&report)?)?;
        } else {
            write_table(&mut out, path, &rec, total_us)?;
        }
    }
    out.flush()?;
    Ok(code)
}

/// The plug-in's loop: a request line in, its reply line out, flushed, until stdin
/// ends. A request that cannot be served gets `{"frame": ..., "error": ...}`, which the
/// cell reports as the reason its frame failed.
fn plugin(classifier: &dyn vision::Classifier) -> anyhow::Result<i32> {
    use std::io::{BufRead as _, Read as _};
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut out = super::Stdout;
    let mut line = Vec::new();
    loop {
        line.clear();
        // A request is a few hundred bytes; a longer line is not one.
        let n = (&mut input).take(1 << 20).read_until(b'\n', &mut line)?;
        if n == 0 {
            return Ok(0);
        }
        let reply = match plugin_reply(&line, classifier) {
            Ok(reply) => reply,
            Err((frame, why)) => {
                eprintln!("twin recognize --plugin: {why}");
                serde_json::json!({ "frame": frame, "error": why })
            }
        };
        writeln!(out, "{reply}")?;
        out.flush()?;
    }
}

/// The reply to one request line, or the frame it named (if any) and why there is none.
fn plugin_reply(
    line: &[u8],
    classifier: &dyn vision::Classifier,
) -> Result<serde_json::Value, (Option<String>, String)> {
    let text =
        std::str::from_utf8(line).map_err(|_| (None, "a request that is not UTF-8".to_string()))?;
    let request = PluginRequest::parse(text)
        .map_err(|e| (None, format!("a request that is not one: {e}")))?;
    let frame_of = |why: String| (Some(request.frame.clone()), why);
    let img = frame::load(std::path::Path::new(&request.frame))
        .map_err(|e| frame_of(format!("{}: {e}", request.frame)))?;
    let started = Instant::now();
    let rec = vision::recognize_with(&img, &request.calibration, classifier);
    let report = FrameReport::exact_of_recognition(&rec, started.elapsed().as_micros() as u64);
    let mut object = serde_json::Map::new();
    object.insert("frame".into(), request.frame.clone().into());
    match serde_json::to_value(report) {
        Ok(serde_json::Value::Object(fields)) => object.extend(fields),
        _ => return Err(frame_of("the report could not be put into JSON".into())),
    }
    Ok(serde_json::Value::Object(object))
}

fn warn_about_zone(path: &std::path::Path, rec: &Recognition) {
    use vision::zone::LedSearch;
    match rec.led_search {
        LedSearch::Found(_) => {}
        LedSearch::NoPair { candidates } => eprintln!(
            "twin: warning: {}: no two LEDs 50 +/- 3 mm apart ({candidates} LED-like blobs); \
             poses are in pixels only",
            path.display()
        ),
        LedSearch::Ambiguous { pairs } => eprintln!(
            "twin: warning: {}: {pairs} LED pairs meet the criteria, so the zone frame is \
             ambiguous; poses are in pixels only",
            path.display()
        ),
    }
}

fn write_table(
    out: &mut impl Write,
    path: &std::path::Path,
    rec: &Recognition,
    total_us: u64,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{}  ({}x{} px, {} µs)",
        path.display(),
        rec.width_px,
        rec.height_px,
        total_us
    )?;
    match rec.zone {
        Some(z) => writeln!(
            out,
            "  zone frame: LED A ({:.2}, {:.2}) px, LED B ({:.2}, {:.2}) px, {:.4} px/mm",
            z.led_a_px[0], z.led_a_px[1], z.led_b_px[0], z.led_b_px[1], z.scale_px_per_mm
        )?,
        None => writeln!(out, "  zone frame: none (no unique LED pair)")?,
    }
    match rec.threshold {
        Some(t) => writeln!(
            out,
            "  threshold: {} ({}; dark peak {}, bright peak {})",
            t.level,
            t.rule.name(),
            t.background,
            t.foreground
        )?,
        None => writeln!(out, "  threshold: none (the histogram has no two modes)")?,
    }
    if let Some(why) = rec.why_no_piece() {
        writeln!(out, "  no pieces: {why}")?;
    } else {
        writeln!(
            out,
            "  {:>2}  {:<16} {:>5}  {:>8} {:>8}  {:>7}  {:>8} {:>8}  {:>7}",
            "#", "class", "conf", "x_mm", "y_mm", "phi_deg", "x_px", "y_px", "area_px"
        )?;
        for (i, p) in rec.pieces.iter().enumerate() {
            let mm = |k: usize| {
                p.centroid_mm
                    .map_or("-".to_string(), |c| format!("{:.2}", c[k]))
            };
            let phi = p
                .orientation_deg
                .map_or("-".to_string(), |a| format!("{a:.2}"));
            writeln!(
                out,
                "  {:>2}  {:<16} {:>5.2}  {:>8} {:>8}  {:>7}  {:>8.2} {:>8.2}  {:>7}",
                i + 1,
                p.class.name(),
                p.confidence,
                mm(0),
                mm(1),
                phi,
                p.centroid_px[0],
                p.centroid_px[1],
                p.area_px
            )?;
        }
    }
    for r in &rec.rejected {
        writeln!(
            out,
            "  rejected: {} at [{}, {}, {}, {}) px, {} px",
            r.reason.name(),
            r.bbox_px[0],
            r.bbox_px[1],
            r.bbox_px[2],
            r.bbox_px[3],
            r.area_px
        )?;
    }
    Ok(())
}
