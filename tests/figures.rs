//! `vrcsim figures` as a library call on the real headless adapter (llvmpipe; never skips): every
//! figure is written at the size asked for and is not blank, and `summary.md` holds a measured number
//! for every row of the reproduction table and of the switching study.

use vrcsim::figures::{self, FIGURES};
use vrcsim::report::{self, PaperRuns};

/// The cells of the markdown table rows that follow `heading` in `text`.
fn table_after<'a>(text: &'a str, heading: &str) -> Vec<Vec<&'a str>> {
    let start = text.find(heading).unwrap_or_else(|| panic!("no {heading} in:\n{text}"));
    text[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2) // header and separator
        .map(|l| l.trim_matches('|').split(" | ").map(str::trim).collect())
        .collect()
}

fn has_number(cell: &str) -> bool {
    cell.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .any(|w| w.parse::<f64>().is_ok())
}

#[test]
fn figures_are_written_at_the_size_asked_and_summary_has_every_number() {
    let dir = tempfile::tempdir().unwrap();
    let size = (320, 240);
    let mut calls = 0;
    let generated = figures::generate(dir.path(), size, |done, total, _| {
        calls += 1;
        assert_eq!((done, total), (calls, FIGURES.len()));
    })
    .unwrap_or_else(|e| panic!("figures need a GPU adapter and must not skip: {e}"));
    assert_eq!(generated.files.len(), FIGURES.len() + 1);
    for f in FIGURES {
        let path = dir.path().join(f.file);
        let img = image::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .to_rgba8();
        assert_eq!(img.dimensions(), size, "{}", f.file);
        let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() > 20, "{} looks blank: {} colours", f.file, colours.len());
    }

    let summary = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert_eq!(summary, generated.summary);
    let expected = PaperRuns::run().unwrap().table();
    let rows = table_after(&summary, "## Reproduction table");
    assert_eq!(rows.len(), expected.len(), "{summary}");
    for (row, want) in rows.iter().zip(&expected) {
        assert_eq!(row.len(), 3, "a cell holds a stray `|`: {row:?}");
        assert_eq!(row[0], want.quantity);
        assert!(
            has_number(row[2]) && !row[2].contains("n/a"),
            "no number for `{}`: `{}`",
            row[0],
            row[2]
        );
    }
    let study = table_after(&summary, "## Switching study");
    assert_eq!(
        study.len(),
        report::STUDY_SCENARIOS.len() * report::SWITCHING_MODES.len()
    );
    for row in &study {
        assert!(row[2..].iter().all(|c| has_number(c)), "{row:?}");
    }
}
