//! Building a [`World`] from a validated scenario, and the edits the sandbox makes while a run goes
//! on: new tunable values, a dragged obstacle, a moved goal.

use super::control::{KinematicEstimates, TorqueLayer};
use super::dynamics::MassParams;
use super::leader::Path;
use super::obstacle_set::{DistanceProbe, ObstacleSet};
use super::robot::{Geometry, Pose, wrap};
use super::spatial::Grid;
use super::{
    CommandOverride, DVec2, Localization, Robot, Role, Scenario, ScenarioError, Stats, StopReason, TRAIL_INTERVAL,
    Team, TeamMode, World, control, formation, method, obstacle_set, obstacles, scenario, sizing, switching,
};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

/// Mixed into the scenario's seed for the lidar's own noise stream.
const LIDAR_STREAM: u64 = 0x6c69_6461_7200_0001;
use rand_distr::Normal;

/// Steps between two absolute fixes of `fused` localization at time step `dt` (at least one).
pub(super) fn fix_every(noise: &scenario::NoiseParams, dt: f64) -> Option<u64> {
    (noise.localization == Localization::Fused).then(|| (1.0 / (noise.fix_rate * dt)).round().max(1.0) as u64)
}

/// The formation method a validated scenario names.
fn method_of(s: &Scenario) -> std::sync::Arc<dyn method::FormationMethod> {
    method::find(&s.formation.method).expect("a validated scenario names a registered method")
}

/// The robot's geometry and masses as the controllers' nominal model and as the simulated plant has
/// them (`plant`'s scales applied): (nominal geometry, plant geometry, nominal masses, plant masses).
fn plant_model(s: &Scenario) -> (Geometry, Geometry, MassParams, MassParams) {
    let rp = &s.robot;
    let pl = &s.plant;
    let nominal_geometry = Geometry {
        wheel_radius: rp.wheel_radius,
        separation: rp.wheel_separation,
    };
    let plant_geometry = Geometry {
        wheel_radius: rp.wheel_radius * pl.wheel_radius_scale,
        separation: rp.wheel_separation * pl.wheel_separation_scale,
    };
    let nominal_mass = MassParams::nominal(rp);
    let plant_mass = MassParams {
        wheel_radius: plant_geometry.wheel_radius,
        separation: plant_geometry.separation,
        m_c: nominal_mass.m_c * pl.mass_scale,
        m_w: nominal_mass.m_w * pl.mass_scale,
        i_c: nominal_mass.i_c * pl.inertia_scale,
        i_w: nominal_mass.i_w * pl.inertia_scale,
        i_m: nominal_mass.i_m * pl.inertia_scale,
        d_c: nominal_mass.d_c,
    };
    (nominal_geometry, plant_geometry, nominal_mass, plant_mass)
}

/// What a goal team's plan depends on besides the map and its goal: a change of any replans it.
fn plan_inputs(s: &Scenario) -> (&scenario::PlannerParams, [f64; 4], bool, f64) {
    let f = &s.formation;
    (
        &s.planner,
        [f.a, f.a_min, f.margin, s.robot.radius],
        f.column_fallback,
        s.leader.corner_radius,
    )
}

/// Steps between two trail points at time step `dt`.
pub(super) fn trail_every(dt: f64) -> u64 {
    (TRAIL_INTERVAL / dt).round().max(1.0) as u64
}

impl World {
    /// A world at t = 0 from a scenario that has been validated.
    pub(super) fn new_unchecked(scenario: Scenario) -> Self {
        let rp = &scenario.robot;
        let (nominal_geometry, plant_geometry, nominal_mass, plant_mass) = plant_model(&scenario);
        let method = method_of(&scenario);
        let f = &scenario.formation;
        let mut robots = Vec::with_capacity(scenario.robot_count());
        let mut teams = Vec::with_capacity(scenario.teams.len());
        let new_robot = |team: usize, role: Role, p: [f64; 3]| {
            Robot::at_rest(
                team,
                role,
                p,
                nominal_geometry,
                scenario.control.estimate_bound,
                &nominal_mass,
            )
        };
        for (ti, t) in scenario.teams.iter().enumerate() {
            let leader = robots.len();
            robots.push(new_robot(ti, Role::Leader, t.leader));
            let n = t.followers.len();
            let followers: Vec<usize> = (0..n)
                .map(|k| {
                    let mut r = new_robot(ti, Role::Follower(k), t.followers[k]);
                    r.slot = k + 1;
                    robots.push(r);
                    robots.len() - 1
                })
                .collect();
            teams.push(Team::at_start(
                ti,
                t,
                leader,
                followers,
                f,
                rp.radius,
                scenario.leader.corner_radius,
            ));
        }
        let noise = (scenario.noise.wheel_sigma > 0.0).then(|| {
            Normal::new(scenario.noise.wheel_mean, scenario.noise.wheel_sigma).expect("sigma validated finite and > 0")
        });
        let obstacles = ObstacleSet::with_map(&scenario.obstacles, scenario.map_image());
        let n = robots.len();
        let scenario_dt = scenario.dt;
        let fix_every = fix_every(&scenario.noise, scenario_dt);
        let lidar_rng = ChaCha12Rng::seed_from_u64(scenario.seed ^ LIDAR_STREAM);
        let mut w = Self {
            rng: ChaCha12Rng::seed_from_u64(scenario.seed),
            scenario,
            robots,
            teams,
            obstacles,
            time: 0.0,
            steps: 0,
            stats: Stats::empty(),
            switch_events: Vec::new(),
            stop: None,
            nominal_geometry,
            plant_geometry,
            plant_mass,
            plant_matrices: plant_mass.matrices(),
            noise,
            fix_every,
            grid: Grid::new(1.0),
            measure_grid: Grid::new(1.0),
            contacts_scratch: Vec::new(),
            contacts_ro_scratch: Vec::new(),
            followers_scratch: Vec::new(),
            points_scratch: Vec::new(),
            near_scratch: Vec::new(),
            seen: Vec::with_capacity(n),
            positions: Vec::with_capacity(n),
            method,
            team_members: Vec::new(),
            settle_since: None,
            trail_every: trail_every(scenario_dt),
            scans: Vec::new(),
            next_scan: 0.0,
            lidar_rng,
            map_generation: 0,
            routes_generation: 0,
            in_rollout: false,
        };
        w.stats.a_min_reached = w.teams.iter().map(|t| t.a).fold(f64::INFINITY, f64::min);
        w.measure();
        w
    }

    /// Applies new tunable values without a reset (gains, noise, rates, sizes): the live-tuning path.
    /// Values that change the scene's structure (teams, robots, obstacles) are not taken; rebuild the
    /// World for those. The new scenario is validated first.
    pub fn retune(&mut self, scenario: &Scenario) -> Result<(), ScenarioError> {
        scenario.validate("tuned scenario")?;
        let mut s = scenario.clone();
        s.teams = self.scenario.teams.clone();
        s.obstacles = self.scenario.obstacles.clone();
        let rp = &s.robot;
        for t in &mut self.teams {
            let n = t.followers.len();
            t.a_floor = s
                .formation
                .a_min
                .max(formation::a_no_overlap(n, rp.radius, s.formation.margin));
            t.a = t.a.clamp(t.a_floor.min(s.formation.a), s.formation.a.max(t.a_floor));
            // Station views depend on the nominal size, margin, radius and spacing.
            t.forget_stations();
        }
        self.noise = (s.noise.wheel_sigma > 0.0)
            .then(|| Normal::new(s.noise.wheel_mean, s.noise.wheel_sigma).expect("sigma validated"));
        self.trail_every = trail_every(s.dt);
        self.fix_every = fix_every(&s.noise, s.dt);
        self.method = method_of(&s);
        if s.leader.corner_radius != self.scenario.leader.corner_radius {
            self.round_paths(s.leader.corner_radius);
        }
        let replan = plan_inputs(&s) != plan_inputs(&self.scenario);
        self.scenario = s;
        if replan {
            self.replan_goal_teams();
        }
        Ok(())
    }

    /// Rebuilds every team's path with its corners rounded to `corner_radius`, the leader's progress
    /// carried over to the same place on the new path, and the turns planned on the old one dropped.
    fn round_paths(&mut self, corner_radius: f64) {
        for (t, spec) in self.teams.iter_mut().zip(&self.scenario.teams) {
            if spec.goal.is_some() {
                // A goal team's corners are the planner's; `retune` replans it.
                continue;
            }
            let start = DVec2::new(spec.leader[0], spec.leader[1]);
            let old_projection = t.path.point_at(t.s_projection);
            let old_carrot = t.path.point_at(t.s_carrot);
            let path = Path::rounded(start, &spec.path, corner_radius);
            let reach = path.length();
            t.s_projection = path.project(old_projection, t.s_projection, reach);
            t.s_carrot = path.project(old_carrot, t.s_carrot, reach).max(t.s_projection);
            t.path = path;
            t.forget_stations();
            t.assignment.forget_plan();
        }
    }

    /// Replaces obstacle `i` while the run goes on (the sandbox's obstacle drag). Refused, leaving the
    /// World as it was, if the edited scenario is invalid (a robot's start inside it, say) or the
    /// obstacle would overlap a robot where it is now. The map's cached measurements are dropped;
    /// remembered constrictions are kept (a follower may still be in the gap).
    pub fn set_obstacle(&mut self, i: usize, obstacle: scenario::Obstacle) -> Result<(), ScenarioError> {
        let mut s = self.scenario.clone();
        let Some(slot) = s.obstacles.get_mut(i) else {
            return Err(ScenarioError::Invalid {
                source_name: "edit".to_owned(),
                field: format!("obstacles[{i}]"),
                message: format!("no such obstacle: the map has {}", self.scenario.obstacles.len()),
            });
        };
        *slot = obstacle;
        s.validate("edited scenario")?;
        let shape = obstacles::ObstacleShape::new(&s.obstacles[i]);
        let radius = s.robot.radius;
        if let Some((k, _)) = self.robots.iter().enumerate().find(|(_, r)| {
            shape.box_distance(r.pose.pos()) <= radius && shape.closest(r.pose.pos()).signed_distance < radius
        }) {
            return Err(ScenarioError::Invalid {
                source_name: "edit".to_owned(),
                field: format!("obstacles[{i}]"),
                message: format!("it would overlap robot {k} where it is now"),
            });
        }
        self.scenario = s;
        self.obstacles = ObstacleSet::with_map(&self.scenario.obstacles, self.scenario.map_image());
        self.obstacles.set_time(self.time);
        self.map_changed();
        // The plans follow the drag at once, also in a run the old map had blocked.
        self.replan_if_map_changed();
        Ok(())
    }

    /// Drives robot `i` at `(v, omega)` (m/s, rad/s) for the next step instead of its tracking
    /// controller's command: the extension point for a caller's own controller (the Python bindings
    /// build on it). The command goes through everything else a command does: the robot's speed,
    /// turn-rate and acceleration limits, the speed governor (unless `governed` is false), the kinematic
    /// layer's wheel commands, the plant, odometry, measurement and telemetry. It holds for one step;
    /// set it again before each step to keep it. Refused for a robot that does not exist or a speed
    /// that is not finite.
    pub fn set_command(&mut self, i: usize, v: f64, omega: f64, governed: bool) -> Result<(), ScenarioError> {
        self.override_command(
            i,
            CommandOverride {
                v,
                omega,
                governed,
                residual: false,
            },
        )
    }

    /// Adds `(dv, domega)` to what robot `i`'s tracking controller asks for the next step (a residual
    /// on vrcsim's own controller, as a learnt policy gives), then the limits and the speed governor
    /// apply as to any command. Refused as [`World::set_command`] is.
    pub fn add_command(&mut self, i: usize, dv: f64, domega: f64) -> Result<(), ScenarioError> {
        self.override_command(
            i,
            CommandOverride {
                v: dv,
                omega: domega,
                governed: true,
                residual: true,
            },
        )
    }

    fn override_command(&mut self, i: usize, command: CommandOverride) -> Result<(), ScenarioError> {
        let invalid = |field: &str, message: String| ScenarioError::Invalid {
            source_name: "set_command".to_owned(),
            field: field.to_owned(),
            message,
        };
        let n = self.robots.len();
        let robot = self.robots.get_mut(i).ok_or_else(|| {
            invalid(
                "robot",
                format!("robot {i} does not exist: this world has robots 0 to {}", n - 1),
            )
        })?;
        for (field, x) in [("v", command.v), ("omega", command.omega)] {
            if !x.is_finite() {
                return Err(invalid(field, format!("{x} is not a finite number")));
            }
        }
        robot.command_override = Some(command);
        Ok(())
    }

    /// Moves team `team`'s goal (its path's last point, or the `goal` it plans to) to `goal` while the
    /// run goes on; a leader that had arrived drives on to the new goal. A goal team replans from
    /// where its leader is; a goal no path reaches is refused, the World left as it was.
    pub fn set_goal(&mut self, team: usize, goal: DVec2) -> Result<(), ScenarioError> {
        let mut s = self.scenario.clone();
        if let Some(spec) = s.teams.get_mut(team)
            && spec.goal.is_some()
        {
            spec.goal = Some([goal.x, goal.y]);
            s.validate("edited scenario")?;
            let t = &self.teams[team];
            let here = self.seen_pose(t.leader).pos();
            let req = super::route::request(&s, t.followers.len(), here, goal);
            let plan = super::planner::plan(&self.obstacles, &req).map_err(|e| ScenarioError::Invalid {
                source_name: "edit".to_owned(),
                field: format!("teams[{team}].goal"),
                message: e.to_string(),
            })?;
            self.scenario = s;
            self.teams[team].goal = Some(goal);
            self.install_plan(team, plan);
            self.teams[team].arrived_at = None;
            self.unblock(team);
            if self.stop == Some(StopReason::GoalReached) {
                self.stop = None;
            }
            return Ok(());
        }
        let Some(last) = s.teams.get_mut(team).and_then(|t| t.path.last_mut()) else {
            return Err(ScenarioError::Invalid {
                source_name: "edit".to_owned(),
                field: format!("teams[{team}].path"),
                message: format!("no such team: the scenario has {}", self.scenario.teams.len()),
            });
        };
        *last = [goal.x, goal.y];
        s.validate("edited scenario")?;
        let spec = &s.teams[team];
        let t = &mut self.teams[team];
        t.path = Path::rounded(
            DVec2::new(spec.leader[0], spec.leader[1]),
            &spec.path,
            s.leader.corner_radius,
        );
        t.s_carrot = t.s_carrot.min(t.path.length());
        t.s_projection = t.s_projection.min(t.path.length());
        t.arrived_at = None;
        t.forget_stations();
        // The turns planned were on the old path.
        t.assignment.forget_plan();
        if self.stop == Some(StopReason::GoalReached) {
            self.stop = None;
        }
        self.scenario = s;
        Ok(())
    }

    /// Drops what was measured against the map (station views, distance probes) and advances the
    /// map's generation, so the goal teams replan at the next step.
    pub(super) fn map_changed(&mut self) {
        self.map_generation += 1;
        self.forget_sensing();
        for r in &mut self.robots {
            r.probe_true = DistanceProbe::default();
        }
    }
}

impl Robot {
    /// A robot of team `team` at rest at `p` (x, y, theta), its estimate on its true pose and its
    /// adaptive layers at the nominal model (`bound`: the kinematic estimates' projection interval).
    fn at_rest(team: usize, role: Role, p: [f64; 3], nominal: Geometry, bound: f64, mass: &MassParams) -> Self {
        let pose = Pose::new(p[0], p[1], p[2]);
        Robot {
            team,
            role,
            pose,
            estimate: pose,
            heading: Some(pose.heading()),
            estimate_heading: Some(pose.heading()),
            wheels: [0.0; 2],
            v: 0.0,
            omega: 0.0,
            command: (0.0, 0.0),
            command_override: None,
            wheel_command: [0.0; 2],
            torque: [0.0; 2],
            target: pose.pos(),
            waypoint: pose.pos(),
            waypoint_step: 0.0,
            force_attractive: DVec2::ZERO,
            force_repulsive: DVec2::ZERO,
            force_escape: DVec2::ZERO,
            error: [0.0; 3],
            slot: 0,
            slot_error: 0.0,
            slot_error_seen: 0.0,
            kinematic: KinematicEstimates::nominal(nominal, bound),
            torque_layer: TorqueLayer::new(mass),
            path_length: 0.0,
            escaping: false,
            giving_way: false,
            trail: std::collections::VecDeque::from([pose.pos()]),
            ref_velocity: DVec2::ZERO,
            motion_heading: control::AngleMemo::default(),
            ref_heading: None,
            ref_omega: 0.0,
            theta_ref: None,
            theta_ref_rate: 0.0,
            prev_target: None,
            stuck_time: 0.0,
            escape_time: 0.0,
            escape_sign: 1.0,
            probe_field: DistanceProbe::default(),
            probe_true: DistanceProbe::default(),
            fix_step: [0.0; 3],
            fix_steps_left: 0,
        }
    }
}

impl Team {
    /// Team `ti` of the scenario, `t`, at its start: the formation at full size on the leader's
    /// pose, each follower on the slot of its number, its path rounded at the corners by
    /// `corner_radius`, nothing sensed yet.
    fn at_start(
        ti: usize,
        t: &scenario::Team,
        leader: usize,
        followers: Vec<usize>,
        f: &scenario::FormationParams,
        radius: f64,
        corner_radius: f64,
    ) -> Self {
        let n = followers.len();
        let phi = wrap(t.leader[2]);
        let start = DVec2::new(t.leader[0], t.leader[1]);
        Team {
            name: if t.name.is_empty() {
                format!("team {}", ti + 1)
            } else {
                t.name.clone()
            },
            leader,
            followers,
            // A goal team's path is planned once the map is built (`World::plan_at_start`).
            path: if t.goal.is_some() {
                Path::new(start, &[])
            } else {
                Path::rounded(start, &t.path, corner_radius)
            },
            goal: t.goal.map(DVec2::from),
            plan: None,
            s_carrot: 0.0,
            s_projection: 0.0,
            a: f.a,
            a_target: f.a,
            a_floor: f.a_min.max(formation::a_no_overlap(n, radius, f.margin)),
            phi,
            hold_phi: phi,
            vrc: formation::vrc(start, phi, f.a),
            slots: (1..=n).map(|k| formation::slot(start, phi, f.a, k, n)).collect(),
            slot_offsets: formation::slot_offsets(n),
            extent: formation::lateral_extent(n),
            assignment: switching::Assignment::identity(n, phi),
            column_blend: 0.0,
            constrictions: Vec::new(),
            forgetting: sizing::Forgetting::default(),
            limits: sizing::Limits::default(),
            stations: 0..0,
            station_views: Vec::new(),
            views_first: 0,
            sense_probe: obstacle_set::WithinProbes::default(),
            sense_memo: sizing::SenseMemo::default(),
            mode: TeamMode::Formation,
            sensed: Vec::new(),
            moving: sizing::MovingNeed::NONE,
            waiting_since: None,
            replanned_in_wait: false,
            speed_fraction: 1.0,
            leader_command: (0.0, 0.0),
            arrived_at: None,
            progress_s: 0.0,
            progress_at: 0.0,
        }
    }
}

impl Stats {
    /// Nothing counted yet.
    fn empty() -> Self {
        Stats {
            collisions_robot_robot: 0,
            collisions_robot_obstacle: 0,
            min_separation: f64::INFINITY,
            min_clearance: f64::INFINITY,
            formed_at: None,
            formation_error_sq_sum: 0.0,
            formation_error_samples: 0,
            formation_error_max: 0.0,
            waypoint_jump_max: 0.0,
            heading_error_max: 0.0,
            drift_max: 0.0,
            a_min_reached: f64::INFINITY,
            contacts_rr: Vec::new(),
            contacts_ro: Vec::new(),
        }
    }
}
