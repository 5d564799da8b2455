//! Validation of a scenario: every field against its documented range, and the scene against
//! degeneracies (robots inside obstacles or each other, paths through walls, a time step too coarse for
//! the safety layer). A formation method's own fields are checked against the ranges its registry entry
//! gives (`method::Param`).

use super::ranges::{self, FieldRange};
use super::scenario::*;
use super::{DISTURBANCE_HELD, DISTURBANCE_LEARNT, GOVERNOR_STOP, MAX_TURN_PER_STEP, method};
use glam::DVec2;

impl Scenario {
    /// Checks every field against its documented range and the scene against degeneracies.
    pub fn validate(&self, source_name: &str) -> Result<(), ScenarioError> {
        let v = Validator { source: source_name };
        self.check_fields(&v)?;
        self.check_safety_bounds(&v)?;
        self.check_scene(&v)
    }

    /// Every field against its range ([`ranges`], or one that depends on another field), and the
    /// formation method against the registry.
    fn check_fields(&self, v: &Validator<'_>) -> Result<(), ScenarioError> {
        // Every field whose range is a constant, from the one list of them.
        for field in ranges::ALL {
            v.within(field.key, (field.get)(self), field.range)?;
        }
        let steps = (self.duration / self.dt).ceil();
        if steps > MAX_STEPS {
            return Err(v.err(
                "duration",
                &format!(
                    "duration {} s at dt {} s is {steps:e} steps; a run takes at most {MAX_STEPS:e}: shorten duration or raise dt",
                    self.duration, self.dt
                ),
            ));
        }
        if let Some(m) = &self.map {
            check_map(m, v)?;
        }
        let r = &self.robot;
        let f = &self.formation;
        v.range("formation.a_min", f.a_min, Open(0.0), Closed(f.a))?;
        if method::find(&f.method).is_none() {
            return Err(v.err(
                "formation.method",
                &format!("unknown method `{}`; known methods: {}", f.method, method::names()),
            ));
        }
        method::check_params(self).map_err(|(field, message)| v.err(&field, &message))?;
        let s = &self.sensing;
        v.range(
            "sensing.safe_range",
            s.safe_range,
            Closed(0.0),
            Closed(s.detection_radius),
        )?;
        let l = &self.leader;
        v.range("leader.speed", l.speed, Open(0.0), Closed(r.max_v))?;
        v.range("leader.lag_stop", l.lag_stop, Open(l.lag_slow), Closed(100.0))?;
        let p = &self.planner;
        v.range(
            "planner.column_cost",
            p.column_cost,
            Closed(p.shrink_cost),
            Closed(1000.0),
        )?;
        Ok(())
    }

    /// A team's `goal`: a coordinate on the map (`[map]`, where the scenario gives one).
    fn check_goal(&self, v: &Validator<'_>, field: &str, g: [f64; 2]) -> Result<(), ScenarioError> {
        v.coord(field, g[0])?;
        v.coord(field, g[1])?;
        if let Some((min, max)) = self.map.as_ref().and_then(|m| m.bounds())
            && (g[0] < min[0] || g[0] > max[0] || g[1] < min[1] || g[1] > max[1])
        {
            return Err(v.err(
                field,
                &format!(
                    "({}, {}) is outside the map [{}, {}] x [{}, {}] m: move the goal onto it or widen [map]",
                    g[0], g[1], min[0], max[0], min[1], max[1]
                ),
            ));
        }
        Ok(())
    }

    /// Every goal with room for its leader (`robot.radius + formation.margin` from every obstacle),
    /// and a planning grid of at most `planner::MAX_CELLS` cells where a team plans.
    fn check_goal_room(
        &self,
        v: &Validator<'_>,
        shapes: &super::obstacle_set::ObstacleSet,
    ) -> Result<(), ScenarioError> {
        let need = self.robot.radius + self.formation.margin;
        for (ti, t) in self.teams.iter().enumerate() {
            let Some(g) = t.goal else { continue };
            if let Some((k, d)) = shapes.nearest(DVec2::from(g))
                && d < need
            {
                return Err(v.err(
                    &format!("teams[{ti}].goal"),
                    &format!(
                        "({}, {}) is {} obstacles[{k}] ({:.3} m from its boundary); the leader needs {need:.3} m of \
                         room (robot.radius + formation.margin): move the goal into the open",
                        g[0],
                        g[1],
                        if d < 0.0 { "inside" } else { "too close to" },
                        d.abs()
                    ),
                ));
            }
        }
        if self.teams.iter().any(|t| t.goal.is_some()) {
            let (min, max) = super::route::planning_area(self);
            let h = self.planner.resolution;
            let cells = super::planner::grid::ClearanceGrid::cells(min, max, h);
            if cells > super::planner::MAX_CELLS {
                return Err(v.err(
                    "planner.resolution",
                    &format!(
                        "the planning grid over {:.1} x {:.1} m at {h} m cells would have {cells:.3e} cells, more \
                         than {:e}: raise planner.resolution or give a smaller [map]",
                        max.x - min.x,
                        max.y - min.y,
                        super::planner::MAX_CELLS
                    ),
                ));
            }
        }
        Ok(())
    }

    /// What the safety layer can hold: the time step, the constant slip and the disturbance.
    fn check_safety_bounds(&self, v: &Validator<'_>) -> Result<(), ScenarioError> {
        let (r, pf, n) = (&self.robot, &self.potential, &self.noise);
        // What the safety layer can hold: a time step and a constant slip beyond these would let the speed
        // governor be overshot, and the validator says so instead of the run colliding.
        let radius_scale = self.plant.wheel_radius_scale;
        if self.dt > self.max_dt_turn() {
            let gain = self.plant_turn_gain();
            let plant = if gain > 1.0 {
                format!(
                    " (x plant.wheel_radius_scale / plant.wheel_separation_scale = {gain:.3}: the plant turns \
                     faster than commanded)"
                )
            } else {
                String::new()
            };
            return Err(v.err(
                "dt",
                &format!(
                    "dt = {} s is too coarse for robot.max_omega = {} rad/s{plant}: the speed governor brakes \
                     for what lies ahead, so the heading may turn at most {MAX_TURN_PER_STEP} rad a step, i.e. \
                     dt <= {:.4} s; lower dt or max_omega",
                    self.dt,
                    r.max_omega,
                    self.max_dt_turn()
                ),
            ));
        }
        if self.dt > self.max_dt() {
            let plant = if radius_scale > 1.0 {
                format!(" (x plant.wheel_radius_scale = {radius_scale}: the plant drives faster than commanded)")
            } else {
                String::new()
            };
            return Err(v.err(
                "dt",
                &format!(
                    "dt = {} s is too coarse for robot.max_v = {} m/s{plant} with potential.d0 = {} m: the speed \
                     governor holds only 2 max_v dt <= d0 - {GOVERNOR_STOP} m, i.e. dt <= {:.4} s; lower dt or \
                     max_v, or raise d0",
                    self.dt,
                    r.max_v,
                    pf.d0,
                    self.max_dt()
                ),
            ));
        }
        let disturbance = self.plant.disturbance_peak();
        if disturbance > self.max_disturbance() {
            return Err(v.err(
                "plant.disturbance_torque",
                &format!(
                    "|plant.disturbance_torque| + plant.disturbance_amplitude = {disturbance} N m is more than the \
                     safety layer holds with control.gamma_d = {}: at most {DISTURBANCE_HELD} + \
                     {DISTURBANCE_LEARNT} min(gamma_d, 1) = {} N m (the torque layer must learn it before the \
                     governor is overrun); lower the disturbance or raise gamma_d",
                    self.control.gamma_d,
                    self.max_disturbance()
                ),
            ));
        }
        if n.wheel_mean.abs() > self.max_wheel_mean() {
            let plant = if radius_scale < 1.0 {
                format!(" (x plant.wheel_radius_scale = {radius_scale}: the plant backs off slower than commanded)")
            } else {
                String::new()
            };
            return Err(v.err(
                "noise.wheel_mean",
                &format!(
                    "noise.wheel_mean = {} m/s is more slip than the speed governor holds against with robot.max_v \
                     = {} m/s{plant} and potential.d0 = {} m: at most {GOVERNOR_STOP} max_v / (4 (d0 - \
                     {GOVERNOR_STOP})) = {:.4} m/s; lower it, or raise max_v or lower d0",
                    n.wheel_mean,
                    r.max_v,
                    pf.d0,
                    self.max_wheel_mean()
                ),
            ));
        }
        Ok(())
    }

    /// Every `[[obstacles]]` entry: the vertex budget, each polygon simple, each disc's centre and
    /// radius, each motion's parameters.
    fn check_obstacles(&self, v: &Validator<'_>) -> Result<(), ScenarioError> {
        // Counted before any per-polygon check, so an oversized map is refused without the work.
        let vertices: usize = self
            .obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Polygon { points, .. } => points.len(),
                Obstacle::Circle { .. } => 0,
            })
            .sum();
        if vertices > MAX_VERTICES {
            return Err(v.err(
                "obstacles",
                &format!(
                    "{vertices} polygon vertices in all; at most {MAX_VERTICES} are supported: simplify the polygons"
                ),
            ));
        }
        for (oi, o) in self.obstacles.iter().enumerate() {
            let base = format!("obstacles[{oi}]");
            match o {
                Obstacle::Polygon { points, .. } => {
                    if points.len() < 3 {
                        return Err(v.err(
                            &format!("{base}.points"),
                            &format!("a polygon needs at least 3 vertices, got {}", points.len()),
                        ));
                    }
                    for p in points {
                        v.coord(&format!("{base}.points"), p[0])?;
                        v.coord(&format!("{base}.points"), p[1])?;
                    }
                    if let Some(msg) = super::polygon_check::polygon_defect(points) {
                        return Err(v.err(&format!("{base}.points"), &msg));
                    }
                }
                Obstacle::Circle { center, radius, .. } => {
                    v.coord(&format!("{base}.center"), center[0])?;
                    v.coord(&format!("{base}.center"), center[1])?;
                    v.range(&format!("{base}.radius"), *radius, Open(0.0), Closed(1e4))?;
                }
            }
            if let Some(m) = o.motion() {
                v.motion(&format!("{base}.motion"), m)?;
            }
        }
        Ok(())
    }

    /// The scene: teams and their paths, obstacles, and the robots' start poses.
    fn check_scene(&self, v: &Validator<'_>) -> Result<(), ScenarioError> {
        let r = &self.robot;
        if self.teams.is_empty() {
            return Err(v.err(
                "teams",
                "no team: add at least one [[teams]] with a leader, followers and a path",
            ));
        }
        let n_robots = self.robot_count();
        if n_robots > MAX_ROBOTS {
            return Err(v.err(
                "teams",
                &format!("{n_robots} robots; at most {MAX_ROBOTS} are supported: split the scenario into smaller ones"),
            ));
        }
        let mut starts: Vec<(String, [f64; 2])> = Vec::with_capacity(n_robots);
        for (ti, t) in self.teams.iter().enumerate() {
            let base = format!("teams[{ti}]");
            v.pose(&format!("{base}.leader"), t.leader)?;
            starts.push((format!("{base}.leader"), [t.leader[0], t.leader[1]]));
            if t.followers.is_empty() {
                return Err(v.err(
                    &format!("{base}.followers"),
                    "empty: a formation needs at least one follower",
                ));
            }
            for (k, fp) in t.followers.iter().enumerate() {
                let name = format!("{base}.followers[{k}]");
                v.pose(&name, *fp)?;
                starts.push((name, [fp[0], fp[1]]));
            }
            match (t.path.is_empty(), t.goal) {
                (true, None) => {
                    return Err(v.err(
                        &format!("{base}.path"),
                        "empty: give at least one point [x, y], or a `goal = [x, y]` for the leader to plan a path to",
                    ));
                }
                (false, Some(_)) => {
                    return Err(v.err(
                        &base,
                        "gives both `path` and `goal`: give `path` for the leader to follow, or `goal` for it to plan its own path to",
                    ));
                }
                _ => {}
            }
            if let Some(g) = t.goal {
                self.check_goal(v, &format!("{base}.goal"), g)?;
            }
            for (k, p) in t.path.iter().enumerate() {
                let name = format!("{base}.path[{k}]");
                v.coord(&name, p[0])?;
                v.coord(&name, p[1])?;
            }
        }
        self.check_obstacles(v)?;
        // Start poses: no robot inside or touching an obstacle, no two robots overlapping.
        let shapes = super::obstacle_set::ObstacleSet::with_map(&self.obstacles, self.map_image());
        self.check_goal_room(v, &shapes)?;
        for (name, p) in &starts {
            let pt = DVec2::new(p[0], p[1]);
            if let Some((idx, clearance)) = shapes.nearest(pt)
                && clearance < r.radius
            {
                let what = if shapes.is_map_cell(idx) {
                    let c = &shapes.shapes[idx];
                    format!(
                        "the map image's occupied cells ([{:.2}, {:.2}] to [{:.2}, {:.2}])",
                        c.min.x, c.min.y, c.max.x, c.max.y
                    )
                } else {
                    format!("obstacles[{idx}]")
                };
                return Err(v.err(
                    name,
                    &format!(
                        "robot starts {} {what} (centre {:.3} m from its boundary, body radius {} m); move it out",
                        if clearance < 0.0 { "inside" } else { "touching" },
                        clearance.abs(),
                        r.radius
                    ),
                ));
            }
        }
        check_no_overlap(v, &starts, r.radius)
    }
}

/// No two of the robots' start positions (`(field, [x, y])`) closer than two body radii.
fn check_no_overlap(v: &Validator<'_>, starts: &[(String, [f64; 2])], radius: f64) -> Result<(), ScenarioError> {
    let r = radius;
    if starts.len() <= 2000 {
        for i in 0..starts.len() {
            for j in i + 1..starts.len() {
                let d = ((starts[i].1[0] - starts[j].1[0]).powi(2) + (starts[i].1[1] - starts[j].1[1]).powi(2)).sqrt();
                if d < 2.0 * r {
                    return Err(v.err(
                        &starts[j].0,
                        &format!(
                            "robot overlaps {} at start ({d:.3} m apart, bodies need {:.3} m)",
                            starts[i].0,
                            2.0 * r
                        ),
                    ));
                }
            }
        }
    } else {
        let mut grid = super::spatial::Grid::new(2.0 * r);
        let pts: Vec<DVec2> = starts.iter().map(|s| DVec2::new(s.1[0], s.1[1])).collect();
        grid.rebuild(&pts);
        for (i, p) in pts.iter().enumerate() {
            let mut clash = None;
            grid.for_each_near(*p, 2.0 * r, |j| {
                if j != i && clash.is_none() && p.distance(pts[j]) < 2.0 * r {
                    clash = Some(j);
                }
            });
            if let Some(j) = clash {
                return Err(v.err(
                    &starts[i.max(j)].0,
                    &format!("robot overlaps {} at start", starts[i.min(j)].0),
                ));
            }
        }
    }
    Ok(())
}

/// `[map]`: the rectangle (both corners or neither), the image keys' ranges, and the image read.
fn check_map(m: &MapParams, v: &Validator<'_>) -> Result<(), ScenarioError> {
    match (m.min, m.max) {
        (Some(min), Some(max)) => {
            for (i, c) in min.iter().chain(max.iter()).enumerate() {
                v.coord(if i < 2 { "map.min" } else { "map.max" }, *c)?;
            }
            if min[0] >= max[0] || min[1] >= max[1] {
                return Err(v.err("map", "min must be below and left of max"));
            }
        }
        (None, None) => {}
        _ => return Err(v.err("map", "give both `min` and `max`, or neither")),
    }
    if let Some(r) = m.resolution {
        v.within("map.resolution", r, ranges::MAP_RESOLUTION)?;
    }
    for (key, t) in [
        ("map.occupied_thresh", m.occupied_thresh),
        ("map.free_thresh", m.free_thresh),
    ] {
        if let Some(t) = t {
            v.within(key, t, ranges::MAP_THRESH)?;
        }
    }
    if !m.has_image() {
        if let Some(key) = m.image_key_written() {
            return Err(v.err(
                &format!("map.{key}"),
                "an image key without `image` (or `yaml`): name the image",
            ));
        }
    } else if m.loaded.is_none() {
        return Err(v.err(
            if m.yaml.is_some() { "map.yaml" } else { "map.image" },
            "the image is not read: load the scenario with `Scenario::load` (or call `Scenario::load_map`)",
        ));
    }
    Ok(())
}

#[derive(Clone, Copy)]
enum Bound {
    Open(f64),
    Closed(f64),
}
use Bound::{Closed, Open};

struct Validator<'a> {
    source: &'a str,
}

impl Validator<'_> {
    fn err(&self, field: &str, message: &str) -> ScenarioError {
        ScenarioError::Invalid {
            source_name: self.source.to_owned(),
            field: field.to_owned(),
            message: message.to_owned(),
        }
    }

    fn finite(&self, field: &str, x: f64) -> Result<(), ScenarioError> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, &format!("{x} is not a finite number")))
        }
    }

    /// `x` within `range` ([`ranges`]), or the field named with its valid range.
    fn within(&self, field: &str, x: f64, range: FieldRange) -> Result<(), ScenarioError> {
        let hi = if range.open_high {
            Open(range.high)
        } else {
            Closed(range.high)
        };
        let lo = if range.open_low {
            Open(range.low)
        } else {
            Closed(range.low)
        };
        self.range(field, x, lo, hi)
    }

    fn range(&self, field: &str, x: f64, lo: Bound, hi: Bound) -> Result<(), ScenarioError> {
        self.finite(field, x)?;
        let ok_lo = match lo {
            Open(l) => x > l,
            Closed(l) => x >= l,
        };
        let ok_hi = match hi {
            Open(h) => x < h,
            Closed(h) => x <= h,
        };
        if ok_lo && ok_hi {
            return Ok(());
        }
        let (lb, l) = match lo {
            Open(l) => ('(', l),
            Closed(l) => ('[', l),
        };
        let (hb, h) = match hi {
            Open(h) => (')', h),
            Closed(h) => (']', h),
        };
        Err(self.err(field, &format!("{x} is out of range; valid range is {lb}{l}, {h}{hb}")))
    }

    /// A pose [x, y, theta]: the position within [`MAX_COORD`], the heading finite.
    fn pose(&self, field: &str, p: [f64; 3]) -> Result<(), ScenarioError> {
        self.coord(field, p[0])?;
        self.coord(field, p[1])?;
        self.range(field, p[2], Closed(-MAX_ANGLE), Closed(MAX_ANGLE))
    }

    /// An obstacle's motion: finite offsets within [`MAX_COORD`], speeds up to
    /// [`super::motion::MAX_SPEED`], a loop that goes somewhere and an oscillation with a period.
    fn motion(&self, field: &str, m: &super::motion::Motion) -> Result<(), ScenarioError> {
        use super::motion::{MAX_SPEED, Motion};
        match m {
            Motion::Velocity { velocity } => {
                for x in velocity {
                    self.range(&format!("{field}.velocity"), *x, Closed(-MAX_SPEED), Closed(MAX_SPEED))?;
                }
            }
            Motion::Loop { offsets, speed } => {
                if offsets.is_empty() || offsets.len() > 1000 {
                    return Err(self.err(
                        &format!("{field}.offsets"),
                        &format!(
                            "a loop needs 1 to 1000 corners after its start at [0, 0], got {}",
                            offsets.len()
                        ),
                    ));
                }
                for p in offsets {
                    self.coord(&format!("{field}.offsets"), p[0])?;
                    self.coord(&format!("{field}.offsets"), p[1])?;
                }
                if offsets.iter().all(|p| p[0] == 0.0 && p[1] == 0.0) {
                    return Err(self.err(
                        &format!("{field}.offsets"),
                        "every corner is [0, 0], the loop's start: give offsets that go somewhere",
                    ));
                }
                self.range(&format!("{field}.speed"), *speed, Open(0.0), Closed(MAX_SPEED))?;
            }
            Motion::Oscillate {
                amplitude,
                period,
                phase,
            } => {
                for x in amplitude {
                    self.coord(&format!("{field}.amplitude"), *x)?;
                }
                self.range(&format!("{field}.period"), *period, Closed(0.1), Closed(1e6))?;
                self.range(&format!("{field}.phase"), *phase, Closed(-MAX_ANGLE), Closed(MAX_ANGLE))?;
                if m.max_speed() > MAX_SPEED {
                    return Err(self.err(
                        field,
                        &format!(
                            "the swing reaches {:.3} m/s (2 pi |amplitude| / period); at most {MAX_SPEED} m/s is supported: lengthen the period",
                            m.max_speed()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A coordinate: within [`MAX_COORD`] of the origin, so that squared distances stay finite and
    /// exact enough for the geometry.
    fn coord(&self, field: &str, x: f64) -> Result<(), ScenarioError> {
        self.finite(field, x)?;
        if x.abs() <= MAX_COORD {
            Ok(())
        } else {
            Err(self.err(
                field,
                &format!(
                    "coordinate {x} is out of range: coordinates must lie within [-{MAX_COORD:e}, {MAX_COORD:e}] m"
                ),
            ))
        }
    }
}
