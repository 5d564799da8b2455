//! Displacement-based consensus: each follower moves by the sum over its team (a complete graph, the
//! leader included) of how far every other member is from where the shape puts it relative to itself,
//! `u_i = gain sum_j ((z_j - z_i) - (c_j - c_i))` (Olfati-Saber and Murray, "Consensus problems in
//! networks of agents with switching topology and time-delays", IEEE TAC 49(9), 2004, with the
//! formation offsets of Ren and Beard, "Distributed consensus in multi-vehicle cooperative control",
//! Springer 2008), mapped to body
//! speeds as the Robotarium's formation examples do (`create_si_to_uni_mapping`, its control point
//! `consensus.projection` ahead of the axle). The leader drives its path and does not listen; its place
//! is where it is. The offsets `c` are the slots of VRc's shape (moved `projection` along the leader's
//! heading for a follower), so at a gap the shape shrinks and forms a column as VRc's does. Without a
//! feed-forward of the leader's motion, each follower lags a leader driving straight at `v_L` by
//! `v_L / gain` in steady state (the terms between followers cancel in pairs; the leader's alone is left
//! to carry the motion).

use super::{Drive, FollowerView, FormationMethod, Param};
use crate::sim::DVec2;
use crate::sim::ranges::FieldRange;

/// `formation.method = "consensus"`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Consensus;

/// The fields `[formation.consensus]` holds.
const PARAMS: [Param; 2] = [
    Param {
        key: "consensus.gain",
        label: "consensus gain",
        unit: " 1/s",
        range: FieldRange::open_low(0.0, 20.0),
        get: |s| s.formation.consensus.gain,
        set: |s, x| s.formation.consensus.gain = x,
    },
    Param {
        key: "consensus.projection",
        label: "projection",
        unit: " m",
        range: FieldRange::open_low(0.0, 1.0),
        get: |s| s.formation.consensus.projection,
        set: |s, x| s.formation.consensus.projection = x,
    },
];

impl FormationMethod for Consensus {
    fn name(&self) -> &'static str {
        "consensus"
    }

    fn summary(&self) -> &'static str {
        "displacement consensus over the whole team, mapped to unicycles as in the Robotarium"
    }

    fn params(&self) -> &'static [Param] {
        &PARAMS
    }

    fn drive(&self, view: &FollowerView<'_>) -> Drive {
        let g = &view.scenario.formation.consensus;
        let ahead = view.leader.heading() * g.projection;
        // Each member's control point and where the shape puts it: the leader's are its position.
        let point = |k: usize| {
            let m = view.members[k];
            if k == 0 {
                (m.pose.pos(), m.slot)
            } else {
                (m.pose.pos() + m.pose.heading() * g.projection, m.slot + ahead)
            }
        };
        let me = view.follower + 1;
        let (z_i, c_i) = point(me);
        let sum = (0..view.members.len())
            .filter(|&k| k != me)
            .map(|k| {
                let (z_j, c_j) = point(k);
                (z_j - z_i) - (c_j - c_i)
            })
            .fold(DVec2::ZERO, |acc, e| acc + e);
        Drive::Velocity {
            velocity: sum * g.gain,
            projection: g.projection,
        }
    }
}
