//! [`build`]: the world's state as a [`Scene`], one function per layer, each switched by its
//! [`ViewOptions`] flag. Layers are pushed in drawing order within each list of the scene, so the
//! order of the calls in [`build`] is the order things are drawn in.

use super::*;
use crate::sim::{Role, Team, World};

pub(super) fn v2(p: glam::DVec2) -> Vec2 {
    Vec2::new(p.x as f32, p.y as f32)
}

/// The body colour of a robot by its role.
pub fn robot_color(role: Role) -> Rgba {
    match role {
        Role::Leader => palette::LEADER,
        Role::Follower(k) => palette::FOLLOWERS[k % palette::FOLLOWERS.len()],
    }
}

/// A robot's display name: "L", "F1", ... (with the team's number when there are several teams),
/// written into one string: the scene names every robot every frame.
pub fn robot_name(world: &World, i: usize) -> String {
    use std::fmt::Write;
    let r = &world.robots[i];
    let mut name = String::with_capacity(12);
    // (Writing into a String cannot fail.)
    match r.role {
        Role::Leader => name.push('L'),
        Role::Follower(k) => _ = write!(name, "F{}", k + 1),
    }
    if world.teams.len() > 1 {
        _ = write!(name, ".{}", r.team + 1);
    }
    name
}

/// What the camera fits by default: the scenario's map, or everything in it plus 1 m.
pub fn world_bounds(world: &World) -> Bounds {
    if let Some((min, max)) = world.scenario.map.as_ref().and_then(|m| m.bounds()) {
        return Bounds {
            min: Vec2::new(min[0] as f32, min[1] as f32),
            max: Vec2::new(max[0] as f32, max[1] as f32),
        };
    }
    let mut pts: Vec<Vec2> = world.robots.iter().map(|r| v2(r.pose.pos())).collect();
    for t in &world.teams {
        pts.extend(t.path.points.iter().map(|p| v2(*p)));
    }
    for o in &world.obstacles.shapes {
        pts.push(v2(o.min));
        pts.push(v2(o.max));
    }
    Bounds::around(pts)
        .unwrap_or(Bounds {
            min: Vec2::ZERO,
            max: Vec2::ONE,
        })
        .expanded(1.0)
}

/// Trail segments a scene holds at most (about): beyond it, trails keep every k-th point. On a software
/// rasteriser each segment costs its triangles' setup, whatever its size; 5000 is 8 robots' full 60 s
/// trails, and a swarm's trails still read as paths.
pub const TRAIL_SEGMENTS: usize = 5_000;

/// Most teams whose sizes `a` are listed one by one; beyond it, [`sizes_text`] gives their range.
pub const LISTED_SIZES: usize = 4;

/// The teams' formation sizes `a` with `decimals` decimals and the unit: each listed (`1.00, 0.55 m`)
/// for up to [`LISTED_SIZES`] teams, else their range (`0.55-1.00 m, 333 teams`), so a swarm's HUD and
/// metrics stay one short line.
pub fn sizes_text(world: &World, decimals: usize) -> String {
    let sizes = world.teams.iter().map(|t| t.a);
    if world.teams.len() <= LISTED_SIZES {
        return format!(
            "{} m",
            sizes.map(|a| format!("{a:.decimals$}")).collect::<Vec<_>>().join(", ")
        );
    }
    let (lo, hi) = sizes.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| (lo.min(a), hi.max(a)));
    format!("{lo:.decimals$}-{hi:.decimals$} m, {} teams", world.teams.len())
}

/// A layer drawn from the whole world.
type Layer = fn(&mut Scene, &World);

/// Turns the world's current state into draw data.
pub fn build(world: &World, view: &ViewOptions) -> Scene {
    let mut scene = Scene::empty(palette::BACKGROUND, world_bounds(world));
    if view.grid {
        grid(&mut scene);
    }
    if view.obstacles {
        obstacles(&mut scene, world);
    }
    if view.path {
        for (t, spec) in world.teams.iter().zip(&world.scenario.teams) {
            path(&mut scene, t, spec);
        }
    }
    // Obstacle outlines and paths: nothing after them is fixed to the world.
    scene.fixed_lines = scene.lines.len();
    if view.trails {
        trails(&mut scene, world);
    } else {
        scene.steady_lines = scene.fixed_lines;
    }
    // A team's layers one team after another, so each team's formation is drawn over the last's.
    for t in &world.teams {
        if view.formation_polygon {
            formation_polygon(&mut scene, world, t);
        }
        if view.a_circle {
            a_circle(&mut scene, t);
        }
        if view.detection_radius {
            detection_radius(&mut scene, world, t);
        }
        if view.vrc {
            vrc(&mut scene, t);
        }
        if view.slots {
            slots(&mut scene, world, t);
        }
    }
    // The robots' layers, in drawing order.
    let robot_layers: [(bool, Layer); 9] = [
        (view.obstacles, velocities),
        (view.scans, scans),
        (view.d0_rings, d0_rings),
        (view.ghosts, ghosts),
        (view.robots, robots),
        (view.waypoints, waypoints),
        (view.forces, forces),
        (view.robot_labels, robot_labels),
        (view.hud, hud),
    ];
    for (shown, layer) in robot_layers {
        if shown {
            layer(&mut scene, world);
        }
    }
    if view.legend {
        legend(&mut scene, world);
    }
    scene
}

/// The metre grid with its axes and labels.
fn grid(scene: &mut Scene) {
    scene.grid = Some(Grid {
        spacing_m: 1.0,
        line: palette::GRID,
        axis: palette::AXIS,
        labels: true,
    });
}

/// Every obstacle filled and outlined; an image map's rectangles filled only, since their edges
/// inside a wall are no edge of it.
fn obstacles(scene: &mut Scene, world: &World) {
    for (i, o) in world.obstacles.shapes.iter().enumerate() {
        if let Some(points) = o.polygon() {
            let pts: Vec<Vec2> = points.iter().map(|p| v2(*p)).collect();
            if world.obstacles.is_map_cell(i) {
                scene.polygons.push(FilledPolygon {
                    points: pts,
                    fill: palette::OBSTACLE_FILL,
                });
                continue;
            }
            scene.polygons.push(FilledPolygon {
                points: pts.clone(),
                fill: palette::OBSTACLE_FILL,
            });
            scene.push_polyline(&pts, true, 1.5, palette::OBSTACLE_EDGE);
        } else if let Some((c, r)) = o.circle() {
            scene.discs.push(Disc {
                center: v2(c),
                radius_m: r as f32,
                fill: palette::OBSTACLE_FILL,
                outline: palette::OBSTACLE_EDGE,
                outline_px: 1.5,
            });
        }
    }
}

/// Seconds of travel a moving obstacle's velocity arrow shows.
const VELOCITY_ARROW_S: f64 = 2.0;

/// An arrow from each moving obstacle's centre along its velocity, [`VELOCITY_ARROW_S`] of travel long.
fn velocities(scene: &mut Scene, world: &World) {
    for m in &world.obstacles.movers {
        let o = &world.obstacles.shapes[m.shape];
        let c = 0.5 * (o.min + o.max);
        if m.velocity.length() > 1e-3 {
            scene.arrows.push(Arrow {
                from: v2(c),
                to: v2(c + m.velocity * VELOCITY_ARROW_S),
                width_px: 2.0,
                color: palette::OBSTACLE_VELOCITY,
            });
        }
    }
}

/// Each robot's last lidar scan: the surfaces its hits make, and the hits.
fn scans(scene: &mut Scene, world: &World) {
    let p = &world.scenario.sensing.lidar;
    for scan in &world.scans {
        for s in &scan.surfaces.shapes {
            if let Some([a, b]) = s.segment_ends()
                && a != b
            {
                scene.push_polyline(&[v2(a), v2(b)], false, 1.5, palette::SCAN);
            }
        }
        for hit in scan.hits(p) {
            scene.markers.push(Marker {
                pos: v2(hit),
                kind: MarkerKind::Dot,
                size_px: 3.0,
                color: palette::SCAN,
            });
        }
    }
}

/// The path a team's leader follows (its corners rounded), with a dot on each waypoint given or, for
/// a team that plans, on each corner of its plan, and a square on its goal.
fn path(scene: &mut Scene, t: &Team, spec: &crate::sim::scenario::Team) {
    let pts: Vec<Vec2> = t.path.points.iter().map(|p| v2(*p)).collect();
    scene.push_polyline(&pts, false, 1.5, palette::PATH);
    let given = spec.path.iter().map(|p| glam::DVec2::from(*p));
    let planned = t.plan.iter().flat_map(|plan| plan.waypoints.iter().copied());
    for p in given.chain(planned) {
        scene.markers.push(Marker {
            pos: v2(p),
            kind: MarkerKind::Dot,
            size_px: 6.0,
            color: palette::PATH,
        });
    }
    // The goal: where the path ends, or where a team that no path takes there plans to.
    if let Some(end) = t.goal.map(v2).or_else(|| pts.last().copied()) {
        scene.markers.push(Marker {
            pos: end,
            kind: MarkerKind::Square,
            size_px: 10.0,
            color: palette::PATH,
        });
    }
}

/// Every robot's trail, fading from its oldest point to its newest. The segments between recorded
/// points come first and end the steady lines ([`Scene::steady_lines`]): they change only when a
/// point is recorded. Then each robot's segment from its newest point to where it is now.
fn trails(scene: &mut Scene, world: &World) {
    // Every `stride`-th trail point (each trail's newest point and the robot always), so the scene
    // holds at most about TRAIL_SEGMENTS segments: a swarm's trails would otherwise be hundreds of
    // thousands of tiny quads, each costing triangle setup.
    let points: usize = world.robots.iter().map(|r| r.trail.len()).sum();
    let stride = points.div_ceil(TRAIL_SEGMENTS).max(1);
    // Fades from transparent (the oldest point, k = 0) to 180 (the newest, k = n - 1, and the robot).
    let alpha = |k: usize, n: usize| (20.0 + 160.0 * k as f32 / n.max(1) as f32).min(180.0) as u8;
    for r in &world.robots {
        let n = r.trail.len();
        let c = robot_color(r.role);
        let mut prev: Option<Vec2> = None;
        let kept = r
            .trail
            .iter()
            .enumerate()
            .filter(|(k, _)| (n - 1 - k).is_multiple_of(stride));
        for (k, p) in kept {
            let p = v2(*p);
            if let Some(a) = prev {
                scene.lines.push(Line {
                    a,
                    b: p,
                    width_px: 1.5,
                    color: palette::with_alpha(c, alpha(k, n)),
                });
            }
            prev = Some(p);
        }
    }
    scene.steady_lines = scene.lines.len();
    for r in &world.robots {
        if let Some(last) = r.trail.back() {
            scene.lines.push(Line {
                a: v2(*last),
                b: v2(r.pose.pos()),
                width_px: 1.5,
                color: palette::with_alpha(robot_color(r.role), alpha(r.trail.len(), r.trail.len())),
            });
        }
    }
}

/// The formation's polygon: the leader as its followers see it, then the slots.
fn formation_polygon(scene: &mut Scene, world: &World, t: &Team) {
    let mut pts = vec![v2(world.seen_pose(t.leader).pos())];
    pts.extend(t.slots.iter().map(|p| v2(*p)));
    scene.push_polyline(&pts, true, 1.5, palette::FORMATION);
}

/// The circle of radius `a` round the team's VRc.
fn a_circle(scene: &mut Scene, t: &Team) {
    scene.discs.push(Disc {
        center: v2(t.vrc),
        radius_m: t.a as f32,
        fill: [0, 0, 0, 0],
        outline: palette::FORMATION,
        outline_px: 1.0,
    });
}

/// The leader's obstacle detection radius, lightly filled.
fn detection_radius(scene: &mut Scene, world: &World, t: &Team) {
    scene.discs.push(Disc {
        center: v2(world.robots[t.leader].pose.pos()),
        radius_m: world.scenario.sensing.detection_radius as f32,
        fill: palette::with_alpha(palette::LEADER, 18),
        outline: palette::with_alpha(palette::LEADER, 110),
        outline_px: 1.0,
    });
}

/// The team's VRc, a cross.
fn vrc(scene: &mut Scene, t: &Team) {
    scene.markers.push(Marker {
        pos: v2(t.vrc),
        kind: MarkerKind::Cross,
        size_px: 12.0,
        color: palette::VRC,
    });
}

/// Each follower's slot, a diamond in the follower's colour.
fn slots(scene: &mut Scene, world: &World, t: &Team) {
    for &fi in &t.followers {
        let f = &world.robots[fi];
        scene.markers.push(Marker {
            pos: v2(t.slots[f.slot - 1]),
            kind: MarkerKind::Diamond,
            size_px: 10.0,
            color: palette::with_alpha(robot_color(f.role), 200),
        });
    }
}

/// The ring at `d0` (the repulsive potential's reach) past each robot's body.
fn d0_rings(scene: &mut Scene, world: &World) {
    let s = &world.scenario;
    for r in &world.robots {
        scene.discs.push(Disc {
            center: v2(r.pose.pos()),
            radius_m: s.robot.radius as f32 + s.potential.d0 as f32,
            fill: [0, 0, 0, 0],
            outline: [0, 0, 0, 60],
            outline_px: 1.0,
        });
    }
}

/// A faint robot where each robot believes it is, when that is off its true pose.
fn ghosts(scene: &mut Scene, world: &World) {
    let radius = world.scenario.robot.radius as f32;
    for r in &world.robots {
        let moved = r.estimate.pos().distance(r.pose.pos()) > 0.01 || (r.estimate.theta - r.pose.theta).abs() > 0.02;
        if moved {
            scene.robots.push(RobotGlyph {
                center: v2(r.estimate.pos()),
                heading: r.estimate.theta as f32,
                radius_m: radius,
                body: palette::with_alpha(robot_color(r.role), 60),
                detail: palette::with_alpha(palette::DETAIL, 60),
            });
        }
    }
}

/// Every robot at its true pose.
fn robots(scene: &mut Scene, world: &World) {
    let radius = world.scenario.robot.radius as f32;
    for r in &world.robots {
        scene.robots.push(RobotGlyph {
            center: v2(r.pose.pos()),
            heading: r.pose.theta as f32,
            radius_m: radius,
            body: robot_color(r.role),
            detail: palette::DETAIL,
        });
    }
}

/// Each robot's current waypoint, a dot in its colour.
fn waypoints(scene: &mut Scene, world: &World) {
    for r in &world.robots {
        scene.markers.push(Marker {
            pos: v2(r.waypoint),
            kind: MarkerKind::Dot,
            size_px: 6.0,
            color: robot_color(r.role),
        });
    }
}

/// Each robot's attractive and repulsive forces: displacements (m), drawn to scale from the robot.
fn forces(scene: &mut Scene, world: &World) {
    let max_step = world.scenario.potential.max_step;
    for r in &world.robots {
        let p = r.pose.pos();
        for (f, c) in [
            (r.force_attractive, palette::ATTRACTIVE),
            (r.force_repulsive, palette::REPULSIVE),
        ] {
            let f = f.clamp_length_max(max_step * 2.0);
            if f.length() > 0.02 {
                scene.arrows.push(Arrow {
                    from: v2(p),
                    to: v2(p + f),
                    width_px: 2.0,
                    color: c,
                });
            }
        }
    }
}

/// Each robot's name beside it, one that stands back in a crowd.
fn robot_labels(scene: &mut Scene, world: &World) {
    let radius = world.scenario.robot.radius as f32;
    for (i, r) in world.robots.iter().enumerate() {
        scene.labels.push(Label {
            anchor: Anchor::World(v2(r.pose.pos()) + Vec2::new(radius * 1.1, radius * 1.1)),
            align: Align::BottomLeft,
            text: robot_name(world, i),
            size_px: 12.0,
            color: palette::TEXT,
            hide_in_crowd: true,
        });
    }
}

/// The scenario's name, the time and the formation sizes in the top-left corner.
fn hud(scene: &mut Scene, world: &World) {
    let s = &world.scenario;
    let name = if s.name.is_empty() { "scenario" } else { &s.name };
    scene.labels.push(Label {
        anchor: Anchor::Screen(Vec2::new(8.0, 6.0)),
        align: Align::TopLeft,
        text: format!("{name}   t = {:.2} s   a = {}", world.time, sizes_text(world, 2)),
        size_px: 14.0,
        color: palette::TEXT,
        hide_in_crowd: false,
    });
}

/// The legend: the leader, as many followers as the largest team has (up to the palette's), the
/// VRc and, where there are any, obstacles.
fn legend(scene: &mut Scene, world: &World) {
    scene.legend.push(LegendEntry {
        color: palette::LEADER,
        text: "leader".to_owned(),
    });
    let n = world.teams.iter().map(|t| t.followers.len()).max().unwrap_or(0);
    for k in 0..n.min(palette::FOLLOWERS.len()) {
        scene.legend.push(LegendEntry {
            color: palette::FOLLOWERS[k],
            text: format!("follower {}", k + 1),
        });
    }
    scene.legend.push(LegendEntry {
        color: palette::VRC,
        text: "VRc / formation".to_owned(),
    });
    if !world.obstacles.shapes.is_empty() {
        scene.legend.push(LegendEntry {
            color: palette::OBSTACLE_FILL,
            text: "obstacle".to_owned(),
        });
    }
    if !world.scans.is_empty() {
        scene.legend.push(LegendEntry {
            color: palette::SCAN,
            text: "lidar scan".to_owned(),
        });
    }
}
