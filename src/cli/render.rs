//! `vrcsim render`: offscreen PNG frames of a run, or one animated GIF (`--gif FILE`), no display
//! needed.

use super::{CliError, CliResult};
use clap::Args;
use std::path::{Path, PathBuf};
use vrcsim::offscreen::{FrameWriter, Offscreen, OffscreenError};
use vrcsim::render::Camera;
use vrcsim::scene::{self, ViewOptions};
use vrcsim::sim::World;

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Output folder for frame_00000.png, ... (created if missing).
    #[arg(long, value_name = "DIR", required_unless_present = "gif", conflicts_with = "gif")]
    pub out: Option<PathBuf>,
    /// Write the frames as one looping animated GIF to FILE instead (written atomically).
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Frames per second the GIF plays at (with --gif).
    #[arg(long, value_name = "FPS", default_value_t = 10, requires = "gif",
          value_parser = clap::value_parser!(u32).range(1..=100))]
    pub fps: u32,
    /// Frame size in pixels.
    #[arg(long, value_name = "WxH", default_value = "800x600", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Stop after this many frames (at least 1).
    #[arg(long, value_name = "N", conflicts_with = "duration", value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// Simulated seconds to render (overrides the scenario's `duration`).
    #[arg(long, value_name = "SECS")]
    pub duration: Option<f64>,
    /// Render one frame every K simulation steps (default: one per 1/30 s of simulated time).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    pub every: Option<u64>,
    /// Draw every layer (slots, waypoints, d0 rings, forces, detection radius...).
    #[arg(long)]
    pub all_layers: bool,
}

/// Parses `WxH` (each 1..=8192).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}`: expected WxH, e.g. 800x600"))?;
    let parse = |v: &str| -> Result<u32, String> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|_| format!("`{s}`: `{v}` is not a whole number of pixels"))?;
        if (1..=8192).contains(&n) {
            Ok(n)
        } else {
            Err(format!("`{s}`: sizes must be 1 to 8192 pixels"))
        }
    };
    Ok((parse(w)?, parse(h)?))
}

pub fn offscreen_error(e: OffscreenError) -> CliError {
    match e {
        OffscreenError::NotADirectory(..) | OffscreenError::CreateDir { .. } | OffscreenError::NotWritable { .. } => {
            CliError::input(anyhow::Error::new(e).context("--out"))
        }
        other => CliError::failure(other),
    }
}

pub fn run(args: &RenderArgs) -> CliResult {
    let scenario = args.scenario.load(args.duration)?;
    let world = World::new(scenario)?;
    if let Some(gif) = &args.gif {
        check_gif_target(gif)?;
        let offscreen = Offscreen::new().map_err(offscreen_error)?;
        return render_frames(args, world, Output::Gif(gif, Box::new(offscreen), Vec::new()));
    }
    let out = args.out.as_ref().expect("clap requires --out without --gif");
    // The output folder is checked before the GPU is touched or a step is taken; one this run created
    // is removed again if the run fails before writing a frame (no GPU adapter, say).
    let created = !out.exists();
    vrcsim::offscreen::prepare_output_dir(out).map_err(offscreen_error)?;
    let writer = FrameWriter::create(out, args.size).map_err(offscreen_error);
    let result = writer.and_then(|w| render_frames(args, world, Output::Frames(Box::new(w))));
    if result.is_err() && created {
        let _ = std::fs::remove_dir(out);
    }
    result
}

/// Checks before any work that the GIF can be written: its folder exists and is writable, and the
/// path is not a folder (exit code 2 otherwise).
fn check_gif_target(gif: &Path) -> CliResult {
    if gif.is_dir() {
        return Err(CliError::input(anyhow::anyhow!(
            "--gif {}: is a directory; give a file name such as run.gif",
            gif.display()
        )));
    }
    let parent = match gif.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(CliError::input(anyhow::anyhow!(
            "--gif {}: folder {} does not exist; create it first",
            gif.display(),
            parent.display()
        )));
    }
    vrcsim::offscreen::prepare_output_dir(parent)
        .map_err(|e| CliError::input(anyhow::Error::new(e).context(format!("--gif {}", gif.display()))))
}

/// The frame loop of `vrcsim render` and `vrcsim bench`: hands `frame` the scene of `world` now and after
/// every `every` further steps, until `frames` scenes (when given) or the run's end. Returns how many.
pub fn for_each_frame(
    world: &mut World,
    view: &ViewOptions,
    every: u64,
    frames: Option<usize>,
    mut frame: impl FnMut(&scene::Scene) -> CliResult,
) -> Result<usize, CliError> {
    let mut done = 0;
    loop {
        frame(&scene::build(world, view))?;
        done += 1;
        if frames.is_some_and(|n| done >= n) || world.finished() {
            return Ok(done);
        }
        for _ in 0..every {
            world.step();
            if world.finished() {
                break;
            }
        }
    }
}

/// Where the frames go: numbered PNGs through a pipelined writer, or images rendered one at a time
/// and kept for one GIF.
enum Output<'a> {
    Frames(Box<FrameWriter>),
    Gif(&'a Path, Box<Offscreen>, Vec<image::RgbaImage>),
}

fn render_frames(args: &RenderArgs, mut world: World, mut output: Output) -> CliResult {
    let every = args
        .every
        .unwrap_or_else(|| (1.0 / (30.0 * world.dt())).round().max(1.0) as u64);
    let view = if args.all_layers {
        ViewOptions::all()
    } else {
        ViewOptions::default()
    };
    let camera = Camera::fit(scene::world_bounds(&world), args.size);
    let total_steps = (world.scenario.duration / world.dt()).ceil() as u64;
    let expected = args.frames.map_or((total_steps / every + 1) as usize, |n| n as usize);
    let bar = indicatif::ProgressBar::new(expected as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} frames {per_sec}")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar.set_message(format!("rendering {}", world.scenario.name));
    let start = std::time::Instant::now();
    let frames = for_each_frame(&mut world, &view, every, args.frames.map(|n| n as usize), |scene| {
        match &mut output {
            Output::Frames(writer) => {
                writer.push(scene, &camera).map_err(offscreen_error)?;
            }
            Output::Gif(_, off, images) => images.push(off.render(scene, &camera).map_err(offscreen_error)?),
        }
        bar.inc(1);
        Ok(())
    })?;
    let target = match output {
        Output::Frames(writer) => {
            let dir = writer.dir().to_owned();
            writer.finish().map_err(offscreen_error)?;
            dir
        }
        Output::Gif(path, _, images) => {
            bar.set_message("encoding the GIF");
            vrcsim::offscreen::write_gif_atomic(path, images, 1000 / args.fps).map_err(offscreen_error)?;
            path.to_owned()
        }
    };
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    eprintln!(
        "wrote {frames} frames ({}x{}) to {} in {secs:.2} s ({:.1} frames/s), sim time {:.2} s",
        args.size.0,
        args.size.1,
        target.display(),
        frames as f64 / secs.max(1e-9),
        world.time
    );
    Ok(())
}
