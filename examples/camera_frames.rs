//! The reports the vision pipeline was tuned with, on frames of the independent camera
//! generator (`tests/util/camera.rs`): the tuning sets (seeds the bound tests in
//! `tests/vision/camera_frames.rs` never use), each phenomenon alone at its hard extreme,
//! and a few frames written out to look at. Tools, not tests:
//!
//! ```sh
//! cargo run --release --example camera_frames -- tuning
//! cargo run --release --example camera_frames -- phenomena
//! cargo run --release --example camera_frames -- dump target/camera_frames
//! ```

#[allow(dead_code)]
#[path = "../tests/util/camera.rs"]
mod camera;
#[allow(dead_code)]
#[path = "../tests/util/camera_figures.rs"]
mod camera_figures;

use camera::Look;
use camera_figures::measure;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["tuning"] => tuning_report(),
        ["phenomena"] => phenomena_report(),
        ["dump", dir] => dump_frames(std::path::Path::new(dir)),
        _ => {
            eprintln!("usage: camera_frames tuning | phenomena | dump DIR");
            std::process::exit(2);
        }
    }
}

/// The sets tuned on (seeds the bound tests do not use).
fn tuning_report() {
    eprintln!(
        "tune normal: {}",
        measure(&Look::normal(), 9000..9060).line()
    );
    eprintln!("tune hard:   {}", measure(&Look::hard(), 9500..9560).line());
}

/// Each phenomenon alone at its hard extreme, on normal frames otherwise.
fn phenomena_report() {
    let n = Look::normal();
    let h = Look::hard();
    let sets: Vec<(&str, Look)> = vec![
        (
            "LED line +-30 deg",
            Look {
                led_line_deg: [-30.0, 30.0],
                ..n
            },
        ),
        (
            "scale 2.6-2.8 px/mm",
            Look {
                scale: [2.6, 2.8],
                ..n
            },
        ),
        (
            "scale 3.6-3.8 px/mm",
            Look {
                scale: [3.6, 3.8],
                ..n
            },
        ),
        (
            "LED halo 120-160 GL",
            Look {
                halo_gl: [120.0, 160.0],
                halo_px: [2.5, 3.5],
                ..n
            },
        ),
        (
            "parts differ 2x",
            Look {
                part_ratio: [2.0, 2.0],
                ..n
            },
        ),
        (
            "gradient 3x",
            Look {
                gradient_ratio: [3.0, 3.0],
                ..n
            },
        ),
        (
            "vignetting 40%",
            Look {
                vignetting: [0.4, 0.4],
                ..n
            },
        ),
        (
            "contrast 25 GL",
            Look {
                contrast_gl: [25.0, 27.0],
                ..n
            },
        ),
        (
            "dirt and seams",
            Look {
                dirt: h.dirt,
                seams: h.seams,
                ..n
            },
        ),
        (
            "impulse noise",
            Look {
                impulse: h.impulse,
                ..n
            },
        ),
        (
            "blur 1.5 + motion 3",
            Look {
                blur_px: [1.5, 1.5],
                motion_px: [3.0, 3.0],
                ..n
            },
        ),
        (
            "4 mm apart",
            Look {
                gap_mm: 4.0,
                tight_pair: true,
                ..n
            },
        ),
        (
            "cut by the border",
            Look {
                cut_part_chance: 1.0,
                ..n
            },
        ),
    ];
    for (k, (name, look)) in sets.iter().enumerate() {
        let s = 7000 + 100 * k as u64;
        eprintln!("{name:22} {}", measure(look, s..s + 40).line());
    }
}

/// Writes a few frames of each set as PNG into `dir`, to look at.
fn dump_frames(dir: &std::path::Path) {
    std::fs::create_dir_all(dir).unwrap();
    for seed in 9000..9004 {
        for (name, look) in [("normal", Look::normal()), ("hard", Look::hard())] {
            let (img, truth) = camera::frame(&look, seed + if name == "hard" { 500 } else { 0 });
            img.save(dir.join(format!("{name}_{seed}.png"))).unwrap();
            eprintln!("{name} {seed}: {:?}", truth.conditions);
        }
    }
    eprintln!("{}", dir.display());
}
