//! Differential-drive robot: kinematics (eq 1), second-order pose integration (eq 4) and dead
//! reckoning (eq 2, 3, 5).
//!
//! A robot keeps two poses: the true one, integrated from the wheels' actual ground speeds (the encoder
//! speed plus a Gaussian slip `du ~ N(mean, sigma^2)` per wheel and step, and the true geometry), and the
//! estimated one, integrated from what the encoders report with the nominal geometry. Controllers read
//! whichever the scenario's `noise.localization` names.

use glam::DVec2;
use std::f64::consts::PI;

/// Planar pose: position (m) and heading (rad, CCW from +x, kept in (-pi, pi]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: wrap(theta),
        }
    }

    pub fn pos(&self) -> DVec2 {
        DVec2::new(self.x, self.y)
    }

    pub fn heading(&self) -> DVec2 {
        DVec2::new(self.theta.cos(), self.theta.sin())
    }

    /// Eq 4: advances the pose by body speeds (v m/s, omega rad/s) over dt with the midpoint heading.
    #[must_use]
    pub fn integrate(self, v: f64, omega: f64, dt: f64) -> Self {
        let mid = self.theta + omega * dt / 2.0;
        Self {
            x: self.x + v * dt * mid.cos(),
            y: self.y + v * dt * mid.sin(),
            theta: wrap(self.theta + omega * dt),
        }
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}

/// Eq 1: body speeds (v, omega) from wheel ground speeds (right, left) and wheel separation L.
pub fn body_speeds(ground_right: f64, ground_left: f64, separation: f64) -> (f64, f64) {
    (
        (ground_right + ground_left) / 2.0,
        (ground_right - ground_left) / separation,
    )
}

/// Wheel geometry: radius r and separation L, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    pub wheel_radius: f64,
    pub separation: f64,
}

impl Geometry {
    /// Eq 1 with wheel angular speeds [w_r, w_l] (rad/s): v = r (w_r + w_l)/2, omega = r (w_r - w_l)/L.
    pub fn body_speeds(&self, wheels: [f64; 2]) -> (f64, f64) {
        body_speeds(
            self.wheel_radius * wheels[0],
            self.wheel_radius * wheels[1],
            self.separation,
        )
    }

    /// The inverse of eq 1: wheel angular speeds [w_r, w_l] for body speeds (v, omega).
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> [f64; 2] {
        let half = omega * self.separation / 2.0;
        [(v + half) / self.wheel_radius, (v - half) / self.wheel_radius]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn midpoint_integration_matches_the_closed_form_arc() {
        // Constant (v, omega): the exact path is a circle of radius v/omega. Eq 4 is exact in heading and
        // second-order in position, so 1000 small steps land within 1e-6 m of the arc.
        let (v, omega, t) = (0.5, 0.8, 3.0);
        let n = 1000;
        let dt = t / n as f64;
        let mut p = Pose::new(1.0, -2.0, 0.3);
        for _ in 0..n {
            p = p.integrate(v, omega, dt);
        }
        let r = v / omega;
        let th0: f64 = 0.3;
        let ex = 1.0 + r * ((th0 + omega * t).sin() - th0.sin());
        let ey = -2.0 - r * ((th0 + omega * t).cos() - th0.cos());
        assert!(
            (p.x - ex).abs() < 1e-6 && (p.y - ey).abs() < 1e-6,
            "{p:?} vs ({ex}, {ey})"
        );
        assert!((p.theta - wrap(th0 + omega * t)).abs() < 1e-12);
        // Zero omega is a straight line.
        let q = Pose::new(0.0, 0.0, PI / 2.0).integrate(2.0, 0.0, 0.5);
        assert!(q.x.abs() < 1e-12 && (q.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn wheel_speed_conversions_invert() {
        let g = Geometry {
            wheel_radius: 0.035,
            separation: 0.23,
        };
        let w = g.wheel_speeds(0.4, -1.2);
        let (v, om) = g.body_speeds(w);
        assert!((v - 0.4).abs() < 1e-12 && (om + 1.2).abs() < 1e-12);
        // Eq 1 directly: right faster than left turns left (CCW).
        let (v, om) = g.body_speeds([10.0, 8.0]);
        assert!((v - 0.035 * 9.0).abs() < 1e-12 && (om - 0.035 * 2.0 / 0.23).abs() < 1e-12);
    }

    #[test]
    fn wrap_keeps_angles_in_range() {
        for a in [-10.0, -PI, -3.0, 0.0, 3.0, PI, 7.0, 100.0] {
            let w = wrap(a);
            assert!(w > -PI - 1e-12 && w <= PI + 1e-12);
            assert!(((w - a) / (2.0 * PI)).fract().abs() < 1e-9 || ((w - a) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9);
        }
    }
}
