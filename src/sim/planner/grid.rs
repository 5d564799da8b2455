//! The planner's map: a grid of square cells over the planning area, each holding the signed
//! distance from its centre to the nearest obstacle (capped at `reach`), and the straight-line walk
//! across its cells that the search and the shortcuts share.
//!
//! The distances are exact at the centres (each obstacle's own distance query), not a distance
//! transform of an occupancy raster: a transform's cells are off by up to a cell's diagonal, which at
//! 0.1 m cells is half a robot's margin. Each obstacle visits only the cells within `reach` of its
//! bounding box, so the work grows with the obstacles' area and outline, not with cells x obstacles,
//! and cells farther than `reach` from everything are left at `reach` (every passage class is
//! decided within it).

use super::super::obstacle_set::ObstacleSet;
use glam::DVec2;

/// Clearances at cell centres over a rectangle of the map.
#[derive(Clone, Debug)]
pub struct ClearanceGrid {
    /// The lower-left corner of cell (0, 0), m.
    pub origin: DVec2,
    /// A cell's side, m.
    pub h: f64,
    pub nx: usize,
    pub ny: usize,
    /// Per cell (row-major from the lower left): the signed distance from its centre to the nearest
    /// obstacle, m, at most `reach`.
    pub clearance: Vec<f32>,
}

impl ClearanceGrid {
    /// The number of cells a grid of side `h` over `min..max` has (what [`Self::build`] allocates).
    pub fn cells(min: DVec2, max: DVec2, h: f64) -> f64 {
        let span = (max - min) / h;
        span.x.ceil().max(1.0) * span.y.ceil().max(1.0)
    }

    /// The grid of side `h` over `min..max` against `obstacles`, distances capped at `reach`.
    pub fn build(obstacles: &ObstacleSet, min: DVec2, max: DVec2, h: f64, reach: f64) -> Self {
        let span = (max - min) / h;
        let nx = span.x.ceil().max(1.0) as usize;
        let ny = span.y.ceil().max(1.0) as usize;
        let mut clearance = vec![reach as f32; nx * ny];
        // Moving obstacles are left to the field and the governor: a plan around where one is now
        // would be wrong a moment later.
        for (_, shape) in obstacles
            .shapes
            .iter()
            .enumerate()
            .filter(|(i, _)| !obstacles.is_moving(*i))
        {
            let lo = ((shape.min - reach - min) / h).floor().max(DVec2::ZERO);
            let hi = ((shape.max + reach - min) / h).ceil();
            let (x0, y0) = (lo.x as usize, lo.y as usize);
            let (x1, y1) = ((hi.x.max(0.0) as usize).min(nx), (hi.y.max(0.0) as usize).min(ny));
            for iy in y0..y1 {
                for ix in x0..x1 {
                    let c = min + (DVec2::new(ix as f64, iy as f64) + 0.5) * h;
                    let cell = &mut clearance[iy * nx + ix];
                    // The box distance bounds the shape's distance from below: a cell already
                    // nearer another shape (where walls meet) or out of reach is not measured.
                    if shape.box_distance(c) >= f64::from(*cell) {
                        continue;
                    }
                    *cell = cell.min(shape.closest(c).signed_distance as f32);
                }
            }
        }
        Self {
            origin: min,
            h,
            nx,
            ny,
            clearance,
        }
    }

    /// The cell holding `p`, if it is on the grid.
    pub fn cell_of(&self, p: DVec2) -> Option<usize> {
        let q = ((p - self.origin) / self.h).floor();
        (q.x >= 0.0 && q.y >= 0.0 && (q.x as usize) < self.nx && (q.y as usize) < self.ny)
            .then(|| q.y as usize * self.nx + q.x as usize)
    }

    /// The centre of cell `i`, m.
    pub fn centre(&self, i: usize) -> DVec2 {
        self.origin + (DVec2::new((i % self.nx) as f64, (i / self.nx) as f64) + 0.5) * self.h
    }

    /// The most any point of a cell is from the cell's centre, m: half its diagonal.
    pub fn slack(&self) -> f64 {
        self.h * std::f64::consts::FRAC_1_SQRT_2
    }

    /// Walks the segment `a`-`b` through every cell it touches, in order, calling `f(cell, length of
    /// the segment inside it)`; a segment through a cell corner visits both cells beside the corner
    /// (one with length 0), so every point of the segment lies in a visited cell. Stops, returning
    /// false, where `f` does or the segment leaves the grid; true where it reaches `b`.
    pub fn walk(&self, a: DVec2, b: DVec2, mut f: impl FnMut(usize, f64) -> bool) -> bool {
        let (pa, pb) = ((a - self.origin) / self.h, (b - self.origin) / self.h);
        let length = a.distance(b);
        let (mut ix, mut iy) = (pa.x.floor() as i64, pa.y.floor() as i64);
        let (ex, ey) = (pb.x.floor() as i64, pb.y.floor() as i64);
        let d = pb - pa;
        let axis = |p: f64, d: f64, i: i64| -> (i64, f64, f64) {
            if d > 0.0 {
                (1, (i as f64 + 1.0 - p) / d, 1.0 / d)
            } else if d < 0.0 {
                (-1, (p - i as f64) / -d, -1.0 / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (sx, mut tx, dx) = axis(pa.x, d.x, ix);
        let (sy, mut ty, dy) = axis(pa.y, d.y, iy);
        let mut t = 0.0_f64;
        // A segment crosses at most this many cell edges; the bound guards against rounding.
        for _ in 0..=(ex - ix).abs() + (ey - iy).abs() + 2 {
            if ix < 0 || iy < 0 || ix as usize >= self.nx || iy as usize >= self.ny {
                return false;
            }
            let cell = iy as usize * self.nx + ix as usize;
            let next = tx.min(ty);
            if (ix == ex && iy == ey) || next >= 1.0 {
                return f(cell, (1.0 - t).max(0.0) * length);
            }
            if !f(cell, (next - t).max(0.0) * length) {
                return false;
            }
            t = next;
            if tx <= ty {
                ix += sx;
                tx += dx;
            } else {
                iy += sy;
                ty += dy;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::obstacles::Obstacle;

    #[test]
    fn centres_hold_exact_clearances_up_to_the_reach() {
        let set = ObstacleSet::new(&[Obstacle::polygon(vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])]);
        let g = ClearanceGrid::build(&set, DVec2::ZERO, DVec2::new(4.0, 3.0), 0.1, 0.5);
        assert_eq!((g.nx, g.ny), (40, 30));
        for i in 0..g.nx * g.ny {
            let c = g.centre(i);
            let exact = set.nearest(c).map_or(f64::INFINITY, |(_, d)| d).min(0.5);
            assert!(
                (f64::from(g.clearance[i]) - exact).abs() < 1e-5,
                "{c}: {} vs {exact}",
                g.clearance[i]
            );
            assert_eq!(g.cell_of(c), Some(i));
        }
        assert_eq!(g.cell_of(DVec2::new(-0.01, 1.0)), None);
        assert_eq!(g.cell_of(DVec2::new(1.0, 3.01)), None);
    }

    #[test]
    fn a_walk_visits_every_cell_the_segment_touches_with_its_length() {
        let g = ClearanceGrid::build(&ObstacleSet::default(), DVec2::ZERO, DVec2::new(5.0, 5.0), 1.0, 1.0);
        for (a, b) in [
            (DVec2::new(0.5, 0.5), DVec2::new(4.5, 2.2)),
            (DVec2::new(4.9, 4.1), DVec2::new(0.2, 0.3)),
            (DVec2::new(0.5, 0.5), DVec2::new(3.5, 3.5)),
            (DVec2::new(2.5, 0.5), DVec2::new(2.5, 4.5)),
            (DVec2::new(1.2, 1.7), DVec2::new(1.4, 1.9)),
        ] {
            let mut cells = Vec::new();
            let mut total = 0.0;
            assert!(g.walk(a, b, |c, l| {
                cells.push(c);
                total += l;
                true
            }));
            assert!((total - a.distance(b)).abs() < 1e-9, "{a} {b}: {total}");
            assert_eq!(cells.first(), g.cell_of(a).as_ref());
            assert_eq!(cells.last(), g.cell_of(b).as_ref());
            // Every point of the segment is in a visited cell.
            for k in 0..=1000 {
                let p = a.lerp(b, f64::from(k) / 1000.0);
                assert!(cells.contains(&g.cell_of(p).unwrap()), "{a} {b}: {p}");
            }
        }
        assert!(!g.walk(DVec2::new(4.5, 4.5), DVec2::new(6.0, 4.5), |_, _| true));
    }
}
