//! Your own follower controller on vrcsim's core, without forking it: each step, every follower is
//! driven toward the target its formation gives it (`Robot::target`) by a plain go-to-goal law, through
//! `World::set_command`, while the leaders keep vrcsim's own tracking. The speed governor still applies,
//! and the plant, odometry and measurement treat the command as any other.
//!
//! `cargo run --release --no-default-features --example own_controller [SCENARIO]` (default
//! `paper-fig11`) prints the run's summary for vrcsim's controller and for this one.

use vrcsim::sim::telemetry::Summary;
use vrcsim::sim::{Role, Scenario, World};

/// Go-to-goal: turn toward the target in proportion to the bearing error, and drive in proportion to
/// the distance, slowed where the robot faces away.
fn go_to_goal(w: &World, i: usize) -> (f64, f64) {
    let (k_v, k_omega) = (1.0, 4.0);
    let pose = w.seen_pose(i);
    let to = w.robots[i].target - pose.pos();
    let bearing = vrcsim::sim::robot::wrap(to.y.atan2(to.x) - pose.theta);
    let v = k_v * to.length() * bearing.cos().max(0.0);
    (v, k_omega * bearing)
}

fn run(scenario: &Scenario, own: bool) -> Summary {
    let mut w = World::new(scenario.clone()).expect("a validated scenario builds");
    while !w.finished() {
        if own {
            for i in 0..w.robots.len() {
                if w.robots[i].role != Role::Leader {
                    let (v, omega) = go_to_goal(&w, i);
                    w.set_command(i, v, omega, true)
                        .expect("a robot of this world, finite speeds");
                }
            }
        }
        w.step();
    }
    Summary::of(&w, 0.0)
}

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "paper-fig11".to_owned());
    let scenario = match Scenario::load(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    for (label, own) in [("vrcsim's tracking", false), ("go-to-goal via set_command", true)] {
        let s = run(&scenario, own);
        println!(
            "{label:28} stop {:12} elapsed {:>7} s  formation error RMS {:.3} m  collisions {}  closest {:.3} m",
            s.stop_reason,
            s.elapsed_s.map_or("-".to_owned(), |t| format!("{t:.1}")),
            s.formation_error_rms_m.unwrap_or(f64::NAN),
            s.collisions_robot_robot + s.collisions_robot_obstacle,
            s.min_separation_m
                .unwrap_or(f64::INFINITY)
                .min(s.min_clearance_m.unwrap_or(f64::INFINITY)),
        );
    }
}
