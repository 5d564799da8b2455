//! The valid range of every scenario field whose bounds are constants: the one place that
//! validation (`validate.rs`), the sandbox's sliders and the random generator's wide spread read, and
//! that `tests/ranges.rs` holds `docs/scenarios.md`'s tables to. Ranges that depend on another field
//! (`formation.a_min` up to `formation.a`, `sensing.safe_range` up to `sensing.detection_radius`,
//! `leader.speed` up to `robot.max_v`, `leader.lag_stop` above `leader.lag_slow`) are checked in
//! `validate.rs` itself.

use super::GOVERNOR_STOP;
use super::scenario::Scenario;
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
/// `map.resolution` (and a map_server YAML's `resolution`), m per pixel.
pub const MAP_RESOLUTION: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `map.occupied_thresh` and `map.free_thresh` (and a YAML's).
pub const MAP_THRESH: FieldRange = FieldRange::closed(0.0, 1.0);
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
/// `formation.frame_blend`.
pub const FORMATION_FRAME_BLEND: FieldRange = FieldRange::closed(0.0, 1.0);
/// `formation.column_spacing`.
pub const FORMATION_COLUMN_SPACING: FieldRange = FieldRange::closed(0.0, 20.0);
/// `formation.formed_tolerance`.
pub const FORMATION_FORMED_TOLERANCE: FieldRange = FieldRange::open_low(0.0, 10.0);
/// `sensing.detection_radius`.
pub const SENSING_DETECTION_RADIUS: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `sensing.station_spacing`.
pub const SENSING_STATION_SPACING: FieldRange = FieldRange::closed(0.01, 10.0);
/// `sensing.lidar.beams`.
pub const SENSING_LIDAR_BEAMS: FieldRange = FieldRange::closed(3.0, 4096.0);
/// `sensing.lidar.fov`.
pub const SENSING_LIDAR_FOV: FieldRange = FieldRange::open_low(0.0, std::f64::consts::TAU);
/// `sensing.lidar.max_range`.
pub const SENSING_LIDAR_MAX_RANGE: FieldRange = FieldRange::open_low(0.0, 100.0);
/// `sensing.lidar.noise`.
pub const SENSING_LIDAR_NOISE: FieldRange = FieldRange::closed(0.0, 1.0);
/// `sensing.lidar.rate`.
pub const SENSING_LIDAR_RATE: FieldRange = FieldRange::closed(0.1, 1000.0);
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
/// `leader.corner_radius`.
pub const LEADER_CORNER_RADIUS: FieldRange = FieldRange::closed(0.0, 100.0);
/// `control.heading_rate`.
pub const CONTROL_HEADING_RATE: FieldRange = FieldRange::closed(0.0, 1.0);
/// `control.heading_accel`.
pub const CONTROL_HEADING_ACCEL: FieldRange = FieldRange::closed(0.0, 1.0);
/// `leader.stall_time`.
pub const LEADER_STALL_TIME: FieldRange = FieldRange::closed(1.0, 1e6);

/// `planner.resolution`.
pub const PLANNER_RESOLUTION: FieldRange = FieldRange::closed(0.02, 2.0);
/// `planner.shrink_cost`.
pub const PLANNER_SHRINK_COST: FieldRange = FieldRange::closed(1.0, 1000.0);
/// `planner.column_cost`.
pub const PLANNER_COLUMN_COST: FieldRange = FieldRange::closed(1.0, 1000.0);

/// One field with a constant range: its dotted key (what `--set` takes), its range, and how to read it.
#[derive(Clone, Copy)]
pub struct Field {
    pub key: &'static str,
    pub range: FieldRange,
    pub get: fn(&Scenario) -> f64,
}

/// Every field of this file, in the schema's order: what validation checks.
pub const ALL: &[Field] = &[
    Field {
        key: "dt",
        range: DT,
        get: |s| s.dt,
    },
    Field {
        key: "duration",
        range: DURATION,
        get: |s| s.duration,
    },
    Field {
        key: "robot.radius",
        range: ROBOT_RADIUS,
        get: |s| s.robot.radius,
    },
    Field {
        key: "robot.wheel_radius",
        range: ROBOT_WHEEL_RADIUS,
        get: |s| s.robot.wheel_radius,
    },
    Field {
        key: "robot.wheel_separation",
        range: ROBOT_WHEEL_SEPARATION,
        get: |s| s.robot.wheel_separation,
    },
    Field {
        key: "robot.max_v",
        range: ROBOT_MAX_V,
        get: |s| s.robot.max_v,
    },
    Field {
        key: "robot.max_omega",
        range: ROBOT_MAX_OMEGA,
        get: |s| s.robot.max_omega,
    },
    Field {
        key: "robot.max_accel",
        range: ROBOT_MAX_ACCEL,
        get: |s| s.robot.max_accel,
    },
    Field {
        key: "robot.max_alpha",
        range: ROBOT_MAX_ALPHA,
        get: |s| s.robot.max_alpha,
    },
    Field {
        key: "robot.mass_body",
        range: ROBOT_MASS_BODY,
        get: |s| s.robot.mass_body,
    },
    Field {
        key: "robot.mass_wheel",
        range: ROBOT_MASS_WHEEL,
        get: |s| s.robot.mass_wheel,
    },
    Field {
        key: "robot.inertia_body",
        range: ROBOT_INERTIA_BODY,
        get: |s| s.robot.inertia_body,
    },
    Field {
        key: "robot.inertia_wheel",
        range: ROBOT_INERTIA_WHEEL,
        get: |s| s.robot.inertia_wheel,
    },
    Field {
        key: "robot.inertia_wheel_diameter",
        range: ROBOT_INERTIA_WHEEL_DIAMETER,
        get: |s| s.robot.inertia_wheel_diameter,
    },
    Field {
        key: "robot.com_offset",
        range: ROBOT_COM_OFFSET,
        get: |s| s.robot.com_offset,
    },
    Field {
        key: "plant.wheel_radius_scale",
        range: PLANT_WHEEL_RADIUS_SCALE,
        get: |s| s.plant.wheel_radius_scale,
    },
    Field {
        key: "plant.wheel_separation_scale",
        range: PLANT_WHEEL_SEPARATION_SCALE,
        get: |s| s.plant.wheel_separation_scale,
    },
    Field {
        key: "plant.mass_scale",
        range: PLANT_MASS_SCALE,
        get: |s| s.plant.mass_scale,
    },
    Field {
        key: "plant.inertia_scale",
        range: PLANT_INERTIA_SCALE,
        get: |s| s.plant.inertia_scale,
    },
    Field {
        key: "plant.disturbance_torque",
        range: PLANT_DISTURBANCE_TORQUE,
        get: |s| s.plant.disturbance_torque,
    },
    Field {
        key: "plant.disturbance_amplitude",
        range: PLANT_DISTURBANCE_AMPLITUDE,
        get: |s| s.plant.disturbance_amplitude,
    },
    Field {
        key: "plant.disturbance_frequency",
        range: PLANT_DISTURBANCE_FREQUENCY,
        get: |s| s.plant.disturbance_frequency,
    },
    Field {
        key: "formation.a",
        range: FORMATION_A,
        get: |s| s.formation.a,
    },
    Field {
        key: "formation.resize_rate",
        range: FORMATION_RESIZE_RATE,
        get: |s| s.formation.resize_rate,
    },
    Field {
        key: "formation.restore_rate",
        range: FORMATION_RESTORE_RATE,
        get: |s| s.formation.restore_rate,
    },
    Field {
        key: "formation.margin",
        range: FORMATION_MARGIN,
        get: |s| s.formation.margin,
    },
    Field {
        key: "formation.switch_threshold",
        range: FORMATION_SWITCH_THRESHOLD,
        get: |s| s.formation.switch_threshold,
    },
    Field {
        key: "formation.switch_hysteresis",
        range: FORMATION_SWITCH_HYSTERESIS,
        get: |s| s.formation.switch_hysteresis,
    },
    Field {
        key: "formation.switch_heading_weight",
        range: FORMATION_SWITCH_HEADING_WEIGHT,
        get: |s| s.formation.switch_heading_weight,
    },
    Field {
        key: "formation.switch_interval",
        range: FORMATION_SWITCH_INTERVAL,
        get: |s| s.formation.switch_interval,
    },
    Field {
        key: "formation.frame_blend",
        range: FORMATION_FRAME_BLEND,
        get: |s| s.formation.frame_blend,
    },
    Field {
        key: "formation.column_spacing",
        range: FORMATION_COLUMN_SPACING,
        get: |s| s.formation.column_spacing,
    },
    Field {
        key: "formation.formed_tolerance",
        range: FORMATION_FORMED_TOLERANCE,
        get: |s| s.formation.formed_tolerance,
    },
    Field {
        key: "sensing.detection_radius",
        range: SENSING_DETECTION_RADIUS,
        get: |s| s.sensing.detection_radius,
    },
    Field {
        key: "sensing.station_spacing",
        range: SENSING_STATION_SPACING,
        get: |s| s.sensing.station_spacing,
    },
    Field {
        key: "sensing.lidar.beams",
        range: SENSING_LIDAR_BEAMS,
        get: |s| f64::from(s.sensing.lidar.beams),
    },
    Field {
        key: "sensing.lidar.fov",
        range: SENSING_LIDAR_FOV,
        get: |s| s.sensing.lidar.fov,
    },
    Field {
        key: "sensing.lidar.max_range",
        range: SENSING_LIDAR_MAX_RANGE,
        get: |s| s.sensing.lidar.max_range,
    },
    Field {
        key: "sensing.lidar.noise",
        range: SENSING_LIDAR_NOISE,
        get: |s| s.sensing.lidar.noise,
    },
    Field {
        key: "sensing.lidar.rate",
        range: SENSING_LIDAR_RATE,
        get: |s| s.sensing.lidar.rate,
    },
    Field {
        key: "potential.k_a",
        range: POTENTIAL_K_A,
        get: |s| s.potential.k_a,
    },
    Field {
        key: "potential.k_r",
        range: POTENTIAL_K_R,
        get: |s| s.potential.k_r,
    },
    Field {
        key: "potential.d0",
        range: POTENTIAL_D0,
        get: |s| s.potential.d0,
    },
    Field {
        key: "potential.eps",
        range: POTENTIAL_EPS,
        get: |s| s.potential.eps,
    },
    Field {
        key: "potential.max_step",
        range: POTENTIAL_MAX_STEP,
        get: |s| s.potential.max_step,
    },
    Field {
        key: "potential.rho_min",
        range: POTENTIAL_RHO_MIN,
        get: |s| s.potential.rho_min,
    },
    Field {
        key: "potential.stuck_distance",
        range: POTENTIAL_STUCK_DISTANCE,
        get: |s| s.potential.stuck_distance,
    },
    Field {
        key: "potential.stuck_time",
        range: POTENTIAL_STUCK_TIME,
        get: |s| s.potential.stuck_time,
    },
    Field {
        key: "potential.lead_time",
        range: POTENTIAL_LEAD_TIME,
        get: |s| s.potential.lead_time,
    },
    Field {
        key: "control.k1",
        range: CONTROL_K1,
        get: |s| s.control.k1,
    },
    Field {
        key: "control.k2",
        range: CONTROL_K2,
        get: |s| s.control.k2,
    },
    Field {
        key: "control.k3",
        range: CONTROL_K3,
        get: |s| s.control.k3,
    },
    Field {
        key: "control.motion_gain",
        range: CONTROL_MOTION_GAIN,
        get: |s| s.control.motion_gain,
    },
    Field {
        key: "control.gamma1",
        range: CONTROL_GAMMA1,
        get: |s| s.control.gamma1,
    },
    Field {
        key: "control.gamma2",
        range: CONTROL_GAMMA2,
        get: |s| s.control.gamma2,
    },
    Field {
        key: "control.adapt_radius",
        range: CONTROL_ADAPT_RADIUS,
        get: |s| s.control.adapt_radius,
    },
    Field {
        key: "control.estimate_bound",
        range: CONTROL_ESTIMATE_BOUND,
        get: |s| s.control.estimate_bound,
    },
    Field {
        key: "control.k_d",
        range: CONTROL_K_D,
        get: |s| s.control.k_d,
    },
    Field {
        key: "control.gamma_p",
        range: CONTROL_GAMMA_P,
        get: |s| s.control.gamma_p,
    },
    Field {
        key: "control.gamma3",
        range: CONTROL_GAMMA3,
        get: |s| s.control.gamma3,
    },
    Field {
        key: "control.gamma4",
        range: CONTROL_GAMMA4,
        get: |s| s.control.gamma4,
    },
    Field {
        key: "control.gamma_d",
        range: CONTROL_GAMMA_D,
        get: |s| s.control.gamma_d,
    },
    Field {
        key: "control.sign_eps",
        range: CONTROL_SIGN_EPS,
        get: |s| s.control.sign_eps,
    },
    Field {
        key: "control.leakage",
        range: CONTROL_LEAKAGE,
        get: |s| s.control.leakage,
    },
    Field {
        key: "control.still_speed",
        range: CONTROL_STILL_SPEED,
        get: |s| s.control.still_speed,
    },
    Field {
        key: "control.far_distance",
        range: CONTROL_FAR_DISTANCE,
        get: |s| s.control.far_distance,
    },
    Field {
        key: "control.reference_filter",
        range: CONTROL_REFERENCE_FILTER,
        get: |s| s.control.reference_filter,
    },
    Field {
        key: "control.heading_rate",
        range: CONTROL_HEADING_RATE,
        get: |s| s.control.heading_rate,
    },
    Field {
        key: "control.heading_accel",
        range: CONTROL_HEADING_ACCEL,
        get: |s| s.control.heading_accel,
    },
    Field {
        key: "noise.wheel_mean",
        range: NOISE_WHEEL_MEAN,
        get: |s| s.noise.wheel_mean,
    },
    Field {
        key: "noise.wheel_sigma",
        range: NOISE_WHEEL_SIGMA,
        get: |s| s.noise.wheel_sigma,
    },
    Field {
        key: "noise.fix_rate",
        range: NOISE_FIX_RATE,
        get: |s| s.noise.fix_rate,
    },
    Field {
        key: "noise.fix_sigma",
        range: NOISE_FIX_SIGMA,
        get: |s| s.noise.fix_sigma,
    },
    Field {
        key: "noise.fix_heading_sigma",
        range: NOISE_FIX_HEADING_SIGMA,
        get: |s| s.noise.fix_heading_sigma,
    },
    Field {
        key: "noise.fix_gain",
        range: NOISE_FIX_GAIN,
        get: |s| s.noise.fix_gain,
    },
    Field {
        key: "leader.lookahead",
        range: LEADER_LOOKAHEAD,
        get: |s| s.leader.lookahead,
    },
    Field {
        key: "leader.goal_tolerance",
        range: LEADER_GOAL_TOLERANCE,
        get: |s| s.leader.goal_tolerance,
    },
    Field {
        key: "leader.lag_slow",
        range: LEADER_LAG_SLOW,
        get: |s| s.leader.lag_slow,
    },
    Field {
        key: "leader.min_speed_fraction",
        range: LEADER_MIN_SPEED_FRACTION,
        get: |s| s.leader.min_speed_fraction,
    },
    Field {
        key: "leader.stall_time",
        range: LEADER_STALL_TIME,
        get: |s| s.leader.stall_time,
    },
    Field {
        key: "leader.corner_radius",
        range: LEADER_CORNER_RADIUS,
        get: |s| s.leader.corner_radius,
    },
    Field {
        key: "planner.resolution",
        range: PLANNER_RESOLUTION,
        get: |s| s.planner.resolution,
    },
    Field {
        key: "planner.shrink_cost",
        range: PLANNER_SHRINK_COST,
        get: |s| s.planner.shrink_cost,
    },
    Field {
        key: "planner.column_cost",
        range: PLANNER_COLUMN_COST,
        get: |s| s.planner.column_cost,
    },
];
