//! All obstacles of a map and the queries over them: the nearest, those within a range (with distance
//! probes that skip a query where an earlier one already decides it), containment, and the candidates a
//! ray may hit.
//!
//! A set of more than [`INDEXED_ABOVE`] obstacles answers its queries through a uniform grid over the
//! obstacles' boxes ([`ShapeIndex`]); smaller sets scan every obstacle in index order, skipping by
//! bounding box, which is faster for a few and is what every hand-written scenario uses.

use super::obstacles::{Closest, Obstacle, ObstacleShape};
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
}

impl Default for DistanceProbe {
    /// A probe that bounds nothing (the first query measures).
    fn default() -> Self {
        Self {
            at: DVec2::ZERO,
            distance: f64::NEG_INFINITY,
        }
    }
}

impl DistanceProbe {
    /// A lower bound on the signed distance from `p` to the nearest obstacle.
    pub fn bound(&self, p: DVec2) -> f64 {
        self.distance - p.distance(self.at)
    }

    /// Remembers `distance` (the exact nearest signed distance, infinite with no obstacles) at `p`.
    pub fn set(&mut self, p: DVec2, distance: f64) {
        *self = Self { at: p, distance };
    }

    /// Whether the signed distance from `p` is at most `range`, where this probe tells by more than
    /// `slack` either way; `None` where it cannot (or has measured nothing yet).
    fn within(&self, p: DVec2, range: f64, slack: f64) -> Option<bool> {
        if self.distance == f64::NEG_INFINITY {
            return None;
        }
        let moved = p.distance(self.at);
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

/// All obstacles of a map: the scenario's own (`[[obstacles]]`, first, in their order), then an image
/// map's rectangles.
#[derive(Clone, Default)]
pub struct ObstacleSet {
    pub shapes: Vec<ObstacleShape>,
    /// How many of `shapes` are the scenario's `[[obstacles]]`; the rest are the image map's.
    pub listed: usize,
    /// The grid over the shapes' boxes, for sets of more than [`INDEXED_ABOVE`].
    index: Option<ShapeIndex>,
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
                    ObstacleShape::new(&Obstacle::Polygon {
                        points: c.iter().map(|p| [p.x, p.y]).collect(),
                    })
                }
            }));
        }
        let index = (shapes.len() > INDEXED_ABOVE)
            .then(|| ShapeIndex::new(&shapes.iter().map(|s| (s.min, s.max)).collect::<Vec<_>>()));
        Self {
            shapes,
            listed: obstacles.len(),
            index,
        }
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
                index.for_each_in_box(lo, lo, hi, f);
            }
            None => (0..self.shapes.len()).for_each(&mut f),
        }
    }

    /// The obstacle nearest to `p`: (index, signed distance to its boundary).
    pub fn nearest(&self, p: DVec2) -> Option<(usize, f64)> {
        if let Some(index) = &self.index {
            return index.nearest(p, |i, best| {
                let s = &self.shapes[i];
                if s.box_distance(p) > best {
                    f64::INFINITY
                } else {
                    s.closest(p).signed_distance
                }
            });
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
        if probe.bound(p) > range {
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
                let beyond = index.for_each_in_box(p, p - range, p + range, |i| visit(i, &self.shapes[i]));
                lower = lower.min(beyond);
            }
            None => self.shapes.iter().enumerate().for_each(|(i, s)| visit(i, s)),
        }
        probe.set(p, lower);
    }

    /// Appends to `out` the indices (in order) of the obstacles whose boundary is within `range` of `p`:
    /// those [`Self::for_each_within`] visits. `probes` (of earlier calls, reset when the map changes)
    /// skip the query where nothing is within range, and each obstacle's own measurement where
    /// its last one decides it (see `probe_slack`).
    #[inline]
    pub fn indices_within(&self, probes: &mut WithinProbes, p: DVec2, range: f64, out: &mut Vec<usize>) {
        if probes.map.bound(p) > range {
            return;
        }
        if probes.each.len() != self.shapes.len() {
            probes.each = vec![DistanceProbe::default(); self.shapes.len()];
        }
        let slack = probe_slack(p);
        let mut lower = f64::INFINITY;
        let first = out.len();
        let each = &mut probes.each;
        let mut visit = |i: usize, s: &ObstacleShape| {
            let b = s.box_distance(p);
            if b > range {
                lower = lower.min(b);
                return;
            }
            let probe = &mut each[i];
            let inside = match probe.within(p, range, slack) {
                Some(inside) => {
                    lower = lower.min(probe.bound(p) - slack);
                    inside
                }
                None => {
                    let d = s.closest(p).signed_distance;
                    probe.set(p, d);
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
                let beyond = index.for_each_in_box(p, p - range, p + range, |i| visit(i, &self.shapes[i]));
                lower = lower.min(beyond);
                out[first..].sort_unstable();
            }
            None => self.shapes.iter().enumerate().for_each(|(i, s)| visit(i, s)),
        }
        probes.map.set(p, lower);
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
                index.for_each_in_box(p, p - range, p + range, |i| visit(i, &self.shapes[i]));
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
    fn probed_indices_within_match_the_plain_query() {
        let set = ObstacleSet::new(&[
            Obstacle::Polygon {
                points: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            },
            Obstacle::Circle {
                center: [3.0, 0.5],
                radius: 0.7,
            },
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
