//! Benchmarks of the assembly cell: one cycle of the chapter's protocol per peg class
//! (belt, both camera visits with their frames, recognition, pick, insertion), on a cell
//! whose renderer is already made, and the whole 18-cycle batch with `run_batch` at 1 and 2
//! jobs (each batch makes its own cells and renderers, as `twin run` does). The target for
//! the batch that `twin run` was built to: <= 5 s in release.
//!
//! The eye's door: one rendered zone-1 frame (the golden image) recognised by the built-in
//! eye in process, and by the same eye through the recognizer plug-in's door (`twin
//! recognize --plugin` as a process: the PNG written, the request and reply lines, the
//! reply read back). Their difference is what a plug-in costs per frame; the target is
//! <= 2 ms.
//!
//! The two profiles: the chapter's cell (`scenes/chapter-cell.toml`, every error source
//! on) against the ideal default cell, 18 cycles each at one job, in wall time and in the
//! process's CPU time.
//!
//! Flat sampling, 10 samples: a cycle takes a few hundred ms and a batch seconds, so
//! criterion's default linear sampling (55 iterations at least) would take many minutes.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, SamplingMode, Throughput, criterion_group};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;
use twin::cell::eye::Eye;
use twin::experiment::{CellRunner, plan, run_batch};
use twin::render::Renderer;
use twin::scene::Scene;
use twin::vision::Classifier;

fn classifier() -> Arc<dyn Classifier + Send + Sync> {
    Arc::new(twin::network::cell_classifier().expect("the built-in model"))
}

/// Whether a graphics adapter is there; without one the benchmarks are skipped.
fn have_adapter() -> bool {
    match Renderer::new() {
        Ok(_) => true,
        Err(e) => {
            eprintln!("skipping the cycle benchmarks: {e}");
            false
        }
    }
}

fn one_cycle(c: &mut Criterion) {
    if !have_adapter() {
        return;
    }
    let specs = plan::chapter(18, 1);
    let mut group = c.benchmark_group("cycle");
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    // Cycles 1, 4 and 7: the first square, radiused square and circle (chamfered holes).
    for index in [0usize, 3, 6] {
        let spec = &specs[index];
        let mut cell = CellRunner::new(Scene::default(), classifier());
        // The first cycle makes the renderer and compiles its pipelines; it must succeed,
        // or the benchmark would time a failure's shortcut.
        let first = cell.run(spec).expect("the cell runs");
        assert!(
            first.record.failure.is_none() && first.record.inserted,
            "cycle {}: {:?}",
            spec.cycle,
            first.record.failure
        );
        group.bench_function(format!("{}_{}", spec.piece.name(), spec.cycle), |b| {
            b.iter(|| black_box(cell.run(spec).expect("the cell runs")))
        });
    }
    group.finish();
}

/// The 18 cycles of `specs` on `scene` with `jobs` jobs, as `twin run` runs them (each
/// batch makes its own cells and renderers).
fn whole_batch(
    scene: &Scene,
    specs: &[plan::CycleSpec],
    jobs: usize,
) -> Vec<twin::experiment::CycleRecord> {
    let records = run_batch(scene, &Eye::BuiltIn(classifier()), specs, jobs, |o| {
        black_box(o);
        Ok(())
    })
    .expect("the batch runs");
    assert_eq!(records.len(), 18);
    records
}

fn batch(c: &mut Criterion) {
    if !have_adapter() {
        return;
    }
    let scene = Scene::default();
    let specs = plan::chapter(18, 1);
    let mut group = c.benchmark_group("batch18");
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        // A batch takes 3 to 5 s here: one per sample, 10 in all (criterion warns that
        // they overrun 20 s; more per sample would double the time for nothing).
        .measurement_time(Duration::from_secs(20));
    for jobs in [1usize, 2] {
        group.bench_function(format!("jobs{jobs}"), |b| {
            b.iter(|| whole_batch(&scene, &specs, jobs))
        });
    }
    group.finish();
}

fn eye_door(c: &mut Criterion) {
    use twin::cell::eye::{BuiltInEye, Recognizer};
    use twin::cell::plugin::{PluginEye, PluginSpec};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let frame =
        twin::io::frame::load(&root.join("tests/golden/zone1.png")).expect("the golden frame");
    let calibration =
        twin::cell::calibration::zone_calibration(&Scene::default(), 1).expect("zone 1");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-eye-door");
    let spec = PluginSpec::new(
        &format!("{} recognize --plugin", env!("CARGO_BIN_EXE_twin")),
        Duration::from_secs(5),
        dir.join("frames"),
        dir.join("recognizer.log"),
    )
    .expect("the plug-in's folders");
    let mut built_in = BuiltInEye(classifier());
    let mut door = PluginEye::new(Arc::new(spec));
    let a = built_in
        .recognize(1, &frame, &calibration)
        .expect("in process");
    let b = door
        .recognize(1, &frame, &calibration)
        .expect("through the door");
    assert_eq!(a.pieces.len(), b.pieces.len());
    let mut group = c.benchmark_group("eye");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    group.bench_function("in_process_zone1", |bench| {
        bench.iter(|| black_box(built_in.recognize(1, &frame, &calibration)))
    });
    group.bench_function("plugin_door_zone1", |bench| {
        bench.iter(|| black_box(door.recognize(1, &frame, &calibration)))
    });
    group.finish();
}

/// The chapter's cell against the ideal one: the 18 cycles of the chapter's protocol at
/// one job, each profile's batch (its cost per cycle is the time over 18). The target:
/// the chapter's profile at most 1.5 times the ideal one. `profile18` times the wall
/// clock, `profile18_cpu` the process's CPU ([`ProcessCpu`]).
fn profiles(c: &mut Criterion) {
    profiles_in(c, "profile18");
}

/// [`profiles`] in the CPU time of every thread of the process.
fn profiles_cpu(c: &mut Criterion<ProcessCpu>) {
    profiles_in(c, "profile18_cpu");
}

fn profiles_in<M: Measurement>(c: &mut Criterion<M>, group_name: &str) {
    if !have_adapter() {
        return;
    }
    let chapter = Scene::from_toml_str(twin::scene::CHAPTER_CELL_TOML, "chapter-cell.toml")
        .expect("the chapter's cell parses");
    let specs = plan::chapter(18, 1);
    let mut group = c.benchmark_group(group_name);
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(40));
    for (name, scene) in [("ideal", Scene::default()), ("chapter", chapter)] {
        group.bench_function(name, |b| b.iter(|| whole_batch(&scene, &specs, 1)));
    }
    group.finish();
}

/// The CPU time of every thread of the process (lavapipe's rasterisers among them), ns.
/// On a 2-core machine shared with other work the wall clock of one batch swung by a
/// third between identical runs (a wall-clock ratio of the two profiles from 1.39 to
/// 2.42 for one binary); the CPU a batch costs moves far less.
struct ProcessCpu;

impl ProcessCpu {
    fn now_ns() -> u64 {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid timespec for the call to write.
        unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
        ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
    }
}

impl Measurement for ProcessCpu {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        Self::now_ns()
    }

    fn end(&self, start: u64) -> u64 {
        Self::now_ns().saturating_sub(start)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuSeconds
    }
}

/// Nanoseconds of CPU shown as ms or s of CPU.
struct CpuSeconds;

impl ValueFormatter for CpuSeconds {
    fn scale_values(&self, typical_ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical_ns < 1e9 {
            (1e-6, "ms CPU")
        } else {
            (1e-9, "s CPU")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }

    fn scale_throughputs(
        &self,
        typical_ns: f64,
        _throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        self.scale_values(typical_ns, values)
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

criterion_group!(benches, eye_door, one_cycle, batch, profiles);

/// `criterion_main!`, with Mesa's device-select layer off first, as `twin` itself does
/// (src/main.rs): on a headless machine it prints "XDG_RUNTIME_DIR is invalid" for every
/// renderer made, which buries criterion's report.
fn main() {
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: no thread has been spawned yet.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
    benches();
    let mut cpu = Criterion::default()
        .with_measurement(ProcessCpu)
        .configure_from_args();
    profiles_cpu(&mut cpu);
    Criterion::default().configure_from_args().final_summary();
}
