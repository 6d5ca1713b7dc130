//! The recognition pipeline's speed: the whole of it on a 640x480 frame with three parts
//! (zone 1) and on a zone-2 frame with three female blocks, and each zone-1 stage alone
//! on the same frame. Targets: median <= 0.2 ms (zone 1) and <= 1 ms (zone 2) on one
//! core.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use twin::synthetic::{draw, examples};
use twin::vision::{
    self, Calibration, Classifier, Polarity, bof, edges, histogram, illumination, orientation,
    search, zone,
};

/// An example frame of `assets/`.
fn example(name: &str) -> image::GrayImage {
    let e = examples()
        .into_iter()
        .find(|e| e.name == name)
        .expect("example");
    draw(&e.spec).0
}

fn pipeline(c: &mut Criterion) {
    // The nominal example frame: three 25 mm parts, gradient, noise sigma 4.
    let img = example("zone1_nominal");
    let cal = Calibration::default();
    assert_eq!(vision::recognize(&img, &cal).pieces.len(), 3);
    c.bench_function("recognize 640x480, 3 parts", |b| {
        b.iter(|| vision::recognize(black_box(&img), &cal))
    });
    let img2 = example("zone2_blocks");
    let cal2 = Calibration {
        polarity: Polarity::DarkHoles,
        ..Calibration::default()
    };
    assert_eq!(vision::recognize(&img2, &cal2).pieces.len(), 3);
    c.bench_function("recognize zone 2, 3 holes", |b| {
        b.iter(|| vision::recognize(black_box(&img2), &cal2))
    });
    // A rendered frame of the default cell's six blocks, as the cycle recognises it.
    let scene = twin::scene::Scene::default();
    let (img3, _) = twin::cell::camera::render_zone(&scene, 2, 44, 0.5).expect("a renderer");
    let cal3 = twin::cell::calibration::zone_calibration(&scene, 2).expect("zone 2");
    assert_eq!(vision::recognize(&img3, &cal3).pieces.len(), 6);
    c.bench_function("recognize zone 2, rendered cell, 6 holes", |b| {
        b.iter(|| vision::recognize(black_box(&img3), &cal3))
    });

    let mut g = c.benchmark_group("stage");
    // The stages as the pipeline runs them: the half-resolution frame first, then the
    // LEDs looked for on it.
    g.bench_function("half resolution", |b| {
        b.iter(|| illumination::half_resolution(black_box(&img)))
    });
    let half = illumination::half_resolution(&img);
    g.bench_function("6.3.2 LEDs and zone frame", |b| {
        b.iter(|| zone::pair_leds(&zone::find_leds_in(black_box(&img), &half, &cal), &cal))
    });
    g.bench_function("background fit", |b| {
        b.iter(|| illumination::Background::fit(black_box(&half)))
    });
    let bg = illumination::Background::fit(&half).unwrap();
    let (hw, hh) = (half.width() as usize, half.height() as usize);
    g.bench_function("level table", |b| {
        b.iter(|| illumination::LevelTable::of(black_box(&bg), hw, hh))
    });
    let table = illumination::LevelTable::of(&bg, hw, hh);
    // The half-resolution frame is sampled at half the calibration's stride.
    let stride = cal.histogram_stride_px / 2;
    g.bench_function("6.3.3 flattened histogram", |b| {
        b.iter(|| illumination::flattened_histogram(black_box(&half), &table, stride))
    });
    let hist = illumination::flattened_histogram(&half, &table, stride);
    g.bench_function("6.3.3 two-peak threshold", |b| {
        b.iter(|| histogram::two_peak_threshold(black_box(&hist)))
    });
    let hist2 = histogram::Histogram::of(&img2, cal2.histogram_stride_px);
    g.bench_function("6.3.3 zone 2: the valley below the brightest mode", |b| {
        b.iter(|| histogram::brightest_mode_threshold(black_box(&hist2)))
    });
    g.bench_function("6.3.3 zone 2 fallback: three-class Otsu", |b| {
        b.iter(|| histogram::otsu_three_class_threshold(black_box(&hist2)))
    });
    g.bench_function("binarise", |b| {
        b.iter(|| illumination::binarise(black_box(&half), &table, 12.0))
    });
    let mask = illumination::binarise(&half, &table, 12.0);
    g.bench_function("6.3.4-5 search, trace, centroid (half resolution)", |b| {
        b.iter(|| search::find_blobs(black_box(&mask), 127))
    });
    let coarse = search::find_blobs(&mask, 127)
        .into_iter()
        .max_by_key(|b| b.area_px)
        .unwrap();
    let [x0, y0, x1, y1] = coarse.bbox_px;
    let region = [2 * x0 - 4, 2 * y0 - 4, 2 * x1 + 4, 2 * y1 + 4];
    let belt = bg.at(0.5 * (x0 + x1) as f64, 0.5 * (y0 + y1) as f64);
    g.bench_function("refine at own level (one part)", |b| {
        b.iter(|| search::refine_at_levels(black_box(&img), region, belt, 160.0, 0.5, false))
    });
    let blob = search::refine_at_levels(&img, region, belt, 160.0, 0.5, false).unwrap();
    g.bench_function("sub-pixel centroid (one part)", |b| {
        b.iter(|| edges::subpixel_centroid(black_box(&img), &blob.boundary))
    });
    let centroid = blob.centroid_px();
    g.bench_function("6.3.6 orientation (one part)", |b| {
        b.iter(|| {
            let p =
                bof::RadialProfile::of(black_box(&blob.boundary), centroid, bof::PROFILE_SAMPLES);
            (
                orientation::canonical_direction_rad(&p),
                orientation::longest_chord_deg(&p),
            )
        })
    });
    let profile = bof::RadialProfile::of(&blob.boundary, centroid, bof::PROFILE_SAMPLES);
    g.bench_function("6.3.7 BOF from the profile (one part)", |b| {
        b.iter(|| bof::from_profile(black_box(&profile), 0.3))
    });
    let d = vision::CfdPose::new(
        bof::boundary_object_function(&blob.boundary, centroid, 0.3),
        None,
        0.0,
        0.0,
        None,
    );
    let proto = vision::PrototypeClassifier::new();
    g.bench_function("7.1 prototype classification (one part)", |b| {
        b.iter(|| proto.classify(black_box(&d)))
    });
    g.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
