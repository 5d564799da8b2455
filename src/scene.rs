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
    /// The obstacles, and an arrow for each moving one's velocity.
    pub obstacles: bool,
    /// Each robot's last lidar scan: its hits and the surfaces made of them (`sensing.model = "lidar"`).
    pub scans: bool,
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
            scans: true,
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
            scans: false,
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
    /// A lidar's hits and the surfaces made of them.
    pub const SCAN: Rgba = [230, 120, 20, 200];
    /// A moving obstacle's velocity arrow.
    pub const OBSTACLE_VELOCITY: Rgba = [40, 44, 52, 220];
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

mod layers;

pub use layers::{LISTED_SIZES, TRAIL_SEGMENTS, build, robot_color, robot_name, sizes_text, world_bounds};

#[cfg(test)]
mod tests {
    use super::layers::v2;
    use super::*;
    use crate::sim::Scenario;
    use crate::sim::World;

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
