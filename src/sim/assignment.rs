//! The assignment problems of formation switching (docs/METHOD.md §9): which follower takes which slot
//! at least total cost (the Hungarian algorithm, for `optimal`), at least worst transfer (the
//! bottleneck, for `predictive`), and whether straight transfers cross.

use glam::DVec2;

/// `p` pushed radially out of the disc of radius `r` around `centre` (unchanged outside it).
pub fn clear_of(p: DVec2, centre: DVec2, r: f64) -> DVec2 {
    let d = p - centre;
    let len = d.length();
    if len >= r || len == 0.0 {
        p
    } else {
        centre + d * (r / len)
    }
}

/// Most followers for which [`best_transfers`] tries every assignment (8! = 40,320).
pub const EXHAUSTIVE_MAX: usize = 8;

/// The straight transfers of a planned turn: followers at `from` to slots at `to` (`cost[f * n + k]`
/// the length of follower f's to slot k), around the leader at `leader` by at least `leader_clear`.
pub struct Transfers<'a> {
    pub cost: &'a [f64],
    pub from: &'a [DVec2],
    pub to: &'a [DVec2],
    pub leader: DVec2,
    pub leader_clear: f64,
    /// The least centre-to-centre distance two followers may come to while transferring, m.
    pub follower_clear: f64,
}

impl Transfers<'_> {
    /// (worst, total) cost of assignment `col`.
    pub(super) fn score(&self, col: &[usize]) -> (f64, f64) {
        let n = self.from.len();
        col.iter().enumerate().fold((0.0f64, 0.0), |(w, t), (f, &k)| {
            let c = self.cost[f * n + k];
            (w.max(c), t + c)
        })
    }

    /// Whether the transfers of `col` neither cross nor bring two followers closer than
    /// `follower_clear`, all moving at one speed along their segments (pushed out of the leader's disc)
    /// and waiting at their ends.
    pub fn feasible(&self, col: &[usize]) -> bool {
        let n = self.from.len();
        let segments: Vec<(DVec2, DVec2)> = (0..n).map(|f| (self.from[f], self.to[col[f]])).collect();
        if any_crossing(&segments) {
            return false;
        }
        let longest = segments.iter().map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
        const SAMPLES: usize = 40;
        let mut at = vec![DVec2::ZERO; n];
        for j in 0..=SAMPLES {
            let t = longest * j as f64 / SAMPLES as f64;
            for (p, &(a, b)) in at.iter_mut().zip(&segments) {
                let along = a + (b - a).clamp_length_max(t);
                *p = clear_of(along, self.leader, self.leader_clear);
            }
            for f in 0..n {
                for g in f + 1..n {
                    // Followers that already start (or end) closer than the clearance are held to that.
                    let allowed = self
                        .follower_clear
                        .min(segments[f].0.distance(segments[g].0))
                        .min(segments[f].1.distance(segments[g].1));
                    if at[f].distance(at[g]) < allowed - 1e-9 {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Of the assignments whose transfers are [`Transfers::feasible`], the one of least worst transfer
/// (within `tie`), then of least total; `None` when none is feasible. Up to [`EXHAUSTIVE_MAX`]
/// followers every assignment is tried; above, only the bottleneck assignment and the least-total one
/// (whose straight transfers never cross: two that did could be swapped for a shorter total, by the
/// triangle inequality).
pub fn best_transfers(tr: &Transfers, tie: f64) -> Option<Vec<usize>> {
    let n = tr.from.len();
    let mut all: Vec<(f64, f64, Vec<usize>)> = Vec::new();
    if n > EXHAUSTIVE_MAX {
        for col in [bottleneck_then_sum(tr.cost, n, tie), hungarian(tr.cost, n)] {
            let (w, t) = tr.score(&col);
            all.push((w, t, col));
        }
    } else {
        let mut perm: Vec<usize> = (0..n).collect();
        permutations(&mut perm, 0, &mut |p| {
            let (w, t) = tr.score(p);
            all.push((w, t, p.to_vec()));
        });
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let least = all.iter().find(|c| tr.feasible(&c.2))?.0;
    all.retain(|c| c.0 <= least + tie);
    all.sort_by(|a, b| a.1.total_cmp(&b.1));
    all.into_iter().find(|c| tr.feasible(&c.2)).map(|c| c.2)
}

/// The assignments a planned turn offers the rollouts (0-based `col_of` rows, no two alike): `current`
/// first, then `extremes` (the plan's choice, the least worst and the least total transfer), then the
/// symmetries of the ring of slots applied to `current`: every rotation (slot k to k + r) and
/// reflection (slot k to N + 1 - k + r), the assignments that keep each follower's two neighbours on
/// the ring; the mirror is the reflection with r = 0.
pub fn candidates(current: &[usize], extremes: impl IntoIterator<Item = Vec<usize>>) -> Vec<Vec<usize>> {
    let n = current.len();
    let ring = (0..n).flat_map(|r| {
        [true, false].map(move |flip| {
            current
                .iter()
                .map(|&k| (if flip { n - 1 - k } else { k } + r) % n)
                .collect::<Vec<usize>>()
        })
    });
    let mut out = vec![current.to_vec()];
    for col in extremes.into_iter().chain(ring) {
        if !out.contains(&col) {
            out.push(col);
        }
    }
    out
}

/// Calls `f` with every permutation of `p[k..]` (Heap's order is not needed: any order will do).
pub(super) fn permutations(p: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
    if k == p.len() {
        f(p);
        return;
    }
    for i in k..p.len() {
        p.swap(k, i);
        permutations(p, k + 1, f);
        p.swap(k, i);
    }
}

/// The assignment whose largest cost is least (the bottleneck), and of those within `tie` of it the one
/// of least total cost: `col_of[row]` of an n x n cost matrix (row-major).
pub fn bottleneck_then_sum(cost: &[f64], n: usize, tie: f64) -> Vec<usize> {
    let mut sorted: Vec<f64> = cost.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    // The least threshold at which a perfect matching exists, by bisection over the costs.
    let (mut lo, mut hi) = (0, sorted.len() - 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if perfect_matching(cost, n, sorted[mid]) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    let limit = sorted[lo] + tie;
    // Costs above the limit are forbidden: large enough that no permitted assignment costs as much.
    let forbidden = 1.0 + cost.iter().map(|c| c.abs()).sum::<f64>() * 2.0;
    let capped: Vec<f64> = cost.iter().map(|&c| if c <= limit { c } else { forbidden }).collect();
    hungarian(&capped, n)
}

/// Whether rows can all be matched to distinct columns using only costs at most `limit` (Kuhn's
/// augmenting paths).
fn perfect_matching(cost: &[f64], n: usize, limit: f64) -> bool {
    fn augment(r: usize, cost: &[f64], n: usize, limit: f64, seen: &mut [bool], row_of: &mut [usize]) -> bool {
        for c in 0..n {
            if cost[r * n + c] <= limit && !seen[c] {
                seen[c] = true;
                if row_of[c] == usize::MAX || augment(row_of[c], cost, n, limit, seen, row_of) {
                    row_of[c] = r;
                    return true;
                }
            }
        }
        false
    }
    let mut row_of = vec![usize::MAX; n];
    (0..n).all(|r| augment(r, cost, n, limit, &mut vec![false; n], &mut row_of))
}

/// Whether any two of the straight transfers `(from, to)` cross.
pub fn any_crossing(segments: &[(DVec2, DVec2)]) -> bool {
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    segments.iter().enumerate().any(|(i, &(p1, p2))| {
        segments[i + 1..].iter().any(|&(q1, q2)| {
            let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
            let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
            d1 * d2 < 0.0 && d3 * d4 < 0.0
        })
    })
}

/// Minimum-cost perfect assignment of an n x n cost matrix (row-major): returns `col_of[row]`.
/// The O(n^3) shortest-augmenting-path form of the Hungarian algorithm (Kuhn-Munkres with potentials).
pub fn hungarian(cost: &[f64], n: usize) -> Vec<usize> {
    // 1-based arrays with a virtual column 0, as in the classic formulation.
    let inf = f64::INFINITY;
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; n + 1];
    let mut row_of_col = vec![0usize; n + 1];
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        row_of_col[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = row_of_col[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost[(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[row_of_col[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if row_of_col[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            row_of_col[j0] = row_of_col[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut col_of_row = vec![0; n];
    for j in 1..=n {
        if row_of_col[j] > 0 {
            col_of_row[row_of_col[j] - 1] = j - 1;
        }
    }
    col_of_row
}
