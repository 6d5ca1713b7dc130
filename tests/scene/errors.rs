//! Guards against scene files whose mistakes are silently ignored or reported without
//! saying where: every error must name the file, the key and the line.

use twin::scene::{DEFAULT_SCENE_TOML, Scene};

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn default_scene_is_the_scene_file() {
    let from_file = Scene::from_file(std::path::Path::new("scenes/cell.toml")).unwrap();
    assert_eq!(from_file, Scene::default());
    assert_eq!(
        DEFAULT_SCENE_TOML,
        std::fs::read_to_string("scenes/cell.toml").unwrap()
    );
}

#[test]
fn unknown_key_names_file_key_and_line() {
    let text = DEFAULT_SCENE_TOML.replace("speed_mm_s = 50.0", "speed_mm_s = 50.0\ncolour = 3");
    let e = Scene::from_toml_str(&text, "my.toml").unwrap_err();
    assert_eq!(e.file, "my.toml");
    assert_eq!(e.key.as_deref(), Some("conveyor.colour"), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "colour = 3")), "{e}");
    let msg = e.to_string();
    assert!(
        msg.starts_with("my.toml:") && msg.contains("colour"),
        "{msg}"
    );
}

#[test]
fn missing_key_names_file_key_and_line() {
    let text = DEFAULT_SCENE_TOML.replace("speed_mm_s = 50.0\n", "");
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.file, "cell.toml");
    assert_eq!(e.key.as_deref(), Some("conveyor.speed_mm_s"), "{e}");
    // The line of the table that lacks the key.
    assert_eq!(e.line, Some(line_of(&text, "[conveyor]")), "{e}");
}

#[test]
fn bad_value_names_file_key_and_line() {
    for (from, to, key) in [
        (
            "speed_mm_s = 50.0",
            "speed_mm_s = \"fast\"",
            "conveyor.speed_mm_s",
        ),
        (
            "belt_width_mm = 110.0",
            "belt_width_mm = -110.0",
            "conveyor.belt_width_mm",
        ),
        ("gamma = 0.8", "gamma = 0.0", "sensor.gamma"),
        ("albedo = 0.60", "albedo = 1.5", "pegs.albedo"),
        (
            "surface = \"table\"",
            "surface = \"floor\"",
            "zones.surface",
        ),
    ] {
        let text = DEFAULT_SCENE_TOML.replacen(from, to, 1);
        let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert_eq!(e.line, Some(line_of(&text, to)), "{e}");
        assert!(e.to_string().starts_with("cell.toml:"), "{e}");
    }
}

#[test]
fn inconsistent_values_name_file_key_and_line() {
    let text = DEFAULT_SCENE_TOML.replace("hole_depth_mm = 30.0", "hole_depth_mm = 45.0");
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(
        e.key.as_deref(),
        Some("block_geometry.hole_depth_mm"),
        "{e}"
    );
    assert_eq!(e.line, Some(line_of(&text, "hole_depth_mm = 45.0")), "{e}");
    let text = DEFAULT_SCENE_TOML.replace("msaa = 1", "msaa = 3");
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("camera.msaa"), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "msaa = 3")), "{e}");
}

#[test]
fn garbage_is_an_error_not_a_panic() {
    for text in ["", "[[[", "table = 3", "\u{0}"] {
        assert!(Scene::from_toml_str(text, "x.toml").is_err());
    }
}

/// Regression: a peg density of 1e308 kg/mm^3 rendered without a word. Physically absurd
/// values are refused like any other bad value: file, key, line and the allowed range.
#[test]
fn absurd_values_are_refused_with_the_plausible_range() {
    for (from, to, key, range) in [
        (
            "density_kg_mm3 = 2.7e-6",
            "density_kg_mm3 = 1e308",
            "pegs.density_kg_mm3",
            "1e308 is outside the plausible range 1e-7 to 2.5e-5 kg/mm^3",
        ),
        (
            "density_kg_mm3 = 2.7e-6",
            "density_kg_mm3 = 1e-12",
            "pegs.density_kg_mm3",
            "kg/mm^3",
        ),
        (
            "speed_mm_s = 50.0",
            "speed_mm_s = -90000.0",
            "conveyor.speed_mm_s",
            "-2000 to 2000 mm/s",
        ),
        (
            "focal_px = 1600.0",
            "focal_px = 0.001",
            "camera.focal_px",
            "50 to 100000 px",
        ),
        (
            "read_noise = 1.0",
            "read_noise = 4000.0",
            "sensor.read_noise",
            "0 to 50",
        ),
        (
            "lens_blur_px = 0.7",
            "lens_blur_px = 40.0",
            "sensor.lens_blur_px",
            "40 is outside the plausible range 0 to 5 px",
        ),
        (
            "exposure_time_s = 0.016667",
            "exposure_time_s = 30.0",
            "sensor.exposure_time_s",
            "1e-5 to 1 s",
        ),
        (
            "intensity = 0.85",
            "intensity = 1e9",
            "lights.key.intensity",
            "0 to 10",
        ),
        (
            "clearance_mm = 0.1",
            "clearance_mm = 0.0",
            "block_geometry.clearance_mm",
            "0.001 to 5 mm",
        ),
        (
            "size_mm = [900.0, 700.0]",
            "size_mm = [900.0, 7e7]",
            "table.size_mm",
            "100 to 5000 mm",
        ),
        (
            "shadow_map_px = 512",
            "shadow_map_px = 100000",
            "lights.key.shadow_map_px",
            "64 to 8192 px",
        ),
    ] {
        let text = DEFAULT_SCENE_TOML.replacen(from, to, 1);
        let e = Scene::from_toml_str(&text, "absurd.toml").unwrap_err();
        assert_eq!(e.file, "absurd.toml");
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert_eq!(e.line, Some(line_of(&text, to)), "{e}");
        let msg = e.to_string();
        assert!(msg.starts_with("absurd.toml:"), "{msg}");
        assert!(
            msg.contains("outside the plausible range") && msg.contains(range),
            "{msg}"
        );
    }
}

#[test]
fn absurd_values_in_arrays_of_tables_name_the_entry() {
    // The second peg (index 1): its own line, not the first peg's.
    let text = DEFAULT_SCENE_TOML.replacen(
        "class = \"square\"\nsize_mm = 25.0",
        "class = \"square\"\nsize_mm = 1e5",
        1,
    );
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("pegs.items[1].size_mm"), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "size_mm = 1e5")), "{e}");
    let text = DEFAULT_SCENE_TOML.replacen("yaw_deg = 20.0", "yaw_deg = 7200.0", 1);
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("blocks[2].yaw_deg"), "{e}");
    assert_eq!(e.line, Some(line_of(&text, "yaw_deg = 7200.0")), "{e}");
}

#[test]
fn values_plausible_alone_but_not_together_are_refused() {
    // Each value in range, but the clearance is as large as a peg.
    let text = DEFAULT_SCENE_TOML
        .replacen("size_mm = 25.0", "size_mm = 3.0", 1)
        .replace("clearance_mm = 0.1", "clearance_mm = 4.0");
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("block_geometry.clearance_mm"), "{e}");
    assert!(e.to_string().contains("smallest peg"), "{e}");
    // The conveyor hangs off the table.
    let text = DEFAULT_SCENE_TOML.replace("centre_mm = [0.0, -200.0]", "centre_mm = [0.0, -340.0]");
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("conveyor.centre_mm"), "{e}");
    assert_eq!(
        e.line,
        Some(line_of(&text, "centre_mm = [0.0, -340.0]")),
        "{e}"
    );
    // A block off the edge of the table.
    let text = DEFAULT_SCENE_TOML.replacen(
        "centre_xy_mm = [-60.0, 192.0]",
        "centre_xy_mm = [-440.0, 192.0]",
        1,
    );
    let e = Scene::from_toml_str(&text, "cell.toml").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("blocks[0].centre_xy_mm"), "{e}");
}

#[test]
fn the_default_scene_and_its_edges_load() {
    assert!(Scene::from_toml_str(DEFAULT_SCENE_TOML, "cell.toml").is_ok());
    // The bounds themselves are plausible.
    for (from, to) in [
        ("density_kg_mm3 = 2.7e-6", "density_kg_mm3 = 2.5e-5"),
        ("density_kg_mm3 = 2.7e-6", "density_kg_mm3 = 1e-7"),
        ("speed_mm_s = 50.0", "speed_mm_s = -2000.0"),
        ("read_noise = 1.0", "read_noise = 0.0"),
    ] {
        let text = DEFAULT_SCENE_TOML.replacen(from, to, 1);
        assert!(Scene::from_toml_str(&text, "cell.toml").is_ok(), "{to}");
    }
}
