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
//! - `maze-N` (N = 2 to [`MAX_MAZE_CELLS`]): an N x N maze of [`MAZE_CELL`] m cells (`maze-20` is
//!   50 x 50 m) with walls [`MAZE_WALL`] m thick, a perfect maze from a seeded depth-first search
//!   with a room of 2 x 2 cells opened at each end; one team starts in the lower-left room with a
//!   `goal` in the upper-right one and plans its way there (`sim::planner`).
//!
//! All start from `paper-fig11`'s gains, robot and noise.

use super::formation;
use super::scenario::{MAX_ROBOTS, MapParams, Obstacle, Scenario, Switching, Team};
use super::{DVec2, ScenarioError};

/// The generated scenario called `name`, if there is one (`None` for any other name).
pub fn by_name(name: &str) -> Option<Result<Scenario, ScenarioError>> {
    if name == "formation-100" {
        return Some(wide_formation());
    }
    if let Some(cells) = name.strip_prefix("maze-") {
        let n: usize = cells.parse().ok()?;
        return (2..=MAX_MAZE_CELLS).contains(&n).then(|| maze(n));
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
    (
        "maze-N",
        "an N x N maze of 2.5 m cells (N = 2 to 80; maze-20 is 50 x 50 m): the leader plans its way to a goal",
    ),
];

/// A maze cell's side, m: a corridor 2.3 m wide between walls, where `paper-fig11`'s triangle fits
/// at full size only near the middle.
pub const MAZE_CELL: f64 = 2.5;
/// A maze wall's thickness, m.
pub const MAZE_WALL: f64 = 0.2;
/// The most cells a side of a generated maze has (200 m).
pub const MAX_MAZE_CELLS: usize = 80;
/// The seed of every generated maze's layout.
const MAZE_SEED: u64 = 22;

/// The walls of an `n` x `n` maze of `cell` m cells with its lower-left corner at the origin: a
/// perfect maze (one way between any two cells) from a depth-first search seeded by `seed`, the 2 x 2
/// cells at each end opened into a room. Each line of walls is one rectangle per unbroken run,
/// `wall` m thick and `wall / 2` longer at each end so that corners close.
pub fn maze_walls(n: usize, cell: f64, wall: f64, seed: u64) -> Vec<Obstacle> {
    use rand::{Rng, SeedableRng};
    // east[y][x]: the wall east of cell (x, y); north[y][x]: the wall north of it.
    let mut east = vec![vec![true; n]; n];
    let mut north = vec![vec![true; n]; n];
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(seed);
    let mut seen = vec![vec![false; n]; n];
    let mut stack = vec![(0usize, 0usize)];
    seen[0][0] = true;
    while let Some(&(x, y)) = stack.last() {
        let mut next = Vec::with_capacity(4);
        if x + 1 < n && !seen[y][x + 1] {
            next.push((x + 1, y));
        }
        if x > 0 && !seen[y][x - 1] {
            next.push((x - 1, y));
        }
        if y + 1 < n && !seen[y + 1][x] {
            next.push((x, y + 1));
        }
        if y > 0 && !seen[y - 1][x] {
            next.push((x, y - 1));
        }
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (nx, ny) = next[rng.random_range(0..next.len())];
        match (nx.cmp(&x), ny.cmp(&y)) {
            (std::cmp::Ordering::Greater, _) => east[y][x] = false,
            (std::cmp::Ordering::Less, _) => east[y][nx] = false,
            (_, std::cmp::Ordering::Greater) => north[y][x] = false,
            _ => north[ny][x] = false,
        }
        seen[ny][nx] = true;
        stack.push((nx, ny));
    }
    // The rooms at both ends.
    for (x, y) in [(0, 0), (n.saturating_sub(2), n.saturating_sub(2))] {
        if x + 1 < n && y + 1 < n {
            east[y][x] = false;
            east[y + 1][x] = false;
            north[y][x] = false;
            north[y][x + 1] = false;
        }
    }
    let rect = |a: DVec2, b: DVec2| {
        let (lo, hi) = (a.min(b) - wall / 2.0, a.max(b) + wall / 2.0);
        Obstacle::polygon(vec![[lo.x, lo.y], [hi.x, lo.y], [hi.x, hi.y], [lo.x, hi.y]])
    };
    let mut walls = Vec::new();
    // Horizontal lines y = k cell (k = 0 the south border, n the north one), then vertical ones.
    for horizontal in [true, false] {
        for k in 0..=n {
            let mut run: Option<usize> = None;
            for i in 0..=n {
                let present = i < n && (k == 0 || k == n || if horizontal { north[k - 1][i] } else { east[i][k - 1] });
                match (present, run) {
                    (true, None) => run = Some(i),
                    (false, Some(from)) => {
                        let (a, b) = if horizontal {
                            (DVec2::new(from as f64, k as f64), DVec2::new(i as f64, k as f64))
                        } else {
                            (DVec2::new(k as f64, from as f64), DVec2::new(k as f64, i as f64))
                        };
                        walls.push(rect(a * cell, b * cell));
                        run = None;
                    }
                    _ => {}
                }
            }
        }
    }
    walls
}

/// `maze-N`: an `n` x `n` maze ([`maze_walls`]) and one team of a leader and two followers planning
/// from the lower-left room to the upper-right one.
pub fn maze(n: usize) -> Result<Scenario, ScenarioError> {
    let mut s = base(
        &format!("maze-{n}"),
        "a generated maze: the leader plans a path to its goal and the formation follows it",
    )?;
    let side = n as f64 * MAZE_CELL;
    s.obstacles = maze_walls(n, MAZE_CELL, MAZE_WALL, MAZE_SEED);
    let room = MAZE_CELL.min(side / 2.0);
    let leader = DVec2::new(room * 1.4, room);
    let mut t = team(leader, s.formation.a, 2, 0.0);
    t.path.clear();
    t.goal = Some([side - room, side - room]);
    s.teams.push(t);
    s.map = Some(MapParams::rect([-1.0, -1.0], [side + 1.0, side + 1.0]));
    // Long enough for the formation to walk every corridor of the maze at the leader's speed.
    s.duration = (n * n) as f64 * MAZE_CELL / s.leader.speed + 120.0;
    s.validate(&s.name.clone())?;
    Ok(s)
}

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
        s.obstacles.push(Obstacle::circle(
            [
                (along as f64 + 0.5) * width / per_gap as f64,
                (gap as f64 + 0.5) * LANE_SPACING,
            ],
            0.4,
        ));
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
        s.obstacles
            .push(Obstacle::circle([(k / 2) as f64 * 6.0, side * 20.0], 0.4));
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
        goal: None,
    }
}
