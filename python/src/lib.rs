//! `twin._twin`: the pyo3 bindings under the `twin` Python package. Every function calls
//! the library as the command line does (src/cli); nothing of the twin is done here but
//! the conversion of arguments and results between Rust and Python.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pyo3::create_exception!(_twin, TwinError, PyException, "Any error of the twin.");
pyo3::create_exception!(
    _twin,
    SceneError,
    TwinError,
    "A scene file that cannot be read or is not a valid cell."
);
pyo3::create_exception!(
    _twin,
    FrameError,
    TwinError,
    "A frame that is not a 2-D C-contiguous uint8 array, or a frame file that cannot be read."
);
pyo3::create_exception!(
    _twin,
    PatternError,
    TwinError,
    "Patterns or labels the network cannot take (dtype, shape, contiguity, range)."
);
pyo3::create_exception!(
    _twin,
    ModelError,
    TwinError,
    "A model file that cannot be read or written, or a network that is not trained."
);
pyo3::create_exception!(
    _twin,
    RenderError,
    TwinError,
    "A frame that cannot be rendered (zone, light gain, graphics adapter)."
);
pyo3::create_exception!(
    _twin,
    RunError,
    TwinError,
    "A batch or a protocol that cannot be run, or outputs that cannot be written."
);
pyo3::create_exception!(
    _twin,
    DatasetError,
    TwinError,
    "A dataset that cannot be made (its arguments, its folder)."
);
pyo3::create_exception!(
    _twin,
    EnvError,
    TwinError,
    "An insertion episode that cannot be set up, or an action that is not one."
);

/// The error as the command line prints it (`{e:#}` of its chain).
fn message(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let more = s.to_string();
        if !text.contains(&more) {
            text.push_str(": ");
            text.push_str(&more);
        }
        source = s.source();
    }
    text
}

/// Python's `json.loads` of `text`: the dict of the command line's JSON files.
fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// What an object passed as an array is, for an error message: its type, dtype and shape.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into());
    let dtype = obj
        .getattr("dtype")
        .and_then(|d| d.str())
        .map(|s| s.to_string());
    let shape = obj
        .getattr("shape")
        .and_then(|s| s.str())
        .map(|s| s.to_string());
    match (dtype, shape) {
        (Ok(d), Ok(s)) => format!("a {ty} of dtype {d} and shape {s}"),
        _ => format!("a {ty}"),
    }
}

/// Runs `work` on a thread of its own with the GIL released, checking for Ctrl-C every
/// 50 ms: on an interrupt `cancel` is set (for work that can stop early) and
/// `KeyboardInterrupt` is raised at once.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    cancel: Arc<AtomicBool>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    // A receiver is not shared between threads; the mutex makes it so for the wait
    // without the GIL (only this thread ever locks it).
    let rx = std::sync::Mutex::new(rx);
    loop {
        let waited = py.detach(|| match rx.lock() {
            Ok(rx) => rx.recv_timeout(Duration::from_millis(50)),
            Err(_) => Err(std::sync::mpsc::RecvTimeoutError::Disconnected),
        });
        match waited {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(TwinError::new_err(
                    "the worker thread stopped without a result",
                ));
            }
        }
    }
}

/// A cell: the built-in default (scenes/cell.toml) or one read from a TOML file.
#[pyclass(frozen, module = "twin._twin")]
struct Scene {
    inner: twin::scene::Scene,
    toml: String,
    path: Option<PathBuf>,
}

#[pymethods]
impl Scene {
    /// The cell in `path` (TOML), or the built-in default cell when `path` is None.
    #[staticmethod]
    #[pyo3(signature = (path=None))]
    fn load(path: Option<PathBuf>) -> PyResult<Scene> {
        let Some(path) = path else {
            return Ok(Scene {
                inner: twin::scene::Scene::default(),
                toml: twin::scene::DEFAULT_SCENE_TOML.to_string(),
                path: None,
            });
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            SceneError::new_err(format!("{}: cannot read the file: {e}", path.display()))
        })?;
        let inner = twin::scene::Scene::from_toml_str(&text, &path.display().to_string())
            .map_err(|e| SceneError::new_err(message(&e)))?;
        Ok(Scene {
            inner,
            toml: text,
            path: Some(path),
        })
    }

    /// The scene's TOML text.
    #[getter]
    fn toml(&self) -> &str {
        &self.toml
    }

    /// The file the scene was read from (None for the built-in cell).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    fn __repr__(&self) -> String {
        match &self.path {
            Some(p) => format!("Scene.load({:?})", p.display().to_string()),
            None => "Scene.load()".into(),
        }
    }
}

/// The scene `scene` names: the default cell for None.
fn scene_or_default(scene: Option<&Bound<'_, Scene>>) -> twin::scene::Scene {
    scene.map_or_else(twin::scene::Scene::default, |s| s.get().inner.clone())
}

/// The frame array as an image, or the FrameError saying what is wrong with it.
fn frame_of(obj: &Bound<'_, PyAny>) -> PyResult<image::GrayImage> {
    let array: PyReadonlyArray2<'_, u8> = obj.extract().map_err(|_| {
        FrameError::new_err(format!(
            "a frame is a 2-D numpy array of dtype uint8 (height, width); got {}",
            describe(obj)
        ))
    })?;
    let shape = array.shape();
    let (h, w) = (shape[0], shape[1]);
    if h == 0 || w == 0 || h > 16384 || w > 16384 {
        return Err(FrameError::new_err(format!(
            "a frame of {w}x{h} pixels: each side must be 1 to 16384"
        )));
    }
    // as_slice takes a Fortran-ordered array too, whose rows it would misread.
    let pixels = Some(&array)
        .filter(|a| a.is_c_contiguous())
        .and_then(|a| a.as_slice().ok())
        .ok_or_else(|| {
            FrameError::new_err(
                "the frame array is not C-contiguous: pass numpy.ascontiguousarray(frame)",
            )
        })?;
    image::GrayImage::from_raw(w as u32, h as u32, pixels.to_vec())
        .ok_or_else(|| FrameError::new_err("the frame's pixels do not fill its shape"))
}

/// The image as a (height, width) uint8 array.
fn frame_to_py<'py>(py: Python<'py>, img: &image::GrayImage) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    PyArray1::from_slice(py, img.as_raw())
        .reshape([h, w])
        .map_err(|e| FrameError::new_err(e.to_string()))
}

/// Renders one frame of `zone` and its ground truth, as `twin render` does.
#[pyfunction]
#[pyo3(signature = (scene, zone, seed, light_gain=None))]
fn render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, Scene>,
    zone: i64,
    seed: u64,
    light_gain: Option<f64>,
) -> PyResult<(Bound<'py, PyArray2<u8>>, Bound<'py, PyAny>)> {
    if !(1..=2).contains(&zone) {
        return Err(RenderError::new_err(format!(
            "zone {zone}: the cell has zones 1 (the conveyor) and 2 (the female blocks)"
        )));
    }
    let s = scene.get();
    let gain = light_gain.unwrap_or(1.0);
    let (frame, json) = py
        .detach(|| {
            let (frame, truth) =
                twin::cell::camera::render_zone(&s.inner, zone as usize, seed, gain)?;
            let report = twin::frame_json::FrameReport::of_render_truth(&truth);
            let json = serde_json::to_string(&report).unwrap_or_default();
            Ok::<_, twin::cell::CameraError>((frame, json))
        })
        .map_err(|e| RenderError::new_err(message(&e)))?;
    Ok((frame_to_py(py, &frame)?, json_to_py(py, &json)?))
}

/// Seconds per call of the library's `render_zone` over `n` calls, timed in Rust (no
/// Python conversion): what `python/bench/speed.py` compares `twin.render` with.
#[pyfunction]
fn render_seconds_in_rust(
    py: Python<'_>,
    scene: &Bound<'_, Scene>,
    zone: usize,
    seed: u64,
    n: usize,
) -> PyResult<f64> {
    let s = scene.get();
    py.detach(|| {
        let started = std::time::Instant::now();
        for _ in 0..n.max(1) {
            twin::cell::camera::render_zone(&s.inner, zone, seed, 1.0)?;
        }
        Ok(started.elapsed().as_secs_f64() / n.max(1) as f64)
    })
    .map_err(|e: twin::cell::CameraError| RenderError::new_err(message(&e)))
}

/// Reads a frame file (PNG or PGM) as `twin recognize` does: a (height, width) uint8 array.
#[pyfunction]
fn load_frame<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let img = twin::io::frame::load(&path)
        .map_err(|e| FrameError::new_err(format!("{}: {}", path.display(), message(&e))))?;
    frame_to_py(py, &img)
}

/// Recognises the parts in `frame` and gives `twin recognize --json`'s object.
#[pyfunction]
#[pyo3(signature = (frame, scene=None, zone=1, classifier=None))]
fn recognize<'py>(
    py: Python<'py>,
    frame: &Bound<'py, PyAny>,
    scene: Option<&Bound<'py, Scene>>,
    zone: i64,
    classifier: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    if !(1..=2).contains(&zone) {
        return Err(FrameError::new_err(format!(
            "zone {zone}: the cell has zones 1 (the conveyor) and 2 (the female blocks)"
        )));
    }
    let img = frame_of(frame)?;
    let calibration = match scene {
        None => twin::cell::calibration::unknown_cell_calibration(zone as u8),
        Some(s) => twin::cell::calibration::zone_calibration(&s.get().inner, zone as usize)
            .map_err(|e| SceneError::new_err(message(&e)))?,
    };
    let classifier: Box<dyn twin::vision::Classifier + Send + Sync> = match classifier {
        None => Box::new(twin::vision::PrototypeClassifier::new()),
        Some(c) => {
            if let Ok(name) = c.extract::<String>() {
                match name.as_str() {
                    "prototype" => Box::new(twin::vision::PrototypeClassifier::new()),
                    "cell" => Box::new(
                        twin::network::cell_classifier()
                            .map_err(|e| ModelError::new_err(format!("the built-in model: {e}")))?,
                    ),
                    other => {
                        return Err(ModelError::new_err(format!(
                            "classifier {other:?}: 'prototype', 'cell' or a FuzzyArtmap"
                        )));
                    }
                }
            } else if let Ok(net) = c.cast::<FuzzyArtmap>() {
                let net = net.borrow().trained()?.clone();
                Box::new(
                    twin::network::ArtmapClassifier::new(
                        net,
                        twin::network::FeatureScale::default(),
                    )
                    .map_err(|e| ModelError::new_err(message(&e)))?,
                )
            } else {
                return Err(ModelError::new_err(
                    "classifier: 'prototype', 'cell' or a FuzzyArtmap",
                ));
            }
        }
    };
    let json = py.detach(|| {
        let started = std::time::Instant::now();
        let rec = twin::vision::recognize_with(&img, &calibration, &*classifier);
        let us = started.elapsed().as_micros() as u64;
        serde_json::to_string(&twin::frame_json::FrameReport::of_recognition(&rec, us))
            .unwrap_or_default()
    });
    json_to_py(py, &json)
}

/// A batch of assembly cycles, as `twin run` runs it.
#[pyclass(frozen, module = "twin._twin")]
struct Batch {
    records: Vec<twin::experiment::CycleRecord>,
    /// The outcomes whose frames a report shows (the first 50 cycles and every failed one).
    shown: Vec<twin::experiment::CycleOutcome>,
    times: Vec<(usize, twin::experiment::StageTimes)>,
    manifest: twin::experiment::shard::ShardManifest,
    fitted: Vec<String>,
    wall_s: f64,
}

/// `twin run`'s `--report-frames` default: the report shows the frames of the first 50
/// cycles.
const REPORT_FRAMES: usize = 50;

/// A CSV cell as Python has it: None when empty, else an int, a float or the text.
fn csv_value<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    if text.is_empty() {
        return Ok(py.None().into_bound(py));
    }
    if let Ok(i) = text.parse::<i64>() {
        return Ok(i.into_pyobject(py)?.into_any());
    }
    if let Ok(f) = text.parse::<f64>() {
        return Ok(f.into_pyobject(py)?.into_any());
    }
    Ok(text.into_pyobject(py)?.into_any())
}

#[pymethods]
impl Batch {
    /// Table 1's rows: one dict per cycle with table1.csv's columns (ints, floats, strings
    /// or None for an empty cell).
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let text = twin::experiment::table::csv(&self.records);
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| RunError::new_err(e.to_string()))?
            .clone();
        let rows = PyList::empty(py);
        for record in reader.records() {
            let record = record.map_err(|e| RunError::new_err(e.to_string()))?;
            let row = PyDict::new(py);
            for (k, v) in headers.iter().zip(record.iter()) {
                row.set_item(k, csv_value(py, v)?)?;
            }
            rows.append(row)?;
        }
        Ok(rows)
    }

    /// Table 1 as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            pyo3::exceptions::PyImportError::new_err(format!(
                "Batch.to_pandas needs pandas (pip install pandas): {e}"
            ))
        })?;
        pandas.call_method1("DataFrame", (self.rows(py)?,))
    }

    /// table1.csv's text.
    fn csv(&self) -> String {
        twin::experiment::table::csv(&self.records)
    }

    /// The summary and the validation against the chapter's Table 1, as table1.json has
    /// them (its "summary" and "validation").
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let doc = json_to_py(py, &self.table1_json())?;
        let out = PyDict::new(py);
        for key in ["summary", "validation"] {
            out.set_item(key, doc.get_item(key)?)?;
        }
        Ok(out.into_any())
    }

    /// table1.json's text.
    fn table1_json(&self) -> String {
        let summary = twin::experiment::summary::summarize(&self.records);
        let validation = twin::experiment::summary::validate(&self.records, &self.fitted);
        twin::experiment::summary::table1_json(&self.records, &summary, &validation)
    }

    /// Writes `twin run`'s files into `dir`: table1.csv, table1.json, the figures,
    /// report.html with its frames, manifest.json and timings.json; gives the terminal
    /// text `twin run` prints.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<String> {
        use twin::experiment::outputs;
        py.detach(|| {
            let err = |e: outputs::OutputError| RunError::new_err(message(&e));
            outputs::create_folders(&dir).map_err(err)?;
            let mut frames = Vec::new();
            for o in &self.shown {
                if let Some(f) = outputs::write_cycle_frames(&dir, o, REPORT_FRAMES).map_err(err)? {
                    frames.push(f);
                }
            }
            let mut text =
                outputs::write_outputs(&dir, &self.records, &frames, &self.manifest, &self.fitted)
                    .map_err(err)?;
            let wall = outputs::wall_times(&self.times, self.wall_s);
            outputs::write(&dir.join(outputs::TIMINGS_FILE), wall.json.as_bytes()).map_err(err)?;
            text.push_str(&wall.text);
            Ok(text)
        })
    }

    fn __len__(&self) -> usize {
        self.records.len()
    }
}

/// Runs a batch of assembly cycles as `twin run` does (the built-in eye and model).
#[pyfunction]
#[pyo3(signature = (cycles=None, seed=1, scene=None, protocol=None, jobs=1))]
fn run(
    py: Python<'_>,
    cycles: Option<u64>,
    seed: u64,
    scene: Option<&Bound<'_, Scene>>,
    protocol: Option<String>,
    jobs: u64,
) -> PyResult<Batch> {
    use twin::experiment::{self, plan, shard};
    if cycles.is_some() && protocol.is_some() {
        return Err(RunError::new_err("give cycles or protocol, not both"));
    }
    if !(1..=256).contains(&jobs) {
        return Err(RunError::new_err(format!("jobs {jobs}: 1 to 256")));
    }
    let specs = match &protocol {
        Some(p) => plan::load(p, seed).map_err(|e| RunError::new_err(message(&e)))?,
        None => {
            let n = cycles.unwrap_or(18);
            if !(1..=1_000_000).contains(&n) {
                return Err(RunError::new_err(format!("cycles {n}: 1 to 1000000")));
            }
            plan::chapter(n as usize, seed)
        }
    };
    let scene_toml = scene.map(|s| s.get().toml.clone());
    let scene = scene_or_default(scene);
    let classifier = twin::network::cell_classifier()
        .map_err(|e| ModelError::new_err(format!("the built-in model: {e}")))?;
    let arguments = shard::canonical_arguments(
        &specs,
        scene_toml.as_ref().map(|t| t.as_bytes()),
        None,
        None,
    );
    let manifest = shard::ShardManifest::new(arguments, seed, shard::Shard::WHOLE, specs.len());
    let fitted: Vec<String> = scene
        .fitted
        .iter()
        .map(|f| format!("{}={}", f.key, f.column))
        .collect();
    let cancel = Arc::new(AtomicBool::new(false));
    let stop = cancel.clone();
    let result = interruptible(py, cancel, move || {
        let started = std::time::Instant::now();
        let eye = twin::cell::eye::Eye::BuiltIn(Arc::new(classifier));
        let mut shown = Vec::new();
        let mut times = Vec::new();
        let records = experiment::run_batch(&scene, &eye, &specs, jobs as usize, |o| {
            if stop.load(Ordering::Relaxed) {
                return Err("interrupted".into());
            }
            times.push((o.record.cycle, o.times.clone()));
            if o.record.cycle <= REPORT_FRAMES || o.record.failure.is_some() {
                shown.push(o);
            }
            Ok(())
        });
        records.map(|r| (r, shown, times, started.elapsed().as_secs_f64()))
    })?;
    let (records, shown, times, wall_s) = result.map_err(|e| RunError::new_err(message(&e)))?;
    Ok(Batch {
        records,
        shown,
        times,
        manifest,
        fitted,
        wall_s,
    })
}

/// A fresh folder under the system's temporary folder for a dataset made in memory.
fn temporary_dir() -> PathBuf {
    static COUNT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNT.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("twin-dataset-{}-{n}", std::process::id()))
}

/// The frames and their truth JSON texts of a dataset folder, in file order.
fn read_frames(dir: &Path) -> Result<Vec<(image::GrayImage, String)>, String> {
    let frames = dir.join("frames");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&frames)
        .map_err(|e| format!("{}: {e}", frames.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|p| {
            let img = twin::io::frame::load(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            let json = std::fs::read_to_string(p.with_extension("json"))
                .map_err(|e| format!("{}: {e}", p.display()))?;
            Ok((img, json))
        })
        .collect()
}

/// Makes a CFD&POSE training set as `twin dataset` does and gives its patterns.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (patterns, seed=1, source="render", jobs=1, zone=1, scene=None, out=None, frames=false))]
fn dataset<'py>(
    py: Python<'py>,
    patterns: usize,
    seed: u64,
    source: &str,
    jobs: usize,
    zone: i64,
    scene: Option<&Bound<'py, Scene>>,
    out: Option<PathBuf>,
    frames: bool,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    use twin::dataset::store::{self, Arguments, Formats};
    use twin::dataset::{DatasetSpec, Source};
    let source = match source {
        "render" => Source::Render,
        "drawn" => Source::Drawn,
        other => {
            return Err(DatasetError::new_err(format!(
                "source {other:?}: 'render' or 'drawn'"
            )));
        }
    };
    if !(1..=2).contains(&zone) {
        return Err(DatasetError::new_err(format!("zone {zone}: 1 or 2")));
    }
    let spec = DatasetSpec {
        patterns,
        seed,
        zone: zone as usize,
        ..DatasetSpec::new(source)
    };
    spec.validate()
        .map_err(|e| DatasetError::new_err(format!("twin dataset: {}", message(&e))))?;
    // With a folder given, every file `twin dataset` writes by default; in memory, the
    // CSV (and the frames when asked for).
    let formats = Formats {
        csv: true,
        coco: out.is_some(),
        png: out.is_some() || frames,
    };
    let text = scene.map_or_else(
        || twin::scene::DEFAULT_SCENE_TOML.to_string(),
        |s| s.get().toml.clone(),
    );
    let scene = scene_or_default(scene);
    let arguments = Arguments::new(&spec, formats, &text);
    let keep = out.is_some();
    let dir = out.unwrap_or_else(temporary_dir);
    let cancel = Arc::new(AtomicBool::new(false));
    let result = interruptible(py, cancel, move || {
        let built = store::build(
            &dir,
            &arguments,
            &scene,
            jobs.max(1),
            &|_: store::Progress| {},
        );
        let read = built.map_err(|e| message(&e)).and_then(|_| {
            let csv = std::fs::read_to_string(dir.join("patterns.csv"))
                .map_err(|e| format!("patterns.csv: {e}"))?;
            let data = twin::artmap::Dataset::from_csv_str(&csv).map_err(|e| e.to_string())?;
            let shown = if frames {
                read_frames(&dir)?
            } else {
                Vec::new()
            };
            Ok((data, shown))
        });
        if !keep {
            let _ = std::fs::remove_dir_all(&dir);
        }
        read
    })?;
    let (data, shown) = result.map_err(DatasetError::new_err)?;
    let (n, m) = (data.len(), data.dimension());
    let mut flat = Vec::with_capacity(n * m);
    for i in 0..n {
        flat.extend_from_slice(data.row(i));
    }
    let x = PyArray1::from_vec(py, flat)
        .reshape([n, m])
        .map_err(|e| DatasetError::new_err(e.to_string()))?;
    let y: Vec<&str> = (0..n).map(|i| data.class_of(i)).collect();
    let y = PyList::new(py, y)?;
    let mut items: Vec<Bound<'py, PyAny>> = vec![x.into_any(), y.into_any()];
    if frames {
        let imgs = PyList::empty(py);
        let truths = PyList::empty(py);
        for (img, json) in &shown {
            imgs.append(frame_to_py(py, img)?)?;
            truths.append(json_to_py(py, json)?)?;
        }
        items.push(imgs.into_any());
        items.push(truths.into_any());
    }
    pyo3::types::PyTuple::new(py, items)
}

/// A Fuzzy ARTMAP network trained as `twin train` trains it.
#[pyclass(module = "twin._twin")]
struct FuzzyArtmap {
    net: Option<twin::artmap::FuzzyArtmap>,
    vigilance: f32,
    epochs: usize,
    seed: u64,
}

impl FuzzyArtmap {
    fn trained(&self) -> PyResult<&twin::artmap::FuzzyArtmap> {
        self.net
            .as_ref()
            .ok_or_else(|| ModelError::new_err("the network is not trained: call fit or load"))
    }
}

/// The patterns array as rows of f32, or the PatternError saying what is wrong with it.
fn patterns_of(obj: &Bound<'_, PyAny>) -> PyResult<(usize, usize, Vec<f32>)> {
    let array: PyReadonlyArray2<'_, f32> = obj.extract().map_err(|_| {
        PatternError::new_err(format!(
            "patterns are a 2-D numpy array of dtype float32 (patterns, features); got {}",
            describe(obj)
        ))
    })?;
    let shape = array.shape();
    let slice = Some(&array)
        .filter(|a| a.is_c_contiguous())
        .and_then(|a| a.as_slice().ok())
        .ok_or_else(|| {
            PatternError::new_err(
                "the patterns array is not C-contiguous: pass numpy.ascontiguousarray(X)",
            )
        })?;
    Ok((shape[0], shape[1], slice.to_vec()))
}

#[pymethods]
impl FuzzyArtmap {
    /// A network of baseline vigilance `vigilance`, trained for at most `epochs` epochs
    /// shuffled with `seed` (`twin train`'s --vigilance, --epochs and --seed).
    #[new]
    #[pyo3(signature = (vigilance=0.0, epochs=10, seed=1))]
    fn new(vigilance: f32, epochs: usize, seed: u64) -> PyResult<FuzzyArtmap> {
        twin::artmap::Params::with_vigilance(vigilance)
            .validate()
            .map_err(|e| PatternError::new_err(e.to_string()))?;
        Ok(FuzzyArtmap {
            net: None,
            vigilance,
            epochs,
            seed,
        })
    }

    /// Trains a new network on patterns `X` (float32, shape (N, M), values in [0, 1]) and
    /// labels `y` (N strings); gives self.
    fn fit<'py>(
        mut slf: PyRefMut<'py, Self>,
        x: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let (n, m, flat) = patterns_of(x)?;
        let labels: Vec<String> = y
            .try_iter()
            .and_then(|it| {
                it.map(|v| v.and_then(|v| v.str().map(|s| s.to_string())))
                    .collect()
            })
            .map_err(|_| {
                PatternError::new_err(format!("labels: an iterable; got {}", describe(y)))
            })?;
        if labels.len() != n {
            return Err(PatternError::new_err(format!(
                "{n} patterns but {} labels",
                labels.len()
            )));
        }
        let mut data =
            twin::artmap::Dataset::new(m).map_err(|e| PatternError::new_err(e.to_string()))?;
        for (i, label) in labels.iter().enumerate() {
            data.push(&flat[i * m..(i + 1) * m], label)
                .map_err(|e| PatternError::new_err(format!("pattern {i}: {e}")))?;
        }
        let (vigilance, epochs, seed) = (slf.vigilance, slf.epochs, slf.seed);
        let net = slf.py().detach(|| {
            let mut net =
                twin::artmap::FuzzyArtmap::new(m, twin::artmap::Params::with_vigilance(vigilance))?;
            for epoch in 0..epochs {
                let stats = net.train_epoch_shuffled(&data, seed.wrapping_add(epoch as u64))?;
                if stats.converged() {
                    break;
                }
            }
            Ok::<_, twin::artmap::ArtmapError>(net)
        });
        slf.net = Some(net.map_err(|e| PatternError::new_err(message(&e)))?);
        Ok(slf)
    }

    /// The class of each pattern of `X` (None where no category resonates).
    fn predict<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyList>> {
        let net = self.trained()?;
        let (n, m, flat) = patterns_of(x)?;
        net.check_dimension(m)
            .map_err(|e| PatternError::new_err(e.to_string()))?;
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let p = net
                .classify(&flat[i * m..(i + 1) * m])
                .map_err(|e| PatternError::new_err(format!("pattern {i}: {e}")))?;
            out.push(p.and_then(|p| net.label_name(p.label).map(str::to_string)));
        }
        PyList::new(py, out)
    }

    /// Writes the model file (`twin train`'s JSON).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let net = self.trained()?;
        twin::io::output::write_atomic(&path, net.to_json_string().as_bytes())
            .map_err(|e| ModelError::new_err(format!("cannot write {}: {e}", path.display())))
    }

    /// The network of a model file (from `twin train` or save).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<FuzzyArtmap> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            ModelError::new_err(format!("{}: cannot read the file: {e}", path.display()))
        })?;
        let net = twin::artmap::FuzzyArtmap::from_json_str(&text)
            .map_err(|e| ModelError::new_err(format!("{}: {e}", path.display())))?;
        Ok(FuzzyArtmap {
            vigilance: net.params().rho_bar,
            net: Some(net),
            epochs: 10,
            seed: 1,
        })
    }

    /// Committed categories (0 before training).
    #[getter]
    fn categories(&self) -> usize {
        self.net.as_ref().map_or(0, |n| n.categories())
    }

    /// The classes the network knows, in the order it learnt them.
    #[getter]
    fn classes(&self) -> Vec<String> {
        self.net
            .as_ref()
            .map_or_else(Vec::new, |n| n.labels().to_vec())
    }
}

/// The peg shape named as the command line spells it.
fn shape_of(name: &str) -> PyResult<twin::shape::Class> {
    match name {
        "circle" => Ok(twin::shape::Class::Circle),
        "square" => Ok(twin::shape::Class::Square),
        "radiused-square" | "radiused_square" => Ok(twin::shape::Class::RadiusedSquare),
        other => Err(EnvError::new_err(format!(
            "shape {other:?}: 'circle', 'square' or 'radiused-square'"
        ))),
    }
}

/// The observation as the flat float64 vector of the environment (docs/python.md).
fn obs_vec(o: &twin::robot::insert::Observation) -> Vec<f64> {
    let mut v = Vec::with_capacity(14);
    v.extend_from_slice(&o.force_n);
    v.extend_from_slice(&o.torque_nmm);
    v.push(o.depth_mm);
    v.extend_from_slice(&o.reported_pose);
    v.extend_from_slice(&o.command);
    v
}

/// The action of a 4-sequence (dx, dy, dz mm, dyaw rad).
fn action_of(obj: &Bound<'_, PyAny>) -> PyResult<twin::robot::insert::Action> {
    let v: Vec<f64> = obj.extract().map_err(|_| {
        EnvError::new_err(format!(
            "an action is 4 numbers (dx_mm, dy_mm, dz_mm, dyaw_rad); got {}",
            describe(obj)
        ))
    })?;
    match v.as_slice() {
        [x, y, z, yaw] => Ok(twin::robot::insert::Action {
            d_mm: [*x, *y, *z],
            dyaw_rad: *yaw,
        }),
        _ => Err(EnvError::new_err(format!(
            "an action is 4 numbers (dx_mm, dy_mm, dz_mm, dyaw_rad); got {}",
            v.len()
        ))),
    }
}

/// One force-guided insertion, step by step (the library's `robot::insert::Episode`).
#[pyclass(module = "twin._twin")]
struct Episode {
    inner: twin::robot::insert::Episode,
}

/// What a step gives to Python: observation, reward, terminated, truncated, info.
type StepTuple<'py> = (
    Bound<'py, PyArray1<f64>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

fn step_info<'py>(
    py: Python<'py>,
    e: &twin::robot::insert::Episode,
    s: &twin::robot::insert::Step,
) -> PyResult<Bound<'py, PyDict>> {
    let info = PyDict::new(py);
    info.set_item("success", s.success)?;
    info.set_item("reason", s.reason.clone())?;
    info.set_item("steps", e.steps())?;
    info.set_item("time_s", e.time_s())?;
    info.set_item("peak_force_n", e.peak_force_n())?;
    Ok(info)
}

#[pymethods]
impl Episode {
    /// Resets the cell: the peg above the reported hole, the sensor tared.
    #[new]
    #[pyo3(signature = (shape="square", chamfer=false, seed=0, scene=None, start_error=None, max_steps=140, pace=2.0))]
    // Python's keyword arguments, each with its default: a struct would only move them.
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        shape: &str,
        chamfer: bool,
        seed: u64,
        scene: Option<&Bound<'_, Scene>>,
        start_error: Option<(f64, f64, f64, f64)>,
        max_steps: usize,
        pace: f64,
    ) -> PyResult<Episode> {
        let scene = scene_or_default(scene);
        let spec = twin::robot::insert::EpisodeSpec {
            start: start_error.map(|(x, y, a, t)| twin::robot::insert::StartError {
                offset_mm: [x, y],
                angle_deg: a,
                tilt_deg: t,
            }),
            max_steps,
            pace,
            ..twin::robot::insert::EpisodeSpec::new(shape_of(shape)?, chamfer, seed)
        };
        let (inner, _) = py
            .detach(|| twin::robot::insert::Episode::reset(&scene, &spec))
            .map_err(|e| EnvError::new_err(message(&e)))?;
        Ok(Episode { inner })
    }

    /// The observation now (14 float64: force N, torque N mm, depth mm, reported pose
    /// x, y mm and yaw deg, command x, y, z mm and yaw deg).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, obs_vec(&self.inner.observation()))
    }

    /// Runs one control cycle with `action`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let a = action_of(action)?;
        let s = py.detach(|| self.inner.step(a));
        let info = step_info(py, &self.inner, &s)?;
        Ok((
            PyArray1::from_vec(py, obs_vec(&s.observation)),
            s.reward,
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The twin's own controller's decision now, as an action (None once it gave up).
    fn scripted_action<'py>(&mut self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .scripted_action()
            .map(|a| PyArray1::from_vec(py, vec![a.d_mm[0], a.d_mm[1], a.d_mm[2], a.dyaw_rad]))
    }

    /// The action's bounds: (lateral mm, axial mm, yaw rad).
    #[getter]
    fn bounds(&self) -> (f64, f64, f64) {
        let b = self.inner.bounds();
        (b.lateral_mm, b.axial_mm, b.yaw_rad)
    }

    /// The start error: (x mm, y mm, angle deg, tilt deg).
    #[getter]
    fn start_error(&self) -> (f64, f64, f64, f64) {
        let s = self.inner.start_error();
        (s.offset_mm[0], s.offset_mm[1], s.angle_deg, s.tilt_deg)
    }

    /// Steps since the reset.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }

    /// Largest contact force magnitude since the reset, N.
    #[getter]
    fn peak_force_n(&self) -> f64 {
        self.inner.peak_force_n()
    }
}

/// Steps many episodes at once on threads: the package's vectorised environment.
#[pyfunction]
fn step_many<'py>(
    py: Python<'py>,
    episodes: Vec<PyRefMut<'py, Episode>>,
    actions: &Bound<'py, PyAny>,
    threads: usize,
) -> PyResult<Vec<StepTuple<'py>>> {
    let actions: Vec<twin::robot::insert::Action> = actions
        .try_iter()?
        .map(|a| action_of(&a?))
        .collect::<PyResult<_>>()?;
    if actions.len() != episodes.len() {
        return Err(EnvError::new_err(format!(
            "{} episodes but {} actions",
            episodes.len(),
            actions.len()
        )));
    }
    let mut episodes = episodes;
    let mut inners: Vec<&mut twin::robot::insert::Episode> =
        episodes.iter_mut().map(|e| &mut e.inner).collect();
    let threads = threads.clamp(1, 64);
    let steps: Vec<twin::robot::insert::Step> = py.detach(|| {
        let chunk = inners.len().div_ceil(threads).max(1);
        std::thread::scope(|s| {
            let handles: Vec<_> = inners
                .chunks_mut(chunk)
                .zip(actions.chunks(chunk))
                .map(|(es, acts)| {
                    s.spawn(move || {
                        es.iter_mut()
                            .zip(acts)
                            .map(|(e, a)| e.step(*a))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_default())
                .collect()
        })
    });
    drop(inners);
    steps
        .iter()
        .zip(&episodes)
        .map(|(s, e)| {
            Ok((
                PyArray1::from_vec(py, obs_vec(&s.observation)),
                s.reward,
                s.terminated,
                s.truncated,
                step_info(py, &e.inner, s)?,
            ))
        })
        .collect()
}

/// The module `twin._twin`.
#[pymodule]
fn _twin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TwinError", py.get_type::<TwinError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("FrameError", py.get_type::<FrameError>())?;
    m.add("PatternError", py.get_type::<PatternError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("RenderError", py.get_type::<RenderError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("DatasetError", py.get_type::<DatasetError>())?;
    m.add("EnvError", py.get_type::<EnvError>())?;
    m.add_class::<Scene>()?;
    m.add_class::<Batch>()?;
    m.add_class::<FuzzyArtmap>()?;
    m.add_class::<Episode>()?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(load_frame, m)?)?;
    m.add_function(wrap_pyfunction!(render_seconds_in_rust, m)?)?;
    m.add_function(wrap_pyfunction!(recognize, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(dataset, m)?)?;
    m.add_function(wrap_pyfunction!(step_many, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
