//! A uniform grid over robot positions, so neighbour queries cost O(neighbours), not O(robots).

use glam::DVec2;

/// Below this many points a query visits every point instead of the cells around it.
pub const SCAN_ALL_BELOW: usize = 24;

/// How many cells per point the dense layout may allocate.
pub const DENSE_CELLS_PER_POINT: usize = 64;

/// Points bucketed by square cells, rebuilt every step (one pass plus a counting sort, no allocation once
/// warm). Cells are kept densely (row-major over the points' bounding box, so a query reads one slice
/// per row of cells) unless the points are so spread out that the box would hold more than
/// [`DENSE_CELLS_PER_POINT`] cells per point; then as (cell key, index) pairs sorted by key and found by
/// binary search. Fewer than [`SCAN_ALL_BELOW`] points are simply all visited.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    cell: f64,
    layout: Layout,
    /// Dense: point indices grouped by cell. Scan: every index. Sparse: unused.
    items: Vec<u32>,
    /// Dense: `items[starts[c]..starts[c + 1]]` are cell `c`'s points.
    starts: Vec<u32>,
    /// Sparse: (cell key, point index) sorted by key.
    entries: Vec<(u64, u32)>,
    /// Each point's cell, kept between the passes of a rebuild.
    cells: Vec<(i64, i64)>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
enum Layout {
    #[default]
    Scan,
    Dense {
        min: (i64, i64),
        max: (i64, i64),
    },
    Sparse,
}

/// `x.floor() as i64`, for every `x`, without `floor`: on the x86-64 baseline (no SSE4.1 rounding
/// instruction) `f64::floor` is a library call, and a grid rebuild and every query take two. The cast
/// truncates toward zero and saturates (NaN gives 0), so one step down where it rounded a negative
/// value up is the floor; at the saturated bottom there is no step to take, as the floor's cast
/// saturates there too.
#[inline]
fn floor_to_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t.saturating_sub(1) } else { t }
}

fn key(cx: i64, cy: i64) -> u64 {
    // Interleave-free packing: 32 bits each is plenty for any map this sim can hold.
    ((cx as u32 as u64) << 32) | (cy as u32 as u64)
}

impl Grid {
    /// A grid with square cells of side `cell` metres (> 0).
    pub fn new(cell: f64) -> Self {
        Self {
            cell: cell.max(1e-3),
            ..Self::default()
        }
    }

    /// Changes the cell size (takes effect at the next `rebuild`).
    pub fn set_cell_size(&mut self, cell: f64) {
        self.cell = cell.max(1e-3);
    }

    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    fn coords(&self, p: DVec2) -> (i64, i64) {
        (floor_to_i64(p.x / self.cell), floor_to_i64(p.y / self.cell))
    }

    /// Replaces the grid's content with `points`.
    ///
    /// Inlined, so that the rebuild of a small grid with as many points as before is a comparison; the
    /// cells are built out of line.
    #[inline]
    pub fn rebuild(&mut self, points: &[DVec2]) {
        if points.len() < SCAN_ALL_BELOW {
            // A scan's items are `0..len` whatever the points are: as many as last time need nothing.
            if self.layout != Layout::Scan || self.items.len() != points.len() {
                self.layout = Layout::Scan;
                self.items.clear();
                self.entries.clear();
                self.items.extend(0..points.len() as u32);
            }
            return;
        }
        self.rebuild_cells(points);
    }

    #[inline(never)]
    fn rebuild_cells(&mut self, points: &[DVec2]) {
        self.items.clear();
        self.entries.clear();
        self.cells.clear();
        let mut min = (i64::MAX, i64::MAX);
        let mut max = (i64::MIN, i64::MIN);
        for p in points {
            let c = self.coords(*p);
            min = (min.0.min(c.0), min.1.min(c.1));
            max = (max.0.max(c.0), max.1.max(c.1));
            self.cells.push(c);
        }
        let width = (i128::from(max.0) - i128::from(min.0) + 1) as u128;
        let height = (i128::from(max.1) - i128::from(min.1) + 1) as u128;
        if width * height > (DENSE_CELLS_PER_POINT * points.len()) as u128 {
            self.layout = Layout::Sparse;
            let cells = &self.cells;
            self.entries
                .extend(cells.iter().enumerate().map(|(i, c)| (key(c.0, c.1), i as u32)));
            self.entries.sort_unstable();
            return;
        }
        let nx = width as usize;
        let count = nx * height as usize;
        self.layout = Layout::Dense { min, max };
        let index = |c: (i64, i64)| (c.1 - min.1) as usize * nx + (c.0 - min.0) as usize;
        self.starts.clear();
        self.starts.resize(count + 1, 0);
        for &c in &self.cells {
            self.starts[index(c)] += 1;
        }
        // Running totals: `starts[k]` is now where cell k's points end. (An iterator: the loop over
        // every cell of the box is most of a rebuild's work, and indexing it checked bounds twice.)
        let mut total = 0;
        for s in &mut self.starts[..count] {
            total += *s;
            *s = total;
        }
        self.starts[count] = total;
        // Counting sort: the points, last first, each into the last free place of its cell, which
        // leaves every cell's points in index order and `starts[k]` where cell k's points begin.
        self.items.resize(points.len(), 0);
        for (i, &c) in self.cells.iter().enumerate().rev() {
            let end = &mut self.starts[index(c)];
            *end -= 1;
            self.items[*end as usize] = i as u32;
        }
    }

    /// Calls `f(index)` for every point in a cell touching the disc of `radius` around `p` (a superset of
    /// the points within `radius`; the caller checks the exact distance). A grid of fewer than
    /// [`SCAN_ALL_BELOW`] points calls `f` for all of them: cheaper than visiting the cells.
    ///
    /// Inlined, so that the scan of a small grid is a plain loop around the caller's closure; the cells are
    /// visited out of line.
    #[inline]
    pub fn for_each_near(&self, p: DVec2, radius: f64, mut f: impl FnMut(usize)) {
        match self.layout {
            Layout::Scan => self.items.iter().for_each(|&i| f(i as usize)),
            _ => self.for_each_in_cells_near(p, radius, f),
        }
    }

    #[inline(never)]
    fn for_each_in_cells_near(&self, p: DVec2, radius: f64, mut f: impl FnMut(usize)) {
        match self.layout {
            Layout::Scan => unreachable!("a scan visits no cells"),
            Layout::Dense { min, max } => {
                let (x0, y0) = self.coords(p - DVec2::splat(radius));
                let (x1, y1) = self.coords(p + DVec2::splat(radius));
                let (x0, x1) = (x0.max(min.0), x1.min(max.0));
                if x0 > x1 {
                    return;
                }
                let nx = (max.0 - min.0 + 1) as usize;
                for cy in y0.max(min.1)..=y1.min(max.1) {
                    let row = (cy - min.1) as usize * nx;
                    let from = self.starts[row + (x0 - min.0) as usize] as usize;
                    let to = self.starts[row + (x1 - min.0) as usize + 1] as usize;
                    self.items[from..to].iter().for_each(|&i| f(i as usize));
                }
            }
            Layout::Sparse => {
                let (x0, y0) = self.coords(p - DVec2::splat(radius));
                let (x1, y1) = self.coords(p + DVec2::splat(radius));
                for cx in x0..=x1 {
                    for cy in y0..=y1 {
                        let k = key(cx, cy);
                        let start = self.entries.partition_point(|e| e.0 < k);
                        for e in self.entries[start..].iter().take_while(|e| e.0 == k) {
                            f(e.1 as usize);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_to_i64_is_the_floors_cast() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.0 - f64::EPSILON,
            1.0 - f64::EPSILON / 2.0,
            -(1.0 - f64::EPSILON / 2.0),
            4503599627370495.5,
            -4503599627370495.5,
            9.3e18,
            -9.3e18,
            9.223372036854775e18,
            -9.223372036854775e18,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
        ];
        xs.extend((-2000..2000).map(|i| f64::from(i) * 0.0173));
        for x in xs {
            assert_eq!(floor_to_i64(x), x.floor() as i64, "{x}");
        }
    }

    #[test]
    fn finds_all_points_within_radius_in_every_layout() {
        let pts: Vec<DVec2> = (0..200)
            .map(|i| DVec2::new((i % 20) as f64 * 0.37 - 3.0, (i / 20) as f64 * 0.41 - 2.0))
            .collect();
        // Dense cells (200 points on a lattice), the scan of a small grid (its first few points), and
        // sparse keys (the lattice plus points far away).
        let mut spread = pts.clone();
        spread.extend((0..40).map(|i| DVec2::new(1e4 * i as f64, -3e3 * i as f64)));
        for (pts, layout) in [
            (&pts[..], "dense"),
            (&pts[..SCAN_ALL_BELOW - 1], "scan"),
            (&spread[..], "sparse"),
        ] {
            let mut g = Grid::new(0.5);
            g.rebuild(pts);
            let expected = match layout {
                "dense" => matches!(g.layout, Layout::Dense { .. }),
                "scan" => g.layout == Layout::Scan,
                _ => g.layout == Layout::Sparse,
            };
            assert!(expected, "{layout}: {:?}", g.layout);
            for q in [
                DVec2::new(-2.1, -1.8),
                DVec2::new(0.1, 0.2),
                DVec2::new(4.0, 3.0),
                DVec2::new(-9.0, 0.0),
            ] {
                let mut found = Vec::new();
                g.for_each_near(q, 0.8, |i| {
                    if pts[i].distance(q) <= 0.8 {
                        found.push(i);
                    }
                });
                found.sort_unstable();
                let brute: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].distance(q) <= 0.8).collect();
                assert_eq!(found, brute, "{layout} at {q}");
            }
        }
    }
}
