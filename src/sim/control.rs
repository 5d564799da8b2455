//! Tracking and adaptive controllers (docs/METHOD.md §6-8).
//!
//! - Kanayama tracking (eq 20) of the safe waypoint: `v_f = v_w cos(theta_E) + K1 x_E`,
//!   `omega_f = omega_w + K2 v_w y_E + K3 sin(theta_E)`, saturated to the robot's limits.
//! - Adaptive kinematic layer (eq 22): wheel speed commands `[[a1h, a2h], [a1h, -a2h]] [v_f, omega_f]`,
//!   the estimates adapted by the `motion` law ([`KinematicEstimates::observe`], on the measured motion
//!   against the wheel speeds) or the paper's eq 25 (`d a1h/dt = gamma1 x_E v_f`,
//!   `d a2h/dt = gamma2 omega_f sin(theta_E) / K2`, on the tracking errors), projected onto
//!   `[nominal (1 - f), nominal (1 + f)]` so the estimates stay bounded.
//! - Adaptive torque layer (eq 27-33): `tau = -K_d E_c + Y_c P_hat - u_s`,
//!   `u_s = (c0h + c1h |v|) tanh(E_c / eps)` (a smooth sign, integrated as a damping so the torque does
//!   not chatter), adapting on the error the step's torque left, and
//!   `dP_hat/dt = -Gamma Y_c^T E_c - sigma (P_hat - P_0)`, `dc0h/dt = gamma3 |E_c| - sigma c0h`,
//!   `dc1h/dt = gamma4 |v| |E_c| - sigma c1h`: the sigma (leakage) terms keep the estimates from
//!   drifting under noise, at the price of a small bias towards the nominal values; `P_hat` is also
//!   projected onto a bounded interval around the nominal values.

use super::dynamics::MassParams;
use super::robot::{Geometry, Pose, wrap};
use super::scenario::ControlParams;
use glam::DVec2;

/// Eq 19's error in the robot frame: `x_E = cos(theta) dx + sin(theta) dy`,
/// `y_E = -sin(theta) dx + cos(theta) dy`, `theta_E = wrap(theta_w - theta)`.
pub fn tracking_error(robot: Pose, waypoint: DVec2, theta_w: f64) -> [f64; 3] {
    tracking_error_along(robot, robot.heading(), waypoint, theta_w)
}

/// [`tracking_error`] with the robot's unit heading `(cos theta, sin theta)` already at hand.
pub fn tracking_error_along(robot: Pose, heading: DVec2, waypoint: DVec2, theta_w: f64) -> [f64; 3] {
    let (dx, dy) = (waypoint.x - robot.x, waypoint.y - robot.y);
    let (c, s) = (heading.x, heading.y);
    [c * dx + s * dy, -s * dx + c * dy, wrap(theta_w - robot.theta)]
}

/// Eq 20 (Kanayama): (v_f, omega_f) from the error and the reference (v_w, omega_w). Not saturated.
pub fn kanayama(err: [f64; 3], v_w: f64, omega_w: f64, k1: f64, k2: f64, k3: f64) -> (f64, f64) {
    kanayama_with(err, err[2].sin_cos(), v_w, omega_w, k1, k2, k3)
}

/// [`kanayama`] with `(sin theta_E, cos theta_E)` already at hand (the adaptation law needs the sine too).
pub fn kanayama_with(
    err: [f64; 3],
    (sin_te, cos_te): (f64, f64),
    v_w: f64,
    omega_w: f64,
    k1: f64,
    k2: f64,
    k3: f64,
) -> (f64, f64) {
    let [xe, ye, _] = err;
    (v_w * cos_te + k1 * xe, omega_w + k2 * v_w * ye + k3 * sin_te)
}

/// The turn rate `omega` limited so that a robot turning toward its reference heading can still stop
/// turning, at `max_alpha`, by the time the heading error `theta_e` is gone:
/// `|omega - omega_w| <= sqrt(2 max_alpha |theta_e|)` while `omega - omega_w` closes `theta_e`.
///
/// Eq 20's `K3 sin(theta_E)` (and `K2 v_w y_E`) ask for a turn rate in proportion to the error; a robot
/// whose angular acceleration is low next to those gains then overshoots the heading by as much as it
/// had to turn and swings from side to side about its waypoint (a limit cycle that leaves a follower
/// metres behind its slot). Under the cap it decelerates on the curve a time-optimal turn takes. Turning
/// away from the reference heading (eq 20's `y_E` term steering back onto the line) is left alone.
pub fn brake_turn(omega: f64, omega_w: f64, theta_e: f64, max_alpha: f64) -> f64 {
    let closing = omega - omega_w;
    if closing * theta_e <= 0.0 {
        return omega;
    }
    let cap = (2.0 * max_alpha * theta_e.abs()).sqrt();
    omega_w + closing.clamp(-cap, cap)
}

/// The turn rate, rad/s, of a reference heading `want` rad short of the heading it is drawn to and turning
/// at `rate` now: the fastest that still stops there under `max_rate` and `max_accel`, reached by a
/// change of at most `max_accel * dt`. Braking is the time-optimal curve in steps of `dt`: the rate `w`
/// from which the steps down to rest, `w dt / 2 + w^2 / (2 max_accel)` in all, cover what is left, and
/// in the last step no more than what is left.
pub fn reference_turn_rate(want: f64, rate: f64, max_rate: f64, max_accel: f64, dt: f64) -> f64 {
    let braking = max_accel * ((0.25 * dt * dt + 2.0 * want.abs() / max_accel).sqrt() - 0.5 * dt);
    let goal = want.signum() * braking.min(max_rate).min(want.abs() / dt);
    let dv = max_accel * dt;
    (rate + (goal - rate).clamp(-dv, dv)).clamp(-max_rate, max_rate)
}

/// `(sin x, cos x)` from one libm `sincos` call (the same bits as `sin` and `cos`). Out of line: inlined,
/// the optimiser may sink the cosine past a branch to its use and then needs two calls.
#[inline(never)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// `atan2` of a vector, remembered with the vector's bits: a leader's reference velocity stays the same
/// along a straight stretch of its path, and so does its heading. Exact: the same bits in, the same bits
/// out (bits, not `==`: `atan2` tells -0.0 from 0.0).
#[derive(Clone, Copy, Debug, Default)]
pub struct AngleMemo {
    of: Option<[u64; 2]>,
    angle: f64,
}

impl AngleMemo {
    /// `v.y.atan2(v.x)`.
    pub fn angle(&mut self, v: DVec2) -> f64 {
        let bits = [v.x.to_bits(), v.y.to_bits()];
        if self.of != Some(bits) {
            self.angle = v.y.atan2(v.x);
            self.of = Some(bits);
        }
        self.angle
    }
}

/// The `motion` law's window, s: long enough that the pose's noise (a fix's correction, a slip) is small
/// against the window's motion, short enough to follow a turn.
pub const MOTION_WINDOW_S: f64 = 1.0;
/// A window adapts a1 only if the wheels say the robot drove at least this far, m, and a2 only if they
/// say it turned at least [`MOTION_MIN_TURN_RAD`]: a robot standing still, whose pose moves only by its
/// noise, teaches nothing.
pub const MOTION_MIN_ARC_M: f64 = 0.02;
pub const MOTION_MIN_TURN_RAD: f64 = 0.05;

/// One normalised least-mean-squares step of `estimate` towards `wheel = estimate x measured`, projected
/// onto `bounds`: `estimate + gain (wheel - estimate measured) measured / (measured^2 + floor^2)`, taken
/// only if the wheels say the robot moved at least `floor` (`|wheel / estimate| >= floor`).
fn nlms_step(estimate: f64, bounds: (f64, f64), wheel: f64, measured: f64, floor: f64, gain: f64) -> f64 {
    if (wheel / estimate).abs() < floor {
        return estimate;
    }
    let step = gain * (wheel - estimate * measured) * measured / (measured * measured + floor * floor);
    (estimate + step).clamp(bounds.0, bounds.1)
}

/// What the `motion` law has accumulated since its window began.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct MotionWindow {
    /// The pose the controllers saw at the previous step and its unit heading (`None` before the first).
    last: Option<(Pose, DVec2)>,
    /// `S1 = integral (w_r + w_l) / 2 dt` and `S2 = integral (w_r - w_l) / 2 dt`, rad.
    wheel_sum: f64,
    wheel_diff: f64,
    /// The seen pose's forward motion over the window, each step's displacement along its mid heading, m,
    /// and its heading change, summed step by step (no wrap), rad.
    driven: f64,
    turned: f64,
    elapsed: f64,
}

/// The kinematic estimates a1h (of 1/r) and a2h (of L/(2r)) and their projection interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicEstimates {
    pub a1: f64,
    pub a2: f64,
    pub a1_bounds: (f64, f64),
    pub a2_bounds: (f64, f64),
    window: MotionWindow,
}

impl KinematicEstimates {
    pub fn nominal(g: Geometry, bound: f64) -> Self {
        let a1 = 1.0 / g.wheel_radius;
        let a2 = g.separation / (2.0 * g.wheel_radius);
        Self {
            a1,
            a2,
            a1_bounds: (a1 * (1.0 - bound), a1 * (1.0 + bound)),
            a2_bounds: (a2 * (1.0 - bound), a2 * (1.0 + bound)),
            window: MotionWindow::default(),
        }
    }

    /// The `motion` law, once per step after the plant moved: `wheels` the wheel speeds of the step
    /// (rad/s, what the encoders read), `seen` the pose the controllers see after it and `heading` its
    /// unit heading.
    ///
    /// The wheel model says `S1 = a1 ds` and `S2 = a2 dtheta` for a window in which the robot drove `ds`
    /// and turned `dtheta`. Each [`MOTION_WINDOW_S`] both are measured from the seen pose (each step's
    /// displacement along its mid heading, and its heading change) and each estimate takes a
    /// normalised least-mean-squares step of `gain`:
    /// `a1 += gain (S1 - a1 ds) ds / (ds^2 + MOTION_MIN_ARC_M^2)`, the same for a2 with the turn, then the
    /// projection. Where the seen pose is the dead reckoning of this same model (odometry), `S1 = a1 ds`
    /// holds by construction and nothing changes.
    pub fn observe(&mut self, wheels: [f64; 2], seen: Pose, heading: DVec2, gain: f64, dt: f64) {
        let w = &mut self.window;
        let Some((last, last_heading)) = w.last.replace((seen, heading)) else {
            return;
        };
        w.wheel_sum += 0.5 * (wheels[0] + wheels[1]) * dt;
        w.wheel_diff += 0.5 * (wheels[0] - wheels[1]) * dt;
        // Along the bisector of the step's two headings, the direction dead reckoning's midpoint rule
        // moves in: exact for it, and blind to a fix's sideways correction.
        let mid = (last_heading + heading).try_normalize().unwrap_or(heading);
        w.driven += (seen.pos() - last.pos()).dot(mid);
        w.turned += wrap(seen.theta - last.theta);
        w.elapsed += dt;
        if w.elapsed < MOTION_WINDOW_S - 1e-9 {
            return;
        }
        let (s1, s2, ds, turned) = (w.wheel_sum, w.wheel_diff, w.driven, w.turned);
        *w = MotionWindow {
            last: w.last,
            ..MotionWindow::default()
        };
        self.a1 = nlms_step(self.a1, self.a1_bounds, s1, ds, MOTION_MIN_ARC_M, gain);
        self.a2 = nlms_step(self.a2, self.a2_bounds, s2, turned, MOTION_MIN_TURN_RAD, gain);
    }

    /// The body speeds (v, omega) the estimated wheel model gives for wheel speeds [w_r, w_l]:
    /// `v = (w_r + w_l) / (2 a1)`, `omega = (w_r - w_l) / (2 a2)` (the inverse of eq 22).
    pub fn body_speeds(&self, wheels: [f64; 2]) -> (f64, f64) {
        (
            (wheels[0] + wheels[1]) / (2.0 * self.a1),
            (wheels[0] - wheels[1]) / (2.0 * self.a2),
        )
    }

    /// Eq 22: wheel speed commands [w_rc, w_lc] for (v_f, omega_f).
    pub fn wheel_commands(&self, v_f: f64, omega_f: f64) -> [f64; 2] {
        [self.a1 * v_f + self.a2 * omega_f, self.a1 * v_f - self.a2 * omega_f]
    }

    /// Eq 25 with projection: one Euler step of the adaptation laws.
    pub fn adapt(&mut self, err: [f64; 3], v_f: f64, omega_f: f64, c: &ControlParams, dt: f64) {
        self.adapt_with(err, err[2].sin(), v_f, omega_f, c, dt);
    }

    /// [`Self::adapt`] with `sin theta_E` already at hand (from [`kanayama_with`]).
    #[inline]
    pub fn adapt_with(&mut self, err: [f64; 3], sin_te: f64, v_f: f64, omega_f: f64, c: &ControlParams, dt: f64) {
        let (gamma1, gamma2, k2) = (c.gamma1, c.gamma2, c.k2);
        let xe = err[0];
        self.a1 = (self.a1 + dt * gamma1 * xe * v_f).clamp(self.a1_bounds.0, self.a1_bounds.1);
        if k2 > 0.0 {
            self.a2 = (self.a2 + dt * gamma2 * omega_f * sin_te / k2).clamp(self.a2_bounds.0, self.a2_bounds.1);
        }
    }
}

/// The torque-layer estimates are projected onto `nominal +- P_BOUND |nominal|` (the plant's masses and
/// inertias may be up to 10x the nominal ones).
pub const P_BOUND: f64 = 10.0;

/// State of the adaptive torque layer of one robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLayer {
    /// Estimate of P = [M11, M12, (r^2/L) m_c d_c].
    pub p_hat: [f64; 3],
    /// The nominal P the leakage pulls towards.
    p_nominal: [f64; 3],
    /// The projection interval of each estimate, `nominal -+ (P_BOUND |nominal| + 1e-9)`, computed once.
    p_bounds: [(f64, f64); 3],
    pub c0: f64,
    pub c1: f64,
    /// Estimate of a steady torque on each wheel [right, left], N m (the plant's `tau_d`), fed forward.
    pub tau_hat: [f64; 2],
    /// Previous wheel speed command, for its derivative.
    pub prev_command: Option<[f64; 2]>,
    /// The regressor `Y_c` of the last [`Self::torque_terms`], for [`Self::adapt`].
    regressor: [[f64; 3]; 2],
}

impl TorqueLayer {
    /// The nominal P the leakage pulls towards.
    pub fn p_nominal(&self) -> [f64; 3] {
        self.p_nominal
    }

    pub fn new(nominal: &MassParams) -> Self {
        let p = nominal.p();
        let p_bounds = p.map(|nominal| {
            let bound = P_BOUND * nominal.abs() + 1e-9;
            (nominal - bound, nominal + bound)
        });
        Self {
            p_hat: p,
            p_nominal: p,
            p_bounds,
            c0: 0.0,
            c1: 0.0,
            tau_hat: [0.0; 2],
            prev_command: None,
            regressor: [[0.0; 3]; 2],
        }
    }

    /// Eq 30 as the plant integrator needs it: returns `(rest, damping)` with the torque on wheel i
    /// `tau_i(w') = rest_i - damping_i w'_i` as a function of the wheel speed `w'` at the end of the step.
    ///
    /// The feedback parts (`-K_d E_c` and the robust term `u_s`) are handed to the plant to integrate
    /// implicitly (see `dynamics::step_wheels`): a wheel's inertia is of order 1e-3 kg m^2, so any explicit
    /// torque feedback at the planner's 100 Hz would be unstable, where a real robot closes this loop at a
    /// kHz. The regressor `Y_c` is kept for [`Self::adapt`], which runs once the plant has stepped.
    #[inline]
    pub fn torque_terms(
        &mut self,
        c: &ControlParams,
        command: [f64; 2],
        wheels: [f64; 2],
        thetadot: f64,
        dt: f64,
    ) -> ([f64; 2], [f64; 2]) {
        let dv = match self.prev_command {
            Some(prev) => [(command[0] - prev[0]) / dt, (command[1] - prev[1]) / dt],
            None => [0.0, 0.0],
        };
        self.prev_command = Some(command);
        let e = [wheels[0] - command[0], wheels[1] - command[1]];
        // Y_c (eq 31).
        let y = [
            [dv[0], dv[1], thetadot * command[1]],
            [dv[1], dv[0], -thetadot * command[0]],
        ];
        self.regressor = y;
        let yp = [
            y[0][0] * self.p_hat[0] + y[0][1] * self.p_hat[1] + y[0][2] * self.p_hat[2],
            y[1][0] * self.p_hat[0] + y[1][1] * self.p_hat[1] + y[1][2] * self.p_hat[2],
        ];
        let speed = (wheels[0] * wheels[0] + wheels[1] * wheels[1]).sqrt();
        let gain = self.c0 + self.c1 * speed;
        let mut rest = [0.0; 2];
        let mut damping = [0.0; 2];
        for i in 0..2 {
            // The robust term as a damping on the end-of-step error, `u_s = k_s E'` with the secant
            // `k_s = gain tanh(E / eps) / E` (its limit `gain / eps` at E = 0): k_s >= 0, so the implicit
            // step only ever shrinks the error and cannot overshoot it into a step-to-step chatter.
            // Capped at `K_S_MAX`: as `sign_eps` vanishes the smooth sign becomes a step, and its secant
            // at zero error would overflow.
            let x = e[i] / c.sign_eps;
            let secant = if x.abs() > 1e-6 {
                x.tanh() / x
            } else {
                1.0 - x * x / 3.0
            };
            let k_s = (gain * secant / c.sign_eps).min(K_S_MAX);
            rest[i] = (c.k_d + k_s) * command[i] + yp[i] + self.tau_hat[i];
            damping[i] = c.k_d + k_s;
        }
        (rest, damping)
    }

    /// Eq 33 with leakage and projection, one step of dt: adapts on the error `E_c = w' - w_c` that the
    /// step's torque left, `w'` the wheel speeds after the plant stepped. (The error before the step
    /// still holds the command's jump, which the step's feedforward `Y_c P_hat` is about to cover: adapting
    /// on it would pair each jump with itself and push the inertia estimates up by the commands'
    /// roughness, whatever the plant.)
    #[inline]
    pub fn adapt(&mut self, c: &ControlParams, wheels_after: [f64; 2], dt: f64) {
        let Some(command) = self.prev_command else {
            return;
        };
        let e = [wheels_after[0] - command[0], wheels_after[1] - command[1]];
        let y = self.regressor;
        for (k, p_hat) in self.p_hat.iter_mut().enumerate() {
            let yte = y[0][k] * e[0] + y[1][k] * e[1];
            let nominal = self.p_nominal[k];
            let (lo, hi) = self.p_bounds[k];
            *p_hat = (*p_hat + dt * (-c.gamma_p * yte - c.leakage * (*p_hat - nominal))).clamp(lo, hi);
        }
        let speed = (wheels_after[0] * wheels_after[0] + wheels_after[1] * wheels_after[1]).sqrt();
        let e_norm = (e[0] * e[0] + e[1] * e[1]).sqrt();
        for (tau, e) in self.tau_hat.iter_mut().zip(e) {
            *tau = (*tau - dt * (c.gamma_d * e + c.leakage * *tau)).clamp(-TAU_HAT_MAX, TAU_HAT_MAX);
        }
        self.c0 = (self.c0 + dt * (c.gamma3 * e_norm - c.leakage * self.c0)).clamp(0.0, C0_MAX);
        self.c1 = (self.c1 + dt * (c.gamma4 * speed * e_norm - c.leakage * self.c1)).clamp(0.0, C1_MAX);
    }
}

/// Upper bounds of the robust gains c0 (N m) and c1 (N m s/rad): the projection that keeps them finite.
pub const C0_MAX: f64 = 2.0;
/// The largest damping the robust term adds, N m s/rad: 100 times `control.k_d`'s largest value.
pub const K_S_MAX: f64 = 1e4;
/// Bound of the steady-torque estimate, N m (the plant's disturbance is within +-10 N m).
pub const TAU_HAT_MAX: f64 = 10.0;
pub const C1_MAX: f64 = 0.2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::step_wheels;
    use crate::sim::scenario::RobotParams;

    #[test]
    fn a_reference_heading_turns_within_its_rate_and_acceleration_and_stops_on_its_goal() {
        let (max_rate, accel, dt) = (std::f64::consts::PI, 6.0, 0.01);
        // Drawn 3 rad round from rest, then, a third of the way, back the other way: the rate never changes by more
        // than accel * dt, never exceeds max_rate, and the heading settles on each goal without
        // overshooting it by more than a step's change.
        let (mut heading, mut rate) = (0.0_f64, 0.0_f64);
        for (goal, steps) in [(3.0, 60), (-1.0, 400), (-1.0, 100)] {
            let mut beyond = 0.0_f64;
            for _ in 0..steps {
                let next = reference_turn_rate(goal - heading, rate, max_rate, accel, dt);
                assert!((next - rate).abs() <= accel * dt + 1e-12, "{rate} -> {next}");
                assert!(next.abs() <= max_rate);
                rate = next;
                heading += rate * dt;
                if goal < 0.0 {
                    beyond = beyond.max(goal - heading);
                }
            }
            if steps > 60 {
                assert!((heading - goal).abs() < 1e-6, "{heading} vs {goal}");
                // Entering the braking curve between two steps costs at most one step's change.
                assert!(beyond <= accel * dt * dt, "overshot by {beyond}");
                assert_eq!(rate, 0.0);
            }
        }
        // At the goal and at rest it stays.
        assert_eq!(reference_turn_rate(0.0, 0.0, max_rate, accel, dt), 0.0);
    }

    #[test]
    fn a_turn_toward_the_reference_slows_to_stop_on_it() {
        // 0.5 rad to go at 4 rad/s^2: at most 2 rad/s closing; the reference's own rate is added.
        assert!((brake_turn(5.0, 0.0, 0.5, 4.0) - 2.0).abs() < 1e-12);
        assert!((brake_turn(-5.0, 0.0, -0.5, 4.0) + 2.0).abs() < 1e-12);
        assert!((brake_turn(5.0, 1.0, 0.5, 4.0) - 3.0).abs() < 1e-12);
        // Under the cap, turning away, or with nothing left to close: unchanged.
        assert_eq!(brake_turn(1.5, 0.0, 0.5, 4.0), 1.5);
        assert_eq!(brake_turn(-3.0, 0.0, 0.5, 4.0), -3.0);
        assert_eq!(brake_turn(3.0, 0.0, 0.0, 4.0), 3.0);
        // Followed step by step at max_alpha, the capped turn ends on the heading with no overshoot.
        let (dt, alpha) = (0.001, 4.0);
        let (mut te, mut om) = (1.5f64, 0.0f64);
        let mut least = te;
        for _ in 0..5000 {
            let want = brake_turn(20.0 * te.sin(), 0.0, te, alpha);
            om = want.clamp(om - alpha * dt, om + alpha * dt);
            te -= om * dt;
            least = least.min(te);
        }
        assert!(least > -0.02 && te.abs() < 0.01, "overshoot to {least}, ends at {te}");
    }

    #[test]
    fn error_transform_rotates_into_the_robot_frame() {
        // Robot at (1, 1) facing +y; waypoint 2 m ahead and 1 m to its left (i.e. at (0, 3)).
        let e = tracking_error(
            Pose::new(1.0, 1.0, std::f64::consts::FRAC_PI_2),
            DVec2::new(0.0, 3.0),
            0.0,
        );
        assert!((e[0] - 2.0).abs() < 1e-12 && (e[1] - 1.0).abs() < 1e-12);
        assert!((e[2] + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn a_remembered_angle_is_the_atan2() {
        let mut memo = AngleMemo::default();
        let vs = [
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(-1.0, 0.0),
            DVec2::new(-1.0, -0.0),
            DVec2::new(-1.0, -0.0),
            DVec2::new(0.0, 0.0),
            DVec2::new(-0.0, 0.0),
            DVec2::new(0.3, -0.7),
            DVec2::new(0.3, -0.7),
            DVec2::new(f64::NAN, 1.0),
            DVec2::new(0.3, -0.7),
        ];
        for v in vs {
            assert_eq!(memo.angle(v).to_bits(), v.y.atan2(v.x).to_bits(), "{v}");
        }
    }

    #[test]
    fn kanayama_commands_match_eq_20() {
        let (v, w) = kanayama([0.5, -0.2, 0.3], 0.4, 0.1, 2.0, 6.0, 4.0);
        assert!((v - (0.4 * 0.3f64.cos() + 1.0)).abs() < 1e-12);
        assert!((w - (0.1 + 6.0 * 0.4 * -0.2 + 4.0 * 0.3f64.sin())).abs() < 1e-12);
    }

    #[test]
    fn adaptive_estimates_stay_in_their_bounds() {
        let g = Geometry {
            wheel_radius: 0.035,
            separation: 0.23,
        };
        let mut k = KinematicEstimates::nominal(g, 0.5);
        for i in 0..10_000 {
            let s = if i % 2000 < 1000 { 1.0 } else { -1.0 };
            let c = ControlParams {
                gamma1: 1e3,
                gamma2: 1e3,
                k2: 6.0,
                ..ControlParams::default()
            };
            k.adapt([5.0 * s, 0.0, 1.2 * s], 3.0, 2.0 * s, &c, 0.01);
            assert!(k.a1 >= k.a1_bounds.0 && k.a1 <= k.a1_bounds.1);
            assert!(k.a2 >= k.a2_bounds.0 && k.a2 <= k.a2_bounds.1);
        }
        assert!(
            k.a1 == k.a1_bounds.0 || k.a1 == k.a1_bounds.1,
            "large gains saturate at a bound"
        );
    }

    #[test]
    fn the_motion_law_converges_to_the_plant_and_keeps_a_consistent_model() {
        let nominal = Geometry {
            wheel_radius: 0.035,
            separation: 0.23,
        };
        let plant = Geometry {
            wheel_radius: 0.035 * 0.92,
            separation: 0.23 * 1.07,
        };
        let dt = 0.01;
        // The same wheel speeds drive a pose through the plant and through the nominal model: the first
        // teaches the plant's values, the second (the estimates' own dead reckoning) teaches nothing.
        for (seen_geometry, want) in [(plant, plant), (nominal, nominal)] {
            let mut k = KinematicEstimates::nominal(nominal, 0.5);
            let mut pose = Pose::new(0.0, 0.0, 0.0);
            for i in 0..6000 {
                let t = i as f64 * dt;
                let wheels = [9.0 + 3.0 * (0.3 * t).sin(), 9.0 - 3.0 * (0.3 * t).sin()];
                let (v, omega) = seen_geometry.body_speeds(wheels);
                pose = pose.integrate(v, omega, dt);
                k.observe(wheels, pose, pose.heading(), 0.2, dt);
            }
            let (a1, a2) = (1.0 / want.wheel_radius, want.separation / (2.0 * want.wheel_radius));
            assert!((k.a1 / a1 - 1.0).abs() < 1e-3, "a1 {} against {a1}", k.a1);
            assert!((k.a2 / a2 - 1.0).abs() < 1e-3, "a2 {} against {a2}", k.a2);
        }
    }

    #[test]
    fn a_steady_drag_is_learnt_and_the_wheels_track_without_chatter() {
        let r = RobotParams::default();
        let nominal = MassParams::nominal(&r);
        let plant = MassParams {
            m_c: nominal.m_c * 3.0,
            m_w: nominal.m_w * 3.0,
            ..nominal
        };
        let c = ControlParams::default();
        let mut layer = TorqueLayer::new(&nominal);
        let (dt, drag) = (0.01, 0.1);
        let mut w = [8.0, 8.0];
        let mut prev_err = [0.0; 2];
        let mut sign_flips = 0;
        for i in 0..6000 {
            let cmd = [8.0, 8.0];
            let (rest, damping) = layer.torque_terms(&c, cmd, w, 0.0, dt);
            w = step_wheels(&plant.matrices(), w, 0.0, damping, rest, [drag, drag], dt);
            layer.adapt(&c, w, dt);
            let err = [w[0] - cmd[0], w[1] - cmd[1]];
            if i > 0 && err[0] * prev_err[0] < 0.0 && err[0].abs() > 1e-3 {
                sign_flips += 1;
            }
            prev_err = err;
        }
        // The steady-torque estimate takes the drag (the leakage leaves a small bias), and the wheel
        // speed settles on the command without the error changing sign step to step.
        assert!((layer.tau_hat[0] - drag).abs() < 0.01, "tau_hat {:?}", layer.tau_hat);
        assert!(prev_err[0].abs() < 0.01, "wheel speed error {prev_err:?}");
        assert!(sign_flips < 5, "{sign_flips} sign changes of the error");
    }

    #[test]
    fn torque_layer_drives_wheel_speed_error_to_zero_with_mismatched_plant() {
        let r = RobotParams::default();
        let nominal = MassParams::nominal(&r);
        // True robot: 60% heavier, 2x the inertia, constant disturbance torque.
        let plant = MassParams {
            m_c: nominal.m_c * 1.6,
            m_w: nominal.m_w * 1.6,
            i_c: nominal.i_c * 2.0,
            i_w: nominal.i_w * 2.0,
            i_m: nominal.i_m * 2.0,
            ..nominal
        };
        let c = ControlParams::default();
        let mut layer = TorqueLayer::new(&nominal);
        let dt = 0.01;
        let mut w = [0.0, 0.0];
        let mut last_err = 0.0;
        for i in 0..3000 {
            let t = i as f64 * dt;
            // A smooth, changing wheel speed command.
            let cmd = [8.0 + 4.0 * (0.5 * t).sin(), 8.0 - 4.0 * (0.5 * t).sin()];
            let g = Geometry {
                wheel_radius: plant.wheel_radius,
                separation: plant.separation,
            };
            let thetadot = g.body_speeds(w).1;
            let (rest, damping) = layer.torque_terms(&c, cmd, w, thetadot, dt);
            w = step_wheels(&plant.matrices(), w, thetadot, damping, rest, [0.02, 0.02], dt);
            layer.adapt(&c, w, dt);
            last_err = ((w[0] - cmd[0]).powi(2) + (w[1] - cmd[1]).powi(2)).sqrt();
            assert!(w[0].is_finite() && w[1].is_finite());
        }
        // Starting from 8 rad/s of error, the layer tracks within 0.3 rad/s despite the mismatch and the
        // disturbance (a plain P loop with the same K_d would sit at tau_d / K_d ~ 0.07 plus lag).
        assert!(last_err < 0.3, "wheel speed error {last_err} rad/s");
    }
}
