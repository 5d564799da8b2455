//! A* over the planning grid's cells, 8-connected, each step costing its length times the passage
//! class of the cell it enters (`Class::cost`); the heuristic is the octile distance at the cheapest
//! class's cost, which never overestimates, so the path found is a cheapest one.

use super::grid::ClearanceGrid;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The cheapest 8-connected chain of cells from `start` to `goal`, both included, where `cost[cell]`
/// is the cost of a metre in that cell (`None`: not passable); `None` where no chain exists.
pub fn astar(grid: &ClearanceGrid, cost: &[Option<f32>], start: usize, goal: usize) -> Option<Vec<usize>> {
    let (nx, ny) = (grid.nx as i64, grid.ny as i64);
    let h = grid.h;
    let diagonal = h * std::f64::consts::SQRT_2;
    let (gx, gy) = ((goal % grid.nx) as i64, (goal / grid.nx) as i64);
    let least = cost.iter().flatten().fold(f32::INFINITY, |m, &c| m.min(c)).min(1.0);
    let heuristic = |x: i64, y: i64| {
        let (dx, dy) = ((x - gx).abs(), (y - gy).abs());
        let (lo, hi) = (dx.min(dy) as f64, dx.max(dy) as f64);
        (lo * diagonal + (hi - lo) * h) * f64::from(least)
    };
    let xy = |i: usize| ((i % grid.nx) as i64, (i / grid.nx) as i64);
    let mut g = vec![f64::INFINITY; cost.len()];
    let mut came = vec![u32::MAX; cost.len()];
    let mut open = BinaryHeap::new();
    g[start] = 0.0;
    // Non-negative f64s order as their bit patterns do.
    let (sx, sy) = xy(start);
    open.push(Reverse((heuristic(sx, sy).to_bits(), start as u32)));
    while let Some(Reverse((f, i))) = open.pop() {
        let i = i as usize;
        if i == goal {
            let mut chain = vec![goal];
            let mut at = goal;
            while at != start {
                at = came[at] as usize;
                chain.push(at);
            }
            chain.reverse();
            return Some(chain);
        }
        let (x, y) = xy(i);
        if f64::from_bits(f) > g[i] + heuristic(x, y) + 1e-9 {
            continue;
        }
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
            let (qx, qy) = (x + dx, y + dy);
            if qx < 0 || qy < 0 || qx >= nx || qy >= ny {
                continue;
            }
            let j = (qy * nx + qx) as usize;
            let Some(c) = cost[j] else { continue };
            let step = if dx != 0 && dy != 0 { diagonal } else { h };
            let through = g[i] + step * f64::from(c);
            if through < g[j] {
                g[j] = through;
                came[j] = i as u32;
                open.push(Reverse(((through + heuristic(qx, qy)).to_bits(), j as u32)));
            }
        }
    }
    None
}
