//! `twin dataset`, `twin train` and `twin classify`: training sets and the network.

use super::InputError;
use super::common::{load_scene, progress_bar, read_dataset, read_model};
use crate::artmap::{FuzzyArtmap, Params};
use crate::dataset::store::{self, Arguments, Formats};
use crate::dataset::{DatasetSpec, Source};
use crate::io::output::write_atomic;
use crate::shape::Class;
use anyhow::Context;
use std::path::PathBuf;
use std::time::Instant;

/// Where `twin dataset` takes its frames from.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceArg {
    /// Frames of the scene, rendered (headless wgpu) with parts placed on the belt.
    Render,
    /// Analytic frames drawn without a renderer (the vision tests' frames).
    Drawn,
}

/// The files `twin dataset` writes.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormatArg {
    /// patterns.csv, the descriptor CSV that `twin train` reads.
    Csv,
    /// coco.json, COCO annotations of the frames.
    Coco,
    /// frames/NNNNNN.png and their ground truth frames/NNNNNN.json.
    Png,
}

/// Arguments of `twin dataset`.
#[derive(clap::Args, Debug)]
pub struct DatasetArgs {
    /// Number of labelled patterns (one per recognised part).
    #[arg(long, default_value_t = 2808)]
    pub patterns: usize,
    /// The directory to write (created; an unfinished one of the same arguments is
    /// resumed, one of other arguments refused).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Where the frames come from.
    #[arg(long, value_enum, default_value_t = SourceArg::Render)]
    pub source: SourceArg,
    /// Seed of every random choice (poses, sizes, positions, light, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The vision zone: 1, pegs on the belt, or 2, the holes of female blocks.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub zone: u8,
    /// The classes, one part of each per frame.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "circle,square,radiused-square"
    )]
    pub shapes: Vec<super::insert::ShapeArg>,
    /// Part sizes (diameter or side), drawn uniformly: MIN..MAX, or one size, mm.
    #[arg(long, value_name = "MIN..MAX", default_value = "20..30", value_parser = parse_range)]
    pub sizes_mm: [f64; 2],
    /// Light level (1 = the scene's lights), drawn uniformly: MIN..MAX, or one level
    /// [default: 0.5..1.4 rendered, 0.4..1.4 drawn].
    #[arg(long, value_name = "GAIN_MIN..GAIN_MAX", value_parser = parse_range)]
    pub light: Option<[f64; 2]>,
    /// Orientations to cycle through frame by frame, degrees (default: uniform).
    #[arg(
        long,
        value_name = "DEG,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub orientations_deg: Vec<f64>,
    /// The files to write.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "csv,coco,png"
    )]
    pub format: Vec<FormatArg>,
    /// Threads making frames, each with its own renderer (the output does not depend on it).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// The cell (TOML); the built-in default cell without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
}

/// Parses `MIN..MAX` or a single number (both bounds).
fn parse_range(s: &str) -> Result<[f64; 2], String> {
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` is not a number"))
    };
    let v = match s.split_once("..") {
        Some((a, b)) => [num(a)?, num(b)?],
        None => [num(s)?; 2],
    };
    if v[0] > v[1] {
        return Err(format!("expected MIN..MAX with MIN <= MAX, got `{s}`"));
    }
    Ok(v)
}

/// Arguments of `twin train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// Training patterns: CSV, feature columns then a final `label` column.
    #[arg(value_name = "DATA.csv")]
    pub data: PathBuf,
    /// The model file to write (JSON).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Most epochs; training stops early after an epoch that changes nothing.
    #[arg(long, default_value_t = 10)]
    pub epochs: usize,
    /// Baseline vigilance rho in [0, 1].
    #[arg(long, default_value_t = 0.0)]
    pub vigilance: f32,
    /// Seed of the presentation order of each epoch.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Arguments of `twin classify`.
#[derive(clap::Args, Debug)]
pub struct ClassifyArgs {
    /// Labelled patterns to classify: CSV as for `twin train`.
    #[arg(value_name = "DATA.csv")]
    pub data: PathBuf,
    /// The trained model (JSON, from `twin train`).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
}

/// Makes (or finishes, or checks) a training set directory.
pub fn run_dataset(args: &DatasetArgs) -> anyhow::Result<i32> {
    let source = match args.source {
        SourceArg::Render => Source::Render,
        SourceArg::Drawn => Source::Drawn,
    };
    let defaults = DatasetSpec::new(source);
    let spec = DatasetSpec {
        patterns: args.patterns,
        seed: args.seed,
        zone: args.zone as usize,
        shapes: args.shapes.iter().map(|&s| Class::from(s)).collect(),
        sizes_mm: args.sizes_mm,
        light_gain: args.light.unwrap_or(defaults.light_gain),
        orientations_deg: args.orientations_deg.clone(),
        ..defaults
    };
    spec.validate()
        .map_err(|e| anyhow::anyhow!("twin dataset: {e}"))?;
    let formats = Formats {
        csv: args.format.contains(&FormatArg::Csv),
        coco: args.format.contains(&FormatArg::Coco),
        png: args.format.contains(&FormatArg::Png),
    };
    let (scene, text) = load_scene(args.scene.as_deref())?;
    let arguments = Arguments::new(&spec, formats, &text);
    let bar = progress_bar(spec.patterns as u64, "patterns");
    let started = Instant::now();
    let outcome = store::build(&args.out, &arguments, &scene, args.jobs, &|p| {
        bar.set_position(p.patterns.min(p.target) as u64)
    });
    bar.finish_and_clear();
    let outcome = outcome?;
    let elapsed_s = started.elapsed().as_secs_f64();
    let m = &outcome.manifest;
    let c = &m.counts;
    let dir = args.out.display();
    if outcome.already_finished {
        outln!(
            "{dir}: already a finished dataset of these arguments ({} patterns, {} frames; \
             the {} files of manifest.json are intact)",
            c.patterns,
            c.frames,
            m.files.len()
        );
        return Ok(0);
    }
    let classes: Vec<String> = c
        .per_class
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    outln!(
        "wrote {} patterns ({}) from {} {} frames of zone {} to {dir}",
        c.patterns,
        classes.join(", "),
        c.frames,
        match source {
            Source::Render => "rendered",
            Source::Drawn => "drawn",
        },
        spec.zone
    );
    let mut files = Vec::new();
    if formats.csv {
        files.push("patterns.csv".to_string());
    }
    if formats.coco {
        files.push(format!("coco.json ({} annotations)", c.annotations));
    }
    if formats.png {
        files.push(format!(
            "frames/ ({} PNG frames and their truth JSON)",
            c.frames
        ));
    }
    files.push("manifest.json".into());
    outln!("  files: {}", files.join(", "));
    outln!(
        "  recognition: {} pieces matched no part, {} parts in view were missed",
        c.unmatched_pieces,
        c.missed_parts
    );
    let made_patterns = c.patterns as f64 * outcome.frames_made as f64 / c.frames.max(1) as f64;
    outln!(
        "  {} frames made, {} kept from an earlier run, in {:.2} s ({:.1} patterns/s, {} jobs)",
        outcome.frames_made,
        outcome.frames_kept,
        elapsed_s,
        made_patterns / elapsed_s.max(1e-9),
        args.jobs
    );
    Ok(0)
}

/// Trains a network epoch by epoch, printing each epoch's figures, and saves it.
pub fn run_train(args: &TrainArgs) -> anyhow::Result<i32> {
    let read_started = Instant::now();
    let data = read_dataset(&args.data)?;
    let read_s = read_started.elapsed().as_secs_f64();
    let params = Params::with_vigilance(args.vigilance);
    let mut net = FuzzyArtmap::new(data.dimension(), params)?;
    outln!(
        "training on {} patterns of {} features, {} classes; vigilance {}",
        data.len(),
        data.dimension(),
        data.classes().len(),
        args.vigilance
    );
    // The network's own time: the epochs' presentations, not the CSV nor the accuracy
    // evaluations printed between them.
    let (mut train_s, mut presentations) = (0.0, 0usize);
    for epoch in 0..args.epochs {
        let started = Instant::now();
        let stats = net.train_epoch_shuffled(&data, args.seed.wrapping_add(epoch as u64))?;
        train_s += started.elapsed().as_secs_f64();
        presentations += stats.patterns;
        let fit = net.evaluate(&data)?;
        outln!(
            "epoch {:>3}: training accuracy {:>7.3}% (on-line {:>7.3}%), categories {}",
            epoch + 1,
            100.0 * fit.accuracy,
            100.0 * stats.accuracy_before_learning,
            stats.categories
        );
        if stats.converged() {
            outln!("converged: the epoch changed no weight");
            break;
        }
    }
    outln!(
        "training time: {:.3} ms in all, {:.3} µs per pattern ({} presentations; the CSV \
         took {:.1} ms to read, not counted)",
        1e3 * train_s,
        1e6 * train_s / presentations.max(1) as f64,
        presentations,
        1e3 * read_s
    );
    write_atomic(&args.out, net.to_json_string().as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    outln!("wrote {}", args.out.display());
    Ok(0)
}

/// Classifies labelled patterns and prints the accuracy and the confusion matrix.
pub fn run_classify(args: &ClassifyArgs) -> anyhow::Result<i32> {
    let read_started = Instant::now();
    let net = read_model(&args.model)?;
    let data = read_dataset(&args.data)?;
    let read_s = read_started.elapsed().as_secs_f64();
    net.check_dimension(data.dimension())
        .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", args.data.display())))?;
    // The network's own time, apart from reading the files.
    let started = Instant::now();
    let confusion = net.confusion(&data)?;
    let classify_s = started.elapsed().as_secs_f64();
    let fit = confusion.evaluation;
    let (rows, cols) = (&confusion.true_classes, &confusion.predicted_classes);
    outln!(
        "accuracy: {:.3}% ({} of {} patterns)",
        100.0 * fit.accuracy,
        fit.correct,
        fit.patterns
    );
    outln!("confusion matrix (rows: true class, columns: predicted class):");
    let w = rows
        .iter()
        .chain(cols)
        .map(|s| s.len())
        .max()
        .unwrap_or(4)
        .max(6);
    out!("  {:<w$}", "");
    for c in cols {
        out!(" {c:>w$}");
    }
    outln!(" {:>w$}", "none");
    for (r, name) in rows.iter().enumerate() {
        out!("  {name:<w$}");
        for v in &confusion.counts[r] {
            out!(" {v:>w$}");
        }
        outln!();
    }
    outln!(
        "classification time: {:.3} ms in all, {:.3} µs per pattern ({} categories; the \
         files took {:.1} ms to read, not counted)",
        1e3 * classify_s,
        1e6 * classify_s / data.len().max(1) as f64,
        net.categories(),
        1e3 * read_s
    );
    Ok(0)
}
