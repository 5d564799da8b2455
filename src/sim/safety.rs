//! The safety stage of a step (docs/METHOD.md §5): the potential field (attraction to the target, repulsion from
//! everything within `d0`), the escape from local minima, the detour round a follower's own leader,
//! the safe waypoint and the speed governor.

use super::{DVec2, GOVERNOR_STOP, Role, Scenario, WAYPOINT_SPEED_FACTOR, World, potential};

/// Something within `d0` of a robot, as the governor reads it.
#[derive(Clone, Copy, Debug)]
pub struct Near {
    /// Clearance, m.
    pub rho: f64,
    /// Unit direction from the robot towards it.
    pub toward: DVec2,
    /// How fast it closes in on the robot by its own motion, m/s (0 for what stays put or moves away).
    pub approach: f64,
}

impl World {
    /// The true positions and the neighbour grid the safety stage reads. Repulsion and the governor work
    /// on what each robot's range sensing measures: the true relative geometry, not the dead-reckoned
    /// positions (their drift would put obstacles where they are not).
    pub(super) fn sense_neighbours(&mut self) {
        self.positions.clear();
        self.positions.extend(self.robots.iter().map(|r| r.pose.pos()));
        let rp = &self.scenario.robot;
        let d0 = self.scenario.potential.d0;
        self.grid.set_cell_size((2.0 * rp.radius + d0).max(0.05));
        self.grid.rebuild(&self.positions);
    }

    /// The safety stage for robot `i` (docs/METHOD.md §5): the potential field's attraction to its target and
    /// repulsion from what is within `d0`, the escape from a local minimum, the safe waypoint (moved at
    /// a bounded speed), and the speed governor's caps, returned as fractions of `robot.max_v`
    /// (forwards, backwards) for the tracking stage.
    pub(super) fn safe_waypoint(&mut self, i: usize, dt: f64) -> (f64, f64) {
        let p = self.seen[i].pos();
        // (A follower's `slot_error_seen` was set with its target, in `update_team`.)
        let target = self.robots[i].target;
        let f_att = self.attraction(i, p, target);
        let f_rep = self.repulsion(i, p, target);
        let caps = if self.near_scratch.is_empty() {
            (1.0, 1.0)
        } else {
            governor(&self.scenario, self.robots[i].true_heading(), &self.near_scratch)
        };
        self.move_waypoint(i, dt, p, target, f_att, f_rep);
        caps
    }

    /// The potential field's attraction of robot `i` (seen at `p`) to `target` (eq 14), around its
    /// leader where the straight way runs through it. Attraction is planned in the seen frame.
    fn attraction(&self, i: usize, p: DVec2, target: DVec2) -> DVec2 {
        let s = &self.scenario;
        let pf = &s.potential;
        let rp = &s.robot;
        let (team_idx, role) = (self.robots[i].team, self.robots[i].role);
        let mut f_att = potential::attractive(p, target, pf.k_a, pf.eps);
        // A follower whose way to its slot runs through its own leader walks around it (see
        // `potential::detour`), at the leader's field's reach, pulled as hard as toward the slot.
        if role != Role::Leader {
            let lead = self.positions[self.teams[team_idx].leader];
            let offset = self.robots[i].pose.pos() - p;
            let block = 2.0 * (rp.radius + s.formation.margin);
            if let Some(via) = potential::detour(p, target, lead - offset, block, 2.0 * rp.radius + pf.d0) {
                f_att = (via - p).normalize_or_zero() * f_att.length();
            }
        }
        f_att
    }

    /// The repulsion on robot `i` from every robot and obstacle within `d0` (eq 15), at its true pose
    /// as a range sensor on the robot would measure it; what is within `d0` is left in `near_scratch`
    /// for the governor (clearance, unit direction towards it). `p` is the robot's seen position and
    /// `target` its target in the same frame.
    fn repulsion(&mut self, i: usize, p: DVec2, target: DVec2) -> DVec2 {
        let s = &self.scenario;
        let pf = &s.potential;
        let rp = &s.robot;
        let (team_idx, role) = (self.robots[i].team, self.robots[i].role);
        let mut f_rep = DVec2::ZERO;
        let reach = 2.0 * rp.radius + pf.d0;
        let robot_keep = (2.0 * s.formation.margin - GOVERNOR_STOP).max(0.0);
        let positions = &self.positions;
        let robots = &self.robots;
        let truth = robots[i].pose;
        let q = truth.pos();
        // The target where the robot's own sensing puts it: shifted by the position estimate's error,
        // so its clearance compares with the robot's on the same map (up to the heading's error).
        let target = target + (q - p);
        // Read only where an object is near (the governor, a direction's fallback): a follower out in
        // the open needs no sine and cosine of its true heading.
        let cached = robots[i].heading;
        let h_true = || cached.unwrap_or_else(|| truth.heading());
        let lane_push = if role == Role::Leader {
            DVec2::ZERO
        } else {
            self.out_of_the_leaders_lane(team_idx, q)
        };
        let near = &mut self.near_scratch;
        near.clear();
        self.grid.for_each_near(q, reach, |j| {
            if j == i {
                return;
            }
            let rho = q.distance(positions[j]) - 2.0 * rp.radius;
            if rho < pf.d0 {
                // The governor counts every robot: a leader must not run its own follower over.
                // Robots are kept `2 margin` apart: the governor's stop is that much farther out for them.
                near.push(Near {
                    rho: rho - robot_keep,
                    toward: (positions[j] - q).try_normalize().unwrap_or_else(h_true),
                    approach: 0.0,
                });
                // A leader leaves room-keeping to its own followers; it still avoids other teams.
                if !(role == Role::Leader && robots[j].team == team_idx) {
                    f_rep +=
                        potential::repulsive(rho, potential::away_from(q, positions[j]), pf.k_r, pf.d0, pf.rho_min);
                }
            }
        });
        if role != Role::Leader {
            f_rep += lane_push;
        }
        // Obstacles within `d0` repel the robot from where it will be `lead_time` ahead (docs/METHOD.md §5 with a
        // lead): a robot heading at a wall is pushed off earlier, one moving away from it later, which
        // damps the wall-to-wall swing of a nonholonomic robot in a narrow passage. The governor still
        // brakes on the clearance where the robot is. A moving obstacle counts as the whole way it will
        // sweep in the robot's reaction time ([`reaction_time`]), for the field and the governor both:
        // a robot must start to give way before the obstacle is within d0 (docs/METHOD.md §5.2).
        let range = pf.d0 + rp.radius;
        let lead = robots[i].v * pf.lead_time;
        let mut lead_point = None;
        // What robot `i` senses: the map, or its last scan's surfaces.
        let obstacles = super::lidar::perceived(&self.obstacles, &self.scans, i);
        let horizon = reaction_time(s);
        let mut giving_way = false;
        let moving_reach = obstacles.fastest() * horizon;
        obstacles.for_each_within_probed(
            &mut self.robots[i].probe_field,
            q,
            range + lead.abs() + moving_reach,
            |k, cl| {
                let velocity = obstacles.velocity_of(k);
                let moving = velocity != DVec2::ZERO;
                let cl = if moving {
                    swept_closest(obstacles, k, q, velocity, horizon, rp.radius)
                } else {
                    cl
                };
                giving_way |= moving && cl.signed_distance - rp.radius < pf.d0;
                // Moving obstacles are kept `2 margin` off, as robots are: neither stops for the other.
                let keep = if moving { robot_keep } else { 0.0 };
                if cl.signed_distance <= range {
                    let toward = (cl.point - q).try_normalize().unwrap_or_else(h_true);
                    let toward = if cl.signed_distance < 0.0 { -toward } else { toward };
                    near.push(Near {
                        rho: cl.signed_distance - rp.radius - keep,
                        toward,
                        approach: (-velocity.dot(toward)).max(0.0),
                    });
                }
                let qp = *lead_point.get_or_insert_with(|| q + h_true() * lead);
                let at_lead = if moving {
                    swept_closest(obstacles, k, qp, velocity, horizon, rp.radius)
                } else if lead == 0.0 {
                    cl
                } else {
                    obstacles.closest_of(k, qp)
                };
                let mut away = potential::away_from(qp, at_lead.point);
                if at_lead.signed_distance < 0.0 {
                    away = -away;
                }
                // A follower is repelled from an obstacle only where it is closer to it than its slot is: the
                // sizing places slots `formation.margin` clear of a gap's walls, and a field reaching `d0`
                // from them would push every follower off its slot, from wall to wall (the paper's field
                // departs here, see `docs/scenarios.md`, `[potential]`). A leader keeps the full `d0`.
                // Beyond `d0` nothing repels, whatever the slot: the slot's clearance is queried only nearer.
                let rho = at_lead.signed_distance - rp.radius - keep;
                // A moving obstacle repels every robot over the full d0: a follower's slot gives no
                // lasting clearance from it.
                let reach = if role == Role::Leader || rho >= pf.d0 || moving {
                    pf.d0
                } else {
                    let slot = obstacles.closest_of(k, target).signed_distance - rp.radius;
                    // (`max` then `min`, not `clamp`: a margin may exceed d0, and then d0 holds.)
                    slot.max(s.formation.margin).min(pf.d0)
                };
                // A reach cut to the slot's clearance keeps the full field's stiffness at its edge.
                f_rep += potential::repulsive_within(rho, away, pf.k_r, pf.d0, reach, pf.rho_min);
            },
        );
        self.robots[i].giving_way = giving_way;
        f_rep
    }

    /// A follower at `q` in its own leader's way (ahead of it, within d0 and inside the lane its body
    /// sweeps) steps aside, off the lane to the side it is already on: the leader's governor stops it
    /// for the follower, and the follower's way to a slot behind the leader runs through it, so neither
    /// would move otherwise. The push, zero for a follower out of the lane.
    fn out_of_the_leaders_lane(&self, team_idx: usize, q: DVec2) -> DVec2 {
        let s = &self.scenario;
        let (pf, rp) = (&s.potential, &s.robot);
        let lead = self.teams[team_idx].leader;
        let rel = q - self.positions[lead];
        if rel.length() - 2.0 * rp.radius >= pf.d0 {
            return DVec2::ZERO;
        }
        let lh = self.robots[lead].true_heading();
        let lane = 2.0 * rp.radius + 2.0 * s.formation.margin;
        let lateral = lh.perp_dot(rel);
        if rel.dot(lh) > 0.0 && lateral.abs() < lane {
            let side = if lateral >= 0.0 { 1.0 } else { -1.0 };
            lh.perp() * side * pf.k_a * (lane - lateral.abs())
        } else {
            DVec2::ZERO
        }
    }

    /// The escape from a local minimum and the safe waypoint of robot `i` (seen at `p`): the field's
    /// waypoint `p + clamp(f_att + f_rep (+ escape), max_step)`, approached at a bounded speed.
    fn move_waypoint(&mut self, i: usize, dt: f64, p: DVec2, target: DVec2, f_att: DVec2, f_rep: DVec2) {
        let s = &self.scenario;
        let pf = &s.potential;
        let rp = &s.robot;
        // Local minima: far from the target yet not moving for `stuck_time` -> slide sideways along the
        // repulsion's tangent (a fixed side per episode, alternating between episodes) for `stuck_time`.
        let robot = &mut self.robots[i];
        let far = p.distance(target) > pf.stuck_distance;
        if far && robot.v.abs() < 0.05 * rp.max_v && robot.escape_time <= 0.0 {
            robot.stuck_time += dt;
        } else {
            robot.stuck_time = (robot.stuck_time - dt).max(0.0);
        }
        if robot.stuck_time > pf.stuck_time {
            robot.stuck_time = 0.0;
            robot.escape_time = pf.stuck_time;
            robot.escape_sign = -robot.escape_sign;
        }
        let mut force = f_att + f_rep;
        robot.escaping = robot.escape_time > 0.0;
        robot.force_escape = DVec2::ZERO;
        if robot.escaping {
            robot.escape_time -= dt;
            let base = f_rep
                .try_normalize()
                .or_else(|| f_att.try_normalize())
                .unwrap_or(DVec2::X);
            robot.force_escape = base.perp() * robot.escape_sign * f_att.length().max(pf.max_step * 0.5);
            force += robot.force_escape;
        }
        // The waypoint moves continuously: the field's can swing across a gap from one step to the next
        // (its repulsion turns with the nearest point), and the tracked point follows it at a bounded speed.
        let field_waypoint = potential::safe_waypoint(p, force, pf.max_step);
        let reach = WAYPOINT_SPEED_FACTOR * rp.max_v * dt;
        let waypoint = robot.waypoint + (field_waypoint - robot.waypoint).clamp_length_max(reach);
        robot.force_attractive = f_att;
        robot.force_repulsive = f_rep;
        robot.waypoint_step = waypoint.distance(robot.waypoint);
        robot.waypoint = waypoint;
    }
}

/// How long a robot takes to get out of a moving obstacle's way, s: a quarter turn, reaching top speed
/// at `robot.max_accel`, and the field's `lead_time`. The turn is a follower's reference heading's,
/// from rest to rest: it turns at up to `control.heading_rate × robot.max_omega` and gains and sheds
/// that rate at `control.heading_accel × robot.max_alpha` (`robot.max_omega` and the robot's own
/// `max_alpha` where either bound is off). A leader's reference is not bounded, so this overestimates
/// its turn, on the safe side.
pub(super) fn reaction_time(s: &Scenario) -> f64 {
    let (rp, c) = (&s.robot, &s.control);
    let accelerate = if rp.max_accel > 0.0 {
        rp.max_v / rp.max_accel
    } else {
        0.0
    };
    let rate = c.reference_max_rate(rp.max_omega).unwrap_or(rp.max_omega);
    let alpha = c.reference_max_accel(rp.max_alpha).unwrap_or(rp.max_alpha);
    turn_time(std::f64::consts::FRAC_PI_2, rate, alpha) + accelerate + s.potential.lead_time
}

/// Time to turn by `angle` from rest to rest at up to `rate`, gaining and shedding it at `alpha` (no
/// bound if 0): `angle / rate + rate / alpha`, or `2 sqrt(angle / alpha)` on a turn too short to reach
/// the rate (the time-optimal profile that `control::reference_turn_rate` follows).
fn turn_time(angle: f64, rate: f64, alpha: f64) -> f64 {
    if alpha <= 0.0 {
        angle / rate
    } else if angle >= rate * rate / alpha {
        angle / rate + rate / alpha
    } else {
        2.0 * (angle / alpha).sqrt()
    }
}

/// Obstacle `k`'s nearest point to `p` over the way it sweeps at `velocity` in the next `horizon` s,
/// the point where it will be. The sweep is sampled at [`sweep_samples`] evenly spaced times, so that
/// the obstacle moves at most `spacing` between two of them however long the horizon.
fn swept_closest(
    obstacles: &super::obstacle_set::ObstacleSet,
    k: usize,
    p: DVec2,
    velocity: DVec2,
    horizon: f64,
    spacing: f64,
) -> super::obstacles::Closest {
    let intervals = sweep_samples(velocity.length() * horizon, spacing);
    (0..=intervals)
        .map(|j| {
            let ahead = velocity * (horizon * j as f64 / intervals as f64);
            let c = obstacles.closest_of(k, p - ahead);
            super::obstacles::Closest {
                point: c.point + ahead,
                signed_distance: c.signed_distance,
            }
        })
        .min_by(|a, b| a.signed_distance.total_cmp(&b.signed_distance))
        .expect("at least one sample")
}

/// The fewest sweep intervals at least [`SWEEP_INTERVALS_MIN`], at most [`SWEEP_INTERVALS_MAX`],
/// that keep each to `spacing` of a sweep `length` m long (the cast saturates: no spacing, the most).
fn sweep_samples(length: f64, spacing: f64) -> usize {
    ((length / spacing).ceil() as usize).clamp(SWEEP_INTERVALS_MIN, SWEEP_INTERVALS_MAX)
}

/// A sweep is sampled at no fewer intervals than this (five times).
const SWEEP_INTERVALS_MIN: usize = 4;
/// Nor more than this: a horizon of tens of seconds (a reference heading that turns very slowly)
/// is still sampled every robot radius for an obstacle at 0.3 m/s over 30 s.
const SWEEP_INTERVALS_MAX: usize = 64;

/// Fractions of the speed limit a robot heading along `h` may drive at (forwards, backwards): for every obstacle or
/// robot closer than d0 (`near`, as the potential field found them) whose direction makes an angle beta
/// with the direction of travel, at most `(rho - GOVERNOR_STOP) / ((d0 - GOVERNOR_STOP) cos beta)`;
/// objects beside or behind it do not limit.
/// Closer than `GOVERNOR_STOP` the fraction turns negative, `2 (rho - GOVERNOR_STOP) / (d0 -
/// GOVERNOR_STOP)`: the robot must back off, in proportion to how far inside it is (twice as steeply as it
/// approaches, which the time step's bound, `Scenario::max_dt`, keeps from overshooting the stop distance
/// in one step), so a plant that does
/// not hold a zero command exactly (the torque level's wheels, a spin on the spot, a slip) cannot creep
/// in. The back-off does not shrink with the object's angle: a slip pushing the robot along its heading
/// closes on an object beside it by the same `cos beta` that the back-off opens, so they balance at a
/// depth that does not grow as the object moves to the side (`Scenario::max_wheel_mean`).
///
/// A moving obstacle that closes in at `approach` m/s takes that much off the robot's own speed
/// towards it: the fraction falls by `approach / (max_v max(cos beta, APPROACH_COS_FLOOR))`, and turns
/// negative (the robot gives way along its heading) where the obstacle alone closes faster than the
/// clearance allows. Within 60 degrees of the heading this keeps the closing speed to what the
/// clearance allows; for an obstacle coming from farther to the side, driving away along the heading
/// opens little of the clearance, and the repulsion steers the robot out of its way instead.
const APPROACH_COS_FLOOR: f64 = 0.5;

pub(super) fn governor(s: &Scenario, h: DVec2, near: &[Near]) -> (f64, f64) {
    let d0 = s.potential.d0;
    let max_v = s.robot.max_v;
    let (mut fwd, mut back): (f64, f64) = (1.0, 1.0);
    for n in near {
        let cos_b = h.dot(n.toward);
        let inside = n.rho - GOVERNOR_STOP;
        let along = cos_b.abs().max(1e-6);
        let mut cap = if inside >= 0.0 {
            (inside / ((d0 - GOVERNOR_STOP) * along)).min(1.0)
        } else {
            (2.0 * inside / (d0 - GOVERNOR_STOP)).max(-1.0)
        };
        if n.approach > 0.0 {
            cap = (cap - n.approach / (max_v * along.max(APPROACH_COS_FLOOR))).max(-1.0);
        }
        if cos_b > 0.0 {
            fwd = fwd.min(cap);
        } else {
            back = back.min(cap);
        }
    }
    (fwd, back)
}

#[cfg(test)]
mod tests {
    use super::{SWEEP_INTERVALS_MAX, SWEEP_INTERVALS_MIN, sweep_samples, turn_time};
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn a_turn_takes_longer_the_slower_its_rate_builds_up() {
        // No acceleration bound: the angle at the top rate.
        assert_eq!(turn_time(FRAC_PI_2, 3.0, 0.0), FRAC_PI_2 / 3.0);
        // Long turn: rate / alpha = 0.3 s more than at the top rate throughout (half of it speeding up,
        // half slowing down).
        assert!((turn_time(FRAC_PI_2, 3.0, 10.0) - (FRAC_PI_2 / 3.0 + 0.3)).abs() < 1e-12);
        // Short turn: never at the top rate, half the angle speeding up and half slowing down.
        assert!((turn_time(FRAC_PI_2, 3.0, 2.0) - 2.0 * (FRAC_PI_2 / 2.0).sqrt()).abs() < 1e-12);
        // Continuous where the two meet (rate^2 / alpha = 0.9 rad), and never shorter than at the top
        // rate from the start.
        assert!((turn_time(0.9, 3.0, 10.0) - turn_time(0.9 - 1e-12, 3.0, 10.0)).abs() < 1e-9);
        for alpha in [0.5, 2.0, 6.0, 20.0] {
            assert!(turn_time(FRAC_PI_2, 3.0, alpha) > FRAC_PI_2 / 3.0);
        }
    }

    #[test]
    fn a_long_sweep_is_sampled_every_spacing() {
        assert_eq!(
            sweep_samples(0.3, 0.15),
            SWEEP_INTERVALS_MIN,
            "a short sweep keeps five samples"
        );
        assert_eq!(sweep_samples(2.0, 0.25), 8);
        assert_eq!(sweep_samples(2.1, 0.25), 9);
        assert_eq!(sweep_samples(1e6, 0.15), SWEEP_INTERVALS_MAX);
        assert_eq!(sweep_samples(1.0, 0.0), SWEEP_INTERVALS_MAX);
        assert_eq!(sweep_samples(0.0, 0.15), SWEEP_INTERVALS_MIN);
    }
}
