//! `vrcsim figures`: the paper's figures and `summary.md` (the numbers behind them), or with
//! `--switching-study` only the switching study's table (no GPU needed).

use super::render::{offscreen_error, parse_size};
use super::{CliError, CliResult, print_stdout};
use clap::Args;
use std::path::PathBuf;
use vrcsim::figures::{self, FiguresError};
use vrcsim::report;

#[derive(Args, Debug)]
pub struct FiguresArgs {
    /// Output folder for the PNG figures and summary.md (created if missing).
    #[arg(long, value_name = "DIR", required_unless_present = "switching_study")]
    pub out: Option<PathBuf>,
    /// Figure size in pixels.
    #[arg(long, value_name = "WxH", default_value = "640x480", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Only run the switching study (paper-fig7 and u-turn, switching off / paper / optimal) and print
    /// its table; draws nothing.
    #[arg(long, conflicts_with = "out")]
    pub switching_study: bool,
}

pub fn figures_error(e: FiguresError) -> CliError {
    match e {
        FiguresError::Scenario(e) => CliError::from(e),
        FiguresError::Offscreen(e) => offscreen_error(e),
    }
}

pub fn run(args: &FiguresArgs) -> CliResult {
    let Some(out) = &args.out else {
        let study = report::switching_study()?;
        let text = format!("{}\n{}", report::study_markdown(&study), report::study_verdict(&study));
        return print_stdout(&text);
    };
    let created = !out.exists();
    vrcsim::offscreen::prepare_output_dir(out).map_err(offscreen_error)?;
    let bar = indicatif::ProgressBar::new(figures::FIGURES.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} figures")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar.set_message("running the paper's scenarios");
    let start = std::time::Instant::now();
    let result = figures::generate(out, args.size, |_, _, file| {
        bar.set_message(format!("drew {file}"));
        bar.inc(1);
    });
    bar.finish_and_clear();
    let generated = match result {
        Ok(g) => g,
        Err(e) => {
            if created {
                let _ = std::fs::remove_dir_all(out);
            }
            return Err(figures_error(e));
        }
    };
    eprintln!(
        "wrote {} files ({}x{} figures and summary.md) to {} in {:.2} s",
        generated.files.len(),
        args.size.0,
        args.size.1,
        out.display(),
        start.elapsed().as_secs_f64()
    );
    print_stdout(&generated.summary)
}
