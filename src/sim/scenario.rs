//! The scenario file: every tunable of a run, with units, defaults and valid ranges, and its validation.
//!
//! A scenario is TOML read with serde (`deny_unknown_fields`); every field not written takes the default
//! documented on it and in `docs/scenarios.md`. [`Scenario::validate`] rejects out-of-range, non-finite,
//! empty or degenerate values before a run starts, naming the field. `--set KEY=VALUE` overrides go through
//! [`apply_overrides`], which edits the fully-defaulted TOML tree by dotted path and re-validates.

pub use super::obstacles::Obstacle;
use super::occupancy::OccupancyMap;
pub use super::occupancy::{MapMode, MapParams};
use super::{DISTURBANCE_HELD, DISTURBANCE_LEARNT, GOVERNOR_STOP, MAX_TURN_PER_STEP};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;

/// Why a scenario was rejected: where it came from, which field, what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{source_name}: cannot read scenario: {message}")]
    Io { source_name: String, message: String },
    #[error("{source_name}: {message}")]
    Parse { source_name: String, message: String },
    #[error("{source_name}: field `{field}`: {message}")]
    Invalid {
        source_name: String,
        field: String,
        message: String,
    },
    #[error("--set `{assignment}`: {message}")]
    Override { assignment: String, message: String },
    #[error(
        "unknown scenario `{0}`: not a built-in (see `vrcsim scenarios`) and no such file; give a built-in name or a path to a .toml file"
    )]
    Unknown(String),
}

/// Largest accepted scenario file, bytes.
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;
/// Most robots one scenario may hold.
pub const MAX_ROBOTS: usize = 10_000;
/// Most polygon vertices one scenario may hold, over all obstacles.
pub const MAX_VERTICES: usize = 100_000;
/// Every coordinate (start poses, paths, obstacles, map) lies within this of the origin, m.
pub const MAX_COORD: f64 = 1e6;
/// A start heading lies within this of 0, rad (any angle is one of these, wrapped).
pub const MAX_ANGLE: f64 = 1e3;
/// Most steps one run may take: `duration / dt` is at most this.
pub const MAX_STEPS: f64 = 1e8;

/// A whole scenario (the TOML file's top level).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name shown in the UI and the summary.
    #[serde(default)]
    pub name: String,
    /// One line saying what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Integration step, s. Default 0.01, range (0, 0.1].
    #[serde(default = "d_dt")]
    pub dt: f64,
    /// Longest simulated time, s; the run stops earlier when the goal is reached. Default 60, range (0, 1e6].
    #[serde(default = "d_duration")]
    pub duration: f64,
    /// Seed of the run's one RNG (wheel-slip noise). Default 1.
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// The map: the rectangle drawn (default: the bounding box of everything plus 1 m) and an optional
    /// occupancy image whose occupied pixels are obstacles.
    #[serde(default)]
    pub map: Option<MapParams>,
    #[serde(default)]
    pub robot: RobotParams,
    #[serde(default)]
    pub plant: PlantParams,
    #[serde(default)]
    pub formation: FormationParams,
    #[serde(default)]
    pub sensing: SensingParams,
    #[serde(default)]
    pub potential: PotentialParams,
    #[serde(default)]
    pub control: ControlParams,
    #[serde(default)]
    pub noise: NoiseParams,
    #[serde(default)]
    pub leader: LeaderParams,
    #[serde(default)]
    pub planner: PlannerParams,
    /// Formations on the map: each a leader with its path and its followers.
    #[serde(default)]
    pub teams: Vec<Team>,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

fn d_dt() -> f64 {
    0.01
}
fn d_duration() -> f64 {
    60.0
}
fn d_seed() -> u64 {
    1
}

/// Nominal robot: what the controllers believe (docs/METHOD.md §1). Kobuki-like defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Body radius (collision footprint), m. Default 0.15, range [0.01, 5].
    pub radius: f64,
    /// Wheel radius r, m. Default 0.035, range [0.001, 1].
    pub wheel_radius: f64,
    /// Wheel separation L, m. Default 0.23, range [0.01, 5].
    pub wheel_separation: f64,
    /// Linear speed limit, m/s. Default 0.7 (Kobuki), range (0, 20].
    pub max_v: f64,
    /// Angular speed limit, rad/s. Default pi (180 deg/s, Kobuki), range (0, 50].
    pub max_omega: f64,
    /// Linear acceleration limit, m/s^2; 0 means none. Default 2, range [0, 100].
    pub max_accel: f64,
    /// Angular acceleration limit, rad/s^2; 0 means none. Default 10, range [0, 1000].
    pub max_alpha: f64,
    /// Body (chassis) mass m_c, kg. Default 2.2, range (0, 1000].
    pub mass_body: f64,
    /// Mass of one wheel with its motor m_w, kg. Default 0.1, range (0, 100].
    pub mass_wheel: f64,
    /// Body inertia about the centre of mass I_c, kg m^2. Default 0.02, range (0, 1000].
    pub inertia_body: f64,
    /// Wheel inertia about its axle I_w, kg m^2. Default 5e-5, range (0, 10].
    pub inertia_wheel: f64,
    /// Wheel inertia about a diameter I_m, kg m^2. Default 2.5e-5, range [0, 10].
    pub inertia_wheel_diameter: f64,
    /// Distance from the wheel axle's midpoint to the centre of mass d_c, m. Default 0.02, range [0, 5].
    pub com_offset: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            radius: 0.15,
            wheel_radius: 0.035,
            wheel_separation: 0.23,
            max_v: 0.7,
            max_omega: PI,
            max_accel: 2.0,
            max_alpha: 10.0,
            mass_body: 2.2,
            mass_wheel: 0.1,
            inertia_body: 0.02,
            inertia_wheel: 5e-5,
            inertia_wheel_diameter: 2.5e-5,
            com_offset: 0.02,
        }
    }
}

/// How the simulated robot differs from the nominal one (what the adaptive laws must absorb), and the
/// disturbance torque `tau_d` of eq 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// True wheel radius / nominal. Default 1, range [0.5, 2].
    pub wheel_radius_scale: f64,
    /// True wheel separation / nominal. Default 1, range [0.5, 2].
    pub wheel_separation_scale: f64,
    /// True masses / nominal (m_c and m_w). Default 1, range [0.1, 10].
    pub mass_scale: f64,
    /// True inertias / nominal (I_c, I_w, I_m). Default 1, range [0.1, 10].
    pub inertia_scale: f64,
    /// Constant disturbance torque on each wheel, N m. Default 0, range [-10, 10].
    pub disturbance_torque: f64,
    /// Amplitude of a sinusoidal disturbance torque on each wheel (opposite phase left/right), N m.
    /// Default 0, range [0, 10].
    pub disturbance_amplitude: f64,
    /// Frequency of that sinusoid, Hz. Default 0.5, range [0, 100].
    pub disturbance_frequency: f64,
}

impl PlantParams {
    /// The nominal robot: no mismatch, no disturbance (the default).
    pub const NOMINAL: Self = Self {
        wheel_radius_scale: 1.0,
        wheel_separation_scale: 1.0,
        mass_scale: 1.0,
        inertia_scale: 1.0,
        disturbance_torque: 0.0,
        disturbance_amplitude: 0.0,
        disturbance_frequency: 0.5,
    };

    /// The largest torque the disturbance puts on a wheel, `|disturbance_torque| +
    /// disturbance_amplitude`, N m (what [`Scenario::max_disturbance`] bounds).
    pub fn disturbance_peak(&self) -> f64 {
        self.disturbance_torque.abs() + self.disturbance_amplitude
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::NOMINAL
    }
}

/// Slot-assignment policy when the leader turns (docs/METHOD.md §9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Switching {
    /// Follower k always tracks slot k.
    Off,
    /// Mirror the assignment (slot k <-> N+1-k) each time the leader's heading has turned by
    /// `switch_threshold` since the last assignment.
    Paper,
    /// Least total cost assignment (distance plus heading change), with hysteresis.
    Optimal,
    /// Plans each turn of the leader's path before the heading turns: the assignment whose worst
    /// transfer to the formation after the turn is least, with no crossing transfers, and the followers
    /// aimed at their slots after the turn while it lasts.
    Predictive,
}

impl Switching {
    /// Every mode, in the order the panels, the random scenarios and the studies list them.
    pub const ALL: [Switching; 4] = [
        Switching::Off,
        Switching::Paper,
        Switching::Optimal,
        Switching::Predictive,
    ];
}

impl fmt::Display for Switching {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Off => "off",
            Self::Paper => "paper",
            Self::Optimal => "optimal",
            Self::Predictive => "predictive",
        })
    }
}

/// VRc formation and its variable size (docs/METHOD.md §3, 4, 9).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FormationParams {
    /// Nominal distance from the leader to the VRc (circumradius of the formation polygon), m.
    /// Default 1.0 (the paper's), range (0, 20].
    pub a: f64,
    /// Smallest `a` the formation may shrink to, m; the robots-must-not-overlap bound is applied on top.
    /// Default 0.2, range (0, a].
    pub a_min: f64,
    /// Rate at which `a` shrinks towards what a gap needs, m/s. Default 0.4, range (0, 10].
    pub resize_rate: f64,
    /// Rate at which `a` grows back once every robot has cleared the constriction, m/s (slower than
    /// shrinking so followers never jump). Default 0.1, range (0, 10].
    pub restore_rate: f64,
    /// Clearance kept between a robot's body and an obstacle, and between robot bodies, when sizing, m.
    /// Default 0.05, range [0, 2].
    pub margin: f64,
    /// Slot assignment policy: `off`, `paper`, `optimal` or `predictive`. Default `predictive`.
    pub switching: Switching,
    /// Leader heading change that triggers a `paper` switch, rad. Default pi/2, range (0, 2 pi].
    pub switch_threshold: f64,
    /// `optimal`: a new assignment must beat the current one by this cost, m. Default 0.3, range [0, 100].
    pub switch_hysteresis: f64,
    /// `optimal`: weight of the heading change in the cost, m/rad. Default 0.2, range [0, 100].
    pub switch_heading_weight: f64,
    /// `optimal`: seconds between re-assignment checks. Default 0.25, range [0, 60].
    pub switch_interval: f64,
    /// Below the minimal size, fall back to a column (followers in single file behind the leader).
    /// If false the leader stops before the gap. Default true.
    pub column_fallback: bool,
    /// Centre-to-centre spacing in the column, m; 0 means 2 radius + 2 margin + 0.1. Default 0, range [0, 20].
    pub column_spacing: f64,
    /// Slot error below which a follower counts as "in formation" (formed_at_s), m. Default 0.15, range (0, 10].
    pub formed_tolerance: f64,
    /// How each follower is driven to its place: a name from the method registry
    /// ([`method::all`](super::method::all)): `vrc` (the paper's), `l-psi`, `consensus`, or one a program
    /// registered. Default `vrc`.
    pub method: String,
    /// The `l-psi` method's gains (`sim::method::l_psi`).
    pub l_psi: LPsiParams,
    /// The `consensus` method's gains (`sim::method::consensus`).
    pub consensus: ConsensusParams,
}

/// Gains of the separation-bearing method, `formation.method = "l-psi"` (ranges in
/// `sim::method::l_psi`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LPsiParams {
    /// Rate at which the separation l approaches its desired value, 1/s. Default 1, range (0, 20].
    pub alpha1: f64,
    /// Rate at which the bearing psi approaches its desired value, 1/s. Default 1, range (0, 20].
    pub alpha2: f64,
    /// Distance of the controlled point ahead of the follower's axle (Desai's d), m. Default 0.1, range
    /// (0, 1].
    pub offset: f64,
}

impl Default for LPsiParams {
    fn default() -> Self {
        Self {
            alpha1: 1.0,
            alpha2: 1.0,
            offset: 0.1,
        }
    }
}

/// Gains of displacement consensus, `formation.method = "consensus"` (ranges in
/// `sim::method::consensus`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConsensusParams {
    /// Consensus gain, 1/s. Default 1, range (0, 20].
    pub gain: f64,
    /// Distance of the control point ahead of the axle (the Robotarium's projection distance), m.
    /// Default 0.05, range (0, 1].
    pub projection: f64,
}

impl Default for ConsensusParams {
    fn default() -> Self {
        Self {
            gain: 1.0,
            projection: 0.05,
        }
    }
}

impl Default for FormationParams {
    fn default() -> Self {
        Self {
            a: 1.0,
            a_min: 0.2,
            resize_rate: 0.4,
            restore_rate: 0.1,
            margin: 0.05,
            switching: Switching::Predictive,
            switch_threshold: PI / 2.0,
            switch_hysteresis: 0.3,
            switch_heading_weight: 0.2,
            switch_interval: 0.25,
            column_fallback: true,
            column_spacing: 0.0,
            formed_tolerance: 0.15,
            method: "vrc".to_owned(),
            l_psi: LPsiParams::default(),
            consensus: ConsensusParams::default(),
        }
    }
}

/// The leader's obstacle sensing (docs/METHOD.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingParams {
    /// Obstacles whose boundary is within this distance of the leader are sensed, m.
    /// Default 1.5 sin(pi/4) + 0.005 (the paper's), range (0, 100].
    pub detection_radius: f64,
    /// How far ahead of the leader, along its heading, the corridor width is measured, m (the paper's
    /// "safe range"). Default 1.5 sin(pi/4), range [0, detection_radius].
    pub safe_range: f64,
    /// Spacing of the measuring stations along the heading, m. Default 0.1, range [0.01, 10].
    pub station_spacing: f64,
}

impl Default for SensingParams {
    fn default() -> Self {
        let safe = 1.5 * (PI / 4.0).sin();
        Self {
            detection_radius: safe + 0.005,
            safe_range: safe,
            station_spacing: 0.1,
        }
    }
}

/// Potential field (docs/METHOD.md §5, eq 14-15).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PotentialParams {
    /// Attractive gain K_a (dimensionless: 1 puts the waypoint on the target). Default 1, range [0, 100].
    pub k_a: f64,
    /// Repulsive gain K_r, m^3 (force K_r (1/rho - 1/d0)/rho^2 is a displacement in m). Default 0.002,
    /// range [0, 10].
    pub k_r: f64,
    /// Influence distance d0 (surface to surface), m. Default 0.3, range (0.02, 10] (above the speed
    /// governor's stop distance, within which it backs a robot off).
    pub d0: f64,
    /// Attraction dead zone eps, m. Default 0.005, range [0, 1].
    pub eps: f64,
    /// Longest step from a robot to its safe waypoint, m. Default 0.5, range (0, 10].
    pub max_step: f64,
    /// Clearance floor used in 1/rho so nothing divides by zero, m. Default 0.01, range (0, 1].
    pub rho_min: f64,
    /// A robot farther than this from its target, moving slower than 5% of its speed limit, for
    /// `stuck_time` s, is in a local minimum and escapes sideways, m. Default 0.3, range (0, 100].
    pub stuck_distance: f64,
    /// See `stuck_distance`, s. Default 1.5, range (0, 100].
    pub stuck_time: f64,
    /// Obstacles repel a robot from where it will be this long ahead at its speed and heading, s: the
    /// lead damps the swing from wall to wall in a narrow passage. Default 0.2, range [0, 2].
    pub lead_time: f64,
}

impl Default for PotentialParams {
    fn default() -> Self {
        Self {
            k_a: 1.0,
            k_r: 0.002,
            d0: 0.3,
            eps: 0.005,
            max_step: 0.5,
            rho_min: 0.01,
            stuck_distance: 0.3,
            stuck_time: 1.5,
            lead_time: 0.2,
        }
    }
}

/// Controller level (docs/METHOD.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlLevel {
    /// Kanayama with the nominal inverse kinematics; wheel speeds achieved instantly (within limits).
    Kinematic,
    /// Kanayama + adaptive kinematic layer (eq 22, 25) on a velocity-level plant.
    Adaptive,
    /// Adaptive kinematic layer + adaptive torque layer (eq 27-33) on the dynamic model (eq 6).
    Dynamic,
}

impl fmt::Display for ControlLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Kinematic => "kinematic",
            Self::Adaptive => "adaptive",
            Self::Dynamic => "dynamic",
        })
    }
}

impl ControlLevel {
    /// Every level, in the order the panel lists them.
    pub const ALL: [Self; 3] = [Self::Kinematic, Self::Adaptive, Self::Dynamic];
}

/// What the adaptive kinematic layer's estimates a1 = 1/r and a2 = L/(2r) adapt on (at the `adaptive`
/// and `dynamic` levels). See `docs/scenarios.md`, "Adaptation".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KinematicLaw {
    /// The robot's measured motion against its wheel speeds: over each window of
    /// [`control::MOTION_WINDOW_S`](super::control::MOTION_WINDOW_S) the wheels turned `S1`, `S2` and the
    /// pose the controllers see moved `ds`, turned `dtheta`; a normalised least-mean-squares step moves
    /// the estimates towards `S1 = a1 ds`, `S2 = a2 dtheta` (gain `control.motion_gain`). It converges to
    /// the plant's values wherever the pose is absolute (`ground_truth`, `fused`) and stays nominal on
    /// odometry alone, which carries no information about the wheels.
    Motion,
    /// Eq 25 of the paper: `d a1/dt = gamma1 x_E v_f`, `d a2/dt = gamma2 omega_f sin(theta_E) / K2`, on
    /// the tracking errors (near a moving waypoint, `control.adapt_radius`). The tracking errors also
    /// carry the references' lag, so the estimates drift where the model is right.
    Paper,
    /// The estimates stay at their nominal values.
    Off,
}

impl KinematicLaw {
    /// Every law, in the order the panel lists them.
    pub const ALL: [Self; 3] = [Self::Motion, Self::Paper, Self::Off];
}

impl fmt::Display for KinematicLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Motion => "motion",
            Self::Paper => "paper",
            Self::Off => "off",
        })
    }
}

/// Tracking and adaptive controllers (docs/METHOD.md §6-8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// `kinematic`, `adaptive` or `dynamic`. Default `dynamic`.
    pub level: ControlLevel,
    /// Kanayama K1 (along-track gain), 1/s. Default 2, range [0, 100].
    pub k1: f64,
    /// Kanayama K2 (lateral gain), 1/m^2. The lateral error settles like s^2 + K3 s + K2 v^2, so K2 suits
    /// a speed: 40 is well damped around 0.3 m/s. Default 40, range [0, 1e4].
    pub k2: f64,
    /// Kanayama K3 (heading gain), 1/s. Default 4, range [0, 100].
    pub k3: f64,
    /// What the kinematic estimates adapt on: `motion`, `paper` or `off`. Default `motion`.
    pub kinematic_law: KinematicLaw,
    /// The `motion` law's step: the fraction of the way each window moves an estimate towards what the
    /// window measured, when the window's motion is large. Default 0.2, range [0, 1].
    pub motion_gain: f64,
    /// Adaptation gain gamma1 of a1 = 1/r (eq 25, the `paper` law), 1/m^3. Default 20, range [0, 1e4].
    pub gamma1: f64,
    /// Adaptation gain gamma2 of a2 = L/(2r) (eq 25, the `paper` law). Default 0.5, range [0, 1e4].
    pub gamma2: f64,
    /// The `paper` law adapts only while the robot is within this distance of its waypoint and the
    /// waypoint is moving, m: there the tracking error reflects the model's error, not an approach to a
    /// distant slot or a manoeuvre (eq 25's Lyapunov argument is local). Default 0.2, range (0, 100].
    pub adapt_radius: f64,
    /// Projection interval of the kinematic estimates, as a fraction of nominal: each stays in
    /// [nominal (1 - f), nominal (1 + f)]. Default 0.5, range [0, 0.95].
    pub estimate_bound: f64,
    /// Torque layer velocity-error gain K_d, N m s/rad. Default 0.3, range [0, 100].
    pub k_d: f64,
    /// Adaptation gain Gamma (diagonal, same for the 3 parameters) of P (eq 33); P's entries are of order
    /// 1e-3 kg m^2, so Gamma is small. Default 1e-3, range [0, 1].
    pub gamma_p: f64,
    /// Robust term gain gamma3 of c0 (eq 33). Default 0.1, range [0, 100].
    pub gamma3: f64,
    /// Robust term gain gamma4 of c1 (eq 33). Default 0.01, range [0, 100].
    pub gamma4: f64,
    /// Adaptation gain of the torque layer's estimate of a steady torque on each wheel (a drag, a slope):
    /// `d tau_hat/dt = -gamma_d E_c`, fed forward. Default 1, range [0, 100].
    pub gamma_d: f64,
    /// Smooth sign width eps of tanh(E_c / eps), rad/s. Default 0.5, range (0, 100].
    pub sign_eps: f64,
    /// Leakage (sigma-modification) pulling torque-layer estimates back to nominal, 1/s. Default 0.005,
    /// range [0, 100].
    pub leakage: f64,
    /// Below this waypoint speed the robot steers straight at its waypoint, m/s. Default 0.02, range [0, 10].
    pub still_speed: f64,
    /// Farther than this from its waypoint a robot heads at it instead of along the reference, m.
    /// Default 0.5, range (0, 100].
    pub far_distance: f64,
    /// Time constant of the filter on the waypoint's velocity, s. Default 0.1, range [0, 10].
    pub reference_filter: f64,
    /// A follower's reference heading turns at no more than this fraction of `robot.max_omega`, so the
    /// heading Kanayama's law tracks is one the robot can follow; 0 lets it jump. Default 1, range
    /// [0, 1].
    pub heading_rate: f64,
}

impl FormationParams {
    /// Centre-to-centre spacing of the column: `column_spacing`, or by default `2 radius + 2 margin +
    /// 0.1` m for robots of `radius`.
    pub fn column_pitch(&self, radius: f64) -> f64 {
        if self.column_spacing > 0.0 {
            self.column_spacing
        } else {
            2.0 * radius + 2.0 * self.margin + 0.1
        }
    }
}

impl ControlParams {
    /// The reference filter's gain at time step `dt`, `dt / (reference_filter + dt)` (1 without a
    /// filter): the same for every robot and both of its filters.
    pub fn reference_gain(&self, dt: f64) -> f64 {
        if self.reference_filter > 0.0 {
            dt / (self.reference_filter + dt)
        } else {
            1.0
        }
    }

    /// The law the kinematic estimates adapt by: `kinematic_law`, or `off` at the `kinematic` level,
    /// which has no adaptive layer.
    pub fn active_kinematic_law(&self) -> KinematicLaw {
        match self.level {
            ControlLevel::Kinematic => KinematicLaw::Off,
            ControlLevel::Adaptive | ControlLevel::Dynamic => self.kinematic_law,
        }
    }
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            level: ControlLevel::Dynamic,
            k1: 2.0,
            k2: 40.0,
            k3: 4.0,
            kinematic_law: KinematicLaw::Motion,
            motion_gain: 0.2,
            gamma1: 20.0,
            gamma2: 0.5,
            adapt_radius: 0.2,
            estimate_bound: 0.5,
            k_d: 0.3,
            gamma_p: 1e-3,
            gamma3: 0.1,
            gamma4: 0.01,
            gamma_d: 1.0,
            sign_eps: 0.5,
            leakage: 0.005,
            still_speed: 0.02,
            far_distance: 0.5,
            reference_filter: 0.1,
            heading_rate: 1.0,
        }
    }
}

/// Which pose the controllers see (docs/METHOD.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Localization {
    /// Dead reckoning from the wheel encoders (the paper's robots).
    Odometry,
    /// The true pose.
    GroundTruth,
    /// Dead reckoning corrected by absolute fixes (a motion-capture or beacon system): every
    /// `1 / noise.fix_rate` s each robot's estimate moves the fraction `noise.fix_gain` of the way to a
    /// fix of its true pose with Gaussian noise (`noise.fix_sigma`, `noise.fix_heading_sigma`), a
    /// constant-gain complementary filter (see `docs/scenarios.md`).
    Fused,
}

impl Localization {
    /// Every mode, in the order the panel lists them.
    pub const ALL: [Self; 3] = [Self::Odometry, Self::Fused, Self::GroundTruth];

    /// Whether the controllers see the dead-reckoned estimate (odometry, corrected or not).
    pub fn dead_reckoned(self) -> bool {
        self != Self::GroundTruth
    }
}

impl fmt::Display for Localization {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Odometry => "odometry",
            Self::GroundTruth => "ground_truth",
            Self::Fused => "fused",
        })
    }
}

/// Wheel slip and localisation (docs/METHOD.md §2, eq 2-3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseParams {
    /// `odometry`, `fused` or `ground_truth`. Default `odometry`.
    pub localization: Localization,
    /// Mean of the per-step wheel ground-speed disturbance du, m/s. Default 0, range [-1, 1].
    pub wheel_mean: f64,
    /// Standard deviation of du, m/s. Default 0.002, range [0, 1].
    pub wheel_sigma: f64,
    /// `fused`: absolute fixes per second, Hz (rounded to a whole number of steps). Default 10,
    /// range [0.01, 1000].
    pub fix_rate: f64,
    /// `fused`: standard deviation of a fix's position, per axis, m. Default 0.01, range [0, 1].
    pub fix_sigma: f64,
    /// `fused`: standard deviation of a fix's heading, rad. Default 0.01, range [0, 1].
    pub fix_heading_sigma: f64,
    /// `fused`: the fraction of the way to a fix the estimate moves, the filter's gain. Default 0.3,
    /// range (0, 1].
    pub fix_gain: f64,
}

impl Default for NoiseParams {
    fn default() -> Self {
        Self {
            localization: Localization::Odometry,
            wheel_mean: 0.0,
            wheel_sigma: 0.002,
            fix_rate: 10.0,
            fix_sigma: 0.01,
            fix_heading_sigma: 0.01,
            fix_gain: 0.3,
        }
    }
}

/// The leader's path following (docs/METHOD.md §10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeaderParams {
    /// Cruise speed of the carrot point, m/s. Default 0.3, range (0, max_v].
    pub speed: f64,
    /// The carrot never runs more than this ahead of the leader's projection on the path, m.
    /// Default 0.3, range (0, 100].
    pub lookahead: f64,
    /// Leader within this of the path's end counts as arrived, m. Default 0.1, range (0, 100].
    pub goal_tolerance: f64,
    /// Worst follower slot error at which the leader starts to slow, m. Default 0.5, range [0, 100].
    pub lag_slow: f64,
    /// Worst follower slot error at which the leader is down to `min_speed_fraction`, m. Default 2,
    /// range (lag_slow, 100].
    pub lag_stop: f64,
    /// Fraction of `speed` the leader keeps however far followers lag. Default 0.2, range [0, 1].
    pub min_speed_fraction: f64,
    /// A team whose leader gets no farther along its path (by [`crate::sim::PROGRESS_STEP`]) for this
    /// long ends the run with `stop_reason = "stalled"` and what holds it, s. Default 30, range
    /// [1, 1e6].
    pub stall_time: f64,
    /// Radius of the arc the leader's path takes at each corner, m: the path is rounded there, so the
    /// formation turns while it moves on and no slot swings round a leader turning on the spot. An arc
    /// takes at most half of each segment beside its corner (all of the path's first or last) and ends
    /// at most 4 radii from it: less radius where that is short. On an arc the leader slows until no
    /// slot moves faster than [`crate::sim::ARC_SPEED_SHARE`] of `robot.max_v`. About the followers'
    /// lateral offset suits (0.87 m at `a` = 1); 0 keeps the corners sharp, as the paper's waypoints
    /// are. Default 1, range [0, 100].
    pub corner_radius: f64,
}

impl Default for LeaderParams {
    fn default() -> Self {
        Self {
            speed: 0.3,
            lookahead: 0.3,
            goal_tolerance: 0.1,
            lag_slow: 0.5,
            lag_stop: 2.0,
            min_speed_fraction: 0.2,
            stall_time: 30.0,
            corner_radius: 1.0,
        }
    }
}

/// The leader's planner (`sim::planner`), for teams that give a `goal` instead of a `path`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Side of the planning grid's cells, m: the plan keeps its clearances to within this (see
    /// `sim::planner`). Default 0.1, range [0.02, 2].
    pub resolution: f64,
    /// What a metre of path costs where the formation fits only shrunk below `formation.a`, in metres
    /// of path where it fits at full size: how far the plan detours to keep the full size. Default 4,
    /// range [1, 1000].
    pub shrink_cost: f64,
    /// What a metre of path costs where only the column fits, likewise; at least `shrink_cost`.
    /// Default 16, range [1, 1000].
    pub column_cost: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            resolution: 0.1,
            shrink_cost: 4.0,
            column_cost: 16.0,
        }
    }
}

/// One formation: a leader following a path, and its followers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Team {
    /// Label for the UI; default "team k".
    #[serde(default)]
    pub name: String,
    /// Leader start pose [x m, y m, heading rad].
    pub leader: [f64; 3],
    /// Follower start poses [x, y, heading]; follower k (1-based) is assigned slot k at the start. At least one.
    pub followers: Vec<[f64; 3]>,
    /// The leader's path [[x, y], ...], m; it starts from the leader's start. At least one point,
    /// unless the team gives `goal` instead.
    #[serde(default)]
    pub path: Vec<[f64; 2]>,
    /// Where the leader plans its own path to, [x, y] m, in place of `path` (`sim::planner`): on the
    /// map's obstacles, replanned whenever they change. Give `path` or `goal`, not both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<[f64; 2]>,
}

/// The built-in scenarios, embedded so they work from any directory: (name, TOML text). Read them
/// with [`Scenario::builtin`].
pub const BUILTINS: &[(&str, &str)] = &[
    ("paper-fig7", include_str!("../../assets/scenarios/paper-fig7.toml")),
    ("paper-fig11", include_str!("../../assets/scenarios/paper-fig11.toml")),
    (
        "paper-experiment",
        include_str!("../../assets/scenarios/paper-experiment.toml"),
    ),
    (
        "paper-experiment-straight",
        include_str!("../../assets/scenarios/paper-experiment-straight.toml"),
    ),
    ("u-turn", include_str!("../../assets/scenarios/u-turn.toml")),
    ("mismatch", include_str!("../../assets/scenarios/mismatch.toml")),
    ("narrow-gap", include_str!("../../assets/scenarios/narrow-gap.toml")),
    (
        "narrow-gap-stop",
        include_str!("../../assets/scenarios/narrow-gap-stop.toml"),
    ),
    ("swarm-8", include_str!("../../assets/scenarios/swarm-8.toml")),
    ("two-teams", include_str!("../../assets/scenarios/two-teams.toml")),
    ("planner-maze", include_str!("../../assets/scenarios/planner-maze.toml")),
    ("office", include_str!("../../assets/scenarios/office.toml")),
    ("maze", include_str!("../../assets/scenarios/maze.toml")),
];

impl Scenario {
    /// The built-in scenario `name`, parsed but not validated, and the name its messages use; `None`
    /// for any other name.
    pub fn builtin(name: &str) -> Option<Result<(Self, String), ScenarioError>> {
        let (_, text) = BUILTINS.iter().find(|(n, _)| *n == name)?;
        let source = format!("built-in scenario `{name}`");
        Some(Self::from_toml(text, &source).map(|s| (s, source)))
    }

    /// Parses TOML text; `source_name` names it in messages. Does not validate.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse {
            source_name: source_name.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })
    }

    /// The scenario as TOML, every field written (what "Save as TOML" and `--set` work on).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a Scenario always serialises: plain data, string keys")
    }

    /// The coarsest time step the safety layer holds for this scenario's robot, s:
    /// `2 v_top dt <= potential.d0 - GOVERNOR_STOP`, with `v_top = robot.max_v max(1,
    /// plant.wheel_radius_scale)` the fastest the plant may drive before any adaptation. Within `d0` the
    /// speed governor lets a robot close a fraction `v_top dt / (d0 - GOVERNOR_STOP)` of its remaining way
    /// to the stop distance each step; two robots closing on each other close twice that, and below one the
    /// way shrinks every step instead of being overshot.
    ///
    /// And the heading may turn at most [`MAX_TURN_PER_STEP`] per step at the plant's top turn rate,
    /// `robot.max_omega max(1, plant.wheel_radius_scale / plant.wheel_separation_scale)`: the governor
    /// brakes for what lies ahead, and an object beside a robot spinning faster than that comes ahead of
    /// it, already close, between two steps ([`Self::max_dt_turn`]).
    pub fn max_dt(&self) -> f64 {
        let top = self.robot.max_v * self.plant.wheel_radius_scale.max(1.0);
        ((self.potential.d0 - GOVERNOR_STOP) / (2.0 * top)).min(self.max_dt_turn())
    }

    /// The turn-rate half of [`Self::max_dt`], s: `MAX_TURN_PER_STEP / (max_omega max(1, r_scale /
    /// sep_scale))`.
    pub fn max_dt_turn(&self) -> f64 {
        MAX_TURN_PER_STEP / (self.robot.max_omega * self.plant_turn_gain())
    }

    /// How much faster than commanded the plant turns before any adaptation: its wheels' radius over
    /// their separation, relative to the model's, at least 1.
    pub(super) fn plant_turn_gain(&self) -> f64 {
        (self.plant.wheel_radius_scale / self.plant.wheel_separation_scale).max(1.0)
    }

    /// The largest constant wheel slip `|noise.wheel_mean|` the safety layer holds against, m/s:
    /// `GOVERNOR_STOP v_back / (4 (d0 - GOVERNOR_STOP))`, with `v_back = robot.max_v min(1,
    /// plant.wheel_radius_scale)` the plant's full back-off speed before any adaptation. A robot pushed by
    /// a slip `u` it cannot see settles `u (d0 - GOVERNOR_STOP) / v_back` inside the stop distance, where
    /// the governor's back-off balances it; squeezed between two objects it holds where the two back-offs
    /// differ by the slip, twice as deep into the one ahead. The bound keeps that within half the stop
    /// distance.
    pub fn max_wheel_mean(&self) -> f64 {
        let back = self.robot.max_v * self.plant.wheel_radius_scale.min(1.0);
        GOVERNOR_STOP * back / (4.0 * (self.potential.d0 - GOVERNOR_STOP))
    }

    /// The largest disturbance `|plant.disturbance_torque| + plant.disturbance_amplitude` the safety
    /// layer holds, N m: `DISTURBANCE_HELD + DISTURBANCE_LEARNT min(control.gamma_d, 1)`. Until the torque
    /// layer's steady-torque estimate has learnt it, a disturbance drives the wheels like a slip the
    /// governor must hold a robot against; with `gamma_d = 0` it never learns it. Both constants are what
    /// `vrcsim safety` measured collision-free (`docs/ROBUSTNESS.md`).
    pub fn max_disturbance(&self) -> f64 {
        DISTURBANCE_HELD + DISTURBANCE_LEARNT * self.control.gamma_d.min(1.0)
    }

    /// The map image, read (see [`MapParams::loaded`]).
    pub fn map_image(&self) -> Option<&OccupancyMap> {
        self.map.as_ref().and_then(|m| m.loaded.as_deref())
    }

    /// Number of robots over all teams.
    pub fn robot_count(&self) -> usize {
        self.teams.iter().map(|t| 1 + t.followers.len()).sum()
    }
}

/// Applies `KEY=VALUE` overrides to a scenario by dotted path into its fully-defaulted TOML tree
/// (`formation.a=0.8`, `teams.0.path.1.0=3`). VALUE is read as a TOML value (number, bool, array,
/// string), and a bare word that is not valid TOML is taken as a string (`formation.switching=off`).
/// An integer is accepted where the field holds a float. The map image `base` has read is kept where
/// the overrides leave the image's keys as they are (else [`Scenario::load_map`] must read it again).
/// The result is NOT validated.
pub fn apply_overrides(base: &Scenario, sets: &[String], source_name: &str) -> Result<Scenario, ScenarioError> {
    if sets.is_empty() {
        return Ok(base.clone());
    }
    let mut root = toml::Value::try_from(base).expect("a Scenario always converts to a TOML value");
    for assignment in sets {
        let oerr = |message: String| ScenarioError::Override {
            assignment: assignment.clone(),
            message,
        };
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| oerr("expected KEY=VALUE, e.g. formation.a=0.8".to_owned()))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(oerr("empty key; expected KEY=VALUE, e.g. formation.a=0.8".to_owned()));
        }
        let value = parse_value(raw.trim());
        let mut node = &mut root;
        let mut walked = String::new();
        for part in key.split('.') {
            let here = if walked.is_empty() {
                "the top level".to_owned()
            } else {
                format!("`{walked}`")
            };
            node = match node {
                toml::Value::Table(t) => {
                    let known: Vec<String> = t.keys().cloned().collect();
                    t.get_mut(part).ok_or_else(|| {
                        oerr(format!(
                            "unknown field `{part}` in {here}; known fields: {}",
                            known.join(", ")
                        ))
                    })?
                }
                toml::Value::Array(a) => {
                    let len = a.len();
                    let idx: usize = part
                        .parse()
                        .map_err(|_| oerr(format!("{here} is a list: expected an index 0..{len}, got `{part}`")))?;
                    a.get_mut(idx)
                        .ok_or_else(|| oerr(format!("index {idx} out of range: {here} has {len} entries")))?
                }
                _ => {
                    return Err(oerr(format!(
                        "{here} is a value, not a table: `{part}` cannot be inside it"
                    )));
                }
            };
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(part);
        }
        let value = match (&*node, value) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (old, new) if std::mem::discriminant(old) != std::mem::discriminant(&new) => {
                return Err(oerr(format!(
                    "`{key}` holds {}, got {} `{}`",
                    type_name(old),
                    type_name(&new),
                    raw.trim()
                )));
            }
            (_, new) => new,
        };
        *node = value;
    }
    let mut s: Scenario = root.try_into().map_err(|e: toml::de::Error| ScenarioError::Parse {
        source_name: format!("{source_name} with --set overrides"),
        message: e.to_string().trim_end().to_owned(),
    })?;
    if let (Some(old), Some(new)) = (&base.map, &mut s.map)
        && old.same_image(new)
    {
        new.loaded.clone_from(&old.loaded);
    }
    Ok(s)
}

fn parse_value(raw: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("the table was parsed from `v = ...`"),
        Err(_) => toml::Value::String(raw.to_owned()),
    }
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "a list",
        toml::Value::Table(_) => "a table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_validates() {
        for (name, _) in BUILTINS {
            Scenario::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn defaults_round_trip_through_toml() {
        let s = Scenario::load("paper-fig11").unwrap();
        let again = Scenario::from_toml(&s.to_toml(), "round trip").unwrap();
        assert_eq!(s, again);
    }

    #[test]
    fn set_overrides_float_int_string_and_index() {
        let base = Scenario::load("paper-fig11").unwrap();
        let s = apply_overrides(
            &base,
            &[
                "formation.a=0.8".into(),
                "formation.switching=off".into(),
                "dt=0".into(),
                "teams.0.leader.0=-2".into(),
            ],
            "t",
        )
        .unwrap();
        assert_eq!(s.formation.a, 0.8);
        assert_eq!(s.formation.switching, Switching::Off);
        assert_eq!(s.dt, 0.0);
        assert_eq!(s.teams[0].leader[0], -2.0);
        assert!(s.validate("t").is_err(), "dt = 0 must be rejected by validation");
    }

    #[test]
    fn set_rejects_unknown_paths_and_wrong_types() {
        let base = Scenario::load("paper-fig11").unwrap();
        let e = apply_overrides(&base, &["formation.aa=1".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `aa`") && e.contains("switching"), "{e}");
        let e = apply_overrides(&base, &["formation.a=big".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds a number"), "{e}");
        let e = apply_overrides(&base, &["formation.switching=sideways".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sideways"), "{e}");
        let e = apply_overrides(&base, &["noequals".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("KEY=VALUE"), "{e}");
    }
}
