//! Rollouts for `predictive` switching at a sharp corner (docs/switching.md, "The `predictive` rule",
//! step 5).
//!
//! When [`super::switching::Assignment::plan_turn`] plans a turn whose corner the leader takes on the
//! spot, the straight transfers it counts say which follower can reach which slot soonest, but not how
//! the team gets there: the leader turning on the spot, the slots swinging round it, the followers'
//! fields and governors holding them off each other. So the world tries the plan's candidates on
//! copies of itself and keeps the one that does best, as a model-predictive controller does.
//!
//! Each copy is the team's model of what happens next: the same world (map, obstacles, other teams,
//! controllers) without the odometry's and the scanner's noise, so it knows nothing of the noise to
//! come. A candidate is an assignment with the followers aiming through the turn as an [`Aim`]
//! says: at their slots of the formation after the turn ("anticipating"), at those but yielding
//! to the leader where one lies in its way to the meeting point, or at their slots as they swing.
//! Every copy runs the same horizon (the leader's drive to the meeting point plus
//! [`HORIZON_AFTER_S`]) and measures the time until every follower has stood within
//! `formed_tolerance` of its slot for [`HOLD_S`] after the leader's heading came round, the closest
//! approach (surface to surface) between two of the team's robots, and the followers' summed path
//! with what each still has to go to its slot at the horizon's end (so a baseline that has not
//! re-formed by then is not the shorter for it). The baseline is the assignment as it was, the
//! followers following their slots: a candidate replaces it only if it re-forms sooner by
//! [`GAIN_S`] and neither comes closer nor drives farther (unless the baseline never re-forms in
//! the horizon). Of those, the soonest re-forming one (then the shortest path) is taken.

use super::switching::{ANTICIPATION_END_RAD, Aim};
use super::{SwitchEvent, World};
use glam::DVec2;

/// How long each rollout runs past the leader's arrival at the meeting point, s.
pub const HORIZON_AFTER_S: f64 = 15.0;
/// How long every follower must stay within `formed_tolerance` of its slot to count as re-formed, s.
pub const HOLD_S: f64 = 1.0;
/// How much sooner a candidate must re-form than the baseline to replace it, s.
pub const GAIN_S: f64 = 0.1;

/// What one rollout measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Seconds from the plan until the team re-formed for good ([`HOLD_S`]); infinite if it did not
    /// within the horizon.
    pub reform_s: f64,
    /// Closest approach between two of the team's robots, surface to surface, m.
    pub closest_m: f64,
    /// The followers' summed path over the horizon and what each still had to go to its slot at its
    /// end (the straight distance), m.
    pub path_m: f64,
}

impl Outcome {
    /// Whether `self` is worth switching to from `baseline`: sooner by [`GAIN_S`], no closer, and no
    /// longer unless the baseline does not re-form within the horizon at all (its followers still have
    /// the re-forming to drive, which the horizon does not see).
    pub fn beats(&self, baseline: &Outcome) -> bool {
        self.reform_s < baseline.reform_s - GAIN_S
            && self.closest_m >= baseline.closest_m
            && (self.path_m <= baseline.path_m || baseline.reform_s.is_infinite())
    }
}

impl World {
    /// Tries the candidates of every turn planned this step at a sharp corner and takes the best
    /// (module documentation). A rollout's own plans keep the plan's choice.
    pub(super) fn roll_out_fresh_plans(&mut self) {
        for ti in 0..self.teams.len() {
            let Some(fresh) = self.teams[ti].assignment.fresh.take() else {
                continue;
            };
            if self.in_rollout {
                continue;
            }
            let baseline = self.roll_out(ti, &fresh.before, Aim::Slots);
            let aims: &[Aim] = if fresh.in_the_way {
                &[Aim::After, Aim::AfterYielding, Aim::Slots]
            } else {
                &[Aim::After, Aim::Slots]
            };
            let mut best: Option<(Outcome, &[usize], Aim)> = None;
            for slot_of in &fresh.candidates {
                for &aim in aims {
                    if slot_of == &fresh.before && aim == Aim::Slots {
                        continue;
                    }
                    let outcome = self.roll_out(ti, slot_of, aim);
                    log::debug!(
                        "rollout t={:.2} team {ti}: slots {slot_of:?} {aim:?}: {outcome:?} \
                         (baseline {baseline:?}, beats: {})",
                        self.time,
                        outcome.beats(&baseline)
                    );
                    let better = best
                        .as_ref()
                        .is_none_or(|(b, _, _)| (outcome.reform_s, outcome.path_m) < (b.reform_s, b.path_m));
                    if outcome.beats(&baseline) && better {
                        best = Some((outcome, slot_of, aim));
                    }
                }
            }
            let Some((_, slot_of, aim)) = best else {
                continue;
            };
            let slot_of = slot_of.to_vec();
            if slot_of != fresh.before {
                self.switch_events.push(SwitchEvent {
                    time: fresh.time,
                    team: ti,
                    slots: slot_of.clone(),
                });
            }
            self.assign(ti, &slot_of, aim);
        }
    }

    /// Gives team `ti` the assignment `slot_of`, its followers aiming through the planned turn as
    /// `aim` says.
    fn assign(&mut self, ti: usize, slot_of: &[usize], aim: Aim) {
        let team = &mut self.teams[ti];
        team.assignment.slot_of = slot_of.to_vec();
        if let Some(plan) = &mut team.assignment.plan {
            plan.aim = aim;
        }
        team.hold_phi = match team.assignment.plan {
            Some(plan) if plan.anticipating() => plan.turn.heading_after.to_angle(),
            _ => team.phi,
        };
        for (&ri, &k) in team.followers.iter().zip(slot_of) {
            self.robots[ri].slot = k;
        }
    }

    /// Runs a noise-free copy of the world with team `ti` on `slot_of` ([`World::assign`]) over the
    /// turn's horizon, measuring what the module documentation says.
    fn roll_out(&self, ti: usize, slot_of: &[usize], aim: Aim) -> Outcome {
        let mut w = self.clone();
        w.in_rollout = true;
        w.noise = None;
        w.scenario.sensing.lidar.noise = 0.0;
        w.assign(ti, slot_of, aim);
        let team = &w.teams[ti];
        let Some(plan) = team.assignment.plan else {
            return Outcome {
                reform_s: f64::INFINITY,
                closest_m: f64::NEG_INFINITY,
                path_m: f64::INFINITY,
            };
        };
        let members: Vec<usize> = std::iter::once(team.leader)
            .chain(team.followers.iter().copied())
            .collect();
        let t0 = w.time;
        let to_meet = (plan.s_meet - team.s_projection).max(0.0) / w.scenario.leader.speed;
        let end = t0 + to_meet + HORIZON_AFTER_S;
        let tol = w.scenario.formation.formed_tolerance;
        let diameter = 2.0 * w.scenario.robot.radius;
        let driven = |w: &World| members[1..].iter().map(|&i| w.robots[i].path_length).sum::<f64>();
        let start = driven(&w);
        let mut out = Outcome {
            reform_s: f64::INFINITY,
            closest_m: f64::INFINITY,
            path_m: 0.0,
        };
        let (mut turned, mut hold_since) = (false, None);
        while w.time < end && w.stop.is_none() {
            w.step();
            for (j, &a) in members.iter().enumerate() {
                for &b in &members[j + 1..] {
                    let d = w.robots[a].pose.pos().distance(w.robots[b].pose.pos()) - diameter;
                    out.closest_m = out.closest_m.min(d);
                }
            }
            let leader = DVec2::from_angle(w.robots[members[0]].pose.theta);
            turned |= leader.angle_to(plan.turn.heading_after).abs() < ANTICIPATION_END_RAD;
            let formed = members[1..].iter().all(|&i| w.robots[i].slot_error <= tol);
            if turned && formed {
                let since = *hold_since.get_or_insert(w.time);
                if out.reform_s.is_infinite() && w.time - since >= HOLD_S - 1e-9 {
                    out.reform_s = since - t0;
                }
            } else {
                // Re-formed for good: a hold that breaks again does not count.
                hold_since = None;
                out.reform_s = f64::INFINITY;
            }
        }
        // What a follower still has to drive to its slot at the horizon's end counts too (for a run
        // that re-formed, at most the tolerance each).
        let to_go: f64 = members[1..].iter().map(|&i| w.robots[i].slot_error).sum();
        out.path_m = driven(&w) - start + to_go;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_candidate_beats_the_baseline_only_sooner_no_closer_and_no_longer_unless_it_never_re_forms() {
        let base = Outcome {
            reform_s: 5.0,
            closest_m: 0.5,
            path_m: 30.0,
        };
        let with = |reform_s, closest_m, path_m| Outcome {
            reform_s,
            closest_m,
            path_m,
        };
        assert!(with(4.0, 0.5, 30.0).beats(&base));
        assert!(with(4.0, 0.8, 29.0).beats(&base));
        assert!(!with(4.95, 0.8, 29.0).beats(&base), "within GAIN_S");
        assert!(!with(4.0, 0.49, 29.0).beats(&base), "closer");
        assert!(!with(4.0, 0.8, 30.1).beats(&base), "longer");
        assert!(!with(f64::INFINITY, 0.8, 29.0).beats(&base), "never re-formed");
        assert!(with(9.0, 0.5, 30.0).beats(&with(f64::INFINITY, 0.5, 30.0)));
        let never = with(f64::INFINITY, 0.5, 30.0);
        assert!(
            with(9.0, 0.5, 40.0).beats(&never),
            "longer, against a baseline that never re-forms"
        );
        assert!(
            !with(9.0, 0.49, 29.0).beats(&never),
            "closer, against a baseline that never re-forms"
        );
    }
}
