//! `[formation]`: the VRc formation, its size, switching and the formation methods' gains
//! (docs/scenarios.md).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;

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
    /// `predictive`: the formation's frame turns with the path's heading averaged over this many `a`
    /// either side of the leader, so on a rounded corner it starts turning a little before the leader
    /// and stops a little after (at full size; a shrunk formation keeps the leader's heading), at most
    /// as far as keeps every slot within a third of `formed_tolerance` of where the leader's heading
    /// puts it (`formation::frame_reach`); 0 keeps it on the leader's heading. Default 0.1, range [0, 1].
    pub frame_blend: f64,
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
            frame_blend: 0.1,
            column_fallback: true,
            column_spacing: 0.0,
            formed_tolerance: 0.15,
            method: "vrc".to_owned(),
            l_psi: LPsiParams::default(),
            consensus: ConsensusParams::default(),
        }
    }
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
