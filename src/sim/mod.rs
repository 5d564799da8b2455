//! The simulation core: a [`World`] built from a validated [`Scenario`] (`build`), advanced only by
//! [`World::step`]. Pure Rust on glam + parry2d + rand; no GPU, window, UI or wall clock.
//!
//! One step (docs/METHOD.md §1-10) is a sequence of stages, each in its own file:
//! 1. `team`: each team's leader senses obstacles and the formation size `a` follows what the gaps
//!    allow (`sizing`), rate-limited, with the column fallback or a stop when nothing fits; the VRc and
//!    the slots are placed (`formation`) and followers are (re)assigned to slots (`switching`); the
//!    leader's carrot advances along its path (`leader`), slowed when followers lag;
//! 2. `safety`: every robot's target gets the potential field's repulsion (`potential`) and becomes a
//!    safe waypoint, and the speed governor caps the speed toward whatever is within `d0`;
//!    `method`: a follower of a method that drives by velocity (`l-psi`, `consensus`) gets that
//!    velocity plus the repulsion as its command instead;
//! 3. `tracking`: Kanayama tracking turns the waypoint into (v, omega) under the robot's limits and the
//!    governor's caps, and the kinematic layer into wheel commands (`control`);
//! 4. `plant`: the wheels follow instantly (`kinematic`, `adaptive`) or through the dynamic model and
//!    the adaptive torque layer (`dynamic`); wheel slip moves the true pose while the encoders move the
//!    estimate (`robot`), and `fused` localization corrects it with absolute fixes;
//! 5. `measure`: collisions, separations and formation error are measured on the true poses, and the
//!    run stops when its goal is reached, a team is blocked or stalls, or its time is up.
//!
//! Controllers see the pose named by `noise.localization`: every robot's estimate (shared with its team,
//! as over the paper's network), that estimate corrected by absolute fixes (`fused`), or the true one. The leader's heading reference `phi_L` is its own
//! (seen) heading, unsmoothed: it is already smooth (rate- and acceleration-limited) and so never lags a
//! turn on the spot.

pub mod assignment;
mod build;
pub mod catalog;
pub mod control;
mod diagnosis;
pub mod dynamics;
pub mod formation;
pub mod generated;
pub mod leader;
pub mod lidar;
pub mod mapfile;
mod measure;
pub mod method;
pub mod motion;
pub mod obstacle_set;
pub mod obstacles;
pub mod occupancy;
pub mod planner;
mod plant;
mod polygon_check;
pub mod potential;
pub mod random;
pub mod random_world;
pub mod ranges;
pub mod robot;
pub mod rollout;
pub mod route;
mod safety;
pub mod scenario;
pub mod schema;
pub mod shape_index;
pub mod sizing;
pub mod spatial;
pub mod switching;
mod team;
pub mod telemetry;
mod tracking;
mod validate;

use control::{KinematicEstimates, TorqueLayer};
use dynamics::MassParams;
pub use glam::DVec2;
use leader::Path;
use obstacle_set::{DistanceProbe, ObstacleSet};
use rand_chacha::ChaCha12Rng;
use rand_distr::Normal;
use robot::{Geometry, Pose};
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

/// On an arc of the leader's path, no slot moves faster than this share of `robot.max_v`: the leader
/// slows for the outer slots, and the followers keep some speed to close their errors.
pub const ARC_SPEED_SHARE: f64 = 0.8;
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

/// A caller's body speeds for one robot's next step, in place of what its tracking controller asks
/// ([`World::set_command`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandOverride {
    /// Linear speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
    /// Whether the speed governor still caps it (the default a caller should want): without it a
    /// robot drives into whatever it is steered at, and the run counts the collision.
    pub governed: bool,
    /// Whether (v, omega) is added to what the tracking controller asks (a residual,
    /// [`World::add_command`]) instead of replacing it.
    pub residual: bool,
}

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
    /// A caller's command for the next step in place of the tracking controller's
    /// ([`World::set_command`]); taken by that step.
    pub command_override: Option<CommandOverride>,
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
    /// The sideways push of a local-minimum escape (zero outside one), m.
    pub force_escape: DVec2,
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
    /// In a local-minimum escape (docs/METHOD.md §5).
    pub escaping: bool,
    /// Giving way to a moving obstacle whose sweep is within d0: it steers at its safe waypoint
    /// (docs/METHOD.md §5.2).
    pub giving_way: bool,
    /// Past true positions, one every `TRAIL_INTERVAL` s, at most `TRAIL_LENGTH` (oldest first).
    pub trail: std::collections::VecDeque<DVec2>,
    ref_velocity: DVec2,
    /// The direction of `ref_velocity`.
    motion_heading: control::AngleMemo,
    ref_heading: Option<f64>,
    ref_omega: f64,
    theta_ref: Option<f64>,
    /// The reference heading's turn rate at the last step, rad/s.
    theta_ref_rate: f64,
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
    /// The scenario's `goal`, for a team whose leader plans its path (`route`); `None` for a team
    /// that follows the scenario's `path`.
    pub goal: Option<DVec2>,
    /// The plan `path` was made from (a goal team's, while a path reaches its goal).
    pub plan: Option<planner::Plan>,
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
    /// Station `views_first + k` (arc length `(views_first + k) station_spacing`) as measured against
    /// what the leader senses, filled on first use from the first station needed.
    station_views: Vec<sizing::StationView>,
    views_first: usize,
    /// Bounds the leader's distance to the map, so sensing is skipped where nothing is in range.
    sense_probe: obstacle_set::WithinProbes,
    /// The last sizing that changed no constriction, so that an identical one is skipped.
    sense_memo: sizing::SenseMemo,
    pub mode: TeamMode,
    /// Obstacles the leader currently senses (indices into what it senses them in: the map, or its
    /// scan's surfaces with a lidar, [`World::perceived`]).
    pub sensed: Vec<usize>,
    /// What the moving obstacles the leader senses allow this step, and where one makes it wait.
    pub moving: sizing::MovingNeed,
    /// When the leader began to wait for a moving obstacle, and whether a goal team has replanned
    /// round it in this wait ([`World::replan_round_waits`]).
    pub waiting_since: Option<f64>,
    pub replanned_in_wait: bool,
    /// Fraction of the cruise speed the leader drives at (lag slowdown).
    pub speed_fraction: f64,
    /// The leader's commanded body speeds of the last step (v m/s, omega rad/s), as the team shares
    /// them with the formation method.
    pub leader_command: (f64, f64),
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

    /// Whether the formation stands at its nominal size `a_nominal`: neither shrunk for a
    /// constriction nor blending into a column.
    pub fn at_full_size(&self, a_nominal: f64) -> bool {
        self.a >= a_nominal - 1e-9 && self.column_blend == 0.0
    }

    /// This step's measuring stations along the path ahead (point and direction of travel).
    pub fn stations(&self) -> &[sizing::StationView] {
        self.station_views.get(self.stations.clone()).unwrap_or(&[])
    }

    /// Drops the measured stations (the map, the path or the sizing's parameters changed).
    fn forget_stations(&mut self) {
        self.station_views.clear();
        self.views_first = 0;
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
    /// The run's one RNG: ChaCha12, seeded from `scenario.seed` (named, so a rand release cannot
    /// change what a seed gives).
    rng: ChaCha12Rng,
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
    near_scratch: Vec<safety::Near>,
    seen: Vec<Pose>,
    positions: Vec<DVec2>,
    /// The formation method `scenario.formation.method` names.
    method: std::sync::Arc<dyn method::FormationMethod>,
    /// Each team as its method sees it this step (`method::Member`; empty for a method that tracks
    /// slots).
    team_members: Vec<Vec<method::Member>>,
    settle_since: Option<f64>,
    /// Steps between two trail points: [`trail_every`] of the scenario's `dt`.
    trail_every: u64,
    /// Each robot's last scan with `sensing.model = "lidar"` (empty with `oracle`).
    pub scans: Vec<lidar::Scan>,
    /// When the next scans are due, s.
    next_scan: f64,
    /// The scanners' range noise: a stream of its own, so that a lidar leaves every other draw as it is.
    lidar_rng: ChaCha12Rng,
    /// Advanced by every change of the obstacles ([`World::map_generation`]).
    map_generation: u64,
    /// The generation the goal teams' plans were made on.
    routes_generation: u64,
    /// This world is a rollout of another ([`rollout`]): the turns it plans are not rolled out again.
    in_rollout: bool,
}

impl World {
    /// A world at t = 0 from a scenario; the scenario is validated first.
    pub fn new(scenario: Scenario) -> Result<Self, ScenarioError> {
        let source = if scenario.name.is_empty() {
            "scenario".to_owned()
        } else {
            scenario.name.clone()
        };
        scenario.validate(&source)?;
        let mut w = Self::new_unchecked(scenario);
        w.plan_at_start(&source)?;
        Ok(w)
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
        self.see();
        self.scan_if_due();
        self.replan_if_map_changed();
        self.replan_round_waits();
        for ti in 0..self.teams.len() {
            self.update_team(ti, dt);
        }
        self.sense_neighbours();
        let k_ref = self.scenario.control.reference_gain(dt);
        self.gather_members();
        for i in 0..self.robots.len() {
            let caps = self.safe_waypoint(i, dt);
            self.drive_by_method(i, dt);
            self.track(i, dt, k_ref, caps);
        }
        self.move_robots(dt);
        self.measure();
        self.check_stop();
        self.roll_out_fresh_plans();
    }

    /// The poses the controllers see this step (`noise.localization`).
    fn see(&mut self) {
        let odometry = self.scenario.noise.localization.dead_reckoned();
        self.seen.clear();
        self.seen
            .extend(self.robots.iter().map(|r| if odometry { r.estimate } else { r.pose }));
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
