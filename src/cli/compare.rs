//! `twin compare`: two runs of one protocol, cycle by cycle, with a verdict per column.

use super::InputError;
use crate::experiment::compare;
use std::path::PathBuf;

/// Arguments of `twin compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run compared against (the --out of a `twin run` or `twin merge`).
    #[arg(value_name = "BASELINE_DIR")]
    pub baseline: PathBuf,
    /// The run compared (the same protocol, seed and scene; another model or recognizer).
    #[arg(value_name = "CANDIDATE_DIR")]
    pub candidate: PathBuf,
    /// The folder for compare.json and compare.html.
    #[arg(long, value_name = "DIR", default_value = "twin-compare")]
    pub out: PathBuf,
    /// Exit with code 1 when any column's verdict is `worse` (for CI).
    #[arg(long)]
    pub fail_if_worse: bool,
}

/// Reads both runs, refuses runs of different protocols, writes the comparison and prints
/// its table.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let input = |e: compare::CompareError| InputError(e.into());
    let baseline = compare::read_run(&args.baseline).map_err(input)?;
    let candidate = compare::read_run(&args.candidate).map_err(input)?;
    compare::check_comparable(&baseline, &candidate).map_err(input)?;
    let comparison = compare::compare(&baseline, &candidate);
    compare::write_outputs(&args.out, &comparison)?;
    out!("{}", comparison.text());
    outln!("report: {}", args.out.join("compare.html").display());
    let worse: Vec<&str> = comparison
        .columns
        .iter()
        .filter(|c| c.verdict == compare::Verdict::Worse)
        .map(|c| c.column.as_str())
        .collect();
    if args.fail_if_worse && !worse.is_empty() {
        eprintln!(
            "twin compare: the candidate is worse in {} (--fail-if-worse)",
            worse.join(", ")
        );
        return Ok(1);
    }
    Ok(0)
}
