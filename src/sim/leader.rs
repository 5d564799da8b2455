//! The leader's path (SPEC 10): a polyline with a carrot point moving along it at the leader's speed,
//! never more than `lookahead` ahead of the leader's projection on the path.

use glam::DVec2;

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
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    a: DVec2,
    ab: DVec2,
    length_squared: f64,
    tangent: Option<DVec2>,
    c0: f64,
    c1: f64,
}

impl Path {
    /// The path from `start` through `points` (a first point equal to `start` is not repeated).
    pub fn new(start: DVec2, points: &[[f64; 2]]) -> Self {
        let mut pts = vec![start];
        for p in points {
            let q = DVec2::new(p[0], p[1]);
            if q.distance(*pts.last().expect("pts starts non-empty")) > 1e-9 {
                pts.push(q);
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
            .map(|(w, c)| {
                let ab = w[1] - w[0];
                Segment {
                    a: w[0],
                    ab,
                    length_squared: ab.length_squared(),
                    tangent: ab.try_normalize(),
                    c0: c[0],
                    c1: c[1],
                }
            })
            .collect();
        Self {
            points: pts,
            cumulative,
            segments,
        }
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
        (
            a + (b - a) * ((s - self.cumulative[i]) / len).clamp(0.0, 1.0),
            self.segments[i].tangent,
        )
    }

    /// Unit tangent at arc length `s` (the last segment's direction at the end).
    pub fn tangent_at(&self, s: f64) -> Option<DVec2> {
        if self.points.len() == 1 {
            return None;
        }
        let i = self.segment_at(s.clamp(0.0, self.length()));
        self.segments[i].tangent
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
        let turn_at = |i: usize| {
            let (t0, t1) = (self.segments[i - 1].tangent?, self.segments[i].tangent?);
            Some(t0.angle_to(t1))
        };
        let mut angle = turn_at(first)?;
        let mut last = first;
        for i in first + 1..corners.end {
            let Some(next) = turn_at(i) else { break };
            if self.cumulative[i] - self.cumulative[last] >= merge || next * angle <= 0.0 {
                break;
            }
            angle += next;
            last = i;
        }
        Some(Turn {
            s_start: self.cumulative[first],
            s_end: self.cumulative[last],
            angle,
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
            let (a, ab) = (seg.a, seg.ab);
            let t = ((p - a).dot(ab) / seg.length_squared).clamp(0.0, 1.0);
            let d = p.distance(a + ab * t);
            let at = c0 + t * (c1 - c0);
            if d < best.0 - 1e-9 || (d <= best.0 + 1e-9 && at > best.1) {
                best = (d, at);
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
}
