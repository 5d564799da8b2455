//! `vrcsim app` (and `vrcsim` with no arguments): the interactive window.

use super::{CliError, CliResult};
use clap::Args;
use std::path::PathBuf;
use vrcsim::app::software::present::PresentWith;
use vrcsim::app::{AppError, AppOptions};

#[derive(Args, Debug)]
pub struct AppArgs {
    /// A built-in scenario name (see `vrcsim scenarios`) or a path to a TOML file.
    #[arg(long, short, default_value = "paper-fig11")]
    pub scenario: String,
    /// Close the window after this many presented frames (automation, CI).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub exit_after_frames: Option<u64>,
    /// Write the last presented frame (with --exit-after-frames) or the first one to FILE as PNG.
    #[arg(long, value_name = "FILE")]
    pub screenshot: Option<PathBuf>,
    /// Initial window size in logical pixels.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = super::render::parse_size)]
    pub size: (u32, u32),
    /// Present without waiting for vertical blank (to measure the real frame rate).
    #[arg(long)]
    pub no_vsync: bool,
    /// How frames reach the window: `auto` presents in software on a software rasteriser (an
    /// adapter of type Cpu) and through a wgpu surface otherwise; `surface` and `software` force one
    /// way.
    #[arg(long, value_enum, default_value_t = PresentWith::Auto)]
    pub present: PresentWith,
    /// Exit 1 unless the window, read back from the X server after the last frame, shows the
    /// --screenshot's pixels (CI check of the display path; X11 only).
    #[arg(long, hide = true, requires = "screenshot")]
    pub check_window: bool,
    /// Exit 1 if the --screenshot is blank (CI check).
    #[arg(long, hide = true, requires = "screenshot")]
    pub check_not_blank: bool,
    /// Resize, minimise and restore the window during the run (CI check of the surface handling;
    /// needs --exit-after-frames of at least 40).
    #[arg(long, hide = true, requires = "exit_after_frames")]
    pub exercise_window: bool,
}

impl AppArgs {
    /// What `vrcsim` with no arguments runs: the same as `vrcsim app`.
    pub fn defaults() -> Self {
        let d = AppOptions::default();
        Self {
            scenario: d.scenario,
            exit_after_frames: None,
            screenshot: None,
            size: d.size,
            no_vsync: !d.vsync,
            present: d.present,
            check_window: false,
            check_not_blank: false,
            exercise_window: false,
        }
    }
}

pub fn run(args: &AppArgs) -> CliResult {
    let opts = AppOptions {
        scenario: args.scenario.clone(),
        exit_after_frames: args.exit_after_frames,
        screenshot: args.screenshot.clone(),
        check_not_blank: args.check_not_blank,
        size: args.size,
        vsync: !args.no_vsync,
        present: args.present,
        check_window: args.check_window,
        exercise_window: args.exercise_window,
    };
    if let Some(path) = &opts.screenshot {
        check_writable(path)?;
    }
    let report = vrcsim::app::run(opts).map_err(|e| match e {
        AppError::Scenario(s) => CliError::from(s),
        other => CliError::failure(other),
    })?;
    eprintln!(
        "frames: {} in {:.2} s, {:.1} fps at {}x{} on {}; sim time {:.2} s; panels laid out in {} frames, painted whole in {}, in part in {}; maps drawn ahead {}; presented {}",
        report.frames,
        report.seconds,
        report.fps(),
        report.size.0,
        report.size.1,
        report.adapter,
        report.sim_time,
        report.ui_frames,
        report.panel_paints,
        report.panel_part_paints,
        report.maps_drawn_ahead,
        if report.presented_in_software {
            "in software"
        } else {
            "through the surface"
        }
    );
    Ok(())
}

/// The screenshot's folder must exist before a window opens (bad input, exit 2).
fn check_writable(path: &std::path::Path) -> CliResult {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    if !dir.is_dir() {
        return Err(CliError::input(anyhow::anyhow!(
            "--screenshot {}: folder {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(CliError::input(anyhow::anyhow!(
            "--screenshot {}: is a folder; give a file name",
            path.display()
        )));
    }
    Ok(())
}
