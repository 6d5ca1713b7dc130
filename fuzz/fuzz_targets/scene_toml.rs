//! The scene loader: any text is a scene or a `SceneError`, never a panic.

use twin::scene::Scene;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        if let Ok(text) = std::str::from_utf8(data) {
            let _ = Scene::from_toml_str(text, "fuzz.toml");
        }
    });
}
