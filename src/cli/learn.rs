//! `twin dataset`, `twin train` and `twin classify`: training sets and the network.

use super::InputError;
use crate::artmap::{Dataset, FuzzyArtmap, Params};
use crate::dataset;
use crate::network::FeatureScale;
use crate::output::write_atomic;
use anyhow::Context;
use std::path::{Path, PathBuf};

/// Arguments of `twin dataset`.
#[derive(clap::Args, Debug)]
pub struct DatasetArgs {
    /// Number of patterns (rounded up to whole frames of three parts, one per class).
    #[arg(long, default_value_t = 2808)]
    pub count: usize,
    /// Seed of every random choice (poses, sizes, light, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads drawing and recognising frames (the output does not depend on it).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// The CSV file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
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

/// Reads a text file, as an input error naming the file.
pub(super) fn read_text(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        InputError(anyhow::anyhow!(
            "{}: cannot read the file: {e}",
            path.display()
        ))
        .into()
    })
}

fn read_dataset(path: &Path) -> anyhow::Result<Dataset> {
    let text = read_text(path)?;
    Dataset::from_csv_str(&text)
        .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", path.display())).into())
}

/// Reads a model file, as an input error naming the file.
pub(super) fn read_model(path: &Path) -> anyhow::Result<FuzzyArtmap> {
    let text = read_text(path)?;
    FuzzyArtmap::from_json_str(&text)
        .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", path.display())).into())
}

/// Generates a training set and writes it as CSV.
pub fn run_dataset(args: &DatasetArgs) -> anyhow::Result<i32> {
    let samples = dataset::generate(args.count, args.seed, args.threads)?;
    let data = FeatureScale::default().dataset(&samples)?;
    write_atomic(&args.out, data.to_csv_string().as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    outln!(
        "wrote {} patterns of {} features ({}) to {}",
        data.len(),
        data.dimension(),
        data.classes().join(", "),
        args.out.display()
    );
    Ok(0)
}

/// Trains a network epoch by epoch, printing each epoch's figures, and saves it.
pub fn run_train(args: &TrainArgs) -> anyhow::Result<i32> {
    let data = read_dataset(&args.data)?;
    let params = Params::with_vigilance(args.vigilance);
    let mut net = FuzzyArtmap::new(data.dimension(), params)?;
    outln!(
        "training on {} patterns of {} features, {} classes; vigilance {}",
        data.len(),
        data.dimension(),
        data.classes().len(),
        args.vigilance
    );
    for epoch in 0..args.epochs {
        let stats = net.train_epoch_shuffled(&data, args.seed.wrapping_add(epoch as u64))?;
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
    write_atomic(&args.out, net.to_json_string().as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    outln!("wrote {}", args.out.display());
    Ok(0)
}

/// Classifies labelled patterns and prints the accuracy and the confusion matrix.
pub fn run_classify(args: &ClassifyArgs) -> anyhow::Result<i32> {
    let net = read_model(&args.model)?;
    let data = read_dataset(&args.data)?;
    net.check_dimension(data.dimension())
        .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", args.data.display())))?;
    // Rows: the true class (the data's classes); columns: the network's classes, then
    // patterns it could not place.
    let cols: Vec<String> = net.labels().to_vec();
    let rows: Vec<String> = data.classes().to_vec();
    let mut matrix = vec![vec![0usize; cols.len() + 1]; rows.len()];
    let mut correct = 0;
    for i in 0..data.len() {
        let predicted = net.predict(data.row(i)).map(|p| p.label);
        let col = predicted.unwrap_or(cols.len());
        matrix[data.target(i)][col] += 1;
        if predicted.map(|l| cols[l].as_str()) == Some(data.class_of(i)) {
            correct += 1;
        }
    }
    let acc = if data.is_empty() {
        0.0
    } else {
        correct as f64 / data.len() as f64
    };
    outln!(
        "accuracy: {:.3}% ({} of {} patterns)",
        100.0 * acc,
        correct,
        data.len()
    );
    outln!("confusion matrix (rows: true class, columns: predicted class):");
    let w = rows
        .iter()
        .chain(&cols)
        .map(|s| s.len())
        .max()
        .unwrap_or(4)
        .max(6);
    out!("  {:<w$}", "");
    for c in &cols {
        out!(" {c:>w$}");
    }
    outln!(" {:>w$}", "none");
    for (r, name) in rows.iter().enumerate() {
        out!("  {name:<w$}");
        for v in &matrix[r] {
            out!(" {v:>w$}");
        }
        outln!();
    }
    Ok(0)
}
