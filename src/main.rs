//! The `vrcsim` command line (the README's commands): `run`, `sweep`, `scenarios`, `bench`, and with the
//! `gpu` / `app` features the renderer, the figures and the window.
//!
//! Exit codes: 0 success, 2 bad usage or bad input (the message names the file, field and problem),
//! 1 any other failure (the message says what and what to try).

mod cli;

use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "vrcsim",
    version,
    about = "Multi-robot formation control sandbox (VRc formations, obstacle passing, adaptive control)"
)]
struct Cli {
    /// What to do; with none, the interactive window opens (`vrcsim app`).
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the interactive sandbox window (the default with no subcommand).
    #[cfg(feature = "app")]
    App(cli::app::AppArgs),
    /// Run a scenario headless and report what happened.
    Run(cli::run::RunArgs),
    /// Run every combination of a parameter grid and seeds on all cores; one CSV row per run.
    Sweep(cli::sweep::SweepArgs),
    /// Render a run offscreen to PNG frames (no display needed).
    #[cfg(feature = "gpu")]
    Render(cli::render::RenderArgs),
    /// Regenerate the paper's figures and the numbers behind them (summary.md).
    #[cfg(feature = "gpu")]
    Figures(cli::figures::FiguresArgs),
    /// The studies behind the docs' claims: `vrcsim study turns [--json] [--out DIR]`.
    Study(cli::study::StudyArgs),
    /// List the built-in scenarios.
    Scenarios,
    /// Measure simulation steps/s (paper-fig11, 10 to 10000 robots) and offscreen frames/s.
    Bench(cli::bench::BenchArgs),
    /// Run N seeded random scenarios and report collisions and closest approaches (docs/ROBUSTNESS.md);
    /// exits 1 if any run collides or ends short of its goal without a reason. A check for CI, not a
    /// user command.
    #[command(hide = true)]
    Safety(cli::SafetyArgs),
    /// Print a completion script for a shell, e.g. `vrcsim completions bash > ~/.local/share/bash-completion/completions/vrcsim`.
    Completions {
        /// The shell: bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
}

/// Re-executes this process with Mesa's Vulkan device-select layer off, on a machine with no display
/// at all, before a command that opens the GPU does.
///
/// Why: wgpu enables `VK_KHR_wayland_surface` whenever the driver offers it, and the layer
/// (`VK_LAYER_MESA_device_select`, part of Debian's mesa-vulkan-drivers) then asks a Wayland
/// compositor which GPU it runs on: `wl_display_connect`, which with no `XDG_RUNTIME_DIR` prints
/// "error: XDG_RUNTIME_DIR is invalid or not set in the environment." twice on stderr and fails. With
/// no display server of either kind there is no compositor's GPU to prefer, so the layer has nothing
/// to choose and `NODEVICE_SELECT=1` (the layer's own switch) changes no device choice. A process
/// cannot set its own environment without `unsafe` (`std::env::set_var`), hence the `exec`, which
/// replaces this process (same pid, stdio and exit code). Anywhere a display, a runtime folder or a
/// device choice (`MESA_VK_DEVICE_SELECT`, `DRI_PRIME`) is set, nothing happens.
#[cfg(all(unix, feature = "gpu"))]
fn without_device_select_when_headless() {
    use std::os::unix::process::CommandExt;
    let set = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
    let runtime_dir = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    let keys = [
        "NODEVICE_SELECT",
        "MESA_VK_DEVICE_SELECT",
        "DRI_PRIME",
        "DISPLAY",
        "WAYLAND_DISPLAY",
        "WAYLAND_SOCKET",
    ];
    if runtime_dir || keys.iter().any(|k| set(k)) {
        return;
    }
    let Ok(exe) = std::env::current_exe() else {
        return;
    };
    let error = std::process::Command::new(exe)
        .args(std::env::args_os().skip(1))
        .env("NODEVICE_SELECT", "1")
        .exec();
    // Only reached when the exec failed: carry on as we are (the lines above may then appear).
    log::debug!("re-executing without the device-select layer failed: {error}");
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    #[cfg(all(unix, feature = "gpu"))]
    if matches!(
        cli.command,
        Some(Command::Render(_) | Command::Figures(_) | Command::Bench(_) | Command::Study(_))
    ) {
        without_device_select_when_headless();
    }
    let result = match cli.command {
        #[cfg(feature = "app")]
        None => cli::app::run(&cli::app::AppArgs::defaults()),
        #[cfg(not(feature = "app"))]
        None => Err(cli::CliError::input(anyhow::anyhow!(
            "no subcommand: this build has no window (feature `app`); try `vrcsim run --scenario paper-fig11` or `vrcsim --help`"
        ))),
        #[cfg(feature = "app")]
        Some(Command::App(args)) => cli::app::run(&args),
        Some(Command::Run(args)) => cli::run::run(&args),
        Some(Command::Sweep(args)) => cli::sweep::run(&args),
        #[cfg(feature = "gpu")]
        Some(Command::Render(args)) => cli::render::run(&args),
        #[cfg(feature = "gpu")]
        Some(Command::Figures(args)) => cli::figures::run(&args),
        Some(Command::Study(args)) => cli::study::run(&args),
        Some(Command::Scenarios) => cli::scenarios(),
        Some(Command::Bench(args)) => cli::bench::run(&args),
        Some(Command::Safety(args)) => cli::safety(&args),
        Some(Command::Completions { shell }) => {
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "vrcsim", &mut script);
            cli::print_stdout(&String::from_utf8_lossy(&script))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {:#}", e.error);
            ExitCode::from(e.code)
        }
    }
}
