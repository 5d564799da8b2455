//! `vrcsim sweep`: each row is the `vrcsim run --json` of its values and seed, the output does not
//! depend on the thread count, shards concatenate to the whole sweep, bad specs exit 2.

use std::process::{Command, Output};

/// Summary keys that measure the wall clock; they differ between any two runs.
const TIMING_KEYS: [&str; 2] = ["wall_time_s", "steps_per_second"];

fn vrcsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout_of(args: &[&str]) -> String {
    let out = vrcsim(args);
    assert!(
        out.status.success(),
        "vrcsim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Splits one CSV line into cells (RFC 4180 quoting; no newlines inside cells here).
fn cells(line: &str) -> Vec<String> {
    let (mut out, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    out.push(cell);
    out
}

/// Whether a CSV cell holds the JSON value `v` (null: empty, list: items joined by `;`).
fn cell_holds(cell: &str, v: &serde_json::Value) -> bool {
    use serde_json::Value;
    match v {
        Value::Null => cell.is_empty(),
        Value::String(s) => cell == s,
        Value::Array(items) => {
            let parts: Vec<&str> = if cell.is_empty() {
                vec![]
            } else {
                cell.split(';').collect()
            };
            parts.len() == items.len() && parts.iter().zip(items).all(|(c, v)| cell_holds(c, v))
        }
        // Parsed by the same parser as the JSON, so equal text gives equal values.
        _ => serde_json::from_str::<Value>(cell).ok().as_ref() == Some(v),
    }
}

const SWEEP: [&str; 11] = [
    "sweep",
    "--scenario",
    "paper-fig11",
    "--duration",
    "2",
    "--grid",
    "formation.a=0.6:1.0:2",
    "--grid",
    "formation.switching=off,paper",
    "--seeds",
    "2",
];

#[test]
fn each_row_is_the_run_of_its_values_and_seed() {
    let csv = stdout_of(&SWEEP);
    let mut lines = csv.lines();
    let header = cells(lines.next().expect("a header"));
    assert_eq!(header[..3], ["formation.a", "formation.switching", "seed"]);
    let rows: Vec<Vec<String>> = lines.map(cells).collect();
    assert_eq!(rows.len(), 2 * 2 * 2);
    let seeds: Vec<&str> = rows.iter().map(|r| r[2].as_str()).collect();
    // The scenario's seed (11) and the next; seed fastest, the last --grid next.
    assert_eq!(seeds, ["11", "12", "11", "12", "11", "12", "11", "12"]);
    assert_eq!(rows[2][..2], ["0.6", "paper"]);
    assert_eq!(rows[4][..2], ["1", "off"]);
    for row in &rows {
        assert_eq!(row.len(), header.len());
        let a = format!("formation.a={}", row[0]);
        let switching = format!("formation.switching={}", row[1]);
        let json = stdout_of(&[
            "run",
            "--scenario",
            "paper-fig11",
            "--duration",
            "2",
            "--set",
            &a,
            "--set",
            &switching,
            "--seed",
            &row[2],
            "--json",
        ]);
        let summary: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&json).unwrap();
        // Every summary key is a column, in `run --json` order after the swept keys and seed.
        let keys: Vec<&String> = summary.keys().filter(|k| *k != "seed").collect();
        assert_eq!(keys.len(), header.len() - 3, "{header:?}");
        for (name, cell) in header.iter().zip(row).skip(3) {
            let want = summary
                .get(name)
                .unwrap_or_else(|| panic!("column {name} is no summary key"));
            if !TIMING_KEYS.contains(&name.as_str()) {
                assert!(
                    cell_holds(cell, want),
                    "{a} {switching} seed {}: {name} = {cell}, run gives {want}",
                    row[2]
                );
            }
        }
        assert!(cell_holds(&row[2], &summary["seed"]));
    }
}

#[test]
fn the_thread_count_does_not_change_the_output() {
    let with = |threads: &str| {
        let mut args = SWEEP.to_vec();
        args.extend(["--no-timing", "--threads", threads]);
        stdout_of(&args)
    };
    let one = with("1");
    assert_eq!(one, with("2"));
    let header = one.lines().next().unwrap();
    assert!(TIMING_KEYS.iter().all(|k| !header.contains(k)), "{header}");
}

#[test]
fn shards_concatenate_to_the_whole_sweep() {
    // 5 runs over 3 shards: uneven slices.
    let base = [
        "sweep",
        "--scenario",
        "paper-fig11",
        "--duration",
        "1",
        "--grid",
        "leader.speed=0.1:0.3:5",
        "--no-timing",
    ];
    let whole = stdout_of(&base);
    assert_eq!(whole.lines().count(), 1 + 5);
    let dir = std::env::temp_dir().join(format!("vrcsim-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut joined = String::new();
    for i in 1..=3 {
        let path = dir.join(format!("shard{i}.csv"));
        let shard = format!("{i}/3");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard, "--csv", path.to_str().unwrap()]);
        assert_eq!(stdout_of(&args), "", "--csv leaves stdout empty");
        joined.push_str(&std::fs::read_to_string(&path).unwrap());
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(joined, whole);
}

#[test]
fn bad_specs_exit_2_naming_the_problem() {
    let cases: [(&[&str], &str); 9] = [
        (&["--grid", "formation.a=0.5:1.5:0"], "COUNT is 0"),
        (&["--grid", "formation.a=0.5:1.5"], "three parts"),
        (&["--grid", "formation.a=x:1:3"], "START `x`"),
        (&["--grid", "formation.a"], "no `=`"),
        (&["--grid", "formation.nope=1,2"], "unknown field `nope`"),
        (&["--grid", "formation.a=1,-3"], "formation.a"),
        (&["--grid", "seed=1,2"], "--seeds"),
        (&["--shard", "4/3"], "--shard `4/3`"),
        (&["--shard", "1-3"], "--shard `1-3`"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["sweep", "--scenario", "paper-fig11", "--duration", "1"];
        args.extend(extra);
        let out = vrcsim(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: `{needle}` not in {err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
        assert!(out.stdout.is_empty(), "{extra:?} printed rows");
    }
}
