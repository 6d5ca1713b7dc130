//! Guards `twin recognize` against bad input: every file that is not a usable frame must
//! give exit code 2 and one stderr line naming the file and the cause, and every frame
//! that is readable but holds nothing recognisable must give the spec's defined result
//! (exit 0, null zone frame, no pieces) — never a panic.

use crate::util;

use serde_json::Value;
use std::path::{Path, PathBuf};
use twin::shape::{Class, Shape};
use twin::synthetic::{FrameSpec, PartSpec, Spot, draw};
use util::{run, scratch};

fn expect_unreadable(path: &Path, cause: &str) {
    let out = run(&["recognize", "--json", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", path.display());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(&path.display().to_string()),
        "names the file: {err}"
    );
    assert!(
        err.to_lowercase().contains(cause),
        "names the cause `{cause}`: {err}"
    );
    assert!(out.stdout.is_empty());
}

fn recognise_json(path: &Path) -> Value {
    let out = run(&["recognize", "--json", path.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn png_bytes(img: image::DynamicImage) -> Vec<u8> {
    let mut v = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut v), image::ImageFormat::Png)
        .unwrap();
    v
}

fn nominal() -> FrameSpec {
    FrameSpec {
        noise_sigma: 4.0,
        parts: vec![PartSpec {
            shape: Shape::new(Class::Square, 25.0),
            centroid_mm: [60.0, 60.0],
            orientation_deg: 20.0,
        }],
        seed: 5,
        ..FrameSpec::default()
    }
}

fn assert_no_zone(v: &Value) {
    assert!(
        v["leds_px"].is_null() && v["scale_px_per_mm"].is_null(),
        "{v}"
    );
    for p in v["pieces"].as_array().unwrap() {
        assert!(p["centroid_mm"].is_null());
        assert!(p["centroid_px"].is_array());
    }
}

#[test]
fn unreadable_files_name_the_file_and_the_cause() {
    let dir = scratch("bad_input_unreadable");
    expect_unreadable(&write(&dir, "empty.png", b""), "empty");
    let full = png_bytes(image::DynamicImage::ImageLuma8(draw(&nominal()).0));
    expect_unreadable(
        &write(&dir, "truncated.png", &full[..full.len() / 2]),
        "decode",
    );
    expect_unreadable(
        &write(&dir, "notes.txt", b"peg-in-hole, 0.1 mm clearance\n"),
        "not a png or pgm",
    );
    expect_unreadable(
        &write(
            &dir,
            "photo.jpg",
            &[0xFF, 0xD8, 0xFF, 0xE0, 0, 16, b'J', b'F', b'I', b'F', 0],
        ),
        "unsupported",
    );
    let one = png_bytes(image::DynamicImage::ImageLuma8(image::GrayImage::new(1, 1)));
    expect_unreadable(&write(&dir, "one_pixel.png", &one), "64x64 to 4096x4096");
    expect_unreadable(&dir.join("missing.png"), "cannot read");
}

#[test]
fn one_bad_frame_does_not_stop_the_others() {
    let dir = scratch("bad_input_mixed");
    let good = write(
        &dir,
        "good.png",
        &png_bytes(image::DynamicImage::ImageLuma8(draw(&nominal()).0)),
    );
    let bad = write(&dir, "bad.png", b"");
    let out = run(&[
        "recognize",
        "--json",
        bad.to_str().unwrap(),
        good.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["pieces"].as_array().unwrap().len(), 1);
}

#[test]
fn sixteen_bit_grey_rgb_and_pgm_give_the_same_poses_as_8_bit() {
    let dir = scratch("bad_input_formats");
    let img = draw(&nominal()).0;
    let reference = recognise_json(&write(
        &dir,
        "grey8.png",
        &png_bytes(image::DynamicImage::ImageLuma8(img.clone())),
    ));
    let grey16 =
        image::ImageBuffer::<image::Luma<u16>, _>::from_fn(img.width(), img.height(), |x, y| {
            image::Luma([img.get_pixel(x, y).0[0] as u16 * 257])
        });
    let rgb = image::RgbImage::from_fn(img.width(), img.height(), |x, y| {
        let g = img.get_pixel(x, y).0[0];
        image::Rgb([g, g, g])
    });
    let rgba = image::DynamicImage::ImageRgb8(rgb.clone()).to_rgba8();
    let mut pgm = Vec::new();
    image::DynamicImage::ImageLuma8(img.clone())
        .write_to(&mut std::io::Cursor::new(&mut pgm), image::ImageFormat::Pnm)
        .unwrap();
    for (name, bytes) in [
        (
            "grey16.png",
            png_bytes(image::DynamicImage::ImageLuma16(grey16)),
        ),
        ("rgb.png", png_bytes(image::DynamicImage::ImageRgb8(rgb))),
        ("rgba.png", png_bytes(image::DynamicImage::ImageRgba8(rgba))),
        ("grey8.pgm", pgm),
    ] {
        let v = recognise_json(&write(&dir, name, &bytes));
        assert_eq!(v["pieces"], reference["pieces"], "{name}");
        assert_eq!(v["leds_px"], reference["leds_px"], "{name}");
    }
}

#[test]
fn blank_frames_give_no_pieces_and_no_zone() {
    let dir = scratch("bad_input_blank");
    for (name, level) in [("black.png", 0u8), ("white.png", 255u8)] {
        let img = image::GrayImage::from_pixel(640, 480, image::Luma([level]));
        let v = recognise_json(&write(
            &dir,
            name,
            &png_bytes(image::DynamicImage::ImageLuma8(img)),
        ));
        assert_no_zone(&v);
        assert_eq!(v["pieces"].as_array().unwrap().len(), 0, "{name}");
    }
}

#[test]
fn frames_without_exactly_two_leds_report_pixels_only() {
    let dir = scratch("bad_input_leds");
    let no_leds = FrameSpec {
        draw_leds: false,
        ..nominal()
    };
    let one_led = FrameSpec {
        draw_leds: false,
        spots: vec![Spot {
            centre_mm: [0.0, 0.0],
            diameter_mm: 3.0,
        }],
        ..nominal()
    };
    // Three LEDs in a row, 50 mm apart: two pairs pass, so the frame is ambiguous.
    let three_leds = FrameSpec {
        spots: vec![Spot {
            centre_mm: [100.0, 0.0],
            diameter_mm: 3.0,
        }],
        ..nominal()
    };
    for (name, spec) in [
        ("no_leds.png", no_leds),
        ("one_led.png", one_led),
        ("three_leds.png", three_leds),
    ] {
        let img = draw(&spec).0;
        let path = write(&dir, name, &png_bytes(image::DynamicImage::ImageLuma8(img)));
        let v = recognise_json(&path);
        assert_no_zone(&v);
        let pieces = v["pieces"].as_array().unwrap();
        assert_eq!(pieces.len(), 1, "{name}: the part is still found in pixels");
        assert_eq!(pieces[0]["class"], "square", "{name}");
        let out = run(&["recognize", path.to_str().unwrap()]);
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("warning"),
            "{name} warns"
        );
    }
}

#[test]
fn a_specular_highlight_is_not_taken_for_an_led() {
    let spec = FrameSpec {
        light_gain: 1.3,
        spots: vec![Spot {
            centre_mm: [57.0, 62.0],
            diameter_mm: 3.0,
        }],
        ..nominal()
    };
    let (img, truth) = draw(&spec);
    let rec = twin::vision::recognize(&img, &twin::vision::Calibration::default());
    let z = rec
        .zone
        .expect("the two real LEDs still make the zone frame");
    let leds = truth.leds_px.unwrap();
    assert!((z.led_a_px[0] - leds[0][0]).abs() < 0.1 && (z.led_b_px[0] - leds[1][0]).abs() < 0.1);
    assert_eq!(rec.pieces.len(), 1);
}

#[test]
fn json_has_exactly_the_spec_fields() {
    let dir = scratch("json_schema");
    let path = write(
        &dir,
        "f.png",
        &png_bytes(image::DynamicImage::ImageLuma8(draw(&nominal()).0)),
    );
    let v = recognise_json(&path);
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, util::SPEC_KEYS);
    let p = &v["pieces"][0];
    let pkeys: Vec<&str> = p.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        pkeys,
        [
            "class",
            "confidence",
            "centroid_px",
            "centroid_mm",
            "orientation_deg",
            "bbox_px",
            "area_px",
            "descriptor"
        ]
    );
    assert_eq!(p["descriptor"].as_array().unwrap().len(), 185);
    assert_eq!(v["image"]["width"], 640);
    assert!(v["timing_us"]["total"].is_u64());
}
