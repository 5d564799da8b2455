//! Time plots of a run (egui_plot), drawn from a bounded ring buffer the window samples after each
//! frame's steps: tracking errors, leader-follower distances, the formation size a(t), speeds, and
//! the adaptive kinematic estimates against their true values. The x axis is sim time and follows
//! the newest sample, so the plots scroll as the run goes on.
//!
//! A swarm would give thousands of lines no one can tell apart, and a history of hundreds of MB: the
//! plots follow the first [`PLOTTED_ROBOTS`] robots and [`PLOTTED_TEAMS`] teams (the first teams, in the
//! scenario's order), and the panel says so ([`History::caption`]).

use crate::report::RobotSample;
use crate::scene::{Rgba, robot_color, robot_name};
use crate::sim::{Role, World};
use egui_plot::{Legend, Line, Plot};
use std::collections::VecDeque;

/// Samples kept (one per frame that stepped): at 60 frames/s about 50 s of history.
pub const HISTORY_CAPACITY: usize = 3000;
/// Robots (the first ones) and teams the plots follow.
pub const PLOTTED_ROBOTS: usize = 9;
pub const PLOTTED_TEAMS: usize = 3;

/// One instant of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub time: f64,
    /// The plotted robots' states (robot `i` of the World is `robots[i]`, `i < PLOTTED_ROBOTS`).
    pub robots: Vec<RobotSample>,
    /// Formation size a of the plotted teams, m.
    pub a: Vec<f64>,
}

/// A ring buffer of samples plus what the plots need to label them.
#[derive(Clone, Debug)]
pub struct History {
    pub samples: VecDeque<Sample>,
    pub capacity: usize,
    /// The plotted robots' names and colours, fixed for a World.
    pub names: Vec<String>,
    pub colors: Vec<Rgba>,
    /// The plotted followers (robot indices).
    pub followers: Vec<usize>,
    /// Robots and teams of the World (plotted or not).
    pub robots_total: usize,
    pub teams_total: usize,
    /// True a1 = 1/r and a2 = L/(2r) of the simulated plant.
    pub a1_true: f64,
    pub a2_true: f64,
    /// The plots end at this sim time, s: the World's (the timeline may show an earlier instant
    /// than the newest sample).
    pub until: f64,
}

/// Which plot the Plots panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    Errors,
    Distances,
    Size,
    Speeds,
    Estimates,
}

impl PlotKind {
    pub const ALL: [Self; 5] = [Self::Errors, Self::Distances, Self::Size, Self::Speeds, Self::Estimates];

    pub fn label(self) -> &'static str {
        match self {
            Self::Errors => "Tracking errors",
            Self::Distances => "Leader distances",
            Self::Size => "a(t)",
            Self::Speeds => "v, ω",
            Self::Estimates => "Adaptive a1, a2",
        }
    }
}

impl History {
    /// An empty history for `world`'s robots, with its first sample.
    pub fn new(world: &World) -> Self {
        let g = world.plant_geometry();
        let plotted = world.robots.len().min(PLOTTED_ROBOTS);
        let mut h = Self {
            samples: VecDeque::with_capacity(HISTORY_CAPACITY),
            capacity: HISTORY_CAPACITY,
            names: (0..plotted).map(|i| robot_name(world, i)).collect(),
            colors: world.robots[..plotted].iter().map(|r| robot_color(r.role)).collect(),
            followers: world.robots[..plotted]
                .iter()
                .enumerate()
                .filter(|(_, r)| matches!(r.role, Role::Follower(_)))
                .map(|(i, _)| i)
                .collect(),
            robots_total: world.robots.len(),
            teams_total: world.teams.len(),
            a1_true: 1.0 / g.wheel_radius,
            a2_true: g.separation / (2.0 * g.wheel_radius),
            until: world.time,
        };
        h.sample(world);
        h
    }

    /// Appends the world's current state, dropping the oldest sample when full. Samples at or after
    /// its time (a run played on from an earlier instant of the timeline) are replaced.
    pub fn sample(&mut self, world: &World) {
        while self.samples.back().is_some_and(|s| s.time >= world.time) {
            self.samples.pop_back();
        }
        self.until = world.time;
        let robots = (0..self.names.len()).map(|i| RobotSample::of(world, i)).collect();
        if self.samples.len() >= self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back(Sample {
            time: world.time,
            robots,
            a: world.teams.iter().take(PLOTTED_TEAMS).map(|t| t.a).collect(),
        });
    }

    /// What the plots leave out, when they do: "robots 1-9 of 1000, teams 1-3 of 333".
    pub fn caption(&self) -> Option<String> {
        let (robots, teams) = (self.names.len(), self.teams_total.min(PLOTTED_TEAMS));
        (robots < self.robots_total || teams < self.teams_total).then(|| {
            format!(
                "robots 1-{robots} of {}, teams 1-{teams} of {}",
                self.robots_total, self.teams_total
            )
        })
    }

    /// Ends the plots at sim time `t`, s (the samples after it are kept for scrubbing forward).
    pub fn show_until(&mut self, t: f64) {
        self.until = t;
    }

    /// The samples up to [`Self::until`].
    pub fn shown(&self) -> impl Iterator<Item = &Sample> {
        self.samples.iter().take_while(|s| s.time <= self.until)
    }

    /// `f` of every sample up to sim time `until` against time, thinned to at most `2 * columns`
    /// points ([`decimate`]).
    fn series(&self, columns: usize, until: f64, f: impl Fn(&Sample) -> f64) -> Vec<[f64; 2]> {
        let shown = self.samples.iter().take_while(|s| s.time <= until);
        decimate(shown.map(|s| [s.time, f(s)]).collect(), columns)
    }
}

/// Thins a time series to at most `2 * buckets` points for a plot `buckets` pixels wide: the points are
/// cut into `buckets` runs of consecutive samples and each run keeps its lowest and highest point, in
/// time order, so every peak and trough still shows. A plot draws a line segment per point, and on a
/// software rasteriser each segment's triangles cost time: a 50 s history has 3000 samples a line for a
/// plot some 600 pixels wide. Series short enough are returned as they are.
pub fn decimate(points: Vec<[f64; 2]>, buckets: usize) -> Vec<[f64; 2]> {
    let buckets = buckets.max(1);
    if points.len() <= 2 * buckets {
        return points;
    }
    let mut out = Vec::with_capacity(2 * buckets);
    for b in 0..buckets {
        let run = &points[b * points.len() / buckets..(b + 1) * points.len() / buckets];
        let by_value = |a: &&[f64; 2], b: &&[f64; 2]| a[1].total_cmp(&b[1]);
        let (Some(lo), Some(hi)) = (run.iter().min_by(by_value), run.iter().max_by(by_value)) else {
            continue;
        };
        let (first, second) = if lo[0] <= hi[0] { (lo, hi) } else { (hi, lo) };
        out.push(*first);
        if second != first {
            out.push(*second);
        }
    }
    out
}

fn color(c: Rgba) -> egui::Color32 {
    egui::Color32::from_rgb(c[0], c[1], c[2])
}

/// Drops the points of a polyline that lie within `tolerance` pixels of the line drawn through the
/// points kept (Ramer-Douglas-Peucker), distances measured with x scaled by `scale[0]` and y by
/// `scale[1]` pixels per unit: the line drawn moves by at most `tolerance` pixels, and its first and
/// last points stay. A point with a coordinate that is not finite (a gap) is kept, and the runs either
/// side of it are simplified apart. A plot draws its lines with several triangles per segment, so
/// flat and smooth stretches, most of a settled run's plot, would otherwise cost a software
/// rasteriser as much as the noisy ones.
pub fn simplify(points: &[[f64; 2]], scale: [f64; 2], tolerance: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut run = 0;
    for (k, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            simplify_run(&points[run..k], scale, tolerance, &mut out);
            out.push(*p);
            run = k + 1;
        }
    }
    simplify_run(&points[run..], scale, tolerance, &mut out);
    out
}

/// [`simplify`] of finite `points`, appended to `out`.
fn simplify_run(points: &[[f64; 2]], scale: [f64; 2], tolerance: f64, out: &mut Vec<[f64; 2]>) {
    let n = points.len();
    if n <= 2 {
        out.extend_from_slice(points);
        return;
    }
    let px = |p: &[f64; 2]| [p[0] * scale[0], p[1] * scale[1]];
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut spans = vec![(0, n - 1)];
    while let Some((a, b)) = spans.pop() {
        let (pa, pb) = (px(&points[a]), px(&points[b]));
        let (mut worst, mut at) = (tolerance, None);
        for (k, p) in points.iter().enumerate().take(b).skip(a + 1) {
            let e = segment_distance(px(p), pa, pb);
            if e > worst {
                (worst, at) = (e, Some(k));
            }
        }
        if let Some(k) = at {
            keep[k] = true;
            spans.push((a, k));
            spans.push((k, b));
        }
    }
    out.extend(points.iter().zip(keep).filter_map(|(p, k)| k.then_some(*p)));
}

/// Distance from `p` to the segment `a`-`b` (to `a` itself when `a` and `b` coincide).
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let v = [p[0] - a[0], p[1] - a[1]];
    let t = if len2 > 0.0 {
        ((v[0] * d[0] + v[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (v[0] - t * d[0]).hypot(v[1] - t * d[1])
}

/// Pixels a plot's simplified lines may stray from their samples: a quarter pixel, not to be seen.
pub const SIMPLIFY_TOLERANCE_PX: f64 = 0.25;

/// The pixels per unit, at least, of a plot `size_px` pixels large that shows `points`: the plot's
/// bounds hold all of them (and any other line it shows, and a margin), so its scale is at most this
/// whichever lines are shown.
fn scale_at_least(points: &[[f64; 2]], size_px: [f64; 2]) -> [f64; 2] {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    std::array::from_fn(|a| {
        let span = hi[a] - lo[a];
        // A flat or empty span: any finite scale does (every point is on the line).
        if span.is_finite() && span > 0.0 {
            size_px[a] / span
        } else {
            1.0
        }
    })
}

/// A plot of `kind` filling the width of `ui`, `height` points tall.
/// One plotted line: its name, points and colour (egui_plot's own when none).
type PlotLine = (String, Vec<[f64; 2]>, Option<egui::Color32>);

/// The plot `kind` of `history` up to its [`History::until`]; with a `reference` (a pinned run), its
/// lines up to the same time beside them, named "ref ...", paler.
pub fn plot(ui: &mut egui::Ui, history: &History, reference: Option<&History>, kind: PlotKind, height: f32) {
    let y_label = match kind {
        PlotKind::Errors => "error (m, rad)",
        PlotKind::Distances => "distance (m)",
        PlotKind::Size => "a (m)",
        PlotKind::Speeds => "v (m/s), ω (rad/s)",
        PlotKind::Estimates => "a1 (1/m), a2",
    };
    let id = match kind {
        PlotKind::Errors => "plot_errors",
        PlotKind::Distances => "plot_distances",
        PlotKind::Size => "plot_a",
        PlotKind::Speeds => "plot_speeds",
        PlotKind::Estimates => "plot_estimates",
    };
    let newest = history.shown().last().map_or(0.0, |s| s.time);
    let ppp = f64::from(ui.ctx().pixels_per_point());
    // One bucket per pixel column of the plot (a little less: the axes take some).
    let width_px = (f64::from(ui.available_width()) * ppp).max(1.0);
    let cols = width_px as usize;
    let mut lines = plot_lines(history, kind, cols, history.until);
    if let Some(r) = reference {
        for (name, points, col) in plot_lines(r, kind, cols, history.until) {
            let col = col.unwrap_or(egui::Color32::GRAY).gamma_multiply(0.35);
            lines.push((format!("ref {name}"), points, Some(col)));
        }
    }
    if kind == PlotKind::Estimates {
        let t0 = history.samples.front().map_or(0.0, |s| s.time);
        let a1 = vec![[t0, history.a1_true], [newest, history.a1_true]];
        lines.push(("a1 true (1/r)".to_owned(), a1, Some(egui::Color32::BLACK)));
        let a2 = vec![[t0, history.a2_true], [newest, history.a2_true]];
        lines.push(("a2 true (L/2r)".to_owned(), a2, Some(egui::Color32::DARK_GRAY)));
    }
    let size_px = [width_px, f64::from(height) * ppp];
    let plot = Plot::new(id)
        .height(height)
        .legend(Legend::default())
        .x_axis_label("sim time (s)")
        .y_axis_label(y_label)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(newest)
        .auto_bounds(egui::Vec2b::TRUE);
    plot.show(ui, |p| {
        for (name, points, col) in lines {
            let scale = scale_at_least(&points, size_px);
            // No band: egui_plot draws a line whose points crowd one pixel column as a band filled
            // between its columns, and between a kept point far left and a column's jump (a step in
            // the data) that band is a wrong filled triangle.
            let line = Line::new(name, simplify(&points, scale, SIMPLIFY_TOLERANCE_PX)).allow_band(false);
            p.line(match col {
                Some(col) => line.color(col),
                None => line,
            });
        }
    });
}

/// The lines of plot `kind` from `history`'s samples up to sim time `until`.
fn plot_lines(history: &History, kind: PlotKind, cols: usize, until: f64) -> Vec<PlotLine> {
    let mut lines = Vec::new();
    // Each line's name, points and colour (egui_plot's own when none).
    let mut add = |name: String, points: Vec<[f64; 2]>, col: Option<egui::Color32>| lines.push((name, points, col));
    let robots = 0..history.names.len();
    match kind {
        PlotKind::Errors => {
            for i in robots {
                for (c, comp) in ["x_E", "y_E", "θ_E"].iter().enumerate() {
                    let col = color(history.colors[i]).gamma_multiply(1.0 - 0.3 * c as f32);
                    let points = history.series(cols, until, |s| s.robots[i].error[c]);
                    add(format!("{} {comp}", history.names[i]), points, Some(col));
                }
            }
        }
        PlotKind::Distances => {
            for &i in &history.followers {
                let points = history.series(cols, until, |s| s.robots[i].leader_distance);
                add(
                    format!("{}–leader", history.names[i]),
                    points,
                    Some(color(history.colors[i])),
                );
            }
        }
        PlotKind::Size => {
            let teams = history.samples.back().map_or(0, |s| s.a.len());
            for t in 0..teams {
                let points = history.series(cols, until, |s| s.a[t]);
                add(format!("a team {}", t + 1), points, None);
            }
        }
        PlotKind::Speeds | PlotKind::Estimates => {
            // Two series a robot, the second a paler shade of its colour.
            type Of = fn(&RobotSample) -> f64;
            let pair: [(&str, Of); 2] = if kind == PlotKind::Speeds {
                [("v", |r| r.v), ("ω", |r| r.omega)]
            } else {
                [("a1", |r| r.a1), ("a2", |r| r.a2)]
            };
            for i in robots {
                let col = color(history.colors[i]);
                for ((name, of), col) in pair.into_iter().zip([col, col.gamma_multiply(0.6)]) {
                    let points = history.series(cols, until, |s| of(&s.robots[i]));
                    add(format!("{} {name}", history.names[i]), points, Some(col));
                }
            }
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_buffer_is_bounded_and_ordered() {
        let mut w = World::new(crate::sim::Scenario::load("paper-fig11").unwrap()).unwrap();
        let mut h = History::new(&w);
        h.capacity = 10;
        for _ in 0..25 {
            w.step();
            h.sample(&w);
        }
        assert_eq!(h.samples.len(), 10);
        assert!(
            h.samples
                .iter()
                .zip(h.samples.iter().skip(1))
                .all(|(a, b)| a.time < b.time)
        );
        assert!((h.samples.back().unwrap().time - w.time).abs() < 1e-12);
        // Same time again: skipped.
        h.sample(&w);
        assert_eq!(h.samples.len(), 10);
        assert_eq!(h.caption(), None, "all 3 robots and the one team are plotted");
    }

    #[test]
    fn decimation_keeps_each_runs_extremes_in_time_order() {
        // A slow ramp with a one-sample spike and a one-sample dip: 3000 points.
        let points: Vec<[f64; 2]> = (0..3000)
            .map(|k| {
                let y = match k {
                    1234 => 50.0,
                    2222 => -50.0,
                    _ => k as f64 * 0.001,
                };
                [k as f64 * 0.01, y]
            })
            .collect();
        let thin = decimate(points.clone(), 600);
        assert!(thin.len() <= 1200, "{}", thin.len());
        assert!(thin.windows(2).all(|w| w[0][0] < w[1][0]), "time order");
        assert!(thin.iter().all(|p| points.contains(p)), "only original points");
        for spike in [points[1234], points[2222], points[0], points[2999]] {
            assert!(thin.contains(&spike), "{spike:?} kept");
        }
        assert_eq!(
            decimate(points[..1000].to_vec(), 600),
            points[..1000].to_vec(),
            "short: unchanged"
        );
    }

    #[test]
    fn a_swarm_plots_its_first_robots_and_teams_and_says_so() {
        let mut w = World::new(crate::sim::Scenario::load("swarm-30").unwrap()).unwrap();
        let mut h = History::new(&w);
        w.step();
        h.sample(&w);
        let last = h.samples.back().unwrap();
        assert_eq!(last.robots.len(), PLOTTED_ROBOTS);
        assert_eq!(last.a.len(), PLOTTED_TEAMS);
        assert_eq!(last.robots[4], RobotSample::of(&w, 4));
        assert_eq!(h.names.len(), PLOTTED_ROBOTS);
        assert_eq!(h.followers, vec![1, 2, 4, 5, 7, 8]);
        assert_eq!(h.caption().as_deref(), Some("robots 1-9 of 30, teams 1-3 of 10"));
    }

    /// Distance from `p` to the polyline `line`, after scaling.
    fn distance_to_polyline(p: [f64; 2], line: &[[f64; 2]], scale: [f64; 2]) -> f64 {
        let sc = |q: [f64; 2]| [q[0] * scale[0], q[1] * scale[1]];
        line.windows(2)
            .map(|w| segment_distance(sc(p), sc(w[0]), sc(w[1])))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn simplified_lines_stay_within_the_tolerance_of_every_sample() {
        // paper-fig11's history as the sandbox plots it: every series of every plot.
        let mut w = World::new(crate::sim::Scenario::load("paper-fig11").unwrap()).unwrap();
        let mut h = History::new(&w);
        while w.time < 30.0 {
            w.step();
            h.sample(&w);
        }
        let size = [600.0, 170.0];
        let mut kept = 0;
        let mut all = 0;
        for i in 0..h.names.len() {
            for c in 0..3 {
                let points = h.series(600, f64::INFINITY, |s| s.robots[i].error[c]);
                let scale = scale_at_least(&points, size);
                let thin = simplify(&points, scale, SIMPLIFY_TOLERANCE_PX);
                assert_eq!(thin.first(), points.first());
                assert_eq!(thin.last(), points.last());
                for p in &points {
                    let d = distance_to_polyline(*p, &thin, scale);
                    assert!(
                        d <= SIMPLIFY_TOLERANCE_PX + 1e-9,
                        "robot {i} error {c}: {p:?} is {d} px off"
                    );
                }
                kept += thin.len();
                all += points.len();
            }
        }
        assert!(kept * 4 < all, "{kept} of {all} points kept");
    }

    #[test]
    fn simplify_drops_what_the_eye_cannot_see_and_keeps_the_rest() {
        let scale = [10.0, 10.0];
        let straight: Vec<[f64; 2]> = (0..100).map(|k| [k as f64, 0.5 * k as f64]).collect();
        assert_eq!(simplify(&straight, scale, 0.25), vec![straight[0], straight[99]]);
        // A spike of one sample, 1 px tall at this scale: kept, with its neighbours.
        let mut spiked: Vec<[f64; 2]> = (0..50).map(|k| [k as f64, 0.0]).collect();
        spiked[20][1] = 0.1;
        assert_eq!(
            simplify(&spiked, scale, 0.25),
            vec![[0.0, 0.0], [19.0, 0.0], [20.0, 0.1], [21.0, 0.0], [49.0, 0.0]]
        );
        // ... but not at a tenth of the scale, where it is 0.1 px.
        assert_eq!(simplify(&spiked, [1.0, 1.0], 0.25), vec![[0.0, 0.0], [49.0, 0.0]]);
        // A sample that is not a number stays, and so does the line either side of it.
        let mut gap = straight.clone();
        gap[40][1] = f64::NAN;
        let thin = simplify(&gap, scale, 0.25);
        assert_eq!(thin.len(), 5, "{thin:?}");
        assert!(thin[2][1].is_nan() && thin[2][0] == 40.0);
        assert_eq!(simplify(&straight[..2], scale, 0.25), straight[..2].to_vec());
    }
}
