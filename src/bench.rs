//! What `vrcsim bench` and `benches/sim.rs` measure: the benchmark maps ([`crate::sim::generated`]:
//! `swarm-N` for each of [`SCALES`] and `formation-100`) and the timing of [`World::step`] over them.
//! Timing lives here, outside [`crate::sim`], which never sees a clock.

use crate::sim::scenario::Scenario;
use crate::sim::{ScenarioError, World};
use serde::Serialize;
use std::time::{Duration, Instant};

pub use crate::sim::generated::{OBSTACLES, swarm, wide_formation};

/// Robot counts of the scaling maps `vrcsim bench` runs.
pub const SCALES: [usize; 4] = [10, 100, 1000, 10_000];

/// Simulation speed on one scenario.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SimFigure {
    pub scenario: String,
    pub robots: usize,
    /// Median over the repetitions.
    pub steps_per_second: f64,
    pub ns_per_robot_step: f64,
}

/// Times [`World::step`] on `scenario`: `repeats` timed runs of at least `min_time` each (restarting the
/// run when it ends), reported as the median. The world is built outside the timing.
pub fn time_steps(scenario: &Scenario, min_time: Duration, repeats: usize) -> Result<SimFigure, ScenarioError> {
    let fresh = World::new(scenario.clone())?;
    let robots = fresh.robots.len();
    let mut rates = Vec::with_capacity(repeats);
    let mut world = fresh.clone();
    for _ in 0..repeats.max(1) {
        let (mut steps, mut elapsed) = (0u64, Duration::ZERO);
        while elapsed < min_time || steps < 10 {
            if world.finished() {
                world = fresh.clone();
            }
            let start = Instant::now();
            let mut batch = 0;
            while batch < 64 && !world.finished() {
                world.step();
                batch += 1;
            }
            elapsed += start.elapsed();
            steps += batch;
        }
        rates.push(steps as f64 / elapsed.as_secs_f64());
    }
    let steps_per_second = median(&mut rates);
    Ok(SimFigure {
        scenario: scenario.name.clone(),
        robots,
        steps_per_second,
        ns_per_robot_step: 1e9 / (steps_per_second * robots as f64),
    })
}

/// The median of `values` (NaN-free), sorting them.
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_maps_hold_the_asked_robots_and_obstacles_and_run_clean() {
        for n in [10, 100, 1000] {
            let s = swarm(n).expect("valid");
            assert_eq!(s.robot_count(), n);
            assert_eq!(s.obstacles.len(), OBSTACLES);
            let mut w = World::new(s).expect("valid");
            for _ in 0..200 {
                w.step();
            }
            assert!(!w.finished(), "{n}: {:?}", w.stop);
            assert_eq!(w.stats.collisions_robot_robot, 0, "{n}");
            assert_eq!(w.stats.collisions_robot_obstacle, 0, "{n}");
            // Everyone is moving along its lane.
            assert!(w.robots.iter().all(|r| r.pose.x > r.trail[0].x + 0.1), "{n}");
        }
        let s = wide_formation().expect("valid");
        assert_eq!(s.robot_count(), 101);
        let mut w = World::new(s).expect("valid");
        for _ in 0..100 {
            w.step();
        }
        assert_eq!(w.stats.collisions_robot_robot, 0);
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
