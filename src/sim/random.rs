//! Seeded random scenarios for robustness checks: valid scenarios with obstacle fields,
//! start poses, leader paths, gains and noise within their documented ranges, 1 to 8 followers, and a
//! free corridor along the path at least as wide as the minimal formation (or the column); about a
//! third of the teams give only their path's end as a `goal` and plan their own way. Used by
//! `tests/robustness.rs` and by `vrcsim safety` (the 2000-scenario collision and reach check CI runs in release).

use super::formation;
use super::obstacle_set::ObstacleSet;
use super::random_world;
use super::scenario::{ControlLevel, KinematicLaw, Localization, Obstacle, PlantParams, Scenario, Switching, Team};
use super::{DVec2, StopReason, World, method, planner, ranges, route};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use std::f64::consts::PI;

/// How wide the random choices range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spread {
    /// Gains, rates and noise over (nearly) their whole documented ranges: for the no-panic and
    /// finiteness properties, where a scenario may well fail to reach its goal.
    Wide,
    /// Gains near their defaults, small wheel slip: the scenarios the collision-free claim is about.
    Safe,
}

/// Distance from `p` to the polyline `path`.
fn distance_to_path(path: &[DVec2], p: DVec2) -> f64 {
    path.windows(2)
        .map(|s| {
            let (a, b) = (s[0], s[1]);
            let ab = b - a;
            let u = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            p.distance(a + ab * u)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Points every `step` metres along the polyline (both ends included).
fn sample_path(path: &[DVec2], step: f64) -> Vec<DVec2> {
    let mut out = vec![path[0]];
    for s in path.windows(2) {
        let n = (s[0].distance(s[1]) / step).ceil().max(1.0) as usize;
        out.extend((1..=n).map(|k| s[0].lerp(s[1], k as f64 / n as f64)));
    }
    out
}

/// A random star-shaped (hence simple) polygon around `c`, convex or not.
fn random_polygon(rng: &mut ChaCha12Rng, c: DVec2, size: f64) -> Obstacle {
    let n = rng.random_range(3..=7);
    // Vertices in angle order around the centre, kept apart so no two coincide.
    let angles: Vec<f64> = (0..n)
        .map(|k| (k as f64 + rng.random_range(0.1..0.9)) * 2.0 * PI / n as f64)
        .collect();
    let points = angles
        .iter()
        .map(|a| {
            let r = size * rng.random_range(0.5..1.0);
            [c.x + r * a.cos(), c.y + r * a.sin()]
        })
        .collect();
    Obstacle::polygon(points)
}

/// Time steps the generator draws, s, capped at the coarsest step the validator accepts for the drawn
/// robot ([`Scenario::max_dt`]); the constant wheel slip is capped the same way
/// ([`Scenario::max_wheel_mean`]).
const DT_RANGE: std::ops::Range<f64> = 0.005..0.05;

/// Mixed into the seed for the formation method's own random stream.
const METHOD_STREAM: u64 = 0x6d65_7468_6f64;

/// Mixed into the seed for the stream that picks the goal-only teams.
const GOAL_STREAM: u64 = 0x676f_616c;

/// The share of teams that give only their path's end as a `goal` and plan their own way there.
const GOAL_SHARE: f64 = 0.3;

/// How many times a team's path is drawn for a goal clear of the other teams' paths.
const PLACE_TRIES: usize = 200;

/// One team's leader path: from `origin`, 2 to 4 segments of 2 to 4 m, turns of up to 135 degrees.
fn random_path(rng: &mut ChaCha12Rng, origin: DVec2) -> Vec<DVec2> {
    let mut heading = rng.random_range(-PI..PI);
    let mut path = vec![origin];
    for k in 0..rng.random_range(2..=4) {
        if k > 0 {
            heading += rng.random_range(-0.75 * PI..0.75 * PI);
        }
        let len = rng.random_range(2.0..4.0);
        let last = *path.last().expect("path starts with its origin");
        path.push(last + len * DVec2::from_angle(heading));
    }
    path
}

/// A valid random scenario from `seed`: 1 to 3 teams of 1 to 8 followers each, every leader on a path of
/// 2 to 4 segments with turns up to 135 degrees, and an obstacle field that leaves a free corridor along
/// every path at least as wide as the minimal formation (or, in about a third of the scenarios, only the
/// column), with obstacles deliberately on its edges to make gaps. `Spread::Safe` draws the time step up
/// to 0.05 s, the leaders' speed up to `robot.max_v`, every plant scale over its whole range and
/// disturbance torques up to the validator's bound (most of them small); the paths of two teams may cross, but no team's
/// goal lies where its parked formation would block another's path.
pub fn random_scenario(seed: u64, spread: Spread) -> Scenario {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut s = Scenario::from_toml("", "generator").expect("the empty scenario parses");
    s.name = format!("random-{seed}");
    s.seed = rng.random();
    let wide = spread == Spread::Wide;
    let teams = rng.random_range(1..=3usize);
    let counts: Vec<usize> = (0..teams).map(|_| rng.random_range(1..=8usize)).collect();
    let n_max = *counts.iter().max().expect("at least one team");

    let r = &mut s.robot;
    r.radius = rng.random_range(0.08..0.2);
    r.max_v = rng.random_range(0.4..1.0);
    r.max_omega = rng.random_range(2.0..5.0);
    r.max_accel = rng.random_range(0.5..4.0);
    r.max_alpha = rng.random_range(3.0..20.0);
    let radius = r.radius;
    s.control.level = ControlLevel::ALL[rng.random_range(0..ControlLevel::ALL.len())];
    s.leader.speed = rng.random_range(0.15..s.robot.max_v);

    let f = &mut s.formation;
    f.margin = rng.random_range(0.02..0.1);
    let a_floor = formation::a_no_overlap(n_max, radius, f.margin);
    f.a = a_floor + rng.random_range(0.1..1.0);
    f.a_min = rng.random_range(0.05..f.a);
    f.resize_rate = rng.random_range(0.2..1.0);
    f.restore_rate = rng.random_range(0.05..0.3);
    f.switching = Switching::ALL[rng.random_range(0..Switching::ALL.len())];
    // The method from a stream of its own, so that every other draw is what it is for `vrc` alone.
    let methods = method::builtin();
    let mut method_rng = ChaCha12Rng::seed_from_u64(seed ^ METHOD_STREAM);
    f.method = methods[method_rng.random_range(0..methods.len())].name().to_owned();
    f.column_fallback = rng.random_bool(0.85);
    let margin = f.margin;
    let a_floor = f.a_min.max(a_floor);

    draw_gains(&mut s, &mut rng, wide);

    // The teams, each placed clear of those before it.
    let (el, er) = formation::lateral_extent(n_max);
    let (paths, starts, team_specs) = place_teams(&s, &mut rng, &counts, (el, er));

    // The corridors: the minimal formation's width (or only the column's) plus some slack.
    let robot_width = 2.0 * (radius + margin);
    let minimal = a_floor * (el + er) + robot_width;
    let width = if s.formation.column_fallback && rng.random_bool(0.35) {
        robot_width * rng.random_range(1.25..2.0)
    } else {
        minimal * rng.random_range(1.05..1.6)
    };
    let half = width / 2.0;

    // Obstacles: some on a corridor's edges (gaps), the rest scattered; none inside any corridor, none
    // within reach of a start pose.
    let samples: Vec<Vec<DVec2>> = paths.iter().map(|p| sample_path(p, 0.05)).collect();
    let (lo, hi) = samples.iter().flatten().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let mut obstacles = Vec::new();
    let wanted = rng.random_range(2..=24);
    let mut tries = 0;
    while obstacles.len() < wanted && tries < 400 {
        tries += 1;
        let size = rng.random_range(0.1..0.7);
        let centre = if rng.random_bool(0.5) {
            // On an edge: a path point, pushed sideways just past the corridor.
            let along_path = &samples[rng.random_range(0..samples.len())];
            let i = rng.random_range(0..along_path.len() - 1);
            let along = (along_path[i + 1] - along_path[i]).normalize_or(DVec2::X);
            let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            along_path[i] + along.perp() * side * (half + size + rng.random_range(0.0..0.3))
        } else {
            DVec2::new(
                rng.random_range(lo.x - 3.0..hi.x + 3.0),
                rng.random_range(lo.y - 3.0..hi.y + 3.0),
            )
        };
        let o = if rng.random_bool(0.4) {
            Obstacle::circle([centre.x, centre.y], size)
        } else {
            random_polygon(&mut rng, centre, size)
        };
        let one = ObstacleSet::new(std::slice::from_ref(&o));
        let dist = |p: DVec2| one.nearest(p).map_or(f64::INFINITY, |(_, d)| d);
        let corridor_free = samples.iter().flatten().all(|p| dist(*p) >= half)
            && paths.iter().all(|path| distance_to_path(path, centre) > half);
        let starts_free = starts.iter().all(|p| dist(*p) >= radius + margin + 0.05);
        if corridor_free && starts_free {
            obstacles.push(o);
        }
    }

    let length = paths
        .iter()
        .map(|p| p.windows(2).map(|s| s[0].distance(s[1])).sum::<f64>())
        .fold(0.0, f64::max);
    // Time to spare: a leader slows for its followers down to `min_speed_fraction`, and a run with no
    // progress ends as `stalled` after `stall_time` anyway.
    s.duration = length / s.leader.speed * 3.0 + 30.0;
    s.teams = team_specs;
    s.obstacles = obstacles;
    let along: Vec<DVec2> = samples.iter().flatten().copied().collect();
    random_world::add_movers(&mut s, seed, &along, &starts);
    if s.obstacles.iter().all(|o| o.motion().is_none()) {
        random_world::draw_sensing(&mut s, seed);
    }
    goal_only_teams(&mut s, seed);
    s.validate("generator")
        .unwrap_or_else(|e| panic!("seed {seed}: the generator made an invalid scenario: {e}"));
    s
}

/// Each team's path, and its followers near their slots of the full-size formation, never overlapping a
/// robot already placed (teams after the first start 4 to 8 m from the origin), `counts[t]` followers
/// in team t, `(el, er)` the widest formation's lateral extents: (the paths, every start position,
/// the teams).
fn place_teams(
    s: &Scenario,
    rng: &mut ChaCha12Rng,
    counts: &[usize],
    (el, er): (f64, f64),
) -> (Vec<Vec<DVec2>>, Vec<DVec2>, Vec<Team>) {
    let (radius, margin) = (s.robot.radius, s.formation.margin);
    let mut paths: Vec<Vec<DVec2>> = Vec::new();
    let keep = s.formation.a * (2.0 + el.max(er)) + 2.0 * radius + margin + s.potential.d0;
    let mut starts: Vec<DVec2> = Vec::new();
    let mut team_specs = Vec::new();
    for (t, &n) in counts.iter().enumerate() {
        let clear = |q: DVec2, p: DVec2| q.distance(p) >= 2.0 * radius + 0.02;
        let mut draws = 0;
        let (path, leader_heading, followers) = 'place: loop {
            draws += 1;
            let origin = if t == 0 {
                DVec2::ZERO
            } else {
                DVec2::from_angle(rng.random_range(-PI..PI)) * rng.random_range(4.0..8.0)
            };
            let path = random_path(rng, origin);
            // No team parks on another's way: each goal is clear of every other path by a parked
            // formation's reach (2 a behind its leader) plus a passing one's half width and d0. Where
            // that cannot be had (a `d0` of metres in the wide spread), it is given up after
            // `PLACE_TRIES` draws.
            let goal = *path.last().expect("a path has points");
            let parked_clear = |goal: DVec2, other: &[DVec2]| distance_to_path(other, goal) >= keep;
            if draws <= PLACE_TRIES
                && !paths
                    .iter()
                    .all(|o| parked_clear(goal, o) && parked_clear(*o.last().expect("points"), &path))
            {
                continue 'place;
            }
            let leader_heading = (path[1] - path[0]).to_angle() + rng.random_range(-0.4..0.4);
            let mut placed = vec![origin];
            let mut followers: Vec<[f64; 3]> = Vec::new();
            for k in 1..=n {
                let slot = formation::slot(origin, leader_heading, s.formation.a, k, n);
                let mut tries = 0;
                let p = loop {
                    tries += 1;
                    let jitter = DVec2::new(rng.random_range(-0.15..0.15), rng.random_range(-0.15..0.15));
                    let p = slot + jitter;
                    if placed.iter().chain(&starts).all(|&q| clear(q, p)) {
                        break Some(p);
                    }
                    if tries > 50 {
                        break None;
                    }
                };
                let Some(p) = p else { continue 'place };
                placed.push(p);
                followers.push([p.x, p.y, leader_heading + rng.random_range(-0.5..0.5)]);
            }
            if starts.iter().all(|&q| clear(q, origin)) {
                starts.extend(placed);
                break (path, leader_heading, followers);
            }
        };
        team_specs.push(Team {
            name: String::new(),
            leader: [path[0].x, path[0].y, leader_heading],
            followers,
            path: path[1..].iter().map(|p| [p.x, p.y]).collect(),
            goal: None,
        });
        paths.push(path);
    }
    (paths, starts, team_specs)
}

/// The potential field's, the controllers' and the noise's parameters, the plant's mismatch and the
/// time step: over the validator's whole ranges in the `wide` spread, over ranges that make sense for
/// the drawn robot otherwise.
fn draw_gains(s: &mut Scenario, rng: &mut ChaCha12Rng, wide: bool) {
    let pf = &mut s.potential;
    let c = &mut s.control;
    let nz = &mut s.noise;
    nz.localization = Localization::ALL[rng.random_range(0..Localization::ALL.len())];
    c.kinematic_law = KinematicLaw::ALL[rng.random_range(0..KinematicLaw::ALL.len())];
    if wide {
        pf.k_a = ranges::POTENTIAL_K_A.draw(rng);
        pf.k_r = ranges::POTENTIAL_K_R.draw(rng);
        pf.d0 = ranges::POTENTIAL_D0.draw(rng);
        pf.max_step = ranges::POTENTIAL_MAX_STEP.draw(rng);
        c.k1 = ranges::CONTROL_K1.draw(rng);
        c.k2 = ranges::CONTROL_K2.draw(rng);
        c.k3 = ranges::CONTROL_K3.draw(rng);
        c.gamma1 = ranges::CONTROL_GAMMA1.draw(rng);
        c.gamma2 = ranges::CONTROL_GAMMA2.draw(rng);
        c.estimate_bound = ranges::CONTROL_ESTIMATE_BOUND.draw(rng);
        c.k_d = ranges::CONTROL_K_D.draw(rng);
        c.gamma_p = ranges::CONTROL_GAMMA_P.draw(rng);
        c.gamma3 = ranges::CONTROL_GAMMA3.draw(rng);
        c.gamma4 = ranges::CONTROL_GAMMA4.draw(rng);
        c.gamma_d = ranges::CONTROL_GAMMA_D.draw(rng);
        c.motion_gain = ranges::CONTROL_MOTION_GAIN.draw(rng);
        c.leakage = ranges::CONTROL_LEAKAGE.draw(rng);
        nz.wheel_mean = rng.random_range(-0.05..0.05);
        nz.wheel_sigma = rng.random_range(0.0..0.1);
        s.plant.disturbance_torque = rng.random_range(-1.0..1.0);
        s.plant.disturbance_amplitude = rng.random_range(0.0..1.0);
    } else {
        pf.k_a = rng.random_range(0.7..1.5);
        pf.k_r = rng.random_range(0.001..0.005);
        pf.d0 = rng.random_range(0.2..0.5);
        c.k1 = rng.random_range(1.0..4.0);
        c.k2 = rng.random_range(20.0..80.0);
        c.k3 = rng.random_range(2.0..8.0);
        c.gamma1 = rng.random_range(0.0..40.0);
        c.gamma2 = rng.random_range(0.0..1.0);
        nz.wheel_mean = rng.random_range(-0.01..0.01);
        nz.wheel_sigma = rng.random_range(0.0..0.004);
        // Up to what the validator accepts (`Scenario::max_disturbance`), most of them small.
        let half = s.max_disturbance() / 2.0;
        s.plant.disturbance_torque = half * rng.random_range(-1.0..1.0) * rng.random_range(0.0..1.0f64).powi(2);
        s.plant.disturbance_amplitude = half * rng.random_range(0.0..1.0) * rng.random_range(0.0..1.0f64).powi(2);
    }
    // Within the bound in the wide spread too (its gamma_d may be small).
    let total = s.plant.disturbance_peak();
    if total > s.max_disturbance() {
        let shrink = s.max_disturbance() / total;
        s.plant.disturbance_torque *= shrink;
        s.plant.disturbance_amplitude *= shrink;
    }
    s.plant.wheel_radius_scale = rng.random_range(0.5..2.0);
    s.plant.wheel_separation_scale = rng.random_range(0.5..2.0);
    s.plant.mass_scale = rng.random_range(0.1..10.0);
    s.plant.inertia_scale = rng.random_range(0.1..10.0);
    s.plant.disturbance_frequency = rng.random_range(0.0..20.0);
    s.dt = rng.random_range(DT_RANGE).min(s.max_dt());
    s.noise.wheel_mean = s.noise.wheel_mean.clamp(-s.max_wheel_mean(), s.max_wheel_mean());
}

/// Turns about [`GOAL_SHARE`] of the teams (picked from a stream of their own, so every other draw is
/// what it is without them) into goal-only teams: their path's end becomes their `goal` and the
/// leader plans its way there (`sim::planner`). A team whose goal the planner cannot reach on the
/// drawn map (its corridor is a little narrower than a column with the grid's slack) keeps its path.
fn goal_only_teams(s: &mut Scenario, seed: u64) {
    let mut rng = ChaCha12Rng::seed_from_u64(seed ^ GOAL_STREAM);
    let obstacles = ObstacleSet::new(&s.obstacles);
    let picked: Vec<usize> = (0..s.teams.len()).filter(|_| rng.random_bool(GOAL_SHARE)).collect();
    for ti in picked {
        let t = &s.teams[ti];
        let goal = *t.path.last().expect("a drawn path has points");
        let start = DVec2::new(t.leader[0], t.leader[1]);
        let mut planned = s.clone();
        planned.teams[ti].path.clear();
        planned.teams[ti].goal = Some(goal);
        let req = route::request(&planned, t.followers.len(), start, DVec2::from(goal));
        if planner::plan(&obstacles, &req).is_ok() {
            *s = planned;
        }
    }
}

/// `part / whole`, 1 when `whole` is 0.
fn ratio(part: usize, whole: usize) -> f64 {
    if whole == 0 { 1.0 } else { part as f64 / whole as f64 }
}

/// Collisions and closest approaches over a run of random scenarios.
#[derive(Clone, Debug, PartialEq)]
pub struct SafetyTally {
    pub runs: usize,
    pub robots: usize,
    pub steps: u64,
    /// Seeds whose run had at least one collision.
    pub colliding_seeds: Vec<u64>,
    pub collisions_robot_robot: usize,
    pub collisions_robot_obstacle: usize,
    /// Smallest surface-to-surface distance between two robots over all runs, m.
    pub min_separation: f64,
    /// Smallest distance from a robot's body to an obstacle over all runs, m.
    pub min_clearance: f64,
    pub reached_goal: usize,
    pub blocked: usize,
    /// Runs that stopped with no progress for `leader.stall_time` (`stop_reason = "stalled"`).
    pub stalled: usize,
    /// Runs whose duration ran out short of the goal (each says why in its `stop_detail`).
    pub out_of_time: usize,
    /// Runs that ended short of the goal with no reason given: always 0 (the check CI makes).
    pub silent: usize,
    /// Every run that ended short of its goal: its seed, `stop_reason` and `stop_detail`.
    pub short_runs: Vec<(u64, &'static str, String)>,
    /// Runs whose robots know their true position (`ground_truth` or `fused` localisation), and how many
    /// of them reached the goal: the reach target is measured on these, since dead reckoning on a plant
    /// whose wheels are off nominal cannot know where the goal is (those runs name their drift).
    pub located: usize,
    pub located_reached: usize,
    /// Per formation method, in the registry's order: (method, runs, reached, located, located_reached).
    pub by_method: Vec<MethodTally>,
    /// The runs with moving obstacles, and those sensing by lidar.
    pub moving: WorldTally,
    pub lidar: WorldTally,
}

/// The runs of a [`SafetyTally`] in one kind of world: how many, with a collision, reaching the goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WorldTally {
    pub runs: usize,
    pub colliding: usize,
    pub reached: usize,
}

impl WorldTally {
    fn add(&mut self, colliding: bool, reached: bool) {
        self.runs += 1;
        self.colliding += usize::from(colliding);
        self.reached += usize::from(reached);
    }
}

/// One formation method's share of a [`SafetyTally`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MethodTally {
    pub method: String,
    pub runs: usize,
    pub reached: usize,
    pub located: usize,
    pub located_reached: usize,
}

/// Which plant a safety run gives its robots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantDraw {
    /// The generator's draw: every scale over its range, disturbances up to the validator's bound.
    Drawn,
    /// The nominal plant ([`PlantParams::NOMINAL`]), every other axis as drawn: the maps, teams and
    /// speeds alone, as dead reckoning can follow them.
    Nominal,
}

impl PlantDraw {
    /// `random_scenario(seed, Spread::Safe)` with this plant.
    pub fn scenario(self, seed: u64) -> Scenario {
        let mut s = random_scenario(seed, Spread::Safe);
        if self == Self::Nominal {
            s.plant = PlantParams::NOMINAL;
        }
        s
    }
}

impl SafetyTally {
    /// Runs `random_scenario(seed, Spread::Safe)` to its end for every seed in `seeds`, on the drawn
    /// plant or the nominal one, with the drawn formation method or, given one, `method` (a name of
    /// [`method::all`]) in every run.
    pub fn run(seeds: std::ops::Range<u64>, plant: PlantDraw, method: Option<&str>) -> Self {
        let mut t = Self {
            runs: 0,
            robots: 0,
            steps: 0,
            colliding_seeds: Vec::new(),
            collisions_robot_robot: 0,
            collisions_robot_obstacle: 0,
            min_separation: f64::INFINITY,
            min_clearance: f64::INFINITY,
            reached_goal: 0,
            blocked: 0,
            stalled: 0,
            out_of_time: 0,
            silent: 0,
            short_runs: Vec::new(),
            located: 0,
            located_reached: 0,
            by_method: method::all()
                .iter()
                .map(|m| MethodTally {
                    method: m.name().to_owned(),
                    runs: 0,
                    reached: 0,
                    located: 0,
                    located_reached: 0,
                })
                .collect(),
            moving: WorldTally::default(),
            lidar: WorldTally::default(),
        };
        for seed in seeds {
            let mut scenario = plant.scenario(seed);
            if let Some(m) = method {
                m.clone_into(&mut scenario.formation.method);
            }
            let of_method = t.by_method.iter().position(|m| m.method == scenario.formation.method);
            let located = scenario.noise.localization != Localization::Odometry;
            let moving = scenario.obstacles.iter().any(|o| o.motion().is_some());
            let lidar = scenario.sensing.model == super::scenario::SensingModel::Lidar;
            let mut w = World::new(scenario).expect("generated scenarios validate");
            w.run_to_end();
            let st = &w.stats;
            t.runs += 1;
            t.steps += w.steps;
            t.robots += w.robots.len();
            t.collisions_robot_robot += st.collisions_robot_robot;
            t.collisions_robot_obstacle += st.collisions_robot_obstacle;
            let colliding = st.collisions_robot_robot + st.collisions_robot_obstacle > 0;
            if colliding {
                t.colliding_seeds.push(seed);
            }
            t.min_separation = t.min_separation.min(st.min_separation);
            t.min_clearance = t.min_clearance.min(st.min_clearance);
            let reached = w.elapsed().is_some();
            if moving {
                t.moving.add(colliding, reached);
            }
            if lidar {
                t.lidar.add(colliding, reached);
            }
            t.reached_goal += usize::from(reached);
            t.located += usize::from(located);
            t.located_reached += usize::from(located && reached);
            if let Some(m) = of_method.map(|k| &mut t.by_method[k]) {
                m.runs += 1;
                m.reached += usize::from(reached);
                m.located += usize::from(located);
                m.located_reached += usize::from(located && reached);
            }
            t.blocked += usize::from(matches!(w.stop, Some(StopReason::Blocked(_))));
            t.stalled += usize::from(matches!(w.stop, Some(StopReason::Stalled(_))));
            let short = !reached;
            t.out_of_time += usize::from(short && matches!(w.stop, Some(StopReason::Duration(_))));
            t.silent += usize::from(short && w.stop.as_ref().and_then(StopReason::detail).is_none());
            if short {
                let code = w.stop.as_ref().map_or("none", StopReason::code);
                let detail = w.stop.as_ref().and_then(StopReason::detail).unwrap_or("").to_owned();
                t.short_runs.push((seed, code, detail));
            }
        }
        t
    }

    /// One line for a log: the runs with moving obstacles and those with lidar sensing.
    pub fn world_report(&self) -> String {
        let part = |name: &str, w: &WorldTally| {
            format!(
                "{} with {name} ({} with a collision, {} reached the goal)",
                w.runs, w.colliding, w.reached
            )
        };
        format!(
            "{}; {}",
            part("moving obstacles", &self.moving),
            part("lidar sensing", &self.lidar)
        )
    }

    /// One line for a log: counts, collisions and closest approaches.
    pub fn report(&self) -> String {
        format!(
            "safety: {} scenarios ({} robots, {} steps): {} with a collision {:?}, {} robot-robot and {} \
             robot-obstacle collisions; closest approaches: robot-robot {:.4} m, robot-obstacle {:.4} m; \
             {} reached the goal, {} stopped blocked, {} stalled, {} ran out of time short of it, {} ended \
             short of it with no reason; of the {} that know their position (ground_truth or fused), {} \
             ({:.1} %) reached the goal; of the {} on odometry, {} ({:.1} %)",
            self.runs,
            self.robots,
            self.steps,
            self.colliding_seeds.len(),
            self.colliding_seeds,
            self.collisions_robot_robot,
            self.collisions_robot_obstacle,
            self.min_separation,
            self.min_clearance,
            self.reached_goal,
            self.blocked,
            self.stalled,
            self.out_of_time,
            self.silent,
            self.located,
            self.located_reached,
            100.0 * self.located_reach(),
            self.runs - self.located,
            self.reached_goal - self.located_reached,
            100.0 * ratio(self.reached_goal - self.located_reached, self.runs - self.located),
        )
    }

    /// Per method that ran: its runs, and the share of its located runs that reached the goal.
    pub fn method_report(&self) -> String {
        self.by_method
            .iter()
            .filter(|m| m.runs > 0)
            .map(|m| {
                format!(
                    "{}: {} runs, {} reached; {} of {} located ({:.1} %)",
                    m.method,
                    m.runs,
                    m.reached,
                    m.located_reached,
                    m.located,
                    100.0 * ratio(m.located_reached, m.located)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// The share of the runs that know their position which reached the goal (1 when there are none).
    pub fn located_reach(&self) -> f64 {
        ratio(self.located_reached, self.located)
    }

    /// No collision in any run, every closest approach positive, and every run that fell short of its
    /// goal saying why.
    pub fn is_safe(&self) -> bool {
        self.colliding_seeds.is_empty() && self.min_separation > 0.0 && self.min_clearance > 0.0 && self.silent == 0
    }
}
