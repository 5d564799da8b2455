//! What `vrcsim bench` and `benches/sim.rs` measure: the benchmark maps ([`crate::sim::generated`]:
//! `swarm-N` for each of [`SCALES`] and `formation-100`), the image map [`MAP_SCENARIO`], and the
//! timing of [`World::step`] over them and of loading the map, and the leader's planner on the
//! generated maze [`PLAN_MAZE`] ([`time_plan`]). Timing lives here, outside [`crate::sim`], which
//! never sees a clock.

use crate::sim::DVec2;
use crate::sim::obstacle_set::ObstacleSet;
use crate::sim::planner::{self, Request};
use crate::sim::route;
use crate::sim::scenario::Scenario;
use crate::sim::{ScenarioError, World};
use serde::Serialize;
use std::time::{Duration, Instant};

pub use crate::sim::generated::{OBSTACLES, swarm, wide_formation};

/// Robot counts of the scaling maps `vrcsim bench` runs.
pub const SCALES: [usize; 4] = [10, 100, 1000, 10_000];

/// The built-in whose image map [`write_rough_maze`] roughens: 1000 x 1000 pixels (a 50 m maze).
pub const MAP_SCENARIO: &str = "maze";

/// The file names [`write_rough_maze`] writes.
pub const ROUGH_MAZE: (&str, &str) = ("rough-maze.toml", "rough-maze.png");

/// Writes into `dir` the built-in maze with walls as a scanned map has them, and a scenario on it
/// ([`ROUGH_MAZE`]); returns the scenario's path. Each free pixel beside a wall is occupied with
/// probability 1/2 (a fixed seed), so the walls' edges are ragged by a pixel (5 cm) and their pixels
/// make thousands of rectangles (the clean maze makes 61), while the corridors stay as wide.
pub fn write_rough_maze(dir: &std::path::Path) -> Result<std::path::PathBuf, String> {
    use rand::{Rng, SeedableRng};
    let base = Scenario::load(MAP_SCENARIO).map_err(|e| e.to_string())?;
    let m = base.map_image().ok_or("the maze has an image map")?;
    let (w, h) = (m.width, m.height);
    let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(22);
    let mut pixels = vec![255u8; w * h];
    for row in 0..h {
        for col in 0..w {
            let beside = |dc: isize, dr: isize| {
                let (c, r) = (col as isize + dc, row as isize + dr);
                c >= 0 && r >= 0 && (c as usize) < w && (r as usize) < h && m.is_occupied(c as usize, r as usize)
            };
            let wall = m.is_occupied(col, row)
                || ((beside(1, 0) || beside(-1, 0) || beside(0, 1) || beside(0, -1)) && rng.random_bool(0.5));
            // Image rows run down from the top; map rows up from the bottom.
            if wall {
                pixels[(h - 1 - row) * w + col] = 0;
            }
        }
    }
    let image = image::GrayImage::from_raw(w as u32, h as u32, pixels).ok_or("one byte per pixel")?;
    let (luma, compression) = (image::ExtendedColorType::L8, crate::atomic::PngCompression::Default);
    crate::atomic::write_png(
        &dir.join(ROUGH_MAZE.1),
        image.as_raw(),
        image.dimensions(),
        luma,
        compression,
    )
    .map_err(|e| e.to_string())?;
    let mut s = base.clone();
    s.name = "rough-maze".to_owned();
    s.map = Some(crate::sim::scenario::MapParams {
        image: Some(ROUGH_MAZE.1.to_owned()),
        resolution: Some(m.params.resolution),
        origin: Some(m.params.origin),
        ..Default::default()
    });
    let path = dir.join(ROUGH_MAZE.0);
    std::fs::write(&path, s.to_toml()).map_err(|e| e.to_string())?;
    Ok(path)
}

/// How long an image map takes to become a World.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MapLoadFigure {
    pub scenario: String,
    /// The image's pixels (width x height).
    pub cells: usize,
    /// The rectangles its occupied pixels became.
    pub rectangles: usize,
    /// Median seconds from the scenario's name to a World: reading and decoding the image, the
    /// rectangles, validation and the obstacle index.
    pub load_seconds: f64,
}

/// Times loading `name` (a scenario with an image map, a name or a path) into a World, `repeats`
/// times; the median.
pub fn time_map_load(name: &str, repeats: usize) -> Result<MapLoadFigure, ScenarioError> {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        let world = World::new(Scenario::load(name)?)?;
        times.push(start.elapsed().as_secs_f64());
        last = Some(world);
    }
    let world = last.expect("at least one repetition");
    let map = world.scenario.map_image();
    Ok(MapLoadFigure {
        scenario: world.scenario.name.clone(),
        cells: map.map_or(0, |m| m.width * m.height),
        rectangles: map.map_or(0, |m| m.rects.len()),
        load_seconds: median(&mut times),
    })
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

/// The maze the planner is timed on: `maze-20`, 50 x 50 m.
pub const PLAN_MAZE: &str = "maze-20";

/// The planner's speed on one scenario's first goal team.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PlanFigure {
    pub scenario: String,
    /// The planning area's width and height, m.
    pub area_m: [f64; 2],
    /// Cells of its planning grid.
    pub cells: usize,
    /// Median wall time of one plan, from the obstacles to the rounded path, ms.
    pub milliseconds: f64,
    /// The planned path's length, m, and its corners.
    pub path_m: f64,
    pub corners: usize,
}

/// What the planner is asked for `scenario`'s first team with a `goal`, from its leader's start, and
/// the obstacles it plans on; `None` where no team has a goal.
pub fn plan_request(scenario: &Scenario) -> Option<(ObstacleSet, Request)> {
    let team = scenario.teams.iter().find(|t| t.goal.is_some())?;
    let start = DVec2::new(team.leader[0], team.leader[1]);
    let goal = DVec2::from(team.goal.expect("found by its goal"));
    let req = route::request(scenario, team.followers.len(), start, goal);
    Some((ObstacleSet::new(&scenario.obstacles), req))
}

/// Times the planner on [`plan_request`]`(scenario)`: `repeats` plans, the median reported. `None`
/// where no team has a goal.
pub fn time_plan(scenario: &Scenario, repeats: usize) -> Result<Option<PlanFigure>, ScenarioError> {
    let Some((obstacles, req)) = plan_request(scenario) else {
        return Ok(None);
    };
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let begin = Instant::now();
        let plan = planner::plan(&obstacles, &req).map_err(|e| ScenarioError::Invalid {
            source_name: scenario.name.clone(),
            field: "teams.goal".to_owned(),
            message: e.to_string(),
        })?;
        let path = plan.path();
        times.push(begin.elapsed().as_secs_f64() * 1e3);
        last = Some((plan, path));
    }
    let (plan, path) = last.expect("at least one plan");
    let span = req.max - req.min;
    Ok(Some(PlanFigure {
        scenario: scenario.name.clone(),
        area_m: [span.x, span.y],
        cells: planner::grid::ClearanceGrid::cells(req.min, req.max, req.resolution) as usize,
        milliseconds: median(&mut times),
        path_m: path.length(),
        corners: plan.waypoints.len().saturating_sub(1),
    }))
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
    fn the_rough_maze_has_thousands_of_rectangles_and_runs_clean() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let path = write_rough_maze(dir.path()).expect("written");
        let s = Scenario::load(path.to_str().expect("UTF-8")).expect("it loads");
        let rects = s.map_image().expect("an image map").rects.len();
        assert!(rects > 2000, "{rects} rectangles");
        let mut w = World::new(s).expect("it builds");
        w.run_to_end();
        assert!(w.elapsed().is_some(), "the goal is not reached: {:?}", w.stop);
        assert_eq!(w.stats.collisions_robot_obstacle + w.stats.collisions_robot_robot, 0);
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
