//! What every command shares: reading its input files (as input errors that name the
//! file), writing its outputs atomically, and the progress bar on stderr.

use super::InputError;
use crate::artmap::{Dataset, FuzzyArtmap};
use crate::experiment::bounds::{Bounds, JUNIT_FILE};
use crate::io::output::write_atomic;
use crate::scene::{DEFAULT_SCENE_TOML, Scene};
use crate::vision::Classifier;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::Arc;

/// Writes an output file atomically, as an error naming it.
pub(super) fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomic(path, bytes).with_context(|| format!("cannot write {}", path.display()))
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

/// Reads a labelled CSV set, as an input error naming the file.
pub(super) fn read_dataset(path: &Path) -> anyhow::Result<Dataset> {
    let text = read_text(path)?;
    Dataset::from_csv_str(&text)
        .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", path.display())).into())
}

/// Reads a model file, as an input error naming the file.
pub(super) fn read_model(path: &Path) -> anyhow::Result<FuzzyArtmap> {
    model_of(path, &read_text(path)?)
}

fn model_of(path: &Path, json: &str) -> anyhow::Result<FuzzyArtmap> {
    FuzzyArtmap::from_json_str(json)
        .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", path.display())).into())
}

/// The network that names the parts in the cell (`twin run`, `twin serve`), with the text
/// of its model file: the built-in model (and no text), or a model file (an input error
/// naming the file when it is not one).
pub(super) fn cell_classifier(
    model: Option<&Path>,
) -> anyhow::Result<(Arc<dyn Classifier + Send + Sync>, Option<String>)> {
    Ok(match model {
        None => (
            Arc::new(crate::network::cell_classifier().context("the built-in model")?),
            None,
        ),
        Some(path) => {
            let json = read_text(path)?;
            let classifier = crate::network::ArtmapClassifier::new(
                model_of(path, &json)?,
                crate::network::FeatureScale::default(),
            )
            .map_err(|e| InputError(anyhow::anyhow!("{}: {e}", path.display())))?;
            (Arc::new(classifier), Some(json))
        }
    })
}

/// The scene a command names, or the built-in one, with its TOML text (what a manifest
/// hashes).
pub(super) fn load_scene(path: Option<&Path>) -> anyhow::Result<(Scene, String)> {
    match path {
        None => Ok((Scene::default(), DEFAULT_SCENE_TOML.to_string())),
        Some(p) => {
            let text = read_text(p)?;
            let scene = Scene::from_toml_str(&text, &p.display().to_string())
                .map_err(|e| InputError(e.into()))?;
            Ok((scene, text))
        }
    }
}

/// A progress bar on stderr of `len` steps of `what`, or a hidden one when stderr is not
/// a terminal (a log, a pipe): nothing but the results goes there then.
pub(super) fn progress_bar(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    let style = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what} ({{per_sec}}, {{eta}} left)"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style.progress_chars("=> "));
    bar
}

/// What tells this build of `twin` from another of the same version: the size and the
/// modification time of the running binary (a rebuild changes them), or the version alone
/// when the binary cannot be found.
pub(super) fn build_id() -> String {
    let meta = std::env::current_exe().and_then(std::fs::metadata);
    match meta {
        Ok(m) => {
            let modified = m
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos());
            format!("{} {}:{modified}", env!("CARGO_PKG_VERSION"), m.len())
        }
        Err(_) => env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// The bounds `--bounds` names: a file when a file of that name exists, else the inline
/// form; an input error naming it when they cannot be used.
pub(super) fn read_bounds(spec: &str) -> anyhow::Result<Bounds> {
    let path = std::path::Path::new(spec);
    if path.is_file() {
        let text = read_text(path)?;
        return Bounds::from_toml_str(&text, &path.display().to_string())
            .map_err(|e| InputError(e.into()).into());
    }
    if !spec.contains('=') {
        return Err(InputError(anyhow::anyhow!(
            "--bounds {spec}: no such file, and not KEY=VALUE bounds (docs/bounds.md)"
        ))
        .into());
    }
    Bounds::from_spec(spec, "--bounds").map_err(|e| InputError(e.into()).into())
}

/// Checks `bounds` (when given) on a whole batch's `records`: writes junit.xml in `out`,
/// adds the bounds' lines to `text`, and gives the exit code (1 when one is broken).
pub(super) fn check_bounds(
    bounds: Option<&Bounds>,
    records: &[crate::experiment::CycleRecord],
    out: &Path,
    text: &mut String,
) -> anyhow::Result<i32> {
    use std::fmt::Write as _;
    let Some(bounds) = bounds else {
        return Ok(0);
    };
    let report = bounds.evaluate(records);
    let junit = out.join(JUNIT_FILE);
    write(&junit, report.junit_xml().as_bytes())?;
    text.push_str(&report.text());
    let _ = writeln!(text, "junit: {}", junit.display());
    Ok(if report.broken() > 0 {
        super::EXIT_BOUNDS_BROKEN
    } else {
        0
    })
}
