//! Seeded random scenarios for robustness checks (issue 7): valid scenarios with obstacle fields,
//! start poses, leader paths, gains and noise within their documented ranges, 1 to 8 followers, and a
//! free corridor along the path at least as wide as the minimal formation (or the column). Used by
//! `tests/robustness.rs` and by `vrcsim safety` (the 1000-scenario collision check CI runs in release).

use super::formation;
use super::obstacles::ObstacleSet;
use super::scenario::{ControlLevel, Localization, Obstacle, Scenario, Switching, Team};
use super::{DVec2, StopReason, World};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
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
fn random_polygon(rng: &mut StdRng, c: DVec2, size: f64) -> Obstacle {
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
    Obstacle::Polygon { points }
}

/// A valid random scenario from `seed`: one team of 1 to 8 followers, a leader path of 2 to 4 segments
/// with turns up to 135 degrees, and an obstacle field that leaves a free corridor along the path at
/// least as wide as the minimal formation (or, in about a third of the scenarios, only the column),
/// with obstacles deliberately on its edges to make gaps.
pub fn random_scenario(seed: u64, spread: Spread) -> Scenario {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut s = Scenario::from_toml("", "generator").expect("the empty scenario parses");
    s.name = format!("random-{seed}");
    s.seed = rng.random();
    let wide = spread == Spread::Wide;
    let n = rng.random_range(1..=8usize);

    let r = &mut s.robot;
    r.radius = rng.random_range(0.08..0.2);
    r.max_v = rng.random_range(0.4..1.0);
    r.max_omega = rng.random_range(2.0..5.0);
    r.max_accel = rng.random_range(0.5..4.0);
    r.max_alpha = rng.random_range(3.0..20.0);
    let radius = r.radius;
    s.dt = rng.random_range(0.005..0.02);
    s.control.level = [ControlLevel::Kinematic, ControlLevel::Adaptive, ControlLevel::Dynamic][rng.random_range(0..3)];
    s.leader.speed = rng.random_range(0.15..0.45f64).min(0.6 * s.robot.max_v);

    let f = &mut s.formation;
    f.margin = rng.random_range(0.02..0.1);
    let a_floor = formation::a_no_overlap(n, radius, f.margin);
    f.a = a_floor + rng.random_range(0.1..1.0);
    f.a_min = rng.random_range(0.05..f.a);
    f.resize_rate = rng.random_range(0.2..1.0);
    f.restore_rate = rng.random_range(0.05..0.3);
    f.switching = Switching::ALL[rng.random_range(0..Switching::ALL.len())];
    f.column_fallback = rng.random_bool(0.85);
    let margin = f.margin;
    let a_floor = f.a_min.max(a_floor);

    let pf = &mut s.potential;
    let c = &mut s.control;
    let nz = &mut s.noise;
    nz.localization = Localization::ALL[rng.random_range(0..Localization::ALL.len())];
    if wide {
        pf.k_a = rng.random_range(0.0..100.0);
        pf.k_r = rng.random_range(0.0..10.0);
        pf.d0 = rng.random_range(0.01..10.0);
        pf.max_step = rng.random_range(0.01..10.0);
        c.k1 = rng.random_range(0.0..100.0);
        c.k2 = rng.random_range(0.0..1e4);
        c.k3 = rng.random_range(0.0..100.0);
        c.gamma1 = rng.random_range(0.0..1e4);
        c.gamma2 = rng.random_range(0.0..1e4);
        c.estimate_bound = rng.random_range(0.0..0.95);
        c.k_d = rng.random_range(0.0..100.0);
        c.gamma_p = rng.random_range(0.0..1.0);
        c.gamma3 = rng.random_range(0.0..100.0);
        c.gamma4 = rng.random_range(0.0..100.0);
        c.leakage = rng.random_range(0.0..100.0);
        nz.wheel_mean = rng.random_range(-0.05..0.05);
        nz.wheel_sigma = rng.random_range(0.0..0.1);
        s.plant.wheel_radius_scale = rng.random_range(0.5..2.0);
        s.plant.wheel_separation_scale = rng.random_range(0.5..2.0);
        s.plant.mass_scale = rng.random_range(0.1..10.0);
        s.plant.inertia_scale = rng.random_range(0.1..10.0);
        s.plant.disturbance_torque = rng.random_range(-1.0..1.0);
        s.plant.disturbance_amplitude = rng.random_range(0.0..1.0);
        s.plant.disturbance_frequency = rng.random_range(0.0..5.0);
    } else {
        pf.k_a = rng.random_range(0.7..1.5);
        pf.k_r = rng.random_range(0.001..0.005);
        pf.d0 = rng.random_range(0.2..0.5);
        c.k1 = rng.random_range(1.0..4.0);
        c.k2 = rng.random_range(20.0..80.0);
        c.k3 = rng.random_range(2.0..8.0);
        c.gamma1 = rng.random_range(0.0..40.0);
        c.gamma2 = rng.random_range(0.0..1.0);
        nz.wheel_sigma = rng.random_range(0.0..0.004);
        s.plant.wheel_radius_scale = rng.random_range(0.9..1.1);
        s.plant.wheel_separation_scale = rng.random_range(0.9..1.1);
        s.plant.mass_scale = rng.random_range(0.5..2.0);
        s.plant.inertia_scale = rng.random_range(0.5..2.0);
    }

    // The path: from the origin, 2 to 4 segments, turns of up to 135 degrees.
    let mut heading = rng.random_range(-PI..PI);
    let mut path = vec![DVec2::ZERO];
    for k in 0..rng.random_range(2..=4) {
        if k > 0 {
            heading += rng.random_range(-0.75 * PI..0.75 * PI);
        }
        let len = rng.random_range(2.0..4.0);
        let last = *path.last().expect("path starts with the origin");
        path.push(last + len * DVec2::from_angle(heading));
    }
    let leader_heading = (path[1] - path[0]).to_angle() + rng.random_range(-0.4..0.4);

    // Followers near their slots of the full-size formation, never overlapping.
    let start = path[0];
    let mut followers: Vec<[f64; 3]> = Vec::new();
    for k in 1..=n {
        let slot = formation::slot(start, leader_heading, s.formation.a, k, n);
        let p = loop {
            let jitter = DVec2::new(rng.random_range(-0.15..0.15), rng.random_range(-0.15..0.15));
            let p = slot + jitter;
            let clear = |q: DVec2| q.distance(p) >= 2.0 * radius + 0.02;
            if clear(start) && followers.iter().all(|f| clear(DVec2::new(f[0], f[1]))) {
                break p;
            }
        };
        followers.push([p.x, p.y, leader_heading + rng.random_range(-0.5..0.5)]);
    }
    let starts: Vec<DVec2> = std::iter::once(start)
        .chain(followers.iter().map(|f| DVec2::new(f[0], f[1])))
        .collect();

    // The corridor: the minimal formation's width (or only the column's) plus some slack.
    let (el, er) = formation::lateral_extent(n);
    let robot_width = 2.0 * (radius + margin);
    let minimal = a_floor * (el + er) + robot_width;
    let width = if s.formation.column_fallback && rng.random_bool(0.35) {
        robot_width * rng.random_range(1.25..2.0)
    } else {
        minimal * rng.random_range(1.05..1.6)
    };
    let half = width / 2.0;

    // Obstacles: some on the corridor's edges (gaps), the rest scattered; none inside the corridor,
    // none within reach of a start pose.
    let samples = sample_path(&path, 0.05);
    let (lo, hi) = samples.iter().fold(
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
            let i = rng.random_range(0..samples.len() - 1);
            let along = (samples[i + 1] - samples[i]).normalize_or(DVec2::X);
            let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            samples[i] + along.perp() * side * (half + size + rng.random_range(0.0..0.3))
        } else {
            DVec2::new(
                rng.random_range(lo.x - 3.0..hi.x + 3.0),
                rng.random_range(lo.y - 3.0..hi.y + 3.0),
            )
        };
        let o = if rng.random_bool(0.4) {
            Obstacle::Circle {
                center: [centre.x, centre.y],
                radius: size,
            }
        } else {
            random_polygon(&mut rng, centre, size)
        };
        let one = ObstacleSet::new(std::slice::from_ref(&o));
        let dist = |p: DVec2| one.nearest(p).map_or(f64::INFINITY, |(_, d)| d);
        let corridor_free = samples.iter().all(|p| dist(*p) >= half) && distance_to_path(&path, centre) > half;
        let starts_free = starts.iter().all(|p| dist(*p) >= radius + margin + 0.05);
        if corridor_free && starts_free {
            obstacles.push(o);
        }
    }

    let length: f64 = path.windows(2).map(|s| s[0].distance(s[1])).sum();
    s.duration = (length / s.leader.speed * 1.6 + 15.0).min(90.0);
    s.teams = vec![Team {
        name: String::new(),
        leader: [start.x, start.y, leader_heading],
        followers,
        path: path[1..].iter().map(|p| [p.x, p.y]).collect(),
    }];
    s.obstacles = obstacles;
    s.validate("generator")
        .unwrap_or_else(|e| panic!("seed {seed}: the generator made an invalid scenario: {e}"));
    s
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
}

impl SafetyTally {
    /// Runs `random_scenario(seed, Spread::Safe)` to its end for every seed in `seeds`.
    pub fn run(seeds: std::ops::Range<u64>) -> Self {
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
        };
        for seed in seeds {
            let mut w = World::new(random_scenario(seed, Spread::Safe)).expect("generated scenarios validate");
            w.run_to_end();
            let st = &w.stats;
            t.runs += 1;
            t.steps += w.steps;
            t.robots += w.robots.len();
            t.collisions_robot_robot += st.collisions_robot_robot;
            t.collisions_robot_obstacle += st.collisions_robot_obstacle;
            if st.collisions_robot_robot + st.collisions_robot_obstacle > 0 {
                t.colliding_seeds.push(seed);
            }
            t.min_separation = t.min_separation.min(st.min_separation);
            t.min_clearance = t.min_clearance.min(st.min_clearance);
            t.reached_goal += usize::from(w.elapsed().is_some());
            t.blocked += usize::from(matches!(w.stop, Some(StopReason::Blocked(_))));
            t.stalled += usize::from(matches!(w.stop, Some(StopReason::Stalled(_))));
            let short = w.elapsed().is_none();
            t.out_of_time += usize::from(short && matches!(w.stop, Some(StopReason::Duration(_))));
            t.silent += usize::from(short && w.stop.as_ref().and_then(StopReason::detail).is_none());
        }
        t
    }

    /// One line for a log: counts, collisions and closest approaches.
    pub fn report(&self) -> String {
        format!(
            "safety: {} scenarios ({} robots, {} steps): {} with a collision {:?}, {} robot-robot and {} \
             robot-obstacle collisions; closest approaches: robot-robot {:.4} m, robot-obstacle {:.4} m; \
             {} reached the goal, {} stopped blocked, {} stalled, {} ran out of time short of it, {} ended \
             short of it with no reason",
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
            self.silent
        )
    }

    /// No collision in any run, every closest approach positive, and every run that fell short of its
    /// goal saying why.
    pub fn is_safe(&self) -> bool {
        self.colliding_seeds.is_empty() && self.min_separation > 0.0 && self.min_clearance > 0.0 && self.silent == 0
    }
}
