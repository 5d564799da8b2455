//! Whether a polygon can be an obstacle: distinct vertices, no crossing edges, some area. The edge
//! check buckets edges in a grid so that polygons of 100 000 vertices are checked in well under a second.

use super::obstacles::signed_area;
use glam::DVec2;

/// What makes a polygon unusable as an obstacle, if anything: repeated vertices, zero area, or edges
/// that cross (self-intersecting polygons have no well-defined inside).
pub fn polygon_defect(points: &[[f64; 2]]) -> Option<String> {
    let pts: Vec<DVec2> = points.iter().map(|p| DVec2::new(p[0], p[1])).collect();
    let n = pts.len();
    for i in 0..n {
        if pts[i].distance(pts[(i + 1) % n]) < 1e-9 {
            return Some(format!("vertices {i} and {} are the same point", (i + 1) % n));
        }
    }
    if let Some((i, j)) = crossing_edges(&pts) {
        return Some(format!(
            "the polygon intersects itself (edge {i}-{} crosses edge {j}-{}); list the vertices in boundary order",
            (i + 1) % n,
            (j + 1) % n
        ));
    }
    if signed_area(&pts).abs() < 1e-9 {
        return Some("the polygon has zero area (its vertices are collinear)".to_owned());
    }
    None
}

/// The first pair of non-adjacent edges (edge k runs from vertex k to k+1) that cross, if any. Edges are
/// bucketed in a uniform grid of about n cells over the polygon's bounding box and only edges sharing a
/// cell are compared, so a polygon of 100 000 vertices is checked in well under a second.
fn crossing_edges(pts: &[DVec2]) -> Option<(usize, usize)> {
    let n = pts.len();
    let lo = pts.iter().copied().fold(DVec2::splat(f64::INFINITY), DVec2::min);
    let hi = pts.iter().copied().fold(DVec2::splat(f64::NEG_INFINITY), DVec2::max);
    let side = (n as f64).sqrt().ceil().max(1.0) as usize;
    let span = (hi - lo).max(DVec2::splat(1e-12));
    let cell_of = |p: DVec2| {
        let c = ((p - lo) / span * side as f64).floor();
        (
            (c.x.max(0.0) as usize).min(side - 1),
            (c.y.max(0.0) as usize).min(side - 1),
        )
    };
    let mut cells: Vec<Vec<usize>> = vec![Vec::new(); side * side];
    for k in 0..n {
        let (a, b) = (cell_of(pts[k]), cell_of(pts[(k + 1) % n]));
        for cx in a.0.min(b.0)..=a.0.max(b.0) {
            for cy in a.1.min(b.1)..=a.1.max(b.1) {
                cells[cy * side + cx].push(k);
            }
        }
    }
    let mut found: Option<(usize, usize)> = None;
    for edges in &cells {
        for (x, &i) in edges.iter().enumerate() {
            for &j in &edges[x + 1..] {
                let (i, j) = (i.min(j), i.max(j));
                // Adjacent edges share a vertex; skip them.
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                if segments_cross(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n])
                    && found.is_none_or(|f| (i, j) < f)
                {
                    found = Some((i, j));
                }
            }
        }
    }
    found
}

fn cross(o: DVec2, a: DVec2, b: DVec2) -> f64 {
    (a - o).perp_dot(b - o)
}

fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defects_are_named() {
        assert!(
            polygon_defect(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
                .unwrap()
                .contains("intersects itself")
        );
        assert!(
            polygon_defect(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
                .unwrap()
                .contains("zero area")
        );
        assert!(
            polygon_defect(&[[0.0, 0.0], [0.0, 0.0], [2.0, 1.0]])
                .unwrap()
                .contains("same point")
        );
        assert!(polygon_defect(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]).is_none());
    }

    /// A circle of `n` vertices; with `swap`, two neighbouring vertices half-way round exchanged, which
    /// makes exactly one pair of edges cross.
    fn big_polygon(n: usize, swap: bool) -> Vec<[f64; 2]> {
        let mut v: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / n as f64;
                [a.cos(), a.sin()]
            })
            .collect();
        if swap {
            v.swap(n / 2, n / 2 + 1);
        }
        v
    }

    #[test]
    fn self_intersection_is_found_in_large_polygons_too() {
        assert!(polygon_defect(&big_polygon(100_000, false)).is_none());
        let e = polygon_defect(&big_polygon(100_000, true)).unwrap();
        assert!(e.contains("edge 49999-50000 crosses edge 50001-50002"), "{e}");
        // A comb: long teeth spanning the whole width, one tooth bent across its neighbour.
        let mut comb = vec![[0.0, 0.0]];
        for t in 0..500 {
            let y = t as f64 * 2.0;
            comb.extend([[100.0, y], [100.0, y + 1.0], [1.0, y + 1.0], [1.0, y + 2.0]]);
        }
        comb.push([0.0, 1000.0]);
        assert!(polygon_defect(&comb).is_none());
        // Vertex 502 is the outer end of tooth 125; raised, its edge back crosses the next tooth.
        comb[502][1] += 1.5;
        assert!(polygon_defect(&comb).unwrap().contains("intersects itself"));
    }
}
