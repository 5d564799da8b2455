//! The turn study (`vrcsim study turns`): one formed team drives [`STRAIGHT_M`] straight, turns at a
//! path corner and drives [`AFTER_M`] on, for every corner angle, side, follower count, seed and
//! switching mode, and the numbers switching is for are measured on each run: the time to re-form after
//! the corner, the largest slot error, the closest approach between two robots, the followers' path and
//! the collisions.
//!
//! A corner of 180 deg is a hairpin: the path goes [`STRAIGHT_M`] out, steps sideways by
//! [`hairpin_offset`] and comes back, so the leader does not drive back through its own formation.
//! Every case starts formed (followers on their slots) from `paper-fig11`'s robot, gains and noise, on an
//! empty map.

use crate::report::{Recording, SAMPLE_INTERVAL_S, last_hold, record};
use crate::sim::formation;
use crate::sim::robot::wrap;
use crate::sim::scenario::{FormationParams, LeaderParams, Scenario, ScenarioError, Switching, Team};
use glam::DVec2;
use rayon::prelude::*;
use serde::Serialize;

/// The straight stretch before the corner, m.
pub const STRAIGHT_M: f64 = 6.0;
/// The stretch after the corner, m.
pub const AFTER_M: f64 = 8.0;
/// The most followers a case may have (the switching rules are specified for 1 to 8).
pub const MAX_FOLLOWERS: usize = 8;
/// The re-form clock starts once the leader's heading has turned by this fraction of the corner.
pub const ONSET_FRACTION: f64 = 0.25;

/// Which way the corner turns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// +1 for a left (counter-clockwise) turn, -1 for a right one.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// One case of the grid: a corner and a team.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TurnCase {
    /// The path's change of direction at the corner, deg, in (0, 180].
    pub angle_deg: f64,
    pub side: Side,
    pub followers: usize,
    pub seed: u64,
    /// The leader's `corner_radius`, m: 0 for the paper's sharp corner.
    pub corner_radius_m: f64,
    /// `formation.frame_blend` (read by `predictive` only), in `a`.
    pub frame_blend: f64,
}

/// The grid a study sweeps.
#[derive(Clone, Debug, PartialEq)]
pub struct TurnGrid {
    pub angles_deg: Vec<f64>,
    pub followers: Vec<usize>,
    pub seeds: Vec<u64>,
    pub modes: Vec<Switching>,
    /// The leader's `corner_radius` on every case, m.
    pub corner_radius_m: f64,
    /// `formation.frame_blend` on every case, in `a`.
    pub frame_blend: f64,
    /// `KEY=VALUE` overrides of the base scenario on every case ([`turn_scenario_with`]).
    pub sets: Vec<String>,
}

impl TurnGrid {
    /// The full study: 30-180 deg in 15 deg steps, 1-5 followers, three seeds, every mode.
    pub fn full() -> Self {
        Self {
            angles_deg: (2..=12).map(|k| 15.0 * k as f64).collect(),
            followers: (1..=5).collect(),
            seeds: vec![1, 2, 3],
            modes: Switching::ALL.to_vec(),
            corner_radius_m: LeaderParams::default().corner_radius,
            frame_blend: FormationParams::default().frame_blend,
            sets: Vec::new(),
        }
    }

    /// A small grid for CI: the angles the targets name, 2 and 5 followers, one seed.
    pub fn small() -> Self {
        Self {
            angles_deg: vec![30.0, 90.0, 120.0, 150.0, 180.0],
            followers: vec![2, 5],
            seeds: vec![1],
            modes: Switching::ALL.to_vec(),
            corner_radius_m: LeaderParams::default().corner_radius,
            frame_blend: FormationParams::default().frame_blend,
            sets: Vec::new(),
        }
    }

    /// Every case, in a fixed order (angle, followers, side, seed).
    pub fn cases(&self) -> Vec<TurnCase> {
        let mut out = Vec::new();
        for &angle_deg in &self.angles_deg {
            for &followers in &self.followers {
                for side in Side::BOTH {
                    for &seed in &self.seeds {
                        out.push(TurnCase {
                            angle_deg,
                            side,
                            followers,
                            seed,
                            corner_radius_m: self.corner_radius_m,
                            frame_blend: self.frame_blend,
                        });
                    }
                }
            }
        }
        out
    }
}

/// The hairpin's sideways step for `a` and `n` followers, m: the formation's width across the heading
/// plus two robot diameters, so the leader comes back clear of its followers.
pub fn hairpin_offset(a: f64, n: usize, radius: f64) -> f64 {
    let (left, right) = formation::lateral_extent(n);
    a * (left + right).max(1.0) + 4.0 * radius
}

/// The scenario of `case` with switching `mode`.
pub fn turn_scenario(case: &TurnCase, mode: Switching) -> Result<Scenario, ScenarioError> {
    turn_scenario_with(case, mode, &[])
}

/// The fields of a case the study sets itself, which `--set` may not override: the switching mode
/// (every mode runs), the seed (`--seeds`), the corner radius (`--corner-radius`), the frame blend
/// (`--frame-blend`), the duration, the map and obstacles (an empty map) and the team.
pub const STUDY_FIELDS: [&str; 8] = [
    "formation.switching",
    "seed",
    "leader.corner_radius",
    "formation.frame_blend",
    "duration",
    "map",
    "obstacles",
    "teams",
];

/// [`turn_scenario`] on `paper-fig11` with the overrides `sets` (`KEY=VALUE`, as `vrcsim run --set`)
/// applied before the case is built, so the team starts on its slots at the overridden size.
pub fn turn_scenario_with(case: &TurnCase, mode: Switching, sets: &[String]) -> Result<Scenario, ScenarioError> {
    let base = Scenario::load("paper-fig11")?;
    for assignment in sets {
        let key = crate::sim::scenario::override_key(assignment);
        if let Some(field) = STUDY_FIELDS
            .iter()
            .find(|f| key == **f || key.strip_prefix(**f).is_some_and(|rest| rest.starts_with('.')))
        {
            return Err(ScenarioError::Override {
                assignment: assignment.clone(),
                message: format!(
                    "the turn study sets `{field}` on every case; choose it with the study's own options \
                     (--seeds, --corner-radius, --frame-blend) or run the case with `vrcsim run`"
                ),
            });
        }
    }
    let mut s = crate::sim::scenario::apply_overrides(&base, sets, "paper-fig11")?;
    s.name = format!("turn-{}-{:?}-{}f", case.angle_deg, case.side, case.followers).to_lowercase();
    s.description = "turn study: straight, a corner, straight".to_owned();
    s.map = None;
    s.obstacles.clear();
    s.seed = case.seed;
    s.duration = 150.0;
    s.formation.switching = mode;
    s.leader.corner_radius = case.corner_radius_m;
    s.formation.frame_blend = case.frame_blend;
    let a = s.formation.a;
    let n = case.followers;
    let sign = case.side.sign();
    let corner = DVec2::new(STRAIGHT_M, 0.0);
    let path = if case.angle_deg >= 180.0 - 1e-9 {
        let off = sign * hairpin_offset(a, n, s.robot.radius);
        vec![[STRAIGHT_M, 0.0], [STRAIGHT_M, off], [STRAIGHT_M - AFTER_M, off]]
    } else {
        let end = corner + AFTER_M * DVec2::from_angle(sign * case.angle_deg.to_radians());
        vec![[STRAIGHT_M, 0.0], [end.x, end.y]]
    };
    s.teams = vec![Team {
        name: String::new(),
        leader: [0.0, 0.0, 0.0],
        followers: (1..=n)
            .map(|k| {
                let p = formation::slot(DVec2::ZERO, 0.0, a, k, n);
                [p.x, p.y, 0.0]
            })
            .collect(),
        path,
        goal: None,
    }];
    s.validate(&s.name.clone())?;
    Ok(s)
}

/// What one run of the study measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TurnRun {
    #[serde(flatten)]
    pub case: TurnCase,
    pub mode: Switching,
    /// The re-forming after the turn ([`reform_after`]).
    #[serde(flatten)]
    pub turn: Reform,
    /// Largest follower-to-slot distance after the formation first formed, m.
    pub slot_error_max_m: f64,
    /// Largest |theta_e| of any follower after the formation first formed, rad (`run --json`'s
    /// `heading_error_max_rad`).
    pub heading_error_max_rad: f64,
    /// Closest approach between two robots, surface to surface, m.
    pub min_separation_m: f64,
    /// The followers' summed path, m.
    pub follower_path_m: f64,
    pub collisions: usize,
    pub switches: usize,
    pub reached_goal: bool,
}

/// What [`reform_after`] measures of one run's turn, from its onset (the leader's heading
/// [`ONSET_FRACTION`] of the way round).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Reform {
    /// Seconds until every follower stays within `formed_tolerance` of its slot to the end of the
    /// turn's window, having done so for at least [`crate::report::REFORM_HOLD_S`]; `None` if it never
    /// does.
    pub reform_s: Option<f64>,
    /// Seconds until the leader's heading has come round: the earliest `reform_s` can be.
    pub round_s: Option<f64>,
    /// Whether it re-formed at that instant, every follower within its slot's tolerance from then on.
    pub at_round: bool,
    /// The largest follower-to-slot distance over the turn's window, from the onset on, m.
    pub turn_slot_error_max_m: f64,
}

/// Seconds from the sample where the heading reference has first turned by `onset_rad` from its start
/// until the formation re-forms for good ([`last_hold`] over the turn's window,
/// [`Recording::turn_window`]), the hold starting no earlier than the heading's coming within
/// `onset_rad` of its end (`turn_rad` from its start): a hairpin re-forms once, after its second
/// corner, and a hold that a later switch breaks does not count.
///
/// Also the time until the heading is round (the earliest re-form time the measure allows, which a
/// formation within its slots' tolerance from then on re-forms at), whether it re-formed then, and
/// the largest slot error over the window. All `None` (and 0) if the heading never turns that far.
pub fn reform_after(rec: &Recording, onset_rad: f64, turn_rad: f64) -> Reform {
    measure_reform(rec, onset_rad, turn_rad).unwrap_or_default()
}

fn measure_reform(rec: &Recording, onset_rad: f64, turn_rad: f64) -> Option<Reform> {
    let phi0 = rec.samples.first()?.phi;
    let turned = |s: &crate::report::Sample| wrap(s.phi - phi0).abs();
    let onset = rec.samples.iter().position(|s| turned(s) >= onset_rad)?;
    let round = onset
        + rec.samples[onset..]
            .iter()
            .position(|s| turned(s) >= turn_rad.min(std::f64::consts::PI) - onset_rad - 1e-9)?;
    let tol = rec.world.scenario.formation.formed_tolerance;
    let (t0, t_round) = (rec.samples[onset].time, rec.samples[round].time);
    let window = rec.turn_window(onset);
    let since = last_hold(window, tol, t_round);
    Some(Reform {
        reform_s: since.map(|t| t - t0),
        round_s: Some(t_round - t0),
        at_round: since.is_some_and(|t| t <= t_round),
        turn_slot_error_max_m: window
            .iter()
            .flat_map(|s| s.robots.iter().map(|r| r.slot_error))
            .fold(0.0, f64::max),
    })
}

/// Runs one case with one mode.
pub fn run_case(case: &TurnCase, mode: Switching) -> Result<TurnRun, ScenarioError> {
    run_case_with(case, mode, &[])
}

/// [`run_case`] with the overrides `sets` ([`turn_scenario_with`]).
pub fn run_case_with(case: &TurnCase, mode: Switching, sets: &[String]) -> Result<TurnRun, ScenarioError> {
    let rec = record(turn_scenario_with(case, mode, sets)?, "")?;
    let onset = (ONSET_FRACTION * case.angle_deg.to_radians()).min(std::f64::consts::FRAC_PI_4);
    let s = &rec.summary;
    Ok(TurnRun {
        case: *case,
        mode,
        turn: reform_after(&rec, onset, case.angle_deg.to_radians()),
        slot_error_max_m: s.formation_error_max_m.unwrap_or(f64::NAN),
        heading_error_max_rad: s.heading_error_max_rad.unwrap_or(f64::NAN),
        min_separation_m: s.min_separation_m.unwrap_or(f64::NAN),
        follower_path_m: rec.follower_path_length(),
        collisions: rec.collisions(),
        switches: s.switch_events,
        reached_goal: s.reached_goal,
    })
}

/// Runs every case of `grid` with every mode, on all cores; in the grid's order, modes innermost.
pub fn run_grid(grid: &TurnGrid) -> Result<Vec<TurnRun>, ScenarioError> {
    let jobs: Vec<(TurnCase, Switching)> = grid
        .cases()
        .into_iter()
        .flat_map(|c| grid.modes.iter().map(move |&m| (c, m)))
        .collect();
    jobs.par_iter().map(|(c, m)| run_case_with(c, *m, &grid.sets)).collect()
}

/// The mean of each measure over the runs of one (angle, followers, mode), both sides and every seed,
/// but the heading error (the largest) and the closest approach (the least).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TurnRow {
    pub angle_deg: f64,
    pub followers: usize,
    pub mode: Switching,
    pub runs: usize,
    /// Mean re-form time, s; `None` if any run never re-formed.
    pub reform_s: Option<f64>,
    /// Mean time until the leader's heading was round, s ([`Reform::round_s`]).
    pub round_s: Option<f64>,
    /// How many of the runs re-formed as soon as the heading was round, every follower within its
    /// slot's tolerance from then on: none of them could have re-formed sooner.
    pub at_round: usize,
    /// Mean of the runs' largest slot error over the turn, from the onset on, m.
    pub turn_slot_error_max_m: f64,
    pub slot_error_max_m: f64,
    /// The largest heading error of any of the runs, rad.
    pub heading_error_max_rad: f64,
    /// The closest approach of any of the runs, m.
    pub min_separation_m: f64,
    pub follower_path_m: f64,
    pub collisions: usize,
    pub switches: f64,
}

/// Averages `runs` by (angle, followers, mode), in the runs' order.
pub fn rows(runs: &[TurnRun]) -> Vec<TurnRow> {
    let mut out: Vec<TurnRow> = Vec::new();
    for r in runs {
        let key = (r.case.angle_deg, r.case.followers, r.mode);
        if !out.iter().any(|o| (o.angle_deg, o.followers, o.mode) == key) {
            let these: Vec<&TurnRun> = runs
                .iter()
                .filter(|x| (x.case.angle_deg, x.case.followers, x.mode) == key)
                .collect();
            let n = these.len() as f64;
            let mean = |f: &dyn Fn(&TurnRun) -> f64| these.iter().map(|x| f(x)).sum::<f64>() / n;
            // The mean, or `None` if any run has none.
            let mean_all = |f: &dyn Fn(&TurnRun) -> Option<f64>| {
                these.iter().map(|x| f(x)).sum::<Option<f64>>().map(|sum| sum / n)
            };
            out.push(TurnRow {
                angle_deg: key.0,
                followers: key.1,
                mode: key.2,
                runs: these.len(),
                reform_s: mean_all(&|x| x.turn.reform_s),
                round_s: mean_all(&|x| x.turn.round_s),
                at_round: these.iter().filter(|x| x.turn.at_round).count(),
                turn_slot_error_max_m: mean(&|x| x.turn.turn_slot_error_max_m),
                slot_error_max_m: mean(&|x| x.slot_error_max_m),
                heading_error_max_rad: these.iter().map(|x| x.heading_error_max_rad).fold(0.0, f64::max),
                min_separation_m: these.iter().map(|x| x.min_separation_m).fold(f64::INFINITY, f64::min),
                follower_path_m: mean(&|x| x.follower_path_m),
                collisions: these.iter().map(|x| x.collisions).sum(),
                switches: mean(&|x| x.switches as f64),
            });
        }
    }
    out
}

/// The study's rows as a Markdown table.
pub fn markdown(rows: &[TurnRow]) -> String {
    let secs = |t: Option<f64>| t.map_or_else(|| "never".to_owned(), |v| format!("{v:.2}"));
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                format!("{}", r.angle_deg),
                r.followers.to_string(),
                r.mode.to_string(),
                secs(r.reform_s),
                secs(r.round_s),
                format!("{} of {}", r.at_round, r.runs),
                format!("{:.3}", r.slot_error_max_m),
                format!("{:.3}", r.turn_slot_error_max_m),
                format!("{:.2}", r.heading_error_max_rad),
                format!("{:.3}", r.min_separation_m),
                format!("{:.2}", r.follower_path_m),
                r.collisions.to_string(),
                format!("{:.1}", r.switches),
            ]
        })
        .collect();
    crate::report::markdown_table(
        &[
            "angle (deg)",
            "followers",
            "switching",
            "re-form (s)",
            "heading round (s)",
            "re-formed as it came round",
            "max slot error (m)",
            "in the turn (m)",
            "max heading error (rad)",
            "closest approach (m)",
            "followers' path (m)",
            "collisions",
            "switches",
        ],
        &body,
    )
}

/// The resolution of the re-form time: the recording's sampling interval, s.
pub const REFORM_RESOLUTION_S: f64 = SAMPLE_INTERVAL_S;

/// The mode the targets hold the others against, and the mode they are for.
pub const BASELINE: Switching = Switching::Off;
pub const CANDIDATE: Switching = Switching::Predictive;
/// `predictive` may re-form at most this much slower than `off` (a fraction), plus one sample.
pub const REFORM_SLACK: f64 = 0.05;

/// One target at one (angle, followers): what it asks and whether it held.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TargetCheck {
    pub angle_deg: f64,
    pub followers: usize,
    pub target: String,
    pub candidate: f64,
    pub baseline: f64,
    pub passed: bool,
}

/// Every target of `docs/switching.md` checked on the study's rows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Targets {
    pub checks: Vec<TargetCheck>,
}

impl Targets {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }

    /// One line per missed target, then a count.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for c in self.checks.iter().filter(|c| !c.passed) {
            s.push_str(&format!(
                "MISSED {} deg, {} followers: {} ({} {:.3}, {} {:.3})\n",
                c.angle_deg, c.followers, c.target, CANDIDATE, c.candidate, BASELINE, c.baseline
            ));
        }
        let held = self.checks.iter().filter(|c| c.passed).count();
        s.push_str(&format!("targets: {held} of {} held\n", self.checks.len()));
        s
    }
}

/// Checks `predictive` against `off` at every (angle, followers) of `rows`:
/// - re-form time at most [`REFORM_SLACK`] longer (plus [`REFORM_RESOLUTION_S`]);
/// - closest approach no smaller, and at least `2 * formation.margin`;
/// - no collisions;
/// - at 90-135 deg, the followers' path no longer;
/// - at 150 deg and beyond, re-forming faster and the followers' path shorter (with one follower,
///   which has no other assignment, the same as `off` or faster on a shorter path).
///
/// "Faster" is measured by the re-form time, which cannot be shorter than the time the leader's
/// heading takes to come round ([`TurnRow::round_s`]). Where every run of both modes re-forms at
/// that instant, every follower within its slot's tolerance from then on, and `predictive` no later
/// on average, neither can be faster; `predictive` then counts as faster only if its largest slot
/// error over the turn ([`TurnRow::turn_slot_error_max_m`]) is smaller than `off`'s on the same seeds
/// and sides (whose noise is the same for both modes): the formation kept nearer its shape through
/// the turn. A tie at the floor without that, or with either mode off the floor in any run, stays a
/// miss.
pub fn check_targets(rows: &[TurnRow]) -> Targets {
    let margin = crate::sim::scenario::FormationParams::default().margin;
    let mut checks = Vec::new();
    for c in rows.iter().filter(|r| r.mode == CANDIDATE) {
        let Some(b) = rows
            .iter()
            .find(|r| r.mode == BASELINE && r.angle_deg == c.angle_deg && r.followers == c.followers)
        else {
            continue;
        };
        let mut check = |target: &str, candidate: f64, baseline: f64, passed: bool| {
            checks.push(TargetCheck {
                angle_deg: c.angle_deg,
                followers: c.followers,
                target: target.to_owned(),
                candidate,
                baseline,
                passed,
            });
        };
        let (rc, rb) = (c.reform_s.unwrap_or(f64::INFINITY), b.reform_s.unwrap_or(f64::INFINITY));
        check(
            "re-form time at most 5% longer",
            rc,
            rb,
            rc <= rb * (1.0 + REFORM_SLACK) + REFORM_RESOLUTION_S,
        );
        check(
            "closest approach no smaller, and at least 2 margin",
            c.min_separation_m,
            b.min_separation_m,
            c.min_separation_m >= b.min_separation_m - 1e-9 && c.min_separation_m >= 2.0 * margin,
        );
        check(
            "no collisions",
            c.collisions as f64,
            b.collisions as f64,
            c.collisions == 0,
        );
        if (90.0..=135.0).contains(&c.angle_deg) {
            check(
                "followers drive no farther",
                c.follower_path_m,
                b.follower_path_m,
                c.follower_path_m <= b.follower_path_m + 1e-9,
            );
        }
        // Faster, or tied with `off` where both re-form as soon as the measure allows and nearer the
        // formation's shape through the turn (above).
        let tied_at_floor = c.at_round == c.runs
            && b.at_round == b.runs
            && rc <= rb
            && c.turn_slot_error_max_m < b.turn_slot_error_max_m;
        let faster = rc < rb || tied_at_floor;
        if c.angle_deg >= 150.0 && c.followers == 1 {
            // One follower has one slot, so no switch can pay; the rollouts may still send it
            // straight to its slot after the turn, and then only where that re-forms sooner on a
            // shorter path.
            let same = rc == rb && c.follower_path_m == b.follower_path_m;
            let better = faster && c.follower_path_m < b.follower_path_m;
            check("one follower: as off, or faster and shorter", rc, rb, same || better);
        } else if c.angle_deg >= 150.0 {
            check(
                "re-forms faster (or ties off at the floor, nearer its shape)",
                rc,
                rb,
                faster,
            );
            check(
                "followers drive less",
                c.follower_path_m,
                b.follower_path_m,
                c.follower_path_m < b.follower_path_m,
            );
        }
    }
    Targets { checks }
}

/// The static count of a corner of `theta` rad for two followers on their slots of size `a`, the leader
/// on the corner: each follower's transfer to its own slot after the turn (the same for both), and the
/// two transfers of the mirror (follower 1's, follower 2's). See `docs/switching.md`.
pub fn static_count(theta: f64, a: f64) -> (f64, [f64; 2]) {
    let before = formation::Frame::new(DVec2::ZERO, 0.0);
    let after = formation::Frame::new(DVec2::ZERO, theta);
    let offsets = formation::slot_offsets(2);
    let (f1, f2) = (before.slot(a, offsets[0]), before.slot(a, offsets[1]));
    let (s1, s2) = (after.slot(a, offsets[0]), after.slot(a, offsets[1]));
    (f1.distance(s1), [f1.distance(s2), f2.distance(s1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_static_count_of_docs_switching() {
        // (deg, off's transfer, the mirror's two), rounded as docs/switching.md prints them.
        let table = [
            (90.0, 2.45, [3.35, 0.90]),
            (120.0, 3.00, [3.46, 1.73]),
            (135.0, 3.20, [3.43, 2.11]),
            (150.0, 3.35, [3.35, 2.45]),
            (165.0, 3.43, [3.20, 2.75]),
            (180.0, 3.46, [3.00, 3.00]),
        ];
        let r = |x: f64| (x * 100.0).round() / 100.0;
        for (deg, off, mirror) in table {
            let (o, m) = static_count(f64::to_radians(deg), 1.0);
            assert_eq!((r(o), [r(m[0]), r(m[1])]), (off, mirror), "{deg}");
            // Off's transfer is the chord 2 a sqrt(3) sin(theta / 2).
            assert!((o - 2.0 * 3f64.sqrt() * (f64::to_radians(deg) / 2.0).sin()).abs() < 1e-12);
        }
    }

    #[test]
    fn the_grids_cover_what_the_targets_name() {
        let full = TurnGrid::full();
        assert_eq!(full.angles_deg.first(), Some(&30.0));
        assert_eq!(full.angles_deg.last(), Some(&180.0));
        assert_eq!(full.followers, vec![1, 2, 3, 4, 5]);
        assert_eq!(full.cases().len(), 11 * 5 * 2 * 3);
        let small = TurnGrid::small();
        for a in [90.0, 150.0, 180.0] {
            assert!(small.angles_deg.contains(&a));
        }
    }

    #[test]
    fn a_hairpin_steps_aside_by_more_than_the_formation() {
        let c = TurnCase {
            angle_deg: 180.0,
            side: Side::Right,
            followers: 3,
            seed: 1,
            corner_radius_m: 0.0,
            frame_blend: 0.0,
        };
        let s = turn_scenario(&c, Switching::Off).unwrap();
        let path = &s.teams[0].path;
        assert_eq!(path.len(), 3);
        let off = path[1][1];
        assert!(off < 0.0, "a right hairpin steps to -y");
        let (l, r) = formation::lateral_extent(3);
        assert!(off.abs() > s.formation.a * (l + r));
    }

    #[test]
    fn the_targets_fail_when_the_candidate_is_slower_or_closer() {
        let row = |mode, reform: f64, sep: f64, path: f64| TurnRow {
            angle_deg: 150.0,
            followers: 2,
            mode,
            runs: 1,
            reform_s: Some(reform),
            round_s: Some(2.0),
            at_round: 0,
            turn_slot_error_max_m: 1.0,
            slot_error_max_m: 1.0,
            heading_error_max_rad: 0.5,
            min_separation_m: sep,
            follower_path_m: path,
            collisions: 0,
            switches: 0.0,
        };
        let good = [
            row(Switching::Off, 5.0, 0.3, 33.0),
            row(Switching::Predictive, 3.0, 0.4, 31.0),
        ];
        assert!(check_targets(&good).passed());
        let slow = [
            row(Switching::Off, 5.0, 0.3, 33.0),
            row(Switching::Predictive, 5.0, 0.4, 31.0),
        ];
        assert!(!check_targets(&slow).passed(), "at 150 deg it must be faster");
        let close = [
            row(Switching::Off, 5.0, 0.3, 33.0),
            row(Switching::Predictive, 3.0, 0.2, 31.0),
        ];
        assert!(!check_targets(&close).passed());
        let too_close = [
            row(Switching::Off, 5.0, 0.05, 33.0),
            row(Switching::Predictive, 3.0, 0.08, 31.0),
        ];
        assert!(!check_targets(&too_close).passed(), "below 2 margin");
    }

    #[test]
    fn a_tie_at_the_turns_end_holds_only_kept_in_tolerance_and_nearer_the_shape() {
        // Both re-form the instant the heading is round: none can sooner.
        let row = |mode, at_round: usize, reform: f64, turn_error: f64| TurnRow {
            angle_deg: 180.0,
            followers: 4,
            mode,
            runs: 2,
            reform_s: Some(reform),
            round_s: Some(reform),
            at_round,
            turn_slot_error_max_m: turn_error,
            slot_error_max_m: 0.2,
            heading_error_max_rad: 0.5,
            min_separation_m: 0.5,
            follower_path_m: if mode == Switching::Off { 60.0 } else { 59.0 },
            collisions: 0,
            switches: 0.0,
        };
        let off = row(Switching::Off, 2, 2.0, 0.19);
        let held = |pred: TurnRow, off: &TurnRow| check_targets(&[off.clone(), pred]).passed();
        assert!(held(row(Switching::Predictive, 2, 2.0, 0.11), &off));
        assert!(
            !held(row(Switching::Predictive, 2, 2.0, 0.19), &off),
            "no nearer the shape"
        );
        assert!(
            !held(row(Switching::Predictive, 1, 2.0, 0.11), &off),
            "one run off the floor"
        );
        assert!(
            !held(row(Switching::Predictive, 2, 2.1, 0.11), &off),
            "at a later floor of its own: slower"
        );
        let off_late = row(Switching::Off, 1, 2.0, 0.19);
        assert!(
            !held(row(Switching::Predictive, 2, 2.0, 0.11), &off_late),
            "off off the floor: the re-form time decides"
        );
    }
}
