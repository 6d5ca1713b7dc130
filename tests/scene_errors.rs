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
