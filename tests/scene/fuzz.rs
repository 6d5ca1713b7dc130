//! Guards "errors, never panics" on scene files: random edits of the default scene (a
//! value replaced by junk, a line dropped or duplicated) must parse or fail with an error
//! that names the file, never panic, and any line reported must exist.

use proptest::prelude::*;
use twin::scene::{DEFAULT_SCENE_TOML, Scene};

fn junk() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("-1.0".to_string()),
        Just("0".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        Just("[1.0]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just("true".to_string()),
        Just("1e400".to_string()),
        Just("99999999999".to_string()),
        (-1.0e6f64..1.0e6).prop_map(|v| format!("{v}")),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn edited_scenes_never_panic(line in 0usize..200, edit in 0u8..3, value in junk()) {
        let lines: Vec<&str> = DEFAULT_SCENE_TOML.lines().collect();
        let i = line % lines.len();
        let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        match edit {
            0 => {
                if let Some((k, _)) = lines[i].split_once('=') {
                    out[i] = format!("{k}= {value}");
                }
            }
            1 => {
                out.remove(i);
            }
            _ => out.insert(i, lines[i].to_string()),
        }
        let text = out.join("\n");
        if let Err(e) = Scene::from_toml_str(&text, "fuzz.toml") {
            prop_assert_eq!(&e.file, "fuzz.toml");
            if let Some(l) = e.line {
                prop_assert!(l >= 1 && l <= text.lines().count() + 1, "{}", e);
            }
        }
    }
}
