//! The recognizer's settings for a zone of a cell, made in this one place for every part
//! of the twin that recognises a zone (the cycle, `twin serve`, `twin recognize --scene`,
//! `twin dataset`), so that all of them read a cell the same way.

use crate::scene::{RecognizerMethod, Scene, SceneError, Surface};
use crate::vision::{self, Calibration, Polarity};

/// The LED diameter that the chapter's perimeter window (25-35 px, widened to
/// [`Calibration::default`]'s 24-37.5 px) was set for, mm.
const CHAPTER_LED_DIAMETER_MM: f64 = 3.0;

/// The settings for zone `zone` (1-based) of `scene`: its LEDs (diameter, spacing, and
/// the perimeter window scaled from the chapter's 3 mm LEDs to the scene's), its camera
/// (centroids corrected for perspective), the height of its parts' tops (peg length on
/// the belt, block height on the table) and what the pieces look like there (bright pegs
/// on the belt, dark holes in the blocks on the table).
pub fn zone_calibration(scene: &Scene, zone: usize) -> Result<Calibration, SceneError> {
    let z = scene.zone(zone)?;
    let c = &scene.camera;
    let (part_height_mm, polarity) = match z.surface {
        Surface::Conveyor => (scene.pegs.length_mm.0, Polarity::BrightPieces),
        Surface::Table => (scene.block_geometry.height_mm.0, Polarity::DarkHoles),
    };
    let default = Calibration::default();
    let led_scale = scene.leds.diameter_mm.0 / CHAPTER_LED_DIAMETER_MM;
    Ok(Calibration {
        led_diameter_mm: scene.leds.diameter_mm.0,
        led_spacing_mm: scene.leds.spacing_mm.0,
        led_perimeter_px: default.led_perimeter_px.map(|p| p * led_scale),
        // The principal point at the sensor's centre, as the renderer's camera has it;
        // none where the vision system does not know the camera (the chapter's
        // two-LED calibration).
        camera: scene
            .recognizer
            .camera_model
            .then_some(match &scene.recognizer.camera {
                // The calibrated camera's own matrix, its principal point moved to the vision
                // system's pixel centres.
                Some(e) => vision::perspective::Pinhole {
                    focal_px: (e.fx_px + e.fy_px) / 2.0,
                    principal_px: [e.cx_px + 0.5, e.cy_px + 0.5],
                },
                None => vision::perspective::Pinhole {
                    focal_px: c.focal_px.0,
                    principal_px: [c.width_px as f64 / 2.0, c.height_px as f64 / 2.0],
                },
            }),
        lens: scene.recognizer.camera.map(|e| vision::perspective::Lens {
            fx_px: e.fx_px,
            fy_px: e.fy_px,
            cx_px: e.cx_px,
            cy_px: e.cy_px,
            distortion: e.distortion,
            tilt_deg: e.tilt_deg,
        }),
        part_height_mm,
        polarity,
        method: match scene.recognizer.method {
            RecognizerMethod::Refined => vision::Method::Refined,
            RecognizerMethod::Chapter => vision::Method::Chapter,
        },
        ..default
    })
}

/// The settings for zone `zone` (1 or 2) of a cell the twin knows nothing of (real
/// frames from files): the chapter's LEDs, an orthographic view of the LED plane, Z 0,
/// and the chapter's zones (pegs in zone 1, holes in zone 2).
pub fn unknown_cell_calibration(zone: u8) -> Calibration {
    Calibration {
        polarity: if zone == 2 {
            Polarity::DarkHoles
        } else {
            Polarity::BrightPieces
        },
        ..Calibration::default()
    }
}

/// The settings of zones 1 and 2 of `scene`, or of an unknown cell without one, for the
/// vision service.
pub fn calibrations_for(scene: Option<&Scene>) -> Result<[Calibration; 2], SceneError> {
    Ok(match scene {
        Some(s) => [zone_calibration(s, 1)?, zone_calibration(s, 2)?],
        None => [unknown_cell_calibration(1), unknown_cell_calibration(2)],
    })
}
