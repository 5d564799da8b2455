//! Why a run ended short of its goal, in words: the `stop_detail` of a stalled run and of one whose
//! duration ran out. Each names the team, where its leader is and how far along its path, and what holds
//! it: obstacles on both sides (a local minimum of the potential field), robots escaping one, the
//! narrowest passage seen and the size it allows, followers the leader slows for, and a dead-reckoning
//! drift the controllers cannot see.

use super::{TeamMode, World};
use glam::DVec2;

/// Obstacles within this many `potential.d0` (plus the robot's radius) of the leader count as holding it.
const NEAR_D0: f64 = 2.0;
/// At most this many obstacles are named.
const NAMED_OBSTACLES: usize = 3;
/// A drift beyond this fraction of the formation's nominal size is named as a cause.
const DRIFT_FRACTION: f64 = 0.25;

/// `stalled`: team `ti` has not got [`super::PROGRESS_STEP`] farther along its path for
/// `leader.stall_time`.
pub(super) fn stalled(w: &World, ti: usize) -> String {
    let t = &w.teams[ti];
    format!(
        "{}: no progress along its path for {:.0} s (since t = {:.1} s); {}",
        t.name,
        w.time - t.progress_at,
        t.progress_at,
        state(w, ti)
    )
}

/// `duration`: the scenario's time ran out; what each team that has not arrived was doing, or, when
/// every leader arrived, how far the formation was from settling.
pub(super) fn out_of_time(w: &World) -> String {
    let behind: Vec<String> = (0..w.teams.len())
        .filter(|&ti| w.teams[ti].arrived_at.is_none())
        .map(|ti| {
            let t = &w.teams[ti];
            format!(
                "{}: {:.2} m short of its goal; {}",
                t.name,
                (t.path.length() - t.s_projection).max(0.0),
                state(w, ti)
            )
        })
        .collect();
    if !behind.is_empty() {
        return format!(
            "the duration ({:.1} s) ran out: {}",
            w.scenario.duration,
            behind.join("; ")
        );
    }
    let worst = w
        .robots
        .iter()
        .filter(|r| r.role != super::Role::Leader)
        .map(|r| r.slot_error)
        .fold(0.0, f64::max);
    format!(
        "the duration ({:.1} s) ran out while the formation settled: every leader reached its goal, the \
         worst follower was {worst:.3} m from its slot (formation.formed_tolerance {:.3} m)",
        w.scenario.duration, w.scenario.formation.formed_tolerance
    )
}

/// Where team `ti`'s leader is and every cause found that holds it.
fn state(w: &World, ti: usize) -> String {
    let t = &w.teams[ti];
    let s = &w.scenario;
    let leader = &w.robots[t.leader];
    let at = leader.pose.pos();
    let mut out = format!(
        "its leader is at ({:.2}, {:.2}), {:.2} of {:.2} m along its path",
        at.x,
        at.y,
        t.s_projection.min(t.path.length()),
        t.path.length()
    );
    let mut causes = Vec::new();
    if let Some(c) = obstacles_near(w, at) {
        causes.push(c);
    }
    let members = || std::iter::once(t.leader).chain(t.followers.iter().copied());
    let in_way = robots_in_the_way(w, t.leader);
    if !in_way.is_empty() {
        causes.push(format!("in front of the leader: {}", in_way.join(", ")));
    }
    let escaping = members().filter(|&i| w.robots[i].escaping).count();
    if escaping > 0 {
        causes.push(format!("{escaping} of its robots escaping a local minimum"));
    }
    let narrowest = t
        .constrictions
        .iter()
        .filter(|c| c.width.is_finite())
        .min_by(|a, b| a.width.total_cmp(&b.width));
    if let Some(c) = narrowest {
        causes.push(format!(
            "the narrowest passage it has seen is {:.3} m wide at ({:.2}, {:.2}) and allows a = {:.3} m \
             (its smallest formation is a = {:.3} m{})",
            c.width,
            c.point.x,
            c.point.y,
            c.a_req,
            t.a_floor,
            if t.mode == TeamMode::Column {
                "; it is in a column"
            } else {
                ""
            }
        ));
    }
    if let Some(at) = t.moving.wait_at {
        causes.push(format!(
            "the leader waits for a moving obstacle to clear its path at ({:.2}, {:.2})",
            at.x, at.y
        ));
    }
    if w.robots.iter().filter(|r| r.team == ti).any(|r| r.giving_way) {
        causes.push("its robots give way to a moving obstacle".to_owned());
    }
    if t.speed_fraction < 1.0 {
        let (k, lag) = t
            .followers
            .iter()
            .map(|&i| (i, w.robots[i].slot_error))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((t.leader, 0.0));
        causes.push(format!(
            "the leader is slowed to {:.0}% of leader.speed for its followers (r{k} is {lag:.2} m from its slot)",
            100.0 * t.speed_fraction
        ));
    }
    if s.noise.localization.dead_reckoned() {
        let (k, drift) = members()
            .map(|i| (i, w.robots[i].drift()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((t.leader, 0.0));
        if drift > DRIFT_FRACTION * s.formation.a {
            causes.push(format!(
                "r{k}'s dead-reckoned position is {drift:.2} m off its true one (noise.localization = \
                 \"{}\"; \"fused\" corrects the drift with absolute fixes)",
                s.noise.localization
            ));
        }
    }
    if causes.is_empty() {
        out += &format!("; nothing near it holds it (moving at {:.2} m/s)", leader.v.abs());
    } else {
        out += "; ";
        out += &causes.join("; ");
    }
    out
}

/// The obstacles within reach of the leader at `at`, nearest first, and whether two of them hold it from
/// opposite sides.
fn obstacles_near(w: &World, at: DVec2) -> Option<String> {
    let radius = w.scenario.robot.radius;
    let reach = NEAR_D0 * w.scenario.potential.d0 + radius;
    let mut near: Vec<(usize, f64, DVec2)> = Vec::new();
    w.obstacles.for_each_within(at, reach, |k, cl| {
        near.push((k, cl.signed_distance - radius, (cl.point - at).normalize_or_zero()));
    });
    near.sort_by(|a, b| a.1.total_cmp(&b.1));
    let named: Vec<String> = near
        .iter()
        .take(NAMED_OBSTACLES)
        .map(|(k, d, dir)| {
            if w.obstacles.is_map_cell(*k) {
                // An image map's rectangle has no name: the wall's point nearest the leader says where.
                let p = at + *dir * (d + radius);
                format!("the map's wall at ({:.2}, {:.2}) ({d:.2} m away)", p.x, p.y)
            } else {
                format!("obstacles.{k} ({d:.2} m away)")
            }
        })
        .collect();
    match near.as_slice() {
        [] => None,
        [_] => Some(format!("it is beside {}", named[0])),
        [first, rest @ ..] => {
            let opposite = rest.iter().any(|o| o.2.dot(first.2) < 0.0);
            Some(if opposite {
                format!(
                    "it is held between {} (a local minimum of the potential field)",
                    named.join(" and ")
                )
            } else {
                format!("it is beside {}", named.join(" and "))
            })
        }
    }
}

/// The robots within `potential.d0` of robot `i`'s body and in front of it (the speed governor slows it
/// for them), nearest first; one of another team is named with its team, and whether that team is parked
/// at its goal.
fn robots_in_the_way(w: &World, i: usize) -> Vec<String> {
    let me = &w.robots[i];
    let (at, heading) = (me.pose.pos(), me.pose.heading());
    let gap = |j: usize| at.distance(w.robots[j].pose.pos()) - 2.0 * w.scenario.robot.radius;
    let mut near: Vec<(usize, f64)> = (0..w.robots.len())
        .filter(|&j| j != i && gap(j) < w.scenario.potential.d0)
        .filter(|&j| (w.robots[j].pose.pos() - at).dot(heading) > 0.0)
        .map(|j| (j, gap(j)))
        .collect();
    near.sort_by(|a, b| a.1.total_cmp(&b.1));
    near.iter()
        .map(|&(j, d)| {
            let other = w.robots[j].team;
            if other == me.team {
                format!("r{j} ({d:.2} m away)")
            } else {
                let t = &w.teams[other];
                let parked = if t.arrived_at.is_some() {
                    ", parked at its goal"
                } else {
                    ""
                };
                format!("r{j} of {}{parked} ({d:.2} m away)", t.name)
            }
        })
        .collect()
}
