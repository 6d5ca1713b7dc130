//! A training set on disk: safe, resumable, and marked finished by its manifest.
//!
//! ```text
//! DIR/patterns.csv        the descriptor CSV that `twin train` reads (csv)
//! DIR/coco.json           COCO annotations of the frames (coco)
//! DIR/frames/NNNNNN.png   the frames (png), and beside each its ground truth (.json, the
//! DIR/frames/NNNNNN.json  schema of `twin recognize --json`)
//! DIR/manifest.json       arguments, version, counts, SHA-256 of every file: finished
//! DIR/.work/              while unfinished: the arguments and one record per frame made
//! ```
//!
//! Every file is written beside its place and renamed into it, so none is ever half
//! written. A frame's record is written last, after its files, with their SHA-256; a run
//! started again with the same arguments keeps every frame whose record and files agree,
//! makes the others, and ends with the same bytes as a run that was never stopped. The
//! number of jobs changes nothing: frames depend on their index only, and the set is the
//! shortest run of frames from the first that holds the patterns asked for.

use super::coco::{self, Annotation, Document};
use super::{DatasetError, DatasetSpec, FrameMaker};
use crate::artmap::Dataset;
use crate::io::output::write_atomic;
use crate::network::FeatureScale;
use crate::pool::{Flow, run_ordered};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The tag of `manifest.json`.
pub const MANIFEST_FORMAT: &str = "twin-dataset";
/// The version of the directory layout and the manifest.
pub const MANIFEST_VERSION: u32 = 1;

/// Which files a set is written as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Formats {
    /// `patterns.csv`.
    pub csv: bool,
    /// `coco.json`.
    pub coco: bool,
    /// `frames/*.png` and their truth `frames/*.json`.
    pub png: bool,
}

impl Formats {
    /// All three.
    pub const ALL: Formats = Formats {
        csv: true,
        coco: true,
        png: true,
    };

    /// The names, as the command line and the manifest spell them.
    pub fn names(&self) -> Vec<String> {
        [(self.csv, "csv"), (self.coco, "coco"), (self.png, "png")]
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, n)| n.to_string())
            .collect()
    }
}

/// What must be equal for a directory to be resumed or reused: the set, its formats and
/// the scene's text (by SHA-256), never the number of jobs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arguments {
    /// The set.
    #[serde(flatten)]
    pub spec: DatasetSpec,
    /// The files written (`csv`, `coco`, `png`).
    pub formats: Vec<String>,
    /// SHA-256 of the scene's TOML text.
    pub scene_sha256: String,
}

impl Arguments {
    /// The arguments of `spec` written as `formats` over the scene whose text is
    /// `scene_toml`.
    pub fn new(spec: &DatasetSpec, formats: Formats, scene_toml: &str) -> Arguments {
        Arguments {
            spec: spec.clone(),
            formats: formats.names(),
            scene_sha256: sha256_hex(scene_toml.as_bytes()),
        }
    }

    /// `key: X here, Y asked` for each argument in which `existing` (a directory's)
    /// differs from these (asked for).
    pub fn differences(&self, existing: &Arguments) -> Vec<String> {
        let (a, b) = (
            serde_json::to_value(self).unwrap_or_default(),
            serde_json::to_value(existing).unwrap_or_default(),
        );
        let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
            return vec!["the arguments".into()];
        };
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .filter(|k| a.get(*k) != b.get(*k))
            .map(|k| {
                let show = |v: Option<&serde_json::Value>| {
                    v.map_or("(none)".to_string(), |v| v.to_string())
                };
                format!("{k}: {} here, {} asked", show(b.get(k)), show(a.get(k)))
            })
            .collect()
    }
}

/// The counts of a finished set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Frames made.
    pub frames: usize,
    /// Patterns in `patterns.csv`.
    pub patterns: usize,
    /// Patterns per class.
    pub per_class: BTreeMap<String, usize>,
    /// COCO annotations.
    pub annotations: usize,
    /// Pieces the pipeline found that matched no part (left out).
    pub unmatched_pieces: usize,
    /// Parts in view that the pipeline missed.
    pub missed_parts: usize,
}

/// One file of a finished set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileEntry {
    /// Path relative to the set's directory, `/`-separated.
    pub path: String,
    /// Size, bytes.
    pub bytes: u64,
    /// SHA-256, lower-case hex.
    pub sha256: String,
}

/// `manifest.json`: what marks a set finished.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// [`MANIFEST_VERSION`].
    pub format_version: u32,
    /// The `twin` version that made the set.
    pub twin_version: String,
    /// The arguments.
    pub arguments: Arguments,
    /// The counts.
    pub counts: Counts,
    /// Every file but the manifest, sorted by path.
    pub files: Vec<FileEntry>,
}

/// What one frame left behind, written after its files: enough to assemble the set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct FrameRecord {
    index: usize,
    seed: u64,
    light_gain: f64,
    width: u32,
    height: u32,
    /// The network features of each labelled pattern, and its label.
    features: Vec<Vec<f32>>,
    labels: Vec<String>,
    /// The COCO annotations (ids filled in on assembly).
    annotations: Vec<Annotation>,
    unmatched_pieces: usize,
    missed_parts: usize,
    /// The frame's files (relative paths) and their SHA-256.
    files: BTreeMap<String, String>,
}

/// How far a build is: frames finished (made or kept) and the patterns they hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Frames finished so far, this run and before.
    pub frames: usize,
    /// Patterns in them.
    pub patterns: usize,
    /// Patterns asked for.
    pub target: usize,
}

/// What a build did.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The set's manifest.
    pub manifest: Manifest,
    /// Whether the directory already held this finished set (nothing was made).
    pub already_finished: bool,
    /// Frames made by this run.
    pub frames_made: usize,
    /// Frames kept from an interrupted run.
    pub frames_kept: usize,
}

/// Why a set could not be built.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The directory holds something else.
    #[error("{dir}: {message}")]
    Refused {
        /// The directory.
        dir: PathBuf,
        /// Why it is not used.
        message: String,
    },
    /// A frame could not be made.
    #[error(transparent)]
    Frame(#[from] DatasetError),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn frame_stem(index: usize) -> String {
    format!("frames/{index:06}")
}

fn record_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(".work").join(format!("{index:06}.json"))
}

fn write(dir: &Path, rel: &str, bytes: &[u8]) -> Result<(), StoreError> {
    let path = dir.join(rel);
    write_atomic(&path, bytes).map_err(io_err(&path))
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| e.to_string())
}

/// Builds (or finishes, or checks) the set of `args` in `dir` with `jobs` threads,
/// calling `progress` as frames finish.
pub fn build(
    dir: &Path,
    args: &Arguments,
    scene: &Scene,
    jobs: usize,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Outcome, StoreError> {
    let spec = &args.spec;
    spec.validate()?;
    let formats = Formats {
        csv: args.formats.iter().any(|f| f == "csv"),
        coco: args.formats.iter().any(|f| f == "coco"),
        png: args.formats.iter().any(|f| f == "png"),
    };
    if let Some(done) = existing(dir, args)? {
        return Ok(done);
    }
    for sub in [".work", "frames"] {
        let p = dir.join(sub);
        std::fs::create_dir_all(&p).map_err(io_err(&p))?;
    }
    remove_stale_temporaries(dir)?;
    let text = serde_json::to_string_pretty(args).unwrap_or_default() + "\n";
    write(dir, ".work/arguments.json", text.as_bytes())?;

    // Frames are handed out by index; each worker keeps a frame whose record and files
    // agree, or makes it. The run stops once the frames from the first hold the patterns.
    let per_frame = spec.shapes.len();
    let limit = 2 * spec.patterns.div_ceil(per_frame) + 16;
    let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
    let (mut made, mut kept) = (0, 0);
    run_ordered(
        limit,
        jobs.clamp(1, 64),
        // The maker (and its renderer) only for a worker that has a frame to make.
        || Ok::<_, StoreError>(None),
        |maker: &mut Option<FrameMaker>, i| match load_record(dir, i) {
            Some(r) => Ok((r.labels.len(), false)),
            None => {
                if maker.is_none() {
                    *maker = Some(FrameMaker::new(spec, scene)?);
                }
                let m = maker.as_mut().unwrap_or_else(|| unreachable!("made above"));
                Ok((make_frame(dir, m, i, formats)?, true))
            }
        },
        |i, (n, was_made)| {
            if was_made {
                made += 1;
            } else {
                kept += 1;
            }
            counts.insert(i, n);
            progress(Progress {
                frames: counts.len(),
                patterns: counts.values().sum(),
                target: spec.patterns,
            });
            Ok(match prefix_frames(&counts, spec.patterns) {
                Some(_) => Flow::Stop,
                None => Flow::Continue,
            })
        },
    )?;
    let Some(frames) = prefix_frames(&counts, spec.patterns) else {
        return Err(DatasetError::Spec(format!(
            "only {} patterns from {} frames: the pipeline recognises too few parts under \
             these arguments",
            counts.values().sum::<usize>(),
            counts.len()
        ))
        .into());
    };
    // Frames past the set (made by a job that ran ahead) are not part of it.
    for &i in counts.keys().filter(|&&i| i >= frames) {
        for p in [
            record_path(dir, i),
            dir.join(frame_stem(i) + ".png"),
            dir.join(frame_stem(i) + ".json"),
        ] {
            if p.exists() {
                std::fs::remove_file(&p).map_err(io_err(&p))?;
            }
        }
    }
    let manifest = assemble(dir, args, formats, frames)?;
    let work = dir.join(".work");
    std::fs::remove_dir_all(&work).map_err(io_err(&work))?;
    if !formats.png {
        let f = dir.join("frames");
        let _ = std::fs::remove_dir(&f);
    }
    Ok(Outcome {
        manifest,
        already_finished: false,
        frames_made: made.min(frames),
        frames_kept: kept,
    })
}

/// The number of frames, from the first, whose patterns reach `target`; `None` while a
/// frame before that is missing or they fall short.
fn prefix_frames(counts: &BTreeMap<usize, usize>, target: usize) -> Option<usize> {
    let mut sum = 0;
    for (expected, (&i, &n)) in counts.iter().enumerate() {
        if i != expected {
            return None;
        }
        sum += n;
        if sum >= target {
            return Some(i + 1);
        }
    }
    None
}

/// A finished set of these arguments (checked against its manifest), a refusal of a
/// directory that holds anything else, or `None` to go on building.
fn existing(dir: &Path, args: &Arguments) -> Result<Option<Outcome>, StoreError> {
    let refuse = |message: String| StoreError::Refused {
        dir: dir.to_path_buf(),
        message,
    };
    let other = |theirs: &Arguments, what: &str| {
        refuse(format!(
            "holds {what} made with other arguments ({}); choose another --out or remove it",
            args.differences(theirs).join("; ")
        ))
    };
    let manifest_path = dir.join("manifest.json");
    if manifest_path.exists() {
        let m: Manifest = read_json(&manifest_path)
            .map_err(|e| refuse(format!("manifest.json is not a dataset manifest: {e}")))?;
        if m.format != MANIFEST_FORMAT || m.format_version != MANIFEST_VERSION {
            return Err(refuse(format!(
                "manifest.json is {} version {}, not {MANIFEST_FORMAT} version \
                 {MANIFEST_VERSION}",
                m.format, m.format_version
            )));
        }
        if m.arguments != *args {
            return Err(other(&m.arguments, "a finished dataset"));
        }
        for f in &m.files {
            let p = dir.join(&f.path);
            let bytes = std::fs::read(&p).map_err(io_err(&p))?;
            if sha256_hex(&bytes) != f.sha256 {
                return Err(refuse(format!(
                    "{} does not match its SHA-256 in manifest.json (changed since)",
                    f.path
                )));
            }
        }
        return Ok(Some(Outcome {
            manifest: m,
            already_finished: true,
            frames_made: 0,
            frames_kept: 0,
        }));
    }
    let args_path = dir.join(".work").join("arguments.json");
    if args_path.exists() {
        let theirs: Arguments = read_json(&args_path).map_err(|e| {
            refuse(format!(
                ".work/arguments.json is not readable ({e}); remove the directory"
            ))
        })?;
        if theirs != *args {
            return Err(other(&theirs, "an unfinished dataset"));
        }
        return Ok(None);
    }
    match std::fs::read_dir(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_err(dir)(e)),
        Ok(mut entries) => match entries.next() {
            None => Ok(None),
            Some(_) => Err(refuse(
                "is not empty and holds no dataset (no manifest.json): choose another --out".into(),
            )),
        },
    }
}

/// Removes what an interrupted [`write_atomic`] left: hidden `.NAME.PID.tmp` files.
fn remove_stale_temporaries(dir: &Path) -> Result<(), StoreError> {
    for sub in [dir.to_path_buf(), dir.join("frames"), dir.join(".work")] {
        let Ok(entries) = std::fs::read_dir(&sub) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.ends_with(".tmp") {
                let p = e.path();
                std::fs::remove_file(&p).map_err(io_err(&p))?;
            }
        }
    }
    Ok(())
}

/// The record of frame `index` if it is whole and its files are those it names.
fn load_record(dir: &Path, index: usize) -> Option<FrameRecord> {
    let r: FrameRecord = read_json(&record_path(dir, index)).ok()?;
    let files_agree = r.files.iter().all(|(rel, sha)| {
        std::fs::read(dir.join(rel)).is_ok_and(|bytes| sha256_hex(&bytes) == *sha)
    });
    (r.index == index && r.labels.len() == r.features.len() && files_agree).then_some(r)
}

/// Makes frame `index`, writes its files, then its record; the number of its patterns.
fn make_frame(
    dir: &Path,
    maker: &mut FrameMaker,
    index: usize,
    formats: Formats,
) -> Result<usize, StoreError> {
    let frame = maker.make(index)?;
    let mut files = BTreeMap::new();
    if formats.png {
        let stem = frame_stem(index);
        let mut png = Vec::new();
        image::DynamicImage::ImageLuma8(frame.image.clone())
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| io_err(&dir.join(&stem))(std::io::Error::other(e)))?;
        let truth = serde_json::to_string_pretty(&frame.truth).unwrap_or_default() + "\n";
        for (rel, bytes) in [
            (stem.clone() + ".png", png),
            (stem + ".json", truth.into_bytes()),
        ] {
            write(dir, &rel, &bytes)?;
            files.insert(rel, sha256_hex(&bytes));
        }
    }
    let scale = FeatureScale::default();
    let (width, height) = frame.image.dimensions();
    let record = FrameRecord {
        index,
        seed: frame.seed,
        light_gain: frame.light_gain,
        width,
        height,
        features: frame
            .samples
            .iter()
            .map(|s| scale.features(&s.descriptor))
            .collect(),
        labels: frame
            .samples
            .iter()
            .map(|s| s.class.name().to_string())
            .collect(),
        annotations: frame
            .objects
            .iter()
            .filter_map(|o| coco::annotate(o, width, height))
            .collect(),
        unmatched_pieces: frame.unmatched_pieces,
        missed_parts: frame.missed_parts,
        files,
    };
    let text = serde_json::to_string(&record).unwrap_or_default();
    let rel = format!(".work/{index:06}.json");
    write(dir, &rel, text.as_bytes())?;
    Ok(record.labels.len())
}

/// Writes the set's CSV and COCO files from the records of its `frames` frames, then the
/// manifest, which lists them all.
fn assemble(
    dir: &Path,
    args: &Arguments,
    formats: Formats,
    frames: usize,
) -> Result<Manifest, StoreError> {
    let spec = &args.spec;
    let scale = FeatureScale::default();
    let mut data =
        Dataset::with_columns(scale.columns()).map_err(|e| DatasetError::Spec(e.to_string()))?;
    let mut counts = Counts {
        frames,
        patterns: 0,
        per_class: BTreeMap::new(),
        annotations: 0,
        unmatched_pieces: 0,
        missed_parts: 0,
    };
    let mut doc = Document {
        info: coco::Info {
            description: format!(
                "twin dataset: {} {} frames of zone {}, seed {}",
                frames,
                match spec.source {
                    super::Source::Render => "rendered",
                    super::Source::Drawn => "drawn",
                },
                spec.zone,
                spec.seed
            ),
            version: env!("CARGO_PKG_VERSION").to_string(),
        },
        images: Vec::new(),
        annotations: Vec::new(),
        categories: coco::categories(spec.zone),
    };
    let mut files: Vec<String> = Vec::new();
    for i in 0..frames {
        let path = record_path(dir, i);
        let r: FrameRecord = read_json(&path)
            .map_err(|e| io_err(&path)(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        for (f, label) in r.features.iter().zip(&r.labels) {
            if data.len() < spec.patterns {
                data.push(f, label)
                    .map_err(|e| DatasetError::Spec(e.to_string()))?;
                *counts.per_class.entry(label.clone()).or_default() += 1;
            }
        }
        counts.unmatched_pieces += r.unmatched_pieces;
        counts.missed_parts += r.missed_parts;
        let image_id = i as u64 + 1;
        doc.images.push(coco::Image {
            id: image_id,
            file_name: frame_stem(i) + ".png",
            width: r.width,
            height: r.height,
            light_gain: r.light_gain,
        });
        for mut a in r.annotations {
            a.id = doc.annotations.len() as u64 + 1;
            a.image_id = image_id;
            doc.annotations.push(a);
        }
        files.extend(r.files.keys().cloned());
    }
    counts.patterns = data.len();
    counts.annotations = doc.annotations.len();
    if formats.csv {
        write(dir, "patterns.csv", data.to_csv_string().as_bytes())?;
        files.push("patterns.csv".into());
    }
    if formats.coco {
        let text = serde_json::to_string(&doc).unwrap_or_default() + "\n";
        write(dir, "coco.json", text.as_bytes())?;
        files.push("coco.json".into());
    }
    files.sort();
    let mut entries = Vec::with_capacity(files.len());
    for rel in files {
        let p = dir.join(&rel);
        let bytes = std::fs::read(&p).map_err(io_err(&p))?;
        entries.push(FileEntry {
            path: rel,
            bytes: bytes.len() as u64,
            sha256: sha256_hex(&bytes),
        });
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        format_version: MANIFEST_VERSION,
        twin_version: env!("CARGO_PKG_VERSION").into(),
        arguments: args.clone(),
        counts,
        files: entries,
    };
    let text = serde_json::to_string_pretty(&manifest).unwrap_or_default() + "\n";
    write(dir, "manifest.json", text.as_bytes())?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_set_is_the_shortest_prefix_that_holds_the_patterns() {
        let counts: BTreeMap<usize, usize> = [(0, 3), (1, 2), (2, 3), (4, 3)].into();
        assert_eq!(prefix_frames(&counts, 5), Some(2));
        assert_eq!(prefix_frames(&counts, 8), Some(3));
        // Frame 3 is not made yet: frame 4 cannot count.
        assert_eq!(prefix_frames(&counts, 9), None);
    }

    #[test]
    fn sha256_matches_the_standard_test_vector() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
