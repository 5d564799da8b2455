//! `vrcsim._core`: the simulation core as a Python extension module (pyo3, abi3). The Python package
//! `vrcsim` (`python/vrcsim/`) wraps it: `vrcsim.World` subclasses [`World`] and turns its JSON and
//! column data into dicts, numpy arrays and DataFrames.
//!
//! A world is stepped by its own methods only; arrays are copies, so Python never sees the core's
//! memory change under it.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use std::time::Instant;
use vrcsim::sim::mapfile::Base;
use vrcsim::sim::scenario::{BUILTINS, Scenario, apply_overrides};
use vrcsim::sim::telemetry::{Summary, TEAM_COLUMNS, column_names, robot_values, team_values};
use vrcsim::sim::{Role, World as CoreWorld, generated};

/// A scenario error as Python's `ValueError`, with the message the CLI prints.
fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The per-step columns recorded when a world is built with `telemetry=True`: every numeric CSV column,
/// and each team's assignment as one row of slots per step.
struct Telemetry {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    assignments: Vec<Vec<i64>>,
}

impl Telemetry {
    fn new(w: &CoreWorld) -> Self {
        // The CSV's columns but the teams' assignments, which are kept as rows of slots.
        let assignment = format!("_{}", TEAM_COLUMNS[TEAM_COLUMNS.len() - 1]);
        let names: Vec<String> = column_names(w)
            .into_iter()
            .filter(|n| !(n.starts_with("team") && n.ends_with(&assignment)))
            .collect();
        let mut t = Self {
            columns: vec![Vec::new(); names.len()],
            names,
            assignments: vec![Vec::new(); w.teams.len()],
        };
        t.record(w);
        t
    }

    fn record(&mut self, w: &CoreWorld) {
        let mut k = 0;
        let mut push = |x: f64| {
            self.columns[k].push(x);
            k += 1;
        };
        push(w.time);
        for r in &w.robots {
            robot_values(r).into_iter().for_each(&mut push);
        }
        for t in &w.teams {
            team_values(t).into_iter().for_each(&mut push);
        }
        for (a, t) in self.assignments.iter_mut().zip(&w.teams) {
            a.extend(t.assignment.slot_of.iter().map(|&s| s as i64));
        }
    }
}

/// The scenario `source` names: a built-in or generated name, a TOML file's path, or TOML text (one
/// that holds a newline or an `=`), with `overrides` (`KEY=VALUE`, as `--set` takes them) applied and
/// validated.
fn load(source: &str, overrides: &[String]) -> PyResult<Scenario> {
    let inline = source.contains('\n') || source.contains('=');
    let s = if inline {
        let base = Scenario::from_toml(source, "scenario text").map_err(value_error)?;
        let mut s = apply_overrides(&base, overrides, "scenario text").map_err(value_error)?;
        // An image map's paths in TOML text are relative to the working directory.
        s.load_map(&Base::Dir(".".into()), "scenario text")
            .map_err(value_error)?;
        s
    } else {
        vrcsim::sim::catalog::load_with_overrides(source, overrides).map_err(value_error)?
    };
    let name = if s.name.is_empty() { source } else { &s.name };
    s.validate(name).map_err(value_error)?;
    Ok(s)
}

/// A run of the simulation core (`vrcsim.World` is this class with Python conveniences).
#[pyclass(subclass, module = "vrcsim._core")]
struct World {
    world: CoreWorld,
    telemetry: Option<Telemetry>,
    /// Seconds spent stepping, for the summary's timing keys.
    wall: f64,
}

impl World {
    /// Steps `n` times (to the end with `None`) without holding Python's interpreter lock, in chunks
    /// between which a pending signal (Ctrl-C) is raised.
    fn advance(&mut self, py: Python<'_>, n: Option<u64>) -> PyResult<()> {
        const CHUNK: u64 = 10_000;
        let mut left = n;
        while !self.world.finished() && left.is_none_or(|k| k > 0) {
            let chunk = left.map_or(CHUNK, |k| k.min(CHUNK));
            let (world, telemetry) = (&mut self.world, &mut self.telemetry);
            let elapsed = py.detach(|| {
                let start = Instant::now();
                for _ in 0..chunk {
                    if world.finished() {
                        break;
                    }
                    world.step();
                    if let Some(t) = telemetry.as_mut() {
                        t.record(world);
                    }
                }
                start.elapsed().as_secs_f64()
            });
            self.wall += elapsed;
            left = left.map(|k| k - chunk);
            py.check_signals()?;
        }
        Ok(())
    }

    /// `i` as a robot index of this world, or the error Python expects.
    fn robot_index(&self, i: i64) -> PyResult<usize> {
        let n = self.world.robots.len();
        usize::try_from(i).ok().filter(|&i| i < n).ok_or_else(|| {
            PyIndexError::new_err(format!(
                "robot {i} does not exist: this world has robots 0 to {}",
                n - 1
            ))
        })
    }

    fn pose_array<'py>(&self, py: Python<'py>, estimated: bool) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = self
            .world
            .robots
            .iter()
            .map(|r| {
                let p = if estimated { r.estimate } else { r.pose };
                vec![p.x, p.y, p.theta]
            })
            .collect();
        PyArray2::from_vec2(py, &rows).expect("rows of three")
    }
}

#[pymethods]
impl World {
    /// Builds a run from `scenario` (see `load`) with `overrides`; `telemetry` records every step's
    /// columns for `telemetry_columns`.
    #[new]
    #[pyo3(signature = (scenario, overrides = Vec::new(), telemetry = false))]
    fn new(scenario: &str, overrides: Vec<String>, telemetry: bool) -> PyResult<Self> {
        let s = load(scenario, &overrides)?;
        let world = CoreWorld::new(s).map_err(value_error)?;
        let telemetry = telemetry.then(|| Telemetry::new(&world));
        Ok(Self {
            world,
            telemetry,
            wall: 0.0,
        })
    }

    /// Advances by `n` steps of `dt` (fewer if the run ends first); returns whether it has ended.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<bool> {
        let n = u64::try_from(n).map_err(|_| PyValueError::new_err(format!("step({n}): n must be 0 or more")))?;
        if n == 1 && self.telemetry.is_none() {
            // One step is quicker than releasing the lock for it.
            if !self.world.finished() {
                let start = Instant::now();
                self.world.step();
                self.wall += start.elapsed().as_secs_f64();
            }
        } else {
            self.advance(py, Some(n))?;
        }
        Ok(self.world.finished())
    }

    /// Runs to the end (goal, blocked, stalled or out of time).
    fn run(&mut self, py: Python<'_>) -> PyResult<()> {
        self.advance(py, None)
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.world.time
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.world.steps
    }

    /// The time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.world.dt()
    }

    /// Whether the run has ended.
    #[getter]
    fn done(&self) -> bool {
        self.world.finished()
    }

    /// Why the run ended (`goal_reached`, `duration`, `blocked`, `stalled`), or None while it runs.
    #[getter]
    fn stop_reason(&self) -> Option<&'static str> {
        self.world.stop.as_ref().map(|s| s.code())
    }

    /// The reason in words, or None (goal reached, or still running).
    #[getter]
    fn stop_detail(&self) -> Option<String> {
        self.world.stop.as_ref().and_then(|s| s.detail()).map(str::to_owned)
    }

    /// How many robots the world has.
    fn __len__(&self) -> usize {
        self.world.robots.len()
    }

    /// True poses (x m, y m, theta rad), one row per robot.
    fn poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.pose_array(py, false)
    }

    /// Dead-reckoned poses, one row per robot.
    fn estimated_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.pose_array(py, true)
    }

    /// Where each robot's formation places it now (x, y), one row per robot: a follower's assigned
    /// slot, a leader's own position.
    fn slots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let w = &self.world;
        let rows: Vec<Vec<f64>> = w
            .robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let p = match r.role {
                    Role::Leader => w.seen_pose(i).pos(),
                    Role::Follower(_) => w.teams[r.team].slots[r.slot - 1],
                };
                vec![p.x, p.y]
            })
            .collect();
        PyArray2::from_vec2(py, &rows).expect("rows of two")
    }

    /// Each team's formation size `a`, m.
    fn formation_size<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.world
            .teams
            .iter()
            .map(|t| t.a)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// Each team's heading reference phi_L, rad.
    fn formation_heading<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.world
            .teams
            .iter()
            .map(|t| t.phi)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// Each robot's team index.
    fn teams<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.world
            .robots
            .iter()
            .map(|r| r.team as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// Each robot's role: "leader" or "follower".
    fn roles(&self) -> Vec<&'static str> {
        self.world
            .robots
            .iter()
            .map(|r| if r.role == Role::Leader { "leader" } else { "follower" })
            .collect()
    }

    /// Each robot's distance from its body to the nearest obstacle (inf on an empty map), m.
    fn clearances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let radius = self.world.scenario.robot.radius;
        self.world
            .robots
            .iter()
            .map(|r| {
                self.world
                    .obstacles
                    .nearest(r.pose.pos())
                    .map_or(f64::INFINITY, |(_, d)| d - radius)
            })
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// The followers in robot order, one row each: their offset from their slot in the formation's
    /// frame (along and across the heading reference, m), their heading relative to it (rad), their
    /// speed (m/s) and their clearance to the nearest obstacle (m, capped at `max_range`). What
    /// `vrcsim.gym.FormationEnv` observes.
    #[pyo3(signature = (max_range = 2.0))]
    fn follower_observation<'py>(&self, py: Python<'py>, max_range: f64) -> Bound<'py, PyArray2<f64>> {
        let w = &self.world;
        let radius = w.scenario.robot.radius;
        let rows: Vec<Vec<f64>> = w
            .robots
            .iter()
            .filter(|r| r.role != Role::Leader)
            .map(|r| {
                let team = &w.teams[r.team];
                let h = vrcsim::sim::DVec2::from_angle(team.phi);
                let off = r.pose.pos() - team.slots[r.slot - 1];
                let clearance = w
                    .obstacles
                    .nearest(r.pose.pos())
                    .map_or(max_range, |(_, d)| (d - radius).min(max_range));
                vec![
                    h.dot(off),
                    h.perp_dot(off),
                    vrcsim::sim::robot::wrap(r.pose.theta - team.phi),
                    r.v,
                    clearance,
                ]
            })
            .collect();
        if rows.is_empty() {
            return PyArray2::zeros(py, [0, 5], false);
        }
        PyArray2::from_vec2(py, &rows).expect("rows of five")
    }

    /// Drives every follower (robot order) at the (v, omega) of its row of `commands` for the next
    /// step, under the speed governor, or with `residual=True` adds the row to what vrcsim's own
    /// controller asks; a row of NaN leaves that follower to its controller.
    #[pyo3(signature = (commands, residual = false))]
    fn set_follower_commands(&mut self, commands: PyReadonlyArray2<'_, f64>, residual: bool) -> PyResult<()> {
        let a = commands.as_array();
        let followers: Vec<usize> = (0..self.world.robots.len())
            .filter(|&i| self.world.robots[i].role != Role::Leader)
            .collect();
        if a.shape() != [followers.len(), 2] {
            return Err(PyValueError::new_err(format!(
                "commands has shape {:?}; this world has {} followers, so it needs shape ({}, 2): one (v, omega) row per follower",
                a.shape(),
                followers.len(),
                followers.len()
            )));
        }
        // Every row is checked before any command is set, so a bad row leaves no command behind.
        for (k, row) in a.outer_iter().enumerate() {
            let (v, omega) = (row[0], row[1]);
            let leave = v.is_nan() && omega.is_nan();
            let usable = v.is_finite() && omega.is_finite();
            if !(leave || usable) {
                return Err(PyValueError::new_err(format!(
                    "commands row {k} is ({v}, {omega}): give two finite numbers, or NaN twice to leave that follower to its controller"
                )));
            }
        }
        for (row, &i) in a.outer_iter().zip(&followers) {
            let (v, omega) = (row[0], row[1]);
            if v.is_nan() && omega.is_nan() {
                continue;
            }
            if residual {
                self.world.add_command(i, v, omega).map_err(value_error)?;
            } else {
                self.world.set_command(i, v, omega, true).map_err(value_error)?;
            }
        }
        Ok(())
    }

    /// The followers' mean distance to their slots now, m (0 without followers).
    fn formation_error(&self) -> f64 {
        let errors: Vec<f64> = self
            .world
            .robots
            .iter()
            .filter(|r| r.role != Role::Leader)
            .map(|r| r.slot_error)
            .collect();
        if errors.is_empty() {
            0.0
        } else {
            errors.iter().sum::<f64>() / errors.len() as f64
        }
    }

    /// The robots' top speed and turn rate (m/s, rad/s).
    fn limits(&self) -> (f64, f64) {
        (self.world.scenario.robot.max_v, self.world.scenario.robot.max_omega)
    }

    /// Robot-robot plus robot-obstacle collisions so far.
    #[getter]
    fn collisions(&self) -> usize {
        self.world.stats.collisions_robot_robot + self.world.stats.collisions_robot_obstacle
    }

    /// The run summary as `vrcsim run --json` prints it (one JSON object).
    fn summary_json(&self) -> String {
        serde_json::to_string(&Summary::of(&self.world, self.wall)).expect("the summary serialises")
    }

    /// The recorded columns: (names, values per column, each team's assignment per step), or None
    /// without `telemetry=True`.
    #[allow(clippy::type_complexity)]
    fn telemetry_columns<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<
        Option<(
            Vec<String>,
            Vec<Bound<'py, PyArray1<f64>>>,
            Vec<Bound<'py, PyArray2<i64>>>,
        )>,
    > {
        let Some(t) = &self.telemetry else {
            return Ok(None);
        };
        let steps = t.columns.first().map_or(0, Vec::len);
        let columns = t.columns.iter().map(|c| c.clone().into_pyarray(py)).collect();
        let mut assignments = Vec::new();
        for (j, a) in t.assignments.iter().enumerate() {
            let width = self.world.teams[j].followers.len();
            let rows: Vec<Vec<i64>> = if width == 0 {
                vec![Vec::new(); steps]
            } else {
                a.chunks(width).map(<[i64]>::to_vec).collect()
            };
            assignments.push(PyArray2::from_vec2(py, &rows).map_err(value_error)?);
        }
        Ok(Some((t.names.clone(), columns, assignments)))
    }

    /// Drives robot `i` at (v m/s, omega rad/s) for the next step in place of its controller; the
    /// speed governor still applies unless `governed=False`.
    #[pyo3(signature = (i, v, omega, governed = true))]
    fn set_command(&mut self, i: i64, v: f64, omega: f64, governed: bool) -> PyResult<()> {
        let i = self.robot_index(i)?;
        self.world.set_command(i, v, omega, governed).map_err(value_error)
    }

    /// Adds (dv m/s, domega rad/s) to what robot `i`'s own controller asks for the next step (a
    /// residual); the limits and the speed governor apply as to any command.
    fn add_command(&mut self, i: i64, dv: f64, domega: f64) -> PyResult<()> {
        let i = self.robot_index(i)?;
        self.world.add_command(i, dv, domega).map_err(value_error)
    }

    /// Sets one tunable (`KEY=VALUE` as `--set` takes it) without a reset.
    fn retune(&mut self, assignment: &str) -> PyResult<()> {
        let s = apply_overrides(&self.world.scenario, &[assignment.to_owned()], "retune").map_err(value_error)?;
        self.world.retune(&s).map_err(value_error)
    }

    /// The scenario as TOML, every field written.
    fn to_toml(&self) -> String {
        self.world.scenario.to_toml()
    }
}

/// The built-in scenarios and then the generated families: (name, description) pairs.
#[pyfunction]
fn scenarios() -> PyResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    for (name, _) in BUILTINS {
        let s = Scenario::load(name).map_err(value_error)?;
        out.push(((*name).to_owned(), s.description));
    }
    out.extend(
        generated::FAMILIES
            .iter()
            .map(|(n, d)| ((*n).to_owned(), (*d).to_owned())),
    );
    Ok(out)
}

/// The formation methods a scenario may name in `formation.method`.
#[pyfunction]
fn methods() -> Vec<String> {
    vrcsim::sim::method::all().iter().map(|m| m.name().to_owned()).collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<World>()?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
