//! Formation switching (docs/METHOD.md §9, Figure 5): which follower tracks which slot.
//!
//! `paper` mirrors the assignment (slot k <-> N+1-k) whenever the leader's heading has turned by
//! `switch_threshold` since the slots were last assigned, so followers swap sides instead of crossing
//! behind the leader. `optimal` solves the assignment problem (Hungarian algorithm, O(N^3), run at most
//! every `switch_interval` seconds and only when the leader's heading or the formation changed) on the
//! cost `distance + w * |heading change|`, and switches only when the new total beats the current one by
//! `switch_hysteresis`, so it does not chatter.
//!
//! `predictive` decides from the leader's path instead of its heading: see [`Assignment::plan_turn`]
//! and `docs/switching.md`. At a sharp corner the world then tries the plan's candidates on noise-free
//! copies of itself and keeps the one that does best ([`super::rollout`]).

use super::formation::Frame;
use super::leader::{Path, Turn};
use super::robot::wrap;
use super::scenario::{FormationParams, Switching};
use glam::DVec2;

pub use super::assignment::{
    EXHAUSTIVE_MAX, Transfers, any_crossing, best_transfers, bottleneck_then_sum, candidates, clear_of, hungarian,
};

/// Corners of one direction closer together than this many `a` count as one turn (a hairpin).
pub const TURN_MERGE_A: f64 = 3.0;
/// Two worst transfers within this many `a` of each other count as equal (the sum then decides).
pub const BOTTLENECK_TIE_A: f64 = 0.05;
/// The followers stop anticipating once the leader's heading is within this of the path's, rad.
pub const ANTICIPATION_END_RAD: f64 = 0.15;

/// What the `predictive` rule reads of the team: the leader's path ahead and the followers.
#[derive(Clone, Copy, Debug)]
pub struct Ahead<'a> {
    pub path: &'a Path,
    /// The leader's projection on its path, m.
    pub s: f64,
    /// Unit direction of the leader's heading.
    pub heading: DVec2,
    /// The formation's size now, m.
    pub a: f64,
    /// `formation::slot_offsets` of the team.
    pub offsets: &'a [DVec2],
    /// The followers' positions, in follower order.
    pub followers: &'a [DVec2],
    /// How far ahead of the leader's projection a corner is planned for: the carrot's lead, m.
    pub window: f64,
    /// The least centre-to-centre distance planned transfers may bring two followers to, m.
    pub follower_clear: f64,
    /// The leader's cruise speed and the followers' top speed, m/s.
    pub leader_speed: f64,
    pub follower_speed: f64,
}

/// What the followers aim at through a planned turn ([`Assignment::goal`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aim {
    /// Their slots as they stand, swinging with the leader.
    Slots,
    /// Their slots of the formation as it stands after the turn (anticipating).
    After,
    /// The same, but a follower whose slot after the turn lies in the leader's way to the meeting
    /// point ([`in_the_leaders_way`]) follows its slot as it stands while it does, instead of waiting
    /// where the leader will drive by (it yields to the leader).
    AfterYielding,
}

/// A turn the `predictive` rule has planned for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnPlan {
    pub turn: Turn,
    /// Arc length of the leader where the formation is planned to stand again, m.
    pub s_meet: f64,
    /// What the followers aim at until the turn is done.
    pub aim: Aim,
}

impl TurnPlan {
    /// Whether the followers aim at their slots of the formation after the turn.
    pub fn anticipating(&self) -> bool {
        self.aim != Aim::Slots
    }
}

/// A turn `predictive` has just planned, for the rollouts that choose among its assignments
/// ([`super::rollout`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FreshPlan {
    /// The assignment before the plan (`slot_of`, 1-based).
    pub before: Vec<usize>,
    /// The assignments worth trying (`slot_of`, 1-based, `before` first, no two alike): the plan's own
    /// choice, the mirror, the least worst transfer and the least total transfer at the meeting point,
    /// and every rotation and reflection of `before` round the ring of slots (each follower keeps its
    /// two neighbours on the ring).
    pub candidates: Vec<Vec<usize>>,
    /// Whether a slot of the formation at the meeting point lies in the leader's way to it
    /// ([`in_the_leaders_way`]): only then does [`Aim::AfterYielding`] change what a follower aims at.
    pub in_the_way: bool,
    /// When it was planned, s (the step's time).
    pub time: f64,
}

/// Slot assignment of one team and the bookkeeping of when it last changed.
#[derive(Clone, Debug)]
pub struct Assignment {
    /// `slot_of[f]` = 1-based slot of follower f (0-based follower index).
    pub slot_of: Vec<usize>,
    /// Leader heading when the slots were last assigned, rad.
    pub phi_at_assign: f64,
    /// Sim time of the last optimal check, s.
    pub last_check: f64,
    /// `predictive`: the turn in progress, and the arc length of the last corner planned for.
    pub plan: Option<TurnPlan>,
    pub planned_to: f64,
    /// `predictive`: the turn planned this step at a sharp corner, until the world has tried its
    /// candidates.
    pub fresh: Option<FreshPlan>,
}

impl Assignment {
    /// The identity assignment: follower k on slot k.
    pub fn identity(n: usize, phi: f64) -> Self {
        Self {
            slot_of: (1..=n).collect(),
            phi_at_assign: phi,
            last_check: f64::NEG_INFINITY,
            plan: None,
            planned_to: f64::NEG_INFINITY,
            fresh: None,
        }
    }

    /// `predictive` (docs/METHOD.md §9): plans each turn of the leader's path as the carrot reaches its first
    /// corner, before the heading has turned; returns true when the assignment changed.
    ///
    /// It places the formation where it will stand again ([`meeting_point`]: the leader on the path
    /// after the turn, where re-forming is soonest) and counts, for each follower and slot, the
    /// transfer: the straight distance from the follower to that slot there. It keeps the assignment
    /// unless another one makes the worst transfer shorter (by more than [`BOTTLENECK_TIE_A`] `a`), or
    /// makes it no longer and the summed transfer shorter by more than `switch_hysteresis`; and it
    /// takes none whose transfers cross or crowd ([`Transfers::feasible`]). The worst transfer, not the
    /// sum, is what the re-forming waits for: at a 90 deg corner the mirror halves one follower's
    /// transfer and lengthens the other's, so a rule that minimises the sum re-forms later. After a
    /// switch the followers aim at their new slots at the meeting point ([`Self::goal`]) until the
    /// leader's heading has come round, so they go straight to the side they end on instead of chasing
    /// slots that sweep across.
    ///
    /// At a sharp corner it also leaves the candidates worth trying in [`Self::fresh`]; outside a
    /// rollout the world undoes this choice for the step and decides by rollouts at its end
    /// ([`super::rollout`]).
    pub fn plan_turn(&mut self, p: &FormationParams, ahead: &Ahead) -> bool {
        if let Some(plan) = self.plan {
            let done =
                ahead.s >= plan.s_meet && ahead.heading.angle_to(plan.turn.heading_after).abs() < ANTICIPATION_END_RAD;
            if done || ahead.s >= plan.s_meet + 2.0 * ahead.a + ahead.window {
                self.plan = None;
            } else {
                return false;
            }
        }
        let merge = TURN_MERGE_A * ahead.a;
        let Some(turn) = ahead.path.turn_ahead(ahead.s.max(self.planned_to), ahead.window, merge) else {
            return false;
        };
        self.planned_to = turn.s_end;
        if carries_round(&turn) {
            self.plan = Some(TurnPlan {
                turn,
                s_meet: turn.s_end,
                aim: Aim::Slots,
            });
            return false;
        }
        let tie = BOTTLENECK_TIE_A * ahead.a;
        let s_meet = meeting_point(ahead, &turn, tie);
        let slots = slots_at(ahead, s_meet);
        let cost = transfer_costs(ahead.followers, &slots);
        let current: Vec<usize> = self.slot_of.iter().map(|&k| k - 1).collect();
        let transfers = Transfers {
            cost: &cost,
            from: ahead.followers,
            to: &slots,
            leader: ahead.path.point_at(turn.s_start),
            leader_clear: leader_clearance(ahead.a, ahead.offsets),
            follower_clear: ahead.follower_clear,
        };
        let best = best_transfers(&transfers, tie).unwrap_or_else(|| current.clone());
        let n = current.len();
        let extremes = [best.clone(), bottleneck_then_sum(&cost, n, tie), hungarian(&cost, n)];
        let candidates = candidates(&current, extremes)
            .into_iter()
            .map(|col| col.iter().map(|&k| k + 1).collect())
            .collect();
        self.fresh = Some(FreshPlan {
            before: self.slot_of.clone(),
            candidates,
            in_the_way: slots.iter().any(|&p| in_the_leaders_way(ahead, s_meet, p)),
            time: f64::NAN,
        });
        let (w_cur, s_cur) = transfers.score(&current);
        let (w_new, s_new) = transfers.score(&best);
        let better = w_new < w_cur - tie || (w_new <= w_cur + tie && s_new < s_cur - p.switch_hysteresis);
        let switch = better && best != current;
        if switch {
            for (f, k) in best.into_iter().enumerate() {
                self.slot_of[f] = k + 1;
            }
        }
        self.plan = Some(TurnPlan {
            turn,
            s_meet,
            aim: if switch { Aim::After } else { Aim::Slots },
        });
        switch
    }

    /// [`Self::plan_turn`] in a world that decides sharp corners by rollouts: outside a rollout a turn
    /// offered to them (a [`FreshPlan`]) keeps the assignment as it was for this step, the followers
    /// tracking their slots, and the world decides at the step's end ([`super::rollout`]); inside one
    /// the plan's own choice stands. `time` is the step's.
    pub fn plan_turn_in_world(&mut self, p: &FormationParams, ahead: &Ahead, time: f64, in_rollout: bool) -> bool {
        let switched = self.plan_turn(p, ahead);
        match &mut self.fresh {
            Some(fresh) if !in_rollout => {
                fresh.time = time;
                self.slot_of.clone_from(&fresh.before);
                if let Some(plan) = &mut self.plan {
                    plan.aim = Aim::Slots;
                }
                false
            }
            _ => switched,
        }
    }

    /// Drops the planned turn and what was planned so far (the path changed, or another rule took
    /// over): the followers aim at their slots again, and the next corner ahead is planned afresh.
    pub fn forget_plan(&mut self) {
        self.plan = None;
        self.planned_to = f64::NEG_INFINITY;
    }

    /// Whether the followers are aiming at the formation after a planned turn.
    pub fn anticipating(&self) -> bool {
        self.plan.is_some_and(|p| p.anticipating())
    }

    /// Where follower slot `k` (1-based) is aimed at: the slot `now` of the formation as it stands,
    /// or, while a switched turn is anticipated, that slot of the formation with the leader on its path
    /// at the meeting point, or where it is once past it; with [`Aim::AfterYielding`], the slot as it
    /// stands while that one lies in the leader's way.
    pub fn goal(&self, k: usize, now: DVec2, ahead: &Ahead) -> DVec2 {
        match self.plan {
            Some(plan) if plan.anticipating() => {
                let after = slot_at(ahead, ahead.s.max(plan.s_meet), k);
                if plan.aim == Aim::AfterYielding && in_the_leaders_way(ahead, plan.s_meet, after) {
                    now
                } else {
                    after
                }
            }
            _ => now,
        }
    }

    /// While a turn is anticipated: the arc length the leader is planned to meet the formation at.
    pub fn meeting(&self) -> Option<f64> {
        self.plan.filter(TurnPlan::anticipating).map(|p| p.s_meet)
    }

    /// Mirror: slot k <-> N+1-k.
    pub fn mirror(&mut self) {
        let n = self.slot_of.len();
        for s in &mut self.slot_of {
            *s = n + 1 - *s;
        }
    }

    /// Updates the assignment for this step; returns true when it changed (a switch event).
    ///
    /// `followers` are the followers' (position, heading), read only by [`Switching::Optimal`] (the other
    /// modes may pass none); `slots` the 1-based slots' positions
    /// (`slots[k-1]`) and `slot_heading` the heading a follower has on its slot.
    #[inline]
    pub fn update(
        &mut self,
        p: &FormationParams,
        phi: f64,
        t: f64,
        followers: &[(DVec2, f64)],
        slots: &[DVec2],
        slot_heading: f64,
    ) -> bool {
        match p.switching {
            Switching::Off | Switching::Predictive => false,
            Switching::Paper => {
                if wrap(phi - self.phi_at_assign).abs() >= p.switch_threshold - 1e-9 {
                    self.mirror();
                    self.phi_at_assign = phi;
                    true
                } else {
                    false
                }
            }
            Switching::Optimal => {
                if t - self.last_check < p.switch_interval {
                    return false;
                }
                self.last_check = t;
                let n = followers.len();
                let cost = |f: usize, s: usize| {
                    let (pos, th) = followers[f];
                    pos.distance(slots[s]) + p.switch_heading_weight * wrap(slot_heading - th).abs()
                };
                let current: f64 = (0..n).map(|f| cost(f, self.slot_of[f] - 1)).sum();
                let matrix: Vec<f64> = (0..n)
                    .flat_map(|f| (0..n).map(move |s| (f, s)))
                    .map(|(f, s)| cost(f, s))
                    .collect();
                let best = hungarian(&matrix, n);
                let best_total: f64 = best.iter().enumerate().map(|(f, &s)| cost(f, s)).sum();
                if best_total < current - p.switch_hysteresis {
                    for (f, s) in best.into_iter().enumerate() {
                        self.slot_of[f] = s + 1;
                    }
                    self.phi_at_assign = phi;
                    true
                } else {
                    false
                }
            }
        }
    }
}

/// Whether the leader's arcs through `turn` carry the formation round as it stands: every corner of
/// the turn is rounded (its least radius is above 0). On an arc the formation turns with its leader,
/// which slows so that no slot moves faster than `ARC_SPEED_SHARE` of a follower's top speed (see
/// `World::advance_carrot`), so every follower keeps to its slot through the turn and no transfer
/// re-forms sooner. At a sharp corner the leader turns on the spot and the slots swing round it faster
/// than any follower drives: that is where a switch pays.
pub fn carries_round(turn: &Turn) -> bool {
    turn.radius > 0.0
}

/// Slot `k` (1-based) of the formation with its leader on the path at arc length `s`, heading along it.
pub fn slot_at(ahead: &Ahead, s: f64, k: usize) -> DVec2 {
    let (at, tangent) = ahead.path.point_and_tangent_at(s);
    Frame::along(at, tangent.unwrap_or(ahead.heading)).slot(ahead.a, ahead.offsets[k - 1])
}

/// Every slot of the formation with its leader at arc length `s`.
fn slots_at(ahead: &Ahead, s: f64) -> Vec<DVec2> {
    (1..=ahead.offsets.len()).map(|k| slot_at(ahead, s, k)).collect()
}

/// The straight transfer of each follower at `from` to each slot at `to`, row-major by follower.
fn transfer_costs(from: &[DVec2], to: &[DVec2]) -> Vec<f64> {
    from.iter()
        .flat_map(|p| to.iter().map(move |q| p.distance(*q)))
        .collect()
}

/// Steps of the search for the meeting point, per metre of `a`.
const MEETING_STEPS_PER_A: f64 = 10.0;
/// The meeting point is searched up to this many `a` past the turn's last corner.
const MEETING_REACH_A: f64 = 4.0;

/// Where on the path after `turn` the formation should stand again: the arc length `s_meet` that makes
/// the re-forming soonest, the later of the worst follower's straight transfer (least over the
/// assignments, at the followers' top speed) and the leader's drive to `s_meet` (at its cruise speed).
/// A meeting point farther along the new heading shortens the transfers of a sharp turn (the followers
/// meet the leader coming back) but makes the leader drive longer.
pub fn meeting_point(ahead: &Ahead, turn: &Turn, tie: f64) -> f64 {
    let n = ahead.offsets.len();
    let reach = (MEETING_REACH_A * ahead.a).min((ahead.path.length() - turn.s_end).max(0.0));
    let steps = (reach / ahead.a * MEETING_STEPS_PER_A).ceil().max(1.0) as usize;
    let mut best = (f64::INFINITY, turn.s_end);
    for j in 0..=steps {
        let s_meet = turn.s_end + reach * j as f64 / steps as f64;
        let cost = transfer_costs(ahead.followers, &slots_at(ahead, s_meet));
        let col = bottleneck_then_sum(&cost, n, tie);
        let worst = col
            .iter()
            .enumerate()
            .map(|(f, &k)| cost[f * n + k])
            .fold(0.0, f64::max);
        let t = (worst / ahead.follower_speed).max((s_meet - ahead.s).max(0.0) / ahead.leader_speed);
        if t < best.0 - 1e-9 {
            best = (t, s_meet);
        }
    }
    best.1
}

/// While anticipating a turn, a follower's target keeps this fraction of the formation's own closest
/// leader-follower distance from the leader ([`leader_clearance`]): all of it, so a follower on its way
/// round comes no nearer the leader than its slot is. (At 0.75 the sharp turn study's hairpin with two
/// and three followers came closer than without switching; docs/switching.md.)
pub const LEADER_CLEARANCE: f64 = 1.0;

/// How far from the leader a transferring follower's target stays, m: [`LEADER_CLEARANCE`] times the
/// distance from the leader to its nearest slot at size `a`.
pub fn leader_clearance(a: f64, offsets: &[DVec2]) -> f64 {
    let nearest = offsets
        .iter()
        .map(|&u| (u - DVec2::X).length())
        .fold(f64::INFINITY, f64::min);
    LEADER_CLEARANCE * a * nearest
}

/// How much nearer than [`leader_clearance`] the leader must pass a point to be in its way, m: a slot
/// nearest the leader stands exactly that far from the meeting point, the way's end, and that alone
/// does not put it in the way.
const WAY_TOLERANCE: f64 = 1e-9;

/// Whether the leader, driving along its path from where it is to the meeting point `s_meet`, passes
/// `p` nearer than the formation's closest leader-follower distance ([`leader_clearance`]): a follower
/// waiting at `p` for the formation after a turn would stand in the leader's way (at a sharp hairpin,
/// a slot after the turn beside the short stretch between its corners). The way includes the stretch
/// into the meeting point, so a slot beside it, behind the meeting point, is in the way until the
/// leader is past it.
pub fn in_the_leaders_way(ahead: &Ahead, s_meet: f64, p: DVec2) -> bool {
    ahead.s < s_meet
        && ahead.path.nearest_between(p, ahead.s, s_meet).distance(p)
            < leader_clearance(ahead.a, ahead.offsets) - WAY_TOLERANCE
}

/// The least distance between two of the formation's robots (leader included) per metre of `a`.
pub fn neighbour_spacing(offsets: &[DVec2]) -> f64 {
    let mut pts = vec![DVec2::X];
    pts.extend_from_slice(offsets);
    let mut least = f64::INFINITY;
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            least = least.min(p.distance(*q));
        }
    }
    least
}

#[cfg(test)]
mod tests {
    use super::super::assignment::permutations;
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn mirror_swaps_slot_k_with_n_plus_1_minus_k() {
        let mut a = Assignment::identity(5, 0.0);
        a.mirror();
        assert_eq!(a.slot_of, vec![5, 4, 3, 2, 1]);
        a.mirror();
        assert_eq!(a.slot_of, vec![1, 2, 3, 4, 5]);
    }

    #[test]
    fn paper_mode_switches_at_the_threshold_only() {
        let p = FormationParams {
            switching: Switching::Paper,
            ..FormationParams::default()
        };
        let mut a = Assignment::identity(2, PI / 2.0);
        let dummy = [(DVec2::ZERO, 0.0); 2];
        let slots = [DVec2::ZERO; 2];
        assert!(!a.update(&p, PI / 2.0 - 1.0, 0.0, &dummy, &slots, 0.0));
        assert!(a.update(&p, 0.0, 0.1, &dummy, &slots, 0.0), "a 90 degree turn switches");
        assert_eq!(a.slot_of, vec![2, 1]);
        assert!(
            !a.update(&p, 0.1, 0.2, &dummy, &slots, 0.0),
            "re-armed from the new heading"
        );
    }

    /// Twenty deterministic pseudo-random n x n matrices for each n of 1 to 6, as (n, row-major).
    fn random_matrices(mut seed: u64) -> Vec<(usize, Vec<f64>)> {
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as f64 / (1u64 << 31) as f64
        };
        (1..=6)
            .flat_map(|n| std::iter::repeat_n(n, 20))
            .map(|n| (n, (0..n * n).map(|_| rnd()).collect()))
            .collect()
    }

    #[test]
    fn hungarian_matches_brute_force() {
        // Checked against all permutations for n <= 6.
        for (n, m) in random_matrices(12345) {
            let got = hungarian(&m, n);
            let total = |perm: &[usize]| perm.iter().enumerate().map(|(i, &j)| m[i * n + j]).sum::<f64>();
            let mut perm: Vec<usize> = (0..n).collect();
            let mut best = f64::INFINITY;
            permutations(&mut perm, 0, &mut |p| best = best.min(total(p)));
            assert!((total(&got) - best).abs() < 1e-12, "n={n}");
        }
    }

    #[test]
    fn optimal_mode_swaps_crossed_followers_with_hysteresis() {
        let p = FormationParams {
            switching: Switching::Optimal,
            ..FormationParams::default()
        };
        let slots = [DVec2::new(-1.0, 0.0), DVec2::new(1.0, 0.0)];
        // Followers sit on each other's slots: swapping saves 4 m.
        let followers = [(DVec2::new(1.0, 0.0), 0.0), (DVec2::new(-1.0, 0.0), 0.0)];
        let mut a = Assignment::identity(2, 0.0);
        assert!(a.update(&p, 0.0, 0.0, &followers, &slots, 0.0));
        assert_eq!(a.slot_of, vec![2, 1]);
        // Nearly symmetric: a gain below the hysteresis does not switch back.
        let followers = [(DVec2::new(0.05, 0.0), 0.0), (DVec2::new(-0.05, 0.0), 0.0)];
        assert!(!a.update(&p, 0.0, 1.0, &followers, &slots, 0.0));
    }

    /// An `Ahead` for a team whose leader is at `leader` heading +x on `path`, its followers on their
    /// slots of size 1.
    fn ahead_on<'a>(path: &'a Path, offsets: &'a [DVec2], followers: &'a [DVec2], s: f64) -> Ahead<'a> {
        Ahead {
            path,
            s,
            heading: DVec2::X,
            a: 1.0,
            offsets,
            followers,
            window: 0.3,
            follower_clear: 0.5,
            leader_speed: 0.3,
            follower_speed: 0.7,
        }
    }

    /// Plans the corner of a path that drives 6 m along +x and turns by `deg` (left if positive),
    /// 0.2 m before the corner, for `n` followers on their slots; returns the assignment and the plan.
    fn plan_corner(deg: f64, n: usize) -> (Vec<usize>, Option<TurnPlan>, bool) {
        let turn = deg.to_radians();
        let path = if deg.abs() >= 180.0 {
            let off = deg.signum() * 2.4;
            Path::new(DVec2::ZERO, &[[6.0, 0.0], [6.0, off], [-2.0, off]])
        } else {
            let end = DVec2::new(6.0, 0.0) + 8.0 * DVec2::from_angle(turn);
            Path::new(DVec2::ZERO, &[[6.0, 0.0], [end.x, end.y]])
        };
        let offsets = crate::sim::formation::slot_offsets(n);
        let leader = DVec2::new(5.8, 0.0);
        let frame = Frame::along(leader, DVec2::X);
        let followers: Vec<DVec2> = offsets.iter().map(|&u| frame.slot(1.0, u)).collect();
        let ahead = ahead_on(&path, &offsets, &followers, 5.8);
        let mut a = Assignment::identity(n, 0.0);
        let p = FormationParams::default();
        let switched = a.plan_turn(&p, &ahead);
        (a.slot_of, a.plan, switched)
    }

    #[test]
    fn predictive_plans_to_keep_the_slots_at_a_right_angle_and_to_mirror_at_150_degrees() {
        for side in [1.0, -1.0] {
            // 90 deg: the mirror halves one transfer and lengthens the other, so the worst gets longer.
            let (slots, plan, switched) = plan_corner(side * 90.0, 2);
            assert!(!switched && slots == vec![1, 2], "{side}: {slots:?}");
            assert!(
                plan.is_some_and(|p| !p.anticipating()),
                "the turn is planned, not anticipated"
            );
            // 150 deg: equal worst transfers, the mirror's sum is shorter.
            let (slots, plan, switched) = plan_corner(side * 150.0, 2);
            assert!(switched && slots == vec![2, 1], "{side}: {slots:?}");
            assert!(plan.is_some_and(|p| p.anticipating()), "the followers anticipate");
            // 180 deg: the mirror's worst transfer is shorter, but its straight transfers pass within
            // the leader's clearance; the plan keeps the slots (the rollouts still try the mirror).
            let (slots, _, switched) = plan_corner(side * 180.0, 2);
            assert!(!switched && slots == vec![1, 2], "{side}: {slots:?}");
        }
    }

    #[test]
    fn a_planned_sharp_corner_offers_its_candidates_with_the_assignment_before_first() {
        for n in 1..=8 {
            for deg in [90.0, 150.0, 180.0, -135.0] {
                let end = DVec2::new(6.0, 0.0) + 8.0 * DVec2::from_angle(f64::to_radians(deg));
                let path = Path::new(DVec2::ZERO, &[[6.0, 0.0], [end.x, end.y]]);
                let offsets = crate::sim::formation::slot_offsets(n);
                let frame = Frame::along(DVec2::new(5.8, 0.0), DVec2::X);
                let followers: Vec<DVec2> = offsets.iter().map(|&u| frame.slot(1.0, u)).collect();
                let mut a = Assignment::identity(n, 0.0);
                let switched = a.plan_turn(&FormationParams::default(), &ahead_on(&path, &offsets, &followers, 5.8));
                let fresh = a.fresh.clone().expect("a sharp corner is offered to the rollouts");
                assert_eq!(fresh.before, (1..=n).collect::<Vec<_>>());
                assert_eq!(fresh.candidates[0], fresh.before, "n={n}");
                assert!(fresh.candidates.contains(&a.slot_of), "n={n}: the plan's own choice");
                assert_eq!(switched, a.slot_of != fresh.before);
                for r in 0..n {
                    let rotated: Vec<usize> = (0..n).map(|k| (k + r) % n + 1).collect();
                    let reflected: Vec<usize> = (0..n).map(|k| (2 * n - 1 - k + r) % n + 1).collect();
                    assert!(fresh.candidates.contains(&rotated), "n={n}: rotation by {r}");
                    assert!(fresh.candidates.contains(&reflected), "n={n}: reflection by {r}");
                }
                for (i, c) in fresh.candidates.iter().enumerate() {
                    let mut sorted = c.clone();
                    sorted.sort_unstable();
                    assert_eq!(sorted, fresh.before, "n={n}: a permutation");
                    assert!(!fresh.candidates[..i].contains(c), "n={n}: offered twice");
                }
            }
        }
        // On an arc the formation is carried round: nothing is offered.
        let path = Path::rounded(DVec2::ZERO, &[[6.0, 0.0], [2.0, 6.9]], 1.0);
        let offsets = crate::sim::formation::slot_offsets(2);
        let frame = Frame::along(DVec2::new(2.0, 0.0), DVec2::X);
        let followers: Vec<DVec2> = offsets.iter().map(|&u| frame.slot(1.0, u)).collect();
        let mut a = Assignment::identity(2, 0.0);
        for s in [2.0, 2.5, 3.0, 3.5, 4.0, 4.5] {
            a.plan_turn(&FormationParams::default(), &ahead_on(&path, &offsets, &followers, s));
        }
        assert!(a.plan.is_some(), "the arc is planned");
        assert_eq!(a.fresh, None);
    }

    #[test]
    fn predictive_plans_nothing_on_a_straight_path_or_past_the_window() {
        let path = Path::new(DVec2::ZERO, &[[20.0, 0.0]]);
        let offsets = crate::sim::formation::slot_offsets(3);
        let followers: Vec<DVec2> = offsets
            .iter()
            .map(|&u| Frame::along(DVec2::ZERO, DVec2::X).slot(1.0, u))
            .collect();
        let mut a = Assignment::identity(3, 0.0);
        assert!(!a.plan_turn(&FormationParams::default(), &ahead_on(&path, &offsets, &followers, 0.0)));
        assert_eq!(a.plan, None);
        // A corner 2 m ahead is beyond the carrot's 0.3 m: not planned yet.
        let path = Path::new(DVec2::ZERO, &[[6.0, 0.0], [0.0, 1.0]]);
        assert!(!a.plan_turn(&FormationParams::default(), &ahead_on(&path, &offsets, &followers, 4.0)));
        assert_eq!(a.plan, None);
    }

    #[test]
    fn predictive_chooses_for_one_to_eight_followers_without_crossing() {
        for n in 1..=8 {
            for deg in [60.0, 90.0, 135.0, 150.0, 180.0, -120.0, -180.0] {
                let (slots, _, _) = plan_corner(deg, n);
                let mut sorted = slots.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (1..=n).collect::<Vec<_>>(), "n={n} {deg}: a permutation");
            }
        }
        // One follower has nothing to switch to.
        assert_eq!(plan_corner(180.0, 1).0, vec![1]);
    }

    #[test]
    fn the_goal_of_an_anticipated_turn_is_the_slot_after_it_and_moves_on_with_the_path() {
        let path = Path::new(DVec2::ZERO, &[[6.0, 0.0], [6.0, 2.4], [-2.0, 2.4]]);
        let offsets = crate::sim::formation::slot_offsets(2);
        let followers = [DVec2::new(4.3, 0.87), DVec2::new(4.3, -0.87)];
        let ahead = ahead_on(&path, &offsets, &followers, 5.8);
        let mut a = Assignment::identity(2, 0.0);
        a.plan_turn(&FormationParams::default(), &ahead);
        // The mirror with the followers anticipating, as the rollouts choose it at this hairpin.
        a.slot_of = vec![2, 1];
        a.plan.as_mut().expect("planned").aim = Aim::After;
        let plan = a.plan.expect("planned");
        assert!(plan.s_meet >= plan.turn.s_end, "{plan:?}");
        for k in 1..=2 {
            let g = a.goal(k, DVec2::ZERO, &ahead);
            assert!((g - slot_at(&ahead, plan.s_meet, k)).length() < 1e-12);
            // Past the meeting point the goal is the slot where the leader is.
            let later = Ahead {
                s: plan.s_meet + 1.0,
                ..ahead
            };
            assert!((a.goal(k, DVec2::ZERO, &later) - slot_at(&later, plan.s_meet + 1.0, k)).length() < 1e-12);
        }
        // Both slots after the hairpin lie behind the leader's new heading (-x).
        let lead = path.point_at(plan.s_meet);
        assert!(slot_at(&ahead, plan.s_meet, 1).x > lead.x && slot_at(&ahead, plan.s_meet, 2).x > lead.x);
    }

    #[test]
    fn a_slot_after_a_hairpin_beside_the_leaders_way_is_in_its_way_and_the_others_are_not() {
        // The turn study's sharp hairpin to the left with five followers: out along +x, up by its
        // offset (the formation's width, sqrt(3) a, and four robot radii), back along -x; the leader
        // at the first corner.
        let up = 3.0f64.sqrt() + 0.6;
        let path = Path::new(DVec2::ZERO, &[[6.0, 0.0], [6.0, up], [-2.0, up]]);
        let offsets = crate::sim::formation::slot_offsets(5);
        let ahead = ahead_on(&path, &offsets, &[], 6.0);
        let second_corner = 6.0 + up;
        // Meeting at the second corner, the formation's front slot on the right stands 0.5 m beside
        // the climb between the corners; the others stand at least the leader clearance from it.
        let slots = slots_at(&ahead, second_corner);
        let in_way: Vec<bool> = slots
            .iter()
            .map(|&p| in_the_leaders_way(&ahead, second_corner, p))
            .collect();
        assert_eq!(in_way, [true, false, false, false, false], "{slots:?}");
        // Meeting 2 m past it, the slots behind the meeting point stand beside the stretch into it
        // (the rear one on the corner itself): in the way until the leader is past them.
        let later = second_corner + 2.0;
        let slots = slots_at(&ahead, later);
        let in_way: Vec<bool> = slots.iter().map(|&p| in_the_leaders_way(&ahead, later, p)).collect();
        assert_eq!(in_way, [true, true, true, true, true], "{slots:?}");
        let past = ahead_on(&path, &offsets, &[], later + 0.1);
        assert!(slots.iter().all(|&p| !in_the_leaders_way(&past, later, p)));
    }

    #[test]
    fn bottleneck_then_sum_matches_brute_force() {
        for (n, m) in random_matrices(99) {
            let score = |p: &[usize]| {
                p.iter()
                    .enumerate()
                    .fold((0.0f64, 0.0), |(w, t), (i, &j)| (w.max(m[i * n + j]), t + m[i * n + j]))
            };
            let mut perm: Vec<usize> = (0..n).collect();
            let mut all = Vec::new();
            permutations(&mut perm, 0, &mut |p| all.push(score(p)));
            let least = all.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
            let best_sum = all
                .iter()
                .filter(|s| s.0 <= least + 0.05)
                .map(|s| s.1)
                .fold(f64::INFINITY, f64::min);
            let (w, t) = score(&bottleneck_then_sum(&m, n, 0.05));
            assert!(w <= least + 0.05 + 1e-12 && (t - best_sum).abs() < 1e-12, "n={n}");
        }
    }

    #[test]
    fn crossing_transfers_are_found() {
        let x = |a: [f64; 2], b: [f64; 2]| (DVec2::from(a), DVec2::from(b));
        assert!(any_crossing(&[x([0.0, 0.0], [2.0, 2.0]), x([0.0, 2.0], [2.0, 0.0])]));
        assert!(!any_crossing(&[x([0.0, 0.0], [2.0, 0.0]), x([0.0, 1.0], [2.0, 1.0])]));
        // Touching ends are not a crossing.
        assert!(!any_crossing(&[x([0.0, 0.0], [1.0, 1.0]), x([1.0, 1.0], [2.0, 0.0])]));
    }

    #[test]
    fn transfers_that_bring_followers_together_are_not_feasible() {
        // Two followers 2 m apart swap along one line: they would meet head on.
        let from = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0)];
        let to = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0)];
        let cost: Vec<f64> = (0..2)
            .flat_map(|f| to.iter().map(move |t| from[f].distance(*t)))
            .collect();
        let tr = Transfers {
            cost: &cost,
            from: &from,
            to: &to,
            leader: DVec2::new(1.0, 10.0),
            leader_clear: 1.0,
            follower_clear: 0.5,
        };
        assert!(tr.feasible(&[0, 1]));
        assert!(!tr.feasible(&[1, 0]));
        assert_eq!(best_transfers(&tr, 0.05), Some(vec![0, 1]));
        assert_eq!(clear_of(DVec2::new(1.0, 9.5), tr.leader, 1.0), DVec2::new(1.0, 9.0));
    }
}
