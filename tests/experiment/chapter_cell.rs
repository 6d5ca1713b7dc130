//! The chapter's cell (scenes/chapter-cell.toml): the same bytes whatever `--jobs`, and
//! each error source doing what it claims against an answer worked out apart from the
//! cell: a registration error shifts zone 2 by itself, the controller's step makes TA, the
//! override stretches the arm's moves in time; and its chamferless insertions take about
//! the chapter's time.

use crate::util::{self, scratch};
use std::sync::Arc;
use twin::cell::eye::Eye;
use twin::experiment::{CycleRecord, plan, run_batch};
use twin::robot::{self, InsertRequest};
use twin::scene::errors::ErrorSource;
use twin::scene::{CHAPTER_CELL_TOML, Finite, HoleAngle, NonNegative, Positive, Scene};
use twin::shape::Class;

fn chapter() -> Scene {
    Scene::from_toml_str(CHAPTER_CELL_TOML, "chapter-cell.toml").unwrap()
}

fn batch(scene: &Scene, cycles: usize) -> Vec<CycleRecord> {
    run(scene, &plan::chapter(cycles, 1))
}

fn run(scene: &Scene, specs: &[plan::CycleSpec]) -> Vec<CycleRecord> {
    let classifier = Arc::new(twin::network::cell_classifier().unwrap());
    run_batch(scene, &Eye::BuiltIn(classifier), specs, 2, |_| Ok(())).unwrap()
}

#[test]
fn the_chapter_cell_has_every_source_on_and_the_ideal_cell_none() {
    assert_eq!(chapter().sources_on(), ErrorSource::ALL.to_vec());
    assert_eq!(chapter().ideal().sources_on(), vec![]);
    assert!(Scene::default().sources_on().is_empty());
}

#[test]
fn the_chapter_cell_gives_the_same_files_whatever_jobs() {
    let dir = scratch("chapter-cell-jobs");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/chapter-cell.toml");
    for jobs in ["1", "2"] {
        let out = dir.join(format!("jobs{jobs}"));
        let args = [
            "run", "--scene", scene, "--cycles", "4", "--seed", "1", "--jobs", jobs, "--out",
        ];
        let mut all: Vec<&str> = args.to_vec();
        let out_s = out.to_str().unwrap();
        all.push(out_s);
        util::ok(&all);
    }
    util::assert_same_tree(
        &dir.join("jobs1"),
        &dir.join("jobs2"),
        &["timings.json", "journal.jsonl"],
    );
}

#[test]
fn a_registration_error_shifts_zone_2_by_itself() {
    // The LEDs of zone 2 given to the controller 0.4 mm along +x and 0.3 mm along +y of
    // the world: every hole it is sent to lies off by that, which the zone frame (its +Y
    // the world's -y) reads as (+0.4, -0.3), cycle by cycle against the ideal cell.
    let ideal = Scene::default();
    let mut shifted = ideal.clone();
    shifted.zones[1].led_a_error_mm = [Finite(0.4), Finite(0.3)];
    shifted.zones[1].led_b_error_mm = [Finite(0.4), Finite(0.3)];
    assert_eq!(shifted.sources_on(), vec![ErrorSource::Registration]);
    let (a, b) = (batch(&ideal, 3), batch(&shifted, 3));
    for (x, y) in a.iter().zip(&b) {
        let (ex, ey) = (x.zone2.as_ref().unwrap(), y.zone2.as_ref().unwrap());
        let d = [
            ey.error_mm[0] - ex.error_mm[0],
            ey.error_mm[1] - ex.error_mm[1],
        ];
        assert!(
            (d[0] - 0.4).abs() < 1e-9 && (d[1] + 0.3).abs() < 1e-9,
            "cycle {}: {d:?}",
            x.cycle
        );
    }
}

/// Cycles 13-15 of the chapter's protocol: the chamferless radiused square, read by the
/// chapter's chord -6.0, +4.2 and -4.3 degrees off in zone 1 (seed 1).
fn chamferless_radiused_squares() -> Vec<plan::CycleSpec> {
    let specs = plan::chapter(15, 1)[12..].to_vec();
    assert!(
        specs
            .iter()
            .all(|s| s.piece == Class::RadiusedSquare && !s.chamfer)
    );
    specs
}

#[test]
fn the_fixture_gives_the_hole_its_angle_and_the_grasp_alone_turns_the_peg() {
    // The chapter's zone 2 took the hole's angle from the block's fixture ("the location
    // of the female component was fixed, hence the angle"), not from the chord: the peg
    // then arrives turned only by the grasp and the arm, and goes in. Under `vision` the
    // hole's chord turns the peg by vision's error besides.
    let specs = chamferless_radiused_squares();
    let fixture = chapter();
    assert_eq!(fixture.recognizer.hole_angle, HoleAngle::Fixture);
    let mut measured = fixture.clone();
    measured.recognizer.hole_angle = HoleAngle::Vision;
    let (a, b) = (run(&fixture, &specs), run(&measured, &specs));
    for (f, v) in a.iter().zip(&b) {
        let seen = v.zone2.as_ref().unwrap().error_deg.unwrap();
        let (turn_f, turn_v) = (f.insert_angle_deg.unwrap(), v.insert_angle_deg.unwrap());
        let grasp = f.grasp_angle_deg.unwrap();
        assert!(
            turn_f.abs() < 0.5 && (turn_f - grasp).abs() < 0.1,
            "cycle {}: turned {turn_f} deg, the grasp {grasp}",
            f.cycle
        );
        // Measured, the hole's angle turns the peg by vision's error (the zone frame's +Y
        // is the world's -y), to within the arm's error at the two handovers.
        assert!(
            (turn_v - turn_f + seen).abs() < 0.1,
            "cycle {}: {turn_v} against {turn_f} - {seen}",
            f.cycle
        );
        assert!(f.inserted, "cycle {}: {:?}", f.cycle, f.failure);
    }
}

#[test]
fn dry_steel_pads_leave_the_radiused_square_turned_and_out_of_a_chamferless_hole() {
    // The cause of the chapter cell's fitted pads: with the default dry aluminium-on-steel
    // pads (μ 0.61) the jaws hold a radiused square whose rounded corner meets a jaw
    // (a negative zone-1 error, cycles 13 and 15) turned as vision left it, and a 25 mm
    // square turned by a degree is 25.4 mm wide against the hole's 25.1 mm: the search
    // ends without finding the hole. Cycle 14's positive error meets sharp corners and
    // is squared. The fitted pads (μ 0.3) square all three.
    let specs = chamferless_radiused_squares();
    let mut dry = chapter();
    assert!(dry.gripper.pad_friction.0 < 0.45);
    dry.gripper.pad_friction = NonNegative(0.61);
    let records = run(&dry, &specs);
    for r in &records {
        let seen = r.zone1.as_ref().unwrap().error_deg.unwrap();
        let turn = r.insert_angle_deg.unwrap();
        if seen < -1.0 {
            let why = r.failure.as_ref().map(|f| f.detail.as_str());
            assert!(
                (turn - seen).abs() < 1.0
                    && !r.inserted
                    && why.is_some_and(|d| d.starts_with("no hole found")),
                "cycle {}: seen {seen} deg, turned {turn} deg, {why:?}",
                r.cycle
            );
        } else {
            assert!(turn.abs() < 0.5 && r.inserted, "cycle {}: {r:?}", r.cycle);
        }
    }
    assert!(
        records
            .iter()
            .any(|r| r.zone1.as_ref().unwrap().error_deg.unwrap() < -1.0),
        "no negative error: the case is not exercised"
    );
}

#[test]
fn ta_is_the_controllers_cycles_at_their_step() {
    // Each 12 ms control cycle waits for the sensor, the decision and the serial line:
    // TA = cycles x (12 ms + wait), the physics (and so the cycles) unchanged.
    let ideal = Scene::default();
    let mut slow = ideal.clone();
    slow.timing.sensor_read_s = NonNegative(0.02);
    slow.timing.decide_s = NonNegative(0.005);
    slow.timing.command_bytes = NonNegative(64.0);
    slow.timing.serial_baud = Positive(9600.0);
    let wait = 0.02 + 0.005 + 640.0 / 9600.0;
    assert!((slow.timing.step_wait_s() - wait).abs() < 1e-15);
    let req = InsertRequest {
        shape: Class::Square,
        chamfer: true,
        offset_mm: [0.5, -0.3],
        angle_deg: 0.0,
        tilt_deg: 0.0,
        seed: 3,
    };
    let a = robot::insert(&ideal, &req).unwrap();
    let b = robot::insert(&slow, &req).unwrap();
    assert!(a.success && b.success);
    assert_eq!(a.steps, b.steps);
    let cycles = (a.ta_s / robot::insert::CONTROL_PERIOD_S).round();
    assert!((b.ta_s - cycles * (robot::insert::CONTROL_PERIOD_S + wait)).abs() < 1e-6);
}

#[test]
fn the_override_stretches_the_arms_moves_in_time() {
    let ideal = Scene::default();
    let mut slow = ideal.clone();
    slow.timing.arm_speed_override = Positive(0.25);
    let at = |s: &Scene| robot::cycle_timing(s, [10.0, -190.0], 20.0, 1, 2.0).unwrap();
    let (a, b) = (at(&ideal), at(&slow));
    for ((name, ta), (_, tb)) in a.segments.iter().zip(&b.segments) {
        // The gripper's valve and the insertion do not follow the override.
        let expected = if name.contains("(PTP)") || name.contains("(LIN)") {
            ta * 4.0
        } else {
            *ta
        };
        assert!(
            (tb - expected).abs() < 1e-12,
            "{name}: {tb} against {expected}"
        );
    }
}

#[test]
fn the_chamferless_insertions_take_about_the_chapters_time() {
    // The cause: an upright peg on a chamferless hole's top face dips only near the hole's
    // axis (a round one within about 0.2 mm), so the spiral crept over the 1-2 mm the
    // chapter cell's pegs arrive off: TA 58-98 s in cycles 13-18 against the chapter's
    // 28-38 s. The wobble tilts the peg until its lowest point drops over the hole and
    // goes that way. Cycles 10-18 of the chapter's protocol: the chamferless holes.
    let specs = plan::chapter(18, 1)[9..].to_vec();
    assert!(specs.iter().all(|s| !s.chamfer));
    for r in run(&chapter(), &specs) {
        assert!(r.inserted, "cycle {}: {:?}", r.cycle, r.failure);
        let ta = r.ta_s.unwrap();
        assert!(ta < 45.0, "cycle {}: TA {ta:.1} s", r.cycle);
    }
}
