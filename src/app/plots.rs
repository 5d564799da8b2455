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
        };
        h.sample(world);
        h
    }

    /// Appends the world's current state, dropping the oldest sample when full. A sample at the same
    /// time as the newest is skipped (nothing moved).
    pub fn sample(&mut self, world: &World) {
        if self.samples.back().is_some_and(|s| s.time >= world.time) {
            return;
        }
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

    /// `f` of every sample against time, thinned to at most `2 * columns` points ([`decimate`]).
    fn series(&self, columns: usize, f: impl Fn(&Sample) -> f64) -> Vec<[f64; 2]> {
        decimate(self.samples.iter().map(|s| [s.time, f(s)]).collect(), columns)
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

/// A plot of `kind` filling the width of `ui`, `height` points tall.
pub fn plot(ui: &mut egui::Ui, history: &History, kind: PlotKind, height: f32) {
    let (y_label, id) = match kind {
        PlotKind::Errors => ("error (m, rad)", "plot_errors"),
        PlotKind::Distances => ("distance (m)", "plot_distances"),
        PlotKind::Size => ("a (m)", "plot_a"),
        PlotKind::Speeds => ("v (m/s), ω (rad/s)", "plot_speeds"),
        PlotKind::Estimates => ("a1 (1/m), a2", "plot_estimates"),
    };
    let newest = history.samples.back().map_or(0.0, |s| s.time);
    // One bucket per pixel column of the plot (a little less: the axes take some).
    let cols = (ui.available_width() * ui.ctx().pixels_per_point()).max(1.0) as usize;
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
        let robots = 0..history.names.len();
        match kind {
            PlotKind::Errors => {
                for i in robots {
                    for (c, comp) in ["x_E", "y_E", "θ_E"].iter().enumerate() {
                        let line = Line::new(
                            format!("{} {comp}", history.names[i]),
                            history.series(cols, |s| s.robots[i].error[c]),
                        );
                        let col = color(history.colors[i]).gamma_multiply(1.0 - 0.3 * c as f32);
                        p.line(line.color(col));
                    }
                }
            }
            PlotKind::Distances => {
                for &i in &history.followers {
                    let line = Line::new(
                        format!("{}–leader", history.names[i]),
                        history.series(cols, |s| s.robots[i].leader_distance),
                    );
                    p.line(line.color(color(history.colors[i])));
                }
            }
            PlotKind::Size => {
                let teams = history.samples.back().map_or(0, |s| s.a.len());
                for t in 0..teams {
                    p.line(Line::new(format!("a team {}", t + 1), history.series(cols, |s| s.a[t])));
                }
            }
            PlotKind::Speeds => {
                for i in robots {
                    let col = color(history.colors[i]);
                    p.line(
                        Line::new(
                            format!("{} v", history.names[i]),
                            history.series(cols, |s| s.robots[i].v),
                        )
                        .color(col),
                    );
                    p.line(
                        Line::new(
                            format!("{} ω", history.names[i]),
                            history.series(cols, |s| s.robots[i].omega),
                        )
                        .color(col.gamma_multiply(0.6)),
                    );
                }
            }
            PlotKind::Estimates => {
                for i in robots {
                    let col = color(history.colors[i]);
                    p.line(
                        Line::new(
                            format!("{} a1", history.names[i]),
                            history.series(cols, |s| s.robots[i].a1),
                        )
                        .color(col),
                    );
                    p.line(
                        Line::new(
                            format!("{} a2", history.names[i]),
                            history.series(cols, |s| s.robots[i].a2),
                        )
                        .color(col.gamma_multiply(0.6)),
                    );
                }
                let (t0, t1) = (history.samples.front().map_or(0.0, |s| s.time), newest);
                p.line(
                    Line::new("a1 true (1/r)", vec![[t0, history.a1_true], [t1, history.a1_true]])
                        .color(egui::Color32::BLACK),
                );
                p.line(
                    Line::new("a2 true (L/2r)", vec![[t0, history.a2_true], [t1, history.a2_true]])
                        .color(egui::Color32::DARK_GRAY),
                );
            }
        }
    });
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
}
