//! What `vrcsim bench` and `benches/sim.rs` measure: the benchmark maps and the timing of
//! [`World::step`] over them. Timing lives here, outside [`crate::sim`], which never sees a clock.
//!
//! The scaling maps put `robots` robots on one map with [`OBSTACLES`] round obstacles: teams of a leader
//! and two followers (the last team takes the one or two left over) in lanes 5 m apart, teams 8 m apart
//! along a lane, each driving straight along its lane with the paper's dynamic controller and odometry
//! noise on; the obstacles stand between the lanes. The map grows with the robot count so the density,
//! and with it the work per robot, stays the same: a spatial index keeps the cost per robot-step flat.
//! [`wide_formation`] is one leader with 100 followers on a 101-gon (a = 8 m, optimal switching).

use crate::sim::formation;
use crate::sim::scenario::{Obstacle, Scenario, Switching, Team};
use crate::sim::{ScenarioError, World};
use glam::DVec2;
use serde::Serialize;
use std::time::{Duration, Instant};

/// Obstacles on every scaling map.
pub const OBSTACLES: usize = 50;
/// Robot counts of the scaling maps `vrcsim bench` runs.
pub const SCALES: [usize; 4] = [10, 100, 1000, 10_000];

const LANE_SPACING: f64 = 5.0;
const TEAM_SPACING: f64 = 8.0;

/// A scenario of `robots` robots (at least 3) in teams of three on one map with [`OBSTACLES`] obstacles.
pub fn swarm(robots: usize) -> Result<Scenario, ScenarioError> {
    let teams = (robots / 3).max(1);
    let lanes = (teams as f64).sqrt().ceil() as usize;
    let per_lane = teams.div_ceil(lanes);
    let mut s = base(
        &format!("swarm-{robots}"),
        "bench: teams of three in lanes among 50 obstacles",
    )?;
    let a = s.formation.a;
    for t in 0..teams {
        let (lane, slot) = (t / per_lane, t % per_lane);
        let leader = DVec2::new(slot as f64 * TEAM_SPACING, lane as f64 * LANE_SPACING);
        let followers = if t + 1 == teams {
            robots - 3 * (teams - 1) - 1
        } else {
            2
        };
        s.teams.push(team(leader, a, followers, 10_000.0));
    }
    let width = per_lane as f64 * TEAM_SPACING;
    let per_gap = OBSTACLES.div_ceil(lanes);
    for k in 0..OBSTACLES {
        let (gap, along) = (k % lanes, k / lanes);
        s.obstacles.push(Obstacle::Circle {
            center: [
                (along as f64 + 0.5) * width / per_gap as f64,
                (gap as f64 + 0.5) * LANE_SPACING,
            ],
            radius: 0.4,
        });
    }
    s.validate(&s.name.clone())?;
    Ok(s)
}

/// One leader with 100 followers on a 101-gon (a = 8 m, optimal switching) among [`OBSTACLES`] obstacles.
pub fn wide_formation() -> Result<Scenario, ScenarioError> {
    let mut s = base("formation-100", "bench: one formation of 100 followers")?;
    s.formation.a = 8.0;
    s.formation.a_min = 7.0;
    s.formation.switching = Switching::Optimal;
    s.teams.push(team(DVec2::ZERO, s.formation.a, 100, 10_000.0));
    for k in 0..OBSTACLES {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        s.obstacles.push(Obstacle::Circle {
            center: [(k / 2) as f64 * 6.0, side * 20.0],
            radius: 0.4,
        });
    }
    s.validate(&s.name.clone())?;
    Ok(s)
}

fn base(name: &str, description: &str) -> Result<Scenario, ScenarioError> {
    let mut s = Scenario::load("paper-fig11")?;
    s.name = name.to_owned();
    s.description = description.to_owned();
    s.duration = 1e6;
    s.map = None;
    s.teams.clear();
    s.obstacles.clear();
    Ok(s)
}

/// A team whose leader starts at `leader` heading +x, followers on their slots, driving `length` m.
fn team(leader: DVec2, a: f64, followers: usize, length: f64) -> Team {
    Team {
        name: String::new(),
        leader: [leader.x, leader.y, 0.0],
        followers: (1..=followers)
            .map(|k| {
                let p = formation::slot(leader, 0.0, a, k, followers);
                [p.x, p.y, 0.0]
            })
            .collect(),
        path: vec![[leader.x + length, leader.y]],
    }
}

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
