//! Guards the rendered look of each zone against unintended changes (materials, lights,
//! camera, sensor model, scene): a fresh render must match the committed PNG within a mean
//! absolute difference of 2 grey levels, loose enough for Vulkan and GL to both pass.
//! Regenerate after an intended change with `TWIN_BLESS=1 cargo test --test tests render::golden`.

use std::path::PathBuf;
use twin::cell::camera::render_zone;
use twin::scene::Scene;

const SEED: u64 = 1;
const TOLERANCE_GREY: f64 = 2.0;

fn check(zone: usize) {
    let scene = Scene::default();
    let (img, _) = render_zone(&scene, zone, SEED, 1.0).unwrap();
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/zone{zone}.png"));
    if std::env::var("TWIN_BLESS").is_ok_and(|v| v == "1") {
        img.save(&path).unwrap();
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with TWIN_BLESS=1)", path.display()))
        .to_luma8();
    assert_eq!(golden.dimensions(), img.dimensions());
    let mad = golden
        .as_raw()
        .iter()
        .zip(img.as_raw())
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / img.as_raw().len() as f64;
    eprintln!("zone {zone}: mean absolute difference to the golden image {mad:.3} grey levels");
    assert!(
        mad <= TOLERANCE_GREY,
        "zone {zone}: mean absolute difference {mad:.3} grey levels"
    );
}

#[test]
fn zone1_matches_golden() {
    check(1);
}

#[test]
fn zone2_matches_golden() {
    check(2);
}
