//! The hand-eye calibration's file (`twin calibrate hand-eye --out`), which a scene names
//! as `[registration] method = "hand_eye", file = "..."`: each zone frame's pose in the
//! robot's frame, with its standard deviations and how it was measured.
//!
//! TOML, one `[[zones]]` table a zone:
//!
//! ```toml
//! format = "twin-hand-eye"
//! format_version = 1
//! method = "points"
//! [[zones]]
//! zone = 1
//! origin_mm = [-25.41, -262.18]
//! x_axis_deg = 0.0312
//! origin_sd_mm = [0.004, 0.004]
//! x_axis_sd_deg = 0.0021
//! rms_residual_mm = 0.031
//! observations = 75
//! ```

use super::SceneError;
use super::toml_file::{header_at, toml_error};
use serde::Deserialize;
use std::fmt::Write as _;

/// The file's `format` key.
pub const HAND_EYE_FORMAT: &str = "twin-hand-eye";

/// One zone frame as a calibration measured it in the robot's frame.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibratedZoneFrame {
    /// The zone, 1-based.
    pub zone: usize,
    /// The zone frame's origin (LED A's centre) in the robot's frame, x and y, mm.
    pub origin_mm: [f64; 2],
    /// The direction of the zone's +X in the robot's frame, degrees from its +x towards
    /// its +y (the zone's +Y is +X turned -90 degrees there: the image's y runs along
    /// the world's -y).
    pub x_axis_deg: f64,
    /// The standard deviations of `origin_mm`, mm.
    pub origin_sd_mm: [f64; 2],
    /// The standard deviation of `x_axis_deg`, degrees.
    pub x_axis_sd_deg: f64,
    /// The fit's root-mean-square residual, mm.
    pub rms_residual_mm: f64,
    /// How many observations (touches or views) the frame was fitted to.
    pub observations: usize,
}

/// A hand-eye calibration: the zone frames, and the tool's offset it found.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct HandEyeCalibration {
    /// The zone frames in the robot's frame.
    pub zones: Vec<CalibratedZoneFrame>,
    /// The true TCP less the controller's, in the flange frame, mm, as the touch-up
    /// found it (its z is not observed by tool-down touches and is 0): the controller
    /// takes it into its tool. `None`: the tool is left as it was taught.
    pub tool_offset_mm: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileText {
    format: String,
    format_version: u32,
    method: String,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    poses: Option<u64>,
    #[serde(default)]
    tool_offset_mm: Option<[f64; 3]>,
    zones: Vec<CalibratedZoneFrame>,
}

/// The calibration of a file's text; errors name `file`.
pub fn parse(text: &str, file: &str) -> Result<HandEyeCalibration, SceneError> {
    let f: FileText = toml::from_str(text).map_err(|e| toml_error(text, file, &e, header_at))?;
    let _ = (f.seed, f.poses, &f.method);
    let bad = |message: String| SceneError {
        file: file.to_string(),
        key: None,
        line: None,
        message,
    };
    if f.format != HAND_EYE_FORMAT || f.format_version != 1 {
        return Err(bad(format!(
            "not a {HAND_EYE_FORMAT} file of version 1 (format {:?}, version {})",
            f.format, f.format_version
        )));
    }
    for z in &f.zones {
        let numbers = [
            z.origin_mm[0],
            z.origin_mm[1],
            z.x_axis_deg,
            z.origin_sd_mm[0],
            z.origin_sd_mm[1],
            z.x_axis_sd_deg,
            z.rms_residual_mm,
        ];
        if numbers.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!("zone {}: a value is not finite", z.zone)));
        }
        if z.origin_mm.iter().any(|v| v.abs() > 2500.0) || z.x_axis_deg.abs() > 360.0 {
            return Err(bad(format!(
                "zone {}: origin {:?} mm or axis {} degrees is off any table",
                z.zone, z.origin_mm, z.x_axis_deg
            )));
        }
    }
    if let Some(t) = f.tool_offset_mm
        && t.iter().any(|v| !(v.is_finite() && v.abs() <= 10.0))
    {
        return Err(bad(format!(
            "tool_offset_mm {t:?}: a TCP taught by touch is good to a few tenths of a mm; \
             more than 10 mm is another tool"
        )));
    }
    Ok(HandEyeCalibration {
        zones: f.zones,
        tool_offset_mm: f.tool_offset_mm,
    })
}

/// The file's text for `frames` measured by `method` (`points`, `tsai`, `park`).
pub fn text(calibration: &HandEyeCalibration, method: &str, seed: u64, poses: u64) -> String {
    let frames = &calibration.zones;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# The zone frames in the robot's frame: twin calibrate hand-eye --method {method} \
         --poses {poses} --seed {seed}"
    );
    let _ = writeln!(s, "format = \"{HAND_EYE_FORMAT}\"\nformat_version = 1");
    let _ = writeln!(s, "method = \"{method}\"\nseed = {seed}\nposes = {poses}");
    if let Some(t) = calibration.tool_offset_mm {
        let _ = writeln!(
            s,
            "# The TCP's offset the touch-up found (flange frame), taken into the tool.\n\
             tool_offset_mm = [{:?}, {:?}, {:?}]",
            t[0], t[1], t[2]
        );
    }
    for z in frames {
        let _ = writeln!(s, "\n[[zones]]\nzone = {}", z.zone);
        let _ = writeln!(
            s,
            "origin_mm = [{:?}, {:?}]\nx_axis_deg = {:?}",
            z.origin_mm[0], z.origin_mm[1], z.x_axis_deg
        );
        let _ = writeln!(
            s,
            "origin_sd_mm = [{:?}, {:?}]\nx_axis_sd_deg = {:?}",
            z.origin_sd_mm[0], z.origin_sd_mm[1], z.x_axis_sd_deg
        );
        let _ = writeln!(
            s,
            "rms_residual_mm = {:?}\nobservations = {}",
            z.rms_residual_mm, z.observations
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_file_reads_back_bit_for_bit() {
        let z = CalibratedZoneFrame {
            zone: 2,
            origin_mm: [-24.412345678901234, 95.1],
            x_axis_deg: 0.031,
            origin_sd_mm: [0.004, 0.005],
            x_axis_sd_deg: 0.002,
            rms_residual_mm: 0.03,
            observations: 75,
        };
        let c = HandEyeCalibration {
            zones: vec![z],
            tool_offset_mm: Some([-0.41, 0.3, 0.0]),
        };
        let t = text(&c, "points", 3, 15);
        assert_eq!(parse(&t, "f.toml").unwrap(), c);
        let e = parse(
            "format = \"x\"\nformat_version = 1\nmethod = \"p\"\nzones = []",
            "f",
        )
        .unwrap_err();
        assert!(e.to_string().contains("twin-hand-eye"), "{e}");
    }
}
