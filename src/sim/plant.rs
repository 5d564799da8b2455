//! The plant stage of a step (docs/METHOD.md §7-8): the disturbance torque, the wheels (instantly, or through the
//! dynamic model and the torque layer), wheel slip on the true pose, dead reckoning on the estimate,
//! and the absolute fixes of `fused` localization.

use super::robot::{Pose, wrap};
use super::{ControlLevel, DVec2, KinematicLaw, Localization, Role, TRAIL_LENGTH, World, dynamics, robot};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

impl World {
    /// The plant stage for every robot: the wheels and poses move (`move_robot`), the clock advances and
    /// the moving obstacles with it, `fused` localization takes its absolute fixes when they are due, the `motion` law observes the
    /// step, and the trails get a point when one is due.
    pub(super) fn move_robots(&mut self, dt: f64) {
        let tau_d = match self.scenario.control.level {
            ControlLevel::Dynamic => self.disturbance(self.time),
            ControlLevel::Kinematic | ControlLevel::Adaptive => [0.0; 2],
        };
        for i in 0..self.robots.len() {
            self.move_robot(i, dt, tau_d);
        }
        self.time = (self.steps + 1) as f64 * dt;
        self.steps += 1;
        if !self.obstacles.movers.is_empty() {
            self.obstacles.set_time(self.time);
        }
        if self.fix_every.is_some_and(|k| self.steps.is_multiple_of(k)) {
            self.fix_estimates();
        }
        let c = &self.scenario.control;
        if c.active_kinematic_law() == KinematicLaw::Motion {
            let gain = c.motion_gain;
            for i in 0..self.robots.len() {
                let (seen, heading) = (self.seen_pose(i), self.seen_heading(i));
                let r = &mut self.robots[i];
                r.kinematic.observe(r.wheels, seen, heading, gain, dt);
            }
        }
        if self.steps.is_multiple_of(self.trail_every) {
            for r in &mut self.robots {
                if r.trail.len() == TRAIL_LENGTH {
                    r.trail.pop_front();
                }
                r.trail.push_back(r.pose.pos());
            }
        }
    }

    /// The plant's disturbance torque on the [right, left] wheels at time `t` (eq 6's `tau_d`), N m: the
    /// same for every robot, so computed once per step.
    fn disturbance(&self, t: f64) -> [f64; 2] {
        let pl = &self.scenario.plant;
        let tau = pl.disturbance_torque;
        // Without a wave, `amplitude * sin` is a signed zero and `tau +- wave` is `tau`, unless `tau` is -0.0
        // (then the sums' signs follow the sine's): only then is the sine needed for the same bits.
        if pl.disturbance_amplitude == 0.0 && !(tau == 0.0 && tau.is_sign_negative()) {
            return [tau, tau];
        }
        let wave = pl.disturbance_amplitude * (std::f64::consts::TAU * pl.disturbance_frequency * t).sin();
        [tau + wave, tau - wave]
    }

    fn move_robot(&mut self, i: usize, dt: f64, tau_d: [f64; 2]) {
        let s = &self.scenario;
        let c = &s.control;
        let robot = &mut self.robots[i];
        match c.level {
            ControlLevel::Kinematic | ControlLevel::Adaptive => {
                robot.wheels = robot.wheel_command;
                robot.torque = [0.0; 2];
            }
            ControlLevel::Dynamic => {
                let thetadot_est = self.nominal_geometry.body_speeds(robot.wheels).1;
                let thetadot_true = self.plant_geometry.body_speeds(robot.wheels).1;
                let (rest, damping) =
                    robot
                        .torque_layer
                        .torque_terms(c, robot.wheel_command, robot.wheels, thetadot_est, dt);
                let new = dynamics::step_wheels(
                    &self.plant_matrices,
                    robot.wheels,
                    thetadot_true,
                    damping,
                    rest,
                    tau_d,
                    dt,
                );
                robot.torque_layer.adapt(c, new, dt);
                robot.torque = [rest[0] - damping[0] * new[0], rest[1] - damping[1] * new[1]];
                robot.wheels = new;
            }
        }
        let (du_r, du_l) = match &self.noise {
            Some(n) => (n.sample(&mut self.rng), n.sample(&mut self.rng)),
            None => (s.noise.wheel_mean, s.noise.wheel_mean),
        };
        let g = self.plant_geometry;
        let (v, om) = robot::body_speeds(
            g.wheel_radius * robot.wheels[0] + du_r,
            g.wheel_radius * robot.wheels[1] + du_l,
            g.separation,
        );
        // Dead reckoning uses the robot's model of its wheels: the nominal one, or the `motion` law's
        // estimates, which calibrate it wherever the pose is fixed absolutely.
        let (ve, ome) = if c.active_kinematic_law() == KinematicLaw::Motion {
            robot.kinematic.body_speeds(robot.wheels)
        } else {
            self.nominal_geometry.body_speeds(robot.wheels)
        };
        let before = robot.pose.pos();
        robot.pose = robot.pose.integrate(v, om, dt);
        robot.estimate = robot.estimate.integrate(ve, ome, dt);
        if robot.fix_steps_left > 0 {
            robot.fix_steps_left -= 1;
            let [dx, dy, dtheta] = robot.fix_step;
            let e = robot.estimate;
            robot.estimate = Pose::new(e.x + dx, e.y + dy, wrap(e.theta + dtheta));
        }
        // Every step, the leader's true heading places its team's frame (`measure`), and the controllers
        // read the headings `noise.localization` names; the others only now and then.
        let seen_truth = s.noise.localization == Localization::GroundTruth;
        robot.heading = (seen_truth || robot.role == Role::Leader).then(|| robot.pose.heading());
        robot.estimate_heading = (!seen_truth).then(|| robot.estimate.heading());
        robot.v = v;
        robot.omega = om;
        robot.path_length += robot.pose.pos().distance(before);
    }

    /// `fused` localization: each robot's estimate moves `fix_gain` of the way to an absolute fix of its
    /// true pose (Gaussian position and heading noise), a constant-gain complementary filter: the
    /// steady-state form of a Kalman filter whose odometry error is a random walk, with the gain as its
    /// one parameter. The correction is spread evenly over the steps until the next fix, on top of the
    /// dead reckoning, so the pose the controllers see moves continuously: a jump every fix would jump
    /// their tracking errors, and with them the commands.
    fn fix_estimates(&mut self) {
        let n = &self.scenario.noise;
        let (gain, sigma, sigma_theta) = (n.fix_gain, n.fix_sigma, n.fix_heading_sigma);
        let steps = self.fix_every.unwrap_or(1);
        let per_step = 1.0 / steps as f64;
        for r in &mut self.robots {
            let z: [f64; 3] = std::array::from_fn(|_| self.rng.sample(StandardNormal));
            let fix = DVec2::new(r.pose.x + sigma * z[0], r.pose.y + sigma * z[1]);
            let d = (fix - r.estimate.pos()) * gain * per_step;
            let dtheta = gain * wrap(r.pose.theta + sigma_theta * z[2] - r.estimate.theta) * per_step;
            r.fix_step = [d.x, d.y, dtheta];
            r.fix_steps_left = steps;
        }
    }
}
