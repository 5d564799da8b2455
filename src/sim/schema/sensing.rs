//! `[sensing]` and `[potential]`: what the robots sense of the obstacles, and the potential field
//! (docs/scenarios.md).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::f64::consts::TAU;
use std::fmt;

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
    /// What the robots know of the obstacles: `oracle` (their exact shapes, the paper's assumption) or
    /// `lidar` (what each robot's scanner hits, `[sensing.lidar]`). Default `oracle`.
    pub model: SensingModel,
    /// The scanner of `model = "lidar"`.
    pub lidar: LidarParams,
}

impl Default for SensingParams {
    fn default() -> Self {
        let safe = 1.5 * (PI / 4.0).sin();
        Self {
            detection_radius: safe + 0.005,
            safe_range: safe,
            station_spacing: 0.1,
            model: SensingModel::Oracle,
            lidar: LidarParams::default(),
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

/// How the robots sense the obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensingModel {
    /// The obstacles' exact shapes within the ranges the stages ask for.
    Oracle,
    /// What each robot's 2D scanner hits (`[sensing.lidar]`).
    Lidar,
}

impl SensingModel {
    /// Every model, in the order the panel, the random scenarios and the docs list them.
    pub const ALL: [Self; 2] = [Self::Oracle, Self::Lidar];
}

impl fmt::Display for SensingModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Oracle => "oracle",
            Self::Lidar => "lidar",
        })
    }
}

/// The scanner every robot carries with `sensing.model = "lidar"` (`[sensing.lidar]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarParams {
    /// Rays per scan, spread evenly over the field of view. Default 360, range [3, 4096].
    pub beams: u32,
    /// Field of view, centred on the robot's heading, rad. Default 2 pi (all round), range (0, 2 pi].
    pub fov: f64,
    /// Farthest return, m. Default 4, range (0, 100].
    pub max_range: f64,
    /// Standard deviation of the Gaussian noise on each return, m. Default 0.005, range [0, 1].
    pub noise: f64,
    /// Scans per second. Default 10, range [0.1, 1000].
    pub rate: f64,
}

impl Default for LidarParams {
    fn default() -> Self {
        Self {
            beams: 360,
            fov: TAU,
            max_range: 4.0,
            noise: 0.005,
            rate: 10.0,
        }
    }
}

impl LidarParams {
    /// The angle between neighbouring beams, rad.
    pub fn spacing(&self) -> f64 {
        self.fov / f64::from(self.beams)
    }

    /// Beam `k`'s direction relative to the heading, rad.
    pub fn beam_angle(&self, k: usize) -> f64 {
        -0.5 * self.fov + (k as f64 + 0.5) * self.spacing()
    }

    /// Whether the first and the last beam are neighbours (the view goes all round).
    pub fn wraps(&self) -> bool {
        self.fov >= TAU - 1e-9
    }
}
