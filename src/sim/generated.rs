//! Scenarios made by code rather than read from TOML: the benchmark and stress-test maps. Any command
//! that takes a scenario name takes theirs (`vrcsim app --scenario swarm-1000`); [`by_name`] resolves
//! them after the built-in TOML files, so `swarm-8` stays the hand-made built-in.
//!
//! - `swarm-N` (N = 3 to [`MAX_ROBOTS`]): N robots in teams of a leader and two followers (the last
//!   team takes the one or two left over) in lanes 5 m apart, teams 8 m apart along a lane, each driving
//!   straight along its lane for 10 km with the paper's dynamic controller and odometry noise on, among
//!   [`OBSTACLES`] round obstacles between the lanes. The map grows with the robot count so the
//!   density, and with it the work per robot, stays the same.
//! - `formation-100`: one leader with 100 followers on a 101-gon (a = 8 m, optimal switching) among
//!   [`OBSTACLES`] obstacles.
//!
//! Both start from `paper-fig11`'s gains, robot and noise.

use super::formation;
use super::scenario::{MAX_ROBOTS, MapParams, Obstacle, Scenario, Switching, Team};
use super::{DVec2, ScenarioError};

/// The generated scenario called `name`, if there is one (`None` for any other name).
pub fn by_name(name: &str) -> Option<Result<Scenario, ScenarioError>> {
    if name == "formation-100" {
        return Some(wide_formation());
    }
    let n: usize = name.strip_prefix("swarm-")?.parse().ok()?;
    (3..=MAX_ROBOTS).contains(&n).then(|| swarm(n))
}

/// One line per generated family, for `vrcsim scenarios`.
pub const FAMILIES: &[(&str, &str)] = &[
    (
        "swarm-N",
        "N = 3 to 10000 robots in teams of three driving lanes among 50 obstacles (e.g. swarm-1000)",
    ),
    (
        "formation-100",
        "one leader with 100 followers on a 101-gon among 50 obstacles",
    ),
];

/// Obstacles on every scaling map.
pub const OBSTACLES: usize = 50;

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
    frame_start(&mut s);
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
    frame_start(&mut s);
    s.validate(&s.name.clone())?;
    Ok(s)
}

/// Sets the drawn map (`scenario.map`, which only the view uses) to the robots' start and the obstacles
/// near it, 3 m around and 20 m ahead, rather than the bounding box of 10 km paths, in which every robot
/// would be a speck. The view can still be panned along.
fn frame_start(s: &mut Scenario) {
    let starts = s
        .teams
        .iter()
        .flat_map(|t| std::iter::once(&t.leader).chain(&t.followers));
    let (mut min, mut max) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
    for p in starts {
        min = min.min(DVec2::new(p[0], p[1]));
        max = max.max(DVec2::new(p[0], p[1]));
    }
    max.x += 20.0;
    for o in &s.obstacles {
        if let Obstacle::Circle { center, .. } = o
            && center[0] <= max.x
        {
            min = min.min(DVec2::from(*center));
            max = max.max(DVec2::from(*center));
        }
    }
    s.map = Some(MapParams::rect((min - 3.0).to_array(), (max + 3.0).to_array()));
}

fn base(name: &str, description: &str) -> Result<Scenario, ScenarioError> {
    let (mut s, _) = Scenario::builtin("paper-fig11").expect("paper-fig11 is a built-in")?;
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
