//! Obstacles as parry2d shapes, and the geometric queries the sim asks of them (docs/METHOD.md §4, 5).
//!
//! Polygons (convex or not) are kept as closed parry `Polyline` boundaries, which answer distance and
//! ray queries for any simple polygon; inside/outside is an even-odd test on the vertices. Circles are
//! parry `Ball`s. Queries take and return f64 (the sim's precision); parry works in f32, which is ample
//! for clearances (metres, millimetre accuracy). An image map's occupied cells come as axis-aligned
//! rectangles ([`super::occupancy`]), answered exactly in f64 (a box's distance and ray are a clamp and
//! a slab test). A map's obstacles together, and the queries over all of them, are
//! [`super::obstacle_set`].

pub use super::motion::Motion;
use glam::DVec2;
use parry2d::glamx::Vec2;
use parry2d::query::{PointQuery, Ray, RayCast};
use parry2d::shape::{Ball, Polyline};
use serde::{Deserialize, Serialize};

/// An obstacle, as a scenario file writes it (`[[obstacles]]`): its shape and, for one that moves, its
/// motion (the shape as written is where it starts; see [`Motion`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "shape", rename_all = "snake_case")]
pub enum Obstacle {
    /// A simple polygon (convex or not, either winding), at least 3 vertices [[x, y], ...], m.
    Polygon {
        points: Vec<[f64; 2]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<Motion>,
    },
    /// A disc.
    Circle {
        center: [f64; 2],
        radius: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<Motion>,
    },
}

impl Obstacle {
    /// A polygon that does not move.
    pub fn polygon(points: Vec<[f64; 2]>) -> Self {
        Self::Polygon { points, motion: None }
    }

    /// A disc that does not move.
    pub fn circle(center: [f64; 2], radius: f64) -> Self {
        Self::Circle {
            center,
            radius,
            motion: None,
        }
    }

    /// How the obstacle moves, if it does.
    pub fn motion(&self) -> Option<&Motion> {
        match self {
            Self::Polygon { motion, .. } | Self::Circle { motion, .. } => motion.as_ref(),
        }
    }

    /// The obstacle with `motion`.
    pub fn with_motion(mut self, m: Option<Motion>) -> Self {
        match &mut self {
            Self::Polygon { motion, .. } | Self::Circle { motion, .. } => *motion = m,
        }
        self
    }
}

/// One obstacle's parry shape plus what the sim needs to test containment and bound it cheaply.
#[derive(Clone)]
enum Shape {
    /// `boundary` is the polygon as first placed; `points` are where it is now, `offset` from there.
    Polygon {
        boundary: Polyline,
        points: Vec<DVec2>,
        offset: DVec2,
    },
    Circle {
        ball: Ball,
        center: DVec2,
    },
    /// An axis-aligned box, its corners counter-clockwise from the lower-left (`min`).
    Rect {
        corners: [DVec2; 4],
    },
    /// A line segment (what a range scan saw of a surface), answered exactly in f64: nothing is inside.
    Segment {
        ends: [DVec2; 2],
    },
}

#[derive(Clone)]
pub struct ObstacleShape {
    shape: Shape,
    /// Bounding box min / max, for broad-phase rejection.
    pub min: DVec2,
    pub max: DVec2,
}

/// The nearest boundary point of an obstacle and the signed distance to it (negative inside).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    pub point: DVec2,
    pub signed_distance: f64,
}

fn to32(p: DVec2) -> Vec2 {
    Vec2::new(p.x as f32, p.y as f32)
}

fn to64(p: Vec2) -> DVec2 {
    DVec2::new(f64::from(p.x), f64::from(p.y))
}

impl ObstacleShape {
    pub fn new(o: &Obstacle) -> Self {
        match o {
            Obstacle::Polygon { points, .. } => {
                let pts: Vec<DVec2> = points.iter().map(|p| DVec2::new(p[0], p[1])).collect();
                let n = pts.len() as u32;
                let indices = (0..n).map(|i| [i, (i + 1) % n]).collect();
                let boundary = Polyline::new(pts.iter().map(|p| to32(*p)).collect(), Some(indices));
                let min = pts.iter().copied().fold(DVec2::splat(f64::INFINITY), DVec2::min);
                let max = pts.iter().copied().fold(DVec2::splat(f64::NEG_INFINITY), DVec2::max);
                Self {
                    shape: Shape::Polygon {
                        boundary,
                        points: pts,
                        offset: DVec2::ZERO,
                    },
                    min,
                    max,
                }
            }
            Obstacle::Circle { center, radius, .. } => {
                let c = DVec2::new(center[0], center[1]);
                Self {
                    shape: Shape::Circle {
                        ball: Ball::new(*radius as f32),
                        center: c,
                    },
                    min: c - DVec2::splat(*radius),
                    max: c + DVec2::splat(*radius),
                }
            }
        }
    }

    /// The axis-aligned box from `min` to `max` (an image map's rectangle; `min < max`).
    pub fn rect(min: DVec2, max: DVec2) -> Self {
        Self {
            shape: Shape::Rect {
                corners: [min, DVec2::new(max.x, min.y), max, DVec2::new(min.x, max.y)],
            },
            min,
            max,
        }
    }

    /// The segment from `a` to `b` (a scan's surface; `a == b` for a single hit).
    pub fn segment(a: DVec2, b: DVec2) -> Self {
        Self {
            shape: Shape::Segment { ends: [a, b] },
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// Moves the obstacle by `delta` (a moving obstacle's step).
    pub fn translate(&mut self, delta: DVec2) {
        self.min += delta;
        self.max += delta;
        match &mut self.shape {
            Shape::Polygon { points, offset, .. } => {
                *offset += delta;
                points.iter_mut().for_each(|p| *p += delta);
            }
            Shape::Circle { center, .. } => *center += delta,
            Shape::Rect { corners } => corners.iter_mut().for_each(|p| *p += delta),
            Shape::Segment { ends } => ends.iter_mut().for_each(|p| *p += delta),
        }
    }

    /// Lower bound on the distance from `p` to this obstacle (0 inside the bounding box).
    pub fn box_distance(&self, p: DVec2) -> f64 {
        let d = (self.min - p).max(p - self.max).max(DVec2::ZERO);
        d.length()
    }

    /// Whether [`point_in_polygon`] is false at `p` for want of crossings: below the lowest vertex or
    /// at or above the highest (no edge has its ends on both sides of `p.y`: the test's comparisons are
    /// exact), or beside the box by more than the crossings' rounding (then every crossing is on the
    /// same side of `p.x`, and a closed polygon has an even number of them).
    fn outside_polygon_box(&self, p: DVec2) -> bool {
        let rounding = 1e-9 * (1.0 + self.min.abs().max(self.max.abs()).max_element());
        p.y < self.min.y || p.y >= self.max.y || p.x < self.min.x - rounding || p.x > self.max.x + rounding
    }

    /// Whether `p` is inside (or on) the obstacle.
    pub fn contains(&self, p: DVec2) -> bool {
        match &self.shape {
            Shape::Polygon { points, .. } => point_in_polygon(points, p),
            Shape::Circle { ball, center } => p.distance(*center) <= f64::from(ball.radius),
            Shape::Rect { .. } => self.box_distance(p) == 0.0,
            Shape::Segment { .. } => false,
        }
    }

    /// Nearest boundary point and signed distance (negative inside).
    pub fn closest(&self, p: DVec2) -> Closest {
        match &self.shape {
            Shape::Polygon {
                boundary,
                points,
                offset,
            } => {
                let q = to64(nearest_on_boundary(boundary, to32(p - *offset))) + *offset;
                let d = p.distance(q);
                let inside = !self.outside_polygon_box(p) && point_in_polygon(points, p);
                Closest {
                    point: q,
                    signed_distance: if inside { -d } else { d },
                }
            }
            Shape::Circle { ball, center } => {
                let r = f64::from(ball.radius);
                let off = p - *center;
                let len = off.length();
                let dir = if len > 1e-12 { off / len } else { DVec2::X };
                Closest {
                    point: *center + dir * r,
                    signed_distance: len - r,
                }
            }
            Shape::Rect { .. } => self.rect_closest(p),
            Shape::Segment { ends: [a, b] } => {
                let ab = *b - *a;
                let len2 = ab.length_squared();
                let t = if len2 > 0.0 {
                    ((p - *a).dot(ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let point = *a + ab * t;
                Closest {
                    point,
                    signed_distance: p.distance(point),
                }
            }
        }
    }

    /// [`Self::closest`] of a box: the clamped point outside, the nearest side's foot inside.
    fn rect_closest(&self, p: DVec2) -> Closest {
        let q = p.clamp(self.min, self.max);
        if q != p {
            return Closest {
                point: q,
                signed_distance: p.distance(q),
            };
        }
        let sides = [p.x - self.min.x, self.max.x - p.x, p.y - self.min.y, self.max.y - p.y];
        let (k, depth) = sides
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::INFINITY), |b, (k, d)| if d < b.1 { (k, d) } else { b });
        let point = match k {
            0 => DVec2::new(self.min.x, p.y),
            1 => DVec2::new(self.max.x, p.y),
            2 => DVec2::new(p.x, self.min.y),
            _ => DVec2::new(p.x, self.max.y),
        };
        Closest {
            point,
            signed_distance: -depth,
        }
    }

    /// [`Self::ray`] of a box (slab test): the entry from outside, the exit from inside.
    fn rect_ray(&self, origin: DVec2, dir: DVec2, max: f64) -> Option<f64> {
        let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
        for (o, d, lo, hi) in [
            (origin.x, dir.x, self.min.x, self.max.x),
            (origin.y, dir.y, self.min.y, self.max.y),
        ] {
            if d == 0.0 {
                if o < lo || o > hi {
                    return None;
                }
            } else {
                let (a, b) = ((lo - o) / d, (hi - o) / d);
                near = near.max(a.min(b));
                far = far.min(a.max(b));
            }
        }
        if near > far || far < 0.0 {
            return None;
        }
        let t = if near >= 0.0 { near } else { far };
        (t <= max).then_some(t)
    }

    /// Distance along the unit direction `dir` from `origin` to the boundary, if hit within `max`.
    pub fn ray(&self, origin: DVec2, dir: DVec2, max: f64) -> Option<f64> {
        match &self.shape {
            Shape::Polygon { boundary, offset, .. } => {
                let ray = Ray::new(to32(origin - *offset), to32(dir));
                boundary.cast_local_ray(&ray, max as f32, false).map(f64::from)
            }
            Shape::Circle { ball, center } => {
                let ray = Ray::new(to32(origin - *center), to32(dir));
                ball.cast_local_ray(&ray, max as f32, true).map(f64::from)
            }
            Shape::Rect { .. } => self.rect_ray(origin, dir, max),
            Shape::Segment { ends: [a, b] } => segment_ray(*a, *b, origin, dir, max),
        }
    }

    /// A segment's ends (a scan's surface), or `None` for any other shape.
    pub fn segment_ends(&self) -> Option<[DVec2; 2]> {
        match &self.shape {
            Shape::Segment { ends } => Some(*ends),
            _ => None,
        }
    }

    /// The polygon's (or box's) vertices, or `None` for a circle or a segment.
    pub fn polygon(&self) -> Option<&[DVec2]> {
        match &self.shape {
            Shape::Polygon { points, .. } => Some(points),
            Shape::Rect { corners } => Some(corners),
            Shape::Circle { .. } | Shape::Segment { .. } => None,
        }
    }

    /// (centre, radius) of a circle, or `None` for a polygon.
    pub fn circle(&self) -> Option<(DVec2, f64)> {
        match &self.shape {
            Shape::Circle { ball, center } => Some((*center, f64::from(ball.radius))),
            Shape::Polygon { .. } | Shape::Rect { .. } | Shape::Segment { .. } => None,
        }
    }
}

/// The distance along the unit direction `dir` from `origin` to the segment `a`-`b`, if it is hit within
/// `max` (a ray along the segment itself does not hit it).
fn segment_ray(a: DVec2, b: DVec2, origin: DVec2, dir: DVec2, max: f64) -> Option<f64> {
    let ab = b - a;
    let denom = dir.perp_dot(ab);
    if denom.abs() < 1e-12 {
        return None;
    }
    let ao = a - origin;
    let t = ao.perp_dot(ab) / denom;
    let u = ao.perp_dot(dir) / denom;
    ((0.0..=max).contains(&t) && (0.0..=1.0).contains(&u)).then_some(t)
}

/// Boundaries of at most this many segments are searched by [`nearest_on_boundary`] one segment after
/// another rather than through parry's BVH, whose traversal costs more than the few projections it saves.
pub const SCAN_SEGMENTS: usize = 16;

/// The point of `boundary` nearest `p`: what `boundary.project_local_point(p, false).point` gives, found by
/// projecting `p` on each segment with parry's own segment projection and keeping the nearest by parry's
/// cost (`(q - p).length()`, f32), for boundaries of up to [`SCAN_SEGMENTS`] segments.
///
/// Where the BVH query could answer differently it is asked instead: when two segments are equally near
/// by different points (the BVH keeps whichever it visits first), and when `p` is not finite. So the
/// answer is the BVH's bit for bit, save where two segments' distances differ by less than the rounding
/// of the BVH's box distances, which can make it keep the farther of the two (then this is the nearer,
/// itself a correct answer). Over every built-in scenario and the tests' sweeps the results are
/// identical to the BVH's.
pub fn nearest_on_boundary(boundary: &Polyline, p: Vec2) -> Vec2 {
    if boundary.num_segments() <= SCAN_SEGMENTS && p.is_finite() {
        let mut best: Option<(f32, Vec2)> = None;
        let mut tied = false;
        for segment in boundary.segments() {
            let q = segment.project_local_point(p, false).point;
            let d = (q - p).length();
            match best {
                Some((bd, _)) if d > bd => {}
                Some((bd, bq)) if d == bd => tied |= q != bq,
                _ => {
                    best = Some((d, q));
                    tied = false;
                }
            }
        }
        if let Some((_, q)) = best
            && !tied
        {
            return q;
        }
    }
    boundary.project_local_point(p, false).point
}

/// Even-odd point-in-polygon test (boundary counts as inside up to rounding).
pub fn point_in_polygon(points: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    let n = points.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (points[i], points[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Signed area of a polygon (positive counter-clockwise), m^2.
pub fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Obstacle {
        Obstacle::polygon(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    }

    /// The segment scan against parry's BVH query it stands for: over convex, concave and many-sided
    /// boundaries (17 sides: the BVH itself) and points inside, outside, on vertices and at centres of
    /// symmetry (ties, which go to the BVH), the same point, or one at most rounding nearer.
    #[test]
    fn nearest_on_boundary_is_the_bvh_projection() {
        use rand::{Rng, SeedableRng};
        let ring = |n: usize, r: f64| -> Vec<[f64; 2]> {
            (0..n)
                .map(|i| {
                    let t = i as f64 / n as f64 * std::f64::consts::TAU;
                    [r * t.cos() + 0.3, r * t.sin() - 0.2]
                })
                .collect()
        };
        let shapes = [
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            vec![[2.0, 4.0], [2.0, 3.0], [3.5, 3.0], [3.5, 4.0]],
            vec![[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 3.0], [0.0, 3.0]],
            vec![[-1.0, -1.0], [2.0, -0.5], [0.2, 2.5]],
            ring(16, 1.7),
            ring(17, 1.7),
        ];
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(7);
        let (mut same, mut nearer) = (0, 0);
        for points in shapes {
            let shape = ObstacleShape::new(&Obstacle::polygon(points.clone()));
            let Shape::Polygon { boundary, .. } = &shape.shape else {
                unreachable!("a polygon")
            };
            let mut queries: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0] as f32, p[1] as f32)).collect();
            queries.push(to32((shape.min + shape.max) * 0.5));
            queries.extend((0..4000).map(|_| {
                let lo = shape.min - DVec2::splat(2.0);
                let hi = shape.max + DVec2::splat(2.0);
                to32(DVec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y)))
            }));
            for p in queries {
                let scan = nearest_on_boundary(boundary, p);
                let bvh = boundary.project_local_point(p, false).point;
                if scan == bvh {
                    same += 1;
                } else {
                    let (ds, db) = ((scan - p).length(), (bvh - p).length());
                    assert!(
                        ds < db && db - ds <= 1e-6 * (1.0 + db),
                        "{p:?}: scan {scan:?} ({ds}), bvh {bvh:?} ({db})"
                    );
                    nearer += 1;
                }
            }
        }
        assert!(nearer * 1000 <= same, "{nearer} of {} points differ", same + nearer);
        // The square's centre is equally near all four sides: the BVH's choice, not the first side's.
        let sq = ObstacleShape::new(&square());
        let Shape::Polygon { boundary, .. } = &sq.shape else {
            unreachable!("a polygon")
        };
        let c = Vec2::new(0.5, 0.5);
        assert_eq!(
            nearest_on_boundary(boundary, c),
            boundary.project_local_point(c, false).point
        );
    }

    #[test]
    fn distance_to_square_outside_and_inside() {
        let s = ObstacleShape::new(&square());
        let c = s.closest(DVec2::new(2.0, 0.5));
        assert!((c.signed_distance - 1.0).abs() < 1e-5);
        assert!((c.point - DVec2::new(1.0, 0.5)).length() < 1e-5);
        let c = s.closest(DVec2::new(0.5, 0.4));
        assert!((c.signed_distance + 0.4).abs() < 1e-5, "{c:?}");
    }

    #[test]
    fn non_convex_u_shape_concavity_is_outside() {
        let u = Obstacle::polygon(vec![
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ]);
        let s = ObstacleShape::new(&u);
        assert!(!s.contains(DVec2::new(1.5, 2.0)));
        assert!(s.contains(DVec2::new(0.5, 2.0)));
        let c = s.closest(DVec2::new(1.5, 2.0));
        assert!((c.signed_distance - 0.5).abs() < 1e-5, "{c:?}");
    }

    #[test]
    fn rays_hit_polygons_and_circles() {
        let s = ObstacleShape::new(&square());
        let t = s.ray(DVec2::new(-1.0, 0.5), DVec2::X, 10.0).unwrap();
        assert!((t - 1.0).abs() < 1e-5);
        assert!(s.ray(DVec2::new(-1.0, 2.5), DVec2::X, 10.0).is_none());
        let c = ObstacleShape::new(&Obstacle::circle([5.0, 0.0], 1.0));
        let t = c.ray(DVec2::ZERO, DVec2::X, 10.0).unwrap();
        assert!((t - 4.0).abs() < 1e-5);
    }

    #[test]
    fn the_box_decides_only_what_the_even_odd_test_says() {
        let shapes = [
            square(),
            Obstacle::polygon(vec![[5.0, 5.0], [6.0, 4.0], [6.433, 4.3], [5.433, 5.3]]),
            Obstacle::polygon(vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [2.0, 1.0], [0.0, 3.0]]),
        ];
        for o in &shapes {
            let s = ObstacleShape::new(o);
            let pts = s.polygon().expect("a polygon");
            let (lo, hi) = (s.min - 0.5, s.max + 0.5);
            for i in 0..=120 {
                for j in 0..=120 {
                    let p = lo + (hi - lo) * DVec2::new(i as f64, j as f64) / 120.0;
                    if s.outside_polygon_box(p) {
                        assert!(!point_in_polygon(pts, p), "{p}");
                    }
                }
            }
            // On the box's edges and vertices.
            for &v in pts {
                for p in [
                    v,
                    DVec2::new(v.x, s.min.y),
                    DVec2::new(s.max.x, v.y),
                    DVec2::new(s.min.x, v.y),
                ] {
                    if s.outside_polygon_box(p) {
                        assert!(!point_in_polygon(pts, p), "{p}");
                    }
                }
            }
        }
    }
}
