//! What-if previews: a small sweep of one parameter around its value, run headless to the end on
//! background threads, shown as a chart of a chosen metric against the value.
//!
//! Each run is what `vrcsim sweep --grid KEY=V1,...` runs for the same values: the scenario with
//! `KEY=VALUE` applied as `--set` applies it (`scenario::apply_overrides`), validated, from t = 0 to
//! its end, summarised by [`Summary::of`]. The threads are one fewer than the machine's cores (at
//! least one), so the window keeps a core; they take the values in turn from a shared counter and
//! stop at the next step once the preview is dropped (a new scenario, a rebuilt run, a new preview).

use crate::sim::ranges::FieldRange;
use crate::sim::scenario::{Scenario, ScenarioError, apply_overrides};
use crate::sim::telemetry::Summary;
use crate::sim::{World, ranges};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// The multiples of the current value a preview runs.
pub const FACTORS: [f64; 5] = [0.5, 0.75, 1.0, 1.25, 1.5];

/// The figure a preview's chart shows against the value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PreviewMetric {
    FormationErrorRms,
    ClosestApproach,
    ElapsedTime,
    Collisions,
}

impl PreviewMetric {
    pub const ALL: [Self; 4] = [
        Self::FormationErrorRms,
        Self::ClosestApproach,
        Self::ElapsedTime,
        Self::Collisions,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Self::FormationErrorRms => "formation error RMS (m)",
            Self::ClosestApproach => "closest approach (m)",
            Self::ElapsedTime => "elapsed time (s)",
            Self::Collisions => "collisions",
        }
    }

    /// The `run --json` / `vrcsim sweep` column it reads (collisions: the two columns summed).
    pub fn of(self, s: &Summary) -> Option<f64> {
        match self {
            Self::FormationErrorRms => s.formation_error_rms_m,
            Self::ClosestApproach => s.min_separation_m,
            Self::ElapsedTime => s.elapsed_s,
            Self::Collisions => Some((s.collisions_robot_robot + s.collisions_robot_obstacle) as f64),
        }
    }
}

/// The values a preview of a field with `range` at `current` runs: [`FACTORS`] of it kept inside the
/// range, or (at 0) five points from the range's low end up to 1, or its high end if lower.
pub fn values_around(range: &FieldRange, current: f64) -> Vec<f64> {
    let r = range.slider();
    let (lo, hi) = (*r.start(), *r.end());
    let mut v: Vec<f64> = if current == 0.0 {
        let top = hi.min(lo.max(0.0) + 1.0);
        (0..5)
            .map(|k| lo.max(0.0) + (top - lo.max(0.0)) * k as f64 / 4.0)
            .collect()
    } else {
        FACTORS.iter().map(|f| (current * f).clamp(lo, hi)).collect()
    };
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(1.0));
    v
}

/// Each value's run: its summary once done, or why it could not run.
type Results = Mutex<Vec<Option<Result<Summary, String>>>>;

/// The range and value in `s` of the numeric field `key`: one of [`ranges::ALL`], or a parameter of
/// `s`'s formation method as `formation.<its key>`.
pub fn field_of(s: &Scenario, key: &str) -> Option<(FieldRange, f64)> {
    if let Some(f) = ranges::ALL.iter().find(|f| f.key == key) {
        return Some((f.range, (f.get)(s)));
    }
    let m = crate::sim::method::find(&s.formation.method)?;
    let own = key.strip_prefix("formation.")?;
    let p = m.params().iter().find(|p| p.key == own)?;
    Some((p.range, (p.get)(s)))
}

/// A preview sweep in progress or done.
pub struct Preview {
    pub key: String,
    pub values: Vec<f64>,
    /// The parameter's value when the preview started.
    pub current: f64,
    /// Each value's summary once its run is done (or why it could not run).
    results: Arc<Results>,
    cancel: Arc<AtomicBool>,
    workers: Vec<JoinHandle<()>>,
    /// This preview's threads still running.
    running: Arc<AtomicUsize>,
}

impl Preview {
    /// Starts the runs of `key` around its value in `base`: a field of [`ranges::ALL`], or a
    /// parameter of the scenario's formation method (`formation.<its key>`).
    pub fn start(base: &Scenario, key: &str) -> Result<Self, ScenarioError> {
        let (range, current) = field_of(base, key).ok_or_else(|| ScenarioError::Invalid {
            source_name: "preview".to_owned(),
            field: key.to_owned(),
            message: "not a numeric field of the scenario nor a parameter of its formation method".to_owned(),
        })?;
        let values = values_around(&range, current);
        // Every run's scenario is made first, so a value the scenario refuses is an error now.
        let scenarios: Vec<Scenario> = values
            .iter()
            .map(|v| {
                let s = apply_overrides(base, &[format!("{key}={v}")], "preview")?;
                s.validate("preview")?;
                Ok(s)
            })
            .collect::<Result<_, ScenarioError>>()?;
        let results = Arc::new(Mutex::new(vec![None; values.len()]));
        let cancel = Arc::new(AtomicBool::new(false));
        let next = Arc::new(AtomicUsize::new(0));
        let scenarios = Arc::new(scenarios);
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        let threads = cores.saturating_sub(1).clamp(1, values.len());
        let running = Arc::new(AtomicUsize::new(0));
        let workers = (0..threads)
            .map(|_| {
                let (results, cancel, next, scenarios, running) = (
                    Arc::clone(&results),
                    Arc::clone(&cancel),
                    Arc::clone(&next),
                    Arc::clone(&scenarios),
                    Arc::clone(&running),
                );
                running.fetch_add(1, Ordering::SeqCst);
                std::thread::spawn(move || {
                    work(&scenarios, &next, &cancel, &results);
                    running.fetch_sub(1, Ordering::SeqCst);
                })
            })
            .collect();
        Ok(Self {
            key: key.to_owned(),
            values,
            current,
            results,
            cancel,
            workers,
            running,
        })
    }

    /// A count of this preview's threads still running, which outlives the preview (a test checks
    /// that dropping it leaves none).
    pub fn running(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.running)
    }

    /// (value, metric) for each run done so far; `None` for a run with no such figure.
    pub fn points(&self, metric: PreviewMetric) -> Vec<(f64, Option<f64>)> {
        let results = self.results();
        self.values
            .iter()
            .zip(results.iter())
            .filter_map(|(v, r)| match r {
                Some(Ok(s)) => Some((*v, metric.of(s))),
                _ => None,
            })
            .collect()
    }

    /// Each value's summary, once every run is done.
    pub fn summaries(&self) -> Option<Vec<Summary>> {
        let results = self.results();
        results.iter().map(|r| r.as_ref()?.as_ref().ok().cloned()).collect()
    }

    /// Runs done, of all.
    pub fn progress(&self) -> (usize, usize) {
        let results = self.results();
        (results.iter().filter(|r| r.is_some()).count(), results.len())
    }

    /// The runs' results so far (workers hold the lock only to write one entry, and never panic there).
    fn results(&self) -> std::sync::MutexGuard<'_, Vec<Option<Result<Summary, String>>>> {
        self.results.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Waits for every run (tests).
    pub fn wait(&mut self) {
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// One worker: takes the next value's scenario until none is left or the preview is cancelled.
fn work(scenarios: &[Scenario], next: &AtomicUsize, cancel: &AtomicBool, results: &Results) {
    loop {
        let k = next.fetch_add(1, Ordering::SeqCst);
        let Some(s) = scenarios.get(k) else {
            return;
        };
        let mut world = match World::new(s.clone()) {
            Ok(w) => w,
            Err(e) => {
                results.lock().expect("no panics under the lock")[k] = Some(Err(e.to_string()));
                continue;
            }
        };
        let start = std::time::Instant::now();
        while !world.finished() {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            world.step();
        }
        let summary = Summary::of(&world, start.elapsed().as_secs_f64());
        results.lock().expect("no panics under the lock")[k] = Some(Ok(summary));
    }
}

impl Drop for Preview {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}
