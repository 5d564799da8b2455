//! `[robot]` and `[plant]`: the nominal robot the controllers believe in, and how the simulated one
//! differs (docs/scenarios.md).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Nominal robot: what the controllers believe (docs/METHOD.md §1). Kobuki-like defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Body radius (collision footprint), m. Default 0.15, range [0.01, 5].
    pub radius: f64,
    /// Wheel radius r, m. Default 0.035, range [0.001, 1].
    pub wheel_radius: f64,
    /// Wheel separation L, m. Default 0.23, range [0.01, 5].
    pub wheel_separation: f64,
    /// Linear speed limit, m/s. Default 0.7 (Kobuki), range (0, 20].
    pub max_v: f64,
    /// Angular speed limit, rad/s. Default pi (180 deg/s, Kobuki), range (0, 50].
    pub max_omega: f64,
    /// Linear acceleration limit, m/s^2; 0 means none. Default 2, range [0, 100].
    pub max_accel: f64,
    /// Angular acceleration limit, rad/s^2; 0 means none. Default 10, range [0, 1000].
    pub max_alpha: f64,
    /// Body (chassis) mass m_c, kg. Default 2.2, range (0, 1000].
    pub mass_body: f64,
    /// Mass of one wheel with its motor m_w, kg. Default 0.1, range (0, 100].
    pub mass_wheel: f64,
    /// Body inertia about the centre of mass I_c, kg m^2. Default 0.02, range (0, 1000].
    pub inertia_body: f64,
    /// Wheel inertia about its axle I_w, kg m^2. Default 5e-5, range (0, 10].
    pub inertia_wheel: f64,
    /// Wheel inertia about a diameter I_m, kg m^2. Default 2.5e-5, range [0, 10].
    pub inertia_wheel_diameter: f64,
    /// Distance from the wheel axle's midpoint to the centre of mass d_c, m. Default 0.02, range [0, 5].
    pub com_offset: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            radius: 0.15,
            wheel_radius: 0.035,
            wheel_separation: 0.23,
            max_v: 0.7,
            max_omega: PI,
            max_accel: 2.0,
            max_alpha: 10.0,
            mass_body: 2.2,
            mass_wheel: 0.1,
            inertia_body: 0.02,
            inertia_wheel: 5e-5,
            inertia_wheel_diameter: 2.5e-5,
            com_offset: 0.02,
        }
    }
}

/// How the simulated robot differs from the nominal one (what the adaptive laws must absorb), and the
/// disturbance torque `tau_d` of eq 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// True wheel radius / nominal. Default 1, range [0.5, 2].
    pub wheel_radius_scale: f64,
    /// True wheel separation / nominal. Default 1, range [0.5, 2].
    pub wheel_separation_scale: f64,
    /// True masses / nominal (m_c and m_w). Default 1, range [0.1, 10].
    pub mass_scale: f64,
    /// True inertias / nominal (I_c, I_w, I_m). Default 1, range [0.1, 10].
    pub inertia_scale: f64,
    /// Constant disturbance torque on each wheel, N m. Default 0, range [-10, 10].
    pub disturbance_torque: f64,
    /// Amplitude of a sinusoidal disturbance torque on each wheel (opposite phase left/right), N m.
    /// Default 0, range [0, 10].
    pub disturbance_amplitude: f64,
    /// Frequency of that sinusoid, Hz. Default 0.5, range [0, 100].
    pub disturbance_frequency: f64,
}

impl PlantParams {
    /// The nominal robot: no mismatch, no disturbance (the default).
    pub const NOMINAL: Self = Self {
        wheel_radius_scale: 1.0,
        wheel_separation_scale: 1.0,
        mass_scale: 1.0,
        inertia_scale: 1.0,
        disturbance_torque: 0.0,
        disturbance_amplitude: 0.0,
        disturbance_frequency: 0.5,
    };

    /// The largest torque the disturbance puts on a wheel, `|disturbance_torque| +
    /// disturbance_amplitude`, N m (what [`Scenario::max_disturbance`] bounds).
    pub fn disturbance_peak(&self) -> f64 {
        self.disturbance_torque.abs() + self.disturbance_amplitude
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::NOMINAL
    }
}
