//! Subcommand implementations and the error-to-exit-code mapping.

#[cfg(feature = "app")]
pub mod app;
pub mod bench;
#[cfg(feature = "gpu")]
pub mod figures;
#[cfg(feature = "gpu")]
pub mod render;
pub mod run;
pub mod study;
pub mod sweep;

use vrcsim::sim::scenario::{BUILTINS, Scenario, ScenarioError};

/// An error with the exit code it maps to (2: bad input or usage, 1: anything else).
pub struct CliError {
    pub code: u8,
    pub error: anyhow::Error,
}

impl CliError {
    pub fn input(e: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 2,
            error: e.into(),
        }
    }

    pub fn failure(e: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 1,
            error: e.into(),
        }
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        Self::input(e)
    }
}

pub type CliResult = Result<(), CliError>;

/// `vrcsim scenarios`: one line per built-in, then the generated families.
pub fn scenarios() -> CliResult {
    let mut text = String::new();
    for (name, _) in BUILTINS {
        let s = Scenario::load(name)?;
        text.push_str(&format!(
            "{name:<18} {:>3} robots  {}\n",
            s.robot_count(),
            s.description
        ));
    }
    text.push_str("\ngenerated (any command takes these names too):\n");
    for (name, description) in vrcsim::sim::generated::FAMILIES {
        text.push_str(&format!("{name:<18} {description}\n"));
    }
    print_stdout(&text)
}

#[derive(clap::Args, Debug)]
pub struct SafetyArgs {
    /// How many random scenarios (seeds FIRST..FIRST+N).
    #[arg(long, default_value_t = 1000)]
    pub scenarios: u64,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    pub first: u64,
    /// Also list every run that fell short of its goal: seed, stop reason and its detail.
    #[arg(long)]
    pub list_short: bool,
    /// Print the scenario of this seed as TOML (for `vrcsim run --scenario FILE`) and run nothing.
    #[arg(long, value_name = "SEED")]
    pub print_scenario: Option<u64>,
    /// Give every robot the nominal plant instead of the drawn one (the maps, teams and speeds alone).
    #[arg(long)]
    pub nominal_plant: bool,
    /// Fail unless at least this share (0 to 1) of the runs whose robots know their position
    /// (ground_truth or fused localisation) reach their goal.
    #[arg(long, value_name = "SHARE")]
    pub min_reach: Option<f64>,
    /// Give every run this formation method (vrc, l-psi, consensus) instead of drawing one per run.
    #[arg(long, value_name = "NAME")]
    pub method: Option<String>,
}

/// `vrcsim safety`: the collision-free claim measured over seeded random scenarios.
pub fn safety(args: &SafetyArgs) -> CliResult {
    use vrcsim::sim::random::{PlantDraw, SafetyTally};
    let started = std::time::Instant::now();
    if let Some(share) = args.min_reach
        && !(0.0..=1.0).contains(&share)
    {
        return Err(CliError::input(anyhow::anyhow!(
            "--min-reach {share} is not a share: give a number from 0 to 1 (0.97 for 97 %)"
        )));
    }
    if let Some(m) = &args.method
        && vrcsim::sim::method::find(m).is_none()
    {
        return Err(CliError::input(anyhow::anyhow!(
            "--method {m:?} is not a formation method; known methods: {}",
            vrcsim::sim::method::names()
        )));
    }
    let plant = if args.nominal_plant {
        PlantDraw::Nominal
    } else {
        PlantDraw::Drawn
    };
    if let Some(seed) = args.print_scenario {
        let mut s = plant.scenario(seed);
        if let Some(m) = &args.method {
            s.formation.method.clone_from(m);
        }
        return print_stdout(&s.to_toml());
    }
    let tally = SafetyTally::run(args.first..args.first + args.scenarios, plant, args.method.as_deref());
    print_stdout(&format!(
        "{} in {:.1} s\nby method: {}\nby world: {}\n",
        tally.report(),
        started.elapsed().as_secs_f64(),
        tally.method_report(),
        tally.world_report()
    ))?;
    if args.list_short {
        let lines: String = tally
            .short_runs
            .iter()
            .map(|(seed, code, detail)| format!("seed {seed}: {code}: {detail}\n"))
            .collect();
        print_stdout(&lines)?;
    }
    if !tally.is_safe() {
        return Err(CliError::failure(anyhow::anyhow!(
            "collisions in random scenarios {:?}, {} runs short of the goal with no reason",
            tally.colliding_seeds,
            tally.silent
        )));
    }
    match args.min_reach {
        Some(share) if tally.located_reach() < share => Err(CliError::failure(anyhow::anyhow!(
            "{:.1} % of the runs that know their position reached the goal, short of --min-reach {share}",
            100.0 * tally.located_reach()
        ))),
        _ => Ok(()),
    }
}

/// Exits 2 unless `path` ends in `.ext` (any case): an output's flag names its format, and the file's
/// name must agree (`--gif run.mp4` would write a GIF that players take for a broken MP4).
pub fn check_extension(flag: &str, path: &std::path::Path, ext: &str, what: &str) -> CliResult {
    let given = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    if given.as_deref() == Some(ext) {
        return Ok(());
    }
    let other = match given.as_deref() {
        Some("gif") => " (for a GIF use --gif)",
        Some("mp4") => " (for an MP4 use --video)",
        Some("mcap") => " (for an MCAP file use `vrcsim run --mcap`)",
        Some("csv") => " (for CSV use `vrcsim run --csv`)",
        _ => "",
    };
    Err(CliError::input(anyhow::anyhow!(
        "{flag} {}: {flag} writes {what}, so the file name must end in .{ext}{other}",
        path.display()
    )))
}

/// Writes to stdout; a closed pipe (`vrcsim scenarios | head -1`) is not an error.
pub fn print_stdout(text: &str) -> CliResult {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::failure(e)),
        _ => Ok(()),
    }
}

/// The scenario options `run`, `sweep` and `render` share.
#[derive(clap::Args, Debug)]
pub struct ScenarioArgs {
    /// A built-in scenario name (see `vrcsim scenarios`) or a path to a TOML file.
    #[arg(long, short)]
    pub scenario: String,
    /// Override a scenario field by its dotted TOML path, e.g. `formation.a=0.8`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Seed of the run's RNG (overrides the scenario's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

impl ScenarioArgs {
    /// The scenario with the overrides and `duration` (if given) applied, validated.
    pub fn load(&self, duration: Option<f64>) -> Result<Scenario, CliError> {
        load_scenario(&self.scenario, &self.sets, self.seed, duration)
    }
}

/// Loads a scenario with `--set` overrides plus the `--seed` / `--duration` shortcuts, validated.
pub fn load_scenario(
    name: &str,
    sets: &[String],
    seed: Option<u64>,
    duration: Option<f64>,
) -> Result<Scenario, CliError> {
    let mut all: Vec<String> = sets.to_vec();
    if let Some(s) = seed {
        all.push(format!("seed={s}"));
    }
    if let Some(d) = duration {
        all.push(format!("duration={d}"));
    }
    let mut s = vrcsim::sim::catalog::load_with_overrides(name, &all)?;
    if s.name.is_empty() {
        s.name = name.to_owned();
    }
    Ok(s)
}
