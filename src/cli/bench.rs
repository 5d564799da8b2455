//! `vrcsim bench`: simulation steps per second on `paper-fig11` (with the oracle's sensing and with
//! lidar), on `moving-obstacles`, on the scaling maps (10 to 10000
//! robots among 50 obstacles, and one formation of 100 followers) and on the 1000 x 1000 image maps
//! `maze` and a rough-walled copy of it (and their load times), the leader's planner on a 50 x 50 m
//! maze (`maze-20`), and, with the `gpu` feature, offscreen frames per second at 800x600 end to end
//! (step, draw, readback, PNG encode and write).

use super::{CliError, CliResult};
use clap::Args;
use serde::Serialize;
use std::time::Duration;
use vrcsim::bench::{self, MapLoadFigure, PlanFigure, SimFigure};
use vrcsim::sim::Scenario;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object: {"sim": [...], "maps": [...], "plan": [...], "render": {...}}.
    #[arg(long)]
    pub json: bool,
    /// Seconds each timed repetition runs for at least.
    #[arg(long, value_name = "SECS", default_value_t = 1.0)]
    pub min_time: f64,
    /// Timed repetitions per figure (the median is reported).
    #[arg(long, value_name = "N", default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeats: u32,
    /// Skip the scaling maps with more robots than this.
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub max_robots: usize,
    /// Frames rendered for the offscreen figure (at most the ~2000 of one paper-fig11 run).
    #[arg(long, value_name = "N", default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Leave out the offscreen rendering figure.
    #[arg(long)]
    pub no_render: bool,
}

#[derive(Serialize)]
struct Report {
    sim: Vec<SimFigure>,
    maps: Vec<MapLoadFigure>,
    plan: Vec<PlanFigure>,
    render: Option<RenderFigure>,
}

#[derive(Serialize)]
struct RenderFigure {
    width: u32,
    height: u32,
    frames_per_second: f64,
}

pub fn run(args: &BenchArgs) -> CliResult {
    if !(args.min_time.is_finite() && args.min_time > 0.0 && args.min_time <= 600.0) {
        return Err(CliError::input(anyhow::anyhow!(
            "--min-time {}: give a number of seconds in (0, 600]",
            args.min_time
        )));
    }
    let min_time = Duration::from_secs_f64(args.min_time);
    let mut scenarios = vec![Scenario::load("paper-fig11").map_err(CliError::from)?];
    // The same course sensed by lidar (360 beams at 10 Hz on each robot), and the moving obstacles.
    let mut lidar = scenarios[0].clone();
    lidar.sensing.model = vrcsim::sim::scenario::SensingModel::Lidar;
    lidar.name = "paper-fig11-lidar".to_owned();
    scenarios.push(lidar);
    scenarios.push(Scenario::load("moving-obstacles").map_err(CliError::from)?);
    for &n in bench::SCALES.iter().filter(|&&n| n <= args.max_robots) {
        scenarios.push(bench::swarm(n).map_err(CliError::failure)?);
    }
    if args.max_robots >= 101 {
        scenarios.push(bench::wide_formation().map_err(CliError::failure)?);
    }
    // The rough maze is written to a temporary folder (removed when `dir` drops) and read from there.
    let dir = tempfile::tempdir().map_err(CliError::failure)?;
    let rough = bench::write_rough_maze(dir.path()).map_err(|e| CliError::failure(anyhow::anyhow!(e)))?;
    let rough = rough.to_string_lossy().into_owned();
    scenarios.push(Scenario::load(bench::MAP_SCENARIO).map_err(CliError::from)?);
    scenarios.push(Scenario::load(&rough).map_err(CliError::from)?);
    let mut sim = Vec::new();
    for s in &scenarios {
        if !args.json {
            eprintln!("timing {} ({} robots)...", s.name, s.robot_count());
        }
        sim.push(bench::time_steps(s, min_time, args.repeats as usize).map_err(CliError::failure)?);
    }
    let mut maps = Vec::new();
    for name in [bench::MAP_SCENARIO, &rough] {
        if !args.json {
            eprintln!("loading {name}...");
        }
        maps.push(bench::time_map_load(name, args.repeats as usize).map_err(CliError::failure)?);
    }
    if !args.json {
        eprintln!("timing the planner on {}...", bench::PLAN_MAZE);
    }
    let maze = Scenario::load(bench::PLAN_MAZE).map_err(CliError::failure)?;
    let plan: Vec<PlanFigure> = bench::time_plan(&maze, args.repeats as usize)
        .map_err(CliError::failure)?
        .into_iter()
        .collect();
    let render = if args.no_render {
        None
    } else {
        render_figure(args.frames as usize)?
    };
    let report = Report {
        sim,
        maps,
        plan,
        render,
    };
    if args.json {
        let text = serde_json::to_string(&report).map_err(CliError::failure)?;
        return super::print_stdout(&format!("{text}\n"));
    }
    let mut out = String::from("scenario          robots   steps/s       ns/robot-step\n");
    for f in &report.sim {
        out += &format!(
            "{:<16} {:>7}   {:>12.0}  {:>12.1}\n",
            f.scenario, f.robots, f.steps_per_second, f.ns_per_robot_step
        );
    }
    for m in &report.maps {
        out += &format!(
            "image map {} ({} pixels, {} rectangles): loads in {:.3} s\n",
            m.scenario, m.cells, m.rectangles, m.load_seconds
        );
    }
    for p in &report.plan {
        out += &format!(
            "planner on {} ({:.0} x {:.0} m, {} cells): {:.1} ms a plan ({:.1} m, {} corners)\n",
            p.scenario, p.area_m[0], p.area_m[1], p.cells, p.milliseconds, p.path_m, p.corners
        );
    }
    match &report.render {
        Some(r) => {
            out += &format!(
                "offscreen {}x{}: {:.1} frames/s end to end (step, draw, readback, PNG)\n",
                r.width, r.height, r.frames_per_second
            )
        }
        None if args.no_render => {}
        None => out += "offscreen: not measured (this build has no `gpu` feature)\n",
    }
    super::print_stdout(&out)
}

/// `paper-fig11` rendered to `frames` PNGs at 800x600 in a temporary folder (removed after), one frame
/// per 1/30 s of simulated time as `vrcsim render` does.
#[cfg(feature = "gpu")]
fn render_figure(frames: usize) -> Result<Option<RenderFigure>, CliError> {
    const SIZE: (u32, u32) = (800, 600);
    let dir = std::env::temp_dir().join(format!("vrcsim-bench-{}", std::process::id()));
    vrcsim::offscreen::prepare_output_dir(&dir).map_err(CliError::failure)?;
    let result = render_into(&dir, SIZE, frames);
    let _ = std::fs::remove_dir_all(&dir);
    result.map(Some)
}

#[cfg(feature = "gpu")]
fn render_into(dir: &std::path::Path, size: (u32, u32), frames: usize) -> Result<RenderFigure, CliError> {
    use vrcsim::offscreen::FrameWriter;
    use vrcsim::render::Camera;
    use vrcsim::scene::{self, ViewOptions};
    let mut world = vrcsim::sim::World::new(Scenario::load("paper-fig11")?)?;
    let camera = Camera::fit(scene::world_bounds(&world), size);
    let every = super::run::steps_per_frame(world.dt());
    let mut writer = FrameWriter::create(dir, size).map_err(CliError::failure)?;
    let start = std::time::Instant::now();
    super::render::for_each_frame(&mut world, &ViewOptions::default(), every, Some(frames), |scene| {
        writer.push(scene, &camera).map(drop).map_err(CliError::failure)
    })?;
    let written = writer.finish().map_err(CliError::failure)?;
    let secs = start.elapsed().as_secs_f64();
    Ok(RenderFigure {
        width: size.0,
        height: size.1,
        frames_per_second: written as f64 / secs.max(1e-9),
    })
}

#[cfg(not(feature = "gpu"))]
fn render_figure(_frames: usize) -> Result<Option<RenderFigure>, CliError> {
    Ok(None)
}
