//! The recognition pipeline's speed: the whole of it on a 640x480 frame with three parts,
//! and each stage alone on the same frame. Target: median <= 0.3 ms for the whole
//! pipeline on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use twin::synthetic::{draw, examples};
use twin::vision::{self, Calibration, Classifier, bof, histogram, orientation, search, zone};

/// The nominal example frame of `assets/`: three 25 mm parts, gradient, noise sigma 4.
fn frame() -> image::GrayImage {
    let nominal = examples()
        .into_iter()
        .find(|e| e.name == "zone1_nominal")
        .expect("example");
    draw(&nominal.spec).0
}

fn pipeline(c: &mut Criterion) {
    let img = frame();
    let cal = Calibration::default();
    assert_eq!(vision::recognize(&img, &cal).pieces.len(), 3);
    c.bench_function("recognize 640x480, 3 parts", |b| {
        b.iter(|| vision::recognize(black_box(&img), &cal))
    });

    let mut g = c.benchmark_group("stage");
    g.bench_function("6.3.2 LEDs and zone frame", |b| {
        b.iter(|| zone::pair_leds(&zone::find_leds(black_box(&img), &cal), &cal))
    });
    g.bench_function("6.3.3 histogram", |b| {
        b.iter(|| histogram::Histogram::of(black_box(&img), cal.histogram_stride_px))
    });
    let hist = histogram::Histogram::of(&img, cal.histogram_stride_px);
    g.bench_function("6.3.3 two-peak threshold", |b| {
        b.iter(|| histogram::two_peak_threshold(black_box(&hist)))
    });
    let level = histogram::two_peak_threshold(&hist).unwrap().level;
    g.bench_function("6.3.4-5 search, trace, centroid", |b| {
        b.iter(|| search::find_blobs(black_box(&img), level))
    });
    let blobs: Vec<_> = search::find_blobs(&img, level)
        .into_iter()
        .filter(|b| b.area_px > 1000)
        .collect();
    let blob = &blobs[0];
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
