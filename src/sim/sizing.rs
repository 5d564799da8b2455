//! Variable formation size (SPEC 4, Figure 4, conditions 1-5): what `a` a gap allows.
//!
//! The leader senses obstacles whose boundary is within its detection radius `d_r`. At stations every
//! `station_spacing` along its path, from its projection on the path out to `safe_range` ahead (the
//! path, not the heading: the leader is about to turn where the path turns), it casts rays to the left
//! and right of the path's direction (parry ray casts) and measures the lateral free distances `l`
//! and `r`. With the formation
//! reaching `a e_l` to the left and `a e_r` to the right of the leader's line (`e = sqrt(3)/2` each for
//! N = 2, so the spread is `a sqrt(3)`, condition 4), each side needs its follower's body and a margin
//! (condition 5): `a_req = min((l - radius - margin)/e_l, (r - radius - margin)/e_r)`. A side whose ray
//! hits nothing within `a_nominal e + radius + margin` does not constrain.
//!
//! Each station with `a_req < a_nominal` is remembered as a *constriction* (point, heading, `a_req`)
//! until every robot of the team has passed it (its centre more than `radius + margin` beyond the
//! constriction along the heading it was seen with), so `a` is restored only after the whole formation is
//! through, never while a follower is still between the obstacles (Figure 10's failure).

use super::obstacles::ObstacleSet;
use glam::DVec2;

/// A remembered narrow place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constriction {
    pub point: DVec2,
    /// Leader heading (unit) when it was seen.
    pub heading: DVec2,
    /// The `a` it allows, m.
    pub a_req: f64,
    /// Free width across the heading (left + right), m.
    pub width: f64,
}

/// What the sizing needs to know of the formation.
#[derive(Clone, Copy, Debug)]
pub struct SizingInput<'a> {
    pub leader: DVec2,
    /// Measuring stations ahead: (point, unit direction of travel there).
    pub stations: &'a [(DVec2, DVec2)],
    pub a_nominal: f64,
    /// Lateral extents per metre of `a` (left, right), from `formation::lateral_extent`.
    pub extent: (f64, f64),
    pub radius: f64,
    pub margin: f64,
    pub detection_radius: f64,
    /// Stations closer than this are merged, m.
    pub station_spacing: f64,
}

/// Measures the corridor ahead and appends new constrictions to `out` (merging with nearby ones).
pub fn sense(obstacles: &ObstacleSet, inp: &SizingInput, sensed: &mut Vec<usize>, out: &mut Vec<Constriction>) {
    sensed.clear();
    obstacles.for_each_within(inp.leader, inp.detection_radius, |i, _| sensed.push(i));
    if sensed.is_empty() {
        return;
    }
    let cap_l = inp.a_nominal * inp.extent.0 + inp.radius + inp.margin;
    let cap_r = inp.a_nominal * inp.extent.1 + inp.radius + inp.margin;
    for &(q, heading) in inp.stations {
        let left_dir = heading.perp();
        if sensed.iter().any(|&i| obstacles.shapes[i].contains(q)) {
            continue;
        }
        let cast = |dir: DVec2, cap: f64| {
            sensed
                .iter()
                .filter_map(|&i| obstacles.shapes[i].ray(q, dir, cap))
                .fold(f64::INFINITY, f64::min)
        };
        let l = cast(left_dir, cap_l);
        let r = cast(-left_dir, cap_r);
        if l.is_infinite() && r.is_infinite() {
            continue;
        }
        let need = inp.radius + inp.margin;
        let side = |free: f64, e: f64| {
            if free.is_finite() && e > 1e-9 {
                (free - need) / e
            } else {
                f64::INFINITY
            }
        };
        let a_req = side(l, inp.extent.0).min(side(r, inp.extent.1));
        if a_req >= inp.a_nominal {
            continue;
        }
        let c = Constriction {
            point: q,
            heading,
            a_req,
            width: l + r,
        };
        match out.iter_mut().find(|o| o.point.distance(q) < inp.station_spacing * 0.5) {
            Some(o) => {
                if a_req < o.a_req {
                    *o = c;
                }
            }
            None => out.push(c),
        }
    }
}

/// Whether the robot at `p` has passed `c` (centre `clear` m beyond it along its heading).
pub fn passed(c: &Constriction, p: DVec2, clear: f64) -> bool {
    (p - c.point).dot(c.heading) > clear
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::formation::lateral_extent;
    use crate::sim::scenario::Obstacle;

    fn gap(width: f64) -> ObstacleSet {
        let h = width / 2.0;
        ObstacleSet::new(&[
            Obstacle::Polygon {
                points: vec![[-1.0, h], [1.0, h], [1.0, h + 1.0], [-1.0, h + 1.0]],
            },
            Obstacle::Polygon {
                points: vec![[-1.0, -h - 1.0], [1.0, -h - 1.0], [1.0, -h], [-1.0, -h]],
            },
        ])
    }

    fn stations(leader: DVec2) -> Vec<(DVec2, DVec2)> {
        (0..=10)
            .map(|k| (leader + DVec2::X * (k as f64 * 0.1), DVec2::X))
            .collect()
    }

    fn input(leader: DVec2, stations: &[(DVec2, DVec2)]) -> SizingInput<'_> {
        SizingInput {
            leader,
            stations,
            a_nominal: 1.0,
            extent: lateral_extent(2),
            radius: 0.175,
            margin: 0.05,
            detection_radius: 1.07,
            station_spacing: 0.1,
        }
    }

    #[test]
    fn a_gap_asks_for_the_size_that_fits_it() {
        // The experiment's gap: 0.55 sqrt(3) + 2 (0.175 + 0.05) = 1.4026 m.
        let obstacles = gap(1.4026);
        let mut out = Vec::new();
        let st = stations(DVec2::new(-1.5, 0.0));
        sense(
            &obstacles,
            &input(DVec2::new(-1.5, 0.0), &st),
            &mut Vec::new(),
            &mut out,
        );
        let a = out.iter().map(|c| c.a_req).fold(f64::INFINITY, f64::min);
        assert!((a - 0.55).abs() < 1e-4, "a_req {a}");
        assert!(out.iter().all(|c| (c.width - 1.4026).abs() < 1e-4));
        // Nothing sensed from far away.
        let mut far = Vec::new();
        let st = stations(DVec2::new(-5.0, 0.0));
        sense(
            &obstacles,
            &input(DVec2::new(-5.0, 0.0), &st),
            &mut Vec::new(),
            &mut far,
        );
        assert!(far.is_empty());
    }

    #[test]
    fn a_wide_gap_does_not_constrain() {
        let mut out = Vec::new();
        let st = stations(DVec2::new(-1.5, 0.0));
        sense(&gap(3.0), &input(DVec2::new(-1.5, 0.0), &st), &mut Vec::new(), &mut out);
        assert!(out.is_empty(), "{out:?}");
    }

    #[test]
    fn constriction_is_passed_only_beyond_it() {
        let c = Constriction {
            point: DVec2::ZERO,
            heading: DVec2::X,
            a_req: 0.5,
            width: 1.0,
        };
        assert!(!passed(&c, DVec2::new(0.1, 0.0), 0.2));
        assert!(passed(&c, DVec2::new(0.3, 5.0), 0.2));
    }
}
