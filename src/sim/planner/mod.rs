//! The leader's planner: a path from the leader to its team's `goal` on the map, for the
//! path follower (`leader::Path`) to drive like a path written in the scenario.
//!
//! How it plans:
//! 1. **Clearances.** A grid of `planner.resolution` cells over the planning area holds each centre's
//!    exact distance to the nearest obstacle ([`grid`]).
//! 2. **Passage classes.** A cell is a [`Passage`]: `Full` where the formation at `formation.a`
//!    fits beside a leader on it (clearance at least `a e + radius + margin`, `e` the formation's
//!    widest lateral extent per metre of `a`, the sizing's rule), `Shrunk` where it fits at its
//!    smallest `a`, `Column` where one robot with its margin fits (only with
//!    `formation.column_fallback`), else not passable. Each threshold has the cell's half diagonal
//!    added, so every point within a cell has at least its class's clearance.
//! 3. **Search.** A* over the cells ([`search`]), a metre costing 1 in a `Full` cell,
//!    `planner.shrink_cost` in a `Shrunk` one and `planner.column_cost` in a `Column` one: the plan
//!    prefers passages the formation fits at full size, then shrunk, then in a column, and detours
//!    as far as those costs say to keep the better one.
//! 4. **Shortcuts.** The chain of cell centres is pulled straight: from each kept point, the next one
//!    is the farthest along the chain that a straight segment reaches through passable cells at no
//!    more cost than the chain between them and through no narrower class than the chain passes
//!    there (every cell the segment touches is walked). The leader gets long segments instead of a
//!    staircase; round an obstacle's corner, where the inflated corner is an arc, a few short ones.
//! 5. **Corners.** The path follower rounds each corner into an arc of `leader.corner_radius`; an
//!    arc cuts inside its corner, so at each corner the radius is halved until the arc's chords
//!    cross no cell narrower than the two segments beside it (0, a sharp corner, always passes).
//!
//! A goal that no chain of passable cells reaches is a [`PlanError`] that names the passage width
//! the team needs; the World turns it into an error before the run (`vrcsim` exits 2) or, when the
//! map changes under a running team, a `blocked` stop with that reason.

pub mod grid;
mod search;

use super::leader::{CornerArc, Path};
use super::obstacle_set::ObstacleSet;
use glam::DVec2;
use grid::ClearanceGrid;

/// Most cells one planning grid may have (2000 x 2000: 4e6 cells, about 120 MB of search state).
pub const MAX_CELLS: f64 = 4e6;

/// Below this a corner's arc is not halved further but dropped (a sharp corner), m.
const MIN_ARC_RADIUS: f64 = 0.05;

/// How the formation passes a place, best first: what the plan prefers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Passage {
    /// The formation at full size fits.
    Full,
    /// Only a formation shrunk below full size fits (down to its smallest `a`).
    Shrunk,
    /// Only the column fits.
    Column,
}

impl Passage {
    /// Every class, best first.
    pub const ALL: [Self; 3] = [Self::Full, Self::Shrunk, Self::Column];

    /// The class in words, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Full => "the formation at full size",
            Self::Shrunk => "the formation at its smallest size",
            Self::Column => "the column",
        }
    }
}

/// The clearance each passage class needs of a leader's position, m, and whether the column is open.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub full: f64,
    pub shrunk: f64,
    pub column: f64,
    /// `formation.column_fallback`: without it a place only the column fits is not passable.
    pub column_allowed: bool,
}

impl Footprint {
    /// A formation of `extent` m per metre of `a` to its widest side, at full size `a` and smallest
    /// `a_floor`, of robots `body` m across with their margin (`radius + margin`).
    pub fn of(a: f64, a_floor: f64, extent: f64, body: f64, column_allowed: bool) -> Self {
        Self {
            full: a * extent + body,
            shrunk: a_floor.min(a) * extent + body,
            column: body,
            column_allowed,
        }
    }

    /// The clearance class `p` needs, m.
    pub fn clearance(&self, p: Passage) -> f64 {
        match p {
            Passage::Full => self.full,
            Passage::Shrunk => self.shrunk,
            Passage::Column => self.column,
        }
    }

    /// The narrowest class the team may use.
    pub fn narrowest(&self) -> Passage {
        if self.column_allowed {
            Passage::Column
        } else {
            Passage::Shrunk
        }
    }

    /// The best class a place of `clearance` m is, within `slack` m; `None` where none is.
    fn class(&self, clearance: f64, slack: f64) -> Option<Passage> {
        Passage::ALL
            .into_iter()
            .filter(|&p| p <= self.narrowest())
            .find(|&p| clearance >= self.clearance(p) + slack)
    }
}

/// What one plan is asked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    pub start: DVec2,
    pub goal: DVec2,
    /// The planning area's lower-left and upper-right corners, m: the plan stays inside.
    pub min: DVec2,
    pub max: DVec2,
    /// `planner.resolution`, m.
    pub resolution: f64,
    pub footprint: Footprint,
    /// `planner.shrink_cost`, `planner.column_cost`.
    pub shrink_cost: f64,
    pub column_cost: f64,
    /// `leader.corner_radius`, m.
    pub corner_radius: f64,
}

impl Request {
    /// The cost of a metre in a place of class `p`.
    fn cost(&self, p: Passage) -> f64 {
        match p {
            Passage::Full => 1.0,
            Passage::Shrunk => self.shrink_cost,
            Passage::Column => self.column_cost,
        }
    }
}

/// A planned path: the leader's start, its corners and the goal, with each corner's arc radius.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub start: DVec2,
    /// The corners after the start, then the goal.
    pub waypoints: Vec<DVec2>,
    /// The arc radius at each point of `[start, waypoints..]`, m (0 at the ends and sharp corners).
    pub radii: Vec<f64>,
    /// The narrowest class of place the path passes.
    pub narrowest: Passage,
    /// Its cost (metres weighted by class, [`Request`]).
    pub cost: f64,
}

impl Plan {
    /// The path the leader follows: the corners rounded by their radii.
    pub fn path(&self) -> Path {
        let points: Vec<[f64; 2]> = self.waypoints.iter().map(|p| p.to_array()).collect();
        Path::rounded_each(self.start, &points, |i| self.radii[i])
    }

    /// The sharp polyline `[start, waypoints..]`.
    pub fn polyline(&self) -> impl Iterator<Item = DVec2> + '_ {
        std::iter::once(self.start).chain(self.waypoints.iter().copied())
    }
}

/// Why no plan was made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error(
        "the planning grid over {width:.1} x {height:.1} m at planner.resolution = {resolution} m would have \
         {cells:.3e} cells, more than {MAX_CELLS:e}: raise planner.resolution or give a smaller [map]"
    )]
    TooLarge {
        width: f64,
        height: f64,
        resolution: f64,
        cells: f64,
    },
    #[error("the {what} ({:.2}, {:.2}) is outside the planning area [{:.2}, {:.2}] x [{:.2}, {:.2}] m: move it onto the map or widen [map]", at.x, at.y, min.x, max.x, min.y, max.y)]
    Outside {
        what: &'static str,
        at: DVec2,
        min: DVec2,
        max: DVec2,
    },
    #[error("the leader at ({:.2}, {:.2}) is inside obstacles[{obstacle}]: no path leads out", at.x, at.y)]
    StartInside { at: DVec2, obstacle: usize },
    #[error(
        "the goal ({:.2}, {:.2}) is {} obstacles[{obstacle}] ({:.3} m from its boundary) and the leader needs \
         {need:.3} m of room (robot.radius + formation.margin): move the goal into the open",
        at.x, at.y, if *distance < 0.0 { "inside" } else { "too close to" }, distance.abs()
    )]
    GoalBlocked {
        at: DVec2,
        obstacle: usize,
        distance: f64,
        need: f64,
    },
    #[error(
        "no passage {width:.3} m wide (what {} needs, at planner.resolution = {resolution} m) connects the leader \
         at ({:.2}, {:.2}) with the goal ({:.2}, {:.2}): widen a passage, move the goal{}",
        narrowest.describe(), start.x, start.y, goal.x, goal.y,
        if *narrowest == Passage::Column { "" } else { ", or turn formation.column_fallback on" }
    )]
    Unreachable {
        start: DVec2,
        goal: DVec2,
        /// The width of the narrowest passage the team may use, m.
        width: f64,
        narrowest: Passage,
        resolution: f64,
    },
}

/// Plans a path for `req` on `obstacles`.
pub fn plan(obstacles: &ObstacleSet, req: &Request) -> Result<Plan, PlanError> {
    let h = req.resolution;
    let cells = ClearanceGrid::cells(req.min, req.max, h);
    if cells > MAX_CELLS {
        let span = req.max - req.min;
        return Err(PlanError::TooLarge {
            width: span.x,
            height: span.y,
            resolution: h,
            cells,
        });
    }
    let fp = &req.footprint;
    if let Some((obstacle, distance)) = obstacles.nearest(req.goal)
        && distance < fp.column
    {
        return Err(PlanError::GoalBlocked {
            at: req.goal,
            obstacle,
            distance,
            need: fp.column,
        });
    }
    if let Some((obstacle, distance)) = obstacles.nearest(req.start)
        && distance < 0.0
    {
        return Err(PlanError::StartInside {
            at: req.start,
            obstacle,
        });
    }
    // Past the full-size clearance and the slack every cell is `Full`: nothing farther matters.
    let reach = fp.full + h * std::f64::consts::FRAC_1_SQRT_2 + 1e-3;
    let grid = ClearanceGrid::build(obstacles, req.min, req.max, h, reach);
    let outside = |what, at| PlanError::Outside {
        what,
        at,
        min: req.min,
        max: req.max,
    };
    let start_cell = grid.cell_of(req.start).ok_or_else(|| outside("leader", req.start))?;
    let goal_cell = grid.cell_of(req.goal).ok_or_else(|| outside("goal", req.goal))?;
    let slack = grid.slack();
    let mut class: Vec<Option<Passage>> = grid.clearance.iter().map(|&c| fp.class(f64::from(c), slack)).collect();
    // The leader is where it is and the goal has its room (checked above): their own cells are
    // passable whatever their centres' clearance.
    for end in [start_cell, goal_cell] {
        class[end] = class[end].or(Some(fp.narrowest()));
    }
    let cost: Vec<Option<f32>> = class.iter().map(|c| c.map(|p| req.cost(p) as f32)).collect();
    let chain = search::astar(&grid, &cost, start_cell, goal_cell).ok_or(PlanError::Unreachable {
        start: req.start,
        goal: req.goal,
        width: 2.0 * fp.clearance(fp.narrowest()),
        narrowest: fp.narrowest(),
        resolution: h,
    })?;
    let mut points = vec![req.start];
    points.extend(
        chain
            .iter()
            .skip(1)
            .take(chain.len().saturating_sub(2))
            .map(|&c| grid.centre(c)),
    );
    points.push(req.goal);
    points.dedup_by(|b, a| a.distance(*b) < 1e-6);
    let judge = Judge {
        grid: &grid,
        class: &class,
        req,
    };
    let polyline = judge.shortcut(&points);
    let radii = judge.corner_radii(&polyline);
    let (cost, narrowest) = polyline
        .windows(2)
        .filter_map(|w| judge.segment(w[0], w[1]))
        .fold((0.0, Passage::Full), |(c, n), (sc, sn)| (c + sc, n.max(sn)));
    Ok(Plan {
        start: req.start,
        waypoints: polyline[1..].to_vec(),
        radii,
        narrowest,
        cost,
    })
}

/// What a straight segment costs on the planning grid, and how narrow a place it passes.
struct Judge<'a> {
    grid: &'a ClearanceGrid,
    class: &'a [Option<Passage>],
    req: &'a Request,
}

impl Judge<'_> {
    /// The cost of the segment `a`-`b` and the narrowest class it touches; `None` where it touches a
    /// cell that is not passable or leaves the grid. A cell the segment only touches at a corner
    /// (length 0) is skipped: that point lies in the next cell too.
    fn segment(&self, a: DVec2, b: DVec2) -> Option<(f64, Passage)> {
        let (mut cost, mut worst) = (0.0, Passage::Full);
        let tiny = 1e-9 * self.grid.h;
        let through = self.grid.walk(a, b, |cell, length| {
            if length <= tiny {
                return true;
            }
            let Some(p) = self.class[cell] else { return false };
            cost += length * self.req.cost(p);
            worst = worst.max(p);
            true
        });
        through.then_some((cost, worst))
    }

    /// `points` pulled straight (step 4 of the module's list): the first and last kept, and from each
    /// kept point the farthest next one whose segment costs no more than the chain to it and touches
    /// no class narrower than the chain does.
    fn shortcut(&self, points: &[DVec2]) -> Vec<DVec2> {
        // Per point: the chain's cost up to it; per edge: the narrowest class it touches.
        let mut along = vec![0.0];
        let mut edge = Vec::with_capacity(points.len());
        for w in points.windows(2) {
            let (c, p) = self.segment(w[0], w[1]).unwrap_or((f64::INFINITY, Passage::Column));
            along.push(along.last().expect("starts with 0") + c);
            edge.push(p);
        }
        let mut out = vec![points[0]];
        let mut i = 0;
        while i + 1 < points.len() {
            let mut j = i + 1;
            let mut worst = edge[i];
            while j + 1 < points.len() {
                let chain = worst.max(edge[j]);
                match self.segment(points[i], points[j + 1]) {
                    Some((c, p)) if p <= chain && c <= along[j + 1] - along[i] + 1e-9 => {
                        worst = chain;
                        j += 1;
                    }
                    _ => break,
                }
            }
            out.push(points[j]);
            i = j;
        }
        out
    }

    /// The arc radius at each point of `polyline` (step 5): `leader.corner_radius`, halved until the
    /// arc's chords touch no class narrower than the two segments beside the corner, 0 at the ends.
    fn corner_radii(&self, polyline: &[DVec2]) -> Vec<f64> {
        let last = polyline.len().saturating_sub(1);
        (0..polyline.len())
            .map(|i| {
                if i == 0 || i == last {
                    0.0
                } else {
                    self.corner_radius(polyline, i)
                }
            })
            .collect()
    }

    /// The radius of corner `i` of `polyline` (step 5): `leader.corner_radius`, halved until the
    /// arc's chords touch no class narrower than the two segments beside the corner.
    fn corner_radius(&self, polyline: &[DVec2], i: usize) -> f64 {
        let legs = [(i - 1, i), (i, i + 1)]
            .iter()
            .filter_map(|&(a, b)| self.segment(polyline[a], polyline[b]))
            .map(|(_, p)| p)
            .fold(Passage::Full, Passage::max);
        let mut r = self.req.corner_radius;
        while r > 0.0 {
            let Some(arc) = CornerArc::at(polyline, i, r) else {
                break;
            };
            let chords: Vec<DVec2> = arc.samples().map(|(p, _, _)| p).collect();
            let fits = chords
                .windows(2)
                .all(|w| self.segment(w[0], w[1]).is_some_and(|(_, p)| p <= legs));
            if fits {
                break;
            }
            r = if r * 0.5 >= MIN_ARC_RADIUS { r * 0.5 } else { 0.0 };
        }
        r
    }
}
