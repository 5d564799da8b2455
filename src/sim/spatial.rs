//! A uniform hash grid over robot positions, so neighbour queries cost O(neighbours), not O(robots).

use glam::DVec2;

/// Below this many points a query visits every point instead of the cells around it.
pub const SCAN_ALL_BELOW: usize = 24;

/// Buckets of point indices keyed by cell; rebuilt every step (cheap: one pass, no allocation after the
/// first few steps).
#[derive(Clone, Debug, Default)]
pub struct Grid {
    cell: f64,
    /// (cell key, point index), sorted by key.
    entries: Vec<(u64, u32)>,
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
            entries: Vec::new(),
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
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    /// Replaces the grid's content with `points`.
    pub fn rebuild(&mut self, points: &[DVec2]) {
        self.entries.clear();
        if points.len() < SCAN_ALL_BELOW {
            // Scanned whole by `for_each_near`: no cells needed.
            self.entries.extend((0..points.len() as u32).map(|i| (0, i)));
            return;
        }
        for (i, p) in points.iter().enumerate() {
            let (cx, cy) = self.coords(*p);
            self.entries.push((key(cx, cy), i as u32));
        }
        self.entries.sort_unstable();
    }

    /// Calls `f(index)` for every point in a cell touching the disc of `radius` around `p` (a superset of
    /// the points within `radius`; the caller checks the exact distance). A grid of at most
    /// [`SCAN_ALL_BELOW`] points calls `f` for all of them: cheaper than visiting the cells.
    pub fn for_each_near(&self, p: DVec2, radius: f64, mut f: impl FnMut(usize)) {
        if self.entries.len() < SCAN_ALL_BELOW {
            for e in &self.entries {
                f(e.1 as usize);
            }
            return;
        }
        let (x0, y0) = self.coords(p - DVec2::splat(radius));
        let (x1, y1) = self.coords(p + DVec2::splat(radius));
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                let k = key(cx, cy);
                let start = self.entries.partition_point(|e| e.0 < k);
                for e in &self.entries[start..] {
                    if e.0 != k {
                        break;
                    }
                    f(e.1 as usize);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_all_points_within_radius() {
        let pts: Vec<DVec2> = (0..200)
            .map(|i| DVec2::new((i % 20) as f64 * 0.37 - 3.0, (i / 20) as f64 * 0.41 - 2.0))
            .collect();
        // Both paths: cells (200 points) and the scan of a small grid (its first few points).
        for pts in [&pts[..], &pts[..SCAN_ALL_BELOW - 1]] {
            let mut g = Grid::new(0.5);
            g.rebuild(pts);
            let q = DVec2::new(-2.1, -1.8);
            let mut found = Vec::new();
            g.for_each_near(q, 0.8, |i| {
                if pts[i].distance(q) <= 0.8 {
                    found.push(i);
                }
            });
            found.sort_unstable();
            let brute: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].distance(q) <= 0.8).collect();
            assert!(!brute.is_empty());
            assert_eq!(found, brute);
        }
    }
}
