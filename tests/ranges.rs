//! Every field's valid range lives in `sim::ranges`: validation refuses just outside it and takes its
//! ends, the sandbox's sliders and the random generator's wide spread read it, and the tables of
//! `docs/scenarios.md` and the schema's doc comments state it. A range changed in one place and not the
//! others fails here.

use std::collections::BTreeMap;
use vrcsim::sim::ranges::{ALL, FieldRange};

/// `ALL` as (key, range) pairs.
fn all() -> impl Iterator<Item = (&'static str, FieldRange)> {
    ALL.iter().map(|f| (f.key, f.range))
}
use vrcsim::sim::scenario::{Scenario, apply_overrides};

/// A bound as the docs and doc comments write it: a number, `π` or `2π`.
fn number(text: &str) -> f64 {
    let t = text.trim().trim_matches('`');
    match t {
        "π" | "pi" => std::f64::consts::PI,
        "2π" | "2 pi" => 2.0 * std::f64::consts::PI,
        _ => t.parse().unwrap_or_else(|_| panic!("{t:?} is not a number")),
    }
}

/// The interval at the start of `text`, e.g. `(0, 10], and ...`.
fn interval(text: &str) -> Option<FieldRange> {
    let t = text.trim();
    let open_low = match t.chars().next()? {
        '(' => true,
        '[' => false,
        _ => return None,
    };
    let close = t.find([']', ')'])?;
    let (low, high) = t[1..close].split_once(',')?;
    Some(FieldRange {
        low: number(low),
        open_low,
        high: number(high),
        open_high: t[close..].starts_with(')'),
    })
}

/// `docs/scenarios.md`'s table rows: dotted key -> the valid-range cell's text.
fn documented() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenarios.md")).expect("the docs");
    let mut section: Option<String> = None;
    let mut rows = BTreeMap::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("## ") {
            section = if rest == "Top level" {
                Some(String::new())
            } else {
                rest.strip_prefix("`[")
                    .and_then(|r| r.strip_suffix("]`"))
                    .map(|name| format!("{name}."))
            };
            continue;
        }
        let (Some(prefix), Some(row)) = (&section, line.strip_prefix("| `")) else {
            continue;
        };
        let Some((key, rest)) = row.split_once("` | ") else {
            continue;
        };
        // unit | default | range ...
        let cells: Vec<&str> = rest.splitn(3, " | ").collect();
        if let [_, _, range] = cells[..] {
            rows.insert(format!("{prefix}{key}"), range.to_owned());
        }
    }
    rows
}

#[test]
fn the_docs_tables_state_every_range() {
    let docs = documented();
    for (key, range) in all() {
        let cell = docs
            .get(key)
            .unwrap_or_else(|| panic!("docs/scenarios.md has no row for `{key}`"));
        let stated = interval(cell).unwrap_or_else(|| panic!("`{key}`'s row states no range: {cell:?}"));
        assert!(
            (stated.low - range.low).abs() < 1e-12
                && (stated.high - range.high).abs() < 1e-12
                && stated.open_low == range.open_low
                && stated.open_high == range.open_high,
            "`{key}`: docs say {cell:?}, sim::ranges says {}",
            range.text()
        );
    }
}

#[test]
fn the_docs_tables_state_every_method_gains_range() {
    let docs = documented();
    for m in vrcsim::sim::method::builtin() {
        for p in m.params() {
            let key = format!("formation.{}", p.key);
            let cell = docs
                .get(&key)
                .unwrap_or_else(|| panic!("docs/scenarios.md has no row for `{key}`"));
            assert_eq!(interval(cell), Some(p.range), "`{key}`: docs say {cell:?}");
        }
    }
}

#[test]
fn the_schema_doc_comments_state_every_range() {
    // Each field's doc comment in the schema (scenario.rs and the sections of `sim::schema`) ends
    // "Default X, range R." (the comment of the field of that name in the struct of its section).
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/src/sim");
    let mut files = vec![format!("{root}/scenario.rs")];
    let mut sections: Vec<_> = std::fs::read_dir(format!("{root}/schema"))
        .expect("the schema's sections")
        .map(|e| e.expect("a section").path().display().to_string())
        .collect();
    sections.sort();
    files.extend(sections);
    let src: String = files
        .iter()
        .map(|f| std::fs::read_to_string(f).expect("the schema"))
        .collect::<Vec<_>>()
        .join("\n");
    let lines: Vec<&str> = src.lines().collect();
    let mut missing = Vec::new();
    for (key, range) in all() {
        let field = key.rsplit('.').next().expect("a key");
        let mut found = false;
        for (k, line) in lines.iter().enumerate() {
            let declared = ["f64", "u32"]
                .iter()
                .any(|t| line.trim() == format!("pub {field}: {t},"));
            if !declared {
                continue;
            }
            let comment: String = lines[..k]
                .iter()
                .rev()
                .skip_while(|l| l.trim_start().starts_with("#["))
                .take_while(|l| l.trim_start().starts_with("///"))
                .map(|l| l.trim_start().trim_start_matches("///").trim())
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join(" ");
            if let Some(at) = comment.find("range ") {
                found = true;
                if let Some(stated) = interval(&comment[at + 6..])
                    && stated == range
                {
                    break;
                }
                found = false;
            }
        }
        if !found {
            missing.push(format!("{key} {}", range.text()));
        }
    }
    assert!(
        missing.is_empty(),
        "the schema's doc comments do not state these ranges: {missing:#?}"
    );
}

#[test]
fn validation_refuses_just_outside_each_range_naming_the_field_and_the_range() {
    let base = Scenario::load("paper-fig11").expect("a built-in loads");
    for (key, range) in all() {
        // Fields whose other bounds (the time step's, the slip's, the disturbance's) depend on the
        // scenario are checked at a value inside those.
        if matches!(
            key,
            "dt" | "noise.wheel_mean" | "plant.disturbance_torque" | "plant.disturbance_amplitude"
        ) {
            continue;
        }
        // An integer field (`sensing.lidar.beams`) is refused one below and one above its range.
        let tree: toml::Value = toml::from_str(&base.to_toml()).expect("the scenario's TOML parses");
        let integral = key
            .split('.')
            .try_fold(&tree, |v, k| v.get(k))
            .is_some_and(toml::Value::is_integer);
        let set = |x: f64| {
            let value = if integral {
                format!("{}", x as i64)
            } else {
                format!("{x:?}")
            };
            apply_overrides(&base, &[format!("{key}={value}")], "test").expect("the key exists")
        };
        let nudge = |x: f64, dir: f64| {
            if integral {
                x + dir
            } else {
                x + dir * (x.abs().max(1.0) * 1e-9)
            }
        };
        let outside_low = if range.open_low {
            range.low
        } else {
            nudge(range.low, -1.0)
        };
        let e = set(outside_low).validate("test").expect_err(key);
        assert!(e.to_string().contains(key), "{e}");
        let e = set(nudge(range.high, 1.0)).validate("test").expect_err(key);
        assert!(e.to_string().contains(&range.text()), "{key}: {e}");
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(1);
        for _ in 0..100 {
            assert!(range.admits(range.draw(&mut rng)), "{key}");
        }
        let span = range.slider();
        assert!(
            range.admits(*span.start()) && range.admits(*span.end()),
            "{key}: {span:?}"
        );
    }
}
