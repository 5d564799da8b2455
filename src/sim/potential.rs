//! Potential field (eq 14, 15, docs/METHOD.md §5): attraction to the target, repulsion from everything closer than
//! `d0`, and the safe waypoint they give.

use glam::DVec2;

/// Eq 14: `F_a = -K_a (p - t)` when `|p - t| > eps`, else 0.
pub fn attractive(p: DVec2, target: DVec2, k_a: f64, eps: f64) -> DVec2 {
    let d = p - target;
    if d.length() > eps { -k_a * d } else { DVec2::ZERO }
}

/// Eq 15: `F_r = K_r (1/rho - 1/d0) (1/rho^2) n` for clearance `rho < d0` (surface to surface), else 0.
/// `away` is the unit vector pointing away from the object; `rho` is floored at `rho_min` so nothing
/// divides by zero, even when bodies overlap.
pub fn repulsive(rho: f64, away: DVec2, k_r: f64, d0: f64, rho_min: f64) -> DVec2 {
    if rho >= d0 {
        return DVec2::ZERO;
    }
    let r = rho.max(rho_min);
    k_r * (1.0 / r - 1.0 / d0) / (r * r) * away
}

/// Eq 15 with its influence cut from `d0` to `reach` (a follower's slot clearance, in (0, d0]), `k_r`
/// scaled by `(reach / d0)^4`. The field's stiffness at the edge of its reach is `k_r / reach^4`, so
/// cut to a 0.05 m margin unscaled it would be about 1300 times stiffer there than at `d0 = 0.3` m,
/// and a robot a few millimetres inside its slot's clearance would be pushed the whole `max_step`.
/// Scaled, the edge is as soft as the full field's, and the force still grows as `1/rho^3` towards
/// the obstacle (`(reach / d0)^4` times the cut field's; the governor stops the robot short of it).
/// Nothing repels without a reach.
pub fn repulsive_within(rho: f64, away: DVec2, k_r: f64, d0: f64, reach: f64, rho_min: f64) -> DVec2 {
    if reach <= 0.0 {
        return DVec2::ZERO;
    }
    repulsive(rho, away, k_r * (reach / d0).powi(4), reach, rho_min)
}

/// The safe waypoint `w = p + clamp(F, max_step)`.
pub fn safe_waypoint(p: DVec2, force: DVec2, max_step: f64) -> DVec2 {
    p + force.clamp_length_max(max_step)
}

/// Where a robot heads instead of `target` while its straight way there runs through a disc: when the
/// segment from `p` to `target` passes the disc's centre `c` closer than `block` (and `target` itself is
/// outside `block`), the tangent point from `p` onto the circle of radius `pass` around `c`, on the side
/// the segment already leans to (inside `pass`, a quarter turn around the circle). `None` when the way is
/// clear.
///
/// The potential field alone has a local minimum there: the attraction pulls straight through the disc,
/// the disc's repulsion pushes straight back, and the robot stops in front of it. A follower whose slot
/// moved behind its leader after a sharp turn meets this; so does the leader, whose governor then holds
/// it for the follower (the team deadlocks). Aiming at the tangent point walks around the disc.
pub fn detour(p: DVec2, target: DVec2, c: DVec2, block: f64, pass: f64) -> Option<DVec2> {
    let seg = target - p;
    let len2 = seg.length_squared();
    let u = (c - p).dot(seg) / len2;
    if !(u > 0.0 && u < 1.0) || (p + seg * u).distance(c) >= block || target.distance(c) <= block {
        return None;
    }
    // The segment leaves `c` on its left (lean > 0) or right: pass on that side.
    let lean = seg.perp_dot(c - p);
    let side = if lean > 0.0 { -1.0 } else { 1.0 };
    let from_c = p - c;
    let d = from_c.length();
    let pass = pass.max(block);
    let angle = if d > pass {
        (pass / d).acos()
    } else {
        std::f64::consts::FRAC_PI_2
    };
    let dir = DVec2::from_angle(-side * angle).rotate(from_c / d.max(f64::MIN_POSITIVE));
    Some(c + dir * pass)
}

/// Unit vector from `from` to `p`; an arbitrary fixed direction when they coincide.
pub fn away_from(p: DVec2, from: DVec2) -> DVec2 {
    (p - from).try_normalize().unwrap_or(DVec2::X)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsion_is_zero_outside_d0_and_grows_inside() {
        let n = DVec2::X;
        assert_eq!(repulsive(0.5, n, 0.01, 0.4, 0.01), DVec2::ZERO);
        assert_eq!(repulsive(0.4, n, 0.01, 0.4, 0.01), DVec2::ZERO);
        let mut last = 0.0;
        for rho in [0.39, 0.3, 0.2, 0.1, 0.05, 0.02] {
            let f = repulsive(rho, n, 0.01, 0.4, 0.01);
            assert!(f.x > last && f.y == 0.0, "rho {rho}: {f:?} must exceed {last}");
            last = f.x;
        }
        // Overlap (negative clearance) stays finite and pushes away.
        let f = repulsive(-0.1, -n, 0.01, 0.4, 0.01);
        assert!(f.x < 0.0 && f.x.is_finite());
    }

    #[test]
    fn a_field_cut_to_a_slots_clearance_is_as_soft_at_its_edge_as_the_full_field() {
        let (n, k_r, d0, rho_min) = (DVec2::X, 0.002, 0.3, 0.01);
        let stiffness = |f: &dyn Fn(f64) -> f64, at: f64| (f(at - 1e-6) - f(at)) / 1e-6;
        let full = |rho: f64| repulsive(rho, n, k_r, d0, rho_min).x;
        for reach in [0.05, 0.1, 0.2, 0.3] {
            let cut = |rho: f64| repulsive_within(rho, n, k_r, d0, reach, rho_min).x;
            let (edge, full_edge) = (stiffness(&cut, reach), stiffness(&full, d0));
            assert!(
                (edge / full_edge - 1.0).abs() < 1e-3,
                "reach {reach}: {edge} against {full_edge}"
            );
            assert_eq!(cut(reach), 0.0);
            // Still a barrier: it grows without bound (to rho_min) towards the obstacle.
            assert!(cut(rho_min) > 100.0 * cut(0.9 * reach), "reach {reach}");
        }
        // 5 mm inside a 0.05 m reach: a push of millimetres, not the unscaled field's metres.
        let inside = repulsive_within(0.045, n, k_r, d0, 0.05, rho_min).x;
        assert!(inside < 0.01, "{inside}");
        assert!(repulsive(0.045, n, k_r, 0.05, rho_min).x > 1.0);
    }

    #[test]
    fn detour_walks_around_a_disc_on_the_side_the_way_leans_to() {
        let c = DVec2::ZERO;
        // Straight through the centre from the left: no detour when the way is clear or the target is in
        // the disc, a tangent point otherwise.
        let p = DVec2::new(-2.0, 0.01);
        assert_eq!(detour(p, DVec2::new(-1.0, 0.0), c, 0.3, 0.5), None);
        assert_eq!(detour(p, DVec2::new(0.2, 0.0), c, 0.3, 0.5), None);
        assert_eq!(detour(DVec2::new(-2.0, 2.0), DVec2::new(2.0, 2.0), c, 0.3, 0.5), None);
        let d = detour(p, DVec2::new(2.0, 0.01), c, 0.3, 0.5).expect("the way runs through the disc");
        assert!((d.length() - 0.5).abs() < 1e-12, "{d:?} is on the pass circle");
        assert!(d.y > 0.0, "{d:?}: the way leans above the centre, so it passes above");
        assert!(
            (d - p).dot(d - c).abs() < 1e-9,
            "{d:?} is the tangent point seen from p"
        );
        let below = detour(DVec2::new(-2.0, -0.01), DVec2::new(2.0, -0.01), c, 0.3, 0.5).unwrap();
        assert!(below.y < 0.0, "{below:?}");
        // Inside the pass circle: a quarter turn around it, toward the far side.
        let inside = detour(DVec2::new(-0.4, 0.05), DVec2::new(2.0, 0.05), c, 0.3, 0.5).unwrap();
        assert!(inside.y > 0.45 && inside.x.abs() < 0.1, "{inside:?}");
    }

    #[test]
    fn attraction_points_at_the_target_with_a_dead_zone() {
        let f = attractive(DVec2::new(1.0, 1.0), DVec2::new(3.0, 1.0), 0.5, 0.01);
        assert_eq!(f, DVec2::new(1.0, 0.0));
        assert_eq!(attractive(DVec2::ZERO, DVec2::new(0.001, 0.0), 1.0, 0.01), DVec2::ZERO);
        let w = safe_waypoint(DVec2::ZERO, DVec2::new(3.0, 4.0), 1.0);
        assert!((w.length() - 1.0).abs() < 1e-12);
    }
}
