//! The VRc formation (eq 9-11, docs/METHOD.md §3): a virtual centre a distance `a` behind the leader, followers on
//! the regular (N+1)-gon of circumradius `a` around it, and the column used when a gap is too narrow.

use glam::DVec2;
use std::f64::consts::TAU;

/// The formation's geometry at one leader pose (eq 9-11), with the heading's cosine and sine computed
/// once for all of its slots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    leader: DVec2,
    /// (cos phi, sin phi).
    dir: DVec2,
}

impl Frame {
    /// The frame of a leader at `p_l` with heading reference `phi`.
    pub fn new(p_l: DVec2, phi: f64) -> Self {
        Self::along(p_l, DVec2::from_angle(phi))
    }

    /// The frame of a leader at `p_l` whose heading reference has the unit direction `dir`
    /// (`(cos phi, sin phi)`, when the caller has it at hand already).
    pub fn along(p_l: DVec2, dir: DVec2) -> Self {
        Self { leader: p_l, dir }
    }

    /// The unit direction of the frame's heading reference, `(cos phi, sin phi)`.
    pub fn heading(&self) -> DVec2 {
        self.dir
    }

    /// Eq 9: the VRc, `a` behind the leader.
    pub fn vrc(&self, a: f64) -> DVec2 {
        self.leader - a * self.dir
    }

    /// Eq 10-11: the slot whose unit offset around the VRc, in the leader's frame, is `offset` (one of
    /// [`slot_offsets`]): `VRc + a (cos(phi + angle), sin(phi + angle))`.
    pub fn slot(&self, a: f64, offset: DVec2) -> DVec2 {
        self.vrc(a) + a * self.dir.rotate(offset)
    }

    /// Column slot `k` (1-based): single file behind the leader, `spacing` apart.
    pub fn column_slot(&self, spacing: f64, k: usize) -> DVec2 {
        self.leader - spacing * k as f64 * self.dir
    }
}

/// Angle of slot `k` (1-based) around the VRc, relative to the leader's direction: 2 pi k / (N+1).
pub fn slot_angle(k: usize, n: usize) -> f64 {
    TAU * k as f64 / (n + 1) as f64
}

/// The unit offsets (cos, sin of [`slot_angle`]) of slots 1..=n, in order.
pub fn slot_offsets(n: usize) -> Vec<DVec2> {
    (1..=n).map(|k| DVec2::from_angle(slot_angle(k, n))).collect()
}

/// Eq 9: the VRc, `a` behind the leader at `p_l` with heading reference `phi`.
pub fn vrc(p_l: DVec2, phi: f64, a: f64) -> DVec2 {
    Frame::new(p_l, phi).vrc(a)
}

/// Eq 10-11 generalised: slot `k` (1-based) of `n` followers,
/// `VRc + a (cos(phi + 2 pi k/(N+1)), sin(...))`. For N = 2, slot 1 is the left one (+120 deg) and slot 2
/// the right one (-120 deg).
pub fn slot(p_l: DVec2, phi: f64, a: f64, k: usize, n: usize) -> DVec2 {
    Frame::new(p_l, phi).slot(a, DVec2::from_angle(slot_angle(k, n)))
}

/// Column slot `k` (1-based): single file behind the leader, `spacing` apart.
pub fn column_slot(p_l: DVec2, phi: f64, spacing: f64, k: usize) -> DVec2 {
    Frame::new(p_l, phi).column_slot(spacing, k)
}

/// How far `predictive`'s frame averages the path's heading either side of the leader, m
/// (docs/switching.md, "The frame on a rounded corner"): `blend` times `a`, at most as far as keeps
/// every slot within a third of `tolerance` of where the leader's heading puts it. On an arc of
/// radius `r` the averaged heading trails the leader's by up to `reach / (4 r)` where the arc ends,
/// and a slot `l` from the leader moves by `l` times that: the slot farthest from the leader
/// (`offsets` at size `a`) on the path's tightest arc (`least_radius`) bounds the reach.
pub fn frame_reach(blend: f64, a: f64, offsets: &[DVec2], tolerance: f64, least_radius: f64) -> f64 {
    let lever = a * offsets.iter().map(|&u| (u - DVec2::X).length()).fold(0.0, f64::max);
    let bound = if lever > 0.0 {
        4.0 * least_radius * tolerance / (3.0 * lever)
    } else {
        f64::INFINITY
    };
    (blend * a).min(bound)
}

/// How far the formation reaches to each side of the leader's heading line, per metre of `a`:
/// (left, right). For N = 2 both are sin(120 deg) = sqrt(3)/2, so the follower spread is a sqrt(3).
pub fn lateral_extent(n: usize) -> (f64, f64) {
    (1..=n).fold((0.0f64, 0.0f64), |(l, r), k| {
        let s = slot_angle(k, n).sin();
        (l.max(s), r.max(-s))
    })
}

/// Smallest `a` at which neighbouring polygon vertices (side 2 a sin(pi/(N+1))) are `2 radius + margin`
/// apart centre to centre: condition 1, robots must not overlap.
pub fn a_no_overlap(n: usize, radius: f64, margin: f64) -> f64 {
    (2.0 * radius + margin) / (2.0 * (std::f64::consts::PI / (n + 1) as f64).sin())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_frame_reach_keeps_the_farthest_slot_within_a_third_of_the_tolerance() {
        let (tol, blend) = (0.15, 0.1);
        for n in 1..=8 {
            let offsets = slot_offsets(n);
            for a in [0.5, 1.0, 1.5, 2.0, 3.0] {
                for radius in [0.25, 0.5, 1.0, 2.0] {
                    let reach = frame_reach(blend, a, &offsets, tol, radius);
                    let lever = offsets.iter().map(|&u| a * (u - DVec2::X).length()).fold(0.0, f64::max);
                    assert!(reach <= blend * a + 1e-12, "n={n} a={a} r={radius}");
                    assert!(
                        lever * reach / (4.0 * radius) <= tol / 3.0 + 1e-12,
                        "n={n} a={a} r={radius}"
                    );
                }
                // Without arcs nothing bounds it.
                assert_eq!(frame_reach(blend, a, &offsets, tol, f64::INFINITY), blend * a);
            }
        }
        // The paper's triangle on 1 m arcs keeps the whole 0.1 a; one follower 4 m behind its leader at
        // a = 2 gets 0.05 m.
        assert_eq!(frame_reach(blend, 1.0, &slot_offsets(2), tol, 1.0), 0.1);
        assert!((frame_reach(blend, 2.0, &slot_offsets(1), tol, 1.0) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn two_followers_make_the_papers_equilateral_triangle() {
        let l = DVec2::new(0.0, 2.0);
        let phi = PI / 2.0;
        let a = 1.0;
        let f1 = slot(l, phi, a, 1, 2);
        let f2 = slot(l, phi, a, 2, 2);
        let side = 3f64.sqrt();
        assert!((l.distance(f1) - side).abs() < 1e-12);
        assert!((l.distance(f2) - side).abs() < 1e-12);
        assert!((f1.distance(f2) - side).abs() < 1e-12);
        // 60 degrees at the leader.
        let ang = (f1 - l).angle_to(f2 - l).abs();
        assert!((ang - PI / 3.0).abs() < 1e-12);
        // Follower 1 is on the left of a leader heading north.
        assert!(f1.x < l.x && f2.x > l.x);
        // a = 0.55 gives the paper's 0.95 m.
        assert!((l.distance(slot(l, phi, 0.55, 1, 2)) - 0.9526).abs() < 1e-3);
        let (left, right) = lateral_extent(2);
        assert!((left + right - side).abs() < 1e-12);
    }

    #[test]
    fn n_followers_sit_on_a_regular_polygon() {
        for n in [1, 3, 5, 8] {
            let l = DVec2::new(1.0, -1.0);
            let (phi, a) = (0.7, 1.3);
            let c = vrc(l, phi, a);
            let mut pts = vec![l];
            pts.extend((1..=n).map(|k| slot(l, phi, a, k, n)));
            let side = 2.0 * a * (PI / (n + 1) as f64).sin();
            for i in 0..pts.len() {
                assert!((pts[i].distance(c) - a).abs() < 1e-12, "circumradius");
                let j = (i + 1) % pts.len();
                assert!((pts[i].distance(pts[j]) - side).abs() < 1e-12, "n={n} side {i}-{j}");
            }
        }
    }

    #[test]
    fn no_overlap_bound_makes_sides_two_radii_plus_margin() {
        let a = a_no_overlap(2, 0.15, 0.05);
        assert!((a * 3f64.sqrt() - 0.35).abs() < 1e-12);
    }
}
