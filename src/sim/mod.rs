//! The simulation core: a [`World`] built from a validated [`Scenario`], advanced only by
//! [`World::step`]. Pure Rust on glam + parry2d + rand; no GPU, window, UI or wall clock.
//!
//! One step (SPEC 1-10), in order:
//! 1. each team's leader senses obstacles and the formation size `a` follows what the gaps allow
//!    (`sizing`), rate-limited, with the column fallback or a stop when nothing fits;
//! 2. the VRc and the slots are placed (`formation`) and followers are (re)assigned to slots
//!    (`switching`); the leader's carrot advances along its path (`leader`), slowed when followers lag;
//! 3. every robot's target gets the potential field's repulsion (`potential`) and becomes a safe
//!    waypoint, which Kanayama tracking turns into (v, omega) and the kinematic layer into wheel
//!    commands (`control`);
//! 4. the plant follows: instantly (`kinematic`, `adaptive`) or through the dynamic model and the
//!    adaptive torque layer (`dynamic`); wheel slip moves the true pose while the encoders move the
//!    estimate (`robot`);
//! 5. collisions, separations and formation error are measured on the true poses.
//!
//! Controllers see the pose named by `noise.localization`: every robot's estimate (shared with its team,
//! as over the paper's network), that estimate corrected by absolute fixes (`fused`), or the true one. The leader's heading reference `phi_L` is its own
//! (seen) heading, unsmoothed: it is already smooth (rate- and acceleration-limited) and so never lags a
//! turn on the spot.

pub mod control;
mod diagnosis;
pub mod dynamics;
pub mod formation;
pub mod generated;
pub mod leader;
pub mod obstacles;
pub mod potential;
pub mod random;
pub mod robot;
pub mod scenario;
pub mod sizing;
pub mod spatial;
pub mod switching;
pub mod telemetry;

use control::{KinematicEstimates, TorqueLayer};
use dynamics::MassParams;
pub use glam::DVec2;
use leader::Path;
use obstacles::{DistanceProbe, ObstacleSet};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal, StandardNormal};
use robot::{Geometry, Pose, wrap};
pub use scenario::{ControlLevel, KinematicLaw, Localization, Scenario, ScenarioError, Switching};
use sizing::Constriction;
use spatial::Grid;

/// Sim time between two trail points, s.
pub const TRAIL_INTERVAL: f64 = 0.1;
/// Most trail points kept per robot (60 s of history), so memory stays bounded on long runs.
pub const TRAIL_LENGTH: usize = 600;

/// After the last leader arrives, the run waits at most this long for the formation to settle, s.
pub const SETTLE_TIMEOUT: f64 = 20.0;

/// A follower's target moves towards its slot at no more than this many times `robot.max_v`.
pub const TARGET_SPEED_FACTOR: f64 = 2.0;
/// A robot's safe waypoint moves at no more than this many times `robot.max_v`.
pub const WAYPOINT_SPEED_FACTOR: f64 = 2.0;

/// The progress monitor counts the leader's projection getting this much farther along its path, m.
pub const PROGRESS_STEP: f64 = 0.05;

/// Clearance at which the speed governor stops a robot heading straight at an object, m.
pub const GOVERNOR_STOP: f64 = 0.02;

/// The most a robot's heading may turn in one step at the plant's top turn rate, rad: the validator's
/// bound on `dt` for a robot's `max_omega` ([`Scenario::max_dt_turn`]).
pub const MAX_TURN_PER_STEP: f64 = 0.25;

/// The disturbance torque the safety layer holds with no learning, N m ([`Scenario::max_disturbance`]).
pub const DISTURBANCE_HELD: f64 = 1.0;
/// What learning the steady torque (`control.gamma_d` at 1 or more) adds to it, N m.
pub const DISTURBANCE_LEARNT: f64 = 3.0;

/// A robot's place in its team.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Leader,
    /// 0-based follower index within the team (follower k+1 of the paper).
    Follower(usize),
}

/// One robot: true and estimated state, what it is aiming at, and its controllers' state.
#[derive(Clone, Debug)]
pub struct Robot {
    pub team: usize,
    pub role: Role,
    /// True pose.
    pub pose: Pose,
    /// Dead-reckoned pose.
    pub estimate: Pose,
    /// Unit headings `(cos theta, sin theta)` of `pose` and `estimate`, updated with them (`move_robot`),
    /// so that the controllers, the team's frame and `measure` share one sine and cosine per pose.
    /// `None` where no one reads it every step (see [`Robot::true_heading`]); then it is computed, with the
    /// same bits, only when it is read.
    heading: Option<DVec2>,
    estimate_heading: Option<DVec2>,
    /// Wheel angular speeds [right, left], rad/s.
    pub wheels: [f64; 2],
    /// True body speeds of the last step.
    pub v: f64,
    pub omega: f64,
    /// Commanded body speeds (v_f m/s, omega_f rad/s) after saturation.
    pub command: (f64, f64),
    pub wheel_command: [f64; 2],
    /// Wheel torques [right, left], N m (dynamic level; 0 otherwise).
    pub torque: [f64; 2],
    /// Where the formation wants it (its slot, or the leader's carrot).
    pub target: DVec2,
    /// The safe waypoint it tracks.
    pub waypoint: DVec2,
    /// How far the safe waypoint moved in the last step, m.
    pub waypoint_step: f64,
    pub force_attractive: DVec2,
    pub force_repulsive: DVec2,
    /// Tracking error (x_E, y_E, theta_E) to the waypoint, m, m, rad.
    pub error: [f64; 3],
    /// Assigned slot (1-based); 0 for a leader.
    pub slot: usize,
    /// Distance from the true pose to the slot placed on the leader's true pose, m (0 for leaders).
    pub slot_error: f64,
    /// Distance from the pose the controllers see to the slot they aim at, m (0 for leaders): the error
    /// the controllers can correct; `slot_error` adds the dead-reckoning drift no controller can see.
    pub slot_error_seen: f64,
    pub kinematic: KinematicEstimates,
    pub torque_layer: TorqueLayer,
    /// Distance driven (true), m.
    pub path_length: f64,
    /// In a local-minimum escape (SPEC 5).
    pub escaping: bool,
    /// Past true positions, one every `TRAIL_INTERVAL` s, at most `TRAIL_LENGTH` (oldest first).
    pub trail: std::collections::VecDeque<DVec2>,
    ref_velocity: DVec2,
    /// The direction of `ref_velocity`.
    motion_heading: control::AngleMemo,
    ref_heading: Option<f64>,
    ref_omega: f64,
    prev_target: Option<DVec2>,
    stuck_time: f64,
    escape_time: f64,
    escape_sign: f64,
    /// `fused` localization: the correction of the last fix still to apply, per step (x m, y m, theta
    /// rad), and for how many more steps.
    fix_step: [f64; 3],
    fix_steps_left: u64,
    /// Nearest-obstacle distance bounds for the potential field and for `measure` (both at the true pose).
    probe_field: DistanceProbe,
    probe_true: DistanceProbe,
}

impl Robot {
    /// The unit heading of the true pose: cached where `move_robot` computed it, else computed now.
    fn true_heading(&self) -> DVec2 {
        self.heading.unwrap_or_else(|| self.pose.heading())
    }

    /// How far the dead-reckoned position is from the true one, m.
    pub fn drift(&self) -> f64 {
        self.pose.pos().distance(self.estimate.pos())
    }

    /// The unit heading of the dead-reckoned pose, likewise.
    fn estimate_heading(&self) -> DVec2 {
        self.estimate_heading.unwrap_or_else(|| self.estimate.heading())
    }
}

/// What a team is doing about the gaps ahead.
#[derive(Clone, Debug, PartialEq)]
pub enum TeamMode {
    /// The polygon formation, possibly shrunk.
    Formation,
    /// Followers in single file behind the leader (a gap below the minimal size).
    Column,
    /// The leader stopped before a gap nothing fits through; the reason.
    Blocked(String),
}

/// One formation: leader, followers, the VRc and its size.
#[derive(Clone, Debug)]
pub struct Team {
    pub name: String,
    /// Robot indices.
    pub leader: usize,
    pub followers: Vec<usize>,
    pub path: Path,
    /// Arc length of the carrot and of the leader's projection on the path, m.
    pub s_carrot: f64,
    pub s_projection: f64,
    /// Current and target formation size, m.
    pub a: f64,
    pub a_target: f64,
    /// Smallest allowed `a` (scenario `a_min` and condition 1), m.
    pub a_floor: f64,
    /// Leader heading reference phi_L, rad.
    pub phi: f64,
    /// The heading a follower holds on a still slot, rad: phi_L, or the path's heading after a turn the
    /// followers anticipate (`switching::Assignment::plan_turn`).
    pub hold_phi: f64,
    pub vrc: DVec2,
    /// Slot positions, `slots[k-1]` for slot k (seen frame).
    pub slots: Vec<DVec2>,
    /// `formation::slot_offsets(followers)`.
    slot_offsets: Vec<DVec2>,
    /// `formation::lateral_extent(followers)`.
    extent: (f64, f64),
    pub assignment: switching::Assignment,
    /// 0 = polygon, 1 = column; moves at 1 per second (the slots blend by [`Team::column_weight`]).
    pub column_blend: f64,
    pub constrictions: Vec<Constriction>,
    /// Which point was last found short of each constriction, and by how far.
    forgetting: sizing::Forgetting,
    /// The constrictions' smallest `a` and width, forgotten whenever they change.
    limits: sizing::Limits,
    /// `station_views[stations]` are this step's measuring stations along the path ahead.
    stations: std::ops::Range<usize>,
    /// Station `k` (arc length `k * station_spacing`) as measured against the map, filled on first use.
    station_views: Vec<sizing::StationView>,
    /// Bounds the leader's distance to the map, so sensing is skipped where nothing is in range.
    sense_probe: obstacles::WithinProbes,
    /// The last sizing that changed no constriction, so that an identical one is skipped.
    sense_memo: sizing::SenseMemo,
    pub mode: TeamMode,
    /// Obstacles the leader currently senses (indices).
    pub sensed: Vec<usize>,
    /// Fraction of the cruise speed the leader drives at (lag slowdown).
    pub speed_fraction: f64,
    pub arrived_at: Option<f64>,
    /// The farthest the leader's projection has got along the path, m, and when it last got
    /// [`PROGRESS_STEP`] farther, s (the progress monitor, `leader.stall_time`).
    pub progress_s: f64,
    pub progress_at: f64,
}

impl Team {
    /// How far the slots are blended from the polygon toward the column: a smoothstep of
    /// `column_blend`, so the slots start and stop moving smoothly. A linear blend's rate jumps from 1
    /// to 0 where it ends, and with it each target's velocity, whose direction is the follower's
    /// reference heading: the reference turned by up to 1.3 rad in 0.1 s as a column completed.
    pub fn column_weight(&self) -> f64 {
        let b = self.column_blend;
        b * b * (3.0 - 2.0 * b)
    }

    /// This step's measuring stations along the path ahead (point and direction of travel).
    pub fn stations(&self) -> &[sizing::StationView] {
        self.station_views.get(self.stations.clone()).unwrap_or(&[])
    }

    /// Drops the measured stations (the map, the path or the sizing's parameters changed).
    fn forget_stations(&mut self) {
        self.station_views.clear();
        self.sense_memo.forget();
    }
}

/// A switch of slot assignment (telemetry event).
#[derive(Clone, Debug, PartialEq)]
pub struct SwitchEvent {
    pub time: f64,
    pub team: usize,
    pub slots: Vec<usize>,
}

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    GoalReached,
    /// The scenario's duration ran out first; what each team was doing then.
    Duration(String),
    /// A team stopped before a passage nothing fits through; which and why.
    Blocked(String),
    /// A team made no progress along its path for `leader.stall_time`; where it is and what holds it.
    Stalled(String),
}

impl TeamMode {
    pub fn is_blocked(&self) -> bool {
        matches!(self, Self::Blocked(_))
    }
}

impl StopReason {
    pub fn code(&self) -> &'static str {
        match self {
            Self::GoalReached => "goal_reached",
            Self::Duration(_) => "duration",
            Self::Blocked(_) => "blocked",
            Self::Stalled(_) => "stalled",
        }
    }

    /// The reason in words (`stop_detail`); none when the goal was reached.
    pub fn detail(&self) -> Option<&str> {
        match self {
            Self::GoalReached => None,
            Self::Duration(why) | Self::Blocked(why) | Self::Stalled(why) => Some(why),
        }
    }
}

/// Running totals the summary is built from (true poses).
#[derive(Clone, Debug)]
pub struct Stats {
    pub collisions_robot_robot: usize,
    pub collisions_robot_obstacle: usize,
    /// Smallest surface-to-surface distance between two robots seen so far, m.
    pub min_separation: f64,
    /// Smallest distance from a robot's body to an obstacle seen so far, m.
    pub min_clearance: f64,
    pub formed_at: Option<f64>,
    pub formation_error_sq_sum: f64,
    pub formation_error_samples: usize,
    pub formation_error_max: f64,
    /// Largest one-step move of any follower's safe waypoint, and largest |theta_E| of any follower,
    /// since the formation first formed (m, rad).
    pub waypoint_jump_max: f64,
    pub heading_error_max: f64,
    /// Largest distance between a robot's true position and the one its controllers see, m.
    pub drift_max: f64,
    pub a_min_reached: f64,
    contacts_rr: Vec<(u32, u32)>,
    contacts_ro: Vec<(u32, u32)>,
}

/// The whole simulation state.
#[derive(Clone)]
pub struct World {
    pub scenario: Scenario,
    pub robots: Vec<Robot>,
    pub teams: Vec<Team>,
    pub obstacles: ObstacleSet,
    pub time: f64,
    pub steps: u64,
    pub stats: Stats,
    pub switch_events: Vec<SwitchEvent>,
    pub stop: Option<StopReason>,
    nominal_geometry: Geometry,
    plant_geometry: Geometry,
    plant_mass: MassParams,
    /// `plant_mass.matrices()`.
    plant_matrices: dynamics::PlantMatrices,
    rng: StdRng,
    noise: Option<Normal<f64>>,
    /// `fused`: steps between two absolute fixes (`noise.fix_rate`); none for the other modes.
    fix_every: Option<u64>,
    grid: Grid,
    measure_grid: Grid,
    contacts_scratch: Vec<(u32, u32)>,
    contacts_ro_scratch: Vec<(u32, u32)>,
    followers_scratch: Vec<(DVec2, f64)>,
    /// The leader's, the followers' and the full-size slots' positions (constriction bookkeeping).
    points_scratch: Vec<DVec2>,
    /// Objects within d0 of the robot being controlled: (clearance, unit direction towards it).
    near_scratch: Vec<(f64, DVec2)>,
    seen: Vec<Pose>,
    positions: Vec<DVec2>,
    settle_since: Option<f64>,
    /// Steps between two trail points: [`trail_every`] of the scenario's `dt`.
    trail_every: u64,
}

/// Steps between two absolute fixes of `fused` localization at time step `dt` (at least one).
fn fix_every(noise: &scenario::NoiseParams, dt: f64) -> Option<u64> {
    (noise.localization == Localization::Fused).then(|| (1.0 / (noise.fix_rate * dt)).round().max(1.0) as u64)
}

/// Steps between two trail points at time step `dt`.
fn trail_every(dt: f64) -> u64 {
    (TRAIL_INTERVAL / dt).round().max(1.0) as u64
}

impl World {
    /// A world at t = 0 from a scenario; the scenario is validated first.
    pub fn new(scenario: Scenario) -> Result<Self, ScenarioError> {
        scenario.validate(if scenario.name.is_empty() {
            "scenario"
        } else {
            &scenario.name
        })?;
        Ok(Self::new_unchecked(scenario))
    }

    fn new_unchecked(scenario: Scenario) -> Self {
        let rp = &scenario.robot;
        let nominal_geometry = Geometry {
            wheel_radius: rp.wheel_radius,
            separation: rp.wheel_separation,
        };
        let pl = &scenario.plant;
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
        let f = &scenario.formation;
        let mut robots = Vec::with_capacity(scenario.robot_count());
        let mut teams = Vec::with_capacity(scenario.teams.len());
        let new_robot = |team: usize, role: Role, p: [f64; 3]| {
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
                wheel_command: [0.0; 2],
                torque: [0.0; 2],
                target: pose.pos(),
                waypoint: pose.pos(),
                waypoint_step: 0.0,
                force_attractive: DVec2::ZERO,
                force_repulsive: DVec2::ZERO,
                error: [0.0; 3],
                slot: 0,
                slot_error: 0.0,
                slot_error_seen: 0.0,
                kinematic: KinematicEstimates::nominal(nominal_geometry, scenario.control.estimate_bound),
                torque_layer: TorqueLayer::new(&nominal_mass),
                path_length: 0.0,
                escaping: false,
                trail: std::collections::VecDeque::from([pose.pos()]),
                ref_velocity: DVec2::ZERO,
                motion_heading: control::AngleMemo::default(),
                ref_heading: None,
                ref_omega: 0.0,
                prev_target: None,
                stuck_time: 0.0,
                escape_time: 0.0,
                escape_sign: 1.0,
                probe_field: DistanceProbe::default(),
                probe_true: DistanceProbe::default(),
                fix_step: [0.0; 3],
                fix_steps_left: 0,
            }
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
            let phi = wrap(t.leader[2]);
            let start = DVec2::new(t.leader[0], t.leader[1]);
            teams.push(Team {
                name: if t.name.is_empty() {
                    format!("team {}", ti + 1)
                } else {
                    t.name.clone()
                },
                leader,
                followers,
                path: Path::new(start, &t.path),
                s_carrot: 0.0,
                s_projection: 0.0,
                a: f.a,
                a_target: f.a,
                a_floor: f.a_min.max(formation::a_no_overlap(n, rp.radius, f.margin)),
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
                sense_probe: obstacles::WithinProbes::default(),
                sense_memo: sizing::SenseMemo::default(),
                mode: TeamMode::Formation,
                sensed: Vec::new(),
                speed_fraction: 1.0,
                arrived_at: None,
                progress_s: 0.0,
                progress_at: 0.0,
            });
        }
        let noise = (scenario.noise.wheel_sigma > 0.0).then(|| {
            Normal::new(scenario.noise.wheel_mean, scenario.noise.wheel_sigma).expect("sigma validated finite and > 0")
        });
        let obstacles = ObstacleSet::new(&scenario.obstacles);
        let n = robots.len();
        let scenario_dt = scenario.dt;
        let fix_every = fix_every(&scenario.noise, scenario_dt);
        let mut w = Self {
            rng: StdRng::seed_from_u64(scenario.seed),
            scenario,
            robots,
            teams,
            obstacles,
            time: 0.0,
            steps: 0,
            stats: Stats {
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
            },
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
            settle_since: None,
            trail_every: trail_every(scenario_dt),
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
        self.scenario = s;
        Ok(())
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
        self.obstacles = ObstacleSet::new(&self.scenario.obstacles);
        self.map_changed();
        Ok(())
    }

    /// Moves team `team`'s goal (its path's last point) to `goal` while the run goes on; a leader that
    /// had arrived drives on to the new goal.
    pub fn set_goal(&mut self, team: usize, goal: DVec2) -> Result<(), ScenarioError> {
        let mut s = self.scenario.clone();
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
        t.path = Path::new(DVec2::new(spec.leader[0], spec.leader[1]), &spec.path);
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

    /// Drops what was measured against the map (station views, distance probes).
    fn map_changed(&mut self) {
        for t in &mut self.teams {
            t.forget_stations();
            t.sense_probe = obstacles::WithinProbes::default();
        }
        for r in &mut self.robots {
            r.probe_field = DistanceProbe::default();
            r.probe_true = DistanceProbe::default();
        }
    }

    pub fn dt(&self) -> f64 {
        self.scenario.dt
    }

    /// Whether the run has ended (goal, duration or blocked).
    pub fn finished(&self) -> bool {
        self.stop.is_some()
    }

    /// The true geometry of the simulated robots (what the adaptive estimates should converge to).
    pub fn plant_geometry(&self) -> Geometry {
        self.plant_geometry
    }

    /// The true P of the torque layer (eq 31).
    pub fn plant_p(&self) -> [f64; 3] {
        self.plant_mass.p()
    }

    /// The pose controllers use for robot `i`.
    pub fn seen_pose(&self, i: usize) -> Pose {
        match self.scenario.noise.localization {
            Localization::Odometry | Localization::Fused => self.robots[i].estimate,
            Localization::GroundTruth => self.robots[i].pose,
        }
    }

    /// The unit heading of [`Self::seen_pose`]`(i)`.
    fn seen_heading(&self, i: usize) -> DVec2 {
        match self.scenario.noise.localization {
            Localization::Odometry | Localization::Fused => self.robots[i].estimate_heading(),
            Localization::GroundTruth => self.robots[i].true_heading(),
        }
    }

    /// Runs until the scenario's end (goal, blocked or duration).
    pub fn run_to_end(&mut self) {
        while !self.finished() {
            self.step();
        }
    }

    /// Advances the simulation by one step of `scenario.dt`. Does nothing once the run has ended.
    pub fn step(&mut self) {
        if self.stop.is_some() {
            return;
        }
        let dt = self.scenario.dt;
        let odometry = self.scenario.noise.localization.dead_reckoned();
        self.seen.clear();
        self.seen
            .extend(self.robots.iter().map(|r| if odometry { r.estimate } else { r.pose }));
        for ti in 0..self.teams.len() {
            self.update_team(ti, dt);
        }
        // Repulsion and the governor work on what each robot's range sensing measures: the true relative
        // geometry, not the dead-reckoned positions (their drift would put obstacles where they are not).
        self.positions.clear();
        self.positions.extend(self.robots.iter().map(|r| r.pose.pos()));
        let rp = &self.scenario.robot;
        let d0 = self.scenario.potential.d0;
        self.grid.set_cell_size((2.0 * rp.radius + d0).max(0.05));
        self.grid.rebuild(&self.positions);
        // The reference filter's gain, the same for every robot and both filters.
        let c = &self.scenario.control;
        let k_ref = if c.reference_filter > 0.0 {
            dt / (c.reference_filter + dt)
        } else {
            1.0
        };
        for i in 0..self.robots.len() {
            self.control_robot(i, dt, k_ref);
        }
        let tau_d = match self.scenario.control.level {
            ControlLevel::Dynamic => self.disturbance(self.time),
            ControlLevel::Kinematic | ControlLevel::Adaptive => [0.0; 2],
        };
        for i in 0..self.robots.len() {
            self.move_robot(i, dt, tau_d);
        }
        self.time = (self.steps + 1) as f64 * dt;
        self.steps += 1;
        if self.fix_every.is_some_and(|k| self.steps.is_multiple_of(k)) {
            self.fix_estimates();
        }
        let c = &self.scenario.control;
        if c.active_kinematic_law() == KinematicLaw::Motion {
            let gain = c.motion_gain;
            for i in 0..self.robots.len() {
                let (seen, heading) = (self.seen_pose(i), self.seen_heading(i));
                let r = &mut self.robots[i];
                r.kinematic.observe(r.wheels, seen, heading, gain, dt);
            }
        }
        if self.steps.is_multiple_of(self.trail_every) {
            for r in &mut self.robots {
                if r.trail.len() == TRAIL_LENGTH {
                    r.trail.pop_front();
                }
                r.trail.push_back(r.pose.pos());
            }
        }
        self.measure();
        self.check_stop();
    }

    fn update_team(&mut self, ti: usize, dt: f64) {
        let s = &self.scenario;
        let f = &s.formation;
        let rp = &s.robot;
        let lead = self.teams[ti].leader;
        let lp = self.seen[lead];
        let heading = self.seen_heading(lead);
        let team = &mut self.teams[ti];
        let n = team.followers.len();
        team.phi = lp.theta;
        // The formation's frame: phi is the leader's heading.
        let frame = formation::Frame::along(lp.pos(), heading);

        // 1. Sizing (SPEC 4): stations along the path ahead of the leader's projection.
        let extent = team.extent;
        team.s_projection = team
            .path
            .project(lp.pos(), team.s_projection, s.leader.lookahead * 2.0 + 1.0);
        if team.s_projection >= team.progress_s + PROGRESS_STEP {
            team.progress_s = team.s_projection;
            team.progress_at = self.time;
        }
        let spacing = s.sensing.station_spacing;
        let input = sizing::SizingInput {
            leader: lp.pos(),
            a_nominal: f.a,
            extent,
            radius: rp.radius,
            margin: f.margin,
            detection_radius: s.sensing.detection_radius,
            station_spacing: spacing,
        };
        // `x.floor() as usize` is `x as usize` for every `x` (the cast truncates, and saturates below zero
        // where the two differ) without the libm call.
        let first = (team.s_projection / spacing) as usize;
        let last = ((team.s_projection + s.sensing.safe_range).min(team.path.length() + 1e-9) / spacing) as usize;
        let last = last.max(first);
        while team.station_views.len() <= last {
            let at = team.station_views.len() as f64 * spacing;
            let dir = team.path.tangent_at(at).unwrap_or(heading);
            let view = sizing::StationView::measure(&self.obstacles, team.path.point_at(at), dir, input.caps());
            team.station_views.push(view);
        }
        team.stations = first..last + 1;
        sizing::sense_obstacles(&self.obstacles, &input, &mut team.sense_probe, &mut team.sensed);
        if !team
            .sense_memo
            .unchanged(&team.stations, &team.sensed, team.constrictions.len())
        {
            let views = &team.station_views[team.stations.clone()];
            let changed = sizing::constrict(&input, views, &team.sensed, &mut team.constrictions);
            if changed {
                team.limits.forget();
                team.forgetting.forget();
            }
            team.sense_memo
                .record(changed, &team.stations, &team.sensed, team.constrictions.len());
        }
        let clear = rp.radius + f.margin;
        let seen = &self.seen;
        // Forget a constriction once the leader, every follower and every slot of the full-size formation
        // are past it: growing the formation moves the slots back, and they must not grow into the gap.
        if !team.constrictions.is_empty() {
            // Checked in order: the leader, the followers, the full-size slots.
            let points = &mut self.points_scratch;
            points.clear();
            points.push(seen[lead].pos());
            points.extend(team.followers.iter().map(|&i| seen[i].pos()));
            points.extend(team.slot_offsets.iter().map(|&u| frame.slot(f.a, u)));
            let gone = team.forgetting.forget_passed(&mut team.constrictions, points, clear);
            if gone {
                team.limits.forget();
            }
        }
        let (need, narrowest) = team.limits.get(f.a, &team.constrictions);
        let robot_width = 2.0 * (rp.radius + f.margin);
        if !team.mode.is_blocked() {
            if narrowest < robot_width || (need < team.a_floor && !f.column_fallback) {
                let c = team
                    .constrictions
                    .iter()
                    .min_by(|a, b| a.width.total_cmp(&b.width))
                    .expect("a narrowest constriction exists when width is finite");
                let why = if narrowest < robot_width {
                    format!(
                        "gap of {:.3} m at ({:.2}, {:.2}) is narrower than one robot with margins ({robot_width:.3} m)",
                        c.width, c.point.x, c.point.y
                    )
                } else {
                    format!(
                        "gap of {:.3} m at ({:.2}, {:.2}) needs a = {:.3} m, below the minimal size {:.3} m, and formation.column_fallback is off",
                        c.width, c.point.x, c.point.y, need, team.a_floor
                    )
                };
                team.mode = TeamMode::Blocked(why);
            } else if need < team.a_floor {
                team.mode = TeamMode::Column;
            } else {
                team.mode = TeamMode::Formation;
            }
        }
        team.a_target = need.max(team.a_floor).min(f.a);
        let da = team.a_target - team.a;
        team.a += da.clamp(-f.resize_rate * dt, f.restore_rate * dt);
        let blend_target = if team.mode == TeamMode::Column { 1.0 } else { 0.0 };
        team.column_blend += (blend_target - team.column_blend).clamp(-dt, dt);

        // 2. VRc, slots, switching (SPEC 3, 9).
        let col_spacing = formation::column_spacing(f, rp.radius);
        let weight = team.column_weight();
        team.vrc = frame.vrc(team.a);
        for (k, slot) in (1..=n).zip(&mut team.slots) {
            let poly = frame.slot(team.a, team.slot_offsets[k - 1]);
            *slot = poly.lerp(frame.column_slot(col_spacing, k), weight);
        }
        let followers = &mut self.followers_scratch;
        followers.clear();
        // Only the optimal assignment reads the followers' poses, and the predictive one their positions.
        if f.switching == Switching::Optimal {
            followers.extend(team.followers.iter().map(|&i| (seen[i].pos(), seen[i].theta)));
        }
        let positions = &mut self.points_scratch;
        positions.clear();
        if f.switching == Switching::Predictive {
            positions.extend(team.followers.iter().map(|&i| seen[i].pos()));
        }
        let ahead = switching::Ahead {
            path: &team.path,
            s: team.s_projection,
            heading,
            a: team.a,
            offsets: &team.slot_offsets,
            followers: positions,
            window: s.leader.lookahead,
            follower_clear: 2.0 * (rp.radius + 2.0 * f.margin),
            leader_speed: s.leader.speed,
            follower_speed: rp.max_v,
        };
        let switched = if team.column_blend > 0.0 {
            team.assignment.phi_at_assign = team.phi;
            team.assignment.plan = None;
            false
        } else if f.switching == Switching::Predictive {
            team.assignment.plan_turn(f, &ahead)
        } else {
            // A plan of the predictive rule ends when another rule is tuned in.
            team.assignment.forget_plan();
            team.assignment
                .update(f, team.phi, self.time, followers, &team.slots, team.phi)
        };
        if switched {
            self.switch_events.push(SwitchEvent {
                time: self.time,
                team: ti,
                slots: team.assignment.slot_of.clone(),
            });
        }
        for (fi, &ri) in team.followers.iter().enumerate() {
            self.robots[ri].slot = team.assignment.slot_of[fi];
        }
        team.hold_phi = match team.assignment.plan {
            Some(plan) if plan.anticipating => plan.turn.heading_after.to_angle(),
            _ => team.phi,
        };
        // What each follower aims at moves continuously: towards its goal (its slot or, in a planned
        // turn, its slot after the turn) at no more than `TARGET_SPEED_FACTOR` times the robots' top
        // speed, so a switch, a size change or a column blend never moves it by a jump. The leader waits
        // for the follower farthest from its goal.
        let glide = TARGET_SPEED_FACTOR * rp.max_v * dt;
        let clear_of_leader = switching::leader_clearance(team.a, &team.slot_offsets);
        // In an anticipated turn a follower lags only by what it could not cover before the leader
        // reaches the meeting point.
        let ahead_of_leader = team.assignment.meeting().map_or(0.0, |s_meet| {
            (s_meet - team.s_projection).max(0.0) * rp.max_v / s.leader.speed
        });
        let mut worst: f64 = 0.0;
        for (fi, &ri) in team.followers.iter().enumerate() {
            let k = team.assignment.slot_of[fi];
            let slot = team.slots[k - 1];
            let goal = team.assignment.goal(k, slot, &ahead);
            let r = &mut self.robots[ri];
            let mut next = r.target + (goal - r.target).clamp_length_max(glide);
            if team.assignment.anticipating() {
                // On its way to the slot after a turn the target goes round the leader, not through it.
                next = switching::clear_of(next, lp.pos(), clear_of_leader);
            }
            r.target += (next - r.target).clamp_length_max(glide);
            r.slot_error_seen = seen[ri].pos().distance(slot);
            worst = worst.max(seen[ri].pos().distance(goal) - ahead_of_leader);
        }

        // 3. Leader carrot (SPEC 10).
        let l = &s.leader;
        team.speed_fraction = if worst <= l.lag_slow {
            1.0
        } else {
            let u = ((worst - l.lag_slow) / (l.lag_stop - l.lag_slow)).min(1.0);
            1.0 - u * (1.0 - l.min_speed_fraction)
        };
        if team.mode.is_blocked() {
            team.s_carrot = team.s_projection.min(team.s_carrot);
        } else {
            let speed = l.speed * team.speed_fraction;
            team.s_carrot = (team.s_carrot + speed * dt)
                .min(team.s_projection + l.lookahead)
                .min(team.path.length());
            team.s_carrot = team.s_carrot.max(team.s_projection.min(team.path.length()));
        }
        let (carrot, tangent) = team.path.point_and_tangent_at(team.s_carrot);
        let at_end = team.s_carrot >= team.path.length() - 1e-9;
        if team.arrived_at.is_none() && at_end && lp.pos().distance(team.path.end()) <= l.goal_tolerance {
            team.arrived_at = Some(self.time);
        }
        let leader = &mut self.robots[lead];
        leader.target = carrot;
        let moving = !at_end && !team.mode.is_blocked();
        leader.ref_velocity = match (moving, tangent) {
            (true, Some(tan)) => tan * l.speed * team.speed_fraction,
            _ => DVec2::ZERO,
        };
    }

    /// Steers robot `i`; `k_ref` is the reference filter's gain `dt / (reference_filter + dt)` (1 without).
    fn control_robot(&mut self, i: usize, dt: f64, k_ref: f64) {
        let s = &self.scenario;
        let pf = &s.potential;
        let c = &s.control;
        let rp = &s.robot;
        let me = self.seen[i];
        let p = me.pos();
        let h = self.seen_heading(i);
        let (team_idx, role) = (self.robots[i].team, self.robots[i].role);
        // (A follower's `slot_error_seen` was set with its target, in `update_team`.)
        let target = self.robots[i].target;

        // Potential field (SPEC 5). Attraction is planned in the seen frame; repulsion comes from the
        // true pose, as a range sensor on the robot would measure it (see `step`).
        let mut f_att = potential::attractive(p, target, pf.k_a, pf.eps);
        // A follower whose way to its slot runs through its own leader walks around it (see
        // `potential::detour`), at the leader's field's reach, pulled as hard as toward the slot.
        if role != Role::Leader {
            let lead = self.positions[self.teams[team_idx].leader];
            let offset = self.robots[i].pose.pos() - p;
            let block = 2.0 * (rp.radius + s.formation.margin);
            if let Some(via) = potential::detour(p, target, lead - offset, block, 2.0 * rp.radius + pf.d0) {
                f_att = (via - p).normalize_or_zero() * f_att.length();
            }
        }
        let mut f_rep = DVec2::ZERO;
        let reach = 2.0 * rp.radius + pf.d0;
        let robot_keep = (2.0 * s.formation.margin - GOVERNOR_STOP).max(0.0);
        let positions = &self.positions;
        let robots = &self.robots;
        let truth = robots[i].pose;
        let q = truth.pos();
        // Read only where an object is near (the governor, a direction's fallback): a follower out in
        // the open needs no sine and cosine of its true heading.
        let cached = robots[i].heading;
        let h_true = || cached.unwrap_or_else(|| truth.heading());
        let near = &mut self.near_scratch;
        near.clear();
        self.grid.for_each_near(q, reach, |j| {
            if j == i {
                return;
            }
            let rho = q.distance(positions[j]) - 2.0 * rp.radius;
            if rho < pf.d0 {
                // The governor counts every robot: a leader must not run its own follower over.
                // Robots are kept `2 margin` apart: the governor's stop is that much farther out for them.
                near.push((
                    rho - robot_keep,
                    (positions[j] - q).try_normalize().unwrap_or_else(h_true),
                ));
                // A leader leaves room-keeping to its own followers; it still avoids other teams.
                if !(role == Role::Leader && robots[j].team == team_idx) {
                    f_rep +=
                        potential::repulsive(rho, potential::away_from(q, positions[j]), pf.k_r, pf.d0, pf.rho_min);
                }
            }
        });
        // A follower in its own leader's way (ahead of it, within d0 and inside the lane its body sweeps)
        // steps aside, off the lane to the side it is already on: the leader's governor stops it for the
        // follower, and the follower's way to a slot behind the leader runs through it, so neither
        // would move otherwise.
        if role != Role::Leader {
            let lead = self.teams[team_idx].leader;
            let rel = q - positions[lead];
            if rel.length() - 2.0 * rp.radius < pf.d0 {
                let lh = robots[lead].true_heading();
                let lane = 2.0 * rp.radius + 2.0 * s.formation.margin;
                let lateral = lh.perp_dot(rel);
                if rel.dot(lh) > 0.0 && lateral.abs() < lane {
                    let side = if lateral >= 0.0 { 1.0 } else { -1.0 };
                    f_rep += lh.perp() * side * pf.k_a * (lane - lateral.abs());
                }
            }
        }
        // Obstacles within `d0` repel the robot from where it will be `lead_time` ahead (SPEC 5 with a
        // lead): a robot heading at a wall is pushed off earlier, one moving away from it later, which
        // damps the wall-to-wall swing of a nonholonomic robot in a narrow passage. The governor still
        // brakes on the clearance where the robot is.
        let range = pf.d0 + rp.radius;
        let lead = robots[i].v * pf.lead_time;
        let mut lead_point = None;
        let obstacles = &self.obstacles;
        obstacles.for_each_within_probed(&mut self.robots[i].probe_field, q, range + lead.abs(), |k, cl| {
            if cl.signed_distance <= range {
                let rho = cl.signed_distance - rp.radius;
                let toward = (cl.point - q).try_normalize().unwrap_or_else(h_true);
                near.push((rho, if cl.signed_distance < 0.0 { -toward } else { toward }));
            }
            let qp = *lead_point.get_or_insert_with(|| q + h_true() * lead);
            let at_lead = if lead == 0.0 { cl } else { obstacles.closest_of(k, qp) };
            let mut away = potential::away_from(qp, at_lead.point);
            if at_lead.signed_distance < 0.0 {
                away = -away;
            }
            // A follower is repelled from an obstacle only where it is closer to it than its slot is: the
            // sizing places slots `formation.margin` clear of a gap's walls, and a field reaching `d0`
            // from them would push every follower off its slot, from wall to wall (the paper's field
            // departs here, see `docs/scenarios.md`, `[potential]`). A leader keeps the full `d0`.
            // Beyond `d0` nothing repels, whatever the slot: the slot's clearance is queried only nearer.
            let rho = at_lead.signed_distance - rp.radius;
            let reach = if role == Role::Leader || rho >= pf.d0 {
                pf.d0
            } else {
                let slot = obstacles.closest_of(k, target).signed_distance - rp.radius;
                // (`max` then `min`, not `clamp`: a margin may exceed d0, and then d0 holds.)
                slot.max(s.formation.margin).min(pf.d0)
            };
            f_rep += potential::repulsive(rho, away, pf.k_r, reach, pf.rho_min);
        });
        let (fwd, back) = if near.is_empty() {
            (1.0, 1.0)
        } else {
            governor(&self.scenario, h_true(), near)
        };
        // Local minima: far from the target yet not moving for `stuck_time` -> slide sideways along the
        // repulsion's tangent (a fixed side per episode, alternating between episodes) for `stuck_time`.
        let robot = &mut self.robots[i];
        let far = p.distance(target) > pf.stuck_distance;
        if far && robot.v.abs() < 0.05 * rp.max_v && robot.escape_time <= 0.0 {
            robot.stuck_time += dt;
        } else {
            robot.stuck_time = (robot.stuck_time - dt).max(0.0);
        }
        if robot.stuck_time > pf.stuck_time {
            robot.stuck_time = 0.0;
            robot.escape_time = pf.stuck_time;
            robot.escape_sign = -robot.escape_sign;
        }
        let mut force = f_att + f_rep;
        robot.escaping = robot.escape_time > 0.0;
        if robot.escaping {
            robot.escape_time -= dt;
            let base = f_rep
                .try_normalize()
                .or_else(|| f_att.try_normalize())
                .unwrap_or(DVec2::X);
            force += base.perp() * robot.escape_sign * f_att.length().max(pf.max_step * 0.5);
        }
        // The waypoint moves continuously: the field's can swing across a gap from one step to the next
        // (its repulsion turns with the nearest point), and the tracked point follows it at a bounded speed.
        let field_waypoint = potential::safe_waypoint(p, force, pf.max_step);
        let reach = WAYPOINT_SPEED_FACTOR * rp.max_v * dt;
        let waypoint = robot.waypoint + (field_waypoint - robot.waypoint).clamp_length_max(reach);
        robot.force_attractive = f_att;
        robot.force_repulsive = f_rep;
        robot.waypoint_step = waypoint.distance(robot.waypoint);
        robot.waypoint = waypoint;

        // Reference motion of the waypoint (SPEC 6): the target's filtered velocity.
        if role != Role::Leader {
            let vt = match robot.prev_target {
                Some(prev) => (target - prev) / dt,
                None => robot.ref_velocity,
            };
            robot.ref_velocity += (vt - robot.ref_velocity) * k_ref;
        }
        robot.prev_target = Some(target);
        let v_w = robot.ref_velocity.length().min(rp.max_v);
        let hold_heading = match role {
            Role::Leader => me.theta,
            Role::Follower(_) => self.teams[team_idx].hold_phi,
        };
        let motion_heading = if v_w > c.still_speed {
            robot.motion_heading.angle(robot.ref_velocity)
        } else {
            hold_heading
        };
        let omega_w = match robot.ref_heading {
            Some(prev) if v_w > c.still_speed => {
                let raw = (wrap(motion_heading - prev) / dt).clamp(-rp.max_omega, rp.max_omega);
                robot.ref_omega + (raw - robot.ref_omega) * k_ref
            }
            _ => 0.0,
        };
        robot.ref_omega = omega_w;
        robot.ref_heading = Some(motion_heading);
        let to_wp = waypoint - p;
        let d = to_wp.length();
        // The bearing's atan2 only where it is used (a close waypoint of a moving reference needs none).
        let bearing = || to_wp.y.atan2(to_wp.x);
        let theta_w = if v_w <= c.still_speed {
            if d > 0.05 { bearing() } else { hold_heading }
        } else if d >= c.far_distance {
            bearing()
        } else if d > c.far_distance * 0.5 {
            let u = (d - c.far_distance * 0.5) / (c.far_distance * 0.5);
            wrap(motion_heading + u * wrap(bearing() - motion_heading))
        } else {
            motion_heading
        };
        let err = control::tracking_error_along(me, h, waypoint, theta_w);
        let trig_te = control::sin_cos(err[2]);
        let (v_raw, om_raw) = control::kanayama_with(err, trig_te, v_w, omega_w, c.k1, c.k2, c.k3);
        let (pv, pom) = robot.command;
        // Speed governor: nothing ahead closer than d0 is approached faster than its clearance allows,
        // so a robot whose heading cannot turn away in time slows instead of hitting (SPEC 5's waypoint
        // alone cannot stop a nonholonomic robot).
        // The governor has the last word: it brakes harder than `max_accel` when an object is closer than
        // the robot could stop in (within d0 a robot at speed may need more than d0 to stop).
        let mut v_f = v_raw.clamp(-rp.max_v, rp.max_v);
        let mut om_f = om_raw.clamp(-rp.max_omega, rp.max_omega);
        if rp.max_accel > 0.0 {
            v_f = v_f.clamp(pv - rp.max_accel * dt, pv + rp.max_accel * dt);
        }
        // Inside the stop distance on both sides the robot holds midway between the two demands.
        let (lo, hi) = (-rp.max_v * back, rp.max_v * fwd);
        v_f = if lo <= hi { v_f.clamp(lo, hi) } else { 0.5 * (lo + hi) };
        if rp.max_alpha > 0.0 {
            om_f = control::brake_turn(om_f, omega_w, err[2], rp.max_alpha);
            om_f = om_f.clamp(pom - rp.max_alpha * dt, pom + rp.max_alpha * dt);
        }
        robot.error = err;
        robot.command = (v_f, om_f);
        if c.active_kinematic_law() == KinematicLaw::Paper && d < c.adapt_radius && v_w > c.still_speed {
            // Adapt only near a moving waypoint, where the tracking error reflects the model's error and
            // not the approach to a distant slot (the law's Lyapunov argument is local).
            robot.kinematic.adapt_with(err, trig_te.0, v_f, om_f, c, dt);
        }
        robot.wheel_command = robot.kinematic.wheel_commands(v_f, om_f);
    }

    /// The plant's disturbance torque on the [right, left] wheels at time `t` (eq 6's `tau_d`), N m: the
    /// same for every robot, so computed once per step.
    fn disturbance(&self, t: f64) -> [f64; 2] {
        let pl = &self.scenario.plant;
        let tau = pl.disturbance_torque;
        // Without a wave, `amplitude * sin` is a signed zero and `tau +- wave` is `tau`, unless `tau` is -0.0
        // (then the sums' signs follow the sine's): only then is the sine needed for the same bits.
        if pl.disturbance_amplitude == 0.0 && !(tau == 0.0 && tau.is_sign_negative()) {
            return [tau, tau];
        }
        let wave = pl.disturbance_amplitude * (std::f64::consts::TAU * pl.disturbance_frequency * t).sin();
        [tau + wave, tau - wave]
    }

    fn move_robot(&mut self, i: usize, dt: f64, tau_d: [f64; 2]) {
        let s = &self.scenario;
        let c = &s.control;
        let robot = &mut self.robots[i];
        match c.level {
            ControlLevel::Kinematic | ControlLevel::Adaptive => {
                robot.wheels = robot.wheel_command;
                robot.torque = [0.0; 2];
            }
            ControlLevel::Dynamic => {
                let thetadot_est = self.nominal_geometry.body_speeds(robot.wheels).1;
                let thetadot_true = self.plant_geometry.body_speeds(robot.wheels).1;
                let (rest, damping) =
                    robot
                        .torque_layer
                        .torque_terms(c, robot.wheel_command, robot.wheels, thetadot_est, dt);
                let new = dynamics::step_wheels(
                    &self.plant_matrices,
                    robot.wheels,
                    thetadot_true,
                    damping,
                    rest,
                    tau_d,
                    dt,
                );
                robot.torque_layer.adapt(c, new, dt);
                robot.torque = [rest[0] - damping[0] * new[0], rest[1] - damping[1] * new[1]];
                robot.wheels = new;
            }
        }
        let (du_r, du_l) = match &self.noise {
            Some(n) => (n.sample(&mut self.rng), n.sample(&mut self.rng)),
            None => (s.noise.wheel_mean, s.noise.wheel_mean),
        };
        let g = self.plant_geometry;
        let (v, om) = robot::body_speeds(
            g.wheel_radius * robot.wheels[0] + du_r,
            g.wheel_radius * robot.wheels[1] + du_l,
            g.separation,
        );
        // Dead reckoning uses the robot's model of its wheels: the nominal one, or the `motion` law's
        // estimates, which calibrate it wherever the pose is fixed absolutely.
        let (ve, ome) = if c.active_kinematic_law() == KinematicLaw::Motion {
            robot.kinematic.body_speeds(robot.wheels)
        } else {
            self.nominal_geometry.body_speeds(robot.wheels)
        };
        let before = robot.pose.pos();
        robot.pose = robot.pose.integrate(v, om, dt);
        robot.estimate = robot.estimate.integrate(ve, ome, dt);
        if robot.fix_steps_left > 0 {
            robot.fix_steps_left -= 1;
            let [dx, dy, dtheta] = robot.fix_step;
            let e = robot.estimate;
            robot.estimate = Pose::new(e.x + dx, e.y + dy, wrap(e.theta + dtheta));
        }
        // Every step, the leader's true heading places its team's frame (`measure`), and the controllers
        // read the headings `noise.localization` names; the others only now and then.
        let seen_truth = s.noise.localization == Localization::GroundTruth;
        robot.heading = (seen_truth || robot.role == Role::Leader).then(|| robot.pose.heading());
        robot.estimate_heading = (!seen_truth).then(|| robot.estimate.heading());
        robot.v = v;
        robot.omega = om;
        robot.path_length += robot.pose.pos().distance(before);
    }

    /// `fused` localization: each robot's estimate moves `fix_gain` of the way to an absolute fix of its
    /// true pose (Gaussian position and heading noise), a constant-gain complementary filter: the
    /// steady-state form of a Kalman filter whose odometry error is a random walk, with the gain as its
    /// one parameter. The correction is spread evenly over the steps until the next fix, on top of the
    /// dead reckoning, so the pose the controllers see moves continuously: a jump every fix would jump
    /// their tracking errors, and with them the commands.
    fn fix_estimates(&mut self) {
        let n = &self.scenario.noise;
        let (gain, sigma, sigma_theta) = (n.fix_gain, n.fix_sigma, n.fix_heading_sigma);
        let steps = self.fix_every.unwrap_or(1);
        let per_step = 1.0 / steps as f64;
        for r in &mut self.robots {
            let z: [f64; 3] = std::array::from_fn(|_| self.rng.sample(StandardNormal));
            let fix = DVec2::new(r.pose.x + sigma * z[0], r.pose.y + sigma * z[1]);
            let d = (fix - r.estimate.pos()) * gain * per_step;
            let dtheta = gain * wrap(r.pose.theta + sigma_theta * z[2] - r.estimate.theta) * per_step;
            r.fix_step = [d.x, d.y, dtheta];
            r.fix_steps_left = steps;
        }
    }

    /// Collisions, separations and formation error on the true poses.
    fn measure(&mut self) {
        let rp = &self.scenario.robot;
        let radius = rp.radius;
        self.positions.clear();
        self.positions.extend(self.robots.iter().map(|r| r.pose.pos()));
        let mut contacts = std::mem::take(&mut self.contacts_scratch);
        contacts.clear();
        let mut min_sep = f64::INFINITY;
        let positions = &self.positions;
        let diameter = 2.0 * radius;
        if positions.len() < spatial::SCAN_ALL_BELOW {
            // The grid would visit every point: the same pairs, in the same order, without it.
            for (i, p) in positions.iter().enumerate() {
                for (j, q) in positions.iter().enumerate().skip(i + 1) {
                    let sep = p.distance(*q) - diameter;
                    min_sep = min_sep.min(sep);
                    if sep < 0.0 {
                        contacts.push((i as u32, j as u32));
                    }
                }
            }
        } else {
            let mut pair = |i: usize, j: usize| {
                let sep = positions[i].distance(positions[j]) - diameter;
                min_sep = min_sep.min(sep);
                if sep < 0.0 {
                    contacts.push((i as u32, j as u32));
                }
            };
            let reach = 2.0 * radius + 1.0;
            let grid = &mut self.measure_grid;
            grid.set_cell_size(reach);
            grid.rebuild(positions);
            for (i, p) in positions.iter().enumerate() {
                grid.for_each_near(*p, reach, |j| {
                    if j > i {
                        pair(i, j);
                    }
                });
            }
        }
        contacts.sort_unstable();
        let st = &mut self.stats;
        st.min_separation = st.min_separation.min(min_sep);
        st.collisions_robot_robot += contacts
            .iter()
            .filter(|c| st.contacts_rr.binary_search(c).is_err())
            .count();
        self.contacts_scratch = std::mem::replace(&mut st.contacts_rr, contacts);
        let mut ob_contacts = std::mem::take(&mut self.contacts_ro_scratch);
        ob_contacts.clear();
        // Only a robot that may be closer than the closest approach so far (or touching) needs the query.
        let need = radius + st.min_clearance.max(0.0);
        for (i, p) in self.positions.iter().enumerate() {
            let probe = &mut self.robots[i].probe_true;
            if probe.bound(*p) >= need {
                continue;
            }
            let nearest = self.obstacles.nearest(*p);
            probe.set(*p, nearest.map_or(f64::INFINITY, |(_, d)| d));
            if let Some((oi, d)) = nearest {
                let clearance = d - radius;
                st.min_clearance = st.min_clearance.min(clearance);
                if clearance < 0.0 {
                    ob_contacts.push((i as u32, oi as u32));
                }
            }
        }
        ob_contacts.sort_unstable();
        st.collisions_robot_obstacle += ob_contacts
            .iter()
            .filter(|c| st.contacts_ro.binary_search(c).is_err())
            .count();
        self.contacts_ro_scratch = std::mem::replace(&mut st.contacts_ro, ob_contacts);

        // Formation error: each follower against its slot placed on the leader's true pose.
        let spacing = formation::column_spacing(&self.scenario.formation, radius);
        let mut all_formed = true;
        let mut sq = 0.0;
        let mut count = 0usize;
        let mut worst: f64 = 0.0;
        for team in &self.teams {
            let lp = self.robots[team.leader].pose;
            let frame = formation::Frame::along(lp.pos(), self.robots[team.leader].true_heading());
            st.a_min_reached = st.a_min_reached.min(team.a);
            for &ri in &team.followers {
                let k = self.robots[ri].slot;
                let poly = frame.slot(team.a, team.slot_offsets[k - 1]);
                let col = frame.column_slot(spacing, k);
                let e = self.robots[ri]
                    .pose
                    .pos()
                    .distance(poly.lerp(col, team.column_weight()));
                self.robots[ri].slot_error = e;
                all_formed &= e < self.scenario.formation.formed_tolerance;
                sq += e * e;
                count += 1;
                worst = worst.max(e);
            }
        }
        if st.formed_at.is_none() && all_formed {
            st.formed_at = Some(self.time);
        }
        if self.scenario.noise.localization.dead_reckoned() {
            for r in &self.robots {
                st.drift_max = st.drift_max.max(r.drift());
            }
        }
        if st.formed_at.is_some() {
            for r in self.robots.iter().filter(|r| r.role != Role::Leader) {
                st.waypoint_jump_max = st.waypoint_jump_max.max(r.waypoint_step);
                st.heading_error_max = st.heading_error_max.max(r.error[2].abs());
            }
            st.formation_error_sq_sum += sq;
            st.formation_error_samples += count;
            st.formation_error_max = st.formation_error_max.max(worst);
        }
    }

    fn check_stop(&mut self) {
        let tol = self.scenario.formation.formed_tolerance;
        if let Some(ti) = self.teams.iter().position(|t| t.mode.is_blocked()) {
            let since = *self.settle_since.get_or_insert(self.time);
            let team = &self.teams[ti];
            let still = std::iter::once(team.leader)
                .chain(team.followers.iter().copied())
                .all(|i| self.robots[i].v.abs() < 0.01);
            if (still || self.time - since >= 5.0)
                && let TeamMode::Blocked(why) = &team.mode
            {
                self.stop = Some(StopReason::Blocked(format!("{}: {why}", team.name)));
            }
        } else if self.teams.iter().all(|t| t.arrived_at.is_some()) {
            let arrived = self.teams.iter().filter_map(|t| t.arrived_at).fold(0.0, f64::max);
            // Settled: every formation back to its full size and every follower on its slot.
            let settled = self
                .teams
                .iter()
                .all(|t| t.a >= self.scenario.formation.a - 1e-9 && t.column_blend == 0.0)
                && self.robots.iter().all(|r| r.role == Role::Leader || r.slot_error < tol);
            if settled || self.time - arrived >= SETTLE_TIMEOUT {
                self.stop = Some(StopReason::GoalReached);
            }
        }
        if self.stop.is_none() {
            let stall = self.scenario.leader.stall_time;
            let stalled = self.teams.iter().position(|t| {
                t.arrived_at.is_none() && !t.mode.is_blocked() && self.time - t.progress_at >= stall - 1e-9
            });
            if let Some(ti) = stalled {
                self.stop = Some(StopReason::Stalled(diagnosis::stalled(self, ti)));
            }
        }
        if self.stop.is_none() && self.time >= self.scenario.duration - 1e-9 {
            self.stop = Some(StopReason::Duration(diagnosis::out_of_time(self)));
        }
    }

    /// Sim time at which the last leader arrived at its path's end (the paper's "elapsed time").
    pub fn elapsed(&self) -> Option<f64> {
        if self.teams.iter().all(|t| t.arrived_at.is_some()) {
            self.teams.iter().filter_map(|t| t.arrived_at).reduce(f64::max)
        } else {
            None
        }
    }
}

/// Fractions of the speed limit a robot heading along `h` may drive at (forwards, backwards): for every obstacle or
/// robot closer than d0 (`near`: clearance rho and unit direction towards it, as the potential field
/// found them) whose direction makes an angle beta with the direction of travel, at most
/// `(rho - GOVERNOR_STOP) / ((d0 - GOVERNOR_STOP) cos beta)`; objects beside or behind it do not limit.
/// Closer than `GOVERNOR_STOP` the fraction turns negative, `2 (rho - GOVERNOR_STOP) / (d0 -
/// GOVERNOR_STOP)`: the robot must back off, in proportion to how far inside it is (twice as steeply as it
/// approaches, which the time step's bound, `Scenario::max_dt`, keeps from overshooting the stop distance
/// in one step), so a plant that does
/// not hold a zero command exactly (the torque level's wheels, a spin on the spot, a slip) cannot creep
/// in. The back-off does not shrink with the object's angle: a slip pushing the robot along its heading
/// closes on an object beside it by the same `cos beta` that the back-off opens, so they balance at a
/// depth that does not grow as the object moves to the side (`Scenario::max_wheel_mean`).
fn governor(s: &Scenario, h: DVec2, near: &[(f64, DVec2)]) -> (f64, f64) {
    let d0 = s.potential.d0;
    let (mut fwd, mut back): (f64, f64) = (1.0, 1.0);
    for &(rho, toward) in near {
        let cos_b = h.dot(toward);
        let inside = rho - GOVERNOR_STOP;
        let cap = if inside >= 0.0 {
            (inside / ((d0 - GOVERNOR_STOP) * cos_b.abs().max(1e-6))).min(1.0)
        } else {
            (2.0 * inside / (d0 - GOVERNOR_STOP)).max(-1.0)
        };
        if cos_b > 0.0 {
            fwd = fwd.min(cap);
        } else {
            back = back.min(cap);
        }
    }
    (fwd, back)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_cast_to_usize_floors() {
        // The station indices rely on it: `x as usize` truncates, which is the floor at and above zero,
        // and saturates to 0 below it, where the floor's cast saturates too.
        let mut xs = vec![0.0, -0.0, 0.5, 0.999_999_999, 1.0, 7.3, -0.3, -1.0, -5.5, 1e300, -1e300];
        xs.extend([
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
        ]);
        xs.extend((0..1000).map(|k| (k as f64 - 500.0) * 0.0137));
        for x in xs {
            assert_eq!(x.floor() as usize, x as usize, "{x}");
        }
    }
}
