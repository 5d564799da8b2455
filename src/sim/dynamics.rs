//! The differential-drive dynamic model (eq 6, standard form of docs/METHOD.md §1):
//! `M dv/dt + V v + tau_d = tau`, state `v = [w_r, w_l]` (wheel angular speeds, rad/s).
//!
//! `M11 = M22 = (r/L)^2 (m (L/2)^2 + I) + I_w`, `M12 = M21 = (r/L)^2 (m (L/2)^2 - I)`,
//! `V = [[0, (r^2/L) m_c d_c thetadot], [-(r^2/L) m_c d_c thetadot, 0]]`, `m = m_c + 2 m_w`,
//! `I = m_c d_c^2 + 2 m_w (L/2)^2 + I_c + 2 I_m`.

use crate::sim::scenario::RobotParams;

/// Mass parameters of one robot (true or nominal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassParams {
    pub wheel_radius: f64,
    pub separation: f64,
    pub m_c: f64,
    pub m_w: f64,
    pub i_c: f64,
    pub i_w: f64,
    pub i_m: f64,
    pub d_c: f64,
}

impl MassParams {
    pub fn nominal(r: &RobotParams) -> Self {
        Self {
            wheel_radius: r.wheel_radius,
            separation: r.wheel_separation,
            m_c: r.mass_body,
            m_w: r.mass_wheel,
            i_c: r.inertia_body,
            i_w: r.inertia_wheel,
            i_m: r.inertia_wheel_diameter,
            d_c: r.com_offset,
        }
    }

    /// `P = [M11, M12, (r^2/L) m_c d_c]` (eq 31), what the torque layer estimates.
    pub fn p(&self) -> [f64; 3] {
        let (m11, m12) = self.inertia_matrix();
        [m11, m12, self.coriolis_coefficient()]
    }

    /// (M11 = M22, M12 = M21).
    pub fn inertia_matrix(&self) -> (f64, f64) {
        let (r, l) = (self.wheel_radius, self.separation);
        let m = self.m_c + 2.0 * self.m_w;
        let i = self.m_c * self.d_c * self.d_c + 2.0 * self.m_w * (l / 2.0).powi(2) + self.i_c + 2.0 * self.i_m;
        let k = (r / l).powi(2);
        let ml = m * (l / 2.0).powi(2);
        (k * (ml + i) + self.i_w, k * (ml - i))
    }

    /// `(r^2/L) m_c d_c`: V12 = this * thetadot.
    pub fn coriolis_coefficient(&self) -> f64 {
        self.wheel_radius.powi(2) / self.separation * self.m_c * self.d_c
    }
}

/// `M` and `V / thetadot` of a [`MassParams`], for [`step_wheels`]: the same for every robot and
/// step, so computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantMatrices {
    /// M11 = M22 and M12 = M21.
    pub m11: f64,
    pub m12: f64,
    /// [`MassParams::coriolis_coefficient`].
    pub coriolis: f64,
}

impl MassParams {
    pub fn matrices(&self) -> PlantMatrices {
        let (m11, m12) = self.inertia_matrix();
        PlantMatrices {
            m11,
            m12,
            coriolis: self.coriolis_coefficient(),
        }
    }
}

/// Advances the wheel speeds one step under the closed torque loop `tau_i = rest_i - damping_i v'_i`.
///
/// The damping and the Coriolis coupling are integrated implicitly,
/// `(M + dt (diag(damping) + V)) v' = M v + dt (rest - tau_d)`, with V at the step's spin rate: the torque
/// loop of a real robot runs much faster than the 100 Hz planner, and an explicit step at the planner's
/// rate would be unstable for the stiff gains a wheel needs; an explicit Coriolis term (a rotation of the
/// wheel speeds) gains energy every step and, at a coarse `dt` and a fast spin, diverges. Returns the new
/// wheel speeds.
///
/// `plant` is the plant's [`MassParams::matrices`].
pub fn step_wheels(
    plant: &PlantMatrices,
    wheels: [f64; 2],
    thetadot: f64,
    damping: [f64; 2],
    rest: [f64; 2],
    tau_d: [f64; 2],
    dt: f64,
) -> [f64; 2] {
    let (m11, m12) = (plant.m11, plant.m12);
    let c = plant.coriolis * thetadot;
    let rhs = [
        m11 * wheels[0] + m12 * wheels[1] + dt * (rest[0] - tau_d[0]),
        m12 * wheels[0] + m11 * wheels[1] + dt * (rest[1] - tau_d[1]),
    ];
    // (M + dt (D + V)) v' = rhs, with V = [[0, c], [-c, 0]]: its determinant is that of M + dt D plus
    // (dt c)^2, so positive for any step and spin.
    let (a, b) = (m11 + dt * damping[0], m12 + dt * c);
    let (e, d) = (m12 - dt * c, m11 + dt * damping[1]);
    let det = a * d - b * e;
    [(d * rhs[0] - b * rhs[1]) / det, (a * rhs[1] - e * rhs[0]) / det]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_matrix_is_positive_definite_for_defaults() {
        let p = MassParams::nominal(&RobotParams::default());
        let (m11, m12) = p.inertia_matrix();
        assert!(
            m11 > 0.0 && m11 > m12.abs(),
            "M = [[{m11}, {m12}], ...] must be positive definite"
        );
    }

    #[test]
    fn constant_torque_accelerates_and_damping_settles() {
        let p = MassParams::nominal(&RobotParams::default());
        let mut w = [0.0, 0.0];
        // Equal torque on both wheels, damping k_d: steady state w = tau / k_d on both wheels.
        for _ in 0..20_000 {
            w = step_wheels(&p.matrices(), w, 0.0, [0.5, 0.5], [1.0, 1.0], [0.0, 0.0], 0.001);
        }
        assert!((w[0] - 2.0).abs() < 1e-6 && (w[1] - 2.0).abs() < 1e-6, "{w:?}");
    }
}
