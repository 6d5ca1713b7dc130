//! `twin calibrate hand-eye`: the zone frames in the robot's base, written where the
//! controller reads them.

use super::InputError;
use super::common::{load_scene, write};
use crate::calibrate::hand_eye::HandEyeMethod;
use crate::calibrate::zone_frames::{
    self, HandEyeOptions, KnownLens, ZoneMethod, exact_frame, frame_distance, truth_in_robot_frame,
};
use crate::scene::hand_eye_file;
use std::path::PathBuf;

/// The method of `twin calibrate hand-eye`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Touch-up point fit (Kabsch).
    Points,
    /// AX = XB by Tsai-Lenz.
    Tsai,
    /// AX = XB by Park-Martin.
    Park,
}

/// Arguments of `twin calibrate hand-eye`.
#[derive(clap::Args, Debug)]
pub struct HandEyeArgs {
    /// The cell (TOML); the built-in ideal cell when not given.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Poses per zone (approach orientations, or target views).
    #[arg(long, default_value_t = 15, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub poses: u64,
    /// How the zone frames are measured.
    #[arg(long, value_enum, default_value_t = MethodArg::Points)]
    pub method: MethodArg,
    /// Undistort the points the camera sees with the scene's own lens (a calibrated
    /// camera); without it the touch-up reads them as the two-LED recognizer does.
    #[arg(long)]
    pub known_lens: bool,
    /// Seed of the arm's servo draws and the target views' noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The calibration file to write (TOML).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Runs `twin calibrate hand-eye`.
pub fn run_hand_eye(args: &HandEyeArgs) -> anyhow::Result<i32> {
    let (scene, _) = load_scene(args.scene.as_deref())?;
    let method = match args.method {
        MethodArg::Points => ZoneMethod::Points,
        MethodArg::Tsai => ZoneMethod::AxXb(HandEyeMethod::Tsai),
        MethodArg::Park => ZoneMethod::AxXb(HandEyeMethod::Park),
    };
    let options = HandEyeOptions {
        poses: args.poses as usize,
        method,
        seed: args.seed,
        lens: args.known_lens.then(|| KnownLens::of_scene(&scene)),
    };
    let zones = zone_frames::calibrate_zones(&scene, &options).map_err(|e| InputError(e.into()))?;
    let calibration = zone_frames::calibration_of(&zones);
    let frames = &calibration.zones;
    let text = hand_eye_file::text(&calibration, method.name(), args.seed, args.poses);
    write(&args.out, text.as_bytes())?;
    outln!(
        "zone  origin x, y (mm)        +X (deg)   sd x, y (mm)     sd (deg)  rms (mm)  \
         vs truth (mm, deg)   vs LEDs (mm, deg)"
    );
    for f in frames {
        let truth = truth_in_robot_frame(
            &scene,
            f.zone,
            calibration.tool_offset_mm,
            args.poses as usize,
        )
        .map_err(|e| InputError(e.into()))?;
        let exact = exact_frame(&scene, f.zone).map_err(|e| InputError(e.into()))?;
        let (dt, at) = frame_distance(f, &truth);
        let (de, ae) = frame_distance(f, &exact);
        outln!(
            "{:>4}  {:>9.3} {:>9.3}  {:>9.4}   {:.4} {:.4}   {:.5}   {:.4}    {:.3} {:>8.4}       {:.3} {:>8.4}",
            f.zone,
            f.origin_mm[0],
            f.origin_mm[1],
            f.x_axis_deg,
            f.origin_sd_mm[0],
            f.origin_sd_mm[1],
            f.x_axis_sd_deg,
            f.rms_residual_mm,
            dt,
            at,
            de,
            ae
        );
    }
    if let Some(t) = calibration.tool_offset_mm {
        outln!(
            "tool offset found (flange frame, taken into the controller's TCP): [{:.3}, {:.3}, {:.3}] mm",
            t[0],
            t[1],
            t[2]
        );
    }
    outln!(
        "truth: the frame the controller needs for the real arm to land on the LEDs; \
         LEDs: their true places. Wrote {}",
        args.out.display()
    );
    Ok(0)
}
