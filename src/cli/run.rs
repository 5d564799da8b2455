//! `vrcsim run`: a headless run, with optional per-step CSV, an MCAP file for Foxglove and a JSON
//! summary.

use super::{CliError, CliResult};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;
use vrcsim::atomic::AtomicFile;
use vrcsim::foxglove::Recorder;
use vrcsim::sim::World;
use vrcsim::sim::scenario::SensingModel;
use vrcsim::sim::telemetry::{CsvLayout, CsvRecorder, ScanRecorder, Summary};

/// `--csv-layout`: how a step is laid out in the CSV.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Layout {
    /// One row per step, a group of columns per robot (`r{i}_x`, ...) and per team.
    Wide,
    /// One row per step and robot: `t, robot, team, role`, the robot's columns, its team's.
    Long,
}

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
    /// Keep the CSV's state at t = 0, every N-th step and the last step only.
    #[arg(long, value_name = "N", default_value_t = 1, requires = "csv",
          value_parser = clap::value_parser!(u64).range(1..))]
    pub csv_every: u64,
    /// The CSV's layout: `wide` (a row per step) or `long` (a row per step and robot).
    #[arg(long, value_name = "LAYOUT", value_enum, default_value_t = Layout::Wide, requires = "csv")]
    pub csv_layout: Layout,
    /// Write every team leader's lidar scans as CSV to this file (`sensing.model = "lidar"`): a row
    /// per scan and beam, `t,team,beam,angle_rad,range_m`.
    #[arg(long, value_name = "FILE")]
    pub scan_csv: Option<PathBuf>,
    /// Write the run as an MCAP file (Foxglove's schemas, JSON messages) to FILE.mcap.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Write the MCAP's messages every K steps (default: one per 1/30 s of simulated time) and after
    /// the last step.
    #[arg(long, value_name = "K", requires = "mcap", value_parser = clap::value_parser!(u64).range(1..))]
    pub mcap_every: Option<u64>,
    /// Print exactly one JSON object (the run summary) on stdout.
    #[arg(long)]
    pub json: bool,
}

pub use vrcsim::foxglove::steps_per_frame;

/// Opens `path` for an atomic write, or exits 2 naming `flag` when it cannot be written.
fn create(flag: &str, path: &std::path::Path) -> Result<AtomicFile, CliError> {
    AtomicFile::create(path).map_err(|e| CliError::input(anyhow::Error::new(e).context(flag.to_owned())))
}

pub fn run(args: &RunArgs) -> CliResult {
    if let Some(path) = &args.mcap {
        super::check_extension("--mcap", path, "mcap", "an MCAP file")?;
    }
    let scenario = args.scenario.load(args.duration)?;
    if let Some(path) = &args.scan_csv {
        super::check_extension("--scan-csv", path, "csv", "CSV")?;
        if scenario.sensing.model != SensingModel::Lidar {
            return Err(CliError::input(anyhow::anyhow!(
                "--scan-csv {}: the scenario's robots sense with sensing.model = \"{}\", which scans nothing; \
                 give --set sensing.model=lidar",
                path.display(),
                scenario.sensing.model
            )));
        }
    }
    let mut csv = args.csv.as_deref().map(|p| create("--csv", p)).transpose()?;
    let mut scan_csv = args.scan_csv.as_deref().map(|p| create("--scan-csv", p)).transpose()?;
    let mcap_file = args.mcap.as_deref().map(|p| create("--mcap", p)).transpose()?;
    let mut world = World::new(scenario)?;
    let start = Instant::now();
    if csv.is_none() && mcap_file.is_none() && scan_csv.is_none() {
        world.run_to_end();
    } else {
        let layout = match args.csv_layout {
            Layout::Wide => CsvLayout::Wide,
            Layout::Long => CsvLayout::Long,
        };
        let mut rows = CsvRecorder::new(&world, layout, args.csv_every);
        let mut scans = ScanRecorder::new();
        let mcap_every = args.mcap_every.unwrap_or_else(|| steps_per_frame(world.dt()));
        let mut mcap = mcap_file
            .map(|f| Recorder::new(f, &world))
            .transpose()
            .map_err(CliError::failure)?;
        loop {
            if let Some(out) = csv.as_mut() {
                rows.record(&world);
                if let Some(text) = rows.take(1 << 20) {
                    out.write_all(text.as_bytes()).map_err(CliError::failure)?;
                }
            }
            if let Some(out) = scan_csv.as_mut() {
                scans.record(&world);
                if let Some(text) = scans.take(1 << 20) {
                    out.write_all(text.as_bytes()).map_err(CliError::failure)?;
                }
            }
            if let Some(rec) = mcap.as_mut()
                && (world.steps.is_multiple_of(mcap_every) || world.finished())
            {
                rec.record(&world).map_err(CliError::failure)?;
            }
            if world.finished() {
                break;
            }
            world.step();
        }
        if let Some(out) = csv.as_mut()
            && let Some(text) = rows.take(0)
        {
            out.write_all(text.as_bytes()).map_err(CliError::failure)?;
        }
        if let Some(out) = scan_csv.as_mut()
            && let Some(text) = scans.take(0)
        {
            out.write_all(text.as_bytes()).map_err(CliError::failure)?;
        }
        if let Some(rec) = mcap {
            rec.finish()
                .map_err(CliError::failure)?
                .commit()
                .map_err(CliError::failure)?;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    for out in [csv, scan_csv].into_iter().flatten() {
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
