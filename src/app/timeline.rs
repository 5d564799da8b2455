//! The run's timeline: copies of the [`World`] kept at intervals of sim time, and the edits made to
//! the run, so the sandbox can show any instant of the run so far and play on from it.
//!
//! A run is deterministic (one seeded RNG inside the World), so the World at step `k` is the latest
//! snapshot at or before `k` stepped forward to `k`, with each edit (a retuned gain, a dragged
//! obstacle or goal: [`Edit`]) applied again at the step it was made: bit for bit what the run had at
//! `k`. An edit changes what follows it, so it drops every snapshot and edit after its step, and the
//! scrubber ends there until the run is played on.
//!
//! Memory is bounded by [`SNAPSHOT_BUDGET_BYTES`]: each snapshot's size is estimated from the World
//! ([`world_bytes`]), and when the next one would pass the budget every other snapshot is dropped and
//! the interval doubles. So a long run keeps between half and all of the budget's worth of snapshots,
//! evenly spread, and showing an instant re-simulates at most one interval. Edits are kept whole
//! (a scenario's worth each at most) and are not thinned: every one is needed to replay what follows.

use crate::sim::World;
use crate::sim::scenario::{Obstacle, Scenario};

/// Most bytes the snapshots may take together (estimated by [`world_bytes`]).
pub const SNAPSHOT_BUDGET_BYTES: usize = 256 << 20;
/// Sim time between two snapshots at the start of a run, s (doubled as the budget requires).
pub const SNAPSHOT_INTERVAL_S: f64 = 0.5;

/// A change made to the running World between two steps, as the sandbox made it.
#[derive(Clone, Debug, PartialEq)]
pub enum Edit {
    /// [`World::retune`] with this scenario's tunables.
    Retune(Box<Scenario>),
    /// [`World::set_obstacle`].
    Obstacle(usize, Obstacle),
    /// [`World::set_goal`] of a team.
    Goal(usize, glam::DVec2),
}

impl Edit {
    /// Applies the edit to `world`; it succeeded when it was made, and a replay of the same World
    /// takes it the same way.
    pub fn apply(&self, world: &mut World) {
        let done = match self {
            Self::Retune(s) => world.retune(s),
            Self::Obstacle(i, o) => world.set_obstacle(*i, o.clone()),
            Self::Goal(i, p) => world.set_goal(*i, *p),
        };
        if let Err(e) = done {
            log::warn!("replaying an edit: {e}");
        }
    }
}

/// Snapshots and edits of one run, and how far it has been played.
pub struct Timeline {
    /// In step order, each on a multiple of `every`; the first is the run's start.
    snapshots: Vec<World>,
    /// In the order they were made, each with the step it was made at (after that step's state).
    edits: Vec<(u64, Edit)>,
    /// Steps between two snapshots.
    every: u64,
    /// The furthest step played since the last edit: the scrubber's end.
    end_step: u64,
    /// Sim time of that step, s.
    end_time: f64,
}

impl Timeline {
    /// A timeline that starts at `world` (a new run, or a rebuilt one).
    pub fn new(world: &World) -> Self {
        let every = ((SNAPSHOT_INTERVAL_S / world.dt()).round() as u64).max(1);
        Self {
            snapshots: vec![world.clone()],
            edits: Vec::new(),
            every,
            end_step: world.steps,
            end_time: world.time,
        }
    }

    /// Notes `world` after a step of the run: a snapshot on each multiple of the interval not yet
    /// kept, and the end moved on.
    pub fn record(&mut self, world: &World) {
        if world.steps > self.end_step {
            self.end_step = world.steps;
            self.end_time = world.time;
        }
        let last = self.snapshots.last().map_or(0, |w| w.steps);
        if !world.steps.is_multiple_of(self.every) || world.steps <= last {
            return;
        }
        if (self.snapshots.len() + 1) * world_bytes(world) > SNAPSHOT_BUDGET_BYTES && self.snapshots.len() > 1 {
            self.thin();
            if !world.steps.is_multiple_of(self.every) {
                return;
            }
        }
        self.snapshots.push(world.clone());
    }

    /// Drops every snapshot off the doubled interval, keeping the first.
    fn thin(&mut self) {
        self.every *= 2;
        let (first, every) = (self.snapshots[0].steps, self.every);
        self.snapshots
            .retain(|w| w.steps == first || w.steps.is_multiple_of(every));
    }

    /// `edit` was just applied to `world`, at its step: what was recorded after that step no longer
    /// follows, and replays apply the edit there.
    pub fn edited(&mut self, world: &World, edit: Edit) {
        let step = world.steps;
        self.snapshots.retain(|w| w.steps <= step);
        self.edits.retain(|(s, _)| *s <= step);
        self.edits.push((step, edit));
        self.end_step = step;
        self.end_time = world.time;
    }

    /// The World at step `target` (clamped to the recorded range): the latest snapshot at or before
    /// it, stepped forward with the edits made on the way.
    pub fn world_at(&self, target: u64) -> World {
        let target = target.clamp(self.start_step(), self.end_step);
        let k = self.snapshots.partition_point(|w| w.steps <= target);
        self.walk(self.snapshots[k.saturating_sub(1)].clone(), target, |_, _| {})
    }

    /// Replays the run from its first snapshot to the newest recorded step with its edits, calling
    /// `each` with the World before every step and at the end, and whether an edit was applied at
    /// that step. Returns the World at the newest step.
    pub fn replay(&self, each: impl FnMut(&World, bool)) -> World {
        self.walk(self.snapshots[0].clone(), self.end_step, each)
    }

    /// Steps `w` (a snapshot) to step `target` (or its run's end), applying each edit at the step it
    /// was made and calling `each` before every step and at the end.
    fn walk(&self, mut w: World, target: u64, mut each: impl FnMut(&World, bool)) -> World {
        let mut e = self.edits.partition_point(|(s, _)| *s < w.steps);
        loop {
            let mut edited = false;
            while let Some((_, edit)) = self.edits.get(e).filter(|(s, _)| *s == w.steps) {
                edit.apply(&mut w);
                edited = true;
                e += 1;
            }
            each(&w, edited);
            if w.steps >= target || w.finished() {
                return w;
            }
            w.step();
        }
    }

    /// First and last recorded steps.
    pub fn start_step(&self) -> u64 {
        self.snapshots.first().map_or(0, |w| w.steps)
    }

    pub fn end_step(&self) -> u64 {
        self.end_step
    }

    /// Sim time of the first and last recorded steps, s.
    pub fn start_time(&self) -> f64 {
        self.snapshots.first().map_or(0.0, |w| w.time)
    }

    pub fn end_time(&self) -> f64 {
        self.end_time
    }

    pub fn snapshot_count(&self) -> usize {
        self.snapshots.len()
    }

    /// Steps between two snapshots now.
    pub fn interval_steps(&self) -> u64 {
        self.every
    }

    /// Estimated bytes the snapshots take ([`world_bytes`] of each).
    pub fn bytes(&self) -> usize {
        self.snapshots.iter().map(world_bytes).sum()
    }
}

/// An estimate of the bytes one copy of `world` takes: its robots with their trails, its teams with
/// their paths and slots, its obstacles' vertices, its scenario's lists, and the fixed part of each
/// struct. The World's scratch buffers and spatial grids are counted as a few words per robot and
/// obstacle. It errs high rather than low, so the budget holds.
pub fn world_bytes(world: &World) -> usize {
    use std::mem::size_of;
    let point = size_of::<glam::DVec2>();
    let robots: usize = world
        .robots
        .iter()
        .map(|r| size_of::<crate::sim::Robot>() + r.trail.capacity() * point)
        .sum();
    let teams: usize = world
        .teams
        .iter()
        .map(|t| {
            // A path point carries its position, arc length, radius and a segment of ~10 words.
            size_of::<crate::sim::Team>() + t.path.points.len() * 15 * 8 + (t.slots.len() + t.followers.len()) * 4 * 8
        })
        .sum();
    let vertices: usize = world
        .obstacles
        .shapes
        .iter()
        .map(|o| o.polygon().map_or(1, <[glam::DVec2]>::len))
        .sum();
    let scenario_lists: usize = world
        .scenario
        .teams
        .iter()
        .map(|t| (t.path.len() + t.followers.len() + 1) * 3 * 8)
        .sum();
    let scratch = (world.robots.len() + world.obstacles.shapes.len()) * 16 * 8;
    size_of::<World>() + robots + teams + vertices * point * 4 + scenario_lists + scratch
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> World {
        World::new(crate::sim::Scenario::load("paper-fig11").unwrap()).unwrap()
    }

    fn play(w: &mut World, t: &mut Timeline, steps: u64) {
        for _ in 0..steps {
            w.step();
            t.record(w);
        }
    }

    fn poses(w: &World) -> Vec<[u64; 3]> {
        w.robots
            .iter()
            .map(|r| [r.pose.x.to_bits(), r.pose.y.to_bits(), r.pose.theta.to_bits()])
            .collect()
    }

    #[test]
    fn an_instant_replays_bit_for_bit() {
        let mut w = world();
        let mut t = Timeline::new(&w);
        play(&mut w, &mut t, 437);
        let mut fresh = world();
        for k in [0, 1, 50, 51, 199, 436, 437] {
            while fresh.steps < k {
                fresh.step();
            }
            let at = t.world_at(k);
            assert_eq!(at.steps, k);
            assert_eq!(poses(&at), poses(&fresh), "step {k}");
            assert_eq!(at.time.to_bits(), fresh.time.to_bits());
        }
        assert_eq!(t.world_at(10_000).steps, 437, "clamped to what was played");
    }

    #[test]
    fn an_edit_drops_what_followed_and_replays_with_the_edit_after_it() {
        let mut w = world();
        let mut t = Timeline::new(&w);
        play(&mut w, &mut t, 300);
        // Back to step 120, retune a gain there, play on.
        let mut back = t.world_at(120);
        let mut tuned = back.scenario.clone();
        tuned.control.k2 *= 2.0;
        let edit = Edit::Retune(Box::new(tuned.clone()));
        edit.apply(&mut back);
        t.edited(&back, edit);
        assert_eq!(t.end_step(), 120);
        play(&mut back, &mut t, 100);
        let at = t.world_at(180);
        assert_eq!(at.scenario.control.k2, tuned.control.k2);
        // A World retuned at 120 and stepped on is what the timeline shows.
        let mut fresh = world();
        while fresh.steps < 120 {
            fresh.step();
        }
        fresh.retune(&tuned).unwrap();
        while fresh.steps < 180 {
            fresh.step();
        }
        assert_eq!(poses(&at), poses(&fresh));
        // Step 130 replays from the snapshot at step 100, before the edit, and applies it at 120.
        let mut fresh = world();
        while fresh.steps < 120 {
            fresh.step();
        }
        fresh.retune(&tuned).unwrap();
        while fresh.steps < 130 {
            fresh.step();
        }
        assert_eq!(poses(&t.world_at(130)), poses(&fresh));
        // Before the edit the old gain replays.
        assert_ne!(t.world_at(100).scenario.control.k2, tuned.control.k2);
    }

    #[test]
    fn the_budget_thins_the_snapshots_evenly() {
        let mut w = world();
        let mut t = Timeline::new(&w);
        let each = world_bytes(&w);
        assert!(each > std::mem::size_of::<World>());
        // Enough steps to fill the budget with a small world would take too long here, so check the
        // thinning directly: it keeps the first and every other one.
        play(&mut w, &mut t, 50 * 8);
        let before = t.snapshot_count();
        assert_eq!(before, 9, "t = 0 and every 0.5 s");
        t.thin();
        assert_eq!(t.interval_steps(), 100);
        assert_eq!(t.snapshot_count(), 5);
        assert!(t.snapshots.windows(2).all(|p| p[1].steps - p[0].steps == 100));
        assert!(t.bytes() <= SNAPSHOT_BUDGET_BYTES);
    }
}
