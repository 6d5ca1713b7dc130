//! `twin calibrate target` and `twin calibrate camera`: rendered views of a calibration
//! target with their truth, and a camera calibrated from any frames of one.

use super::InputError;
use crate::calibrate::CalibrationError;
use crate::calibrate::detect::detect_in_file;
use crate::calibrate::target::{Target, TargetPattern};
use crate::calibrate::views::{render_views, scene_target};
use crate::calibrate::zhang::{CalibrationOptions, INTRINSIC_NAMES, calibrate};
use crate::io::output::{write_atomic, write_png_atomic};
use anyhow::Context;
use std::path::PathBuf;

/// The calibrations of `twin calibrate`.
#[derive(clap::Subcommand, Debug)]
pub enum Calibrate {
    /// Render N views of a calibration target through the scene's camera and lens.
    ///
    /// Writes DIR/view-NN.png and beside each DIR/view-NN.json: the target, its exact
    /// pose in the camera frame (OpenCV's rvec, tvec) and in the world, the exact image
    /// of every target point (OpenCV's pixel coordinates: pixel centres at integers), and
    /// the camera the renderer used.
    Target(TargetArgs),
    /// Calibrate a camera from frames of a target (Zhang's method, then
    /// Levenberg-Marquardt over every parameter).
    ///
    /// Detects the target in every frame (any 8-bit grey or RGB PNG/PGM), prints the RMS
    /// reprojection error and each parameter with its standard error, and writes the
    /// `[recognizer.camera]` section that a scene takes (append it to the scene file).
    /// Exit code 2 when a frame cannot be read, holds no target, or the views cannot
    /// calibrate (fewer than 3, or all parallel).
    Camera(CameraArgs),
    /// Calibrate each zone frame in the robot's base (hand-eye), with its uncertainty.
    ///
    /// The real arm of the scene (its kinematic errors) touches the LEDs and three marks
    /// of each zone with a pointer at --poses approach orientations and the camera sees
    /// them (--method points, a least-squares rigid fit that also finds the tool's
    /// offset), or carries a target plate the camera sees (--method tsai|park, AX = XB,
    /// eye-to-hand). Writes the zone frames to --out, which a scene reads with
    /// `[registration] method = "hand_eye", file = ...`.
    HandEye(super::hand_eye::HandEyeArgs),
}

/// The target's pattern on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum PatternArg {
    /// An asymmetric grid of dark dots (OpenCV's `CALIB_CB_ASYMMETRIC_GRID`).
    Circles,
    /// A checkerboard (its inner corners).
    Checker,
}

impl PatternArg {
    fn pattern(self) -> TargetPattern {
        match self {
            PatternArg::Circles => TargetPattern::Circles,
            PatternArg::Checker => TargetPattern::Checker,
        }
    }
}

/// Arguments of `twin calibrate target`.
#[derive(clap::Args, Debug)]
pub struct TargetArgs {
    /// The target's pattern; its geometry is the scene's `[target]` when that is of this
    /// pattern, else the pattern's default (9 x 6 corners of 12 mm, or 4 x 11 dots of
    /// pitch 8.5 mm).
    #[arg(long, value_enum)]
    pub pattern: PatternArg,
    /// How many views.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub poses: u64,
    /// Seed of the poses, lights and sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The zone whose camera looks (1, the belt; 2, the table).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub zone: u8,
    /// The cell (TOML); the built-in default cell without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// The folder to write the views to (made if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Arguments of `twin calibrate camera`.
#[derive(clap::Args, Debug)]
pub struct CameraArgs {
    /// The frames of the target (PNG or PGM, grey or RGB).
    #[arg(required = true, value_name = "FRAMES")]
    pub frames: Vec<PathBuf>,
    /// The target's pattern.
    #[arg(long, value_enum)]
    pub pattern: PatternArg,
    /// Rows of points (inner corners down a checker, rows of dots); the pattern's default
    /// without it.
    #[arg(long)]
    pub rows: Option<u32>,
    /// Points a row (inner corners along a checker, dots a row).
    #[arg(long)]
    pub cols: Option<u32>,
    /// A checker's square side, or a dot grid's pitch (half the distance between two dots
    /// of a row), mm.
    #[arg(long)]
    pub pitch_mm: Option<f64>,
    /// Estimate k3 too (a wide-angle lens); fixed at 0 without it.
    #[arg(long)]
    pub k3: bool,
    /// A frame of the same target lying flat on the table, for the camera's tilt from the
    /// zones' plane (written as `tilt_deg`); without it the camera is taken as straight
    /// down.
    #[arg(long, value_name = "FRAME")]
    pub flat: Option<PathBuf>,
    /// The camera section to write (TOML).
    #[arg(long, value_name = "CAMERA.toml")]
    pub out: PathBuf,
}

/// Runs one calibration.
pub fn run(which: &Calibrate) -> anyhow::Result<i32> {
    match which {
        Calibrate::Target(args) => run_target(args),
        Calibrate::Camera(args) => run_camera(args),
        Calibrate::HandEye(args) => super::hand_eye::run_hand_eye(args),
    }
}

fn run_target(args: &TargetArgs) -> anyhow::Result<i32> {
    let (scene, _) = super::common::load_scene(args.scene.as_deref())?;
    let target = scene_target(&scene, args.pattern.pattern());
    let mut renderer = crate::render::Renderer::new()?;
    let views = render_views(
        &mut renderer,
        &scene,
        args.zone as usize,
        &target,
        args.poses as usize,
        args.seed,
    )?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot make {}", args.out.display()))?;
    for v in &views {
        let png = args.out.join(format!("view-{:02}.png", v.truth.view));
        let json = png.with_extension("json");
        write_png_atomic(&png, &v.image)
            .with_context(|| format!("cannot write {}", png.display()))?;
        let text = serde_json::to_string_pretty(&v.truth)? + "\n";
        write_atomic(&json, text.as_bytes())
            .with_context(|| format!("cannot write {}", json.display()))?;
    }
    outln!(
        "wrote {} views of a {} x {} {} target (pitch {} mm) to {}",
        views.len(),
        target.rows,
        target.cols,
        target.pattern.name(),
        target.pitch_mm,
        args.out.display()
    );
    Ok(0)
}

fn run_camera(args: &CameraArgs) -> anyhow::Result<i32> {
    let mut target = Target::default_for(args.pattern.pattern());
    if let Some(r) = args.rows {
        target.rows = r;
    }
    if let Some(c) = args.cols {
        target.cols = c;
    }
    if let Some(p) = args.pitch_mm {
        target.pitch_mm = p;
    }
    let input = |e: CalibrationError| InputError(anyhow::Error::new(e));
    target
        .check()
        .map_err(|m| input(CalibrationError::BadTarget(m)))?;
    let mut views = Vec::new();
    let mut size: Option<[u32; 2]> = None;
    for path in &args.frames {
        let image = crate::calibrate::detect::read_frame(path).map_err(input)?;
        let dims = [image.width(), image.height()];
        if let Some(s) = size
            && s != dims
        {
            return Err(input(CalibrationError::BadFrame {
                path: path.clone(),
                why: format!(
                    "it is {} x {} px, the first frame {} x {} px",
                    dims[0], dims[1], s[0], s[1]
                ),
            })
            .into());
        }
        size = Some(dims);
        views.push(detect_in_file(path, &target).map_err(input)?);
    }
    let size = size.unwrap_or([0, 0]);
    let options = CalibrationOptions {
        k3: args.k3,
        ..CalibrationOptions::default()
    };
    let e = calibrate(&views, &target, size, options).map_err(input)?;
    outln!(
        "calibrated from {} views of a {} x {} {} target: RMS reprojection error {:.4} px \
         ({} iterations)",
        views.len(),
        target.rows,
        target.cols,
        target.pattern.name(),
        e.rms_px,
        e.iterations
    );
    let free = if args.k3 { 9 } else { 8 };
    for (i, (name, value)) in INTRINSIC_NAMES.iter().zip(e.intrinsics()).enumerate() {
        if i < free {
            outln!("  {name:>2} = {value:>14.6e} +/- {:.2e}", e.std_errors[i]);
        } else {
            outln!("  {name:>2} = {value:>14.6e} (fixed)");
        }
    }
    let mut toml = e.to_toml();
    if let Some(path) = &args.flat {
        let image = crate::calibrate::detect::read_frame(path).map_err(input)?;
        if [image.width(), image.height()] != size {
            return Err(input(CalibrationError::BadFrame {
                path: path.clone(),
                why: format!(
                    "it is {} x {} px, the views {} x {} px",
                    image.width(),
                    image.height(),
                    size[0],
                    size[1]
                ),
            })
            .into());
        }
        let points = detect_in_file(path, &target).map_err(input)?;
        let t =
            crate::calibrate::zhang::flat_view_tilt_deg(&points, &target, &e).ok_or_else(|| {
                input(CalibrationError::NoTilt {
                    why: format!("{}: its points give no homography", path.display()),
                })
            })?;
        outln!(
            "tilt from the flat view {}: [{:.4}, {:.4}] degrees",
            path.display(),
            t[0],
            t[1]
        );
        toml.push_str(&format!(
            "# The camera's tilt from the table, from the flat view (degrees, about x then y).\n\
             tilt_deg = [{:?}, {:?}]\n",
            t[0], t[1]
        ));
    }
    write_atomic(&args.out, toml.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    outln!("wrote {}", args.out.display());
    Ok(0)
}
