//! The chapter's 18 assembly cycles (7.2) in the simulated cell, end to end: belt, camera
//! stage, vision service, Fuzzy ARTMAP, pick, insertion. The bounds are the chapter's
//! (every pose within +-3 mm and +-9 degrees, 18/18 insertions, NC = Y for all); the
//! errors are against the exact ground truth of the rendered frames.

use std::sync::Arc;
use twin::cell::eye::Eye;
use twin::experiment::{CycleRecord, plan, run_batch};
use twin::scene::Scene;

fn batch(cycles: usize, seed: u64, jobs: usize) -> Vec<CycleRecord> {
    let scene = Scene::default();
    let classifier = Arc::new(twin::network::cell_classifier().expect("the built-in model"));
    let specs = plan::chapter(cycles, seed);
    run_batch(&scene, &Eye::BuiltIn(classifier), &specs, jobs, |_| Ok(())).expect("the batch runs")
}

#[test]
fn the_chapters_eighteen_cycles_all_succeed_within_its_bounds() {
    let records = batch(18, 1, 2);
    assert_eq!(records.len(), 18);
    let mut worst = (0.0f64, 0.0f64);
    for r in &records {
        let id = format!("cycle {} ({} {})", r.cycle, r.piece, r.chamfer);
        assert!(r.failure.is_none(), "{id}: {:?}", r.failure);
        assert!(r.nc, "{id}: the network said {:?}", r.network_class);
        assert!(r.inserted, "{id}: not inserted");
        for z in [&r.zone1, &r.zone2] {
            let z = z.as_ref().unwrap_or_else(|| panic!("{id}: no pose"));
            for e in z.error_mm {
                assert!(e.abs() <= 3.0, "{id}: position error {e} mm");
                worst.0 = worst.0.max(e.abs());
            }
            if let Some(e) = z.error_deg {
                assert!(e.abs() <= 9.0, "{id}: angle error {e} deg");
                worst.1 = worst.1.max(e.abs());
            }
        }
        let tc = r.tc_s.expect("TC");
        let ta = r.ta_s.expect("TA");
        assert!(tc > ta && ta > 0.0, "{id}: TC {tc} s, TA {ta} s");
        let v = r.stage1.as_ref().expect("stage visit");
        assert!(v.residual_px <= 0.5, "{id}: LED A {} px off", v.residual_px);
    }
    eprintln!(
        "worst position error {:.3} mm, angle {:.3} deg",
        worst.0, worst.1
    );
}
