//! `twin experiment learning`: the chapter's learning experiments (7.1) on rendered
//! training sets, with figure 16 and the chapter's figures beside ours.

use super::common::{load_scene, progress_bar, read_text, write};
use crate::artmap::Dataset;
use crate::dataset::store::{self, Arguments, Formats};
use crate::experiment::learning::{self, Config};
use std::path::PathBuf;
use std::time::Instant;

/// The experiments of `twin experiment`.
#[derive(clap::Subcommand, Debug)]
pub enum Experiment {
    /// Section 7.1: Fuzzy ARTMAP on 2808 rendered patterns (figure 16), the 216-pattern
    /// base recognising other parts on-line, and a vigilance sweep.
    ///
    /// Makes its training sets under DIR/data (resumable; kept for the next run), then
    /// writes DIR/figure16.png, DIR/figure16.svg and DIR/learning.json, and prints the
    /// chapter's figures beside ours.
    Learning(LearningArgs),
}

/// Arguments of `twin experiment learning`.
#[derive(clap::Args, Debug)]
pub struct LearningArgs {
    /// Where the training sets, the figure and the results go.
    #[arg(long, value_name = "DIR", default_value = "target/experiment/learning")]
    pub out: PathBuf,
    /// Seed of the training sets and of the presentation orders.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Most epochs of any training.
    #[arg(long, default_value_t = 20)]
    pub max_epochs: usize,
    /// Patterns of the training set (figure 16 and the sweep).
    #[arg(long, default_value_t = learning::CHAPTER_TRAIN_PATTERNS)]
    pub train_patterns: usize,
    /// Patterns of the fresh test set, and of the on-line phase.
    #[arg(long, default_value_t = 936)]
    pub test_patterns: usize,
    /// Threads making frames (the results do not depend on it).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// The cell (TOML); the built-in default cell without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
}

/// Runs an experiment.
pub fn run(which: &Experiment) -> anyhow::Result<i32> {
    match which {
        Experiment::Learning(args) => run_learning(args),
    }
}

fn run_learning(args: &LearningArgs) -> anyhow::Result<i32> {
    let config = Config {
        seed: args.seed,
        max_epochs: args.max_epochs.max(1),
        train_patterns: args.train_patterns,
        test_patterns: args.test_patterns,
        online_patterns: args.test_patterns,
    };
    let (scene, text) = load_scene(args.scene.as_deref())?;
    let mut sets = Vec::new();
    for (name, spec) in learning::datasets(&config) {
        let dir = args.out.join("data").join(name);
        let arguments = Arguments::new(
            &spec,
            Formats {
                csv: true,
                coco: false,
                png: false,
            },
            &text,
        );
        let started = Instant::now();
        let bar = progress_bar(spec.patterns as u64, &format!("{name} patterns"));
        let outcome = store::build(&dir, &arguments, &scene, args.jobs, &|p| {
            bar.set_position(p.patterns.min(p.target) as u64)
        });
        bar.finish_and_clear();
        let outcome = outcome?;
        let c = &outcome.manifest.counts;
        outln!(
            "{name}: {} patterns from {} rendered frames in {} ({}; {} pieces unmatched, \
             {} parts missed)",
            c.patterns,
            c.frames,
            dir.display(),
            if outcome.already_finished {
                "made before".to_string()
            } else {
                format!("{:.1} s", started.elapsed().as_secs_f64())
            },
            c.unmatched_pieces,
            c.missed_parts
        );
        let csv = dir.join("patterns.csv");
        let text = read_text(&csv)?;
        let data =
            Dataset::from_csv_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
        sets.push(data);
    }
    let [train, test, base, stream] = <[Dataset; 4]>::try_from(sets)
        .map_err(|_| anyhow::anyhow!("the experiment needs four training sets"))?;
    let (results, timing) = learning::run(&train, &test, &base, &stream, &config)?;
    outln!();
    outln!("figure 16 (vigilance 0):");
    for e in &results.curve.epochs {
        outln!(
            "  epoch {:>2}: training accuracy {:>7.3}% (on-line {:>7.3}%), categories {}",
            e.epoch,
            100.0 * e.training_accuracy,
            100.0 * e.online_accuracy,
            e.categories
        );
    }
    outln!();
    for line in learning::summary(&results, &timing) {
        outln!("{line}");
    }
    let (svg, png) = learning::figure16(&results.curve)?;
    let json = serde_json::to_string_pretty(&results)? + "\n";
    for (name, bytes) in [
        ("figure16.svg", svg.as_bytes()),
        ("figure16.png", &png[..]),
        ("learning.json", json.as_bytes()),
    ] {
        write(&args.out.join(name), bytes)?;
    }
    outln!();
    outln!(
        "wrote {0}/figure16.png, {0}/figure16.svg and {0}/learning.json",
        args.out.display()
    );
    Ok(0)
}
