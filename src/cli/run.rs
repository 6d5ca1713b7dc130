//! `twin run`: a batch of assembly cycles in the simulated cell, and its Table 1.

use super::InputError;
use crate::experiment::report::{self, CycleFrames};
use crate::experiment::shard::{Shard, ShardManifest};
use crate::experiment::{self, CycleRecord, StageTimes, plan, plots, stats, summary, table};
use crate::io::output::write_atomic;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `twin run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// How many cycles of the chapter's protocol to run (it repeats after 18); 18 when
    /// neither this nor --protocol is given.
    #[arg(long, conflicts_with = "protocol", value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub cycles: Option<u64>,
    /// The list of cycles: a protocol file (TOML) or a generator (`chapter:N`,
    /// `sweep:KEY=LO..HI:N`, `random:N`), as docs/protocols.md writes them.
    #[arg(long, value_name = "FILE|SPEC")]
    pub protocol: Option<String>,
    /// Run one shard of the batch: `K/N` (cycle i belongs to shard ((i - 1) mod N) + 1),
    /// or `auto` from a Slurm array's or a Kubernetes Indexed Job's variables. The part's
    /// outputs, with its manifest.json, are merged by `twin merge`.
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// How many shards `--shard auto` cuts the batch into (needed by an Indexed Job; a
    /// Slurm array's size must agree with it).
    #[arg(long, value_name = "N", requires = "shard", value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub shards: Option<u64>,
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

pub(super) fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomic(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// The shard `--shard` (with `--shards`) names: the whole batch without it.
fn shard_of(args: &Args) -> Result<Shard, InputError> {
    let shards = args.shards.map(|n| n as usize);
    let shard = match args.shard.as_deref() {
        None => Shard::WHOLE,
        Some("auto") => {
            Shard::from_env(|v| std::env::var(v).ok(), shards).map_err(|e| InputError(e.into()))?
        }
        Some(text) => {
            let shard = Shard::parse(text).map_err(|e| InputError(e.into()))?;
            if let Some(n) = shards
                && n != shard.n
            {
                return Err(InputError(anyhow::anyhow!(
                    "--shard {shard} but --shards {n}: give the same N, or --shard auto"
                )));
            }
            shard
        }
    };
    Ok(shard)
}

/// A short hash of a file's bytes (SHA-256, the first 16 hex digits), or `default` when
/// there is no file.
fn file_hash(path: Option<&Path>, default: &str) -> Result<String, InputError> {
    let Some(path) = path else {
        return Ok(default.to_string());
    };
    let bytes = std::fs::read(path)
        .map_err(|e| InputError(anyhow::anyhow!("{}: cannot read: {e}", path.display())))?;
    let digest = Sha256::digest(&bytes);
    Ok(digest[..8].iter().map(|b| format!("{b:02x}")).collect())
}

/// The batch's arguments in the canonical spelling a shard's manifest holds: what decides
/// the records (the cycle list, scene and model, by content), not `--jobs`, `--out` or
/// `--shard`.
fn canonical_arguments(args: &Args, specs: &[plan::CycleSpec]) -> Result<String, InputError> {
    Ok(format!(
        "protocol={} cycles={} scene={} model={}",
        plan::fingerprint(specs),
        specs.len(),
        file_hash(args.scene.as_deref(), "default")?,
        file_hash(args.model.as_deref(), "builtin")?
    ))
}

/// The batch's cycle list: `--protocol`, or the chapter's `--cycles` (18 by default).
fn specs_of(args: &Args) -> Result<Vec<plan::CycleSpec>, InputError> {
    match &args.protocol {
        Some(p) => plan::load(p, args.seed).map_err(|e| InputError(e.into())),
        None => Ok(plan::chapter(args.cycles.unwrap_or(18) as usize, args.seed)),
    }
}

/// Runs the batch (or its shard), writes its outputs and prints Table 1 with the summary.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let started = Instant::now();
    let all = specs_of(args)?;
    let shard = shard_of(args)?;
    let arguments = canonical_arguments(args, &all)?;
    let manifest = ShardManifest::new(arguments, args.seed, shard, all.len());
    let specs = shard.select(&all);
    if manifest.cycles != specs.iter().map(|s| s.cycle).collect::<Vec<_>>() {
        return Err(InputError(anyhow::anyhow!(
            "{}: its cycles are not numbered 1 to {} in order, which shards need",
            args.protocol.as_deref().unwrap_or("the protocol"),
            all.len()
        ))
        .into());
    }
    let scene = super::render::load_scene(args.scene.as_deref())?;
    let classifier = super::learn::cell_classifier(args.model.as_deref())?;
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

    let mut text = write_outputs(&args.out, &records, &frames, &manifest)?;
    let wall = wall_times(&times, started.elapsed().as_secs_f64());
    write(&args.out.join("timings.json"), wall.json.as_bytes())?;
    text.push_str(&wall.text);
    if shard != Shard::WHOLE {
        let _ = writeln!(
            text,
            "shard {shard}: {} of the batch's {} cycles; merge the parts with `twin merge`",
            records.len(),
            all.len()
        );
    }
    let _ = writeln!(text, "report: {}", args.out.join("report.html").display());
    out!("{text}");
    Ok(0)
}

/// Writes a batch's deterministic outputs into `out` (table1.csv, table1.json, the
/// figures, report.html, manifest.json; the frames are already there) and returns the
/// terminal text: Table 1 and the summary.
pub(super) fn write_outputs(
    out: &Path,
    records: &[CycleRecord],
    frames: &[CycleFrames],
    manifest: &ShardManifest,
) -> anyhow::Result<String> {
    let summary = summary::summarize(records);
    write(&out.join("table1.csv"), table::csv(records).as_bytes())?;
    write(
        &out.join("table1.json"),
        summary::table1_json(records, &summary).as_bytes(),
    )?;
    let figures = plots::figures(records)?;
    for f in &figures {
        write(&out.join(format!("{}.svg", f.file_stem)), f.svg.as_bytes())?;
        write(&out.join(format!("{}.png", f.file_stem)), &f.png)?;
    }
    let html = report::html(records, &summary, &figures, frames);
    write(&out.join("report.html"), html.as_bytes())?;
    let json = serde_json::to_string_pretty(manifest).context("the manifest")? + "\n";
    write(&out.join(MANIFEST_FILE), json.as_bytes())?;

    // Table 1 row by row while it fits a screen or two; past that, table1.csv has it and
    // the terminal gets the statistics.
    let mut text = if records.len() <= TERMINAL_ROWS {
        table::terminal(records)
    } else {
        format!(
            "Table 1: {} cycles, one row each in {}\n",
            records.len(),
            out.join("table1.csv").display()
        )
    };
    text.push('\n');
    text.push_str(&summary.text());
    text.push('\n');
    if records.len() > TERMINAL_ROWS {
        text.push_str(&stats::batch(records).text());
        text.push('\n');
    }
    Ok(text)
}

/// The most cycles whose Table 1 the terminal shows row by row (the chapter's 18 and a
/// little more); a larger batch prints its statistics instead.
const TERMINAL_ROWS: usize = 50;

/// The name of a part's manifest in its folder.
pub(super) const MANIFEST_FILE: &str = "manifest.json";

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
