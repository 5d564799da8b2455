//! The valid range of every scenario field whose bounds are constants: the one place that
//! validation (`validate.rs`), the sandbox's sliders and the random generator's wide spread read, and
//! that `tests/ranges.rs` holds `docs/scenarios.md`'s tables to. Ranges that depend on another field
//! (`formation.a_min` up to `formation.a`, `sensing.safe_range` up to `sensing.detection_radius`,
//! `leader.speed` up to `robot.max_v`, `leader.lag_stop` above `leader.lag_slow`) are checked in
//! `validate.rs` itself.

use super::GOVERNOR_STOP;
use rand::Rng;
use std::f64::consts::PI;

/// A closed or half-open interval of valid values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldRange {
    pub low: f64,
    /// Whether `low` itself is excluded.
    pub open_low: bool,
    pub high: f64,
    /// Whether `high` itself is excluded.
    pub open_high: bool,
}

impl FieldRange {
    /// `[low, high]`.
    pub const fn closed(low: f64, high: f64) -> Self {
        Self {
            low,
            open_low: false,
            high,
            open_high: false,
        }
    }

    /// `(low, high]`.
    pub const fn open_low(low: f64, high: f64) -> Self {
        Self {
            low,
            open_low: true,
            high,
            open_high: false,
        }
    }

    /// Whether `x` is a finite number in the range.
    pub fn admits(&self, x: f64) -> bool {
        let above = if self.open_low { x > self.low } else { x >= self.low };
        let below = if self.open_high { x < self.high } else { x <= self.high };
        x.is_finite() && above && below
    }

    /// The range as the docs write it: `(0, 10]`, `[0, 100]`.
    pub fn text(&self) -> String {
        format!(
            "{}{}, {}{}",
            if self.open_low { '(' } else { '[' },
            self.low,
            self.high,
            if self.open_high { ')' } else { ']' }
        )
    }

    /// The span a slider offers: the range, an excluded end moved inside by a thousandth of it.
    pub fn slider(&self) -> std::ops::RangeInclusive<f64> {
        let inset = (self.high - self.low) * 1e-3;
        let low = if self.open_low { self.low + inset } else { self.low };
        let high = if self.open_high { self.high - inset } else { self.high };
        low..=high
    }

    /// A value drawn uniformly from the range (an excluded end is never drawn).
    pub fn draw(&self, rng: &mut impl Rng) -> f64 {
        loop {
            let x = rng.random_range(self.low..=self.high);
            if self.admits(x) {
                return x;
            }
        }
    }
}

/// `dt`.
pub const DT: FieldRange = FieldRange::open_low(0.0, 0.1);
/// `duration`.
pub const DURATION: FieldRange = FieldRange::open_low(0.0, 1e6);
/// `robot.radius`.
pub const ROBOT_RADIUS: FieldRange = FieldRange::closed(0.01, 5.0);
/// `robot.wheel_radius`.
pub const ROBOT_WHEEL_RADIUS: FieldRange = FieldRange::closed(0.001, 1.0);
/// `robot.wheel_separation`.
pub const ROBOT_WHEEL_SEPARATION: FieldRange = FieldRange::closed(0.01, 5.0);
/// `robot.max_v`.
pub const ROBOT_MAX_V: FieldRange = FieldRange::open_low(0.0, 20.0);
/// `robot.max_omega`.
pub const ROBOT_MAX_OMEGA: FieldRange = FieldRange::open_low(0.0, 50.0);
/// `robot.max_accel`.
pub const ROBOT_MAX_ACCEL: FieldRange = FieldRange::closed(0.0, 100.0);
/// `robot.max_alpha`.
pub const ROBOT_MAX_ALPHA: FieldRange = FieldRange::closed(0.0, 1000.0);
/// `robot.mass_body`.
pub const ROBOT_MASS_BODY: FieldRange = FieldRange::open_low(0.0, 1000.0);
/// `robot.mass_wheel`.
pub const ROBOT_MASS_WHEEL: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `robot.inertia_body`.
pub const ROBOT_INERTIA_BODY: FieldRange = FieldRange::open_low(0.0, 1000.0);
/// `robot.inertia_wheel`.
pub const ROBOT_INERTIA_WHEEL: FieldRange = FieldRange::open_low(0.0, 10.0);
/// `robot.inertia_wheel_diameter`.
pub const ROBOT_INERTIA_WHEEL_DIAMETER: FieldRange = FieldRange::closed(0.0, 10.0);
/// `robot.com_offset`.
pub const ROBOT_COM_OFFSET: FieldRange = FieldRange::closed(0.0, 5.0);
/// `plant.wheel_radius_scale`.
pub const PLANT_WHEEL_RADIUS_SCALE: FieldRange = FieldRange::closed(0.5, 2.0);
/// `plant.wheel_separation_scale`.
pub const PLANT_WHEEL_SEPARATION_SCALE: FieldRange = FieldRange::closed(0.5, 2.0);
/// `plant.mass_scale`.
pub const PLANT_MASS_SCALE: FieldRange = FieldRange::closed(0.1, 10.0);
/// `plant.inertia_scale`.
pub const PLANT_INERTIA_SCALE: FieldRange = FieldRange::closed(0.1, 10.0);
/// `plant.disturbance_torque`.
pub const PLANT_DISTURBANCE_TORQUE: FieldRange = FieldRange::closed(-10.0, 10.0);
/// `plant.disturbance_amplitude`.
pub const PLANT_DISTURBANCE_AMPLITUDE: FieldRange = FieldRange::closed(0.0, 10.0);
/// `plant.disturbance_frequency`.
pub const PLANT_DISTURBANCE_FREQUENCY: FieldRange = FieldRange::closed(0.0, 100.0);
/// `formation.a`.
pub const FORMATION_A: FieldRange = FieldRange::open_low(0.0, 20.0);
/// `formation.resize_rate`.
pub const FORMATION_RESIZE_RATE: FieldRange = FieldRange::open_low(0.0, 10.0);
/// `formation.restore_rate`.
pub const FORMATION_RESTORE_RATE: FieldRange = FieldRange::open_low(0.0, 10.0);
/// `formation.margin`.
pub const FORMATION_MARGIN: FieldRange = FieldRange::closed(0.0, 2.0);
/// `formation.switch_threshold`.
pub const FORMATION_SWITCH_THRESHOLD: FieldRange = FieldRange::open_low(0.0, 2.0 * PI);
/// `formation.switch_hysteresis`.
pub const FORMATION_SWITCH_HYSTERESIS: FieldRange = FieldRange::closed(0.0, 100.0);
/// `formation.switch_heading_weight`.
pub const FORMATION_SWITCH_HEADING_WEIGHT: FieldRange = FieldRange::closed(0.0, 100.0);
/// `formation.switch_interval`.
pub const FORMATION_SWITCH_INTERVAL: FieldRange = FieldRange::closed(0.0, 60.0);
/// `formation.column_spacing`.
pub const FORMATION_COLUMN_SPACING: FieldRange = FieldRange::closed(0.0, 20.0);
/// `formation.formed_tolerance`.
pub const FORMATION_FORMED_TOLERANCE: FieldRange = FieldRange::open_low(0.0, 10.0);
/// `sensing.detection_radius`.
pub const SENSING_DETECTION_RADIUS: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `sensing.station_spacing`.
pub const SENSING_STATION_SPACING: FieldRange = FieldRange::closed(0.01, 10.0);
/// `potential.k_a`.
pub const POTENTIAL_K_A: FieldRange = FieldRange::closed(0.0, 100.0);
/// `potential.k_r`.
pub const POTENTIAL_K_R: FieldRange = FieldRange::closed(0.0, 10.0);
/// `potential.d0`.
pub const POTENTIAL_D0: FieldRange = FieldRange::open_low(GOVERNOR_STOP, 10.0);
/// `potential.eps`.
pub const POTENTIAL_EPS: FieldRange = FieldRange::closed(0.0, 1.0);
/// `potential.max_step`.
pub const POTENTIAL_MAX_STEP: FieldRange = FieldRange::open_low(0.0, 10.0);
/// `potential.rho_min`.
pub const POTENTIAL_RHO_MIN: FieldRange = FieldRange::open_low(0.0, 1.0);
/// `potential.stuck_distance`.
pub const POTENTIAL_STUCK_DISTANCE: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `potential.stuck_time`.
pub const POTENTIAL_STUCK_TIME: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `potential.lead_time`.
pub const POTENTIAL_LEAD_TIME: FieldRange = FieldRange::closed(0.0, 2.0);
/// `control.k1`.
pub const CONTROL_K1: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.k2`.
pub const CONTROL_K2: FieldRange = FieldRange::closed(0.0, 1e4);
/// `control.k3`.
pub const CONTROL_K3: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.motion_gain`.
pub const CONTROL_MOTION_GAIN: FieldRange = FieldRange::closed(0.0, 1.0);
/// `control.gamma1`.
pub const CONTROL_GAMMA1: FieldRange = FieldRange::closed(0.0, 1e4);
/// `control.gamma2`.
pub const CONTROL_GAMMA2: FieldRange = FieldRange::closed(0.0, 1e4);
/// `control.adapt_radius`.
pub const CONTROL_ADAPT_RADIUS: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `control.estimate_bound`.
pub const CONTROL_ESTIMATE_BOUND: FieldRange = FieldRange::closed(0.0, 0.95);
/// `control.k_d`.
pub const CONTROL_K_D: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.gamma_p`.
pub const CONTROL_GAMMA_P: FieldRange = FieldRange::closed(0.0, 1.0);
/// `control.gamma3`.
pub const CONTROL_GAMMA3: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.gamma4`.
pub const CONTROL_GAMMA4: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.gamma_d`.
pub const CONTROL_GAMMA_D: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.sign_eps`.
pub const CONTROL_SIGN_EPS: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `control.leakage`.
pub const CONTROL_LEAKAGE: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.still_speed`.
pub const CONTROL_STILL_SPEED: FieldRange = FieldRange::closed(0.0, 10.0);
/// `control.far_distance`.
pub const CONTROL_FAR_DISTANCE: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `control.reference_filter`.
pub const CONTROL_REFERENCE_FILTER: FieldRange = FieldRange::closed(0.0, 10.0);
/// `noise.wheel_mean`.
pub const NOISE_WHEEL_MEAN: FieldRange = FieldRange::closed(-1.0, 1.0);
/// `noise.wheel_sigma`.
pub const NOISE_WHEEL_SIGMA: FieldRange = FieldRange::closed(0.0, 1.0);
/// `noise.fix_rate`.
pub const NOISE_FIX_RATE: FieldRange = FieldRange::closed(0.01, 1000.0);
/// `noise.fix_sigma`.
pub const NOISE_FIX_SIGMA: FieldRange = FieldRange::closed(0.0, 1.0);
/// `noise.fix_heading_sigma`.
pub const NOISE_FIX_HEADING_SIGMA: FieldRange = FieldRange::closed(0.0, 1.0);
/// `noise.fix_gain`.
pub const NOISE_FIX_GAIN: FieldRange = FieldRange::open_low(0.0, 1.0);
/// `leader.lookahead`.
pub const LEADER_LOOKAHEAD: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `leader.goal_tolerance`.
pub const LEADER_GOAL_TOLERANCE: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `leader.lag_slow`.
pub const LEADER_LAG_SLOW: FieldRange = FieldRange::closed(0.0, 100.0);
/// `leader.min_speed_fraction`.
pub const LEADER_MIN_SPEED_FRACTION: FieldRange = FieldRange::closed(0.0, 1.0);
/// `leader.stall_time`.
pub const LEADER_STALL_TIME: FieldRange = FieldRange::closed(1.0, 1e6);

/// Every field of this file by its dotted key (what `--set` takes), in the schema's order.
pub const ALL: &[(&str, FieldRange)] = &[
    ("dt", DT),
    ("duration", DURATION),
    ("robot.radius", ROBOT_RADIUS),
    ("robot.wheel_radius", ROBOT_WHEEL_RADIUS),
    ("robot.wheel_separation", ROBOT_WHEEL_SEPARATION),
    ("robot.max_v", ROBOT_MAX_V),
    ("robot.max_omega", ROBOT_MAX_OMEGA),
    ("robot.max_accel", ROBOT_MAX_ACCEL),
    ("robot.max_alpha", ROBOT_MAX_ALPHA),
    ("robot.mass_body", ROBOT_MASS_BODY),
    ("robot.mass_wheel", ROBOT_MASS_WHEEL),
    ("robot.inertia_body", ROBOT_INERTIA_BODY),
    ("robot.inertia_wheel", ROBOT_INERTIA_WHEEL),
    ("robot.inertia_wheel_diameter", ROBOT_INERTIA_WHEEL_DIAMETER),
    ("robot.com_offset", ROBOT_COM_OFFSET),
    ("plant.wheel_radius_scale", PLANT_WHEEL_RADIUS_SCALE),
    ("plant.wheel_separation_scale", PLANT_WHEEL_SEPARATION_SCALE),
    ("plant.mass_scale", PLANT_MASS_SCALE),
    ("plant.inertia_scale", PLANT_INERTIA_SCALE),
    ("plant.disturbance_torque", PLANT_DISTURBANCE_TORQUE),
    ("plant.disturbance_amplitude", PLANT_DISTURBANCE_AMPLITUDE),
    ("plant.disturbance_frequency", PLANT_DISTURBANCE_FREQUENCY),
    ("formation.a", FORMATION_A),
    ("formation.resize_rate", FORMATION_RESIZE_RATE),
    ("formation.restore_rate", FORMATION_RESTORE_RATE),
    ("formation.margin", FORMATION_MARGIN),
    ("formation.switch_threshold", FORMATION_SWITCH_THRESHOLD),
    ("formation.switch_hysteresis", FORMATION_SWITCH_HYSTERESIS),
    ("formation.switch_heading_weight", FORMATION_SWITCH_HEADING_WEIGHT),
    ("formation.switch_interval", FORMATION_SWITCH_INTERVAL),
    ("formation.column_spacing", FORMATION_COLUMN_SPACING),
    ("formation.formed_tolerance", FORMATION_FORMED_TOLERANCE),
    ("sensing.detection_radius", SENSING_DETECTION_RADIUS),
    ("sensing.station_spacing", SENSING_STATION_SPACING),
    ("potential.k_a", POTENTIAL_K_A),
    ("potential.k_r", POTENTIAL_K_R),
    ("potential.d0", POTENTIAL_D0),
    ("potential.eps", POTENTIAL_EPS),
    ("potential.max_step", POTENTIAL_MAX_STEP),
    ("potential.rho_min", POTENTIAL_RHO_MIN),
    ("potential.stuck_distance", POTENTIAL_STUCK_DISTANCE),
    ("potential.stuck_time", POTENTIAL_STUCK_TIME),
    ("potential.lead_time", POTENTIAL_LEAD_TIME),
    ("control.k1", CONTROL_K1),
    ("control.k2", CONTROL_K2),
    ("control.k3", CONTROL_K3),
    ("control.motion_gain", CONTROL_MOTION_GAIN),
    ("control.gamma1", CONTROL_GAMMA1),
    ("control.gamma2", CONTROL_GAMMA2),
    ("control.adapt_radius", CONTROL_ADAPT_RADIUS),
    ("control.estimate_bound", CONTROL_ESTIMATE_BOUND),
    ("control.k_d", CONTROL_K_D),
    ("control.gamma_p", CONTROL_GAMMA_P),
    ("control.gamma3", CONTROL_GAMMA3),
    ("control.gamma4", CONTROL_GAMMA4),
    ("control.gamma_d", CONTROL_GAMMA_D),
    ("control.sign_eps", CONTROL_SIGN_EPS),
    ("control.leakage", CONTROL_LEAKAGE),
    ("control.still_speed", CONTROL_STILL_SPEED),
    ("control.far_distance", CONTROL_FAR_DISTANCE),
    ("control.reference_filter", CONTROL_REFERENCE_FILTER),
    ("noise.wheel_mean", NOISE_WHEEL_MEAN),
    ("noise.wheel_sigma", NOISE_WHEEL_SIGMA),
    ("noise.fix_rate", NOISE_FIX_RATE),
    ("noise.fix_sigma", NOISE_FIX_SIGMA),
    ("noise.fix_heading_sigma", NOISE_FIX_HEADING_SIGMA),
    ("noise.fix_gain", NOISE_FIX_GAIN),
    ("leader.lookahead", LEADER_LOOKAHEAD),
    ("leader.goal_tolerance", LEADER_GOAL_TOLERANCE),
    ("leader.lag_slow", LEADER_LAG_SLOW),
    ("leader.min_speed_fraction", LEADER_MIN_SPEED_FRACTION),
    ("leader.stall_time", LEADER_STALL_TIME),
];
