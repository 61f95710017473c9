//! `analyze` refuses bad rows (a measure that is NaN, a trials.csv cut mid-line) by default,
//! naming the file and the line; `--skip-bad-rows` goes on and the report lists each one.

use influence_sim::analysis::analyze::{self, LikertTest, Options};
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn session(out: &Path) -> PathBuf {
    headless::run(&HeadlessOptions {
        protocol: root().join("tests/fixtures/protocols/small.toml"),
        participant: "P01".into(),
        human: "lane_keeper".into(),
        out: out.to_path_buf(),
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    })
    .unwrap()
    .session_dir
}

fn options(out: &Path, skip: bool) -> Options {
    Options {
        out: out.join("analysis"),
        decay_k: 1,
        likert_test: LikertTest::Both,
        skip_bad_rows: skip,
        power: false,
        selection: Default::default(),
    }
}

#[test]
fn a_nan_measure_or_a_cut_line_is_an_error_unless_skipped_knowingly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = session(tmp.path());
    let trials = dir.join(log::TRIALS);
    let clean = std::fs::read_to_string(&trials).unwrap();
    let header: Vec<&str> = clean.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "lane_progress").unwrap();
    let mut lines: Vec<String> = clean.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    cells[col] = "NaN".into();
    lines[3] = cells.join(",");
    // And the last row cut in the middle, as a kill while it was written leaves it.
    let last = lines.len() - 1;
    let half = lines[last].len() / 2;
    lines[last].truncate(half);
    std::fs::write(&trials, lines.join("\n")).unwrap();

    let err = format!(
        "{:#}",
        analyze::run(&dir, &options(tmp.path(), false)).unwrap_err()
    );
    assert!(err.contains("trials.csv line 4"), "{err}");
    assert!(
        err.contains("lane_progress") && err.contains("finite"),
        "{err}"
    );
    assert!(err.contains("--skip-bad-rows"), "{err}");

    let a = analyze::run(&dir, &options(tmp.path(), true)).unwrap();
    let bad: Vec<usize> = a.bad_rows.iter().map(|b| b.line).collect();
    assert_eq!(bad, [4, last + 1]);
    assert_eq!(a.n_observations, 18);
    let report = std::fs::read_to_string(tmp.path().join("analysis/report.md")).unwrap();
    assert!(report.contains("2 bad rows were left out"), "{report}");
    assert!(report.contains(&format!("line {}", last + 1)), "{report}");
    let stats = std::fs::read_to_string(tmp.path().join("analysis/stats.json")).unwrap();
    assert!(stats.contains("\"bad_rows\""), "{stats}");
}

#[test]
fn a_blank_measure_is_a_missing_value_counted_and_reported_not_averaged() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = session(tmp.path());
    let clean_out = tmp.path().join("clean");
    let clean = analyze::run(
        &dir,
        &Options {
            out: clean_out,
            ..options(tmp.path(), false)
        },
    )
    .unwrap();
    assert!(
        clean.missing_values.is_empty(),
        "{:?}",
        clean.missing_values
    );
    let trials = dir.join(log::TRIALS);
    let text = std::fs::read_to_string(&trials).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "lane_progress").unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    cells[col] = String::new();
    lines[2] = cells.join(",");
    std::fs::write(&trials, lines.join("\n") + "\n").unwrap();
    let a = analyze::run(&dir, &options(tmp.path(), false)).unwrap();
    assert_eq!(
        a.missing_values.get("lane_progress"),
        Some(&1),
        "{:?}",
        a.missing_values
    );
    assert_eq!(a.missing_values.len(), 1, "only the blanked measure");
    let report = std::fs::read_to_string(tmp.path().join("analysis/report.md")).unwrap();
    assert!(report.contains("**Missing values**"), "{report}");
    assert!(report.contains("Lane progress 1"), "{report}");
}
