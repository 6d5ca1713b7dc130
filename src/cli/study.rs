//! `twin study error-budget`: studies of the twin itself, run as batches of the cell.

use super::InputError;
use super::common::{cell_classifier, load_scene, progress_bar, write};
use crate::calibrate::zone_frames::{KnownLens, exact_frame, frame_distance};
use crate::cell::eye::Eye;
use crate::experiment::budget::{self, CycleValues};
use crate::experiment::calibration_study::{
    self as study, CalibrationRow, CalibrationStudy, RowFigures, StudyRow,
};
use crate::experiment::{self, plan};
use std::path::PathBuf;

/// The studies of `twin study`.
#[derive(clap::Subcommand, Debug)]
pub enum Study {
    /// Each error source's share of the scene's errors and times over the ideal cell.
    ///
    /// Runs the same cycles (same seeds) in the ideal cell, in the scene as given, with
    /// each source alone and with all but each one; per metric (mean position error per
    /// zone and together, mean |angle error|, mean TA and TC, insertion rate) writes each
    /// source's share of the excess with paired bootstrap intervals to DIR/budget.csv,
    /// DIR/budget.json, DIR/budget.svg, DIR/budget.png and DIR/report.html.
    ErrorBudget(ErrorBudgetArgs),
    /// What the camera and hand-eye calibrations buy: the cell run four ways.
    ///
    /// As it was (two LEDs), with the camera calibrated, with the hand-eye calibrated
    /// (the touch-up point fit, computed inside the study) and with both, over the same
    /// cycles and seeds; per row the mean and largest position error per zone, the angle
    /// error, IN, NC and the chamferless insertion rate. Writes DIR/calibration.csv,
    /// DIR/calibration.json, DIR/calibration.svg, DIR/calibration.png and DIR/report.html.
    Calibration(CalibrationArgs),
}

/// Arguments of `twin study calibration`.
#[derive(clap::Args, Debug)]
pub struct CalibrationArgs {
    /// The cell (TOML) to calibrate.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// Cycles every row runs (the chapter's pieces, chamfered and chamferless alternating).
    #[arg(long, default_value_t = 18, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub cycles: u64,
    /// Seed of the cycles and of the calibrations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cycles run at once (the outputs do not depend on it).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: u64,
    /// The folder for the table, the chart and report.html.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Arguments of `twin study error-budget`.
#[derive(clap::Args, Debug)]
pub struct ErrorBudgetArgs {
    /// The cell (TOML) whose error sources are budgeted.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// How many cycles of the chapter's protocol every row runs; 18 when neither this nor
    /// --protocol is given.
    #[arg(long, conflicts_with = "protocol", value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub cycles: Option<u64>,
    /// The list of cycles every row runs: a protocol file or a generator, as `twin run
    /// --protocol` takes it.
    #[arg(long, value_name = "FILE|SPEC")]
    pub protocol: Option<String>,
    /// Seed of the cycles (each cycle's seed derives from it and its number) and of the
    /// bootstrap's resamples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cycles run at once (the outputs do not depend on it).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=256))]
    pub jobs: u64,
    /// Bootstrap resamples of the cycles for the intervals.
    #[arg(long, default_value_t = budget::DEFAULT_RESAMPLES as u64, value_parser = clap::value_parser!(u64).range(0..=100_000))]
    pub resamples: u64,
    /// The folder for budget.csv, budget.json, the chart and report.html.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs a study.
pub fn run(which: &Study) -> anyhow::Result<i32> {
    match which {
        Study::ErrorBudget(args) => run_error_budget(args),
        Study::Calibration(args) => run_calibration(args),
    }
}

fn run_error_budget(args: &ErrorBudgetArgs) -> anyhow::Result<i32> {
    let specs = match &args.protocol {
        Some(p) => plan::load(p, args.seed).map_err(|e| InputError(e.into()))?,
        None => plan::chapter(args.cycles.unwrap_or(18) as usize, args.seed),
    };
    let (scene, _) = load_scene(Some(&args.scene))?;
    let (classifier, _) = cell_classifier(None)?;
    let eye = Eye::BuiltIn(classifier);
    let (scenes, rows) = budget::plan_rows(&scene);
    std::fs::create_dir_all(&args.out).map_err(|e| {
        anyhow::Error::from(e).context(format!("cannot create {}", args.out.display()))
    })?;

    let bar = progress_bar((scenes.len() * specs.len()) as u64, "cycles");
    let mut runs = Vec::with_capacity(scenes.len());
    for s in &scenes {
        let records = experiment::run_batch(s, &eye, &specs, args.jobs as usize, |_| {
            bar.inc(1);
            Ok(())
        });
        runs.push(
            records?
                .iter()
                .map(CycleValues::of)
                .collect::<Vec<CycleValues>>(),
        );
    }
    bar.finish_and_clear();

    let b = budget::budget(&rows, &runs, args.resamples as usize, args.seed)?;
    let chart = budget::chart(&b)?;
    let (csv, json, html) = (b.csv(), b.json(), budget::html(&b, &chart));
    let files: [(&str, &[u8]); 5] = [
        ("budget.csv", csv.as_bytes()),
        ("budget.json", json.as_bytes()),
        ("budget.svg", chart.svg.as_bytes()),
        ("budget.png", &chart.png),
        ("report.html", html.as_bytes()),
    ];
    for (name, bytes) in files {
        write(&args.out.join(name), bytes)?;
    }
    out!("{}", b.text());
    outln!(
        "{} distinct scenes run for {} rows; wrote budget.csv, budget.json, budget.svg, \
         budget.png and report.html to {}",
        scenes.len(),
        rows.len(),
        args.out.display()
    );
    Ok(0)
}

fn run_calibration(args: &CalibrationArgs) -> anyhow::Result<i32> {
    let specs = study::study_cycles(args.cycles as usize, args.seed);
    let (scene, _) = load_scene(Some(&args.scene))?;
    let (classifier, _) = cell_classifier(None)?;
    let eye = Eye::BuiltIn(classifier);
    std::fs::create_dir_all(&args.out).map_err(|e| {
        anyhow::Error::from(e).context(format!("cannot create {}", args.out.display()))
    })?;
    let mut renderer = crate::render::Renderer::new()?;
    let estimate = study::camera_estimate(&mut renderer, &scene, args.seed)
        .map_err(|e| InputError(e.into()))?;
    // The tilt from a view of the target lying flat on the table, with the estimate: the
    // calibrated rows level what they measure with it.
    let tilt_deg = study::camera_tilt_deg(&mut renderer, &scene, &estimate, args.seed)
        .map_err(|e| InputError(e.into()))?;
    drop(renderer);
    let lens = KnownLens::of_estimate(&estimate).with_tilt(Some(tilt_deg));
    let camera_note = format!(
        "Zhang on {} rendered dot-grid views: fx {:.2}, fy {:.2}, cx {:.2}, cy {:.2} px, k1 {:.4}, \
         k2 {:.4}, p1 {:.5}, p2 {:.5}; RMS {:.4} px; tilt from the flat target [{:.3}, {:.3}] deg",
        study::STUDY_VIEWS,
        estimate.fx_px,
        estimate.fy_px,
        estimate.cx_px,
        estimate.cy_px,
        estimate.k[0],
        estimate.k[1],
        estimate.k[2],
        estimate.k[3],
        estimate.rms_px,
        tilt_deg[0],
        tilt_deg[1]
    );
    let mut planned: Vec<(CalibrationRow, crate::scene::Scene, String)> = Vec::new();
    for row in CalibrationRow::ALL {
        let base = if row.camera() {
            let mut s = crate::calibrate::scene_with_estimate(&scene, &estimate);
            if let Some(c) = &mut s.recognizer.camera {
                c.tilt_deg = Some(tilt_deg);
            }
            s
        } else {
            scene.clone()
        };
        if !row.hand_eye() {
            let note = if row.camera() {
                camera_note.clone()
            } else {
                String::new()
            };
            planned.push((row, base, note));
            continue;
        }
        let s = study::hand_eye_scene(&base, args.seed, row.camera().then_some(lens))
            .map_err(|e| InputError(e.into()))?;
        let mut note = String::from("touch-up frames off the LEDs' true places by");
        for f in s.registration.calibration.iter().flat_map(|c| &c.zones) {
            let exact = exact_frame(&scene, f.zone).map_err(|e| InputError(e.into()))?;
            let (d, a) = frame_distance(f, &exact);
            note.push_str(&format!(
                " zone {}: {d:.3} mm, {a:.4} deg (sd {:.3} mm, {:.4} deg);",
                f.zone,
                f.origin_sd_mm[0].hypot(f.origin_sd_mm[1]),
                f.x_axis_sd_deg
            ));
        }
        if let Some(t) = s
            .registration
            .calibration
            .as_ref()
            .and_then(|c| c.tool_offset_mm)
        {
            note.push_str(&format!(" tool offset found [{:.3}, {:.3}] mm", t[0], t[1]));
        }
        planned.push((row, s, note));
    }
    let bar = progress_bar((planned.len() * specs.len()) as u64, "cycles");
    let mut rows = Vec::new();
    for (row, s, note) in planned {
        let records = experiment::run_batch(&s, &eye, &specs, args.jobs as usize, |_| {
            bar.inc(1);
            Ok(())
        })?;
        rows.push(StudyRow {
            row,
            not_built: None,
            calibration: (!note.is_empty()).then_some(note),
            figures: Some(RowFigures::of(&records)),
        });
    }
    bar.finish_and_clear();
    let result = CalibrationStudy {
        scene: args.scene.display().to_string(),
        cycles: specs.len(),
        seed: args.seed,
        rows,
    };
    let chart = study::chart(&result)?;
    let (csv, json, html) = (result.csv(), result.json(), study::html(&result, &chart));
    let files: [(&str, &[u8]); 5] = [
        ("calibration.csv", csv.as_bytes()),
        ("calibration.json", json.as_bytes()),
        ("calibration.svg", chart.svg.as_bytes()),
        ("calibration.png", &chart.png),
        ("report.html", html.as_bytes()),
    ];
    for (name, bytes) in files {
        write(&args.out.join(name), bytes)?;
    }
    out!("{}", result.text());
    outln!(
        "wrote calibration.csv, calibration.json, calibration.svg, calibration.png and \
         report.html to {}",
        args.out.display()
    );
    Ok(0)
}
