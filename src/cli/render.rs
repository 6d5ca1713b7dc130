//! `twin render`: a frame of the cell and its ground truth.

use crate::frame_json::FrameReport;
use crate::io::output::{write_atomic, write_png_atomic};
use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `twin render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The cell (TOML); the built-in default cell (scenes/cell.toml) without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// The vision zone to look at: 1, the conveyor (pegs), or 2, the female blocks.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub zone: u8,
    /// Seed of every random choice of the frame (peg poses, light, sensor noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Overall light level (1 = the scene's lights).
    #[arg(long, default_value_t = 1.0)]
    pub light_gain: f64,
    /// The frame to write (PNG); its ground truth goes beside it as .json.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Renders one frame and writes it with its ground truth.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let (scene, _) = super::common::load_scene(args.scene.as_deref())?;
    let (frame, truth) =
        crate::cell::camera::render_zone(&scene, args.zone as usize, args.seed, args.light_gain)?;
    let report = FrameReport::of_render_truth(&truth);
    let json_path = args.out.with_extension("json");
    write_png_atomic(&args.out, &frame)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let text = serde_json::to_string_pretty(&report)? + "\n";
    write_atomic(&json_path, text.as_bytes())
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    outln!(
        "wrote {} ({}x{}, zone {}, {} parts in view) and {}",
        args.out.display(),
        frame.width(),
        frame.height(),
        args.zone,
        report.pieces.len(),
        json_path.display()
    );
    Ok(0)
}
