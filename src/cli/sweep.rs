//! `vrcsim sweep`: every combination of a parameter grid and a range of seeds, run on all cores, one
//! CSV summary row per run.
//!
//! Each run is exactly a `vrcsim run` (same scenario loading, same `--set` path, its own seeded RNG),
//! so a row equals what `vrcsim run --json` prints for the same values and seed, whatever the thread
//! count. Runs are numbered in a fixed order (first `--grid` slowest, seed fastest); the rows come
//! out in that order, and `--shard I/N` takes the I-th of N contiguous blocks of it, so the shards'
//! CSVs concatenated in shard order are the whole sweep's CSV (only shard 1 writes the header).

use super::{CliError, CliResult, ScenarioArgs};
use anyhow::anyhow;
use clap::Args;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use vrcsim::atomic::AtomicFile;
use vrcsim::sim::World;
use vrcsim::sim::telemetry::Summary;

/// More runs than this is almost surely a typo in a COUNT; refused before anything is allocated.
const MAX_RUNS: u128 = 10_000_000;

/// Summary keys that measure the wall clock, not the simulation (left out by `--no-timing`).
const TIMING_KEYS: [&str; 2] = ["wall_time_s", "steps_per_second"];

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A swept scenario field: `KEY=START:STOP:COUNT` (COUNT evenly spaced numbers, both ends
    /// included) or `KEY=V1,V2,...` (e.g. `formation.switching=off,paper,optimal`). Repeatable: the
    /// runs are the cartesian product, the first `--grid` varying slowest.
    #[arg(long = "grid", value_name = "KEY=VALUES")]
    pub grids: Vec<String>,
    /// Seeds per grid point: `--seed` (default: the scenario's `seed`) and the N-1 after it.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub seeds: u64,
    /// Longest simulated time of each run, s (overrides the scenario's `duration`).
    #[arg(long, value_name = "SECS")]
    pub duration: Option<f64>,
    /// Write the CSV to this file (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Run only the I-th (1-based) of N contiguous slices of the runs; only shard 1 writes the
    /// header, so the shards' CSVs concatenated in order are the whole sweep's.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads (default: one per core). The output does not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..4096))]
    pub threads: Option<u64>,
    /// Leave out the wall-clock columns (wall_time_s, steps_per_second): the CSV is then
    /// byte-for-byte reproducible.
    #[arg(long)]
    pub no_timing: bool,
}

/// One swept field and its values, as the `--set` VALUE text they are applied with.
#[derive(Debug, PartialEq)]
struct Axis {
    key: String,
    values: Vec<String>,
}

fn grid_error(spec: &str, problem: &str) -> CliError {
    CliError::input(anyhow!(
        "--grid `{spec}`: {problem}; expected KEY=START:STOP:COUNT (e.g. formation.a=0.5:1.5:5) or \
         KEY=V1,V2,... (e.g. formation.switching=off,paper,optimal)"
    ))
}

/// Parses `KEY=START:STOP:COUNT` or `KEY=V1,V2,...`.
fn parse_axis(spec: &str) -> Result<Axis, CliError> {
    let (key, values) = spec.split_once('=').ok_or_else(|| grid_error(spec, "no `=`"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(grid_error(spec, "empty KEY"));
    }
    let values = values.trim();
    let values = if values.contains(':') {
        linspace(spec, values)?
    } else {
        split_list(values)
            .into_iter()
            .map(|v| {
                if v.is_empty() {
                    Err(grid_error(spec, "an empty value in the list"))
                } else {
                    Ok(v.to_owned())
                }
            })
            .collect::<Result<_, _>>()?
    };
    Ok(Axis {
        key: key.to_owned(),
        values,
    })
}

/// `START:STOP:COUNT` -> COUNT evenly spaced numbers from START to STOP inclusive (COUNT 1: START).
fn linspace(spec: &str, range: &str) -> Result<Vec<String>, CliError> {
    let parts: Vec<&str> = range.split(':').map(str::trim).collect();
    let [start, stop, count] = parts[..] else {
        return Err(grid_error(spec, "a range has exactly three parts"));
    };
    let number = |what: &str, text: &str| -> Result<f64, CliError> {
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(grid_error(spec, &format!("{what} `{text}` is not a finite number"))),
        }
    };
    let (start, stop) = (number("START", start)?, number("STOP", stop)?);
    let count: u64 = count
        .parse()
        .map_err(|_| grid_error(spec, &format!("COUNT `{count}` is not a whole number")))?;
    if count == 0 {
        return Err(grid_error(spec, "COUNT is 0; it must be at least 1"));
    }
    if u128::from(count) > MAX_RUNS {
        return Err(grid_error(spec, &format!("COUNT {count} is above {MAX_RUNS}")));
    }
    Ok((0..count)
        .map(|i| {
            let x = if i + 1 == count && count > 1 {
                stop
            } else if i == 0 {
                start
            } else {
                start + (stop - start) * i as f64 / (count - 1) as f64
            };
            // Rust's shortest round-trip form, which TOML reads back as the same f64 (`2` as an
            // integer, which a float field accepts).
            format!("{x}")
        })
        .collect())
}

/// Splits on the commas outside brackets, so a list item may itself be a TOML array (`[1, 2]`).
fn split_list(list: &str) -> Vec<&str> {
    let mut items = Vec::new();
    let (mut depth, mut from) = (0i32, 0);
    for (i, c) in list.char_indices() {
        match c {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(list[from..i].trim());
                from = i + 1;
            }
            _ => {}
        }
    }
    items.push(list[from..].trim());
    items
}

/// `I/N` (1-based) -> (I, N), checked.
fn parse_shard(spec: &str) -> Result<(u64, u64), CliError> {
    let bad = |problem: &str| {
        CliError::input(anyhow!(
            "--shard `{spec}`: {problem}; expected I/N with 1 <= I <= N, e.g. 2/8"
        ))
    };
    let (i, n) = spec.split_once('/').ok_or_else(|| bad("no `/`"))?;
    let i: u64 = i.trim().parse().map_err(|_| bad("I is not a whole number"))?;
    let n: u64 = n.trim().parse().map_err(|_| bad("N is not a whole number"))?;
    if n == 0 {
        return Err(bad("N is 0"));
    }
    if i == 0 || i > n {
        return Err(bad(&format!("I must be in 1..={n} (shards are numbered from 1)")));
    }
    Ok((i, n))
}

/// The half-open range of run indices of shard `i` of `n` over `total` runs.
fn shard_range(total: u64, (i, n): (u64, u64)) -> std::ops::Range<u64> {
    let at = |k: u64| (u128::from(total) * u128::from(k) / u128::from(n)) as u64;
    at(i - 1)..at(i)
}

/// Quotes a CSV cell when it needs it (RFC 4180).
fn csv_cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// A summary value as a CSV cell: numbers exactly as `run --json` writes them, null as an empty
/// cell, a list as its items joined by `;`.
fn json_cell(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Null => String::new(),
        Value::String(s) => csv_cell(s),
        Value::Array(items) => csv_cell(&items.iter().map(json_cell).collect::<Vec<_>>().join(";")),
        other => csv_cell(&other.to_string()),
    }
}

/// The summary's keys in the order `run --json` prints them (serde_json's map sorts its keys).
fn summary_keys(summary: &Summary) -> Vec<String> {
    struct Keys(Vec<String>);
    impl<'de> serde::Deserialize<'de> for Keys {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = Keys;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("a JSON object")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Keys, A::Error> {
                    let mut keys = Vec::new();
                    while let Some((k, serde::de::IgnoredAny)) = map.next_entry::<String, _>()? {
                        keys.push(k);
                    }
                    Ok(Keys(keys))
                }
            }
            d.deserialize_map(V)
        }
    }
    let json = serde_json::to_string(summary).expect("a Summary always serialises to JSON");
    serde_json::from_str::<Keys>(&json)
        .expect("a serialised Summary is a JSON object")
        .0
}

/// The CSV layout: swept keys, `seed`, then the summary's keys (less `seed`, and the timing keys
/// with `--no-timing`).
struct Columns {
    axes: Vec<String>,
    summary: Vec<String>,
}

impl Columns {
    fn header(&self) -> String {
        let cols: Vec<String> = self
            .axes
            .iter()
            .map(String::as_str)
            .chain(["seed"])
            .chain(self.summary.iter().map(String::as_str))
            .map(csv_cell)
            .collect();
        cols.join(",") + "\n"
    }

    fn row(&self, values: &[&str], seed: u64, summary: &Summary) -> String {
        let json = serde_json::to_value(summary).expect("a Summary always serialises to JSON");
        let mut line = String::new();
        for v in values {
            line.push_str(&csv_cell(v));
            line.push(',');
        }
        write!(line, "{seed}").expect("writing to a String cannot fail");
        for key in &self.summary {
            line.push(',');
            line.push_str(&json_cell(&json[key.as_str()]));
        }
        line.push('\n');
        line
    }
}

/// The grid point (one value index per axis) and seed offset of run `index`.
fn decompose(axes: &[Axis], seeds: u64, index: u64) -> (Vec<usize>, u64) {
    let mut rest = index / seeds;
    let mut picks = vec![0; axes.len()];
    for (pick, axis) in picks.iter_mut().zip(axes).rev() {
        let len = axis.values.len() as u64;
        *pick = (rest % len) as usize;
        rest /= len;
    }
    (picks, index % seeds)
}

pub fn run(args: &SweepArgs) -> CliResult {
    let axes: Vec<Axis> = args.grids.iter().map(|g| parse_axis(g)).collect::<Result<_, _>>()?;
    for (i, axis) in axes.iter().enumerate() {
        if axis.key == "seed" {
            return Err(CliError::input(anyhow!(
                "--grid `{}`: sweep seeds with --seeds N (from --seed), not --grid",
                args.grids[i]
            )));
        }
        if axes[..i].iter().any(|a| a.key == axis.key) {
            return Err(CliError::input(anyhow!("--grid: `{}` is swept twice", axis.key)));
        }
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;

    let sc = &args.scenario;
    let base = super::load_scenario(&sc.scenario, &sc.sets, sc.seed, args.duration)?;
    let first_seed = base.seed;
    if first_seed.checked_add(args.seeds - 1).is_none() {
        return Err(CliError::input(anyhow!(
            "--seeds {} from seed {first_seed} goes past the largest seed",
            args.seeds
        )));
    }
    let total = axes
        .iter()
        .fold(u128::from(args.seeds), |n, a| n * a.values.len() as u128);
    if total > MAX_RUNS {
        return Err(CliError::input(anyhow!(
            "the sweep has {total} runs, more than {MAX_RUNS}; use fewer values or seeds"
        )));
    }
    let total = total as u64;
    let range = shard.map_or(0..total, |s| shard_range(total, s));

    // Every run's scenario is loaded and validated before any runs, so bad input fails fast.
    let runs = range
        .map(|index| {
            let (picks, seed_offset) = decompose(&axes, args.seeds, index);
            let values: Vec<&str> = picks.iter().zip(&axes).map(|(&p, a)| a.values[p].as_str()).collect();
            let point: Vec<String> = axes
                .iter()
                .zip(&values)
                .map(|(a, v)| format!("{}={v}", a.key))
                .collect();
            let sets = [&sc.sets[..], &point[..]].concat();
            let seed = first_seed + seed_offset;
            let scenario =
                super::load_scenario(&sc.scenario, &sets, Some(seed), args.duration).map_err(|e| CliError {
                    code: e.code,
                    error: e
                        .error
                        .context(format!("the sweep's run at {} seed {seed}", point.join(" "))),
                })?;
            Ok((values, seed, scenario))
        })
        .collect::<Result<Vec<_>, CliError>>()?;

    let mut summary_cols = summary_keys(&Summary::of(&World::new(base)?, 0.0));
    summary_cols.retain(|k| k != "seed" && !(args.no_timing && TIMING_KEYS.contains(&k.as_str())));
    let columns = Columns {
        axes: axes.iter().map(|a| a.key.clone()).collect(),
        summary: summary_cols,
    };

    let mut out = match &args.csv {
        Some(path) => {
            Some(AtomicFile::create(path).map_err(|e| CliError::input(anyhow::Error::new(e).context("--csv")))?)
        }
        None => None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.map_or(0, |t| t as usize))
        .build()
        .map_err(CliError::failure)?;
    let bar = indicatif::ProgressBar::new(runs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("sweep [{bar:30}] {pos}/{len} runs {per_sec} eta {eta}")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    let rows: Vec<String> = pool.install(|| {
        runs.into_par_iter()
            .map(|(values, seed, scenario)| {
                let mut world = World::new(scenario)?;
                let start = Instant::now();
                world.run_to_end();
                let summary = Summary::of(&world, start.elapsed().as_secs_f64());
                bar.inc(1);
                Ok(columns.row(&values, seed, &summary))
            })
            .collect::<Result<_, CliError>>()
    })?;
    bar.finish_and_clear();

    let mut text = String::new();
    if shard.is_none_or(|(i, _)| i == 1) {
        text.push_str(&columns.header());
    }
    text.extend(rows);
    match out.take() {
        Some(mut file) => {
            file.write_all(text.as_bytes()).map_err(CliError::failure)?;
            file.commit().map_err(CliError::failure)
        }
        None => super::print_stdout(&text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_both_ends() {
        let a = parse_axis("formation.a=0.5:1.5:5").ok().unwrap();
        assert_eq!(a.key, "formation.a");
        assert_eq!(a.values, ["0.5", "0.75", "1", "1.25", "1.5"]);
        assert_eq!(parse_axis("x=3:9:1").ok().unwrap().values, ["3"]);
        assert_eq!(parse_axis("x=0:1:11").ok().unwrap().values[3], "0.3");
    }

    #[test]
    fn lists_split_outside_brackets() {
        let a = parse_axis("formation.switching=off, paper,optimal").ok().unwrap();
        assert_eq!(a.values, ["off", "paper", "optimal"]);
        let a = parse_axis("teams.0.path.0=[1, 2],[3, 4]").ok().unwrap();
        assert_eq!(a.values, ["[1, 2]", "[3, 4]"]);
    }

    #[test]
    fn malformed_grids_are_refused() {
        for bad in [
            "x",
            "=1,2",
            "x=1:2",
            "x=1:2:0",
            "x=a:2:3",
            "x=1:2:-1",
            "x=1,,2",
            "x=1:inf:2",
        ] {
            assert!(parse_axis(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn shards_tile_the_runs_in_order() {
        for total in [0, 1, 7, 10] {
            for n in 1..=4 {
                let mut next = 0;
                for i in 1..=n {
                    let r = shard_range(total, (i, n));
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        for bad in ["0/3", "4/3", "1/0", "1", "a/2"] {
            assert!(parse_shard(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn runs_count_seed_fastest_then_last_axis() {
        let axes = [parse_axis("a=1,2").ok().unwrap(), parse_axis("b=1,2,3").ok().unwrap()];
        assert_eq!(decompose(&axes, 2, 0), (vec![0, 0], 0));
        assert_eq!(decompose(&axes, 2, 1), (vec![0, 0], 1));
        assert_eq!(decompose(&axes, 2, 2), (vec![0, 1], 0));
        assert_eq!(decompose(&axes, 2, 11), (vec![1, 2], 1));
    }

    #[test]
    fn cells_are_quoted_when_needed() {
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(json_cell(&serde_json::json!([1.5, 2])), "1.5;2");
        assert_eq!(json_cell(&serde_json::Value::Null), "");
    }
}
