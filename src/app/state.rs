//! The sandbox's state: the tuned scenario, the World it runs, playback, view and camera. Plain data
//! with no GPU handles, so the panels (plain functions of `&mut Ui` and this struct) run headless in
//! tests exactly as in the window.
//!
//! Two kinds of edit: a *tunable* (gain, rate, noise, size) goes to the running World at once through
//! [`World::retune`]; dragging an obstacle or a goal edits the running World ([`World::set_obstacle`],
//! [`World::set_goal`]); a *structural* one (scenario, seed, followers) rebuilds the World
//! from `scenario`, i.e. resets the run. `scenario` is always what "Save as TOML" writes, and a World
//! built from the saved file reproduces a reset run step for step.

use super::plots::History;
use super::preview::{Preview, PreviewMetric};
use super::reference::{Reference, Rerun};
use super::timeline::{Edit, Timeline};
use crate::render::Camera;
use crate::scene::{Vec2, ViewOptions};
use crate::sim::mapfile::Base;
use crate::sim::scenario::{MapParams, Obstacle, Scenario, ScenarioError};
use crate::sim::{World, formation};
use std::path::Path;

/// The resolution an image opened on its own (no YAML) is read at, m per pixel: map_server's usual.
pub const OPENED_IMAGE_RESOLUTION: f64 = 0.05;

/// Whether `path` names an image map (or a map_server YAML file) rather than a scenario, by its extension.
pub fn is_map_file(path: &str) -> bool {
    let ext = Path::new(path)
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    matches!(ext.as_deref(), Some("png" | "pgm" | "ppm" | "pbm" | "yaml" | "yml"))
}

/// Slowest and fastest playback, multiples of real time.
pub const SPEED_RANGE: (f64, f64) = (0.25, 16.0);
/// Longest real time one frame may account for, s: after a stall (window dragged, breakpoint) the
/// simulation does not race to catch up.
pub const MAX_FRAME_DT: f64 = 0.25;
/// Most `World::step` calls in one frame, whatever the speed, so a frame always ends.
pub const MAX_STEPS_PER_FRAME: usize = 4000;
/// Most followers per team the Formation panel offers.
pub const MAX_FOLLOWERS: usize = 12;

/// A status line for the user: what just happened, or what went wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Status {
    pub text: String,
    pub error: bool,
}

/// What a left-drag on the map holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DragTarget {
    /// `scenario.obstacles[i]`.
    Obstacle(usize),
    /// The goal of `scenario.teams[i]`: its `goal`, or its path's last point.
    Goal(usize),
}

/// Everything the panels edit and the window shows.
pub struct AppState {
    /// Where the scenario came from (built-in name or path), shown in the Scenario panel.
    pub source: String,
    /// The tuned scenario: what runs after a reset and what "Save as TOML" writes.
    pub scenario: Scenario,
    pub world: World,
    pub view: ViewOptions,
    pub playing: bool,
    /// Playback speed, multiple of real time, in [`SPEED_RANGE`].
    pub speed: f64,
    /// Simulated time owed to the World, s (always below one step after [`AppState::advance`]).
    accumulator: f64,
    /// Map camera; its size is the map area in physical pixels.
    pub camera: Camera,
    /// Top-left corner of the map area in the window, physical pixels (set by the map's layout).
    pub map_origin_px: (u32, u32),
    /// Fit the camera to the world at the next frame (new scenario, or the user asked).
    pub fit_pending: bool,
    pub history: History,
    /// Snapshots and edits of the run, for the scrubber.
    pub timeline: Timeline,
    /// The pinned reference run, if any.
    pub reference: Option<Reference>,
    /// The live run re-running from t = 0 after a change made while a reference is pinned.
    pub rerun: Option<Rerun>,
    /// The what-if preview of one parameter, and what the Preview panel has chosen.
    pub preview: Option<Preview>,
    pub preview_key: String,
    pub preview_metric: PreviewMetric,
    pub status: Option<Status>,
    /// Text of the "Open" path field.
    pub open_path: String,
    /// Text of the "Save as TOML" path field.
    pub save_path: String,
    /// Text of the "Export MCAP" path field.
    pub mcap_path: String,
    /// Set by the panels (key F12 or the button); the window writes a PNG of its next frame.
    pub screenshot_requested: bool,
    pub drag: Option<DragTarget>,
    /// The team a click places the goal of ([`Self::click`]): the one whose goal was last moved.
    pub goal_team: usize,
}

impl AppState {
    /// A paused-or-playing sandbox on `scenario` (validated by `World::new`).
    pub fn new(scenario: Scenario, source: &str) -> Result<Self, ScenarioError> {
        let world = World::new(scenario.clone())?;
        let history = History::new(&world);
        let timeline = Timeline::new(&world);
        let camera = Camera::fit(crate::scene::world_bounds(&world), (800, 600));
        Ok(Self {
            source: source.to_owned(),
            save_path: default_save_path(&scenario, source),
            mcap_path: default_save_path(&scenario, source).replace("-tuned.toml", "-run.mcap"),
            scenario,
            world,
            view: ViewOptions::default(),
            playing: true,
            speed: 1.0,
            accumulator: 0.0,
            camera,
            fit_pending: true,
            map_origin_px: (0, 0),
            history,
            timeline,
            reference: None,
            rerun: None,
            preview: None,
            preview_key: "control.k2".to_owned(),
            preview_metric: PreviewMetric::FormationErrorRms,
            status: None,
            open_path: String::new(),
            screenshot_requested: false,
            drag: None,
            goal_team: 0,
        })
    }

    /// Loads a built-in name or a TOML path as a new run.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        let mut s = Scenario::load(name_or_path)?;
        if s.name.is_empty() {
            s.name = name_or_path.to_owned();
        }
        Self::new(s, name_or_path)
    }

    /// Replaces the scenario with `name_or_path` (keeps view options and speed), or, for an image or a
    /// map_server YAML file ([`is_map_file`]), the current scenario's map (`with_map`); reports
    /// errors in the status line and keeps the current run.
    pub fn open(&mut self, name_or_path: &str) {
        let next = if is_map_file(name_or_path) {
            self.with_map(name_or_path)
        } else {
            Self::load(name_or_path)
        };
        match next {
            Ok(next) => {
                let (view, speed, playing) = (self.view, self.speed, self.playing);
                *self = next;
                self.view = view;
                self.speed = speed;
                self.playing = playing;
                self.info(format!("opened {name_or_path}"));
            }
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// The current scenario on the image map at `path` (a YAML file's keys, or an image read at
    /// [`OPENED_IMAGE_RESOLUTION`] from the world's origin), as a new run; the teams and
    /// `[[obstacles]]` stay. Refused where a robot would start in a wall.
    fn with_map(&self, path: &str) -> Result<Self, ScenarioError> {
        let mut s = self.scenario.clone();
        s.map = Some(if path.ends_with(".yaml") || path.ends_with(".yml") {
            MapParams {
                yaml: Some(path.to_owned()),
                ..MapParams::default()
            }
        } else {
            MapParams {
                image: Some(path.to_owned()),
                resolution: Some(OPENED_IMAGE_RESOLUTION),
                ..MapParams::default()
            }
        });
        // The path is as given (absolute from a drop, else from the working directory).
        s.load_map(&Base::Dir(std::path::PathBuf::new()), path)?;
        s.validate(path)?;
        let source = self.source.clone();
        Self::new(s, &source)
    }

    /// Advances the World by the real time `real_dt` (s) times the speed: a whole number of steps of
    /// `world.dt()`, the remainder kept for the next frame. Returns the number of steps taken.
    pub fn advance(&mut self, real_dt: f64) -> usize {
        self.poll_background();
        if !self.playing || self.world.finished() || !(real_dt.is_finite() && real_dt > 0.0) {
            self.accumulator = 0.0;
            return 0;
        }
        let dt = self.world.dt();
        self.accumulator += real_dt.min(MAX_FRAME_DT) * self.speed.clamp(SPEED_RANGE.0, SPEED_RANGE.1);
        // A hair of tolerance so 0.01 s of frame time at x1 is one step, not zero.
        let owed = ((self.accumulator + 1e-9) / dt).floor();
        let steps = (owed.max(0.0) as usize).min(MAX_STEPS_PER_FRAME);
        for _ in 0..steps {
            self.world.step();
            self.timeline.record(&self.world);
            if self.world.finished() {
                break;
            }
        }
        self.accumulator = (self.accumulator - steps as f64 * dt).max(0.0);
        if steps == MAX_STEPS_PER_FRAME {
            self.accumulator = 0.0;
        }
        if steps > 0 {
            self.history.sample(&self.world);
        }
        steps
    }

    /// One step of `world.dt()`, paused or not.
    pub fn step_once(&mut self) {
        self.world.step();
        self.timeline.record(&self.world);
        self.history.sample(&self.world);
    }

    /// Shows the run at step `step` (clamped to what the timeline holds) and pauses there: the map,
    /// the metrics and the plots show that instant, and play goes on from it. The panels show the
    /// tunables the run had then.
    pub fn scrub_to(&mut self, step: u64) {
        self.playing = false;
        self.accumulator = 0.0;
        let step = step.clamp(self.timeline.start_step(), self.timeline.end_step());
        if step != self.world.steps {
            self.world = self.timeline.world_at(step);
            self.scenario = self.world.scenario.clone();
        }
        self.history.show_until(self.world.time);
    }

    /// [`Self::scrub_to`] the step nearest sim time `t`, s.
    pub fn scrub_to_time(&mut self, t: f64) {
        self.scrub_to((t.max(0.0) / self.world.dt()).round() as u64);
    }

    /// One step back in the timeline (left arrow).
    pub fn step_back(&mut self) {
        self.scrub_to(self.world.steps.saturating_sub(1));
    }

    pub fn toggle_play(&mut self) {
        self.playing = !self.playing;
    }

    /// Restarts the run from `scenario` at t = 0.
    pub fn reset(&mut self) {
        match World::new(self.scenario.clone()) {
            Ok(w) => {
                self.history = History::new(&w);
                self.timeline = Timeline::new(&w);
                self.world = w;
                self.accumulator = 0.0;
            }
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// Applies the tunables in `scenario` to the running World without a reset. An invalid
    /// combination is refused: the status line says why and `scenario` goes back to what runs.
    pub fn retune(&mut self) {
        // The Preview panel follows the slider last moved: the first field that differs.
        if let Some(f) = crate::sim::ranges::ALL
            .iter()
            .find(|f| (f.get)(&self.scenario).to_bits() != (f.get)(&self.world.scenario).to_bits())
        {
            self.preview_key = f.key.to_owned();
        }
        if self.reference.is_some() {
            return self.rerun_from_start();
        }
        match self.world.retune(&self.scenario) {
            Ok(()) => {
                let edit = Edit::Retune(Box::new(self.scenario.clone()));
                self.timeline.edited(&self.world, edit);
            }
            Err(e) => {
                self.fail(e.to_string());
                self.scenario = self.world.scenario.clone();
            }
        }
    }

    /// Rebuilds the World after a structural edit of `scenario`. If the edit is invalid (a robot
    /// inside an obstacle, say) it is undone to `previous` and the status line says why.
    pub fn rebuild(&mut self, previous: Scenario) {
        match World::new(self.scenario.clone()) {
            Ok(w) => {
                // The preview's runs were of the scenario before the edit.
                self.preview = None;
                self.history = History::new(&w);
                self.timeline = Timeline::new(&w);
                self.world = w;
                self.accumulator = 0.0;
            }
            Err(e) => {
                self.fail(e.to_string());
                self.scenario = previous;
            }
        }
    }

    /// Pins the current scenario as the reference (replacing any), and starts recording its run.
    pub fn pin_reference(&mut self) {
        match Reference::pin(&self.scenario) {
            Ok(r) => {
                self.reference = Some(r);
                self.info("pinned as reference: recording its run".to_owned());
            }
            Err(e) => self.fail(e.to_string()),
        }
    }

    pub fn clear_reference(&mut self) {
        self.reference = None;
        self.rerun = None;
    }

    /// Re-runs the live run from t = 0 with `scenario` up to where it is, in the background (a change
    /// made while a reference is pinned: the two runs then differ by the change alone). Paused
    /// meanwhile; an invalid change is refused as [`Self::retune`] refuses it.
    fn rerun_from_start(&mut self) {
        let was_playing = self.rerun.as_ref().map_or(self.playing, |r| r.was_playing);
        self.rerun = None;
        match Rerun::start(&self.scenario, self.world.steps, was_playing) {
            Ok(r) => {
                self.rerun = Some(r);
                self.playing = false;
            }
            Err(e) => {
                self.fail(e.to_string());
                self.scenario = self.world.scenario.clone();
            }
        }
    }

    /// Takes a finished reference recording or re-run.
    pub fn poll_background(&mut self) {
        if let Some(r) = self.reference.as_mut() {
            r.poll();
        }
        if let Some(done) = self.rerun.as_mut().and_then(Rerun::take_if_done) {
            let was_playing = self.rerun.take().is_some_and(|r| r.was_playing);
            self.install_rerun(done, was_playing);
        }
    }

    /// Waits for the reference and any re-run to finish (tests).
    pub fn wait_background(&mut self) {
        if let Some(r) = self.reference.as_mut() {
            r.wait();
        }
        if let Some(mut rerun) = self.rerun.take()
            && let Some(done) = rerun.wait()
        {
            self.install_rerun(done, rerun.was_playing);
        }
    }

    fn install_rerun(&mut self, (world, timeline, history): (World, Timeline, History), was_playing: bool) {
        self.world = world;
        self.timeline = timeline;
        self.history = history;
        self.accumulator = 0.0;
        self.playing = was_playing;
    }

    /// The map's scene: the World as the view options say, with the reference's ghosts.
    pub fn scene(&self) -> crate::scene::Scene {
        let mut scene = crate::scene::build(&self.world, &self.view);
        if let Some(r) = &self.reference {
            r.draw_ghosts(&mut scene, self.world.time);
        }
        scene
    }

    /// Starts a preview of `preview_key` around its value (replacing any).
    pub fn start_preview(&mut self) {
        self.preview = None;
        match Preview::start(&self.scenario, &self.preview_key) {
            Ok(p) => self.preview = Some(p),
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// Sets `key` to `value` in the tuned scenario and applies it as a slider would.
    pub fn set_value(&mut self, key: &str, value: f64) {
        match crate::sim::scenario::apply_overrides(&self.scenario, &[format!("{key}={value}")], "preview") {
            Ok(s) => {
                self.scenario = s;
                self.retune();
            }
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// Followers in the first team.
    pub fn followers(&self) -> usize {
        self.scenario.teams.first().map_or(0, |t| t.followers.len())
    }

    /// Gives every team `n` followers, started on the slots of an `n`-follower formation around
    /// their leader's start, and rebuilds the World.
    pub fn set_followers(&mut self, n: usize) {
        let n = n.clamp(1, MAX_FOLLOWERS);
        let previous = self.scenario.clone();
        let a = self.scenario.formation.a;
        for t in &mut self.scenario.teams {
            let p = glam::DVec2::new(t.leader[0], t.leader[1]);
            let phi = t.leader[2];
            t.followers = (1..=n)
                .map(|k| {
                    let s = formation::slot(p, phi, a, k, n);
                    [s.x, s.y, phi]
                })
                .collect();
        }
        self.rebuild(previous);
    }

    /// Sets the RNG seed and restarts.
    pub fn set_seed(&mut self, seed: u64) {
        let previous = self.scenario.clone();
        self.scenario.seed = seed;
        self.rebuild(previous);
    }

    /// Writes the tuned scenario as TOML, atomically: a temporary file beside `path`, then a rename,
    /// so a crash never leaves half a file and a reader never sees one.
    pub fn save_toml(&self, path: &Path) -> std::io::Result<()> {
        crate::atomic::write_atomically(path, self.scenario.to_toml().as_bytes())
    }

    /// Writes the run so far, from its start to the newest instant of the timeline, as an MCAP file
    /// (the topics of `vrcsim run --mcap`, at 30 messages a simulated second and the last step), by
    /// replaying the timeline with its edits: `/map` again after each obstacle or goal moved.
    /// Atomic: a failed export leaves no file.
    pub fn export_mcap(&self, path: &Path) -> Result<(), String> {
        if path.extension().is_none_or(|e| e != "mcap") {
            return Err(format!("{}: an MCAP file must end in .mcap", path.display()));
        }
        let named = |e: &dyn std::fmt::Display| format!("{}: cannot export: {e}", path.display());
        let file = crate::atomic::AtomicFile::create(path).map_err(|e| named(&e))?;
        let start = self.timeline.world_at(self.timeline.start_step());
        let mut rec = crate::foxglove::Recorder::new(file, &start).map_err(|e| named(&e))?;
        let every = crate::foxglove::steps_per_frame(start.dt());
        let end = self.timeline.end_step();
        let mut failed = None;
        self.timeline.replay(|w, edited| {
            if failed.is_some() {
                return;
            }
            let mut write = || -> Result<(), crate::foxglove::McapError> {
                if edited {
                    rec.map(w)?;
                }
                if w.steps.is_multiple_of(every) || w.steps == end || w.finished() {
                    rec.record(w)?;
                }
                Ok(())
            };
            failed = write().err();
        });
        if let Some(e) = failed {
            return Err(named(&e));
        }
        let file = rec.finish().map_err(|e| named(&e))?;
        file.commit().map_err(|e| named(&e))
    }

    /// Moves `scenario.obstacles[i]` by `delta` (m) in the running World (no restart); refused, with
    /// the reason on the status line, if a robot's start or a robot now would be inside it.
    pub fn move_obstacle(&mut self, i: usize, delta: glam::DVec2) {
        let Some(mut o) = self.scenario.obstacles.get(i).cloned() else {
            return;
        };
        match &mut o {
            Obstacle::Polygon { points, .. } => {
                for p in points {
                    p[0] += delta.x;
                    p[1] += delta.y;
                }
            }
            Obstacle::Circle { center, .. } => {
                center[0] += delta.x;
                center[1] += delta.y;
            }
        }
        match self.world.set_obstacle(i, o.clone()) {
            Ok(()) => {
                self.timeline.edited(&self.world, Edit::Obstacle(i, o.clone()));
                self.scenario.obstacles[i] = o;
            }
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// Puts team `i`'s goal (its `goal`, which it replans to, or its last path point) at `p` (m) in
    /// the running World (no restart).
    pub fn move_goal(&mut self, i: usize, p: glam::DVec2) {
        let Some(t) = self.scenario.teams.get(i) else { return };
        if t.path.is_empty() && t.goal.is_none() {
            return;
        }
        match self.world.set_goal(i, p) {
            Ok(()) => {
                self.timeline.edited(&self.world, Edit::Goal(i, p));
                let t = &mut self.scenario.teams[i];
                if let Some(g) = &mut t.goal {
                    *g = [p.x, p.y];
                } else if let Some(last) = t.path.last_mut() {
                    *last = [p.x, p.y];
                }
                self.goal_team = i;
            }
            Err(e) => self.fail(e.to_string()),
        }
    }

    /// A left click (no drag) at world point `p`: the goal of the planning team last moved (the first
    /// one at the start) goes there and its leader replans. Does nothing in a scenario whose teams
    /// all follow written paths, where a stray click would move a path's end.
    pub fn click(&mut self, p: glam::DVec2) {
        let planning = |i: usize| self.scenario.teams.get(i).is_some_and(|t| t.goal.is_some());
        let team = if planning(self.goal_team) {
            Some(self.goal_team)
        } else {
            (0..self.scenario.teams.len()).find(|&i| planning(i))
        };
        if let Some(i) = team {
            self.move_goal(i, p);
        }
    }

    /// What a left-press at world point `p` grabs: a goal within `grab_m`, else the obstacle under it.
    pub fn hit_test(&self, p: glam::DVec2, grab_m: f64) -> Option<DragTarget> {
        let goal = self.scenario.teams.iter().enumerate().find_map(|(i, t)| {
            let g = t.goal.as_ref().or(t.path.last())?;
            (glam::DVec2::new(g[0], g[1]).distance(p) <= grab_m).then_some(DragTarget::Goal(i))
        });
        goal.or_else(|| {
            self.world
                .obstacles
                .shapes
                .iter()
                .position(|o| o.contains(p) || o.closest(p).signed_distance.abs() <= grab_m)
                .map(DragTarget::Obstacle)
        })
    }

    /// Fits the camera to the world in a map of `size_px` if a fit is pending; otherwise resizes it.
    pub fn prepare_camera(&mut self, size_px: (u32, u32)) {
        if self.fit_pending {
            self.camera = Camera::fit(crate::scene::world_bounds(&self.world), size_px);
            self.fit_pending = false;
        } else {
            self.camera.resize(size_px);
        }
    }

    /// World point under a map pixel.
    pub fn pixel_to_world(&self, px: Vec2) -> glam::DVec2 {
        let w = self.camera.pixel_to_world(px);
        glam::DVec2::new(f64::from(w.x), f64::from(w.y))
    }

    pub fn info(&mut self, text: String) {
        self.status = Some(Status { text, error: false });
    }

    pub fn fail(&mut self, text: String) {
        log::warn!("{text}");
        self.status = Some(Status { text, error: true });
    }
}

/// `<name>-tuned.toml` in the current directory.
fn default_save_path(s: &Scenario, source: &str) -> String {
    let stem = if s.name.is_empty() {
        Path::new(source)
            .file_stem()
            .and_then(|x| x.to_str())
            .unwrap_or("scenario")
            .to_owned()
    } else {
        s.name.replace(['/', '\\', ' '], "_")
    };
    format!("{stem}-tuned.toml")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> AppState {
        AppState::load("paper-fig11").expect("built-in")
    }

    #[test]
    fn advance_takes_whole_steps_and_keeps_the_remainder() {
        let mut s = state();
        let dt = s.world.dt();
        assert_eq!(s.advance(2.5 * dt), 2);
        assert_eq!(
            s.advance(0.5 * dt),
            1,
            "the half step left over plus this half make one"
        );
        s.speed = 4.0;
        assert_eq!(s.advance(dt), 4);
        assert_eq!(s.world.steps, 7);
    }

    #[test]
    fn paused_does_not_step_and_a_stall_is_capped() {
        let mut s = state();
        s.playing = false;
        assert_eq!(s.advance(0.1), 0);
        s.playing = true;
        let dt = s.world.dt();
        assert_eq!(s.advance(10.0), (MAX_FRAME_DT / dt).round() as usize);
    }

    #[test]
    fn invalid_structural_edit_is_undone() {
        let mut s = state();
        let before = s.scenario.clone();
        // A huge disc over everything: every robot would start inside it.
        s.scenario.obstacles.push(Obstacle::circle([0.0, 0.0], 1000.0));
        s.rebuild(before.clone());
        assert_eq!(s.scenario, before);
        assert!(s.status.as_ref().is_some_and(|m| m.error));
    }

    #[test]
    fn set_followers_rebuilds_with_n() {
        let mut s = state();
        s.set_followers(5);
        assert_eq!(s.followers(), 5);
        assert_eq!(s.world.robots.len(), s.scenario.robot_count());
    }

    #[test]
    fn an_opened_image_becomes_the_map_and_a_missing_one_is_reported() {
        let mut s = state();
        let listed = s.scenario.obstacles.len();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/maps/office.png");
        assert!(is_map_file(path) && !is_map_file("x.toml"));
        s.open(path);
        assert!(s.world.obstacles.shapes.len() > listed + 20, "{:?}", s.status);
        assert_eq!(s.world.obstacles.listed, listed, "the scenario's obstacles stay");
        let m = s.scenario.map_image().expect("the image is the map");
        assert_eq!(m.params.resolution, OPENED_IMAGE_RESOLUTION);
        let before = s.world.obstacles.shapes.len();
        s.open("no/such/map.png");
        assert_eq!(s.world.obstacles.shapes.len(), before, "the run is kept");
        assert!(
            format!("{:?}", s.status).contains("cannot read map image"),
            "{:?}",
            s.status
        );
    }
}
