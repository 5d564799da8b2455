//! Your own formation method, registered beside vrcsim's without forking it: each follower's control
//! point is driven straight at its slot at a speed proportional to the distance, plus the leader's
//! velocity (a proportional go-to-slot law with feed-forward). It goes through the same safety layer,
//! limits, plant and odometry as the built-in methods, and `formation.method = "go-to-slot"` selects it
//! in any scenario once it is registered.
//!
//! `cargo run --release --no-default-features --example own_method [SCENARIO]` (default
//! `paper-fig11`) prints the run's summary for every registered method, this one included.

use std::sync::Arc;
use vrcsim::sim::method::{self, Drive, FollowerView, FormationMethod};
use vrcsim::sim::{Scenario, World};

/// `formation.method = "go-to-slot"`: `u = gain (slot - p) + v_L h_L` at a control point
/// `projection` ahead of the axle.
pub struct GoToSlot {
    /// 1/s.
    pub gain: f64,
    /// m.
    pub projection: f64,
}

impl FormationMethod for GoToSlot {
    fn name(&self) -> &'static str {
        "go-to-slot"
    }

    fn summary(&self) -> &'static str {
        "each follower's control point goes straight at its slot, with the leader's velocity fed forward"
    }

    fn drive(&self, view: &FollowerView<'_>) -> Drive {
        let ahead = view.pose.heading() * self.projection;
        let slot = view.slot + view.leader.heading() * self.projection;
        let feed_forward = view.leader.heading() * view.leader_command.0;
        Drive::Velocity {
            velocity: (slot - (view.pose.pos() + ahead)) * self.gain + feed_forward,
            projection: self.projection,
        }
    }
}

/// Registers [`GoToSlot`] once for this process (a second call finds it registered).
pub fn register() {
    if method::find("go-to-slot").is_none() {
        method::register(Arc::new(GoToSlot {
            gain: 1.0,
            projection: 0.1,
        }))
        .expect("the name is free");
    }
}

#[allow(dead_code)]
fn main() {
    register();
    let name = std::env::args().nth(1).unwrap_or_else(|| "paper-fig11".to_owned());
    let base = match Scenario::load(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    for m in method::all() {
        let mut s = base.clone();
        s.formation.method = m.name().to_owned();
        let mut w = World::new(s).expect("a registered method validates");
        w.run_to_end();
        let sum = vrcsim::sim::telemetry::Summary::of(&w, 0.0);
        println!(
            "{:12} stop {:12} elapsed {:>7} s  collisions {}  closest {:.3} m  followers' path {:.1} m",
            m.name(),
            sum.stop_reason,
            sum.elapsed_s.map_or("-".to_owned(), |t| format!("{t:.1}")),
            sum.collisions_robot_robot + sum.collisions_robot_obstacle,
            sum.min_separation_m.unwrap_or(f64::INFINITY),
            sum.follower_path_length_m.iter().sum::<f64>(),
        );
    }
}
