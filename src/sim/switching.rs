//! Formation switching (SPEC 9, Figure 5): which follower tracks which slot.
//!
//! `paper` mirrors the assignment (slot k <-> N+1-k) whenever the leader's heading has turned by
//! `switch_threshold` since the slots were last assigned, so followers swap sides instead of crossing
//! behind the leader. `optimal` solves the assignment problem (Hungarian algorithm, O(N^3), run at most
//! every `switch_interval` seconds and only when the leader's heading or the formation changed) on the
//! cost `distance + w * |heading change|`, and switches only when the new total beats the current one by
//! `switch_hysteresis`, so it does not chatter.

use super::robot::wrap;
use super::scenario::{FormationParams, Switching};
use glam::DVec2;

/// Slot assignment of one team and the bookkeeping of when it last changed.
#[derive(Clone, Debug)]
pub struct Assignment {
    /// `slot_of[f]` = 1-based slot of follower f (0-based follower index).
    pub slot_of: Vec<usize>,
    /// Leader heading when the slots were last assigned, rad.
    pub phi_at_assign: f64,
    /// Sim time of the last optimal check, s.
    pub last_check: f64,
}

impl Assignment {
    /// The identity assignment: follower k on slot k.
    pub fn identity(n: usize, phi: f64) -> Self {
        Self {
            slot_of: (1..=n).collect(),
            phi_at_assign: phi,
            last_check: f64::NEG_INFINITY,
        }
    }

    /// Mirror: slot k <-> N+1-k.
    pub fn mirror(&mut self) {
        let n = self.slot_of.len();
        for s in &mut self.slot_of {
            *s = n + 1 - *s;
        }
    }

    /// Updates the assignment for this step; returns true when it changed (a switch event).
    ///
    /// `followers` are the followers' (position, heading), read only by [`Switching::Optimal`] (the other
    /// modes may pass none); `slots` the 1-based slots' positions
    /// (`slots[k-1]`) and `slot_heading` the heading a follower has on its slot.
    #[inline]
    pub fn update(
        &mut self,
        p: &FormationParams,
        phi: f64,
        t: f64,
        followers: &[(DVec2, f64)],
        slots: &[DVec2],
        slot_heading: f64,
    ) -> bool {
        match p.switching {
            Switching::Off => false,
            Switching::Paper => {
                if wrap(phi - self.phi_at_assign).abs() >= p.switch_threshold - 1e-9 {
                    self.mirror();
                    self.phi_at_assign = phi;
                    true
                } else {
                    false
                }
            }
            Switching::Optimal => {
                if t - self.last_check < p.switch_interval {
                    return false;
                }
                self.last_check = t;
                let n = followers.len();
                let cost = |f: usize, s: usize| {
                    let (pos, th) = followers[f];
                    pos.distance(slots[s]) + p.switch_heading_weight * wrap(slot_heading - th).abs()
                };
                let current: f64 = (0..n).map(|f| cost(f, self.slot_of[f] - 1)).sum();
                let matrix: Vec<f64> = (0..n)
                    .flat_map(|f| (0..n).map(move |s| (f, s)))
                    .map(|(f, s)| cost(f, s))
                    .collect();
                let best = hungarian(&matrix, n);
                let best_total: f64 = best.iter().enumerate().map(|(f, &s)| cost(f, s)).sum();
                if best_total < current - p.switch_hysteresis {
                    for (f, s) in best.into_iter().enumerate() {
                        self.slot_of[f] = s + 1;
                    }
                    self.phi_at_assign = phi;
                    true
                } else {
                    false
                }
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn mirror_swaps_slot_k_with_n_plus_1_minus_k() {
        let mut a = Assignment::identity(5, 0.0);
        a.mirror();
        assert_eq!(a.slot_of, vec![5, 4, 3, 2, 1]);
        a.mirror();
        assert_eq!(a.slot_of, vec![1, 2, 3, 4, 5]);
    }

    #[test]
    fn paper_mode_switches_at_the_threshold_only() {
        let p = FormationParams::default();
        let mut a = Assignment::identity(2, PI / 2.0);
        let dummy = [(DVec2::ZERO, 0.0); 2];
        let slots = [DVec2::ZERO; 2];
        assert!(!a.update(&p, PI / 2.0 - 1.0, 0.0, &dummy, &slots, 0.0));
        assert!(a.update(&p, 0.0, 0.1, &dummy, &slots, 0.0), "a 90 degree turn switches");
        assert_eq!(a.slot_of, vec![2, 1]);
        assert!(
            !a.update(&p, 0.1, 0.2, &dummy, &slots, 0.0),
            "re-armed from the new heading"
        );
    }

    #[test]
    fn hungarian_matches_brute_force() {
        // Deterministic pseudo-random matrices, checked against all permutations for n <= 6.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as f64 / (1u64 << 31) as f64
        };
        for n in 1..=6 {
            for _ in 0..20 {
                let m: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
                let got = hungarian(&m, n);
                let total = |perm: &[usize]| perm.iter().enumerate().map(|(i, &j)| m[i * n + j]).sum::<f64>();
                let mut perm: Vec<usize> = (0..n).collect();
                let mut best = f64::INFINITY;
                permute(&mut perm, 0, &mut |p| best = best.min(total(p)));
                assert!((total(&got) - best).abs() < 1e-12, "n={n}");
            }
        }
    }

    fn permute(p: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
        if k == p.len() {
            f(p);
            return;
        }
        for i in k..p.len() {
            p.swap(k, i);
            permute(p, k + 1, f);
            p.swap(k, i);
        }
    }

    #[test]
    fn optimal_mode_swaps_crossed_followers_with_hysteresis() {
        let p = FormationParams {
            switching: Switching::Optimal,
            ..FormationParams::default()
        };
        let slots = [DVec2::new(-1.0, 0.0), DVec2::new(1.0, 0.0)];
        // Followers sit on each other's slots: swapping saves 4 m.
        let followers = [(DVec2::new(1.0, 0.0), 0.0), (DVec2::new(-1.0, 0.0), 0.0)];
        let mut a = Assignment::identity(2, 0.0);
        assert!(a.update(&p, 0.0, 0.0, &followers, &slots, 0.0));
        assert_eq!(a.slot_of, vec![2, 1]);
        // Nearly symmetric: a gain below the hysteresis does not switch back.
        let followers = [(DVec2::new(0.05, 0.0), 0.0), (DVec2::new(-0.05, 0.0), 0.0)];
        assert!(!a.update(&p, 0.0, 1.0, &followers, &slots, 0.0));
    }
}
