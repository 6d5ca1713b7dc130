//! The cell description: plain data parsed from a TOML file (`scenes/cell.toml` by default).
//!
//! Lengths are millimetres, angles degrees, masses kilograms, times seconds. The world
//! frame has the table top at z = 0 and +z up; the conveyor runs along +x; the camera looks
//! straight down with image x along world +x and image y along world -y.
//!
//! Parsing is strict (`deny_unknown_fields`, range-checked values) so that a typo in a scene
//! file is an error that names the file, the key and the line, never a silently ignored key.

#![warn(missing_docs)]

pub mod errors;
pub mod hand_eye_file;
pub mod parts;
pub mod ranges;
pub mod snapshot;
pub mod target;
pub mod toml_file;

use crate::shape::{Class, Shape};
use serde::Deserialize;
use std::fmt;
use std::path::Path;
use toml_file::{dotted_key, header_at, locate_key, read_text, toml_error};

/// The default cell, exactly the text of `scenes/cell.toml`.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../scenes/cell.toml");

/// The chapter's own cell, with every error source at its value: `scenes/chapter-cell.toml`.
pub const CHAPTER_CELL_TOML: &str = include_str!("../../scenes/chapter-cell.toml");

/// The file name under which the built-in default scene reports errors.
pub const DEFAULT_SCENE_NAME: &str = "scenes/cell.toml";

/// A scene file that could not be read, parsed or validated.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The file the text came from, as the caller named it.
    pub file: String,
    /// The dotted key the error is about (`conveyor.speed_mm_s`), when known.
    pub key: Option<String>,
    /// The 1-based line of the offending key or value, when known.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        if let Some(key) = &self.key {
            write!(f, "key `{key}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// A number that must be > 0.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Deserialize)]
#[serde(try_from = "f64")]
pub struct Positive(pub f64);

impl TryFrom<f64> for Positive {
    type Error = String;
    fn try_from(v: f64) -> Result<Self, String> {
        if v.is_finite() && v > 0.0 {
            Ok(Positive(v))
        } else {
            Err(format!("expected a finite number > 0, got {v}"))
        }
    }
}

/// A number that must be finite and >= 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd, Deserialize)]
#[serde(try_from = "f64")]
pub struct NonNegative(pub f64);

impl TryFrom<f64> for NonNegative {
    type Error = String;
    fn try_from(v: f64) -> Result<Self, String> {
        if v.is_finite() && v >= 0.0 {
            Ok(NonNegative(v))
        } else {
            Err(format!("expected a finite number >= 0, got {v}"))
        }
    }
}

/// A reflectance in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Deserialize)]
#[serde(try_from = "f64")]
pub struct Albedo(pub f64);

impl TryFrom<f64> for Albedo {
    type Error = String;
    fn try_from(v: f64) -> Result<Self, String> {
        if (0.0..=1.0).contains(&v) {
            Ok(Albedo(v))
        } else {
            Err(format!("expected a reflectance in [0, 1], got {v}"))
        }
    }
}

/// A finite number (rejects NaN and infinities, which TOML allows).
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd, Deserialize)]
#[serde(try_from = "f64")]
pub struct Finite(pub f64);

impl TryFrom<f64> for Finite {
    type Error = String;
    fn try_from(v: f64) -> Result<Self, String> {
        if v.is_finite() {
            Ok(Finite(v))
        } else {
            Err(format!("expected a finite number, got {v}"))
        }
    }
}

/// A 2D point or size in mm.
pub type Xy = [Finite; 2];

/// The table whose top (z = 0) is the surface of the assembly zone.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Length (x) and width (y) of the top, mm, centred on the world origin.
    pub size_mm: [Positive; 2],
    /// Thickness below the top, mm.
    pub thickness_mm: Positive,
    /// Diffuse reflectance of the top.
    pub albedo: Albedo,
}

/// The conveyor of zone 1: a belt between fixed side rails flush with it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conveyor {
    /// Centre of the belt in the table plane, mm.
    pub centre_mm: Xy,
    /// Length of the belt along x, mm.
    pub length_mm: Positive,
    /// Width of the moving belt along y, mm.
    pub belt_width_mm: Positive,
    /// Width of each fixed side rail, mm.
    pub rail_width_mm: Positive,
    /// Height of the belt surface above the table top, mm.
    pub height_mm: Positive,
    /// Belt surface speed along +x, mm/s (negative runs backwards).
    pub speed_mm_s: Finite,
    /// Diffuse reflectance of the belt.
    pub belt_albedo: Albedo,
    /// Diffuse reflectance of the side rails.
    pub rail_albedo: Albedo,
    /// Coulomb friction coefficient of the belt surface.
    pub friction: NonNegative,
}

impl Conveyor {
    /// Height of the belt surface above the table, mm.
    pub fn surface_z_mm(&self) -> f64 {
        self.height_mm.0
    }
}

/// The calibration LEDs shared by all zones.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leds {
    /// Disc diameter, mm.
    pub diameter_mm: Positive,
    /// Centre-to-centre distance of LED A and LED B, mm.
    pub spacing_mm: Positive,
    /// Emitted radiance relative to a white diffuser under the nominal key light.
    pub radiance: Positive,
}

/// Which surface a zone's parts (and LEDs) lie on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Surface {
    /// The belt (and its flush side rails).
    Conveyor,
    /// The table top.
    Table,
}

/// One vision zone: where the positioning system takes the camera, and its LEDs.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Short name (`pick`, `assembly`).
    pub name: String,
    /// The surface the zone's parts rest on.
    pub surface: Surface,
    /// Camera optical centre over the table plane at this zone, mm.
    pub camera_xy_mm: Xy,
    /// Centre of LED A (LED B lies `spacing_mm` further along +x), mm.
    pub led_a_xy_mm: Xy,
    /// How far the place of LED A that the controller was given (measured in the robot's
    /// frame by hand) lies from the true one, mm; zero in the ideal cell.
    #[serde(default)]
    pub led_a_error_mm: Xy,
    /// The same for LED B, mm.
    #[serde(default)]
    pub led_b_error_mm: Xy,
    /// The hand-eye calibration's marks on the zone's surface (conical seats a pointer
    /// tool touches), world x, y, mm; absent: [`DEFAULT_MARK_OFFSETS_MM`] from the camera's
    /// place. Each must lie on the table and in the camera's view, and they must not all
    /// lie on one line with the LEDs.
    #[serde(default)]
    pub marks_xy_mm: Option<Vec<Xy>>,
}

/// Where a zone's three calibration marks lie by default, from the point under the
/// camera, mm: two on the near side of the view and one far, about 90 mm out, which puts
/// zone 1's on the belt's fixed side rails and zone 2's clear of the blocks, within the
/// nominal camera's 200 x 150 mm view. A cell's integrator sets them where its fixture
/// has room (`zones[].marks_xy_mm`), anywhere in view.
pub const DEFAULT_MARK_OFFSETS_MM: [[f64; 2]; 3] = [[-90.0, -65.0], [90.0, -65.0], [-90.0, 65.0]];

/// One female block with its hole.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Cross-section of the hole (the mating peg's class).
    pub class: Class,
    /// Centre of the block (and of the hole's bounding square) on the table, mm.
    pub centre_xy_mm: Xy,
    /// Rotation about +z (counter-clockwise seen from above), degrees.
    pub yaw_deg: Finite,
    /// Whether the hole mouth has the chamfer of `block_geometry`.
    pub chamfer: bool,
}

/// Dimensions shared by all female blocks.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockGeometry {
    /// Side of the square block, mm.
    pub side_mm: Positive,
    /// Height of the block, mm.
    pub height_mm: Positive,
    /// Depth of the hole from the block top, mm.
    pub hole_depth_mm: Positive,
    /// Diametral clearance: hole size = peg size + clearance, mm.
    pub clearance_mm: NonNegative,
    /// Width of the chamfer at the mouth, mm.
    pub chamfer_width_mm: Positive,
    /// Chamfer angle from the vertical, degrees.
    pub chamfer_angle_deg: Positive,
    /// Diffuse reflectance of the block.
    pub albedo: Albedo,
    /// Diffuse reflectance of the inside of the hole.
    pub hole_albedo: Albedo,
    /// Convex sectors per full turn of a round hole or rounded corner.
    pub round_sectors: u32,
}

impl BlockGeometry {
    /// The size of a hole's mouth at the block top, mm: the hole's size, widened by the
    /// chamfer on both sides when it has one.
    pub fn mouth_mm(&self, hole_size_mm: f64, chamfer: bool) -> f64 {
        hole_size_mm
            + if chamfer {
                2.0 * self.chamfer_width_mm.0
            } else {
                0.0
            }
    }

    /// Depth of the chamfer below the block top, mm.
    pub fn chamfer_depth_mm(&self) -> f64 {
        self.chamfer_width_mm.0 / self.chamfer_angle_deg.0.to_radians().tan()
    }
}

/// One peg to place on the belt.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PegItem {
    /// Cross-section class.
    pub class: Class,
    /// Diameter or side, mm.
    pub size_mm: Positive,
}

impl PegItem {
    /// The cross-section as a [`Shape`].
    pub fn shape(&self) -> Shape {
        Shape::new(self.class, self.size_mm.0)
    }
}

/// The pegs and their shared material.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pegs {
    /// Density, kg/mm^3 (aluminium 2.7e-6).
    pub density_kg_mm3: Positive,
    /// Length of every peg along its axis, mm.
    pub length_mm: Positive,
    /// Diffuse reflectance.
    pub albedo: Albedo,
    /// Specular reflectance of the brushed aluminium.
    pub specular: Albedo,
    /// Blinn-Phong exponent of the specular lobe.
    pub shininess: Positive,
    /// Weight (0-1) of the anisotropic lobe of the brushing, against the isotropic one.
    pub brushed_anisotropy: Albedo,
    /// Coulomb friction coefficient.
    pub friction: NonNegative,
    /// The pegs, one entry per peg.
    pub items: Vec<PegItem>,
}

/// The shadow-casting key light.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyLight {
    /// Azimuth of the direction towards the light, from +x towards +y, degrees.
    pub azimuth_deg: Finite,
    /// Elevation of the direction towards the light above the table plane, degrees.
    pub elevation_deg: Positive,
    /// Nominal irradiance (1 = saturates a white diffuser at unit gain).
    pub intensity: NonNegative,
    /// Range of the per-frame random intensity.
    pub intensity_range: [NonNegative; 2],
    /// Largest per-frame random tilt of the direction, degrees.
    pub direction_jitter_deg: NonNegative,
    /// Side of the square shadow map, texels.
    pub shadow_map_px: u32,
}

/// The ambient (sky) light.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientLight {
    /// Nominal ambient irradiance.
    pub intensity: NonNegative,
    /// Range of the per-frame random intensity.
    pub intensity_range: [NonNegative; 2],
}

/// The lights of the cell.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lights {
    /// Key light (casts shadows).
    pub key: KeyLight,
    /// Ambient light.
    pub ambient: AmbientLight,
}

/// The camera on the X-Y positioning system, looking straight down.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Image width, px.
    pub width_px: u32,
    /// Image height, px.
    pub height_px: u32,
    /// Focal length, px (square pixels, principal point at the image centre).
    pub focal_px: Positive,
    /// Height of the optical centre above the table top, mm.
    pub mount_height_mm: Positive,
    /// Near clipping distance, mm.
    pub near_mm: Positive,
    /// Far clipping distance, mm.
    pub far_mm: Positive,
    /// Multisample count for anti-aliasing (1 or 4).
    pub msaa: u32,
    /// The lens's Brown-Conrady distortion `[k1, k2, p1, p2]` (OpenCV's order, on
    /// normalised image coordinates); zeros for a distortion-free lens.
    #[serde(default)]
    pub distortion: [Finite; 4],
    /// Tilt of the optical axis from the vertical: the camera turned about its own x
    /// (image right) and then its y (image down) axis, degrees.
    #[serde(default)]
    pub tilt_deg: [Finite; 2],
}

impl Camera {
    /// Whether the lens distorts.
    pub fn distorts(&self) -> bool {
        self.distortion.iter().any(|k| k.0 != 0.0)
    }
}

/// Which of the recogniser's methods the cell's vision system runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecognizerMethod {
    /// Today's: sub-pixel boundaries, their area centroid, the refined orientation.
    #[default]
    Refined,
    /// The chapter's own: the integer-pixel boundary centroid of eq. (1) and the longest
    /// chord through it (eqs. 2-3).
    Chapter,
}

/// Where the controller takes a female block's turn from when it turns the peg to the
/// hole.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HoleAngle {
    /// The angle vision measured in zone 2.
    #[default]
    Vision,
    /// The block's yaw as its fixture holds it (`blocks[].yaw_deg`): the chapter's zone 2,
    /// where "the location of the female component was fixed, hence the angle", and only
    /// the hole's place is measured.
    Fixture,
}

/// What the cell's vision system computes and knows.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisionSystem {
    /// The recogniser's method.
    #[serde(default)]
    pub method: RecognizerMethod,
    /// Whether the vision system knows the camera (focal length, principal point, its
    /// height), and so moves each centroid from the LED plane to the part's top; the
    /// chapter's two-LED calibration knows only scale and rotation.
    #[serde(default = "yes")]
    pub camera_model: bool,
    /// The camera as calibrated (`twin calibrate camera`): with it the recognizer
    /// undistorts the points it measures, and its focal length and principal point
    /// replace the nominal ones of the perspective correction. Absent: the lens is
    /// unknown to the vision system (the chapter's cell).
    #[serde(default)]
    pub camera: Option<CalibratedCamera>,
    /// Where the hole's turn comes from: vision, or the blocks' fixture.
    #[serde(default)]
    pub hole_angle: HoleAngle,
}

/// A calibrated camera in OpenCV's model (`[recognizer.camera]`, as `twin calibrate
/// camera` writes it): pixel centres at integers, distortion on normalised coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct CalibratedCamera {
    /// The image size calibrated at, px: the scene's camera's.
    pub image_size_px: [u32; 2],
    /// Focal length along x, px (range 10-100000, `scene::ranges`).
    pub fx_px: f64,
    /// Focal length along y, px.
    pub fy_px: f64,
    /// Principal point x, px (within the frame).
    pub cx_px: f64,
    /// Principal point y, px.
    pub cy_px: f64,
    /// Brown-Conrady `[k1, k2, p1, p2, k3]` (range -1 to 1 each, as `camera.distortion`).
    pub distortion: [f64; 5],
    /// The calibration's RMS reprojection error, px (for the record).
    #[serde(default)]
    pub rms_px: Option<f64>,
    /// The camera's tilt from the zones' plane, degrees (about its x axis, then its y
    /// axis, as `camera.tilt_deg`; range -5 to 5, `scene::ranges`): the pose of a view of
    /// the target lying flat on the table (`calibrate::views::flat_view`). With it the
    /// recognizer levels what it measures; absent, the camera is taken as straight down.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_deg: Option<[f64; 2]>,
}

fn yes() -> bool {
    true
}

impl Default for VisionSystem {
    fn default() -> Self {
        VisionSystem {
            method: RecognizerMethod::Refined,
            camera_model: true,
            camera: None,
            hole_angle: HoleAngle::Vision,
        }
    }
}

/// The arm's errors: what its true kinematics differ by from the nominal ones that the
/// controller inverts. All zero in the ideal cell.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotErrors {
    /// Each joint's zero offset (A1 to A6), degrees.
    #[serde(default)]
    pub joint_offset_deg: [Finite; 6],
    /// Each joint's error of the DH length `a`, mm.
    #[serde(default)]
    pub link_a_error_mm: [Finite; 6],
    /// Each joint's error of the DH offset `d`, mm.
    #[serde(default)]
    pub link_d_error_mm: [Finite; 6],
    /// Each joint's error of the DH twist `alpha`, degrees.
    #[serde(default)]
    pub link_alpha_error_deg: [Finite; 6],
    /// Each joint's gearbox backlash (lost motion), degrees.
    #[serde(default)]
    pub backlash_deg: [NonNegative; 6],
    /// Each joint's servo position deadband (where a move's end settles), degrees.
    #[serde(default)]
    pub deadband_deg: [NonNegative; 6],
    /// The true tool centre point's offset from the nominal one, in the flange frame, mm.
    #[serde(default)]
    pub tool_error_mm: [Finite; 3],
}

impl RobotErrors {
    /// Whether every error is zero (the ideal arm).
    pub fn is_ideal(&self) -> bool {
        *self == RobotErrors::default()
    }
}

/// How the LEDs' places in the robot's frame were measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegistrationMethod {
    /// Measured by hand from the robot's reference marks: the places are the true ones
    /// plus `zones[].led_*_error_mm`.
    #[default]
    Hand,
    /// Touched up with the robot's tool (KUKA's three-point base calibration): the places
    /// are where the controller's nominal kinematics put the tool when it really stood on
    /// each LED, plus the eye's error `zones[].led_*_error_mm`; the arm's own error there
    /// is taken into the zone's frame.
    TouchUp,
    /// Calibrated (`twin calibrate hand-eye`): each zone frame's pose in the robot's
    /// frame as the calibration file `registration.file` gives it; the LEDs' measured
    /// places (`zones[].led_*_error_mm`) are not used.
    HandEye,
}

/// How the cell's zone frames were registered in the robot's frame.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Registration {
    /// How the LEDs' places were measured.
    #[serde(default)]
    pub method: RegistrationMethod,
    /// The hand-eye calibration file (`twin calibrate hand-eye --out`), relative to the
    /// scene file's folder; only with `method = "hand_eye"`, which needs it.
    #[serde(default)]
    pub file: Option<String>,
    /// The calibration read from `file` (or set by a study): no key of the scene.
    #[serde(skip)]
    pub calibration: Option<hand_eye_file::HandEyeCalibration>,
}

/// How the gripper takes a peg.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperKind {
    /// The peg is held where it lies: it keeps its whole offset and turn (the ideal cell's).
    #[default]
    Ideal,
    /// Two parallel jaws close on the peg in the physics, centring it across them and
    /// turning a square peg's faces onto them.
    Jaws,
}

/// The gripper.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gripper {
    /// How it takes a peg.
    #[serde(default)]
    pub model: GripperKind,
    /// Coulomb friction between the jaws' pads and the peg (`jaws` only). 0.61 when not
    /// given: dry aluminium on mild steel, static (the Engineering ToolBox's table after
    /// Marks' Standard Handbook). It decides which turns the jaws take out (`robot::grip`).
    #[serde(default = "dry_steel_pads")]
    pub pad_friction: NonNegative,
}

impl Default for Gripper {
    fn default() -> Self {
        Gripper {
            model: GripperKind::default(),
            pad_friction: dry_steel_pads(),
        }
    }
}

fn dry_steel_pads() -> NonNegative {
    NonNegative(0.61)
}

/// The cell's timing: the controller's step and the machines' speeds. The ideal cell's
/// values are today's: a 12 ms sensor-interface cycle with no waiting, the arm at full
/// speed.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellTiming {
    /// Reading the wrist's force/torque sensor, once per controller step, s.
    #[serde(default)]
    pub sensor_read_s: NonNegative,
    /// The controller's decision (the network's recall), once per step, s.
    #[serde(default)]
    pub decide_s: NonNegative,
    /// Bytes of a motion command and its acknowledgement on the serial line, per step.
    #[serde(default)]
    pub command_bytes: NonNegative,
    /// The serial line's rate, bit/s (10 bits a byte: start, 8 data, stop).
    #[serde(default = "no_line")]
    pub serial_baud: Positive,
    /// The robot controller's time to interpret a motion command and start it (its
    /// advance run and motion planning), per step, s.
    #[serde(default)]
    pub motion_start_s: NonNegative,
    /// The arm's programmed speed override (KRL `$OV_PRO`): a fraction of its joint and
    /// path speeds and accelerations.
    #[serde(default = "full")]
    pub arm_speed_override: Positive,
    /// The camera stage's travel speed, mm/s.
    #[serde(default = "stage_speed")]
    pub stage_speed_mm_s: Positive,
}

fn no_line() -> Positive {
    Positive(1e9)
}
fn full() -> Positive {
    Positive(1.0)
}
fn stage_speed() -> Positive {
    Positive(250.0)
}

impl Default for CellTiming {
    fn default() -> Self {
        CellTiming {
            sensor_read_s: NonNegative(0.0),
            decide_s: NonNegative(0.0),
            command_bytes: NonNegative(0.0),
            serial_baud: no_line(),
            motion_start_s: NonNegative(0.0),
            arm_speed_override: full(),
            stage_speed_mm_s: stage_speed(),
        }
    }
}

impl CellTiming {
    /// The time a controller step waits, beyond its motion, for the sensor, the decision,
    /// the serial line and the robot controller, s.
    pub fn step_wait_s(&self) -> f64 {
        self.sensor_read_s.0
            + self.decide_s.0
            + self.command_bytes.0 * 10.0 / self.serial_baud.0
            + self.motion_start_s.0
    }
}

/// A parameter fitted to the chapter's Table 1, as the scene declares it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fitted {
    /// The dotted scene key (`timing.motion_start_s`).
    pub key: String,
    /// The Table 1 column it was fitted to (`TA_s`).
    pub column: String,
}

/// The camera sensor model applied to the linear radiance.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensor {
    /// Exposure (multiplies the radiance).
    pub exposure: Positive,
    /// Analogue gain (multiplies the exposed signal).
    pub gain: Positive,
    /// Gamma exponent applied to the normalised signal.
    pub gamma: Positive,
    /// Relative fall-off at the image corner.
    pub vignetting: Albedo,
    /// Read noise standard deviation, grey levels.
    pub read_noise: NonNegative,
    /// Shot noise standard deviation at full scale, grey levels.
    pub shot_noise: NonNegative,
    /// Standard deviation of the lens's point spread (with the pixel's own aperture), px:
    /// a Gaussian's, or with a distorting lens the distortion pass's B-spline's and a
    /// Gaussian's together; applied to the linear radiance before the sensor's response.
    pub lens_blur_px: NonNegative,
    /// The share of the light over full scale that spreads into a halo round it (CCD
    /// blooming and lens glare round a saturated source such as an LED).
    pub bloom_strength: NonNegative,
    /// Standard deviation of the halo's Gaussian, px.
    pub bloom_radius_px: Positive,
    /// Shutter time, s: how far the belt and what rides on it move during the frame
    /// (the brightness is `exposure`'s).
    pub exposure_time_s: Positive,
}

/// The whole cell.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The table.
    pub table: Table,
    /// The conveyor (zone 1).
    pub conveyor: Conveyor,
    /// The calibration LEDs.
    pub leds: Leds,
    /// The vision zones; zone n (1-based) is `zones[n - 1]`.
    pub zones: Vec<Zone>,
    /// The female blocks of the assembly area.
    pub blocks: Vec<Block>,
    /// Dimensions shared by the blocks.
    pub block_geometry: BlockGeometry,
    /// The pegs on the belt.
    pub pegs: Pegs,
    /// The lights.
    pub lights: Lights,
    /// The camera.
    pub camera: Camera,
    /// The sensor model.
    pub sensor: Sensor,
    /// What the vision system computes and knows.
    #[serde(default)]
    pub recognizer: VisionSystem,
    /// How the zone frames were registered in the robot's frame.
    #[serde(default)]
    pub registration: Registration,
    /// The arm's kinematic errors.
    #[serde(default)]
    pub robot: RobotErrors,
    /// The gripper.
    #[serde(default)]
    pub gripper: Gripper,
    /// The controller's step and the machines' speeds.
    #[serde(default)]
    pub timing: CellTiming,
    /// The parameters fitted to the chapter's Table 1 (none in the ideal cell).
    #[serde(default)]
    pub fitted: Vec<Fitted>,
    /// The calibration target that `twin calibrate target` places in view (none: the
    /// default one of the pattern asked for).
    #[serde(default)]
    pub target: Option<target::Target>,
}

impl Default for Scene {
    /// The built-in cell of `scenes/cell.toml`.
    fn default() -> Self {
        // The text is compiled in and covered by tests, so it always parses.
        Scene::from_toml_str(DEFAULT_SCENE_TOML, DEFAULT_SCENE_NAME)
            .unwrap_or_else(|e| unreachable!("built-in scene is invalid: {e}"))
    }
}

impl Scene {
    /// Parses and validates a scene; errors name `file_name`, the key and the line.
    pub fn from_toml_str(text: &str, file_name: &str) -> Result<Scene, SceneError> {
        let mut scene: Scene =
            toml::from_str(text).map_err(|e| toml_error(text, file_name, &e, header_at))?;
        scene.validate(text, file_name)?;
        scene.load_registration(text, file_name)?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let name = path.display().to_string();
        let text = read_text(path, &name, "cannot read")?;
        Scene::from_toml_str(&text, &name)
    }

    /// Reads the hand-eye calibration file that `registration.file` names (relative to
    /// the folder of `file_name`), and checks that it goes with the method.
    fn load_registration(&mut self, text: &str, file_name: &str) -> Result<(), SceneError> {
        let err = |message: String| SceneError {
            file: file_name.to_string(),
            key: Some("registration.file".into()),
            line: locate_key(text, "registration", None, "file")
                .or_else(|| locate_key(text, "registration", None, "method")),
            message,
        };
        let hand_eye = self.registration.method == RegistrationMethod::HandEye;
        match (&self.registration.file, hand_eye) {
            (None, false) => Ok(()),
            (None, true) => Err(err(
                "registration.method = \"hand_eye\" needs the calibration's file".into(),
            )),
            (Some(_), false) => Err(err(
                "a calibration file is read only with registration.method = \"hand_eye\"".into(),
            )),
            (Some(f), true) => {
                let base = Path::new(file_name).parent().unwrap_or(Path::new(""));
                let path = base.join(f);
                let name = path.display().to_string();
                let body = read_text(&path, &name, "cannot read the hand-eye calibration")?;
                let calibration = hand_eye_file::parse(&body, &name)?;
                let frames = &calibration.zones;
                for z in frames {
                    if z.zone == 0 || z.zone > self.zones.len() {
                        return Err(err(format!(
                            "{name}: zone {} is not one of the scene's zones 1 to {}",
                            z.zone,
                            self.zones.len()
                        )));
                    }
                }
                for n in 1..=self.zones.len() {
                    if !frames.iter().any(|z| z.zone == n) {
                        return Err(err(format!("{name} has no frame for zone {n}")));
                    }
                }
                self.registration.calibration = Some(calibration);
                Ok(())
            }
        }
    }

    /// The hand-eye calibration's marks of `zone` (its own, or the defaults from the
    /// camera's place), on the zone's surface, world mm.
    pub fn zone_marks_mm(&self, zone: &Zone) -> Vec<[f64; 3]> {
        let z = self.surface_z_mm(zone);
        match &zone.marks_xy_mm {
            Some(marks) => marks.iter().map(|m| [m[0].0, m[1].0, z]).collect(),
            None => DEFAULT_MARK_OFFSETS_MM
                .iter()
                .map(|o| {
                    [
                        zone.camera_xy_mm[0].0 + o[0],
                        zone.camera_xy_mm[1].0 + o[1],
                        z,
                    ]
                })
                .collect(),
        }
    }

    /// Zone `n` (1-based, as the cell's protocol numbers them).
    pub fn zone(&self, n: usize) -> Result<&Zone, SceneError> {
        n.checked_sub(1)
            .and_then(|i| self.zones.get(i))
            .ok_or_else(|| SceneError {
                file: "scene".into(),
                key: Some("zones".into()),
                line: None,
                message: format!("no zone {n}: the scene has zones 1 to {}", self.zones.len()),
            })
    }

    /// Height above the table of the surface the parts of `zone` rest on, mm.
    pub fn surface_z_mm(&self, zone: &Zone) -> f64 {
        match zone.surface {
            Surface::Conveyor => self.conveyor.surface_z_mm(),
            Surface::Table => 0.0,
        }
    }

    /// Where the controller believes both LEDs of `zone` lie (A then B): the true places
    /// plus the registration errors, mm.
    pub fn led_registered_mm(&self, zone: &Zone) -> [[f64; 3]; 2] {
        let [mut a, mut b] = self.led_centres_mm(zone);
        for k in 0..2 {
            a[k] += zone.led_a_error_mm[k].0;
            b[k] += zone.led_b_error_mm[k].0;
        }
        [a, b]
    }

    /// The world position of both LEDs of `zone` (A then B), mm.
    pub fn led_centres_mm(&self, zone: &Zone) -> [[f64; 3]; 2] {
        let z = self.surface_z_mm(zone);
        let a = [zone.led_a_xy_mm[0].0, zone.led_a_xy_mm[1].0, z];
        [a, [a[0] + self.leds.spacing_mm.0, a[1], z]]
    }

    /// The hole cross-section of a block: the peg size plus the diametral clearance.
    pub fn hole_shape(&self, block: &Block) -> Shape {
        let peg = self
            .pegs
            .items
            .iter()
            .find(|p| p.class == block.class)
            .map(|p| p.size_mm.0)
            .unwrap_or(25.0);
        Shape::new(block.class, peg + self.block_geometry.clearance_mm.0)
    }

    fn validate(&self, text: &str, file: &str) -> Result<(), SceneError> {
        let err = |table: &str, index: Option<usize>, key: &str, message: String| SceneError {
            file: file.to_string(),
            key: Some(dotted_key(table, index, key)),
            line: locate_key(text, table, index, key),
            message,
        };
        // Every quantity within its plausible range first: the relations below assume
        // sane magnitudes.
        let doc: toml::Table =
            toml::from_str(text).map_err(|e| toml_error(text, file, &e, header_at))?;
        if let Some(bad) = ranges::check(&doc) {
            return Err(err(&bad.table, bad.index, &bad.key, bad.message()));
        }
        if self.zones.len() < 2 {
            return Err(err(
                "",
                None,
                "zones",
                format!("expected at least 2 zones, found {}", self.zones.len()),
            ));
        }
        let c = &self.camera;
        if c.msaa != 1 && c.msaa != 4 {
            return Err(err(
                "camera",
                None,
                "msaa",
                format!("expected 1 or 4, got {}", c.msaa),
            ));
        }
        if c.far_mm.0 <= c.near_mm.0 {
            return Err(err("camera", None, "far_mm", "must exceed near_mm".into()));
        }
        let top = self
            .conveyor
            .height_mm
            .0
            .max(self.block_geometry.height_mm.0)
            + self.pegs.length_mm.0;
        if c.mount_height_mm.0 <= top + c.near_mm.0 {
            return Err(err(
                "camera",
                None,
                "mount_height_mm",
                format!("must exceed the highest part top ({top} mm) plus near_mm"),
            ));
        }
        let key = &self.lights.key;
        for (table, range) in [
            ("lights.key", key.intensity_range),
            ("lights.ambient", self.lights.ambient.intensity_range),
        ] {
            if range[0].0 > range[1].0 {
                return Err(err(
                    table,
                    None,
                    "intensity_range",
                    "expected [low, high]".into(),
                ));
            }
        }
        let g = &self.block_geometry;
        if g.hole_depth_mm.0 >= g.height_mm.0 {
            return Err(err(
                "block_geometry",
                None,
                "hole_depth_mm",
                "must be < height_mm".into(),
            ));
        }
        if g.chamfer_angle_deg.0 >= 90.0 || g.chamfer_depth_mm() >= g.hole_depth_mm.0 {
            return Err(err(
                "block_geometry",
                None,
                "chamfer_angle_deg",
                "the chamfer must be shallower than the hole (angle < 90)".into(),
            ));
        }
        for (i, b) in self.blocks.iter().enumerate() {
            let mouth = g.mouth_mm(self.hole_shape(b).size_mm, b.chamfer);
            if mouth + 2.0 >= g.side_mm.0 {
                return Err(err(
                    "blocks",
                    Some(i),
                    "class",
                    format!(
                        "hole mouth {mouth} mm leaves no wall in a {} mm block",
                        g.side_mm.0
                    ),
                ));
            }
        }
        if self.pegs.items.is_empty() {
            return Err(err(
                "pegs",
                None,
                "items",
                "expected at least one peg".into(),
            ));
        }
        if self.pegs.items.len() > 12 {
            return Err(err(
                "pegs",
                None,
                "items",
                "at most 12 pegs fit the pick zone".into(),
            ));
        }
        if let Some(e) = &self.recognizer.camera
            && e.image_size_px != [c.width_px, c.height_px]
        {
            return Err(err(
                "recognizer.camera",
                None,
                "image_size_px",
                format!(
                    "calibrated at {} x {} px, the camera's frames are {} x {} px",
                    e.image_size_px[0], e.image_size_px[1], c.width_px, c.height_px
                ),
            ));
        }
        if let Some(t) = &self.target
            && let Err(message) = t.check()
        {
            return Err(err("target", None, "rows", message));
        }
        self.validate_relations(&err)
    }

    /// The relations between quantities that each lie in their own plausible range: the
    /// clearance against the pegs, the cell's parts on the table, the pegs on the belt.
    fn validate_relations(
        &self,
        err: &impl Fn(&str, Option<usize>, &str, String) -> SceneError,
    ) -> Result<(), SceneError> {
        let smallest_peg = self
            .pegs
            .items
            .iter()
            .map(|p| p.size_mm.0)
            .fold(f64::INFINITY, f64::min);
        let clearance = self.block_geometry.clearance_mm.0;
        if clearance >= smallest_peg {
            return Err(err(
                "block_geometry",
                None,
                "clearance_mm",
                format!("{clearance} mm must be less than the smallest peg ({smallest_peg} mm)"),
            ));
        }
        let half_table = [self.table.size_mm[0].0 / 2.0, self.table.size_mm[1].0 / 2.0];
        let on_table = |xy: [f64; 2], half_extent: [f64; 2]| {
            (0..2).all(|k| xy[k].abs() + half_extent[k] <= half_table[k])
        };
        let c = &self.conveyor;
        let conveyor_half = [
            c.length_mm.0 / 2.0,
            c.belt_width_mm.0 / 2.0 + c.rail_width_mm.0,
        ];
        if !on_table([c.centre_mm[0].0, c.centre_mm[1].0], conveyor_half) {
            return Err(err(
                "conveyor",
                None,
                "centre_mm",
                format!(
                    "the conveyor ({} x {} mm with its rails) does not fit on the {} x {} mm table",
                    2.0 * conveyor_half[0],
                    2.0 * conveyor_half[1],
                    self.table.size_mm[0].0,
                    self.table.size_mm[1].0
                ),
            ));
        }
        // Half the block's diagonal: on the table whatever its yaw.
        let block_half = self.block_geometry.side_mm.0 * std::f64::consts::FRAC_1_SQRT_2;
        for (i, b) in self.blocks.iter().enumerate() {
            if !on_table([b.centre_xy_mm[0].0, b.centre_xy_mm[1].0], [block_half; 2]) {
                return Err(err(
                    "blocks",
                    Some(i),
                    "centre_xy_mm",
                    "the block does not lie on the table".into(),
                ));
            }
        }
        let spacing = self.leds.spacing_mm.0;
        for (i, z) in self.zones.iter().enumerate() {
            if !on_table([z.camera_xy_mm[0].0, z.camera_xy_mm[1].0], [0.0; 2]) {
                return Err(err(
                    "zones",
                    Some(i),
                    "camera_xy_mm",
                    "the camera must look at a point of the table".into(),
                ));
            }
            let (a, b) = ([z.led_a_xy_mm[0].0, z.led_a_xy_mm[1].0], spacing);
            if !on_table(a, [0.0; 2]) || !on_table([a[0] + b, a[1]], [0.0; 2]) {
                return Err(err(
                    "zones",
                    Some(i),
                    "led_a_xy_mm",
                    "both LEDs must lie on the table".into(),
                ));
            }
            for m in z.marks_xy_mm.iter().flatten() {
                if !on_table([m[0].0, m[1].0], [0.0; 2]) {
                    return Err(err(
                        "zones",
                        Some(i),
                        "marks_xy_mm",
                        format!(
                            "the mark at ({}, {}) mm is not on the table",
                            m[0].0, m[1].0
                        ),
                    ));
                }
            }
        }
        if self.leds.diameter_mm.0 >= spacing {
            return Err(err(
                "leds",
                None,
                "diameter_mm",
                format!("must be less than spacing_mm ({spacing} mm)"),
            ));
        }
        // The physics drops pegs 2 mm clear of the belt's edges.
        for (i, p) in self.pegs.items.iter().enumerate() {
            let across = 2.0 * p.shape().bounding_radius_mm() + 4.0;
            if across >= c.belt_width_mm.0 {
                return Err(err(
                    "pegs.items",
                    Some(i),
                    "size_mm",
                    format!(
                        "a {} mm peg ({across:.1} mm across with its margin) does not fit \
                         the {} mm belt",
                        p.size_mm.0, c.belt_width_mm.0
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_parses_and_has_two_zones() {
        let s = Scene::default();
        assert_eq!(s.zones.len(), 2);
        assert_eq!(s.pegs.items.len(), 3);
        assert_eq!(s.blocks.len(), 6);
    }

    #[test]
    fn nominal_view_is_about_3_2_px_per_mm_on_the_belt() {
        let s = Scene::default();
        let d = s.camera.mount_height_mm.0 - s.conveyor.surface_z_mm();
        let px_per_mm = s.camera.focal_px.0 / d;
        assert!((px_per_mm - 3.2).abs() < 0.05, "{px_per_mm}");
    }
}
