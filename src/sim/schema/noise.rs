//! `[noise]`: wheel slip and localisation (docs/scenarios.md).

use serde::{Deserialize, Serialize};
use std::fmt;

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
