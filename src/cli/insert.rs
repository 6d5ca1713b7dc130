//! `twin insert`: one force-guided peg-in-hole insertion in the simulated cell.

use crate::io::output::write_atomic;
use crate::robot::{self, InsertRequest};
use crate::shape::Class;
use anyhow::Context;
use std::path::PathBuf;

/// The peg shapes, as the command line spells them.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeArg {
    /// The round peg, 25 mm diameter.
    Circle,
    /// The square peg, 25 mm side.
    Square,
    /// The square peg with one corner rounded to r = 12.5 mm.
    RadiusedSquare,
}

impl From<ShapeArg> for Class {
    fn from(s: ShapeArg) -> Class {
        match s {
            ShapeArg::Circle => Class::Circle,
            ShapeArg::Square => Class::Square,
            ShapeArg::RadiusedSquare => Class::RadiusedSquare,
        }
    }
}

/// Arguments of `twin insert`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("chamfer_choice").required(true).args(["chamfer", "no_chamfer"])))]
pub struct Args {
    /// The peg (and hole) shape.
    #[arg(long, value_enum)]
    pub shape: ShapeArg,
    /// Insert into the hole with the 45-degree x 5 mm chamfer.
    #[arg(long)]
    pub chamfer: bool,
    /// Insert into the chamferless hole.
    #[arg(long)]
    pub no_chamfer: bool,
    /// Lateral error of the peg over the hole, X,Y in mm (as vision would leave it).
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, default_value = "0,0", allow_hyphen_values = true)]
    pub offset_mm: [f64; 2],
    /// Orientation error of the peg about the hole's axis, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub angle_deg: f64,
    /// Tilt of the peg's axis, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub tilt_deg: f64,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The cell (TOML); the built-in default cell without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Write the force trace here (CSV).
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
}

/// Parses `X,Y` (two numbers, mm).
fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => {
            let num = |t: &str| {
                t.parse::<f64>()
                    .map_err(|_| format!("`{t}` is not a number"))
            };
            Ok([num(x)?, num(y)?])
        }
        _ => Err(format!("expected X,Y (two numbers in mm), got `{s}`")),
    }
}

/// Runs the insertion and prints its outcome; exit code 1 when it fails.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let values_ok = args
        .offset_mm
        .iter()
        .chain([&args.angle_deg, &args.tilt_deg])
        .all(|v| v.is_finite());
    if !values_ok {
        anyhow::bail!("--offset-mm, --angle-deg and --tilt-deg must be finite numbers");
    }
    let (scene, _) = super::common::load_scene(args.scene.as_deref())?;
    let req = InsertRequest {
        shape: args.shape.into(),
        chamfer: args.chamfer,
        offset_mm: [args.offset_mm[0], args.offset_mm[1]],
        angle_deg: args.angle_deg,
        tilt_deg: args.tilt_deg,
        seed: args.seed,
    };
    let report = robot::insert(&scene, &req)?;
    if let Some(path) = &args.trace {
        write_atomic(path, robot::trace_csv(&report.trace).as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let f = report.peak_force_n;
    outln!(
        "{} {} peg, offset ({:.2}, {:.2}) mm, angle {:.1} deg, tilt {:.1} deg",
        req.shape,
        if req.chamfer {
            "chamfered"
        } else {
            "chamferless"
        },
        req.offset_mm[0],
        req.offset_mm[1],
        req.angle_deg,
        req.tilt_deg
    );
    match &report.reason {
        None if report.success => {
            outln!("success: inserted {:.1} mm deep", report.final_depth_mm)
        }
        reason => outln!("FAILED: {}", reason.as_deref().unwrap_or("not inserted")),
    }
    outln!(
        "TA: {:.2} s (simulated), motion steps: {}",
        report.ta_s,
        report.steps
    );
    outln!(
        "peak force: ({:.2}, {:.2}, {:.2}) N, peak torque: ({:.1}, {:.1}, {:.1}) N·mm",
        f[0],
        f[1],
        f[2],
        report.peak_torque_nmm[0],
        report.peak_torque_nmm[1],
        report.peak_torque_nmm[2]
    );
    outln!(
        "peak penetration: {:.4} mm, jams: {}, searched: {}",
        report.peak_penetration_mm,
        report.jams,
        report.searched
    );
    if let Some(path) = &args.trace {
        outln!("trace: {} rows in {}", report.trace.len(), path.display());
    }
    Ok(if report.success { 0 } else { 1 })
}
