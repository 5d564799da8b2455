//! The leader's path (docs/METHOD.md §10): a polyline with a carrot point moving along it at the leader's speed,
//! never more than `lookahead` ahead of the leader's projection on the path.

use glam::DVec2;

/// The angle between two samples of an arc [`Path::rounded`] puts at a corner, degrees.
pub const ARC_STEP_DEG: f64 = 3.0;
/// An arc of [`Path::rounded`] leaves each segment beside its corner at most this many radii from the
/// corner: past about 150 deg an arc of the full radius would cut a long way short of the corner
/// (`radius tan(turn / 2)`), so a sharper turn takes a tighter arc.
pub const ARC_CUT_RADII: f64 = 4.0;

/// A polyline parametrised by arc length.
#[derive(Clone, Debug)]
pub struct Path {
    pub points: Vec<DVec2>,
    /// Cumulative arc length at each point, m.
    cumulative: Vec<f64>,
    /// Per segment `i`: its start `points[i]`, `points[i + 1] - points[i]`, its squared length, its unit
    /// direction and the arc lengths at its ends (what [`Self::project`] and [`Self::tangent_at`] compute
    /// from the points and `cumulative`, computed once).
    segments: Vec<Segment>,
    /// Per point: the radius of the arc it lies on, m, where [`Self::rounded`] put it on one (0 for a
    /// sharp corner and the ends).
    radius: Vec<f64>,
    /// The least of those radii above 0, m; infinite on a path without arcs.
    least_radius: f64,
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    a: DVec2,
    ab: DVec2,
    length_squared: f64,
    tangent: Option<DVec2>,
    /// The signed angle an arc of [`Path::rounded`] turns through along this segment, its chord (0 for
    /// a straight segment): the tangent along it turns evenly by as much, centred on the chord's.
    bend: f64,
    c0: f64,
    c1: f64,
}

impl Segment {
    /// The tangent at fraction `u` along the segment: its direction, turned by its bend about the
    /// chord's middle.
    #[inline]
    fn tangent_at(&self, u: f64) -> Option<DVec2> {
        let t = self.tangent?;
        Some(if self.bend == 0.0 {
            t
        } else {
            DVec2::from_angle(self.bend * (u - 0.5)).rotate(t)
        })
    }

    /// The fraction along the segment, within `lo..=hi`, of its point nearest `p`, and that point.
    #[inline]
    fn nearest(&self, p: DVec2, lo: f64, hi: f64) -> (f64, DVec2) {
        let t = ((p - self.a).dot(self.ab) / self.length_squared).clamp(lo, hi);
        (t, self.a + self.ab * t)
    }
}

/// The arc [`Path::rounded`] puts at one corner of a sharp path: a circle of radius `r` about
/// `centre`, from the angle `start_angle` turning by `bend` per sample, `steps` samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerArc {
    pub centre: DVec2,
    pub r: f64,
    start_angle: f64,
    bend: f64,
    steps: usize,
}

impl CornerArc {
    /// The arc of `radius` at corner `i` of the sharp path through `pts` (`1..pts.len() - 1`), within
    /// the room the corner has; `None` where the corner stays sharp (no turn, or no room).
    pub fn at(pts: &[DVec2], i: usize, radius: f64) -> Option<Self> {
        let last = pts.len() - 1;
        let (a, b, c) = (pts[i - 1], pts[i], pts[i + 1]);
        let (d_in, d_out) = ((b - a).normalize(), (c - b).normalize());
        let turn = d_in.angle_to(d_out);
        let half_tan = (turn.abs() * 0.5).tan();
        if turn.abs() < 1e-6 {
            return None;
        }
        let share = |end: bool| if end { 1.0 } else { 0.5 };
        let room = (a.distance(b) * share(i == 1)).min(b.distance(c) * share(i + 1 == last));
        let t = (radius * half_tan).min(room).min(ARC_CUT_RADII * radius);
        let r = t / half_tan;
        if r < 1e-6 {
            return None;
        }
        let from = b - d_in * t;
        let centre = from + d_in.perp() * turn.signum() * r;
        let steps = (turn.abs() / ARC_STEP_DEG.to_radians()).ceil().max(1.0) as usize;
        Some(Self {
            centre,
            r,
            start_angle: (from - centre).to_angle(),
            bend: turn / steps as f64,
            steps,
        })
    }

    /// The arc's sample points, first to last, each with the arc's radius and the bend of the chord
    /// from it to the next (0 after the last).
    pub fn samples(&self) -> impl Iterator<Item = (DVec2, f64, f64)> + '_ {
        (0..=self.steps).map(|k| {
            let angle = self.start_angle + self.bend * k as f64;
            (
                self.centre + DVec2::from_angle(angle) * self.r,
                self.r,
                if k < self.steps { self.bend } else { 0.0 },
            )
        })
    }
}

impl Path {
    /// The path from `start` through `points` (a first point equal to `start` is not repeated), its
    /// corners sharp.
    pub fn new(start: DVec2, points: &[[f64; 2]]) -> Self {
        let pts = std::iter::once(start).chain(points.iter().map(|p| DVec2::new(p[0], p[1])));
        Self::through(pts.map(|p| (p, 0.0, 0.0)))
    }

    /// The path from `start` through `points` with every corner rounded into a circular arc of
    /// `radius`, sampled every [`ARC_STEP_DEG`] degrees. An arc takes at most half of each segment
    /// beside its corner, or all of the path's first or last segment, so two arcs never overlap, and
    /// at most [`ARC_CUT_RADII`] radii of either; where that is less than the arc needs, its radius is
    /// less. A radius of 0 keeps the corners sharp, and so does a path that doubles back on itself.
    pub fn rounded(start: DVec2, points: &[[f64; 2]], radius: f64) -> Self {
        if radius <= 0.0 {
            return Self::new(start, points);
        }
        Self::rounded_each(start, points, |_| radius)
    }

    /// [`Self::rounded`] with a radius of its own at each corner: `radius(i)` for the corner at point
    /// `i` of the sharp path from `start` (`1..` its last point; the planner rounds a corner less where
    /// a full arc would cut into a narrower passage than the corner's).
    pub fn rounded_each(start: DVec2, points: &[[f64; 2]], radius: impl Fn(usize) -> f64) -> Self {
        let sharp = Self::new(start, points);
        let pts = &sharp.points;
        if pts.len() < 3 {
            return sharp;
        }
        let last = pts.len() - 1;
        let mut out = vec![(pts[0], 0.0, 0.0)];
        for i in 1..last {
            match CornerArc::at(pts, i, radius(i)) {
                Some(arc) => out.extend(arc.samples()),
                None => out.push((pts[i], 0.0, 0.0)),
            }
        }
        out.push((pts[last], 0.0, 0.0));
        Self::through(out)
    }

    /// The path through `points`, each with the radius of the arc it lies on and the bend of the
    /// segment from it to the next; a point within 1e-9 m of the one before is dropped (the two
    /// merged: the larger radius, the later bend).
    fn through(points: impl IntoIterator<Item = (DVec2, f64, f64)>) -> Self {
        let mut pts: Vec<DVec2> = Vec::new();
        let mut radius = Vec::new();
        let mut bends = Vec::new();
        for (p, r, bend) in points {
            match pts.last() {
                Some(q) if q.distance(p) <= 1e-9 => {
                    let held = radius.last_mut().expect("radius is as long as pts");
                    *held = f64::max(*held, r);
                    *bends.last_mut().expect("bends is as long as pts") = bend;
                }
                _ => {
                    pts.push(p);
                    radius.push(r);
                    bends.push(bend);
                }
            }
        }
        let mut cumulative = Vec::with_capacity(pts.len());
        let mut s = 0.0;
        cumulative.push(0.0);
        for w in pts.windows(2) {
            s += w[0].distance(w[1]);
            cumulative.push(s);
        }
        let segments = pts
            .windows(2)
            .zip(cumulative.windows(2))
            .zip(&bends)
            .map(|((w, c), &bend)| {
                let ab = w[1] - w[0];
                Segment {
                    a: w[0],
                    ab,
                    length_squared: ab.length_squared(),
                    tangent: ab.try_normalize(),
                    bend,
                    c0: c[0],
                    c1: c[1],
                }
            })
            .collect();
        let least_radius = radius
            .iter()
            .copied()
            .filter(|&r| r > 0.0)
            .fold(f64::INFINITY, f64::min);
        Self {
            points: pts,
            cumulative,
            segments,
            radius,
            least_radius,
        }
    }

    /// The least radius of the path's arcs, m: infinite where every corner is sharp.
    pub fn least_arc_radius(&self) -> f64 {
        self.least_radius
    }

    pub fn length(&self) -> f64 {
        *self.cumulative.last().expect("a path has at least one point")
    }

    pub fn end(&self) -> DVec2 {
        *self.points.last().expect("a path has at least one point")
    }

    fn segment_at(&self, s: f64) -> usize {
        let i = self.cumulative.partition_point(|&c| c <= s);
        i.clamp(1, self.points.len().max(2) - 1) - 1
    }

    /// The point at arc length `s` (clamped to the path).
    pub fn point_at(&self, s: f64) -> DVec2 {
        self.point_and_tangent_at(s).0
    }

    /// [`Self::point_at`] and [`Self::tangent_at`] together, from one search for the segment.
    #[inline]
    pub fn point_and_tangent_at(&self, s: f64) -> (DVec2, Option<DVec2>) {
        if self.points.len() == 1 {
            return (self.points[0], None);
        }
        let s = s.clamp(0.0, self.length());
        let i = self.segment_at(s);
        let (a, b) = (self.points[i], self.points[i + 1]);
        let len = self.cumulative[i + 1] - self.cumulative[i];
        let u = ((s - self.cumulative[i]) / len).clamp(0.0, 1.0);
        (a + (b - a) * u, self.segments[i].tangent_at(u))
    }

    /// Unit tangent at arc length `s` (the last segment's direction at the end): on an arc of
    /// [`Self::rounded`], the arc's own, which turns evenly along each chord.
    pub fn tangent_at(&self, s: f64) -> Option<DVec2> {
        self.point_and_tangent_at(s).1
    }

    /// The path's heading averaged over arc lengths `s - r` to `s + r`, relative to its tangent at `s`,
    /// rad (counter-clockwise positive), where `r` is `reach` shortened to stay on the path: how far
    /// a frame that turns with the averaged heading leads (before an arc) or trails (after it) the
    /// tangent. The heading along an arc of [`Self::rounded`] turns evenly with arc length, so the
    /// mean is exactly 0 on a straight stretch and inside an arc, and moves continuously with `s`.
    /// Also 0 where a sharp corner lies inside the stretch: there the leader turns on the spot.
    pub fn mean_heading_offset(&self, s: f64, reach: f64) -> f64 {
        let r = reach.min(s).min(self.length() - s);
        if self.points.len() < 2 || r <= 0.0 {
            return 0.0;
        }
        let (first, last) = (self.segment_at(s - r), self.segment_at(s + r));
        let segments = &self.segments[first..=last];
        // Most of the time the stretch is straight: that is settled before any tangent is looked up.
        if segments.iter().all(|seg| seg.bend == 0.0) {
            return 0.0;
        }
        let sharp =
            (first + 1..=last).any(|i| self.radius[i] <= 0.0 && self.corner_turn(i).is_some_and(|t| t.abs() > 1e-9));
        let Some(here) = self.tangent_at(s).filter(|_| !sharp) else {
            return 0.0;
        };
        // Along a segment the heading is its direction turned by `bend (u - 0.5)`: linear in u, so
        // its integral over a piece [u0, u1] is the piece's length times the heading at its middle.
        let integral: f64 = segments
            .iter()
            .filter_map(|seg| {
                let dir = here.angle_to(seg.tangent?);
                let len = seg.c1 - seg.c0;
                let u0 = ((s - r - seg.c0) / len).clamp(0.0, 1.0);
                let u1 = ((s + r - seg.c0) / len).clamp(0.0, 1.0);
                Some(len * (u1 - u0) * (dir + seg.bend * (0.5 * (u0 + u1) - 0.5)))
            })
            .sum();
        integral / (2.0 * r)
    }

    /// The signed curvature of the path at arc length `s`, 1/m (counter-clockwise positive): an arc of
    /// [`Self::rounded`]'s, 0 on a straight segment.
    pub fn curvature_at(&self, s: f64) -> f64 {
        if self.points.len() == 1 {
            return 0.0;
        }
        let seg = &self.segments[self.segment_at(s.clamp(0.0, self.length()))];
        if seg.bend == 0.0 {
            0.0
        } else {
            seg.bend / (seg.c1 - seg.c0)
        }
    }

    /// The signed change of direction at point `i` (`1..` its last), rad: from the segment before it
    /// to the one after. `None` where either is degenerate.
    fn corner_turn(&self, i: usize) -> Option<f64> {
        Some(self.segments[i - 1].tangent?.angle_to(self.segments[i].tangent?))
    }

    /// The next turn of the path after arc length `s`: its first corner within `window` of `s`, merged
    /// with the corners that follow it in the same direction, each less than `merge` after the one before
    /// (a hairpin's two corners are one turn). `None` when no corner lies in `(s, s + window]`.
    pub fn turn_ahead(&self, s: f64, window: f64, merge: f64) -> Option<Turn> {
        let corners = 1..self.points.len().saturating_sub(1);
        let first = corners.clone().find(|&i| self.cumulative[i] > s)?;
        if self.cumulative[first] > s + window {
            return None;
        }
        let mut angle = self.corner_turn(first)?;
        let mut radius = self.radius[first];
        let mut last = first;
        for i in first + 1..corners.end {
            let Some(next) = self.corner_turn(i) else { break };
            if self.cumulative[i] - self.cumulative[last] >= merge || next * angle <= 0.0 {
                break;
            }
            angle += next;
            radius = radius.min(self.radius[i]);
            last = i;
        }
        Some(Turn {
            s_start: self.cumulative[first],
            s_end: self.cumulative[last],
            angle,
            radius,
            heading_after: self.segments[last].tangent?,
        })
    }

    /// Arc length of the point of the path nearest to `p`, searched from `s_hint - window` to
    /// `s_hint + window` so a path that crosses itself is followed in order. Of equally near points the
    /// farthest along wins: where the path doubles back on itself (out and back along one line) the
    /// two legs are equally near, and taking the earlier one would hold the carrot at the turn forever.
    #[inline]
    pub fn project(&self, p: DVec2, s_hint: f64, window: f64) -> f64 {
        let mut best = (f64::INFINITY, s_hint);
        let (from, to) = (s_hint - window, s_hint + window);
        for seg in &self.segments {
            let (c0, c1) = (seg.c0, seg.c1);
            if c1 < from || c0 > to {
                continue;
            }
            let (t, q) = seg.nearest(p, 0.0, 1.0);
            let d = p.distance(q);
            let at = c0 + t * (c1 - c0);
            if d < best.0 - 1e-9 || (d <= best.0 + 1e-9 && at > best.1) {
                best = (d, at);
            }
        }
        best.1
    }

    /// The point of the path between arc lengths `from` and `to` nearest to `p` (both clamped to the
    /// path, `to` to no less than `from`): where a robot driving along that stretch passes nearest `p`.
    pub fn nearest_between(&self, p: DVec2, from: f64, to: f64) -> DVec2 {
        let from = from.clamp(0.0, self.length());
        let to = to.clamp(from, self.length());
        let mut best = (f64::INFINITY, self.point_at(from));
        if self.segments.is_empty() {
            return best.1;
        }
        // From the segment before the one that holds `from` (the stretch may start at its end) to the
        // one that holds `to`.
        let first = self.segment_at(from).saturating_sub(1);
        let last = self.segment_at(to);
        for seg in &self.segments[first..=last] {
            let span = seg.c1 - seg.c0;
            if seg.c1 < from || seg.c0 > to || span <= 0.0 || seg.length_squared == 0.0 {
                continue;
            }
            let lo = ((from - seg.c0) / span).clamp(0.0, 1.0);
            let hi = ((to - seg.c0) / span).clamp(lo, 1.0);
            let (_, q) = seg.nearest(p, lo, hi);
            let d = p.distance_squared(q);
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }
}

/// A turn of the path: one corner, or several close together in the same direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turn {
    /// Arc length of its first and its last corner, m.
    pub s_start: f64,
    pub s_end: f64,
    /// The signed change of direction, rad (counter-clockwise positive; a hairpin is about +-pi).
    pub angle: f64,
    /// The least radius of the arcs it turns on, m: 0 where one of its corners is sharp.
    pub radius: f64,
    /// Unit direction of the path after the last corner.
    pub heading_after: DVec2,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_length_queries() {
        let p = Path::new(DVec2::ZERO, &[[0.0, 0.0], [0.0, 2.0], [3.0, 2.0]]);
        assert_eq!(p.points.len(), 3);
        assert!((p.length() - 5.0).abs() < 1e-12);
        assert!((p.point_at(1.0) - DVec2::new(0.0, 1.0)).length() < 1e-12);
        assert!((p.point_at(3.0) - DVec2::new(1.0, 2.0)).length() < 1e-12);
        assert!((p.point_at(99.0) - DVec2::new(3.0, 2.0)).length() < 1e-12);
        assert!((p.tangent_at(4.0).unwrap() - DVec2::X).length() < 1e-12);
        for s in [-1.0, 0.0, 1.0, 2.0, 3.5, 5.0, 9.0] {
            assert_eq!(p.point_and_tangent_at(s), (p.point_at(s), p.tangent_at(s)));
        }
        assert!((p.project(DVec2::new(2.0, 2.5), 3.0, 10.0) - 4.0).abs() < 1e-12);
        // Nearest within a stretch: past the corner, before it, and a stretch of one point.
        let q = DVec2::new(-1.0, 1.5);
        assert!((p.nearest_between(q, 0.0, 5.0) - DVec2::new(0.0, 1.5)).length() < 1e-12);
        assert!((p.nearest_between(q, 2.5, 5.0) - DVec2::new(0.5, 2.0)).length() < 1e-12);
        assert!((p.nearest_between(q, 0.0, 1.0) - DVec2::new(0.0, 1.0)).length() < 1e-12);
        assert!((p.nearest_between(q, 3.0, 2.0) - DVec2::new(1.0, 2.0)).length() < 1e-12);
        assert_eq!(p.nearest_between(q, -5.0, 99.0), p.nearest_between(q, 0.0, 5.0));
    }

    #[test]
    fn the_mean_heading_leads_an_arc_and_is_the_tangent_elsewhere() {
        // East 5 m, then a left corner on a 1 m arc (s from 4 to 4 + pi / 2), then north.
        let p = Path::rounded(DVec2::ZERO, &[[5.0, 0.0], [5.0, 5.0]], 1.0);
        let (start, end) = (4.0, 4.0 + std::f64::consts::FRAC_PI_2);
        let r = 0.1;
        // On a straight stretch and inside the arc the mean is the tangent's own heading.
        for s in [
            0.0,
            1.0,
            3.8,
            start + 0.3,
            0.5 * (start + end),
            end - 0.3,
            end + 0.2,
            p.length(),
        ] {
            assert!(
                p.mean_heading_offset(s, r).abs() < 1e-9,
                "{s}: {}",
                p.mean_heading_offset(s, r)
            );
        }
        // Just before the arc the mean leads the tangent (counter-clockwise for a left turn), just
        // after it trails it: for curvature 1 by d^2 / (4 r) with d the stretch's part on the arc.
        let d = 0.05;
        let before = p.mean_heading_offset(start - r + d, r);
        let after = p.mean_heading_offset(end + r - d, r);
        assert!((before - d * d / (4.0 * r)).abs() < 2e-4, "{before}");
        assert!((after + d * d / (4.0 * r)).abs() < 2e-4, "{after}");
        // It moves continuously with s.
        let steps: Vec<f64> = (0..4000)
            .map(|k| p.mean_heading_offset(3.0 + k as f64 * 1e-3, r))
            .collect();
        let jump = steps.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
        assert!(jump < 1e-3, "{jump}");
        // At a sharp corner, which the leader takes on the spot, there is nothing to blend.
        let sharp = Path::new(DVec2::ZERO, &[[5.0, 0.0], [5.0, 5.0]]);
        for s in [4.95, 5.0, 5.05] {
            assert_eq!(sharp.mean_heading_offset(s, r), 0.0);
        }
    }

    #[test]
    fn turns_ahead_merge_close_corners_of_one_direction() {
        // A hairpin (two left corners 2 m apart), then a right corner 10 m on.
        let p = Path::new(DVec2::ZERO, &[[6.0, 0.0], [6.0, 2.0], [-4.0, 2.0], [-4.0, 5.0]]);
        let t = p.turn_ahead(1.0, 6.0, 3.0).expect("a turn within 6 m");
        assert!(
            (t.s_start - 6.0).abs() < 1e-12 && (t.s_end - 8.0).abs() < 1e-12,
            "{t:?}"
        );
        assert!((t.angle - std::f64::consts::PI).abs() < 1e-12, "{t:?}");
        assert!((t.heading_after - DVec2::NEG_X).length() < 1e-12);
        assert_eq!(p.turn_ahead(1.0, 4.0, 3.0), None, "the corner is 5 m ahead");
        // Merged only while close: with merge 1 m the hairpin is two turns.
        let t = p.turn_ahead(1.0, 6.0, 1.0).unwrap();
        assert!((t.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // The right corner after the hairpin is a turn of its own, clockwise.
        let t = p.turn_ahead(9.0, 20.0, 3.0).unwrap();
        assert!((t.s_start - 18.0).abs() < 1e-12 && (t.angle + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(p.turn_ahead(18.5, 20.0, 3.0), None, "no corner after the last");
    }

    #[test]
    fn a_path_that_doubles_back_is_followed_past_the_turn() {
        // Out to (4, 0) and back: near the turn both legs are equally near; the later one wins.
        let p = Path::new(DVec2::ZERO, &[[4.0, 0.0], [0.0, 0.0]]);
        let s = p.project(DVec2::new(3.8, 0.05), 3.8, 1.6);
        assert!((s - 4.2).abs() < 1e-9, "{s}");
        // Away from the turn the window keeps the leg in order.
        let s = p.project(DVec2::new(1.0, 0.05), 1.0, 1.6);
        assert!((s - 1.0).abs() < 1e-9, "{s}");
    }

    /// The largest change of direction from one segment to the next, rad.
    fn sharpest(p: &Path) -> f64 {
        p.segments
            .windows(2)
            .filter_map(|w| Some(w[0].tangent?.angle_to(w[1].tangent?).abs()))
            .fold(0.0, f64::max)
    }

    #[test]
    fn rounded_corners_are_arcs_of_the_radius_within_their_room() {
        // A right-angle corner between two long segments: a full 1 m arc, tangent to both.
        let p = Path::rounded(DVec2::ZERO, &[[6.0, 0.0], [6.0, 8.0]], 1.0);
        assert!(sharpest(&p) <= ARC_STEP_DEG.to_radians() + 1e-9, "{}", sharpest(&p));
        let centre = DVec2::new(5.0, 1.0);
        for (q, &r) in p.points.iter().zip(&p.radius) {
            if r > 0.0 {
                assert!(
                    (r - 1.0).abs() < 1e-12 && (q.distance(centre) - 1.0).abs() < 1e-9,
                    "{q} {r}"
                );
            }
        }
        assert!(p.points.contains(&DVec2::new(5.0, 0.0)) && p.points.contains(&DVec2::new(6.0, 8.0)));
        // Shorter than a quarter circle's path round the corner: 6 + 8 - 2 + pi / 2.
        assert!(
            (p.length() - (12.0 + std::f64::consts::FRAC_PI_2)).abs() < 2e-3,
            "{}",
            p.length()
        );
        let turn = p.turn_ahead(0.0, 10.0, 3.0).unwrap();
        assert!((turn.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-9 && (turn.radius - 1.0).abs() < 1e-12);
        // An interior segment of 1 m gives each of its corners half of it: radius 0.5 at 90 deg.
        let hairpin = Path::rounded(DVec2::ZERO, &[[6.0, 0.0], [6.0, 1.0], [0.0, 1.0]], 1.0);
        let turn = hairpin.turn_ahead(0.0, 10.0, 3.0).unwrap();
        assert!(
            (turn.angle - std::f64::consts::PI).abs() < 1e-9,
            "one turn: {}",
            turn.angle
        );
        assert!((turn.radius - 0.5).abs() < 1e-9, "{}", turn.radius);
        // A sharp corner, and a radius of 0, stay sharp.
        let corner = Path::rounded(DVec2::ZERO, &[[6.0, 0.0], [6.0, 8.0]], 0.0);
        assert_eq!(corner.points, Path::new(DVec2::ZERO, &[[6.0, 0.0], [6.0, 8.0]]).points);
        assert_eq!(corner.turn_ahead(0.0, 10.0, 3.0).unwrap().radius, 0.0);
        // A path that doubles back keeps its corner; a near-hairpin corner takes a tighter arc that
        // leaves each segment no more than 4 radii from the corner.
        let back = Path::rounded(DVec2::ZERO, &[[6.0, 0.0], [0.0, 0.0]], 1.0);
        assert_eq!(back.points.len(), 3);
        assert!((back.length() - 12.0).abs() < 1e-9, "{}", back.length());
        let tip = Path::rounded(DVec2::ZERO, &[[6.0, 0.0], [0.0, 0.5]], 1.0);
        let turn = tip.turn_ahead(0.0, 10.0, 3.0).unwrap();
        let half_tan = (DVec2::X.angle_to(DVec2::new(-6.0, 0.5)) * 0.5).tan();
        assert!((turn.radius - ARC_CUT_RADII / half_tan).abs() < 1e-9, "{turn:?}");
        assert!((turn.s_start - (6.0 - ARC_CUT_RADII)).abs() < 1e-9, "{turn:?}");
    }
}
