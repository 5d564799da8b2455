//! Separation-bearing (l-psi) leader-follower control: Desai, Ostrowski and Kumar, "Modeling and
//! control of formations of nonholonomic mobile robots", IEEE Transactions on Robotics and Automation
//! 17(6), 2001, the SBC controller.
//!
//! A follower's control point `z = p + d h` (`d` = `l_psi.offset` ahead of its axle, heading `h`) is
//! held at distance `l` and bearing `psi` from the leader, `psi` measured counter-clockwise from the
//! leader's heading. The paper's input-output linearisation makes the two outputs obey
//! `dl/dt = alpha1 (l_d - l)` and `dpsi/dt = alpha2 (psi_d - psi)`. Written as the velocity of `z`, with
//! `e(psi) = (cos psi, sin psi)` turned into the world by the leader's heading `theta_L`, and the leader's
//! speeds `(v_L, omega_L)`:
//!
//! `dz/dt = v_L h_L + R(theta_L) [dl/dt e(psi) + l (omega_L + dpsi/dt) e(psi)_perp]`,
//!
//! which the near-identity map with the same `d` turns into exactly Desai's `(v, omega)`. The desired
//! `(l_d, psi_d)` are those of the follower's slot, moved `d` along the leader's heading so that the
//! axle sits on the slot when the follower is aligned: the same shape as VRc's, so at a gap l-psi
//! shrinks and forms a column with it. It does not anticipate turns: a planned turn of the
//! `predictive` rule changes only the assignment it is given.

use super::{Drive, FollowerView, FormationMethod, Param};
use crate::sim::DVec2;
use crate::sim::ranges::FieldRange;
use crate::sim::robot::wrap;

/// `formation.method = "l-psi"`.
#[derive(Clone, Copy, Debug, Default)]
pub struct LPsi;

/// The fields `[formation.l_psi]` holds.
const PARAMS: [Param; 3] = [
    Param {
        key: "l_psi.alpha1",
        label: "α1 (separation)",
        unit: " 1/s",
        range: FieldRange::open_low(0.0, 20.0),
        get: |s| s.formation.l_psi.alpha1,
        set: |s, x| s.formation.l_psi.alpha1 = x,
    },
    Param {
        key: "l_psi.alpha2",
        label: "α2 (bearing)",
        unit: " 1/s",
        range: FieldRange::open_low(0.0, 20.0),
        get: |s| s.formation.l_psi.alpha2,
        set: |s, x| s.formation.l_psi.alpha2 = x,
    },
    Param {
        key: "l_psi.offset",
        label: "d (control point)",
        unit: " m",
        range: FieldRange::open_low(0.0, 1.0),
        get: |s| s.formation.l_psi.offset,
        set: |s, x| s.formation.l_psi.offset = x,
    },
];

impl FormationMethod for LPsi {
    fn name(&self) -> &'static str {
        "l-psi"
    }

    fn summary(&self) -> &'static str {
        "Desai et al. 2001: each follower holds a distance l and bearing psi to the leader"
    }

    fn params(&self) -> &'static [Param] {
        &PARAMS
    }

    fn drive(&self, view: &FollowerView<'_>) -> Drive {
        let g = &view.scenario.formation.l_psi;
        let d = g.offset;
        let leader = view.leader;
        let (v_l, omega_l) = view.leader_command;
        let h_l = leader.heading();
        let to_leader_frame = |w: DVec2| DVec2::new(h_l.dot(w), h_l.perp_dot(w));
        let z = view.pose.pos() + view.pose.heading() * d;
        let want = to_leader_frame(view.slot + h_l * d - leader.pos());
        let have = to_leader_frame(z - leader.pos());
        let (l_d, psi_d) = (want.length(), want.y.atan2(want.x));
        let (l, psi) = (have.length(), have.y.atan2(have.x));
        let dl = g.alpha1 * (l_d - l);
        let dpsi = g.alpha2 * wrap(psi_d - psi);
        let e = DVec2::new(psi.cos(), psi.sin());
        let local = e * dl + e.perp() * (l * (omega_l + dpsi));
        // Back into the world frame by the leader's heading.
        let velocity = h_l * v_l + h_l * local.x + h_l.perp() * local.y;
        Drive::Velocity {
            velocity,
            projection: d,
        }
    }
}
