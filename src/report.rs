//! The numbers behind the paper's claims, measured from runs: recordings of a run sampled at a fixed
//! interval, the metrics computed from them (settling times, leader-follower distances, the time to
//! re-form after a turn), the reproduction table and the switching study. No GPU: `vrcsim figures
//! --switching-study` prints the study from this module alone, and `figures` draws from its recordings.

use crate::sim::catalog::load_with_overrides;
use crate::sim::robot::wrap;
use crate::sim::scenario::ScenarioError;
use crate::sim::telemetry::Summary;
use crate::sim::{Role, Scenario, World};
use glam::DVec2;
use std::fmt::Write;

/// Sampling interval of a [`Recording`], s (20 samples per simulated second).
pub const SAMPLE_INTERVAL_S: f64 = 0.05;
/// A tracking error counts as settled below these: |x_E|, |y_E| in m, |theta_E| in rad.
pub const SETTLE_TOLERANCE: [f64; 3] = [0.05, 0.05, 0.1];
/// The formation counts as re-formed once every follower has stayed this long within the scenario's
/// `formation.formed_tolerance` of its slot, s.
pub const REFORM_HOLD_S: f64 = 1.0;
/// The turn starts when the leader's heading reference has turned this far from its start, rad.
pub const TURN_ONSET_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// The switching modes the study compares, as `formation.switching` values.
pub const SWITCHING_MODES: [&str; 4] = ["off", "paper", "optimal", "predictive"];
/// The scenarios the study runs.
pub const STUDY_SCENARIOS: [&str; 2] = ["paper-fig7", "u-turn"];

/// One robot at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotSample {
    pub pos: DVec2,
    /// Dead-reckoned position.
    pub est: DVec2,
    pub theta: f64,
    /// Tracking error in the robot frame [x_E m, y_E m, theta_E rad].
    pub error: [f64; 3],
    pub v: f64,
    pub omega: f64,
    /// Adaptive kinematic estimates a1 = 1/r (1/m), a2 = L/(2r).
    pub a1: f64,
    pub a2: f64,
    /// The torque layer's estimate of P = [M11, M12, (r^2/L) m_c d_c].
    pub p_hat: [f64; 3],
    /// Distance to its team's leader, m (0 for a leader).
    pub leader_distance: f64,
    /// Distance to its slot, m (0 for a leader).
    pub slot_error: f64,
    pub slot: usize,
}

/// One instant of a run (the first team's formation state).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub time: f64,
    pub robots: Vec<RobotSample>,
    pub a: f64,
    pub phi: f64,
    pub vrc: DVec2,
}

/// A whole run, sampled every [`SAMPLE_INTERVAL_S`], with its summary and final state.
pub struct Recording {
    /// What this run is, e.g. "paper-fig7, switching = off".
    pub label: String,
    pub samples: Vec<Sample>,
    pub summary: Summary,
    /// True a1 = 1/r and a2 = L/(2r) of the simulated plant.
    pub a1_true: f64,
    pub a2_true: f64,
    /// True P of the simulated plant (what `p_hat` estimates).
    pub p_true: [f64; 3],
    /// The world after the run (obstacles, paths, roles for drawing).
    pub world: World,
}

impl RobotSample {
    /// Robot `i` of `w` now.
    pub fn of(w: &World, i: usize) -> Self {
        let r = &w.robots[i];
        Self {
            pos: r.pose.pos(),
            est: r.estimate.pos(),
            theta: r.pose.theta,
            error: r.error,
            v: r.v,
            omega: r.omega,
            a1: r.kinematic.a1,
            a2: r.kinematic.a2,
            p_hat: r.torque_layer.p_hat,
            leader_distance: w.robots[w.teams[r.team].leader].pose.pos().distance(r.pose.pos()),
            slot_error: if r.role == Role::Leader { 0.0 } else { r.slot_error },
            slot: r.slot,
        }
    }
}

fn sample(w: &World) -> Sample {
    let team = &w.teams[0];
    let robots = (0..w.robots.len()).map(|i| RobotSample::of(w, i)).collect();
    Sample {
        time: w.time,
        robots,
        a: team.a,
        phi: team.phi,
        vrc: team.vrc,
    }
}

/// Runs `scenario` to its end, sampling it every [`SAMPLE_INTERVAL_S`].
pub fn record(scenario: Scenario, label: impl Into<String>) -> Result<Recording, ScenarioError> {
    let mut world = World::new(scenario)?;
    let every = (SAMPLE_INTERVAL_S / world.dt()).round().max(1.0) as u64;
    let mut samples = vec![sample(&world)];
    let start = std::time::Instant::now();
    while !world.finished() {
        world.step();
        if world.steps % every == 0 || world.finished() {
            samples.push(sample(&world));
        }
    }
    let summary = Summary::of(&world, start.elapsed().as_secs_f64());
    let g = world.plant_geometry();
    Ok(Recording {
        label: label.into(),
        samples,
        summary,
        a1_true: 1.0 / g.wheel_radius,
        a2_true: g.separation / (2.0 * g.wheel_radius),
        p_true: world.plant_p(),
        world,
    })
}

/// Loads built-in `name` with `sets` applied and records it.
pub fn record_builtin(name: &str, sets: &[&str], label: &str) -> Result<Recording, ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
    let mut s = load_with_overrides(name, &sets)?;
    if s.name.is_empty() {
        s.name = name.to_owned();
    }
    record(s, label)
}

impl Recording {
    /// Every robot's index.
    pub fn robot_indices(&self) -> Vec<usize> {
        (0..self.world.robots.len()).collect()
    }

    /// Indices of the followers (robot order).
    pub fn followers(&self) -> Vec<usize> {
        (0..self.world.robots.len())
            .filter(|&i| self.world.robots[i].role != Role::Leader)
            .collect()
    }

    /// The time after which robot `i`'s tracking error component `c` stays within
    /// [`SETTLE_TOLERANCE`] (0 if it always was), and its final value.
    pub fn settling(&self, i: usize, c: usize) -> (f64, f64) {
        let tol = SETTLE_TOLERANCE[c];
        let last_out = self.samples.iter().rev().find(|s| s.robots[i].error[c].abs() > tol);
        let settled = last_out.map_or(0.0, |s| s.time + SAMPLE_INTERVAL_S);
        let end = self.samples.last().map_or(0.0, |s| s.time);
        let final_value = self.samples.last().map_or(0.0, |s| s.robots[i].error[c]);
        (settled.min(end), final_value)
    }

    /// Median leader-follower distance (all followers) and the median angle at the leader between
    /// the first two followers (degrees), over the samples where `keep(a)` holds after the formation
    /// first formed. `None` when no sample qualifies.
    pub fn leader_distance_where(&self, keep: impl Fn(f64) -> bool) -> Option<(f64, f64)> {
        let formed = self.summary.formed_at_s?;
        let followers = self.followers();
        let mut dists = Vec::new();
        let mut angles = Vec::new();
        for s in self.samples.iter().filter(|s| s.time >= formed && keep(s.a)) {
            let lead = self.world.teams[0].leader;
            dists.extend(followers.iter().map(|&f| s.robots[f].leader_distance));
            if let [f1, f2, ..] = followers[..] {
                let (d1, d2) = (
                    s.robots[f1].pos - s.robots[lead].pos,
                    s.robots[f2].pos - s.robots[lead].pos,
                );
                angles.push(d1.angle_to(d2).abs().to_degrees());
            }
        }
        Some((median(&mut dists)?, median(&mut angles).unwrap_or(f64::NAN)))
    }

    /// Seconds from the turn's onset (the leader's heading reference first [`TURN_ONSET_RAD`] from its
    /// start) until the formation re-forms for good: the start of the last stretch over which every
    /// follower stays within `formed_tolerance` of its slot to the end of the turn's window
    /// ([`Self::turn_window`]), if that stretch lasts at least
    /// [`REFORM_HOLD_S`]. A hold that a later switch breaks does not count. `None` if there is no turn
    /// or it never re-forms within the window.
    pub fn reform_time(&self) -> Option<f64> {
        let phi0 = self.samples.first()?.phi;
        let onset = self
            .samples
            .iter()
            .position(|s| wrap(s.phi - phi0).abs() >= TURN_ONSET_RAD)?;
        let t0 = self.samples[onset].time;
        let window = self.turn_window(onset);
        let tol = self.world.scenario.formation.formed_tolerance;
        Some(last_hold(window, tol, t0)? - t0)
    }

    /// The samples from `onset` to the first size change after it or the run's `elapsed_s` (the
    /// leader at its goal), whichever comes first: a resize moves the slots for reasons of its own,
    /// and once the leader stands at the goal the followers' drift (which no controller sees) is all
    /// that moves them, so either closes the window a turn's re-forming is measured in.
    pub fn turn_window(&self, onset: usize) -> &[Sample] {
        let a0 = self.samples[onset].a;
        let arrived = self.summary.elapsed_s.unwrap_or(f64::INFINITY);
        let end = self.samples[onset..]
            .iter()
            .position(|s| (s.a - a0).abs() > 1e-6 * a0.max(1e-3) || s.time > arrived + 1e-9)
            .map_or(self.samples.len(), |k| onset + k);
        &self.samples[onset..end]
    }

    /// Total path length of the followers, m.
    pub fn follower_path_length(&self) -> f64 {
        self.summary.follower_path_length_m.iter().sum()
    }

    /// Robot-robot plus robot-obstacle collisions.
    pub fn collisions(&self) -> usize {
        self.summary.collisions_robot_robot + self.summary.collisions_robot_obstacle
    }
}

/// The time from which every follower stays within `tol` of its slot to the end of `window`, counted
/// from no earlier than `not_before`, if that lasts at least [`REFORM_HOLD_S`] (to the window's last
/// sample).
pub fn last_hold(window: &[Sample], tol: f64, not_before: f64) -> Option<f64> {
    let end = window.last()?.time;
    let outside = window
        .iter()
        .rposition(|s| s.robots.iter().any(|r| r.slot_error >= tol));
    let since = match outside {
        Some(k) => window.get(k + 1)?.time,
        None => window[0].time,
    }
    .max(not_before);
    (end - since >= REFORM_HOLD_S - 1e-9).then_some(since)
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

fn num(x: Option<f64>, digits: usize) -> String {
    x.filter(|v| v.is_finite())
        .map_or_else(|| "n/a".to_owned(), |v| format!("{v:.digits$}"))
}

/// One row of the reproduction table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub quantity: String,
    pub paper: String,
    pub vrcsim: String,
}

/// The runs the reproduction table and the figures are made from.
pub struct PaperRuns {
    /// paper-fig7 with its own switching (`predictive`), with `off` and with the paper's literal rule.
    pub fig7: Recording,
    pub fig7_off: Recording,
    pub fig7_paper: Recording,
    pub fig11: Recording,
    pub experiment: Recording,
    /// The turn study's 165 deg corner (two followers, turning left) at the paper's sharp corner (the
    /// leader turns on the spot), with `predictive` and with `off`: Fig 13. On the leader's default
    /// arcs the formation is carried round and `predictive` keeps the slots, so the two runs would be
    /// the same.
    pub sharp_turn: Recording,
    pub sharp_turn_off: Recording,
    /// The built-in `mismatch`: the adaptive estimates against the plant's values.
    pub mismatch: Recording,
}

impl PaperRuns {
    /// Runs the eight scenarios (a few seconds in a debug build).
    pub fn run() -> Result<Self, ScenarioError> {
        use crate::sim::scenario::Switching;
        use crate::study::turns::{Side, TurnCase, turn_scenario};
        let sharp_turn = TurnCase {
            angle_deg: 165.0,
            side: Side::Left,
            followers: 2,
            seed: 1,
            corner_radius_m: 0.0,
            frame_blend: crate::sim::scenario::FormationParams::default().frame_blend,
        };
        Ok(Self {
            fig7: record_builtin("paper-fig7", &[], "switching = predictive")?,
            fig7_off: record_builtin("paper-fig7", &["formation.switching=off"], "switching = off")?,
            fig7_paper: record_builtin("paper-fig7", &["formation.switching=paper"], "switching = paper")?,
            fig11: record_builtin("paper-fig11", &[], "paper-fig11")?,
            experiment: record_builtin("paper-experiment", &[], "paper-experiment")?,
            sharp_turn: record(
                turn_scenario(&sharp_turn, Switching::Predictive)?,
                "165 deg sharp turn, switching = predictive",
            )?,
            sharp_turn_off: record(
                turn_scenario(&sharp_turn, Switching::Off)?,
                "165 deg sharp turn, switching = off",
            )?,
            mismatch: record_builtin("mismatch", &[], "mismatch")?,
        })
    }

    pub fn all(&self) -> [&Recording; 7] {
        [
            &self.fig7,
            &self.fig7_off,
            &self.fig7_paper,
            &self.fig11,
            &self.experiment,
            &self.sharp_turn,
            &self.sharp_turn_off,
        ]
    }

    /// The reproduction table: every value measured from these runs.
    pub fn table(&self) -> Vec<Row> {
        let ex = &self.experiment;
        let a_nom = ex.world.scenario.formation.a;
        let a_min = ex.summary.a_min_reached_m;
        let nominal = ex.leader_distance_where(|a| a >= a_nom - 1e-6);
        let shrunk = ex.leader_distance_where(|a| a <= a_min + 1e-3);
        let dist =
            |d: Option<(f64, f64)>| d.map_or_else(|| "n/a".to_owned(), |(m, deg)| format!("{m:.3} m at {deg:.1} deg"));
        let fig = &self.fig11;
        let names: Vec<String> = (0..fig.world.robots.len())
            .map(|i| crate::scene::robot_name(&fig.world, i))
            .collect();
        let settle: Vec<String> = (0..names.len())
            .map(|i| {
                let t = (0..3).map(|c| fig.settling(i, c).0).fold(0.0, f64::max);
                format!("{} {t:.1} s", names[i])
            })
            .collect();
        let finals: Vec<String> = (0..names.len())
            .map(|i| {
                let [x, y, th] = [0, 1, 2].map(|c| fig.settling(i, c).1.abs());
                format!("{} {x:.3} m, {y:.3} m, {th:.3} rad", names[i])
            })
            .collect();
        let collisions: usize = self.all().iter().map(|r| r.collisions()).sum();
        vec![
            Row {
                quantity: "leader-follower distance, nominal (paper-experiment)".to_owned(),
                paper: "1.7 m at 60 deg".to_owned(),
                vrcsim: dist(nominal),
            },
            Row {
                quantity: "leader-follower distance, shrunk (paper-experiment)".to_owned(),
                paper: "0.95 m at 60 deg".to_owned(),
                vrcsim: dist(shrunk),
            },
            Row {
                quantity: "formation size a: nominal -> smallest -> final (paper-experiment)".to_owned(),
                paper: "1 m -> 0.55 m -> 1 m".to_owned(),
                vrcsim: format!("{a_nom:.3} m -> {a_min:.3} m -> {:.3} m", ex.summary.a_final_m),
            },
            Row {
                quantity: "formation size a: smallest in the 1 m gap (paper-fig7)".to_owned(),
                paper: "shrinks and grows back".to_owned(),
                vrcsim: format!(
                    "{:.3} m -> {:.3} m -> {:.3} m",
                    self.fig7.summary.a_nominal_m, self.fig7.summary.a_min_reached_m, self.fig7.summary.a_final_m
                ),
            },
            Row {
                quantity: "elapsed time, switching (paper-fig7)".to_owned(),
                paper: "29.888 s".to_owned(),
                vrcsim: format!(
                    "{} s with predictive ({} switches), {} s with the paper's rule ({} switch)",
                    num(self.fig7.summary.elapsed_s, 3),
                    self.fig7.summary.switch_events,
                    num(self.fig7_paper.summary.elapsed_s, 3),
                    self.fig7_paper.summary.switch_events
                ),
            },
            Row {
                quantity: "elapsed time, no switching (paper-fig7)".to_owned(),
                paper: "29.927 s".to_owned(),
                vrcsim: format!("{} s", num(self.fig7_off.summary.elapsed_s, 3)),
            },
            Row {
                quantity: format!(
                    "tracking errors settle (x_E, y_E within {} m, theta_E within {} rad; paper-fig11)",
                    SETTLE_TOLERANCE[0], SETTLE_TOLERANCE[2]
                ),
                paper: "converge to 0".to_owned(),
                vrcsim: settle.join("; "),
            },
            Row {
                quantity: "final tracking errors, absolute x_E, y_E, theta_E (paper-fig11)".to_owned(),
                paper: "0".to_owned(),
                vrcsim: finals.join("; "),
            },
            Row {
                quantity: "collisions, robot-robot + robot-obstacle (all seven runs)".to_owned(),
                paper: "0".to_owned(),
                vrcsim: collisions.to_string(),
            },
            Row {
                quantity: "minimum robot-robot separation, surface to surface (paper-fig11)".to_owned(),
                paper: "not given".to_owned(),
                vrcsim: format!("{} m", num(fig.summary.min_separation_m, 3)),
            },
        ]
    }

    /// The parameters the paper leaves open, as this run used them (paper-fig7's scenario).
    pub fn parameters(&self) -> String {
        let mut s = String::new();
        for r in [&self.fig7, &self.experiment] {
            let sc = &r.world.scenario;
            let (c, rb, f) = (&sc.control, &sc.robot, &sc.formation);
            let _ = writeln!(
                s,
                "- {}: control level {:?}, k1 = {}, k2 = {}, k3 = {}, gamma1 = {}, gamma2 = {}; \
                 leader speed {} m/s; robot max_v {} m/s, max_omega {} rad/s, radius {} m, wheel radius {} m, \
                 wheel separation {} m, m_c = {} kg, m_w = {} kg; a = {} m, resize rate {} m/s, restore rate {} m/s; \
                 dt = {} s, seed {}",
                sc.name,
                c.level,
                c.k1,
                c.k2,
                c.k3,
                c.gamma1,
                c.gamma2,
                sc.leader.speed,
                rb.max_v,
                rb.max_omega,
                rb.radius,
                rb.wheel_radius,
                rb.wheel_separation,
                rb.mass_body,
                rb.mass_wheel,
                f.a,
                f.resize_rate,
                f.restore_rate,
                sc.dt,
                sc.seed
            );
        }
        s
    }
}

/// A markdown table of `rows` (each the same length as `head`); cells must not contain `|`.
pub fn markdown_table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

/// The reproduction table as markdown.
pub fn table_markdown(rows: &[Row]) -> String {
    let rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| vec![r.quantity.clone(), r.paper.clone(), r.vrcsim.clone()])
        .collect();
    markdown_table(&["quantity", "paper", "vrcsim"], &rows)
}

/// One run of the switching study.
pub struct StudyRun {
    pub scenario: &'static str,
    pub mode: &'static str,
    pub recording: Recording,
}

/// Runs [`STUDY_SCENARIOS`] x [`SWITCHING_MODES`].
pub fn switching_study() -> Result<Vec<StudyRun>, ScenarioError> {
    let mut out = Vec::new();
    for scenario in STUDY_SCENARIOS {
        for mode in SWITCHING_MODES {
            let set = format!("formation.switching={mode}");
            let recording = record_builtin(scenario, &[&set], &format!("{scenario}, switching = {mode}"))?;
            out.push(StudyRun {
                scenario,
                mode,
                recording,
            });
        }
    }
    Ok(out)
}

/// The study as a markdown table, one row per run.
pub fn study_markdown(runs: &[StudyRun]) -> String {
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let s = &r.recording.summary;
            vec![
                r.scenario.to_owned(),
                r.mode.to_owned(),
                format!("{:.2}", r.recording.follower_path_length()),
                num(r.recording.reform_time(), 2),
                num(s.formation_error_max_m, 3),
                num(s.min_separation_m, 3),
                num(s.elapsed_s, 2),
                s.switch_events.to_string(),
                r.recording.collisions().to_string(),
            ]
        })
        .collect();
    markdown_table(
        &[
            "scenario",
            "switching",
            "follower path (m, sum)",
            "re-form after turn (s)",
            "max formation error (m)",
            "min separation (m)",
            "elapsed (s)",
            "switches",
            "collisions",
        ],
        &rows,
    )
}

/// For each scenario of the study, the mode with the shortest follower path and the one that
/// re-forms first (the two things switching is for), as sentences.
pub fn study_verdict(runs: &[StudyRun]) -> String {
    let mut s = String::new();
    for scenario in STUDY_SCENARIOS {
        let these: Vec<&StudyRun> = runs.iter().filter(|r| r.scenario == scenario).collect();
        let shortest = these.iter().min_by(|a, b| {
            a.recording
                .follower_path_length()
                .total_cmp(&b.recording.follower_path_length())
        });
        let fastest = these
            .iter()
            .filter(|r| r.recording.reform_time().is_some())
            .min_by(|a, b| {
                let t = |r: &StudyRun| r.recording.reform_time().unwrap_or(f64::INFINITY);
                t(a).total_cmp(&t(b))
            });
        if let Some(best) = shortest {
            let _ = write!(
                s,
                "- {scenario}: shortest follower path with `{}` ({:.2} m)",
                best.mode,
                best.recording.follower_path_length()
            );
        }
        match fastest {
            Some(f) => {
                let _ = writeln!(
                    s,
                    "; re-forms first with `{}` ({:.2} s).",
                    f.mode,
                    f.recording.reform_time().unwrap_or(0.0)
                );
            }
            None => s.push_str("; no mode re-forms within the run.\n"),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(3.0));
    }

    #[test]
    fn markdown_table_has_a_row_per_entry() {
        let t = markdown_table(&["a", "b"], &[vec!["1".into(), "2".into()]]);
        assert_eq!(t, "| a | b |\n|---|---|\n| 1 | 2 |\n");
    }
}
