//! What the calibrations buy (`twin study calibration`): the chapter's cell run four ways
//! over the same cycles and seeds: as it was (two LEDs), with the camera calibrated,
//! with the hand-eye calibrated, and with both; per row the mean and largest position
//! error per zone, the mean |angle error|, IN, NC and the chamferless insertion rate, as
//! a table, a chart and a report.
//!
//! Pure but for [`hand_eye_scene`], which calibrates the zone frames of a scene (the
//! touch-up point fit of `calibrate::zone_frames`): the CLI runs the rows' scenes and
//! hands the records over.

use super::plan::{self, CycleSpec};
use super::plots::{self, Figure, PlotError};
use super::record::CycleRecord;
use crate::calibrate::zone_frames::{
    self, HandEyeOptions, KnownLens, ZoneCalibrationError, ZoneMethod,
};
use crate::scene::{Registration, RegistrationMethod, Scene};
use crate::shape::Class;
use plotters::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;

/// Size of the chart, px.
pub const CHART_SIZE_PX: (u32, u32) = (900, 540);

/// Touch-up poses per zone of the study's hand-eye calibration (the count the hand-eye
/// test is checked at).
pub const STUDY_POSES: usize = 15;

/// One of the study's four cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationRow {
    /// The scene as given: two LEDs, the lens uncorrected.
    AsItWas,
    /// The camera calibrated: the recognizer undistorts the points it measures.
    Camera,
    /// The hand-eye calibrated: the zone frames from the touch-up point fit.
    HandEye,
    /// Both.
    Both,
}

impl CalibrationRow {
    /// The rows in the table's order.
    pub const ALL: [CalibrationRow; 4] = [
        CalibrationRow::AsItWas,
        CalibrationRow::Camera,
        CalibrationRow::HandEye,
        CalibrationRow::Both,
    ];

    /// The row's label.
    pub fn label(self) -> &'static str {
        match self {
            CalibrationRow::AsItWas => "as it was (two LEDs)",
            CalibrationRow::Camera => "camera calibrated",
            CalibrationRow::HandEye => "hand-eye calibrated",
            CalibrationRow::Both => "both",
        }
    }

    /// The row's key in the CSV and JSON.
    pub fn key(self) -> &'static str {
        match self {
            CalibrationRow::AsItWas => "as_it_was",
            CalibrationRow::Camera => "camera",
            CalibrationRow::HandEye => "hand_eye",
            CalibrationRow::Both => "both",
        }
    }

    /// Whether the row needs the camera calibrated.
    pub fn camera(self) -> bool {
        matches!(self, CalibrationRow::Camera | CalibrationRow::Both)
    }

    /// Whether the row needs the hand-eye calibrated.
    pub fn hand_eye(self) -> bool {
        matches!(self, CalibrationRow::HandEye | CalibrationRow::Both)
    }
}

/// The study's cycles: the chapter's pieces in its order, chamfered and chamferless
/// alternating (so that a short study has both), each with the chapter protocol's seed.
pub fn study_cycles(cycles: usize, seed: u64) -> Vec<CycleSpec> {
    plan::chapter(cycles, seed)
        .into_iter()
        .map(|c| CycleSpec {
            chamfer: c.cycle % 2 == 1,
            ..c
        })
        .collect()
}

/// `scene` with its zone frames calibrated hand-eye (the touch-up point fit at
/// [`STUDY_POSES`] poses, seeded by `seed`), the seen points undistorted with `lens`
/// when the camera is calibrated.
pub fn hand_eye_scene(
    scene: &Scene,
    seed: u64,
    lens: Option<KnownLens>,
) -> Result<Scene, ZoneCalibrationError> {
    let options = HandEyeOptions {
        poses: STUDY_POSES,
        method: ZoneMethod::Points,
        seed,
        lens,
    };
    let zones = zone_frames::calibrate_zones(scene, &options)?;
    let mut s = scene.clone();
    s.registration = Registration {
        method: RegistrationMethod::HandEye,
        file: None,
        calibration: Some(zone_frames::calibration_of(&zones)),
    };
    Ok(s)
}

/// Views of the target the study's camera calibration renders (the count the camera
/// calibration's tests are checked at).
pub const STUDY_VIEWS: usize = 20;

/// The camera of `scene` calibrated as `twin calibrate camera` does it: [`STUDY_VIEWS`]
/// rendered views of the dot grid (the scene's `[target]`, or the default) in zone 1,
/// detected and estimated by Zhang's method with Levenberg-Marquardt.
pub fn camera_estimate(
    renderer: &mut crate::render::Renderer,
    scene: &Scene,
    seed: u64,
) -> Result<crate::calibrate::CameraEstimate, crate::calibrate::CalibrationError> {
    use crate::calibrate::{detect, target::TargetPattern, views};
    let target = views::scene_target(scene, TargetPattern::Circles);
    let rendered = views::render_views(renderer, scene, 1, &target, STUDY_VIEWS, seed)?;
    let points = rendered
        .iter()
        .map(|v| detect::detect(&v.image, &target))
        .collect::<Result<Vec<_>, _>>()?;
    let size = [scene.camera.width_px, scene.camera.height_px];
    crate::calibrate::calibrate(&points, &target, size, Default::default())
}

/// The camera's tilt from the zones' plane as the calibrated camera measures it: one
/// rendered view of a dot grid ([`crate::calibrate::views::flat_target`]) lying flat on
/// the table (the first zone on it; zone 1
/// without one), detected, undistorted with `estimate`, its plane's pose
/// (`zhang::flat_view_tilt_deg`). Degrees, `camera.tilt_deg`'s convention.
pub fn camera_tilt_deg(
    renderer: &mut crate::render::Renderer,
    scene: &Scene,
    estimate: &crate::calibrate::CameraEstimate,
    seed: u64,
) -> Result<[f64; 2], crate::calibrate::CalibrationError> {
    use crate::calibrate::{detect, views, zhang};
    let target = views::flat_target();
    let zone = scene
        .zones
        .iter()
        .position(|z| z.surface == crate::scene::Surface::Table)
        .map_or(1, |i| i + 1);
    let view = views::flat_view(renderer, scene, zone, &target, seed)?;
    let points = detect::detect(&view.image, &target)?;
    zhang::flat_view_tilt_deg(&points, &target, estimate).ok_or_else(|| {
        crate::calibrate::CalibrationError::NoTilt {
            why: "the detected points give no homography".into(),
        }
    })
}

/// Mean and largest of a list, or `None` when it is empty.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanMax {
    /// How many values.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// The largest.
    pub max: f64,
}

fn mean_max(values: &[f64]) -> Option<MeanMax> {
    (!values.is_empty()).then(|| MeanMax {
        n: values.len(),
        mean: values.iter().sum::<f64>() / values.len() as f64,
        max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// One row's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RowFigures {
    /// Cycles run.
    pub cycles: usize,
    /// Zone-1 position error (length of the (X, Y) error), mm.
    pub zone1_position_error_mm: Option<MeanMax>,
    /// Zone-2 position error, mm.
    pub zone2_position_error_mm: Option<MeanMax>,
    /// Both zones together (one value per zone and cycle), mm.
    pub position_error_mm: Option<MeanMax>,
    /// |zone-1 RZ error| of the squares and radiused squares, degrees.
    pub angle_error_deg: Option<MeanMax>,
    /// Cycles inserted (IN).
    pub inserted: usize,
    /// Cycles whose class the network named (NC).
    pub nc: usize,
    /// Chamferless cycles.
    pub chamferless: usize,
    /// Of them, inserted.
    pub chamferless_inserted: usize,
}

impl RowFigures {
    /// A row's figures from its records.
    pub fn of(records: &[CycleRecord]) -> RowFigures {
        let length = |z: &Option<super::ZonePose>| {
            z.as_ref()
                .map(|z| z.error_mm[0].hypot(z.error_mm[1]))
                .filter(|v| v.is_finite())
        };
        let z1: Vec<f64> = records.iter().filter_map(|r| length(&r.zone1)).collect();
        let z2: Vec<f64> = records.iter().filter_map(|r| length(&r.zone2)).collect();
        let both: Vec<f64> = z1.iter().chain(&z2).copied().collect();
        let angle: Vec<f64> = records
            .iter()
            .filter(|r| r.piece != Class::Circle)
            .filter_map(|r| r.zone1.as_ref().and_then(|z| z.error_deg))
            .map(f64::abs)
            .filter(|v| v.is_finite())
            .collect();
        let chamferless: Vec<&CycleRecord> = records.iter().filter(|r| !r.chamfer).collect();
        RowFigures {
            cycles: records.len(),
            zone1_position_error_mm: mean_max(&z1),
            zone2_position_error_mm: mean_max(&z2),
            position_error_mm: mean_max(&both),
            angle_error_deg: mean_max(&angle),
            inserted: records.iter().filter(|r| r.inserted).count(),
            nc: records.iter().filter(|r| r.nc).count(),
            chamferless: chamferless.len(),
            chamferless_inserted: chamferless.iter().filter(|r| r.inserted).count(),
        }
    }

    /// The chamferless insertion rate, or `None` without a chamferless cycle.
    pub fn chamferless_rate(&self) -> Option<f64> {
        (self.chamferless > 0).then(|| self.chamferless_inserted as f64 / self.chamferless as f64)
    }
}

/// One row of the study: what it is, whether it could be built, and its figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyRow {
    /// Which cell.
    pub row: CalibrationRow,
    /// Why the row was not run (a calibration this build does not have), or `None`.
    pub not_built: Option<String>,
    /// What the calibration found, one line (the zone frames' distance from the truth).
    pub calibration: Option<String>,
    /// The row's figures, when it ran.
    pub figures: Option<RowFigures>,
}

/// The study: its rows over one cycle list.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationStudy {
    /// The scene file's name.
    pub scene: String,
    /// Cycles per row.
    pub cycles: usize,
    /// The seed of the cycles and the calibrations.
    pub seed: u64,
    /// The rows, in [`CalibrationRow::ALL`]'s order.
    pub rows: Vec<StudyRow>,
}

fn cell(v: Option<f64>, decimals: usize) -> String {
    match v {
        Some(v) if v.is_finite() => {
            let s = format!("{v:.decimals$}");
            if s.trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                s.trim_start_matches('-').to_string()
            } else {
                s
            }
        }
        _ => String::new(),
    }
}

impl CalibrationStudy {
    /// The table as CSV: a header, then one line per row (empty fields where a row did
    /// not run or has no value).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "row,built,cycles,zone1_mean_mm,zone1_max_mm,zone2_mean_mm,zone2_max_mm,\
             position_mean_mm,position_max_mm,angle_mean_deg,angle_max_deg,inserted,nc,\
             chamferless,chamferless_inserted,chamferless_rate\n",
        );
        for r in &self.rows {
            let f = r.figures.as_ref();
            let mm = |g: fn(&RowFigures) -> Option<MeanMax>| {
                let v = f.and_then(g);
                [cell(v.map(|m| m.mean), 3), cell(v.map(|m| m.max), 3)].join(",")
            };
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{}",
                r.row.key(),
                if r.not_built.is_none() { "Y" } else { "N" },
                f.map_or(String::new(), |f| f.cycles.to_string()),
                mm(|f| f.zone1_position_error_mm),
                mm(|f| f.zone2_position_error_mm),
                mm(|f| f.position_error_mm),
                mm(|f| f.angle_error_deg),
                f.map_or(String::new(), |f| f.inserted.to_string()),
                f.map_or(String::new(), |f| f.nc.to_string()),
                f.map_or(String::new(), |f| f.chamferless.to_string()),
                f.map_or(String::new(), |f| f.chamferless_inserted.to_string()),
                cell(f.and_then(RowFigures::chamferless_rate), 3),
            );
        }
        s
    }

    /// The study as pretty JSON.
    pub fn json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_else(|e| {
            // Plain numbers and strings always serialise; say so rather than panic.
            format!("{{\"error\": \"{e}\"}}")
        });
        s.push('\n');
        s
    }

    /// The table for the terminal.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<22} {:>13} {:>13} {:>13} {:>13} {:>5} {:>5} {:>11}",
            "row",
            "z1 mean/max",
            "z2 mean/max",
            "both mean/max",
            "|RZ| mean/max",
            "IN",
            "NC",
            "chamferless"
        );
        for r in &self.rows {
            let Some(f) = &r.figures else {
                let _ = writeln!(
                    s,
                    "{:<22} not built: {}",
                    r.row.label(),
                    r.not_built.as_deref().unwrap_or("")
                );
                continue;
            };
            let mm = |v: Option<MeanMax>, d: usize| match v {
                Some(m) => format!("{}/{}", cell(Some(m.mean), d), cell(Some(m.max), d)),
                None => "-".into(),
            };
            let _ = writeln!(
                s,
                "{:<22} {:>13} {:>13} {:>13} {:>13} {:>5} {:>5} {:>11}",
                r.row.label(),
                mm(f.zone1_position_error_mm, 2),
                mm(f.zone2_position_error_mm, 2),
                mm(f.position_error_mm, 2),
                mm(f.angle_error_deg, 2),
                format!("{}/{}", f.inserted, f.cycles),
                format!("{}/{}", f.nc, f.cycles),
                format!("{}/{}", f.chamferless_inserted, f.chamferless),
            );
        }
        for r in &self.rows {
            if let Some(c) = &r.calibration {
                let _ = writeln!(s, "{}: {c}", r.row.label());
            }
        }
        s
    }
}

/// The chart's colours: zone 1, zone 2.
const ZONE_COLOURS: [RGBColor; 2] = [RGBColor(0, 90, 200), RGBColor(200, 60, 20)];

fn draw_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    study: &CalibrationStudy,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let mut hi = 0.5f64;
    for r in &study.rows {
        if let Some(f) = &r.figures {
            for m in [f.zone1_position_error_mm, f.zone2_position_error_mm]
                .into_iter()
                .flatten()
            {
                hi = hi.max(m.max);
            }
        }
    }
    let hi = hi * 1.35;
    let groups = study.rows.len();
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Position error per zone: bar the mean, whisker to the largest",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..groups as f64, 0.0..hi)?;
    let labels: Vec<&str> = study.rows.iter().map(|r| r.row.label()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups * 2 + 1)
        .x_label_formatter(&|x| {
            let i = x.floor() as usize;
            if (x - x.floor() - 0.5).abs() < 1e-6 && i < groups {
                labels[i].to_string()
            } else {
                String::new()
            }
        })
        .y_desc("position error, mm")
        .label_style(("sans-serif", 13))
        .draw()?;
    for (g, r) in study.rows.iter().enumerate() {
        let Some(f) = &r.figures else {
            root.draw(&Text::new(
                "not built",
                (
                    (80.0 + (g as f64 + 0.3) * 800.0 / groups as f64) as i32,
                    440,
                ),
                ("sans-serif", 14),
            ))?;
            continue;
        };
        for (k, m) in [f.zone1_position_error_mm, f.zone2_position_error_mm]
            .into_iter()
            .enumerate()
        {
            let Some(m) = m else { continue };
            let x0 = g as f64 + 0.15 + 0.35 * k as f64;
            let colour = ZONE_COLOURS[k];
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x0, 0.0), (x0 + 0.3, m.mean)],
                colour.filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x0 + 0.15, m.mean), (x0 + 0.15, m.max)],
                BLACK.stroke_width(1),
            )))?;
        }
    }
    for (k, name) in ["zone 1 (pick)", "zone 2 (assembly)"].iter().enumerate() {
        let colour = ZONE_COLOURS[k];
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, 0.0), (0.0, 0.0)],
                colour.filled(),
            )))?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
    }
    plots::legend_at(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()
}

/// The study's chart as SVG and PNG ([`CHART_SIZE_PX`], the figures' built-in font).
pub fn chart(study: &CalibrationStudy) -> Result<Figure, PlotError> {
    plots::render_with(
        0,
        "calibration",
        "What the calibrations buy: position error per zone",
        CHART_SIZE_PX,
        |root| draw_chart(root, study).map_err(|e| e.to_string()),
        |root| draw_chart(root, study).map_err(|e| e.to_string()),
    )
}

/// The study's report.html: the table, the chart (inline SVG) and how it was made.
pub fn html(study: &CalibrationStudy, chart: &Figure) -> String {
    let esc = super::report::escape;
    let mut out = String::new();
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    out.push_str("<title>twin: what the calibrations buy</title>\n");
    out.push_str(
        "<style>body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:\
         collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}\
         .l{text-align:left}.note{color:#555}</style>\n</head>\n<body>\n",
    );
    out.push_str("<h1>What the calibrations buy</h1>\n");
    let _ = writeln!(
        out,
        "<p class=\"note\">Scene {}; {} cycles per row, the same cycles and seeds in every \
         row (seed {}); chamfered and chamferless holes alternate. Position error: the length \
         of where the robot reaches against the part's true centroid, per zone (docs/table1.md).\
         </p>",
        esc(&study.scene),
        study.cycles,
        study.seed
    );
    out.push_str(
        "<table>\n<tr><th class=\"l\">row</th><th>zone 1 mean / max, mm</th><th>zone 2 mean / \
         max, mm</th><th>both mean / max, mm</th><th>|RZ| mean / max, deg</th><th>IN</th>\
         <th>NC</th><th>chamferless IN</th></tr>\n",
    );
    for r in &study.rows {
        let _ = write!(out, "<tr><td class=\"l\">{}</td>", esc(r.row.label()));
        match &r.figures {
            None => {
                let _ = writeln!(
                    out,
                    "<td class=\"l\" colspan=\"7\">not built: {}</td></tr>",
                    esc(r.not_built.as_deref().unwrap_or(""))
                );
            }
            Some(f) => {
                for m in [
                    f.zone1_position_error_mm,
                    f.zone2_position_error_mm,
                    f.position_error_mm,
                    f.angle_error_deg,
                ] {
                    let _ = write!(
                        out,
                        "<td>{}</td>",
                        m.map_or("-".into(), |m| format!(
                            "{} / {}",
                            cell(Some(m.mean), 3),
                            cell(Some(m.max), 3)
                        ))
                    );
                }
                let _ = writeln!(
                    out,
                    "<td>{}/{}</td><td>{}/{}</td><td>{}/{}</td></tr>",
                    f.inserted, f.cycles, f.nc, f.cycles, f.chamferless_inserted, f.chamferless
                );
            }
        }
    }
    out.push_str("</table>\n");
    out.push_str(&chart.svg);
    out.push_str("\n<h2>The calibrations</h2>\n<ul>\n");
    for r in &study.rows {
        if let Some(c) = &r.calibration {
            let _ = writeln!(out, "<li>{}: {}</li>", esc(r.row.label()), esc(c));
        }
    }
    out.push_str(
        "</ul>\n<p class=\"note\">Hand-eye: the touch-up point fit of docs/calibration.md \
         (the real arm jogged onto both LEDs and three marks per zone at 15 approach \
         orientations, the camera's view of them, a 3D rigid fit).</p>\n</body>\n</html>\n",
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rendered_flat_view_measures_the_chapter_cameras_tilt() {
        let scene =
            Scene::from_toml_str(crate::scene::CHAPTER_CELL_TOML, "chapter-cell.toml").unwrap();
        let cam = crate::render::camera::CameraModel::at_zone(&scene, scene.zone(2).unwrap());
        let view = crate::calibrate::views::ViewCamera::of(&cam);
        // The exact camera, so that what is measured is the flat view's own error (its
        // detection on the rendered frame), apart from the estimate's.
        let estimate = crate::calibrate::CameraEstimate {
            image_size_px: view.image_size_px,
            fx_px: view.fx_px,
            fy_px: view.fy_px,
            cx_px: view.cx_px,
            cy_px: view.cy_px,
            k: view.k,
            std_errors: [0.0; 9],
            rms_px: 0.0,
            view_rms_px: vec![],
            poses: vec![],
            iterations: 0,
        };
        let mut renderer = crate::render::Renderer::new().unwrap();
        let t = camera_tilt_deg(&mut renderer, &scene, &estimate, 1).unwrap();
        // camera.tilt_deg = [0.3, -0.2].
        assert!(
            (t[0] - 0.3).abs() < 0.05 && (t[1] + 0.2).abs() < 0.05,
            "{t:?}"
        );
    }

    #[test]
    fn the_cycles_alternate_chamfers_with_the_chapters_pieces() {
        let c = study_cycles(6, 1);
        assert_eq!(c.len(), 6);
        assert!(c[0].chamfer && !c[1].chamfer);
        assert_eq!(c[0].seed, plan::chapter(1, 1)[0].seed);
    }
}
