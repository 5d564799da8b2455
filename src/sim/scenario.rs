//! The scenario file: every tunable of a run, with units, defaults and valid ranges, and its validation.
//!
//! A scenario is TOML read with serde (`deny_unknown_fields`); every field not written takes the default
//! documented on it and in `docs/scenarios.md`. [`Scenario::validate`] rejects out-of-range, non-finite,
//! empty or degenerate values before a run starts, naming the field. `--set KEY=VALUE` overrides go through
//! [`apply_overrides`], which edits the fully-defaulted TOML tree by dotted path and re-validates.

pub use super::obstacles::Obstacle;
use super::occupancy::OccupancyMap;
pub use super::occupancy::{MapMode, MapParams};
pub use super::schema::*;
use super::{DISTURBANCE_HELD, DISTURBANCE_LEARNT, GOVERNOR_STOP, MAX_TURN_PER_STEP};
use serde::{Deserialize, Serialize};

/// Why a scenario was rejected: where it came from, which field, what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{source_name}: cannot read scenario: {message}")]
    Io { source_name: String, message: String },
    #[error("{source_name}: {message}")]
    Parse { source_name: String, message: String },
    #[error("{source_name}: field `{field}`: {message}")]
    Invalid {
        source_name: String,
        field: String,
        message: String,
    },
    #[error("--set `{assignment}`: {message}")]
    Override { assignment: String, message: String },
    #[error(
        "unknown scenario `{0}`: not a built-in (see `vrcsim scenarios`) and no such file; give a built-in name or a path to a .toml file"
    )]
    Unknown(String),
}

/// Largest accepted scenario file, bytes.
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;
/// Most robots one scenario may hold.
pub const MAX_ROBOTS: usize = 10_000;
/// Most polygon vertices one scenario may hold, over all obstacles.
pub const MAX_VERTICES: usize = 100_000;
/// Every coordinate (start poses, paths, obstacles, map) lies within this of the origin, m.
pub const MAX_COORD: f64 = 1e6;
/// A start heading lies within this of 0, rad (any angle is one of these, wrapped).
pub const MAX_ANGLE: f64 = 1e3;
/// Most steps one run may take: `duration / dt` is at most this.
pub const MAX_STEPS: f64 = 1e8;

/// A whole scenario (the TOML file's top level).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name shown in the UI and the summary.
    #[serde(default)]
    pub name: String,
    /// One line saying what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Integration step, s. Default 0.01, range (0, 0.1].
    #[serde(default = "d_dt")]
    pub dt: f64,
    /// Longest simulated time, s; the run stops earlier when the goal is reached. Default 60, range (0, 1e6].
    #[serde(default = "d_duration")]
    pub duration: f64,
    /// Seed of the run's one RNG (wheel-slip noise). Default 1.
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// The map: the rectangle drawn (default: the bounding box of everything plus 1 m) and an optional
    /// occupancy image whose occupied pixels are obstacles.
    #[serde(default)]
    pub map: Option<MapParams>,
    #[serde(default)]
    pub robot: RobotParams,
    #[serde(default)]
    pub plant: PlantParams,
    #[serde(default)]
    pub formation: FormationParams,
    #[serde(default)]
    pub sensing: SensingParams,
    #[serde(default)]
    pub potential: PotentialParams,
    #[serde(default)]
    pub control: ControlParams,
    #[serde(default)]
    pub noise: NoiseParams,
    #[serde(default)]
    pub leader: LeaderParams,
    #[serde(default)]
    pub planner: PlannerParams,
    /// Formations on the map: each a leader with its path and its followers.
    #[serde(default)]
    pub teams: Vec<Team>,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

fn d_dt() -> f64 {
    0.01
}
fn d_duration() -> f64 {
    60.0
}
fn d_seed() -> u64 {
    1
}

/// One formation: a leader following a path, and its followers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Team {
    /// Label for the UI; default "team k".
    #[serde(default)]
    pub name: String,
    /// Leader start pose [x m, y m, heading rad].
    pub leader: [f64; 3],
    /// Follower start poses [x, y, heading]; follower k (1-based) is assigned slot k at the start. At least one.
    pub followers: Vec<[f64; 3]>,
    /// The leader's path [[x, y], ...], m; it starts from the leader's start. At least one point,
    /// unless the team gives `goal` instead.
    #[serde(default)]
    pub path: Vec<[f64; 2]>,
    /// Where the leader plans its own path to, [x, y] m, in place of `path` (`sim::planner`): on the
    /// map's obstacles, replanned whenever they change. Give `path` or `goal`, not both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<[f64; 2]>,
}

/// The built-in scenarios, embedded so they work from any directory: (name, TOML text). Read them
/// with [`Scenario::builtin`].
pub const BUILTINS: &[(&str, &str)] = &[
    ("paper-fig7", include_str!("../../assets/scenarios/paper-fig7.toml")),
    ("paper-fig11", include_str!("../../assets/scenarios/paper-fig11.toml")),
    (
        "paper-experiment",
        include_str!("../../assets/scenarios/paper-experiment.toml"),
    ),
    (
        "paper-experiment-straight",
        include_str!("../../assets/scenarios/paper-experiment-straight.toml"),
    ),
    ("u-turn", include_str!("../../assets/scenarios/u-turn.toml")),
    ("mismatch", include_str!("../../assets/scenarios/mismatch.toml")),
    ("narrow-gap", include_str!("../../assets/scenarios/narrow-gap.toml")),
    (
        "narrow-gap-stop",
        include_str!("../../assets/scenarios/narrow-gap-stop.toml"),
    ),
    ("swarm-8", include_str!("../../assets/scenarios/swarm-8.toml")),
    ("two-teams", include_str!("../../assets/scenarios/two-teams.toml")),
    (
        "moving-obstacles",
        include_str!("../../assets/scenarios/moving-obstacles.toml"),
    ),
    ("planner-maze", include_str!("../../assets/scenarios/planner-maze.toml")),
    ("office", include_str!("../../assets/scenarios/office.toml")),
    ("maze", include_str!("../../assets/scenarios/maze.toml")),
];

impl Scenario {
    /// The built-in scenario `name`, parsed but not validated, and the name its messages use; `None`
    /// for any other name.
    pub fn builtin(name: &str) -> Option<Result<(Self, String), ScenarioError>> {
        let (_, text) = BUILTINS.iter().find(|(n, _)| *n == name)?;
        let source = format!("built-in scenario `{name}`");
        Some(Self::from_toml(text, &source).map(|s| (s, source)))
    }

    /// Parses TOML text; `source_name` names it in messages. Does not validate.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse {
            source_name: source_name.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })
    }

    /// The scenario as TOML, every field written (what "Save as TOML" and `--set` work on).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a Scenario always serialises: plain data, string keys")
    }

    /// The coarsest time step the safety layer holds for this scenario's robot, s:
    /// `2 v_top dt <= potential.d0 - GOVERNOR_STOP`, with `v_top = robot.max_v max(1,
    /// plant.wheel_radius_scale)` the fastest the plant may drive before any adaptation. Within `d0` the
    /// speed governor lets a robot close a fraction `v_top dt / (d0 - GOVERNOR_STOP)` of its remaining way
    /// to the stop distance each step; two robots closing on each other close twice that, and below one the
    /// way shrinks every step instead of being overshot.
    ///
    /// And the heading may turn at most [`MAX_TURN_PER_STEP`] per step at the plant's top turn rate,
    /// `robot.max_omega max(1, plant.wheel_radius_scale / plant.wheel_separation_scale)`: the governor
    /// brakes for what lies ahead, and an object beside a robot spinning faster than that comes ahead of
    /// it, already close, between two steps ([`Self::max_dt_turn`]).
    pub fn max_dt(&self) -> f64 {
        let top = self.robot.max_v * self.plant.wheel_radius_scale.max(1.0);
        ((self.potential.d0 - GOVERNOR_STOP) / (2.0 * top)).min(self.max_dt_turn())
    }

    /// The turn-rate half of [`Self::max_dt`], s: `MAX_TURN_PER_STEP / (max_omega max(1, r_scale /
    /// sep_scale))`.
    pub fn max_dt_turn(&self) -> f64 {
        MAX_TURN_PER_STEP / (self.robot.max_omega * self.plant_turn_gain())
    }

    /// How much faster than commanded the plant turns before any adaptation: its wheels' radius over
    /// their separation, relative to the model's, at least 1.
    pub(super) fn plant_turn_gain(&self) -> f64 {
        (self.plant.wheel_radius_scale / self.plant.wheel_separation_scale).max(1.0)
    }

    /// The largest constant wheel slip `|noise.wheel_mean|` the safety layer holds against, m/s:
    /// `GOVERNOR_STOP v_back / (4 (d0 - GOVERNOR_STOP))`, with `v_back = robot.max_v min(1,
    /// plant.wheel_radius_scale)` the plant's full back-off speed before any adaptation. A robot pushed by
    /// a slip `u` it cannot see settles `u (d0 - GOVERNOR_STOP) / v_back` inside the stop distance, where
    /// the governor's back-off balances it; squeezed between two objects it holds where the two back-offs
    /// differ by the slip, twice as deep into the one ahead. The bound keeps that within half the stop
    /// distance.
    pub fn max_wheel_mean(&self) -> f64 {
        let back = self.robot.max_v * self.plant.wheel_radius_scale.min(1.0);
        GOVERNOR_STOP * back / (4.0 * (self.potential.d0 - GOVERNOR_STOP))
    }

    /// The largest disturbance `|plant.disturbance_torque| + plant.disturbance_amplitude` the safety
    /// layer holds, N m: `DISTURBANCE_HELD + DISTURBANCE_LEARNT min(control.gamma_d, 1)`. Until the torque
    /// layer's steady-torque estimate has learnt it, a disturbance drives the wheels like a slip the
    /// governor must hold a robot against; with `gamma_d = 0` it never learns it. Both constants are what
    /// `vrcsim safety` measured collision-free (`docs/ROBUSTNESS.md`).
    pub fn max_disturbance(&self) -> f64 {
        DISTURBANCE_HELD + DISTURBANCE_LEARNT * self.control.gamma_d.min(1.0)
    }

    /// The map image, read (see [`MapParams::loaded`]).
    pub fn map_image(&self) -> Option<&OccupancyMap> {
        self.map.as_ref().and_then(|m| m.loaded.as_deref())
    }

    /// Number of robots over all teams.
    pub fn robot_count(&self) -> usize {
        self.teams.iter().map(|t| 1 + t.followers.len()).sum()
    }
}

/// The dotted path an override `KEY=VALUE` sets, trimmed (the whole text where it has no `=`).
pub fn override_key(assignment: &str) -> &str {
    assignment.split_once('=').map_or(assignment, |(key, _)| key).trim()
}

/// Applies `KEY=VALUE` overrides to a scenario by dotted path into its fully-defaulted TOML tree
/// (`formation.a=0.8`, `teams.0.path.1.0=3`). VALUE is read as a TOML value (number, bool, array,
/// string), and a bare word that is not valid TOML is taken as a string (`formation.switching=off`).
/// An integer is accepted where the field holds a float. The map image `base` has read is kept where
/// the overrides leave the image's keys as they are (else [`Scenario::load_map`] must read it again).
/// The result is NOT validated.
pub fn apply_overrides(base: &Scenario, sets: &[String], source_name: &str) -> Result<Scenario, ScenarioError> {
    if sets.is_empty() {
        return Ok(base.clone());
    }
    // A TOML integer is signed 64-bit, and a seed above `i64::MAX` (random scenarios draw any u64) has
    // no TOML value: the tree then holds 0 for it, and the base's seed comes back below unless an
    // override sets one.
    let seed_fits = i64::try_from(base.seed).is_ok();
    let mut root = if seed_fits {
        toml::Value::try_from(base)
    } else {
        toml::Value::try_from(Scenario {
            seed: 0,
            ..base.clone()
        })
    }
    .expect("a Scenario with a TOML-sized seed always converts to a TOML value");
    for assignment in sets {
        let oerr = |message: String| ScenarioError::Override {
            assignment: assignment.clone(),
            message,
        };
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| oerr("expected KEY=VALUE, e.g. formation.a=0.8".to_owned()))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(oerr("empty key; expected KEY=VALUE, e.g. formation.a=0.8".to_owned()));
        }
        let value = parse_value(raw.trim());
        let mut node = &mut root;
        let mut walked = String::new();
        for part in key.split('.') {
            let here = if walked.is_empty() {
                "the top level".to_owned()
            } else {
                format!("`{walked}`")
            };
            node = match node {
                toml::Value::Table(t) => {
                    let known: Vec<String> = t.keys().cloned().collect();
                    t.get_mut(part).ok_or_else(|| {
                        oerr(format!(
                            "unknown field `{part}` in {here}; known fields: {}",
                            known.join(", ")
                        ))
                    })?
                }
                toml::Value::Array(a) => {
                    let len = a.len();
                    let idx: usize = part
                        .parse()
                        .map_err(|_| oerr(format!("{here} is a list: expected an index 0..{len}, got `{part}`")))?;
                    a.get_mut(idx)
                        .ok_or_else(|| oerr(format!("index {idx} out of range: {here} has {len} entries")))?
                }
                _ => {
                    return Err(oerr(format!(
                        "{here} is a value, not a table: `{part}` cannot be inside it"
                    )));
                }
            };
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(part);
        }
        let value = match (&*node, value) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (old, new) if std::mem::discriminant(old) != std::mem::discriminant(&new) => {
                return Err(oerr(format!(
                    "`{key}` holds {}, got {} `{}`",
                    type_name(old),
                    type_name(&new),
                    raw.trim()
                )));
            }
            (_, new) => new,
        };
        *node = value;
    }
    let mut s: Scenario = root.try_into().map_err(|e: toml::de::Error| ScenarioError::Parse {
        source_name: format!("{source_name} with --set overrides"),
        message: e.to_string().trim_end().to_owned(),
    })?;
    let seed_set = sets.iter().any(|a| override_key(a) == "seed");
    if !seed_fits && !seed_set {
        s.seed = base.seed;
    }
    if let (Some(old), Some(new)) = (&base.map, &mut s.map)
        && old.same_image(new)
    {
        new.loaded.clone_from(&old.loaded);
    }
    Ok(s)
}

fn parse_value(raw: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("the table was parsed from `v = ...`"),
        Err(_) => toml::Value::String(raw.to_owned()),
    }
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "a list",
        toml::Value::Table(_) => "a table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_validates() {
        for (name, _) in BUILTINS {
            Scenario::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn defaults_round_trip_through_toml() {
        let s = Scenario::load("paper-fig11").unwrap();
        let again = Scenario::from_toml(&s.to_toml(), "round trip").unwrap();
        assert_eq!(s, again);
    }

    #[test]
    fn set_overrides_float_int_string_and_index() {
        let base = Scenario::load("paper-fig11").unwrap();
        let s = apply_overrides(
            &base,
            &[
                "formation.a=0.8".into(),
                "formation.switching=off".into(),
                "dt=0".into(),
                "teams.0.leader.0=-2".into(),
            ],
            "t",
        )
        .unwrap();
        assert_eq!(s.formation.a, 0.8);
        assert_eq!(s.formation.switching, Switching::Off);
        assert_eq!(s.dt, 0.0);
        assert_eq!(s.teams[0].leader[0], -2.0);
        assert!(s.validate("t").is_err(), "dt = 0 must be rejected by validation");
    }

    #[test]
    fn set_overrides_keep_a_seed_too_large_for_toml() {
        let base = Scenario {
            seed: u64::MAX,
            ..Scenario::load("paper-fig11").unwrap()
        };
        let s = apply_overrides(&base, &["dt=0.02".into()], "t").unwrap();
        assert_eq!((s.seed, s.dt), (u64::MAX, 0.02));
        let s = apply_overrides(&base, &["seed=5".into()], "t").unwrap();
        assert_eq!(s.seed, 5);
        let again = Scenario::from_toml(&base.to_toml(), "round trip").unwrap();
        assert_eq!(again.seed, u64::MAX);
    }

    #[test]
    fn set_rejects_unknown_paths_and_wrong_types() {
        let base = Scenario::load("paper-fig11").unwrap();
        let e = apply_overrides(&base, &["formation.aa=1".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `aa`") && e.contains("switching"), "{e}");
        let e = apply_overrides(&base, &["formation.a=big".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds a number"), "{e}");
        let e = apply_overrides(&base, &["formation.switching=sideways".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sideways"), "{e}");
        let e = apply_overrides(&base, &["noequals".into()], "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("KEY=VALUE"), "{e}");
    }
}
