//! The plausible range of every quantity of a scene file, as data.
//!
//! The types of [`super`] only say what a value may be mathematically (finite, > 0, a
//! reflectance); a peg of 1e308 kg/mm^3 passes them and then breaks the physics without a
//! word. Each entry here bounds one key by what a real cell could hold, with the reason,
//! so that an absurd value is refused on load like any other bad scene. A test walks the
//! default scene and checks that every number in it has an entry.

/// One key's plausible range (inclusive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The key as a path: `table.key`, `[]` marking an array of tables (`zones[].name`).
    pub path: &'static str,
    /// Smallest plausible value.
    pub min: f64,
    /// Largest plausible value.
    pub max: f64,
    /// Where the bounds come from, for the error message.
    pub why: &'static str,
}

const fn r(path: &'static str, min: f64, max: f64, why: &'static str) -> Range {
    Range {
        path,
        min,
        max,
        why,
    }
}

// Positions are checked against the table's own size elsewhere (relational checks); this
// absolute bound is half the largest table.
const POSITION_MM: f64 = 2500.0;

/// Every numeric key of a scene and its plausible range. Arrays of numbers (`size_mm`,
/// `centre_mm`, `intensity_range`) bound each element.
pub const RANGES: &[Range] = &[
    // The table.
    r(
        "table.size_mm",
        100.0,
        5000.0,
        "a bench top (100 mm) to a 5 m fixture table",
    ),
    r(
        "table.thickness_mm",
        1.0,
        500.0,
        "a sheet-metal top (1 mm) to a cast-iron surface plate",
    ),
    r("table.albedo", 0.0, 1.0, "a reflectance"),
    // The conveyor.
    r(
        "conveyor.centre_mm",
        -POSITION_MM,
        POSITION_MM,
        "on the largest table",
    ),
    r(
        "conveyor.length_mm",
        50.0,
        5000.0,
        "a 50 mm feeder to the largest table",
    ),
    r(
        "conveyor.belt_width_mm",
        10.0,
        2000.0,
        "a 10 mm timing belt to a 2 m belt",
    ),
    r(
        "conveyor.rail_width_mm",
        1.0,
        500.0,
        "a sheet guide to a wide frame",
    ),
    r(
        "conveyor.height_mm",
        1.0,
        2000.0,
        "a belt flush with the table to a floor-standing conveyor",
    ),
    r(
        "conveyor.speed_mm_s",
        -2000.0,
        2000.0,
        "industrial belt conveyors run up to about 2 m/s, either way",
    ),
    r("conveyor.belt_albedo", 0.0, 1.0, "a reflectance"),
    r("conveyor.rail_albedo", 0.0, 1.0, "a reflectance"),
    r(
        "conveyor.friction",
        0.0,
        2.0,
        "dry Coulomb coefficients: PTFE about 0.04, rubber on a rough face about 1.5",
    ),
    // The LEDs.
    r(
        "leds.diameter_mm",
        0.5,
        20.0,
        "LED packages from 0.5 mm chips to 20 mm discs",
    ),
    r(
        "leds.spacing_mm",
        5.0,
        1000.0,
        "two LEDs side by side to a metre apart",
    ),
    r(
        "leds.radiance",
        0.01,
        1000.0,
        "a dim indicator to a power LED, relative to a lit white diffuser",
    ),
    // The zones.
    r(
        "zones[].camera_xy_mm",
        -POSITION_MM,
        POSITION_MM,
        "over the largest table",
    ),
    r(
        "zones[].led_a_xy_mm",
        -POSITION_MM,
        POSITION_MM,
        "on the largest table",
    ),
    // The female blocks.
    r(
        "blocks[].centre_xy_mm",
        -POSITION_MM,
        POSITION_MM,
        "on the largest table",
    ),
    r("blocks[].yaw_deg", -360.0, 360.0, "one turn either way"),
    r(
        "zones[].led_a_error_mm",
        -10.0,
        10.0,
        "an LED's place measured by hand with a rule (about 0.5 mm) or a tool touched on it; \
         10 mm is a mix-up",
    ),
    r(
        "zones[].led_b_error_mm",
        -10.0,
        10.0,
        "an LED's place measured by hand with a rule (about 0.5 mm) or a tool touched on it; \
         10 mm is a mix-up",
    ),
    r(
        "block_geometry.side_mm",
        5.0,
        500.0,
        "a 5 mm bushing to a 500 mm fixture",
    ),
    r(
        "block_geometry.height_mm",
        2.0,
        500.0,
        "a 2 mm plate to a 500 mm fixture",
    ),
    r(
        "block_geometry.hole_depth_mm",
        1.0,
        500.0,
        "at most the block's height",
    ),
    r(
        "block_geometry.clearance_mm",
        0.001,
        5.0,
        "diametral clearance: from 1 micrometre (a lapped fit) to a 5 mm loose fit; \
         zero would need the peg to be the hole",
    ),
    r(
        "block_geometry.chamfer_width_mm",
        0.1,
        50.0,
        "a broken edge (0.1 mm) to a 50 mm lead-in",
    ),
    r(
        "block_geometry.chamfer_angle_deg",
        1.0,
        89.0,
        "from the vertical: a steep lead-in to an almost flat one",
    ),
    r("block_geometry.albedo", 0.0, 1.0, "a reflectance"),
    r("block_geometry.hole_albedo", 0.0, 1.0, "a reflectance"),
    r(
        "block_geometry.round_sectors",
        8.0,
        256.0,
        "fewer than 8 is no longer round; more than 256 only costs time",
    ),
    // The pegs.
    r(
        "pegs.density_kg_mm3",
        1e-7,
        2.5e-5,
        "rigid foams (1e-7) to tungsten (1.9e-5) and osmium (2.26e-5); aluminium 2.7e-6",
    ),
    r("pegs.length_mm", 5.0, 500.0, "a 5 mm pin to a 500 mm shaft"),
    r("pegs.albedo", 0.0, 1.0, "a reflectance"),
    r("pegs.specular", 0.0, 1.0, "a reflectance"),
    r(
        "pegs.shininess",
        1.0,
        10000.0,
        "Blinn-Phong exponents: 1 is chalk-like, 10^4 a near mirror",
    ),
    r("pegs.brushed_anisotropy", 0.0, 1.0, "a weight in [0, 1]"),
    r(
        "pegs.friction",
        0.0,
        2.0,
        "dry Coulomb coefficients: PTFE about 0.04, rubber on a rough face about 1.5",
    ),
    r(
        "pegs.items[].size_mm",
        2.0,
        300.0,
        "what a parallel gripper holds: a 2 mm pin to a 300 mm part",
    ),
    // The lights.
    r(
        "lights.key.azimuth_deg",
        -360.0,
        360.0,
        "one turn either way",
    ),
    r(
        "lights.key.elevation_deg",
        1.0,
        90.0,
        "above the table: grazing (1 degree) to overhead",
    ),
    r(
        "lights.key.intensity",
        0.0,
        10.0,
        "off to ten times the irradiance that saturates a white diffuser",
    ),
    r(
        "lights.key.intensity_range",
        0.0,
        10.0,
        "off to ten times the irradiance that saturates a white diffuser",
    ),
    r(
        "lights.key.direction_jitter_deg",
        0.0,
        45.0,
        "a fixed lamp to one swinging through 45 degrees",
    ),
    r(
        "lights.key.shadow_map_px",
        64.0,
        8192.0,
        "below 64 texels no shadow edge survives; 8192 is the usual texture limit",
    ),
    r(
        "lights.ambient.intensity",
        0.0,
        10.0,
        "dark to ten times the irradiance that saturates a white diffuser",
    ),
    r(
        "lights.ambient.intensity_range",
        0.0,
        10.0,
        "dark to ten times the irradiance that saturates a white diffuser",
    ),
    // The camera.
    r(
        "camera.width_px",
        16.0,
        8192.0,
        "a 16 px line sensor to an 8K sensor (and the texture limit)",
    ),
    r(
        "camera.height_px",
        16.0,
        8192.0,
        "a 16 px line sensor to an 8K sensor (and the texture limit)",
    ),
    r(
        "camera.focal_px",
        50.0,
        100000.0,
        "a fisheye on a small sensor to a telephoto on a fine one",
    ),
    r(
        "camera.mount_height_mm",
        50.0,
        10000.0,
        "a camera just over the parts to one at a 10 m ceiling",
    ),
    r(
        "camera.near_mm",
        1.0,
        10000.0,
        "no closer than a lens's front element",
    ),
    r(
        "camera.far_mm",
        10.0,
        100000.0,
        "no further than the cell's room",
    ),
    r("camera.msaa", 1.0, 4.0, "1 (off) or 4 samples"),
    r(
        "camera.distortion",
        -1.0,
        1.0,
        "Brown-Conrady coefficients on normalised coordinates: a 16 mm C-mount lens has \
         |k1| of a few hundredths to 0.3 and |p1|, |p2| under 0.01 (OpenCV calibrations of \
         such lenses); 1 is a fisheye",
    ),
    r(
        "camera.tilt_deg",
        -5.0,
        5.0,
        "a camera bracket aligned by eye stands within a few tenths of a degree of the \
         vertical; 5 degrees is visibly askew",
    ),
    // The recogniser's calibrated camera (`twin calibrate camera`).
    r(
        "recognizer.camera.image_size_px",
        16.0,
        100000.0,
        "a 16 px thumbnail to a 100 Mpx sensor's side",
    ),
    r(
        "recognizer.camera.fx_px",
        10.0,
        100000.0,
        "a fisheye on a small sensor to a long telephoto on fine pixels",
    ),
    r("recognizer.camera.fy_px", 10.0, 100000.0, "as fx_px"),
    r(
        "recognizer.camera.cx_px",
        -100000.0,
        100000.0,
        "anywhere on or beside the largest sensor (the frame's own bounds are not known here)",
    ),
    r("recognizer.camera.cy_px", -100000.0, 100000.0, "as cx_px"),
    r(
        "recognizer.camera.distortion",
        -1.0,
        1.0,
        "as camera.distortion (k3 of a normal lens is a few tenths at most)",
    ),
    r(
        "recognizer.camera.rms_px",
        0.0,
        100.0,
        "a calibration of a few hundredths of a pixel to one that failed",
    ),
    r(
        "recognizer.camera.tilt_deg",
        -5.0,
        5.0,
        "as camera.tilt_deg: the tilt a view of the flat target measures",
    ),
    // The calibration target (`twin calibrate target`).
    r(
        "target.rows",
        2.0,
        40.0,
        "OpenCV's boards hold 4 to 20 points a side",
    ),
    r("target.cols", 2.0, 40.0, "as rows"),
    r(
        "target.pitch_mm",
        1.0,
        200.0,
        "a 1 mm microscope target to a metre-wide board's 200 mm squares",
    ),
    r(
        "target.dot_diameter_mm",
        0.1,
        200.0,
        "a dot under its pitch's sqrt(2)",
    ),
    r("target.margin_mm", 0.0, 500.0, "none to a wide border"),
    r("target.light_albedo", 0.0, 1.0, "a reflectance"),
    r("target.dark_albedo", 0.0, 1.0, "a reflectance"),
    // The arm's errors.
    r(
        "robot.joint_offset_deg",
        -0.5,
        0.5,
        "uncalibrated joint zeros of industrial arms lie within a few hundredths of a degree \
         (mastering with a gauge); half a degree is a zero set badly by eye on the marks",
    ),
    r(
        "robot.link_a_error_mm",
        -5.0,
        5.0,
        "machining and assembly tolerances of 1.5 m arms: tenths of a mm to a few mm",
    ),
    r(
        "robot.link_d_error_mm",
        -5.0,
        5.0,
        "machining and assembly tolerances of 1.5 m arms: tenths of a mm to a few mm",
    ),
    r(
        "robot.link_alpha_error_deg",
        -0.5,
        0.5,
        "bearing seats bored square to hundredths of a degree; half a degree is a bent link",
    ),
    r(
        "robot.backlash_deg",
        0.0,
        0.2,
        "cycloidal and harmonic gearboxes of industrial arms: 1 arc-minute (0.017 deg) or less; \
         0.2 degrees is a worn gearbox",
    ),
    r(
        "robot.deadband_deg",
        0.0,
        0.1,
        "servo position windows of industrial drives: a few encoder counts (thousandths of a \
         degree at the joint) to a worn loop",
    ),
    r(
        "robot.tool_error_mm",
        -10.0,
        10.0,
        "a gripper's TCP measured by hand or by the four-point method: within a few mm",
    ),
    // The cell's timing.
    r(
        "timing.sensor_read_s",
        0.0,
        1.0,
        "a force/torque reading over a PC's interface: 1 ms (a DSP board) to a slow serial poll",
    ),
    r(
        "timing.decide_s",
        0.0,
        1.0,
        "the network's recall on a PC: under 1 ms today, tens of ms on a 2000s PC",
    ),
    r(
        "timing.command_bytes",
        0.0,
        10000.0,
        "a motion command with its reply: tens to hundreds of bytes",
    ),
    r(
        "timing.serial_baud",
        300.0,
        1e9,
        "RS-232 from 300 bit/s; the ideal cell's 1e9 stands for no line at all",
    ),
    r(
        "timing.motion_start_s",
        0.0,
        2.0,
        "a robot controller's interpretation and planning of one motion command: a few \
         interpolation cycles (12 ms each) to a second",
    ),
    r(
        "gripper.pad_friction",
        0.0,
        2.0,
        "dry Coulomb coefficients: lightly oiled ground steel about 0.3, dry aluminium on \
         mild steel 0.61, rubber pads about 1",
    ),
    r(
        "timing.arm_speed_override",
        0.01,
        1.0,
        "KRL's $OV_PRO: 1 % to 100 % of the programmed speeds",
    ),
    r(
        "timing.stage_speed_mm_s",
        1.0,
        5000.0,
        "a lead-screw table (mm/s) to a belt-driven gantry (m/s)",
    ),
    // The sensor.
    r(
        "sensor.exposure",
        0.01,
        100.0,
        "seven stops either way of the nominal exposure",
    ),
    r(
        "sensor.gain",
        0.01,
        100.0,
        "analogue gain up to 40 dB, down to an attenuating 0.01",
    ),
    r(
        "sensor.gamma",
        0.1,
        5.0,
        "sensor response curves (0.45 sRGB-like encoding, 1 linear, 2.2 decoding)",
    ),
    r("sensor.vignetting", 0.0, 1.0, "a relative fall-off"),
    r(
        "sensor.read_noise",
        0.0,
        50.0,
        "grey levels: a cooled sensor (0) to a very noisy one (a fifth of full scale)",
    ),
    r(
        "sensor.shot_noise",
        0.0,
        50.0,
        "grey levels at full scale: none to a fifth of full scale",
    ),
    r(
        "sensor.lens_blur_px",
        0.0,
        5.0,
        "0: pixel-sharp optics; a C-mount lens at f/4 on a 10 um-pixel CCD spreads about \
         0.7 px (aberrations, defocus over the parts' depth, the pixel's aperture); 5 px is \
         visibly out of focus",
    ),
    r(
        "sensor.bloom_strength",
        0.0,
        1.0,
        "the share of the light over full scale spread into the halo: 0 with an anti-blooming \
         drain that takes it all, at most 1 (all of it: the charge is conserved)",
    ),
    r(
        "sensor.bloom_radius_px",
        2.0,
        10.0,
        "the halo is spread at a quarter of the resolution, whose blocks alone spread it 2 px \
         (a CCD's spill into the next pixels, with the lens's glare); 10 px is a hazy lens",
    ),
    r(
        "sensor.exposure_time_s",
        1e-5,
        1.0,
        "electronic shutters reach 1/100000 s; a 30 frame/s CCD integrates at most 1/30 s \
         without a shutter, 1 s is a long exposure",
    ),
];

/// A value of a scene outside its plausible range.
#[derive(Clone, Debug, PartialEq)]
pub struct OutOfRange {
    /// The table holding the key (`pegs`, `pegs.items`, `lights.key`).
    pub table: String,
    /// The index within an array of tables.
    pub index: Option<usize>,
    /// The key inside the table.
    pub key: String,
    /// The offending value.
    pub value: f64,
    /// The range it breaks.
    pub range: Range,
}

impl OutOfRange {
    /// The error message: the value, the range with its unit, and the range's reason.
    pub fn message(&self) -> String {
        format!(
            "{} is outside the plausible range {} to {}{} ({})",
            readable(self.value),
            readable(self.range.min),
            readable(self.range.max),
            unit_of(&self.key),
            self.range.why
        )
    }
}

/// A number as a person writes it: plain for everyday magnitudes, else in exponent form
/// (`1e308`, not 309 digits; `2.5e-5`, not `0.000025`).
fn readable(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The unit the key's name ends in, as text to print after a number.
fn unit_of(key: &str) -> &'static str {
    // `_mm_s` before `_mm`: the first suffix that matches wins.
    const UNITS: [(&str, &str); 6] = [
        ("_kg_mm3", " kg/mm^3"),
        ("_mm_s", " mm/s"),
        ("_s", " s"),
        ("_mm", " mm"),
        ("_deg", " degrees"),
        ("_px", " px"),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| key.ends_with(suffix))
        .map_or("", |(_, u)| u)
}

/// The numbers at `path` in `doc`, each with the table, the index and the key.
fn values_at(doc: &toml::Table, path: &str) -> Vec<(String, Option<usize>, String, f64)> {
    let (table_path, key) = path.rsplit_once('.').unwrap_or(("", path));
    // Walk the table path; `name[]` fans out over an array of tables.
    let mut tables: Vec<(&toml::Table, String, Option<usize>)> = vec![(doc, String::new(), None)];
    if !table_path.is_empty() {
        for part in table_path.split('.') {
            let (name, many) = match part.strip_suffix("[]") {
                Some(n) => (n, true),
                None => (part, false),
            };
            let mut next = Vec::new();
            for (t, prefix, index) in tables {
                let dotted = if prefix.is_empty() {
                    name.to_string()
                } else {
                    format!("{prefix}.{name}")
                };
                match t.get(name) {
                    Some(toml::Value::Table(inner)) if !many => next.push((inner, dotted, index)),
                    Some(toml::Value::Array(items)) if many => {
                        for (i, item) in items.iter().enumerate() {
                            if let toml::Value::Table(inner) = item {
                                next.push((inner, dotted.clone(), Some(i)));
                            }
                        }
                    }
                    _ => {}
                }
            }
            tables = next;
        }
    }
    let mut out = Vec::new();
    for (t, table, index) in tables {
        let numbers: Vec<f64> = match t.get(key) {
            Some(toml::Value::Array(items)) => items.iter().filter_map(number).collect(),
            Some(v) => number(v).into_iter().collect(),
            None => Vec::new(),
        };
        for v in numbers {
            out.push((table.clone(), index, key.to_string(), v));
        }
    }
    out
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The first value of `doc` outside its plausible range, in the order of [`RANGES`].
pub fn check(doc: &toml::Table) -> Option<OutOfRange> {
    RANGES.iter().find_map(|range| {
        values_at(doc, range.path)
            .into_iter()
            .find(|(.., v)| !(range.min..=range.max).contains(v))
            .map(|(table, index, key, value)| OutOfRange {
                table,
                index,
                key,
                value,
                range: *range,
            })
    })
}

/// The dotted paths (`[]` for arrays of tables) of every number in `doc`, for the test
/// that every quantity has a range.
pub fn numeric_paths(doc: &toml::Table) -> Vec<String> {
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(inner, &path, out),
                toml::Value::Array(items) if items.iter().all(|i| i.is_table()) => {
                    for i in items {
                        if let toml::Value::Table(inner) = i {
                            walk(inner, &format!("{path}[]"), out);
                        }
                    }
                }
                toml::Value::Array(items) if items.iter().any(|i| number(i).is_some()) => {
                    out.push(path)
                }
                v if number(v).is_some() => out.push(path),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    walk(doc, "", &mut out);
    out.sort();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_doc() -> toml::Table {
        toml::from_str(super::super::DEFAULT_SCENE_TOML).expect("the default scene parses")
    }

    fn chapter_doc() -> toml::Table {
        toml::from_str(super::super::CHAPTER_CELL_TOML).expect("the chapter's cell parses")
    }

    /// The calibration's optional sections, which neither shipped scene has.
    fn calibration_doc() -> toml::Table {
        toml::from_str(
            "[target]\npattern = 'circles'\nrows = 11\ncols = 4\npitch_mm = 9.0\n\
             dot_diameter_mm = 7.0\nmargin_mm = 18.0\nlight_albedo = 0.8\n\
             dark_albedo = 0.05\n[recognizer.camera]\nimage_size_px = [640, 480]\n\
             fx_px = 1600.0\nfy_px = 1600.0\ncx_px = 319.5\ncy_px = 239.5\n\
             distortion = [-0.08, 0.05, 0.0003, -0.0002, 0.0]\nrms_px = 0.03\n\
             tilt_deg = [0.31, -0.19]\n",
        )
        .expect("the calibration sections parse")
    }

    #[test]
    fn every_number_of_the_default_scene_has_a_range() {
        // The ideal cell leaves the error sources' keys out; the chapter's cell has them all.
        let mut paths = numeric_paths(&default_doc());
        paths.extend(numeric_paths(&chapter_doc()));
        paths.extend(numeric_paths(&calibration_doc()));
        paths.sort();
        paths.dedup();
        assert!(paths.len() > 40, "{paths:?}");
        for p in &paths {
            assert!(
                RANGES.iter().any(|r| r.path == p),
                "no plausible range for `{p}`"
            );
        }
        // And no range names a key the scene does not have (a typo would check nothing).
        for r in RANGES {
            assert!(paths.iter().any(|p| p == r.path), "`{}` is no key", r.path);
        }
    }

    #[test]
    fn the_default_scene_is_plausible() {
        assert_eq!(check(&default_doc()), None);
        assert_eq!(check(&chapter_doc()), None);
    }

    #[test]
    fn ranges_are_ordered_and_have_reasons() {
        for r in RANGES {
            assert!(r.min < r.max && !r.why.is_empty(), "{r:?}");
        }
    }
}
