//! `twin merge`: the parts of a sharded batch (`twin run --shard K/N`) into the outputs of
//! one unsharded run.

use super::InputError;
use super::run::{MANIFEST_FILE, write, write_outputs};
use crate::experiment::CycleRecord;
use crate::experiment::report::{self, CycleFrames};
use crate::experiment::shard::{self, Shard, ShardManifest};
use anyhow::Context;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

/// What `twin merge` reads of a part's table1.json.
#[derive(Deserialize)]
struct PartTable {
    format: String,
    cycles: Vec<CycleRecord>,
}

/// One part as read from its folder.
struct Part {
    dir: PathBuf,
    manifest: ShardManifest,
    records: Vec<CycleRecord>,
}

fn bad(path: &Path, what: impl std::fmt::Display) -> anyhow::Error {
    InputError(anyhow::anyhow!("{}: {what}", path.display())).into()
}

fn read_part(dir: &Path) -> anyhow::Result<Part> {
    let manifest_path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&manifest_path).map_err(|e| {
        bad(
            &manifest_path,
            format!("cannot read the part's manifest ({e}); is it the --out of a `twin run`?"),
        )
    })?;
    let manifest: ShardManifest = serde_json::from_str(&text)
        .map_err(|e| bad(&manifest_path, format!("not a part's manifest: {e}")))?;
    let table_path = dir.join("table1.json");
    let text = std::fs::read_to_string(&table_path)
        .map_err(|e| bad(&table_path, format!("cannot read: {e}")))?;
    let table: PartTable = serde_json::from_str(&text)
        .map_err(|e| bad(&table_path, format!("not a twin table1.json: {e}")))?;
    if table.format != crate::experiment::table::JSON_FORMAT {
        return Err(bad(
            &table_path,
            format!(
                "format `{}`, expected `{}`",
                table.format,
                crate::experiment::table::JSON_FORMAT
            ),
        ));
    }
    let held: Vec<usize> = table.cycles.iter().map(|r| r.cycle).collect();
    if held != manifest.cycles {
        return Err(bad(
            &table_path,
            format!(
                "holds {} cycles, but its manifest says shard {} holds {}; the part is \
                 incomplete or was edited",
                held.len(),
                manifest.shard,
                manifest.cycles.len()
            ),
        ));
    }
    Ok(Part {
        dir: dir.to_path_buf(),
        manifest,
        records: table.cycles,
    })
}

/// Copies a part's frames into the merged folder.
fn copy_frames(from: &Path, to: &Path) -> anyhow::Result<()> {
    let dir = from.join("frames");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok(());
    };
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let path = entry.path();
        if !path.is_file() {
            continue;
        }
        let bytes =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        write(&to.join("frames").join(entry.file_name()), &bytes)?;
    }
    Ok(())
}

/// Merges the parts, writes the outputs and prints Table 1 with the summary.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let parts = args
        .parts
        .iter()
        .map(|d| read_part(d))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let named: Vec<(String, &ShardManifest)> = parts
        .iter()
        .map(|p| (p.dir.display().to_string(), &p.manifest))
        .collect();
    let order = shard::check_named_parts(&named).map_err(|e| InputError(e.into()))?;

    let frames_dir = args.out.join("frames");
    std::fs::create_dir_all(&frames_dir)
        .with_context(|| format!("cannot create {}", frames_dir.display()))?;
    let mut records: Vec<CycleRecord> = Vec::new();
    for &i in &order {
        records.extend(parts[i].records.iter().cloned());
        copy_frames(&parts[i].dir, &args.out)?;
    }
    records.sort_by_key(|r| r.cycle);

    // The report shows the frames the parts rendered (the first cycles and every failed
    // one, as each part's run chose them), so the list is the frames present.
    let present: BTreeSet<String> = std::fs::read_dir(&frames_dir)
        .with_context(|| format!("cannot list {}", frames_dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| format!("frames/{}", e.file_name().to_string_lossy()))
        .collect();
    let frames: Vec<CycleFrames> = records
        .iter()
        .filter_map(|r| {
            let zone = |z: u8| Some(report::frame_file(r.cycle, z)).filter(|f| present.contains(f));
            let shown = CycleFrames {
                cycle: r.cycle,
                zone1: zone(1),
                zone2: zone(2),
            };
            (shown.zone1.is_some() || shown.zone2.is_some() || r.failure.is_some()).then_some(shown)
        })
        .collect();

    let first = &parts[order[0]].manifest;
    let mut whole = ShardManifest::new(
        first.arguments.clone(),
        first.seed,
        Shard::WHOLE,
        first.total_cycles,
    );
    whole.version.clone_from(&first.version);
    let mut text = write_outputs(&args.out, &records, &frames, &whole)?;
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
