//! The leader's planner (`sim::planner`): paths through mazes that keep the inflated footprint clear
//! of every wall and end at the goal, the preference for passages the formation fits at full size,
//! replanning when the map changes, and clear errors for goals no path reaches.

use std::process::Command;
use vrcsim::sim::generated::{MAZE_CELL, MAZE_WALL, maze_walls};
use vrcsim::sim::obstacle_set::ObstacleSet;
use vrcsim::sim::planner::{self, Footprint, Passage, PlanError, Request};
use vrcsim::sim::scenario::{Obstacle, Scenario};
use vrcsim::sim::{DVec2, StopReason, TeamMode, World};

/// The smallest distance from the path's points (sampled every 1 cm) to any obstacle, m.
fn closest_approach(path: &vrcsim::sim::leader::Path, obstacles: &ObstacleSet) -> f64 {
    let n = (path.length() / 0.01).ceil() as usize;
    (0..=n)
        .map(|k| path.point_at(k as f64 * 0.01))
        .map(|p| obstacles.nearest(p).map_or(f64::INFINITY, |(_, d)| d))
        .fold(f64::INFINITY, f64::min)
}

/// The default triangle's footprint (`paper-fig11`'s robot, margin and size).
fn triangle() -> Footprint {
    let s = Scenario::load("paper-fig11").unwrap();
    let e = 3f64.sqrt() / 2.0;
    let body = s.robot.radius + s.formation.margin;
    let floor = s.formation.a_min.max(vrcsim::sim::formation::a_no_overlap(
        2,
        s.robot.radius,
        s.formation.margin,
    ));
    Footprint::of(s.formation.a, floor, e, body, true)
}

fn request(start: DVec2, goal: DVec2, min: DVec2, max: DVec2) -> Request {
    Request {
        start,
        goal,
        min,
        max,
        resolution: 0.1,
        footprint: triangle(),
        shrink_cost: 4.0,
        column_cost: 16.0,
        corner_radius: 1.0,
    }
}

#[test]
fn a_maze_plan_keeps_the_inflated_footprint_clear_and_reaches_the_goal() {
    let w = World::new(Scenario::load("maze-20").unwrap()).unwrap();
    let t = &w.teams[0];
    let plan = t.plan.as_ref().expect("a goal team has a plan");
    let goal = t.goal.unwrap();
    assert_eq!(t.path.end(), goal);
    assert_eq!(t.path.point_at(0.0), w.robots[t.leader].pose.pos());
    // The footprint of the narrowest passage on the way (the corridors fit the triangle at full
    // size only near their middle) stays clear along the whole rounded path the leader follows.
    let need = w.scenario.robot.radius + w.scenario.formation.margin;
    let closest = closest_approach(&t.path, &w.obstacles);
    assert!(closest >= need, "closest approach {closest} m < {need} m");
    let fp = vrcsim::sim::planner::Footprint::of(1.0, 0.2, 3f64.sqrt() / 2.0, need, true);
    assert!(
        closest >= fp.clearance(plan.narrowest) - 1e-3,
        "{closest} for {:?}",
        plan.narrowest
    );
    // A maze is no straight line, and the shortcuts leave corners, not a staircase of cells.
    let straight = w.robots[t.leader].pose.pos().distance(goal);
    assert!(t.path.length() > 1.5 * straight, "{} vs {straight}", t.path.length());
    // About a corner a metre: long segments down the corridors, short ones round the walls' ends.
    let corners = plan.waypoints.len() as f64;
    assert!(
        corners < t.path.length() / 0.5,
        "{corners} corners on {} m",
        t.path.length()
    );
}

#[test]
fn plans_through_mazes_of_other_seeds_are_clear_too() {
    for seed in [1, 2, 3, 4] {
        let n = 12;
        let side = n as f64 * MAZE_CELL;
        let obstacles = ObstacleSet::new(&maze_walls(n, MAZE_CELL, MAZE_WALL, seed));
        let start = DVec2::splat(MAZE_CELL);
        let goal = DVec2::splat(side - MAZE_CELL);
        let req = request(start, goal, DVec2::splat(-1.0), DVec2::splat(side + 1.0));
        let plan = planner::plan(&obstacles, &req).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let path = plan.path();
        assert!(path.end().distance(goal) < 1e-12, "seed {seed}");
        let closest = closest_approach(&path, &obstacles);
        let need = req.footprint.clearance(plan.narrowest);
        assert!(closest >= need - 1e-3, "seed {seed}: {closest} < {need}");
        // The walls are closed: no point of the path is outside the maze.
        let inside = |p: DVec2| p.x > 0.0 && p.y > 0.0 && p.x < side && p.y < side;
        assert!(path.points.iter().all(|&p| inside(p)), "seed {seed}");
    }
}

#[test]
fn the_plan_prefers_full_size_passages_and_detours_for_them() {
    let w = World::new(Scenario::load("planner-maze").unwrap()).unwrap();
    let plan = w.teams[0].plan.clone().unwrap();
    assert_eq!(plan.narrowest, Passage::Full, "{plan:?}");
    // Through wall A's top opening (y > 7.4) and wall B's bottom one (y < 2.6).
    let crossing = |x: f64| {
        let p = &w.teams[0].path;
        let k = (0..=10_000).map(|k| p.point_at(p.length() * f64::from(k) / 1e4));
        k.min_by(|a, b| (a.x - x).abs().total_cmp(&(b.x - x).abs())).unwrap()
    };
    assert!(crossing(5.0).y > 7.4, "{}", crossing(5.0));
    assert!(crossing(11.0).y < 2.6, "{}", crossing(11.0));
    // With every passage costing the same the plan goes straight through both gaps, in a column.
    let mut s = Scenario::load("planner-maze").unwrap();
    s.planner.shrink_cost = 1.0;
    s.planner.column_cost = 1.0;
    let direct = World::new(s).unwrap();
    let dplan = direct.teams[0].plan.clone().unwrap();
    assert_eq!(dplan.narrowest, Passage::Column);
    assert!(direct.teams[0].path.length() < w.teams[0].path.length() - 3.0);
    // Without the column the gap at wall A is closed to it, and the shrunk gap at wall B open.
    let mut s = Scenario::load("planner-maze").unwrap();
    s.planner.shrink_cost = 1.0;
    s.planner.column_cost = 1.0;
    s.formation.column_fallback = false;
    let no_column = World::new(s).unwrap();
    assert_eq!(no_column.teams[0].plan.as_ref().unwrap().narrowest, Passage::Shrunk);
}

#[test]
fn the_run_on_the_planned_path_reaches_the_goal_at_full_size() {
    let mut w = World::new(Scenario::load("planner-maze").unwrap()).unwrap();
    w.run_to_end();
    assert_eq!(w.stop, Some(StopReason::GoalReached));
    assert_eq!(w.stats.collisions_robot_obstacle + w.stats.collisions_robot_robot, 0);
    assert!(w.stats.a_min_reached > 0.99, "{}", w.stats.a_min_reached);
}

/// Wall A of `planner-maze` (obstacles 4 and 5) with its upper piece moved to span `y0..y1`.
fn wall_a_top(y0: f64, y1: f64) -> Obstacle {
    Obstacle::polygon(vec![[4.9, y0], [5.1, y0], [5.1, y1], [4.9, y1]])
}

#[test]
fn a_dragged_obstacle_replans_and_one_that_closes_the_way_blocks_with_the_reason() {
    let mut w = World::new(Scenario::load("planner-maze").unwrap()).unwrap();
    for _ in 0..100 {
        w.step();
    }
    let before = w.teams[0].plan.clone().unwrap();
    let generation = w.map_generation();
    // Close the top opening: the plan now takes wall A's other gaps.
    w.set_obstacle(5, wall_a_top(5.4, 10.0)).unwrap();
    assert_eq!(w.map_generation(), generation + 1);
    let after = w.teams[0].plan.clone().unwrap();
    assert_ne!(before, after);
    assert!(
        after.start.distance(w.robots[0].estimate.pos()) < 1e-9,
        "replanned from the leader"
    );
    let obstacles = w.obstacles.clone();
    assert!(closest_approach(&w.teams[0].path, &obstacles) >= 0.2);
    // Close wall A altogether: no way is left, the leader stops, the run ends blocked and says why.
    w.set_obstacle(5, wall_a_top(4.5, 10.0)).unwrap();
    assert!(w.teams[0].plan.is_none());
    let TeamMode::Blocked(why) = &w.teams[0].mode else {
        panic!("{:?}", w.teams[0].mode)
    };
    assert!(
        why.contains("no passage") && why.contains("goal (14.00, 5.00)"),
        "{why}"
    );
    for _ in 0..2000 {
        w.step();
    }
    let Some(StopReason::Blocked(why)) = &w.stop else {
        panic!("{:?}", w.stop)
    };
    assert!(why.contains("replanning: no passage"), "{why}");
    // Open it again: the team goes on, and gets there.
    w.set_obstacle(5, wall_a_top(5.4, 7.4)).unwrap();
    assert!(w.stop.is_none() && !w.teams[0].mode.is_blocked());
    assert!(w.teams[0].arrived_at.is_none(), "stopped short is not arrived");
    w.run_to_end();
    assert_eq!(w.stop, Some(StopReason::GoalReached));
    let leader = w.robots[w.teams[0].leader].pose.pos();
    assert!(
        leader.distance(DVec2::new(14.0, 5.0)) < 0.3,
        "the leader is at {leader}"
    );
}

#[test]
fn a_moved_goal_is_replanned_and_an_unreachable_one_refused() {
    let mut w = World::new(Scenario::load("planner-maze").unwrap()).unwrap();
    w.set_goal(0, DVec2::new(8.0, 2.0)).unwrap();
    assert_eq!(w.teams[0].path.end(), DVec2::new(8.0, 2.0));
    assert_eq!(w.scenario.teams[0].goal, Some([8.0, 2.0]));
    let e = w.set_goal(0, DVec2::new(5.0, 2.0)).unwrap_err().to_string();
    assert!(e.contains("teams[0].goal") && e.contains("inside obstacles[4]"), "{e}");
    assert_eq!(w.teams[0].path.end(), DVec2::new(8.0, 2.0), "the World is as it was");
}

/// `planner-maze` with `edit` applied, as World::new takes it: the error's text.
fn refused(edit: impl FnOnce(&mut Scenario)) -> String {
    let mut s = Scenario::load("planner-maze").unwrap();
    edit(&mut s);
    match World::new(s) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_goals_are_refused_with_what_is_wrong_and_how_to_fix_it() {
    let e = refused(|s| s.teams[0].goal = Some([5.0, 2.0]));
    assert!(
        e.contains("`teams[0].goal`") && e.contains("inside obstacles[4]") && e.contains("move the goal"),
        "{e}"
    );
    let e = refused(|s| s.teams[0].goal = Some([5.25, 2.0]));
    assert!(e.contains("too close to obstacles[4]"), "{e}");
    let e = refused(|s| s.teams[0].goal = Some([30.0, 5.0]));
    assert!(e.contains("outside the map") && e.contains("widen [map]"), "{e}");
    let e = refused(|s| s.teams[0].path = vec![[3.0, 3.0]]);
    assert!(e.contains("`teams[0]`") && e.contains("both `path` and `goal`"), "{e}");
    let e = refused(|s| s.teams[0].goal = None);
    assert!(e.contains("`teams[0].path`") && e.contains("goal = [x, y]"), "{e}");
    // Wall A closed: no passage at all.
    let e = refused(|s| s.obstacles[5] = wall_a_top(4.5, 10.0));
    assert!(
        e.contains("`teams[0].goal`") && e.contains("no passage 0.400 m wide"),
        "{e}"
    );
    // Only the column gap open and the column off.
    let e = refused(|s| {
        s.obstacles[5] = wall_a_top(5.4, 10.0);
        s.formation.column_fallback = false;
        s.obstacles[6] = Obstacle::polygon(vec![[10.9, 0.0], [11.1, 0.0], [11.1, 4.2], [10.9, 4.2]]);
        s.obstacles[7] = Obstacle::polygon(vec![[10.9, 4.5], [11.1, 4.5], [11.1, 10.0], [10.9, 10.0]]);
    });
    assert!(e.contains("column_fallback on"), "{e}");
}

#[test]
fn an_oversized_planning_grid_is_refused() {
    let mut s = Scenario::load("planner-maze").unwrap();
    s.map = Some(vrcsim::sim::scenario::MapParams::rect([-500.0, -500.0], [500.0, 500.0]));
    let e = World::new(s).err().expect("refused").to_string();
    assert!(e.contains("planner.resolution") && e.contains("cells"), "{e}");
    let req = request(DVec2::ZERO, DVec2::ONE, DVec2::splat(-500.0), DVec2::splat(500.0));
    assert!(matches!(
        planner::plan(&ObstacleSet::default(), &req),
        Err(PlanError::TooLarge { .. })
    ));
}

#[test]
fn the_command_line_exits_2_on_an_unreachable_goal() {
    let mut s = Scenario::load("planner-maze").unwrap();
    s.obstacles[5] = wall_a_top(4.5, 10.0);
    let dir = std::env::temp_dir().join(format!("vrcsim-planner-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("closed.toml");
    std::fs::write(&file, s.to_toml()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args(["run", "--scenario", file.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("teams[0].goal") && err.contains("no passage"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
