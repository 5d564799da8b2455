//! Plain draw data in world coordinates: *what* to draw, never *how*.
//!
//! `scene::build(&World, &ViewOptions)` turns a simulation state into a [`Scene`]; the renderer
//! (`render::Renderer::draw`) turns a `Scene` into pixels. A `Scene` holds no GPU handles, so it can be
//! built and inspected in tests without a GPU, and hand-made scenes can exercise the renderer.
//!
//! Conventions: world coordinates in metres (x right, y up); sizes that must stay legible at any zoom
//! (line widths, marker sizes, text) are in physical pixels. Colours are sRGB-encoded bytes with straight
//! (non-premultiplied) alpha, blended in sRGB space like egui, so a fully opaque colour lands in the
//! output image byte for byte.

pub use glam::Vec2;

/// sRGB-encoded colour, straight alpha.
pub type Rgba = [u8; 4];

/// Axis-aligned world rectangle (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec2,
    pub max: Vec2,
}

impl Bounds {
    /// Smallest bounds holding every point; `None` for no points.
    pub fn around(points: impl IntoIterator<Item = Vec2>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p)));
        Some(Self { min, max })
    }

    /// The same bounds grown by `margin` metres on every side.
    #[must_use]
    pub fn expanded(self, margin: f32) -> Self {
        Self {
            min: self.min - Vec2::splat(margin),
            max: self.max + Vec2::splat(margin),
        }
    }

    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }
}

/// Metre grid with labelled axes, drawn behind everything else over the whole view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Spacing of the minor lines, metres (typical 1.0).
    pub spacing_m: f32,
    pub line: Rgba,
    /// Colour of the x = 0 and y = 0 axes.
    pub axis: Rgba,
    /// Draw the metre numbers along the view's edges.
    pub labels: bool,
}

/// A filled simple polygon (convex or not, either winding); the renderer triangulates it.
#[derive(Clone, Debug, PartialEq)]
pub struct FilledPolygon {
    pub points: Vec<Vec2>,
    pub fill: Rgba,
}

/// A straight segment with round caps, `width_px` wide on screen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    pub a: Vec2,
    pub b: Vec2,
    pub width_px: f32,
    pub color: Rgba,
}

/// A disc of world radius, optionally outlined; a ring is a disc with a transparent fill.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    pub center: Vec2,
    pub radius_m: f32,
    pub fill: Rgba,
    pub outline: Rgba,
    /// Outline width in pixels, drawn inside the radius; 0 for none.
    pub outline_px: f32,
}

/// A differential-drive robot seen from above: body disc, heading tick and both wheels, to scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotGlyph {
    pub center: Vec2,
    /// Heading, radians CCW from +x.
    pub heading: f32,
    /// Body radius, metres.
    pub radius_m: f32,
    pub body: Rgba,
    /// Outline, heading tick and wheels.
    pub detail: Rgba,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerKind {
    Dot,
    Cross,
    Diamond,
    Square,
}

/// A fixed-size symbol at a world point (VRc, slots, waypoints, path points, goal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Marker {
    pub pos: Vec2,
    pub kind: MarkerKind,
    pub size_px: f32,
    pub color: Rgba,
}

/// An arrow from `from` to `to` (world), shaft `width_px` wide, head sized from the width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrow {
    pub from: Vec2,
    pub to: Vec2,
    pub width_px: f32,
    pub color: Rgba,
}

/// Where a label's anchor point is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Anchor {
    /// A world point (moves with the camera).
    World(Vec2),
    /// Pixels from the view's top-left corner (fixed on screen).
    Screen(Vec2),
}

/// Which point of the text's box sits on the anchor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    TopLeft,
    TopRight,
    Center,
    BottomLeft,
    BottomRight,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub anchor: Anchor,
    pub align: Align,
    pub text: String,
    pub size_px: f32,
    pub color: Rgba,
    /// One of many like it (a robot's name): the map leaves out every such label while more than
    /// [`CROWD_LABELS`] of them are anchored in view, as a map leaves out street names zoomed out.
    pub hide_in_crowd: bool,
}

/// The most [`Label::hide_in_crowd`] labels anchored in view for them to be drawn. Up to a few
/// hundred robots every one is named (where its name does not overlap another, `render::text`); a
/// view of `swarm-1000` whole would be rows of names, each several times the size of the robot it
/// names (0.6 pixels in radius), and cost a fifth of the map's frame: it shows them once zoomed in.
pub const CROWD_LABELS: usize = 300;

/// One legend entry: a colour swatch and its meaning, listed in a box in a view corner.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    pub color: Rgba,
    pub text: String,
}

/// Everything one frame shows. Layers are drawn in field order: background, grid, polygons, lines,
/// discs, robots, markers, arrows, labels, legend.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub background: Rgba,
    /// What the camera fits by default (the scenario's map plus a margin).
    pub bounds: Bounds,
    pub grid: Option<Grid>,
    pub polygons: Vec<FilledPolygon>,
    pub lines: Vec<Line>,
    /// How many of `lines`, from the first, are fixed to the world (obstacle outlines, paths). With the
    /// background, the grid and the polygons they are the scene's fixed layer, which a renderer draws
    /// once and copies while it stays the same (see [`crate::render::Renderer`]). Only a hint: any
    /// lines may be counted, at worst redrawing the layer each frame.
    pub fixed_lines: usize,
    /// How many of `lines`, from the first, change only now and then (at least `fixed_lines`): after
    /// the fixed ones, the trails' segments between recorded points, which change when the robots
    /// record a point, every [`crate::sim::TRAIL_INTERVAL`] of simulated time. A renderer keeps them
    /// drawn over the fixed layer as its steady layer (see [`crate::render::Renderer`]). A hint, like
    /// `fixed_lines`.
    pub steady_lines: usize,
    pub discs: Vec<Disc>,
    pub robots: Vec<RobotGlyph>,
    pub markers: Vec<Marker>,
    pub arrows: Vec<Arrow>,
    pub labels: Vec<Label>,
    pub legend: Vec<LegendEntry>,
}

impl Scene {
    /// A scene with nothing in it but the background.
    pub fn empty(background: Rgba, bounds: Bounds) -> Self {
        Self {
            background,
            bounds,
            grid: None,
            polygons: Vec::new(),
            lines: Vec::new(),
            fixed_lines: 0,
            steady_lines: 0,
            discs: Vec::new(),
            robots: Vec::new(),
            markers: Vec::new(),
            arrows: Vec::new(),
            labels: Vec::new(),
            legend: Vec::new(),
        }
    }

    /// Adds a polyline as round-capped segments; `closed` joins the last point to the first.
    pub fn push_polyline(&mut self, points: &[Vec2], closed: bool, width_px: f32, color: Rgba) {
        let n = points.len();
        if n < 2 {
            return;
        }
        let segments = if closed { n } else { n - 1 };
        for i in 0..segments {
            self.lines.push(Line {
                a: points[i],
                b: points[(i + 1) % n],
                width_px,
                color,
            });
        }
    }
}

/// Which layers a scene shows; every one can be switched off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(clippy::struct_excessive_bools)]
pub struct ViewOptions {
    pub grid: bool,
    pub obstacles: bool,
    pub robots: bool,
    /// The dead-reckoned pose as a faint ghost, where it differs from the true one.
    pub ghosts: bool,
    pub vrc: bool,
    /// The formation polygon through the leader and the slots.
    pub formation_polygon: bool,
    /// The circle of radius `a` around the VRc.
    pub a_circle: bool,
    pub slots: bool,
    pub waypoints: bool,
    pub path: bool,
    /// Past positions; a scene keeps about [`TRAIL_SEGMENTS`] trail segments in all (every k-th point).
    pub trails: bool,
    pub detection_radius: bool,
    pub d0_rings: bool,
    /// Attractive (green) and repulsive (red) potential-field forces.
    pub forces: bool,
    /// Robot names next to the robots.
    pub robot_labels: bool,
    /// Scenario name, time and `a` in the top-left corner.
    pub hud: bool,
    pub legend: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            grid: true,
            obstacles: true,
            robots: true,
            ghosts: true,
            vrc: true,
            formation_polygon: true,
            a_circle: false,
            slots: true,
            waypoints: false,
            path: true,
            trails: true,
            detection_radius: false,
            d0_rings: false,
            forces: false,
            robot_labels: true,
            hud: true,
            legend: true,
        }
    }
}

impl ViewOptions {
    /// Every layer on.
    pub fn all() -> Self {
        Self {
            a_circle: true,
            waypoints: true,
            detection_radius: true,
            d0_rings: true,
            forces: true,
            ..Self::default()
        }
    }

    /// Only the robots and obstacles (plus background).
    pub fn minimal() -> Self {
        Self {
            grid: false,
            obstacles: true,
            robots: true,
            ghosts: false,
            vrc: false,
            formation_polygon: false,
            a_circle: false,
            slots: false,
            waypoints: false,
            path: false,
            trails: false,
            detection_radius: false,
            d0_rings: false,
            forces: false,
            robot_labels: false,
            hud: false,
            legend: false,
        }
    }
}

/// The colour scheme (sRGB bytes).
pub mod palette {
    use super::Rgba;
    pub const BACKGROUND: Rgba = [250, 250, 248, 255];
    pub const GRID: Rgba = [226, 226, 222, 255];
    pub const AXIS: Rgba = [170, 170, 165, 255];
    pub const OBSTACLE_FILL: Rgba = [128, 132, 140, 255];
    pub const OBSTACLE_EDGE: Rgba = [60, 64, 72, 255];
    pub const PATH: Rgba = [150, 150, 150, 255];
    pub const VRC: Rgba = [70, 70, 190, 255];
    pub const FORMATION: Rgba = [90, 90, 200, 170];
    pub const DETAIL: Rgba = [30, 30, 35, 255];
    pub const TEXT: Rgba = [25, 25, 30, 255];
    pub const ATTRACTIVE: Rgba = [30, 150, 60, 230];
    pub const REPULSIVE: Rgba = [210, 40, 40, 230];
    /// The leader's colour.
    pub const LEADER: Rgba = [214, 39, 40, 255];
    /// Followers' colours, by follower index (cycled).
    pub const FOLLOWERS: [Rgba; 8] = [
        [31, 119, 180, 255],
        [44, 160, 44, 255],
        [255, 127, 14, 255],
        [148, 103, 189, 255],
        [140, 86, 75, 255],
        [227, 119, 194, 255],
        [188, 189, 34, 255],
        [23, 190, 207, 255],
    ];

    /// Every opaque colour of the table: what a scene draws with no blending (backgrounds, fills,
    /// outlines, text, robots), which an indexed-colour output keeps exact (`vrcsim render --gif`).
    pub const OPAQUE: [Rgba; 18] = [
        BACKGROUND,
        GRID,
        AXIS,
        OBSTACLE_FILL,
        OBSTACLE_EDGE,
        PATH,
        VRC,
        DETAIL,
        TEXT,
        LEADER,
        FOLLOWERS[0],
        FOLLOWERS[1],
        FOLLOWERS[2],
        FOLLOWERS[3],
        FOLLOWERS[4],
        FOLLOWERS[5],
        FOLLOWERS[6],
        FOLLOWERS[7],
    ];

    /// A colour with another alpha.
    pub fn with_alpha(c: Rgba, a: u8) -> Rgba {
        [c[0], c[1], c[2], a]
    }
}

use crate::sim::{Role, World};

fn v2(p: glam::DVec2) -> Vec2 {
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
/// rasteriser each segment costs about as much as its triangles' setup (some microseconds), whatever
/// its size; 5000 is 8 robots' full 60 s trails, and a swarm's trails still read as paths.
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

/// Turns the world's current state into draw data.
#[allow(clippy::too_many_lines)]
pub fn build(world: &World, view: &ViewOptions) -> Scene {
    let mut scene = Scene::empty(palette::BACKGROUND, world_bounds(world));
    let s = &world.scenario;
    let radius = s.robot.radius as f32;
    if view.grid {
        scene.grid = Some(Grid {
            spacing_m: 1.0,
            line: palette::GRID,
            axis: palette::AXIS,
            labels: true,
        });
    }
    if view.obstacles {
        for (i, o) in world.obstacles.shapes.iter().enumerate() {
            if let Some(points) = o.polygon() {
                let pts: Vec<Vec2> = points.iter().map(|p| v2(*p)).collect();
                // An image map's rectangles are filled only: their edges inside a wall are no edge of it.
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
    if view.path {
        for (t, spec) in world.teams.iter().zip(&world.scenario.teams) {
            // The path the leader follows (its corners rounded), with a dot on each waypoint given or,
            // for a team that plans, on each corner of its plan.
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
    }
    // Obstacle outlines and paths: nothing after them is fixed to the world.
    scene.fixed_lines = scene.lines.len();
    if view.trails {
        // Every `stride`-th trail point (each trail's newest point and the robot always), so the scene
        // holds at most about TRAIL_SEGMENTS segments: a swarm's trails would otherwise be hundreds of
        // thousands of tiny quads, each costing triangle setup on a software rasteriser.
        let points: usize = world.robots.iter().map(|r| r.trail.len()).sum();
        let stride = points.div_ceil(TRAIL_SEGMENTS).max(1);
        // Fades from transparent (the oldest point, k = 0) to 180 (the newest, k = n - 1, and the robot).
        let alpha = |k: usize, n: usize| (20.0 + 160.0 * k as f32 / n.max(1) as f32).min(180.0) as u8;
        // First every trail's segments between recorded points: they change only when a point is
        // recorded, so they end the steady lines.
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
        // Then, for every robot, the segment from its newest recorded point to where it is now, which
        // changes with every step.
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
    } else {
        scene.steady_lines = scene.fixed_lines;
    }
    for t in &world.teams {
        let lead = &world.robots[t.leader];
        let lp = v2(lead.pose.pos());
        if view.formation_polygon {
            let mut pts = vec![v2(world.seen_pose(t.leader).pos())];
            pts.extend(t.slots.iter().map(|p| v2(*p)));
            scene.push_polyline(&pts, true, 1.5, palette::FORMATION);
        }
        if view.a_circle {
            scene.discs.push(Disc {
                center: v2(t.vrc),
                radius_m: t.a as f32,
                fill: [0, 0, 0, 0],
                outline: palette::FORMATION,
                outline_px: 1.0,
            });
        }
        if view.detection_radius {
            scene.discs.push(Disc {
                center: lp,
                radius_m: s.sensing.detection_radius as f32,
                fill: palette::with_alpha(palette::LEADER, 18),
                outline: palette::with_alpha(palette::LEADER, 110),
                outline_px: 1.0,
            });
        }
        if view.vrc {
            scene.markers.push(Marker {
                pos: v2(t.vrc),
                kind: MarkerKind::Cross,
                size_px: 12.0,
                color: palette::VRC,
            });
        }
        if view.slots {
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
    }
    if view.d0_rings {
        for r in &world.robots {
            scene.discs.push(Disc {
                center: v2(r.pose.pos()),
                radius_m: radius + s.potential.d0 as f32,
                fill: [0, 0, 0, 0],
                outline: [0, 0, 0, 60],
                outline_px: 1.0,
            });
        }
    }
    if view.ghosts {
        for r in &world.robots {
            let moved =
                r.estimate.pos().distance(r.pose.pos()) > 0.01 || (r.estimate.theta - r.pose.theta).abs() > 0.02;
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
    if view.robots {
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
    if view.waypoints {
        for r in &world.robots {
            scene.markers.push(Marker {
                pos: v2(r.waypoint),
                kind: MarkerKind::Dot,
                size_px: 6.0,
                color: robot_color(r.role),
            });
        }
    }
    if view.forces {
        // Forces are displacements (m); drawn to scale from the robot.
        for r in &world.robots {
            let p = r.pose.pos();
            for (f, c) in [
                (r.force_attractive, palette::ATTRACTIVE),
                (r.force_repulsive, palette::REPULSIVE),
            ] {
                let f = f.clamp_length_max(s.potential.max_step * 2.0);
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
    if view.robot_labels {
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
    if view.hud {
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
    if view.legend {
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
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Scenario;

    #[test]
    fn every_layer_can_be_switched_off() {
        let w = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
        let all = build(&w, &ViewOptions::all());
        assert!(all.grid.is_some() && !all.polygons.is_empty() && !all.labels.is_empty() && !all.legend.is_empty());
        assert_eq!(all.robots.len(), 3);
        let none = build(
            &w,
            &ViewOptions {
                obstacles: false,
                robots: false,
                ..ViewOptions::minimal()
            },
        );
        assert!(none.grid.is_none() && none.polygons.is_empty() && none.lines.is_empty() && none.discs.is_empty());
        assert!(none.robots.is_empty() && none.markers.is_empty() && none.arrows.is_empty() && none.labels.is_empty());
    }

    #[test]
    fn robot_names_stand_back_in_a_crowd_and_the_hud_does_not() {
        let w = World::new(Scenario::load("swarm-1000").unwrap()).unwrap();
        let scene = build(&w, &ViewOptions::default());
        let (names, others): (Vec<&Label>, Vec<&Label>) = scene.labels.iter().partition(|l| l.hide_in_crowd);
        assert_eq!(names.len(), w.robots.len());
        assert_eq!(
            names[..4].iter().map(|l| l.text.as_str()).collect::<Vec<_>>(),
            ["L.1", "F1.1", "F2.1", "L.2"]
        );
        let fig11 = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
        assert_eq!(
            (0..3).map(|i| robot_name(&fig11, i)).collect::<Vec<_>>(),
            ["L", "F1", "F2"]
        );
        assert!(names.iter().all(|l| matches!(l.anchor, Anchor::World(_))));
        assert_eq!(others.len(), 1, "the HUD");
        assert!(matches!(others[0].anchor, Anchor::Screen(_)));
        // swarm-1000's view holds more names than are drawn, swarm-100's fewer.
        assert!(names.len() > CROWD_LABELS && 100 <= CROWD_LABELS);
    }

    #[test]
    fn bounds_come_from_the_map() {
        let w = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
        let b = world_bounds(&w);
        assert_eq!(b.min, Vec2::new(-4.0, -4.0));
        assert_eq!(b.max, Vec2::new(15.0, 8.0));
    }

    #[test]
    fn sizes_are_listed_for_a_few_teams_and_summarised_for_a_swarm() {
        let mut w = World::new(Scenario::load("two-teams").unwrap()).unwrap();
        w.teams[1].a = 0.55;
        assert_eq!(sizes_text(&w, 2), "0.80, 0.55 m");
        let mut w = World::new(Scenario::load("swarm-30").unwrap()).unwrap();
        w.teams[3].a = 0.6;
        assert_eq!(sizes_text(&w, 3), "0.600-1.000 m, 10 teams");
    }

    #[test]
    fn a_generated_swarm_is_framed_at_its_start_not_its_10_km_paths() {
        let w = World::new(Scenario::load("swarm-1000").unwrap()).unwrap();
        let b = world_bounds(&w);
        let inside = |p: Vec2| p.x > b.min.x && p.y > b.min.y && p.x < b.max.x && p.y < b.max.y;
        assert!(w.robots.iter().all(|r| inside(v2(r.pose.pos()))), "{b:?}");
        assert!(b.max.x - b.min.x < 200.0, "{b:?}");
    }

    #[test]
    fn trails_between_recorded_points_are_steady_lines_that_change_only_when_a_point_is_recorded() {
        // A team (every point kept) and a thinned swarm.
        for (name, warmup) in [("paper-fig11", 1000), ("swarm-1000", 150)] {
            let mut w = World::new(Scenario::load(name).unwrap()).unwrap();
            for _ in 0..warmup {
                w.step();
            }
            let view = ViewOptions::default();
            let steady = |s: &Scene| s.lines[s.fixed_lines..s.steady_lines].to_vec();
            let mut before = build(&w, &view);
            // Steps seen without and with a trail point recorded.
            let mut seen = [0, 0];
            for _ in 0..12 {
                let newest = w.robots[0].trail.back().copied();
                w.step();
                let after = build(&w, &view);
                assert!(after.fixed_lines < after.steady_lines && after.steady_lines < after.lines.len());
                // After the steady lines, each robot's segment from its newest point to where it is.
                for (r, line) in w.robots.iter().zip(&after.lines[after.steady_lines..]) {
                    assert_eq!((line.a, line.b), (v2(*r.trail.back().unwrap()), v2(r.pose.pos())));
                }
                let recorded = w.robots[0].trail.back().copied() != newest;
                if recorded {
                    assert_ne!(steady(&before), steady(&after), "{name}, step {}", w.steps);
                } else {
                    assert_eq!(steady(&before), steady(&after), "{name}, step {}", w.steps);
                    assert_ne!(before.lines[before.steady_lines..], after.lines[after.steady_lines..]);
                }
                seen[usize::from(recorded)] += 1;
                before = after;
            }
            assert!(seen[0] > 0 && seen[1] > 0, "{name}: {seen:?}");
        }
        // No trails: nothing is steady beyond the fixed lines.
        let w = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
        let scene = build(&w, &ViewOptions::minimal());
        assert_eq!(scene.steady_lines, scene.fixed_lines);
    }

    #[test]
    fn a_swarms_trails_are_thinned_to_the_budget_and_a_teams_are_not() {
        let trail_lines = |w: &World| {
            let lines = |trails| {
                let view = ViewOptions {
                    trails,
                    ..ViewOptions::minimal()
                };
                build(w, &view).lines.len()
            };
            lines(true) - lines(false)
        };
        let mut w = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
        for _ in 0..1000 {
            w.step();
        }
        let points: usize = w.robots.iter().map(|r| r.trail.len()).sum();
        assert_eq!(
            trail_lines(&w),
            points,
            "every point kept: one segment per point up to the robot"
        );
        let mut w = World::new(Scenario::load("swarm-1000").unwrap()).unwrap();
        for _ in 0..150 {
            w.step();
        }
        let points: usize = w.robots.iter().map(|r| r.trail.len()).sum();
        assert!(points > 2 * TRAIL_SEGMENTS, "{points}");
        assert_eq!(points, 16 * 1000);
        let lines = trail_lines(&w);
        assert!(lines <= TRAIL_SEGMENTS + w.robots.len(), "{lines}");
        assert!(lines >= TRAIL_SEGMENTS / 2, "{lines}");
    }
}
