//! A uniform grid over obstacles' bounding boxes, so that the obstacle queries of a map of thousands of
//! shapes (an image map's rectangles) visit the few near the query point, not all of them.
//!
//! Each shape is listed in every cell its box overlaps. A query over a box of cells visits each shape
//! once without remembering what it visited: a shape is taken only in the one cell where its own cells
//! and the query's first overlap (the larger of their lowest columns, the larger of their lowest rows).
//! The nearest-shape search walks square rings of cells outward from the query point's cell and stops
//! once everything outside the rings walked is farther than the nearest shape found. A uniform grid
//! rather than a tree (parry's BVH) because the shapes it serves are many, small, alike in size and
//! spread over the map: the cells a query needs are found by arithmetic, and a query near a wall reads
//! a handful of short lists.

use glam::DVec2;

/// Most cells along either side of the grid.
const MAX_SIDE: usize = 1024;

/// Shapes' bounding boxes bucketed by square cells.
#[derive(Clone, Debug, Default)]
pub struct ShapeIndex {
    /// Lower-left corner of cell (0, 0), m.
    min: DVec2,
    /// Side of a cell, m.
    cell: f64,
    nx: usize,
    ny: usize,
    /// `items[starts[c]..starts[c + 1]]` are the shapes listed in cell `c` (row-major), in index order.
    starts: Vec<u32>,
    items: Vec<u32>,
    /// Each shape's cells, [col0, row0, col1, row1] (inclusive).
    spans: Vec<[u32; 4]>,
}

/// A box of cells, inclusive on every side.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cells {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl ShapeIndex {
    /// An index over `boxes` ((min, max) corners, m, all finite); shape `i` is `boxes[i]`.
    pub fn new(boxes: &[(DVec2, DVec2)]) -> Self {
        let lo = boxes.iter().map(|b| b.0).fold(DVec2::splat(f64::INFINITY), DVec2::min);
        let hi = boxes
            .iter()
            .map(|b| b.1)
            .fold(DVec2::splat(f64::NEG_INFINITY), DVec2::max);
        if boxes.is_empty() {
            return Self::default();
        }
        let extent = (hi - lo).max(DVec2::splat(1e-9));
        // About one shape per cell where they spread evenly, and no side longer than `MAX_SIDE` cells.
        let even = (extent.x * extent.y / boxes.len() as f64).sqrt();
        let cell = even.max(extent.max_element() / MAX_SIDE as f64).max(1e-6);
        let nx = ((extent.x / cell).ceil() as usize).clamp(1, MAX_SIDE);
        let ny = ((extent.y / cell).ceil() as usize).clamp(1, MAX_SIDE);
        let mut index = Self {
            min: lo,
            cell,
            nx,
            ny,
            ..Self::default()
        };
        index.spans = boxes
            .iter()
            .map(|&(a, b)| {
                let c = index.cells_of(a, b).expect("every box lies in the grid it spans");
                [c.x0 as u32, c.y0 as u32, c.x1 as u32, c.y1 as u32]
            })
            .collect();
        // Counting sort of (cell, shape) pairs: shapes in index order within each cell.
        let mut counts = vec![0u32; nx * ny + 1];
        for s in &index.spans {
            for y in s[1]..=s[3] {
                for x in s[0]..=s[2] {
                    counts[y as usize * nx + x as usize + 1] += 1;
                }
            }
        }
        for k in 1..counts.len() {
            counts[k] += counts[k - 1];
        }
        let mut next = counts.clone();
        let mut items = vec![0u32; counts[nx * ny] as usize];
        for (i, s) in index.spans.iter().enumerate() {
            for y in s[1]..=s[3] {
                for x in s[0]..=s[2] {
                    let c = y as usize * nx + x as usize;
                    items[next[c] as usize] = i as u32;
                    next[c] += 1;
                }
            }
        }
        index.starts = counts;
        index.items = items;
        index
    }

    /// How many shapes the index holds.
    pub fn len(&self) -> usize {
        self.spans.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }

    /// The column or row of coordinate `t` along an axis starting at `start` with `n` cells, clamped.
    fn coord(&self, t: f64, start: f64, n: usize) -> usize {
        let c = ((t - start) / self.cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(n - 1)
        }
    }

    /// The cells the box `lo`-`hi` overlaps, clamped to the grid; `None` where it misses the grid
    /// (or is not a box).
    fn cells_of(&self, lo: DVec2, hi: DVec2) -> Option<Cells> {
        let top = self.min + DVec2::new(self.nx as f64, self.ny as f64) * self.cell;
        // (Written so that NaN corners miss.)
        if !(hi.x >= self.min.x && hi.y >= self.min.y && lo.x <= top.x && lo.y <= top.y) {
            return None;
        }
        Some(Cells {
            x0: self.coord(lo.x, self.min.x, self.nx),
            y0: self.coord(lo.y, self.min.y, self.ny),
            x1: self.coord(hi.x, self.min.x, self.nx),
            y1: self.coord(hi.y, self.min.y, self.ny),
        })
    }

    fn cell_items(&self, x: usize, y: usize) -> &[u32] {
        let c = y * self.nx + x;
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }

    /// How far `p` is from everything outside the cells `c`: shapes listed only outside them are at
    /// least this far from `p` (infinite where `c` is the whole grid).
    fn clearance(&self, p: DVec2, c: Cells) -> f64 {
        let lo = self.min + DVec2::new(c.x0 as f64, c.y0 as f64) * self.cell;
        let hi = self.min + DVec2::new(c.x1 as f64 + 1.0, c.y1 as f64 + 1.0) * self.cell;
        let mut d = f64::INFINITY;
        if c.x0 > 0 {
            d = d.min(p.x - lo.x);
        }
        if c.y0 > 0 {
            d = d.min(p.y - lo.y);
        }
        if c.x1 + 1 < self.nx {
            d = d.min(hi.x - p.x);
        }
        if c.y1 + 1 < self.ny {
            d = d.min(hi.y - p.y);
        }
        d.max(0.0)
    }

    /// Calls `f(i)` once for every shape listed in a cell that the box `lo`-`hi` overlaps (a superset
    /// of the shapes whose boxes overlap it), and returns how far `p` (a point in the box) is from every
    /// shape not visited, at least.
    pub fn for_each_in_box(&self, p: DVec2, lo: DVec2, hi: DVec2, mut f: impl FnMut(usize)) -> f64 {
        let Some(q) = self.cells_of(lo, hi) else {
            return self.clearance_outside(p);
        };
        for y in q.y0..=q.y1 {
            for x in q.x0..=q.x1 {
                for &i in self.cell_items(x, y) {
                    let s = self.spans[i as usize];
                    if x == (s[0] as usize).max(q.x0) && y == (s[1] as usize).max(q.y0) {
                        f(i as usize);
                    }
                }
            }
        }
        self.clearance(p, q)
    }

    /// How far `p` is from the grid's box (0 inside it).
    fn clearance_outside(&self, p: DVec2) -> f64 {
        let top = self.min + DVec2::new(self.nx as f64, self.ny as f64) * self.cell;
        (self.min - p).max(p - top).max(DVec2::ZERO).length()
    }

    /// The shape nearest `p` by `distance(i, best)` (the shape's distance, or anything above `best`,
    /// the nearest found so far, where a cheaper bound already shows it is farther): the least distance,
    /// the lowest index among equals, as a scan of every shape in index order finds it. `None` without
    /// shapes.
    pub fn nearest(&self, p: DVec2, mut distance: impl FnMut(usize, f64) -> f64) -> Option<(usize, f64)> {
        if self.spans.is_empty() {
            return None;
        }
        let (cx, cy) = (
            self.coord(p.x, self.min.x, self.nx),
            self.coord(p.y, self.min.y, self.ny),
        );
        let mut best: Option<(usize, f64)> = None;
        let mut r = 0usize;
        loop {
            let ring = Cells {
                x0: cx.saturating_sub(r),
                y0: cy.saturating_sub(r),
                x1: (cx + r).min(self.nx - 1),
                y1: (cy + r).min(self.ny - 1),
            };
            if r > 0 {
                let inner = Cells {
                    x0: cx.saturating_sub(r - 1),
                    y0: cy.saturating_sub(r - 1),
                    x1: (cx + r - 1).min(self.nx - 1),
                    y1: (cy + r - 1).min(self.ny - 1),
                };
                let outside = self.clearance(p, inner);
                if outside == f64::INFINITY || best.is_some_and(|(_, d)| outside > d) {
                    return best;
                }
            }
            for y in ring.y0..=ring.y1 {
                let edge_row = y + r == cy || y == cy + r;
                for x in ring.x0..=ring.x1 {
                    if !edge_row && x + r != cx && x != cx + r {
                        continue;
                    }
                    for &i in self.cell_items(x, y) {
                        let s = self.spans[i as usize];
                        // Taken in the ring where it first appears, in the lowest cell it has there.
                        let gap_x = (s[0] as usize).saturating_sub(cx).max(cx.saturating_sub(s[2] as usize));
                        let gap_y = (s[1] as usize).saturating_sub(cy).max(cy.saturating_sub(s[3] as usize));
                        if gap_x.max(gap_y) != r
                            || x != (s[0] as usize).max(ring.x0)
                            || y != (s[1] as usize).max(ring.y0)
                        {
                            continue;
                        }
                        let i = i as usize;
                        let d = distance(i, best.map_or(f64::INFINITY, |b| b.1));
                        if best.is_none_or(|(bi, bd)| d < bd || (d == bd && i < bi)) {
                            best = Some((i, d));
                        }
                    }
                }
            }
            r += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn boxes(n: usize, seed: u64) -> Vec<(DVec2, DVec2)> {
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let a = DVec2::new(rng.random_range(-20.0..20.0), rng.random_range(-5.0..30.0));
                let size = DVec2::new(rng.random_range(0.01..3.0), rng.random_range(0.01..0.5));
                (
                    a,
                    a + if rng.random_bool(0.5) {
                        size
                    } else {
                        DVec2::new(size.y, size.x)
                    },
                )
            })
            .collect()
    }

    fn box_distance(b: (DVec2, DVec2), p: DVec2) -> f64 {
        (b.0 - p).max(p - b.1).max(DVec2::ZERO).length()
    }

    #[test]
    fn box_queries_visit_every_overlapping_shape_once() {
        let b = boxes(500, 1);
        let index = ShapeIndex::new(&b);
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(2);
        for _ in 0..500 {
            let p = DVec2::new(rng.random_range(-30.0..30.0), rng.random_range(-15.0..40.0));
            let r = rng.random_range(0.0..4.0);
            let mut seen = Vec::new();
            let clear = index.for_each_in_box(p, p - r, p + r, |i| seen.push(i));
            let mut sorted = seen.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), seen.len(), "a shape visited twice");
            for (i, bx) in b.iter().enumerate() {
                let d = box_distance(*bx, p);
                if d <= r {
                    assert!(sorted.binary_search(&i).is_ok(), "missed shape {i} at {d}");
                }
                if sorted.binary_search(&i).is_err() {
                    assert!(
                        d >= clear - 1e-9,
                        "shape {i} at {d} is nearer than the clearance {clear}"
                    );
                }
            }
            assert!(clear >= r - 1e-9, "clearance {clear} below the range {r}");
        }
    }

    #[test]
    fn nearest_is_the_scans_answer() {
        let b = boxes(800, 3);
        let index = ShapeIndex::new(&b);
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(4);
        for _ in 0..2000 {
            let p = DVec2::new(rng.random_range(-40.0..40.0), rng.random_range(-25.0..50.0));
            let scan = b.iter().enumerate().map(|(i, bx)| (i, box_distance(*bx, p))).fold(
                None,
                |best: Option<(usize, f64)>, (i, d)| match best {
                    Some((_, bd)) if d >= bd => best,
                    _ => Some((i, d)),
                },
            );
            assert_eq!(index.nearest(p, |i, _| box_distance(b[i], p)), scan, "at {p}");
        }
        assert_eq!(ShapeIndex::new(&[]).nearest(DVec2::ZERO, |_, _| 0.0), None);
    }
}
