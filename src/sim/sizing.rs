//! Variable formation size (docs/METHOD.md §4, Figure 4, conditions 1-5): what `a` a gap allows.
//!
//! The leader senses obstacles whose boundary is within its detection radius `d_r`. At stations at the
//! multiples of `station_spacing` of arc length along its path, from the last one at or behind its
//! projection on the path out to `safe_range` ahead (the path, not the heading: the leader is about to
//! turn where the path turns; fixed stations on a static map are measured once, see [`StationView`],
//! and only the sensed obstacles' hits are used), it casts rays to the left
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
//!
//! Moving obstacles are not in the stations' views (those are measured once): each step,
//! [`moving_need`] casts the stations' rays against every sensed moving obstacle where its velocity
//! puts it when the leader reaches the station, together with the static hits there. What they allow
//! lowers the target size only while it lasts (nothing is remembered), and a moving obstacle on the
//! path, or leaving less than one robot's width, makes the leader wait for it (docs/METHOD.md §4.5).

use super::obstacle_set::{ObstacleSet, WithinProbes};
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
pub struct SizingInput {
    pub leader: DVec2,
    pub a_nominal: f64,
    /// Lateral extents per metre of `a` (left, right), from `formation::lateral_extent`.
    pub extent: (f64, f64),
    pub radius: f64,
    pub margin: f64,
    pub detection_radius: f64,
    /// Stations closer than this are merged, m.
    pub station_spacing: f64,
}

impl SizingInput {
    /// The `a` one side allows with `free` m clear of the path and a lateral extent of `e` per metre
    /// of `a` (condition 5): infinite where nothing was hit or the side has no follower.
    pub fn side_allows(&self, free: f64, e: f64) -> f64 {
        if free.is_finite() && e > 1e-9 {
            (free - (self.radius + self.margin)) / e
        } else {
            f64::INFINITY
        }
    }

    /// How far each side's ray needs to look (left, right), m: beyond this a side does not constrain.
    pub fn caps(&self) -> (f64, f64) {
        let need = self.radius + self.margin;
        (
            self.a_nominal * self.extent.0 + need,
            self.a_nominal * self.extent.1 + need,
        )
    }
}

/// One obstacle as seen from a station: whether it holds the station, and its distance along each ray.
#[derive(Clone, Copy, Debug, PartialEq)]
struct StationHit {
    obstacle: u32,
    inside: bool,
    /// Distance to the boundary along the left / right ray (infinite when not hit within the cap), m.
    left: f64,
    right: f64,
}

/// What one measuring station sees of *every* obstacle. The map is static, so a station on the path is
/// measured once and its view reused at every step (`sense` keeps only the obstacles the leader senses).
#[derive(Clone, Debug, PartialEq)]
pub struct StationView {
    pub point: DVec2,
    /// Unit direction of travel at the station.
    pub dir: DVec2,
    hits: Vec<StationHit>,
}

impl StationView {
    /// Casts the station's rays (`caps` from [`SizingInput::caps`]) against every obstacle that may
    /// lie within their reach (all of a small map), the hits in obstacle order.
    pub fn measure(obstacles: &ObstacleSet, point: DVec2, dir: DVec2, caps: (f64, f64)) -> Self {
        let left_dir = dir.perp();
        let (left_end, right_end) = (point + left_dir * caps.0, point - left_dir * caps.1);
        let mut hits = Vec::new();
        obstacles.for_each_candidate(
            point.min(left_end).min(right_end),
            point.max(left_end).max(right_end),
            |i| {
                if obstacles.is_moving(i) {
                    return;
                }
                let shape = &obstacles.shapes[i];
                let hit = StationHit {
                    obstacle: i as u32,
                    inside: shape.contains(point),
                    left: shape.ray(point, left_dir, caps.0).unwrap_or(f64::INFINITY),
                    right: shape.ray(point, -left_dir, caps.1).unwrap_or(f64::INFINITY),
                };
                if hit.inside || hit.left.is_finite() || hit.right.is_finite() {
                    hits.push(hit);
                }
            },
        );
        hits.sort_unstable_by_key(|h| h.obstacle);
        Self { point, dir, hits }
    }
}

/// Measures the corridor at `views` (the stations ahead) against the obstacles the leader senses and
/// appends new constrictions to `out` (merging with nearby ones). `sensed` receives the sensed indices.
pub fn sense(
    obstacles: &ObstacleSet,
    inp: &SizingInput,
    views: &[StationView],
    probes: &mut WithinProbes,
    sensed: &mut Vec<usize>,
    out: &mut Vec<Constriction>,
) {
    sense_obstacles(obstacles, inp, probes, sensed);
    constrict(inp, views, sensed, out);
}

/// The first half of [`sense`]: `sensed` receives the indices (in order) of the obstacles within the
/// detection radius of the leader.
pub fn sense_obstacles(obstacles: &ObstacleSet, inp: &SizingInput, probes: &mut WithinProbes, sensed: &mut Vec<usize>) {
    sensed.clear();
    obstacles.indices_within(probes, inp.leader, inp.detection_radius, sensed);
}

/// The second half of [`sense`]: the constrictions at `views` against the `sensed` obstacles, merged
/// into `out`. Returns whether `out` changed; it depends on nothing but its arguments (the leader's
/// position only enters through `sensed`), so a call that changed nothing changes nothing again on the
/// same views, sensed obstacles and `out` (see [`SenseMemo`]).
pub fn constrict(inp: &SizingInput, views: &[StationView], sensed: &[usize], out: &mut Vec<Constriction>) -> bool {
    if sensed.is_empty() {
        return false;
    }
    // `sensed` is in index order; a bit mask answers "is it sensed?" for the first 64 obstacles.
    let mask = sensed.iter().filter(|&&i| i < 64).fold(0u64, |m, &i| m | (1 << i));
    let is_sensed = |i: usize| {
        if i < 64 {
            mask & (1 << i) != 0
        } else {
            sensed.binary_search(&i).is_ok()
        }
    };
    let side = |free: f64, e: f64| inp.side_allows(free, e);
    let mut changed = false;
    for view in views {
        let (mut inside, mut l, mut r) = (false, f64::INFINITY, f64::INFINITY);
        for h in view.hits.iter().filter(|h| is_sensed(h.obstacle as usize)) {
            inside |= h.inside;
            l = l.min(h.left);
            r = r.min(h.right);
        }
        if inside || (l.is_infinite() && r.is_infinite()) {
            continue;
        }
        let a_req = side(l, inp.extent.0).min(side(r, inp.extent.1));
        if a_req >= inp.a_nominal {
            continue;
        }
        let q = view.point;
        let c = Constriction {
            point: q,
            heading: view.dir,
            a_req,
            width: l + r,
        };
        match out.iter_mut().find(|o| o.point.distance(q) < inp.station_spacing * 0.5) {
            Some(o) => {
                if a_req < o.a_req {
                    *o = c;
                    changed = true;
                }
            }
            None => {
                out.push(c);
                changed = true;
            }
        }
    }
    changed
}

/// What the moving obstacles allow at the stations ahead this step ([`moving_need`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovingNeed {
    /// The smallest `a` a station allows where a moving obstacle is among its hits (infinite when none).
    pub a_req: f64,
    /// Where a moving obstacle will hold the path, or leave less than `robot_width` of it, when the
    /// leader gets there: the leader waits.
    pub wait_at: Option<DVec2>,
}

impl MovingNeed {
    /// Nothing moving in sight.
    pub const NONE: Self = Self {
        a_req: f64::INFINITY,
        wait_at: None,
    };
}

/// [`MovingNeed`] at `views` (the stations ahead, station `k` at arc length `(first + k) spacing`,
/// the leader's projection at `s_leader`, driving at `speed`): each sensed moving obstacle is moved by
/// its velocity times the time the leader takes to reach the station (at most `horizon` s), and the
/// station's rays are cast against it and the static obstacles the leader senses.
#[allow(clippy::too_many_arguments)]
pub fn moving_need(
    obstacles: &ObstacleSet,
    inp: &SizingInput,
    views: &[StationView],
    sensed: &[usize],
    first: usize,
    (s_leader, speed, horizon): (f64, f64, f64),
    robot_width: f64,
) -> MovingNeed {
    let mut need = MovingNeed::NONE;
    let movers = || sensed.iter().copied().filter(|&i| obstacles.is_moving(i));
    if movers().next().is_none() {
        return need;
    }
    let caps = inp.caps();
    let side = |free: f64, e: f64| inp.side_allows(free, e);
    for (k, view) in views.iter().enumerate() {
        let s_station = (first + k) as f64 * inp.station_spacing;
        let t = ((s_station - s_leader).max(0.0) / speed.max(1e-6)).min(horizon);
        let (mut inside, mut l, mut r, mut moved) = (false, f64::INFINITY, f64::INFINITY, false);
        let left = view.dir.perp();
        for i in movers() {
            let shape = &obstacles.shapes[i];
            // The obstacle moved by `v t` is the station moved by `-v t` against it.
            let at = view.point - obstacles.velocity_of(i) * t;
            let hit_l = shape.ray(at, left, caps.0);
            let hit_r = shape.ray(at, -left, caps.1);
            let holds = shape.contains(at);
            moved |= holds || hit_l.is_some() || hit_r.is_some();
            inside |= holds;
            l = l.min(hit_l.unwrap_or(f64::INFINITY));
            r = r.min(hit_r.unwrap_or(f64::INFINITY));
        }
        if !moved {
            continue;
        }
        // A station inside a static obstacle is skipped, as `constrict` skips it.
        let mut fixed_inside = false;
        for h in view
            .hits
            .iter()
            .filter(|h| sensed.binary_search(&(h.obstacle as usize)).is_ok())
        {
            fixed_inside |= h.inside;
            l = l.min(h.left);
            r = r.min(h.right);
        }
        if fixed_inside {
            continue;
        }
        if inside || l + r < robot_width {
            need.wait_at.get_or_insert(view.point);
            continue;
        }
        need.a_req = need.a_req.min(side(l, inp.extent.0).min(side(r, inp.extent.1)));
    }
    need
}

/// Remembers a [`constrict`] call that changed nothing, so that the next one on the same stations, sensed
/// obstacles and constrictions can be skipped: it would change nothing either.
#[derive(Clone, Debug, Default)]
pub struct SenseMemo {
    /// The stations' indices, the sensed obstacles and how many constrictions there were; `None` when
    /// nothing is remembered.
    stations: Option<std::ops::Range<usize>>,
    sensed: Vec<usize>,
    constrictions: usize,
}

impl SenseMemo {
    /// Whether a [`constrict`] call on these stations (indices into a list of views that only grows),
    /// sensed obstacles and constrictions would change nothing. Constrictions must only ever have been
    /// removed since the call remembered (their number tells), and the views must be the same.
    pub fn unchanged(&self, stations: &std::ops::Range<usize>, sensed: &[usize], constrictions: usize) -> bool {
        self.stations.as_ref() == Some(stations) && self.sensed == sensed && self.constrictions == constrictions
    }

    /// Remembers a call that changed nothing, or forgets when `changed`.
    pub fn record(&mut self, changed: bool, stations: &std::ops::Range<usize>, sensed: &[usize], constrictions: usize) {
        if changed {
            self.forget();
        } else {
            self.stations = Some(stations.clone());
            self.sensed.clear();
            self.sensed.extend_from_slice(sensed);
            self.constrictions = constrictions;
        }
    }

    /// Forgets the remembered call (the views or the inputs of the sizing changed).
    pub fn forget(&mut self) {
        self.stations = None;
    }
}

/// Whether the robot at `p` has passed `c` (centre `clear` m beyond it along its heading).
pub fn passed(c: &Constriction, p: DVec2, clear: f64) -> bool {
    (p - c.point).dot(c.heading) > clear
}

/// Forgets constrictions once they are passed by all of a team's points ([`Self::forget_passed`]),
/// cheaply: it remembers which point was found short of each constriction (its blocker) and by how far,
/// so that a step in which no blocker can have moved past one of its constrictions checks nothing.
#[derive(Clone, Debug, Default)]
pub struct Forgetting {
    /// The blocker of each constriction: an index into the points (a hint, see below).
    short: Vec<usize>,
    /// Where each point was at the last full check, and how far it may move from there before it could
    /// pass one of the constrictions it blocks (infinite when it blocks none); `at` is empty when nothing
    /// is remembered.
    at: Vec<DVec2>,
    room: Vec<f64>,
}

impl Forgetting {
    /// Forgets the blockers' rooms (a constriction was added or replaced: it must be checked).
    pub fn forget(&mut self) {
        self.at.clear();
    }

    /// Forgets (keeping the others in order) every constriction that all `points` (the leader, the
    /// followers, the slots of the full-size formation, checked in that order) have [`passed`]; returns
    /// whether any was forgotten. [`Self::forget`] must have been called since any constriction was
    /// added or replaced.
    ///
    /// Exact, whatever is remembered: a constriction is kept as long as one point has not passed it.
    /// Each constriction's blocker is checked first; if it has passed, all points are checked in order.
    /// A blocker that has moved less than its room since the last full check is still short of every
    /// constriction it blocks, so then nothing is checked: `passed` is `s > clear` for the computed
    /// `s = (p - c.point) . c.heading`, which moves by at most the distance moved (the heading is a unit
    /// vector) plus its rounding, and the room is the margin `clear - s` less a rounding allowance
    /// far above that.
    pub fn forget_passed(&mut self, out: &mut Vec<Constriction>, points: &[DVec2], clear: f64) -> bool {
        let count = points.len();
        if self.short.len() == out.len()
            && self.at.len() == count
            && points
                .iter()
                .zip(&self.at)
                .zip(&self.room)
                .all(|((p, at), &room)| room == f64::INFINITY || p.distance(*at) * (1.0 + 1e-9) < room)
        {
            return false;
        }
        self.short.resize(out.len(), 0);
        self.at.clear();
        self.at.extend_from_slice(points);
        self.room.clear();
        self.room.resize(count, f64::INFINITY);
        let margin = |c: &Constriction, k: usize| clear - (points[k] - c.point).dot(c.heading);
        let mut gone = false;
        for (c, hint) in out.iter().zip(self.short.iter_mut()) {
            // `passed` is `clear - s < 0`: a blocker has a margin of at least 0.
            let blocker = if *hint < count && margin(c, *hint) >= 0.0 {
                Some(*hint)
            } else {
                (0..count).find(|&k| !passed(c, points[k], clear))
            };
            match blocker {
                Some(k) => {
                    *hint = k;
                    let rounding = 1e-9 * (1.0 + points[k].abs().max_element() + c.point.abs().max_element());
                    let room = margin(c, k) - rounding;
                    // A NaN room (NaN coordinates) never lets a check be skipped.
                    if room < self.room[k] || room.is_nan() {
                        self.room[k] = room;
                    }
                }
                None => {
                    // Passed by all: marked for removal (`count` is no point's index).
                    *hint = count;
                    gone = true;
                }
            }
        }
        if gone {
            let short = &self.short;
            let mut i = 0;
            out.retain(|_| {
                i += 1;
                short[i - 1] < count
            });
            self.short.retain(|&k| k < count);
        }
        gone
    }
}

/// What the sizing reads of the constrictions every step: the smallest `a` they allow (at most the
/// nominal one) and the narrowest width. Remembered until the list changes: [`Self::forget`] must be
/// called whenever a constriction is added, replaced or removed (its number and the nominal `a` are
/// checked too).
#[derive(Clone, Debug, Default)]
pub struct Limits {
    /// The nominal `a` (its bits) and the number of constrictions the values were computed with.
    key: Option<(u64, usize)>,
    need: f64,
    narrowest: f64,
}

impl Limits {
    /// `(need, narrowest)`: the folds `min(a_nominal, a_req...)` and `min(inf, width...)` over `out`.
    pub fn get(&mut self, a_nominal: f64, out: &[Constriction]) -> (f64, f64) {
        let key = (a_nominal.to_bits(), out.len());
        if self.key != Some(key) {
            self.need = out.iter().map(|c| c.a_req).fold(a_nominal, f64::min);
            self.narrowest = out.iter().map(|c| c.width).fold(f64::INFINITY, f64::min);
            self.key = Some(key);
        }
        (self.need, self.narrowest)
    }

    /// Forgets the values (the constrictions changed).
    pub fn forget(&mut self) {
        self.key = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::formation::lateral_extent;
    use crate::sim::scenario::Obstacle;

    fn gap(width: f64) -> ObstacleSet {
        let h = width / 2.0;
        ObstacleSet::new(&[
            Obstacle::polygon(vec![[-1.0, h], [1.0, h], [1.0, h + 1.0], [-1.0, h + 1.0]]),
            Obstacle::polygon(vec![[-1.0, -h - 1.0], [1.0, -h - 1.0], [1.0, -h], [-1.0, -h]]),
        ])
    }

    fn input(leader: DVec2) -> SizingInput {
        SizingInput {
            leader,
            a_nominal: 1.0,
            extent: lateral_extent(2),
            radius: 0.175,
            margin: 0.05,
            detection_radius: 1.07,
            station_spacing: 0.1,
        }
    }

    /// Senses from `leader` with stations every 0.1 m up to 1 m ahead along +x.
    fn sense_from(obstacles: &ObstacleSet, leader: DVec2) -> Vec<Constriction> {
        let inp = input(leader);
        let views: Vec<StationView> = (0..=10)
            .map(|k| StationView::measure(obstacles, leader + DVec2::X * (k as f64 * 0.1), DVec2::X, inp.caps()))
            .collect();
        let mut out = Vec::new();
        sense(
            obstacles,
            &inp,
            &views,
            &mut WithinProbes::default(),
            &mut Vec::new(),
            &mut out,
        );
        out
    }

    #[test]
    fn a_gap_asks_for_the_size_that_fits_it() {
        // The experiment's gap: 0.55 sqrt(3) + 2 (0.175 + 0.05) = 1.4026 m.
        let obstacles = gap(1.4026);
        let out = sense_from(&obstacles, DVec2::new(-1.5, 0.0));
        let a = out.iter().map(|c| c.a_req).fold(f64::INFINITY, f64::min);
        assert!((a - 0.55).abs() < 1e-4, "a_req {a}");
        assert!(out.iter().all(|c| (c.width - 1.4026).abs() < 1e-4));
        // Nothing sensed from far away.
        assert!(sense_from(&obstacles, DVec2::new(-5.0, 0.0)).is_empty());
    }

    #[test]
    fn constricting_again_changes_nothing() {
        let obstacles = gap(1.4026);
        let inp = input(DVec2::new(-1.5, 0.0));
        let views: Vec<StationView> = (0..=10)
            .map(|k| {
                StationView::measure(
                    &obstacles,
                    inp.leader + DVec2::X * (k as f64 * 0.1),
                    DVec2::X,
                    inp.caps(),
                )
            })
            .collect();
        let mut sensed = Vec::new();
        sense_obstacles(&obstacles, &inp, &mut WithinProbes::default(), &mut sensed);
        let mut out = Vec::new();
        assert!(constrict(&inp, &views, &sensed, &mut out));
        let first = out.clone();
        assert!(!constrict(&inp, &views, &sensed, &mut out));
        assert_eq!(out, first);
        let mut memo = SenseMemo::default();
        let stations = 0..views.len();
        assert!(!memo.unchanged(&stations, &sensed, out.len()));
        memo.record(false, &stations, &sensed, out.len());
        assert!(memo.unchanged(&stations, &sensed, out.len()));
        assert!(
            !memo.unchanged(&stations, &sensed, out.len() - 1),
            "a forgotten constriction may come back"
        );
        memo.forget();
        assert!(!memo.unchanged(&stations, &sensed, out.len()));
    }

    #[test]
    fn a_wide_gap_does_not_constrain() {
        let out = sense_from(&gap(3.0), DVec2::new(-1.5, 0.0));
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

    #[test]
    fn remembered_forgetting_matches_the_plain_retain() {
        // Constrictions along a line, points walking past them at different speeds (and sometimes back),
        // some constrictions replaced and added on the way: what is remembered must never change what is
        // kept.
        let mut out: Vec<Constriction> = Vec::new();
        let mut plain: Vec<Constriction> = Vec::new();
        let mut forgetting = Forgetting::default();
        let clear = 0.2;
        let mut forgotten = 0;
        let mut limits = Limits::default();
        for step in 0..4000 {
            let t = step as f64 * 0.01;
            if step % 150 == 0 {
                let c = Constriction {
                    point: DVec2::new(t * 0.4 + 1.0, 0.1 * (t * 3.0).sin()),
                    heading: DVec2::from_angle(0.05 * (step % 7) as f64),
                    a_req: 0.5,
                    width: 1.0,
                };
                out.push(c);
                plain.push(c);
                forgetting.forget();
            }
            if step % 333 == 0 && !out.is_empty() {
                // A constriction replaced in place keeps its (now stale) hint.
                out[0].point.x += 0.3;
                plain[0].point.x += 0.3;
                forgetting.forget();
            }
            let points: Vec<DVec2> = (0..5)
                .map(|k| DVec2::new(t * (0.3 + 0.05 * k as f64) - 0.5 * (t * (1.0 + k as f64)).sin(), 0.0))
                .collect();
            let before = out.len();
            let gone = forgetting.forget_passed(&mut out, &points, clear);
            assert_eq!(gone, out.len() < before);
            forgotten += before - out.len();
            plain.retain(|c| !points.iter().all(|&p| passed(c, p, clear)));
            assert_eq!(out, plain, "at step {step}");
            if gone || step % 150 == 0 || step % 333 == 0 {
                limits.forget();
            }
            let need = plain.iter().map(|c| c.a_req).fold(0.8, f64::min);
            let narrowest = plain.iter().map(|c| c.width).fold(f64::INFINITY, f64::min);
            assert_eq!(limits.get(0.8, &out), (need, narrowest), "at step {step}");
        }
        assert!(
            forgotten > 10 && !out.is_empty(),
            "{forgotten} forgotten, {} kept",
            out.len()
        );
    }
}
