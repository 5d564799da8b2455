//! The tracking stage of a step (docs/METHOD.md §6-7): each robot's reference motion and heading, Kanayama's law
//! toward its safe waypoint under the robot's limits and the governor's caps, the adaptive kinematic
//! law and the wheel commands.

use super::robot::wrap;
use super::scenario::ControlParams;
use super::{DVec2, KinematicLaw, Role, World, control};

impl World {
    /// The tracking stage for robot `i` (docs/METHOD.md §6-7): the waypoint's reference motion, Kanayama's law
    /// (eq 20) toward the safe waypoint, the limits and the governor's caps `(fwd, back)`, the adaptive
    /// kinematic law and the wheel commands. `k_ref` is the reference filter's gain `dt /
    /// (reference_filter + dt)` (1 without).
    pub(super) fn track(&mut self, i: usize, dt: f64, k_ref: f64, (fwd, back): (f64, f64)) {
        let s = &self.scenario;
        let c = &s.control;
        let rp = &s.robot;
        let me = self.seen[i];
        let p = me.pos();
        let h = self.seen_heading(i);
        let (team_idx, role) = (self.robots[i].team, self.robots[i].role);
        let target = self.robots[i].target;
        let robot = &mut self.robots[i];
        let waypoint = robot.waypoint;

        // Reference motion of the waypoint (docs/METHOD.md §6): the target's filtered velocity.
        if role != Role::Leader {
            let vt = match robot.prev_target {
                Some(prev) => (target - prev) / dt,
                None => robot.ref_velocity,
            };
            robot.ref_velocity += (vt - robot.ref_velocity) * k_ref;
        }
        robot.prev_target = Some(target);
        let v_w = robot.ref_velocity.length().min(rp.max_v);
        let hold_heading = match role {
            Role::Leader => me.theta,
            Role::Follower(_) => self.teams[team_idx].hold_phi,
        };
        let motion_heading = if v_w > c.still_speed {
            robot.motion_heading.angle(robot.ref_velocity)
        } else {
            hold_heading
        };
        let omega_w = match robot.ref_heading {
            Some(prev) if v_w > c.still_speed => {
                let raw = (wrap(motion_heading - prev) / dt).clamp(-rp.max_omega, rp.max_omega);
                robot.ref_omega + (raw - robot.ref_omega) * k_ref
            }
            _ => 0.0,
        };
        robot.ref_omega = omega_w;
        robot.ref_heading = Some(motion_heading);
        let to_wp = waypoint - p;
        let d = to_wp.length();
        let headings = Headings {
            motion: motion_heading,
            hold: hold_heading,
        };
        let theta_w = reference_heading(c, robot.giving_way, v_w, to_wp, headings);
        // A follower's reference heading turns no faster than `heading_rate` of the robot's top turn
        // rate, so what Kanayama's law tracks is a heading the robot can follow (the bearing, the blend
        // and the hold heading above can swing by more than a radian in a few steps), and the turn rate
        // fed forward is that heading's own: the reference motion's filtered rate lags it, and where the
        // motion swings and swings back it would keep the robot turning away from its reference.
        // With `heading_accel` the rate itself changes no faster than that share of the robot's top
        // angular acceleration: a reference that reverses its turn at once leaves a robot turning the
        // other way behind by as much as it turns while it brakes.
        let mut omega_w = omega_w;
        let theta_w = match (robot.theta_ref, c.reference_max_rate(rp.max_omega)) {
            (Some(prev), Some(max_rate)) if role != Role::Leader => {
                let want = wrap(theta_w - prev);
                let (step, rate) = match c.reference_max_accel(rp.max_alpha) {
                    Some(accel) => {
                        let rate = control::reference_turn_rate(want, robot.theta_ref_rate, max_rate, accel, dt);
                        (rate * dt, rate)
                    }
                    None => {
                        let max_step = max_rate * dt;
                        let step = want.clamp(-max_step, max_step);
                        (step, step / dt)
                    }
                };
                omega_w = rate;
                robot.theta_ref_rate = rate;
                wrap(prev + step)
            }
            _ => theta_w,
        };
        robot.theta_ref = Some(theta_w);
        let err = control::tracking_error_along(me, h, waypoint, theta_w);
        let trig_te = control::sin_cos(err[2]);
        let tracked = control::kanayama_with(err, trig_te, v_w, omega_w, c.k1, c.k2, c.k3);
        // A caller's command replaces the tracking law's for this step (`World::set_command`), or adds
        // to it (`World::add_command`).
        let caller = robot.command_override.take();
        let tracking = caller.is_none_or(|o| o.residual);
        let (v_raw, om_raw) = match caller {
            None => tracked,
            Some(o) if o.residual => (tracked.0 + o.v, tracked.1 + o.omega),
            Some(o) => (o.v, o.omega),
        };
        let (fwd, back) = if caller.is_some_and(|o| !o.governed) {
            (1.0, 1.0)
        } else {
            (fwd, back)
        };
        let (pv, pom) = robot.command;
        // Speed governor: nothing ahead closer than d0 is approached faster than its clearance allows,
        // so a robot whose heading cannot turn away in time slows instead of hitting (docs/METHOD.md §5's waypoint
        // alone cannot stop a nonholonomic robot).
        // The governor has the last word: it brakes harder than `max_accel` when an object is closer than
        // the robot could stop in (within d0 a robot at speed may need more than d0 to stop).
        let mut v_f = v_raw.clamp(-rp.max_v, rp.max_v);
        let mut om_f = om_raw.clamp(-rp.max_omega, rp.max_omega);
        if rp.max_accel > 0.0 {
            v_f = v_f.clamp(pv - rp.max_accel * dt, pv + rp.max_accel * dt);
        }
        // Inside the stop distance on both sides the robot holds midway between the two demands.
        let (lo, hi) = (-rp.max_v * back, rp.max_v * fwd);
        v_f = if lo <= hi { v_f.clamp(lo, hi) } else { 0.5 * (lo + hi) };
        if rp.max_alpha > 0.0 {
            if tracking {
                om_f = control::brake_turn(om_f, omega_w, err[2], rp.max_alpha);
            }
            om_f = om_f.clamp(pom - rp.max_alpha * dt, pom + rp.max_alpha * dt);
        }
        robot.error = err;
        robot.command = (v_f, om_f);
        // The paper's law adapts on the tracking error, which says nothing of a caller's command.
        if tracking && c.active_kinematic_law() == KinematicLaw::Paper && d < c.adapt_radius && v_w > c.still_speed {
            // Adapt only near a moving waypoint, where the tracking error reflects the model's error and
            // not the approach to a distant slot (the law's Lyapunov argument is local).
            robot.kinematic.adapt_with(err, trig_te.0, v_f, om_f, c, dt);
        }
        robot.wheel_command = robot.kinematic.wheel_commands(v_f, om_f);
    }
}

/// The headings a robot's reference heading chooses from, rad: its reference's direction of motion and
/// the heading it holds on a still reference.
#[derive(Clone, Copy)]
struct Headings {
    motion: f64,
    hold: f64,
}

/// The reference heading theta_w (docs/METHOD.md §6.2) of a robot whose waypoint is `to_wp` away and
/// whose reference moves at `v_w`: the bearing of the waypoint (far, still, or giving way to a moving
/// obstacle), the reference's motion heading (near), a blend between (in between), or the hold
/// heading (at a still waypoint).
fn reference_heading(c: &ControlParams, giving_way: bool, v_w: f64, to_wp: DVec2, h: Headings) -> f64 {
    let d = to_wp.length();
    // The bearing's atan2 only where it is used (a close waypoint of a moving reference needs none).
    let bearing = || to_wp.y.atan2(to_wp.x);
    // A robot giving way to a moving obstacle heads for its safe waypoint: its reference's own
    // heading would keep it beside the obstacle as it passes.
    if giving_way && d > 0.02 {
        bearing()
    } else if v_w <= c.still_speed {
        if d > 0.05 { bearing() } else { h.hold }
    } else if d >= c.far_distance {
        bearing()
    } else if d > c.far_distance * 0.5 {
        let u = (d - c.far_distance * 0.5) / (c.far_distance * 0.5);
        wrap(h.motion + u * wrap(bearing() - h.motion))
    } else {
        h.motion
    }
}
