//! `twin run`: a batch of assembly cycles in the simulated cell, and its Table 1.

use super::InputError;
use crate::experiment::report::{self, CycleFrames};
use crate::experiment::{self, StageTimes, plan, plots, summary, table};
use crate::network::{ArtmapClassifier, FeatureScale};
use crate::output::write_atomic;
use crate::vision::Classifier;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `twin run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// How many cycles of the chapter's protocol to run (it repeats after 18).
    #[arg(long, default_value_t = 18, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub cycles: u64,
    /// Seed of every random choice of the batch; each cycle's seed derives from it and the
    /// cycle's number alone.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The cell (TOML); the built-in default cell (scenes/cell.toml) without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// The folder for table1.csv, table1.json, the figures and report.html.
    #[arg(long, value_name = "DIR", default_value = "twin-run")]
    pub out: PathBuf,
    /// Cycles run at once, each in its own world (the outputs do not depend on it).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: u64,
    /// The Fuzzy ARTMAP model that names the pegs (JSON, from `twin train`); the cell's
    /// built-in model (models/cell-artmap.json, `make model`) without it.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The report shows the frames of the first N cycles (and of every failed cycle).
    #[arg(long, value_name = "N", default_value_t = 50)]
    pub report_frames: usize,
}

/// The network the vision system uses: the built-in one, or a model file.
fn classifier(model: Option<&Path>) -> anyhow::Result<Arc<dyn Classifier + Send + Sync>> {
    Ok(match model {
        None => Arc::new(crate::network::cell_classifier().context("the built-in model")?),
        Some(path) => {
            let net = super::learn::read_model(path)?;
            Arc::new(
                ArtmapClassifier::new(net, FeatureScale::default())
                    .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", path.display())))?,
            )
        }
    })
}

fn progress(len: u64) -> ProgressBar {
    // Hidden by indicatif itself when stderr is not a terminal.
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} cycles, {elapsed} ({eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix("twin run");
    bar
}

fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomic(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// Runs the batch, writes its outputs and prints Table 1 with the summary.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let started = Instant::now();
    let scene = super::render::load_scene(args.scene.as_deref())?;
    let classifier = classifier(args.model.as_deref())?;
    let specs = plan::chapter(args.cycles as usize, args.seed);
    let frames_dir = args.out.join("frames");
    std::fs::create_dir_all(&frames_dir)
        .with_context(|| format!("cannot create {}", frames_dir.display()))?;

    let bar = progress(specs.len() as u64);
    let mut frames = Vec::new();
    let mut times: Vec<(usize, StageTimes)> = Vec::new();
    let records = experiment::run_batch(
        &scene,
        classifier,
        &specs,
        args.jobs as usize,
        |outcome| {
            let r = &outcome.record;
            let mut shown = CycleFrames {
                cycle: r.cycle,
                zone1: None,
                zone2: None,
            };
            if r.cycle <= args.report_frames || r.failure.is_some() {
                for (zone, f) in [(1u8, &outcome.zone1), (2u8, &outcome.zone2)] {
                    if let Some(f) = f {
                        let name = report::frame_file(r.cycle, zone);
                        let path = args.out.join(&name);
                        let mut png = Vec::new();
                        image::DynamicImage::ImageRgb8(report::overlay(&f.frame, &f.recognition))
                            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
                        write(&path, &png)?;
                        match zone {
                            1 => shown.zone1 = Some(name),
                            _ => shown.zone2 = Some(name),
                        }
                    }
                }
                frames.push(shown);
            }
            times.push((r.cycle, outcome.times.clone()));
            bar.inc(1);
            Ok(())
        },
    )?;
    bar.finish_and_clear();

    let summary = summary::summarize(&records);
    write(
        &args.out.join("table1.csv"),
        table::csv(&records).as_bytes(),
    )?;
    write(
        &args.out.join("table1.json"),
        table::json(&records, &summary).as_bytes(),
    )?;
    let figures = plots::figures(&records)?;
    for f in &figures {
        write(
            &args.out.join(format!("{}.svg", f.file_stem)),
            f.svg.as_bytes(),
        )?;
        write(&args.out.join(format!("{}.png", f.file_stem)), &f.png)?;
    }
    let html = report::html(&records, &summary, &figures, &frames);
    let report_path = args.out.join("report.html");
    write(&report_path, html.as_bytes())?;
    let wall = wall_times(&times, started.elapsed().as_secs_f64());
    write(&args.out.join("timings.json"), wall.json.as_bytes())?;

    let mut text = table::terminal(&records);
    text.push('\n');
    text.push_str(&summary.text());
    text.push('\n');
    text.push_str(&wall.text);
    let _ = writeln!(text, "report: {}", report_path.display());
    out!("{text}");
    Ok(0)
}

/// The wall times of a batch: per stage over all cycles, for the terminal and timings.json
/// (apart from the deterministic outputs).
struct WallTimes {
    text: String,
    json: String,
}

fn wall_times(times: &[(usize, StageTimes)], total_s: f64) -> WallTimes {
    let mut sum = StageTimes::default();
    for (_, t) in times {
        sum.physics_ms += t.physics_ms;
        sum.render_ms += t.render_ms;
        sum.vision_ms += t.vision_ms;
        sum.pick_ms += t.pick_ms;
        sum.insert_ms += t.insert_ms;
        sum.total_ms += t.total_ms;
    }
    let text = format!(
        "wall time: {total_s:.2} s for {} cycles; summed over the cycles (jobs overlap): \
         physics {:.0} ms, render {:.0} ms, vision {:.0} ms, pick {:.0} ms, insertion {:.0} ms\n",
        times.len(),
        sum.physics_ms,
        sum.render_ms,
        sum.vision_ms,
        sum.pick_ms,
        sum.insert_ms
    );
    let per_cycle: Vec<serde_json::Value> = times
        .iter()
        .map(|(c, t)| serde_json::json!({ "cycle": c, "ms": t }))
        .collect();
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "note": "wall-clock times: they vary from run to run, unlike table1.csv and table1.json",
        "total_s": total_s,
        "sum_ms": sum,
        "cycles": per_cycle,
    }))
    .unwrap_or_default()
        + "\n";
    WallTimes { text, json }
}
