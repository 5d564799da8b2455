//! The planning stage for teams that give a `goal` instead of a `path` (`planner`): each such
//! leader's path is planned when the World is built, and again from where the leader is whenever the
//! map has changed since (`World::map_generation`, which every change of the obstacles advances
//! through `World::map_changed`: a dragged obstacle now, moving obstacles when they come) or its goal
//! or the parameters the plan depends on change.

use super::planner::{self, Footprint, Plan, PlanError, Request};
use super::scenario::{Obstacle, Scenario, ScenarioError};
use super::{DVec2, StopReason, TeamMode, World, formation};

/// The clearances team `ti`'s formation needs of its leader's position (`planner::Footprint`).
pub fn footprint(s: &Scenario, followers: usize) -> Footprint {
    let f = &s.formation;
    let (left, right) = formation::lateral_extent(followers);
    let a_floor = f
        .a_min
        .max(formation::a_no_overlap(followers, s.robot.radius, f.margin));
    Footprint::of(
        f.a,
        a_floor,
        left.max(right),
        s.robot.radius + f.margin,
        f.column_fallback,
    )
}

/// The area a plan stays in: the scenario's `[map]`, or the box around every start, path point, goal
/// and obstacle, with room for the widest formation to go round the outside.
pub fn planning_area(s: &Scenario) -> (DVec2, DVec2) {
    if let Some((min, max)) = s.map.as_ref().and_then(|m| m.bounds()) {
        return (DVec2::from(min), DVec2::from(max));
    }
    let mut lo = DVec2::INFINITY;
    let mut hi = DVec2::NEG_INFINITY;
    let mut add = |p: DVec2| {
        lo = lo.min(p);
        hi = hi.max(p);
    };
    for t in &s.teams {
        add(DVec2::new(t.leader[0], t.leader[1]));
        t.followers.iter().for_each(|p| add(DVec2::new(p[0], p[1])));
        t.path.iter().chain(&t.goal).for_each(|p| add(DVec2::from(*p)));
    }
    for o in &s.obstacles {
        match o {
            Obstacle::Polygon { points, .. } => points.iter().for_each(|p| add(DVec2::from(*p))),
            Obstacle::Circle { center, radius, .. } => {
                add(DVec2::from(*center) - *radius);
                add(DVec2::from(*center) + *radius);
            }
        }
    }
    let widest = s
        .teams
        .iter()
        .map(|t| footprint(s, t.followers.len()).full)
        .fold(0.0, f64::max);
    let pad = 2.0 * widest + 1.0;
    (lo - pad, hi + pad)
}

/// The plan request for a leader at `start` of a team of `followers` going to `goal`.
pub fn request(s: &Scenario, followers: usize, start: DVec2, goal: DVec2) -> Request {
    let (min, max) = planning_area(s);
    Request {
        start,
        goal,
        min,
        max,
        resolution: s.planner.resolution,
        footprint: footprint(s, followers),
        shrink_cost: s.planner.shrink_cost,
        column_cost: s.planner.column_cost,
        corner_radius: s.leader.corner_radius,
    }
}

/// How long a goal team's leader waits for a moving obstacle before it plans round it, s.
pub const REPLAN_AFTER_WAIT: f64 = 5.0;

impl World {
    /// How many times the obstacles have changed since the World was built: a team's plan is made
    /// again from where its leader is once this has moved past the one it was made on.
    pub fn map_generation(&self) -> u64 {
        self.map_generation
    }

    /// Plans every goal team's path from its leader's start (the World being built); the first team
    /// whose goal no path reaches is an error naming its `goal`.
    pub(super) fn plan_at_start(&mut self, source: &str) -> Result<(), ScenarioError> {
        for ti in self.goal_teams() {
            let start = self.robots[self.teams[ti].leader].pose.pos();
            self.plan_team(ti, start).map_err(|e| ScenarioError::Invalid {
                source_name: source.to_owned(),
                field: format!("teams[{ti}].goal"),
                message: e.to_string(),
            })?;
        }
        self.routes_generation = self.map_generation;
        Ok(())
    }

    /// Replans every goal team from where its leader sees itself, if the map has changed since the
    /// last plans; a team no path takes to its goal any more stops where it is, blocked, with the
    /// reason.
    pub(super) fn replan_if_map_changed(&mut self) {
        if self.routes_generation == self.map_generation {
            return;
        }
        self.replan_goal_teams();
    }

    /// Replans every goal team from where its leader is ([`Self::replan_from_here`]).
    pub(super) fn replan_goal_teams(&mut self) {
        self.routes_generation = self.map_generation;
        for ti in self.goal_teams() {
            self.replan_from_here(ti);
        }
    }

    /// The indices of the teams that plan their paths.
    fn goal_teams(&self) -> Vec<usize> {
        (0..self.teams.len())
            .filter(|&ti| self.teams[ti].goal.is_some())
            .collect()
    }

    /// Replans goal team `ti` from where its leader sees itself now (its goal, the map or the
    /// planner's inputs changed); see [`Self::replan_if_map_changed`] for a plan that fails.
    pub(super) fn replan_from_here(&mut self, ti: usize) {
        let here = self.seen_pose(self.teams[ti].leader).pos();
        match self.plan_team(ti, here) {
            Ok(()) => {
                let t = &mut self.teams[ti];
                // A leader that stopped short (a map that blocked it ended its path where it stood)
                // has not arrived.
                if t.path.length() > self.scenario.leader.goal_tolerance {
                    t.arrived_at = None;
                }
                self.unblock(ti);
            }
            Err(e) => {
                let t = &mut self.teams[ti];
                t.plan = None;
                t.path = super::leader::Path::new(here, &[]);
                t.reset_progress(self.time);
                t.mode = TeamMode::Blocked(format!("replanning: {e}"));
            }
        }
    }

    /// A goal team that has a path again goes on where the old map or goal had blocked it, and a
    /// run its block had ended runs on: sizing blocks it again if a gap still does.
    pub(super) fn unblock(&mut self, ti: usize) {
        let t = &mut self.teams[ti];
        if t.mode.is_blocked() {
            t.mode = TeamMode::Formation;
            // Only a stop this team's block made (`check_stop` names the team first).
            let own = format!("{}: ", t.name);
            if matches!(&self.stop, Some(StopReason::Blocked(why)) if why.starts_with(&own)) {
                self.stop = None;
                self.settle_since = None;
            }
        }
    }

    /// Plans team `ti`'s path from `start` to its goal and gives it to the leader (its progress
    /// along the path starting again at 0).
    fn plan_team(&mut self, ti: usize, start: DVec2) -> Result<(), PlanError> {
        let t = &self.teams[ti];
        let goal = t.goal.expect("only goal teams are planned");
        let req = request(&self.scenario, t.followers.len(), start, goal);
        let plan = planner::plan(&self.obstacles, &req)?;
        self.install_plan(ti, plan);
        Ok(())
    }

    /// The step's check for goal teams held by a moving obstacle (docs/METHOD.md §4.5): a leader
    /// that has waited for one for [`REPLAN_AFTER_WAIT`] s replans, once per wait, with the moving
    /// obstacles counted where they stand now; where no path gets round them it keeps its path and
    /// waits on.
    pub(super) fn replan_round_waits(&mut self) {
        for ti in self.goal_teams() {
            let t = &mut self.teams[ti];
            if t.moving.wait_at.is_none() {
                t.waiting_since = None;
                t.replanned_in_wait = false;
                continue;
            }
            let since = *t.waiting_since.get_or_insert(self.time);
            if self.time - since < REPLAN_AFTER_WAIT || t.replanned_in_wait {
                continue;
            }
            t.replanned_in_wait = true;
            let (goal, followers, leader) = (t.goal.expect("a goal team"), t.followers.len(), t.leader);
            let here = self.seen_pose(leader).pos();
            let req = request(&self.scenario, followers, here, goal);
            if let Ok(plan) = planner::plan(&self.obstacles.frozen(), &req) {
                self.install_plan(ti, plan);
            }
        }
    }

    /// Gives goal team `ti` the path of `plan` (its progress along the path starting again at 0).
    pub(super) fn install_plan(&mut self, ti: usize, plan: Plan) {
        let t = &mut self.teams[ti];
        t.path = plan.path();
        t.plan = Some(plan);
        t.reset_progress(self.time);
    }
}

impl super::Team {
    /// A new path from its start: the carrot and projection at 0, the progress monitor restarted,
    /// and what was measured or planned along the old path dropped.
    fn reset_progress(&mut self, now: f64) {
        self.s_carrot = 0.0;
        self.s_projection = 0.0;
        self.progress_s = 0.0;
        self.progress_at = now;
        self.forget_stations();
        self.assignment.forget_plan();
    }
}
