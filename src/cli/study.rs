//! `vrcsim study turns | adaptation | methods`: the studies that back the docs' claims.

use super::{CliError, CliResult};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use vrcsim::sim::scenario::FormationParams;
use vrcsim::study::turns::{self, TurnGrid};
use vrcsim::study::{adaptation, methods};

#[derive(Args, Debug)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub study: Study,
}

#[derive(Subcommand, Debug)]
pub enum Study {
    /// Corner angles 30-180 deg, left and right, 1-5 followers, three seeds, every switching mode:
    /// re-form time (beside the earliest it can be), largest slot and heading errors, closest
    /// approach, followers' path, collisions.
    Turns(TurnsArgs),
    /// Each adaptive layer on and off, on plants that are not the nominal robot: the errors each layer
    /// removes, the tracking and formation errors, and where the estimates end.
    Adaptation(AdaptationArgs),
    /// Every formation method (vrc, l-psi, consensus and any registered) on the same scenarios and
    /// seeds: collisions, closest approach, formation error, re-form time, followers' path, elapsed time.
    Methods(MethodsArgs),
}

#[derive(Args, Debug)]
pub struct MethodsArgs {
    /// Print one JSON object (every run and the table's rows) on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the table (methods.md), the runs (methods.json) and, with a GPU build, one figure per
    /// scenario overlaying every method's trajectories (methods-SCENARIO.png) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// One seed instead of three (what CI runs).
    #[arg(long)]
    pub short: bool,
    /// Exit 1 if any run collides or brings two robots closer than 2 formation.margin.
    #[arg(long)]
    pub check: bool,
}

#[derive(Args, Debug)]
pub struct AdaptationArgs {
    /// Print one JSON object (the rows and the targets) on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write the tables (adaptation.md) and the rows (adaptation.json) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Only the built-in `mismatch`, one seed (what CI runs).
    #[arg(long)]
    pub small: bool,
    /// Exit 1 unless the study's targets (docs/REPRODUCTION.md, "Adaptation") hold.
    #[arg(long)]
    pub check: bool,
}

#[derive(Args, Debug)]
pub struct TurnsArgs {
    /// Print one JSON object (every run and the table's rows) on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the table (turns.md), the runs (turns.json) and, with a GPU build, the figure
    /// (turns.png) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The small grid CI runs (30, 90, 120, 150, 180 deg; 2 and 5 followers; one seed).
    #[arg(long)]
    pub small: bool,
    /// Print the scenario TOML of one case instead, `ANGLE,SIDE,FOLLOWERS,SEED` (e.g. `150,left,2,1`),
    /// with the default switching mode: `vrcsim run` takes the file.
    #[arg(long, value_name = "ANGLE,SIDE,N,SEED")]
    pub case: Option<String>,
    /// Exit 1 unless the switching targets of docs/switching.md hold on the grid.
    #[arg(long)]
    pub check: bool,
    /// The leader's `corner_radius` on every case, m (default: the scenario default, 1 m); 0 turns on
    /// the spot at a sharp corner, as the paper's leader does.
    #[arg(long, value_name = "M")]
    pub corner_radius: Option<f64>,
    /// `formation.frame_blend` on every case, in `a` (default: the scenario default, 0.1): `predictive`
    /// turns the formation's frame with the path's heading averaged over this many `a` either side of
    /// the leader; 0 keeps it on the leader's heading.
    #[arg(long, value_name = "A")]
    pub frame_blend: Option<f64>,
    /// The corner angles to sweep instead of the grid's, deg, comma-separated, each in (0, 180]
    /// (e.g. `100,140,170`).
    #[arg(long, value_name = "DEG,..", value_delimiter = ',')]
    pub angles: Option<Vec<f64>>,
    /// The follower counts to sweep instead of the grid's, comma-separated, each 1-8 (e.g. `6,7,8`).
    #[arg(long, value_name = "N,..", value_delimiter = ',')]
    pub followers: Option<Vec<usize>>,
    /// The seeds to run instead of the grid's, comma-separated (e.g. `4,5,6`).
    #[arg(long, value_name = "SEED,..", value_delimiter = ',')]
    pub seeds: Option<Vec<u64>>,
    /// Override a field of the cases' base scenario (`paper-fig11`) by its dotted TOML path, as
    /// `vrcsim run --set` does, e.g. `formation.a=0.8` or `leader.speed=0.4`. Repeatable. The fields
    /// the study sets itself (the switching mode, the seed, the corner radius, the frame blend, the
    /// duration, the map, the obstacles and the team) are refused.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

pub fn run(args: &StudyArgs) -> CliResult {
    match &args.study {
        Study::Turns(a) => run_turns(a),
        Study::Adaptation(a) => run_adaptation(a),
        Study::Methods(a) => run_methods(a),
    }
}

fn run_turns(args: &TurnsArgs) -> CliResult {
    let corner_radius = args
        .corner_radius
        .unwrap_or(vrcsim::sim::scenario::LeaderParams::default().corner_radius);
    // An out-of-range blend is refused with the scenario's own validation (`turns::turn_scenario`).
    let frame_blend = args.frame_blend.unwrap_or(FormationParams::default().frame_blend);
    if let Some(spec) = &args.case {
        let case = parse_case(spec, corner_radius, frame_blend)
            .map_err(|e| CliError::input(anyhow::anyhow!("--case {spec:?}: {e}")))?;
        let scenario = turns::turn_scenario_with(&case, FormationParams::default().switching, &args.sets)?;
        return super::print_stdout(&scenario.to_toml());
    }
    let mut grid = if args.small {
        TurnGrid::small()
    } else {
        TurnGrid::full()
    };
    grid.corner_radius_m = corner_radius;
    grid.frame_blend = frame_blend;
    override_grid(&mut grid, args).map_err(|e| CliError::input(anyhow::anyhow!("{e}")))?;
    let runs = turns::run_grid(&grid)?;
    let rows = turns::rows(&runs);
    let table = turns::markdown(&rows);
    let verdict = turns::check_targets(&rows);
    let report = format!("{table}\n{}", verdict.text());
    let json = serde_json::json!({ "runs": runs, "rows": rows, "targets": verdict });
    report_out(args.json, &json, &report, args.out.as_deref(), "turns")?;
    #[cfg(feature = "gpu")]
    if let Some(dir) = &args.out {
        let mut off = vrcsim::offscreen::Offscreen::new().map_err(super::render::offscreen_error)?;
        let image =
            vrcsim::figures::turn_study_figure(&mut off, &rows, (900, 900)).map_err(super::figures::figures_error)?;
        vrcsim::offscreen::write_png_atomic(&dir.join("turns.png"), &image).map_err(super::render::offscreen_error)?;
    }
    if args.check && !verdict.passed() {
        return Err(CliError::failure(anyhow::anyhow!(
            "switching targets missed:\n{}",
            verdict.text()
        )));
    }
    Ok(())
}

fn run_methods(args: &MethodsArgs) -> CliResult {
    let grid = if args.short {
        methods::MethodGrid::short()
    } else {
        methods::MethodGrid::full()
    };
    let (runs, recordings) = methods::run(&grid)?;
    let rows = methods::rows(&runs);
    let failures = methods::check(&runs);
    let verdict = if failures.is_empty() {
        "Every run is collision-free and keeps 2 formation.margin between robots.\n".to_owned()
    } else {
        format!("Runs that collided or came too close:\n{}\n", failures.join("\n"))
    };
    let report = format!(
        "{}\nBest per scenario:\n\n{}\n{verdict}",
        methods::markdown(&rows),
        methods::winners(&rows)
    );
    let json = serde_json::json!({ "runs": runs, "rows": rows, "failures": failures });
    report_out(args.json, &json, &report, args.out.as_deref(), "methods")?;
    #[cfg(feature = "gpu")]
    if let Some(dir) = &args.out {
        let mut off = vrcsim::offscreen::Offscreen::new().map_err(super::render::offscreen_error)?;
        for name in &grid.scenarios {
            let these: Vec<&vrcsim::report::Recording> = recordings
                .iter()
                .filter(|r| r.label.starts_with(&format!("{name},")))
                .collect();
            let image = vrcsim::figures::methods_figure(&mut off, name, &these, (640, 480))
                .map_err(super::figures::figures_error)?;
            vrcsim::offscreen::write_png_atomic(&dir.join(format!("methods-{name}.png")), &image)
                .map_err(super::render::offscreen_error)?;
        }
    }
    #[cfg(not(feature = "gpu"))]
    let _ = recordings;
    if args.check && !failures.is_empty() {
        return Err(CliError::failure(anyhow::anyhow!("{verdict}")));
    }
    Ok(())
}

/// Replaces the grid's angles, follower counts and seeds with those `args` name, each checked.
fn override_grid(grid: &mut TurnGrid, args: &TurnsArgs) -> Result<(), String> {
    if let Some(angles) = &args.angles {
        for &a in angles {
            check_angle(a).map_err(|e| format!("--angles: {e}"))?;
        }
        grid.angles_deg.clone_from(angles);
    }
    if let Some(followers) = &args.followers {
        for &n in followers {
            check_followers(n).map_err(|e| format!("--followers: {e}"))?;
        }
        grid.followers.clone_from(followers);
    }
    if let Some(seeds) = &args.seeds {
        grid.seeds.clone_from(seeds);
    }
    grid.sets.clone_from(&args.sets);
    Ok(())
}

/// A corner angle the study takes: in (0, 180] deg (180 is the hairpin).
fn check_angle(deg: f64) -> Result<(), String> {
    if deg > 0.0 && deg <= 180.0 {
        Ok(())
    } else {
        Err(format!("{deg} is outside (0, 180] deg"))
    }
}

/// A team size the study takes: 1 to [`turns::MAX_FOLLOWERS`] followers.
fn check_followers(n: usize) -> Result<(), String> {
    if (1..=turns::MAX_FOLLOWERS).contains(&n) {
        Ok(())
    } else {
        Err(format!("{n} is outside 1-{}", turns::MAX_FOLLOWERS))
    }
}

/// `ANGLE,SIDE,FOLLOWERS,SEED`, e.g. `150,left,2,1`, with the leader's `corner_radius_m` and `frame_blend`.
fn parse_case(spec: &str, corner_radius_m: f64, frame_blend: f64) -> Result<turns::TurnCase, String> {
    let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
    let [angle, side, n, seed] = parts[..] else {
        return Err("expected ANGLE,SIDE,FOLLOWERS,SEED, e.g. 150,left,2,1".to_owned());
    };
    let angle_deg: f64 = angle.parse().map_err(|_| format!("angle {angle:?} is not a number"))?;
    check_angle(angle_deg).map_err(|e| format!("angle {e}"))?;
    let side = match side {
        "left" => turns::Side::Left,
        "right" => turns::Side::Right,
        _ => return Err(format!("side {side:?} is neither left nor right")),
    };
    let followers: usize = n
        .parse()
        .map_err(|_| format!("followers {n:?} is not a whole number"))?;
    check_followers(followers).map_err(|e| format!("followers {e}"))?;
    let seed: u64 = seed
        .parse()
        .map_err(|_| format!("seed {seed:?} is not a whole number"))?;
    Ok(turns::TurnCase {
        angle_deg,
        side,
        followers,
        seed,
        corner_radius_m,
        frame_blend,
    })
}

fn run_adaptation(args: &AdaptationArgs) -> CliResult {
    let mut cases = adaptation::cases()?;
    let seeds = if args.small {
        cases.retain(|c| c.scenario == adaptation::BUILTIN);
        1
    } else {
        adaptation::SEEDS
    };
    let rows = adaptation::run(&cases, seeds)?;
    let checks = adaptation::check(&rows);
    let report = format!("{}\n{}", adaptation::markdown(&rows), adaptation::verdict(&checks));
    let json = serde_json::json!({ "rows": rows, "targets": checks });
    report_out(args.json, &json, &report, args.out.as_deref(), "adaptation")?;
    if args.check && checks.iter().any(|c| !c.passed) {
        return Err(CliError::failure(anyhow::anyhow!(
            "adaptation targets missed:\n{}",
            adaptation::verdict(&checks)
        )));
    }
    Ok(())
}

/// Prints a study's `report` (or its `json` with `--json`) and, with `--out DIR`, writes both as
/// `DIR/NAME.md` and `DIR/NAME.json`.
fn report_out(
    as_json: bool,
    json: &serde_json::Value,
    report: &str,
    out: Option<&std::path::Path>,
    name: &str,
) -> CliResult {
    if as_json {
        super::print_stdout(&format!("{json}\n"))?;
    } else {
        super::print_stdout(report)?;
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| CliError::input(anyhow::anyhow!("--out {}: {e}", dir.display())))?;
        let write = |file: String, bytes: &[u8]| {
            vrcsim::atomic::write_atomically(&dir.join(file), bytes).map_err(CliError::failure)
        };
        write(format!("{name}.md"), report.as_bytes())?;
        let pretty = serde_json::to_string_pretty(json).map_err(CliError::failure)?;
        write(format!("{name}.json"), pretty.as_bytes())?;
    }
    Ok(())
}
