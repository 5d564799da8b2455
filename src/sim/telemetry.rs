//! What a run reports (docs/METHOD.md §11): per-step CSV rows and the run summary (`vrcsim run --json`).
//!
//! The CSV is wide by default: one row per step, a fixed group of columns per robot (`r{i}_...`) and
//! per team (`team{j}_...`). The long layout ([`CsvLayout::Long`]) has one row per step and robot
//! instead: `t, robot, team, role`, the robot's columns and its team's, the "tidy" shape pandas, polars
//! and R read without reshaping. [`CsvRecorder`] writes either, every step or every Nth. Numbers are
//! written with Rust's shortest round-trip formatting, so the same run gives byte-identical files.

use super::{Robot, Role, Team, World};
use serde::Serialize;
use std::fmt::Write;

/// Per-robot CSV columns, in order (prefixed `r{i}_`).
pub const ROBOT_COLUMNS: &[&str] = &[
    "x",
    "y",
    "theta",
    "x_est",
    "y_est",
    "theta_est",
    "slot",
    "target_x",
    "target_y",
    "waypoint_x",
    "waypoint_y",
    "waypoint_step",
    "x_e",
    "y_e",
    "theta_e",
    "v",
    "omega",
    "v_cmd",
    "omega_cmd",
    "w_r",
    "w_l",
    "tau_r",
    "tau_l",
    "a1_hat",
    "a2_hat",
    "slot_error",
    "slot_error_seen",
];
/// Per-team CSV columns, in order (prefixed `team{j}_`).
pub const TEAM_COLUMNS: &[&str] = &["a", "vrc_x", "vrc_y", "phi", "column", "assignment"];

/// Every CSV column's name, in order: `t`, each robot's [`ROBOT_COLUMNS`], each team's
/// [`TEAM_COLUMNS`].
pub fn column_names(w: &World) -> Vec<String> {
    let mut names = vec!["t".to_owned()];
    for i in 0..w.robots.len() {
        names.extend(ROBOT_COLUMNS.iter().map(|c| format!("r{i}_{c}")));
    }
    for j in 0..w.teams.len() {
        names.extend(TEAM_COLUMNS.iter().map(|c| format!("team{j}_{c}")));
    }
    names
}

/// The header row (with its newline).
pub fn csv_header(w: &World) -> String {
    column_names(w).join(",") + "\n"
}

/// Robot `r`'s values in the order of [`ROBOT_COLUMNS`].
pub fn robot_values(r: &Robot) -> [f64; ROBOT_COLUMNS.len()] {
    [
        r.pose.x,
        r.pose.y,
        r.pose.theta,
        r.estimate.x,
        r.estimate.y,
        r.estimate.theta,
        r.slot as f64,
        r.target.x,
        r.target.y,
        r.waypoint.x,
        r.waypoint.y,
        r.waypoint_step,
        r.error[0],
        r.error[1],
        r.error[2],
        r.v,
        r.omega,
        r.command.0,
        r.command.1,
        r.wheels[0],
        r.wheels[1],
        r.torque[0],
        r.torque[1],
        r.kinematic.a1,
        r.kinematic.a2,
        r.slot_error,
        r.slot_error_seen,
    ]
}

/// Team `t`'s numeric values in the order of [`TEAM_COLUMNS`] (all but the last, the assignment).
pub fn team_values(t: &Team) -> [f64; TEAM_COLUMNS.len() - 1] {
    [t.a, t.vrc.x, t.vrc.y, t.phi, t.column_blend]
}

/// Appends the current state as one CSV row (with its newline).
pub fn csv_row(w: &World, out: &mut String) {
    let _ = write!(out, "{}", w.time);
    for r in &w.robots {
        for v in robot_values(r) {
            let _ = write!(out, ",{v}");
        }
    }
    for t in &w.teams {
        for v in team_values(t) {
            let _ = write!(out, ",{v}");
        }
        out.push(',');
        for (k, s) in t.assignment.slot_of.iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            let _ = write!(out, "{s}");
        }
    }
    out.push('\n');
}

/// How the CSV lays a step out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CsvLayout {
    /// One row per step: `t`, every robot's columns (`r{i}_...`), every team's (`team{j}_...`).
    #[default]
    Wide,
    /// One row per step and robot: `t, robot, team, role`, the robot's [`ROBOT_COLUMNS`] and its
    /// team's numeric [`TEAM_COLUMNS`] (`team_a`, ...; the assignment is each robot's `slot`).
    Long,
}

/// The long layout's column names, in order (the same for every world).
pub fn long_column_names() -> Vec<String> {
    let mut names: Vec<String> = ["t", "robot", "team", "role"].map(str::to_owned).into();
    names.extend(ROBOT_COLUMNS.iter().map(|c| (*c).to_owned()));
    let numeric_team = &TEAM_COLUMNS[..TEAM_COLUMNS.len() - 1];
    names.extend(numeric_team.iter().map(|c| format!("team_{c}")));
    names
}

/// A robot's `role` in the long layout: `leader` or `follower`.
pub fn role_name(role: Role) -> &'static str {
    match role {
        Role::Leader => "leader",
        Role::Follower(_) => "follower",
    }
}

/// Appends the current state as one long-layout row per robot (each with its newline).
pub fn csv_rows_long(w: &World, out: &mut String) {
    for (i, r) in w.robots.iter().enumerate() {
        let _ = write!(out, "{},{i},{},{}", w.time, r.team, role_name(r.role));
        for v in robot_values(r) {
            let _ = write!(out, ",{v}");
        }
        for v in team_values(&w.teams[r.team]) {
            let _ = write!(out, ",{v}");
        }
        out.push('\n');
    }
}

/// Builds a run's CSV text in `layout`, keeping the state at t = 0, after every `every`-th step, and
/// after the last step (so the file always ends where the run ended). The caller moves the text to
/// its file with [`CsvRecorder::take`] whenever it likes; the rows come out in order.
#[derive(Debug)]
pub struct CsvRecorder {
    layout: CsvLayout,
    every: u64,
    buf: String,
    /// The step count of the last row written, so the last step is not written twice.
    last_written: Option<u64>,
}

impl CsvRecorder {
    /// A recorder with the header row already in its text; `every` is at least 1.
    pub fn new(w: &World, layout: CsvLayout, every: u64) -> Self {
        let names = match layout {
            CsvLayout::Wide => column_names(w),
            CsvLayout::Long => long_column_names(),
        };
        Self {
            layout,
            every: every.max(1),
            buf: names.join(",") + "\n",
            last_written: None,
        }
    }

    /// Writes the current state if its step is kept: step 0, a multiple of `every`, or the run's end.
    pub fn record(&mut self, w: &World) {
        let kept = w.steps.is_multiple_of(self.every) || w.finished();
        if !kept || self.last_written == Some(w.steps) {
            return;
        }
        self.last_written = Some(w.steps);
        match self.layout {
            CsvLayout::Wide => csv_row(w, &mut self.buf),
            CsvLayout::Long => csv_rows_long(w, &mut self.buf),
        }
    }

    /// The text written since the last take, if at least `min_len` bytes of it (and at least one)
    /// wait; `None` otherwise.
    pub fn take(&mut self, min_len: usize) -> Option<String> {
        (self.buf.len() >= min_len.max(1)).then(|| std::mem::take(&mut self.buf))
    }
}

/// Builds the CSV of every team leader's lidar scans (`vrcsim run --scan-csv`): a row per scan and
/// beam, `t,team,beam,angle_rad,range_m`, the angle from the world's x axis, the range empty where the
/// beam returned nothing. Each scan is written once, after the step that took it.
#[derive(Debug, Default)]
pub struct ScanRecorder {
    buf: String,
    /// The time of each team's last written scan.
    written: Vec<f64>,
}

impl ScanRecorder {
    /// The header row.
    pub const HEADER: &'static str = "t,team,beam,angle_rad,range_m\n";

    pub fn new() -> Self {
        Self {
            buf: Self::HEADER.to_owned(),
            written: Vec::new(),
        }
    }

    /// Writes each leader's scan if it is new since the last call.
    pub fn record(&mut self, w: &World) {
        use std::fmt::Write;
        if w.scans.is_empty() {
            return;
        }
        self.written.resize(w.teams.len(), f64::NEG_INFINITY);
        let p = &w.scenario.sensing.lidar;
        for (ti, t) in w.teams.iter().enumerate() {
            let scan = &w.scans[t.leader];
            if scan.time <= self.written[ti] || scan.ranges.is_empty() {
                continue;
            }
            self.written[ti] = scan.time;
            for (k, r) in scan.ranges.iter().enumerate() {
                let angle = scan.heading + p.beam_angle(k);
                let _ = write!(self.buf, "{:.6},{ti},{k},{angle:.6},", scan.time);
                if r.is_finite() {
                    let _ = write!(self.buf, "{r:.6}");
                }
                self.buf.push('\n');
            }
        }
    }

    /// The text written since the last take, if at least `min_len` bytes (and at least one) wait.
    pub fn take(&mut self, min_len: usize) -> Option<String> {
        (self.buf.len() >= min_len.max(1)).then(|| std::mem::take(&mut self.buf))
    }
}

/// The run summary printed by `vrcsim run --json`; each key is defined in `docs/scenarios.md`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub scenario: String,
    pub seed: u64,
    pub robots: usize,
    pub steps: u64,
    pub dt_s: f64,
    pub sim_time_s: f64,
    pub stop_reason: String,
    pub stop_detail: Option<String>,
    pub reached_goal: bool,
    pub elapsed_s: Option<f64>,
    pub collisions_robot_robot: usize,
    pub collisions_robot_obstacle: usize,
    pub min_separation_m: Option<f64>,
    pub min_clearance_m: Option<f64>,
    pub formed_at_s: Option<f64>,
    pub formation_error_rms_m: Option<f64>,
    pub formation_error_max_m: Option<f64>,
    pub waypoint_jump_max_m: Option<f64>,
    pub heading_error_max_rad: Option<f64>,
    /// Largest distance between a robot's true position and the one its controllers see (0 under
    /// `ground_truth`), m.
    pub drift_max_m: f64,
    pub a_nominal_m: f64,
    pub a_min_reached_m: f64,
    pub a_final_m: f64,
    pub leader_follower_distance_final_m: Vec<f64>,
    pub switch_events: usize,
    pub follower_path_length_m: Vec<f64>,
    pub wall_time_s: f64,
    pub steps_per_second: f64,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Summary {
    /// Summarises a world; `wall_time_s` is the time the caller measured for stepping it.
    pub fn of(w: &World, wall_time_s: f64) -> Self {
        let st = &w.stats;
        let followers: Vec<&super::Robot> = w.robots.iter().filter(|r| r.role != Role::Leader).collect();
        let (stop_reason, stop_detail) = match &w.stop {
            Some(r) => (r.code().to_owned(), r.detail().map(str::to_owned)),
            None => ("running".to_owned(), None),
        };
        let rms = (st.formation_error_samples > 0)
            .then(|| (st.formation_error_sq_sum / st.formation_error_samples as f64).sqrt());
        Self {
            scenario: w.scenario.name.clone(),
            seed: w.scenario.seed,
            robots: w.robots.len(),
            steps: w.steps,
            dt_s: w.scenario.dt,
            sim_time_s: w.time,
            stop_reason,
            stop_detail,
            reached_goal: w.elapsed().is_some(),
            elapsed_s: w.elapsed(),
            collisions_robot_robot: st.collisions_robot_robot,
            collisions_robot_obstacle: st.collisions_robot_obstacle,
            min_separation_m: finite(st.min_separation),
            min_clearance_m: finite(st.min_clearance),
            formed_at_s: st.formed_at,
            formation_error_rms_m: rms,
            formation_error_max_m: st.formed_at.map(|_| st.formation_error_max),
            waypoint_jump_max_m: st.formed_at.map(|_| st.waypoint_jump_max),
            heading_error_max_rad: st.formed_at.map(|_| st.heading_error_max),
            drift_max_m: st.drift_max,
            a_nominal_m: w.scenario.formation.a,
            a_min_reached_m: st.a_min_reached,
            a_final_m: w.teams.iter().map(|t| t.a).fold(f64::INFINITY, f64::min),
            leader_follower_distance_final_m: followers
                .iter()
                .map(|r| r.pose.pos().distance(w.robots[w.teams[r.team].leader].pose.pos()))
                .collect(),
            switch_events: w.switch_events.len(),
            follower_path_length_m: followers.iter().map(|r| r.path_length).collect(),
            wall_time_s,
            steps_per_second: if wall_time_s > 0.0 {
                w.steps as f64 / wall_time_s
            } else {
                0.0
            },
        }
    }
}
