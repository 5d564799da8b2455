//! All obstacles of a map and the queries over them: the nearest, those within a range (with distance
//! probes that skip a query where an earlier one already decides it), containment, and the candidates a
//! ray may hit.
//!
//! A set of more than [`INDEXED_ABOVE`] obstacles answers its queries through a uniform grid over the
//! obstacles' boxes ([`ShapeIndex`]); smaller sets scan every obstacle in index order, skipping by
//! bounding box, which is faster for a few and is what every hand-written scenario uses.
//!
//! Moving obstacles ([`Motion`]) are moved by [`ObstacleSet::set_time`]; the index holds only the
//! obstacles that stay put, and every query visits the moving ones besides. The distance probes stay
//! exact bounds: the distance to the union changes by at most the query point's move plus the farthest
//! any obstacle has moved since (`travel`, which only grows).

use super::obstacles::{Closest, Motion, Obstacle, ObstacleShape};
use super::occupancy::OccupancyMap;
use super::shape_index::ShapeIndex;
use glam::DVec2;

/// An exact distance to the nearest obstacle remembered where it was measured. The signed distance to a
/// union of obstacles changes by at most the distance moved (it is 1-Lipschitz), so the probe gives a
/// lower bound nearby for free and a query is needed only where that bound is too low to decide.
#[derive(Clone, Copy, Debug)]
pub struct DistanceProbe {
    at: DVec2,
    distance: f64,
    /// The set's `travel` when the probe was set.
    travel: f64,
}

impl Default for DistanceProbe {
    /// A probe that bounds nothing (the first query measures).
    fn default() -> Self {
        Self {
            at: DVec2::ZERO,
            distance: f64::NEG_INFINITY,
            travel: 0.0,
        }
    }
}

impl DistanceProbe {
    /// A lower bound on the signed distance from `p` to the nearest obstacle, the obstacles having
    /// moved `travel` ([`ObstacleSet::travel`]).
    pub fn bound(&self, p: DVec2, travel: f64) -> f64 {
        self.distance - p.distance(self.at) - (travel - self.travel)
    }

    /// Remembers `distance` (the exact nearest signed distance, infinite with no obstacles) at `p`, the
    /// obstacles having moved `travel`.
    pub fn set(&mut self, p: DVec2, distance: f64, travel: f64) {
        *self = Self {
            at: p,
            distance,
            travel,
        };
    }

    /// Whether the signed distance from `p` is at most `range`, where this probe tells by more than
    /// `slack` either way, the obstacle having moved at most `travel` in all; `None` where it cannot
    /// (or has measured nothing yet).
    fn within(&self, p: DVec2, range: f64, slack: f64, travel: f64) -> Option<bool> {
        if self.distance == f64::NEG_INFINITY {
            return None;
        }
        let moved = p.distance(self.at) + (travel - self.travel);
        if self.distance + moved + slack <= range {
            Some(true)
        } else if self.distance - moved - slack > range {
            Some(false)
        } else {
            None
        }
    }
}

/// The distances the shapes' queries compute are exact only to parry's f32 precision (about 1e-7 of the
/// coordinates), so they are 1-Lipschitz only up to that: a probe decides one obstacle's distance
/// against a range only by a margin far above it (1 mm, plus 1e-5 of the coordinates).
fn probe_slack(p: DVec2) -> f64 {
    1e-3 + 1e-5 * p.abs().max_element()
}

/// The probes of [`ObstacleSet::indices_within`]: one bounding the distance to the whole map and one per
/// obstacle, so that only the obstacles near the range's edge are measured again as the query point moves.
#[derive(Clone, Debug, Default)]
pub struct WithinProbes {
    map: DistanceProbe,
    each: Vec<DistanceProbe>,
}

/// Sets of more obstacles than this answer their queries through a [`ShapeIndex`].
pub const INDEXED_ABOVE: usize = 64;

/// One moving obstacle: which shape, how it moves, and where it is now.
#[derive(Clone, Debug)]
pub struct Mover {
    pub shape: usize,
    pub motion: Motion,
    /// Its offset from the shape as written, m, and its velocity, m/s, at the set's time.
    pub offset: DVec2,
    pub velocity: DVec2,
}

/// All obstacles of a map: the scenario's own (`[[obstacles]]`, first, in their order), then an image
/// map's rectangles.
#[derive(Clone, Default)]
pub struct ObstacleSet {
    pub shapes: Vec<ObstacleShape>,
    /// How many of `shapes` are the scenario's `[[obstacles]]`; the rest are the image map's.
    pub listed: usize,
    /// The moving obstacles (some of the `listed` ones), in shape order.
    pub movers: Vec<Mover>,
    /// Each listed shape's place in `movers`, for those that move.
    mover_of: Vec<Option<u32>>,
    /// The fastest any moving obstacle moves at the set's time, m/s.
    fastest: f64,
    /// An upper bound on how far any obstacle has moved since the set was made, summed over the steps
    /// of [`Self::set_time`], m.
    travel: f64,
    /// The grid over the boxes of the shapes that stay put (`fixed`), for sets of more than
    /// [`INDEXED_ABOVE`].
    index: Option<ShapeIndex>,
    /// The shapes the index holds, by its numbering (empty when every shape stays put: then the index
    /// numbers the shapes themselves).
    fixed: Vec<usize>,
}

impl ObstacleSet {
    pub fn new(obstacles: &[Obstacle]) -> Self {
        Self::with_map(obstacles, None)
    }

    /// The scenario's `obstacles` and, after them, the occupied rectangles of `map`.
    pub fn with_map(obstacles: &[Obstacle], map: Option<&OccupancyMap>) -> Self {
        let mut shapes: Vec<ObstacleShape> = obstacles.iter().map(ObstacleShape::new).collect();
        if let Some(map) = map {
            let aligned = map.axis_aligned();
            shapes.extend(map.rect_corners().map(|c| {
                if aligned {
                    ObstacleShape::rect(c[0], c[2])
                } else {
                    ObstacleShape::new(&Obstacle::polygon(c.iter().map(|p| [p.x, p.y]).collect()))
                }
            }));
        }
        let movers: Vec<Mover> = obstacles
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                o.motion().map(|m| Mover {
                    shape: i,
                    motion: m.clone(),
                    offset: DVec2::ZERO,
                    velocity: DVec2::ZERO,
                })
            })
            .collect();
        let fixed: Vec<usize> = if movers.is_empty() {
            Vec::new()
        } else {
            (0..shapes.len())
                .filter(|&i| obstacles.get(i).is_none_or(|o| o.motion().is_none()))
                .collect()
        };
        let index = (shapes.len() > INDEXED_ABOVE).then(|| {
            let boxes: Vec<(DVec2, DVec2)> = if movers.is_empty() {
                shapes.iter().map(|s| (s.min, s.max)).collect()
            } else {
                fixed.iter().map(|&i| (shapes[i].min, shapes[i].max)).collect()
            };
            ShapeIndex::new(&boxes)
        });
        let mut set = Self {
            shapes,
            listed: obstacles.len(),
            mover_of: {
                let mut of = vec![None; obstacles.len()];
                for (k, m) in movers.iter().enumerate() {
                    of[m.shape] = Some(k as u32);
                }
                of
            },
            movers,
            fastest: 0.0,
            travel: 0.0,
            index,
            fixed,
        };
        set.set_time(0.0);
        set.travel = 0.0;
        set
    }

    /// A set of shapes that stay put (a range scan's surfaces), all counted as listed.
    pub fn from_shapes(shapes: Vec<ObstacleShape>) -> Self {
        let index = (shapes.len() > INDEXED_ABOVE)
            .then(|| ShapeIndex::new(&shapes.iter().map(|s| (s.min, s.max)).collect::<Vec<_>>()));
        Self {
            listed: shapes.len(),
            shapes,
            index,
            ..Self::default()
        }
    }

    /// The first obstacle a ray from `origin` along the unit `dir` hits within `max`: (index, distance).
    /// `candidates` are the obstacles that may lie within `max` of `origin` ([`Self::for_each_candidate`]
    /// over that box, gathered once for many rays from one origin).
    pub fn cast(&self, candidates: &[usize], origin: DVec2, dir: DVec2, max: f64) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        let inv = DVec2::new(1.0 / dir.x, 1.0 / dir.y);
        for &i in candidates {
            let s = &self.shapes[i];
            let reach = best.map_or(max, |b| b.1);
            // Slab test against the bounding box first: most rays miss most boxes.
            let (t1, t2) = ((s.min - origin) * inv, (s.max - origin) * inv);
            let near = t1.min(t2).max_element();
            let far = t1.max(t2).min_element();
            if near > far || far < 0.0 || near > reach {
                continue;
            }
            if let Some(t) = s.ray(origin, dir, reach)
                && best.is_none_or(|b| t < b.1)
            {
                best = Some((i, t));
            }
        }
        best
    }

    /// The set as it stands now, every obstacle staying put where it is (what a plan round the
    /// moving obstacles' present places is made on).
    pub fn frozen(&self) -> Self {
        Self::from_shapes(self.shapes.clone())
    }

    /// Moves every moving obstacle to where its motion has it at time `t` (s).
    pub fn set_time(&mut self, t: f64) {
        let (mut step, mut fastest): (f64, f64) = (0.0, 0.0);
        for m in &mut self.movers {
            let (offset, velocity) = m.motion.at(t);
            let delta = offset - m.offset;
            self.shapes[m.shape].translate(delta);
            m.offset = offset;
            m.velocity = velocity;
            step = step.max(delta.length());
            fastest = fastest.max(velocity.length());
        }
        self.travel += step;
        self.fastest = fastest;
    }

    /// How far any obstacle has moved in all (an upper bound, see [`DistanceProbe`]), m.
    pub fn travel(&self) -> f64 {
        self.travel
    }

    /// Whether obstacle `i` moves.
    pub fn is_moving(&self, i: usize) -> bool {
        self.mover_of.get(i).is_some_and(Option::is_some)
    }

    /// The velocity of obstacle `i`, m/s (zero for one that stays put).
    pub fn velocity_of(&self, i: usize) -> DVec2 {
        match self.mover_of.get(i) {
            Some(Some(k)) => self.movers[*k as usize].velocity,
            _ => DVec2::ZERO,
        }
    }

    /// The fastest any obstacle moves now, m/s.
    pub fn fastest(&self) -> f64 {
        self.fastest
    }

    /// Calls `visit(i)` for the obstacles the index lists in the box `lo`-`hi` (numbered as shapes) and
    /// for every moving one; returns the index's lower bound on the distance from `p` to those it did
    /// not list.
    fn for_each_indexed(
        &self,
        index: &ShapeIndex,
        p: DVec2,
        lo: DVec2,
        hi: DVec2,
        mut visit: impl FnMut(usize),
    ) -> f64 {
        if self.fixed.is_empty() {
            return index.for_each_in_box(p, lo, hi, visit);
        }
        let beyond = index.for_each_in_box(p, lo, hi, |j| visit(self.fixed[j]));
        self.movers.iter().for_each(|m| visit(m.shape));
        beyond
    }

    /// Whether obstacle `i` is one of the image map's rectangles (not a `[[obstacles]]` entry).
    pub fn is_map_cell(&self, i: usize) -> bool {
        i >= self.listed
    }

    /// Calls `f(i)` for every obstacle that may lie in the box `lo`-`hi` (all of them without an
    /// index, in index order; with one, those its cells there list, in no set order).
    pub fn for_each_candidate(&self, lo: DVec2, hi: DVec2, mut f: impl FnMut(usize)) {
        match &self.index {
            Some(index) => {
                self.for_each_indexed(index, lo, lo, hi, f);
            }
            None => (0..self.shapes.len()).for_each(&mut f),
        }
    }

    /// The obstacle nearest to `p`: (index, signed distance to its boundary).
    pub fn nearest(&self, p: DVec2) -> Option<(usize, f64)> {
        if let Some(index) = &self.index {
            let distance = |i: usize, best: f64| {
                let s = &self.shapes[i];
                if s.box_distance(p) > best {
                    f64::INFINITY
                } else {
                    s.closest(p).signed_distance
                }
            };
            if self.fixed.is_empty() {
                return index.nearest(p, distance);
            }
            let mut best = index.nearest(p, |j, best| distance(self.fixed[j], best));
            for m in &self.movers {
                let d = distance(m.shape, best.map_or(f64::INFINITY, |b| b.1));
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((m.shape, d));
                }
            }
            return best;
        }
        let mut best: Option<(usize, f64)> = None;
        for (i, s) in self.shapes.iter().enumerate() {
            if let Some((_, d)) = best
                && s.box_distance(p) >= d
            {
                continue;
            }
            let d = s.closest(p).signed_distance;
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
        best
    }

    /// [`Self::for_each_within`], skipped outright where `probe` proves nothing is within `range`; a
    /// search moves the probe to `p` with a lower bound on the nearest distance found on the way (exact
    /// distances of the obstacles measured, bounding-box distances of the others).
    #[inline]
    pub fn for_each_within_probed(
        &self,
        probe: &mut DistanceProbe,
        p: DVec2,
        range: f64,
        mut f: impl FnMut(usize, Closest),
    ) {
        if probe.bound(p, self.travel) > range {
            return;
        }
        let mut lower = f64::INFINITY;
        let mut visit = |i: usize, s: &ObstacleShape| {
            let b = s.box_distance(p);
            if b > range {
                lower = lower.min(b);
                return;
            }
            let c = s.closest(p);
            lower = lower.min(c.signed_distance);
            if c.signed_distance <= range {
                f(i, c);
            }
        };
        match &self.index {
            Some(index) => {
                let beyond = self.for_each_indexed(index, p, p - range, p + range, |i| visit(i, &self.shapes[i]));
                lower = lower.min(beyond);
            }
            None => self.shapes.iter().enumerate().for_each(|(i, s)| visit(i, s)),
        }
        probe.set(p, lower, self.travel);
    }

    /// Appends to `out` the indices (in order) of the obstacles whose boundary is within `range` of `p`:
    /// those [`Self::for_each_within`] visits. `probes` (of earlier calls, reset when the map changes)
    /// skip the query where nothing is within range, and each obstacle's own measurement where
    /// its last one decides it (see `probe_slack`).
    #[inline]
    pub fn indices_within(&self, probes: &mut WithinProbes, p: DVec2, range: f64, out: &mut Vec<usize>) {
        if probes.map.bound(p, self.travel) > range {
            return;
        }
        if probes.each.len() != self.shapes.len() {
            probes.each = vec![DistanceProbe::default(); self.shapes.len()];
        }
        let slack = probe_slack(p);
        let mut lower = f64::INFINITY;
        let first = out.len();
        let each = &mut probes.each;
        let travel = self.travel;
        let mover_of = &self.mover_of;
        let mut visit = |i: usize, s: &ObstacleShape| {
            let b = s.box_distance(p);
            if b > range {
                lower = lower.min(b);
                return;
            }
            let probe = &mut each[i];
            // An obstacle that stays put has not moved, whatever the others did.
            let moved = if mover_of.get(i).is_some_and(Option::is_some) {
                travel
            } else {
                probe.travel
            };
            let inside = match probe.within(p, range, slack, moved) {
                Some(inside) => {
                    lower = lower.min(probe.bound(p, moved) - slack);
                    inside
                }
                None => {
                    let d = s.closest(p).signed_distance;
                    probe.set(p, d, travel);
                    lower = lower.min(d);
                    d <= range
                }
            };
            if inside {
                out.push(i);
            }
        };
        match &self.index {
            Some(index) => {
                let beyond = self.for_each_indexed(index, p, p - range, p + range, |i| visit(i, &self.shapes[i]));
                lower = lower.min(beyond);
                out[first..].sort_unstable();
            }
            None => self.shapes.iter().enumerate().for_each(|(i, s)| visit(i, s)),
        }
        probes.map.set(p, lower, self.travel);
    }

    /// Calls `f(index, closest)` for every obstacle whose boundary is within `range` of `p` (in index
    /// order for a set without an index).
    pub fn for_each_within(&self, p: DVec2, range: f64, mut f: impl FnMut(usize, Closest)) {
        let mut visit = |i: usize, s: &ObstacleShape| {
            if s.box_distance(p) > range {
                return;
            }
            let c = s.closest(p);
            if c.signed_distance <= range {
                f(i, c);
            }
        };
        match &self.index {
            Some(index) => {
                self.for_each_indexed(index, p, p - range, p + range, |i| visit(i, &self.shapes[i]));
            }
            None => self.shapes.iter().enumerate().for_each(|(i, s)| visit(i, s)),
        }
    }

    /// `p` moved straight out until it is `clear` from every obstacle's boundary where the nearest one
    /// is closer (unchanged elsewhere). One step from the nearest: where two obstacles are both within
    /// `clear`, the point may stay closer than that to the other.
    pub fn pushed_clear(&self, p: DVec2, clear: f64) -> DVec2 {
        let Some((k, d)) = self.nearest(p) else {
            return p;
        };
        if d >= clear {
            return p;
        }
        let c = self.shapes[k].closest(p);
        let out = (p - c.point).try_normalize().unwrap_or(DVec2::X);
        let out = if c.signed_distance < 0.0 { -out } else { out };
        c.point + out * clear
    }

    /// The point of obstacle `i` closest to `p`.
    pub fn closest_of(&self, i: usize, p: DVec2) -> Closest {
        self.shapes[i].closest(p)
    }

    /// Whether `p` is inside any obstacle.
    pub fn contains(&self, p: DVec2) -> bool {
        let mut inside = false;
        self.for_each_candidate(p, p, |i| {
            let s = &self.shapes[i];
            inside = inside || (s.box_distance(p) == 0.0 && s.contains(p));
        });
        inside
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_follow_the_moving_obstacles_and_probes_stay_bounds() {
        use crate::sim::motion::Motion;
        // Enough obstacles for the index, two of them moving across the others.
        let mut obstacles: Vec<Obstacle> = (0..80)
            .map(|k| Obstacle::circle([(k % 10) as f64 * 1.5, (k / 10) as f64 * 1.5], 0.3))
            .collect();
        obstacles.push(Obstacle::circle([0.7, 0.7], 0.2).with_motion(Some(Motion::Velocity { velocity: [0.4, 0.3] })));
        obstacles.push(
            Obstacle::polygon(vec![[5.0, 5.0], [5.6, 5.0], [5.6, 5.4]]).with_motion(Some(Motion::Oscillate {
                amplitude: [2.0, -1.0],
                period: 9.0,
                phase: 0.5,
            })),
        );
        let mut set = ObstacleSet::new(&obstacles);
        let (mut probes, mut probe) = (WithinProbes::default(), DistanceProbe::default());
        for k in 0..3000 {
            let t = k as f64 * 0.01;
            set.set_time(t);
            // The same obstacles, placed where they are now and standing still.
            let now: Vec<Obstacle> = obstacles
                .iter()
                .map(|o| {
                    let (offset, _) = o.motion().map_or((DVec2::ZERO, DVec2::ZERO), |m| m.at(t));
                    match o {
                        Obstacle::Circle { center, radius, .. } => {
                            Obstacle::circle([center[0] + offset.x, center[1] + offset.y], *radius)
                        }
                        Obstacle::Polygon { points, .. } => {
                            Obstacle::polygon(points.iter().map(|p| [p[0] + offset.x, p[1] + offset.y]).collect())
                        }
                    }
                })
                .collect();
            let fixed = ObstacleSet::new(&now);
            let p = DVec2::new(6.0 + 3.0 * (t * 0.7).sin(), 6.0 + 3.0 * (t * 0.4).cos());
            let (a, b) = (set.nearest(p).expect("obstacles"), fixed.nearest(p).expect("obstacles"));
            assert!(a.0 == b.0 && (a.1 - b.1).abs() < 1e-5, "at {t}: {a:?} against {b:?}");
            let (mut found, mut plain, mut probed) = (Vec::new(), Vec::new(), Vec::new());
            set.indices_within(&mut probes, p, 0.8, &mut found);
            fixed.for_each_within(p, 0.8, |i, _| plain.push(i));
            plain.sort_unstable();
            assert_eq!(found, plain, "at {t}");
            set.for_each_within_probed(&mut probe, p, 0.8, |i, _| probed.push(i));
            probed.sort_unstable();
            assert_eq!(probed, plain, "at {t}");
        }
    }

    #[test]
    fn probed_indices_within_match_the_plain_query() {
        let set = ObstacleSet::new(&[
            Obstacle::polygon(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
            Obstacle::circle([3.0, 0.5], 0.7),
        ]);
        let mut probes = WithinProbes::default();
        let mut found = Vec::new();
        // A walk past both obstacles, in and out of range of each, in small and large steps.
        for k in 0..2000 {
            let t = k as f64 * 0.003;
            let p =
                DVec2::new(-2.0 + t, 0.5 + 1.2 * (t * 1.7).sin()) + DVec2::splat(if k % 97 == 0 { 0.5 } else { 0.0 });
            found.clear();
            set.indices_within(&mut probes, p, 0.6, &mut found);
            let mut plain = Vec::new();
            set.for_each_within(p, 0.6, |i, _| plain.push(i));
            assert_eq!(found, plain, "at {p}");
        }
    }
}
