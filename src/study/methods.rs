//! The method study (`vrcsim study methods`): every formation method of the registry
//! ([`crate::sim::method::all`]) on the same scenarios, robots, noise and safety layer, several seeds
//! each, and what a reader compares methods by: collisions, the closest approach, the formation error
//! (RMS and largest over the whole run), the re-form time after the first turn, the time spent out of
//! formation (the approach to the slots at the start included), the followers' path and the elapsed
//! time.

use crate::report::{Recording, SAMPLE_INTERVAL_S, TURN_ONSET_RAD, record};
use crate::sim::method;
use crate::sim::robot::wrap;
use crate::sim::scenario::{FormationParams, Scenario, ScenarioError};
use crate::study::turns::{self, Side, TurnCase};
use rayon::prelude::*;
use serde::Serialize;

/// The built-in scenarios the study runs, before the sharp turn ([`SHARP_TURN`]).
pub const BUILTINS: [&str; 5] = ["paper-fig7", "paper-fig11", "u-turn", "narrow-gap", "two-teams"];
/// The sharp-turn case's name: the turn study's 150 deg left corner with two followers.
pub const SHARP_TURN: &str = "turn-150";
/// Seeds of the full study; the short one (CI) runs the first.
pub const SEEDS: [u64; 3] = [1, 2, 3];

/// The scenario `name` ([`BUILTINS`] or [`SHARP_TURN`]) with `seed` and `method`, validated.
pub fn scenario(name: &str, seed: u64, method: &str) -> Result<Scenario, ScenarioError> {
    let mut s = if name == SHARP_TURN {
        let case = TurnCase {
            angle_deg: 150.0,
            side: Side::Left,
            followers: 2,
            seed,
            corner_radius_m: crate::sim::scenario::LeaderParams::default().corner_radius,
            frame_blend: FormationParams::default().frame_blend,
        };
        turns::turn_scenario(&case, FormationParams::default().switching)?
    } else {
        let mut s = Scenario::load(name)?;
        s.name = name.to_owned();
        s
    };
    s.seed = seed;
    s.formation.method = method.to_owned();
    s.validate(&format!("{name} with formation.method = {method}"))?;
    Ok(s)
}

/// What one run measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodRun {
    pub scenario: String,
    pub method: String,
    pub seed: u64,
    pub collisions: usize,
    /// Closest approach between two robots, surface to surface, m.
    pub min_separation_m: f64,
    /// What the governor keeps between two robots, `2 formation.margin`, m.
    pub keep_m: f64,
    /// RMS and largest follower-to-slot distance over every sample of the run, m.
    pub formation_error_rms_m: f64,
    pub formation_error_max_m: f64,
    /// Seconds from the first turn's onset (the heading reference [`TURN_ONSET_RAD`] from its start)
    /// until every follower has stayed within `formed_tolerance` of its slot for 1 s; `None` where the
    /// run has no turn or never re-forms (see `turned`).
    pub reform_s: Option<f64>,
    pub turned: bool,
    /// Seconds during which some follower was farther than `formed_tolerance` from its slot (the
    /// approach to the slots at the start included: every method starts from the same poses).
    pub unformed_s: f64,
    /// The followers' summed path, m.
    pub follower_path_m: f64,
    /// When the last leader reached its goal, s; `None` if one did not.
    pub elapsed_s: Option<f64>,
    pub stop_reason: String,
}

impl MethodRun {
    fn of(rec: &Recording, name: &str, seed: u64) -> Self {
        let w = &rec.world;
        let tol = w.scenario.formation.formed_tolerance;
        let followers = rec.followers();
        let errors: Vec<f64> = rec
            .samples
            .iter()
            .flat_map(|s| followers.iter().map(|&f| s.robots[f].slot_error))
            .collect();
        let n = errors.len().max(1) as f64;
        let unformed = rec
            .samples
            .iter()
            .filter(|s| followers.iter().any(|&f| s.robots[f].slot_error >= tol))
            .count();
        let phi0 = rec.samples.first().map_or(0.0, |s| s.phi);
        Self {
            scenario: name.to_owned(),
            method: w.scenario.formation.method.clone(),
            seed,
            collisions: rec.collisions(),
            min_separation_m: rec.summary.min_separation_m.unwrap_or(f64::INFINITY),
            keep_m: 2.0 * w.scenario.formation.margin,
            formation_error_rms_m: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            formation_error_max_m: errors.iter().copied().fold(0.0, f64::max),
            reform_s: rec.reform_time(),
            turned: rec.samples.iter().any(|s| wrap(s.phi - phi0).abs() >= TURN_ONSET_RAD),
            unformed_s: unformed as f64 * SAMPLE_INTERVAL_S,
            follower_path_m: rec.follower_path_length(),
            elapsed_s: rec.summary.elapsed_s,
            stop_reason: rec.summary.stop_reason.clone(),
        }
    }
}

/// Which scenarios and seeds a study runs.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodGrid {
    pub scenarios: Vec<String>,
    pub seeds: Vec<u64>,
}

impl MethodGrid {
    /// Every scenario, [`SEEDS`].
    pub fn full() -> Self {
        Self {
            scenarios: BUILTINS
                .iter()
                .map(|s| (*s).to_owned())
                .chain([SHARP_TURN.to_owned()])
                .collect(),
            seeds: SEEDS.to_vec(),
        }
    }

    /// Every scenario, the first seed (what CI runs).
    pub fn short() -> Self {
        Self {
            seeds: SEEDS[..1].to_vec(),
            ..Self::full()
        }
    }
}

/// Runs every scenario and seed of `grid` with every registered method, on all cores; in the grid's
/// order, methods innermost. Returns the runs and the recordings of each scenario's first seed, one per
/// method (for the figures).
pub fn run(grid: &MethodGrid) -> Result<(Vec<MethodRun>, Vec<Recording>), ScenarioError> {
    let methods: Vec<String> = method::all().iter().map(|m| m.name().to_owned()).collect();
    let jobs: Vec<(&String, u64, &String)> = grid
        .scenarios
        .iter()
        .flat_map(|s| {
            let methods = &methods;
            grid.seeds
                .iter()
                .flat_map(move |&seed| methods.iter().map(move |m| (s, seed, m)))
        })
        .collect();
    let first_seed = grid.seeds.first().copied();
    let done: Vec<(MethodRun, Option<Recording>)> = jobs
        .par_iter()
        .map(|&(name, seed, m)| {
            let label = format!("{name}, formation.method = {m}");
            let rec = record(scenario(name, seed, m)?, label)?;
            let run = MethodRun::of(&rec, name, seed);
            Ok((run, (Some(seed) == first_seed).then_some(rec)))
        })
        .collect::<Result<_, ScenarioError>>()?;
    let (runs, recs): (Vec<_>, Vec<_>) = done.into_iter().unzip();
    Ok((runs, recs.into_iter().flatten().collect()))
}

/// The mean of each measure over the seeds of one (scenario, method); the closest approach is the
/// least, the collisions their sum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodRow {
    pub scenario: String,
    pub method: String,
    pub runs: usize,
    pub collisions: usize,
    pub min_separation_m: f64,
    pub formation_error_rms_m: f64,
    pub formation_error_max_m: f64,
    /// Mean re-form time; `None` if a run has no turn or never re-formed (`turned` tells which).
    pub reform_s: Option<f64>,
    pub turned: bool,
    pub unformed_s: f64,
    pub follower_path_m: f64,
    /// Mean elapsed time; `None` if a run did not reach its goal.
    pub elapsed_s: Option<f64>,
    /// How many runs reached their goal.
    pub reached: usize,
}

/// Averages `runs` by (scenario, method), in the runs' order.
pub fn rows(runs: &[MethodRun]) -> Vec<MethodRow> {
    let mut out: Vec<MethodRow> = Vec::new();
    for r in runs {
        if out.iter().any(|o| o.scenario == r.scenario && o.method == r.method) {
            continue;
        }
        let these: Vec<&MethodRun> = runs
            .iter()
            .filter(|x| x.scenario == r.scenario && x.method == r.method)
            .collect();
        let n = these.len() as f64;
        let mean = |f: &dyn Fn(&MethodRun) -> f64| these.iter().map(|x| f(x)).sum::<f64>() / n;
        let mean_of = |f: &dyn Fn(&MethodRun) -> Option<f64>| {
            these
                .iter()
                .map(|x| f(x))
                .collect::<Option<Vec<f64>>>()
                .map(|v| v.iter().sum::<f64>() / n)
        };
        out.push(MethodRow {
            scenario: r.scenario.clone(),
            method: r.method.clone(),
            runs: these.len(),
            collisions: these.iter().map(|x| x.collisions).sum(),
            min_separation_m: these.iter().map(|x| x.min_separation_m).fold(f64::INFINITY, f64::min),
            formation_error_rms_m: mean(&|x| x.formation_error_rms_m),
            formation_error_max_m: mean(&|x| x.formation_error_max_m),
            reform_s: mean_of(&|x| x.reform_s),
            turned: these.iter().all(|x| x.turned),
            unformed_s: mean(&|x| x.unformed_s),
            follower_path_m: mean(&|x| x.follower_path_m),
            elapsed_s: mean_of(&|x| x.elapsed_s),
            reached: these.iter().filter(|x| x.elapsed_s.is_some()).count(),
        });
    }
    out
}

/// The rows as a Markdown table.
pub fn markdown(rows: &[MethodRow]) -> String {
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                format!("`{}`", r.scenario),
                format!("`{}`", r.method),
                r.collisions.to_string(),
                format!("{:.3}", r.min_separation_m),
                format!("{:.3}", r.formation_error_rms_m),
                format!("{:.3}", r.formation_error_max_m),
                match (r.reform_s, r.turned) {
                    (Some(t), _) => format!("{t:.2}"),
                    (None, true) => "never".to_owned(),
                    (None, false) => "no turn".to_owned(),
                },
                format!("{:.2}", r.unformed_s),
                format!("{:.2}", r.follower_path_m),
                r.elapsed_s
                    .map_or_else(|| "not reached".to_owned(), |t| format!("{t:.2}")),
                format!("{}/{}", r.reached, r.runs),
            ]
        })
        .collect();
    crate::report::markdown_table(
        &[
            "scenario",
            "method",
            "collisions",
            "closest approach (m)",
            "formation error RMS (m)",
            "largest (m)",
            "re-form after 1st turn (s)",
            "out of formation (s)",
            "followers' path (m)",
            "elapsed (s)",
            "reached",
        ],
        &body,
    )
}

/// Per scenario, the method with the least formation error RMS, the quickest re-form, the least time
/// out of formation, the shortest followers' path and the widest closest approach, as lines of text.
pub fn winners(rows: &[MethodRow]) -> String {
    let mut out = String::new();
    let mut scenarios: Vec<&str> = rows.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    for s in scenarios {
        let these: Vec<&MethodRow> = rows.iter().filter(|r| r.scenario == s).collect();
        let best = |key: &dyn Fn(&MethodRow) -> Option<f64>, low: bool| {
            these
                .iter()
                .filter_map(|r| key(r).map(|k| (r.method.as_str(), if low { k } else { -k })))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or("none", |(m, _)| m)
        };
        out.push_str(&format!(
            "- `{s}`: formation error RMS `{}`, re-form `{}`, out of formation `{}`, followers' path `{}`, closest approach `{}`\n",
            best(&|r| Some(r.formation_error_rms_m), true),
            best(&|r| r.reform_s, true),
            best(&|r| Some(r.unformed_s), true),
            best(&|r| Some(r.follower_path_m), true),
            best(&|r| Some(r.min_separation_m), false),
        ));
    }
    out
}

/// How far inside `2 formation.margin` the check lets two robots come: the governor holds them at that
/// distance, to within the wheels' slip of a step, m.
pub const KEEP_TOLERANCE_M: f64 = 1e-3;

/// What `--check` asks: no run collides, and no two robots come closer than `2 formation.margin`
/// (less [`KEEP_TOLERANCE_M`]), where the governor stops a robot short of another. The failures in words; empty when all hold.
pub fn check(runs: &[MethodRun]) -> Vec<String> {
    runs.iter()
        .filter(|r| r.collisions > 0 || r.min_separation_m < r.keep_m - KEEP_TOLERANCE_M)
        .map(|r| {
            format!(
                "{} seed {} with {}: {} collisions, closest approach {:.3} m (at least {:.3} m wanted)",
                r.scenario, r.seed, r.method, r.collisions, r.min_separation_m, r.keep_m
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_runs_every_scenario_of_the_short_grid_without_contact() {
        let grid = MethodGrid {
            scenarios: vec!["paper-fig7".to_owned(), SHARP_TURN.to_owned()],
            seeds: vec![1],
        };
        let (runs, recs) = run(&grid).expect("the study's scenarios are valid");
        let methods = method::all().len();
        assert_eq!(runs.len(), 2 * methods);
        assert_eq!(recs.len(), 2 * methods);
        assert!(check(&runs).is_empty(), "{:?}", check(&runs));
        for r in &runs {
            assert!(r.turned, "{} turns", r.scenario);
            assert!(r.formation_error_rms_m > 0.0 && r.formation_error_rms_m <= r.formation_error_max_m);
        }
        let table = markdown(&rows(&runs));
        for m in method::all() {
            assert!(table.contains(&format!("`{}`", m.name())), "{table}");
        }
    }

    #[test]
    fn the_check_names_a_run_that_came_too_close() {
        let run = MethodRun {
            scenario: "x".to_owned(),
            method: "vrc".to_owned(),
            seed: 1,
            collisions: 0,
            min_separation_m: 0.01,
            keep_m: 0.1,
            formation_error_rms_m: 0.1,
            formation_error_max_m: 0.2,
            reform_s: None,
            turned: false,
            unformed_s: 0.0,
            follower_path_m: 1.0,
            elapsed_s: Some(1.0),
            stop_reason: "goal_reached".to_owned(),
        };
        assert_eq!(check(std::slice::from_ref(&run)).len(), 1);
        let far = MethodRun {
            min_separation_m: 0.5,
            ..run
        };
        assert!(check(&[far]).is_empty());
    }
}
