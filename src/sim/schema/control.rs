//! `[control]`: the tracking controller and the adaptive layers (docs/scenarios.md).

use serde::{Deserialize, Serialize};
use std::fmt;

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
    /// With a `heading_rate` bound, the reference heading's turn rate also changes by no more than this
    /// fraction of `robot.max_alpha` per second, so the robot can follow its turning as well as its
    /// rate (docs/switching.md, "A reference heading the robot can follow"); 0 leaves the rate free to
    /// change. Default 0.6, range [0, 1].
    pub heading_accel: f64,
}

impl ControlParams {
    /// The top turn rate of a follower's reference heading, rad/s, for a robot turning at up to
    /// `max_omega`: `heading_rate × max_omega`, or `None` where the heading is free to jump.
    pub fn reference_max_rate(&self, max_omega: f64) -> Option<f64> {
        (self.heading_rate > 0.0).then_some(self.heading_rate * max_omega)
    }

    /// How fast that turn rate may change, rad/s², for a robot of angular acceleration `max_alpha`:
    /// `heading_accel × max_alpha`, or `None` where it may change at once (no rate bound, no
    /// `heading_accel`, or a robot without an acceleration limit).
    pub fn reference_max_accel(&self, max_alpha: f64) -> Option<f64> {
        (self.heading_rate > 0.0 && self.heading_accel > 0.0 && max_alpha > 0.0)
            .then_some(self.heading_accel * max_alpha)
    }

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
            heading_accel: 0.6,
        }
    }
}
