//! Range sensing (`sensing.model`, docs/METHOD.md §4.6): what a robot knows of the obstacles.
//!
//! With `oracle` (the default, and what the paper's simulations assume) the sizing, the repulsion and
//! the governor query the obstacles' exact shapes. With `lidar` each robot carries a 2D scanner: every
//! `1 / rate` s it casts `beams` rays over its field of view from its true pose (parry2d ray casts
//! against the map, moving obstacles where they are then), adds Gaussian range noise, and keeps what
//! the beams hit as surfaces: runs of neighbouring hits joined into polylines, simplified
//! (Douglas-Peucker), one segment per edge. Those surfaces, in world coordinates, are all the
//! controllers see until the next scan: an obstacle no beam hits is not there for them, a moving one
//! is where the last scan saw it, without a velocity.
//!
//! Two hits of neighbouring beams are one surface where they lie closer than three beam spacings at
//! their range (a surface seen up to about 70 degrees off the beam) and closer than `join_max` (the
//! robot's radius): a gap wider than that between two surfaces stays open, and one narrower than a
//! robot could not be driven through anyway.

use super::World;
use super::obstacle_set::{DistanceProbe, ObstacleSet, WithinProbes};
use super::obstacles::ObstacleShape;
pub use super::schema::{LidarParams, SensingModel};
use glam::DVec2;
use rand::Rng;
use rand_distr::StandardNormal;
use std::f64::consts::{PI, TAU};

/// One scan: where it was taken, every beam's range (infinite where nothing returned) and the
/// surfaces the controllers use.
#[derive(Clone)]
pub struct Scan {
    pub time: f64,
    pub origin: DVec2,
    pub heading: f64,
    pub ranges: Vec<f64>,
    pub surfaces: ObstacleSet,
}

impl Scan {
    /// An empty scan (nothing seen yet).
    pub fn empty() -> Self {
        Self {
            time: f64::NEG_INFINITY,
            origin: DVec2::ZERO,
            heading: 0.0,
            ranges: Vec::new(),
            surfaces: ObstacleSet::default(),
        }
    }

    /// Scans `obstacles` from `origin` facing `heading`; `noise()` draws one standard normal number per
    /// return; neighbouring hits closer than `join_max` are one surface.
    pub fn take(
        obstacles: &ObstacleSet,
        (origin, heading, time): (DVec2, f64, f64),
        p: &LidarParams,
        join_max: f64,
        mut noise: impl FnMut() -> f64,
    ) -> Self {
        let reach = DVec2::splat(p.max_range);
        let mut candidates = Vec::new();
        obstacles.for_each_candidate(origin - reach, origin + reach, |i| {
            if obstacles.shapes[i].box_distance(origin) <= p.max_range {
                candidates.push(i);
            }
        });
        // The beams' directions turn by one spacing each: a rotation, not a sine and cosine per beam.
        let beams = p.beams as usize;
        let step = DVec2::from_angle(p.spacing());
        let first = heading + p.beam_angle(0);
        let mut dirs = Vec::with_capacity(beams);
        let mut dir = DVec2::from_angle(first);
        for _ in 0..beams {
            dirs.push(dir);
            dir = step.rotate(dir);
        }
        // Each obstacle is cast against only by the beams in the sector its box spans from the origin.
        let mut ranges = vec![f64::INFINITY; beams];
        for &i in &candidates {
            let shape = &obstacles.shapes[i];
            let mut cast = |k: usize| {
                let reach = ranges[k].min(p.max_range);
                if let Some(t) = shape.ray(origin, dirs[k], reach)
                    && t < ranges[k]
                {
                    ranges[k] = t;
                }
            };
            match box_sector(shape.min, shape.max, origin) {
                None => (0..beams).for_each(&mut cast),
                Some((lo, hi)) => {
                    let spacing = p.spacing();
                    // The sector's angles are taken once as they are and once a turn either way:
                    // the beams' angles from the first run over [0, fov) within one turn.
                    for shift in [-TAU, 0.0, TAU] {
                        let a = ((lo - first + shift) / spacing).ceil().max(0.0);
                        let b = ((hi - first + shift) / spacing).floor().min(beams as f64 - 1.0);
                        if a <= b {
                            (a as usize..=b as usize).for_each(&mut cast);
                        }
                    }
                }
            }
        }
        let mut points = Vec::with_capacity(beams);
        for (r, dir) in ranges.iter_mut().zip(&dirs) {
            if r.is_finite() {
                *r = (*r + p.noise * noise()).clamp(0.0, p.max_range);
                points.push(origin + *dir * *r);
            } else {
                points.push(DVec2::NAN);
            }
        }
        let surfaces = ObstacleSet::from_shapes(surfaces(&points, &ranges, p, join_max));
        Self {
            time,
            origin,
            heading,
            ranges,
            surfaces,
        }
    }

    /// Where each beam that returned hit, in beam order.
    pub fn hits<'a>(&'a self, p: &'a LidarParams) -> impl Iterator<Item = DVec2> + 'a {
        self.ranges
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_finite())
            .map(move |(k, r)| self.origin + DVec2::from_angle(self.heading + p.beam_angle(k)) * *r)
    }
}

impl World {
    /// The obstacles as robot `i` senses them: the map itself (`oracle`), or its last scan's surfaces
    /// (`lidar`).
    pub fn perceived(&self, i: usize) -> &ObstacleSet {
        perceived(&self.obstacles, &self.scans, i)
    }

    /// The scan stage: with `sensing.model = "lidar"`, every robot scans when a scan is due (every
    /// `1 / rate` s from t = 0), from its true pose, and what was measured against the last scan (the
    /// stations' views, the distance probes) is dropped. A model switched while the run goes on takes
    /// effect at once.
    pub(super) fn scan_if_due(&mut self) {
        let lidar = self.scenario.sensing.model == SensingModel::Lidar;
        if !lidar {
            if !self.scans.is_empty() {
                self.scans.clear();
                self.forget_sensing();
            }
            return;
        }
        if self.scans.len() != self.robots.len() {
            self.scans = vec![Scan::empty(); self.robots.len()];
            self.next_scan = self.time;
        }
        if self.time + 1e-9 < self.next_scan {
            return;
        }
        let p = &self.scenario.sensing.lidar;
        let join = self.scenario.robot.radius;
        let rng = &mut self.lidar_rng;
        for (scan, robot) in self.scans.iter_mut().zip(&self.robots) {
            let pose = robot.pose;
            *scan = Scan::take(&self.obstacles, (pose.pos(), pose.theta, self.time), p, join, || {
                rng.sample(StandardNormal)
            });
        }
        let period = 1.0 / p.rate;
        while self.next_scan <= self.time + 1e-9 {
            self.next_scan += period;
        }
        self.forget_sensing();
    }

    /// Drops what the sizing and the field measured against what the robots sensed.
    pub(super) fn forget_sensing(&mut self) {
        for t in &mut self.teams {
            t.forget_stations();
            t.sense_probe = WithinProbes::default();
        }
        for r in &mut self.robots {
            r.probe_field = DistanceProbe::default();
        }
    }
}

/// What robot `i` senses of `obstacles`: the map itself with no scans (`oracle`), else its scan's
/// surfaces (a free function, for callers that hold other fields of the World mutably).
pub fn perceived<'a>(obstacles: &'a ObstacleSet, scans: &'a [Scan], i: usize) -> &'a ObstacleSet {
    scans.get(i).map_or(obstacles, |s| &s.surfaces)
}

/// The angles (rad, `lo <= hi < lo + pi`) between which the box `min`-`max` lies as seen from `origin`,
/// widened by a little for rounding; `None` where `origin` is inside the box (every angle).
fn box_sector(min: DVec2, max: DVec2, origin: DVec2) -> Option<(f64, f64)> {
    if origin.cmpge(min).all() && origin.cmple(max).all() {
        return None;
    }
    let centre = (0.5 * (min + max) - origin).to_angle();
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for c in [min, DVec2::new(max.x, min.y), max, DVec2::new(min.x, max.y)] {
        let d = ((c - origin).to_angle() - centre + PI).rem_euclid(TAU) - PI;
        lo = lo.min(d);
        hi = hi.max(d);
    }
    Some((centre + lo - 1e-9, centre + hi + 1e-9))
}

/// The scan's surfaces from each beam's hit `points` (at `ranges`; infinite where none returned):
/// neighbouring hits joined into runs, each run simplified to within `tolerance` and cut into segments;
/// a hit with no neighbour is a segment of length zero.
fn surfaces(points: &[DVec2], ranges: &[f64], p: &LidarParams, join_max: f64) -> Vec<ObstacleShape> {
    let n = ranges.len();
    let spacing = p.spacing();
    let joined = |a: usize, b: usize| {
        ranges[a].is_finite() && ranges[b].is_finite() && {
            let limit = (3.0 * spacing * ranges[a].max(ranges[b])).min(join_max);
            points[a].distance_squared(points[b]) <= limit * limit
        }
    };
    // Start the walk where a run begins, so that a run across the wrap is not cut in two.
    let start = if p.wraps() && n > 1 {
        (0..n).find(|&k| !joined((k + n - 1) % n, k)).unwrap_or(0)
    } else {
        0
    };
    let tolerance = (3.0 * p.noise).max(0.01);
    let mut shapes = Vec::new();
    let mut run: Vec<DVec2> = Vec::new();
    let mut flush = |run: &mut Vec<DVec2>| {
        match run.len() {
            0 => {}
            1 => shapes.push(ObstacleShape::segment(run[0], run[0])),
            _ => {
                let kept = simplify(run, tolerance);
                shapes.extend(kept.windows(2).map(|w| ObstacleShape::segment(w[0], w[1])));
            }
        }
        run.clear();
    };
    for j in 0..n {
        let k = (start + j) % n;
        if !ranges[k].is_finite() {
            flush(&mut run);
            continue;
        }
        if j > 0 && !joined((k + n - 1) % n, k) {
            flush(&mut run);
        }
        run.push(points[k]);
    }
    flush(&mut run);
    shapes
}

/// Douglas-Peucker: the points of `run` a polyline keeps to stay within `tolerance` of all of them.
fn simplify(run: &[DVec2], tolerance: f64) -> Vec<DVec2> {
    let mut keep = vec![false; run.len()];
    keep[0] = true;
    keep[run.len() - 1] = true;
    let mut stack = vec![(0, run.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let seg = ObstacleShape::segment(run[a], run[b]);
        let (far, d) = (a + 1..b)
            .map(|k| (k, seg.closest(run[k]).signed_distance))
            .fold((a, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if d > tolerance {
            keep[far] = true;
            stack.push((a, far));
            stack.push((far, b));
        }
    }
    run.iter().zip(keep).filter(|(_, k)| *k).map(|(p, _)| *p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::obstacles::Obstacle;

    fn square_room() -> ObstacleSet {
        // A 4 m square room's walls, 0.2 m thick, around the origin.
        let wall = |x0: f64, y0: f64, x1: f64, y1: f64| Obstacle::polygon(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]);
        ObstacleSet::new(&[
            wall(-2.2, -2.2, 2.2, -2.0),
            wall(-2.2, 2.0, 2.2, 2.2),
            wall(-2.2, -2.0, -2.0, 2.0),
            wall(2.0, -2.0, 2.2, 2.0),
        ])
    }

    #[test]
    fn a_scan_of_a_room_sees_its_walls_as_a_few_segments() {
        let p = LidarParams {
            noise: 0.0,
            ..LidarParams::default()
        };
        let room = square_room();
        let scan = Scan::take(&room, (DVec2::new(0.3, -0.2), 0.4, 0.0), &p, 0.15, || 0.0);
        assert!(
            scan.ranges.iter().all(|r| r.is_finite()),
            "every beam hits a wall within 4 m"
        );
        for h in scan.hits(&p) {
            let d = room.nearest(h).expect("walls").1;
            assert!(d.abs() < 1e-4, "a hit lies on a wall: {h} is {d} m off");
        }
        let n = scan.surfaces.shapes.len();
        assert!((4..=12).contains(&n), "the four walls as a few segments, got {n}");
        // The surfaces stand where the walls are: the nearest is the east wall, 1.7 m away.
        let (_, d) = scan.surfaces.nearest(DVec2::new(0.3, -0.2)).expect("surfaces");
        assert!((d - 1.7).abs() < 0.01, "{d}");
    }

    #[test]
    fn what_no_beam_reaches_is_not_seen() {
        let p = LidarParams {
            max_range: 1.0,
            fov: std::f64::consts::PI,
            noise: 0.0,
            ..LidarParams::default()
        };
        // A disc 0.8 m ahead is seen; one 0.8 m behind (outside the field of view) and one 3 m ahead
        // (out of range) are not.
        let set = ObstacleSet::new(&[
            Obstacle::circle([0.8, 0.0], 0.2),
            Obstacle::circle([-0.8, 0.0], 0.2),
            Obstacle::circle([3.0, 1.0], 0.2),
        ]);
        let scan = Scan::take(&set, (DVec2::ZERO, 0.0, 0.0), &p, 0.15, || 0.0);
        assert!(scan.hits(&p).count() > 5);
        for h in scan.hits(&p) {
            assert!(
                h.distance(DVec2::new(0.8, 0.0)) < 0.2 + 1e-6,
                "{h} is on the disc ahead"
            );
        }
    }

    #[test]
    fn a_gap_wider_than_the_join_stays_open() {
        let p = LidarParams {
            noise: 0.0,
            ..LidarParams::default()
        };
        // Two boxes 0.5 m apart across the robot's way, 1.5 m ahead: a ray through the gap's middle
        // passes the scan's surfaces.
        let set = ObstacleSet::new(&[
            Obstacle::polygon(vec![[1.5, 0.25], [2.0, 0.25], [2.0, 2.0], [1.5, 2.0]]),
            Obstacle::polygon(vec![[1.5, -2.0], [2.0, -2.0], [2.0, -0.25], [1.5, -0.25]]),
        ]);
        let scan = Scan::take(&set, (DVec2::ZERO, 0.0, 0.0), &p, 0.15, || 0.0);
        let all: Vec<usize> = (0..scan.surfaces.shapes.len()).collect();
        assert_eq!(
            scan.surfaces.cast(&all, DVec2::ZERO, DVec2::X, 4.0),
            None,
            "the gap is open"
        );
        let up = DVec2::new(1.0, 0.3).normalize();
        assert!(
            scan.surfaces.cast(&all, DVec2::ZERO, up, 4.0).is_some(),
            "the wall is closed"
        );
    }
}
