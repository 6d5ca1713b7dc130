//! Guards the arm model: inverse kinematics reproduces forward kinematics (1e-4 mm,
//! 1e-6 rad) over the working space and refuses what is out of reach; trapezoidal
//! profiles respect their limits and end where they should; joint moves arrive together
//! within the joint speeds; and a whole cycle gets a plausible robot time.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use twin::robot::arm::{self, LinMove, PtpMove, Transform, Trapezoid};
use twin::robot::{self, cycle_timing};
use twin::scene::Scene;

#[test]
fn inverse_kinematics_matches_forward_kinematics() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let home = arm::home();
    for _ in 0..200 {
        let mut q = home;
        for v in &mut q {
            *v += rng.random_range(-0.4..0.4);
        }
        let target = arm::forward(&q);
        let mut seed = q;
        for v in &mut seed {
            *v += rng.random_range(-0.05..0.05);
        }
        let sol = arm::inverse(&target, &seed).unwrap();
        let f = arm::forward(&sol);
        let dp = (0..3)
            .map(|i| (f.p[i] - target.p[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(dp < 1e-4, "{dp} mm");
        for i in 0..3 {
            for j in 0..3 {
                assert!((f.r[i][j] - target.r[i][j]).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn the_cell_is_reachable_and_far_poses_are_not() {
    let home = arm::home();
    for xy in [
        [-60.0, 192.0],
        [60.0, 134.0],
        [100.0, -200.0],
        [-100.0, -200.0],
    ] {
        let f = Transform::tool_down([xy[0], xy[1], 100.0], 0.3);
        let q = arm::inverse(&f, &home).unwrap();
        assert!(arm::within_limits(&q));
        // A5 away from its singularity: the wrist can turn the tool freely.
        assert!(q[4].abs() > 0.1, "{xy:?}: A5 {}", q[4]);
    }
    let far = Transform::tool_down([1500.0, 0.0, 100.0], 0.0);
    let e = arm::inverse(&far, &home).unwrap_err().to_string();
    assert!(e.contains("out of reach"), "{e}");
}

#[test]
fn trapezoids_respect_their_limits() {
    for (d, v, a) in [(100.0, 50.0, 200.0), (1.0, 50.0, 200.0), (0.0, 1.0, 1.0)] {
        let t = Trapezoid::new(d, v, a).unwrap();
        assert!(t.peak_speed <= v + 1e-12);
        assert!((t.position(t.duration_s) - d).abs() < 1e-9);
        let n = 1000;
        let mut prev = 0.0;
        for k in 1..=n {
            let ts = t.duration_s * k as f64 / n as f64;
            let p = t.position(ts);
            let dt = t.duration_s / n as f64;
            assert!((p - prev) / dt.max(1e-12) <= v * 1.001 + 1e-9, "{d}: speed");
            assert!(p + 1e-12 >= prev);
            prev = p;
        }
        let s = t.stretched(t.duration_s * 2.0 + 1.0);
        assert!((s.position(s.duration_s) - d).abs() < 1e-9);
    }
    assert!(Trapezoid::new(1.0, 0.0, 1.0).is_err());
}

#[test]
fn joint_moves_arrive_together_within_the_speed_limits() {
    let from = arm::home();
    let mut to = from;
    to[0] += 1.0;
    to[5] -= 2.0;
    let m = PtpMove::new(&from, &to).unwrap();
    // A1 at 156 deg/s over 57.3 deg: 0.367 s plus the 0.25 s ramp.
    assert!((m.duration_s - (1.0 / 156f64.to_radians() + 0.25)).abs() < 1e-9);
    let end = m.at(m.duration_s);
    for j in 0..arm::JOINTS {
        assert!((end[j] - to[j]).abs() < 1e-9);
        assert!(m.profiles[j].peak_speed <= arm::SPEED_DEG_S[j].to_radians() + 1e-12);
    }
    let a = Transform::tool_down([0.0, 150.0, 150.0], 0.0);
    let b = Transform::tool_down([0.0, 150.0, 90.0], 0.0);
    let seed = arm::inverse(&a, &from).unwrap();
    let lin = LinMove::new(&a, &b, &seed, arm::NEAR_PARTS).unwrap();
    assert!(lin.peak_joint_speed_ratio <= 1.0);
    assert!(lin.duration_s > 60.0 / 250.0);
}

#[test]
fn a_cycle_has_a_plausible_robot_time() {
    let scene = Scene::default();
    let c = cycle_timing(&scene, [0.0, -200.0], 30.0, 1, 4.0).unwrap();
    for (name, s) in &c.segments {
        assert!(*s > 0.0, "{name}");
    }
    let moves: f64 = c.robot_s - c.insertion_s - 2.0 * robot::GRIPPER_S;
    println!("{:#?}", c);
    assert!((c.robot_s - c.segments.iter().map(|s| s.1).sum::<f64>()).abs() < 1e-12);
    // Moves of a few hundred mm at these speeds take seconds, not minutes or millis.
    assert!(moves > 1.0 && moves < 10.0, "{moves} s of moves");
    assert!(cycle_timing(&scene, [0.0, -200.0], 0.0, 99, 1.0).is_err());
    assert!(cycle_timing(&scene, [0.0, -200.0], 0.0, 0, f64::NAN).is_err());
}
