//! `vrcsim run`: a headless run, with optional per-step CSV and a JSON summary.

use super::{CliError, CliResult};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;
use vrcsim::atomic::AtomicFile;
use vrcsim::sim::World;
use vrcsim::sim::telemetry::{Summary, csv_header, csv_row};

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Longest simulated time, s (overrides the scenario's `duration`).
    #[arg(long, value_name = "SECS")]
    pub duration: Option<f64>,
    /// Write per-step telemetry as CSV (with a header row) to this file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print exactly one JSON object (the run summary) on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &RunArgs) -> CliResult {
    let scenario = args.scenario.load(args.duration)?;
    let mut csv = match &args.csv {
        Some(path) => {
            Some(AtomicFile::create(path).map_err(|e| CliError::input(anyhow::Error::new(e).context("--csv")))?)
        }
        None => None,
    };
    let mut world = World::new(scenario)?;
    let start = Instant::now();
    if let Some(out) = csv.as_mut() {
        let mut buf = csv_header(&world);
        csv_row(&world, &mut buf);
        while !world.finished() {
            world.step();
            csv_row(&world, &mut buf);
            if buf.len() > 1 << 20 {
                out.write_all(buf.as_bytes()).map_err(CliError::failure)?;
                buf.clear();
            }
        }
        out.write_all(buf.as_bytes()).map_err(CliError::failure)?;
    } else {
        world.run_to_end();
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(out) = csv {
        out.commit().map_err(CliError::failure)?;
    }
    let summary = Summary::of(&world, wall);
    if args.json {
        let json = serde_json::to_string(&summary).map_err(CliError::failure)?;
        super::print_stdout(&format!("{json}\n"))
    } else {
        super::print_stdout(&human(&summary))
    }
}

fn opt(x: Option<f64>, unit: &str) -> String {
    x.map_or_else(|| "-".to_owned(), |v| format!("{v:.3} {unit}"))
}

fn human(s: &Summary) -> String {
    let mut out = String::new();
    let mut line = |l: String| {
        out.push_str(&l);
        out.push('\n');
    };
    line(format!(
        "scenario        {} (seed {}, {} robots)",
        s.scenario, s.seed, s.robots
    ));
    line(format!(
        "stopped         {}{} at t = {:.2} s after {} steps of {} s",
        s.stop_reason,
        s.stop_detail.as_ref().map(|d| format!(" ({d})")).unwrap_or_default(),
        s.sim_time_s,
        s.steps,
        s.dt_s
    ));
    line(format!(
        "goal            {}  elapsed {}",
        if s.reached_goal { "reached" } else { "not reached" },
        opt(s.elapsed_s, "s")
    ));
    line(format!(
        "collisions      robot-robot {}, robot-obstacle {}",
        s.collisions_robot_robot, s.collisions_robot_obstacle
    ));
    line(format!(
        "min separation  {}   min clearance {}",
        opt(s.min_separation_m, "m"),
        opt(s.min_clearance_m, "m")
    ));
    line(format!(
        "formation       formed at {}, error rms {}, max {}",
        opt(s.formed_at_s, "s"),
        opt(s.formation_error_rms_m, "m"),
        opt(s.formation_error_max_m, "m")
    ));
    line(format!(
        "size a          nominal {:.3} m, min reached {:.3} m, final {:.3} m",
        s.a_nominal_m, s.a_min_reached_m, s.a_final_m
    ));
    let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ");
    line(format!(
        "leader-follower [{}] m at the end",
        fmt(&s.leader_follower_distance_final_m)
    ));
    line(format!(
        "follower paths  [{}] m   switch events {}",
        fmt(&s.follower_path_length_m),
        s.switch_events
    ));
    line(format!(
        "speed           {:.0} steps/s ({:.3} s wall)",
        s.steps_per_second, s.wall_time_s
    ));
    out
}
