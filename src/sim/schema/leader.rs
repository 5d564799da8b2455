//! `[leader]` and `[planner]`: the leader's path following and its planner (docs/scenarios.md).

use serde::{Deserialize, Serialize};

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
