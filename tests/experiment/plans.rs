//! Protocols: files and generators give the cycles they say, with every seed from the batch
//! seed and the cycle number alone; bad input is refused naming the file, key and line;
//! and a short real batch shows that a protocol's injected vision error and peg size
//! reach the cell.

use std::sync::Arc;
use twin::cell::eye::Eye;
use twin::experiment::plan::{self, CycleSpec, PlanError, cycle_seed};
use twin::experiment::{CellRunner, run_batch};
use twin::scene::Scene;
use twin::shape::Class;

const FILE: &str = r#"
description = "a small study"

[defaults]
chamfer = false
light_gain = 0.8

[[cycle]]
piece = "square"
location = 3
placed_deg = 30

[[cycle]]
piece = "circle"
chamfer = true
size_mm = 20.5
vision_offset_mm = [1.5, -0.5]
repeat = 2

[[cycle]]
piece = "radiused_square"
light_gain = 1.3
vision_angle_deg = -4.0
"#;

#[test]
fn a_protocol_file_gives_its_cycles_in_order() {
    let specs = plan::from_toml(FILE, "study.toml", 9).unwrap();
    assert_eq!(specs.len(), 4);
    let first = &specs[0];
    assert_eq!(
        *first,
        CycleSpec {
            cycle: 1,
            piece: Class::Square,
            chamfer: false,
            location: 3,
            placed_deg: 30.0,
            light_gain: 0.8,
            size_mm: None,
            vision_offset_mm: [0.0, 0.0],
            vision_angle_deg: 0.0,
            seed: cycle_seed(9, 1),
        }
    );
    for s in &specs[1..3] {
        assert_eq!(
            (s.piece, s.chamfer, s.size_mm),
            (Class::Circle, true, Some(20.5))
        );
        assert_eq!(s.vision_offset_mm, [1.5, -0.5]);
        assert_eq!(s.light_gain, 0.8);
    }
    // Keys left out follow the chapter's pattern by cycle number.
    assert_eq!((specs[1].location, specs[2].location), (2, 3));
    assert_eq!((specs[1].placed_deg, specs[2].placed_deg), (20.0, 30.0));
    let last = &specs[3];
    assert_eq!((last.piece, last.chamfer), (Class::RadiusedSquare, false));
    assert_eq!((last.light_gain, last.vision_angle_deg), (1.3, -4.0));
    for (i, s) in specs.iter().enumerate() {
        assert_eq!(s.cycle, i + 1);
        assert_eq!(s.seed, cycle_seed(9, i + 1));
    }
}

fn refused(text: &str) -> PlanError {
    plan::from_toml(text, "p.toml", 1).expect_err("a bad protocol must be refused")
}

#[test]
fn bad_protocol_files_are_refused_with_file_key_and_line() {
    let cases: [(&str, &str, Option<usize>, &str); 11] = [
        (
            "[[cycle]]\npiece = \"square\"\n\n[[cycle]]\npiece = \"circle\"\ncolour = 3\n",
            "cycle[1].colour",
            Some(6),
            "unknown field `colour`",
        ),
        (
            "[[cycle]]\npiece = \"triangle\"\n",
            "cycle[0].piece",
            Some(2),
            "unknown variant `triangle`",
        ),
        (
            "[[cycle]]\npiece = \"square\"\nlocation = 5\n",
            "cycle[0].location",
            Some(3),
            "expected a location 1 to 4, got 5",
        ),
        (
            "[[cycle]]\npiece = \"square\"\n[[cycle]]\npiece = \"square\"\nlight_gain = 9.0\n",
            "cycle[1].light_gain",
            Some(5),
            "9 is outside 0.1 to 4",
        ),
        (
            "[[cycle]]\npiece = \"square\"\nsize_mm = 0.5\n",
            "cycle[0].size_mm",
            Some(3),
            "0.5 is outside 5 to 60",
        ),
        (
            "[[cycle]]\npiece = \"circle\"\nvision_offset_mm = [0.0, 25.0]\n",
            "cycle[0].vision_offset_mm",
            Some(3),
            "25 is outside -20 to 20",
        ),
        (
            "[[cycle]]\nchamfer = true\n",
            "cycle[0].piece",
            Some(1),
            "missing: every cycle needs a piece",
        ),
        (
            "[[cycle]]\npiece = \"square\"\nrepeat = 0\n",
            "cycle[0].repeat",
            Some(3),
            "expected 1 to 1000000, got 0",
        ),
        (
            "[defaults]\nrepeat = 3\n[[cycle]]\npiece = \"square\"\n",
            "defaults.repeat",
            Some(2),
            "`repeat` belongs to a [[cycle]] entry",
        ),
        (
            "[defaults]\nlight_gain = -1.0\n[[cycle]]\npiece = \"square\"\n",
            "defaults.light_gain",
            Some(2),
            "-1 is outside 0.1 to 4",
        ),
        (
            "[[cycle]]\npiece = \"square\"\nplaced_deg = \"ten\"\n",
            "cycle[0].placed_deg",
            Some(3),
            "invalid type",
        ),
    ];
    for (text, key, line, message) in cases {
        let e = refused(text);
        assert_eq!(e.file, "p.toml");
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert_eq!(e.line, line, "{e}");
        assert!(e.message.contains(message), "{e}");
        // The message a user reads starts with where.
        let prefix = format!("p.toml:{}: key `{key}`: ", line.unwrap());
        assert!(e.to_string().starts_with(&prefix), "{e}");
    }
    let e = refused("description = \"nothing\"\n");
    assert_eq!(e.key.as_deref(), Some("cycle"));
    assert!(e.message.contains("lists no cycle"), "{e}");
    let e = refused("[[cycle]\npiece = 1\n");
    assert_eq!(e.line, Some(1), "{e}");
    let e =
        refused("[[cycle]]\npiece = \"square\"\nrepeat = 1000000\n[[cycle]]\npiece = \"circle\"\n");
    assert!(e.message.contains("more than 1000000 cycles"), "{e}");
}

#[test]
fn the_chapter_generator_is_the_chapters_list() {
    assert_eq!(
        plan::generate("chapter:18", 5).unwrap(),
        plan::chapter(18, 5)
    );
    assert_eq!(plan::generate("chapter", 5).unwrap(), plan::chapter(18, 5));
    assert_eq!(plan::generate("chapter:40", 5).unwrap().len(), 40);
}

/// The (piece, chamfer) pairs of a sweep, six per value in the chapter's order.
fn pairs(specs: &[CycleSpec]) -> Vec<(Class, bool)> {
    specs.iter().map(|s| (s.piece, s.chamfer)).collect()
}

#[test]
fn sweeps_run_every_value_for_all_three_shapes_chamfered_and_chamferless() {
    let light = plan::generate("sweep:light=0.4..1.6:9", 3).unwrap();
    assert_eq!(light.len(), 54);
    let levels: Vec<f64> = light.iter().step_by(6).map(|s| s.light_gain).collect();
    assert_eq!(levels, [0.4, 0.55, 0.7, 0.85, 1.0, 1.15, 1.3, 1.45, 1.6]);
    for chunk in light.chunks(6) {
        assert!(chunk.iter().all(|s| s.light_gain == chunk[0].light_gain));
        assert_eq!(pairs(chunk), plan::SWEEP_PAIRS);
    }
    let size = plan::generate("sweep:size_mm=18..32:8", 3).unwrap();
    assert_eq!(size.len(), 48);
    let sizes: Vec<f64> = size.iter().step_by(6).map(|s| s.size_mm.unwrap()).collect();
    assert_eq!(sizes, [18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0, 32.0]);
    assert!(
        size.iter()
            .all(|s| s.light_gain == 1.0 && s.vision_offset_mm == [0.0, 0.0])
    );

    let offset = plan::generate("sweep:offset_mm=0..3:13", 3).unwrap();
    assert_eq!(offset.len(), 78);
    let mut directions = Vec::new();
    for (j, chunk) in offset.chunks(6).enumerate() {
        assert_eq!(pairs(chunk), plan::SWEEP_PAIRS);
        for s in chunk {
            let [x, y] = s.vision_offset_mm;
            assert!(
                (x.hypot(y) - 0.25 * j as f64).abs() < 1e-12,
                "cycle {}",
                s.cycle
            );
            if j > 0 {
                directions.push(y.atan2(x));
            }
            assert!(s.size_mm.is_none() && s.light_gain == 1.0);
        }
    }
    // Directions drawn per cycle: spread round the circle, not one fixed axis.
    let quadrants: std::collections::BTreeSet<i32> = directions
        .iter()
        .map(|a| (a.rem_euclid(std::f64::consts::TAU) / std::f64::consts::FRAC_PI_2) as i32)
        .collect();
    assert_eq!(quadrants.len(), 4, "{directions:?}");
    // ... and the same for a cycle in every batch of that seed.
    assert_eq!(
        offset,
        plan::generate("sweep:offset_mm=0..3:13", 3).unwrap()
    );
    assert_ne!(
        offset,
        plan::generate("sweep:offset_mm=0..3:13", 4).unwrap()
    );

    let angle = plan::generate("sweep:angle_deg=-6..6:3", 3).unwrap();
    let angles: Vec<f64> = angle.iter().map(|s| s.vision_angle_deg).collect();
    assert_eq!(angles[..7], [-6.0, -6.0, -6.0, -6.0, -6.0, -6.0, 0.0]);
}

#[test]
fn random_cycles_stay_in_range_and_depend_on_their_number_alone() {
    let many = plan::generate("random:300", 11).unwrap();
    assert_eq!(many.len(), 300);
    assert_eq!(plan::generate("random:10", 11).unwrap(), many[..10]);
    let mut seen = std::collections::BTreeSet::new();
    for s in &many {
        assert!((1..=4).contains(&s.location));
        assert!((0.0..360.0).contains(&s.placed_deg));
        assert!(plan::RANDOM_LIGHT_GAIN.contains(&s.light_gain));
        assert!(s.size_mm.is_none() && s.vision_offset_mm == [0.0, 0.0]);
        seen.insert((s.piece, s.chamfer, s.location));
    }
    // Every piece, chamfer and location combination turns up in 300 draws.
    assert_eq!(seen.len(), 3 * 2 * 4);
    let lights: Vec<f64> = many.iter().map(|s| s.light_gain).collect();
    let mean = lights.iter().sum::<f64>() / lights.len() as f64;
    assert!((mean - 1.0).abs() < 0.05, "mean light {mean}");
    assert_ne!(many, plan::generate("random:300", 12).unwrap());
}

#[test]
fn every_generator_seeds_cycle_i_from_the_batch_seed_and_i() {
    for spec in [
        "chapter:20",
        "random:20",
        "sweep:light=0.5..1.5:3",
        "sweep:size_mm=20..30:3",
        "sweep:offset_mm=0..2:3",
    ] {
        for (i, s) in plan::generate(spec, 77).unwrap().iter().enumerate() {
            assert_eq!((s.cycle, s.seed), (i + 1, cycle_seed(77, i + 1)), "{spec}");
        }
    }
}

#[test]
fn bad_generator_specs_say_what_is_wrong() {
    let cases = [
        ("chapter:0", None, "expected 1 to 1000000 cycles, got 0"),
        (
            "chapter:ten",
            None,
            "expected a whole number of cycles, got `ten`",
        ),
        ("random:", None, "expected a whole number of cycles"),
        ("random:2000000", None, "got 2000000"),
        ("sweep:light=0.4..1.6", None, "expected sweep:KEY=LO..HI:N"),
        (
            "sweep:light:9",
            None,
            "expected KEY=LO..HI before the count, got `light`",
        ),
        ("sweep:light", None, "expected sweep:KEY=LO..HI:N"),
        ("sweep:colour=1..2:3", Some("colour"), "unknown sweep key"),
        ("sweep:light=1.6..0.4:9", Some("light"), "runs backwards"),
        (
            "sweep:light=0.4..x:9",
            Some("light"),
            "expected a number, got `x`",
        ),
        (
            "sweep:light=0.4..1.6:0",
            Some("light"),
            "expected 1 to 1000000 values",
        ),
        (
            "sweep:light=0.4..1.6:1",
            Some("light"),
            "one value needs LO = HI",
        ),
        (
            "sweep:light=0.01..1:3",
            Some("light"),
            "0.01 is outside 0.1 to 4",
        ),
        (
            "sweep:size_mm=18..90:8",
            Some("size_mm"),
            "90 is outside 5 to 60",
        ),
        (
            "sweep:offset_mm=-1..3:5",
            Some("offset_mm"),
            "-1 is outside 0 to 20",
        ),
        (
            "sweep:light=nan..1:3",
            Some("light"),
            "expected a number, got `nan`",
        ),
        ("grid:3", None, "unknown generator `grid`"),
    ];
    for (spec, key, message) in cases {
        let e = plan::generate(spec, 1).expect_err(spec);
        assert_eq!(e.file, format!("protocol `{spec}`"));
        assert_eq!(e.key.as_deref(), key, "{spec}: {e}");
        assert!(e.message.contains(message), "{spec}: {e}");
        assert_eq!(e.line, None);
    }
}

#[test]
fn load_tells_generators_from_files() {
    assert!(plan::is_generator("sweep:light=0.4..1.6:9"));
    assert!(plan::is_generator("random:5"));
    assert!(!plan::is_generator("studies/light.toml"));
    let dir = std::env::temp_dir().join(format!("twin-plans-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("study.toml");
    std::fs::write(&path, FILE).unwrap();
    let p = path.to_str().unwrap();
    assert_eq!(
        plan::load(p, 9).unwrap(),
        plan::from_toml(FILE, p, 9).unwrap()
    );
    let missing = dir.join("nope.toml");
    let e = plan::load(missing.to_str().unwrap(), 9).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}: cannot read", missing.display())),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    // Same cycles, same fingerprint, however they were spelled.
    let a = plan::generate("chapter:18", 2).unwrap();
    assert_eq!(
        plan::fingerprint(&a),
        plan::fingerprint(&plan::chapter(18, 2))
    );
    assert_ne!(
        plan::fingerprint(&a),
        plan::fingerprint(&plan::chapter(18, 3))
    );
}

fn classifier() -> Arc<twin::network::ArtmapClassifier> {
    Arc::new(twin::network::cell_classifier().expect("the built-in model"))
}

#[test]
fn an_injected_offset_reaches_the_insertion() {
    // Six cycles of the capture-range sweep at 3 mm, and the same six without the
    // injected error: everything up to the zone-2 report is the same (same seeds), and
    // the insertion's start differs by the injected 3 mm exactly.
    let scene = Scene::default();
    let injected = plan::generate("sweep:offset_mm=3..3:1", 21).unwrap();
    assert_eq!(injected.len(), 6);
    let mut clean = injected.clone();
    for s in &mut clean {
        s.vision_offset_mm = [0.0, 0.0];
    }
    let specs: Vec<CycleSpec> = injected.iter().chain(&clean).cloned().collect();
    let records = run_batch(&scene, &Eye::BuiltIn(classifier()), &specs, 2, |_| Ok(()))
        .expect("the batch runs");
    let (with, without) = records.split_at(6);
    for (a, b) in with.iter().zip(without) {
        let id = format!("cycle {} ({} chamfer {})", a.cycle, a.piece, a.chamfer);
        assert_eq!(
            a.zone2, b.zone2,
            "{id}: the vision report itself is untouched"
        );
        assert_eq!(a.grasp_offset_mm, b.grasp_offset_mm, "{id}");
        let (pa, pb) = (
            a.insert_offset_mm
                .unwrap_or_else(|| panic!("{id}: {:?}", a.failure)),
            b.insert_offset_mm
                .unwrap_or_else(|| panic!("{id}: {:?}", b.failure)),
        );
        let d = (pa[0] - pb[0]).hypot(pa[1] - pb[1]);
        assert!((d - 3.0).abs() < 1e-9, "{id}: the insertion moved {d} mm");
        assert_eq!(a.insert_angle_deg, b.insert_angle_deg, "{id}");
        eprintln!(
            "{id}: start {:.2} mm off (clean {:.2}), inserted {} (clean {}) {}",
            pa[0].hypot(pa[1]),
            pb[0].hypot(pb[1]),
            a.inserted,
            b.inserted,
            a.failure
                .as_ref()
                .map(|f| f.to_string())
                .unwrap_or_default()
        );
    }
}

#[test]
fn a_peg_size_changes_the_peg_and_a_size_that_does_not_fit_fails_its_cycle() {
    let scene = Scene::default();
    let mut cell = CellRunner::new(scene, classifier());
    let nominal = CycleSpec::nominal(1, Class::Square, true, 4);
    let small = CycleSpec {
        size_mm: Some(20.0),
        ..nominal.clone()
    };
    let mut area = |spec: &CycleSpec| {
        let o = cell.run(spec).expect("the cell runs");
        assert!(o.record.failure.is_none(), "{:?}", o.record.failure);
        let z1 = o.zone1.expect("a zone-1 frame");
        z1.recognition
            .pieces
            .iter()
            .map(|p| p.area_px)
            .max()
            .unwrap() as f64
    };
    let ratio = area(&small) / area(&nominal);
    // (20 / 25)^2 = 0.64, less what the outline's pixels blur.
    assert!((ratio - 0.64).abs() < 0.03, "area ratio {ratio}");
    let huge = CycleSpec {
        size_mm: Some(40.0),
        ..nominal
    };
    let o = cell.run(&huge).expect("a failed cycle, not an error");
    let why = o
        .record
        .failure
        .expect("a 40 mm peg has no chamfered hole that fits");
    assert_eq!(why.stage, twin::experiment::CycleStage::Scene, "{why}");
    // The text names the size and the cause, for the person who reads Table 1.
    assert!(
        why.detail.contains("peg size 40 mm") && why.detail.contains("leaves no wall"),
        "{why}"
    );
    assert!(o.zone1.is_none() && !o.record.inserted);
}
