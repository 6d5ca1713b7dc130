//! The insertion as an episode: the controller driving it through the step interface
//! inserts as `robot::insert` does, the reward sums to the depth gained, the step limit
//! truncates, the same seed gives the same episode, and bad actions are held, not obeyed.

use twin::robot::insert::{Action, Episode, EpisodeSpec, StartError};
use twin::robot::{self, InsertRequest};
use twin::scene::Scene;
use twin::shape::Class;

fn spec(start: StartError, pace: f64, max_steps: usize) -> EpisodeSpec {
    EpisodeSpec {
        start: Some(start),
        pace,
        max_steps,
        ..EpisodeSpec::new(Class::Square, true, 7)
    }
}

/// Drives the episode with the controller's own decisions; the steps, each step's
/// reward and the last step.
fn scripted(e: &mut Episode) -> (usize, f64, twin::robot::insert::Step) {
    let mut total = 0.0;
    loop {
        let a = e.scripted_action().unwrap_or_default();
        let s = e.step(a);
        total += s.reward;
        if s.terminated || s.truncated {
            return (e.steps(), total, s);
        }
    }
}

#[test]
fn the_scripted_episode_inserts_as_the_controller_does() {
    let scene = Scene::default();
    let start = StartError {
        offset_mm: [1.0, -0.5],
        ..StartError::default()
    };
    let (mut e, first) = Episode::reset(&scene, &spec(start, 1.0, 600)).unwrap();
    assert!((first.depth_mm + 2.0).abs() < 0.2, "{}", first.depth_mm);
    let (steps, total, last) = scripted(&mut e);
    assert!(last.success, "{:?}", last.reason);
    let report = robot::insert(
        &scene,
        &InsertRequest {
            shape: Class::Square,
            chamfer: true,
            offset_mm: [1.0, -0.5],
            angle_deg: 0.0,
            tilt_deg: 0.0,
            seed: 7,
        },
    )
    .unwrap();
    assert!(report.success);
    // The same controller, less its turns about x and y: the same depth, and no more
    // cycles (183 against 232 sensed cycles, its tare's 8 among them, with seed 7).
    assert!((last.observation.depth_mm - report.final_depth_mm).abs() < 0.3);
    let cycles = report.trace.len();
    assert!(
        steps <= cycles && steps >= cycles / 2,
        "{steps} vs {cycles}"
    );
    // No overload: the return is the depth gained.
    let gained = last.observation.depth_mm - first.depth_mm;
    assert!((total - gained).abs() < 1e-9, "{total} vs {gained}");
}

#[test]
fn the_step_limit_truncates_and_the_seed_repeats() {
    let scene = Scene::default();
    let run = || {
        let (mut e, _) = Episode::reset(&scene, &spec(StartError::default(), 2.0, 30)).unwrap();
        let mut trace = Vec::new();
        loop {
            let s = e.step(Action {
                d_mm: [0.01, 0.0, -1.0],
                dyaw_rad: f64::NAN,
            });
            trace.push(s.clone());
            if s.terminated || s.truncated {
                return trace;
            }
        }
    };
    let a = run();
    assert_eq!(a.len(), 30);
    assert!(a[29].truncated && !a[29].terminated);
    // dz clipped to the motion step (2 x 0.214 mm), the NaN turn held at 0.
    let cmd = a[29].observation.command;
    assert!(
        (cmd[2] + 30.0 * 2.0 * 0.75 * 40.0 / 140.0).abs() < 1e-3,
        "{cmd:?}"
    );
    assert!(cmd[3].abs() < 1e-9);
    assert_eq!(a, run());
}
