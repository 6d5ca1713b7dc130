use twin::robot::{self, InsertRequest, arm};
use twin::scene::Scene;
use twin::shape::Class;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let f = arm::forward(&arm::home());
    println!(
        "home tcp {:?} z-axis col {:?}",
        f.p,
        [f.r[0][2], f.r[1][2], f.r[2][2]]
    );
    let scene = Scene::default();
    let shape: Class = a
        .get(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(Class::Square);
    let chamfer = a.get(2).map(|s| s == "y").unwrap_or(true);
    let ox: f64 = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let oy: f64 = a.get(4).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let ang: f64 = a.get(5).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let tilt: f64 = a.get(6).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let t0 = std::time::Instant::now();
    let r = robot::insert(
        &scene,
        &InsertRequest {
            shape,
            chamfer,
            offset_mm: [ox, oy],
            angle_deg: ang,
            tilt_deg: tilt,
            seed: 1,
        },
    );
    let wall = t0.elapsed().as_secs_f64();
    match r {
        Ok(r) => {
            println!(
                "success {} reason {:?} ta {:.3} steps {} peakF {:?} peakT {:?} pen {:.4} vmax {:.1} depth {:.2} lat {:.3} jams {} searched {} jointratio {:.3} wall {:.2}s",
                r.success,
                r.reason,
                r.ta_s,
                r.steps,
                r.peak_force_n,
                r.peak_torque_nmm,
                r.peak_penetration_mm,
                r.max_body_speed_mm_s,
                r.final_depth_mm,
                r.final_lateral_error_mm,
                r.jams,
                r.searched,
                r.peak_joint_speed_ratio,
                wall
            );
            if a.get(7).is_some() {
                std::fs::write("/tmp/trace.csv", robot::trace_csv(&r.trace)).unwrap();
            }
        }
        Err(e) => println!("error {e:#}"),
    }
}
