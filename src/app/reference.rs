//! A pinned reference run, shown beside the live one.
//!
//! "Pin as reference" keeps the current scenario and runs it from t = 0 to its end on a background
//! thread, headless: the runs are deterministic, so that is the run the user saw (if nothing was
//! edited mid-run) and what would have followed. What it records every [`TRACK_INTERVAL_S`] is what
//! the window compares with: the robots' positions (the map's ghost trails), the formations (ghost
//! outlines every [`GHOST_FORMATION_INTERVAL_S`]), the metrics, and a [`History`] for the plots. A
//! parameter changed while a reference is pinned re-runs the live run from t = 0 ([`Rerun`]), so the
//! two differ only by the change; a seed change keeps the reference (a new noise draw of the same
//! setting), a new scenario drops it.
//!
//! The ghosts follow the first [`GHOST_ROBOTS`] robots and the plots' teams, so a swarm's reference
//! costs what a small team's does per robot drawn.

use super::plots::{History, PLOTTED_TEAMS};
use super::timeline::Timeline;
use crate::scene::{Scene, Vec2, palette, robot_color};
use crate::sim::scenario::ScenarioError;
use crate::sim::{Scenario, World};
use glam::DVec2;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

/// Sim time between two recorded samples of the reference, s.
pub const TRACK_INTERVAL_S: f64 = 0.1;
/// Robots (the first ones) whose ghost trails the map draws.
pub const GHOST_ROBOTS: usize = 100;
/// Sim time between two ghost outlines of a formation, s.
pub const GHOST_FORMATION_INTERVAL_S: f64 = 5.0;
/// Alpha of the ghosts (of 255).
pub const GHOST_ALPHA: u8 = 80;

/// The run's safety and formation figures at one instant (the Metrics panel's numeric rows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    pub min_separation_m: f64,
    pub min_clearance_m: f64,
    pub collisions: usize,
    pub formation_error_rms_m: f64,
    pub formation_error_max_m: f64,
    pub a_smallest_m: f64,
    pub switches: usize,
}

impl Metrics {
    pub fn of(w: &World) -> Self {
        let st = &w.stats;
        let rms = if st.formation_error_samples > 0 {
            (st.formation_error_sq_sum / st.formation_error_samples as f64).sqrt()
        } else {
            f64::NAN
        };
        Self {
            min_separation_m: st.min_separation,
            min_clearance_m: st.min_clearance,
            collisions: st.collisions_robot_robot + st.collisions_robot_obstacle,
            formation_error_rms_m: rms,
            formation_error_max_m: st.formation_error_max,
            a_smallest_m: st.a_min_reached,
            switches: w.switch_events.len(),
        }
    }

    /// (name, value, true if in metres) for each row.
    pub fn rows(&self) -> [(&'static str, f64, bool); 7] {
        [
            ("min separation", self.min_separation_m, true),
            ("min clearance", self.min_clearance_m, true),
            ("collisions", self.collisions as f64, false),
            ("formation error rms", self.formation_error_rms_m, true),
            ("formation error max", self.formation_error_max_m, true),
            ("a smallest", self.a_smallest_m, true),
            ("switch events", self.switches as f64, false),
        ]
    }
}

/// One recorded instant of the reference.
#[derive(Clone, Debug)]
pub struct TrackSample {
    pub time: f64,
    /// The first [`GHOST_ROBOTS`] robots' true positions.
    pub positions: Vec<DVec2>,
    /// Each plotted team's formation outline: the leader, then its slots.
    pub formations: Vec<Vec<DVec2>>,
    pub metrics: Metrics,
}

/// The reference run, recorded to its end.
pub struct Track {
    pub samples: Vec<TrackSample>,
    /// The plots' samples of the run, every [`TRACK_INTERVAL_S`].
    pub history: History,
    /// The robots' colours (the first [`GHOST_ROBOTS`]).
    colors: Vec<crate::scene::Rgba>,
}

impl Track {
    /// The latest sample at or before sim time `t`.
    pub fn at(&self, t: f64) -> Option<&TrackSample> {
        let k = self.samples.partition_point(|s| s.time <= t + 1e-9);
        self.samples.get(k.checked_sub(1)?)
    }
}

fn track_sample(w: &World) -> TrackSample {
    TrackSample {
        time: w.time,
        positions: w.robots.iter().take(GHOST_ROBOTS).map(|r| r.pose.pos()).collect(),
        formations: w
            .teams
            .iter()
            .take(PLOTTED_TEAMS)
            .map(|t| {
                std::iter::once(w.robots[t.leader].pose.pos())
                    .chain(t.slots.iter().copied())
                    .collect()
            })
            .collect(),
        metrics: Metrics::of(w),
    }
}

/// Runs `world` to its end, sampling every [`TRACK_INTERVAL_S`]; `None` if cancelled on the way.
fn record(mut world: World, cancel: &AtomicBool) -> Option<Track> {
    let every = ((TRACK_INTERVAL_S / world.dt()).round() as u64).max(1);
    let mut history = History::new(&world);
    let expected = (world.scenario.duration / TRACK_INTERVAL_S).ceil() as usize + 2;
    history.capacity = history.capacity.max(expected);
    let colors = world
        .robots
        .iter()
        .take(GHOST_ROBOTS)
        .map(|r| robot_color(r.role))
        .collect();
    let mut samples = vec![track_sample(&world)];
    while !world.finished() {
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        world.step();
        if world.steps.is_multiple_of(every) || world.finished() {
            samples.push(track_sample(&world));
            history.sample(&world);
        }
    }
    Some(Track {
        samples,
        history,
        colors,
    })
}

/// A pinned reference: its scenario and its run, recorded on a background thread.
pub struct Reference {
    pub scenario: Scenario,
    cancel: Arc<AtomicBool>,
    job: Option<JoinHandle<Option<Track>>>,
    track: Option<Track>,
}

impl Reference {
    /// Pins `scenario` (validated here) and starts recording its run.
    pub fn pin(scenario: &Scenario) -> Result<Self, ScenarioError> {
        let world = World::new(scenario.clone())?;
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        let job = std::thread::spawn(move || record(world, &flag));
        Ok(Self {
            scenario: scenario.clone(),
            cancel,
            job: Some(job),
            track: None,
        })
    }

    /// Takes the recorded run once its thread is done; true when the track is there.
    pub fn poll(&mut self) -> bool {
        if self.job.as_ref().is_some_and(JoinHandle::is_finished)
            && let Some(job) = self.job.take()
        {
            self.track = job.join().ok().flatten();
        }
        self.track.is_some()
    }

    /// Waits for the recording (tests, and a window that needs it now).
    pub fn wait(&mut self) {
        if let Some(job) = self.job.take() {
            self.track = job.join().ok().flatten();
        }
    }

    pub fn track(&self) -> Option<&Track> {
        self.track.as_ref()
    }

    /// The settings where `live` differs from the reference, as `section.key = value` lines of the
    /// live scenario's TOML.
    pub fn differences(&self, live: &Scenario) -> Vec<String> {
        let ours: std::collections::HashSet<String> = settings(&self.scenario).into_iter().collect();
        settings(live).into_iter().filter(|l| !ours.contains(l)).collect()
    }

    /// Draws the reference up to sim time `t` into `scene`, faded: each robot's trail and the
    /// formations' outlines every [`GHOST_FORMATION_INTERVAL_S`] and at `t`.
    pub fn draw_ghosts(&self, scene: &mut Scene, t: f64) {
        let Some(track) = &self.track else {
            return;
        };
        let shown = track.samples.partition_point(|s| s.time <= t + 1e-9);
        let samples = &track.samples[..shown];
        let v2 = |p: DVec2| Vec2::new(p.x as f32, p.y as f32);
        for (i, color) in track.colors.iter().enumerate() {
            let trail: Vec<Vec2> = samples
                .iter()
                .filter_map(|s| s.positions.get(i))
                .map(|p| v2(*p))
                .collect();
            scene.push_polyline(&trail, false, 1.5, palette::with_alpha(*color, GHOST_ALPHA));
        }
        let every = (GHOST_FORMATION_INTERVAL_S / TRACK_INTERVAL_S).round() as usize;
        let outlines = samples.iter().step_by(every.max(1)).chain(samples.last());
        for s in outlines {
            for f in &s.formations {
                let pts: Vec<Vec2> = f.iter().map(|p| v2(*p)).collect();
                scene.push_polyline(&pts, true, 1.0, palette::with_alpha(palette::FORMATION, GHOST_ALPHA));
            }
        }
    }
}

/// The scenario's TOML as `section.key = value` lines (`key = value` before any section).
fn settings(s: &Scenario) -> Vec<String> {
    let mut section = String::new();
    let mut out = Vec::new();
    for line in s.to_toml().lines().map(str::trim) {
        if let Some(name) = line.strip_prefix('[') {
            section = name.trim_matches(|c| c == '[' || c == ']').to_owned();
        } else if line.contains('=') {
            out.push(if section.is_empty() {
                line.to_owned()
            } else {
                format!("{section}.{line}")
            });
        }
    }
    out
}

impl Drop for Reference {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
        if let Some(job) = self.job.take() {
            let _ = job.join();
        }
    }
}

/// The live run replayed from t = 0 with a changed parameter, up to where it was, on a background
/// thread: its World, timeline and plot history replace the live ones when it is done.
pub struct Rerun {
    cancel: Arc<AtomicBool>,
    job: Option<JoinHandle<Option<(World, Timeline, History)>>>,
    /// Whether the live run was playing when the re-run started (it pauses meanwhile).
    pub was_playing: bool,
}

impl Rerun {
    /// Starts re-running `scenario` from t = 0 to step `steps`.
    pub fn start(scenario: &Scenario, steps: u64, was_playing: bool) -> Result<Self, ScenarioError> {
        let mut world = World::new(scenario.clone())?;
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        let job = std::thread::spawn(move || {
            let mut timeline = Timeline::new(&world);
            let mut history = History::new(&world);
            let every = ((TRACK_INTERVAL_S / world.dt()).round() as u64).max(1);
            while world.steps < steps && !world.finished() {
                if flag.load(Ordering::Relaxed) {
                    return None;
                }
                world.step();
                timeline.record(&world);
                if world.steps.is_multiple_of(every) {
                    history.sample(&world);
                }
            }
            history.sample(&world);
            Some((world, timeline, history))
        });
        Ok(Self {
            cancel,
            job: Some(job),
            was_playing,
        })
    }

    /// The re-run's result once its thread is done (once).
    pub fn take_if_done(&mut self) -> Option<(World, Timeline, History)> {
        if self.job.as_ref().is_some_and(JoinHandle::is_finished) {
            return self.job.take()?.join().ok().flatten();
        }
        None
    }

    /// Waits for the re-run (tests).
    pub fn wait(&mut self) -> Option<(World, Timeline, History)> {
        self.job.take()?.join().ok().flatten()
    }
}

impl Drop for Rerun {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
        if let Some(job) = self.job.take() {
            let _ = job.join();
        }
    }
}
