//! The `vrcsim` command line (DESIGN.md's contract): `run`, `sweep`, `scenarios`, `bench`, and with the
//! `gpu` / `app` features the renderer, the figures and the window.
//!
//! Exit codes: 0 success, 2 bad usage or bad input (the message names the file, field and problem),
//! 1 any other failure (the message says what and what to try).

mod cli;

use clap::{Parser, Subcommand};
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
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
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
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {:#}", e.error);
            ExitCode::from(e.code)
        }
    }
}
