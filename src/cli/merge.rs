//! `twin merge`: the parts of a sharded batch (`twin run --shard K/N`) into the outputs of
//! one unsharded run.

use super::InputError;
use crate::experiment::CycleRecord;
use crate::experiment::outputs::{self, Part};
use crate::experiment::shard::{self, Shard, ShardManifest};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `twin merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The parts' folders (each the --out of one `twin run --shard K/N`), in any order.
    #[arg(required = true, value_name = "DIR")]
    pub parts: Vec<PathBuf>,
    /// The folder for the merged table1.csv, table1.json, figures, report.html and frames.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Merges the parts, writes the outputs and prints Table 1 with the summary.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let parts = args
        .parts
        .iter()
        .map(|d| outputs::read_part(d).map_err(|e| InputError(e.into())))
        .collect::<Result<Vec<Part>, _>>()?;
    let named: Vec<(String, &ShardManifest)> = parts
        .iter()
        .map(|p| (p.dir.display().to_string(), &p.manifest))
        .collect();
    let order = shard::check_named_parts(&named).map_err(|e| InputError(e.into()))?;

    outputs::create_folders(&args.out)?;
    let mut records: Vec<CycleRecord> = Vec::new();
    for &i in &order {
        records.extend(parts[i].records.iter().cloned());
        outputs::copy_frames(&parts[i].dir, &args.out)?;
    }
    records.sort_by_key(|r| r.cycle);
    let frames = outputs::frames_present(&args.out, &records)?;

    let first = &parts[order[0]].manifest;
    let mut whole = ShardManifest::new(
        first.arguments.clone(),
        first.seed,
        Shard::WHOLE,
        first.total_cycles,
    );
    whole.version.clone_from(&first.version);
    let mut text = outputs::write_outputs(&args.out, &records, &frames, &whole)?;
    let _ = writeln!(
        text,
        "merged {} parts ({} cycles) into {}",
        parts.len(),
        records.len(),
        args.out.display()
    );
    let _ = writeln!(text, "report: {}", args.out.join("report.html").display());
    out!("{text}");
    Ok(0)
}
